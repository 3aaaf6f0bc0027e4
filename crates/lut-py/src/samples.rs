//! `Samples`: measured (or modelled) rays and where they land, from a file, text or arrays.

use lut_core::check::CheckReport;
use lut_core::{ImageSize, Ray, Sample};
use nalgebra::Point2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;

use crate::errors::{detached, file_value_error, read_text, value_error, write_bytes};
use crate::table::smoothing;

/// Samples: rays ``(phi_deg, theta_deg)`` and the pixels ``(x, y)`` where they land in the
/// photo (METHOD.md's conventions: ``phi`` from the optical axis, ``theta`` counter-clockwise
/// from +x with y up; pixel ``(0, 0)`` the centre of the top-left pixel, y down).
///
/// Make them with :meth:`load`, :meth:`parse` or :meth:`from_arrays`, from a lens model
/// (:func:`samples_from_model`, :func:`samples_from_calibration`) or by measuring a photo of the
/// target (:func:`measure`).
#[pyclass(module = "fisheye_lut", frozen)]
pub struct Samples {
    pub inner: lut_core::Samples,
}

#[pymethods]
impl Samples {
    /// Reads a samples file (the CSV ``phi_deg,theta_deg,x,y`` or the report's appendix form).
    /// Raises ``OSError`` if it cannot be read, ``ValueError`` naming the line if it is not valid.
    #[staticmethod]
    pub(crate) fn load(py: Python<'_>, path: PathBuf) -> PyResult<Samples> {
        let text = read_text(&path)?;
        let inner = detached(py, || {
            lut_core::Samples::parse(&text).map_err(|e| file_value_error(&path, e))
        })?;
        Ok(Samples { inner })
    }

    /// Parses a samples file's text.
    #[staticmethod]
    fn parse(py: Python<'_>, text: &str) -> PyResult<Samples> {
        let inner = detached(py, || lut_core::Samples::parse(text).map_err(value_error))?;
        Ok(Samples { inner })
    }

    /// Samples from four arrays of one shape: ``phi_deg``, ``theta_deg`` (degrees) and the pixel
    /// ``x``, ``y``. ``image_size`` is ``(width, height)`` of the photos they are of (a table
    /// of them then scales to photos of another size with the same aspect ratio); ``exact``
    /// marks a lens model's exact projections (no outlier screening, no smoothing).
    #[staticmethod]
    #[pyo3(signature = (phi_deg, theta_deg, x, y, *, image_size = None, exact = false))]
    pub(crate) fn from_arrays(
        py: Python<'_>,
        phi_deg: PyReadonlyArrayDyn<'_, f64>,
        theta_deg: PyReadonlyArrayDyn<'_, f64>,
        x: PyReadonlyArrayDyn<'_, f64>,
        y: PyReadonlyArrayDyn<'_, f64>,
        image_size: Option<(u32, u32)>,
        exact: bool,
    ) -> PyResult<Samples> {
        let shape = phi_deg.shape().to_vec();
        for (name, a) in [("theta_deg", &theta_deg), ("x", &x), ("y", &y)] {
            if a.shape() != shape {
                return Err(PyValueError::new_err(format!(
                    "{name} has shape {:?}, phi_deg {shape:?}: the four arrays go together",
                    a.shape()
                )));
            }
        }
        let (phi, theta, x, y) = (
            phi_deg.as_array(),
            theta_deg.as_array(),
            x.as_array(),
            y.as_array(),
        );
        let inner = detached(py, || {
            let rows = phi
                .iter()
                .zip(theta.iter())
                .zip(x.iter().zip(y.iter()))
                .map(|((&p, &t), (&x, &y))| Sample {
                    ray: Ray::from_degrees(p, t),
                    pixel: Point2::new(x, y),
                    line: None,
                })
                .collect();
            let size = image_size.map(|(w, h)| ImageSize::new(w, h));
            if exact {
                lut_core::Samples::exact_projections(rows, size)
            } else {
                lut_core::Samples::new(rows, size)
            }
            .map_err(value_error)
        })?;
        Ok(Samples { inner })
    }

    /// The samples as four 1-D float64 arrays ``(phi_deg, theta_deg, x, y)``.
    #[allow(clippy::type_complexity)]
    fn arrays<'py>(
        &self,
        py: Python<'py>,
    ) -> (
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    ) {
        let rows = self.inner.as_slice();
        let column = |f: fn(&Sample) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
        (
            column(|s| s.ray.phi_deg()).into_pyarray(py),
            column(|s| s.ray.theta_deg()).into_pyarray(py),
            column(|s| s.pixel.x).into_pyarray(py),
            column(|s| s.pixel.y).into_pyarray(py),
        )
    }

    /// The samples file's text (the CSV that :meth:`load` reads).
    fn to_csv(&self) -> String {
        self.inner.to_csv()
    }

    /// Writes the samples file (CSV).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        write_bytes(&path, self.inner.to_csv().as_bytes())
    }

    /// ``(width, height)`` of the photos the samples are of, if they say.
    #[getter]
    fn image_size(&self) -> Option<(f64, f64)> {
        self.inner.image_size().map(|s| (s.width, s.height))
    }

    /// Whether the samples are a lens model's exact projections.
    #[getter]
    fn exact(&self) -> bool {
        self.inner.is_exact()
    }

    /// The leave-one-out accuracy report (``lut check --json``) as a dict: ``samples`` (each
    /// with its ``loo_error_px`` and whether it is an ``outlier``), ``summary`` and
    /// ``baseline``. ``smoothing`` as for :meth:`Table.build`.
    #[pyo3(signature = (*, smoothing = None))]
    fn check<'py>(&self, py: Python<'py>, smoothing: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
        let setting = self::smoothing(smoothing, self.inner.is_exact());
        let json = detached(py, || {
            CheckReport::new(&self.inner, setting)
                .map(|r| r.to_json().to_string())
                .map_err(value_error)
        })?;
        py.import("json")?.call_method1("loads", (json,))
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        let size = self
            .inner
            .image_size()
            .map_or(String::new(), |s| format!(", image {s}"));
        let exact = if self.inner.is_exact() { ", exact" } else { "" };
        format!(
            "<fisheye_lut.Samples: {} rays{size}{exact}>",
            self.inner.len()
        )
    }
}
