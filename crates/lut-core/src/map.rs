//! The map of a view: for every output pixel, where to sample the fisheye photo.

use crate::error::{Error, Result};
use crate::parallel::for_each_row;
use crate::samples::ImageSize;
use crate::table::Table;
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
        if source_width == 0 || source_height == 0 {
            return Err(Error::SizeMismatch(format!(
                "the photo is {source_width}x{source_height}: empty"
            )));
        }
        let scaled;
        let table = if table.image_size().is_some() {
            scaled = table.for_image_size(source_width, source_height)?;
            &scaled
        } else {
            table
        };
        let (width, height) = view.size();
        let mut coords = vec![[f32::NAN; 2]; width as usize * height as usize];
        let source = ImageSize::new(source_width, source_height);
        for_each_row(
            &mut coords,
            width as usize,
            || table.lookup(),
            |lookup, r, row| {
                for (c, out) in row.iter_mut().enumerate() {
                    let p = view
                        .ray(Point2::new(c as f64, r as f64))
                        .and_then(|ray| lookup.pixel(ray))
                        .filter(|p| source.contains(*p));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Perspective, Ray, Sample, Samples, TableOptions, view::Mask};

    /// An ideal equidistant lens, 100 px per radian, axis at (199.5, 199.5) of a 400x400 image.
    fn equidistant() -> Table {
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
            (f64::from(p.y) - expected_y).abs() < 1e-4,
            "{p} vs {expected_y}"
        );
        assert!(
            (f64::from(p.x) - expected_x).abs() < 1e-4,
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
}
