//! The demo data shipped inside the page, so it shows a correction the moment it opens.

/// The Samyang 12 mm street photo (722x482 JPEG, by the mrcal project; see
/// `assets/samyang-12mm/NOTICE`).
pub const STREET_PHOTO: &[u8] = include_bytes!("../../../assets/samyang-12mm/street.jpg");

/// The samples of the Samyang 12 mm lens for [`STREET_PHOTO`].
pub const STREET_SAMPLES: &str = include_str!("../../../assets/samyang-12mm/samples.csv");

/// The report's 250 hand-read samples of the Nikon FC-E8 (400x400 image).
pub const FC_E8_SAMPLES: &str = include_str!("../../../assets/fc-e8-samples.csv");

/// The FC-E8's half field of view (183 degrees), as `lut build --max-phi 91.5` is given it.
pub const FC_E8_MAX_PHI_DEG: f64 = 91.5;

/// A test pattern to correct when there is no photo from the lens: a checkerboard of
/// `cell` pixels with a grey frame line every fourth cell.
pub fn test_pattern(width: u32, height: u32, cell: u32) -> image::RgbImage {
    image::RgbImage::from_fn(width, height, |x, y| {
        let (cx, cy) = (x / cell, y / cell);
        if x % (4 * cell) == 0 || y % (4 * cell) == 0 {
            image::Rgb([230, 120, 40])
        } else if (cx + cy) % 2 == 0 {
            image::Rgb([235, 235, 235])
        } else {
            image::Rgb([40, 60, 90])
        }
    })
}
