//! Resampling a photo through a [`Map`].

use crate::error::{Error, Result};
use crate::kernel::catmull_rom;
use crate::map::Map;
use crate::parallel::for_each_row;
use image::{ImageBuffer, Pixel, Primitive};
use num_traits::{NumCast, ToPrimitive};
use std::ops::{Deref, DerefMut};

mod area;
#[cfg(target_arch = "x86_64")]
mod avx2;

/// How a photo is sampled between its pixel centres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Interpolation {
    /// The nearest pixel (the report's program truncated to a pixel).
    Nearest,
    /// Bilinear between the four nearest pixels.
    #[default]
    Bilinear,
    /// Bicubic (Catmull-Rom, `a = -0.5`) over the sixteen nearest pixels, clamped to the
    /// channel's range.
    Bicubic,
    /// Antialiased: where the view shrinks the photo, each output pixel is filtered over the
    /// footprint it covers (the map's local Jacobian) from a box-filtered mip pyramid, with up
    /// to 16 taps along the footprint's long axis, as a GPU's anisotropic filter; where the
    /// view magnifies, exactly [`Interpolation::Bilinear`]. The CPU path only.
    Area,
}

impl Interpolation {
    /// Every method, in the order of increasing cost.
    pub const ALL: [Interpolation; 4] = [
        Interpolation::Nearest,
        Interpolation::Bilinear,
        Interpolation::Bicubic,
        Interpolation::Area,
    ];
}

/// How to remap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RemapOptions<P> {
    /// Sampling method.
    pub interpolation: Interpolation,
    /// The colour of output pixels that show no ray of the photo.
    pub fill: P,
}

/// A channel type that [`remap`] samples: any of `image`'s subpixel types. 8-bit channels
/// sample bilinearly in fixed point.
pub trait Channel: Primitive + Send + Sync + sealed::Sealed {
    /// Bilinear sampling of a `C`-channel pixel at `(x, y)` of a `width x height` image in
    /// fixed point, where all four taps lie on the image; `false`, writing nothing, where the
    /// type has no fixed-point path or at the image's edge.
    #[doc(hidden)]
    fn bilinear_fixed<const C: usize>(
        _data: &[Self],
        _size: (usize, usize),
        _x: f32,
        _y: f32,
        _dst: &mut [Self],
    ) -> bool {
        false
    }

    /// Samples a whole row of `C`-channel pixels with SIMD where the type and the CPU have a
    /// path for `interpolation`, computing exactly what the scalar code does; each pixel it
    /// leaves (the photo's edge, the map's NaN) goes to `fallback(index, pixel)`. `false`,
    /// doing nothing, where there is no such path.
    #[doc(hidden)]
    fn remap_row_simd<const C: usize, F: FnMut(usize, &mut [Self])>(
        _interpolation: Interpolation,
        _data: &[Self],
        _size: (usize, usize),
        _coords: &[[f32; 2]],
        _out: &mut [Self],
        _fallback: F,
    ) -> bool {
        false
    }
}

mod sealed {
    pub trait Sealed {}
}

/// Channel types without a fixed-point path: sampled in floating point.
macro_rules! floating_point_sampled {
    ($($t:ty),*) => {
        $(
            impl sealed::Sealed for $t {}
            impl Channel for $t {}
        )*
    };
}

floating_point_sampled!(u16, u32, u64, usize, i8, i16, i32, i64, isize, f32, f64);

/// Fractional bits of the fixed-point bilinear weights (1/256 pixel; OpenCV's maps have 1/32).
const WEIGHT_BITS: u32 = 8;

impl sealed::Sealed for u8 {}

impl Channel for u8 {
    #[inline(always)]
    fn bilinear_fixed<const C: usize>(
        data: &[u8],
        (width, height): (usize, usize),
        x: f32,
        y: f32,
        dst: &mut [u8],
    ) -> bool {
        const ONE: i32 = 1 << WEIGHT_BITS;
        if !(x >= 0.0 && y >= 0.0) {
            return false;
        }
        // Rounded to the nearest 1/256 pixel (positive, so adding a half and truncating
        // rounds); `as` saturates.
        let q = |v: f32| (v * ONE as f32 + 0.5) as u32;
        let (xq, yq) = (q(x), q(y));
        let (xi, yi) = ((xq >> WEIGHT_BITS) as usize, (yq >> WEIGHT_BITS) as usize);
        if xi + 1 >= width || yi + 1 >= height {
            return false;
        }
        let (fx, fy) = ((xq as i32) & (ONE - 1), (yq as i32) & (ONE - 1));
        let stride = width * C;
        let i = yi * stride + xi * C;
        let taps = &data[i..i + stride + 2 * C];
        let (t, b) = (&taps[..2 * C], &taps[stride..]);
        // a (1 - f) + b f as a + (b - a) f: one multiplication per interpolation; the sums
        // stay below 2^24 in magnitude.
        let lerp = |a: u8, b: u8| ((a as i32) << WEIGHT_BITS) + (b as i32 - a as i32) * fx;
        for c in 0..C {
            let top = lerp(t[c], t[c + C]);
            let bottom = lerp(b[c], b[c + C]);
            let sum = (top << WEIGHT_BITS) + (bottom - top) * fy + (1 << (2 * WEIGHT_BITS - 1));
            dst[c] = (sum >> (2 * WEIGHT_BITS)) as u8;
        }
        true
    }

    #[inline(always)]
    fn remap_row_simd<const C: usize, F: FnMut(usize, &mut [u8])>(
        interpolation: Interpolation,
        data: &[u8],
        size: (usize, usize),
        coords: &[[f32; 2]],
        out: &mut [u8],
        fallback: F,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            avx2::remap_row::<C, F>(interpolation, data, size, coords, out, fallback)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (interpolation, data, size, coords, out, fallback);
            false
        }
    }
}

/// An image of pixel type `P` in a `Vec`, as `image` decodes it.
pub type Image<P> = ImageBuffer<P, Vec<<P as Pixel>::Subpixel>>;

/// Resamples `source` through `map` into a new image of the map's size.
pub fn remap<P>(source: &Image<P>, map: &Map, options: &RemapOptions<P>) -> Result<Image<P>>
where
    P: Pixel + Send + Sync,
    P::Subpixel: Channel,
{
    let (w, h) = map.size();
    // remap_into writes every pixel, on huge pages where the system has them.
    let mut data = vec![
        <P::Subpixel as num_traits::Zero>::zero();
        w as usize * h as usize * P::CHANNEL_COUNT as usize
    ];
    crate::huge_pages::advise(&mut data);
    let mut out = ImageBuffer::from_raw(w, h, data).expect("the buffer has the image's size");
    remap_into(source, map, options, &mut out)?;
    Ok(out)
}

/// Resamples `source` through `map` into `out`, which must have the map's size. Either may
/// hold its pixels in any buffer: a `Vec`, or borrowed slices (a numpy array's, in the Python
/// package), so that nothing is copied.
pub fn remap_into<P, S, O>(
    source: &ImageBuffer<P, S>,
    map: &Map,
    options: &RemapOptions<P>,
    out: &mut ImageBuffer<P, O>,
) -> Result<()>
where
    P: Pixel + Send + Sync,
    P::Subpixel: Channel,
    S: Deref<Target = [P::Subpixel]>,
    O: DerefMut<Target = [P::Subpixel]>,
{
    map.check_photo(source.width(), source.height())?;
    if out.dimensions() != map.size() {
        let (mw, mh) = map.size();
        return Err(Error::SizeMismatch(format!(
            "the output image is {}x{} but the map is {mw}x{mh}",
            out.width(),
            out.height()
        )));
    }
    let channels = P::CHANNEL_COUNT as usize;
    let (width, _) = map.size();
    let row_len = width as usize * channels;
    let sampler = Sampler {
        data: source.as_raw(),
        width: source.width() as usize,
        height: source.height() as usize,
        channels,
        max: P::Subpixel::DEFAULT_MAX_VALUE.to_f32().unwrap_or(f32::MAX),
        // Integer channels are rounded and clamped to their range; floating-point channels
        // (which may hold values above 1) are stored as computed.
        integer: <P::Subpixel as NumCast>::from(0.5f32).and_then(|v| v.to_f32()) == Some(0.0),
    };
    let fill = options.fill;
    let fill = fill.channels();
    let coords = map.positions();
    let pyramid = (options.interpolation == Interpolation::Area)
        .then(|| area::Pyramid::new(&sampler, coords, width as usize));
    for_each_row(
        out.as_mut(),
        row_len,
        || vec![0f32; 2 * channels],
        |acc, r, row_out| {
            let row = Row {
                sampler: &sampler,
                interpolation: options.interpolation,
                fill,
                coords: &coords[r * width as usize..(r + 1) * width as usize],
                map: coords,
                r,
                pyramid: pyramid.as_ref(),
            };
            // The channel count as a constant, so that the per-channel loops unroll.
            match channels {
                1 => row.remap::<1>(row_out, acc),
                2 => row.remap::<2>(row_out, acc),
                3 => row.remap::<3>(row_out, acc),
                4 => row.remap::<4>(row_out, acc),
                _ => row.remap::<0>(row_out, acc),
            }
        },
    );
    Ok(())
}

/// The box-filtered levels of an 8-bit photo that [`Interpolation::Area`] reads where a
/// footprint is longer than 8 pixels: each level half the one before (2x2 means, an odd last
/// row or column repeated), down to the one on which the whole photo is 8 pixels long, rounded
/// to 8 bits; for a GPU texture's mip levels (the web page's).
pub fn area_pyramid<P: Pixel<Subpixel = u8>>(photo: &Image<P>) -> Vec<Image<P>> {
    area::Pyramid::with_levels(&Sampler::of_8_bit(photo), None)
        .levels_u8()
        .map(|(w, h, bytes)| Image::<P>::from_raw(w, h, bytes).expect("a level's bytes"))
        .collect()
}

/// The box-filtered pyramid of an 8-bit photo for [`Interpolation::Area`] on the GPU, packed
/// as `remap.wgsl` reads it: the levels `map` needs, or every level without a map.
#[cfg(feature = "gpu")]
pub(crate) fn pyramid_words<P: Pixel<Subpixel = u8>>(
    source: &Image<P>,
    map: Option<&Map>,
) -> Vec<u32> {
    let map = map.map(|m| (m.positions(), m.size().0 as usize));
    area::Pyramid::with_levels(&Sampler::of_8_bit(source), map).words()
}

/// One output row's work.
#[derive(Clone, Copy)]
struct Row<'a, S> {
    sampler: &'a Sampler<'a, S>,
    interpolation: Interpolation,
    fill: &'a [S],
    /// The row's positions.
    coords: &'a [[f32; 2]],
    /// The whole map's positions, and the row's index in it (for the footprints).
    map: &'a [[f32; 2]],
    r: usize,
    /// The photo's pyramid, for [`Interpolation::Area`].
    pyramid: Option<&'a area::Pyramid>,
}

impl<S: Channel> Row<'_, S> {
    /// Fills `out` (one output row); `C` is the channel count, or 0 for "not known at compile
    /// time" (any count, slower).
    fn remap<const C: usize>(&self, out: &mut [S], scratch: &mut [f32]) {
        let (acc, _) = scratch.split_at_mut(scratch.len() / 2);
        let sampler = self.sampler;
        // A constant where `C` is known, so that every copy and loop below unrolls.
        let channels = if C > 0 { C } else { sampler.channels };
        let fill = &self.fill[..channels];
        let size = (sampler.width, sampler.height);
        match self.interpolation {
            Interpolation::Nearest => self.each_pixel::<C>(out, |dst, x, y| {
                if x.is_nan() {
                    dst.copy_from_slice(fill);
                } else {
                    dst.copy_from_slice(&sampler.nearest(x, y)[..channels]);
                }
            }),
            Interpolation::Bilinear => self.each_pixel::<C>(out, |dst, x, y| {
                if x.is_nan() {
                    dst.copy_from_slice(fill);
                    return;
                }
                let inside = C > 0
                    && (S::bilinear_fixed::<C>(sampler.data, size, x, y, dst)
                        || sampler.bilinear_inside::<C>(x, y, dst));
                if !inside {
                    sampler.bilinear(x, y, acc);
                    sampler.store(acc, dst);
                }
            }),
            Interpolation::Bicubic => self.each_pixel::<C>(out, |dst, x, y| {
                if x.is_nan() {
                    dst.copy_from_slice(fill);
                } else {
                    sampler.bicubic(x, y, acc);
                    sampler.store(acc, dst);
                }
            }),
            Interpolation::Area => {
                // Bilinear everywhere first (with its fast paths), then the pixels whose
                // footprint is wider than a pixel are filtered over it instead.
                let bilinear = Row {
                    interpolation: Interpolation::Bilinear,
                    ..*self
                };
                bilinear.remap::<C>(out, scratch);
                let (acc, tap) = scratch.split_at_mut(scratch.len() / 2);
                let pyramid = self.pyramid.expect("built for Area");
                if !pyramid.may_shrink(self.r) {
                    return;
                }
                let width = self.coords.len();
                let height = self.map.len() / width;
                for (c, dst) in out.chunks_exact_mut(channels).enumerate() {
                    let footprint =
                        area::Footprint::shrinking_at(self.map, width, height, self.r, c);
                    if let Some(footprint) = footprint {
                        let [x, y] = self.coords[c];
                        pyramid.sample(sampler, &footprint, (x, y), acc, tap);
                        sampler.store(acc, dst);
                    }
                }
            }
        }
    }

    /// Calls `pixel(dst, x, y)` for every output pixel of the row, except those the channel
    /// type's SIMD path ([`Channel::remap_row_simd`]) samples itself.
    #[inline(always)]
    fn each_pixel<const C: usize>(&self, out: &mut [S], mut pixel: impl FnMut(&mut [S], f32, f32)) {
        let sampler = self.sampler;
        let coords = self.coords;
        if C > 0
            && S::remap_row_simd::<C, _>(
                self.interpolation,
                sampler.data,
                (sampler.width, sampler.height),
                coords,
                out,
                |i, dst| pixel(dst, coords[i][0], coords[i][1]),
            )
        {
            return;
        }
        let channels = if C > 0 { C } else { sampler.channels };
        for (dst, &[x, y]) in out.chunks_exact_mut(channels).zip(coords) {
            pixel(dst, x, y);
        }
    }
}

/// Reads a source image's channels at real positions.
struct Sampler<'a, S> {
    data: &'a [S],
    width: usize,
    height: usize,
    channels: usize,
    max: f32,
    integer: bool,
}

impl<'a> Sampler<'a, u8> {
    /// The sampler of an 8-bit photo.
    fn of_8_bit<P: Pixel<Subpixel = u8>>(photo: &'a Image<P>) -> Self {
        Sampler {
            data: photo.as_raw(),
            width: photo.width() as usize,
            height: photo.height() as usize,
            channels: P::CHANNEL_COUNT as usize,
            max: 255.0,
            integer: true,
        }
    }
}

impl<S: Primitive> Sampler<'_, S> {
    #[inline(always)]
    fn at(&self, x: isize, y: isize) -> &[S] {
        let x = x.clamp(0, self.width as isize - 1) as usize;
        let y = y.clamp(0, self.height as isize - 1) as usize;
        let i = (y * self.width + x) * self.channels;
        &self.data[i..i + self.channels]
    }

    /// The pixel nearest to `(x, y)`.
    #[inline(always)]
    fn nearest(&self, x: f32, y: f32) -> &[S] {
        // Map positions are >= -0.5, so truncation is the floor (see `bilinear_inside`);
        // `as` saturates anything else into `at`'s clamping.
        self.at((x + 0.5) as isize, (y + 0.5) as isize)
    }

    fn bilinear(&self, x: f32, y: f32, acc: &mut [f32]) {
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as isize, y0 as isize);
        acc.fill(0.0);
        for (dy, wy) in [(0, 1.0 - fy), (1, fy)] {
            for (dx, wx) in [(0, 1.0 - fx), (1, fx)] {
                let w = wx * wy;
                if w == 0.0 {
                    continue;
                }
                for (a, v) in acc.iter_mut().zip(self.at(x0 + dx, y0 + dy)) {
                    *a += w * v.to_f32().unwrap_or(0.0);
                }
            }
        }
    }

    /// Bilinear sampling with `C` channels where all four taps lie on the image (the common
    /// case, without clamping each tap); the same arithmetic as [`Sampler::bilinear`] followed
    /// by [`Sampler::store`]. Returns `false`, writing nothing, at the image's edge.
    #[inline(always)]
    fn bilinear_inside<const C: usize>(&self, x: f32, y: f32, dst: &mut [S]) -> bool {
        if x < 0.0 || y < 0.0 {
            return false;
        }
        // For positions >= 0 truncation is the floor (and a single instruction, where
        // `floor` is a library call on baseline x86-64).
        let (xi, yi) = (x as usize, y as usize);
        if xi + 1 >= self.width || yi + 1 >= self.height {
            return false;
        }
        let (fx, fy) = (x - xi as f32, y - yi as f32);
        let (w00, w01) = ((1.0 - fx) * (1.0 - fy), fx * (1.0 - fy));
        let (w10, w11) = ((1.0 - fx) * fy, fx * fy);
        let stride = self.width * C;
        let i = yi * stride + xi * C;
        let (t, b) = (
            &self.data[i..i + 2 * C],
            &self.data[i + stride..i + stride + 2 * C],
        );
        let v = |s: S| s.to_f32().unwrap_or(0.0);
        for k in 0..C {
            let a = w00 * v(t[k]) + w01 * v(t[k + C]) + w10 * v(b[k]) + w11 * v(b[k + C]);
            dst[k] = self.store_one(a);
        }
        true
    }

    fn bicubic(&self, x: f32, y: f32, acc: &mut [f32]) {
        let (x0, y0) = (x.floor(), y.floor());
        let wx = catmull_rom(x - x0);
        let wy = catmull_rom(y - y0);
        let (x0, y0) = (x0 as isize, y0 as isize);
        acc.fill(0.0);
        for (j, wy) in wy.iter().enumerate() {
            for (i, wx) in wx.iter().enumerate() {
                let w = wx * wy;
                let px = self.at(x0 + i as isize - 1, y0 + j as isize - 1);
                for (a, v) in acc.iter_mut().zip(px) {
                    *a += w * v.to_f32().unwrap_or(0.0);
                }
            }
        }
    }

    fn store(&self, acc: &[f32], dst: &mut [S]) {
        for (d, &a) in dst.iter_mut().zip(acc) {
            *d = self.store_one(a);
        }
    }

    /// One channel value: rounded and clamped to the range for integer channels.
    #[inline(always)]
    fn store_one(&self, a: f32) -> S {
        if self.integer {
            // Clamped to >= 0 first, so truncation is the floor (see `bilinear_inside`).
            let v = (a + 0.5).clamp(0.0, self.max) as u32;
            <S as NumCast>::from(v).unwrap_or_else(S::zero)
        } else {
            <S as NumCast>::from(a).unwrap_or_else(S::zero)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma, Rgba, RgbaImage};
    use nalgebra::Point2;

    /// A 4x3 gray image with value 10 * x + 100 * y.
    fn ramp() -> GrayImage {
        GrayImage::from_fn(4, 3, |x, y| Luma([(10 * x + 100 * y) as u8]))
    }

    fn one_pixel_map(x: f32, y: f32) -> Map {
        Map::from_fn(1, 1, 4, 3, |_, _| Some(Point2::new(x, y)))
    }

    fn sample(interpolation: Interpolation, x: f32, y: f32) -> u8 {
        let options = RemapOptions {
            interpolation,
            fill: Luma([7]),
        };
        remap(&ramp(), &one_pixel_map(x, y), &options)
            .unwrap()
            .get_pixel(0, 0)
            .0[0]
    }

    #[test]
    fn hand_computed_samples() {
        // Nearest: the pixel whose centre is closest.
        assert_eq!(sample(Interpolation::Nearest, 1.4, 0.6), 110);
        assert_eq!(sample(Interpolation::Nearest, 1.6, 0.4), 20);
        // Bilinear on a linear ramp is exact: 10 * 1.25 + 100 * 0.5 = 62.5 -> 63.
        assert_eq!(sample(Interpolation::Bilinear, 1.25, 0.5), 63);
        assert_eq!(sample(Interpolation::Bilinear, 2.0, 1.0), 120);
        // Bicubic (Catmull-Rom) reproduces a linear ramp away from the border, and pixels exactly.
        assert_eq!(sample(Interpolation::Bicubic, 1.5, 1.0), 115);
        assert_eq!(sample(Interpolation::Bicubic, 2.0, 1.0), 120);
        // At the border the outermost pixel is repeated.
        assert_eq!(sample(Interpolation::Bilinear, -0.5, 0.0), 0);
        assert_eq!(sample(Interpolation::Bilinear, 3.5, 2.5), 230);
    }

    #[test]
    fn eight_bit_fixed_point_bilinear_is_within_one_level_of_exact() {
        // A noisy 3-channel image, sampled at positions that are not on the 1/256 grid.
        let src = image::RgbImage::from_fn(37, 23, |x, y| {
            let v = |k: u32| ((x * 97 + y * 57 + k * 31).wrapping_mul(2_654_435_761) >> 24) as u8;
            image::Rgb([v(0), v(1), v(2)])
        });
        let position = |c: u32, r: u32| {
            let t = (c * 23 + r) as f64 * 0.618_034;
            Point2::new((t * 7.3 % 36.0) as f32, (t * 3.1 % 22.0) as f32)
        };
        let map = Map::from_fn(40, 30, 37, 23, |c, r| Some(position(c, r)));
        let options = RemapOptions {
            interpolation: Interpolation::Bilinear,
            fill: image::Rgb([0, 0, 0]),
        };
        let out = remap(&src, &map, &options).unwrap();
        let mut worst = 0.0f64;
        for (c, r, px) in out.enumerate_pixels() {
            let p = position(c, r);
            let (x, y) = (p.x as f64, p.y as f64);
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let at = |dx: u32, dy: u32, k: usize| {
                let xx = (x0 as u32 + dx).min(36);
                let yy = (y0 as u32 + dy).min(22);
                <f64 as From<u8>>::from(src.get_pixel(xx, yy)[k])
            };
            for k in 0..3 {
                let exact = (1.0 - fy) * ((1.0 - fx) * at(0, 0, k) + fx * at(1, 0, k))
                    + fy * ((1.0 - fx) * at(0, 1, k) + fx * at(1, 1, k));
                worst = worst.max((<f64 as From<u8>>::from(px[k]) - exact).abs());
            }
        }
        assert!(worst <= 1.0, "{worst}");
    }

    #[test]
    fn bicubic_overshoot_is_clamped() {
        // A step from 0 to 255: Catmull-Rom overshoots, the output must stay in range.
        let src = GrayImage::from_fn(4, 1, |x, _| Luma([if x < 2 { 0 } else { 255 }]));
        let map = Map::from_fn(8, 1, 4, 1, |c, _| Some(Point2::new(c as f32 * 0.4, 0.0)));
        let out = remap(
            &src,
            &map,
            &RemapOptions {
                interpolation: Interpolation::Bicubic,
                fill: Luma([0]),
            },
        )
        .unwrap();
        let values: Vec<u8> = out.pixels().map(|p| p.0[0]).collect();
        assert_eq!(values.first(), Some(&0));
        assert_eq!(values.last(), Some(&255));
        assert!(values.windows(2).all(|w| w[0] <= w[1]), "{values:?}");
    }

    #[test]
    fn uncovered_pixels_get_the_fill_and_all_channels_are_sampled() {
        let src = RgbaImage::from_fn(2, 2, |x, y| {
            Rgba([(x * 200) as u8, (y * 200) as u8, 50, 255])
        });
        let map = Map::from_fn(2, 1, 2, 2, |c, _| (c == 1).then(|| Point2::new(0.5, 0.5)));
        let fill = Rgba([1, 2, 3, 0]);
        let out = remap(
            &src,
            &map,
            &RemapOptions {
                interpolation: Interpolation::Bilinear,
                fill,
            },
        )
        .unwrap();
        assert_eq!(*out.get_pixel(0, 0), fill);
        assert_eq!(*out.get_pixel(1, 0), Rgba([100, 100, 50, 255]));
    }

    #[test]
    fn positions_off_the_photo_show_the_fill() {
        let map = Map::from_fn(3, 1, 4, 3, |c, _| match c {
            0 => Some(Point2::new(f32::INFINITY, 1.0)),
            1 => Some(Point2::new(4.0, 1.0)),
            _ => Some(Point2::new(f32::NAN, 0.0)),
        });
        for interpolation in [
            Interpolation::Nearest,
            Interpolation::Bilinear,
            Interpolation::Bicubic,
        ] {
            let out = remap(
                &ramp(),
                &map,
                &RemapOptions {
                    interpolation,
                    fill: Luma([7]),
                },
            )
            .unwrap();
            assert!(out.pixels().all(|p| p.0[0] == 7));
        }
    }

    #[test]
    fn sixteen_bit_keeps_its_precision() {
        let src: Image<Luma<u16>> =
            ImageBuffer::from_fn(2, 1, |x, _| Luma([if x == 0 { 1000 } else { 1003 }]));
        let map = Map::from_fn(1, 1, 2, 1, |_, _| Some(Point2::new(1.0 / 3.0, 0.0)));
        let out = remap(
            &src,
            &map,
            &RemapOptions {
                interpolation: Interpolation::Bilinear,
                fill: Luma([0]),
            },
        )
        .unwrap();
        assert_eq!(out.get_pixel(0, 0).0[0], 1001);
    }

    #[test]
    fn floating_point_channels_are_not_rounded() {
        let src: Image<Luma<f32>> =
            ImageBuffer::from_fn(2, 1, |x, _| Luma([if x == 0 { 0.25 } else { 2.0 }]));
        let map = Map::from_fn(1, 1, 2, 1, |_, _| Some(Point2::new(0.5, 0.0)));
        let out = remap(
            &src,
            &map,
            &RemapOptions {
                interpolation: Interpolation::Bilinear,
                fill: Luma([0.0]),
            },
        )
        .unwrap();
        assert_eq!(out.get_pixel(0, 0).0[0], 1.125);
    }

    #[test]
    fn size_mismatches_are_errors() {
        let map = one_pixel_map(0.0, 0.0);
        let src = GrayImage::new(5, 3);
        let e = remap(
            &src,
            &map,
            &RemapOptions {
                interpolation: Interpolation::Nearest,
                fill: Luma([0]),
            },
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e, "the photo is 5x3 but the map was built for 4x3");
        let mut out = GrayImage::new(2, 2);
        let e = remap_into(
            &ramp(),
            &map,
            &RemapOptions {
                interpolation: Interpolation::Nearest,
                fill: Luma([0]),
            },
            &mut out,
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e, "the output image is 2x2 but the map is 1x1");
    }
}
