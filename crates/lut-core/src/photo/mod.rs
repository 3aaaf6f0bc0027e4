//! Decoding photos from their bytes within limits, for every front end: the size is read from
//! the header and refused before any pixel is decoded, the memory a decoder may take is the
//! pixels' plus [`METADATA_BYTES`] (so an ICC profile or text chunk that inflates to gigabytes
//! is cut off, not allocated), and a JPEG whose data is cut short is refused instead of being
//! decoded with grey where the data is missing.

use image::{DynamicImage, ImageDecoder, ImageFormat, ImageReader};
use std::io::{BufRead, Cursor, Seek};

use crate::{Error, Result};

/// The most memory one decoded photo may take, whatever the front end's pixel limit says.
pub const MAX_DECODED_BYTES: u64 = 4 << 30;

/// The memory a decoder may take besides the decoded pixels: for metadata (an ICC profile,
/// text and EXIF chunks) and its own buffers. Real ICC profiles take a few hundred kilobytes;
/// PNG's decoder drops a profile that does not fit and decodes the pixels.
pub const METADATA_BYTES: u64 = 16 << 20;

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
/// reads before the pixels.
pub fn header(source: impl BufRead + Seek, max_pixels: u64) -> Result<PhotoHeader> {
    let mut reader = ImageReader::new(source)
        .with_guessed_format()
        .map_err(|e| PhotoProblem::Read(e.to_string()))?;
    let format = reader.format().ok_or(PhotoProblem::UnknownFormat)?;
    reader.limits(limits(METADATA_BYTES));
    let decoder = reader.into_decoder().map_err(decoding)?;
    let (width, height) = decoder.dimensions();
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
        bytes: decoder.total_bytes(),
    })
}

/// Decodes a photo from its bytes within the limits of this module (see its docs): more than
/// `max_pixels` pixels are refused before any is decoded.
pub fn decode(bytes: &[u8], max_pixels: u64) -> Result<DynamicImage> {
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
    }
    let mut reader = ImageReader::new(Cursor::new(bytes));
    reader.set_format(head.format);
    reader.limits(limits(head.bytes + METADATA_BYTES));
    reader.decode().map_err(|e| match e {
        image::ImageError::Limits(_) => PhotoProblem::MetadataTooLarge.into(),
        other => decoding(other),
    })
}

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
