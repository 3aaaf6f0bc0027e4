//! Lens models: published projections ray -> pixel, to make samples from a calibration or a
//! data sheet instead of a measurement ([`model_samples`]).
//!
//! Every model works in the camera frame of METHOD.md (x right, y down, z forward, as in
//! OpenCV): a ray's direction is [`Ray::direction`]. Where a model's own paper or code uses
//! another frame (OCamCalib), its file says how it is mapped.

mod digital_lens;
mod double_sphere;
mod extended_unified;
mod ideal;
mod kannala_brandt;
mod kind;
mod ocam;
mod opencv;
mod sampling;
mod unified;

pub use digital_lens::{DigitalLens, WithDigitalLens};
pub use double_sphere::DoubleSphere;
pub use extended_unified::ExtendedUnified;
pub use ideal::{Ideal, IdealProjection};
pub use kannala_brandt::KannalaBrandt;
pub use kind::ModelKind;
pub use ocam::OCam;
pub use opencv::OpenCvPinhole;
pub use sampling::{
    Fidelity, ModelAgreement, SampleGrid, faithful_samples, model_agreement, model_samples,
    unfolded_phi_rad,
};
pub use unified::Unified;

use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;

/// A lens model: where each ray lands in the image.
pub trait LensModel: std::fmt::Debug + Send + Sync {
    /// The pixel where `ray` lands (possibly off the image); `None` for a ray the model does
    /// not image (behind a pinhole camera, outside a model's valid region).
    fn project(&self, ray: Ray) -> Option<Point2<f64>>;

    /// The largest angle from the axis that the model can image at all, radians (for a
    /// pinhole model just under pi / 2). [`model_samples`] also stops each azimuth where the
    /// image of the rays folds back, which may come earlier.
    fn max_phi_rad(&self) -> f64;
}

/// A model that images no ray beyond `max_phi_rad` from the axis: a calibration's own limit
/// (gyroflow's `radial_distortion_limit`, a bound on `tan(phi)`), past which its model is not
/// to be used.
#[derive(Debug)]
pub struct Capped {
    model: Box<dyn LensModel>,
    max_phi_rad: f64,
}

impl Capped {
    /// `model` up to `max_phi_rad`, which must be in (0, pi].
    pub fn new(model: Box<dyn LensModel>, max_phi_rad: f64) -> Result<Self> {
        if !(max_phi_rad > 0.0 && max_phi_rad <= std::f64::consts::PI) {
            return Err(Error::parameter(
                Parameter::ModelLimit,
                format!(
                    "a model's limit of {} deg is outside (0, 180]",
                    max_phi_rad.to_degrees()
                ),
            ));
        }
        Ok(Capped { model, max_phi_rad })
    }
}

impl LensModel for Capped {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        (ray.phi_rad <= self.max_phi_rad)
            .then(|| self.model.project(ray))
            .flatten()
    }

    fn max_phi_rad(&self) -> f64 {
        self.max_phi_rad.min(self.model.max_phi_rad())
    }
}

/// The focal lengths, principal point and skew shared by most models:
/// `u = fx x + skew y + cx`, `v = fy y + cy` for a model's normalised coordinates `(x, y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (`(0, 0)` the centre of the top-left pixel).
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Skew, pixels (OpenCV's `K[0][1]`; 0 for most calibrations).
    pub skew: f64,
}

impl Intrinsics {
    /// Intrinsics without skew.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        Intrinsics {
            fx,
            fy,
            cx,
            cy,
            skew: 0.0,
        }
    }

    /// Fails unless the focal lengths are positive and everything is finite.
    pub fn check(&self) -> Result<()> {
        if !(self.fx > 0.0 && self.fy > 0.0 && self.fx.is_finite() && self.fy.is_finite()) {
            return Err(Error::parameter(
                Parameter::FocalLength,
                format!(
                    "focal lengths fx = {}, fy = {} px must be positive",
                    self.fx, self.fy
                ),
            ));
        }
        if ![self.cx, self.cy, self.skew].iter().all(|v| v.is_finite()) {
            return Err(Error::parameter(
                Parameter::PrincipalPoint,
                format!(
                    "principal point ({}, {}) and skew {} must be finite",
                    self.cx, self.cy, self.skew
                ),
            ));
        }
        Ok(())
    }

    /// The pixel of normalised coordinates `(x, y)`.
    pub fn pixel(&self, x: f64, y: f64) -> Point2<f64> {
        Point2::new(self.fx * x + self.skew * y + self.cx, self.fy * y + self.cy)
    }
}

/// Fails unless every value is finite; `what` names them, `parameter` says what they are.
pub(crate) fn check_finite(parameter: Parameter, what: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::parameter(
            parameter,
            format!("{what} {values:?} must be finite"),
        ))
    }
}

/// Unit direction components `(x, y, z)` of a ray in the camera frame.
pub(crate) fn direction(ray: Ray) -> (f64, f64, f64) {
    let d = ray.direction();
    (d.x, d.y, d.z)
}

/// `atan2` of the azimuth in the camera's image plane, for models that work radially.
pub(crate) fn unit_in_plane(x: f64, y: f64) -> (f64, f64) {
    let r = x.hypot(y);
    if r == 0.0 { (0.0, 0.0) } else { (x / r, y / r) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ImageSize;

    /// A model's bad parameters say which parameter they are, so that a front end names its own
    /// flag without repeating the checks.
    #[test]
    fn errors_name_their_parameter() {
        fn which<T>(r: Result<T>) -> Parameter {
            match r.map(|_| ()).unwrap_err() {
                Error::Parameter { parameter, .. } => parameter,
                e => panic!("not a parameter error: {e}"),
            }
        }
        let good = Intrinsics::new(300.0, 300.0, 50.0, 50.0);
        let bad_focal = Intrinsics::new(0.0, 300.0, 50.0, 50.0);
        let bad_centre = Intrinsics::new(300.0, 300.0, f64::NAN, 50.0);
        assert_eq!(
            which(Unified::new(bad_focal, 1.0, [0.0; 2], [0.0; 2])),
            Parameter::FocalLength
        );
        assert_eq!(
            which(DoubleSphere::new(bad_centre, 0.0, 0.5)),
            Parameter::PrincipalPoint
        );
        assert_eq!(
            which(Unified::new(good, -1.0, [0.0; 2], [0.0; 2])),
            Parameter::Xi
        );
        assert_eq!(which(DoubleSphere::new(good, f64::NAN, 0.5)), Parameter::Xi);
        assert_eq!(which(DoubleSphere::new(good, 0.0, 1.5)), Parameter::Alpha);
        assert_eq!(which(ExtendedUnified::new(good, 0.5, 0.0)), Parameter::Beta);
        assert_eq!(
            which(KannalaBrandt::new(good, [f64::INFINITY, 0.0, 0.0, 0.0])),
            Parameter::Distortion
        );
        let centre = nalgebra::Point2::new(50.0, 50.0);
        let circle = |d, fov| Ideal::from_image_circle(IdealProjection::Equisolid, d, fov, centre);
        assert_eq!(which(circle(-1.0, 180.0)), Parameter::ImageCircle);
        assert_eq!(which(circle(100.0, 400.0)), Parameter::FieldOfView);
        let lens = Ideal::new(IdealProjection::Equidistant, 30.0, centre).unwrap();
        assert_eq!(
            which(Capped::new(Box::new(lens), 4.0)),
            Parameter::ModelLimit
        );
        let grid = |phi_step_deg, max_phi_deg| SampleGrid {
            phi_step_deg,
            theta_step_deg: 10.0,
            max_phi_deg,
        };
        let image = ImageSize::new(100, 100);
        assert_eq!(
            which(model_samples(&lens, image, &grid(0.0, None))),
            Parameter::GridStep
        );
        assert_eq!(
            which(model_samples(&lens, image, &grid(5.0, Some(200.0)))),
            Parameter::MaxPhi
        );
        assert_eq!(
            which(crate::PhiLimit::from_degrees(&[1.0, 2.0])),
            Parameter::ModelLimit
        );
    }
}
