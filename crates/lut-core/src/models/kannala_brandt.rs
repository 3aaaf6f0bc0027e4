//! Kannala-Brandt, OpenCV's fisheye model (`cv::fisheye`), Kalibr's `pinhole-equi`:
//! `theta_d = phi (1 + k1 phi^2 + k2 phi^4 + k3 phi^6 + k4 phi^8)`, and the normalised point
//! `theta_d (cos a, sin a)` where `a` is the direction of the ray in the camera's image plane.
//!
//! OpenCV computes `phi` as `atan(r)` from `(X/Z, Y/Z)`, which is the same for rays in front of
//! the camera; here `phi` is the ray's own angle, so rays beyond 90 degrees are imaged as the
//! model intends (as Kalibr and Basalt do).

use super::{Intrinsics, LensModel, check_finite, direction, unit_in_plane};
use crate::error::{Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;
use std::f64::consts::PI;

/// The Kannala-Brandt (OpenCV fisheye) model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KannalaBrandt {
    intrinsics: Intrinsics,
    k: [f64; 4],
}

impl KannalaBrandt {
    /// The model with camera matrix `intrinsics` and coefficients `k1..k4`. OpenCV's `alpha`
    /// (its skew, as a fraction of fx) is `intrinsics.skew / fx`.
    pub fn new(intrinsics: Intrinsics, k: [f64; 4]) -> Result<Self> {
        intrinsics.check()?;
        check_finite(
            Parameter::Distortion,
            "Kannala-Brandt coefficients k1..k4",
            &k,
        )?;
        Ok(KannalaBrandt { intrinsics, k })
    }
}

impl LensModel for KannalaBrandt {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        let (x, y, _) = direction(ray);
        let p = ray.phi_rad;
        let p2 = p * p;
        let [k1, k2, k3, k4] = self.k;
        let theta_d = p * (1.0 + p2 * (k1 + p2 * (k2 + p2 * (k3 + p2 * k4))));
        let (ux, uy) = unit_in_plane(x, y);
        Some(self.intrinsics.pixel(theta_d * ux, theta_d * uy))
    }

    fn max_phi_rad(&self) -> f64 {
        PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_coefficients_are_equidistant_and_the_polynomial_by_hand() {
        let i = Intrinsics::new(300.0, 300.0, 640.0, 480.0);
        let lens = KannalaBrandt::new(i, [0.0; 4]).unwrap();
        let p = lens.project(Ray::from_degrees(100.0, 0.0)).unwrap();
        assert!((p.x - (640.0 + 300.0 * 100f64.to_radians())).abs() < 1e-9);
        // k1 = 0.1, k4 = -0.01 at phi = 0.5 rad, theta = 270 (down: +y):
        // theta_d = 0.5 (1 + 0.1 * 0.25 - 0.01 * 0.5^8) = 0.51248046875.
        let lens = KannalaBrandt::new(
            Intrinsics::new(300.0, 310.0, 640.0, 480.0),
            [0.1, 0.0, 0.0, -0.01],
        )
        .unwrap();
        let p = lens
            .project(Ray::from_radians(0.5, 1.5 * std::f64::consts::PI))
            .unwrap();
        assert!(
            (p - Point2::new(640.0, 480.0 + 310.0 * 0.512_480_468_75)).norm() < 1e-9,
            "{p}"
        );
    }
}
