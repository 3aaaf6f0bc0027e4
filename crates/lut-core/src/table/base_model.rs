//! The smooth base model under the table: a least-squares fit of the samples that carries the
//! lens' overall shape, so that the natural-neighbour interpolation only has to bend a small,
//! smooth residual (see `ARCHITECTURE.md`, "The table").
//!
//! The model is linear in its coefficients. Each image coordinate is a sum of the terms below,
//! written in the azimuthal plane `(u, v) = (phi cos theta, phi sin theta)` (radians), where every
//! term is a polynomial in `u` and `v` and so has no seam at theta = 0/360 and no kink at the pole:
//!
//! - `1` (the centre);
//! - `phi^k cos theta`, `phi^k sin theta` for odd `k` up to 9: the radial projection function of
//!   any rotationally symmetric lens (it is odd in `phi`), with the focal lengths, skew and axis
//!   rotation of an affine camera matrix, since x and y get coefficients of their own;
//! - `phi^k`, `phi^k cos 2 theta`, `phi^k sin 2 theta` for even `k` up to 6: the tangential
//!   (decentring) distortion of the Brown-Conrady, OpenCV and Mei models, which is
//!   `rho^2 (2 q + conj(q) e^(2 i theta))` in complex form, and the first-order effect of a tilt
//!   between the lens axis and the target.
//!
//! Terms are taken in that order of importance, as many as the sample count supports (at most one
//! per two samples, in whole groups), so a handful of samples still gets a sound affine base.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, Matrix2, Point2};

/// How many terms the full basis has.
pub(crate) const TERM_COUNT: usize = 20;

/// Term counts at which a group of terms is complete (the centre; each odd power's cos/sin pair;
/// each even power's three terms). A fit takes whole groups only, so x and y are treated alike.
const GROUP_ENDS: [usize; 9] = [1, 3, 5, 8, 10, 13, 15, 18, 20];

/// The basis functions at an azimuthal-plane point, in order of importance.
fn terms(p: [f64; 2]) -> [f64; TERM_COUNT] {
    let [u, v] = p;
    let r2 = u * u + v * v; // phi^2
    let c2 = u * u - v * v; // phi^2 cos 2 theta
    let s2 = 2.0 * u * v; // phi^2 sin 2 theta
    let r4 = r2 * r2;
    let r6 = r4 * r2;
    let r8 = r4 * r4;
    [
        1.0,
        u,
        v,
        r2 * u,
        r2 * v,
        r2,
        c2,
        s2,
        r4 * u,
        r4 * v,
        r4,
        r2 * c2,
        r2 * s2,
        r6 * u,
        r6 * v,
        r6,
        r4 * c2,
        r4 * s2,
        r8 * u,
        r8 * v,
    ]
}

/// How many terms a fit to `n` samples uses: whole groups, at most one term per two samples,
/// at least the affine three.
fn term_count(n: usize) -> usize {
    GROUP_ENDS
        .iter()
        .copied()
        .filter(|&end| end <= n / 2)
        .max()
        .unwrap_or(3)
        .max(3)
}

/// A fitted base model: `pixel(u, v) = sum_j c_j t_j(u, v)` for x and for y.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BaseModel {
    coef_x: Vec<f64>,
    coef_y: Vec<f64>,
}

impl BaseModel {
    /// Least-squares fit to azimuthal-plane points and their pixels.
    pub(crate) fn fit(points: &[([f64; 2], Point2<f64>)]) -> Result<Self> {
        Ok(Design::new(points)?.solve()?.0)
    }

    /// Rebuilds a model from stored coefficients.
    pub(crate) fn from_coefficients(coef_x: Vec<f64>, coef_y: Vec<f64>) -> Result<Self> {
        if coef_x.len() != coef_y.len() || coef_x.is_empty() || coef_x.len() > TERM_COUNT {
            return Err(Error::BadTableFile(format!(
                "base model has {} x and {} y coefficients (expected the same number, 1 to {TERM_COUNT})",
                coef_x.len(),
                coef_y.len()
            )));
        }
        Ok(BaseModel { coef_x, coef_y })
    }

    /// The coefficients for x and for y.
    pub(crate) fn coefficients(&self) -> (&[f64], &[f64]) {
        (&self.coef_x, &self.coef_y)
    }

    /// The model's pixel at an azimuthal-plane point.
    pub(crate) fn pixel(&self, p: [f64; 2]) -> Point2<f64> {
        let t = terms(p);
        let dot = |c: &[f64]| c.iter().zip(&t).map(|(c, t)| c * t).sum::<f64>();
        Point2::new(dot(&self.coef_x), dot(&self.coef_y))
    }

    /// The Jacobian determinant of `(u, v) -> pixel` at `p`. The projection of a real lens
    /// never folds, so this keeps one sign over the lens' field.
    pub(crate) fn jacobian_det(&self, p: [f64; 2]) -> f64 {
        jacobian(|q| self.pixel(q), p).determinant()
    }
}

/// The least-squares problem of a fit: the terms at every point (columns scaled to unit norm, so
/// that the SVD's cut-off treats them alike) and the pixels.
struct Design {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    norms: Vec<f64>,
}

impl Design {
    fn new(points: &[([f64; 2], Point2<f64>)]) -> Result<Self> {
        let n = points.len();
        let count = term_count(n);
        if n < 3 {
            return Err(Error::InsufficientSamples(format!(
                "{n} samples: the base model needs at least 3"
            )));
        }
        let mut a = DMatrix::<f64>::zeros(n, count);
        let mut b = DMatrix::<f64>::zeros(n, 2);
        for (row, (p, px)) in points.iter().enumerate() {
            let t = terms(*p);
            for (col, value) in t[..count].iter().enumerate() {
                a[(row, col)] = *value;
            }
            b[(row, 0)] = px.x;
            b[(row, 1)] = px.y;
        }
        let norms: Vec<f64> = (0..count)
            .map(|c| a.column(c).norm().max(f64::MIN_POSITIVE))
            .collect();
        for (c, norm) in norms.iter().enumerate() {
            a.column_mut(c).unscale_mut(*norm);
        }
        Ok(Design { a, b, norms })
    }

    /// The fitted model, and the SVD it came from.
    fn solve(self) -> Result<(BaseModel, nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>)> {
        let svd = self.a.svd(true, true);
        let solution = svd
            .solve(&self.b, SINGULAR_CUTOFF)
            .map_err(|e| Error::InsufficientSamples(format!("base model fit failed: {e}")))?;
        let count = self.norms.len();
        let coef = |axis: usize| -> Vec<f64> {
            (0..count)
                .map(|c| solution[(c, axis)] / self.norms[c])
                .collect()
        };
        Ok((
            BaseModel {
                coef_x: coef(0),
                coef_y: coef(1),
            },
            svd,
        ))
    }
}

/// Singular values of the scaled design below this are taken as zero.
const SINGULAR_CUTOFF: f64 = 1e-10;

/// The base models of a set of points with each point left out in turn, from one fit: the
/// least-squares solution without point `i` is the full one less a rank-one correction,
/// `c - G a_i e_i / (1 - a_i' G a_i)`, with `G = (A'A)^-1`, `a_i` the terms at the point and
/// `e_i` what the full fit leaves there.
pub(crate) struct LeaveOneOutBase {
    full: BaseModel,
    /// `(A'A)^-1` in the unscaled coefficients.
    gram_inverse: DMatrix<f64>,
    /// Whether leaving one point out fits as many terms as the full set (otherwise the
    /// correction does not apply and [`LeaveOneOutBase::without`] is `None`).
    same_terms: bool,
}

impl LeaveOneOutBase {
    pub(crate) fn new(points: &[([f64; 2], Point2<f64>)]) -> Result<Self> {
        let design = Design::new(points)?;
        let norms = design.norms.clone();
        let (full, svd) = design.solve()?;
        let v_t = svd.v_t.as_ref().expect("SVD with V");
        let count = norms.len();
        let mut gram_inverse = DMatrix::<f64>::zeros(count, count);
        for (k, &sigma) in svd.singular_values.iter().enumerate() {
            if sigma <= SINGULAR_CUTOFF {
                continue;
            }
            let v = v_t.row(k);
            for r in 0..count {
                for c in 0..count {
                    gram_inverse[(r, c)] += v[r] * v[c] / (sigma * sigma * norms[r] * norms[c]);
                }
            }
        }
        Ok(LeaveOneOutBase {
            full,
            gram_inverse,
            same_terms: term_count(points.len() - 1) == count,
        })
    }

    /// The full fit.
    pub(crate) fn full(&self) -> &BaseModel {
        &self.full
    }

    /// The base model's hat matrix in two factors: the terms at `points` (one row each) and
    /// the same rows times `(A'A)^-1`, so that entry `(j, i)` of the hat matrix (how much the
    /// fit at point `j` moves with the pixel at point `i`) is the dot product of row `j` of the
    /// first and row `i` of the second.
    pub(crate) fn hat_factors(&self, points: &[[f64; 2]]) -> (DMatrix<f64>, DMatrix<f64>) {
        let count = self.full.coef_x.len();
        let mut t = DMatrix::<f64>::zeros(points.len(), count);
        for (row, p) in points.iter().enumerate() {
            let values = terms(*p);
            for (col, v) in values[..count].iter().enumerate() {
                t[(row, col)] = *v;
            }
        }
        let tg = &t * &self.gram_inverse;
        (t, tg)
    }

    /// The fit without the point at `p` whose pixel is `pixel`; `None` where the correction does
    /// not apply (fewer terms without it, or a point the fit cannot do without).
    pub(crate) fn without(&self, p: [f64; 2], pixel: Point2<f64>) -> Option<BaseModel> {
        if !self.same_terms {
            return None;
        }
        let count = self.full.coef_x.len();
        let t = terms(p);
        let a = nalgebra::DVector::from_column_slice(&t[..count]);
        let g_a = &self.gram_inverse * &a;
        let leverage = a.dot(&g_a);
        if leverage.is_nan() || leverage >= 1.0 - 1e-9 {
            return None;
        }
        let e = pixel - self.full.pixel(p);
        let scale = |e: f64| e / (1.0 - leverage);
        let (sx, sy) = (scale(e.x), scale(e.y));
        Some(BaseModel {
            coef_x: (0..count)
                .map(|k| self.full.coef_x[k] - g_a[k] * sx)
                .collect(),
            coef_y: (0..count)
                .map(|k| self.full.coef_y[k] - g_a[k] * sy)
                .collect(),
        })
    }
}

/// The Jacobian of a map from the azimuthal plane to pixels, by central differences.
pub(crate) fn jacobian(mut f: impl FnMut([f64; 2]) -> Point2<f64>, p: [f64; 2]) -> Matrix2<f64> {
    let h = 1e-7;
    let du = (f([p[0] + h, p[1]]) - f([p[0] - h, p[1]])) / (2.0 * h);
    let dv = (f([p[0], p[1] + h]) - f([p[0], p[1] - h])) / (2.0 * h);
    Matrix2::from_columns(&[du, dv])
}
