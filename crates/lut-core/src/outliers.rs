//! Finding samples that disagree with their neighbours: misreadings and typing slips.

use crate::loo::loo_errors;
use crate::samples::Sample;

/// A sample is an outlier when its leave-one-out error exceeds this many robust standard
/// deviations of all the samples' errors...
pub const OUTLIER_SIGMAS: f64 = 6.0;
/// ...and this many pixels (so that exact, synthetic samples, whose errors are tiny, do not
/// flag the ones where the table extrapolates).
pub const OUTLIER_FLOOR_PX: f64 = 1.5;
/// At most this share of the samples is ever flagged: past it, the samples are noisy rather
/// than slipped, and leaving them out would hide that.
const MAX_OUTLIER_SHARE: f64 = 0.1;

/// The robust standard deviation (per axis) of 2-D errors of the given lengths: for errors
/// with independent normal components, lengths follow a Rayleigh law whose median is
/// `sigma * sqrt(2 ln 2)`.
pub(crate) fn robust_sigma(lengths: &[f64]) -> f64 {
    let mut sorted: Vec<f64> = lengths.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = match sorted.len() {
        0 => return 0.0,
        n if n % 2 == 1 => sorted[n / 2],
        n => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    };
    median / (2.0 * std::f64::consts::LN_2).sqrt()
}

/// The outlier threshold for a set of leave-one-out error lengths, pixels.
pub(crate) fn threshold_px(lengths: &[f64]) -> f64 {
    (OUTLIER_SIGMAS * robust_sigma(lengths)).max(OUTLIER_FLOOR_PX)
}

/// Indices of the outliers among `samples`. One slip also pulls the predictions of its
/// neighbours, so the worst sample is removed and the check repeated until none is left above
/// the threshold.
pub(crate) fn find_outliers(samples: &[Sample]) -> Vec<usize> {
    let mut remaining: Vec<usize> = (0..samples.len()).collect();
    let mut outliers = Vec::new();
    let limit = (samples.len() as f64 * MAX_OUTLIER_SHARE).floor() as usize;
    while outliers.len() < limit {
        let subset: Vec<Sample> = remaining.iter().map(|&i| samples[i]).collect();
        let lengths: Vec<f64> = loo_errors(&subset)
            .into_iter()
            .map(|e| e.map_or(0.0, |e| e.norm()))
            .collect();
        let threshold = threshold_px(&lengths);
        let Some((worst, &length)) = lengths.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))
        else {
            break;
        };
        if length <= threshold {
            break;
        }
        outliers.push(remaining.remove(worst));
    }
    outliers.sort_unstable();
    outliers
}
