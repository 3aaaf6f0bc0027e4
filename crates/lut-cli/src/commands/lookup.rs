//! `lut lookup`: rays CSV in, pixels CSV out.

use anyhow::{Context, Result};
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use crate::cli::LookupArgs;
use crate::files::{load_table, read_text};

pub fn run(args: &LookupArgs, out: &mut dyn Write) -> Result<()> {
    let (table_path, rays_path) = (args.table.as_path(), args.rays.as_path());
    let args = &args.table_args;
    // Not locked: the signal handler writes to stderr while the table is built.
    let table = load_table(table_path, args, &mut std::io::stderr())?;
    // `-` is standard input, as for `--files-from`.
    let (text, name) = if rays_path == Path::new("-") {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .context("cannot read the rays from standard input")?;
        (text, "standard input".to_string())
    } else {
        (
            read_text(rays_path, "a rays CSV (phi_deg,theta_deg)")?,
            rays_path.display().to_string(),
        )
    };
    let rays = lut_core::parse_rays(&text).with_context(|| name)?;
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
    Ok(write()?)
}
