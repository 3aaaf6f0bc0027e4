//! Antialiased sampling ([`Interpolation::Area`](super::Interpolation::Area)): each output pixel
//! is the mean of the photo over the footprint it covers there, a box filter in the output.
//!
//! The footprint is the map's local Jacobian `J` (central differences of the neighbouring
//! output pixels' positions; one-sided next to uncovered pixels): the output pixel's unit
//! square lands on the parallelogram spanned by `J`'s columns `du` and `dv`. Where neither is
//! longer than 1.5 pixels (where the view magnifies the photo, or shrinks it a little) the pixel
//! keeps its bilinear sample, whose filter already spans the footprint. Elsewhere the
//! parallelogram is sampled on an `n_u x n_v` grid (`n = round(|d|)`, about one tap per photo
//! pixel) of bilinear taps, and the taps are averaged. A footprint longer than
//! [`MAX_TAPS`] photo pixels either way is sampled on a level of the photo's box-filtered
//! pyramid (each level half the last, 2x2 means) where it is at most that long, so no pixel
//! takes more than `MAX_TAPS^2` taps.
//!
//! Chosen by measurement (`tests/antialiasing.rs`): a GPU-style anisotropic mip-map (the level
//! where the footprint's minor axis spans one texel, up to 16 taps along the major axis) was
//! tried first; it removes the moire of detail the view cannot show, but its filter (the
//! level's box, then bilinear, then the blend of two levels) is about twice as wide as the
//! pixel, so detail the view can show (a 12-pixel period shrunk 3-5x) came out further from the
//! truth than bilinear's (24 against 19.5 grey levels RMS). Elliptical weighted averaging would
//! be as sharp as this grid at a higher cost (a Gaussian over a wider ellipse).

use super::Sampler;
use crate::parallel::for_each_row;
use image::Primitive;

/// The most taps along either side of a footprint: a side longer than this many photo pixels
/// is sampled on a coarser level of the pyramid.
pub(super) const MAX_TAPS: usize = 8;

/// The box-filtered levels above the photo itself: level `k` (from 1) is the photo reduced
/// `2^k` times, as `f32` channels.
pub(super) struct Pyramid {
    levels: Vec<Level>,
    /// For each band of [`BAND_ROWS`] output rows: whether a footprint there (or in a band
    /// next to it) may need filtering; the others keep bilinear without a look.
    bands: Vec<bool>,
}

/// The output rows of a band, and the spacing of the footprints [`Pyramid::new`] looks at.
const BAND_ROWS: usize = 4;

/// A band is looked through where a footprint it sampled is this long (a margin below the 1.5
/// pixels that need filtering: the map's Jacobian changes far less than that over a band).
const BAND_MARGIN_PX: f32 = 1.4;

struct Level {
    data: Vec<f32>,
    width: usize,
    height: usize,
}

impl Pyramid {
    /// The levels the footprints of `coords` (a `width`-wide map) need, from `photo`: enough
    /// for the longest footprint of a subsample of them (none up to [`MAX_TAPS`] pixels).
    pub(super) fn new<S: Primitive + Sync>(
        photo: &Sampler<'_, S>,
        coords: &[[f32; 2]],
        width: usize,
    ) -> Self {
        Self::with_levels(photo, Some((coords, width)))
    }

    /// The pyramid with the levels a map's footprints need (all of them down to a texel
    /// without a map: for the GPU, whose views change without a map on the CPU).
    pub(super) fn with_levels<S: Primitive + Sync>(
        photo: &Sampler<'_, S>,
        map: Option<(&[[f32; 2]], usize)>,
    ) -> Self {
        let (coords, width) = map.unwrap_or((&[], 1));
        let height = coords.len() / width.max(1);
        let mut longest = 1f32;
        let mut sampled = vec![false; height.div_ceil(BAND_ROWS)];
        for (band, shrinks) in sampled.iter_mut().enumerate() {
            for c in (0..width).step_by(BAND_ROWS) {
                if let Some(f) = Footprint::at(coords, width, height, band * BAND_ROWS, c) {
                    longest = longest.max(f.longest());
                    *shrinks |= f.longest() >= BAND_MARGIN_PX;
                }
            }
        }
        let bands = (0..sampled.len())
            .map(|b| sampled[b.saturating_sub(1)..(b + 2).min(sampled.len())].contains(&true))
            .collect();
        if map.is_none() {
            longest = photo.width.max(photo.height) as f32;
        }
        let count = ((longest / MAX_TAPS as f32).log2().ceil().max(0.0) as usize).min(24);
        let channels = photo.channels;
        let mut levels: Vec<Level> = Vec::new();
        for _ in 0..count {
            let (w, h) = match levels.last() {
                Some(l) => (l.width, l.height),
                None => (photo.width, photo.height),
            };
            if w == 1 && h == 1 {
                break;
            }
            let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
            let mut data = vec![0f32; nw * nh * channels];
            match levels.last() {
                Some(l) => halve(&l.data, (w, h), channels, &mut data, |v| *v),
                None => halve(photo.data, (w, h), channels, &mut data, |v: &S| {
                    v.to_f32().unwrap_or(0.0)
                }),
            }
            levels.push(Level {
                data,
                width: nw,
                height: nh,
            });
        }
        Pyramid { levels, bands }
    }

    /// The levels as the GPU's shader reads them (`remap.wgsl`, `pyramid`): the level count,
    /// then each level's offset (in words, from the start), width and height, then the
    /// texels' `f32` bits.
    #[cfg(feature = "gpu")]
    pub(super) fn words(&self) -> Vec<u32> {
        let header = 1 + 3 * self.levels.len();
        let mut words = vec![self.levels.len() as u32];
        let mut offset = header;
        for l in &self.levels {
            words.extend([offset as u32, l.width as u32, l.height as u32]);
            offset += l.data.len();
        }
        for l in &self.levels {
            words.extend(l.data.iter().map(|v| v.to_bits()));
        }
        words
    }

    /// The levels (from 1) as 8-bit images of the photo's channel count, rounded.
    pub(super) fn levels_u8(&self) -> impl Iterator<Item = (u32, u32, Vec<u8>)> + '_ {
        self.levels.iter().map(|l| {
            let bytes = l
                .data
                .iter()
                .map(|v| (v + 0.5).clamp(0.0, 255.0) as u8)
                .collect();
            (l.width as u32, l.height as u32, bytes)
        })
    }

    /// Whether output row `r` may hold footprints to filter.
    pub(super) fn may_shrink(&self, r: usize) -> bool {
        self.bands[r / BAND_ROWS]
    }

    /// Adds the bilinear sample of level `level` (0: the photo) at the photo's position
    /// `(x, y)` into `acc`.
    fn add<S: Primitive>(
        &self,
        photo: &Sampler<'_, S>,
        level: usize,
        (x, y): (f32, f32),
        acc: &mut [f32],
        tap: &mut [f32],
    ) {
        if level == 0 {
            bilinear_photo(photo, x, y, tap);
        } else {
            // Level k's texel centres sit at the centres of 2^k x 2^k blocks of photo pixels.
            let scale = 0.5f32.powi(level as i32);
            let l = &self.levels[level - 1];
            bilinear(l, (x + 0.5) * scale - 0.5, (y + 0.5) * scale - 0.5, tap);
        }
        for (a, t) in acc.iter_mut().zip(tap.iter()) {
            *a += t;
        }
    }

    /// The mean of the photo over `footprint` (centred on `(x, y)`) into `acc` (`tap` is
    /// scratch of the same length).
    pub(super) fn sample<S: Primitive>(
        &self,
        photo: &Sampler<'_, S>,
        footprint: &Footprint,
        (x, y): (f32, f32),
        acc: &mut [f32],
        tap: &mut [f32],
    ) {
        let [du, dv] = [footprint.du, footprint.dv];
        let (lu, lv) = (
            (du[0] * du[0] + du[1] * du[1]).sqrt(),
            (dv[0] * dv[0] + dv[1] * dv[1]).sqrt(),
        );
        // The finest level on which the footprint is at most MAX_TAPS texels long either way.
        let longest = lu.max(lv) / MAX_TAPS as f32;
        let level = if longest <= 1.0 {
            0
        } else {
            (longest.log2().ceil() as usize).min(self.levels.len())
        };
        let texel = 2f32.powi(level as i32);
        let nu = taps(lu / texel);
        let nv = taps(lv / texel);
        acc.fill(0.0);
        for j in 0..nv {
            let t = (j as f32 + 0.5) / nv as f32 - 0.5;
            for i in 0..nu {
                let s = (i as f32 + 0.5) / nu as f32 - 0.5;
                let at = (x + s * du[0] + t * dv[0], y + s * du[1] + t * dv[1]);
                self.add(photo, level, at, acc, tap);
            }
        }
        let n = (nu * nv) as f32;
        for a in acc.iter_mut() {
            *a /= n;
        }
    }
}

/// The next level of the pyramid: each texel of `out` the mean of the 2x2 of `below` (a
/// `w x h` level with `channels` channels) under it; edge texels of an odd-sized level repeat
/// its last row or column.
fn halve<T: Sync>(
    below: &[T],
    (w, h): (usize, usize),
    channels: usize,
    out: &mut [f32],
    value: impl Fn(&T) -> f32 + Sync,
) {
    let nw = w.div_ceil(2);
    for_each_row(
        out,
        nw * channels,
        || (),
        |_, y, row| {
            let top = &below[2 * y * w * channels..][..w * channels];
            let bottom = &below[(2 * y + 1).min(h - 1) * w * channels..][..w * channels];
            for (x, texel) in row.chunks_exact_mut(channels).enumerate() {
                let (left, right) = (2 * x * channels, (2 * x + 1).min(w - 1) * channels);
                for (k, t) in texel.iter_mut().enumerate() {
                    *t = 0.25
                        * (value(&top[left + k])
                            + value(&top[right + k])
                            + value(&bottom[left + k])
                            + value(&bottom[right + k]));
                }
            }
        },
    );
}

/// The taps across a footprint side `length` texels long: one a texel, rounded (a bilinear
/// tap's own filter spans a texel either way, so a side of up to 1.5 needs no second one).
fn taps(length: f32) -> usize {
    // floor(length + 0.5), as the GPU's shader rounds (WGSL's `round` rounds half to even).
    ((length + 0.5) as usize).clamp(1, MAX_TAPS)
}

/// Bilinear sampling of the photo into `f32` channels: directly where all four taps lie on
/// it, through [`Sampler::bilinear`]'s clamping at its edges.
#[inline]
fn bilinear_photo<S: Primitive>(photo: &Sampler<'_, S>, x: f32, y: f32, out: &mut [f32]) {
    let (w, h, channels) = (photo.width, photo.height, photo.channels);
    // For positions >= 0 truncation is the floor.
    if x >= 0.0 && y >= 0.0 && (x as usize) + 1 < w && (y as usize) + 1 < h {
        let (xi, yi) = (x as usize, y as usize);
        let (fx, fy) = (x - xi as f32, y - yi as f32);
        let i = (yi * w + xi) * channels;
        let top = &photo.data[i..i + 2 * channels];
        let bottom = &photo.data[i + w * channels..i + (w + 2) * channels];
        let v = |s: &S| s.to_f32().unwrap_or(0.0);
        for (k, o) in out.iter_mut().enumerate() {
            let t = v(&top[k]) + fx * (v(&top[k + channels]) - v(&top[k]));
            let b = v(&bottom[k]) + fx * (v(&bottom[k + channels]) - v(&bottom[k]));
            *o = t + fy * (b - t);
        }
    } else {
        photo.bilinear(x, y, out);
    }
}

/// Bilinear sampling of a pyramid level, clamped at its edges.
fn bilinear(l: &Level, x: f32, y: f32, out: &mut [f32]) {
    let channels = out.len();
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |x: f32, y: f32| {
        let x = (x as isize).clamp(0, l.width as isize - 1) as usize;
        let y = (y as isize).clamp(0, l.height as isize - 1) as usize;
        (y * l.width + x) * channels
    };
    let (i00, i01) = (at(x0, y0), at(x0 + 1.0, y0));
    let (i10, i11) = (at(x0, y0 + 1.0), at(x0 + 1.0, y0 + 1.0));
    for (ch, o) in out.iter_mut().enumerate() {
        let top = l.data[i00 + ch] * (1.0 - fx) + l.data[i01 + ch] * fx;
        let bottom = l.data[i10 + ch] * (1.0 - fx) + l.data[i11 + ch] * fx;
        *o = top * (1.0 - fy) + bottom * fy;
    }
}

/// Where an output pixel's unit square lands in the photo: the parallelogram spanned by the
/// photo's displacements for one output pixel across (`du`) and down (`dv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Footprint {
    du: [f32; 2],
    dv: [f32; 2],
}

impl Footprint {
    /// The footprint of output pixel `(r, c)` of a `width x height` map; `None` where the pixel
    /// is uncovered or has no covered neighbour either way along its row or its column.
    pub(super) fn at(
        coords: &[[f32; 2]],
        width: usize,
        height: usize,
        r: usize,
        c: usize,
    ) -> Option<Self> {
        let here = coords[r * width + c];
        if here[0].is_nan() {
            return None;
        }
        let covered = |r: usize, c: usize| {
            let p = coords[r * width + c];
            (!p[0].is_nan()).then_some(p)
        };
        // A central difference where both neighbours are covered, else a one-sided one.
        let difference = |before: Option<[f32; 2]>, after: Option<[f32; 2]>| match (before, after) {
            (Some(b), Some(a)) => Some([(a[0] - b[0]) * 0.5, (a[1] - b[1]) * 0.5]),
            (Some(b), None) => Some([here[0] - b[0], here[1] - b[1]]),
            (None, Some(a)) => Some([a[0] - here[0], a[1] - here[1]]),
            (None, None) => None,
        };
        let du = difference(
            (c > 0).then(|| covered(r, c - 1)).flatten(),
            (c + 1 < width).then(|| covered(r, c + 1)).flatten(),
        )?;
        let dv = difference(
            (r > 0).then(|| covered(r - 1, c)).flatten(),
            (r + 1 < height).then(|| covered(r + 1, c)).flatten(),
        )?;
        Some(Footprint { du, dv })
    }

    /// The footprint of output pixel `(r, c)` where the view shrinks the photo enough to
    /// filter it ([`Footprint::shrinks`]); `None` elsewhere (bilinear stays). The common case,
    /// four covered neighbours and no shrinking, is decided without building a footprint.
    #[inline]
    pub(super) fn shrinking_at(
        coords: &[[f32; 2]],
        width: usize,
        height: usize,
        r: usize,
        c: usize,
    ) -> Option<Self> {
        if c > 0 && c + 1 < width && r > 0 && r + 1 < height {
            let i = r * width + c;
            let (left, right) = (coords[i - 1], coords[i + 1]);
            let (up, down) = (coords[i - width], coords[i + width]);
            let (ux, uy) = (right[0] - left[0], right[1] - left[1]);
            let (vx, vy) = (down[0] - up[0], down[1] - up[1]);
            // Squared central differences below 1.5^2 (times 2^2): no filter. A NaN neighbour
            // fails the comparison and goes the long way.
            if (ux * ux + uy * uy).max(vx * vx + vy * vy) < 9.0 {
                return None;
            }
        }
        Self::at(coords, width, height, r, c).filter(Footprint::shrinks)
    }

    /// The footprint's longest side, photo pixels.
    fn longest(&self) -> f32 {
        self.du[0]
            .hypot(self.du[1])
            .max(self.dv[0].hypot(self.dv[1]))
    }

    /// Whether the view shrinks the photo here enough to need more than the bilinear tap at
    /// the centre (a side of the footprint is longer than 1.5 pixels: see [`taps`]).
    #[inline]
    pub(super) fn shrinks(&self) -> bool {
        // `taps(length) > 1` is `length >= 1.5`: compared squared, without roots.
        let square = |d: [f32; 2]| d[0] * d[0] + d[1] * d[1];
        square(self.du).max(square(self.dv)) >= 2.25
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprints_come_from_the_neighbouring_positions() {
        // A 3x3 map shrinking 4x across and 2x down, with its right column uncovered.
        let nan = [f32::NAN; 2];
        let coords = [
            [0.0, 0.0],
            [4.0, 0.0],
            nan,
            [0.0, 2.0],
            [4.0, 2.0],
            nan,
            [0.0, 4.0],
            [4.0, 4.0],
            nan,
        ];
        let centre = Footprint::at(&coords, 3, 3, 1, 1).unwrap();
        // One-sided across (the right neighbour is uncovered), central down.
        assert_eq!(
            centre,
            Footprint {
                du: [4.0, 0.0],
                dv: [0.0, 2.0]
            }
        );
        assert!(centre.shrinks() && centre.longest() == 4.0);
        assert_eq!(Footprint::at(&coords, 3, 3, 1, 2), None);
        // Magnified: no side longer than a pixel.
        let small = [[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [0.5, 0.5]];
        assert!(!Footprint::at(&small, 2, 2, 0, 0).unwrap().shrinks());
    }
}
