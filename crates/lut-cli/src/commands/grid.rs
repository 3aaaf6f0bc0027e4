//! `lut export-grid` and `lut import-grid`: the report's `datax.txt` / `datay.txt` pair.

use anyhow::{Context, Result};
use lut_core::{DegreeGrid, ImageSize, OutlierPolicy, Table, TableOptions};
use std::io::Write;
use std::path::Path;

use crate::cli::TableArgs;
use crate::files::{check_max_phi, load_table, parse_size, read_text, write_atomically};

pub fn export(table_path: &Path, dir: &Path, args: &TableArgs, out: &mut dyn Write) -> Result<()> {
    let table = load_table(table_path, args, out)?;
    let (x, y) = DegreeGrid::from_table(&table)
        .to_text()
        .with_context(|| format!("cannot write {} as the report's grid", table_path.display()))?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (name, text) in [("datax.txt", x), ("datay.txt", y)] {
        let path = dir.join(name);
        write_atomically(&path, |w| Ok(w.write_all(text.as_bytes())?))?;
        writeln!(out, "wrote {}", path.display())?;
    }
    Ok(())
}

pub fn import(
    datax: &Path,
    datay: &Path,
    image: Option<&str>,
    max_phi: Option<f64>,
    output: &Path,
    out: &mut dyn Write,
) -> Result<()> {
    let max_phi = check_max_phi(max_phi)?;
    let image_size = image
        .map(|s| parse_size(s, "--image").map(|(w, h)| ImageSize::new(w, h)))
        .transpose()?;
    let grid_name = || format!("{} / {}", datax.display(), datay.display());
    let (x, y) = (read_text(datax)?, read_text(datay)?);
    let grid = DegreeGrid::parse(&x, &y).with_context(grid_name)?;
    let samples = grid.to_samples(image_size).with_context(grid_name)?;
    // The grid is already an interpolated table: no sample of it is a measurement to screen.
    let options = TableOptions {
        outliers: OutlierPolicy::Keep,
        max_phi_deg: max_phi,
    };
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
