//! Opening files in the page: photos, samples CSV and `.lut` tables, told apart by their
//! contents. Errors read like the CLI's: the file's name, then what is wrong with it.

use crate::error::PageError;
use lut_core::{Samples, Table};

/// The most pixels a photo opened in the page may have (a 24 MP photo, 96 MB as RGBA).
pub const MAX_PHOTO_PIXELS: u64 = 24_000_000;

/// What a file turned out to be.
pub enum Opened {
    /// A decoded photo.
    Photo(image::RgbImage),
    /// Samples, to build a table from.
    Samples(Samples),
    /// A built table (`.lut`).
    Table(Table),
}

/// Reads a file the user opened or dropped: a `.lut` table (by its signature or name), a
/// photo (PNG, JPEG, by its signature) or a samples CSV (anything else that is text).
pub fn open(name: &str, bytes: &[u8]) -> Result<Opened, PageError> {
    let in_file = |source| PageError::File {
        name: name.to_owned(),
        source,
    };
    let lower = name.to_ascii_lowercase();
    if bytes.starts_with(lut_core::MAGIC) || lower.ends_with(".lut") {
        return Table::from_bytes(bytes).map(Opened::Table).map_err(in_file);
    }
    if image::guess_format(bytes).is_ok() {
        return decode_photo(name, bytes).map(Opened::Photo);
    }
    let text = std::str::from_utf8(bytes).map_err(|_| PageError::Unknown {
        name: name.to_owned(),
    })?;
    Samples::parse(text).map(Opened::Samples).map_err(in_file)
}

/// Decodes a photo within lut-core's limits of size and memory (so a metadata bomb or a cut
/// JPEG is refused as in the CLI), refusing more than [`MAX_PHOTO_PIXELS`].
pub fn decode_photo(name: &str, bytes: &[u8]) -> Result<image::RgbImage, PageError> {
    match lut_core::photo::decode(bytes, MAX_PHOTO_PIXELS) {
        Ok(photo) => Ok(photo.to_rgb8()),
        Err(lut_core::Error::Photo(lut_core::photo::PhotoProblem::TooLarge {
            width,
            height,
            ..
        })) => Err(PageError::TooLarge {
            name: name.to_owned(),
            width,
            height,
            megapixels: MAX_PHOTO_PIXELS / 1_000_000,
        }),
        Err(source) => Err(PageError::File {
            name: name.to_owned(),
            source,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tells_the_kinds_apart() {
        assert!(
            matches!(open("street.jpg", crate::assets::STREET_PHOTO), Ok(Opened::Photo(p)) if p.width() == 722)
        );
        assert!(
            matches!(open("s.csv", crate::assets::FC_E8_SAMPLES.as_bytes()), Ok(Opened::Samples(s)) if s.len() > 200)
        );
        let samples = Samples::parse(crate::assets::FC_E8_SAMPLES).unwrap();
        let table = Table::from_samples(&samples, &lut_core::TableOptions::default()).unwrap();
        assert!(matches!(
            open("t.bin", &table.to_bytes()),
            Ok(Opened::Table(_))
        ));
    }

    #[test]
    fn errors_name_the_file_and_the_line() {
        let err = open(
            "bad.csv",
            b"phi_deg,theta_deg,x,y\n10,20,30,40\n10,abc,1,2\n",
        )
        .err()
        .unwrap()
        .to_string();
        assert!(err.starts_with("bad.csv: line 3"), "{err}");
        assert!(err.contains("'abc'"), "{err}");
        let err = open("t.lut", b"FISHLUT\x1a\x01").err().unwrap().to_string();
        assert!(err.starts_with("t.lut: "), "{err}");
        let err = open("x.bin", &[0xff, 0xfe, 0x00, 0x80])
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("neither a photo"), "{err}");
        let err = open("cut.jpg", &crate::assets::STREET_PHOTO[..2000])
            .err()
            .unwrap()
            .to_string();
        assert!(err.starts_with("cut.jpg: cannot decode the image"), "{err}");
    }
}
