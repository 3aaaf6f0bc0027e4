//! The table sampled on a regular grid of the azimuthal plane, for the GPU.
//!
//! The shader turns every output pixel into a ray, the ray into its point `(u, v)` of the
//! azimuthal plane (`Ray::azimuthal`, the plane the table itself interpolates in) and reads the
//! photo position from this grid, bilinearly. The grid holds positions normalised to the photo
//! (`(x + 0.5) / width`), so the photo texture may be a smaller copy of the photo.

use lut_core::{Ray, Table};

/// Grid points per side.
pub const GRID_SIDE: u32 = 512;

/// `GRID_SIDE x GRID_SIDE` nodes over `[-max_phi, max_phi]^2` of the azimuthal plane (radians),
/// row-major from `v = -max_phi`, each `[x, y, covered, 0]` with `x`, `y` the photo position
/// normalised to `[0, 1]`, or all zero where the table gives no pixel.
#[derive(Debug, Clone)]
pub struct RayGrid {
    /// The plane coordinate of node 0, radians (`-max_phi`).
    pub min_rad: f32,
    /// The spacing of the nodes, radians.
    pub step_rad: f32,
    /// Nodes per side.
    pub side: u32,
    /// `side * side` nodes, `[x, y, covered, 0]`.
    pub nodes: Vec<[f32; 4]>,
}

impl RayGrid {
    /// Samples `table` (already scaled to the photo) for a photo of `width x height`.
    pub fn new(table: &Table, width: u32, height: u32, side: u32) -> Self {
        let max_phi = table.max_phi_deg().to_radians();
        let step = 2.0 * max_phi / f64::from(side - 1);
        let (w, h) = (f64::from(width), f64::from(height));
        let mut nodes = Vec::with_capacity((side * side) as usize);
        for j in 0..side {
            let v = -max_phi + f64::from(j) * step;
            for i in 0..side {
                let u = -max_phi + f64::from(i) * step;
                let node = if u.hypot(v) > max_phi {
                    [0.0; 4]
                } else {
                    match table.pixel(Ray::from_azimuthal([u, v])) {
                        Some(p) => [((p.x + 0.5) / w) as f32, ((p.y + 0.5) / h) as f32, 1.0, 0.0],
                        None => [0.0; 4],
                    }
                };
                nodes.push(node);
            }
        }
        RayGrid {
            min_rad: -max_phi as f32,
            step_rad: step as f32,
            side,
            nodes,
        }
    }

    /// The normalised photo position of `ray` by the same bilinear reading the shader does;
    /// `None` where any of the four nodes around it is not covered.
    pub fn position(&self, ray: Ray) -> Option<[f32; 2]> {
        let [u, v] = ray.azimuthal();
        let gx = (u as f32 - self.min_rad) / self.step_rad;
        let gy = (v as f32 - self.min_rad) / self.step_rad;
        let last = (self.side - 1) as f32;
        if !(gx >= 0.0 && gy >= 0.0 && gx <= last && gy <= last) {
            return None;
        }
        let i = (gx.floor() as u32).min(self.side - 2);
        let j = (gy.floor() as u32).min(self.side - 2);
        let (fx, fy) = (gx - i as f32, gy - j as f32);
        let at = |i: u32, j: u32| self.nodes[(j * self.side + i) as usize];
        let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        if a[2] * b[2] * c[2] * d[2] == 0.0 {
            return None;
        }
        let mix = |k: usize| {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            top + (bottom - top) * fy
        };
        Some([mix(0), mix(1)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lut_core::{Samples, TableOptions};

    #[test]
    fn grid_reads_within_a_twentieth_of_a_pixel_of_the_table() {
        let samples = Samples::parse(crate::assets::STREET_SAMPLES).unwrap();
        let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
        let (w, h) = (722, 482);
        let grid = RayGrid::new(&table, w, h, GRID_SIDE);
        let (mut worst, mut compared) = (0.0f64, 0);
        for k in 0..4000 {
            // A spiral of rays over the covered field.
            let phi = table.max_phi_deg() * (f64::from(k) / 4000.0).sqrt();
            let ray = Ray::from_degrees(phi, f64::from(k) * 137.5);
            let (Some(exact), Some(read)) = (table.pixel(ray), grid.position(ray)) else {
                continue;
            };
            let x = f64::from(read[0]) * f64::from(w) - 0.5;
            let y = f64::from(read[1]) * f64::from(h) - 0.5;
            worst = worst.max((x - exact.x).hypot(y - exact.y));
            compared += 1;
        }
        // The photo's frame cuts the field short above and below: about 60% of the spiral lands.
        assert!(compared > 2000, "only {compared} rays compared");
        assert!(worst < 0.05, "grid is {worst} px off the table");
    }

    #[test]
    fn uncovered_rays_have_no_position() {
        let samples = Samples::parse(crate::assets::FC_E8_SAMPLES).unwrap();
        let options = TableOptions {
            max_phi_deg: Some(91.5),
            ..TableOptions::default()
        };
        let table = Table::from_samples(&samples, &options).unwrap();
        let grid = RayGrid::new(&table, 400, 400, 128);
        assert!(grid.position(Ray::from_degrees(95.0, 10.0)).is_none());
        assert!(grid.position(Ray::from_degrees(30.0, 10.0)).is_some());
    }
}
