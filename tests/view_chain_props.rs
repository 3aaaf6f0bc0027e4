//! Property tests of the whole chain on the synthetic lenses of `util.rs`: output pixel of a
//! turned view -> ray -> table -> fisheye pixel agrees with the lens itself and with the `Map`,
//! and fisheye pixel -> table ray -> view pixel -> ray -> table pixel comes back.
//! (`crates/lut-core/tests/geometry_props.rs` has the single-step inverses.)

use crate::util::{IMAGE, Lens, asymmetric_lens, grid_samples, symmetric_lens};
use lut_core::{Map, Orientation, Perspective, Table, TableOptions};
use nalgebra::Point2;
use proptest::prelude::*;
use std::sync::OnceLock;

/// The largest error of the table against the lens for rays inside the samples' field
/// (phi <= 90) whose pixel lies at least 1 px inside the image: BENCHMARKS.md, "Accuracy",
/// measures 0.00000 px (Kannala-Brandt) and 0.0096 px (Mei) there.
const SYMMETRIC_TOLERANCE_PX: f64 = 1e-3;
const ASYMMETRIC_TOLERANCE_PX: f64 = 0.03;
/// The `Map` computes exact positions on a node grid and splines between them only where its
/// error bound stays within 1/128 px (`INTERPOLATION_TOLERANCE_PX` in lut-core's map/mod.rs); the
/// test allows a little more.
const MAP_TOLERANCE_PX: f64 = 0.01;

type Case = (Box<dyn Lens + Send + Sync>, Table, f64);

fn tables() -> &'static [Case; 2] {
    static TABLES: OnceLock<[Case; 2]> = OnceLock::new();
    TABLES.get_or_init(|| {
        let build = |lens: Box<dyn Lens + Send + Sync>, tolerance: f64| {
            let samples = grid_samples(lens.as_ref(), 10, 15);
            let options = TableOptions {
                max_phi_deg: Some(lens.max_phi_deg()),
                ..TableOptions::default()
            };
            let table = Table::from_samples(&samples, &options).expect("a table");
            (lens, table, tolerance)
        };
        [
            build(Box::new(symmetric_lens()), SYMMETRIC_TOLERANCE_PX),
            build(Box::new(asymmetric_lens()), ASYMMETRIC_TOLERANCE_PX),
        ]
    })
}

fn inside_by(p: Point2<f64>, margin: f64) -> bool {
    p.x >= margin - 0.5
        && p.y >= margin - 0.5
        && p.x <= IMAGE.width - 0.5 - margin
        && p.y <= IMAGE.height - 0.5 - margin
}

fn view(radius: f64, fov: f64, turn: (f64, f64, f64)) -> Perspective {
    Perspective::new(radius, fov)
        .unwrap()
        .with_orientation(Orientation {
            yaw_deg: turn.0,
            pitch_deg: turn.1,
            roll_deg: turn.2,
        })
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn view_ray_table_pixel_matches_the_lens_and_the_map(
        lens_index in 0usize..2,
        radius in 8.0f64..60.0,
        fov in 20.0f64..170.0,
        yaw in -60.0f64..60.0,
        pitch in -60.0f64..60.0,
        roll in -180.0f64..180.0,
        u in 0.0f64..1.0,
        v in 0.0f64..1.0,
    ) {
        let (lens, table, tolerance) = &tables()[lens_index];
        let view = view(radius, fov, (yaw, pitch, roll));
        let (w, h) = view.size();
        let (c, r) = ((u * f64::from(w - 1)).round(), (v * f64::from(h - 1)).round());
        let ray = view.ray(Point2::new(c, r)).unwrap();
        let truth = lens.project(ray);
        let map = Map::new(table, &view, 400, 400).unwrap();
        let mapped = map.get(c as u32, r as u32);
        if ray.phi_deg() <= 90.0 && inside_by(truth, 1.0) {
            let p = table.pixel(ray).expect("a covered ray has a pixel");
            prop_assert!((p - truth).norm() < *tolerance, "{ray:?}: table {p}, lens {truth}");
            let m = mapped.expect("the map has the pixel too");
            prop_assert!(
                (Point2::new(f64::from(m.x), f64::from(m.y)) - p).norm() < MAP_TOLERANCE_PX,
                "map {m} vs table {p}"
            );
        }
        // Rays the lens puts well outside the photo have no pixel in the map.
        if !inside_by(truth, -1.0) {
            prop_assert!(mapped.is_none(), "{ray:?} lands at {truth}, the map says {mapped:?}");
        }
    }

    #[test]
    fn fisheye_pixel_view_ray_table_round_trip(
        lens_index in 0usize..2,
        phi in 0.0f64..90.0,
        theta in 0.0f64..360.0,
        radius in 50.0f64..800.0,
        fov in 60.0f64..170.0,
        yaw in -40.0f64..40.0,
        pitch in -40.0f64..40.0,
        roll in -180.0f64..180.0,
    ) {
        let (lens, table, tolerance) = &tables()[lens_index];
        // A fisheye pixel where the lens puts a ray of the samples' field.
        let q = lens.project(lut_core::Ray::from_degrees(phi, theta));
        prop_assume!(inside_by(q, 1.0));
        let ray = table.ray(q).expect("a pixel the lens sees has a ray");
        prop_assert!((lens.project(ray) - q).norm() < *tolerance, "{q} -> {ray:?}");
        let view = view(radius, fov, (yaw, pitch, roll));
        if let Some(p) = view.pixel(ray) {
            let again = view.ray(p).unwrap();
            prop_assert!(again.angle_to(&ray) < 1e-9, "{ray:?} -> {p} -> {again:?}");
            let back = table.pixel(again).unwrap();
            prop_assert!((back - q).norm() < 1e-4, "{q} -> {ray:?} -> view {p} -> {back}");
        }
    }
}
