//! Smoothing the residual of noisy samples.
//!
//! A table that passes through every sample carries the samples' noise into every photo. A
//! smoothed table passes instead through values `s` at the samples that trade closeness to the
//! residual `r` (what the base model leaves of each sample) against roughness:
//!
//! `s = argmin |s - r|^2 + w |D s|^2 = (I + w D'D)^-1 r`, for x and y alike,
//!
//! where row `i` of `D` is the value at sample `i` minus the plane fitted through its natural
//! neighbours' values, taken at sample `i`: zero for a residual linear in the azimuthal plane.
//! Weight 0 is the interpolating table; as `w` grows, the residual tends to a plane and the
//! table to the base model alone.
//!
//! The weight is chosen by leave-one-out: each sample is predicted by the table fitted without
//! its measurement (the base model refitted without it, and the smoothing with no data term at
//! it, so that its node takes the value its neighbours and the penalty give it), for each
//! weight tried ([`weights`]) and as the weight tends to 0. One eigendecomposition of `D'D`
//! gives every sample's prediction at every weight. Only the samples inside the hull count
//! (leaving out one on it measures extrapolation). The weight with the least summed squares
//! wins if it beats the unsmoothed limit by [`SMOOTHING_GAIN`] and the noise it estimates
//! reaches [`NOISE_FLOOR_PX`]; otherwise the table is not smoothed, as for exact samples.

use super::base_model::LeaveOneOutBase;
use super::natural::{Gradients, ResidualField};
use crate::error::{Error, Parameter, Result};
use crate::parallel::map_range;
use crate::samples::Sample;
use nalgebra::{DMatrix, DVector, Matrix3, Point2, Vector2, Vector3};

/// How much a table smooths what the base model leaves of its samples (see
/// `ARCHITECTURE.md`, "Smoothing").
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum Smoothing {
    /// Chosen from the samples by leave-one-out: none where the interpolating table predicts
    /// the samples best (as for exact samples), otherwise the weight that predicts them best.
    /// Sets of fewer than [`SMOOTHING_MIN_SAMPLES`] or more than [`SMOOTHING_MAX_SAMPLES`]
    /// are not smoothed.
    #[default]
    Auto,
    /// None: the table passes through every sample it keeps.
    Off,
    /// This weight of the roughness penalty, finite and above 0.
    Weight(f64),
}

/// The smoothing a table was built with, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothingChoice {
    /// The roughness penalty's weight; 0 for none (the table passes through its samples).
    pub weight: f64,
    /// The noise per coordinate the samples show, pixels, from what the smoothing at `weight`
    /// (or, where that is none, at the best weight tried) leaves of them:
    /// `sqrt(RSS / (2 (n - dof)))` with `dof` the trace of the whole fit's hat matrix. `None`
    /// where no smoothing was tried.
    pub noise_px: Option<f64>,
    /// Why this weight.
    pub reason: SmoothingReason,
}

/// Why a table has the smoothing it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SmoothingReason {
    /// Chosen by leave-one-out ([`Smoothing::Auto`]).
    Chosen,
    /// Stated in the options ([`Smoothing::Off`] or [`Smoothing::Weight`]).
    Stated,
    /// The samples are a model's exact projections ([`Samples::is_exact`](crate::Samples::is_exact)).
    Exact,
    /// Too few or too many samples for the choice ([`SMOOTHING_MIN_SAMPLES`],
    /// [`SMOOTHING_MAX_SAMPLES`]); the count is given.
    OutOfRange(usize),
}

impl SmoothingChoice {
    const fn none(reason: SmoothingReason) -> Self {
        SmoothingChoice {
            weight: 0.0,
            noise_px: None,
            reason,
        }
    }
}

/// Fewer samples than this are not smoothed: the base model's leave-one-out needs its full
/// set of terms with one sample fewer.
pub const SMOOTHING_MIN_SAMPLES: usize = 48;
/// More samples than this are not smoothed: the choice's eigendecomposition grows with the
/// cube of the count (about 1 s at 1,000 on one core).
pub const SMOOTHING_MAX_SAMPLES: usize = 1000;

/// Smoothing is chosen only where it brings the summed squares of the leave-one-out errors of
/// the samples inside the hull below this share of their sum without smoothing (weight 0+):
/// a smaller gain is no sign of noise, and the table then keeps passing through its samples.
const SMOOTHING_GAIN: f64 = 0.95;

/// ...and only where the noise it estimates is at least this, pixels per coordinate. Below a
/// twentieth of a pixel what smoothing could take out is below what a photo shows, and what
/// the leave-one-out sees there is the interpolation's own error between exact samples (the
/// Samyang set, exact to 0.001 px, shows 0.015 px): such a table keeps passing through its
/// samples.
const NOISE_FLOOR_PX: f64 = 0.05;

/// The largest smoothing weight a table takes: 100 times the largest one tried. Past it the
/// table is the smooth base alone whatever the weight, and the solve loses its precision (at
/// 10^20 it fails as if two samples shared a position).
pub const MAX_SMOOTHING_WEIGHT: f64 = 1e9;

/// The weights tried: 10^(k/4) for k = -8..=28, 0.01 to 10^7.
fn weights() -> impl Iterator<Item = f64> {
    (-8..=28).map(|k| 10f64.powf(f64::from(k) / 4.0))
}

/// A smoothing decided for a set of kept samples, with the leave-one-out errors of the table
/// it makes where that is a smoothed one (prediction minus measurement, in the samples' order).
pub(crate) struct Decided {
    pub(crate) choice: SmoothingChoice,
    pub(crate) errors: Option<Vec<Option<Vector2<f64>>>>,
}

/// Decides the smoothing of a table of `kept` (all of them, in order).
pub(crate) fn decide(kept: &[Sample], exact: bool, setting: Smoothing) -> Result<Decided> {
    let n = kept.len();
    let in_range = (SMOOTHING_MIN_SAMPLES..=SMOOTHING_MAX_SAMPLES).contains(&n);
    let none = |reason| Decided {
        choice: SmoothingChoice::none(reason),
        errors: None,
    };
    match setting {
        Smoothing::Auto | Smoothing::Off if exact => Ok(none(SmoothingReason::Exact)),
        Smoothing::Off => Ok(none(SmoothingReason::Stated)),
        Smoothing::Auto if !in_range => Ok(none(SmoothingReason::OutOfRange(n))),
        Smoothing::Weight(w) if !in_range => Err(Error::parameter(
            Parameter::SmoothingWeight,
            format!(
                "smoothing weight {w}: smoothing takes {SMOOTHING_MIN_SAMPLES} to \
             {SMOOTHING_MAX_SAMPLES} samples, and the table keeps {n}"
            ),
        )),
        Smoothing::Weight(w) => {
            let best = LeaveOneOut::new(kept)
                .and_then(|loo| loo.best(std::iter::once(w)))
                .ok_or_else(|| {
                    Error::parameter(
                        Parameter::SmoothingWeight,
                        format!(
                            "smoothing weight {w}: the samples' leave-one-out cannot be computed \
                         (two samples share a position, or one is needed by the base model)"
                        ),
                    )
                })?;
            Ok(Decided {
                choice: SmoothingChoice {
                    weight: w,
                    noise_px: Some(best.noise_px),
                    reason: SmoothingReason::Stated,
                },
                errors: Some(best.errors.into_iter().map(Some).collect()),
            })
        }
        Smoothing::Auto => {
            let Some(loo) = LeaveOneOut::new(kept) else {
                return Ok(none(SmoothingReason::Chosen));
            };
            let (Some(best), Some(unsmoothed)) = (loo.best(weights()), loo.unsmoothed_score())
            else {
                return Ok(none(SmoothingReason::Chosen));
            };
            let smoothed =
                best.score < SMOOTHING_GAIN * unsmoothed && best.noise_px >= NOISE_FLOOR_PX;
            Ok(Decided {
                choice: SmoothingChoice {
                    weight: if smoothed { best.weight } else { 0.0 },
                    noise_px: Some(best.noise_px),
                    reason: SmoothingReason::Chosen,
                },
                errors: smoothed.then(|| best.errors.into_iter().map(Some).collect()),
            })
        }
    }
}

/// The residual values at the samples after smoothing with `weight` (`r` as given at 0):
/// `(I + w D'D)^-1 r`. `None` where the roughness operator cannot be made.
pub(crate) fn smooth(
    field: &ResidualField,
    positions: &[[f64; 2]],
    residuals: &[[f64; 2]],
    weight: f64,
) -> Option<Vec<[f64; 2]>> {
    if weight == 0.0 {
        return Some(residuals.to_vec());
    }
    let n = positions.len();
    let mut a = roughness(field, positions)?;
    a.scale_mut(weight);
    for i in 0..n {
        a[(i, i)] += 1.0;
    }
    let r = DMatrix::from_fn(n, 2, |i, c| residuals[i][c]);
    let s = a.cholesky()?.solve(&r);
    Some((0..n).map(|i| [s[(i, 0)], s[(i, 1)]]).collect())
}

/// `D'D`, with `D` the roughness operator of the module's doc: a row per sample with at least
/// three natural neighbours not all on a line. `None` where two samples share a position (the
/// triangulation then has fewer vertices than samples).
fn roughness(field: &ResidualField, positions: &[[f64; 2]]) -> Option<DMatrix<f64>> {
    let n = positions.len();
    if field.len() != n {
        return None;
    }
    let mut k = DMatrix::<f64>::zeros(n, n);
    for (i, p) in positions.iter().enumerate() {
        let neighbours = field.neighbourhood(i, 1);
        if neighbours.len() < 3 {
            continue;
        }
        // The plane through the neighbours, in offsets scaled by their mean distance so that
        // the normal equations are well conditioned at any spacing.
        let offset = |j: usize| [positions[j][0] - p[0], positions[j][1] - p[1]];
        let spacing = neighbours
            .iter()
            .map(|&j| {
                let d = offset(j);
                d[0].hypot(d[1])
            })
            .sum::<f64>()
            / neighbours.len() as f64;
        let row = |j: usize| {
            let d = offset(j);
            Vector3::new(1.0, d[0] / spacing, d[1] / spacing)
        };
        let normal: Matrix3<f64> = neighbours
            .iter()
            .map(|&j| row(j) * row(j).transpose())
            .sum();
        // Neighbours on one line (or nearly) leave the plane undetermined: no row.
        if normal.determinant() < 1e-9 * (neighbours.len() as f64).powi(3) {
            continue;
        }
        let Some(inverse) = normal.try_inverse() else {
            continue;
        };
        let at_sample = inverse.row(0).transpose();
        let mut entries = vec![(i, 1.0)];
        entries.extend(neighbours.iter().map(|&j| (j, -at_sample.dot(&row(j)))));
        for &(a, va) in &entries {
            for &(b, vb) in &entries {
                k[(a, b)] += va * vb;
            }
        }
    }
    Some(k)
}

/// The best of the weights tried: its weight, its score (the summed squares of the
/// leave-one-out errors of the samples inside the hull), every sample's leave-one-out error
/// vector and the noise estimate.
struct Best {
    weight: f64,
    score: f64,
    errors: Vec<Vector2<f64>>,
    noise_px: f64,
}

/// What the leave-one-out predictions of a smoothed table take from one eigendecomposition.
///
/// With `H = (I + w D'D)^-1 = Q diag(f) Q'`, `f_k = 1 / (1 + w mu_k)`, and the base model's hat
/// matrix `P`, sample `i`'s leave-one-out error is
/// `((s_i - r_i) + ((HP)_ii - P_ii) r_i / (1 - P_ii)) / (1 - H_ii)`: leaving its pixel out moves
/// the base model by `P`'s column `i` times `r_i / (1 - P_ii)` (the rank-one downdate), which
/// moves every residual by as much the other way, and the smoothing without a data term at `i`
/// puts the node at `((H r')_i - H_ii r'_i) / (1 - H_ii)`.
struct LeaveOneOut {
    /// Eigenvectors of `D'D`, one per column, and their squares.
    q: DMatrix<f64>,
    q_squared: DMatrix<f64>,
    mu: DVector<f64>,
    /// `Q' [r T]`: the residuals (two columns), then the base model's terms at the samples.
    q_rt: DMatrix<f64>,
    /// `T (A'A)^-1`, whose rows' dot products with `T`'s give `P`.
    t_g: DMatrix<f64>,
    /// `P_ii`.
    p_diag: DVector<f64>,
    r: DMatrix<f64>,
    /// Whether each sample is inside the samples' convex hull (not on it): only those count
    /// in the choice, since leaving out a sample on the hull measures extrapolation, which no
    /// table does at its own samples.
    inside: Vec<bool>,
    /// The leave-one-out errors as the weight tends to 0: the others' nodes at their
    /// residuals, the left-out node where `|D s|` is least, `-(K r')_i / K_ii` with `K = D'D`;
    /// `None` for a sample in no row of `D`.
    unsmoothed: Vec<Option<Vector2<f64>>>,
}

impl LeaveOneOut {
    fn new(kept: &[Sample]) -> Option<Self> {
        let points: Vec<([f64; 2], Point2<f64>)> =
            kept.iter().map(|s| (s.ray.azimuthal(), s.pixel)).collect();
        let positions: Vec<[f64; 2]> = points.iter().map(|(p, _)| *p).collect();
        let base = LeaveOneOutBase::new(&points).ok()?;
        let n = points.len();
        let r = DMatrix::from_fn(n, 2, |i, c| {
            let e = points[i].1 - base.full().pixel(points[i].0);
            if c == 0 { e.x } else { e.y }
        });
        let residuals: Vec<([f64; 2], [f64; 2])> = (0..n)
            .map(|i| (positions[i], [r[(i, 0)], r[(i, 1)]]))
            .collect();
        let field = ResidualField::new(&residuals, Gradients::Linear).ok()?;
        let k = roughness(&field, &positions)?;
        let (t, t_g) = base.hat_factors(&positions);
        let p_diag = DVector::from_fn(n, |i, _| t.row(i).dot(&t_g.row(i)));
        if !p_diag.iter().all(|&p| p < 1.0 - 1e-9) {
            return None;
        }
        let (k_r, k_t) = (&k * &r, &k * &t);
        let unsmoothed = (0..n)
            .map(|i| {
                let moved = k_t.row(i).dot(&t_g.row(i)) / (1.0 - p_diag[i]);
                let k_r = Vector2::new(k_r[(i, 0)], k_r[(i, 1)]);
                let r = Vector2::new(r[(i, 0)], r[(i, 1)]);
                (k[(i, i)] > 0.0).then(|| -(k_r + r * moved) / k[(i, i)])
            })
            .collect();
        let eigen = k.symmetric_eigen();
        let q = eigen.eigenvectors;
        let inside = (0..n).map(|i| !field.on_hull(i)).collect();
        Some(LeaveOneOut {
            inside,
            unsmoothed,
            q_squared: q.component_mul(&q),
            q_rt: q.tr_mul(&DMatrix::from_fn(n, 2 + t.ncols(), |i, c| {
                if c < 2 { r[(i, c)] } else { t[(i, c - 2)] }
            })),
            mu: eigen.eigenvalues,
            q,
            t_g,
            p_diag,
            r,
        })
    }

    /// The score of [`Best`] as the weight tends to 0; `None` if a sample inside the hull has
    /// no prediction.
    fn unsmoothed_score(&self) -> Option<f64> {
        let inside = self
            .unsmoothed
            .iter()
            .zip(&self.inside)
            .filter(|(_, i)| **i);
        inside.map(|(e, _)| e.map(|e| e.norm_squared())).sum()
    }

    /// The weight of `weights` whose leave-one-out errors have the least sum of squares over
    /// the samples inside the hull; `None` if no weight gives every sample a finite prediction.
    /// The weights are tried in parallel.
    fn best(&self, weights: impl Iterator<Item = f64>) -> Option<Best> {
        let weights: Vec<f64> = weights.collect();
        map_range(weights.len(), |k| self.at(weights[k]))
            .into_iter()
            .flatten()
            .min_by(|a, b| a.score.total_cmp(&b.score))
    }

    /// The leave-one-out errors and the noise estimate at weight `w`; `None` where a prediction
    /// is not finite.
    fn at(&self, w: f64) -> Option<Best> {
        let n = self.r.nrows();
        let f = self.mu.map(|mu| 1.0 / (1.0 + w * mu.max(0.0)));
        // H r and H T in one product: Q diag(f) Q' [r T].
        let mut scaled = self.q_rt.clone();
        for (k, mut row) in scaled.row_iter_mut().enumerate() {
            row *= f[k];
        }
        let h_rt = &self.q * scaled;
        let h_diag = &self.q_squared * &f;
        let mut errors = Vec::with_capacity(n);
        let (mut score, mut rss, mut dof) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let hp_ii = h_rt
                .row(i)
                .columns(2, self.t_g.ncols())
                .dot(&self.t_g.row(i));
            let (h, p) = (h_diag[i], self.p_diag[i]);
            dof += p + h - hp_ii;
            let r = Vector2::new(self.r[(i, 0)], self.r[(i, 1)]);
            let fitted = Vector2::new(h_rt[(i, 0)], h_rt[(i, 1)]) - r;
            rss += fitted.norm_squared();
            let e = (fitted + r * ((hp_ii - p) / (1.0 - p))) / (1.0 - h);
            if self.inside[i] {
                score += e.norm_squared();
            }
            errors.push(e);
        }
        let left = n as f64 - dof;
        (score.is_finite() && left > 0.0).then(|| Best {
            weight: w,
            score,
            errors,
            noise_px: (rss / (2.0 * left)).sqrt(),
        })
    }
}
