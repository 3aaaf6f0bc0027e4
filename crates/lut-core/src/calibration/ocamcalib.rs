//! OCamCalib's `calib_results.txt`: comment lines starting with `#`, then five lines of numbers:
//! the direct polynomial (count, then coefficients; not needed here), the inverse polynomial
//! `invpol` (count, then coefficients), the centre as row and column counted from 0 ("C
//! convention"), the affine parameters `c d e`, and the image's height and width.

use crate::Result;
use crate::models::OCam;
use nalgebra::Point2;

use super::{Calibration, image_size};

pub fn read(text: &str) -> Result<Calibration> {
    let mut rows = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line_no = index + 1;
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let values = trimmed
            .split_whitespace()
            .map(|v| {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| fail!("line {line_no}: '{v}' is not a number"))
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push((line_no, values));
    }
    let names = [
        "the direct polynomial",
        "the inverse polynomial",
        "the centre (row, column)",
        "the affine parameters c, d, e",
        "the image size (height, width)",
    ];
    if rows.len() != names.len() {
        bail!(
            "expected five lines of numbers ({}), found {}",
            names.join(", "),
            rows.len()
        );
    }
    let counted = |(line, values): &(usize, Vec<f64>), what: &str| -> Result<Vec<f64>> {
        let n = values[0];
        if n.fract() != 0.0 || n < 1.0 || n as usize != values.len() - 1 {
            bail!(
                "line {line}: {what} starts with its length {n}, but {} coefficients follow",
                values.len() - 1
            );
        }
        Ok(values[1..].to_vec())
    };
    counted(&rows[0], names[0])?;
    let invpol = counted(&rows[1], names[1])?;
    let pair = |k: usize| -> Result<[f64; 2]> {
        match rows[k].1[..] {
            [a, b] => Ok([a, b]),
            _ => bail!("line {}: {} is two numbers", rows[k].0, names[k]),
        }
    };
    let [row, col] = pair(2)?;
    let affine = match rows[3].1[..] {
        [c, d, e] => [c, d, e],
        _ => bail!("line {}: {} are three numbers", rows[3].0, names[3]),
    };
    let [height, width] = pair(4)?;
    let size = image_size(width, height, &format!("line {}: image size", rows[4].0))?;
    Ok(Calibration {
        model: Box::new(OCam::new(invpol, Point2::new(col, row), affine)?),
        image_size: Some(size),
        description: "OCamCalib calib_results.txt".into(),
    })
}
