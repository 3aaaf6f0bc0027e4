//! `lut check`: the leave-one-out report.

use anyhow::{Context, Result};
use lut_core::check::{CheckReport, SampleCheck};
use lut_core::{Table, TableOptions};
use serde_json::json;
use std::io::Write;

use super::{control, plot};
use crate::cli::CheckArgs;
use crate::files::{check_output, note_slow_screening, read_samples};
use crate::report_text::{describe, write_summary};

/// How many of the largest errors among the samples that are not outliers the text report lists.
const WORST_LISTED: usize = 10;

pub fn run(args: &CheckArgs, out: &mut dyn Write) -> Result<()> {
    let Some(samples_path) = &args.samples else {
        return control::run(args, out);
    };
    let samples = args.smoothing.samples(read_samples(samples_path)?);
    let smoothing = args.smoothing.setting()?;
    // Before the long work: the plot's destination and photo.
    let plot_setup = match &args.plot {
        Some(path) => {
            let mut inputs = vec![samples_path.as_path()];
            inputs.extend(args.image.as_deref());
            check_output(path, &inputs)?;
            Some(plot::Setup::new(
                path,
                args.image.as_deref(),
                (args.max_megapixels * 1e6) as u64,
                args.arrow_scale,
            )?)
        }
        None => None,
    };
    note_slow_screening(samples_path, &samples, false, &mut std::io::stderr().lock())?;
    let report = CheckReport::new(&samples, smoothing)
        .with_context(|| format!("cannot check {}", samples_path.display()))?;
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
        let mut value = report.to_json();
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
