//! Building the stored residual: the natural-neighbour residual on a coarse grid, then level
//! after level of finer corrections on tiles, wherever the levels so far miss it.
//!
//! The refinement is driven by the error, measured where it is cheapest to know: at the nodes of
//! the next level (each level's new nodes are the midpoints of the cells above, where the spline
//! through their corners is least constrained) and at the samples themselves, through which the
//! natural-neighbour residual passes. A level queries the natural-neighbour residual only at its
//! nodes inside the cells that the level above flagged, so a build's cost grows with the table's
//! detail, not its area:
//!
//! 1. the coarse grid ([`COARSE_NODES`] a side) holds the residual at its nodes, as an
//!    interpolating spline;
//! 2. level `l` queries its nodes in the tiles of the flagged cells of level `l - 1` (all of them
//!    for level 1), and flags its cells where a corner, or a sample inside, is more than
//!    [`REFINE_TOLERANCE_PX`] off the levels so far (cells that cover no ray of the table, off the
//!    image or beyond its limits, are never flagged);
//! 3. the level's tiles are those within [`DILATION_CELLS`] of a flagged cell, and its spline is
//!    the one whose free coefficients (`tiles.rs`) interpolate the error at their nodes: a sparse
//!    symmetric positive definite system (the B-spline's 3 x 3 stencil restricted to the free
//!    coefficients, condition at most 9) solved by conjugate gradients;
//! 4. the next level probes the flagged cells again, and any cell left off after the correction.
//!
//! ARCHITECTURE.md, "The stored table", has the measurements behind the constants.

use super::base_model::BaseModel;
use super::fit::Fit;
use super::grid::ResidualGrid;
use super::natural::Query;
use super::stored::StoredResidual;
use super::tiles::{MAX_LEVEL, MAX_TILES, TILE_CELLS, TileAt, Tiles, free_mask, tiles_per_side};
use crate::error::Result;
use crate::parallel::map_range;
use crate::phi_limit::PhiLimit;
use crate::samples::ImageSize;
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::collections::{BTreeMap, BTreeSet};

/// Nodes per side of the coarse grid.
pub(crate) const COARSE_NODES: usize = 64;

/// How far the stored residual may be from the natural-neighbour residual at a node of the next
/// level or at a sample before a cell is refined, pixels (the table's contract is 0.01 px at most
/// and 0.002 px RMS over the coverage).
pub(crate) const REFINE_TOLERANCE_PX: f64 = 0.004;

/// The same for a model's exact samples, whose table is held to the model (0.05 px at most,
/// 0.01 px RMS) rather than to their interpolant, of which `lut samples` keeps 0.01 px of that
/// for the stored table (`models/sampling.rs`).
pub(crate) const EXACT_REFINE_TOLERANCE_PX: f64 = 0.008;

/// A level's tiles reach this many of its cells beyond each flagged cell, so that the corners of
/// every flagged cell are free coefficients (two would do) with a cell to spare.
const DILATION_CELLS: i64 = 3;

/// The fourth difference of the errors a level sees, along five nodes of a row or a column
/// through a cell's taps, above which the level's spline may stray between its nodes there, in
/// tolerances. An interpolating cubic spline of smooth values is off between the nodes by about
/// a 77th of it; at a kink (the hull's edge, where the residual starts to be held) by up to a
/// fifth, so that this keeps a kink's error near the tolerance.
const BEND_FOURTH_DIFFERENCE: f64 = 5.0;

/// How many rings of nodes beyond the coverage take the covered nodes' errors extended
/// ([`Layer::extend`]); farther ones keep the levels above (their error is taken as zero).
const EXTENSION_RINGS: usize = 3;

/// The tolerance of the refinement of a table of measured samples, or of a model's `exact` ones.
pub(crate) fn tolerance(exact: bool) -> f64 {
    if exact {
        EXACT_REFINE_TOLERANCE_PX
    } else {
        REFINE_TOLERANCE_PX
    }
}

/// How far short of its limit (where a model's image folds back) the rays of a model's exact
/// samples are followed, radians: half of the band next to the fold in which `lut samples`
/// judges no ray (`models/sampling.rs`, 1e-4 rad), for the limit's own error between whole
/// degrees.
const FOLD_MARGIN_RAD: f64 = 5e-5;

/// Owned nodes (and coefficients) of a tile.
const OWNED: usize = TILE_CELLS * TILE_CELLS;

/// What the table covers, for telling which cells need to follow the residual.
pub(crate) struct Coverage<'a> {
    pub(crate) max_phi_rad: f64,
    pub(crate) phi_limit: Option<&'a PhiLimit>,
    pub(crate) image: Option<ImageSize>,
    pub(crate) base: &'a BaseModel,
    /// Whether only the rays inside the samples' hull need following: for a model's exact
    /// samples, whose hull reaches beyond the frame (the ring off it) or stops a hair short of
    /// where the model folds (between the samples along the fold), where the residual is held
    /// with a kink no spline could follow at any spacing, while none of the rays between the
    /// hull and the fold is judged (`models/sampling.rs`), nor any within [`FOLD_MARGIN_RAD`]
    /// of it.
    pub(crate) within_hull: bool,
    /// How closely the stored residual follows the natural-neighbour residual over the
    /// coverage: [`REFINE_TOLERANCE_PX`], or [`EXACT_REFINE_TOLERANCE_PX`] for a model's exact
    /// samples.
    pub(crate) tolerance_px: f64,
}

impl Coverage<'_> {
    /// Whether the table covers the ray at azimuthal-plane point `p`, where the residual is
    /// `value`, and it needs following there: within the limits, its pixel on the image (and
    /// inside the hull, [`Coverage::within_hull`]).
    fn covers(&self, p: [f64; 2], value: Value) -> bool {
        let residual = value.residual;
        // Within the hull, a hair short of where the lens folds: the samples along the fold are
        // its hull there, and the interpolant bends sharply right next to a hull.
        let short_of_fold = |l: &PhiLimit| {
            let phi = (p[0] * p[0] + p[1] * p[1]).sqrt();
            phi == 0.0 || phi <= l.at(p[1].atan2(p[0])) - FOLD_MARGIN_RAD
        };
        if (self.within_hull && !value.inside)
            || p[0] * p[0] + p[1] * p[1] > self.max_phi_rad * self.max_phi_rad
            || self.phi_limit.is_some_and(|l| !l.covers(p))
            || (self.within_hull && self.phi_limit.is_some_and(|l| !short_of_fold(l)))
        {
            return false;
        }
        self.image.is_none_or(|image| {
            let q = self.base.pixel(p);
            image.contains(nalgebra::Point2::new(q.x + residual[0], q.y + residual[1]))
        })
    }
}

/// What a build did, for the measurements.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Refinement {
    /// Natural-neighbour queries, the coarse grid's included.
    pub(crate) queries: usize,
    /// Tiles made at each level, from level 1.
    pub(crate) tiles: Vec<usize>,
    /// Queries made to fill tiles beyond the probed ones.
    pub(crate) fill_queries: usize,
    /// Whether the refinement stopped at [`MAX_TILES`].
    pub(crate) capped: bool,
}

/// The stored residual of `fit` over `cover`, refined until it follows the natural-neighbour
/// residual within the coverage's tolerance at every probed node and sample (or [`MAX_LEVEL`]
/// or [`MAX_TILES`] is reached), and what it took.
pub(crate) fn stored_residual(fit: &Fit, cover: &Coverage) -> Result<(StoredResidual, Refinement)> {
    let tolerance = cover.tolerance_px;
    let n = COARSE_NODES;
    let half = ResidualGrid::layout(cover.max_phi_rad, n);
    let spacing = 2.0 * half / (n - 1) as f64;
    let coarse = coarse_values(fit, n, half);
    let mut stats = Refinement {
        queries: coarse.iter().filter(|v| v.is_some()).count(),
        tiles: Vec::new(),
        fill_queries: 0,
        capped: false,
    };
    // The table covers some nodes; the others' values beyond the samples' hull (and beyond the
    // grid's disc) are the others' extended, so that the coarse spline has no kink there.
    let covered: Vec<bool> = coarse
        .iter()
        .enumerate()
        .map(|(k, v)| v.is_some_and(|v| cover.covers(ResidualGrid::node_position(n, half, k), v)))
        .collect();
    let residuals: Vec<Option<[f64; 2]>> = coarse.iter().map(|v| v.map(|v| v.residual)).collect();
    let kept: Vec<bool> = coarse
        .iter()
        .zip(&covered)
        .map(|(v, c)| *c || v.is_some_and(|v| v.inside))
        .collect();
    let filled = extend_grid(n, &residuals, &kept);
    let grid = ResidualGrid::new(
        n,
        half,
        filled.iter().map(|v| [v[0] as f32, v[1] as f32]).collect(),
    )?;
    let cells = n - 1;
    let mut current = StoredResidual::coarse(grid);
    // The samples the table covers (a model's exact samples may lie beyond the frame).
    let samples: Vec<([f64; 2], [f64; 2])> = fit
        .residual
        .points()
        .filter(|(p, v)| {
            let value = Value {
                residual: *v,
                inside: true,
            };
            cover.covers(*p, value)
        })
        .collect();
    let mut made: BTreeMap<TileAt, Vec<[f32; 2]>> = BTreeMap::new();
    // Level 1 probes where the coarse grid's values bend and round the samples it misses.
    let mut above = Layer::coarse(n, &coarse, &filled, &covered);
    let coarse_tiles: Vec<[u32; 2]> = above.slots.keys().copied().collect();
    let coarse_geometry = Geometry { half, spacing };
    let mut candidates = children(
        above
            .bent_cells(&coarse_tiles, tolerance)
            .into_iter()
            .chain(samples_off(&samples, &current, &coarse_geometry, tolerance)),
    );
    for level in 1..=MAX_LEVEL {
        if candidates.is_empty() {
            break;
        }
        let geometry = Geometry {
            half,
            spacing: spacing / f64::from(1u32 << level),
        };
        let mut layer = Layer::default();
        let corners = candidates.iter().flat_map(|&c| cell_corners(c));
        stats.queries += layer.ensure(corners, &above, &geometry, fit, &current, cover);
        // Flag the cells that are off where they matter: at a covered corner, or at a sample.
        let probed: HashSet<[usize; 2]> = candidates.iter().copied().collect();
        let mut flagged: BTreeSet<[usize; 2]> = candidates
            .iter()
            .copied()
            .filter(|&c| layer.is_off(c, tolerance))
            .chain(
                samples_off(&samples, &current, &geometry, tolerance)
                    .into_iter()
                    .filter(|c| probed.contains(c)),
            )
            .collect();
        if flagged.is_empty() {
            break;
        }
        // The level's tiles: every tile within the dilation of a flagged cell (less than a
        // tile, so the corners of its square name all its tiles).
        let last = (tiles_per_side(cells, level) * TILE_CELLS) as i64 - 1;
        let present: Vec<[u32; 2]> = flagged
            .iter()
            .flat_map(|c| {
                [(-1, -1), (1, -1), (-1, 1), (1, 1)].map(|(dc, dr)| {
                    let x = (c[0] as i64 + dc * DILATION_CELLS).clamp(0, last);
                    let y = (c[1] as i64 + dr * DILATION_CELLS).clamp(0, last);
                    tile_of([x as usize, y as usize])
                })
            })
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        // A refinement beyond the file's limit stops short of this level: the table is then
        // as close as the levels above make it (a build's checks say how close).
        let ancestors: BTreeSet<TileAt> = present
            .iter()
            .flat_map(|t| {
                std::iter::successors(
                    Some(TileAt {
                        level: level as u8,
                        column: t[0],
                        row: t[1],
                    }),
                    |a| a.parent(),
                )
            })
            .filter(|a| !made.contains_key(a))
            .collect();
        if made.len() + ancestors.len() > MAX_TILES {
            stats.capped = true;
            break;
        }
        let nodes = present.iter().flat_map(|&t| tile_nodes(t));
        let fill = layer.ensure(nodes, &above, &geometry, fit, &current, cover);
        stats.queries += fill;
        stats.fill_queries += fill;
        let system = System::new(&present, &layer);
        let corrections = system.solve();
        stats.tiles.push(present.len());
        for (t, c) in present.iter().zip(&corrections) {
            let at = TileAt {
                level: level as u8,
                column: t[0],
                row: t[1],
            };
            made.insert(at, c.iter().map(|v| [v[0] as f32, v[1] as f32]).collect());
            // Every tile lies in a tile of the level above (an empty one where that level had
            // none there: it holds no correction, only the way down).
            let mut parent = at.parent();
            while let Some(p) = parent {
                if made.contains_key(&p) {
                    break;
                }
                made.insert(p, vec![[0.0; 2]; OWNED]);
                parent = p.parent();
            }
        }
        current = StoredResidual::new(
            current.grid,
            Tiles::new(cells, made.iter().map(|(a, c)| (*a, c.clone())).collect())?,
        );
        // The next level probes where the errors the level corrected bend (its spline may
        // stray between its nodes there), the cells left off at a corner (near the tiles' edges,
        // whose coefficients are not free) and those with a sample still off. (Where the level
        // corrected nothing, the levels above were judged at its nodes already.)
        let bent = layer.bent_cells(&present, tolerance);
        layer.subtract(&system, &corrections);
        let present_cells = present.iter().flat_map(|&t| tile_cells(t));
        let left_off: Vec<[usize; 2]> = probed
            .iter()
            .copied()
            .chain(present_cells)
            .filter(|&c| layer.is_off(c, tolerance))
            .collect();
        flagged.clear();
        candidates = children(
            left_off
                .into_iter()
                .chain(bent)
                .chain(samples_off(&samples, &current, &geometry, tolerance)),
        );
        above = layer;
    }
    Ok((current, stats))
}

/// The cells of `geometry`'s level where a sample is more than the tolerance off `current`.
fn samples_off(
    samples: &[([f64; 2], [f64; 2])],
    current: &StoredResidual,
    geometry: &Geometry,
    tolerance_px: f64,
) -> Vec<[usize; 2]> {
    map_range(samples.len(), |k| {
        let (p, v) = samples[k];
        let r = current.residual(p);
        let (dx, dy) = (v[0] - r[0], v[1] - r[1]);
        (dx * dx + dy * dy > tolerance_px * tolerance_px).then(|| geometry.cell(p))
    })
    .into_iter()
    .flatten()
    .collect()
}

/// The cells of the next level under `cells` of this one, each once, sorted.
fn children(cells: impl Iterator<Item = [usize; 2]>) -> Vec<[usize; 2]> {
    cells
        .flat_map(|c| [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(i, j)| [2 * c[0] + i, 2 * c[1] + j]))
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect()
}

/// The four corner nodes of cell `c`.
fn cell_corners(c: [usize; 2]) -> [[usize; 2]; 4] {
    [c, [c[0] + 1, c[1]], [c[0], c[1] + 1], [c[0] + 1, c[1] + 1]]
}

/// A level's node positions: node `(i, j)` is at `-half + (i, j) * spacing`.
struct Geometry {
    half: f64,
    spacing: f64,
}

impl Geometry {
    fn position(&self, node: [usize; 2]) -> [f64; 2] {
        [
            -self.half + node[0] as f64 * self.spacing,
            -self.half + node[1] as f64 * self.spacing,
        ]
    }

    /// The cell holding the azimuthal-plane point `p` (inside the grid).
    fn cell(&self, p: [f64; 2]) -> [usize; 2] {
        [
            ((p[0] + self.half) / self.spacing) as usize,
            ((p[1] + self.half) / self.spacing) as usize,
        ]
    }
}

/// The tile (column, row) that holds a level's cell or node.
fn tile_of(c: [usize; 2]) -> [u32; 2] {
    [(c[0] / TILE_CELLS) as u32, (c[1] / TILE_CELLS) as u32]
}

/// The cells of tile `t`.
fn tile_cells(t: [u32; 2]) -> impl Iterator<Item = [usize; 2]> {
    let (c, r) = (t[0] as usize * TILE_CELLS, t[1] as usize * TILE_CELLS);
    (0..OWNED).map(move |k| [c + k % TILE_CELLS, r + k / TILE_CELLS])
}

/// The nodes of tile `t`'s cells: its own and the next tiles' first row and column.
fn tile_nodes(t: [u32; 2]) -> impl Iterator<Item = [usize; 2]> {
    let (c, r) = (t[0] as usize * TILE_CELLS, t[1] as usize * TILE_CELLS);
    (0..=TILE_CELLS).flat_map(move |j| (0..=TILE_CELLS).map(move |i| [c + i, r + j]))
}

/// Nodes per side of a tile's [`Window`]: from the node before its first to two past its last.
const W: usize = TILE_CELLS + 3;

/// A tile's nodes and the ring round them ([`W`] x [`W`], row-major), with the residual and its
/// error (NaN where not known): every node the tile's cells' taps reach.
struct Window {
    errors: [[f64; 2]; W * W],
    covered: [bool; W * W],
}

/// The cells of tile `t` where the errors along a row or a column of their taps (five nodes)
/// have a fourth difference above `threshold_px`: where a spline through them
/// may stray between the nodes. Rows and columns with a node not known are not judged.
fn bent_in(t: [u32; 2], window: &Window, threshold_px: f64) -> Vec<[usize; 2]> {
    let origin = [t[0] as usize * TILE_CELLS, t[1] as usize * TILE_CELLS];
    // Window coordinates (from the node before the tile's first).
    let e = |i: usize, j: usize| {
        let e = window.errors[j * W + i];
        (!e[0].is_nan()).then_some(e)
    };
    let bends = |n: [Option<[f64; 2]>; 5]| {
        let [Some(a), Some(b), Some(c), Some(d), Some(f)] = n else {
            return false;
        };
        (0..2).any(|ch| {
            (f[ch] - 4.0 * d[ch] + 6.0 * c[ch] - 4.0 * b[ch] + a[ch]).abs() > threshold_px
        })
    };
    let mut out = Vec::new();
    for j in 0..TILE_CELLS {
        for i in 0..TILE_CELLS {
            // Five nodes along each row and column of the cell's taps (window nodes i..i+4,
            // j..j+4), the last cell's from one node before.
            let (si, sj) = (i.min(W - 5), j.min(W - 5));
            let bent = (0..4).any(|k| {
                bends(std::array::from_fn(|m| e(si + m, j + k)))
                    || bends(std::array::from_fn(|m| e(i + k, sj + m)))
            });
            if bent {
                out.push([origin[0] + i, origin[1] + j]);
            }
        }
    }
    out
}

/// One level's nodes, by the tile that owns them: the natural-neighbour residual there and its
/// error against the levels so far.
#[derive(Default)]
struct Layer {
    slots: HashMap<[u32; 2], usize>,
    /// The natural-neighbour residual; NaN where not known.
    values: Vec<[[f64; 2]; OWNED]>,
    /// What the levels so far miss of it (where the table covers the node's ray; elsewhere
    /// the covered neighbours' extended, [`Layer::extend`]); NaN where not known.
    errors: Vec<[[f64; 2]; OWNED]>,
    /// Whether the table covers the node's ray.
    covered: Vec<[bool; OWNED]>,
    /// Whether the node is inside the samples' hull.
    inside: Vec<[bool; OWNED]>,
}

impl Layer {
    /// The coarse grid's node values as a layer (level 0): for level 1's even nodes, and for
    /// where they bend.
    fn coarse(n: usize, values: &[Option<Value>], grid: &[[f64; 2]], covered: &[bool]) -> Self {
        let mut layer = Layer::default();
        for (k, v) in values.iter().enumerate() {
            if let Some(v) = v {
                let node = [k % n, k / n];
                let slot = layer.slot(tile_of(node));
                let i = local(node);
                // What the coarse grid interpolates, from nothing.
                layer.values[slot][i] = v.residual;
                layer.inside[slot][i] = v.inside;
                layer.errors[slot][i] = grid[k];
                layer.covered[slot][i] = covered[k];
            }
        }
        layer
    }

    /// Whether a corner of cell `c` whose ray the table covers is more than the tolerance off
    /// (corners not known are not judged).
    fn is_off(&self, c: [usize; 2], tolerance_px: f64) -> bool {
        cell_corners(c).into_iter().any(|node| {
            self.slots.get(&tile_of(node)).is_some_and(|&slot| {
                let k = local(node);
                let e = self.errors[slot][k];
                self.covered[slot][k] && e[0] * e[0] + e[1] * e[1] > tolerance_px * tolerance_px
            })
        })
    }

    /// The slot of tile `t`, made if new.
    fn slot(&mut self, t: [u32; 2]) -> usize {
        *self.slots.entry(t).or_insert_with(|| {
            self.values.push([[f64::NAN; 2]; OWNED]);
            self.errors.push([[f64::NAN; 2]; OWNED]);
            self.covered.push([false; OWNED]);
            self.inside.push([false; OWNED]);
            self.values.len() - 1
        })
    }

    fn value(&self, node: [usize; 2]) -> Option<Value> {
        let slot = *self.slots.get(&tile_of(node))?;
        let k = local(node);
        let residual = self.values[slot][k];
        (!residual[0].is_nan()).then(|| Value {
            residual,
            inside: self.inside[slot][k],
        })
    }

    /// Makes sure the residual and its error are known at `nodes`: an even node from the level
    /// above where it has it, the others queried; at the nodes the table does not cover beyond
    /// the samples' hull, the error is the covered nodes' extended ([`Layer::extend`]). Returns
    /// the queries made.
    fn ensure(
        &mut self,
        nodes: impl Iterator<Item = [usize; 2]>,
        above: &Layer,
        geometry: &Geometry,
        fit: &Fit,
        current: &StoredResidual,
        cover: &Coverage,
    ) -> usize {
        // (slot, index, node) of each node not yet known.
        let mut wanted: Vec<(usize, usize, [usize; 2])> = Vec::new();
        for node in nodes {
            let slot = self.slot(tile_of(node));
            let k = local(node);
            // Scheduled: the error's first channel marks it.
            if self.values[slot][k][0].is_nan() && self.errors[slot][k][0].is_nan() {
                self.errors[slot][k][0] = f64::INFINITY;
                wanted.push((slot, k, node));
            }
        }
        let reused: Vec<Option<Value>> = wanted
            .iter()
            .map(|(_, _, n)| {
                (n[0] % 2 == 0 && n[1] % 2 == 0)
                    .then(|| above.value([n[0] / 2, n[1] / 2]))
                    .flatten()
            })
            .collect();
        let queried: Vec<usize> = (0..wanted.len()).filter(|&k| reused[k].is_none()).collect();
        let points: Vec<[f64; 2]> = queried
            .iter()
            .map(|&k| geometry.position(wanted[k].2))
            .collect();
        let mut values = reused;
        for (k, v) in queried.iter().zip(query_all(fit, &points)) {
            values[*k] = Some(v);
        }
        let approx = map_range(wanted.len(), |k| {
            current.residual(geometry.position(wanted[k].2))
        });
        let mut uncovered = Vec::new();
        for ((&(slot, k, node), v), a) in wanted.iter().zip(values).zip(approx) {
            let v = v.expect("a value for every wanted node");
            self.values[slot][k] = v.residual;
            self.inside[slot][k] = v.inside;
            self.errors[slot][k] = [v.residual[0] - a[0], v.residual[1] - a[1]];
            self.covered[slot][k] = cover.covers(geometry.position(node), v);
            // Beyond the hull the residual is held, with a kink at the hull: there, off the
            // coverage, the covered errors are extended instead.
            if !self.covered[slot][k] && !v.inside {
                uncovered.push(node);
            }
        }
        self.extend(&uncovered);
        queried.len()
    }

    /// Replaces the errors at `nodes`, which the table does not cover and which lie beyond the
    /// samples' hull, by the covered nodes' extended outwards, ring by ring
    /// ([`EXTENSION_RINGS`]; zero beyond): what lies beyond the coverage (the frame's edge, a
    /// fold, the phi limit) need not be followed, and the natural-neighbour residual held there
    /// would only make the spline ring into the covered side from the kink at the hull.
    fn extend(&mut self, nodes: &[[usize; 2]]) {
        let at = |layer: &Layer, n: [i64; 2]| -> Option<(usize, usize)> {
            if n[0] < 0 || n[1] < 0 {
                return None;
            }
            let n = [n[0] as usize, n[1] as usize];
            layer.slots.get(&tile_of(n)).map(|&s| (s, local(n)))
        };
        let mut open: Vec<(usize, usize, [usize; 2])> = nodes
            .iter()
            .filter_map(|&n| at(self, [n[0] as i64, n[1] as i64]).map(|(s, k)| (s, k, n)))
            .collect();
        for &(s, k, _) in &open {
            self.errors[s][k] = [f64::NAN; 2];
        }
        for _ in 0..EXTENSION_RINGS {
            let filled: Vec<Option<[f64; 2]>> = open
                .iter()
                .map(|&(_, _, n)| {
                    let (mut sum, mut count) = ([0.0; 2], 0.0);
                    for dj in -1..=1 {
                        for di in -1..=1 {
                            let m = [n[0] as i64 + di, n[1] as i64 + dj];
                            if let Some((s, k)) = at(self, m) {
                                let e = self.errors[s][k];
                                if !e[0].is_nan() && !e[0].is_infinite() {
                                    sum[0] += e[0];
                                    sum[1] += e[1];
                                    count += 1.0;
                                }
                            }
                        }
                    }
                    (count > 0.0).then(|| [sum[0] / count, sum[1] / count])
                })
                .collect();
            let mut still = Vec::new();
            for (&(s, k, n), f) in open.iter().zip(filled) {
                match f {
                    Some(e) => self.errors[s][k] = e,
                    None => still.push((s, k, n)),
                }
            }
            open = still;
        }
        for (s, k, _) in open {
            self.errors[s][k] = [0.0; 2];
        }
    }

    /// The [`Window`] of each tile of `tiles`.
    fn windows(&self, tiles: &[[u32; 2]]) -> Vec<Window> {
        map_range(tiles.len(), |k| {
            let t = tiles[k];
            let mut w = Window {
                errors: [[f64::NAN; 2]; W * W],
                covered: [false; W * W],
            };
            // Window entry b is node b - 1 of the tile: the tile before's last, the tile's
            // own, the tile after's first two.
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    let (c, r) = (i64::from(t[0]) + dc, i64::from(t[1]) + dr);
                    if c < 0 || r < 0 {
                        continue;
                    }
                    let Some(&slot) = self.slots.get(&[c as u32, r as u32]) else {
                        continue;
                    };
                    let span = |d: i64| -> std::ops::Range<usize> {
                        match d {
                            -1 => TILE_CELLS - 1..TILE_CELLS,
                            0 => 0..TILE_CELLS,
                            _ => 0..2,
                        }
                    };
                    let start = |d: i64| -> usize {
                        match d {
                            -1 => 0,
                            0 => 1,
                            _ => TILE_CELLS + 1,
                        }
                    };
                    for (bj, j) in span(dr).enumerate() {
                        for (bi, i) in span(dc).enumerate() {
                            let at = (start(dr) + bj) * W + start(dc) + bi;
                            w.covered[at] = self.covered[slot][j * TILE_CELLS + i];
                            let e = self.errors[slot][j * TILE_CELLS + i];
                            // A node scheduled but not known has no error either.
                            w.errors[at] = if e[0].is_infinite() { [f64::NAN; 2] } else { e };
                        }
                    }
                }
            }
            w
        })
    }

    /// The cells of `tiles` where the errors bend ([`bent_in`]).
    fn bent_cells(&self, tiles: &[[u32; 2]], tolerance_px: f64) -> Vec<[usize; 2]> {
        let windows = self.windows(tiles);
        map_range(tiles.len(), |k| {
            bent_in(tiles[k], &windows[k], BEND_FOURTH_DIFFERENCE * tolerance_px)
        })
        .into_iter()
        .flatten()
        .collect()
    }

    /// Takes the level's correction (the tiles' owned coefficients) off the errors at the
    /// nodes of its tiles (elsewhere it is zero).
    fn subtract(&mut self, system: &System, coefficients: &[[[f64; 2]; OWNED]]) {
        let values = system.stencil(coefficients, false);
        for (t, f) in system.tiles.iter().zip(values) {
            let Some(&slot) = self.slots.get(t) else {
                continue;
            };
            for (e, f) in self.errors[slot].iter_mut().zip(f) {
                if !e[0].is_nan() {
                    e[0] -= f[0];
                    e[1] -= f[1];
                }
            }
        }
    }
}

/// A node's index among its tile's owned nodes.
fn local(node: [usize; 2]) -> usize {
    (node[1] % TILE_CELLS) * TILE_CELLS + node[0] % TILE_CELLS
}

/// The natural-neighbour residual at `points`, in parallel.
fn query_all(fit: &Fit, points: &[[f64; 2]]) -> Vec<Value> {
    const CHUNK: usize = 256;
    let chunks = map_range(points.len().div_ceil(CHUNK), |c| {
        let mut query: Query = fit.residual.query();
        points[c * CHUNK..((c + 1) * CHUNK).min(points.len())]
            .iter()
            .map(|p| {
                let (residual, inside) = query.residual_and_inside(*p);
                Value { residual, inside }
            })
            .collect::<Vec<_>>()
    });
    chunks.into_iter().flatten().collect()
}

/// The natural-neighbour residual at a node, and whether the node is inside the samples' hull.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Value {
    residual: [f64; 2],
    inside: bool,
}

/// The natural-neighbour residual at the coarse grid's nodes in its inscribed disc, and at the
/// middle node of a row that misses the disc (row-major; `None` elsewhere).
fn coarse_values(fit: &Fit, n: usize, half: f64) -> Vec<Option<Value>> {
    let in_disc = |i: usize, j: usize| {
        let p = ResidualGrid::node_position(n, half, j * n + i);
        p[0] * p[0] + p[1] * p[1] <= half * half
    };
    let wanted: Vec<usize> = (0..n * n)
        .filter(|&k| {
            let (i, j) = (k % n, k / n);
            in_disc(i, j) || (i == n / 2 && !in_disc(i - 1, j) && !in_disc(i, j))
        })
        .collect();
    let points: Vec<[f64; 2]> = wanted
        .iter()
        .map(|&k| ResidualGrid::node_position(n, half, k))
        .collect();
    let mut values = vec![None; n * n];
    for (k, v) in wanted.into_iter().zip(query_all(fit, &points)) {
        values[k] = Some(v);
    }
    values
}

/// The coarse grid's values: the natural-neighbour residual at the nodes `kept` (those the
/// table covers or inside the samples' hull), and elsewhere the average of the neighbours
/// already set, ring by ring outwards. Where no node is kept (a degenerate table), the
/// natural-neighbour residual wherever it was queried.
fn extend_grid(n: usize, values: &[Option<[f64; 2]>], covered: &[bool]) -> Vec<[f64; 2]> {
    let mut known: Vec<Option<[f64; 2]>> = values
        .iter()
        .zip(covered)
        .map(|(v, c)| v.filter(|_| *c))
        .collect();
    if known.iter().all(Option::is_none) {
        known = values.to_vec();
    }
    while known.iter().any(Option::is_none) {
        let next: Vec<Option<[f64; 2]>> = (0..n * n)
            .map(|k| {
                known[k].or_else(|| {
                    let (i, j) = ((k % n) as i64, (k / n) as i64);
                    let (mut sum, mut count) = ([0.0; 2], 0.0);
                    for dj in -1..=1 {
                        for di in -1..=1 {
                            let (a, b) = (i + di, j + dj);
                            if (0..n as i64).contains(&a)
                                && (0..n as i64).contains(&b)
                                && let Some(v) = known[b as usize * n + a as usize]
                            {
                                sum[0] += v[0];
                                sum[1] += v[1];
                                count += 1.0;
                            }
                        }
                    }
                    (count > 0.0).then(|| [sum[0] / count, sum[1] / count])
                })
            })
            .collect();
        known = next;
    }
    known
        .into_iter()
        .map(|v| v.expect("every node set"))
        .collect()
}

/// A level's correction as a linear system: its tiles (column, row), their neighbours among
/// them, which of their coefficients are free, and the errors at those nodes.
struct System {
    tiles: Vec<[u32; 2]>,
    /// Each tile's neighbours, `(dr + 1) * 3 + dc + 1`.
    around: Vec<[Option<usize>; 9]>,
    free: Vec<[bool; OWNED]>,
    rhs: Vec<[[f64; 2]; OWNED]>,
}

impl System {
    fn new(tiles: &[[u32; 2]], layer: &Layer) -> Self {
        let index: HashMap<[u32; 2], usize> =
            tiles.iter().enumerate().map(|(k, t)| (*t, k)).collect();
        let around: Vec<[Option<usize>; 9]> = tiles
            .iter()
            .map(|t| {
                std::array::from_fn(|n| {
                    let (dc, dr) = (n as i64 % 3 - 1, n as i64 / 3 - 1);
                    let (c, r) = (i64::from(t[0]) + dc, i64::from(t[1]) + dr);
                    (c >= 0 && r >= 0)
                        .then(|| index.get(&[c as u32, r as u32]).copied())
                        .flatten()
                })
            })
            .collect();
        let free: Vec<[bool; OWNED]> = around
            .iter()
            .map(|a| free_mask(&a.map(|n| n.is_some())))
            .collect();
        let rhs = tiles
            .iter()
            .zip(&free)
            .map(|(t, f)| {
                let slot = layer.slots[t];
                std::array::from_fn(|k| {
                    let e = layer.errors[slot][k];
                    // A free node whose error is unknown (the interpolant does not cover it:
                    // wild samples, a sliver of a hull) gets no correction.
                    if f[k] && e[0].is_finite() && e[1].is_finite() {
                        e
                    } else {
                        [0.0; 2]
                    }
                })
            })
            .collect();
        System {
            tiles: tiles.to_vec(),
            around,
            free,
            rhs,
        }
    }

    /// The free coefficients whose B-spline interpolates the errors at their nodes, by
    /// conjugate gradients (zero elsewhere).
    fn solve(&self) -> Vec<[[f64; 2]; OWNED]> {
        conjugate_gradients(|x| self.stencil(x, true), &self.rhs)
    }

    /// The B-spline of coefficients `x` at the tiles' owned nodes: its 3 x 3 stencil,
    /// `(1, 4, 1) / 6` each way; at the free nodes alone if `free_only` (zero at the others).
    fn stencil(&self, x: &[[[f64; 2]; OWNED]], free_only: bool) -> Vec<[[f64; 2]; OWNED]> {
        const P: usize = TILE_CELLS + 2;
        let split = |c: usize| -> (usize, usize) {
            if c == 0 {
                (0, TILE_CELLS - 1)
            } else if c <= TILE_CELLS {
                (1, c - 1)
            } else {
                (2, 0)
            }
        };
        map_range(x.len(), |t| {
            // The tile's coefficients with a ring of its neighbours'.
            let mut padded = [[0.0f64; 2]; P * P];
            for pj in 0..P {
                let (nr, lj) = split(pj);
                for pi in 0..P {
                    let (nc, li) = split(pi);
                    if let Some(n) = self.around[t][nr * 3 + nc] {
                        padded[pj * P + pi] = x[n][lj * TILE_CELLS + li];
                    }
                }
            }
            // Rows, then columns.
            let mut rows = [[0.0f64; 2]; P * TILE_CELLS];
            for pj in 0..P {
                for i in 0..TILE_CELLS {
                    let (a, b, c) = (
                        padded[pj * P + i],
                        padded[pj * P + i + 1],
                        padded[pj * P + i + 2],
                    );
                    rows[pj * TILE_CELLS + i] = [
                        (a[0] + 4.0 * b[0] + c[0]) / 6.0,
                        (a[1] + 4.0 * b[1] + c[1]) / 6.0,
                    ];
                }
            }
            std::array::from_fn(|k| {
                if free_only && !self.free[t][k] {
                    return [0.0; 2];
                }
                let (i, j) = (k % TILE_CELLS, k / TILE_CELLS);
                let (a, b, c) = (
                    rows[j * TILE_CELLS + i],
                    rows[(j + 1) * TILE_CELLS + i],
                    rows[(j + 2) * TILE_CELLS + i],
                );
                [
                    (a[0] + 4.0 * b[0] + c[0]) / 6.0,
                    (a[1] + 4.0 * b[1] + c[1]) / 6.0,
                ]
            })
        })
    }
}

/// Iterations of [`conjugate_gradients`] at most (the system's condition is at most 9: each
/// halves the error at least).
const CG_ITERATIONS: usize = 60;

/// The solution's residual at which [`conjugate_gradients`] stops, relative to the right-hand
/// side's.
const CG_TOLERANCE: f64 = 1e-7;

/// Solves `apply(x) = b` for a symmetric positive definite `apply`.
fn conjugate_gradients(
    apply: impl Fn(&[[[f64; 2]; OWNED]]) -> Vec<[[f64; 2]; OWNED]>,
    b: &[[[f64; 2]; OWNED]],
) -> Vec<[[f64; 2]; OWNED]> {
    let dot = |a: &[[[f64; 2]; OWNED]], b: &[[[f64; 2]; OWNED]]| -> f64 {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| x.iter().zip(y))
            .map(|(x, y)| x[0] * y[0] + x[1] * y[1])
            .sum()
    };
    let axpy = |y: &mut [[[f64; 2]; OWNED]], a: f64, x: &[[[f64; 2]; OWNED]]| {
        for (ty, tx) in y.iter_mut().zip(x) {
            for (v, w) in ty.iter_mut().zip(tx) {
                v[0] += a * w[0];
                v[1] += a * w[1];
            }
        }
    };
    let mut x = vec![[[0.0; 2]; OWNED]; b.len()];
    let mut r = b.to_vec();
    let mut p = r.clone();
    let mut rs = dot(&r, &r);
    let stop = rs * CG_TOLERANCE * CG_TOLERANCE;
    for _ in 0..CG_ITERATIONS {
        if rs <= stop || rs == 0.0 {
            break;
        }
        let ap = apply(&p);
        let alpha = rs / dot(&p, &ap);
        axpy(&mut x, alpha, &p);
        axpy(&mut r, -alpha, &ap);
        let next = dot(&r, &r);
        let beta = next / rs;
        rs = next;
        for (tp, tr) in p.iter_mut().zip(&r) {
            for (v, w) in tp.iter_mut().zip(tr) {
                v[0] = w[0] + beta * v[0];
                v[1] = w[1] + beta * v[1];
            }
        }
    }
    x
}
