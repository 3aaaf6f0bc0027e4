//! Whole corrections of synthetic photos: render a scene through a ground-truth lens, correct
//! the photo with a table built from that lens' samples, and compare with the ideal
//! perspective picture of the same scene.

use crate::util::*;
use image::{GrayImage, Luma};
use lut_core::{Interpolation, Map, Perspective, Ray, RemapOptions, Table, TableOptions};
use nalgebra::{Point2, Vector3};

/// A smooth scene: brightness as a function of direction, a sinusoidal grid on the plane
/// z = 1 seen from the lens, faded to grey towards the horizon.
fn scene(d: Vector3<f64>) -> f64 {
    let (x, y) = (d.x / d.z.max(1e-6), d.y / d.z.max(1e-6));
    128.0 + 90.0 * (x * 9.0).sin() * (y * 7.0).cos() / (1.0 + 0.1 * (x * x + y * y))
}

/// The fisheye photo of the scene through the symmetric lens: every pixel's ray found by
/// inverting `theta_d(phi)` with Newton's method.
fn fisheye_photo(lens: &KannalaBrandt) -> GrayImage {
    GrayImage::from_fn(400, 400, |px, py| {
        let (dx, dy) = (f64::from(px) - lens.c.x, lens.c.y - f64::from(py));
        let r = dx.hypot(dy) / lens.f;
        let mut phi = r;
        for _ in 0..30 {
            let g = |p: f64| lens.project(Ray::from_radians(p, 0.0)).x - lens.c.x - r * lens.f;
            let h = 1e-7;
            phi -= g(phi) / ((g(phi + h) - g(phi - h)) / (2.0 * h));
        }
        let ray = Ray::from_radians(phi, dy.atan2(dx));
        let value = if ray.phi_rad < 1.5 {
            scene(ray.direction())
        } else {
            0.0
        };
        Luma([value.round().clamp(0.0, 255.0) as u8])
    })
}

#[test]
fn corrected_photo_matches_the_ideal_perspective_view() {
    let lens = symmetric_lens();
    let photo = fisheye_photo(&lens);
    let options = TableOptions {
        max_phi_deg: Some(95.0),
        ..TableOptions::default()
    };
    let table = Table::from_samples(&grid_samples(&lens, 10, 15), &options).unwrap();
    let view = Perspective::new(150.0, 100.0).unwrap();
    let map = Map::new(&table, &view, 400, 400).unwrap();
    let corrected = lut_core::remap(
        &photo,
        &map,
        &RemapOptions {
            interpolation: Interpolation::Bicubic,
            fill: Luma([0]),
        },
    )
    .unwrap();
    let (w, h) = corrected.dimensions();
    let mut total = 0.0;
    for r in 0..h {
        for c in 0..w {
            let ray = view.ray(Point2::new(f64::from(c), f64::from(r))).unwrap();
            let ideal = scene(ray.direction()).round().clamp(0.0, 255.0);
            total += (f64::from(corrected.get_pixel(c, r).0[0]) - ideal).abs();
        }
    }
    let mean = total / f64::from(w * h);
    eprintln!("mean absolute difference from the ideal view: {mean:.3} grey levels");
    assert!(mean < 1.0, "mean absolute difference {mean}");
}
