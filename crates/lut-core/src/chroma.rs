//! Maps for the colour planes of video frames. A 4:2:0 frame (what H.264, HEVC, VP9 and AV1
//! carry) holds its brightness at every pixel and its two colour planes at one sample per 2x2
//! pixels; correcting it means remapping each plane at its own resolution, the brightness with
//! the view's [`Map`] and the colour planes with [`Map::chroma`].

use crate::map::Map;
use crate::parallel::for_each_row;

/// Where a 4:2:0 frame's colour samples sit among its pixels (ffprobe's `chroma_location`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChromaSiting {
    /// On the left pixel's column, between two rows: the default of MPEG-2, H.264 and HEVC
    /// (`left`, and what an unmarked clip is taken to have).
    #[default]
    Left,
    /// In the middle of its 2x2 pixels: JPEG and MPEG-1 (`center`).
    Center,
    /// On its top-left pixel (`topleft`).
    TopLeft,
}

impl ChromaSiting {
    /// The position of colour sample (0, 0) in pixel coordinates (pixel centres are integers).
    fn offset(self) -> (f32, f32) {
        match self {
            ChromaSiting::Left => (0.0, 0.5),
            ChromaSiting::Center => (0.5, 0.5),
            ChromaSiting::TopLeft => (0.0, 0.0),
        }
    }
}

/// The size of the colour planes of a `width x height` 4:2:0 frame.
pub fn chroma_size(width: u32, height: u32) -> (u32, u32) {
    (width.div_ceil(2), height.div_ceil(2))
}

impl Map {
    /// The map of the colour planes of 4:2:0 frames, from this map of their pixels: for each
    /// colour sample of the output, where to sample the colour planes of the photo. A sample
    /// takes the map's position at its own place (the mean of the one, two or four pixels it
    /// sits between, as `siting` says), converted to the colour planes' coordinates; it shows
    /// nothing only where all of those pixels show nothing.
    pub fn chroma(&self, siting: ChromaSiting) -> Map {
        let (width, height) = self.size();
        let (source_width, source_height) = self.source_size();
        let size = chroma_size(width, height);
        let source = chroma_size(source_width, source_height);
        let (ox, oy) = siting.offset();
        let positions = self.positions();
        // A colour sample between two columns (or rows) reads both; the last one of an odd
        // frame has only one.
        let pair = |k: u32, offset: f32, len: u32| {
            let first = 2 * k;
            let second = if offset > 0.0 {
                (first + 1).min(len - 1)
            } else {
                first
            };
            [first as usize, second as usize]
        };
        // Positions on the photo lie in [-0.5, n - 0.5]; in the colour plane they may pass its
        // edge by a quarter of a sample, which is still that edge sample.
        let limit = |v: f32, n: u32| v.clamp(-0.5, n as f32 - 0.5);
        let mut coords = vec![[f32::NAN; 2]; size.0 as usize * size.1 as usize];
        for_each_row(
            &mut coords,
            size.0 as usize,
            || (),
            |(), j, row| {
                let rows = pair(j as u32, oy, height);
                for (i, out) in row.iter_mut().enumerate() {
                    let columns = pair(i as u32, ox, width);
                    let (mut x, mut y, mut n) = (0f32, 0f32, 0f32);
                    for r in rows {
                        for c in columns {
                            let [px, py] = positions[r * width as usize + c];
                            if !px.is_nan() {
                                x += px;
                                y += py;
                                n += 1.0;
                            }
                        }
                    }
                    if n > 0.0 {
                        *out = [
                            limit((x / n - ox) / 2.0, source.0),
                            limit((y / n - oy) / 2.0, source.1),
                        ];
                    }
                }
            },
        );
        Map::from_positions(size, source, coords)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    /// A map that moves the picture by (dx, dy) pixels and scales it by s.
    fn affine(size: (u32, u32), source: (u32, u32), s: f32, dx: f32, dy: f32) -> Map {
        Map::from_fn(size.0, size.1, source.0, source.1, |c, r| {
            Some(Point2::new(s * c as f32 + dx, s * r as f32 + dy))
        })
    }

    #[test]
    fn a_colour_sample_reads_the_colour_plane_where_its_pixels_read_the_photo() {
        // Output colour sample (i, j) sits at pixel (2i + ox, 2j + oy); the map sends that to
        // s (2i + ox) + dx on the photo, which is colour sample (s (2i + ox) + dx - ox) / 2.
        let (s, dx, dy) = (0.75, 10.25, 6.5);
        for siting in [
            ChromaSiting::Left,
            ChromaSiting::Center,
            ChromaSiting::TopLeft,
        ] {
            let (ox, oy) = siting.offset();
            let chroma = affine((40, 30), (80, 60), s, dx, dy).chroma(siting);
            assert_eq!(chroma.size(), (20, 15));
            assert_eq!(chroma.source_size(), (40, 30));
            for (i, j) in [(0, 0), (7, 3), (19, 14)] {
                let p = chroma.get(i, j).unwrap();
                let x = (s * (2.0 * i as f32 + ox) + dx - ox) / 2.0;
                let y = (s * (2.0 * j as f32 + oy) + dy - oy) / 2.0;
                assert!(
                    (p.x - x).abs() < 1e-5 && (p.y - y).abs() < 1e-5,
                    "{siting:?} {p}"
                );
            }
        }
    }

    #[test]
    fn odd_frames_and_empty_pixels() {
        // 5x3 pixels have 3x2 colour samples; the last column and row have one pixel each.
        let map = Map::from_fn(5, 3, 5, 3, |c, r| {
            (c != 1).then(|| Point2::new(c as f32, r as f32))
        });
        let chroma = map.chroma(ChromaSiting::Center);
        assert_eq!((chroma.size(), chroma.source_size()), ((3, 2), (3, 2)));
        // Sample (0, 0) sits between columns 0 and 1; column 1 shows nothing, so it takes
        // column 0's position: pixel (0, 0.5) is colour (-0.25, 0).
        assert_eq!(chroma.get(0, 0), Some(Point2::new(-0.25, 0.0)));
        // The last column's sample reads only column 4: colour (1.75, 0) of a 3-wide plane.
        assert_eq!(chroma.get(2, 0), Some(Point2::new(1.75, 0.0)));
        // The last row's sample reads only row 2: colour y = (2 - 0.5) / 2.
        assert_eq!(chroma.get(2, 1), Some(Point2::new(1.75, 0.75)));
        // Where all its pixels show nothing, so does the colour sample; positions past the
        // colour plane's edge by a quarter sample (the photo's right edge, x = 3.5, is colour
        // x = 1.75 of a plane whose edge is at 1.5) are on its edge.
        let empty = Map::from_fn(4, 2, 4, 2, |c, _| (c >= 2).then(|| Point2::new(3.5, 0.0)));
        let chroma = empty.chroma(ChromaSiting::Left);
        assert_eq!(chroma.get(0, 0), None);
        assert_eq!(chroma.get(1, 0), Some(Point2::new(1.5, -0.25)));
    }
}
