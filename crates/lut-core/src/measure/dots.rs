//! Finding the sheet's dots in a photo: dark, compact, isolated spots on bright paper, each
//! located to a fraction of a pixel by the centroid of its ink.
//!
//! The paper's brightness varies over the photo (vignetting, uneven light), so the ink of a
//! pixel is measured against the local white: the brightest paper nearby, the maximum over
//! blocks larger than any dot. Pixels whose white is too dark (outside the lens' image circle)
//! are not looked at.

use super::MeasureFailure;
use image::{ImageBuffer, Luma};

/// A photo in linear or gamma-encoded light, 0 black to 1 white.
pub type Photo = ImageBuffer<Luma<f32>, Vec<f32>>;

/// A dark spot found in the photo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Blob {
    /// The centroid of its ink, pixels.
    pub centre: (f64, f64),
    /// The radius of the disc of the same area as its thresholded pixels, pixels.
    pub radius_px: f64,
    /// Its ink summed over its pixels and skirt, pixels.
    pub mass: f64,
}

/// Ink at least this dark (a fraction of the local white) belongs to a spot.
pub(crate) const INK_THRESHOLD: f32 = 0.4;
/// Spots of at least this ink count towards [`Dots::darkest_ink`].
const FAINT_INK: f32 = 0.1;
/// Local white below this fraction of the photo's white is outside the picture.
const VALID_WHITE: f32 = 0.25;
/// The photo's white (its 99th percentile of local white) must reach this.
pub(crate) const MIN_WHITE: f32 = 0.08;
/// The most a dot's outline may be elongated (the square root of its moments' ratio): a
/// round dot seen at the rim of a fisheye photo is squeezed by up to about 2.5.
const MAX_ELONGATION: f64 = 4.0;
/// A filled ellipse fills exactly the ellipse of its moments; a line segment, a letter or a
/// cluster of spots does not.
const FILL_RANGE: (f64, f64) = (0.75, 1.25);
/// The smallest spot taken for a dot, pixels of area.
const MIN_AREA_PX: usize = 5;
/// Spots of less ink than this fraction of the median spot's are not dots.
const MIN_RELATIVE_MASS: f64 = 0.35;
/// Pixels round a spot whose ink counts towards its centroid (the blurred skirt).
const SKIRT_PX: usize = 2;

/// The ink map and the dots of a photo.
pub(crate) struct Dots {
    pub blobs: Vec<Blob>,
    /// Where the photo's local white is paper's (inside the lens' image circle and up to a
    /// block or two past its edge, where the white of the paper nearby reaches), row-major.
    pub valid: Vec<bool>,
    /// Where the photo shows the paper itself: [`Dots::valid`] less the black round the
    /// picture that the local white reaches into (ink joined to a pixel outside it), row-major.
    pub paper: Vec<bool>,
    pub width: usize,
    pub height: usize,
    /// The darkest ink (3 x 3 mean) of any spot on the paper, dot or not, touching neither the
    /// frame nor the black round the picture: how far anything stands out from the paper.
    pub darkest_ink: f64,
}

impl Dots {
    /// Whether the pixel nearest `p` shows paper.
    pub fn is_valid(&self, p: (f64, f64)) -> bool {
        let (x, y) = (p.0.round(), p.1.round());
        x >= 0.0
            && y >= 0.0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.valid[y as usize * self.width + x as usize]
    }

    /// Whether a dot of `radius` pixels centred at `p` would lie whole on the paper, with the
    /// two pixels round it that the search reaches (the 3 x 3 smoothing and the neighbours
    /// [`components`] looks at): none of it on the frame's edge, outside the picture or in
    /// the black round it, where no dot can be found.
    pub fn on_paper(&self, p: (f64, f64), radius: f64) -> bool {
        let reach = radius + 2.0;
        let (x0, y0) = ((p.0 - reach).floor(), (p.1 - reach).floor());
        let (x1, y1) = ((p.0 + reach).ceil(), (p.1 + reach).ceil());
        if !(x0 >= 1.0
            && y0 >= 1.0
            && x1 + 1.0 < self.width as f64
            && y1 + 1.0 < self.height as f64)
        {
            return false;
        }
        (y0 as usize..=y1 as usize).all(|y| {
            (x0 as usize..=x1 as usize).all(|x| {
                let d = (x as f64 - p.0).hypot(y as f64 - p.1);
                d > reach || self.paper[y * self.width + x]
            })
        })
    }
}

/// Finds the dots of `photo`.
pub(crate) fn find(photo: &Photo) -> Result<Dots, MeasureFailure> {
    let (width, height) = (photo.width() as usize, photo.height() as usize);
    let values = photo.as_raw();
    let block = (width.max(height) / 80).max(8);
    let white = local_white(values, width, height, block);
    let mut sorted: Vec<f32> = white.iter().copied().filter(|w| w.is_finite()).collect();
    sorted.sort_by(f32::total_cmp);
    let photo_white = sorted
        .get(sorted.len().saturating_sub(1 + sorted.len() / 100))
        .copied()
        .unwrap_or(0.0);
    if photo_white < MIN_WHITE {
        return Err(MeasureFailure::TooDark {
            white: f64::from(photo_white),
            needed: f64::from(MIN_WHITE),
        });
    }
    let valid: Vec<bool> = white
        .iter()
        .map(|&w| w >= VALID_WHITE * photo_white)
        .collect();
    let ink: Vec<f32> = values
        .iter()
        .zip(&white)
        .zip(&valid)
        .map(|((&v, &w), &ok)| {
            if ok {
                (1.0 - v / w).clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect();
    let smooth = box3(&ink, width, height);
    let mask: Vec<bool> = smooth.iter().map(|&i| i >= INK_THRESHOLD).collect();
    // Spots of faint ink too, that touch neither the frame nor the black round the picture.
    let faint: Vec<bool> = smooth.iter().map(|&i| i >= FAINT_INK).collect();
    // The largest dot: the theta = 0 column's, on a lens of a focal length as long as the
    // photo is wide, with room to spare.
    let max_area = (width.max(height) / 16).pow(2).max(64);
    let darkest_ink = components(&faint, &valid, width, height, max_area)
        .iter()
        .flatten()
        .map(|&i| f64::from(smooth[i]))
        .fold(0.0, f64::max);
    let mut blobs: Vec<Blob> = components(&mask, &valid, width, height, max_area)
        .into_iter()
        .filter_map(|pixels| blob(&pixels, &ink, &mask, width, height))
        .collect();
    // The sheet's dots have about the same size everywhere in the photo (their angular size is
    // the same); spots of much less ink are specks and bits of line.
    let mut masses: Vec<f64> = blobs.iter().map(|b| b.mass).collect();
    masses.sort_by(f64::total_cmp);
    if let Some(&median) = masses.get(masses.len() / 2) {
        blobs.retain(|b| b.mass >= MIN_RELATIVE_MASS * median);
    }
    let paper = paper(&mask, &valid, width, height);
    Ok(Dots {
        blobs,
        valid,
        paper,
        width,
        height,
        darkest_ink,
    })
}

/// The local white: the brightest pixel of each block (larger than any dot), the maximum over
/// the 3 x 3 blocks round each, interpolated bilinearly between block centres.
fn local_white(values: &[f32], width: usize, height: usize, block: usize) -> Vec<f32> {
    let (bw, bh) = (width.div_ceil(block), height.div_ceil(block));
    let mut maxima = vec![0.0f32; bw * bh];
    for y in 0..height {
        for x in 0..width {
            let m = &mut maxima[(y / block) * bw + x / block];
            *m = m.max(values[y * width + x]);
        }
    }
    let mut spread = vec![0.0f32; bw * bh];
    for by in 0..bh {
        for bx in 0..bw {
            let mut m = 0.0f32;
            for ny in by.saturating_sub(1)..(by + 2).min(bh) {
                for nx in bx.saturating_sub(1)..(bx + 2).min(bw) {
                    m = m.max(maxima[ny * bw + nx]);
                }
            }
            spread[by * bw + bx] = m;
        }
    }
    // The minimum of the bilinear blend and the block's own 3 x 3 maximum keeps the white from
    // reaching past the picture's edge into the black around it.
    let mut white = vec![0.0f32; width * height];
    let b = block as f32;
    for y in 0..height {
        let fy = ((y as f32 + 0.5) / b - 0.5).clamp(0.0, (bh - 1) as f32);
        let (y0, ty) = (fy.floor() as usize, fy.fract());
        let y1 = (y0 + 1).min(bh - 1);
        for x in 0..width {
            let fx = ((x as f32 + 0.5) / b - 0.5).clamp(0.0, (bw - 1) as f32);
            let (x0, tx) = (fx.floor() as usize, fx.fract());
            let x1 = (x0 + 1).min(bw - 1);
            let s = |yy: usize, xx: usize| spread[yy * bw + xx];
            let top = s(y0, x0) * (1.0 - tx) + s(y0, x1) * tx;
            let bottom = s(y1, x0) * (1.0 - tx) + s(y1, x1) * tx;
            let blend = top * (1.0 - ty) + bottom * ty;
            white[y * width + x] = blend.min(spread[(y / block) * bw + x / block]);
        }
    }
    white
}

/// Where the photo shows paper: the valid pixels not joined (8-connected, through ink of
/// `mask`) to an invalid one. The local white reaches a block or so past the picture's edge,
/// and the black there reads as ink; so does a dot cut by the edge.
fn paper(mask: &[bool], valid: &[bool], width: usize, height: usize) -> Vec<bool> {
    let mut paper = valid.to_vec();
    let neighbours = |i: usize| {
        let (x, y) = (i % width, i / width);
        (y.saturating_sub(1)..(y + 2).min(height))
            .flat_map(move |ny| (x.saturating_sub(1)..(x + 2).min(width)).map(move |nx| (ny, nx)))
            .map(move |(ny, nx)| ny * width + nx)
    };
    // The ink next to an invalid pixel, then the ink joined to it.
    let mut stack: Vec<usize> = (0..mask.len())
        .filter(|&i| valid[i] && mask[i] && neighbours(i).any(|j| !valid[j]))
        .collect();
    for &i in &stack {
        paper[i] = false;
    }
    while let Some(i) = stack.pop() {
        for j in neighbours(i) {
            if paper[j] && mask[j] {
                paper[j] = false;
                stack.push(j);
            }
        }
    }
    paper
}

/// A 3 x 3 box filter (edges clamped), to keep single noisy pixels out of the mask.
fn box3(values: &[f32], width: usize, height: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; values.len()];
    for y in 0..height {
        for x in 0..width {
            let mut sum = 0.0;
            let mut n = 0.0;
            for ny in y.saturating_sub(1)..(y + 2).min(height) {
                for nx in x.saturating_sub(1)..(x + 2).min(width) {
                    sum += values[ny * width + nx];
                    n += 1.0;
                }
            }
            out[y * width + x] = sum / n;
        }
    }
    out
}

/// The 8-connected components of `mask` that touch no pixel outside the picture and have at
/// most `max_area` pixels (no dot is larger; the black round a fisheye's picture is), as
/// lists of pixel indices.
fn components(
    mask: &[bool],
    valid: &[bool],
    width: usize,
    height: usize,
    max_area: usize,
) -> Vec<Vec<usize>> {
    let mut seen = vec![false; mask.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len() {
        if !mask[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut pixels = Vec::new();
        let mut inside = true;
        while let Some(i) = stack.pop() {
            // A component too large to be a dot is still walked (to mark it seen), not kept.
            if pixels.len() < max_area {
                pixels.push(i);
            } else {
                inside = false;
            }
            let (x, y) = (i % width, i / width);
            if x == 0 || y == 0 || x + 1 == width || y + 1 == height {
                inside = false;
            }
            for ny in y.saturating_sub(1)..(y + 2).min(height) {
                for nx in x.saturating_sub(1)..(x + 2).min(width) {
                    let j = ny * width + nx;
                    if !valid[j] {
                        inside = false;
                    }
                    if mask[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        if inside {
            out.push(pixels);
        }
    }
    out
}

/// The spot of a component, if it is shaped like a dot: its ink's centroid over the component
/// and a skirt of [`SKIRT_PX`] round it (pixels of other spots excluded).
fn blob(pixels: &[usize], ink: &[f32], mask: &[bool], width: usize, height: usize) -> Option<Blob> {
    if pixels.len() < MIN_AREA_PX {
        return None;
    }
    let n = pixels.len() as f64;
    let (mut mx, mut my) = (0.0, 0.0);
    for &i in pixels {
        mx += (i % width) as f64;
        my += (i / width) as f64;
    }
    let (mx, my) = (mx / n, my / n);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for &i in pixels {
        let (dx, dy) = ((i % width) as f64 - mx, (i / width) as f64 - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    // A pixel is a unit square: its own moment is 1/12 each way.
    let (sxx, syy, sxy) = (sxx / n + 1.0 / 12.0, syy / n + 1.0 / 12.0, sxy / n);
    let mean = (sxx + syy) / 2.0;
    let spread = (((sxx - syy) / 2.0).powi(2) + sxy * sxy).sqrt();
    let (l1, l2) = (mean + spread, mean - spread);
    if l2 <= 0.0 || (l1 / l2).sqrt() > MAX_ELONGATION {
        return None;
    }
    let fill = n / (4.0 * std::f64::consts::PI * (l1 * l2).sqrt());
    if !(FILL_RANGE.0..=FILL_RANGE.1).contains(&fill) {
        return None;
    }

    // The skirt: the component's bounding box grown by the skirt, pixels within the skirt's
    // distance (chessboard) of the component and not in another spot.
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for &i in pixels {
        let (x, y) = (i % width, i / width);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    let (bx0, by0) = (x0.saturating_sub(SKIRT_PX), y0.saturating_sub(SKIRT_PX));
    let (bx1, by1) = (
        (x1 + SKIRT_PX).min(width - 1),
        (y1 + SKIRT_PX).min(height - 1),
    );
    let bw = bx1 - bx0 + 1;
    let mut near = vec![false; bw * (by1 - by0 + 1)];
    for &i in pixels {
        let (x, y) = (i % width, i / width);
        for ny in y.saturating_sub(SKIRT_PX).max(by0)..=(y + SKIRT_PX).min(by1) {
            for nx in x.saturating_sub(SKIRT_PX).max(bx0)..=(x + SKIRT_PX).min(bx1) {
                near[(ny - by0) * bw + nx - bx0] = true;
            }
        }
    }
    let own: std::collections::HashSet<usize> = pixels.iter().copied().collect();
    let (mut sum, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for y in by0..=by1 {
        for x in bx0..=bx1 {
            let i = y * width + x;
            if !near[(y - by0) * bw + x - bx0] || (mask[i] && !own.contains(&i)) {
                continue;
            }
            let w = f64::from(ink[i]);
            sum += w;
            sx += w * x as f64;
            sy += w * y as f64;
        }
    }
    (sum > 0.0).then(|| Blob {
        centre: (sx / sum, sy / sum),
        radius_px: (n / std::f64::consts::PI).sqrt(),
        mass: sum,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A photo of paper inside a circle of `rim` pixels round (150, 150) in a 300 x 300
    /// frame, black outside it, with a dot of radius 4 at `dot`.
    fn photo(rim: f64, dot: (f64, f64)) -> Photo {
        Photo::from_fn(300, 300, |x, y| {
            let (x, y) = (f64::from(x), f64::from(y));
            let paper = (x - 150.0).hypot(y - 150.0) < rim;
            let ink = (x - dot.0).hypot(y - dot.1) < 4.0;
            Luma([if paper && !ink { 0.9 } else { 0.0 }])
        })
    }

    #[test]
    fn the_paper_ends_at_the_picture_not_where_its_white_reaches() {
        let dots = find(&photo(120.0, (150.0, 60.0))).unwrap();
        assert_eq!(dots.blobs.len(), 1);
        // The local white reaches past the rim, so the black there is valid but no paper.
        let past = (150.0 + 125.0, 150.0);
        assert!(dots.is_valid(past));
        assert!(!dots.on_paper(past, 0.0));
        assert!(dots.on_paper((150.0, 150.0), 4.0));
        // A dot of radius 4 is on the paper 7 px inside the rim (its reach is 6 px), not 5.
        assert!(dots.on_paper((150.0 + 113.0, 150.0), 4.0));
        assert!(!dots.on_paper((150.0 + 115.0, 150.0), 4.0));
        // Nor past the frame's edge.
        let dots = find(&photo(400.0, (150.0, 60.0))).unwrap();
        assert!(dots.on_paper((7.0, 150.0), 4.0));
        assert!(!dots.on_paper((6.0, 150.0), 4.0));
        // A dot the rim cuts joins the black: neither found nor on the paper.
        let dots = find(&photo(120.0, (150.0 + 119.0, 150.0))).unwrap();
        assert!(dots.blobs.is_empty());
        assert!(!dots.on_paper((150.0 + 119.0, 150.0), 4.0));
    }
}
