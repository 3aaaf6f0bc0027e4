//! `View`: the corrected image's geometry, with the settings of `lut undistort` and
//! `lut export` (`--view`, `--fov`, `--radius`, `--size`, `--mask`, `--yaw/--pitch/--roll`,
//! `--vfov`, `--fisheye`), built by lut-core's `ViewSettings`.

use lut_core::{AnyView, IdealProjection, Mask, Orientation, ViewKind, ViewSettings};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::value_error;

/// The geometry of the corrected image: its ``kind`` (``"perspective"``, ``"cylindrical"``,
/// ``"equirectangular"`` or ``"fisheye"``), its field of view ``fov_deg`` (a panorama's
/// horizontal one), the radius ``radius_px`` W in pixels at which it reaches half that field of
/// view (the canvas is 2W x 2W unless ``size`` ``(width, height)`` says; panoramas take no
/// radius), a panorama's vertical field of view ``vfov_deg`` (default: from ``size``, square
/// pixels), a fisheye view's ``projection`` (``"equidistant"``, ``"equisolid"``,
/// ``"stereographic"``, ``"orthographic"``), ``mask`` (``"none"``, or ``"circle"``: only the
/// disc of radius W), and the virtual camera's ``yaw_deg``, ``pitch_deg`` and ``roll_deg``.
/// These are ``lut undistort``'s view flags; a value out of range raises ``ValueError`` with
/// lut-core's message.
#[pyclass(module = "fisheye_lut", frozen)]
pub struct View {
    pub inner: AnyView,
    settings: ViewSettings,
    /// The radius as given (a panorama with a canvas size needs none).
    radius_px: Option<f64>,
}

#[pymethods]
impl View {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (kind = "perspective", *, fov_deg, radius_px = None, size = None, vfov_deg = None, projection = None, mask = "none", yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0))]
    fn new(
        kind: &str,
        fov_deg: f64,
        radius_px: Option<f64>,
        size: Option<(u32, u32)>,
        vfov_deg: Option<f64>,
        projection: Option<&str>,
        mask: &str,
        yaw_deg: f64,
        pitch_deg: f64,
        roll_deg: f64,
    ) -> PyResult<View> {
        let projection = match projection {
            None => None,
            Some(name) => Some(named(name, "projection", &PROJECTIONS)?),
        };
        let kind = match (named(kind, "kind", &KINDS)?, projection) {
            (ViewKind::Fisheye(default), p) => ViewKind::Fisheye(p.unwrap_or(default)),
            (_, Some(_)) => {
                return Err(PyValueError::new_err(
                    "projection applies to kind=\"fisheye\"",
                ));
            }
            (k, None) => k,
        };
        let radius = match radius_px {
            Some(r) => r,
            None if kind.is_panorama() => 0.0,
            None => {
                return Err(PyValueError::new_err(
                    "radius_px: this view needs its radius W, pixels (only a panorama with a size takes none)",
                ));
            }
        };
        let settings = ViewSettings {
            kind,
            fov_deg,
            vfov_deg,
            radius_px: radius,
            size,
            mask: named(mask, "mask", &MASKS)?,
            orientation: Orientation {
                yaw_deg,
                pitch_deg,
                roll_deg,
            },
        };
        let inner = settings.build().map_err(value_error)?;
        Ok(View {
            inner,
            settings,
            radius_px,
        })
    }

    /// The corrected image's ``(width, height)``.
    #[getter]
    fn size(&self) -> (u32, u32) {
        lut_core::View::size(&self.inner)
    }

    /// The settings as a dict of this class's keyword arguments: ``View(**v.settings())`` is
    /// the same view (this is how a view is pickled, e.g. to Dask workers).
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.settings;
        let d = PyDict::new(py);
        let (kind, projection) = match s.kind {
            ViewKind::Fisheye(p) => ("fisheye", Some(name_of(p, &PROJECTIONS))),
            k => (name_of(k, &KINDS), None),
        };
        d.set_item("kind", kind)?;
        d.set_item("fov_deg", s.fov_deg)?;
        d.set_item("radius_px", self.radius_px)?;
        d.set_item("size", s.size)?;
        d.set_item("vfov_deg", s.vfov_deg)?;
        d.set_item("projection", projection)?;
        d.set_item("mask", name_of(s.mask, &MASKS))?;
        d.set_item("yaw_deg", s.orientation.yaw_deg)?;
        d.set_item("pitch_deg", s.orientation.pitch_deg)?;
        d.set_item("roll_deg", s.orientation.roll_deg)?;
        Ok(d)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let settings = self.settings(py)?;
        let parts: Vec<String> = settings
            .iter()
            .filter(|(_, v)| !v.is_none())
            .map(|(k, v)| Ok(format!("{k}={}", v.repr()?)))
            .collect::<PyResult<_>>()?;
        Ok(format!("View({})", parts.join(", ")))
    }
}

/// The names of the view kinds (a fisheye's projection set apart).
const KINDS: [(&str, ViewKind); 4] = [
    ("perspective", ViewKind::Perspective),
    ("cylindrical", ViewKind::Cylindrical),
    ("equirectangular", ViewKind::Equirectangular),
    ("fisheye", ViewKind::Fisheye(IdealProjection::Equidistant)),
];

/// The names of the fisheye view's projections.
const PROJECTIONS: [(&str, IdealProjection); 4] = [
    ("equidistant", IdealProjection::Equidistant),
    ("equisolid", IdealProjection::Equisolid),
    ("stereographic", IdealProjection::Stereographic),
    ("orthographic", IdealProjection::Orthographic),
];

/// The names of the masks, as `--mask` spells them.
const MASKS: [(&str, Mask); 2] = [("none", Mask::Full), ("circle", Mask::Circle)];

/// The option `name` names among `options`; an unknown name is a `ValueError` listing them.
pub fn named<T: Copy>(name: &str, what: &str, options: &[(&str, T)]) -> PyResult<T> {
    options
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<String> = options.iter().map(|(n, _)| format!("{n:?}")).collect();
            PyValueError::new_err(format!(
                "{what}={name:?}: expected one of {}",
                names.join(", ")
            ))
        })
}

/// The name of `value` among `options`.
fn name_of<T: PartialEq>(value: T, options: &[(&'static str, T)]) -> &'static str {
    options
        .iter()
        .find(|(_, v)| *v == value)
        .map_or("?", |(n, _)| n)
}
