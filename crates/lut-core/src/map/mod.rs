//! The map of a view: for every output pixel, where to sample the fisheye photo.

use crate::error::{Error, Result};
use crate::kernel::catmull_rom;
use crate::parallel::for_each_row;
use crate::samples::ImageSize;
use crate::table::Table;
use crate::views::View;
use nalgebra::Point2;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// Source coordinates for every output pixel of a view, for one table and one source size.
/// Build it once and reuse it for every photo of that size.
#[derive(Debug, Clone)]
pub struct Map {
    width: u32,
    height: u32,
    source_width: u32,
    source_height: u32,
    /// Row-major source positions, each on the photo; NaN marks a pixel whose ray the table
    /// does not cover (or that the view's mask leaves empty). Read through [`Map::get`].
    coords: Vec<[f32; 2]>,
}

impl Map {
    /// The map of `view` (a [`Perspective`](crate::Perspective), a panorama, a fisheye view:
    /// any [`View`]) onto a `source_width x source_height` photo taken through the lens of
    /// `table`. The table is scaled to the photo's size if its samples declare theirs (see
    /// [`Table::for_image_size`]); otherwise the photo is taken to be the samples' image.
    pub fn new<V: View + ?Sized>(
        table: &Table,
        view: &V,
        source_width: u32,
        source_height: u32,
    ) -> Result<Self> {
        let table = scaled_to(table, source_width, source_height)?;
        Ok(Map::build(
            view.size(),
            (source_width, source_height),
            &Forward {
                table: &table,
                view,
            },
        ))
    }

    /// The reverse: the map that puts a `view` back into the fisheye frame of a
    /// `width x height` photo taken through the lens of `table`. Its output is the photo's
    /// frame and its source is the view's canvas ([`View::size`]), so remapping an image of
    /// the view with it re-distorts that image as the lens would have seen it. Photo pixels
    /// whose ray the table does not cover, or that fall off the view's canvas (or outside its
    /// mask), show nothing. The photo's frame is a canvas: not empty, at most
    /// [`MAX_CANVAS_PIXELS`](crate::MAX_CANVAS_PIXELS) pixels.
    pub fn redistort<V: View + ?Sized>(
        table: &Table,
        view: &V,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        crate::views::check_canvas(width, height)?;
        let table = scaled_to(table, width, height)?;
        Ok(Map::build(
            (width, height),
            view.size(),
            &Reverse {
                table: &table,
                view,
            },
        ))
    }

    /// The map of `size` whose position for output pixel `p` is `source.exact(p)`, kept only
    /// where it lies on a `photo`-sized image: exact nodes every [`NODE_SPACING`] pixels, each
    /// cell between them filled as its [`Cell`] says (ARCHITECTURE.md, "Map").
    fn build((width, height): (u32, u32), photo: (u32, u32), source: &impl Source) -> Self {
        let (w, h) = (width as usize, height as usize);
        // Zeroed memory comes from the system untouched (a large one is mapped fresh, zeroed
        // by the kernel as it is first written); every pixel is written below, on huge pages
        // where the system has them.
        let mut coords = vec![[0f32; 2]; w * h];
        crate::huge_pages::advise(&mut coords);
        let on_photo = ImageSize::new(photo.0, photo.1);
        let nodes = Nodes::new(w, h, source);
        let cells = nodes.cells(w, h, photo, source);
        let cells_across = w.div_ceil(NODE_SPACING);
        let weights: [[f64; 4]; NODE_SPACING] =
            std::array::from_fn(|k| catmull_rom(k as f64 / NODE_SPACING as f64));
        for_each_row(
            &mut coords,
            w,
            || (Vec::new(), Vec::new()),
            |(positions, rays), r, row| {
                let cells = &cells[r / NODE_SPACING * cells_across..][..cells_across];
                let w_row = &weights[r % NODE_SPACING];
                if cells
                    .iter()
                    .any(|c| matches!(c, Cell::Spline | Cell::SplineInside))
                {
                    nodes.interpolate_row(&nodes.positions, r, w_row, positions);
                }
                if cells.contains(&Cell::Rays) {
                    nodes.interpolate_row(&nodes.rays, r, w_row, rays);
                }
                let put = |out: &mut [f32; 2], p: Option<Point2<f64>>| {
                    *out = match p.filter(|p| on_photo.contains(*p)) {
                        Some(p) => [p.x as f32, p.y as f32],
                        None => [f32::NAN; 2],
                    };
                };
                let mut i = 0;
                while i < cells.len() {
                    let out = &mut row[i * NODE_SPACING..((i + 1) * NODE_SPACING).min(w)];
                    match cells[i] {
                        Cell::SplineInside => {
                            // The run of such cells from here, splined together.
                            let run = cells[i..]
                                .iter()
                                .take_while(|&&c| c == Cell::SplineInside)
                                .count();
                            let end = ((i + run) * NODE_SPACING).min(w);
                            spline_cells(
                                &positions[i..],
                                &weights,
                                &mut row[i * NODE_SPACING..end],
                            );
                            i += run;
                            continue;
                        }
                        Cell::Spline => {
                            let across = &positions[i..i + 4];
                            if clear_of_the_edges(across, photo) {
                                spline_cells(across, &weights, out);
                            } else {
                                for (out, w) in out.iter_mut().zip(&weights) {
                                    let [x, y] = spline(across, w);
                                    put(out, Some(Point2::new(x, y)));
                                }
                            }
                        }
                        Cell::Rays => {
                            for (out, w) in out.iter_mut().zip(&weights) {
                                put(out, source.at_ray(spline(&rays[i..i + 4], w)));
                            }
                        }
                        Cell::Exact => {
                            for (k, out) in out.iter_mut().enumerate() {
                                let c = i * NODE_SPACING + k;
                                put(out, source.exact(Point2::new(c as f64, r as f64)));
                            }
                        }
                        Cell::Empty => out.fill([f32::NAN; 2]),
                    }
                    i += 1;
                }
            },
        );
        Map {
            width,
            height,
            source_width: photo.0,
            source_height: photo.1,
            coords,
        }
    }

    /// A map from explicit source positions: `source(column, row)` for every output pixel,
    /// `None` for a pixel that shows nothing. Positions off the photo (outside
    /// `[-0.5, w - 0.5] x [-0.5, h - 0.5]`, or not finite) show nothing too, as in
    /// [`Map::new`].
    pub fn from_fn(
        width: u32,
        height: u32,
        source_width: u32,
        source_height: u32,
        source: impl Fn(u32, u32) -> Option<Point2<f32>>,
    ) -> Self {
        let photo = ImageSize::new(source_width, source_height);
        let coords = (0..height)
            .flat_map(|r| (0..width).map(move |c| (c, r)))
            .map(|(c, r)| {
                source(c, r)
                    .filter(|p| photo.contains(Point2::new(f64::from(p.x), f64::from(p.y))))
                    .map_or([f32::NAN; 2], |p| [p.x, p.y])
            })
            .collect();
        Self::from_positions((width, height), (source_width, source_height), coords)
    }

    /// A map from its row-major positions (NaN where a pixel shows nothing), each already on
    /// the photo.
    pub(crate) fn from_positions(
        (width, height): (u32, u32),
        (source_width, source_height): (u32, u32),
        coords: Vec<[f32; 2]>,
    ) -> Self {
        debug_assert_eq!(coords.len(), width as usize * height as usize);
        Map {
            width,
            height,
            source_width,
            source_height,
            coords,
        }
    }

    /// Output width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The size of the photos this map applies to.
    pub fn source_size(&self) -> (u32, u32) {
        (self.source_width, self.source_height)
    }

    /// Checks that a `width x height` photo is one this map applies to (and not empty), with
    /// the message the remaps give.
    pub(crate) fn check_photo(&self, width: u32, height: u32) -> Result<()> {
        if (width, height) != self.source_size() {
            let (mw, mh) = self.source_size();
            return Err(Error::SizeMismatch(format!(
                "the photo is {width}x{height} but the map was built for {mw}x{mh}"
            )));
        }
        if width == 0 || height == 0 {
            return Err(Error::SizeMismatch("the photo is empty".into()));
        }
        Ok(())
    }

    /// The source position for output pixel `(column, row)`; `None` if that pixel shows
    /// nothing (its ray is not covered, or it is masked) or lies off the map.
    pub fn get(&self, column: u32, row: u32) -> Option<Point2<f32>> {
        if column >= self.width || row >= self.height {
            return None;
        }
        let [x, y] = self.coords[row as usize * self.width as usize + column as usize];
        (!x.is_nan()).then(|| Point2::new(x, y))
    }

    /// The positions of every output pixel, row by row; NaN where [`Map::get`] gives `None`.
    /// Exports to other tools' map formats read this.
    pub fn positions(&self) -> &[[f32; 2]] {
        &self.coords
    }

    /// The map as `cv2.remap`'s two float maps (x, then y), row by row: each position clamped
    /// onto the photo's outermost pixel centres, -1 where nothing shows (which
    /// `BORDER_CONSTANT` fills). What `lut export --to opencv` writes and the Python package's
    /// `Table.map` returns.
    pub fn opencv_maps(&self) -> [Vec<f32>; 2] {
        let (sw, sh) = self.source_size();
        let (max_x, max_y) = ((sw - 1) as f32, (sh - 1) as f32);
        let (x, y) = self
            .positions()
            .iter()
            .map(|&[x, y]| {
                if x.is_nan() {
                    (-1.0, -1.0)
                } else {
                    (x.clamp(0.0, max_x), y.clamp(0.0, max_y))
                }
            })
            .unzip();
        [x, y]
    }
}

/// The spacing, in output pixels, of the nodes where a map's positions are computed exactly
/// (see [`Map::new`]); with 8, about one pixel in 64 is a table lookup.
pub const NODE_SPACING: usize = 8;

/// The largest error a map's interpolated cells may have against exact evaluation, by the
/// bounds the nodes give ([`Cell`]), pixels: half of the 1/64 px the map promises, for the
/// bounds' own error.
pub const INTERPOLATION_TOLERANCE_PX: f64 = 1.0 / 128.0;

/// How much of the table's third difference over a cell ([`Table::roughness`]) a spline of
/// positions through nodes `s` apart can miss, per `(s / spacing)^2`: measured on every view
/// kind over the shipped tables (`maps_are_within_a_64th_of_a_pixel_of_the_table`; 0.04 with
/// the uniform grid, 0.0174 with the refined table), with a margin. Kept at 0.08: at 0.035 the
/// maps stay within their 1/64 px, but the GPU's exact lookups and the CPU's map then differ
/// by up to 0.0084 px, three grey levels at the photo's sharpest edges (`tests/gpu.rs` allows
/// two).
const ROUGHNESS_PER_SPACING_SQUARED: f64 = 0.08;

/// An estimate of the largest error of Catmull-Rom interpolation through a cell's 4x4 nodes:
/// `|third difference| / 62` along each row and column of nodes (the spline is exact for
/// quadratics; for a cubic it is off by at most `0.0962 f''' h^3 / 6` between the middle two
/// nodes, and the third difference is `f''' h^3`), the largest of the rows plus the largest of
/// the columns. (The maps compute it through [`Windows`]; this is its definition.)
#[cfg(test)]
fn spline_error_bound(nodes: &[[[f64; 2]; 4]; 4]) -> f64 {
    let (mut rows, mut columns) = (0f64, 0f64);
    for (k, r) in nodes.iter().enumerate() {
        rows = rows.max(third(r[0], r[1], r[2], r[3]));
        columns = columns.max(third(nodes[0][k], nodes[1][k], nodes[2][k], nodes[3][k]));
    }
    (rows.sqrt() + columns.sqrt()) / 62.0
}

/// The squared length of the third difference of four values (no `hypot`: this runs for every
/// node of a map).
fn third(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    let x = d[0] - 3.0 * c[0] + 3.0 * b[0] - a[0];
    let y = d[1] - 3.0 * c[1] + 3.0 * b[1] - a[1];
    x * x + y * y
}

/// The squared distance between two values.
fn squared(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)
}

/// The largest distance between neighbouring nodes, along rows or columns. (The maps compute
/// it through [`Windows`]; this is its definition.)
#[cfg(test)]
fn largest_step(nodes: &[[[f64; 2]; 4]; 4]) -> f64 {
    let mut step = 0f64;
    for (j, row) in nodes.iter().enumerate() {
        for i in 0..3 {
            step = step
                .max(squared(row[i], row[i + 1]))
                .max(squared(nodes[i][j], nodes[i + 1][j]));
        }
    }
    step.sqrt()
}

/// Whether the spline between the middle two of four positions stays on a `photo`-sized image,
/// so its pixels need no check: both are inside by more than the curve can bulge between them
/// (a quarter of the larger second difference, which is twice a parabola's bulge) and a pixel.
fn clear_of_the_edges(across: &[[f64; 2]], (width, height): (u32, u32)) -> bool {
    let [a, b, c, d] = [across[0], across[1], across[2], across[3]];
    let bulge = (0..2)
        .map(|k| {
            let left = (a[k] - 2.0 * b[k] + c[k]).abs();
            let right = (b[k] - 2.0 * c[k] + d[k]).abs();
            left.max(right)
        })
        .fold(0.0, f64::max);
    let margin = 1.0 + bulge / 4.0;
    let (w, h) = (f64::from(width), f64::from(height));
    [b, c].iter().all(|p| {
        p[0] >= margin - 0.5
            && p[1] >= margin - 0.5
            && p[0] <= w - 0.5 - margin
            && p[1] <= h - 0.5 - margin
    })
}

/// Whether every pixel splined through a cell's 16 nodes lies on a `photo`-sized image, so
/// that no row needs [`clear_of_the_edges`]: the per-row check passes for every row of the
/// cell. A row's two middle values lie in the box of the cell's four middle nodes widened by a
/// quarter of the larger second difference down the middle columns (as in that check); the
/// row's own second differences are the rows' weighted by the spline's weights, whose absolute
/// values sum to at most 1.25.
fn inside(nodes: &[[[f64; 2]; 4]; 4], (width, height): (u32, u32)) -> bool {
    let second = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (a[0] - 2.0 * b[0] + c[0])
            .abs()
            .max((a[1] - 2.0 * b[1] + c[1]).abs())
    };
    let across = nodes
        .iter()
        .map(|r| second(r[0], r[1], r[2]).max(second(r[1], r[2], r[3])))
        .fold(0f64, f64::max);
    let down = (1..3)
        .map(|i| {
            let [a, b, c, d] = [0, 1, 2, 3].map(|k| nodes[k][i]);
            second(a, b, c).max(second(b, c, d))
        })
        .fold(0f64, f64::max);
    let margin = 1.0 + down / 4.0 + 1.25 * across / 4.0;
    let (w, h) = (f64::from(width), f64::from(height));
    [nodes[1][1], nodes[1][2], nodes[2][1], nodes[2][2]]
        .iter()
        .all(|p| {
            p[0] >= margin - 0.5
                && p[1] >= margin - 0.5
                && p[0] <= w - 0.5 - margin
                && p[1] <= h - 0.5 - margin
        })
}

/// The positions of the cells of `out` (whole cells but perhaps the last), cell `k` splined
/// across the node values `across[k..k + 4]` with `weights[p]` for its pixel `p`: in the AVX2
/// kernel where the CPU has it, bit for bit what [`spline`] gives.
fn spline_cells(across: &[[f64; 2]], weights: &[[f64; 4]; NODE_SPACING], out: &mut [[f32; 2]]) {
    #[cfg(target_arch = "x86_64")]
    let done = if avx2::spline_cells(across, weights, out) {
        out.len() / NODE_SPACING * NODE_SPACING
    } else {
        0
    };
    #[cfg(not(target_arch = "x86_64"))]
    let done = 0;
    for (k, cell) in out[done..].chunks_mut(NODE_SPACING).enumerate() {
        let across = &across[done / NODE_SPACING + k..][..4];
        for (out, w) in cell.iter_mut().zip(weights) {
            let [x, y] = spline(across, w);
            *out = [x as f32, y as f32];
        }
    }
}

/// The Catmull-Rom spline through four values with the weights of one place between them.
fn spline(values: &[[f64; 2]], w: &[f64; 4]) -> [f64; 2] {
    let [a, b, c, d] = [values[0], values[1], values[2], values[3]];
    [
        w[0] * a[0] + w[1] * b[0] + w[2] * c[0] + w[3] * d[0],
        w[0] * a[1] + w[1] * b[1] + w[2] * c[1] + w[3] * d[1],
    ]
}

/// Where a map's positions come from.
trait Source: Sync {
    /// The exact position for output pixel `p`, and the azimuthal-plane point of the ray it
    /// shows (NaN for maps whose positions are not the table's pixels of rays).
    fn node(&self, p: Point2<f64>) -> Option<(Point2<f64>, [f64; 2])>;

    /// The exact position for output pixel `p`.
    fn exact(&self, p: Point2<f64>) -> Option<Point2<f64>> {
        self.node(p).map(|(q, _)| q)
    }

    /// The table's pixel for the ray at an azimuthal-plane point, where the table covers it.
    fn at_ray(&self, ray: [f64; 2]) -> Option<Point2<f64>>;

    /// How a cell whose 16 nodes all have positions is filled, by its `bounds` and the rays
    /// of its nodes.
    fn cell(&self, bounds: &Bounds) -> Cell;
}

/// What a cell's filling is decided by, from its 4x4 nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bounds {
    /// [`spline_error_bound`] of the positions.
    positions: f64,
    /// [`spline_error_bound`] of the rays.
    rays: f64,
    /// [`largest_step`] of the rays.
    ray_step: f64,
    /// The smallest box that holds the rays, corners `(lo, hi)`.
    ray_box: ([f64; 2], [f64; 2]),
}

impl Bounds {
    /// The bounds of a cell's nodes, computed from them alone (what [`Windows`] computes
    /// faster for a whole grid).
    #[cfg(test)]
    fn of(positions: &[[[f64; 2]; 4]; 4], rays: &[[[f64; 2]; 4]; 4]) -> Self {
        let flat = rays.iter().flatten();
        let lo = flat
            .clone()
            .fold([f64::INFINITY; 2], |m, r| [m[0].min(r[0]), m[1].min(r[1])]);
        let hi = flat.fold([f64::NEG_INFINITY; 2], |m, r| {
            [m[0].max(r[0]), m[1].max(r[1])]
        });
        Bounds {
            positions: spline_error_bound(positions),
            rays: spline_error_bound(rays),
            ray_step: largest_step(rays),
            ray_box: (lo, hi),
        }
    }
}

/// The parts of the cells' bounds that neighbouring cells share, computed once per node of a
/// grid instead of once per cell: for the 4-node window that starts at each node, along its
/// row and down its column, the squared third difference; for the 3-step window, the largest
/// squared step. A cell's [`spline_error_bound`] and [`largest_step`] are then the largest of
/// 4 windows each way, exactly as computed from its 16 nodes.
struct Windows {
    columns: usize,
    /// Per node, the windows that start at it.
    nodes: Vec<NodeWindows>,
}

/// The windows that start at one node (0 for a third difference or step whose window runs off
/// the grid: it belongs to no cell).
#[derive(Debug, Clone, Copy)]
struct NodeWindows {
    /// The squared third difference of the 4-node window along the node's row.
    third_across: f64,
    /// The same down its column.
    third_down: f64,
    /// The largest squared step of the 3-step window along its row.
    steps_across: f64,
    /// The same down its column.
    steps_down: f64,
    /// The values of the 4-node window along its row.
    span: Span,
}

/// The values of a window of nodes: their box (NaN ignored) and how many are missing.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    lo: [f64; 2],
    hi: [f64; 2],
    missing: usize,
}

impl Span {
    const EMPTY: Span = Span {
        lo: [f64::INFINITY; 2],
        hi: [f64::NEG_INFINITY; 2],
        missing: 0,
    };

    /// The span of one value.
    fn of(v: [f64; 2]) -> Span {
        Span {
            lo: v,
            hi: v,
            missing: usize::from(v[0].is_nan()),
        }
    }

    fn and(self, other: Span) -> Span {
        Span {
            lo: [self.lo[0].min(other.lo[0]), self.lo[1].min(other.lo[1])],
            hi: [self.hi[0].max(other.hi[0]), self.hi[1].max(other.hi[1])],
            missing: self.missing + other.missing,
        }
    }
}

impl Windows {
    fn new(values: &[[f64; 2]], columns: usize) -> Self {
        let rows = values.len() / columns;
        let at = |i: usize, j: usize| values[j * columns + i];
        let steps = |n: usize, step: &dyn Fn(usize) -> f64| {
            (0..3).filter(|&k| k < n).map(step).fold(0.0, f64::max)
        };
        let empty = NodeWindows {
            third_across: 0.0,
            third_down: 0.0,
            steps_across: 0.0,
            steps_down: 0.0,
            span: Span::EMPTY,
        };
        let mut nodes = vec![empty; values.len()];
        for_each_row(
            &mut nodes,
            columns,
            || (),
            |(), j, row| {
                for (i, out) in row.iter_mut().enumerate() {
                    let (left, below) = (columns - 1 - i, rows - 1 - j);
                    *out = NodeWindows {
                        third_across: if left >= 3 {
                            third(at(i, j), at(i + 1, j), at(i + 2, j), at(i + 3, j))
                        } else {
                            0.0
                        },
                        third_down: if below >= 3 {
                            third(at(i, j), at(i, j + 1), at(i, j + 2), at(i, j + 3))
                        } else {
                            0.0
                        },
                        steps_across: steps(left, &|k| squared(at(i + k, j), at(i + k + 1, j))),
                        steps_down: steps(below, &|k| squared(at(i, j + k), at(i, j + k + 1))),
                        span: (i..(i + 4).min(columns))
                            .fold(Span::EMPTY, |s, k| s.and(Span::of(at(k, j)))),
                    };
                }
            },
        );
        Windows { columns, nodes }
    }

    /// The [`Span`] of the 4x4 nodes of cell `(i, j)`.
    fn span(&self, i: usize, j: usize) -> Span {
        (0..4).fold(Span::EMPTY, |s, k| {
            s.and(self.nodes[(j + k) * self.columns + i].span)
        })
    }

    /// The largest of the four windows `across` along the rows of cell `(i, j)`, and of the
    /// four `down` its columns.
    fn largest(
        &self,
        across: impl Fn(&NodeWindows) -> f64,
        down: impl Fn(&NodeWindows) -> f64,
        i: usize,
        j: usize,
    ) -> (f64, f64) {
        let c = self.columns;
        (0..4).fold((0f64, 0f64), |(a, d), k| {
            (
                a.max(across(&self.nodes[(j + k) * c + i])),
                d.max(down(&self.nodes[j * c + i + k])),
            )
        })
    }

    /// [`spline_error_bound`] of cell `(i, j)`.
    fn spline_error_bound(&self, i: usize, j: usize) -> f64 {
        let (rows, columns) = self.largest(|w| w.third_across, |w| w.third_down, i, j);
        (rows.sqrt() + columns.sqrt()) / 62.0
    }

    /// [`largest_step`] of cell `(i, j)`.
    fn largest_step(&self, i: usize, j: usize) -> f64 {
        let (across, down) = self.largest(|w| w.steps_across, |w| w.steps_down, i, j);
        across.max(down).sqrt()
    }
}

/// A view's map: rays of the view's pixels, through the table.
struct Forward<'a, V: ?Sized> {
    table: &'a Table,
    view: &'a V,
}

impl<V: View + ?Sized> Source for Forward<'_, V> {
    fn node(&self, p: Point2<f64>) -> Option<(Point2<f64>, [f64; 2])> {
        self.table.pixel_and_plane(self.view.ray(p)?)
    }

    fn at_ray(&self, ray: [f64; 2]) -> Option<Point2<f64>> {
        self.table.pixel_of_azimuthal(ray)
    }

    /// A spline of positions where the nodes bound its error, the table's bends finer than the
    /// nodes included; else the table's pixel at splined rays where the nodes bound the rays'
    /// error (times the table's largest pixels per radian); else exact.
    fn cell(&self, bounds: &Bounds) -> Cell {
        let finer = ROUGHNESS_PER_SPACING_SQUARED * self.detail(bounds.ray_box, bounds.ray_step);
        if bounds.positions + finer <= INTERPOLATION_TOLERANCE_PX {
            Cell::Spline
        } else if bounds.rays * self.table.px_per_rad() <= INTERPOLATION_TOLERANCE_PX {
            Cell::Rays
        } else {
            Cell::Exact
        }
    }
}

impl<V: ?Sized> Forward<'_, V> {
    /// How much detail the table has between nodes at these rays: its roughness over their
    /// box times the square of their largest step (`step`) in grid spacings, pixels.
    fn detail(&self, (lo, hi): ([f64; 2], [f64; 2]), step: f64) -> f64 {
        let (roughness, spacing) = self.table.roughness(lo, hi);
        roughness * (step / spacing).powi(2)
    }
}

/// The reverse map ([`Map::redistort`]): the view's pixel of the ray each photo pixel saw.
struct Reverse<'a, V: ?Sized> {
    table: &'a Table,
    view: &'a V,
}

impl<V: View + ?Sized> Source for Reverse<'_, V> {
    fn node(&self, p: Point2<f64>) -> Option<(Point2<f64>, [f64; 2])> {
        let q = self.table.ray(p).and_then(|ray| self.view.pixel(ray))?;
        // Off the canvas, or where the mask leaves the view empty.
        self.view.ray(q).map(|_| (q, [f64::NAN; 2]))
    }

    fn at_ray(&self, _: [f64; 2]) -> Option<Point2<f64>> {
        None
    }

    fn cell(&self, bounds: &Bounds) -> Cell {
        if bounds.positions <= INTERPOLATION_TOLERANCE_PX {
            Cell::Spline
        } else {
            Cell::Exact
        }
    }
}

/// How the pixels of one grid cell get their positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cell {
    /// Positions splined through the 16 nodes around it.
    Spline,
    /// A `Spline` cell whose pixels all lie on the photo, by the bound its nodes give, so that
    /// none needs checking.
    SplineInside,
    /// The table's pixel at rays splined through the 16 nodes around it.
    Rays,
    /// Evaluated exactly, pixel by pixel.
    Exact,
    /// No node around it has a position: neither has any pixel.
    Empty,
}

/// Exact positions on a grid of nodes every [`NODE_SPACING`] pixels, one ring of nodes before
/// the first pixel and two past the last, so that every cell has its 4x4 nodes.
struct Nodes {
    /// Node columns: at x = (i - 1) * NODE_SPACING for i in 0..columns.
    columns: usize,
    /// Row-major positions, NaN where there is none.
    positions: Vec<[f64; 2]>,
    /// The azimuthal-plane points of the nodes' rays, NaN where there is none.
    rays: Vec<[f64; 2]>,
}

impl Nodes {
    fn new(width: usize, height: usize, source: &impl Source) -> Self {
        let count = |n: usize| n.saturating_sub(1).div_ceil(NODE_SPACING) + 4;
        let (columns, rows) = (count(width), count(height));
        let mut both = vec![([f64::NAN; 2], [f64::NAN; 2]); columns * rows];
        let at = |i: usize| (i as f64 - 1.0) * NODE_SPACING as f64;
        for_each_row(
            &mut both,
            columns,
            || (),
            |(), j, row| {
                for (i, out) in row.iter_mut().enumerate() {
                    if let Some((p, ray)) = source.node(Point2::new(at(i), at(j))) {
                        *out = ([p.x, p.y], ray);
                    }
                }
            },
        );
        let (positions, rays) = both.into_iter().unzip();
        Nodes {
            columns,
            positions,
            rays,
        }
    }

    /// How every grid cell (row-major, `NODE_SPACING` pixels square) is filled.
    fn cells(
        &self,
        width: usize,
        height: usize,
        photo: (u32, u32),
        source: &impl Source,
    ) -> Vec<Cell> {
        let (across, down) = (width.div_ceil(NODE_SPACING), height.div_ceil(NODE_SPACING));
        let mut cells = vec![Cell::Empty; across * down];
        let (positions, rays) = (
            Windows::new(&self.positions, self.columns),
            Windows::new(&self.rays, self.columns),
        );
        for_each_row(
            &mut cells,
            across,
            || (),
            |(), j, cells| {
                for (i, cell) in cells.iter_mut().enumerate() {
                    *cell = match positions.span(i, j).missing {
                        0 => {
                            let bounds = Bounds {
                                positions: positions.spline_error_bound(i, j),
                                rays: rays.spline_error_bound(i, j),
                                ray_step: rays.largest_step(i, j),
                                ray_box: {
                                    let span = rays.span(i, j);
                                    (span.lo, span.hi)
                                },
                            };
                            match source.cell(&bounds) {
                                Cell::Spline
                                    if inside(&self.around(&self.positions, i, j), photo) =>
                                {
                                    Cell::SplineInside
                                }
                                cell => cell,
                            }
                        }
                        16 => Cell::Empty,
                        _ => Cell::Exact,
                    };
                }
            },
        );
        cells
    }

    /// The 4x4 `values` (positions or rays) around cell `(i, j)`.
    fn around(&self, values: &[[f64; 2]], i: usize, j: usize) -> [[[f64; 2]; 4]; 4] {
        std::array::from_fn(|dj| std::array::from_fn(|di| values[(j + dj) * self.columns + i + di]))
    }

    /// Fills `across` with `values` (positions or rays) of an output row at every node column,
    /// interpolated down the columns with the weights `w` of its place between node rows (NaN
    /// where one of the four nodes has none).
    fn interpolate_row(
        &self,
        values: &[[f64; 2]],
        r: usize,
        w: &[f64; 4],
        across: &mut Vec<[f64; 2]>,
    ) {
        let j = r / NODE_SPACING;
        let rows: [&[[f64; 2]]; 4] =
            std::array::from_fn(|k| &values[(j + k) * self.columns..][..self.columns]);
        across.clear();
        across.extend(
            (0..self.columns).map(|i| spline(&[rows[0][i], rows[1][i], rows[2][i], rows[3][i]], w)),
        );
    }
}

/// `table` scaled to a photo of `width x height` if its samples declare their image size (see
/// [`Table::for_image_size`]); otherwise the photo is taken to be the samples' image.
fn scaled_to(table: &Table, width: u32, height: u32) -> Result<std::borrow::Cow<'_, Table>> {
    if width == 0 || height == 0 {
        return Err(Error::SizeMismatch(format!(
            "the photo is {width}x{height}: empty"
        )));
    }
    Ok(match table.image_size() {
        Some(_) => std::borrow::Cow::Owned(table.for_image_size(width, height)?),
        None => std::borrow::Cow::Borrowed(table),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::{Mask, Perspective, Ray, Sample, Samples, TableOptions};

    /// An ideal equidistant lens, 100 px per radian, axis at (199.5, 199.5) of a 400x400 image.
    pub(crate) fn equidistant() -> Table {
        let project = |ray: Ray| {
            let r = 100.0 * ray.phi_rad;
            Point2::new(
                199.5 + r * ray.theta_rad.cos(),
                199.5 - r * ray.theta_rad.sin(),
            )
        };
        let rows = (0..=9)
            .flat_map(|p| {
                (0..24).map(move |t| Ray::from_degrees(f64::from(p * 10), f64::from(t * 15)))
            })
            .map(|ray| Sample {
                ray,
                pixel: project(ray),
                line: None,
            })
            .collect();
        let samples = Samples::new(rows, Some(crate::ImageSize::new(400, 400))).unwrap();
        Table::from_samples(&samples, &TableOptions::default()).unwrap()
    }

    #[test]
    fn the_shared_windows_give_every_cells_bounds_exactly() {
        let table = equidistant();
        let view = Perspective::new(150.0, 120.0)
            .unwrap()
            .with_size(333, 250)
            .unwrap();
        let source = Forward {
            table: &table,
            view: &view,
        };
        let nodes = Nodes::new(333, 250, &source);
        let (positions, rays) = (
            Windows::new(&nodes.positions, nodes.columns),
            Windows::new(&nodes.rays, nodes.columns),
        );
        let mut full = 0;
        for j in 0..250usize.div_ceil(NODE_SPACING) {
            for i in 0..333usize.div_ceil(NODE_SPACING) {
                let (p, r) = (
                    nodes.around(&nodes.positions, i, j),
                    nodes.around(&nodes.rays, i, j),
                );
                if p.iter().flatten().any(|v| v[0].is_nan()) {
                    continue;
                }
                full += 1;
                let span = rays.span(i, j);
                let windows = Bounds {
                    positions: positions.spline_error_bound(i, j),
                    rays: rays.spline_error_bound(i, j),
                    ray_step: rays.largest_step(i, j),
                    ray_box: (span.lo, span.hi),
                };
                assert_eq!(windows, Bounds::of(&p, &r), "cell ({i}, {j})");
                assert_eq!(positions.span(i, j).missing, 0);
            }
        }
        assert!(full > 500, "{full}");
    }

    #[test]
    fn map_of_a_view_follows_the_lens() {
        let table = equidistant();
        let view = Perspective::new(100.0, 90.0).unwrap();
        let map = Map::new(&table, &view, 400, 400).unwrap();
        assert_eq!(map.size(), (200, 200));
        // An output pixel at rho from the centre sees phi = atan(rho / f), f = W / tan(45 deg).
        // Pixel (199, 99) is at x' = 99.5, y' = 0.5 from the centre (99.5, 99.5).
        let p = map.get(199, 99).unwrap();
        let (xp, yp) = (99.5f64, 0.5f64);
        let phi = (xp.hypot(yp) / 100.0).atan();
        let theta = yp.atan2(xp);
        let expected_x = 199.5 + 100.0 * phi * theta.cos();
        let expected_y = 199.5 - 100.0 * phi * theta.sin();
        assert!(
            (f64::from(p.y) - expected_y).abs() < 2e-3,
            "{p} vs {expected_y}"
        );
        assert!(
            (f64::from(p.x) - expected_x).abs() < 2e-3,
            "{p} vs {expected_x}"
        );
        assert!(map.get(200, 0).is_none());
        // Twice the photo's size: coordinates scale with it.
        let big = Map::new(&table, &view, 800, 800).unwrap();
        let q = big.get(199, 99).unwrap();
        assert!((f64::from(q.x) - ((expected_x + 0.5) * 2.0 - 0.5)).abs() < 2e-3);
        assert!(Map::new(&table, &view, 800, 600).is_err());
    }

    #[test]
    fn masked_and_unseen_pixels_are_empty() {
        let table = equidistant();
        let view = Perspective::new(100.0, 90.0)
            .unwrap()
            .with_mask(Mask::Circle);
        let map = Map::new(&table, &view, 400, 400).unwrap();
        assert!(map.get(0, 0).is_none());
        assert!(map.get(100, 100).is_some());
        // A view turned 90 degrees sideways looks past this lens' 95-degree limit at its far edge.
        let turned = Perspective::new(100.0, 90.0)
            .unwrap()
            .with_orientation(crate::Orientation {
                yaw_deg: 80.0,
                ..Default::default()
            })
            .unwrap();
        let map = Map::new(&table, &turned, 400, 400).unwrap();
        assert!(map.get(199, 100).is_none());
        assert!(map.get(0, 100).is_some());
    }

    #[test]
    fn redistorting_undoes_the_view() {
        let table = equidistant();
        let view = Perspective::new(100.0, 90.0).unwrap();
        let back = Map::redistort(&table, &view, 400, 400).unwrap();
        assert_eq!(back.size(), (400, 400));
        assert_eq!(back.source_size(), (200, 200));
        // The photo's centre is the view's centre; its corner is beyond the view's 45 degrees.
        let c = back.get(199, 199).unwrap();
        assert!(
            (c.x - 99.0).abs() < 2e-3 && (c.y - 99.0).abs() < 2e-3,
            "{c}"
        );
        assert!(back.get(0, 0).is_none());
        // Every photo pixel the view shows goes to where the view saw it.
        let mut checked = 0;
        for (col, row) in [(150, 170), (250, 199), (199, 260), (220, 230), (160, 240)] {
            let q = back.get(col, row).unwrap();
            let ray = view
                .ray(Point2::new(f64::from(q.x), f64::from(q.y)))
                .unwrap();
            let p = table.pixel(ray).unwrap();
            assert!(
                (p - Point2::new(f64::from(col), f64::from(row))).norm() < 1e-2,
                "({col}, {row}) -> {q} -> {p}"
            );
            checked += 1;
        }
        assert_eq!(checked, 5);
    }

    /// The largest distance between `map` and the exact position of each pixel, and the
    /// number of pixels where one has a position and the other not.
    fn worst_error(map: &Map, exact: impl Fn(u32, u32) -> Option<Point2<f64>>) -> (f64, usize) {
        let (w, h) = map.size();
        let mut worst = 0f64;
        let mut mismatched = 0;
        for r in 0..h {
            for c in 0..w {
                match (map.get(c, r), exact(c, r)) {
                    (Some(p), Some(q)) => {
                        let p = Point2::new(f64::from(p.x), f64::from(p.y));
                        worst = worst.max((p - q).norm());
                    }
                    (None, None) => {}
                    _ => mismatched += 1,
                }
            }
        }
        (worst, mismatched)
    }

    /// The map's promise: within 1/64 px of the table wherever the table covers, with the same
    /// pixels covered, on every view kind (wide ones, turned ones, masked ones), on the two
    /// measured lenses. Prints the share of pixels evaluated exactly.
    #[test]
    fn maps_are_within_a_64th_of_a_pixel_of_the_table() {
        use crate::{Cylindrical, Equirectangular, Fisheye, IdealProjection, Orientation};
        let turned = Orientation {
            yaw_deg: 25.0,
            pitch_deg: -10.0,
            roll_deg: 7.0,
        };
        let perspective = |w: f64, fov: f64| Perspective::new(w, fov).unwrap();
        let views: Vec<(&str, Box<dyn View>)> = vec![
            ("perspective 120 deg", Box::new(perspective(300.0, 120.0))),
            (
                "perspective 170 deg",
                Box::new(Perspective::with_canvas(200.0, 170.0, 640, 400).unwrap()),
            ),
            (
                "masked turned perspective",
                Box::new(
                    perspective(150.0, 100.0)
                        .with_mask(Mask::Circle)
                        .with_orientation(turned)
                        .unwrap(),
                ),
            ),
            (
                "cylindrical 200 deg",
                Box::new(Cylindrical::filling(200.0, 700, 300).unwrap()),
            ),
            (
                "equirectangular 190 deg",
                Box::new(Equirectangular::filling(190.0, 570, 500).unwrap()),
            ),
            (
                "turned equirectangular 360 deg",
                Box::new(
                    Equirectangular::filling(360.0, 720, 360)
                        .unwrap()
                        .with_orientation(turned)
                        .unwrap(),
                ),
            ),
            (
                "equidistant fisheye 185 deg",
                Box::new(Fisheye::new(IdealProjection::Equidistant, 250.0, 185.0).unwrap()),
            ),
            (
                "turned equisolid fisheye 160 deg",
                Box::new(
                    Fisheye::new(IdealProjection::Equisolid, 200.0, 160.0)
                        .unwrap()
                        .with_orientation(turned)
                        .unwrap(),
                ),
            ),
            (
                "stereographic fisheye 180 deg",
                Box::new(Fisheye::new(IdealProjection::Stereographic, 200.0, 180.0).unwrap()),
            ),
            (
                "orthographic fisheye 180 deg",
                Box::new(Fisheye::new(IdealProjection::Orthographic, 200.0, 180.0).unwrap()),
            ),
        ];
        let fc_e8 = Samples::parse(include_str!("../../../../assets/fc-e8-samples.csv")).unwrap();
        let samyang =
            Samples::parse(include_str!("../../../../assets/samyang-12mm/samples.csv")).unwrap();
        for (samples, (pw, ph)) in [(fc_e8, (1200, 1200)), (samyang, (1444, 964))] {
            let table = Table::from_samples(&samples, &TableOptions::default())
                .unwrap()
                .for_image_size(pw, ph)
                .unwrap();
            let source = ImageSize::new(pw, ph);
            for (name, view) in &views {
                let map = Map::new(&table, view, pw, ph).unwrap();
                let (worst, mismatched) = worst_error(&map, |c, r| {
                    view.ray(Point2::new(f64::from(c), f64::from(r)))
                        .and_then(|ray| table.pixel(ray))
                        .filter(|p| source.contains(*p))
                });
                assert!(worst <= 1.0 / 64.0, "{name}: {worst} px");
                assert_eq!(mismatched, 0, "{name}");
            }
        }
    }

    #[test]
    fn interpolated_maps_match_exact_lookups() {
        let table = equidistant();
        let source = ImageSize::new(400, 400);
        // A wide view (strong curvature at its edges), a circular mask and a turned view
        // whose far side leaves the lens' coverage: edges of all three kinds.
        let views = [
            Perspective::new(300.0, 160.0).unwrap(),
            Perspective::new(100.0, 90.0)
                .unwrap()
                .with_mask(Mask::Circle),
            Perspective::with_canvas(150.0, 120.0, 333, 217)
                .unwrap()
                .with_orientation(crate::Orientation {
                    yaw_deg: 60.0,
                    pitch_deg: 10.0,
                    roll_deg: 5.0,
                })
                .unwrap(),
        ];
        for view in &views {
            let map = Map::new(&table, view, 400, 400).unwrap();
            let (worst, mismatched) = worst_error(&map, |c, r| {
                view.ray(Point2::new(f64::from(c), f64::from(r)))
                    .and_then(|ray| table.pixel(ray))
                    .filter(|p| source.contains(*p))
            });
            assert!(worst < 1e-2, "{view:?}: {worst} px");
            assert_eq!(mismatched, 0, "{view:?}");
        }
        let view = &views[2];
        let back = Map::redistort(&table, view, 400, 400).unwrap();
        let (worst, mismatched) = worst_error(&back, |c, r| {
            let q = table
                .ray(Point2::new(f64::from(c), f64::from(r)))
                .and_then(|ray| view.pixel(ray))?;
            view.ray(q).map(|_| q).filter(|q| {
                let (w, h) = view.size();
                ImageSize::new(w, h).contains(*q)
            })
        });
        assert!(worst < 1e-2, "redistort: {worst} px");
        assert_eq!(mismatched, 0);
    }
}
/// How [`ROUGHNESS_PER_SPACING_SQUARED`] was measured.
#[cfg(test)]
mod calibration {
    use super::*;
    use crate::{Cylindrical, Fisheye, IdealProjection, Perspective, Samples, TableOptions};

    /// For every cell of several views over the shipped tables whose 16 nodes are covered: the
    /// actual largest error of splining its positions, against the bound the nodes give and
    /// the table's detail over it. Prints, per view, the factor the detail term needs and the
    /// share of cells each way fills: `cargo test --release -p lut-core --lib roughness_factor
    /// -- --ignored --nocapture`.
    #[test]
    #[ignore = "a measurement, not a test"]
    #[allow(clippy::print_stderr)]
    fn measure_the_roughness_factor() {
        let views: Vec<(&str, Box<dyn View>)> = vec![
            (
                "perspective 120",
                Box::new(Perspective::new(300.0, 120.0).unwrap()),
            ),
            (
                "perspective 170",
                Box::new(Perspective::with_canvas(200.0, 170.0, 640, 400).unwrap()),
            ),
            (
                "perspective 60",
                Box::new(Perspective::new(300.0, 60.0).unwrap()),
            ),
            (
                "perspective 30",
                Box::new(Perspective::new(600.0, 30.0).unwrap()),
            ),
            (
                "cylindrical 200",
                Box::new(Cylindrical::filling(200.0, 700, 300).unwrap()),
            ),
            (
                "fisheye 185",
                Box::new(Fisheye::new(IdealProjection::Equidistant, 250.0, 185.0).unwrap()),
            ),
        ];
        let weights: [[f64; 4]; NODE_SPACING] =
            std::array::from_fn(|k| catmull_rom(k as f64 / NODE_SPACING as f64));
        for text in [
            include_str!("../../../../assets/fc-e8-samples.csv"),
            include_str!("../../../../assets/samyang-12mm/samples.csv"),
        ] {
            let samples = Samples::parse(text).unwrap();
            let base = Table::from_samples(&samples, &TableOptions::default()).unwrap();
            let size = base.image_size().unwrap();
            for scale in [1.0, 3.0] {
                let (pw, ph) = ((size.width * scale) as u32, (size.height * scale) as u32);
                let table = base.for_image_size(pw, ph).unwrap();
                for (name, view) in &views {
                    let src = Forward {
                        table: &table,
                        view,
                    };
                    let (w, h) = view.size();
                    let (w, h) = (w as usize, h as usize);
                    let nodes = Nodes::new(w, h, &src);
                    let (mut needed, mut splined, mut rays, mut all) = (0f64, 0u32, 0u32, 0u32);
                    for j in 0..h.div_ceil(NODE_SPACING) {
                        for i in 0..w.div_ceil(NODE_SPACING) {
                            let positions = nodes.around(&nodes.positions, i, j);
                            if positions.iter().flatten().any(|v| v[0].is_nan()) {
                                continue;
                            }
                            let around = nodes.around(&nodes.rays, i, j);
                            all += 1;
                            let bounds = Bounds::of(&positions, &around);
                            match src.cell(&bounds) {
                                Cell::Spline | Cell::SplineInside => splined += 1,
                                Cell::Rays => rays += 1,
                                _ => {}
                            }
                            let mut error = 0f64;
                            for dy in 0..NODE_SPACING.min(h - j * NODE_SPACING) {
                                let column: Vec<[f64; 2]> = (0..4)
                                    .map(|q| spline(&positions.map(|row| row[q]), &weights[dy]))
                                    .collect();
                                let across = NODE_SPACING.min(w - i * NODE_SPACING);
                                for (dx, weights) in weights.iter().enumerate().take(across) {
                                    let p = spline(&column, weights);
                                    let (c, r) = (i * NODE_SPACING + dx, j * NODE_SPACING + dy);
                                    if let Some(e) = src.exact(Point2::new(c as f64, r as f64)) {
                                        error = error.max((p[0] - e.x).hypot(p[1] - e.y));
                                    }
                                }
                            }
                            let excess = error - spline_error_bound(&positions);
                            let detail = src.detail(bounds.ray_box, largest_step(&around));
                            if excess > 0.0 && error > 1e-3 && detail > 0.0 {
                                needed = needed.max(excess / detail);
                            }
                        }
                    }
                    eprintln!(
                        "{name} x{scale}: factor needed {needed:.2e}; of {all} cells, {:.3} \
                         splined, {:.3} through rays",
                        f64::from(splined) / f64::from(all),
                        f64::from(rays) / f64::from(all)
                    );
                }
            }
        }
    }
}
