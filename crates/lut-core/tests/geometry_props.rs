//! Property tests of the geometry round trips: view -> ray -> view (every kind of view), and
//! pixel -> ray -> table -> pixel on a synthetic lens.

use lut_core::{
    Cylindrical, Equirectangular, Fisheye, IdealProjection, ImageSize, Orientation, Perspective,
    Ray, Sample, Samples, Table, TableOptions, View,
};
use nalgebra::Point2;
use proptest::prelude::*;
use std::sync::OnceLock;

/// An equisolid lens (r = 2 f sin(phi / 2)) with a slight squeeze, on a 640x480 image.
fn project(ray: Ray) -> Point2<f64> {
    let r = 2.0 * 170.0 * (ray.phi_rad / 2.0).sin();
    Point2::new(
        321.0 + 1.01 * r * ray.theta_rad.cos(),
        238.0 - r * ray.theta_rad.sin(),
    )
}

fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| {
        let image = ImageSize::new(640, 480);
        let rows = (0..=18)
            .flat_map(|p| {
                (0..24).map(move |t| Ray::from_degrees(f64::from(p * 5), f64::from(t * 15)))
            })
            .map(|ray| Sample {
                ray,
                pixel: project(ray),
                line: None,
            })
            .filter(|s| image.contains(s.pixel))
            .collect();
        Table::from_samples(
            &Samples::new(rows, Some(image)).unwrap(),
            &TableOptions::default(),
        )
        .unwrap()
    })
}

proptest! {
    #[test]
    fn view_ray_and_pixel_invert_each_other(
        radius in 1.0f64..2000.0,
        fov in 1.0f64..179.0,
        yaw in -90.0f64..90.0,
        pitch in -90.0f64..90.0,
        roll in -180.0f64..180.0,
        u in 0.0f64..1.0,
        v in 0.0f64..1.0,
    ) {
        let view = Perspective::new(radius, fov)
            .unwrap()
            .with_orientation(Orientation { yaw_deg: yaw, pitch_deg: pitch, roll_deg: roll })
            .unwrap();
        let (w, h) = view.size();
        let p = Point2::new(u * f64::from(w - 1), v * f64::from(h - 1));
        let ray = view.ray(p).unwrap();
        let back = view.pixel(ray).unwrap();
        prop_assert!((back - p).norm() < 1e-6 * radius.max(1.0), "{p} -> {ray:?} -> {back}");
    }

    #[test]
    fn panorama_and_fisheye_ray_and_pixel_invert_each_other(
        hfov in 10.0f64..360.0,
        vfov in 10.0f64..170.0,
        width in 20u32..2000,
        height in 20u32..2000,
        radius in 5.0f64..1000.0,
        fisheye_fov in 10.0f64..340.0,
        yaw in -180.0f64..180.0,
        pitch in -90.0f64..90.0,
        roll in -180.0f64..180.0,
        u in 0.02f64..0.98,
        v in 0.02f64..0.98,
    ) {
        let o = Orientation { yaw_deg: yaw, pitch_deg: pitch, roll_deg: roll };
        let cylindrical = Cylindrical::with_canvas(hfov, vfov, width, height)
            .unwrap()
            .with_orientation(o)
            .unwrap();
        let equirectangular = Equirectangular::with_canvas(hfov, vfov, width, height)
            .unwrap()
            .with_orientation(o)
            .unwrap();
        let views: [&dyn View; 2] = [&cylindrical, &equirectangular];
        for view in views {
            let (w, h) = view.size();
            let p = Point2::new(u * f64::from(w) - 0.5, v * f64::from(h) - 0.5);
            let back = view.pixel(view.ray(p).unwrap()).unwrap();
            prop_assert!((back - p).norm() < 1e-6 * f64::from(w), "{p} -> {back}");
        }
        for projection in [
            IdealProjection::Equidistant,
            IdealProjection::Equisolid,
            IdealProjection::Stereographic,
            IdealProjection::Orthographic,
        ] {
            // The orthographic projection images to 90 degrees off its axis.
            let fov = if projection == IdealProjection::Orthographic {
                fisheye_fov.min(180.0)
            } else {
                fisheye_fov
            };
            let view = Fisheye::new(projection, radius, fov)
                .unwrap()
                .with_orientation(o)
                .unwrap();
            // A point inside the disc of radius 0.95 W, away from the pole behind the lens.
            let (a, r) = (u * std::f64::consts::TAU, 0.95 * v * radius);
            let (w, h) = view.size();
            let c = Point2::new((f64::from(w) - 1.0) / 2.0, (f64::from(h) - 1.0) / 2.0);
            let p = Point2::new(c.x + r * a.cos(), c.y + r * a.sin());
            let back = view.pixel(view.ray(p).unwrap()).unwrap();
            prop_assert!((back - p).norm() < 1e-6 * radius, "{projection:?}: {p} -> {back}");
        }
    }

    #[test]
    fn ray_direction_round_trip(phi in 0.0f64..179.9, theta in 0.0f64..360.0) {
        let ray = Ray::from_degrees(phi, theta);
        let back = Ray::from_direction(&ray.direction()).unwrap();
        prop_assert!(back.angle_to(&ray) < 1e-12);
        let back = Ray::from_azimuthal(ray.azimuthal());
        prop_assert!(back.angle_to(&ray) < 1e-12);
    }

    #[test]
    fn table_pixel_ray_pixel(x in 0.0f64..639.0, y in 0.0f64..479.0) {
        let t = table();
        let p = Point2::new(x, y);
        // Pixels beyond the lens' covered field have no ray; all others round-trip.
        if let Some(ray) = t.ray(p) {
            let back = t.pixel(ray).unwrap();
            prop_assert!((back - p).norm() < 1e-5, "{p} -> {ray:?} -> {back}");
            // And the table agrees with the lens it was measured on.
            prop_assert!((project(ray) - p).norm() < 0.05, "{p} vs lens {}", project(ray));
        } else {
            let r = ((x - 321.0) / 1.01).hypot(238.0 - y);
            prop_assert!(r > 2.0 * 170.0 * (90f64.to_radians() / 2.0).sin() - 1.0, "{p} (r {r}) has no ray");
        }
    }

    #[test]
    fn table_ray_pixel_ray(phi in 0.0f64..90.0, theta in 0.0f64..360.0) {
        let t = table();
        let ray = Ray::from_degrees(phi, theta);
        if let Some(p) = t.pixel(ray) {
            let back = t.ray(p).unwrap();
            prop_assert!(back.angle_to(&ray) < 1e-6, "{ray:?} -> {p} -> {back:?}");
        } else {
            prop_assert!(!ImageSize::new(640, 480).contains(project(ray)) || phi > 89.0);
        }
    }
}
