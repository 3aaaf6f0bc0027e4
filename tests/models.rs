//! Lens models: samples from a model make a table that reproduces the model, and `lut samples`
//! reads parameters and calibration files (gyroflow, Kalibr, OpenCV YAML and XML) into the same
//! projections as the models built by hand. OpenCV's own projections are compared in
//! `scripts/opencv_check.py`.

use crate::util::*;
use lut_core::{
    ImageSize, Ray, Samples, Table, TableOptions,
    models::{
        DoubleSphere, ExtendedUnified, Intrinsics, KannalaBrandt, LensModel, OCam, OpenCvPinhole,
        SampleGrid, Unified, model_samples,
    },
};
use nalgebra::Point2;

/// Runs `lut samples ARGS -o x.csv`, which must fail with `message` in its errors.
#[track_caller]
fn samples_refused(env: &TestEnv, args: &[&str], message: &str) {
    let all: Vec<&str> = std::iter::once("samples")
        .chain(args.iter().copied())
        .chain(["-o", "x.csv"])
        .collect();
    let run = env.lut(all).failed();
    assert_contains(&run.stderr, message);
}

/// Writes `text` as `name`, then runs `lut samples --from name ARGS -o x.csv`, which must fail
/// with `message` in its errors.
#[track_caller]
fn file_refused(env: &TestEnv, name: &str, text: impl AsRef<[u8]>, args: &[&str], message: &str) {
    env.write(name, text);
    let from = ["--from", name];
    samples_refused(env, &[&from[..], args].concat(), message);
}

/// The largest distance between the samples' pixels and the model's projection of their rays,
/// and the number of samples.
fn worst_against(samples: &Samples, model: &dyn LensModel) -> (f64, usize) {
    let worst = samples
        .as_slice()
        .iter()
        .map(|s| (model.project(s.ray).expect("a sampled ray is imaged") - s.pixel).norm())
        .fold(0.0, f64::max);
    (worst, samples.len())
}

fn read_samples(env: &TestEnv, name: &str) -> Samples {
    Samples::parse(&std::fs::read_to_string(env.path(name)).unwrap()).unwrap()
}

/// OCamCalib's world-to-camera polynomial in `t` (-pi/2 on the axis) for
/// `rho = 300 u - 15 u^2 + 2 u^3` with `u = t + pi/2`, the angle from the axis.
fn ocam_polynomial() -> Vec<f64> {
    let c = std::f64::consts::FRAC_PI_2;
    vec![
        300.0 * c - 15.0 * c * c + 2.0 * c * c * c,
        300.0 - 30.0 * c + 6.0 * c * c,
        -15.0 + 6.0 * c,
        2.0,
    ]
}

#[test]
fn the_core_models_agree_with_the_test_lenses() {
    // tests/util.rs has its own Kannala-Brandt and Mei projections.
    let kb = symmetric_lens();
    let ours = KannalaBrandt::new(Intrinsics::new(kb.f, kb.f, kb.c.x, kb.c.y), kb.k).unwrap();
    let mei = asymmetric_lens();
    let unified = Unified::new(
        Intrinsics {
            skew: mei.skew,
            ..Intrinsics::new(mei.fx, mei.fy, mei.c.x, mei.c.y)
        },
        mei.xi,
        mei.k,
        mei.p,
    )
    .unwrap();
    for ray in random_rays_in_image(&kb, 500, 0.0, 1) {
        assert!((ours.project(ray).unwrap() - kb.project(ray)).norm() < 1e-9);
    }
    for ray in random_rays_in_image(&mei, 500, 0.0, 2) {
        assert!((unified.project(ray).unwrap() - mei.project(ray)).norm() < 1e-9);
    }
}

#[test]
fn tables_from_model_samples_reproduce_the_models() {
    // Models of a 1280x960 camera of about 190 degrees, sampled every 5 x 10 degrees; the
    // table must give each model's pixel at random rays between the samples.
    let image = ImageSize::new(1280, 960);
    let c = (639.5, 479.5);
    let models: Vec<(&str, Box<dyn LensModel>, f64)> = vec![
        (
            "double sphere",
            Box::new(
                DoubleSphere::new(Intrinsics::new(260.0, 262.0, c.0, c.1), -0.2, 0.59).unwrap(),
            ),
            0.001,
        ),
        (
            "extended unified",
            Box::new(
                ExtendedUnified::new(Intrinsics::new(330.0, 331.0, c.0, c.1), 0.6, 1.1).unwrap(),
            ),
            0.001,
        ),
        (
            "ocam",
            Box::new(
                OCam::new(
                    ocam_polynomial(),
                    Point2::new(c.0, c.1),
                    [1.0, 0.001, -0.002],
                )
                .unwrap(),
            ),
            0.01,
        ),
    ];
    let grid = SampleGrid {
        phi_step_deg: 5.0,
        theta_step_deg: 10.0,
        max_phi_deg: Some(95.0),
    };
    for (name, model, tolerance) in &models {
        let samples = model_samples(model.as_ref(), image, &grid).unwrap();
        let (worst, n) = worst_against(&samples, model.as_ref());
        assert!(worst == 0.0, "{name}: samples are the model's own pixels");
        let table = Table::from_samples(
            &samples,
            &TableOptions {
                max_phi_deg: Some(95.0),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            table.excluded().is_empty(),
            "{name}: no outliers in exact samples"
        );
        let mut errors = Vec::new();
        let mut rng_rays = 0;
        for k in 0..4000 {
            // A deterministic scatter of rays up to 90 degrees.
            let phi = 90.0 * ((k as f64 * 0.618_034).fract());
            let theta = 360.0 * ((k as f64 * 0.414_214).fract());
            let ray = Ray::from_degrees(phi, theta);
            let truth = model.project(ray).unwrap();
            if truth.x < 2.0 || truth.y < 2.0 || truth.x > 1277.0 || truth.y > 957.0 {
                continue;
            }
            rng_rays += 1;
            let p = table
                .pixel(ray)
                .unwrap_or_else(|| panic!("{name}: ray {phi} {theta}"));
            errors.push((p - truth).norm());
        }
        let (rms, max) = rms_max(&errors);
        eprintln!(
            "{name}: {n} samples; table vs model at {rng_rays} rays: RMS {rms:.4} px, max {max:.4} px"
        );
        assert!(
            rms < *tolerance && max < 20.0 * tolerance,
            "{name}: RMS {rms}, max {max}"
        );
    }
}

#[test]
fn samples_from_parameters_on_the_command_line() {
    let env = TestEnv::new();
    let run = env
        .lut([
            "samples",
            "--model",
            "double-sphere",
            "--focal",
            "260,262",
            "--centre",
            "640,480",
            "--xi",
            "-0.2",
            "--alpha",
            "0.59",
            "--size",
            "1280x960",
            "--step",
            "10x30",
            "-o",
            "ds.csv",
        ])
        .ok();
    assert_contains(
        &run.stdout,
        "rays of --model double-sphere in a 1280x960 image",
    );
    let samples = read_samples(&env, "ds.csv");
    assert_eq!(samples.image_size(), Some(ImageSize::new(1280, 960)));
    let model = DoubleSphere::new(Intrinsics::new(260.0, 262.0, 640.0, 480.0), -0.2, 0.59).unwrap();
    let (worst, n) = worst_against(&samples, &model);
    assert!(worst < 1e-9 && n > 100, "{worst} {n}");

    // The ideal models from the image circle and the FOV: no ray beyond FOV / 2.
    env.lut([
        "samples",
        "--model",
        "equisolid",
        "--circle",
        "900",
        "--fov",
        "180",
        "--size",
        "1000x1000",
        "-o",
        "es.csv",
    ])
    .ok();
    let samples = read_samples(&env, "es.csv");
    let top = samples
        .as_slice()
        .iter()
        .map(|s| s.ray.phi_deg())
        .fold(0.0, f64::max);
    assert!((top - 90.0).abs() < 1e-9, "{top}");
    for s in samples.as_slice() {
        // r = 2 f sin(phi / 2) with f = 450 / (2 sin 45 deg).
        let r = 2.0 * 450.0 / (2.0 * 45f64.to_radians().sin()) * (s.ray.phi_rad / 2.0).sin();
        assert!(((s.pixel - Point2::new(499.5, 499.5)).norm() - r).abs() < 1e-9);
    }

    // OCamCalib with its polynomial and affine terms.
    let poly = ocam_polynomial();
    let poly_text: Vec<String> = poly.iter().map(|a| a.to_string()).collect();
    env.lut([
        "samples",
        "--model",
        "ocam",
        "--poly",
        &poly_text.join(","),
        "--centre",
        "400,300",
        "--affine",
        "1.001,0.002,-0.001",
        "--size",
        "800x600",
        "-o",
        "ocam.csv",
    ])
    .ok();
    let model = OCam::new(poly, Point2::new(400.0, 300.0), [1.001, 0.002, -0.001]).unwrap();
    let (worst, n) = worst_against(&read_samples(&env, "ocam.csv"), &model);
    assert!(worst < 1e-9 && n > 100, "{worst} {n}");
}

#[test]
fn samples_flags_are_checked_with_the_flag_named() {
    let env = TestEnv::new();
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "--model", "opencv", "--focal", "300", "--xi", "1", "--size", "100x100",
            ],
            "--xi does not apply to --model opencv",
        ),
        (
            &[
                "--model",
                "double-sphere",
                "--focal",
                "300",
                "--xi",
                "0.1",
                "--size",
                "100x100",
            ],
            "--model double-sphere needs --alpha",
        ),
        (
            &[
                "--model",
                "kannala-brandt",
                "--focal",
                "300",
                "--k",
                "1,2,3,4,5",
                "--size",
                "100x100",
            ],
            "--k: --model kannala-brandt takes at most 4 values, not 5",
        ),
        (
            &[
                "--model",
                "kannala-brandt",
                "--focal",
                "300",
                "--k",
                "0.1,abc",
                "--size",
                "100x100",
            ],
            "--k 0.1,abc: 'abc' is not a number",
        ),
        (
            &["--model", "kannala-brandt", "--focal", "300"],
            "--model kannala-brandt: add --size WIDTHxHEIGHT",
        ),
        (
            &[
                "--model",
                "equidistant",
                "--focal",
                "300",
                "--size",
                "100x100",
                "--step",
                "5",
            ],
            "--step 5: expected PHI_DEGxTHETA_DEG",
        ),
        (
            &["--model", "equidistant", "--size", "100x100"],
            "--model equidistant needs --focal, or --circle and --fov",
        ),
        (
            &[
                "--model",
                "orthographic",
                "--circle",
                "90",
                "--fov",
                "200",
                "--size",
                "100x100",
            ],
            "--fov 200: field of view 200 deg is outside (0, 180] for the Orthographic projection",
        ),
        (
            &["--size", "100x100"],
            "give --model with its parameters, or --from a calibration file",
        ),
        (
            &[
                "--model",
                "equidistant",
                "--focal",
                "1000",
                "--centre",
                "5000,5000",
                "--size",
                "100x100",
            ],
            "only 0 ray(s) of the grid land in the 100x100 image",
        ),
    ];
    for (args, message) in cases {
        let mut all = vec!["samples"];
        all.extend_from_slice(args);
        all.extend(["-o", "out.csv"]);
        let run = env.lut(&all).failed();
        assert_contains(&run.stderr, message);
    }
    assert!(!env.path("out.csv").exists());
}

const GYROFLOW: &str = r#"{
  "name": "Test_Cam_Wide_4by3",
  "camera_brand": "Test", "camera_model": "Cam", "lens_model": "Wide",
  "calib_dimension": { "w": 2704, "h": 2028 },
  "orig_dimension": { "w": 2704, "h": 2028 },
  "input_horizontal_stretch": 1.0,
  "fisheye_params": {
    "RMS_error": 0.51,
    "camera_matrix": [[1186.5, 0.0, 1351.2], [0.0, 1184.9, 1013.8], [0.0, 0.0, 1.0]],
    "distortion_coeffs": [0.0512, 0.0123, -0.0031, 0.0007]
  }
}"#;

#[test]
fn a_gyroflow_profile_is_opencv_fisheye_at_its_calibration_size() {
    let env = TestEnv::new();
    env.write("profile.json", GYROFLOW);
    let run = env
        .lut(["samples", "--from", "profile.json", "-o", "s.csv"])
        .ok();
    assert_contains(
        &run.stdout,
        "gyroflow profile 'Test_Cam_Wide_4by3', opencv_fisheye",
    );
    let samples = read_samples(&env, "s.csv");
    assert_eq!(samples.image_size(), Some(ImageSize::new(2704, 2028)));
    // As gyroflow does, the principal point is the frame's centre (w / 2, h / 2) unless the
    // profile is "asymmetrical".
    let model = KannalaBrandt::new(
        Intrinsics::new(1186.5, 1184.9, 1352.0, 1014.0),
        [0.0512, 0.0123, -0.0031, 0.0007],
    )
    .unwrap();
    let (worst, n) = worst_against(&samples, &model);
    assert!(worst < 1e-9 && n > 300, "{worst} {n}");
    env.write(
        "asymmetrical.json",
        GYROFLOW.replacen('{', "{\n  \"asymmetrical\": true,", 1),
    );
    env.lut(["samples", "--from", "asymmetrical.json", "-o", "a.csv"])
        .ok();
    let model = KannalaBrandt::new(
        Intrinsics::new(1186.5, 1184.9, 1351.2, 1013.8),
        [0.0512, 0.0123, -0.0031, 0.0007],
    )
    .unwrap();
    let (worst, _) = worst_against(&read_samples(&env, "a.csv"), &model);
    assert!(worst < 1e-9, "{worst}");

    // A size other than the calibration's, a model flag, a bad number.
    samples_refused(
        &env,
        &["--from", "profile.json", "--size", "1920x1080"],
        "--size 1920x1080: profile.json is a calibration of 2704x2028 images",
    );
    samples_refused(
        &env,
        &["--from", "profile.json", "--focal", "3"],
        "--focal: with --from the parameters come from the file",
    );
    file_refused(
        &env,
        "bad.json",
        GYROFLOW.replace("1186.5", "\"wide\""),
        &[],
        "bad.json: fisheye_params.camera_matrix: '\"wide\"' is not a number",
    );
    file_refused(
        &env,
        "broken.json",
        "{\n  \"calib_dimension\": {\n  oops\n}",
        &[],
        "broken.json: line 3, column 3: not valid JSON",
    );
}

const CAMCHAIN: &str = "\
cam0:
  cam_overlaps: [1]
  camera_model: ds
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [-0.1996, 0.5925, 317.55, 316.17, 724.86, 546.57]
  resolution: [1440, 1080]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.1]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [-0.28, 0.07, 0.0002, 0.00002]
  distortion_model: radtan
  intrinsics: [458.65, 457.30, 367.21, 248.37]
  resolution: [752, 480]
cam2:
  camera_model: omni
  distortion_coeffs: [-0.05, 0.01, 0.002, -0.0015]
  distortion_model: radtan
  intrinsics: [0.9, 180.0, 176.0, 320.0, 240.0]
  resolution: [640, 480]
cam3:
  camera_model: eucm
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [0.6, 1.1, 330.0, 331.0, 640.0, 480.0]
  resolution: [1280, 960]
cam4:
  camera_model: pinhole
  distortion_coeffs: [0.01, -0.002, 0.0003, -0.00002]
  distortion_model: equidistant
  intrinsics: [380.0, 381.0, 640.0, 400.0]
  resolution: [1280, 800]
";

#[test]
fn a_kalibr_camchain_gives_each_camera_its_model() {
    let env = TestEnv::new();
    env.write("camchain.yaml", CAMCHAIN);
    type Case = (&'static str, Box<dyn LensModel>, (u32, u32));
    let cases: Vec<Case> = vec![
        (
            "cam0",
            Box::new(
                DoubleSphere::new(
                    Intrinsics::new(317.55, 316.17, 724.86, 546.57),
                    -0.1996,
                    0.5925,
                )
                .unwrap(),
            ),
            (1440, 1080),
        ),
        (
            "cam1",
            Box::new(
                OpenCvPinhole::from_opencv(
                    Intrinsics::new(458.65, 457.30, 367.21, 248.37),
                    &[-0.28, 0.07, 0.0002, 0.00002],
                )
                .unwrap(),
            ),
            (752, 480),
        ),
        (
            "cam2",
            Box::new(
                Unified::new(
                    Intrinsics::new(180.0, 176.0, 320.0, 240.0),
                    0.9,
                    [-0.05, 0.01],
                    [0.002, -0.0015],
                )
                .unwrap(),
            ),
            (640, 480),
        ),
        (
            "cam3",
            Box::new(
                ExtendedUnified::new(Intrinsics::new(330.0, 331.0, 640.0, 480.0), 0.6, 1.1)
                    .unwrap(),
            ),
            (1280, 960),
        ),
        (
            "cam4",
            Box::new(
                KannalaBrandt::new(
                    Intrinsics::new(380.0, 381.0, 640.0, 400.0),
                    [0.01, -0.002, 0.0003, -0.00002],
                )
                .unwrap(),
            ),
            (1280, 800),
        ),
    ];
    for (cam, model, size) in &cases {
        let out = format!("{cam}.csv");
        let run = env
            .lut([
                "samples",
                "--from",
                "camchain.yaml",
                "--camera",
                cam,
                "-o",
                &out,
            ])
            .ok();
        assert_contains(&run.stdout, &format!("Kalibr {cam}"));
        let samples = read_samples(&env, &out);
        assert_eq!(samples.image_size(), Some(ImageSize::new(size.0, size.1)));
        let (worst, n) = worst_against(&samples, model.as_ref());
        assert!(worst < 1e-9 && n > 50, "{cam}: {worst} {n}");
    }
    // cam0 by default.
    env.lut(["samples", "--from", "camchain.yaml", "-o", "default.csv"])
        .ok();
    assert_eq!(
        std::fs::read(env.path("default.csv")).unwrap(),
        std::fs::read(env.path("cam0.csv")).unwrap()
    );
    samples_refused(
        &env,
        &["--from", "camchain.yaml", "--camera", "cam7"],
        "no camera 'cam7' (the camchain has cam0, cam1, cam2, cam3, cam4)",
    );
    file_refused(
        &env,
        "short.yaml",
        CAMCHAIN.replace("[0.6, 1.1, 330.0", "[1.1, 330.0"),
        &["--camera", "cam3"],
        "cam3.intrinsics: the eucm model has 6 intrinsics (alpha, beta, fu, fv, pu, pv), found 5",
    );
    file_refused(
        &env,
        "fov.yaml",
        CAMCHAIN.replace("distortion_model: equidistant", "distortion_model: fov"),
        &["--camera", "cam4"],
        "camera_model 'pinhole' with distortion_model 'fov' is not supported",
    );
    file_refused(
        &env,
        "broken.yaml",
        "cam0:\n  camera_model: [ds\n  intrinsics: 3\n",
        &[],
        "broken.yaml: line 3: not valid YAML",
    );
}

/// What OpenCV's `FileStorage` writes for a pinhole calibration (5 coefficients).
const OPENCV_YAML: &str = "%YAML:1.0
---
calibration_time: \"Sat Dec 12 10:00:00 2026\"
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 9.1e+02, 0., 6.4e+02, 0., 9.05e+02, 3.6e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.21, 0.048, 0.0012, -0.0007, -0.004 ]
";

const OPENCV_XML: &str = r#"<?xml version="1.0"?>
<opencv_storage>
<image_width>1280</image_width>
<image_height>720</image_height>
<K type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    4.1e+02 0. 6.4e+02 0. 4.12e+02 3.6e+02 0. 0. 1.</data></K>
<D type_id="opencv-matrix">
  <rows>4</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    0.012 -0.003 0.0004 -0.00005</data></D>
</opencv_storage>
"#;

#[test]
fn opencv_yaml_and_xml_calibrations() {
    let env = TestEnv::new();
    env.write("cal.yml", OPENCV_YAML);
    let run = env
        .lut(["samples", "--from", "cal.yml", "-o", "y.csv"])
        .ok();
    assert_contains(&run.stdout, "OpenCV YAML, pinhole model");
    let pinhole = OpenCvPinhole::from_opencv(
        Intrinsics::new(910.0, 905.0, 640.0, 360.0),
        &[-0.21, 0.048, 0.0012, -0.0007, -0.004],
    )
    .unwrap();
    let (worst, n) = worst_against(&read_samples(&env, "y.csv"), &pinhole);
    assert!(worst < 1e-9 && n > 50, "{worst} {n}");

    // Four coefficients: the fisheye or the pinhole model, so --model must say which.
    file_refused(
        &env,
        "cal.xml",
        OPENCV_XML,
        &[],
        "cal.xml: D: 4 coefficients are either OpenCV's fisheye model",
    );
    let run = env
        .lut([
            "samples",
            "--from",
            "cal.xml",
            "--model",
            "kannala-brandt",
            "-o",
            "x.csv",
        ])
        .ok();
    assert_contains(&run.stdout, "OpenCV XML, fisheye model");
    let fisheye = KannalaBrandt::new(
        Intrinsics::new(410.0, 412.0, 640.0, 360.0),
        [0.012, -0.003, 0.0004, -0.00005],
    )
    .unwrap();
    let samples = read_samples(&env, "x.csv");
    assert_eq!(samples.image_size(), Some(ImageSize::new(1280, 720)));
    let (worst, n) = worst_against(&samples, &fisheye);
    assert!(worst < 1e-9 && n > 100, "{worst} {n}");

    // ROS camera_info names its model.
    env.write(
        "ros.yaml",
        "image_width: 1280\nimage_height: 720\ncamera_name: fisheye\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [410.0, 0, 640.0, 0, 412.0, 360.0, 0, 0, 1]\ndistortion_model: equidistant\ndistortion_coefficients:\n  rows: 1\n  cols: 4\n  data: [0.012, -0.003, 0.0004, -0.00005]\n",
    );
    env.lut(["samples", "--from", "ros.yaml", "-o", "ros.csv"])
        .ok();
    assert_eq!(read_samples(&env, "ros.csv"), read_samples(&env, "x.csv"));
    let (worst, _) = worst_against(&read_samples(&env, "ros.csv"), &fisheye);
    assert!(worst < 1e-9);

    // Bad values are named.
    file_refused(
        &env,
        "bad.xml",
        OPENCV_XML.replace("4.12e+02", "4.12e+0x"),
        &["--model", "opencv"],
        "bad.xml: line 10: K: '4.12e+0x' is not a number",
    );
    file_refused(
        &env,
        "nine.yml",
        OPENCV_YAML.replace(
            "cols: 3\n   dt: d\n   data: [ 9.1e+02, 0.,",
            "cols: 3\n   dt: d\n   data: [ 9.1e+02,",
        ),
        &[],
        "nine.yml: camera_matrix: 3x3 matrix with 8 values in data",
    );
    file_refused(
        &env,
        "cal.ini",
        "K: 1",
        &[],
        "cannot tell the format from the name",
    );
}

#[test]
fn an_ocamcalib_results_file() {
    let env = TestEnv::new();
    let invpol: Vec<String> = ocam_polynomial()
        .iter()
        .map(|a| format!("{a:.6}"))
        .collect();
    let text = format!(
        "#polynomial coefficients for the DIRECT mapping function (ocam_model.ss in MATLAB). \
         These are used by cam2world\n\n5 -2.9e+02 0.000000e+00 1.1e-03 -2.0e-07 1.5e-09 \n\n\
         #polynomial coefficients for the inverse mapping function (ocam_model.invpol in \
         MATLAB). These are used by world2cam\n\n{} {} \n\n\
         #center: \"row\" and \"column\", starting from 0 (C convention)\n\n383.4 512.5\n\n\
         #affine parameters \"c\", \"d\", \"e\"\n\n1.000245 0.000065 -0.000251\n\n\
         #image size: \"height\" and \"width\"\n\n768 1024\n",
        invpol.len(),
        invpol.join(" ")
    );
    env.write("calib_results.txt", &text);
    let run = env
        .lut(["samples", "--from", "calib_results.txt", "-o", "o.csv"])
        .ok();
    assert_contains(&run.stdout, "OCamCalib calib_results.txt");
    let samples = read_samples(&env, "o.csv");
    assert_eq!(samples.image_size(), Some(ImageSize::new(1024, 768)));
    let poly: Vec<f64> = invpol.iter().map(|a| a.parse().unwrap()).collect();
    // Row 383.4, column 512.5: x = 512.5, y = 383.4.
    let model = OCam::new(
        poly,
        Point2::new(512.5, 383.4),
        [1.000245, 0.000065, -0.000251],
    )
    .unwrap();
    let (worst, n) = worst_against(&samples, &model);
    assert!(worst < 1e-9 && n > 100, "{worst} {n}");
    file_refused(
        &env,
        "short.txt",
        text.replace(
            &format!("{} {}", invpol.len(), invpol.join(" ")),
            &format!("7 {}", invpol.join(" ")),
        ),
        &[],
        "short.txt: line 7: the inverse polynomial starts with its length 7, but 4 coefficients follow",
    );
}

#[test]
fn a_basalt_calibration() {
    let env = TestEnv::new();
    env.write(
        "calib.json",
        r#"{
  "value0": {
    "T_imu_cam": [],
    "intrinsics": [
      { "camera_type": "ds",
        "intrinsics": { "fx": 349.7, "fy": 349.9, "cx": 365.6, "cy": 249.9, "xi": -0.23, "alpha": 0.57 } },
      { "camera_type": "kb4",
        "intrinsics": { "fx": 380.1, "fy": 380.4, "cx": 640.2, "cy": 400.8,
                        "k1": 0.011, "k2": -0.002, "k3": 0.0003, "k4": -0.00002 } },
      { "camera_type": "ucm",
        "intrinsics": { "fx": 250.0, "fy": 251.0, "cx": 320.0, "cy": 240.0, "alpha": 0.6 } }
    ],
    "resolution": [[752, 480], [1280, 800], [640, 480]]
  }
}"#,
    );
    let ds = DoubleSphere::new(Intrinsics::new(349.7, 349.9, 365.6, 249.9), -0.23, 0.57).unwrap();
    let kb = KannalaBrandt::new(
        Intrinsics::new(380.1, 380.4, 640.2, 400.8),
        [0.011, -0.002, 0.0003, -0.00002],
    )
    .unwrap();
    // Basalt's ucm is the unified model with xi = alpha / (1 - alpha), f / (1 - alpha).
    let ucm = Unified::new(
        Intrinsics::new(250.0 / 0.4, 251.0 / 0.4, 320.0, 240.0),
        0.6 / 0.4,
        [0.0; 2],
        [0.0; 2],
    )
    .unwrap();
    let cases: [(&str, &dyn LensModel, (u32, u32)); 3] = [
        ("cam0", &ds, (752, 480)),
        ("cam1", &kb, (1280, 800)),
        ("cam2", &ucm, (640, 480)),
    ];
    for (cam, model, size) in cases {
        let out = format!("{cam}.csv");
        let run = env
            .lut([
                "samples",
                "--from",
                "calib.json",
                "--camera",
                cam,
                "-o",
                &out,
            ])
            .ok();
        assert_contains(&run.stdout, &format!("Basalt {cam}"));
        let samples = read_samples(&env, &out);
        assert_eq!(samples.image_size(), Some(ImageSize::new(size.0, size.1)));
        let (worst, n) = worst_against(&samples, model);
        assert!(worst < 1e-6 && n > 50, "{cam}: {worst} {n}");
    }
    samples_refused(
        &env,
        &["--from", "calib.json", "--camera", "cam3"],
        "no camera 'cam3' (the file has 3 camera(s)",
    );
}

/// Basalt's `pinhole-radtan8` (Monado's calibrations): OpenCV's rational model with tangential
/// terms, up to `rpmax`, the largest undistorted normalised radius.
#[test]
fn a_basalt_radtan8_camera_stops_at_its_rpmax() {
    let env = TestEnv::new();
    let calib = |rpmax: f64| {
        format!(
            r#"{{"value0": {{"intrinsics": [{{"camera_type": "pinhole-radtan8", "intrinsics": {{
  "fx": 269.0, "fy": 269.3, "cx": 324.3, "cy": 245.2, "k1": 0.6, "k2": 0.13, "p1": 0.0002,
  "p2": -0.0001, "k3": 0.002, "k4": 0.95, "k5": 0.29, "k6": 0.02, "rpmax": {rpmax} }} }}],
  "resolution": [[640, 480]] }} }}"#
        )
    };
    let rational = OpenCvPinhole::new(
        Intrinsics::new(269.0, 269.3, 324.3, 245.2),
        [0.6, 0.13, 0.002, 0.95, 0.29, 0.02],
        [0.0002, -0.0001],
        [0.0; 4],
    )
    .unwrap();
    env.write("calib.json", calib(1.2));
    env.lut(["samples", "--from", "calib.json", "-o", "s.csv"])
        .ok();
    let samples = read_samples(&env, "s.csv");
    let (worst, n) = worst_against(&samples, &rational);
    assert!(worst < 1e-9 && n > 50, "{worst} px over {n} samples");
    let widest = samples
        .as_slice()
        .iter()
        .map(|s| s.ray.phi_rad)
        .fold(0.0, f64::max);
    // Exact samples may lie a hair past a model's limit (its ring a degree past a fold).
    assert!(
        widest <= 1.2f64.atan() + 1e-6,
        "{} deg",
        widest.to_degrees()
    );
    assert!(widest > 1.2f64.atan() - 0.05, "{} deg", widest.to_degrees());
    env.write("bad.json", calib(-1.0));
    samples_refused(
        &env,
        &["--from", "bad.json"],
        "value0.intrinsics[0].intrinsics.rpmax: -1 is below 0",
    );
}

/// camodocal's camera files as VINS-Fusion ships them (the EuRoC pinhole camera, a MEI camera,
/// a Kannala-Brandt camera), read by content from `.yaml`, and by `--format` from any name.
#[test]
fn camodocal_camera_files_of_every_model_type() {
    let env = TestEnv::new();
    let header = "%YAML:1.0\n---\ncamera_name: camera\nimage_width: 752\nimage_height: 480\n";
    let pinhole = format!(
        "{header}model_type: PINHOLE\ndistortion_parameters:\n   k1: -2.917e-01\n   \
         k2: 8.228e-02\n   p1: 5.333e-05\n   p2: -1.578e-04\nprojection_parameters:\n   \
         fx: 4.616e+02\n   fy: 4.603e+02\n   cx: 3.630e+02\n   cy: 2.481e+02\n"
    );
    let mei = format!(
        "{header}model_type: MEI\nmirror_parameters:\n   xi: 1.9926618269451453\n\
         distortion_parameters:\n   k1: -0.0399258932468764\n   k2: 0.5387062366398094\n   \
         p1: -0.0010325276285744\n   p2: 0.0006325483201405\nprojection_parameters:\n   \
         gamma1: 1.1255719702082624e+03\n   gamma2: 1.1240498591358036e+03\n   \
         u0: 3.7455209780017262e+02\n   v0: 2.4185045593226386e+02\n"
    );
    let kb = format!(
        "{header}model_type: KANNALA_BRANDT\nprojection_parameters:\n   k2: -0.0113\n   \
         k3: 0.0021\n   k4: -0.0008\n   k5: 0.0001\n   mu: 230.4\n   mv: 230.1\n   \
         u0: 375.2\n   v0: 239.8\n"
    );
    let expected: [(&str, &str, Box<dyn LensModel>); 3] = [
        (
            "pinhole.yaml",
            &pinhole,
            Box::new(
                OpenCvPinhole::from_opencv(
                    Intrinsics::new(461.6, 460.3, 363.0, 248.1),
                    &[-0.2917, 0.08228, 5.333e-05, -1.578e-04],
                )
                .unwrap(),
            ),
        ),
        (
            "mei.yaml",
            &mei,
            Box::new(
                Unified::new(
                    Intrinsics::new(
                        1125.5719702082624,
                        1124.0498591358036,
                        374.55209780017262,
                        241.85045593226386,
                    ),
                    1.9926618269451453,
                    [-0.0399258932468764, 0.5387062366398094],
                    [-0.0010325276285744, 0.0006325483201405],
                )
                .unwrap(),
            ),
        ),
        (
            "kb.yaml",
            &kb,
            Box::new(
                KannalaBrandt::new(
                    Intrinsics::new(230.4, 230.1, 375.2, 239.8),
                    [-0.0113, 0.0021, -0.0008, 0.0001],
                )
                .unwrap(),
            ),
        ),
    ];
    for (name, text, model) in &expected {
        env.write(name, text);
        let run = env.lut(["samples", "--from", name, "-o", "o.csv"]).ok();
        assert_contains(&run.stdout, "camodocal camera 'camera'");
        let samples = read_samples(&env, "o.csv");
        assert_eq!(samples.image_size(), Some(ImageSize::new(752, 480)));
        let (worst, n) = worst_against(&samples, model.as_ref());
        assert!(
            worst < 1e-9 && n > 50,
            "{name}: {worst} px over {n} samples"
        );
    }
    // A name that says nothing, with --format.
    env.write("cam0.yml.iss", &kb);
    let run = env
        .lut(["samples", "--from", "cam0.yml.iss", "-o", "o.csv"])
        .failed();
    assert_contains(&run.stderr, "or name it with --format");
    env.lut([
        "samples",
        "--from",
        "cam0.yml.iss",
        "--format",
        "camodocal",
        "-o",
        "o.csv",
    ])
    .ok();
    // Bad values name their key.
    file_refused(
        &env,
        "bad.yaml",
        kb.replace("mu: 230.4", "mu: wide"),
        &[],
        "projection_parameters.mu: 'wide' is not a number",
    );
    file_refused(
        &env,
        "scaramuzza.yaml",
        kb.replace("KANNALA_BRANDT", "SCARAMUZZA"),
        &[],
        "model_type 'SCARAMUZZA'",
    );
    // Published files that put k2..k5 under distortion_parameters read to the same model.
    let moved = kb.replace(
        "projection_parameters:\n   k2: -0.0113\n   k3: 0.0021\n   k4: -0.0008\n   k5: 0.0001\n",
        "distortion_parameters:\n   k2: -0.0113\n   k3: 0.0021\n   k4: -0.0008\n   k5: 0.0001\n\
         projection_parameters:\n",
    );
    assert!(moved.contains("distortion_parameters"));
    env.write("moved.yaml", &moved);
    env.lut(["samples", "--from", "moved.yaml", "-o", "moved.csv"])
        .ok();
    let (worst, n) = worst_against(&read_samples(&env, "moved.csv"), expected[2].2.as_ref());
    assert!(worst < 1e-9 && n > 50, "{worst} px over {n} samples");
    // Both, differently: refused; neither: named.
    let both = moved.replace(
        "projection_parameters:\n",
        "projection_parameters:\n   k2: -0.02\n   k3: 0.0021\n   k4: -0.0008\n   k5: 0.0001\n",
    );
    file_refused(
        &env,
        "both.yaml",
        both,
        &[],
        "k2..k5 are given twice, differently",
    );
    let neither = moved.replace(
        "distortion_parameters:\n   k2: -0.0113\n",
        "distortion_parameters:\n",
    );
    file_refused(
        &env,
        "neither.yaml",
        neither,
        &[],
        "projection_parameters.k2: missing (KANNALA_BRANDT's k2..k5 go under",
    );
}

/// gyroflow's radial distortion limit and anamorphic stretch are applied as gyroflow's
/// shaders apply them (no ray with `tan(phi)` beyond the limit; the stretch multiplies the
/// matrix and divides the pixel, so no pixel moves); a digital lens with a stretch is refused
/// (tests/gyroflow.rs has the digital lenses).
#[test]
fn gyroflow_profiles_limit_and_stretch_as_gyroflow_does() {
    let env = TestEnv::new();
    let with = |field: &str| GYROFLOW.replacen('{', &format!("{{\n  {field},"), 1);
    env.write(
        "p.json",
        with(r#""digital_lens": "gopro_superview", "input_vertical_stretch": 1.1"#),
    );
    let run = env
        .lut(["samples", "--from", "p.json", "-o", "o.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "digital_lens = \"gopro_superview\" with input stretch 1 x 1.1: lut does not apply",
    );
    let kb = KannalaBrandt::new(
        Intrinsics::new(1186.5, 1184.9, 1352.0, 1014.0),
        [0.0512, 0.0123, -0.0031, 0.0007],
    )
    .unwrap();
    // The limit, at the top level or in fisheye_params: phi up to atan(1.3) = 52.43 deg.
    for (name, text) in [
        ("top.json", with(r#""radial_distortion_limit": 1.3"#)),
        (
            "inner.json",
            GYROFLOW.replace(
                r#""RMS_error": 0.51,"#,
                r#""RMS_error": 0.51, "radial_distortion_limit": 1.3,"#,
            ),
        ),
    ] {
        env.write(name, text);
        let run = env
            .lut(["samples", "--from", name, "--step", "5x10", "-o", "l.csv"])
            .ok();
        assert_contains(
            &run.stdout,
            "radial distortion limit 1.3 (phi up to 52.43 deg)",
        );
        let samples = read_samples(&env, "l.csv");
        let top = samples
            .as_slice()
            .iter()
            .map(|s| s.ray.phi_deg())
            .fold(0.0, f64::max);
        assert!((top - 1.3f64.atan().to_degrees()).abs() < 1e-6, "{top}");
        let (worst, _) = worst_against(&samples, &kb);
        assert!(worst < 1e-9, "{worst}");
        let limit = samples.phi_limit().unwrap().degrees();
        assert!(
            (limit[0] - 1.3f64.atan().to_degrees()).abs() < 1e-6,
            "{limit:?}"
        );
    }
    // An anamorphic profile: calibrated on the recorded frames, its matrix is theirs, and the
    // rays land where they land without the stretch.
    env.write(
        "p.json",
        GYROFLOW.replace(
            r#""input_horizontal_stretch": 1.0"#,
            r#""input_horizontal_stretch": 1.33, "input_vertical_stretch": 1.1"#,
        ),
    );
    let run = env
        .lut([
            "samples", "--from", "p.json", "--step", "5x10", "-o", "a.csv",
        ])
        .ok();
    assert_contains(
        &run.stdout,
        "input stretch 1.33 x 1.1 (its matrix is the recorded frame's: no pixel moves)",
    );
    let samples = read_samples(&env, "a.csv");
    assert_eq!(samples.image_size(), Some(ImageSize::new(2704, 2028)));
    let mut n = 0;
    for s in samples.as_slice() {
        let expected = kb.project(s.ray).unwrap();
        assert!((s.pixel - expected).norm() < 1e-9, "{s:?} vs {expected}");
        n += 1;
    }
    assert!(n > 300, "{n}");
    let bad = GYROFLOW.replace(
        r#""input_horizontal_stretch": 1.0"#,
        r#""input_horizontal_stretch": -2"#,
    );
    env.write("bad.json", bad);
    let run = env
        .lut(["samples", "--from", "bad.json", "-o", "o.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "input_horizontal_stretch = -2: a stretch must be positive",
    );
    // Empty values are what gyroflow writes when there is none.
    env.write(
        "p.json",
        with(r#""digital_lens": null, "radial_distortion_limit": 0, "input_vertical_stretch": 0"#),
    );
    env.lut([
        "samples", "--from", "p.json", "--step", "5x10", "-o", "o.csv",
    ])
    .ok();
}

#[test]
fn sample_angles_are_written_as_clean_decimals() {
    let env = TestEnv::new();
    env.lut([
        "samples",
        "--model",
        "equidistant",
        "--focal",
        "300",
        "--size",
        "800x600",
        "--step",
        "7.5x10",
        "-o",
        "s.csv",
    ])
    .ok();
    let text = std::fs::read_to_string(env.path("s.csv")).unwrap();
    let mut grid = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let angles: Vec<f64> = line
            .split(',')
            .take(2)
            .map(|a| a.parse().unwrap())
            .collect();
        let on_grid = (angles[0] / 7.5).fract() == 0.0 && (angles[1] / 10.0).fract() == 0.0;
        for a in line.split(',').take(2) {
            // The grid's angles as written by hand; the frame's edge to 12 decimals at most.
            let decimals = a.split_once('.').map_or(0, |(_, d)| d.len());
            let clean = if on_grid {
                a.len() <= 5
            } else {
                decimals <= 12
            };
            assert!(clean, "{line}: the angle {a} is not a clean decimal");
        }
        grid += usize::from(on_grid);
    }
    assert!(grid > 100, "{grid} grid rays");
}

/// A strongly distorted pinhole calibration: its exact samples' leave-one-out errors grow
/// towards the fold, and screening them as measurements threw 72 of them away. `lut samples`
/// marks them `# exact`, and the table keeps and passes through every one; and screened as
/// measurements they are no longer taken for slips (their neighbours are not better predicted
/// without them).
#[test]
fn exact_model_samples_are_never_screened_as_outliers() {
    let env = TestEnv::new();
    env.lut([
        "samples",
        "--model",
        "opencv",
        "--focal",
        "400",
        "--centre",
        "640,360",
        "--k",
        "-0.3,0.08,0,0,0,0",
        "--size",
        "1280x720",
        "--step",
        "2x5",
        "-o",
        "exact.csv",
    ])
    .ok();
    let text = std::fs::read_to_string(env.path("exact.csv")).unwrap();
    assert_contains(&text, "\n# exact: a lens model's projections");
    // Read as measurements (the comment removed, and the ring of exact samples just beyond the
    // frame, which measurements cannot have), the screening flags none.
    let on_frame = |line: &str| {
        let fields: Vec<f64> = line.split(',').filter_map(|f| f.parse().ok()).collect();
        fields.len() != 4
            || ((-0.5..=1279.5).contains(&fields[2]) && (-0.5..=719.5).contains(&fields[3]))
    };
    env.write(
        "measured.csv",
        text.lines()
            .filter(|l| !l.starts_with("# exact") && on_frame(l))
            .collect::<Vec<_>>()
            .join("\n"),
    );
    let run = env.lut(["build", "measured.csv", "-o", "m.lut"]).ok();
    assert_contains(&run.stdout, "outliers: 0 ");
    let run = env.lut(["build", "exact.csv", "-o", "e.lut"]).ok();
    assert_contains(
        &run.stdout,
        "outliers: not screened: the samples are a lens model's exact",
    );
    let run = env.lut(["check", "exact.csv"]).ok();
    assert_contains(&run.stdout, "outliers: not screened");
    // Every sample is in both tables, so they follow each. (On this lens the stored grid is up to
    // 0.09 px from the samples inside and 0.6 px on the last ring, near the fold: the grid's
    // 0.01 px contract does not hold here, see the stop's note.) The samples on the frame's
    // border are left out: a table a fraction of a pixel off there puts them just off the frame.
    let samples = read_samples(&env, "exact.csv");
    assert!(samples.is_exact());
    let inside: Vec<_> = samples
        .as_slice()
        .iter()
        .filter(|s| {
            s.pixel.x >= 0.5 && s.pixel.y >= 0.5 && s.pixel.x <= 1278.5 && s.pixel.y <= 718.5
        })
        .copied()
        .collect();
    let rays: String = inside
        .iter()
        .map(|s| format!("{},{}\n", s.ray.phi_deg(), s.ray.theta_deg()))
        .collect();
    env.write("rays.csv", format!("phi_deg,theta_deg\n{rays}"));
    let worst = |table: &str| {
        let run = env.lut(["lookup", table, "rays.csv"]).ok();
        run.stdout
            .lines()
            .skip(1)
            .zip(&inside)
            .map(|(line, s)| {
                // A ray the table no longer covers has no pixel: infinitely far.
                let xy: Vec<f64> = line
                    .split(',')
                    .skip(2)
                    .map(|v| v.parse().unwrap_or(f64::INFINITY))
                    .collect();
                (xy[0] - s.pixel.x).hypot(xy[1] - s.pixel.y)
            })
            .fold(0f64, f64::max)
    };
    let (exact, screened) = (worst("e.lut"), worst("m.lut"));
    assert!(
        exact < 1.0 && screened < 1.0,
        "{exact} px, screened {screened} px"
    );
}

/// Without `--step`, `lut samples` refines its samples until the table they make is the model
/// within 0.01 px RMS and 0.05 px max over the whole frame, and says so; a coarse `--step`
/// says what it gives instead. A model that folds back gives its limit by azimuth, which the
/// table keeps.
#[test]
fn samples_reproduce_the_model_to_the_frames_edge_and_stop_at_its_fold() {
    let env = TestEnv::new();
    let barrel = [
        "samples",
        "--model",
        "opencv",
        "--focal",
        "700",
        "--centre",
        "640,360",
        "--k",
        "-0.3,0.1",
        "--p",
        "0.001,-0.0005",
        "--size",
        "1280x720",
    ];
    let figures = |stdout: &str| -> (f64, f64) {
        let line = stdout
            .lines()
            .find(|l| l.starts_with("the table they make is the model within "))
            .unwrap_or_else(|| panic!("{stdout}"));
        let numbers: Vec<f64> = line.split(' ').filter_map(|w| w.parse().ok()).collect();
        (numbers[0], numbers[1])
    };
    let run = env
        .lut(barrel.iter().copied().chain(["-o", "fine.csv"]))
        .ok();
    let (rms, max) = figures(&run.stdout);
    assert!(rms <= 0.01 && max <= 0.05, "{}", run.stdout);
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    let run = env
        .lut(
            barrel
                .iter()
                .copied()
                .chain(["--step", "5x10", "-o", "coarse.csv"]),
        )
        .ok();
    let (rms, max) = figures(&run.stdout);
    assert!(rms > 0.02 && max > 0.2, "{}", run.stdout);
    assert_contains(
        &run.stdout,
        "warning: that is short of 0.01 px RMS and 0.05 px max",
    );
    let (fine, coarse) = (
        read_samples(&env, "fine.csv"),
        read_samples(&env, "coarse.csv"),
    );
    // The fine samples are those the table needs, where it needs them: more than the coarse
    // grid, not a fixed multiple of it.
    assert!(fine.len() > coarse.len(), "{} {}", fine.len(), coarse.len());

    // Folds between about 58 and 62 degrees, depending on the azimuth.
    env.lut([
        "samples",
        "--model",
        "opencv",
        "--focal",
        "300",
        "--centre",
        "999.5,999.5",
        "--k",
        "-0.12",
        "--p",
        "0.01,-0.02",
        "--size",
        "2000x2000",
        "--step",
        "5x10",
        "-o",
        "fold.csv",
    ])
    .ok();
    let text = std::fs::read_to_string(env.path("fold.csv")).unwrap();
    let limit = text
        .lines()
        .find_map(|l| l.strip_prefix("# phi limit: "))
        .expect("a phi limit line");
    assert_eq!(limit.split(' ').count(), 360);
    let run = env.lut(["build", "fold.csv", "-o", "fold.lut"]).ok();
    assert_contains(&run.stdout, "(where the lens folds: from 5");
    // Beyond the fold at theta = 0 (about 59.4 degrees there) the table gives no pixel.
    let fold_0 = lut_core::models::unfolded_phi_rad(
        &OpenCvPinhole::new(
            Intrinsics::new(300.0, 300.0, 999.5, 999.5),
            [-0.12, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.01, -0.02],
            [0.0; 4],
        )
        .unwrap(),
        0.0,
        std::f64::consts::FRAC_PI_2,
    )
    .to_degrees();
    env.write(
        "rays.csv",
        format!(
            "phi_deg,theta_deg\n{},0\n{},0\n",
            fold_0 - 0.05,
            fold_0 + 0.05
        ),
    );
    let run = env.lut(["lookup", "fold.lut", "rays.csv"]).ok();
    let rows: Vec<&str> = run.stdout.lines().skip(1).collect();
    assert!(
        rows[0]
            .split(',')
            .nth(2)
            .is_some_and(|x| x.parse::<f64>().is_ok()),
        "{rows:?}"
    );
    assert!(
        rows[1]
            .split(',')
            .nth(2)
            .is_none_or(|x| x.parse::<f64>().is_err()),
        "{rows:?}"
    );
}

/// Published calibrations shipped in `assets/calibrations/` (see the NOTICE there): every
/// sample `lut samples` writes is where the model's published formula, written out here
/// independently, puts its ray (the frame's edge included), and the table built from them is
/// the model within 0.01 px RMS and 0.05 px at most over the whole frame.
#[test]
fn published_calibrations_convert_exactly_to_the_frames_edge() {
    let env = TestEnv::new();
    let dir = repo_root().join("assets/calibrations/basalt");
    for (file, kind) in [
        ("tumvi_512_ds_calib.json", "ds"),
        ("euroc_eucm_calib.json", "eucm"),
        ("t265_kb4_calib.json", "kb4"),
    ] {
        let path = dir.join(file);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let p = &json["value0"]["intrinsics"][0]["intrinsics"];
        let q = |k: &str| p[k].as_f64().unwrap();
        let (fx, fy, cx, cy) = (q("fx"), q("fy"), q("cx"), q("cy"));
        // The published projections of a direction (x right, y down, z ahead).
        let project = |x: f64, y: f64, z: f64| -> (f64, f64) {
            let (mx, my) = match kind {
                "ds" => {
                    let (xi, alpha) = (q("xi"), q("alpha"));
                    let d1 = (x * x + y * y + z * z).sqrt();
                    let zs = xi * d1 + z;
                    let d2 = (x * x + y * y + zs * zs).sqrt();
                    let den = alpha * d2 + (1.0 - alpha) * zs;
                    (x / den, y / den)
                }
                "eucm" => {
                    let (alpha, beta) = (q("alpha"), q("beta"));
                    let d = (beta * (x * x + y * y) + z * z).sqrt();
                    let den = alpha * d + (1.0 - alpha) * z;
                    (x / den, y / den)
                }
                _ => {
                    let r = x.hypot(y);
                    let t = r.atan2(z);
                    let t2 = t * t;
                    let td =
                        t * (1.0 + t2 * (q("k1") + t2 * (q("k2") + t2 * (q("k3") + t2 * q("k4")))));
                    if r == 0.0 {
                        (0.0, 0.0)
                    } else {
                        (td * x / r, td * y / r)
                    }
                }
            };
            (fx * mx + cx, fy * my + cy)
        };
        let out = format!("{kind}.csv");
        let run = env
            .lut(["samples", "--from", path.to_str().unwrap(), "-o", &out])
            .ok();
        assert!(!run.stdout.contains("warning"), "{file}: {}", run.stdout);
        assert!(
            !run.stdout.contains("not covered"),
            "{file}: {}",
            run.stdout
        );
        let samples = read_samples(&env, &out);
        let res = &json["value0"]["resolution"][0];
        let size = (
            res[0].as_u64().unwrap() as u32,
            res[1].as_u64().unwrap() as u32,
        );
        assert_eq!(samples.image_size(), Some(ImageSize::new(size.0, size.1)));
        let (mut worst, mut on_edge) = (0f64, 0);
        for s in samples.as_slice() {
            let d = s.ray.direction();
            let (u, v) = project(d.x, d.y, d.z);
            worst = worst.max((u - s.pixel.x).hypot(v - s.pixel.y));
            let border = |a: f64, b: f64| (a - b).abs() < 1e-3;
            on_edge += usize::from(
                border(s.pixel.x, -0.5)
                    || border(s.pixel.y, -0.5)
                    || border(s.pixel.x, f64::from(size.0) - 0.5)
                    || border(s.pixel.y, f64::from(size.1) - 0.5),
            );
        }
        eprintln!(
            "{file}: {} samples, {on_edge} on the frame's border, within {worst:.1e} px of the formula; {}",
            samples.len(),
            run.stdout.lines().nth(1).unwrap_or_default()
        );
        assert!(worst < 1e-9, "{file}: {worst} px");
        assert!(
            on_edge > 100,
            "{file}: {on_edge} samples on the frame's border"
        );
    }
}

/// A published OpenCV calibration whose image folds back inside its frame: the example output of
/// OpenCV's own calibration tutorial (`assets/calibrations/opencv`, see the NOTICE there), a
/// 640x480 pinhole with k1 = -0.418, k2 = 0.507, k3 = -0.578 that folds at about 40 degrees
/// from the axis, 416 px from the centre, just past the frame's corners (400 px): the rays past
/// the fold come back into the frame, where a table must not give them the pixels of others. `lut samples --from` meets the stored table's
/// contract (no warning); the `.lut` that `lut build` writes from its samples loads in
/// `lut lookup`, where the rays before the fold land where the published formula (written out
/// here) puts them, within 0.05 px, and the rays past it have no pixel.
#[test]
#[expect(
    clippy::excessive_precision,
    reason = "the coefficients as the file writes them"
)]
fn a_published_opencv_calibration_that_folds_inside_its_frame() {
    let env = TestEnv::new();
    let path = repo_root().join("assets/calibrations/opencv/out_camera_data.yml");
    let run = env
        .lut(["samples", "--from", path.to_str().unwrap(), "-o", "cv.csv"])
        .ok();
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    env.lut(["build", "cv.csv", "-o", "cv.lut"]).ok();
    let (f, cx, cy) = (657.46697810243404, 319.5, 239.5);
    let [k1, k2, k3] = [
        -4.1802327018241026e-01,
        5.0715243805833121e-01,
        -5.7843596847939704e-01,
    ];
    let distorted = |r: f64| {
        let r2 = r * r;
        r * (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)))
    };
    // The fold: where the distorted radius stops growing with the undistorted one.
    let (mut lo, mut hi) = (0.5, 3.0);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if distorted(mid + 1e-7) > distorted(mid - 1e-7) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let fold_deg = lo.atan().to_degrees();
    assert!((fold_deg - 39.8).abs() < 0.1, "the fold at {fold_deg} deg");
    let mut rays = String::from("phi_deg,theta_deg\n");
    let mut expected = Vec::new();
    for i in 0..200 {
        for j in 0..96 {
            let (phi, theta) = (0.35 * f64::from(i) + 0.11, 3.75 * f64::from(j) + 0.4);
            let r = phi.to_radians().tan();
            let (c, s) = (theta.to_radians().cos(), theta.to_radians().sin());
            let rd = distorted(r);
            let pixel = (cx + f * rd * c, cy - f * rd * s);
            let inside = |m: f64| {
                pixel.0 >= -0.5 + m
                    && pixel.1 >= -0.5 + m
                    && pixel.0 <= 639.5 - m
                    && pixel.1 <= 479.5 - m
            };
            // A hair either side of the fold or the frame's edge, either answer is right.
            if (phi - fold_deg).abs() < 0.01 || phi >= 90.0 || (inside(-0.1) && !inside(0.1)) {
                continue;
            }
            let on_frame = inside(0.0);
            rays.push_str(&format!("{phi},{theta}\n"));
            expected.push((phi < fold_deg && on_frame).then_some(pixel));
        }
    }
    env.write("rays.csv", rays);
    let run = env.lut(["lookup", "cv.lut", "rays.csv"]).ok();
    let rows: Vec<&str> = run.stdout.lines().skip(1).collect();
    assert_eq!(rows.len(), expected.len());
    let (mut compared, mut worst, mut invented) = (0, 0f64, 0);
    for (row, want) in rows.iter().zip(&expected) {
        let fields: Vec<&str> = row.split(',').collect();
        let got = fields[2]
            .parse::<f64>()
            .ok()
            .zip(fields[3].parse::<f64>().ok());
        match (want, got) {
            (Some(w), Some(g)) => {
                compared += 1;
                worst = worst.max((g.0 - w.0).hypot(g.1 - w.1));
            }
            (Some(w), None) => panic!("{row}: no pixel where the model puts {w:?}"),
            (None, Some(_)) => {
                let phi: f64 = fields[0].parse().unwrap();
                invented += usize::from(phi > fold_deg);
            }
            (None, None) => {}
        }
    }
    assert!(compared > 5000, "{compared} rays compared");
    assert!(worst <= 0.05, "{worst} px from the published formula");
    assert_eq!(invented, 0, "rays past the fold given a pixel");
}
