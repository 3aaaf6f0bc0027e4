//! Decoding photos within limits, and encoding corrected ones in the chosen format.

use anyhow::{Context, Result, anyhow, bail};
use image::DynamicImage;
use libjpeg_turbo_rs::{PixelFormat, Subsampling};
use lut_core::photo::PhotoProblem;
use std::io::{Read, Seek, Write};
use std::path::Path;

use crate::cli::FormatArg;

/// The most a photo's file may hold per pixel beyond [`FILE_SLACK_BYTES`]: an uncompressed
/// 16-bit RGBA TIFF takes 8.
const MAX_FILE_BYTES_PER_PIXEL: u64 = 16;

/// What a photo's file may hold besides its pixels (metadata, previews, an appended video).
const FILE_SLACK_BYTES: u64 = 64 << 20;

/// Reads and decodes the photo at `path`: a regular file only after its header has given a
/// format `lut` reads and a size within `max_pixels` (so a huge or misnamed file is refused
/// before it is read), a pipe up to what such a photo can take; never a device. Errors say what is wrong; the caller names the file.
pub fn read(path: &Path, max_pixels: u64) -> Result<DynamicImage> {
    read_into(path, max_pixels, Vec::new())
}

/// [`read`], an 8-bit JPEG decoded into `buffer`'s memory (the last photo's, handed back).
pub fn read_into(path: &Path, max_pixels: u64, buffer: Vec<u8>) -> Result<DynamicImage> {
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
        return decode_into(&bytes, max_pixels, buffer);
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
    decode_into(&bytes, max_pixels, buffer)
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

/// The size of a photo from its header, refusing more than `max_pixels`.
fn header(source: impl std::io::BufRead + Seek, max_pixels: u64) -> Result<(u32, u32)> {
    let head = lut_core::photo::header(source, max_pixels).map_err(problem)?;
    Ok((head.width, head.height))
}

/// Decodes a photo from its bytes within [`lut_core::photo`]'s limits, refusing one of more
/// than `max_pixels` pixels before any pixel is decoded; an 8-bit JPEG into `buffer`'s memory
/// ([`lut_core::photo::decode_into`]).
pub fn decode_into(bytes: &[u8], max_pixels: u64, buffer: Vec<u8>) -> Result<DynamicImage> {
    lut_core::photo::decode_into(bytes, max_pixels, buffer).map_err(problem)
}

/// lut-core's photo error, with the flag that sets the limit it names.
fn problem(e: lut_core::Error) -> anyhow::Error {
    match e {
        lut_core::Error::Photo(p @ PhotoProblem::TooLarge { .. }) => {
            anyhow!("{p} (--max-megapixels)")
        }
        other => anyhow!(other),
    }
}

/// Encodes `image` as `format`: PNG and TIFF keep 8 or 16 bits and alpha; JPEG (at `quality`)
/// and WebP (lossless) take 8 bits, and JPEG drops alpha. Gray stays gray.
pub fn encode(
    image: &DynamicImage,
    format: FormatArg,
    quality: u8,
    out: &mut (impl Write + Seek),
) -> Result<()> {
    use image::ColorType::{L8, La8, Rgb8, Rgba8};
    use std::borrow::Cow;
    // The pixels in a layout the format takes: copied only where they are in another.
    let image: Cow<DynamicImage> = match (format, image) {
        // The TIFF encoder has no gray+alpha.
        (FormatArg::Tiff, DynamicImage::ImageLumaA8(_)) => Cow::Owned(image.to_rgba8().into()),
        (FormatArg::Tiff, DynamicImage::ImageLumaA16(_)) => Cow::Owned(image.to_rgba16().into()),
        (FormatArg::Png | FormatArg::Tiff, _) => Cow::Borrowed(image),
        // 8 bits; JPEG drops alpha.
        (FormatArg::Jpeg | FormatArg::Webp, _) => {
            let alpha = image.color().has_alpha() && matches!(format, FormatArg::Webp);
            let wanted = match (image.color().has_color(), alpha) {
                (false, false) => L8,
                (false, true) => La8,
                (true, false) => Rgb8,
                (true, true) => Rgba8,
            };
            if image.color() == wanted {
                Cow::Borrowed(image)
            } else {
                Cow::Owned(match wanted {
                    L8 => image.to_luma8().into(),
                    La8 => image.to_luma_alpha8().into(),
                    Rgb8 => image.to_rgb8().into(),
                    _ => image.to_rgba8().into(),
                })
            }
        }
    };
    match (format, image.as_ref()) {
        // libjpeg-turbo-rs (a Rust port of libjpeg-turbo): 3.6 ms for a 1200x1200 photo where
        // jpeg-encoder took 8.5-17 ms, files of the same size (BENCHMARKS.md).
        (FormatArg::Jpeg, DynamicImage::ImageLuma8(i)) => {
            encode_jpeg(i, PixelFormat::Grayscale, quality, out)?
        }
        (FormatArg::Jpeg, DynamicImage::ImageRgb8(i)) => {
            encode_jpeg(i, PixelFormat::Rgb, quality, out)?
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
    pixels: PixelFormat,
    quality: u8,
    out: &mut impl Write,
) -> Result<()> {
    let (w, h) = image.dimensions();
    if w > 65535 || h > 65535 {
        bail!("a {w}x{h} image is larger than a JPEG can be (65535 pixels a side)");
    }
    // Chroma at half resolution both ways: libjpeg's default at every quality, and so what
    // OpenCV, PIL and cjpeg write.
    let bytes = libjpeg_turbo_rs::compress(
        image.as_raw(),
        w as usize,
        h as usize,
        pixels,
        quality,
        Subsampling::S420,
    )
    .map_err(|e| anyhow!("cannot encode the JPEG: {e}"))?;
    out.write_all(&bytes)?;
    Ok(())
}
