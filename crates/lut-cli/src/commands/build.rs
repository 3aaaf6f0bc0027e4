//! `lut build`: samples -> `.lut` table.

use anyhow::{Context, Result};
use lut_core::{Table, check::CheckReport};
use std::io::Write;

use crate::cli::BuildArgs;
use crate::files::{check_output, note_slow_screening, read_samples};
use crate::outputs::write_atomically;
use crate::report_text::{smoothing_line, write_summary};

pub fn run(args: &BuildArgs, out: &mut dyn Write) -> Result<()> {
    let (samples_path, output) = (args.samples.as_path(), args.output.as_path());
    let args = &args.table;
    let options = args.options()?;
    check_output(output, &[samples_path])?;
    let samples = args.smoothing.samples(read_samples(samples_path)?);
    let built = |table: Result<Table, lut_core::Error>| {
        table.with_context(|| format!("cannot build a table from {}", samples_path.display()))
    };
    let table = if args.keep_outliers {
        // Every sample goes into the table: no leave-one-out screening, which is what takes
        // long on large sample sets (`lut check` still screens them).
        let table = built(Table::from_samples(&samples, &options))?;
        writeln!(out, "samples: {} distinct rays", samples.len())?;
        writeln!(
            out,
            "outliers: not screened (--keep-outliers); all samples are in the table"
        )?;
        if let Some(choice) = table.smoothing() {
            writeln!(out, "{}", smoothing_line(choice))?;
        }
        table
    } else {
        note_slow_screening(samples_path, &samples, true, &mut std::io::stderr().lock())?;
        let report = CheckReport::new(&samples, options.smoothing)
            .with_context(|| format!("cannot build a table from {}", samples_path.display()))?;
        let table = built(Table::from_report(&samples, &report, &options))?;
        write_summary(&report, out)?;
        table
    };
    if table.image_size().is_none() {
        writeln!(
            out,
            "note: {} declares no image size ('# image: WxH'), so the table is in the samples' \
             own pixel coordinates: it is applied unscaled to every photo, whatever its size \
             (with the line, photos of another size with the same aspect ratio are scaled)",
            samples_path.display()
        )?;
    }
    let by_azimuth = match table.phi_limit() {
        Some(limit) if limit.degrees().len() > 1 => {
            let least = limit
                .radians()
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            format!(
                " (where the lens folds: from {:.2} deg, by azimuth)",
                least.to_degrees()
            )
        }
        _ => String::new(),
    };
    writeln!(
        out,
        "coverage: phi up to {:.2} deg{by_azimuth}",
        table.max_phi_deg()
    )?;
    let detail = table.stored_detail();
    let refinement = match detail.levels {
        0 => "no refinement needed".to_owned(),
        levels => format!(
            "refined by {} tiles on {levels} level(s), the finest at 1/{} of its spacing",
            detail.tiles,
            1u64 << levels
        ),
    };
    writeln!(
        out,
        "stored: a {0} x {0} grid, {refinement}",
        detail.coarse_nodes
    )?;
    let bytes = table.to_bytes();
    write_atomically(output, |w| Ok(w.write_all(&bytes)?))?;
    writeln!(out, "wrote {} ({} bytes)", output.display(), bytes.len())?;
    Ok(())
}
