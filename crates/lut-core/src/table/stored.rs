//! The stored residual: the coarse grid ([`ResidualGrid`]) plus its refinement ([`Tiles`]), and
//! how far it bends ([`Roughness`], which the maps read).

use super::grid::ResidualGrid;
use super::tiles::{TILE_BLOCK, TILE_CELLS, TileAt, Tiles, block_spline, merged_block};

/// What a table stores of its residual: a coarse cubic B-spline grid over the azimuthal plane
/// and, where that misses the natural-neighbour residual, levels of finer B-spline corrections
/// on tiles (`tiles.rs`). The sum is a C2 spline.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct StoredResidual {
    pub(crate) grid: ResidualGrid,
    pub(crate) tiles: Tiles,
    /// For each tile, the sum of the coarse grid and the levels down to it as one block of its
    /// own level ([`merged_block`]): a lookup is 16 taps at any depth. Derived, not stored.
    merged: Vec<[f32; 2]>,
}

impl StoredResidual {
    pub(crate) fn new(grid: ResidualGrid, tiles: Tiles) -> Self {
        let n = grid.nodes() as i64;
        let coarse = grid.coefficients();
        let block = TILE_BLOCK * TILE_BLOCK;
        let mut merged: Vec<[f32; 2]> = Vec::with_capacity(tiles.tiles().len() * block);
        // Tiles go by level: a tile's parent comes before it.
        let index: rustc_hash::FxHashMap<TileAt, usize> = tiles
            .tiles()
            .iter()
            .enumerate()
            .map(|(k, t)| (t.at, k))
            .collect();
        for (k, tile) in tiles.tiles().iter().enumerate() {
            let own = tiles.block(k);
            let m = match tile.at.parent() {
                // Off the grid (never within a tile's reach of the coverage) counts as its edge.
                None => merged_block(tile.at, own, |c, r| {
                    coarse[(r.clamp(0, n - 1) * n + c.clamp(0, n - 1)) as usize]
                }),
                Some(parent) => {
                    let p = index[&parent];
                    let (pu, pv) = (
                        i64::from(parent.column) * TILE_CELLS as i64 - 1,
                        i64::from(parent.row) * TILE_CELLS as i64 - 1,
                    );
                    let above = &merged[p * block..][..block];
                    merged_block(tile.at, own, |c, r| {
                        // Within the parent's block: a child's reach is 1 + 2 coefficients of
                        // the parent's own.
                        let (i, j) = ((c - pu) as usize, (r - pv) as usize);
                        above[j * TILE_BLOCK + i]
                    })
                }
            };
            merged.extend(m);
        }
        StoredResidual {
            grid,
            tiles,
            merged,
        }
    }

    /// The coarse grid alone (a version 2 or 3 file's table).
    pub(crate) fn coarse(grid: ResidualGrid) -> Self {
        let tiles = Tiles::none(grid.nodes() - 1);
        StoredResidual::new(grid, tiles)
    }

    /// The point `p` of the azimuthal plane in the coarse grid's cells.
    pub(crate) fn grid_coordinates(&self, p: [f64; 2]) -> [f64; 2] {
        let half = self.grid.half_extent_rad();
        let scale = (self.grid.nodes() - 1) as f64 / (2.0 * half);
        [(p[0] + half) * scale, (p[1] + half) * scale]
    }

    /// The residual at an azimuthal-plane point: the deepest tile's merged block there, else
    /// the coarse grid.
    pub(crate) fn residual(&self, p: [f64; 2]) -> [f64; 2] {
        if self.tiles.depth() == 0 {
            return self.grid.residual(p);
        }
        let x = self.grid_coordinates(p);
        match self.tiles.deepest(x) {
            Some((k, scale)) => {
                let block = TILE_BLOCK * TILE_BLOCK;
                let at = self.tiles.tiles()[k].at;
                block_spline(&self.merged[k * block..][..block], at, x, scale)
            }
            None => self.grid.residual(p),
        }
    }

    /// The residual as the sum of the levels' splines (what [`StoredResidual::residual`]
    /// equals, up to the rounding of the merged blocks).
    #[cfg(test)]
    pub(crate) fn summed_residual(&self, p: [f64; 2]) -> [f64; 2] {
        let r = self.grid.residual(p);
        let c = self.tiles.correction(self.grid_coordinates(p));
        [r[0] + c[0], r[1] + c[1]]
    }
}

/// The level of refinement whose cells [`Roughness`] keeps: finer levels' roughness is kept as
/// the largest over each of its cells, coarser ones' spread over theirs.
const ROUGHNESS_LEVEL: usize = 2;

/// How far the stored residual bends within its cells, as a pyramid of maxima for box queries.
/// Level 0 holds, for each cell of refinement level [`ROUGHNESS_LEVEL`], the sum over the
/// residual's levels of the largest third difference of the B-spline coefficients of a cell's
/// 4x4 taps along `u` plus the largest along `v` (pixels: the spline's third derivative times its
/// spacing cubed) times `4^level` (the square of how much finer the level is than the coarse
/// grid, as the maps scale it); each level above the largest of 2x2 cells below.
///
/// A map reads it to know where interpolating between its nodes could miss detail of the table
/// finer than the nodes (see `map/mod.rs`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Roughness {
    /// Cells per side and their values, finest first.
    levels: Vec<(usize, Vec<f32>)>,
    /// Roughness-cell coordinates: `cell = (u + half_extent) * scale`.
    half_extent_rad: f64,
    scale: f64,
    /// The coarse grid's spacing, radians.
    spacing_rad: f64,
}

impl Roughness {
    pub(crate) fn new(stored: &StoredResidual) -> Self {
        let grid = &stored.grid;
        let coarse = grid.cell_roughness();
        let n = grid.nodes() - 1;
        let per = 1usize << ROUGHNESS_LEVEL;
        let cells = n * per;
        let mut level: Vec<f32> = (0..cells * cells)
            .map(|k| coarse[(k / cells / per) * n + (k % cells) / per])
            .collect();
        // Each level's largest roughness per roughness cell, then their sum.
        let tiles = &stored.tiles;
        let mut by_level: rustc_hash::FxHashMap<(usize, usize), f32> = Default::default();
        for (k, tile) in tiles.tiles().iter().enumerate() {
            let l = usize::from(tile.at.level);
            let values = tiles.tile_roughness(k);
            let weight = 4f32.powi(l as i32);
            for (cell, v) in values.iter().enumerate() {
                let (i, j) = (cell % TILE_CELLS, cell / TILE_CELLS);
                let c = tile.at.column as usize * TILE_CELLS + i;
                let r = tile.at.row as usize * TILE_CELLS + j;
                let v = v * weight;
                if l >= ROUGHNESS_LEVEL {
                    let (c, r) = (c >> (l - ROUGHNESS_LEVEL), r >> (l - ROUGHNESS_LEVEL));
                    let e = by_level.entry((l, r * cells + c)).or_insert(0.0);
                    *e = e.max(v);
                } else {
                    let spread = 1 << (ROUGHNESS_LEVEL - l);
                    for dr in 0..spread {
                        for dc in 0..spread {
                            let at = (r * spread + dr) * cells + c * spread + dc;
                            let e = by_level.entry((l, at)).or_insert(0.0);
                            *e = e.max(v);
                        }
                    }
                }
            }
        }
        for ((_, at), v) in by_level {
            if at < level.len() {
                level[at] += v;
            }
        }
        let mut levels = vec![(cells, level)];
        while levels.last().expect("a level").0 > 1 {
            let (below, values) = levels.last().expect("a level");
            let (below, up) = (*below, below.div_ceil(2));
            let at = |i: usize, j: usize| {
                if i < below && j < below {
                    values[j * below + i]
                } else {
                    0.0
                }
            };
            let next: Vec<f32> = (0..up * up)
                .map(|k| {
                    let (i, j) = (2 * (k % up), 2 * (k / up));
                    at(i, j)
                        .max(at(i + 1, j))
                        .max(at(i, j + 1))
                        .max(at(i + 1, j + 1))
                })
                .collect();
            levels.push((up, next));
        }
        let half = grid.half_extent_rad();
        Roughness {
            levels,
            half_extent_rad: half,
            scale: cells as f64 / (2.0 * half),
            spacing_rad: 2.0 * half / n as f64,
        }
    }

    /// The coarse grid's spacing, radians: the unit that [`Roughness::max_over`] is scaled to.
    pub(crate) fn spacing_rad(&self) -> f64 {
        self.spacing_rad
    }

    /// The largest value over the cells that the box `lo..hi` of the azimuthal plane touches
    /// (infinite where it leaves the grid's inner cells).
    pub(crate) fn max_over(&self, lo: [f64; 2], hi: [f64; 2]) -> f32 {
        let cells = self.levels[0].0;
        let cell = |c: f64| {
            // Truncation is the floor here: negative and NaN values are no cell.
            let x = (c + self.half_extent_rad) * self.scale;
            if x >= 0.0 && x < cells as f64 {
                Some(x as usize)
            } else {
                None
            }
        };
        let (Some(i0), Some(j0), Some(i1), Some(j1)) =
            (cell(lo[0]), cell(lo[1]), cell(hi[0]), cell(hi[1]))
        else {
            return f32::INFINITY;
        };
        let mut k = 0;
        while (i1 >> k) - (i0 >> k) > 1 || (j1 >> k) - (j0 >> k) > 1 {
            k += 1;
        }
        let (side, values) = &self.levels[k];
        let mut worst = 0f32;
        for j in (j0 >> k)..=(j1 >> k) {
            for i in (i0 >> k)..=(i1 >> k) {
                worst = worst.max(values[j * side + i]);
            }
        }
        worst
    }
}
