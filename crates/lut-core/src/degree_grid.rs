//! The report's own table form: x and y on a 1-degree grid, phi 0..=90 by theta 0..=360, saved
//! by MATLAB as `datax.txt` and `datay.txt` (`%8.2f` fields without separators, phi-major,
//! theta fastest).

use crate::error::{Error, Result, excerpt};
use crate::ray::Ray;
use crate::samples::{ImageSize, MERGE_TOLERANCE_PX, Sample, Samples};
use crate::table::Table;
use nalgebra::Point2;

/// Grid rows: phi = 0, 1, ..., 90 degrees.
pub const GRID_PHI_COUNT: usize = 91;
/// Grid columns: theta = 0, 1, ..., 360 degrees.
pub const GRID_THETA_COUNT: usize = 361;
/// Width of one field, characters.
const FIELD_WIDTH: usize = 8;

/// x and y of a table on the report's 1-degree grid. `None` marks a ray the table does not
/// cover; it is written as `NaN`, as MATLAB writes a missing value.
#[derive(Debug, Clone, PartialEq)]
pub struct DegreeGrid {
    x: Vec<Option<f64>>,
    y: Vec<Option<f64>>,
}

impl DegreeGrid {
    /// Samples a table at every whole degree.
    pub fn from_table(table: &Table) -> Self {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for phi in 0..GRID_PHI_COUNT {
            for theta in 0..GRID_THETA_COUNT {
                let p = table.pixel(Ray::from_degrees(phi as f64, theta as f64));
                x.push(p.map(|p| p.x));
                y.push(p.map(|p| p.y));
            }
        }
        DegreeGrid { x, y }
    }

    /// Reads the `datax.txt` and `datay.txt` texts. Line breaks are ignored, so files with one
    /// row to a line read as well as MATLAB's single line.
    pub fn parse(datax: &str, datay: &str) -> Result<Self> {
        let x = parse_fields(datax, "x")?;
        let y = parse_fields(datay, "y")?;
        for (i, (a, b)) in x.iter().zip(&y).enumerate() {
            if a.is_some() != b.is_some() {
                let (phi, theta) = angles(i);
                return Err(Error::BadGrid(format!(
                    "field {} (phi {phi}, theta {theta}) is NaN in one of the x and y tables only",
                    i + 1
                )));
            }
        }
        Ok(DegreeGrid { x, y })
    }

    /// The `datax.txt` and `datay.txt` texts. Fails for a value that does not fit the
    /// 8-character field (below -9999.99 or above 99999.99).
    pub fn to_text(&self) -> Result<(String, String)> {
        let write = |values: &[Option<f64>], name: &str| -> Result<String> {
            let mut text = String::with_capacity(values.len() * FIELD_WIDTH);
            for (i, v) in values.iter().enumerate() {
                let field = match v {
                    Some(v) => format!("{v:8.2}"),
                    None => format!("{:>8}", "NaN"),
                };
                if field.len() != FIELD_WIDTH {
                    let (phi, theta) = angles(i);
                    return Err(Error::BadGrid(format!(
                        "{name} = {v:?} at phi {phi}, theta {theta} does not fit the report's \
                         8-character fields"
                    )));
                }
                text.push_str(&field);
            }
            Ok(text)
        };
        Ok((write(&self.x, "x")?, write(&self.y, "y")?))
    }

    /// The pixel at whole degrees `phi_deg` (0..=90) and `theta_deg` (0..=360).
    pub fn get(&self, phi_deg: usize, theta_deg: usize) -> Option<Point2<f64>> {
        if phi_deg >= GRID_PHI_COUNT || theta_deg >= GRID_THETA_COUNT {
            return None;
        }
        let i = phi_deg * GRID_THETA_COUNT + theta_deg;
        Some(Point2::new(self.x[i]?, self.y[i]?))
    }

    /// The grid's points as samples (for [`Table::from_samples`]), skipping missing ones. The
    /// grid repeats rays (theta 360 is theta 0, and every theta of phi 0 is the axis); the
    /// repeats must agree within 1 px and are then dropped.
    pub fn to_samples(&self, image_size: Option<ImageSize>) -> Result<Samples> {
        let agree = |phi: usize, a: usize, b: usize| -> Result<()> {
            if let (Some(p), Some(q)) = (self.get(phi, a), self.get(phi, b)) {
                let d = (p - q).norm();
                if d > MERGE_TOLERANCE_PX {
                    return Err(Error::BadGrid(format!(
                        "phi {phi}, theta {a} and theta {b} are the same ray but {d:.2} px apart \
                         in the grid (more than {MERGE_TOLERANCE_PX} px)"
                    )));
                }
            }
            Ok(())
        };
        for phi in 0..GRID_PHI_COUNT {
            agree(phi, 0, GRID_THETA_COUNT - 1)?;
        }
        for theta in 1..GRID_THETA_COUNT {
            agree(0, 0, theta)?;
        }
        let mut rows = Vec::new();
        for phi in 0..GRID_PHI_COUNT {
            let thetas = if phi == 0 { 1 } else { GRID_THETA_COUNT - 1 };
            for theta in 0..thetas {
                if let Some(pixel) = self.get(phi, theta) {
                    rows.push(Sample {
                        ray: Ray::from_degrees(phi as f64, theta as f64),
                        pixel,
                        line: None,
                    });
                }
            }
        }
        Samples::new(rows, image_size)
    }
}

fn angles(index: usize) -> (usize, usize) {
    (index / GRID_THETA_COUNT, index % GRID_THETA_COUNT)
}

fn parse_fields(text: &str, name: &str) -> Result<Vec<Option<f64>>> {
    let joined: Vec<char> = text.chars().filter(|c| *c != '\n' && *c != '\r').collect();
    let expected = GRID_PHI_COUNT * GRID_THETA_COUNT;
    if joined.len() != expected * FIELD_WIDTH {
        return Err(Error::BadGrid(format!(
            "the {name} table has {} characters; {GRID_PHI_COUNT} x {GRID_THETA_COUNT} fields \
             of {FIELD_WIDTH} characters make {}",
            joined.len(),
            expected * FIELD_WIDTH
        )));
    }
    joined
        .chunks(FIELD_WIDTH)
        .enumerate()
        .map(|(i, chunk)| {
            let field: String = chunk.iter().collect();
            let trimmed = field.trim();
            if trimmed.eq_ignore_ascii_case("nan") {
                return Ok(None);
            }
            match trimmed.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Some(v)),
                _ => {
                    let (phi, theta) = angles(i);
                    Err(Error::BadGrid(format!(
                        "{name} table field {} (phi {phi}, theta {theta}): '{}' is not a number",
                        i + 1,
                        excerpt(&field)
                    )))
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TableOptions;

    fn fc_e8() -> Table {
        let samples = Samples::parse(include_str!("../../../assets/fc-e8-samples.csv")).unwrap();
        Table::from_samples(&samples, &TableOptions::default()).unwrap()
    }

    #[test]
    fn text_is_matlab_fixed_width_and_round_trips() {
        let grid = DegreeGrid::from_table(&fc_e8());
        let (x, y) = grid.to_text().unwrap();
        assert_eq!(x.len(), GRID_PHI_COUNT * GRID_THETA_COUNT * 8);
        assert!(!x.contains('\n') && !y.contains(','));
        // phi 0: every theta is the axis.
        assert_eq!(&x[..8], &x[8..16]);
        let back = DegreeGrid::parse(&x, &y).unwrap();
        for (phi, theta) in [(0, 0), (45, 200), (90, 360), (90, 0), (17, 123)] {
            let (a, b) = (grid.get(phi, theta).unwrap(), back.get(phi, theta).unwrap());
            assert!(
                (a - b).norm() <= 0.0051 * 2f64.sqrt(),
                "{phi} {theta}: {a} {b}"
            );
        }
        // Line breaks are ignored.
        let broken: String = x
            .as_bytes()
            .chunks(361 * 8)
            .map(|c| String::from_utf8_lossy(c) + "\n")
            .collect();
        assert_eq!(DegreeGrid::parse(&broken, &y).unwrap(), back);
    }

    #[test]
    fn a_table_from_the_grid_matches_the_original() {
        let table = fc_e8();
        let grid = DegreeGrid::from_table(&table);
        let (x, y) = grid.to_text().unwrap();
        let samples = DegreeGrid::parse(&x, &y)
            .unwrap()
            .to_samples(table.image_size())
            .unwrap();
        let options = TableOptions {
            outliers: crate::OutlierPolicy::Keep,
            ..Default::default()
        };
        let rebuilt = Table::from_samples(&samples, &options).unwrap();
        for k in 0..500 {
            let ray = Ray::from_degrees(f64::from(k % 90) + 0.37, f64::from(k * 7 % 360) + 0.61);
            let (a, b) = (table.pixel(ray).unwrap(), rebuilt.pixel(ray).unwrap());
            assert!((a - b).norm() < 0.05, "{ray:?}: {a} vs {b}");
        }
    }

    #[test]
    fn bad_grids_name_the_field() {
        let (x, y) = DegreeGrid::from_table(&fc_e8()).to_text().unwrap();
        let e = DegreeGrid::parse(&x[..x.len() - 8], &y)
            .unwrap_err()
            .to_string();
        assert!(e.contains("the x table has 262800 characters"), "{e}");
        let mut bad = x.clone();
        bad.replace_range(8 * 400..8 * 401, "  12.3x4");
        let e = DegreeGrid::parse(&bad, &y).unwrap_err().to_string();
        assert_eq!(
            e,
            "x table field 401 (phi 1, theta 39): '  12.3x4' is not a number"
        );
        // theta 360 must repeat theta 0.
        let mut seam = x.clone();
        let i = (10 * GRID_THETA_COUNT + 360) * 8;
        seam.replace_range(i..i + 8, "   10.00");
        let e = DegreeGrid::parse(&seam, &y)
            .unwrap()
            .to_samples(None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("phi 10, theta 0 and theta 360 are the same ray but"),
            "{e}"
        );
        // Values too wide for the fields cannot be written.
        let mut wide = DegreeGrid::parse(&x, &y).unwrap();
        wide.x[5] = Some(123456.0);
        let e = wide.to_text().unwrap_err().to_string();
        assert!(e.contains("does not fit"), "{e}");
    }
}
