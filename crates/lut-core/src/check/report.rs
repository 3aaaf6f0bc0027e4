//! The accuracy report: leave-one-out errors of the table and of the radial-polynomial
//! baseline, and the outliers.

use crate::check::baseline::RadialPolynomial;
use crate::check::stats::ErrorSummary;
use crate::error::{Error, Result};
use crate::samples::{Sample, Samples};
use crate::table::{
    Fit, OutlierPolicy, Smoothing, SmoothingChoice, Table, TableOptions, decide_smoothing,
};
use nalgebra::Vector2;

/// One sample's line in the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleCheck {
    /// The sample.
    pub sample: Sample,
    /// How far the table built from the other samples puts this ray from where it was
    /// measured, pixels; `None` where no finite prediction could be made. For an outlier, "the
    /// other samples" are the samples that are not outliers. For a smoothed table, the table
    /// built without this sample's measurement keeps its ray as a node, whose value the
    /// neighbours and the smoothing give it (`ARCHITECTURE.md`, "Smoothing").
    pub loo_error_px: Option<f64>,
    /// The same error as a vector, pixels: where the table built from the other samples puts
    /// this ray minus where it was measured (`loo_error_px` is its length); `None` where no
    /// prediction could be made.
    pub loo_residual_px: Option<Vector2<f64>>,
    /// The same for the radial-polynomial baseline.
    pub baseline_loo_error_px: Option<f64>,
    /// Whether the sample was flagged as an outlier.
    pub outlier: bool,
}

/// The leave-one-out report of a set of samples.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Every sample, in input order.
    pub samples: Vec<SampleCheck>,
    /// The table's leave-one-out errors over the samples that are not outliers.
    pub table: ErrorSummary,
    /// The smoothing of the table of the samples that are not outliers, whose leave-one-out
    /// errors these are.
    pub smoothing: SmoothingChoice,
    /// The baseline's leave-one-out errors over the same samples.
    pub baseline: ErrorSummary,
    /// The error above which a sample was flagged, pixels (from the last screening round).
    pub outlier_threshold_px: f64,
    /// The samples are a lens model's exact projections ([`Samples::exact`](crate::Samples::exact)): none is flagged,
    /// and the leave-one-out errors measure the interpolation alone.
    pub exact: bool,
}

impl CheckReport {
    /// Screens the samples for outliers (see `ARCHITECTURE.md`), decides the smoothing of the
    /// table of those that are kept, and measures every sample's leave-one-out error for that
    /// table and for the baseline. Fails only for a stated smoothing the samples cannot take.
    pub fn new(samples: &Samples, smoothing: Smoothing) -> Result<Self> {
        let all = samples.as_slice();
        let screening = crate::table::screen(samples);
        let is_outlier = |i: usize| screening.outliers.binary_search(&i).is_ok();
        let kept: Vec<Sample> = (0..all.len())
            .filter(|&i| !is_outlier(i))
            .map(|i| all[i])
            .collect();
        let decided = match (smoothing, screening.smoothing) {
            (Smoothing::Auto, Some(decided)) => decided,
            _ => decide_smoothing(&kept, samples.is_exact(), smoothing)?,
        };
        let kept_errors = decided.errors.unwrap_or(screening.kept_errors);
        let baseline_loo = baseline_loo_errors(&kept);
        // Outliers are predicted from all the samples that are kept.
        let fit = Fit::smoothed(&kept, decided.choice.weight).ok();
        let mut query = fit.as_ref().map(Fit::query);
        let baseline = RadialPolynomial::fit(&kept);
        let mut kept_pairs = kept_errors.iter().zip(&baseline_loo);
        let checks = all
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let (loo_residual_px, baseline_loo_error_px) = if is_outlier(i) {
                    (
                        query.as_mut().map(|q| q.pixel(s.ray.azimuthal()) - s.pixel),
                        baseline
                            .as_ref()
                            .map(|b| (b.pixel(&s.ray) - s.pixel).norm())
                            .filter(|e| e.is_finite()),
                    )
                } else {
                    let (table, base) = kept_pairs.next().expect("one error per kept sample");
                    (*table, *base)
                };
                SampleCheck {
                    sample: *s,
                    loo_error_px: loo_residual_px.map(|e| e.norm()).filter(|e| e.is_finite()),
                    loo_residual_px,
                    baseline_loo_error_px,
                    outlier: is_outlier(i),
                }
            })
            .collect();
        let table: Vec<f64> = kept_errors
            .iter()
            .flatten()
            .map(|e| e.norm())
            .filter(|e| e.is_finite())
            .collect();
        let baseline: Vec<f64> = baseline_loo.iter().flatten().copied().collect();
        Ok(CheckReport {
            samples: checks,
            table: ErrorSummary::new(&table),
            smoothing: decided.choice,
            baseline: ErrorSummary::new(&baseline),
            outlier_threshold_px: screening.threshold_px,
            exact: samples.is_exact(),
        })
    }

    /// The samples flagged as outliers.
    pub fn outliers(&self) -> impl Iterator<Item = &SampleCheck> {
        self.samples.iter().filter(|s| s.outlier)
    }
}

impl Table {
    /// Builds the table from samples whose outliers and smoothing a [`CheckReport`] of the
    /// same samples has already decided, so neither is decided twice (`options.smoothing` is
    /// the report's, not consulted here; with [`OutlierPolicy::Keep`] the smoothing is decided
    /// again for all the samples).
    pub fn from_report(
        samples: &Samples,
        report: &CheckReport,
        options: &TableOptions,
    ) -> Result<Self> {
        options.check()?;
        let same = report.samples.len() == samples.len()
            && report
                .samples
                .iter()
                .zip(samples.as_slice())
                .all(|(check, sample)| check.sample == *sample);
        if !same {
            return Err(Error::ReportMismatch);
        }
        let outliers: Vec<usize> = match options.outliers {
            OutlierPolicy::Exclude => (0..samples.len())
                .filter(|&i| report.samples[i].outlier)
                .collect(),
            OutlierPolicy::Keep => Vec::new(),
        };
        let smoothing = (options.outliers == OutlierPolicy::Exclude).then_some(report.smoothing);
        Self::build(samples, &outliers, options, smoothing)
    }
}

/// The baseline's leave-one-out error lengths; `None` where there is no finite prediction.
fn baseline_loo_errors(samples: &[Sample]) -> Vec<Option<f64>> {
    RadialPolynomial::leave_one_out(samples)
        .into_iter()
        .map(|e| e.map(|e| e.norm()).filter(|e| e.is_finite()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ideal equidistant lens on the report's grid, with one sample moved 6 px to the right.
    fn samples_with_a_slip() -> (Samples, usize) {
        let mut csv = String::from("# image: 400x400\nphi_deg,theta_deg,x,y\n");
        let mut slipped = 0;
        for phi in (0..=90).step_by(10) {
            for theta in (0..360).step_by(15) {
                if phi == 0 && theta > 0 {
                    continue;
                }
                let (p, t) = (f64::from(phi).to_radians(), f64::from(theta).to_radians());
                let mut x = 199.5 + 120.0 * p * t.cos();
                let y = 199.5 - 120.0 * p * t.sin();
                if (phi, theta) == (40, 120) {
                    x += 6.0;
                    slipped = csv.lines().count() + 1;
                }
                csv += &format!("{phi},{theta},{x},{y}\n");
            }
        }
        (Samples::parse(&csv).unwrap(), slipped)
    }

    #[test]
    fn residual_vectors_point_from_the_measurement_to_the_prediction() {
        let (samples, line) = samples_with_a_slip();
        let report = CheckReport::new(&samples, Smoothing::Auto).unwrap();
        for s in &report.samples {
            let r = s.loo_residual_px.expect("every sample predicted");
            assert!((r.norm() - s.loo_error_px.unwrap()).abs() < 1e-12);
        }
        let slip = report
            .samples
            .iter()
            .find(|s| s.sample.line == Some(line))
            .unwrap();
        assert!(slip.outlier);
        // The others put it 6 px to the left of where it was "measured".
        let r = slip.loo_residual_px.unwrap();
        assert!((r.x + 6.0).abs() < 0.05 && r.y.abs() < 0.05, "{r:?}");
    }
}
