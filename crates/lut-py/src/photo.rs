//! Photos read into numpy arrays by lut-core's decoder (the one `lut undistort` uses, with its
//! limits and damage checks) and written as PNG or TIFF by the `image` crate's encoders (as
//! `lut undistort` writes them), so that a Python batch gives the command's very bytes.

use image::{DynamicImage, ImageBuffer, ImageFormat, Luma, LumaA, Pixel, Rgb, Rgba};
use numpy::ndarray::ArrayD;
use numpy::{
    Element, IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods, dtype,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

use crate::errors::{detached, file_value_error, read_bytes, write_bytes};

/// `lut undistort --max-megapixels`' default.
const DEFAULT_MAX_MEGAPIXELS: f64 = 250.0;

/// Reads a photo (JPEG, PNG, TIFF or WebP) into an array ``(height, width)`` for gray, else
/// ``(height, width, channels)`` with 2 (gray, alpha), 3 (RGB, not OpenCV's BGR) or 4 (RGBA)
/// channels, uint8 or uint16 as the file holds them (floating-point photos as uint16, as
/// ``lut undistort`` corrects them). A photo larger than ``max_megapixels``, or damaged, raises
/// ``ValueError``; a file that cannot be read, ``OSError``.
#[pyfunction]
#[pyo3(signature = (path, *, max_megapixels = DEFAULT_MAX_MEGAPIXELS))]
pub fn read_photo(
    py: Python<'_>,
    path: PathBuf,
    max_megapixels: f64,
) -> PyResult<Bound<'_, PyAny>> {
    let max_pixels = max_pixels(max_megapixels)?;
    let bytes = read_bytes(&path)?;
    let photo = detached(py, || {
        lut_core::photo::decode(&bytes, max_pixels).map_err(|e| file_value_error(&path, e))
    })?;
    let (w, h) = (photo.width() as usize, photo.height() as usize);
    Ok(match photo {
        DynamicImage::ImageLuma8(i) => array(py, i, w, h),
        DynamicImage::ImageLumaA8(i) => array(py, i, w, h),
        DynamicImage::ImageRgb8(i) => array(py, i, w, h),
        DynamicImage::ImageRgba8(i) => array(py, i, w, h),
        DynamicImage::ImageLuma16(i) => array(py, i, w, h),
        DynamicImage::ImageLumaA16(i) => array(py, i, w, h),
        DynamicImage::ImageRgb16(i) => array(py, i, w, h),
        DynamicImage::ImageRgba16(i) => array(py, i, w, h),
        other if other.color().has_alpha() => array(py, other.to_rgba16(), w, h),
        other => array(py, other.to_rgb16(), w, h),
    })
}

/// `max_megapixels` as pixels; a limit that is not a number above 0 is a `ValueError`.
pub fn max_pixels(max_megapixels: f64) -> PyResult<u64> {
    if max_megapixels.is_nan() || max_megapixels <= 0.0 {
        return Err(PyValueError::new_err(format!(
            "max_megapixels = {max_megapixels}: expected a number above 0"
        )));
    }
    Ok((max_megapixels * 1e6) as u64)
}

/// An image's pixels moved into a numpy array (gray without a channel axis).
fn array<P>(
    py: Python<'_>,
    image: ImageBuffer<P, Vec<P::Subpixel>>,
    w: usize,
    h: usize,
) -> Bound<'_, PyAny>
where
    P: Pixel,
    P::Subpixel: Element,
{
    let channels = usize::from(P::CHANNEL_COUNT);
    let shape = if channels == 1 {
        vec![h, w]
    } else {
        vec![h, w, channels]
    };
    ArrayD::from_shape_vec(shape, image.into_raw())
        .expect("one value a channel")
        .into_pyarray(py)
        .into_any()
}

/// Writes an image array (uint8 or uint16, as :func:`read_photo` gives: 1 to 4 channels, RGB
/// order) as a PNG or TIFF file, by the name's extension, with the encoder and settings of
/// ``lut undistort``.
#[pyfunction]
pub fn write_photo(py: Python<'_>, path: PathBuf, image: &Bound<'_, PyAny>) -> PyResult<()> {
    let format = match ImageFormat::from_path(&path) {
        Ok(f @ (ImageFormat::Png | ImageFormat::Tiff)) => f,
        _ => {
            return Err(PyValueError::new_err(format!(
                "{}: write_photo writes .png and .tif/.tiff files (cv2.imwrite writes others)",
                path.display()
            )));
        }
    };
    let array = image
        .cast::<PyUntypedArray>()
        .map_err(|_| PyTypeError::new_err("image: expected a numpy array"))?;
    let photo = if array.dtype().is_equiv_to(&dtype::<u8>(py)) {
        dynamic::<u8>(array.cast()?)?
    } else if array.dtype().is_equiv_to(&dtype::<u16>(py)) {
        dynamic::<u16>(array.cast()?)?
    } else {
        return Err(PyTypeError::new_err(format!(
            "image has dtype {}: write_photo writes uint8 and uint16 images",
            array.dtype()
        )));
    };
    let bytes = detached(py, || {
        let mut bytes = std::io::Cursor::new(Vec::new());
        photo.write_to(&mut bytes, format).map_err(|e| {
            PyValueError::new_err(format!("{}: cannot encode: {e}", path.display()))
        })?;
        Ok(bytes.into_inner())
    })?;
    write_bytes(&path, &bytes)
}

/// A channel type that [`write_photo`] writes: a `DynamicImage` of each channel count.
trait Writable: Element + image::Primitive {
    fn dynamic(channels: usize, w: u32, h: u32, data: Vec<Self>) -> Option<DynamicImage>;
}

impl Writable for u8 {
    fn dynamic(channels: usize, w: u32, h: u32, data: Vec<u8>) -> Option<DynamicImage> {
        Some(match channels {
            1 => ImageBuffer::<Luma<u8>, _>::from_raw(w, h, data)?.into(),
            2 => ImageBuffer::<LumaA<u8>, _>::from_raw(w, h, data)?.into(),
            3 => ImageBuffer::<Rgb<u8>, _>::from_raw(w, h, data)?.into(),
            4 => ImageBuffer::<Rgba<u8>, _>::from_raw(w, h, data)?.into(),
            _ => return None,
        })
    }
}

impl Writable for u16 {
    fn dynamic(channels: usize, w: u32, h: u32, data: Vec<u16>) -> Option<DynamicImage> {
        Some(match channels {
            1 => ImageBuffer::<Luma<u16>, _>::from_raw(w, h, data)?.into(),
            2 => ImageBuffer::<LumaA<u16>, _>::from_raw(w, h, data)?.into(),
            3 => ImageBuffer::<Rgb<u16>, _>::from_raw(w, h, data)?.into(),
            4 => ImageBuffer::<Rgba<u16>, _>::from_raw(w, h, data)?.into(),
            _ => return None,
        })
    }
}

/// An image array as a `DynamicImage` (its pixels copied: the encoder takes owned images).
fn dynamic<T: Writable>(image: &Bound<'_, PyArrayDyn<T>>) -> PyResult<DynamicImage> {
    let shape = image.shape().to_vec();
    let channels = match shape.len() {
        2 => 1,
        3 => shape[2],
        _ => 0,
    };
    let side = |v: usize| u32::try_from(v).ok();
    let (Some(w), Some(h)) = (
        side(shape.get(1).copied().unwrap_or(0)),
        side(shape.first().copied().unwrap_or(0)),
    ) else {
        return Err(PyValueError::new_err(format!("image has shape {shape:?}")));
    };
    let data: Vec<T> = image.try_readonly()?.as_array().iter().copied().collect();
    T::dynamic(channels, w, h, data).ok_or_else(|| {
        PyValueError::new_err(format!(
            "image has shape {shape:?}: expected (height, width) or (height, width, channels) \
             with 1 to 4 channels"
        ))
    })
}
