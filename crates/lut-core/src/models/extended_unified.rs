//! The extended unified camera model (Khomenko, Stackhouse and Swinkels, "An Enhanced Unified
//! Camera Model", RA-L 2016; Basalt's and Kalibr's `eucm`):
//!
//! ```text
//! d = sqrt(beta (x^2 + y^2) + z^2)
//! u = fx x / (alpha d + (1 - alpha) z) + cx,  likewise v with fy, y, cy
//! ```
//!
//! With `beta = 1` it is the unified model with `xi = alpha / (1 - alpha)` and focal lengths
//! `f / (1 - alpha)`. The model is used up to the angle where the normalised radius
//! `sin(phi) / (alpha d + (1 - alpha) cos(phi))` stops growing (found once, on a 0.01-degree
//! walk and refined by bisection on the derivative's sign), or the denominator reaches 0.

use super::{Intrinsics, LensModel, direction};
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;
use std::f64::consts::PI;

/// The extended unified (EUCM) model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtendedUnified {
    intrinsics: Intrinsics,
    alpha: f64,
    beta: f64,
    max_phi_rad: f64,
}

impl ExtendedUnified {
    /// The model with `intrinsics`, `alpha` in [0, 1] and `beta > 0`.
    pub fn new(intrinsics: Intrinsics, alpha: f64, beta: f64) -> Result<Self> {
        intrinsics.check()?;
        if !(0.0..=1.0).contains(&alpha) {
            return Err(Error::parameter(
                Parameter::Alpha,
                format!("EUCM alpha = {alpha} must be in [0, 1]"),
            ));
        }
        if !(beta > 0.0 && beta.is_finite()) {
            return Err(Error::parameter(
                Parameter::Beta,
                format!("EUCM beta = {beta} must be positive"),
            ));
        }
        let mut model = ExtendedUnified {
            intrinsics,
            alpha,
            beta,
            max_phi_rad: PI,
        };
        model.max_phi_rad = model.find_limit();
        Ok(model)
    }

    /// The normalised radius at `phi`, if the denominator is positive.
    fn radius(&self, phi: f64) -> Option<f64> {
        let (s, c) = phi.sin_cos();
        let d = (self.beta * s * s + c * c).sqrt();
        let denom = self.alpha * d + (1.0 - self.alpha) * c;
        (denom > 0.0).then(|| s / denom)
    }

    fn find_limit(&self) -> f64 {
        let step = 0.01f64.to_radians();
        let grows = |a: f64, b: f64| match (self.radius(a), self.radius(b)) {
            (Some(ra), Some(rb)) => rb > ra,
            _ => false,
        };
        let mut phi = 0.0;
        while phi + step < PI {
            if !grows(phi, phi + step) {
                // The limit lies in [phi, phi + step]: bisect on "still growing".
                let (mut lo, mut hi) = (phi, phi + step);
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    // The sign of the derivative at mid (the radius is flat near a fold).
                    if grows(mid - 1e-7, mid + 1e-7) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return lo;
            }
            phi += step;
        }
        PI * (1.0 - 1e-12)
    }
}

impl LensModel for ExtendedUnified {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        if ray.phi_rad > self.max_phi_rad {
            return None;
        }
        let (x, y, z) = direction(ray);
        let d = (self.beta * (x * x + y * y) + z * z).sqrt();
        let denom = self.alpha * d + (1.0 - self.alpha) * z;
        if denom <= 0.0 {
            return None;
        }
        Some(self.intrinsics.pixel(x / denom, y / denom))
    }

    fn max_phi_rad(&self) -> f64 {
        self.max_phi_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::Unified;

    #[test]
    fn beta_one_is_the_unified_model() {
        let (alpha, f) = (0.6, 250.0);
        let eucm = ExtendedUnified::new(Intrinsics::new(f, f, 320.0, 240.0), alpha, 1.0).unwrap();
        let xi = alpha / (1.0 - alpha);
        let fm = f / (1.0 - alpha);
        let mei = Unified::new(
            Intrinsics::new(fm, fm, 320.0, 240.0),
            xi,
            [0.0; 2],
            [0.0; 2],
        )
        .unwrap();
        // The unified model with xi = 1.5 images up to Z > -1 / xi: phi < 131.8 degrees.
        assert!(
            (eucm.max_phi_rad() - mei.max_phi_rad()).abs() < 1e-6,
            "{} vs {}",
            eucm.max_phi_rad().to_degrees(),
            mei.max_phi_rad().to_degrees()
        );
        for (phi, theta) in [(0.0, 0.0), (30.0, 45.0), (80.0, 200.0), (120.0, 300.0)] {
            let ray = Ray::from_degrees(phi, theta);
            let (a, b) = (eucm.project(ray).unwrap(), mei.project(ray).unwrap());
            assert!((a - b).norm() < 1e-9, "{phi} {theta}: {a} vs {b}");
        }
    }

    #[test]
    fn by_hand_with_beta() {
        // Direction (0.6, 0, 0.8), alpha 0.5, beta 2: d = sqrt(0.72 + 0.64), u = x / (0.5 d + 0.4).
        let lens = ExtendedUnified::new(Intrinsics::new(100.0, 100.0, 0.0, 0.0), 0.5, 2.0).unwrap();
        let ray = Ray::from_direction(&nalgebra::Vector3::new(0.6, 0.0, 0.8)).unwrap();
        let p = lens.project(ray).unwrap();
        assert!((p.x - 100.0 * 0.6 / (0.5 * 1.36f64.sqrt() + 0.4)).abs() < 1e-9);
        assert!(ExtendedUnified::new(Intrinsics::new(1.0, 1.0, 0.0, 0.0), 0.5, 0.0).is_err());
    }
}
