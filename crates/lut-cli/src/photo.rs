//! Decoding photos within limits, and encoding corrected ones in the chosen format.

use anyhow::{Context, Result, anyhow, bail};
use image::{DynamicImage, ImageReader};
use jpeg_encoder::ColorType;
use std::io::{Cursor, Read, Seek, Write};
use std::path::Path;

use crate::cli::FormatArg;

/// The most memory one decoded photo may take, whatever `--max-megapixels` says.
const MAX_DECODED_BYTES: u64 = 4 << 30;

/// The most a photo's file may hold per pixel beyond [`FILE_SLACK_BYTES`]: an uncompressed
/// 16-bit RGBA TIFF takes 8.
const MAX_FILE_BYTES_PER_PIXEL: u64 = 16;

/// What a photo's file may hold besides its pixels (metadata, previews, an appended video).
const FILE_SLACK_BYTES: u64 = 64 << 20;

/// Reads and decodes the photo at `path`: a regular file only after its header has given a
/// format `lut` reads and a size within `max_pixels` (so a huge or misnamed file is refused
/// before it is read), a pipe up to what such a photo can take; never a device. Errors say what is wrong; the caller names the file.
pub fn read(path: &Path, max_pixels: u64) -> Result<DynamicImage> {
    let meta = std::fs::metadata(path).map_err(|e| {
        let dangling = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_symlink());
        if dangling {
            anyhow!("cannot open: it is a symbolic link to a file that does not exist")
        } else {
            anyhow!("cannot open: {e}")
        }
    })?;
    if meta.is_dir() {
        bail!("it is a folder, not a photo");
    }
    let most_bytes = |pixels: u64| pixels * MAX_FILE_BYTES_PER_PIXEL + FILE_SLACK_BYTES;
    let mut file = if meta.is_file() {
        std::fs::File::open(path).context("cannot open")?
    } else if is_pipe(&meta) {
        // A pipe cannot be read twice: it is read whole, up to what the largest photo allowed
        // can take, and then checked like a file's bytes.
        let most = most_bytes(max_pixels);
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .context("cannot open")?
            .take(most + 1)
            .read_to_end(&mut bytes)
            .context("cannot read")?;
        if bytes.len() as u64 > most {
            bail!(
                "the pipe gives more than {} MB: it is not one photo",
                most >> 20
            );
        }
        return decode(&bytes, max_pixels);
    } else {
        bail!("not a regular file (a device or socket): `lut` reads photos from files and pipes");
    };
    let (width, height) = header(std::io::BufReader::new(&mut file), max_pixels)?;
    let most = most_bytes(u64::from(width) * u64::from(height));
    if meta.len() > most {
        bail!(
            "the file holds {} MB, more than a {width}x{height} photo can take ({} MB): it is \
             not one photo",
            meta.len() >> 20,
            most >> 20
        );
    }
    file.rewind().context("cannot read")?;
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    file.read_to_end(&mut bytes).context("cannot read")?;
    decode(&bytes, max_pixels)
}

#[cfg(unix)]
fn is_pipe(meta: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    meta.file_type().is_fifo()
}

#[cfg(not(unix))]
fn is_pipe(_: &std::fs::Metadata) -> bool {
    false
}

/// The format check and the size of a photo from its header, refusing more than `max_pixels`.
fn header(source: impl std::io::BufRead + Seek, max_pixels: u64) -> Result<(u32, u32)> {
    let header = ImageReader::new(source)
        .with_guessed_format()
        .context("cannot read")?;
    if header.format().is_none() {
        bail!("not an image in a format `lut` reads (PNG, JPEG, TIFF, WebP)");
    }
    let (width, height) = header.into_dimensions().map_err(decoding)?;
    let pixels = u64::from(width) * u64::from(height);
    if pixels > max_pixels {
        bail!(
            "the image is {width}x{height} ({:.2} megapixels), more than the limit of {} \
             megapixels (--max-megapixels)",
            pixels as f64 / 1e6,
            max_pixels as f64 / 1e6
        );
    }
    Ok((width, height))
}

/// Decodes a photo from its bytes, refusing one of more than `max_pixels` pixels before any
/// pixel is decoded, and one whose data ends early (a cut-off JPEG decodes with grey where the
/// data is missing; the other formats' decoders refuse it themselves).
pub fn decode(bytes: &[u8], max_pixels: u64) -> Result<DynamicImage> {
    header(Cursor::new(bytes), max_pixels)?;
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .context("cannot read")?;
    if reader.format() == Some(image::ImageFormat::Jpeg) {
        jpeg_is_whole(bytes)?;
    }
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_DECODED_BYTES);
    reader.limits(limits);
    reader.decode().map_err(|e| match e {
        image::ImageError::Limits(_) => anyhow!(
            "cannot decode the image: it needs more than the {} GiB that `lut` allows one photo",
            MAX_DECODED_BYTES >> 30
        ),
        other => decoding(other),
    })
}

/// A decoder's error as one line: its own text only (its source repeats it), without the
/// line breaks some decoders put in.
fn decoding(e: image::ImageError) -> anyhow::Error {
    let text = e.to_string();
    let text: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    anyhow!("cannot decode the image: {}", text.join("; "))
}

/// Checks that a JPEG's data does not end early: its headers are whole up to the first scan,
/// and an end-of-image marker follows (inside the entropy-coded data a 0xFF byte is always
/// followed by 0x00 or a restart marker, so 0xFF 0xD9 after the first scan is the end).
/// Malformed headers are left to the decoder, which names them.
fn jpeg_is_whole(bytes: &[u8]) -> Result<()> {
    let cut = || {
        anyhow!(
            "the JPEG data ends early, at byte {}: the file is cut short (a whole JPEG ends with \
             an end-of-image marker)",
            bytes.len()
        )
    };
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

/// Encodes `image` as `format`: PNG and TIFF keep 8 or 16 bits and alpha; JPEG (at `quality`)
/// and WebP (lossless) take 8 bits, and JPEG drops alpha. Gray stays gray.
pub fn encode(
    image: DynamicImage,
    format: FormatArg,
    quality: u8,
    out: &mut (impl Write + Seek),
) -> Result<()> {
    let gray = !image.color().has_color();
    let alpha = image.color().has_alpha();
    let image = match format {
        FormatArg::Png => image,
        // The TIFF encoder has no gray+alpha.
        FormatArg::Tiff => match image {
            DynamicImage::ImageLumaA8(_) => image.into_rgba8().into(),
            DynamicImage::ImageLumaA16(_) => image.into_rgba16().into(),
            other => other,
        },
        FormatArg::Jpeg if gray => image.into_luma8().into(),
        FormatArg::Jpeg => image.into_rgb8().into(),
        FormatArg::Webp => match (gray, alpha) {
            (true, false) => image.into_luma8().into(),
            (true, true) => image.into_luma_alpha8().into(),
            (false, false) => image.into_rgb8().into(),
            (false, true) => image.into_rgba8().into(),
        },
    };
    match (format, &image) {
        // jpeg-encoder is about 2.5x as fast as the `image` crate's encoder.
        (FormatArg::Jpeg, DynamicImage::ImageLuma8(i)) => {
            encode_jpeg(i, ColorType::Luma, quality, out)?
        }
        (FormatArg::Jpeg, DynamicImage::ImageRgb8(i)) => {
            encode_jpeg(i, ColorType::Rgb, quality, out)?
        }
        (FormatArg::Webp, _) => {
            image.write_with_encoder(image::codecs::webp::WebPEncoder::new_lossless(out))?
        }
        _ => image.write_to(out, format.image_format())?,
    }
    Ok(())
}

fn encode_jpeg<P: image::Pixel<Subpixel = u8>>(
    image: &image::ImageBuffer<P, Vec<u8>>,
    color: ColorType,
    quality: u8,
    out: &mut impl Write,
) -> Result<()> {
    let (w, h) = image.dimensions();
    let (Ok(width), Ok(height)) = (u16::try_from(w), u16::try_from(h)) else {
        bail!("a {w}x{h} image is larger than a JPEG can be (65535 pixels a side)");
    };
    let mut encoder = jpeg_encoder::Encoder::new(out, quality);
    // Chroma at half resolution both ways, box-averaged: libjpeg's default at every quality,
    // and so what OpenCV, PIL and cjpeg write (jpeg-encoder keeps full-resolution chroma from
    // quality 90 up, which doubles the work and the file).
    encoder.set_sampling_factor(jpeg_encoder::SamplingFactor::F_2_2);
    encoder.set_chroma_subsampling_method(jpeg_encoder::ChromaSubsamplingMethod::Average);
    encoder.encode(image.as_raw(), width, height, color)?;
    Ok(())
}
