//! The unified camera model of Mei and Rives (OpenCV's `cv::omnidir`, Kalibr's `omni-radtan`):
//! the unit direction `(X, Y, Z)` is projected as `(x, y) = (X, Y) / (Z + xi)`, then distorted
//! with radial k1, k2 and tangential p1, p2 terms as in OpenCV's pinhole model:
//! `x' = x (1 + k1 r2 + k2 r2^2) + 2 p1 x y + p2 (r2 + 2 x^2)`, likewise `y'`.
//!
//! A ray is imaged while `Z > -w` with `w = min(xi, 1 / xi)` (`Z > 0` for `xi = 0`): beyond that
//! the sphere's projection folds back.

use super::opencv::tangential;
use super::{Intrinsics, LensModel, check_finite, direction};
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;

/// The unified (Mei) model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unified {
    intrinsics: Intrinsics,
    xi: f64,
    k: [f64; 2],
    p: [f64; 2],
}

impl Unified {
    /// The model with `intrinsics` (OpenCV omnidir's `s` is the skew), mirror parameter
    /// `xi >= 0`, radial `k1, k2` and tangential `p1, p2`.
    pub fn new(intrinsics: Intrinsics, xi: f64, k: [f64; 2], p: [f64; 2]) -> Result<Self> {
        intrinsics.check()?;
        if !(xi >= 0.0 && xi.is_finite()) {
            return Err(Error::parameter(
                Parameter::Xi,
                format!("xi = {xi} must be at least 0"),
            ));
        }
        check_finite(Parameter::Distortion, "radial coefficients k1, k2", &k)?;
        check_finite(Parameter::Distortion, "tangential coefficients p1, p2", &p)?;
        Ok(Unified {
            intrinsics,
            xi,
            k,
            p,
        })
    }

    fn limit_z(&self) -> f64 {
        -self.xi.min(1.0 / self.xi)
    }
}

impl LensModel for Unified {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        let (dx, dy, dz) = direction(ray);
        if dz <= self.limit_z() {
            return None;
        }
        let (x, y) = (dx / (dz + self.xi), dy / (dz + self.xi));
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k[0] + r2 * self.k[1]);
        let (tx, ty) = tangential(x, y, self.p);
        Some(self.intrinsics.pixel(x * radial + tx, y * radial + ty))
    }

    fn max_phi_rad(&self) -> f64 {
        // Just inside the open limit.
        self.limit_z().acos() * (1.0 - 1e-12)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xi_one_is_stereographic_and_the_limits() {
        // xi = 1: x = sin(phi) / (cos(phi) + 1) = tan(phi / 2), a stereographic lens with f / 2.
        let lens = Unified::new(
            Intrinsics::new(200.0, 200.0, 0.0, 0.0),
            1.0,
            [0.0; 2],
            [0.0; 2],
        )
        .unwrap();
        let p = lens.project(Ray::from_degrees(120.0, 0.0)).unwrap();
        assert!((p.x - 200.0 * 60f64.to_radians().tan()).abs() < 1e-9 && p.y.abs() < 1e-9);
        assert!((lens.max_phi_rad().to_degrees() - 180.0).abs() < 1e-6);
        // xi = 0.5 sees up to Z > -0.5: phi < 120 degrees; xi = 2 up to Z > -0.5 too.
        for xi in [0.5, 2.0] {
            let lens = Unified::new(
                Intrinsics::new(200.0, 200.0, 0.0, 0.0),
                xi,
                [0.0; 2],
                [0.0; 2],
            )
            .unwrap();
            assert!((lens.max_phi_rad().to_degrees() - 120.0).abs() < 1e-6);
            assert!(lens.project(Ray::from_degrees(119.0, 10.0)).is_some());
            assert!(lens.project(Ray::from_degrees(121.0, 10.0)).is_none());
        }
        assert!(
            Unified::new(
                Intrinsics::new(1.0, 1.0, 0.0, 0.0),
                -0.1,
                [0.0; 2],
                [0.0; 2]
            )
            .is_err()
        );
    }
}
