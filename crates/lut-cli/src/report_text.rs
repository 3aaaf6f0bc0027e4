//! Reports as text and JSON: the leave-one-out summary that `lut build` and `lut check` print,
//! error summaries, and numbers as short as the files' own.

use anyhow::Result;
use lut_core::check::{CheckReport, ErrorSummary, SampleCheck};
use lut_core::{SMOOTHING_MAX_SAMPLES, SMOOTHING_MIN_SAMPLES, SmoothingChoice, SmoothingReason};
use std::io::Write;

/// The summary that `lut build` and `lut check` print: counts, outliers, the table's and the
/// baseline's leave-one-out errors.
pub fn write_summary(report: &CheckReport, out: &mut dyn Write) -> Result<()> {
    let outliers: Vec<&SampleCheck> = report.outliers().collect();
    writeln!(out, "samples: {} distinct rays", report.samples.len())?;
    if report.exact {
        writeln!(
            out,
            "outliers: not screened: the samples are a lens model's exact projections \
             ('# exact' or --exact)"
        )?;
    } else {
        writeln!(
            out,
            "outliers: {} (leave-one-out error above {:.2} px)",
            outliers.len(),
            report.outlier_threshold_px
        )?;
    }
    for s in &outliers {
        writeln!(out, "  {}", describe(s))?;
    }
    writeln!(out, "{}", smoothing_line(&report.smoothing))?;
    writeln!(
        out,
        "leave-one-out error of the {} samples that are not outliers:",
        report.samples.len() - outliers.len()
    )?;
    writeln!(
        out,
        "  table:                        {}",
        summary_line(&report.table)
    )?;
    writeln!(
        out,
        "  radial polynomial (baseline): {}",
        summary_line(&report.baseline)
    )?;
    Ok(())
}

/// The smoothing a table was built with, and the noise estimated, on one line.
pub fn smoothing_line(choice: &SmoothingChoice) -> String {
    let weight = if choice.weight > 0.0 {
        format!("weight {}", short(choice.weight))
    } else {
        "none".to_string()
    };
    let why = match choice.reason {
        SmoothingReason::Chosen if choice.weight > 0.0 => ", chosen by leave-one-out".to_string(),
        SmoothingReason::Chosen => {
            ": the samples show no noise worth smoothing (leave-one-out)".into()
        }
        SmoothingReason::Exact => ": the samples are exact".into(),
        SmoothingReason::OutOfRange(n) => format!(
            ": {n} samples, and the choice takes {SMOOTHING_MIN_SAMPLES} to \
             {SMOOTHING_MAX_SAMPLES} (--smoothing WEIGHT states one)"
        ),
        _ => " (--smoothing)".into(),
    };
    let noise = choice.noise_px.map_or(String::new(), |n| {
        format!("; estimated noise {n:.3} px per coordinate")
    });
    format!("smoothing: {weight}{why}{noise}")
}

/// A positive number to three significant digits, without trailing zeros.
fn short(v: f64) -> String {
    let digits = (2 - v.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// An error summary on one line.
pub fn summary_line(s: &ErrorSummary) -> String {
    if s.count == 0 {
        return "none: too few samples to predict one from the others".into();
    }
    format!(
        "mean {:.3} px, median {:.3} px, rms {:.3} px, max {:.3} px",
        s.mean_px, s.median_px, s.rms_px, s.max_px
    )
}

/// One sample's line: where it was read, its ray and pixel, and its leave-one-out error.
pub fn describe(s: &SampleCheck) -> String {
    let line = s
        .sample
        .line
        .map_or(String::new(), |l| format!("line {l}: "));
    let error = match s.loo_error_px {
        Some(e) => format!("{e:.2} px from where the others put it"),
        None => "too few other samples to predict it".into(),
    };
    format!(
        "{line}phi {} deg, theta {} deg -> ({}, {}): {error}",
        fmt_num(s.sample.ray.phi_deg()),
        fmt_num(s.sample.ray.theta_deg()),
        fmt_num(s.sample.pixel.x),
        fmt_num(s.sample.pixel.y),
    )
}

/// Angles and pixels as short as they can be without losing what a file said.
pub fn fmt_num(v: f64) -> String {
    let rounded = (v * 1e6).round() / 1e6;
    format!("{rounded}")
}
