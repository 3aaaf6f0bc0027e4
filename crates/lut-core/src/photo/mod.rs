//! Decoding photos from their bytes within limits, for every front end: the size is read from
//! the header and refused before any pixel is decoded, the memory a decoder may take is the
//! pixels' plus [`METADATA_BYTES`] (so an ICC profile or text chunk that inflates to gigabytes
//! is cut off, not allocated), and a JPEG whose data is cut short or damaged (a flipped bit, a
//! zeroed block, more rows promised than the scan holds: [`jpeg_scan`]) is refused instead of
//! being decoded with grey or garbage where the data is wrong. A decoder that panics on a file
//! fails that photo, not the program.

pub mod jpeg_scan;

use image::{DynamicImage, ImageDecoder, ImageFormat, ImageReader};
use std::io::{BufRead, Cursor, Read, Seek};

use crate::{Error, Result};

/// The most memory one decoded photo may take, whatever the front end's pixel limit says.
pub const MAX_DECODED_BYTES: u64 = 4 << 30;

/// The memory a decoder may take besides the decoded pixels: for metadata (an ICC profile,
/// text and EXIF chunks) and its own buffers. Real ICC profiles take a few hundred kilobytes;
/// PNG's decoder drops a profile that does not fit and decodes the pixels.
pub const METADATA_BYTES: u64 = 16 << 20;

/// The formats photos are read in.
pub const PHOTO_FORMATS: [ImageFormat; 4] = [
    ImageFormat::Png,
    ImageFormat::Jpeg,
    ImageFormat::Tiff,
    ImageFormat::WebP,
];

/// Why a photo was refused or could not be decoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PhotoProblem {
    /// The bytes are not a format the decoders read.
    #[error("not an image in a format `lut` reads (PNG, JPEG, TIFF, WebP)")]
    UnknownFormat,
    /// The header gives more pixels than the front end's limit.
    #[error(
        "the image is {width}x{height} ({:.2} megapixels), more than the limit of {} megapixels",
        *width as f64 * *height as f64 / 1e6,
        *max_pixels as f64 / 1e6
    )]
    TooLarge {
        /// The width the header gives.
        width: u32,
        /// The height the header gives.
        height: u32,
        /// The limit.
        max_pixels: u64,
    },
    /// The decoded pixels alone would take more than [`MAX_DECODED_BYTES`].
    #[error(
        "cannot decode the image: its {width}x{height} pixels need {} MiB, more than the {} GiB \
         that one photo may take",
        bytes >> 20,
        MAX_DECODED_BYTES >> 30
    )]
    TooMuchMemory {
        /// The width.
        width: u32,
        /// The height.
        height: u32,
        /// What its pixels take.
        bytes: u64,
    },
    /// The decoder needed more than the pixels and [`METADATA_BYTES`].
    #[error(
        "cannot decode the image: its metadata (ICC profile, text, EXIF) or its decoder need more \
         than the {} MiB that a photo may take besides its pixels",
        METADATA_BYTES >> 20
    )]
    MetadataTooLarge,
    /// A JPEG's data ends before its end-of-image marker.
    #[error(
        "the JPEG data ends early, at byte {0}: the file is cut short (a whole JPEG ends with an \
         end-of-image marker)"
    )]
    JpegCut(usize),
    /// A JPEG's entropy-coded data is damaged.
    #[error(
        "{0}: the file is damaged (its pixels from there on would be garbage); a copy from the \
         camera or card may be whole"
    )]
    JpegDamaged(jpeg_scan::Damage),
    /// The decoder's own error, as one line.
    #[error("cannot decode the image: {0}")]
    Decoder(String),
    /// The bytes could not be read.
    #[error("cannot read: {0}")]
    Read(String),
}

impl From<PhotoProblem> for Error {
    fn from(problem: PhotoProblem) -> Self {
        Error::Photo(problem)
    }
}

/// What a photo's header says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PhotoHeader {
    /// Its format.
    pub format: ImageFormat,
    /// Its width.
    pub width: u32,
    /// Its height.
    pub height: u32,
    /// What its decoded pixels take.
    pub bytes: u64,
}

/// Reads a photo's header from `source`: its format (from its first bytes) and size, refusing
/// more than `max_pixels` pixels. The decoder may take at most [`METADATA_BYTES`] for what it
/// reads before the pixels; a JPEG's header is read from its first [`METADATA_BYTES`] only (the
/// JPEG decoder reads its whole input, and a file's size is checked after its header).
pub fn header(mut source: impl BufRead + Seek, max_pixels: u64) -> Result<PhotoHeader> {
    let read = |e: std::io::Error| PhotoProblem::Read(e.to_string());
    // The decoders built in for other uses (EXR and PNM maps, say) do not read photos: only
    // the formats promised are exposed to untrusted files.
    let format = ImageReader::new(&mut source)
        .with_guessed_format()
        .map_err(read)?
        .format()
        .filter(|f| PHOTO_FORMATS.contains(f))
        .ok_or(PhotoProblem::UnknownFormat)?;
    let (width, height, bytes) = if format == ImageFormat::Jpeg {
        let mut start = Vec::new();
        source
            .take(METADATA_BYTES)
            .read_to_end(&mut start)
            .map_err(read)?;
        size_of(Cursor::new(start), format)?
    } else {
        size_of(source, format)?
    };
    if u64::from(width) * u64::from(height) > max_pixels {
        return Err(PhotoProblem::TooLarge {
            width,
            height,
            max_pixels,
        }
        .into());
    }
    Ok(PhotoHeader {
        format,
        width,
        height,
        bytes,
    })
}

/// The width, height and decoded bytes a `format` header in `source` gives.
fn size_of(source: impl BufRead + Seek, format: ImageFormat) -> Result<(u32, u32, u64)> {
    let mut reader = ImageReader::new(source);
    reader.set_format(format);
    reader.limits(limits(METADATA_BYTES));
    let decoder = reader.into_decoder().map_err(decoding)?;
    let (width, height) = decoder.dimensions();
    Ok((width, height, decoder.total_bytes()))
}

/// Decodes a photo from its bytes within the limits of this module (see its docs): more than
/// `max_pixels` pixels are refused before any is decoded.
pub fn decode(bytes: &[u8], max_pixels: u64) -> Result<DynamicImage> {
    decode_into(bytes, max_pixels, Vec::new())
}

/// [`decode`], an 8-bit JPEG into `buffer`'s memory: a caller decoding photo after photo
/// hands back the last one's pixels (`into_raw`), so that each is neither allocated nor
/// cleared again.
pub fn decode_into(bytes: &[u8], max_pixels: u64, buffer: Vec<u8>) -> Result<DynamicImage> {
    let head = header(Cursor::new(bytes), max_pixels)?;
    if head.bytes > MAX_DECODED_BYTES {
        return Err(PhotoProblem::TooMuchMemory {
            width: head.width,
            height: head.height,
            bytes: head.bytes,
        }
        .into());
    }
    if head.format == ImageFormat::Jpeg {
        jpeg_is_whole(bytes)?;
        match jpeg_scan::check_entropy_data(bytes) {
            // A few bytes past the last block are what some cameras write (libjpeg warns of
            // "extraneous bytes" and decodes them whole); a desynchronised scan leaves more.
            Err(damage)
                if !matches!(damage.kind, jpeg_scan::DamageKind::ExtraData { bytes }
                    if bytes <= TOLERATED_EXTRA_BYTES) =>
            {
                return Err(PhotoProblem::JpegDamaged(damage).into());
            }
            _ => {}
        }
    }
    if head.format == ImageFormat::Jpeg
        && let Some(photo) = decode_jpeg(bytes, head.width, head.height, buffer)
    {
        return Ok(photo);
    }
    let mut reader = ImageReader::new(Cursor::new(bytes));
    reader.set_format(head.format);
    reader.limits(limits(head.bytes + METADATA_BYTES));
    // zune-jpeg 0.5.15 panics on some valid files (chroma sampled above luma in multi-scan
    // baseline JPEGs): one photo fails, the batch goes on.
    let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| reader.decode()))
        .map_err(|_| {
            PhotoProblem::Decoder(
                "the decoder failed on this file (it panicked): a layout it does not handle, \
                 or damage"
                    .into(),
            )
        })?;
    decoded.map_err(|e| match e {
        image::ImageError::Limits(_) => PhotoProblem::MetadataTooLarge.into(),
        other => decoding(other),
    })
}

/// Decodes a JPEG of `width` x `height` (as its header said) with libjpeg-turbo-rs, a Rust
/// port of libjpeg-turbo (7.5 ms for a 1600x1200 photo where zune-jpeg takes 8.9, 3.9 where it
/// takes 6.1 for a gray one; BENCHMARKS.md): an 8-bit Huffman-coded gray or YCbCr JPEG,
/// into 8-bit gray or RGB in `buffer`'s memory. `None` for any other JPEG, one it refuses and
/// one it panics on: the image crate's decoder (zune-jpeg) then decodes it or says what is
/// wrong, as before.
fn decode_jpeg(bytes: &[u8], width: u32, height: u32, mut buffer: Vec<u8>) -> Option<DynamicImage> {
    use libjpeg_turbo_rs::{ColorSpace, PixelFormat};
    let gray = std::panic::catch_unwind(|| {
        let info = libjpeg_turbo_rs::probe(bytes).ok()?;
        let plain = info.precision == 8 && !info.lossless && !info.arithmetic;
        match (plain, info.components, info.color_space) {
            (true, 1, ColorSpace::Grayscale) => Some(true),
            (true, 3, ColorSpace::YCbCr) => Some(false),
            _ => None,
        }
    })
    .ok()??;
    let (format, channels) = if gray {
        (PixelFormat::Grayscale, 1)
    } else {
        (PixelFormat::Rgb, 3)
    };
    // Every byte is written: the memory is not cleared where it is reused.
    buffer.resize(width as usize * height as usize * channels, 0);
    let info = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        libjpeg_turbo_rs::decompress_into(bytes, format, &mut buffer).ok()
    }))
    .ok()??;
    if (info.width, info.height) != (width as usize, height as usize)
        || info.bytes_written != buffer.len()
    {
        return None;
    }
    if gray {
        image::GrayImage::from_raw(width, height, buffer).map(Into::into)
    } else {
        image::RgbImage::from_raw(width, height, buffer).map(Into::into)
    }
}

/// The bytes a JPEG's scan may hold past its last block before it counts as damaged.
const TOLERATED_EXTRA_BYTES: usize = 16;

/// Limits of `bytes` on what a decoder allocates, and no other.
fn limits(bytes: u64) -> image::Limits {
    let mut limits = image::Limits::no_limits();
    limits.max_alloc = Some(bytes);
    limits
}

/// A decoder's error as one line: its own text only (its source repeats it), without the
/// line breaks some decoders put in.
fn decoding(e: image::ImageError) -> Error {
    let text = e.to_string();
    let text: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    PhotoProblem::Decoder(text.join("; ")).into()
}

/// Checks that a JPEG's data does not end early: its headers are whole up to the first scan,
/// and an end-of-image marker follows (inside the entropy-coded data a 0xFF byte is always
/// followed by 0x00 or a restart marker, so 0xFF 0xD9 after the first scan is the end).
/// Malformed headers are left to the decoder, which names them.
fn jpeg_is_whole(bytes: &[u8]) -> Result<()> {
    let cut = || Error::from(PhotoProblem::JpegCut(bytes.len()));
    let mut at = 2;
    let scan = loop {
        let Some(&[first, marker]) = bytes.get(at..at + 2) else {
            return Err(cut());
        };
        if first != 0xFF {
            return Ok(());
        }
        match marker {
            // Fill bytes before a marker.
            0xFF => at += 1,
            // Markers without a length.
            0x01 | 0xD0..=0xD7 => at += 2,
            // An end of image before any scan: the decoder says what is missing.
            0xD9 => return Ok(()),
            _ => {
                let Some(&[high, low]) = bytes.get(at + 2..at + 4) else {
                    return Err(cut());
                };
                let next = at + 2 + usize::from(u16::from_be_bytes([high, low]));
                if marker == 0xDA {
                    break next;
                }
                at = next;
            }
        }
    };
    let data = bytes.get(scan..).ok_or_else(cut)?;
    if data.windows(2).any(|w| w == [0xFF, 0xD9]) {
        Ok(())
    } else {
        Err(cut())
    }
}

#[cfg(test)]
#[path = "../../../../tests/bomb_png.rs"]
mod bomb_png;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_icc_profile_past_the_metadata_budget_is_dropped_and_the_pixels_decode() {
        let plain = decode(&bomb_png::png_with_profile(64, 48, 1000), 1 << 20).unwrap();
        let bomb = decode(&bomb_png::png_with_profile(64, 48, 300 << 20), 1 << 20).unwrap();
        assert_eq!(plain.to_rgb8(), bomb.to_rgb8());
    }

    #[test]
    fn a_jpeg_decodes_the_same_into_a_reused_buffer() {
        use libjpeg_turbo_rs::{PixelFormat, Subsampling};
        let (w, h) = (64usize, 48usize);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let gray: Vec<u8> = (0..w * h).map(|i| (i * 3 % 253) as u8).collect();
        for (pixels, format) in [(&rgb, PixelFormat::Rgb), (&gray, PixelFormat::Grayscale)] {
            let jpeg =
                libjpeg_turbo_rs::compress(pixels, w, h, format, 90, Subsampling::S420).unwrap();
            let fresh = decode(&jpeg, 1 << 20).unwrap();
            assert_eq!((fresh.width(), fresh.height()), (64, 48));
            assert_eq!(fresh.color().has_color(), format == PixelFormat::Rgb);
            // A last photo's buffer, larger or smaller and full of its pixels.
            for len in [10, 100_000] {
                let reused = decode_into(&jpeg, 1 << 20, vec![0xA5; len]).unwrap();
                assert_eq!(reused, fresh);
            }
        }
    }

    #[test]
    fn sizes_and_formats_are_refused_from_the_header() {
        let png = bomb_png::png_with_profile(64, 48, 1000);
        match decode(&png, 3000) {
            Err(Error::Photo(PhotoProblem::TooLarge {
                width: 64,
                height: 48,
                ..
            })) => {}
            other => panic!("{other:?}"),
        }
        // A PNM map decodes with the `image` crate, but it is no photo format of ours.
        let mut pgm = b"P5\n4 4\n255\n".to_vec();
        pgm.extend([7u8; 16]);
        assert!(image::load_from_memory(&pgm).is_ok());
        match decode(&pgm, 1 << 20) {
            Err(Error::Photo(PhotoProblem::UnknownFormat)) => {}
            other => panic!("{other:?}"),
        }
    }
}
