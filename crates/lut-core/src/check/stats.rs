//! Summaries of sets of errors.

/// Summary statistics of a set of errors, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorSummary {
    /// How many errors.
    pub count: usize,
    /// Mean.
    pub mean_px: f64,
    /// Median.
    pub median_px: f64,
    /// Root mean square.
    pub rms_px: f64,
    /// Largest.
    pub max_px: f64,
}

impl ErrorSummary {
    /// Summarises errors (lengths in pixels).
    pub fn new(errors: &[f64]) -> Self {
        let count = errors.len();
        if count == 0 {
            return Self::default();
        }
        let n = count as f64;
        ErrorSummary {
            count,
            mean_px: errors.iter().sum::<f64>() / n,
            median_px: median(errors).unwrap_or(0.0),
            rms_px: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            max_px: errors.iter().copied().fold(0.0, f64::max),
        }
    }
}

/// The median of a set of numbers; `None` for an empty set.
pub(crate) fn median(values: &[f64]) -> Option<f64> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(sorted[n / 2]),
        _ => Some(0.5 * (sorted[n / 2 - 1] + sorted[n / 2])),
    }
}
