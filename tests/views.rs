//! The panoramic and fisheye views through a real table: every covered pixel shows where the
//! lens puts its ray, and rays beyond the table's coverage are left empty, never invented.

use crate::util::*;
use lut_core::{
    Cylindrical, Equirectangular, Fisheye, IdealProjection, Map, Orientation, Table, TableOptions,
    View,
};
use nalgebra::Point2;

#[test]
fn every_view_shows_the_lens_pixel_of_its_rays_and_nothing_beyond_coverage() {
    let lens = symmetric_lens();
    let table = Table::from_samples(
        &grid_samples(&lens, 10, 15),
        &TableOptions {
            max_phi_deg: Some(95.0),
            ..TableOptions::default()
        },
    )
    .unwrap();
    let turned = Orientation {
        yaw_deg: 15.0,
        pitch_deg: -10.0,
        roll_deg: 5.0,
    };
    let views: Vec<(&str, Box<dyn View>)> = vec![
        (
            "equirectangular 360x180",
            Box::new(Equirectangular::new(360.0, 180.0, 360).unwrap()),
        ),
        (
            "cylindrical 240x120, turned",
            Box::new(
                Cylindrical::new(240.0, 120.0, 300)
                    .unwrap()
                    .with_orientation(turned)
                    .unwrap(),
            ),
        ),
        (
            "equidistant fisheye 200",
            Box::new(Fisheye::new(IdealProjection::Equidistant, 120.0, 200.0).unwrap()),
        ),
        (
            "equisolid fisheye 180",
            Box::new(Fisheye::new(IdealProjection::Equisolid, 120.0, 180.0).unwrap()),
        ),
    ];
    for (name, view) in &views {
        let map = Map::new(&table, view.as_ref(), 400, 400).unwrap();
        let (w, h) = view.size();
        assert_eq!(map.size(), (w, h));
        let (mut shown, mut empty, mut worst) = (0, 0, 0.0f64);
        for r in 0..h {
            for c in 0..w {
                let ray = view.ray(Point2::new(f64::from(c), f64::from(r)));
                let got = map.get(c, r);
                let Some(ray) = ray else {
                    assert!(got.is_none(), "{name}: ({c}, {r}) shows no ray");
                    continue;
                };
                let truth = lens.project(ray);
                let inside = truth.x > 0.5 && truth.y > 0.5 && truth.x < 398.5 && truth.y < 398.5;
                if ray.phi_deg() < 94.9 && inside {
                    let p = got.unwrap_or_else(|| panic!("{name}: ({c}, {r}) is covered"));
                    let p = Point2::new(f64::from(p.x), f64::from(p.y));
                    worst = worst.max((p - truth).norm());
                    shown += 1;
                } else if ray.phi_deg() > 95.1 {
                    assert!(
                        got.is_none(),
                        "{name}: ({c}, {r}) sees phi {}",
                        ray.phi_deg()
                    );
                    empty += 1;
                }
            }
        }
        eprintln!(
            "{name}: {shown} pixels shown (largest error {worst:.4} px), {empty} beyond 95 deg empty"
        );
        assert!(worst < 0.01, "{name}: {worst} px");
        assert!(shown > 1000, "{name}: {shown}");
    }
}

#[test]
fn undistort_into_panoramas_and_fisheyes() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    let cases: &[(&[&str], (u32, u32))] = &[
        (
            &[
                "--view",
                "equirectangular",
                "--fov",
                "200",
                "--vfov",
                "100",
                "--radius",
                "150",
            ],
            (300, 150),
        ),
        (
            &[
                "--view",
                "cylindrical",
                "--fov",
                "180",
                "--radius",
                "100",
                "--size",
                "200x120",
            ],
            (200, 120),
        ),
        (
            &[
                "--view",
                "fisheye",
                "--fisheye",
                "equisolid",
                "--fov",
                "180",
                "--radius",
                "80",
                "--mask",
                "circle",
            ],
            (160, 160),
        ),
        (
            &[
                "--view",
                "fisheye",
                "--fisheye",
                "stereographic",
                "--fov",
                "170",
                "--radius",
                "70",
            ],
            (140, 140),
        ),
    ];
    for (args, size) in cases {
        let mut all = vec![
            "undistort",
            "samyang.csv",
            "street.jpg",
            "-o",
            "out",
            "--overwrite",
        ];
        all.extend_from_slice(args);
        let run = env.lut(&all).ok();
        assert_contains(&run.stderr, "corrected 1 of 1 photo(s)");
        let out = image::open(env.path("out/street.png")).unwrap().to_rgb8();
        assert_eq!(out.dimensions(), *size, "{args:?}");
        // The view's centre is the lens axis: photo, not fill.
        assert_ne!(
            out.get_pixel(size.0 / 2, size.1 / 2).0,
            [0, 0, 0],
            "{args:?}"
        );
        // A 200-degree equirectangular view of this ~180-degree lens has empty corners.
        if args[1] == "equirectangular" {
            assert_eq!(out.get_pixel(0, 0).0, [0, 0, 0]);
        }
    }
    let errors: &[(&[&str], &str)] = &[
        (
            &["--fov", "90", "--radius", "50", "--vfov", "40"],
            "--vfov 40: a vertical field of view applies to the cylindrical and equirectangular views",
        ),
        (
            &["--view", "cylindrical", "--fov", "90", "--radius", "50"],
            "--vfov or --size: a panorama needs its vertical field of view or its canvas size",
        ),
        (
            &[
                "--view",
                "equirectangular",
                "--fov",
                "400",
                "--radius",
                "50",
                "--vfov",
                "90",
            ],
            "--fov 400: horizontal field of view 400 deg is outside (0, 360]",
        ),
        (
            &[
                "--view",
                "cylindrical",
                "--fov",
                "90",
                "--radius",
                "50",
                "--vfov",
                "180",
            ],
            "--vfov 180: vertical field of view 180 deg is outside (0, 180)",
        ),
        (
            &[
                "--view",
                "equirectangular",
                "--fov",
                "90",
                "--radius",
                "50",
                "--size",
                "100x300",
            ],
            "--size 100x300: vertical field of view 270 deg is outside (0, 180]",
        ),
        (
            &[
                "--view",
                "equirectangular",
                "--fov",
                "90",
                "--radius",
                "50",
                "--vfov",
                "40",
                "--mask",
                "circle",
            ],
            "--mask circle: a circle mask applies to the perspective and fisheye views",
        ),
        (
            &["--fov", "90", "--radius", "50", "--fisheye", "equisolid"],
            "--fisheye applies to --view fisheye",
        ),
        (
            &["--view", "fisheye", "--fov", "370", "--radius", "50"],
            "--fov 370: field of view 370 deg is outside (0, 360]",
        ),
        (
            &[
                "--view",
                "fisheye",
                "--fisheye",
                "orthographic",
                "--fov",
                "190",
                "--radius",
                "50",
            ],
            "--fov 190: field of view 190 deg is outside (0, 180]",
        ),
    ];
    for (args, message) in errors {
        let mut all = vec!["undistort", "samyang.csv", "street.jpg", "-o", "bad"];
        all.extend_from_slice(args);
        let run = env.lut(&all).failed();
        assert_contains(&run.stderr, message);
    }
    assert!(!env.path("bad").exists());
}
