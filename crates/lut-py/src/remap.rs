//! Correcting numpy images through a map: `Table.undistort` and the `Corrector` that keeps
//! its map for a stream of frames. The image is borrowed, not copied (unless it is not
//! C-contiguous), and the result is written straight into the numpy array returned.

use image::{ImageBuffer, Luma, LumaA, Pixel, Primitive, Rgb, Rgba};
use lut_core::{Channel, Interpolation, Map, RemapOptions};
use numpy::{
    Element, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods, dtype,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::borrow::Cow;
use std::sync::Arc;

use crate::errors::{detached, value_error};
use crate::view::named;

/// The sampling methods by name, as `lut undistort --interp` spells them.
const INTERPOLATIONS: [(&str, Interpolation); 4] = [
    ("nearest", Interpolation::Nearest),
    ("bilinear", Interpolation::Bilinear),
    ("bicubic", Interpolation::Bicubic),
    ("area", Interpolation::Area),
];

/// The sampling method `name` names.
pub fn interpolation(name: &str) -> PyResult<Interpolation> {
    named(name, "interp", &INTERPOLATIONS)
}

/// The colour of pixels the lens does not see, as given: one value, or one per channel (or
/// three for an image with alpha); none, black and opaque.
pub struct Filling(pub Option<Vec<f64>>);

impl Filling {
    /// The fill's `channels` values in the image's channel type.
    fn channels<T: Primitive>(&self, channels: usize, dtype: &str) -> PyResult<Vec<T>> {
        let alpha = matches!(channels, 2 | 4);
        let colours = if alpha { channels - 1 } else { channels };
        let opaque = T::DEFAULT_MAX_VALUE.to_f64().unwrap_or(1.0);
        let mut values: Vec<f64> = match self.0.as_deref() {
            None => vec![0.0; colours],
            Some(&[v]) => vec![v; colours],
            Some(v) if v.len() == channels || (alpha && v.len() == colours) => v.to_vec(),
            Some(v) => {
                return Err(PyValueError::new_err(format!(
                    "fill {v:?}: expected one value or {channels} (one per channel of the image)"
                )));
            }
        };
        if values.len() < channels {
            values.push(opaque);
        }
        values
            .into_iter()
            .map(|v| {
                T::from(v).filter(|_| v.is_finite()).ok_or_else(|| {
                    PyValueError::new_err(format!("fill: {v} is not a {dtype} value"))
                })
            })
            .collect()
    }
}

/// `(width, height)` of an image array, `(height, width[, channels])`.
pub fn photo_size(image: &Bound<'_, PyAny>) -> PyResult<(u32, u32)> {
    let array = untyped(image, "image")?;
    let shape = array.shape();
    if !matches!(shape.len(), 2 | 3) {
        return Err(PyValueError::new_err(format!(
            "image has shape {shape:?}: expected (height, width) or (height, width, channels)"
        )));
    }
    let side = |v: usize| {
        u32::try_from(v).map_err(|_| PyValueError::new_err(format!("image side {v} is too large")))
    };
    Ok((side(shape[1])?, side(shape[0])?))
}

fn untyped<'a, 'py>(
    value: &'a Bound<'py, PyAny>,
    what: &str,
) -> PyResult<&'a Bound<'py, PyUntypedArray>> {
    value.cast::<PyUntypedArray>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a numpy array, not {}",
            value
                .get_type()
                .name()
                .map_or_else(|_| "this".into(), |n| n.to_string())
        ))
    })
}

/// Corrects `image` through `map` into a new array (or `out`), in the image's own dtype.
pub fn correct<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    map: &Map,
    interpolation: Interpolation,
    fill: &Filling,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let array = untyped(image, "image")?;
    let kind = array.dtype();
    let job = Job {
        map,
        interpolation,
        fill,
    };
    if kind.is_equiv_to(&dtype::<u8>(py)) {
        job.run::<u8>(py, array.cast()?, out, "uint8")
    } else if kind.is_equiv_to(&dtype::<u16>(py)) {
        job.run::<u16>(py, array.cast()?, out, "uint16")
    } else if kind.is_equiv_to(&dtype::<f32>(py)) {
        job.run::<f32>(py, array.cast()?, out, "float32")
    } else {
        Err(PyTypeError::new_err(format!(
            "image has dtype {kind}: expected uint8, uint16 or float32"
        )))
    }
}

/// One correction's map and settings.
struct Job<'a> {
    map: &'a Map,
    interpolation: Interpolation,
    fill: &'a Filling,
}

impl Job<'_> {
    fn run<'py, T>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyArrayDyn<T>>,
        out: Option<&Bound<'py, PyAny>>,
        dtype: &str,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        T: ChannelType,
    {
        let (width, height) = photo_size(image.as_any())?;
        let shape = image.shape().to_vec();
        let channels = if shape.len() == 2 { 1 } else { shape[2] };
        if !(1..=4).contains(&channels) {
            return Err(PyValueError::new_err(format!(
                "image has {channels} channels: expected 1 (gray), 2 (gray, alpha), 3 or 4"
            )));
        }
        let fill = self.fill.channels::<T>(channels, dtype)?;
        let (mw, mh) = self.map.size();
        let mut out_shape = vec![mh as usize, mw as usize];
        if shape.len() == 3 {
            out_shape.push(channels);
        }
        let result = match out {
            None => PyArrayDyn::<T>::zeros(py, out_shape, false),
            Some(given) => {
                let given = given.cast::<PyArrayDyn<T>>().map_err(|_| {
                    PyTypeError::new_err(format!("out: expected a {dtype} numpy array"))
                })?;
                if given.shape() != out_shape.as_slice() {
                    return Err(PyValueError::new_err(format!(
                        "out has shape {:?}: the corrected image is {out_shape:?}",
                        given.shape()
                    )));
                }
                given.clone()
            }
        };
        let source = image.try_readonly()?;
        let source: Cow<'_, [T]> = match source.as_slice() {
            Ok(s) => Cow::Borrowed(s),
            // A strided view (a crop, a channel flip) is copied into C order once.
            Err(_) => Cow::Owned(source.as_array().iter().copied().collect()),
        };
        {
            let mut target = result.try_readwrite()?;
            let target = target
                .as_slice_mut()
                .map_err(|_| PyValueError::new_err("out: expected a C-contiguous array"))?;
            let source: &[T] = &source;
            detached(py, || {
                let go = Remap {
                    source,
                    size: (width, height),
                    job: self,
                    fill: &fill,
                };
                T::write(&go, channels, target)
            })?;
        }
        Ok(result.into_any())
    }
}

/// A channel type the package corrects (numpy's uint8, uint16 and float32): its pixel types
/// by channel count.
trait ChannelType: Element + Primitive + Channel {
    fn write(remap: &Remap<'_, Self>, channels: usize, target: &mut [Self]) -> PyResult<()>;
}

macro_rules! channel_types {
    ($($t:ty),*) => {
        $(impl ChannelType for $t {
            fn write(remap: &Remap<'_, $t>, channels: usize, target: &mut [$t]) -> PyResult<()> {
                match channels {
                    1 => remap.write::<Luma<$t>>(target),
                    2 => remap.write::<LumaA<$t>>(target),
                    3 => remap.write::<Rgb<$t>>(target),
                    _ => remap.write::<Rgba<$t>>(target),
                }
            }
        })*
    };
}

channel_types!(u8, u16, f32);

/// A borrowed source image and what to remap it with.
struct Remap<'a, T> {
    source: &'a [T],
    size: (u32, u32),
    job: &'a Job<'a>,
    fill: &'a [T],
}

impl<T: Primitive + Channel> Remap<'_, T> {
    /// lut-core's remap of the source, as pixels of `P`, into `target`.
    fn write<P>(&self, target: &mut [T]) -> PyResult<()>
    where
        P: Pixel<Subpixel = T> + Send + Sync,
    {
        let (w, h) = self.size;
        let source = ImageBuffer::<P, &[T]>::from_raw(w, h, self.source)
            .ok_or_else(|| PyValueError::new_err("image: its buffer is smaller than its shape"))?;
        let (mw, mh) = self.job.map.size();
        let mut out = ImageBuffer::<P, &mut [T]>::from_raw(mw, mh, target)
            .ok_or_else(|| PyValueError::new_err("out: its buffer is smaller than its shape"))?;
        let options = RemapOptions {
            interpolation: self.job.interpolation,
            fill: *P::from_slice(self.fill),
        };
        lut_core::remap_into(&source, self.job.map, &options, &mut out).map_err(value_error)
    }
}

/// Corrects frames of one size through one view: the map is built once, when the corrector
/// is made (:meth:`Table.corrector`), and every :meth:`correct` reuses it. Safe to call from
/// several threads at once (the GIL is released while a frame is corrected).
#[pyclass(module = "fisheye_lut", frozen)]
pub struct Corrector {
    map: Arc<Map>,
    interpolation: Interpolation,
    fill: Filling,
}

impl Corrector {
    pub fn new(map: Arc<Map>, interpolation: Interpolation, fill: Option<Vec<f64>>) -> Self {
        Corrector {
            map,
            interpolation,
            fill: Filling(fill),
        }
    }
}

#[pymethods]
impl Corrector {
    /// Corrects one frame (an array as :meth:`Table.undistort` takes), into a new array or
    /// ``out``.
    #[pyo3(signature = (frame, *, out = None))]
    fn correct<'py>(
        &self,
        py: Python<'py>,
        frame: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        correct(py, frame, &self.map, self.interpolation, &self.fill, out)
    }

    /// Same as :meth:`correct`.
    #[pyo3(signature = (frame, *, out = None))]
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        frame: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.correct(py, frame, out)
    }

    /// ``(width, height)`` of the frames it corrects.
    #[getter]
    fn photo_size(&self) -> (u32, u32) {
        self.map.source_size()
    }

    /// ``(width, height)`` of the corrected frames.
    #[getter]
    fn size(&self) -> (u32, u32) {
        self.map.size()
    }

    /// Its map as ``cv2.remap``'s ``(map_x, map_y)`` (see :meth:`Table.map`).
    #[allow(clippy::type_complexity)]
    fn maps<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>) {
        crate::table::opencv_arrays(py, &self.map)
    }
}
