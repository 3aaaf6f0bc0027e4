//! Decoding photos within limits, and encoding corrected ones in the chosen format.

use anyhow::{Context, Result, anyhow, bail};
use image::{DynamicImage, ImageReader};
use jpeg_encoder::ColorType;
use std::io::{Cursor, Seek, Write};

use crate::cli::FormatArg;

/// The default of `--max-megapixels`: the largest photo `lut` decodes, megapixels.
pub const DEFAULT_MAX_MEGAPIXELS: f64 = 250.0;

/// The most memory one decoded photo may take, whatever `--max-megapixels` says.
const MAX_DECODED_BYTES: u64 = 4 << 30;

/// Decodes a photo from its bytes, refusing one of more than `max_pixels` pixels before any
/// pixel is decoded. Errors say what is wrong; the caller names the file.
pub fn decode(bytes: &[u8], max_pixels: u64) -> Result<DynamicImage> {
    let reader = || {
        ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .context("cannot read")
    };
    // The header first: the format and the size, before any pixel is decoded.
    let header = reader()?;
    if header.format().is_none() {
        bail!("not an image in a format `lut` reads (PNG, JPEG, TIFF, WebP)");
    }
    let (width, height) = header
        .into_dimensions()
        .context("cannot decode the image")?;
    let pixels = u64::from(width) * u64::from(height);
    if pixels > max_pixels {
        bail!(
            "the image is {width}x{height} ({:.2} megapixels), more than the limit of {} \
             megapixels (--max-megapixels)",
            pixels as f64 / 1e6,
            max_pixels as f64 / 1e6
        );
    }
    let mut reader = reader()?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_DECODED_BYTES);
    reader.limits(limits);
    reader.decode().map_err(|e| match e {
        image::ImageError::Limits(_) => anyhow!(
            "cannot decode the image: it needs more than the {} GiB that `lut` allows one photo",
            MAX_DECODED_BYTES >> 30
        ),
        other => anyhow::Error::new(other).context("cannot decode the image"),
    })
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
            DynamicImage::ImageLumaA8(_) => image.to_rgba8().into(),
            DynamicImage::ImageLumaA16(_) => image.to_rgba16().into(),
            other => other,
        },
        FormatArg::Jpeg if gray => image.to_luma8().into(),
        FormatArg::Jpeg => image.to_rgb8().into(),
        FormatArg::Webp => match (gray, alpha) {
            (true, false) => image.to_luma8().into(),
            (true, true) => image.to_luma_alpha8().into(),
            (false, false) => image.to_rgb8().into(),
            (false, true) => image.to_rgba8().into(),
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
