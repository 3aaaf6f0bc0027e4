//! The values of the stored grid's nodes: the natural-neighbour residual, queried where it
//! bends and interpolated where it is smooth.
//!
//! A query costs about a microsecond and the measured tables need 768 nodes a side, so
//! querying every node was most of a build. The residual is smooth but for a degree or so
//! round each sample (where Sibson's interpolant bends sharply) and along the samples' hull
//! (beyond which it is held at the hull's nearest point). So every other node of every other
//! row is queried, and so is every node near a sample or the hull; each node between is the
//! cubic midpoint of its four nearest neighbours along its row (on the even rows) or its
//! column (on the odd rows, from the even ones), unless their third difference shows the
//! residual is not smooth there (the kinks beyond the hull's corners, say), in which case it is
//! queried too. ARCHITECTURE.md, "The stored table", has the measurements.

use super::fit::Fit;
use super::grid::ResidualGrid;
use super::natural::Query;
use crate::parallel::map_range;

/// Nodes within this many node spacings of a kept sample are queried.
const NEAR_SAMPLE_NODES: f64 = 6.0;

/// Nodes within this many node spacings of the samples' hull are queried.
const NEAR_HULL_NODES: f64 = 4.0;

/// A node is interpolated only where the third difference of the four values it is
/// interpolated from is at most this (pixels, either channel); otherwise it is queried.
const SMOOTH_THIRD_DIFFERENCE_PX: f64 = 2e-3;

/// The residual of `fit` at the nodes of a `nodes x nodes` grid that lie in its inscribed disc
/// (radius `half`), and at the middle node of a row that misses the disc (row-major; `None`
/// elsewhere), with the number of queries it took. `samples` are the kept samples' positions.
pub(crate) fn node_values(
    fit: &Fit,
    samples: &[[f64; 2]],
    nodes: usize,
    half: f64,
) -> (Vec<Option<[f64; 2]>>, usize) {
    let spacing = 2.0 * half / (nodes - 1) as f64;
    let position = |i: usize, j: usize| ResidualGrid::node_position(nodes, half, j * nodes + i);
    let in_disc = |i: usize, j: usize| {
        let p = position(i, j);
        p[0] * p[0] + p[1] * p[1] <= half * half
    };
    // The nodes in the disc, and the middle of a row that misses it (the first and last).
    let wanted: Vec<bool> = (0..nodes * nodes)
        .map(|k| {
            let (i, j) = (k % nodes, k / nodes);
            in_disc(i, j) || (i == nodes / 2 && !in_disc(i - 1, j) && !in_disc(i, j))
        })
        .collect();
    let inside = |i: usize, j: usize| wanted[j * nodes + i];
    let queried = must_query(fit.residual.hull(), samples, nodes, half, spacing);
    let exact = |query: &mut Query, i: usize, j: usize| query.residual(position(i, j));
    // Even rows: their even nodes queried, the odd ones between filled along the row.
    let even_rows: Vec<(Vec<Option<[f64; 2]>>, usize)> = map_range(nodes.div_ceil(2), |k| {
        let j = 2 * k;
        let mut query = fit.residual.query();
        let mut count = 0;
        let mut row: Vec<Option<[f64; 2]>> = (0..nodes)
            .map(|i| {
                (inside(i, j) && (i % 2 == 0 || queried[j * nodes + i])).then(|| {
                    count += 1;
                    exact(&mut query, i, j)
                })
            })
            .collect();
        for i in (1..nodes).step_by(2) {
            if row[i].is_some() || !inside(i, j) {
                continue;
            }
            let around =
                (i >= 3 && i + 3 < nodes).then(|| [row[i - 3], row[i - 1], row[i + 1], row[i + 3]]);
            row[i] = Some(match around.and_then(smooth_midpoint) {
                Some(v) => v,
                None => {
                    count += 1;
                    exact(&mut query, i, j)
                }
            });
        }
        (row, count)
    });
    // Odd rows: filled along the columns from the even rows, where those are smooth.
    let odd_rows: Vec<(Vec<Option<[f64; 2]>>, usize)> = map_range(nodes / 2, |k| {
        let j = 2 * k + 1;
        let mut query = fit.residual.query();
        let mut count = 0;
        let row = (0..nodes)
            .map(|i| {
                if !inside(i, j) {
                    return None;
                }
                let around = (!queried[j * nodes + i] && j >= 3 && j + 3 < nodes)
                    .then(|| [j - 3, j - 1, j + 1, j + 3].map(|r| even_rows[r / 2].0[i]));
                Some(match around.and_then(smooth_midpoint) {
                    Some(v) => v,
                    None => {
                        count += 1;
                        exact(&mut query, i, j)
                    }
                })
            })
            .collect();
        (row, count)
    });
    let mut queries = 0;
    let mut values = Vec::with_capacity(nodes * nodes);
    let (mut even, mut odd) = (even_rows.into_iter(), odd_rows.into_iter());
    for j in 0..nodes {
        let (row, count) = if j % 2 == 0 { even.next() } else { odd.next() }.expect("a row");
        queries += count;
        values.extend(row);
    }
    (values, queries)
}

/// The cubic midpoint of four values a node's spacing apart on each side (at -3, -1, 1, 3),
/// if all four are known and their third difference shows the residual is smooth there.
fn smooth_midpoint(around: [Option<[f64; 2]>; 4]) -> Option<[f64; 2]> {
    let [Some(a), Some(b), Some(c), Some(d)] = around else {
        return None;
    };
    let mut mid = [0.0; 2];
    for ch in 0..2 {
        let third = d[ch] - 3.0 * c[ch] + 3.0 * b[ch] - a[ch];
        if third.abs() > SMOOTH_THIRD_DIFFERENCE_PX {
            return None;
        }
        mid[ch] = (9.0 * (b[ch] + c[ch]) - a[ch] - d[ch]) / 16.0;
    }
    Some(mid)
}

/// The nodes that are always queried: near a sample, near the hull or outside it.
fn must_query(
    hull: &[[f64; 2]],
    samples: &[[f64; 2]],
    nodes: usize,
    half: f64,
    spacing: f64,
) -> Vec<bool> {
    let mut queried = vec![false; nodes * nodes];
    let mut mark_disc = |centre: [f64; 2], radius: f64| {
        let ci = (centre[0] + half) / spacing;
        let cj = (centre[1] + half) / spacing;
        let lo = |c: f64| (c - radius).ceil().max(0.0) as usize;
        let hi = |c: f64| ((c + radius).floor().max(-1.0) + 1.0).min(nodes as f64) as usize;
        for j in lo(cj)..hi(cj) {
            for i in lo(ci)..hi(ci) {
                if (i as f64 - ci).powi(2) + (j as f64 - cj).powi(2) <= radius * radius {
                    queried[j * nodes + i] = true;
                }
            }
        }
    };
    for &s in samples {
        mark_disc(s, NEAR_SAMPLE_NODES);
    }
    for (a, b) in hull.iter().zip(hull.iter().cycle().skip(1)) {
        let steps = ((b[0] - a[0]).hypot(b[1] - a[1]) / (0.5 * spacing)).ceil() as usize;
        for k in 0..=steps {
            let t = k as f64 / steps.max(1) as f64;
            mark_disc(
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])],
                NEAR_HULL_NODES,
            );
        }
    }
    queried
}
