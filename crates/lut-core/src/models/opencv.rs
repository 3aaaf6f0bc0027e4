//! OpenCV's standard pinhole model (`cv::projectPoints`, `cv::calibrateCamera`): radial
//! distortion with the rational terms k1..k6, tangential p1, p2 and thin-prism s1..s4, on the
//! normalised point `(x, y) = (X / Z, Y / Z)`:
//!
//! ```text
//! r2 = x^2 + y^2
//! radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
//! x' = x radial + 2 p1 x y + p2 (r2 + 2 x^2) + s1 r2 + s2 r2^2
//! y' = y radial + p1 (r2 + 2 y^2) + 2 p2 x y + s3 r2 + s4 r2^2
//! ```
//!
//! A pinhole camera sees only rays in front of it (phi < 90 degrees).

use super::{Intrinsics, LensModel, check_finite, direction};
use crate::error::{Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;
use std::f64::consts::FRAC_PI_2;

/// OpenCV's pinhole model with rational, tangential and thin-prism distortion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenCvPinhole {
    intrinsics: Intrinsics,
    k: [f64; 6],
    p: [f64; 2],
    s: [f64; 4],
}

impl OpenCvPinhole {
    /// The model with camera matrix `intrinsics`, radial `k1..k6`, tangential `p1, p2` and
    /// thin-prism `s1..s4` coefficients. OpenCV's distortion vector
    /// `(k1, k2, p1, p2[, k3[, k4, k5, k6[, s1, s2, s3, s4]]])` maps onto these; missing ones
    /// are 0.
    pub fn new(intrinsics: Intrinsics, k: [f64; 6], p: [f64; 2], s: [f64; 4]) -> Result<Self> {
        intrinsics.check()?;
        check_finite(Parameter::Distortion, "radial coefficients k1..k6", &k)?;
        check_finite(Parameter::Distortion, "tangential coefficients p1, p2", &p)?;
        check_finite(Parameter::Distortion, "thin-prism coefficients s1..s4", &s)?;
        Ok(OpenCvPinhole {
            intrinsics,
            k,
            p,
            s,
        })
    }

    /// The model from OpenCV's distortion vector of 4, 5, 8 or 12 values (the 14-value form
    /// with a tilted sensor is not supported).
    pub fn from_opencv(intrinsics: Intrinsics, d: &[f64]) -> Result<Self> {
        if ![4, 5, 8, 12].contains(&d.len()) {
            return Err(crate::Error::parameter(
                Parameter::Distortion,
                format!(
                    "OpenCV's pinhole model takes 4, 5, 8 or 12 distortion coefficients, not {}",
                    d.len()
                ),
            ));
        }
        let at = |i: usize| d.get(i).copied().unwrap_or(0.0);
        Self::new(
            intrinsics,
            [at(0), at(1), at(4), at(5), at(6), at(7)],
            [at(2), at(3)],
            [at(8), at(9), at(10), at(11)],
        )
    }
}

/// The tangential (decentring) terms of the radial-tangential model, shared with the unified
/// model: `(dx, dy)` to add to the radially distorted point.
pub(crate) fn tangential(x: f64, y: f64, p: [f64; 2]) -> (f64, f64) {
    let [p1, p2] = p;
    let r2 = x * x + y * y;
    (
        2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
        p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
    )
}

impl LensModel for OpenCvPinhole {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        let (dx, dy, dz) = direction(ray);
        if dz <= 0.0 || ray.phi_rad >= FRAC_PI_2 {
            return None;
        }
        let (x, y) = (dx / dz, dy / dz);
        let r2 = x * x + y * y;
        let [k1, k2, k3, k4, k5, k6] = self.k;
        let radial =
            (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)));
        let (tx, ty) = tangential(x, y, self.p);
        let [s1, s2, s3, s4] = self.s;
        let xd = x * radial + tx + s1 * r2 + s2 * r2 * r2;
        let yd = y * radial + ty + s3 * r2 + s4 * r2 * r2;
        Some(self.intrinsics.pixel(xd, yd))
    }

    fn max_phi_rad(&self) -> f64 {
        FRAC_PI_2 * (1.0 - 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distortion_vector_layout_and_a_value_by_hand() {
        // Only p1 = 0.01 at the direction (0.3, 0.4, 1): x' = 0.3 + 2 p1 0.12,
        // y' = 0.4 + p1 (0.25 + 0.32).
        let i = Intrinsics::new(100.0, 200.0, 10.0, 20.0);
        let lens = OpenCvPinhole::from_opencv(i, &[0.0, 0.0, 0.01, 0.0]).unwrap();
        let ray = Ray::from_direction(&nalgebra::Vector3::new(0.3, 0.4, 1.0)).unwrap();
        let p = lens.project(ray).unwrap();
        let expected = Point2::new(10.0 + 100.0 * 0.3024, 20.0 + 200.0 * 0.4057);
        assert!((p - expected).norm() < 1e-9, "{p} vs {expected}");
        // k3 is the fifth value, k4 the sixth: with both 1 the radial factor is
        // (1 + r2^3) / (1 + r2), at r2 = 0.25: 1.015625 / 1.25 = 0.8125.
        let lens =
            OpenCvPinhole::from_opencv(i, &[0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0]).unwrap();
        let p = lens.project(ray).unwrap();
        assert!(
            (p - Point2::new(10.0 + 100.0 * 0.3 * 0.8125, 20.0 + 200.0 * 0.4 * 0.8125)).norm()
                < 1e-9
        );
        assert!(lens.project(Ray::from_degrees(95.0, 0.0)).is_none());
        assert!(OpenCvPinhole::from_opencv(i, &[0.0; 14]).is_err());
    }
}
