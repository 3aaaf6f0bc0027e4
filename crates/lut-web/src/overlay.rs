//! What the photo side draws over the photo: where the view's edges land, through the table.

use lut_core::{Table, View};
use nalgebra::Point2;

/// Polylines in photo pixels (split where the table does not cover the ray).
pub struct Outlines {
    /// The rays at `phi = FOV / 2` from the view's axis (the disc of radius W), every degree
    /// of theta: the report's circle, which is no circle on the photo of a real lens. Empty
    /// for the panoramas, which have no such disc.
    pub half_fov: Vec<Vec<Point2<f64>>>,
    /// The edge of the canvas.
    pub canvas: Vec<Vec<Point2<f64>>>,
}

impl Outlines {
    /// The outlines of `view` on the photo that `table` is scaled to.
    pub fn new(table: &Table, view: &lut_core::AnyView) -> Self {
        let unmasked = view.with_mask(lut_core::Mask::Full);
        let view = unmasked.as_view();
        let (cw, ch) = view.size();
        let c = Point2::new((f64::from(cw) - 1.0) / 2.0, (f64::from(ch) - 1.0) / 2.0);
        let disc = unmasked.radius_px().into_iter().flat_map(|w| {
            (0..=360).map(move |k| {
                let t = f64::from(k).to_radians();
                Point2::new(c.x + w * t.cos(), c.y - w * t.sin())
            })
        });
        let (x1, y1) = (f64::from(cw) - 0.5, f64::from(ch) - 0.5);
        let corners = [(-0.5, -0.5), (x1, -0.5), (x1, y1), (-0.5, y1), (-0.5, -0.5)];
        let edge = corners.windows(2).flat_map(|pair| {
            let ((ax, ay), (bx, by)) = (pair[0], pair[1]);
            (0..100).map(move |k| {
                let s = f64::from(k) / 100.0;
                Point2::new(ax + (bx - ax) * s, ay + (by - ay) * s)
            })
        });
        Outlines {
            half_fov: through(table, view, disc),
            canvas: through(
                table,
                view,
                edge.chain(std::iter::once(Point2::new(-0.5, -0.5))),
            ),
        }
    }
}

fn through(
    table: &Table,
    view: &dyn View,
    pixels: impl Iterator<Item = Point2<f64>>,
) -> Vec<Vec<Point2<f64>>> {
    let mut lines = vec![Vec::new()];
    for pixel in pixels {
        match view.ray(pixel).and_then(|ray| table.pixel(ray)) {
            Some(p) => lines.last_mut().expect("never empty").push(p),
            None if lines.last().is_some_and(|l| !l.is_empty()) => lines.push(Vec::new()),
            None => {}
        }
    }
    lines.retain(|l| l.len() > 1);
    lines
}

/// Turns a sample's pixel (in the samples' own image, as `table` unscaled has it) into the
/// pixels of a `width x height` photo.
pub fn sample_scale(table: &Table, width: u32, height: u32) -> impl Fn(Point2<f64>) -> Point2<f64> {
    let (sx, sy) = table.image_size().map_or((1.0, 1.0), |s| {
        (f64::from(width) / s.width, f64::from(height) / s.height)
    });
    move |p| Point2::new((p.x + 0.5) * sx - 0.5, (p.y + 0.5) * sy - 0.5)
}
