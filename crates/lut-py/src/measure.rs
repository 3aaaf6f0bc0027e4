//! `measure`: a photo of the printed target, taken inside the tube, measured into samples, as
//! `lut measure` does.

use image::{DynamicImage, ImageBuffer, Luma, Rgb};
use lut_core::measure::{DotLabel, Photo};
use lut_core::target::{Target, TargetOptions};
use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods, dtype,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

use crate::errors::{detached, file_value_error, read_bytes, value_error};
use crate::samples::Samples;

/// Measures a photo of the target (the dot layout that ``lut target`` prints) taken from
/// inside the tube: ``photo`` is a path (decoded as ``lut measure`` decodes it) or an array
/// (``(height, width)`` gray or ``(height, width, 3)`` RGB, uint8, or float32 gray in 0..1).
/// The grid is the target's: ``phi_step_deg``, ``theta_step_deg``, ``phi_max_deg``. A photo
/// whose first ring says the sheet has another ring step is refused unless
/// ``trust_phi_step``. Returns the :class:`Samples` and a report dict: ``crossings``
/// (labelled), ``unlabelled`` (dots left out), ``missing`` (crossings without a dot),
/// ``roll_deg``, ``mirrored`` (None if the direction dot was not found), ``first_ring_deg``,
/// ``ring_step_doubt``, and ``dots`` (each with ``x``, ``y``, ``radius_px`` and ``label``:
/// ``"cap"``, ``"direction"``, ``"unlabelled"`` or the ``(phi_deg, theta_deg)`` it crosses).
#[pyfunction]
#[pyo3(signature = (photo, *, phi_step_deg = 10.0, theta_step_deg = 15.0, phi_max_deg = 90.0, trust_phi_step = false, max_megapixels = 250.0))]
pub fn measure<'py>(
    py: Python<'py>,
    photo: &Bound<'py, PyAny>,
    phi_step_deg: f64,
    theta_step_deg: f64,
    phi_max_deg: f64,
    trust_phi_step: bool,
    max_megapixels: f64,
) -> PyResult<(Samples, Bound<'py, PyDict>)> {
    let target = Target::new(TargetOptions {
        phi_step_deg,
        theta_step_deg,
        phi_max_deg,
        ..TargetOptions::default()
    })
    .map_err(value_error)?;
    let (image, name) = if photo.cast::<PyUntypedArray>().is_ok() {
        (gray(py, photo.cast()?)?, "the photo".to_string())
    } else {
        let path: PathBuf = photo
            .extract()
            .map_err(|_| PyTypeError::new_err("photo: expected a path or a numpy array"))?;
        let max_pixels = crate::photo::max_pixels(max_megapixels)?;
        let bytes = read_bytes(&path)?;
        let image = detached(py, || {
            lut_core::photo::decode(&bytes, max_pixels).map_err(|e| file_value_error(&path, e))
        })?;
        (image.to_luma32f(), path.display().to_string())
    };
    let m = detached(py, || {
        lut_core::measure::measure(&image, &target)
            .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
    })?;
    let doubt = m.ring_step_doubt(phi_step_deg);
    if doubt && !trust_phi_step {
        let (lo, hi) = m.likely_ring_steps();
        return Err(PyValueError::new_err(format!(
            "{name}: the first ring lies where a {:.1}-degree ring step would put it, not \
             {phi_step_deg} (about {lo:.1} to {hi:.1} degrees by this estimate): pass the \
             sheet's phi_step_deg, or trust_phi_step=True to measure with {phi_step_deg}",
            m.first_ring_deg
        )));
    }
    let report = PyDict::new(py);
    report.set_item("crossings", m.samples.len() - 1)?;
    report.set_item("unlabelled", m.unlabelled())?;
    report.set_item("missing", m.missing)?;
    report.set_item("roll_deg", m.roll_deg)?;
    report.set_item("mirrored", m.mirrored)?;
    report.set_item("first_ring_deg", m.first_ring_deg)?;
    report.set_item("ring_step_doubt", doubt)?;
    let dots = pyo3::types::PyList::empty(py);
    for dot in &m.dots {
        let d = PyDict::new(py);
        d.set_item("x", dot.centre.x)?;
        d.set_item("y", dot.centre.y)?;
        d.set_item("radius_px", dot.radius_px)?;
        match dot.label {
            DotLabel::Cap => d.set_item("label", "cap")?,
            DotLabel::Direction => d.set_item("label", "direction")?,
            DotLabel::Crossing(ray) => d.set_item("label", (ray.phi_deg(), ray.theta_deg()))?,
            _ => d.set_item("label", "unlabelled")?,
        }
        dots.append(d)?;
    }
    report.set_item("dots", dots)?;
    Ok((Samples { inner: m.samples }, report))
}

/// An array photo as the gray image that lut-core measures (copied: the measurement works on a
/// gray float copy, as `lut measure` does).
fn gray(py: Python<'_>, array: &Bound<'_, PyUntypedArray>) -> PyResult<Photo> {
    let shape = array.shape().to_vec();
    let bad = || {
        PyValueError::new_err(format!(
            "photo has shape {shape:?} and dtype {}: expected uint8 (height, width) or \
             (height, width, 3) RGB, or float32 (height, width)",
            array.dtype()
        ))
    };
    let side = |i: usize| {
        shape
            .get(i)
            .and_then(|&v| u32::try_from(v).ok())
            .ok_or_else(bad)
    };
    let (w, h) = (side(1)?, side(0)?);
    if array.dtype().is_equiv_to(&dtype::<u8>(py)) {
        let a = array.cast::<PyArrayDyn<u8>>()?.try_readonly()?;
        let data: Vec<u8> = a.as_array().iter().copied().collect();
        let image: Option<DynamicImage> = match shape.len() {
            2 => ImageBuffer::<Luma<u8>, _>::from_raw(w, h, data).map(Into::into),
            3 if shape[2] == 3 => ImageBuffer::<Rgb<u8>, _>::from_raw(w, h, data).map(Into::into),
            _ => None,
        };
        image.map(|i| i.to_luma32f()).ok_or_else(bad)
    } else if array.dtype().is_equiv_to(&dtype::<f32>(py)) && shape.len() == 2 {
        let a = array.cast::<PyArrayDyn<f32>>()?.try_readonly()?;
        let data: Vec<f32> = a.as_array().iter().copied().collect();
        Photo::from_raw(w, h, data).ok_or_else(bad)
    } else {
        Err(bad())
    }
}
