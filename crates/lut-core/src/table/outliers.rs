//! Finding samples that disagree with their neighbours: misreadings and typing slips.

use super::base_model::LeaveOneOutBase;
use super::fit::Fit;
use super::smoothing::{Decided, Smoothing, decide};
use crate::check::loo::leave_one_out_at;
use crate::check::stats::median;
use crate::parallel::map_range;
use crate::samples::{Sample, Samples};
use nalgebra::{Point2, Vector2};

/// Leave-one-out errors of the table's fit (base model plus residual interpolation): each
/// sample predicted by the fit of all the others, minus its pixel.
///
/// Refitting without each sample costs a triangulation and a least-squares fit of all the
/// others, so the whole grows with the square of the sample count. Leaving one sample out only
/// changes the base model by a rank-one correction ([`LeaveOneOutBase`]) and the triangulation
/// near the sample: the prediction at a sample's ray uses its natural neighbours in the others'
/// triangulation (its own neighbours now) and their gradients, which come from their own
/// neighbours; all lie within two edges of it (three for a sample on the hull, whose prediction
/// uses the hull beyond). So each prediction is made on the triangulation of that
/// neighbourhood alone, with the residuals of the corrected base model: the same fit, near the
/// sample, as the whole refit, for a cost that does not grow with the sample count. Small sets,
/// and sets whose term count would change without a sample, are refitted whole.
pub(crate) fn loo_errors(samples: &[Sample]) -> Vec<Option<Vector2<f64>>> {
    let all: Vec<usize> = (0..samples.len()).collect();
    loo_errors_at(samples, &all)
}

/// [`loo_errors`] of the samples at `indices` only, in that order.
fn loo_errors_at(samples: &[Sample], indices: &[usize]) -> Vec<Option<Vector2<f64>>> {
    local_loo_errors(samples, indices).unwrap_or_else(|| refit_loo_errors(samples, indices))
}

/// Below this many samples, leave-one-out refits the whole fit each time.
const LOCAL_LOO_FROM: usize = 48;

fn local_loo_errors(samples: &[Sample], indices: &[usize]) -> Option<Vec<Option<Vector2<f64>>>> {
    if samples.len() < LOCAL_LOO_FROM {
        return None;
    }
    let points: Vec<([f64; 2], Point2<f64>)> = samples
        .iter()
        .map(|s| (s.ray.azimuthal(), s.pixel))
        .collect();
    let base = LeaveOneOutBase::new(&points).ok()?;
    let fit = Fit::with_base(base.full().clone(), &points).ok()?;
    if fit.residual.len() != points.len() {
        return None;
    }
    Some(map_range(indices.len(), |k| {
        let i = indices[k];
        let (p, pixel) = points[i];
        let Some(base) = base.without(p, pixel) else {
            let others: Vec<Sample> = (0..samples.len())
                .filter(|&j| j != i)
                .map(|j| samples[j])
                .collect();
            let fit = Fit::new(&others).ok()?;
            return Some(fit.query().pixel(p) - pixel);
        };
        let depth = if fit.residual.on_hull(i) { 3 } else { 2 };
        let near: Vec<([f64; 2], Point2<f64>)> = fit
            .residual
            .neighbourhood(i, depth)
            .into_iter()
            .map(|k| points[k])
            .collect();
        let local = Fit::with_base(base, &near).ok()?;
        Some(local.query().pixel(p) - pixel)
    }))
}

/// Leave-one-out errors by refitting without each sample at `indices`: the definition, for
/// small sets.
fn refit_loo_errors(samples: &[Sample], indices: &[usize]) -> Vec<Option<Vector2<f64>>> {
    leave_one_out_at(samples, indices, |others, s| {
        let fit = Fit::new(others).ok()?;
        Some(fit.query().pixel(s.ray.azimuthal()))
    })
}

/// A sample is an outlier when its leave-one-out error exceeds this many robust standard
/// deviations of all the samples' errors...
pub const OUTLIER_SIGMAS: f64 = 6.0;
/// ...and this many pixels (so that exact, synthetic samples, whose errors are tiny, do not
/// flag the ones where the table extrapolates).
pub const OUTLIER_FLOOR_PX: f64 = 1.5;
/// At most this share of the samples is ever flagged: past it, the samples are noisy rather
/// than slipped, and leaving them out would hide that.
const MAX_OUTLIER_SHARE: f64 = 0.1;

/// The result of screening a set of samples.
pub(crate) struct Screening {
    /// Indices of the outliers, ascending.
    pub(crate) outliers: Vec<usize>,
    /// The leave-one-out error of every other sample (in order) for the table through them
    /// (not smoothed), predicted from the samples that are not outliers, as the vector
    /// prediction minus measurement; `None` where no prediction could be made.
    pub(crate) kept_errors: Vec<Option<Vector2<f64>>>,
    /// The threshold of the last round, pixels.
    pub(crate) threshold_px: f64,
    /// The smoothing [`Smoothing::Auto`] decides for the samples that are not outliers (the
    /// last round's), so that the table and the report need not decide it again.
    pub(crate) smoothing: Option<Decided>,
}

/// The outlier threshold for a set of leave-one-out error lengths, pixels. For errors with
/// independent normal components of deviation `sigma`, lengths follow a Rayleigh law whose
/// median is `sigma sqrt(2 ln 2)`.
fn threshold_px(lengths: &[f64]) -> f64 {
    let finite: Vec<f64> = lengths.iter().copied().filter(|e| e.is_finite()).collect();
    let sigma = median(&finite).unwrap_or(0.0) / (2.0 * std::f64::consts::LN_2).sqrt();
    (OUTLIER_SIGMAS * sigma).max(OUTLIER_FLOOR_PX)
}

/// Screens `samples` for outliers: samples whose leave-one-out error is over the threshold and
/// whose neighbours are better predicted without them. One slip also pulls the predictions of
/// its neighbours, so the worst such sample is removed and the check repeated until none is left.
/// The errors are those of the table the remaining samples make, smoothed where they are noisy
/// (so that the threshold is made for the noise, not for the noise the interpolation passes
/// on). Exact samples (a model's projections) are measured once and none is removed.
pub(crate) fn screen(samples: &Samples) -> Screening {
    let exact = samples.is_exact();
    let samples = samples.as_slice();
    let mut remaining: Vec<usize> = (0..samples.len()).collect();
    let mut outliers = Vec::new();
    let limit = if exact {
        0
    } else {
        (samples.len() as f64 * MAX_OUTLIER_SHARE).floor() as usize
    };
    loop {
        let subset: Vec<Sample> = remaining.iter().map(|&i| samples[i]).collect();
        let interpolant = loo_errors(&subset);
        // Judged by the smoothed table's errors where the samples are noisy enough to be
        // smoothed (never exact ones), else by the table's through every sample.
        let smoothing = decide(&subset, exact, Smoothing::Auto).ok();
        let errors = smoothing
            .as_ref()
            .and_then(|d| d.errors.clone())
            .unwrap_or_else(|| interpolant.clone());
        let lengths: Vec<f64> = errors
            .iter()
            .map(|e| e.map_or(f64::NAN, |e| e.norm()))
            .collect();
        let threshold = threshold_px(&lengths);
        let slip = if outliers.len() < limit {
            worst_slip(&subset, &interpolant, &lengths, threshold)
        } else {
            None
        };
        match slip {
            Some(i) => outliers.push(remaining.remove(i)),
            None => {
                outliers.sort_unstable();
                return Screening {
                    outliers,
                    kept_errors: interpolant,
                    threshold_px: threshold,
                    smoothing,
                };
            }
        }
    }
}

/// A sample over the threshold is a slip only if leaving it out brings the leave-one-out
/// errors of its natural neighbours, summed, below this share of what they are with it.
const SLIP_GAIN: f64 = 0.8;

/// The sample whose leave-one-out error (`lengths`) is the largest over `threshold` that its
/// neighbours are better predicted without ([`neighbours_gain`], from the interpolating
/// table's leave-one-out errors `interpolant`), if any.
fn worst_slip(
    samples: &[Sample],
    interpolant: &[Option<Vector2<f64>>],
    lengths: &[f64],
    threshold: f64,
) -> Option<usize> {
    let mut over: Vec<usize> = (0..lengths.len())
        .filter(|&i| lengths[i] > threshold)
        .collect();
    if over.is_empty() {
        return None;
    }
    over.sort_by(|&a, &b| lengths[b].total_cmp(&lengths[a]));
    let fit = Fit::new(samples).ok();
    over.into_iter().find(|&i| {
        fit.as_ref()
            .and_then(|fit| neighbours_gain(samples, fit, i, interpolant))
            .is_none_or(|gain| gain < SLIP_GAIN)
    })
}

/// How much better sample `i`'s natural neighbours are predicted without it: the sum of their
/// leave-one-out error lengths once `i` is left out as well, over that sum with it (`errors`).
///
/// A large leave-one-out error alone does not tell a slip from a true sample that is hard to
/// predict (a wide gap, strong curvature near a fold): both stand out from a threshold made for
/// measurement noise. What tells them apart is what the sample does to its neighbours. A slip
/// pulls their predictions towards it, so leaving it out helps them (the FC-E8's slips: 0.11 to
/// 0.26). A true sample is evidence for them, so leaving it out widens their gaps too and does
/// not help (a model's exact samples: above 1 nearly everywhere). `None` where it cannot be
/// told (positions shared by two samples).
fn neighbours_gain(
    samples: &[Sample],
    fit: &Fit,
    i: usize,
    errors: &[Option<Vector2<f64>>],
) -> Option<f64> {
    if fit.residual.len() != samples.len() {
        return None;
    }
    let neighbours = fit.residual.neighbourhood(i, 1);
    let others: Vec<Sample> = (0..samples.len())
        .filter(|&j| j != i)
        .map(|j| samples[j])
        .collect();
    let moved: Vec<usize> = neighbours
        .iter()
        .map(|&j| if j > i { j - 1 } else { j })
        .collect();
    let without = loo_errors_at(&others, &moved);
    let (mut with_sum, mut without_sum) = (0.0, 0.0);
    for (&j, e) in neighbours.iter().zip(&without) {
        if let (Some(a), Some(b)) = (errors[j], e) {
            with_sum += a.norm();
            without_sum += b.norm();
        }
    }
    (with_sum > 0.0).then(|| without_sum / with_sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Samples;

    const FC_E8: &str = include_str!("../../../../assets/fc-e8-samples.csv");
    const SAMYANG: &str = include_str!("../../../../assets/samyang-12mm/samples.csv");

    /// The local leave-one-out is the refit's: every sample's error on both shipped sets, and
    /// the outliers the screening finds.
    #[test]
    fn local_leave_one_out_is_the_refit() {
        for text in [FC_E8, SAMYANG] {
            let samples = Samples::parse(text).unwrap();
            let samples = samples.as_slice();
            let all: Vec<usize> = (0..samples.len()).collect();
            let local = local_loo_errors(samples, &all).expect("large enough for the local path");
            let refit = refit_loo_errors(samples, &all);
            let mut worst = 0f64;
            for (a, b) in local.iter().zip(&refit) {
                let (a, b) = (a.unwrap(), b.unwrap());
                worst = worst.max((a - b).norm());
            }
            assert!(worst < 1e-4, "{worst}");
        }
    }
}
