//! The double sphere model (Usenko, Demmel and Cremers, "The Double Sphere Camera Model",
//! 3DV 2018; Basalt's and Kalibr's `ds`), equations (40)-(45) of the paper:
//!
//! ```text
//! d1 = |(x, y, z)|,  d2 = |(x, y, xi d1 + z)|
//! u = fx x / (alpha d2 + (1 - alpha) (xi d1 + z)) + cx,  likewise v with fy, y, cy
//! valid where z > -w2 d1,  w2 = (w1 + xi) / sqrt(2 w1 xi + xi^2 + 1),
//! w1 = alpha / (1 - alpha) if alpha <= 0.5, else (1 - alpha) / alpha
//! ```

use super::{Intrinsics, LensModel, direction};
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;

/// The double sphere model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleSphere {
    intrinsics: Intrinsics,
    xi: f64,
    alpha: f64,
}

impl DoubleSphere {
    /// The model with `intrinsics`, `xi` (finite) and `alpha` in [0, 1].
    pub fn new(intrinsics: Intrinsics, xi: f64, alpha: f64) -> Result<Self> {
        intrinsics.check()?;
        if !xi.is_finite() {
            return Err(Error::parameter(
                Parameter::Xi,
                format!("double sphere xi = {xi} must be finite"),
            ));
        }
        if !(0.0..=1.0).contains(&alpha) {
            return Err(Error::parameter(
                Parameter::Alpha,
                format!("double sphere alpha = {alpha} must be in [0, 1]"),
            ));
        }
        Ok(DoubleSphere {
            intrinsics,
            xi,
            alpha,
        })
    }

    fn w2(&self) -> f64 {
        let a = self.alpha;
        let w1 = if a <= 0.5 {
            a / (1.0 - a)
        } else {
            (1.0 - a) / a
        };
        let xi = self.xi;
        (w1 + xi) / (2.0 * w1 * xi + xi * xi + 1.0).sqrt()
    }
}

impl LensModel for DoubleSphere {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        let (x, y, z) = direction(ray);
        let d1 = 1.0; // the direction is a unit vector
        if z <= -self.w2() * d1 {
            return None;
        }
        let k = self.xi * d1 + z;
        let d2 = (x * x + y * y + k * k).sqrt();
        let denom = self.alpha * d2 + (1.0 - self.alpha) * k;
        if denom <= 0.0 {
            return None;
        }
        Some(self.intrinsics.pixel(x / denom, y / denom))
    }

    fn max_phi_rad(&self) -> f64 {
        (-self.w2()).clamp(-1.0, 1.0).acos() * (1.0 - 1e-12)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_formula_by_hand() {
        // Direction (0.6, 0, 0.8), xi = 0.5, alpha = 0.5: d1 = 1, xi d1 + z = 1.3,
        // d2 = sqrt(0.36 + 1.69) = sqrt(2.05), denominator 0.5 sqrt(2.05) + 0.65.
        let lens =
            DoubleSphere::new(Intrinsics::new(300.0, 300.0, 640.0, 512.0), 0.5, 0.5).unwrap();
        let ray = Ray::from_direction(&nalgebra::Vector3::new(0.6, 0.0, 0.8)).unwrap();
        let p = lens.project(ray).unwrap();
        let u = 640.0 + 300.0 * 0.6 / (0.5 * 2.05f64.sqrt() + 0.65);
        assert!((p - Point2::new(u, 512.0)).norm() < 1e-9, "{p}");
        // w1 = 1, w2 = 1.5 / sqrt(2.25) = 1 > any -z: the whole sphere but the back pole.
        assert!((lens.max_phi_rad().to_degrees() - 180.0).abs() < 1e-6);
        // alpha = 0.6, xi = -0.2 (a typical calibration): w1 = 2/3,
        // w2 = (2/3 - 0.2) / sqrt(-0.2667 + 0.04 + 1) = 0.4667 / 0.8794.
        let lens =
            DoubleSphere::new(Intrinsics::new(300.0, 300.0, 640.0, 512.0), -0.2, 0.6).unwrap();
        let w2 = (2.0 / 3.0 - 0.2) / (1.0 - 0.8 / 3.0 + 0.04f64).sqrt();
        assert!((lens.max_phi_rad() - (-w2).acos()).abs() < 1e-9);
        assert!(DoubleSphere::new(Intrinsics::new(1.0, 1.0, 0.0, 0.0), 0.0, 1.5).is_err());
    }
}
