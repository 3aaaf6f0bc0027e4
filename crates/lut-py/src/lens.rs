//! `Lens`: a lens model, given by its parameters or read from a calibration file, and its
//! samples, as `lut samples` makes them: refined until the table they make is the model
//! within lut-core's fidelity, or on a fixed grid.

use lut_core::calibration::{self, Format};
use lut_core::models::{
    DoubleSphere, ExtendedUnified, Fidelity, Ideal, IdealProjection, Intrinsics, KannalaBrandt,
    LensModel, ModelAgreement, ModelKind, OCam, OpenCvPinhole, SampleGrid, Unified,
    faithful_samples, model_agreement, model_samples,
};
use lut_core::rig::Rig;
use lut_core::target::{Target, TargetOptions};
use lut_core::{ImageSize, Table, TableOptions};
use nalgebra::Point2;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

use crate::errors::{detached, file_value_error, read_text, value_error};
use crate::samples::Samples;
use crate::view::named;

/// The model names, as `lut samples --model` spells them.
fn kind(name: &str) -> PyResult<ModelKind> {
    ModelKind::from_name(name).ok_or_else(|| {
        let names: Vec<String> = ModelKind::ALL
            .iter()
            .map(|k| format!("{:?}", k.name()))
            .collect();
        PyValueError::new_err(format!(
            "model={name:?}: expected one of {}",
            names.join(", ")
        ))
    })
}

/// The parameters of a model, as keyword arguments gave them.
struct Parameters<'a> {
    kind: ModelKind,
    focal_px: Option<Vec<f64>>,
    centre: Point2<f64>,
    skew: f64,
    circle_px: Option<f64>,
    fov_deg: Option<f64>,
    k: &'a [f64],
    p: &'a [f64],
    xi: Option<f64>,
    alpha: Option<f64>,
    beta: Option<f64>,
    poly: Option<Vec<f64>>,
    affine: [f64; 3],
}

impl Parameters<'_> {
    fn need(&self, value: Option<f64>, name: &str) -> PyResult<f64> {
        value.ok_or_else(|| {
            PyValueError::new_err(format!("model={:?} needs {name}", self.kind.name()))
        })
    }

    /// `n` coefficients, those not given zero.
    fn coefficients<const N: usize>(&self, values: &[f64], name: &str) -> PyResult<[f64; N]> {
        if values.len() > N {
            return Err(PyValueError::new_err(format!(
                "{name}: model={:?} takes at most {N} values, not {}",
                self.kind.name(),
                values.len()
            )));
        }
        let mut out = [0.0; N];
        out[..values.len()].copy_from_slice(values);
        Ok(out)
    }

    fn focal(&self) -> PyResult<(f64, f64)> {
        match self.focal_px.as_deref() {
            Some(&[f]) => Ok((f, f)),
            Some(&[fx, fy]) => Ok((fx, fy)),
            Some(other) => Err(PyValueError::new_err(format!(
                "focal_px {other:?}: expected F or (FX, FY)"
            ))),
            None => Err(PyValueError::new_err(format!(
                "model={:?} needs focal_px",
                self.kind.name()
            ))),
        }
    }

    fn intrinsics(&self) -> PyResult<Intrinsics> {
        let (fx, fy) = self.focal()?;
        Ok(Intrinsics {
            skew: self.skew,
            ..Intrinsics::new(fx, fy, self.centre.x, self.centre.y)
        })
    }

    fn ideal(&self, projection: IdealProjection) -> PyResult<Box<dyn LensModel>> {
        Ok(match (&self.focal_px, self.circle_px, self.fov_deg) {
            (Some(_), None, None) => {
                let (fx, fy) = self.focal()?;
                if fx != fy {
                    return Err(PyValueError::new_err(
                        "focal_px: an ideal fisheye has one focal length",
                    ));
                }
                Box::new(Ideal::new(projection, fx, self.centre).map_err(value_error)?)
            }
            (None, Some(d), Some(fov)) => Box::new(
                Ideal::from_image_circle(projection, d, fov, self.centre).map_err(value_error)?,
            ),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "model={:?} needs focal_px, or circle_px and fov_deg",
                    self.kind.name()
                )));
            }
        })
    }

    /// The model the parameters describe (lut-core checks their values).
    fn model(&self) -> PyResult<Box<dyn LensModel>> {
        use ModelKind as K;
        let e = value_error;
        Ok(match self.kind {
            K::Equidistant => self.ideal(IdealProjection::Equidistant)?,
            K::Equisolid => self.ideal(IdealProjection::Equisolid)?,
            K::Stereographic => self.ideal(IdealProjection::Stereographic)?,
            K::Orthographic => self.ideal(IdealProjection::Orthographic)?,
            K::KannalaBrandt => Box::new(
                KannalaBrandt::new(self.intrinsics()?, self.coefficients(self.k, "k")?)
                    .map_err(e)?,
            ),
            K::Opencv => Box::new(
                OpenCvPinhole::new(
                    self.intrinsics()?,
                    self.coefficients(self.k, "k")?,
                    self.coefficients(self.p, "p")?,
                    [0.0; 4],
                )
                .map_err(e)?,
            ),
            K::Unified => Box::new(
                Unified::new(
                    self.intrinsics()?,
                    self.need(self.xi, "xi")?,
                    self.coefficients(self.k, "k")?,
                    self.coefficients(self.p, "p")?,
                )
                .map_err(e)?,
            ),
            K::DoubleSphere => Box::new(
                DoubleSphere::new(
                    self.intrinsics()?,
                    self.need(self.xi, "xi")?,
                    self.need(self.alpha, "alpha")?,
                )
                .map_err(e)?,
            ),
            K::Eucm => Box::new(
                ExtendedUnified::new(
                    self.intrinsics()?,
                    self.need(self.alpha, "alpha")?,
                    self.need(self.beta, "beta")?,
                )
                .map_err(e)?,
            ),
            K::Ocam => {
                let poly = self.poly.clone().ok_or_else(|| {
                    PyValueError::new_err("model=\"ocam\" needs poly (OCamCalib's invpol)")
                })?;
                Box::new(OCam::new(poly, self.centre, self.affine).map_err(e)?)
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "model={:?} is not offered here",
                    other.name()
                )));
            }
        })
    }
}

/// A lens model for photos of ``image_size`` ``(width, height)``, given by its parameters (as
/// ``lut samples --model`` takes them) or read from a calibration file
/// (:meth:`from_calibration`). ``model`` is one of ``"equidistant"``, ``"equisolid"``,
/// ``"stereographic"``, ``"orthographic"`` (``focal_px``, or ``circle_px`` and ``fov_deg``),
/// ``"kannala-brandt"`` (``focal_px``, ``k`` k1..k4), ``"opencv"`` (``focal_px``, ``k``
/// k1..k6, ``p`` p1, p2), ``"unified"`` (``xi``, ``k``, ``p``), ``"double-sphere"`` (``xi``,
/// ``alpha``), ``"eucm"`` (``alpha``, ``beta``) or ``"ocam"`` (``poly``, OCamCalib's invpol,
/// and ``affine``). ``focal_px`` is F or ``(FX, FY)``; ``centre`` defaults to the image's
/// centre. Its :meth:`samples` make a table without a measurement.
#[pyclass(module = "fisheye_lut", frozen)]
pub struct Lens {
    model: Box<dyn LensModel>,
    image_size: (u32, u32),
    description: String,
}

#[pymethods]
impl Lens {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (model, image_size, *, focal_px = None, centre = None, skew = 0.0, circle_px = None, fov_deg = None, k = Vec::new(), p = Vec::new(), xi = None, alpha = None, beta = None, poly = None, affine = [1.0, 0.0, 0.0]))]
    fn new(
        model: &str,
        image_size: (u32, u32),
        focal_px: Option<&Bound<'_, PyAny>>,
        centre: Option<(f64, f64)>,
        skew: f64,
        circle_px: Option<f64>,
        fov_deg: Option<f64>,
        k: Vec<f64>,
        p: Vec<f64>,
        xi: Option<f64>,
        alpha: Option<f64>,
        beta: Option<f64>,
        poly: Option<Vec<f64>>,
        affine: [f64; 3],
    ) -> PyResult<Lens> {
        let focal_px = match focal_px {
            None => None,
            Some(f) => Some(match f.extract::<f64>() {
                Ok(v) => vec![v],
                Err(_) => f.extract::<Vec<f64>>()?,
            }),
        };
        let (w, h) = image_size;
        let centre = centre.map_or(
            Point2::new((f64::from(w) - 1.0) / 2.0, (f64::from(h) - 1.0) / 2.0),
            |(x, y)| Point2::new(x, y),
        );
        let kind = kind(model)?;
        let parameters = Parameters {
            kind,
            focal_px,
            centre,
            skew,
            circle_px,
            fov_deg,
            k: &k,
            p: &p,
            xi,
            alpha,
            beta,
            poly,
            affine,
        };
        Ok(Lens {
            model: parameters.model()?,
            image_size,
            description: format!("model {}", kind.name()),
        })
    }

    /// The lens model of a calibration file, as ``lut samples --from`` reads it: a gyroflow
    /// lens profile or Basalt calibration (.json), a Kalibr camchain or camodocal camera file
    /// (.yaml), an OpenCV calibration (.yaml, .yml, .xml), OCamCalib's calib_results.txt.
    /// ``format`` names the format where the file's name does not say it (``"gyroflow"``,
    /// ``"basalt"``, ``"kalibr"``, ``"opencv-yaml"``, ``"opencv-xml"``, ``"camodocal"``,
    /// ``"ocamcalib"``); ``model`` settles an OpenCV file's 4 coefficients
    /// (``"kannala-brandt"`` or ``"opencv"``); ``camera`` picks a Kalibr or Basalt camera
    /// (default cam0); ``image_size`` is needed where the file gives none.
    #[staticmethod]
    #[pyo3(signature = (path, *, format = None, model = None, camera = None, image_size = None))]
    fn from_calibration(
        py: Python<'_>,
        path: PathBuf,
        format: Option<&str>,
        model: Option<&str>,
        camera: Option<&str>,
        image_size: Option<(u32, u32)>,
    ) -> PyResult<Lens> {
        const FORMATS: [(&str, Format); 7] = [
            ("gyroflow", Format::Gyroflow),
            ("basalt", Format::Basalt),
            ("kalibr", Format::Kalibr),
            ("opencv-yaml", Format::OpencvYaml),
            ("opencv-xml", Format::OpencvXml),
            ("camodocal", Format::Camodocal),
            ("ocamcalib", Format::Ocamcalib),
        ];
        let format = format.map(|f| named(f, "format", &FORMATS)).transpose()?;
        let model = model.map(kind).transpose()?;
        let text = read_text(&path)?;
        let cal = detached(py, || {
            calibration::read(&path, &text, model, camera, format)
                .map_err(|e| file_value_error(&path, e))
        })?;
        let size = match (cal.image_size, image_size) {
            (Some(file), Some(given)) if file != given => {
                return Err(PyValueError::new_err(format!(
                    "image_size {given:?}: {} is a calibration of {}x{} images; a calibration \
                     applies to its own image size",
                    path.display(),
                    file.0,
                    file.1
                )));
            }
            (Some(s), _) | (None, Some(s)) => s,
            (None, None) => {
                return Err(PyValueError::new_err(format!(
                    "{} gives no image size: pass image_size=(width, height)",
                    path.display()
                )));
            }
        };
        Ok(Lens {
            model: cal.model,
            image_size: size,
            description: format!("{} ({})", path.display(), cal.description),
        })
    }

    /// ``(width, height)`` of its photos.
    #[getter]
    fn image_size(&self) -> (u32, u32) {
        self.image_size
    }

    /// What the lens is (its model, or its file and what the file held).
    #[getter]
    fn description(&self) -> &str {
        &self.description
    }

    /// The samples of the lens, as ``lut samples`` makes them: refined until the table they
    /// make is the model within 0.01 px RMS and 0.05 px at most, or taken on a ``step``
    /// ``(phi_deg, theta_deg)`` grid (and the frame's edge); none beyond ``max_phi_deg``.
    /// Returns the :class:`Samples` and how the table of them agrees with the model (a dict:
    /// ``rays``, ``rms_px``, ``max_px``, ``missing``, ``invented``, ``meets_fidelity``).
    #[pyo3(signature = (*, step = None, max_phi_deg = None))]
    fn samples<'py>(
        &self,
        py: Python<'py>,
        step: Option<(f64, f64)>,
        max_phi_deg: Option<f64>,
    ) -> PyResult<(Samples, Bound<'py, PyDict>)> {
        sampled(py, self.model.as_ref(), self.image_size, step, max_phi_deg)
    }

    /// A photo of the target (``lut target``'s dot layout, for the grid ``phi_step_deg``,
    /// ``theta_step_deg``, ``phi_max_deg``) lining its tube, taken through this lens: a float32
    /// gray array in 0..1, ``supersampling`` rays a pixel side. For trying :func:`measure`.
    #[pyo3(signature = (*, phi_step_deg = 10.0, theta_step_deg = 15.0, phi_max_deg = 90.0, supersampling = 2))]
    fn render_target<'py>(
        &self,
        py: Python<'py>,
        phi_step_deg: f64,
        theta_step_deg: f64,
        phi_max_deg: f64,
        supersampling: u32,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let target = Target::new(TargetOptions {
            phi_step_deg,
            theta_step_deg,
            phi_max_deg,
            ..TargetOptions::default()
        })
        .map_err(value_error)?;
        let (w, h) = self.image_size;
        let photo = detached(py, || {
            Rig::new(target)
                .render(self.model.as_ref(), w, h, supersampling)
                .map_err(value_error)
        })?;
        Ok(
            Array2::from_shape_vec((h as usize, w as usize), photo.into_raw())
                .expect("one value a pixel")
                .into_pyarray(py),
        )
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.image_size;
        format!("<fisheye_lut.Lens: {}, {w}x{h}>", self.description)
    }
}

/// The samples of `model` for an image of `size`: on the `step` grid, or refined until the
/// table is the model within lut-core's fidelity; and the agreement as a dict.
fn sampled<'py>(
    py: Python<'py>,
    model: &dyn LensModel,
    (w, h): (u32, u32),
    step: Option<(f64, f64)>,
    max_phi_deg: Option<f64>,
) -> PyResult<(Samples, Bound<'py, PyDict>)> {
    let image = ImageSize::new(w, h);
    let fidelity = Fidelity::default();
    let (samples, agreement): (lut_core::Samples, ModelAgreement) = detached(py, || match step {
        Some((phi_step_deg, theta_step_deg)) => {
            let grid = SampleGrid {
                phi_step_deg,
                theta_step_deg,
                max_phi_deg,
            };
            let samples = model_samples(model, image, &grid).map_err(value_error)?;
            let table =
                Table::from_samples(&samples, &TableOptions::default()).map_err(value_error)?;
            let agreement = model_agreement(model, image, max_phi_deg, &table);
            Ok((samples, agreement))
        }
        None => faithful_samples(model, image, max_phi_deg, &fidelity).map_err(value_error),
    })?;
    let report = PyDict::new(py);
    report.set_item("rays", agreement.rays)?;
    report.set_item("rms_px", agreement.rms_px)?;
    report.set_item("max_px", agreement.max_px)?;
    report.set_item("missing", agreement.missing)?;
    report.set_item("invented", agreement.invented)?;
    report.set_item("meets_fidelity", agreement.meets(&fidelity))?;
    Ok((Samples { inner: samples }, report))
}
