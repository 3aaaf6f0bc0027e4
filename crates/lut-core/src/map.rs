//! The map of a view: for every output pixel, where to sample the fisheye photo.

use crate::error::{Error, Result};
use crate::parallel::for_each_row;
use crate::remap::catmull_rom;
use crate::samples::ImageSize;
use crate::table::{Lookup, Table};
use crate::view::View;
use nalgebra::Point2;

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
        let (width, height) = view.size();
        Ok(Map::build(
            (width, height),
            (source_width, source_height),
            &table,
            |lookup, p| view.ray(p).and_then(|ray| lookup.pixel(ray)),
        ))
    }

    /// The reverse: the map that puts a `view` back into the fisheye frame of a
    /// `width x height` photo taken through the lens of `table`. Its output is the photo's
    /// frame and its source is the view's canvas ([`View::size`]), so remapping an image of
    /// the view with it re-distorts that image as the lens would have seen it. Photo pixels whose ray the table does not cover, or that fall off the view's canvas
    /// (or outside its mask), show nothing.
    pub fn redistort<V: View + ?Sized>(
        table: &Table,
        view: &V,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        let table = scaled_to(table, width, height)?;
        Ok(Map::build(
            (width, height),
            view.size(),
            &table,
            |lookup, p| {
                let q = lookup.ray(p).and_then(|ray| view.pixel(ray))?;
                // Off the canvas, or where the mask leaves the view empty.
                view.ray(q).map(|_| q)
            },
        ))
    }

    /// The map of `size` whose position for output pixel `p` is `position(lookup, p)`, kept
    /// only where it lies on a `source`-sized image.
    ///
    /// `position` is evaluated exactly on a grid of nodes every [`NODE_SPACING`] pixels. The
    /// pixels of a grid cell whose 16 surrounding nodes all have a position are interpolated
    /// with Catmull-Rom splines through them, which costs a few multiplications instead of a
    /// natural-neighbour query; each such cell is checked at four pixels (a quarter of the way
    /// in from each corner, where a spline's error peaks), and where the spline is more
    /// than [`INTERPOLATION_TOLERANCE_PX`] off there (a very wide view's edge), the cell is
    /// evaluated exactly. A cell where some nodes have a position and others not (the edge of
    /// the coverage, the mask or the view) is evaluated exactly pixel by pixel, so the map's
    /// edges are exact and nothing is extrapolated past them; one where no node has a
    /// position is empty.
    fn build(
        (width, height): (u32, u32),
        (source_width, source_height): (u32, u32),
        table: &Table,
        position: impl Fn(&mut Lookup<'_>, Point2<f64>) -> Option<Point2<f64>> + Sync + Send,
    ) -> Self {
        let (w, h) = (width as usize, height as usize);
        let mut coords = vec![[f32::NAN; 2]; w * h];
        let source = ImageSize::new(source_width, source_height);
        let nodes = Nodes::new(w, h, table, &position);
        let cells = nodes.cells(w, h, table, &position);
        let cells_across = w.div_ceil(NODE_SPACING);
        for_each_row(
            &mut coords,
            w,
            || (table.lookup(), Vec::new()),
            |(lookup, across), r, row| {
                let cells = &cells[r / NODE_SPACING * cells_across..][..cells_across];
                if cells.contains(&Cell::Spline) {
                    nodes.interpolate_row(r, across);
                }
                for (c, out) in row.iter_mut().enumerate() {
                    let p = match cells[c / NODE_SPACING] {
                        Cell::Spline => Some(nodes.interpolate(across, c)),
                        Cell::Exact => position(lookup, Point2::new(c as f64, r as f64)),
                        Cell::Empty => None,
                    };
                    if let Some(p) = p.filter(|p| source.contains(*p)) {
                        *out = [p.x as f32, p.y as f32];
                    }
                }
            },
        );
        Map {
            width,
            height,
            source_width,
            source_height,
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
}

/// The spacing, in output pixels, of the nodes where a map's positions are computed exactly
/// (see [`Map::new`]); with 8, about one pixel in 64 is a table lookup.
pub const NODE_SPACING: usize = 8;

/// How far an interpolated position may be from the exact one at a grid cell's check pixels
/// before the whole cell is evaluated exactly (see [`Map::new`]), pixels.
pub const INTERPOLATION_TOLERANCE_PX: f64 = 3e-3;

/// How the pixels of one grid cell get their positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cell {
    /// Interpolated through the 16 nodes around it.
    Spline,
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
    values: Vec<[f64; 2]>,
}

impl Nodes {
    fn new(
        width: usize,
        height: usize,
        table: &Table,
        position: &(impl Fn(&mut Lookup<'_>, Point2<f64>) -> Option<Point2<f64>> + Sync + Send),
    ) -> Self {
        let count = |n: usize| n.saturating_sub(1).div_ceil(NODE_SPACING) + 4;
        let (columns, rows) = (count(width), count(height));
        let mut values = vec![[f64::NAN; 2]; columns * rows];
        let at = |i: usize| (i as f64 - 1.0) * NODE_SPACING as f64;
        for_each_row(
            &mut values,
            columns,
            || table.lookup(),
            |lookup, j, row| {
                for (i, out) in row.iter_mut().enumerate() {
                    if let Some(p) = position(lookup, Point2::new(at(i), at(j))) {
                        *out = [p.x, p.y];
                    }
                }
            },
        );
        Nodes { columns, values }
    }

    /// How every grid cell (row-major, `NODE_SPACING` pixels square) is filled.
    fn cells(
        &self,
        width: usize,
        height: usize,
        table: &Table,
        position: &(impl Fn(&mut Lookup<'_>, Point2<f64>) -> Option<Point2<f64>> + Sync + Send),
    ) -> Vec<Cell> {
        let (across, down) = (width.div_ceil(NODE_SPACING), height.div_ceil(NODE_SPACING));
        let mut cells = vec![Cell::Spline; across * down];
        let checks = [NODE_SPACING / 4, NODE_SPACING - 1 - NODE_SPACING / 4];
        for_each_row(
            &mut cells,
            across,
            || (table.lookup(), Vec::new()),
            |(lookup, row_values), j, cells| {
                for (i, cell) in cells.iter_mut().enumerate() {
                    let known = (0..16)
                        .filter(|k| {
                            !self.values[(j + k / 4) * self.columns + i + k % 4][0].is_nan()
                        })
                        .count();
                    *cell = match known {
                        16 => Cell::Spline,
                        0 => Cell::Empty,
                        _ => Cell::Exact,
                    };
                }
                for row_offset in checks {
                    let r = (j * NODE_SPACING + row_offset).min(height - 1);
                    self.interpolate_row(r, row_values);
                    for (i, cell) in cells.iter_mut().enumerate() {
                        for column_offset in checks {
                            if *cell != Cell::Spline {
                                break;
                            }
                            let c = (i * NODE_SPACING + column_offset).min(width - 1);
                            let p = self.interpolate(row_values, c);
                            let off = position(lookup, Point2::new(c as f64, r as f64))
                                .is_none_or(|q| (p - q).norm() > INTERPOLATION_TOLERANCE_PX);
                            if off {
                                *cell = Cell::Exact;
                            }
                        }
                    }
                }
            },
        );
        cells
    }

    /// Fills `across` with the positions of output row `r` at every node column, interpolated
    /// down the columns (NaN where one of the four nodes has none).
    fn interpolate_row(&self, r: usize, across: &mut Vec<[f64; 2]>) {
        let (j, t) = (
            r / NODE_SPACING,
            (r % NODE_SPACING) as f64 / NODE_SPACING as f64,
        );
        let w = catmull_rom(t);
        across.clear();
        across.extend((0..self.columns).map(|i| {
            let mut sum = [0.0; 2];
            for (k, w) in w.iter().enumerate() {
                let [x, y] = self.values[(j + k) * self.columns + i];
                sum[0] += w * x;
                sum[1] += w * y;
            }
            sum
        }));
    }

    /// The interpolated position of pixel `c` of the row that `across` holds, in a
    /// [`Cell::Spline`] cell.
    fn interpolate(&self, across: &[[f64; 2]], c: usize) -> Point2<f64> {
        let (i, t) = (
            c / NODE_SPACING,
            (c % NODE_SPACING) as f64 / NODE_SPACING as f64,
        );
        let w = catmull_rom(t);
        let mut sum = [0.0; 2];
        for (k, w) in w.iter().enumerate() {
            let [x, y] = across[i + k];
            sum[0] += w * x;
            sum[1] += w * y;
        }
        Point2::new(sum[0], sum[1])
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
mod tests {
    use super::*;
    use crate::{Perspective, Ray, Sample, Samples, TableOptions, view::Mask};

    /// An ideal equidistant lens, 100 px per radian, axis at (199.5, 199.5) of a 400x400 image.
    pub(super) fn equidistant() -> Table {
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
                line: 0,
            })
            .collect();
        let samples = Samples::new(rows, Some(crate::ImageSize::new(400, 400))).unwrap();
        Table::from_samples(&samples, &TableOptions::default()).unwrap()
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
