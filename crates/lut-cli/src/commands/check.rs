//! `lut check`: the leave-one-out report.

use anyhow::{Context, Result};
use lut_core::{CheckReport, ErrorSummary, SampleCheck, Table, TableOptions};
use serde_json::{Value, json};
use std::io::Write;

use super::{control, plot};
use crate::cli::CheckArgs;
use crate::files::{check_output, note_slow_screening, read_samples};

/// How many of the largest errors among the samples that are not outliers the text report lists.
const WORST_LISTED: usize = 10;

pub fn run(args: &CheckArgs, out: &mut dyn Write) -> Result<()> {
    let Some(samples_path) = &args.samples else {
        return control::run(args, out);
    };
    let samples = read_samples(samples_path)?;
    // Before the long work: the plot's destination and photo.
    let plot_setup = match &args.plot {
        Some(path) => {
            let mut inputs = vec![samples_path.as_path()];
            inputs.extend(args.image.as_deref());
            check_output(path, &inputs)?;
            Some(plot::Setup::new(
                path,
                args.image.as_deref(),
                args.arrow_scale,
            )?)
        }
        None => None,
    };
    note_slow_screening(samples_path, &samples, false, &mut std::io::stderr().lock())?;
    let report = CheckReport::new(&samples);
    let plotted = match plot_setup {
        Some(setup) => {
            let table = Table::from_report(&samples, &report, &TableOptions::default())
                .with_context(|| format!("cannot build a table from {}", samples_path.display()))?;
            let title = format!("lut check {}", samples_path.display());
            Some(setup.write(&samples, &report, &table, &title)?)
        }
        None => None,
    };
    if args.json {
        let mut value = to_json(&report);
        if let Some(p) = &plotted {
            value["plot"] = json!({
                "file": p.path.display().to_string(),
                "width": p.width,
                "height": p.height,
                "arrow_scale": p.arrow_scale,
            });
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
    } else {
        write_summary(&report, out)?;
        let mut kept: Vec<(&SampleCheck, f64)> = report
            .samples
            .iter()
            .filter(|s| !s.outlier)
            .filter_map(|s| Some((s, s.loo_error_px?)))
            .collect();
        kept.sort_by(|a, b| b.1.total_cmp(&a.1));
        writeln!(
            out,
            "largest leave-one-out errors of the samples that are not outliers:"
        )?;
        for (s, _) in kept.iter().take(WORST_LISTED) {
            writeln!(out, "  {}", describe(s))?;
        }
        if let Some(p) = &plotted {
            writeln!(
                out,
                "plot: {} ({}x{}, residual arrows magnified {}x)",
                p.path.display(),
                p.width,
                p.height,
                p.arrow_scale
            )?;
        }
    }
    Ok(())
}

/// The summary that `lut build` and `lut check` print: counts, outliers, the table's and the
/// baseline's leave-one-out errors.
pub fn write_summary(report: &CheckReport, out: &mut dyn Write) -> Result<()> {
    let outliers: Vec<&SampleCheck> = report.outliers().collect();
    writeln!(out, "samples: {} distinct rays", report.samples.len())?;
    if report.exact {
        writeln!(
            out,
            "outliers: not screened: the samples are a lens model's exact projections \
             ('# exact')"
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

pub fn summary_line(s: &ErrorSummary) -> String {
    if s.count == 0 {
        return "none: too few samples to predict one from the others".into();
    }
    format!(
        "mean {:.3} px, median {:.3} px, rms {:.3} px, max {:.3} px",
        s.mean_px, s.median_px, s.rms_px, s.max_px
    )
}

fn describe(s: &SampleCheck) -> String {
    let line = if s.sample.line > 0 {
        format!("line {}: ", s.sample.line)
    } else {
        String::new()
    };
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

/// A summary as JSON; `null` figures when there were no errors to summarise.
pub fn summary_json(s: &ErrorSummary) -> Value {
    if s.count == 0 {
        return json!({
            "count": 0,
            "mean_px": null,
            "median_px": null,
            "rms_px": null,
            "max_px": null,
        });
    }
    json!({
        "count": s.count,
        "mean_px": s.mean_px,
        "median_px": s.median_px,
        "rms_px": s.rms_px,
        "max_px": s.max_px,
    })
}

fn to_json(report: &CheckReport) -> Value {
    let samples: Vec<Value> = report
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
    let mut summary = summary_json(&report.table);
    summary["outliers"] = json!(report.outliers().count());
    summary["outlier_threshold_px"] = json!(report.outlier_threshold_px);
    json!({
        "samples": samples,
        "summary": summary,
        "baseline": {
            "model": "radial polynomial about a fitted centre, odd powers of phi up to 9",
            "summary": summary_json(&report.baseline),
        },
    })
}
