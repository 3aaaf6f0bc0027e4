//! The accuracy report as JSON, as `lut check --json` writes it and the Python package's
//! `Samples.check` returns it (feature `json`).

use serde_json::{Value, json};

use super::{CheckReport, ErrorSummary};
use crate::SmoothingReason;

impl ErrorSummary {
    /// The summary as JSON; `null` figures when there were no errors to summarise.
    pub fn to_json(&self) -> Value {
        if self.count == 0 {
            return json!({
                "count": 0,
                "mean_px": null,
                "median_px": null,
                "rms_px": null,
                "max_px": null,
            });
        }
        json!({
            "count": self.count,
            "mean_px": self.mean_px,
            "median_px": self.median_px,
            "rms_px": self.rms_px,
            "max_px": self.max_px,
        })
    }
}

impl CheckReport {
    /// The whole report as JSON: `samples` (each with its ray, pixel, leave-one-out errors and
    /// whether it is an outlier), `summary` (with the outliers and the smoothing) and
    /// `baseline`.
    pub fn to_json(&self) -> Value {
        let samples: Vec<Value> = self
            .samples
            .iter()
            .map(|s| {
                json!({
                    "line": s.sample.line,
                    "phi_deg": (s.sample.ray.phi_deg() * 1e9).round() / 1e9,
                    "theta_deg": (s.sample.ray.theta_deg() * 1e9).round() / 1e9,
                    "x": s.sample.pixel.x,
                    "y": s.sample.pixel.y,
                    "loo_error_px": s.loo_error_px,
                    "baseline_loo_error_px": s.baseline_loo_error_px,
                    "outlier": s.outlier,
                })
            })
            .collect();
        let mut summary = self.table.to_json();
        summary["outliers"] = json!(self.outliers().count());
        summary["outlier_threshold_px"] = json!(self.outlier_threshold_px);
        let s = &self.smoothing;
        summary["smoothing"] = json!({
            "weight": s.weight,
            "noise_px": s.noise_px,
            "reason": match s.reason {
                SmoothingReason::Chosen => "chosen",
                SmoothingReason::Exact => "exact",
                SmoothingReason::OutOfRange(_) => "sample count out of range",
                _ => "stated",
            },
        });
        json!({
            "samples": samples,
            "summary": summary,
            "baseline": {
                "model": "radial polynomial about a fitted centre, odd powers of phi up to 9",
                "summary": self.baseline.to_json(),
            },
        })
    }
}
