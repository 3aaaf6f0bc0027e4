//! The classical alternative the report argued against: one radial polynomial about a fitted
//! centre, `pixel = c + r(phi) (cos theta, -sin theta)` with `r` odd in `phi` up to `phi^9` (the
//! Kannala-Brandt form with one focal length). Used as the baseline of the accuracy report.

use crate::samples::Sample;
use nalgebra::{DMatrix, DVector, Point2};

/// Radial powers `phi^1, phi^3, ...` the baseline fits.
const MAX_RADIAL_TERMS: usize = 5;

/// A fitted radial polynomial.
#[derive(Debug, Clone)]
pub(crate) struct RadialPolynomial {
    centre: Point2<f64>,
    coefficients: Vec<f64>,
}

impl RadialPolynomial {
    /// Least-squares fit; `None` for fewer than three samples.
    pub(crate) fn fit(samples: &[Sample]) -> Option<Self> {
        let n = samples.len();
        if n < 3 {
            return None;
        }
        // 2n equations; keep the unknowns well below that.
        let terms = MAX_RADIAL_TERMS.min(n.saturating_sub(2)).max(1);
        let mut a = DMatrix::<f64>::zeros(2 * n, 2 + terms);
        let mut b = DVector::<f64>::zeros(2 * n);
        for (i, s) in samples.iter().enumerate() {
            let (st, ct) = s.ray.theta_rad.sin_cos();
            a[(2 * i, 0)] = 1.0;
            a[(2 * i + 1, 1)] = 1.0;
            for k in 0..terms {
                let r = s.ray.phi_rad.powi(2 * k as i32 + 1);
                a[(2 * i, 2 + k)] = r * ct;
                a[(2 * i + 1, 2 + k)] = -r * st;
            }
            b[2 * i] = s.pixel.x;
            b[2 * i + 1] = s.pixel.y;
        }
        let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
        Some(RadialPolynomial {
            centre: Point2::new(x[0], x[1]),
            coefficients: x.iter().skip(2).copied().collect(),
        })
    }

    /// The model's pixel for a ray.
    pub(crate) fn pixel(&self, ray: &crate::Ray) -> Point2<f64> {
        let r: f64 = self
            .coefficients
            .iter()
            .enumerate()
            .map(|(k, c)| c * ray.phi_rad.powi(2 * k as i32 + 1))
            .sum();
        let (st, ct) = ray.theta_rad.sin_cos();
        Point2::new(self.centre.x + r * ct, self.centre.y - r * st)
    }
}
