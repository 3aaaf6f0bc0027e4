//! `lut lookup`: rays CSV in, pixels CSV out.

use anyhow::{Context, Result};
use std::io::BufWriter;
use std::io::Write;
use std::path::Path;

use crate::cli::TableArgs;
use crate::files::{load_table, read_text};

pub fn run(
    table_path: &Path,
    rays_path: &Path,
    args: &TableArgs,
    out: &mut dyn Write,
) -> Result<()> {
    let table = load_table(table_path, args, &mut std::io::stderr().lock())?;
    let rays = lut_core::parse_rays(&read_text(rays_path)?)
        .with_context(|| format!("{}", rays_path.display()))?;
    let mut out = BufWriter::new(out);
    let mut write = || -> std::io::Result<()> {
        writeln!(out, "phi_deg,theta_deg,x,y")?;
        for row in &rays {
            let (phi, theta) = (&row.phi_text, &row.theta_text);
            match table.pixel(row.ray) {
                Some(p) => writeln!(out, "{phi},{theta},{:.6},{:.6}", p.x, p.y)?,
                None => writeln!(out, "{phi},{theta},,")?,
            }
        }
        out.flush()
    };
    write().context("cannot write the result to standard output")
}
