//! The stored residual's refinement: levels of square tiles below the coarse grid, each level a
//! cubic B-spline correction of the levels above it, present only where those miss the
//! natural-neighbour residual (`refine.rs` decides where).
//!
//! Level `l` (1, 2, ...) has `2^l` times the coarse grid's spacing per side; a tile is
//! [`TILE_CELLS`] x [`TILE_CELLS`] of its level's cells and lies inside one tile of the level
//! above, the coarse grid's cells grouped the same way being the roots: a quadtree. The residual
//! at a point is the coarse spline plus each level's correction down to the deepest tile there
//! (as the shaders sum it); on the CPU a lookup reads that tile's merged block instead
//! ([`merged_block`]: the same sum as one spline of the tile's level).
//!
//! A level's spline is zero outside its tiles, so only the coefficients whose support (4 x 4
//! cells) lies inside the level's tiles may be non-zero: they are the level's *free*
//! coefficients. The sum of the levels is then a C2 spline everywhere. Each tile owns the
//! `TILE_CELLS^2` coefficients at the lower corner nodes of its cells (what a `.lut` file stores)
//! and keeps a block of [`TILE_BLOCK`]^2 with its neighbours' (the 4 x 4 taps of each of its
//! cells: what a lookup and the shaders read).

use super::grid::{bspline_weights, spline_taps};
use crate::error::Error;

/// Cells per side of a tile.
pub(crate) const TILE_CELLS: usize = 8;

/// Coefficients per side of a tile's block: its cells' taps reach one node before the tile and
/// two past it.
pub(crate) const TILE_BLOCK: usize = TILE_CELLS + 3;

/// The deepest level of refinement: `2^-12` of the coarse grid's spacing.
pub(crate) const MAX_LEVEL: usize = 12;

/// The most tiles a table may have (a damaged file must not allocate gigabytes; 2^15 tiles are
/// 16 MiB of coefficients, far more than any lens needs).
pub(crate) const MAX_TILES: usize = 1 << 15;

/// A child slot without a tile.
pub(crate) const NO_TILE: u32 = u32::MAX;

/// Where a tile is: its level (1 ..= [`MAX_LEVEL`]) and its column and row among its level's
/// tiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct TileAt {
    pub(crate) level: u8,
    /// Tile row first, so that tiles sort by level, row, column.
    pub(crate) row: u32,
    pub(crate) column: u32,
}

impl TileAt {
    /// The tile of the level above that this one lies in (`None` at level 1, whose parents are
    /// the roots).
    pub(crate) fn parent(self) -> Option<TileAt> {
        (self.level > 1).then(|| TileAt {
            level: self.level - 1,
            row: self.row >> 1,
            column: self.column >> 1,
        })
    }

    /// The tile `(dc, dr)` tiles away on the same level, if on the grid.
    pub(crate) fn offset(self, dc: i64, dr: i64, per_side: usize) -> Option<TileAt> {
        let c = i64::from(self.column) + dc;
        let r = i64::from(self.row) + dr;
        let n = per_side as i64;
        ((0..n).contains(&c) && (0..n).contains(&r)).then_some(TileAt {
            level: self.level,
            row: r as u32,
            column: c as u32,
        })
    }
}

/// Why a refinement was refused: which tile (in the order given), if one, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TileError {
    pub(crate) tile: Option<usize>,
    pub(crate) message: String,
}

impl From<TileError> for Error {
    fn from(e: TileError) -> Self {
        match e.tile {
            Some(k) => Error::BadTableFile(format!("refinement tile {k}: {}", e.message)),
            None => Error::BadTableFile(e.message),
        }
    }
}

/// One tile: where it is and its four children (quadrant `(column & 1) + 2 (row & 1)` of the
/// level below; [`NO_TILE`] where there is none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tile {
    pub(crate) at: TileAt,
    pub(crate) children: [u32; 4],
}

/// The refinement of a coarse grid of `cells` cells per side.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tiles {
    /// The coarse grid's cells per side.
    cells: usize,
    /// Root tiles per side (the coarse cells grouped [`TILE_CELLS`] a side).
    roots: usize,
    /// Each root's four level-1 children, row-major.
    root_children: Vec<[u32; 4]>,
    /// The tiles, by level, then row, then column.
    tiles: Vec<Tile>,
    /// Each tile's owned coefficients, `TILE_CELLS^2` per tile, row-major.
    owned: Vec<[f32; 2]>,
    /// Each tile's block of taps, `TILE_BLOCK^2` per tile, row-major from the node before the
    /// tile's first.
    blocks: Vec<[f32; 2]>,
    /// The deepest level with a tile (0 without tiles).
    depth: usize,
}

/// Tiles per side at `level` of a coarse grid of `cells` cells per side.
pub(crate) fn tiles_per_side(cells: usize, level: usize) -> usize {
    (cells << level).div_ceil(TILE_CELLS)
}

/// Whether each owned coefficient of a tile is free, given which of its eight neighbours (and
/// itself, at index 4) are tiles: `present[(dr + 1) * 3 + dc + 1]`.
pub(crate) fn free_mask(present: &[bool; 9]) -> [bool; TILE_CELLS * TILE_CELLS] {
    // Coefficient `i` of a tile touches cells `i - 2 ..= i + 1`: the tile before for i < 2, the
    // tile after for the last.
    let reach = |i: usize| -> (i64, i64) {
        (
            if i < 2 { -1 } else { 0 },
            if i == TILE_CELLS - 1 { 1 } else { 0 },
        )
    };
    std::array::from_fn(|k| {
        let (i, j) = (k % TILE_CELLS, k / TILE_CELLS);
        let (c0, c1) = reach(i);
        let (r0, r1) = reach(j);
        (r0..=r1).all(|dr| (c0..=c1).all(|dc| present[((dr + 1) * 3 + dc + 1) as usize]))
    })
}

/// The spline of a block of [`TILE_BLOCK`]^2 coefficients of the tile at `at` (its own level's
/// taps, or the sum of the levels down to it: [`merged_block`]) at the point `x` of the coarse
/// grid (in its cells), `scale` being `2^level`.
pub(crate) fn block_spline(block: &[[f32; 2]], at: TileAt, x: [f64; 2], scale: f64) -> [f64; 2] {
    let (xu, xv) = (x[0] * scale, x[1] * scale);
    let (cu, cv) = (xu as usize, xv as usize);
    let i = cu - at.column as usize * TILE_CELLS;
    let j = cv - at.row as usize * TILE_CELLS;
    let wu = bspline_weights(xu - cu as f64);
    let wv = bspline_weights(xv - cv as f64);
    spline_taps(block, TILE_BLOCK, (i, j), (&wu, &wv))
}

/// The block of tile `at` that carries the whole residual over it: the coefficients of the
/// level above (`above(column, row)`, that level's global indices: the coarse grid's for level
/// 1, else the parent's merged block) refined to this level's spacing, plus the tile's own
/// `block`. A cubic B-spline is exactly one of half its spacing whose coefficients are
/// `(c[i-1] + 6 c[i] + c[i+1]) / 8` at the even nodes and `(c[i] + c[i+1]) / 2` at the odd
/// ones, each way; so a lookup there is 16 taps whatever the depth.
pub(crate) fn merged_block(
    at: TileAt,
    block: &[[f32; 2]],
    above: impl Fn(i64, i64) -> [f32; 2],
) -> Vec<[f32; 2]> {
    // The coefficients of the level above that fine index `g` takes, and their weights.
    let refine = |g: i64| -> [(i64, f64); 3] {
        let i = g.div_euclid(2);
        if g.rem_euclid(2) == 0 {
            [(i - 1, 0.125), (i, 0.75), (i + 1, 0.125)]
        } else {
            [(i, 0.5), (i + 1, 0.5), (i, 0.0)]
        }
    };
    let (su, sv) = (
        i64::from(at.column) * TILE_CELLS as i64 - 1,
        i64::from(at.row) * TILE_CELLS as i64 - 1,
    );
    (0..TILE_BLOCK * TILE_BLOCK)
        .map(|b| {
            let (bi, bj) = (b % TILE_BLOCK, b / TILE_BLOCK);
            let mut sum = [f64::from(block[b][0]), f64::from(block[b][1])];
            for (cv, wv) in refine(sv + bj as i64) {
                for (cu, wu) in refine(su + bi as i64) {
                    let c = above(cu, cv);
                    sum[0] += wu * wv * f64::from(c[0]);
                    sum[1] += wu * wv * f64::from(c[1]);
                }
            }
            [sum[0] as f32, sum[1] as f32]
        })
        .collect()
}

impl Tiles {
    /// No refinement of a coarse grid of `cells` cells per side.
    pub(crate) fn none(cells: usize) -> Self {
        let roots = cells.div_ceil(TILE_CELLS);
        Tiles {
            cells,
            roots,
            root_children: vec![[NO_TILE; 4]; roots * roots],
            tiles: Vec::new(),
            owned: Vec::new(),
            blocks: Vec::new(),
            depth: 0,
        }
    }

    /// The refinement of tiles `tiles` with their owned coefficients (`TILE_CELLS^2` each), as
    /// built or as read from a file, sorted by level, row and column. Fails, naming the tile, for
    /// a tile off its level's grid, out of order or given twice, one whose parent is missing, a coefficient that is not finite, and a
    /// non-zero coefficient that is not free (which would make the residual jump at the edge
    /// of the tiles).
    pub(crate) fn new(
        cells: usize,
        tiles: Vec<(TileAt, Vec<[f32; 2]>)>,
    ) -> std::result::Result<Self, TileError> {
        let bad = |k: usize, message: String| TileError {
            tile: Some(k),
            message,
        };
        if tiles.len() > MAX_TILES {
            return Err(TileError {
                tile: None,
                message: format!("{} refinement tiles (at most {MAX_TILES})", tiles.len()),
            });
        }
        for (k, (at, owned)) in tiles.iter().enumerate() {
            let level = usize::from(at.level);
            if !(1..=MAX_LEVEL).contains(&level) {
                return Err(bad(k, format!("level {level} is outside 1 to {MAX_LEVEL}")));
            }
            let side = tiles_per_side(cells, level);
            if at.column as usize >= side || at.row as usize >= side {
                return Err(bad(
                    k,
                    format!(
                        "column {}, row {} is off level {level}'s {side} x {side} tiles",
                        at.column, at.row
                    ),
                ));
            }
            if owned.len() != TILE_CELLS * TILE_CELLS {
                return Err(bad(k, format!("{} coefficients", owned.len())));
            }
            if let Some(i) = owned
                .iter()
                .position(|c| !(c[0].is_finite() && c[1].is_finite()))
            {
                return Err(bad(k, format!("coefficient {i} is not finite")));
            }
        }
        // The canonical order (what a file holds, and what makes a built table's bytes
        // deterministic): by level, row, column, each tile once.
        if let Some(k) = tiles.windows(2).position(|w| w[0].0 >= w[1].0) {
            let at = tiles[k + 1].0;
            let why = if tiles[k].0 == at {
                "is given twice"
            } else {
                "is out of order (tiles go by level, row, column)"
            };
            return Err(bad(
                k + 1,
                format!(
                    "level {}, column {}, row {} {why}",
                    at.level, at.column, at.row
                ),
            ));
        }
        let mut out = Tiles::none(cells);
        let index: rustc_hash::FxHashMap<TileAt, u32> = tiles
            .iter()
            .enumerate()
            .map(|(k, t)| (t.0, k as u32))
            .collect();
        for (k, (at, owned)) in tiles.iter().enumerate() {
            let slot = 2 * (at.row as usize & 1) + (at.column as usize & 1);
            match at.parent() {
                None => {
                    let root = (at.row as usize >> 1) * out.roots + (at.column as usize >> 1);
                    out.root_children[root][slot] = k as u32;
                }
                Some(parent) => match index.get(&parent) {
                    Some(&p) => {
                        // Parents sort before their children.
                        let p = p as usize;
                        out.tiles[p].children[slot] = k as u32;
                    }
                    None => {
                        return Err(bad(
                            k,
                            format!(
                                "level {}, column {}, row {} lies in no tile of level {}",
                                at.level,
                                at.column,
                                at.row,
                                at.level - 1
                            ),
                        ));
                    }
                },
            }
            out.tiles.push(Tile {
                at: *at,
                children: [NO_TILE; 4],
            });
            out.owned.extend_from_slice(owned);
            out.depth = out.depth.max(usize::from(at.level));
        }
        // Free coefficients, and the blocks.
        let neighbour = |at: TileAt, dc: i64, dr: i64| {
            at.offset(dc, dr, tiles_per_side(cells, usize::from(at.level)))
                .and_then(|n| index.get(&n).copied())
        };
        out.blocks = vec![[0.0; 2]; out.tiles.len() * TILE_BLOCK * TILE_BLOCK];
        for (k, tile) in out.tiles.iter().enumerate() {
            let around: [Option<u32>; 9] =
                std::array::from_fn(|n| neighbour(tile.at, n as i64 % 3 - 1, n as i64 / 3 - 1));
            let present = around.map(|n| n.is_some());
            let free = free_mask(&present);
            let owned = &out.owned[k * TILE_CELLS * TILE_CELLS..][..TILE_CELLS * TILE_CELLS];
            if let Some(i) = (0..owned.len()).find(|&i| !free[i] && owned[i] != [0.0; 2]) {
                return Err(bad(
                    k,
                    format!(
                        "coefficient {i} is not zero but touches a cell outside level {}'s tiles",
                        tile.at.level
                    ),
                ));
            }
            let block = &mut out.blocks[k * TILE_BLOCK * TILE_BLOCK..][..TILE_BLOCK * TILE_BLOCK];
            // Block entry b is coefficient b - 1 of the tile: the tile before's last, the tile's
            // own, the tile after's first two.
            let split = |b: usize| -> (usize, usize) {
                if b == 0 {
                    (0, TILE_CELLS - 1)
                } else if b <= TILE_CELLS {
                    (1, b - 1)
                } else {
                    (2, b - 1 - TILE_CELLS)
                }
            };
            for bj in 0..TILE_BLOCK {
                let (nr, j) = split(bj);
                for bi in 0..TILE_BLOCK {
                    let (nc, i) = split(bi);
                    if let Some(n) = around[nr * 3 + nc] {
                        block[bj * TILE_BLOCK + bi] =
                            out.owned[n as usize * TILE_CELLS * TILE_CELLS + j * TILE_CELLS + i];
                    }
                }
            }
        }
        Ok(out)
    }

    /// Root tiles per side.
    pub(crate) fn roots(&self) -> usize {
        self.roots
    }

    /// The roots' children, row-major.
    pub(crate) fn root_children(&self) -> &[[u32; 4]] {
        &self.root_children
    }

    /// The tiles, by level, row and column.
    pub(crate) fn tiles(&self) -> &[Tile] {
        &self.tiles
    }

    /// The tiles' owned coefficients, `TILE_CELLS^2` a tile.
    pub(crate) fn owned(&self) -> &[[f32; 2]] {
        &self.owned
    }

    /// The tiles' blocks of taps, `TILE_BLOCK^2` a tile.
    pub(crate) fn blocks(&self) -> &[[f32; 2]] {
        &self.blocks
    }

    /// The deepest level with a tile; 0 for none.
    pub(crate) fn depth(&self) -> usize {
        self.depth
    }

    /// The tile at `at`, if there is one.
    #[cfg(test)]
    pub(crate) fn find(&self, at: TileAt) -> Option<usize> {
        let level = usize::from(at.level);
        if level == 0 || level > self.depth {
            return None;
        }
        let (c, r) = (
            at.column as usize >> (level - 1),
            at.row as usize >> (level - 1),
        );
        let (rc, rr) = (c >> 1, r >> 1);
        if rc >= self.roots || rr >= self.roots {
            return None;
        }
        let mut k = self.root_children[rr * self.roots + rc][2 * (r & 1) + (c & 1)];
        for l in 2..=level {
            if k == NO_TILE {
                return None;
            }
            let shift = level - l;
            let (c, r) = (at.column as usize >> shift, at.row as usize >> shift);
            k = self.tiles[k as usize].children[2 * (r & 1) + (c & 1)];
        }
        (k != NO_TILE).then_some(k as usize)
    }

    /// The sum of the levels' corrections at the point `x` of the coarse grid, in its cells
    /// (`(u + half_extent) * cells / (2 half_extent)`): what the merged blocks carry
    /// (`stored.rs`), summed level by level.
    #[cfg(test)]
    pub(crate) fn correction(&self, x: [f64; 2]) -> [f64; 2] {
        let mut sum = [0.0; 2];
        self.descend(x, |k, scale| {
            let c = block_spline(self.block(k), self.tiles[k].at, x, scale);
            sum = [sum[0] + c[0], sum[1] + c[1]];
        });
        sum
    }

    /// The deepest tile at the point `x` of the coarse grid (in its cells) and its scale
    /// (`2^level`); `None` where no tile is.
    pub(crate) fn deepest(&self, x: [f64; 2]) -> Option<(usize, f64)> {
        let mut deepest = None;
        self.descend(x, |k, scale| deepest = Some((k, scale)));
        deepest
    }

    /// Calls `visit(tile, 2^level)` for each tile at `x` (in coarse cells), from level 1 down.
    fn descend(&self, x: [f64; 2], mut visit: impl FnMut(usize, f64)) {
        if self.depth == 0 || !(x[0] >= 0.0 && x[1] >= 0.0) {
            return;
        }
        // Truncation is the floor for these non-negative coordinates.
        let (rc, rr) = (x[0] as usize / TILE_CELLS, x[1] as usize / TILE_CELLS);
        if rc >= self.roots || rr >= self.roots {
            return;
        }
        let mut children = &self.root_children[rr * self.roots + rc];
        let mut scale = 1.0;
        for _ in 0..self.depth {
            scale *= 2.0;
            let (tu, tv) = (
                (x[0] * scale) as usize / TILE_CELLS,
                (x[1] * scale) as usize / TILE_CELLS,
            );
            let k = children[2 * (tv & 1) + (tu & 1)];
            if k == NO_TILE {
                return;
            }
            visit(k as usize, scale);
            children = &self.tiles[k as usize].children;
        }
    }

    /// Tile `k`'s block of taps.
    pub(crate) fn block(&self, k: usize) -> &[[f32; 2]] {
        &self.blocks[k * TILE_BLOCK * TILE_BLOCK..][..TILE_BLOCK * TILE_BLOCK]
    }

    /// Each cell's largest third difference of its taps along `u` plus the largest along `v`
    /// (pixels), for every cell of tile `k`, row-major.
    pub(crate) fn tile_roughness(&self, k: usize) -> [f32; TILE_CELLS * TILE_CELLS] {
        let block = &self.blocks[k * TILE_BLOCK * TILE_BLOCK..][..TILE_BLOCK * TILE_BLOCK];
        let at = |i: usize, j: usize| block[j * TILE_BLOCK + i];
        let third = |a: [f32; 2], b: [f32; 2], c: [f32; 2], d: [f32; 2]| {
            (0..2)
                .map(|ch| (d[ch] - 3.0 * c[ch] + 3.0 * b[ch] - a[ch]).abs())
                .fold(0f32, f32::max)
        };
        std::array::from_fn(|cell| {
            let (i, j) = (cell % TILE_CELLS, cell / TILE_CELLS);
            let along_u = (j..j + 4)
                .map(|r| third(at(i, r), at(i + 1, r), at(i + 2, r), at(i + 3, r)))
                .fold(0f32, f32::max);
            let along_v = (i..i + 4)
                .map(|c| third(at(c, j), at(c, j + 1), at(c, j + 2), at(c, j + 3)))
                .fold(0f32, f32::max);
            along_u + along_v
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(level: u8, column: u32, row: u32) -> TileAt {
        TileAt { level, row, column }
    }

    /// A tile's owned coefficients: `f` at its free ones, given its neighbours, zero elsewhere.
    fn owned(present: &[bool; 9], f: impl Fn(usize) -> f32) -> Vec<[f32; 2]> {
        let free = free_mask(present);
        (0..TILE_CELLS * TILE_CELLS)
            .map(|k| if free[k] { [f(k), -f(k)] } else { [0.0; 2] })
            .collect()
    }

    #[test]
    fn the_free_coefficients_keep_clear_of_absent_neighbours() {
        let alone = free_mask(&[false, false, false, false, true, false, false, false, false]);
        // Alone, a tile frees its coefficients 2 ..= 6 each way.
        for (k, free) in alone.iter().enumerate() {
            let (i, j) = (k % TILE_CELLS, k / TILE_CELLS);
            let inner = |c: usize| (2..TILE_CELLS - 1).contains(&c);
            assert_eq!(*free, inner(i) && inner(j), "{i}, {j}");
        }
        assert!(free_mask(&[true; 9]).iter().all(|f| *f));
    }

    #[test]
    fn a_lone_tile_is_a_smooth_bump_that_is_zero_outside_it() {
        // One level-1 tile in a coarse grid of 16 cells: a bump in the middle of it.
        let alone = [false, false, false, false, true, false, false, false, false];
        let tiles = Tiles::new(16, vec![(at(1, 1, 2), owned(&alone, |_| 1.0))]).unwrap();
        assert_eq!(tiles.depth(), 1);
        assert_eq!(tiles.find(at(1, 1, 2)), Some(0));
        assert_eq!(tiles.find(at(1, 2, 2)), None);
        // The tile spans coarse cells 4..8 across and 8..12 down.
        let inside = tiles.correction([6.0, 10.0]);
        assert!((inside[0] - 1.0).abs() < 1e-6 && (inside[1] + 1.0).abs() < 1e-6);
        for x in [
            [3.99, 10.0],
            [8.01, 10.0],
            [6.0, 7.99],
            [6.0, 12.01],
            [0.0, 0.0],
        ] {
            assert_eq!(tiles.correction(x), [0.0; 2], "{x:?}");
        }
        // Smooth at its edge: the bump starts as the cube of the distance into the tile (the
        // first free coefficient's B-spline, 2 cells in, is t^3 / 6 there).
        let edge = tiles.correction([4.01, 10.0]);
        assert!((edge[0] - 0.02f64.powi(3) / 6.0).abs() < 1e-9, "{edge:?}");
    }

    #[test]
    fn neighbouring_tiles_share_their_taps_and_levels_add_up() {
        // Two level-1 tiles side by side and a level-2 tile inside the first: the sum is the
        // B-spline of the free coefficients, continuous across the tiles' common edge.
        let left = [false, false, false, false, true, true, false, false, false];
        let right = [false, false, false, true, true, false, false, false, false];
        let alone = [false, false, false, false, true, false, false, false, false];
        let tiles = Tiles::new(
            16,
            vec![
                (at(1, 1, 2), owned(&left, |k| (k % 5) as f32 * 0.1)),
                (at(1, 2, 2), owned(&right, |k| (k % 7) as f32 * 0.1)),
                (at(2, 3, 5), owned(&alone, |_| 0.5)),
            ],
        )
        .unwrap();
        assert_eq!(tiles.depth(), 2);
        assert_eq!(tiles.tiles()[0].at, at(1, 1, 2));
        let level_2 = tiles.find(at(2, 3, 5)).unwrap();
        assert_eq!(tiles.tiles()[level_2].at, at(2, 3, 5));
        // Across the common edge at coarse x = 8: no jump.
        for y in [9.0, 10.0, 10.7] {
            let a = tiles.correction([8.0 - 1e-9, y]);
            let b = tiles.correction([8.0 + 1e-9, y]);
            assert!((a[0] - b[0]).abs() < 1e-6, "{a:?} {b:?}");
        }
        // The level-2 tile spans coarse cells 6..8 across, 10..12 down: it adds its bump there.
        let without = Tiles::new(
            16,
            vec![
                (at(1, 1, 2), owned(&left, |k| (k % 5) as f32 * 0.1)),
                (at(1, 2, 2), owned(&right, |k| (k % 7) as f32 * 0.1)),
            ],
        )
        .unwrap();
        let (a, b) = (
            tiles.correction([7.0, 11.0]),
            without.correction([7.0, 11.0]),
        );
        assert!((a[0] - b[0] - 0.5).abs() < 1e-6, "{a:?} {b:?}");
    }

    #[test]
    fn bad_refinements_are_refused_by_tile() {
        let alone = [false, false, false, false, true, false, false, false, false];
        let ok = owned(&alone, |_| 1.0);
        let err = |t: Vec<(TileAt, Vec<[f32; 2]>)>| {
            crate::Error::from(Tiles::new(16, t).unwrap_err()).to_string()
        };
        assert!(err(vec![(at(0, 0, 0), ok.clone())]).contains("level 0"));
        assert!(err(vec![(at(1, 4, 0), ok.clone())]).contains("off level 1's 4 x 4"));
        assert!(err(vec![(at(2, 0, 0), ok.clone())]).contains("lies in no tile of level 1"));
        let e = err(vec![(at(1, 0, 0), ok.clone()), (at(1, 0, 0), ok.clone())]);
        assert!(e.contains("given twice"), "{e}");
        let e = err(vec![(at(1, 1, 0), ok.clone()), (at(1, 0, 0), ok.clone())]);
        assert!(
            e.contains("tile 1: level 1, column 0, row 0 is out of order"),
            "{e}"
        );
        let mut jump = ok.clone();
        jump[0] = [1.0, 0.0];
        assert!(err(vec![(at(1, 0, 0), jump)]).contains("coefficient 0 is not zero"));
        let mut nan = ok;
        nan[20][1] = f32::NAN;
        assert!(err(vec![(at(1, 0, 0), nan)]).contains("coefficient 20 is not finite"));
    }
}
