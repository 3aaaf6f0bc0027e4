//! The classical alternative the report argued against: one radial polynomial about a fitted
//! centre, `pixel = c + r(phi) (cos theta, -sin theta)` with `r` odd in `phi` up to `phi^9` (the
//! Kannala-Brandt form with one focal length). Used as the baseline of the accuracy report.

use crate::samples::Sample;
use nalgebra::{DMatrix, DVector, Matrix2, Point2, Vector2};

/// Radial powers `phi^1, phi^3, ...` the baseline fits.
const MAX_RADIAL_TERMS: usize = 5;

/// A fitted radial polynomial.
#[derive(Debug, Clone)]
pub(crate) struct RadialPolynomial {
    centre: Point2<f64>,
    coefficients: Vec<f64>,
}

/// Singular values below this are taken as zero.
const SINGULAR_CUTOFF: f64 = 1e-12;

/// How many radial terms a fit to `n` samples takes: 2n equations, the unknowns well below that.
fn term_count(n: usize) -> usize {
    MAX_RADIAL_TERMS.min(n.saturating_sub(2)).max(1)
}

/// The least-squares problem: two rows per sample (x, y), the centre and the radial terms,
/// the columns scaled to unit norm (powers of phi up to the ninth differ by orders of
/// magnitude), and the scales.
fn design(samples: &[Sample]) -> (DMatrix<f64>, DVector<f64>, Vec<f64>) {
    let n = samples.len();
    let terms = term_count(n);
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
    let norms: Vec<f64> = (0..a.ncols())
        .map(|c| a.column(c).norm().max(f64::MIN_POSITIVE))
        .collect();
    for (c, norm) in norms.iter().enumerate() {
        a.column_mut(c).unscale_mut(*norm);
    }
    (a, b, norms)
}

impl RadialPolynomial {
    /// Least-squares fit; `None` for fewer than three samples.
    pub(crate) fn fit(samples: &[Sample]) -> Option<Self> {
        if samples.len() < 3 {
            return None;
        }
        let (a, b, norms) = design(samples);
        let x = a.svd(true, true).solve(&b, SINGULAR_CUTOFF).ok()?;
        let x: Vec<f64> = x.iter().zip(&norms).map(|(x, n)| x / n).collect();
        Some(RadialPolynomial {
            centre: Point2::new(x[0], x[1]),
            coefficients: x[2..].to_vec(),
        })
    }

    /// Every sample's leave-one-out error (the fit of the others' prediction minus the
    /// sample's pixel), from one fit: deleting a sample's two rows from a least-squares problem
    /// turns its residual `e` into `(I - H) ^ -1 e`, with `H = A_i (A'A) ^ -1 A_i'` its 2x2
    /// block of the hat matrix. Small sets, where leaving one out changes the term count, are
    /// refitted. `None` where no prediction can be made.
    pub(crate) fn leave_one_out(samples: &[Sample]) -> Vec<Option<Vector2<f64>>> {
        let n = samples.len();
        let refit = || {
            crate::check::loo::leave_one_out(samples, |others, s| {
                RadialPolynomial::fit(others).map(|b| b.pixel(&s.ray))
            })
        };
        if n < 16 || term_count(n - 1) != term_count(n) {
            return refit();
        }
        let (a, b, _) = design(samples);
        let svd = a.clone().svd(true, true);
        let Ok(x) = svd.solve(&b, SINGULAR_CUTOFF) else {
            return refit();
        };
        let v_t = svd.v_t.as_ref().expect("SVD with V");
        let columns = a.ncols();
        // (A'A)^-1 = V S^-2 V'.
        let mut gram_inverse = DMatrix::<f64>::zeros(columns, columns);
        for (k, &sigma) in svd.singular_values.iter().enumerate() {
            if sigma > SINGULAR_CUTOFF {
                let v = v_t.row(k).transpose();
                gram_inverse += &v * v.transpose() / (sigma * sigma);
            }
        }
        let fitted = &a * &x;
        (0..n)
            .map(|i| {
                let rows = a.rows(2 * i, 2);
                let hat = rows * &gram_inverse * rows.transpose();
                let e = Vector2::new(b[2 * i] - fitted[2 * i], b[2 * i + 1] - fitted[2 * i + 1]);
                let inverse = (Matrix2::identity()
                    - Matrix2::new(hat[(0, 0)], hat[(0, 1)], hat[(1, 0)], hat[(1, 1)]))
                .try_inverse()?;
                Some(-(inverse * e))
            })
            .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Samples;

    /// The one-fit leave-one-out is the refit's, on both shipped sets.
    #[test]
    fn leave_one_out_from_one_fit_is_the_refit() {
        for text in [
            include_str!("../../../../assets/fc-e8-samples.csv"),
            include_str!("../../../../assets/samyang-12mm/samples.csv"),
        ] {
            let samples = Samples::parse(text).unwrap();
            let samples = samples.as_slice();
            let fast = RadialPolynomial::leave_one_out(samples);
            let refit = crate::check::loo::leave_one_out(samples, |others, s| {
                RadialPolynomial::fit(others).map(|b| b.pixel(&s.ray))
            });
            for (a, b) in fast.iter().zip(&refit) {
                let (a, b) = (a.unwrap(), b.unwrap());
                assert!((a - b).norm() < 1e-6, "{a} vs {b}");
            }
        }
    }
}
