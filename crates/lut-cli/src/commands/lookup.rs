//! `lut lookup`: rays CSV in, pixels CSV out.

use anyhow::{Result, bail};
use lut_core::Ray;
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
    let text = read_text(rays_path)?;
    let rays = parse_rays(&text).map_err(|e| e.context(format!("{}", rays_path.display())))?;
    let mut lookup = table.lookup();
    writeln!(out, "phi_deg,theta_deg,x,y")?;
    for (phi, theta, ray) in rays {
        match lookup.pixel(ray) {
            Some(p) => writeln!(out, "{phi},{theta},{:.6},{:.6}", p.x, p.y)?,
            None => writeln!(out, "{phi},{theta},,")?,
        }
    }
    Ok(())
}

/// The rays of a `phi_deg,theta_deg` CSV, with their fields as written.
fn parse_rays(text: &str) -> Result<Vec<(&str, &str, Ray)>> {
    let mut rays = Vec::new();
    let mut header = false;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let line = line.trim().trim_start_matches('\u{feff}');
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if !header {
            if fields != ["phi_deg", "theta_deg"] {
                bail!("line {n}: expected the header 'phi_deg,theta_deg', found '{line}'");
            }
            header = true;
            continue;
        }
        let [phi, theta] = fields[..] else {
            bail!(
                "line {n}: expected 2 fields (phi_deg,theta_deg), found {}: '{line}'",
                fields.len()
            );
        };
        let number = |name: &str, field: &str| -> Result<f64> {
            match field.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => bail!("line {n}: {name} = '{field}' is not a finite number"),
                Err(_) => bail!("line {n}: {name} = '{field}' is not a number"),
            }
        };
        let (p, t) = (number("phi_deg", phi)?, number("theta_deg", theta)?);
        if !(0.0..=180.0).contains(&p) {
            bail!("line {n}: phi_deg = {p} is outside [0, 180]");
        }
        if !(0.0..=360.0).contains(&t) {
            bail!("line {n}: theta_deg = {t} is outside [0, 360]");
        }
        rays.push((phi, theta, Ray::from_degrees(p, t)));
    }
    if !header {
        bail!("no header 'phi_deg,theta_deg'");
    }
    Ok(rays)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_csv_errors_name_the_line() {
        assert!(parse_rays("phi_deg,theta_deg\n10,20\n").unwrap().len() == 1);
        let e = parse_rays("phi_deg,theta_deg\n10,x\n")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "line 2: theta_deg = 'x' is not a number");
        let e = parse_rays("phi,theta\n").unwrap_err().to_string();
        assert!(e.starts_with("line 1: expected the header"), "{e}");
        let e = parse_rays("phi_deg,theta_deg\n1,2,3\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("line 2: expected 2 fields"), "{e}");
        let e = parse_rays("phi_deg,theta_deg\n190,2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("outside [0, 180]"), "{e}");
    }
}
