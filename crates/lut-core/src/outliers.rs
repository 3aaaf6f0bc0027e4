//! Finding samples that disagree with their neighbours: misreadings and typing slips.

use crate::loo::loo_errors;
use crate::report::median;
use crate::samples::Sample;
use nalgebra::Vector2;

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
    /// The leave-one-out error of every other sample (in order), predicted from the samples
    /// that are not outliers, as the vector prediction minus measurement; `None` where no
    /// prediction could be made.
    pub(crate) kept_errors: Vec<Option<Vector2<f64>>>,
    /// The threshold of the last round, pixels.
    pub(crate) threshold_px: f64,
}

/// The outlier threshold for a set of leave-one-out error lengths, pixels. For errors with
/// independent normal components of deviation `sigma`, lengths follow a Rayleigh law whose
/// median is `sigma sqrt(2 ln 2)`.
fn threshold_px(lengths: &[f64]) -> f64 {
    let finite: Vec<f64> = lengths.iter().copied().filter(|e| e.is_finite()).collect();
    let sigma = median(&finite).unwrap_or(0.0) / (2.0 * std::f64::consts::LN_2).sqrt();
    (OUTLIER_SIGMAS * sigma).max(OUTLIER_FLOOR_PX)
}

/// Screens `samples` for outliers. One slip also pulls the predictions of its neighbours, so
/// the worst sample is removed and the check repeated until none is left above the threshold.
pub(crate) fn screen(samples: &[Sample]) -> Screening {
    let mut remaining: Vec<usize> = (0..samples.len()).collect();
    let mut outliers = Vec::new();
    let limit = (samples.len() as f64 * MAX_OUTLIER_SHARE).floor() as usize;
    loop {
        let subset: Vec<Sample> = remaining.iter().map(|&i| samples[i]).collect();
        let errors = loo_errors(&subset);
        let lengths: Vec<f64> = errors
            .iter()
            .map(|e| e.map_or(f64::NAN, |e| e.norm()))
            .collect();
        let threshold = threshold_px(&lengths);
        let worst = lengths
            .iter()
            .enumerate()
            .filter(|(_, e)| e.is_finite())
            .max_by(|a, b| a.1.total_cmp(b.1));
        match worst {
            Some((i, &length)) if length > threshold && outliers.len() < limit => {
                outliers.push(remaining.remove(i));
            }
            _ => {
                outliers.sort_unstable();
                return Screening {
                    outliers,
                    kept_errors: errors,
                    threshold_px: threshold,
                };
            }
        }
    }
}
