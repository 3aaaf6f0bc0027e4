//! `lut build`: samples -> `.lut` table.

use anyhow::{Context, Result};
use lut_core::{CheckReport, Table};
use std::io::Write;
use std::path::Path;

use crate::cli::TableArgs;
use crate::commands::check::write_summary;
use crate::files::{check_output, note_slow_screening, read_samples, write_atomically};

pub fn run(
    samples_path: &Path,
    output: &Path,
    args: &TableArgs,
    out: &mut dyn Write,
) -> Result<()> {
    let options = args.options()?;
    check_output(output, &[samples_path])?;
    let samples = read_samples(samples_path)?;
    note_slow_screening(samples_path, &samples, true, &mut std::io::stderr().lock())?;
    let report = CheckReport::new(&samples);
    let table = Table::from_report(&samples, &report, &options)
        .with_context(|| format!("cannot build a table from {}", samples_path.display()))?;
    write_summary(&report, out)?;
    if args.keep_outliers && report.outliers().next().is_some() {
        writeln!(out, "outliers kept in the table (--keep-outliers)")?;
    }
    writeln!(out, "coverage: phi up to {:.2} deg", table.max_phi_deg())?;
    let bytes = table.to_bytes();
    write_atomically(output, |w| Ok(w.write_all(&bytes)?))?;
    writeln!(out, "wrote {} ({} bytes)", output.display(), bytes.len())?;
    Ok(())
}
