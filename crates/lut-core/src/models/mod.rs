//! Lens models: published projections ray -> pixel, to make samples from a calibration or a
//! data sheet instead of a measurement ([`model_samples`]).
//!
//! Every model works in the camera frame of METHOD.md (x right, y down, z forward, as in
//! OpenCV): a ray's direction is [`Ray::direction`]. Where a model's own paper or code uses
//! another frame (OCamCalib), its file says how it is mapped.

mod double_sphere;
mod extended_unified;
mod ideal;
mod kannala_brandt;
mod ocam;
mod opencv;
mod unified;

pub use double_sphere::DoubleSphere;
pub use extended_unified::ExtendedUnified;
pub use ideal::{Ideal, IdealProjection};
pub use kannala_brandt::KannalaBrandt;
pub use ocam::OCam;
pub use opencv::OpenCvPinhole;
pub use unified::Unified;

use crate::error::{Error, Result};
use crate::ray::Ray;
use crate::samples::{ImageSize, Sample, Samples};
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
            return Err(Error::InvalidParameter(format!(
                "focal lengths fx = {}, fy = {} px must be positive",
                self.fx, self.fy
            )));
        }
        if ![self.cx, self.cy, self.skew].iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidParameter(format!(
                "principal point ({}, {}) and skew {} must be finite",
                self.cx, self.cy, self.skew
            )));
        }
        Ok(())
    }

    /// The pixel of normalised coordinates `(x, y)`.
    pub fn pixel(&self, x: f64, y: f64) -> Point2<f64> {
        Point2::new(self.fx * x + self.skew * y + self.cx, self.fy * y + self.cy)
    }
}

/// Fails unless every value is finite; `what` names them.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::InvalidParameter(format!(
            "{what} {values:?} must be finite"
        )))
    }
}

/// The grid of rays [`model_samples`] takes, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleGrid {
    /// Step between rings of constant phi, degrees (phi = 0, step, 2 step, ...).
    pub phi_step_deg: f64,
    /// Step between columns of constant theta, degrees (theta = 0, step, ... below 360).
    pub theta_step_deg: f64,
    /// The largest phi to sample, degrees; `None` for as far as the model images.
    pub max_phi_deg: Option<f64>,
}

impl Default for SampleGrid {
    fn default() -> Self {
        SampleGrid {
            phi_step_deg: 5.0,
            theta_step_deg: 10.0,
            max_phi_deg: None,
        }
    }
}

/// The finest step of the search for where a model's image folds back, radians (0.05 deg).
const FOLD_SEARCH_STEP_RAD: f64 = 0.05 * std::f64::consts::PI / 180.0;

/// The largest phi at azimuth `theta_rad` up to which the model's image moves steadily away
/// from the axis' pixel (a projection that folds back would give rays beyond the fold pixels
/// that belong to other rays): the walk stops at the first step where the distance from the
/// axis' pixel stops growing or the model gives no pixel.
pub fn unfolded_phi_rad<M: LensModel + ?Sized>(model: &M, theta_rad: f64, limit_rad: f64) -> f64 {
    let Some(axis) = model.project(Ray::from_radians(0.0, theta_rad)) else {
        return 0.0;
    };
    let mut last_phi = 0.0;
    let mut last_distance = 0.0;
    let steps = (limit_rad / FOLD_SEARCH_STEP_RAD).ceil() as usize;
    for k in 1..=steps {
        let phi = (k as f64 * FOLD_SEARCH_STEP_RAD).min(limit_rad);
        let Some(p) = model.project(Ray::from_radians(phi, theta_rad)) else {
            return last_phi;
        };
        let distance = (p - axis).norm();
        if distance.partial_cmp(&last_distance) != Some(std::cmp::Ordering::Greater) {
            return last_phi;
        }
        last_phi = phi;
        last_distance = distance;
    }
    limit_rad
}

/// The samples a model predicts on a `grid` of rays, keeping only the rays that land inside an
/// image of `image` size and lie before the model's image folds back (see
/// [`unfolded_phi_rad`]). The samples declare `image` as their image size.
///
/// Fails for steps that are not positive, a grid so fine that it would give more than a
/// million rays, and a model that puts fewer than three rays in the image.
pub fn model_samples<M: LensModel + ?Sized>(
    model: &M,
    image: ImageSize,
    grid: &SampleGrid,
) -> Result<Samples> {
    let SampleGrid {
        phi_step_deg,
        theta_step_deg,
        max_phi_deg,
    } = *grid;
    if !(phi_step_deg > 0.0 && theta_step_deg > 0.0 && phi_step_deg.is_finite()) {
        return Err(Error::InvalidParameter(format!(
            "grid steps phi {phi_step_deg} x theta {theta_step_deg} deg must be positive"
        )));
    }
    if let Some(m) = max_phi_deg
        && !(m > 0.0 && m <= 180.0)
    {
        return Err(Error::InvalidParameter(format!(
            "largest phi {m} deg is outside (0, 180]"
        )));
    }
    let limit_rad = max_phi_deg
        .map_or(f64::INFINITY, f64::to_radians)
        .min(model.max_phi_rad())
        .min(std::f64::consts::PI);
    let rings = (limit_rad.to_degrees() / phi_step_deg).floor() as usize + 1;
    let columns = (360.0 / theta_step_deg).ceil() as usize;
    if rings.saturating_mul(columns) > 1_000_000 {
        return Err(Error::InvalidParameter(format!(
            "grid steps phi {phi_step_deg} x theta {theta_step_deg} deg give more than a million \
             rays"
        )));
    }
    let mut rows = Vec::new();
    for j in 0..columns {
        let theta_deg = j as f64 * theta_step_deg;
        if theta_deg >= 360.0 {
            break;
        }
        let unfolded = unfolded_phi_rad(model, theta_deg.to_radians(), limit_rad);
        for i in 0..rings {
            let phi_deg = i as f64 * phi_step_deg;
            let ray = Ray::from_degrees(phi_deg, theta_deg);
            // A ring exactly at the limit is kept despite rounding in degrees -> radians.
            // Samples hold phi below 180 degrees (the ray straight back has no azimuth).
            if ray.phi_rad > unfolded + 1e-12 || (phi_deg == 0.0 && j > 0) || phi_deg >= 180.0 {
                continue;
            }
            if let Some(pixel) = model.project(ray).filter(|p| image.contains(*p)) {
                rows.push(Sample {
                    ray,
                    pixel,
                    line: 0,
                });
            }
        }
    }
    if rows.len() < 3 {
        return Err(Error::InsufficientSamples(format!(
            "only {} ray(s) of the grid land in the {image} image: is the image size right?",
            rows.len()
        )));
    }
    Ok(Samples::new(rows, Some(image))?.exact())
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

    #[test]
    fn samples_keep_only_rays_in_the_image_and_before_the_limit() {
        // Equidistant, 100 px per radian, centred in 400x300: rays beyond rho = 149.5 px
        // vertically leave the image.
        let lens = Ideal::new(
            IdealProjection::Equidistant,
            100.0,
            Point2::new(199.5, 149.5),
        )
        .unwrap();
        let grid = SampleGrid {
            phi_step_deg: 10.0,
            theta_step_deg: 90.0,
            max_phi_deg: Some(120.0),
        };
        let s = model_samples(&lens, ImageSize::new(400, 300), &grid).unwrap();
        let mut found: Vec<(i64, i64)> = s
            .as_slice()
            .iter()
            .map(|s| {
                (
                    s.ray.phi_deg().round() as i64,
                    s.ray.theta_deg().round() as i64,
                )
            })
            .collect();
        found.sort();
        // Along theta 0 and 180: 100 phi <= 199.5 -> phi <= 114 deg -> 10..110 (and 0 once);
        // along 90 and 270: 100 phi <= 149.5 -> phi <= 85.6 deg -> 10..80.
        let mut expected = vec![(0, 0)];
        for t in [0, 90, 180, 270] {
            let top = if t % 180 == 0 { 110 } else { 80 };
            expected.extend((1..=top / 10).map(|k| (k * 10, t)));
        }
        expected.sort();
        assert_eq!(found, expected);
        for s in s.as_slice() {
            let r = 100.0 * s.ray.phi_rad;
            let t = s.ray.theta_rad;
            assert!(
                (s.pixel - Point2::new(199.5 + r * t.cos(), 149.5 - r * t.sin())).norm() < 1e-9
            );
        }
        assert_eq!(s.image_size(), Some(ImageSize::new(400, 300)));
    }

    #[test]
    fn a_folding_model_stops_at_the_fold() {
        // r = f tan(phi) (1 + k1 r^2) with k1 < 0 peaks where d/dr (r + k1 r^3) = 0:
        // r^2 = -1 / (3 k1); with k1 = -0.12, r = 1.667, phi = atan(1.667) = 59.04 deg.
        let lens = OpenCvPinhole::new(
            Intrinsics::new(100.0, 100.0, 999.5, 999.5),
            [-0.12, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0],
            [0.0; 4],
        )
        .unwrap();
        let fold = unfolded_phi_rad(&lens, 0.3, lens.max_phi_rad()).to_degrees();
        let expected = (1.0f64 / (3.0 * 0.12)).sqrt().atan().to_degrees();
        assert!((fold - expected).abs() < 0.06, "{fold} vs {expected}");
        let grid = SampleGrid {
            phi_step_deg: 5.0,
            theta_step_deg: 30.0,
            max_phi_deg: None,
        };
        let s = model_samples(&lens, ImageSize::new(2000, 2000), &grid).unwrap();
        let top = s
            .as_slice()
            .iter()
            .map(|s| s.ray.phi_deg())
            .fold(0.0, f64::max);
        assert!((top - 55.0).abs() < 1e-9, "{top}");
    }

    #[test]
    fn bad_grids() {
        let lens = Ideal::new(
            IdealProjection::Equidistant,
            100.0,
            Point2::new(199.5, 199.5),
        )
        .unwrap();
        let image = ImageSize::new(400, 400);
        let grid = |p, t| SampleGrid {
            phi_step_deg: p,
            theta_step_deg: t,
            max_phi_deg: None,
        };
        assert!(model_samples(&lens, image, &grid(0.0, 10.0)).is_err());
        assert!(model_samples(&lens, image, &grid(0.001, 0.001)).is_err());
        let e = model_samples(&lens, ImageSize::new(1, 1), &grid(5.0, 5.0)).unwrap_err();
        assert!(e.to_string().contains("land in the 1x1 image"), "{e}");
    }
}
