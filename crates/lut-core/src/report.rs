//! The accuracy report: leave-one-out errors of the table and of the radial-polynomial
//! baseline, and the outliers.

use crate::baseline::RadialPolynomial;
use crate::fit::Fit;
use crate::loo::{leave_one_out, loo_errors};
use crate::outliers;
use crate::samples::{Sample, Samples};

/// One sample's line in the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleCheck {
    /// The sample.
    pub sample: Sample,
    /// How far the table built from the other samples puts this ray from where it was
    /// measured, pixels. For an outlier, "the other samples" are the samples that are not
    /// outliers.
    pub loo_error_px: f64,
    /// The same for the radial-polynomial baseline.
    pub baseline_loo_error_px: f64,
    /// Whether the sample was flagged as an outlier.
    pub outlier: bool,
}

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
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = count as f64;
        ErrorSummary {
            count,
            mean_px: sorted.iter().sum::<f64>() / n,
            median_px: if count % 2 == 1 {
                sorted[count / 2]
            } else {
                0.5 * (sorted[count / 2 - 1] + sorted[count / 2])
            },
            rms_px: (sorted.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            max_px: sorted[count - 1],
        }
    }
}

/// The leave-one-out report of a set of samples.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Every sample, in input order.
    pub samples: Vec<SampleCheck>,
    /// The table's leave-one-out errors over the samples that are not outliers.
    pub table: ErrorSummary,
    /// The baseline's leave-one-out errors over the same samples.
    pub baseline: ErrorSummary,
    /// The error above which a sample was flagged, pixels (from the last screening round).
    pub outlier_threshold_px: f64,
}

impl CheckReport {
    /// Screens the samples for outliers (see `ARCHITECTURE.md`) and measures every sample's
    /// leave-one-out error for the table and for the baseline.
    pub fn new(samples: &Samples) -> Self {
        let all = samples.as_slice();
        let outlier_idx = outliers::find_outliers(all);
        let kept: Vec<Sample> = all
            .iter()
            .enumerate()
            .filter(|(i, _)| !outlier_idx.contains(i))
            .map(|(_, s)| *s)
            .collect();
        let table_loo = loo_errors(&kept);
        let baseline_loo = baseline_loo_errors(&kept);
        let kept_lengths: Vec<f64> = table_loo
            .iter()
            .map(|e| e.map_or(f64::NAN, |e| e.norm()))
            .collect();
        // Outliers are predicted from all the samples that are kept.
        let fit = Fit::new(&kept).ok();
        let mut query = fit.as_ref().map(Fit::query);
        let baseline = RadialPolynomial::fit(&kept);
        let mut next_kept = 0;
        let checks = all
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let outlier = outlier_idx.contains(&i);
                let (loo, base) = if outlier {
                    (
                        query
                            .as_mut()
                            .map_or(f64::NAN, |q| (q.pixel(s.ray.azimuthal()) - s.pixel).norm()),
                        baseline
                            .as_ref()
                            .map_or(f64::NAN, |b| (b.pixel(&s.ray) - s.pixel).norm()),
                    )
                } else {
                    let k = next_kept;
                    next_kept += 1;
                    (kept_lengths[k], baseline_loo[k])
                };
                SampleCheck {
                    sample: *s,
                    loo_error_px: loo,
                    baseline_loo_error_px: base,
                    outlier,
                }
            })
            .collect();
        let finite = |v: &[f64]| {
            v.iter()
                .copied()
                .filter(|e| e.is_finite())
                .collect::<Vec<_>>()
        };
        CheckReport {
            samples: checks,
            table: ErrorSummary::new(&finite(&kept_lengths)),
            baseline: ErrorSummary::new(&finite(&baseline_loo)),
            outlier_threshold_px: outliers::threshold_px(&finite(&kept_lengths)),
        }
    }

    /// The samples flagged as outliers.
    pub fn outliers(&self) -> impl Iterator<Item = &SampleCheck> {
        self.samples.iter().filter(|s| s.outlier)
    }
}

fn baseline_loo_errors(samples: &[Sample]) -> Vec<f64> {
    leave_one_out(samples, |others, s| {
        RadialPolynomial::fit(others).map(|b| b.pixel(&s.ray))
    })
    .into_iter()
    .map(|e| e.map_or(f64::NAN, |e| e.norm()))
    .collect()
}
