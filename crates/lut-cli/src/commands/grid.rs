//! `lut export-grid` and `lut import-grid`: the report's `datax.txt` / `datay.txt` pair.

use anyhow::{Context, Result};
use lut_core::{ImageSize, Table, degree_grid::DegreeGrid};
use std::io::Write;

use crate::cli::{ExportGridArgs, ImportGridArgs};
use crate::files::{check_output, load_table, parse_size, read_text, table_options};
use crate::outputs::{Partial, commit, write_atomically};

pub fn export(args: &ExportGridArgs, out: &mut dyn Write) -> Result<()> {
    let (table_path, dir) = (args.table.as_path(), args.output.as_path());
    let args = &args.table_args;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let paths = [dir.join("datax.txt"), dir.join("datay.txt")];
    for path in &paths {
        check_output(path, &[table_path])?;
    }
    let table = load_table(table_path, args, out)?;
    let (x, y) = DegreeGrid::from_table(&table)
        .to_text()
        .with_context(|| format!("cannot write {} as the report's grid", table_path.display()))?;
    // The pair appears whole or not at all.
    let parts = paths
        .iter()
        .zip([x, y])
        .map(|(path, text)| Partial::written(path, |w| Ok(w.write_all(text.as_bytes())?)))
        .collect::<Result<_>>()?;
    commit(parts)?;
    for path in &paths {
        writeln!(out, "wrote {}", path.display())?;
    }
    Ok(())
}

pub fn import(args: &ImportGridArgs, out: &mut dyn Write) -> Result<()> {
    let (datax, datay, output) = (&args.datax, &args.datay, &args.output);
    let (image, max_phi) = (args.image.as_deref(), args.max_phi);
    // The grid is already an interpolated table: no sample of it is a measurement to screen.
    let options = table_options(max_phi, true, lut_core::Smoothing::Off)?;
    check_output(output, &[datax, datay])?;
    let image_size = image
        .map(|s| parse_size(s, "--image").map(|(w, h)| ImageSize::new(w, h)))
        .transpose()?;
    let grid_name = || format!("{} / {}", datax.display(), datay.display());
    let grid = "one of the report's grid files (datax.txt, datay.txt)";
    let (x, y) = (read_text(datax, grid)?, read_text(datay, grid)?);
    let grid = DegreeGrid::parse(&x, &y).with_context(grid_name)?;
    let samples = grid.to_samples(image_size).with_context(grid_name)?;
    let table = Table::from_samples(&samples, &options)
        .with_context(|| format!("cannot build a table from {}", grid_name()))?;
    let bytes = table.to_bytes();
    write_atomically(output, |w| Ok(w.write_all(&bytes)?))?;
    writeln!(
        out,
        "{} grid points; wrote {}",
        samples.len(),
        output.display()
    )?;
    Ok(())
}
