//! The stored residual's coarse grid: what the natural-neighbour fit leaves beyond the base
//! model, sampled on a uniform grid of the azimuthal plane and read back as an interpolating
//! cubic B-spline (C2); its refinement (`tiles.rs`) corrects it where it bends more finely.
//!
//! The grid holds the natural-neighbour residual at its nodes; loading it prefilters the node
//! values into B-spline coefficients (the recursive filter of Unser, Aldroubi and Eden, with
//! mirror boundaries), so the spline passes through every node. A lookup is then 16 taps of
//! fixed weights per channel, the same arithmetic on the CPU and in the shaders.

use crate::error::{Error, Result};

/// Nodes beyond the coverage limit on each side, so that every covered point has its 4x4 taps
/// and the prefilter's boundary has decayed (by 0.268 per node) before the coverage starts.
pub(crate) const GRID_MARGIN: usize = 8;

/// The largest grid this crate reads (a damaged header must not allocate gigabytes).
pub(crate) const MAX_GRID_NODES: usize = 4096;

/// A square grid of residuals `(dx, dy)` over `[-half_extent, half_extent]^2` (radians) of the
/// azimuthal plane, with its B-spline coefficients.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ResidualGrid {
    nodes: usize,
    half_extent_rad: f64,
    /// Node values, row-major from `(-half, -half)`, `u` fastest: what the file stores.
    values: Vec<[f32; 2]>,
    /// The B-spline coefficients, same layout.
    coefficients: Vec<[f32; 2]>,
}

impl ResidualGrid {
    /// The half extent of a grid of `nodes` per side for a table covering `phi <= max_phi_rad`,
    /// radians.
    pub(crate) fn layout(max_phi_rad: f64, nodes: usize) -> f64 {
        let spacing = max_phi_rad / ((nodes - 1) as f64 / 2.0 - GRID_MARGIN as f64);
        spacing * (nodes - 1) as f64 / 2.0
    }

    /// The positions of the nodes of a `nodes x nodes` grid over `[-half, half]^2`, row-major.
    pub(crate) fn node_position(nodes: usize, half_extent_rad: f64, index: usize) -> [f64; 2] {
        let spacing = 2.0 * half_extent_rad / (nodes - 1) as f64;
        let (i, j) = (index % nodes, index / nodes);
        [
            -half_extent_rad + i as f64 * spacing,
            -half_extent_rad + j as f64 * spacing,
        ]
    }

    /// A grid from its node values (row-major, `u` fastest), as built or as read from a file.
    pub(crate) fn new(nodes: usize, half_extent_rad: f64, values: Vec<[f32; 2]>) -> Result<Self> {
        if !(4..=MAX_GRID_NODES).contains(&nodes) || values.len() != nodes * nodes {
            return Err(Error::BadTableFile(format!(
                "a residual grid of {nodes} nodes per side with {} values (expected 4 to \
                 {MAX_GRID_NODES} per side, and their square of values)",
                values.len()
            )));
        }
        if !(half_extent_rad > 0.0 && half_extent_rad < 2.0 * std::f64::consts::PI) {
            return Err(Error::BadTableFile(format!(
                "the residual grid's half extent, {half_extent_rad} rad, is outside (0, 2 pi)"
            )));
        }
        if let Some(k) = values
            .iter()
            .position(|v| !(v[0].is_finite() && v[1].is_finite()))
        {
            return Err(Error::BadTableFile(format!(
                "residual grid node {k} is not finite: {:?}",
                values[k]
            )));
        }
        let coefficients = prefilter(nodes, &values);
        Ok(ResidualGrid {
            nodes,
            half_extent_rad,
            values,
            coefficients,
        })
    }

    /// Nodes per side.
    pub(crate) fn nodes(&self) -> usize {
        self.nodes
    }

    /// The grid covers `[-half_extent, half_extent]^2` of the azimuthal plane, radians.
    pub(crate) fn half_extent_rad(&self) -> f64 {
        self.half_extent_rad
    }

    /// The B-spline coefficients, row-major, `u` fastest (what the shaders read).
    pub(crate) fn coefficients(&self) -> &[[f32; 2]] {
        &self.coefficients
    }

    /// The node values, row-major, `u` fastest.
    pub(crate) fn values(&self) -> &[[f32; 2]] {
        &self.values
    }

    /// The residual at an azimuthal-plane point. Points beyond the grid's last taps read the
    /// spline at the nearest point that has them (a table never covers them; Newton's steps
    /// may pass there).
    pub(crate) fn residual(&self, p: [f64; 2]) -> [f64; 2] {
        let scale = (self.nodes - 1) as f64 / (2.0 * self.half_extent_rad);
        let last = (self.nodes - 3) as f64;
        let locate = |c: f64| {
            let x = ((c + self.half_extent_rad) * scale).clamp(1.0, last);
            // `x` is at least 1 (or NaN, which casts to 0 as its floor does): truncation is
            // its floor, without a call to `floor` (a library call on baseline x86-64).
            let i = x as usize;
            (i - 1, bspline_weights(x - i as f64))
        };
        let (i, wu) = locate(p[0]);
        let (j, wv) = locate(p[1]);
        spline_taps(&self.coefficients, self.nodes, (i, j), (&wu, &wv))
    }
}

/// The 4 x 4 taps from `(i, j)` of row-major `coefficients` (`stride` a row) with weights `wu`
/// along a row and `wv` across rows: a cubic B-spline's value, the coarse grid's and a tile
/// block's alike.
pub(crate) fn spline_taps(
    coefficients: &[[f32; 2]],
    stride: usize,
    (i, j): (usize, usize),
    (wu, wv): (&[f64; 4], &[f64; 4]),
) -> [f64; 2] {
    let mut sum = [0.0f64; 2];
    for (k, wv) in wv.iter().enumerate() {
        let row = &coefficients[(j + k) * stride + i..][..4];
        let mut across = [0.0f64; 2];
        for (c, wu) in row.iter().zip(wu) {
            across[0] += wu * f64::from(c[0]);
            across[1] += wu * f64::from(c[1]);
        }
        sum[0] += wv * across[0];
        sum[1] += wv * across[1];
    }
    sum
}

impl ResidualGrid {
    /// For each cell, row-major, the largest third difference of the coefficients of its 4x4
    /// taps along `u` plus the largest along `v` (pixels: the spline's third derivative there
    /// times the spacing cubed); infinite for the cells at the grid's edge, whose taps would
    /// leave it.
    pub(crate) fn cell_roughness(&self) -> Vec<f32> {
        let n = self.nodes;
        let c = &self.coefficients;
        let third = |a: [f32; 2], b: [f32; 2], e: [f32; 2], d: [f32; 2]| {
            (0..2)
                .map(|ch| (d[ch] - 3.0 * e[ch] + 3.0 * b[ch] - a[ch]).abs())
                .fold(0f32, f32::max)
        };
        // Third differences along u starting at (i, j), and along v.
        let du = |i: usize, j: usize| {
            let r = &c[j * n + i..][..4];
            third(r[0], r[1], r[2], r[3])
        };
        let dv = |i: usize, j: usize| {
            third(
                c[j * n + i],
                c[(j + 1) * n + i],
                c[(j + 2) * n + i],
                c[(j + 3) * n + i],
            )
        };
        let cells = n - 1;
        let mut level = vec![f32::INFINITY; cells * cells];
        for cj in 1..n - 2 {
            for ci in 1..n - 2 {
                let along_u = (cj - 1..=cj + 2)
                    .map(|r| du(ci - 1, r))
                    .fold(0f32, f32::max);
                let along_v = (ci - 1..=ci + 2)
                    .map(|q| dv(q, cj - 1))
                    .fold(0f32, f32::max);
                level[cj * cells + ci] = along_u + along_v;
            }
        }
        level
    }
}

/// The uniform cubic B-spline's weights for the taps at `-1, 0, 1, 2` of a point `t` in
/// `[0, 1]` past tap 0.
pub(crate) fn bspline_weights(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    let t2 = t * t;
    let t3 = t2 * t;
    [
        s * s * s / 6.0,
        (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
        (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0,
        t3 / 6.0,
    ]
}

/// B-spline coefficients that interpolate `values` at the nodes: the separable recursive filter
/// along rows, then columns, in double precision.
fn prefilter(nodes: usize, values: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let planes = [0, 1].map(|ch| {
        let mut plane: Vec<f64> = values.iter().map(|v| f64::from(v[ch])).collect();
        plane.chunks_mut(nodes).for_each(prefilter_line);
        prefilter_columns(&mut plane, nodes);
        plane
    });
    planes[0]
        .iter()
        .zip(&planes[1])
        .map(|(x, y)| [*x as f32, *y as f32])
        .collect()
}

/// The cubic B-spline prefilter's pole.
fn pole() -> f64 {
    3f64.sqrt() - 2.0
}

/// How many terms of the mirrored sum start the causal recursion: where `pole^k` is below the
/// precision.
const HORIZON: usize = 40;

/// One line of the cubic B-spline prefilter (pole `sqrt(3) - 2`, mirror boundaries).
fn prefilter_line(c: &mut [f64]) {
    let z = pole();
    let n = c.len();
    c.iter_mut().for_each(|v| *v *= 6.0);
    // Causal initialisation: the mirrored sum, truncated where z^k is below the precision.
    let mut zk = 1.0;
    let mut sum = 0.0;
    for v in c.iter().take(n.min(HORIZON)) {
        sum += zk * v;
        zk *= z;
    }
    c[0] = sum;
    for k in 1..n {
        c[k] += z * c[k - 1];
    }
    c[n - 1] = z / (z * z - 1.0) * (c[n - 1] + z * c[n - 2]);
    for k in (0..n - 1).rev() {
        c[k] = z * (c[k + 1] - c[k]);
    }
}

/// [`prefilter_line`] down every column of a row-major `nodes`-wide plane at once, a row at a
/// time (the same arithmetic for each element, so the same result, without striding down the
/// columns).
fn prefilter_columns(plane: &mut [f64], nodes: usize) {
    let z = pole();
    let n = plane.len() / nodes;
    plane.iter_mut().for_each(|v| *v *= 6.0);
    let mut sum = vec![0.0; nodes];
    let mut zk = 1.0;
    for row in plane.chunks_exact(nodes).take(n.min(HORIZON)) {
        sum.iter_mut().zip(row).for_each(|(s, v)| *s += zk * v);
        zk *= z;
    }
    plane[..nodes].copy_from_slice(&sum);
    for k in 1..n {
        let (before, rest) = plane.split_at_mut(k * nodes);
        let previous = &before[(k - 1) * nodes..];
        rest[..nodes]
            .iter_mut()
            .zip(previous)
            .for_each(|(c, p)| *c += z * p);
    }
    let (before, last) = plane.split_at_mut((n - 1) * nodes);
    let second_last = &before[(n - 2) * nodes..];
    last.iter_mut()
        .zip(second_last)
        .for_each(|(c, p)| *c = z / (z * z - 1.0) * (*c + z * p));
    for k in (0..n - 1).rev() {
        let (before, after) = plane.split_at_mut((k + 1) * nodes);
        before[k * nodes..]
            .iter_mut()
            .zip(&after[..nodes])
            .for_each(|(c, next)| *c = z * (next - *c));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_column_pass_is_the_line_filter_down_each_column() {
        let (nodes, rows) = (7, 50);
        let mut plane: Vec<f64> = (0..nodes * rows)
            .map(|k| ((k * 7919) % 101) as f64 / 10.0 - 5.0)
            .collect();
        let columns: Vec<Vec<f64>> = (0..nodes)
            .map(|i| {
                let mut line: Vec<f64> = (0..rows).map(|j| plane[j * nodes + i]).collect();
                prefilter_line(&mut line);
                line
            })
            .collect();
        prefilter_columns(&mut plane, nodes);
        for (i, column) in columns.iter().enumerate() {
            for (j, v) in column.iter().enumerate() {
                assert_eq!(
                    plane[j * nodes + i].to_bits(),
                    v.to_bits(),
                    "node ({i}, {j})"
                );
            }
        }
    }

    #[test]
    fn the_spline_passes_through_its_nodes_and_is_smooth_between() {
        let nodes = 40;
        let half = 1.5;
        let f = |p: [f64; 2]| [(2.0 * p[0]).sin() + p[1] * p[1], (p[0] * p[1]).cos()];
        let values: Vec<[f32; 2]> = (0..nodes * nodes)
            .map(|k| {
                let v = f(ResidualGrid::node_position(nodes, half, k));
                [v[0] as f32, v[1] as f32]
            })
            .collect();
        let grid = ResidualGrid::new(nodes, half, values).unwrap();
        // At interior nodes, the spline is the node value (to f32 rounding).
        for k in [nodes * 5 + 5, nodes * 20 + 17, nodes * 33 + 30] {
            let p = ResidualGrid::node_position(nodes, half, k);
            let (r, v) = (grid.residual(p), grid.values()[k]);
            assert!((r[0] - f64::from(v[0])).abs() < 1e-5, "{r:?} vs {v:?}");
            assert!((r[1] - f64::from(v[1])).abs() < 1e-5, "{r:?} vs {v:?}");
        }
        // Between nodes, away from the boundary, it follows the smooth function to O(h^4).
        let mut worst = 0f64;
        for a in 0..50 {
            for b in 0..50 {
                let p = [-1.0 + 0.04 * f64::from(a), -1.0 + 0.04 * f64::from(b)];
                let (r, e) = (grid.residual(p), f(p));
                worst = worst.max((r[0] - e[0]).abs()).max((r[1] - e[1]).abs());
            }
        }
        assert!(worst < 2e-4, "{worst}");
    }

    #[test]
    fn damaged_grids_are_refused() {
        let ok = vec![[0.0f32; 2]; 16];
        assert!(ResidualGrid::new(4, 1.0, ok.clone()).is_ok());
        assert!(ResidualGrid::new(3, 1.0, vec![[0.0; 2]; 9]).is_err());
        assert!(ResidualGrid::new(4, 1.0, vec![[0.0; 2]; 15]).is_err());
        assert!(ResidualGrid::new(4, f64::NAN, ok.clone()).is_err());
        let mut nan = ok;
        nan[7][1] = f32::NAN;
        let e = ResidualGrid::new(4, 1.0, nan).unwrap_err().to_string();
        assert!(e.contains("node 7"), "{e}");
    }
}
