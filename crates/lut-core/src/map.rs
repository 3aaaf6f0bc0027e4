//! The map of a view: for every output pixel, where to sample the fisheye photo.

use crate::error::Result;
use crate::parallel::for_each_row;
use crate::table::Table;
use crate::view::Perspective;
use nalgebra::Point2;

/// Source coordinates for every output pixel of a view, for one table and one source size.
/// Build it once and reuse it for every photo of that size.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    width: u32,
    height: u32,
    source_width: u32,
    source_height: u32,
    /// Row-major source positions; NaN marks a pixel whose ray the table does not cover
    /// (or that the view's mask leaves empty). Read through [`Map::get`].
    coords: Vec<[f32; 2]>,
}

impl Map {
    /// The map of `view` onto a `source_width x source_height` photo taken through the lens of
    /// `table`. The table is scaled to the photo's size if its samples declare theirs (see
    /// [`Table::for_image_size`]); otherwise the photo is taken to be the samples' image.
    pub fn new(
        table: &Table,
        view: &Perspective,
        source_width: u32,
        source_height: u32,
    ) -> Result<Self> {
        let scaled;
        let table = if table.image_size().is_some() {
            scaled = table.for_image_size(source_width, source_height)?;
            &scaled
        } else {
            table
        };
        let (width, height) = view.size();
        let mut coords = vec![[f32::NAN; 2]; width as usize * height as usize];
        let source_w = f64::from(source_width);
        let source_h = f64::from(source_height);
        for_each_row(
            &mut coords,
            width as usize,
            || table.lookup(),
            |lookup, r, row| {
                for (c, out) in row.iter_mut().enumerate() {
                    let p = view
                        .ray(Point2::new(c as f64, r as f64))
                        .and_then(|ray| lookup.pixel(ray))
                        .filter(|p| {
                            p.x >= -0.5
                                && p.y >= -0.5
                                && p.x <= source_w - 0.5
                                && p.y <= source_h - 0.5
                        });
                    if let Some(p) = p {
                        *out = [p.x as f32, p.y as f32];
                    }
                }
            },
        );
        Ok(Map {
            width,
            height,
            source_width,
            source_height,
            coords,
        })
    }

    /// Output width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The size of the photos this map applies to.
    pub fn source_size(&self) -> (u32, u32) {
        (self.source_width, self.source_height)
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

    /// The rows of raw positions, NaN where [`Map::get`] gives `None`.
    pub(crate) fn raw(&self) -> &[[f32; 2]] {
        &self.coords
    }
}
