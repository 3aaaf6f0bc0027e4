//! `lut check --control`: the report's appendix 3 reproduced from the shipped control points.

use crate::util::{TestEnv, assert_contains};

/// The report's program: W = 190, FOV = 142 on a 400x400 canvas whose pixels it counted from 1,
/// with the centre at pixel 201.
const REPORT_VIEW: [&str; 10] = [
    "--fov", "142", "--radius", "190", "--size", "400x400", "--origin", "1", "--centre", "201,201",
];

#[test]
fn control_points_reproduce_the_reports_errors() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-control-points.csv", "control.csv");
    let mut args = vec!["check", "--control", "control.csv"];
    args.extend(REPORT_VIEW);
    let text = env.lut(&args).ok().stdout;
    assert_contains(
        &text,
        "line 8: phi 65 deg, theta 70 deg: measured (249, 70), ideal (248.98, 69.16): 0.84 px \
         (the file says 0.84 px)",
    );
    assert_contains(
        &text,
        "error against the ideal positions: 0.51-1.10 px, mean 0.821 px",
    );
    assert_contains(
        &text,
        "the file's x_ideal, y_ideal agree with the computed ideal positions within 0.06 px",
    );

    args.push("--json");
    let json: serde_json::Value = serde_json::from_str(&env.lut(&args).ok().stdout).unwrap();
    let points = json["points"].as_array().unwrap();
    assert_eq!(points.len(), 5);
    for p in points {
        let (ours, stated) = (
            p["error_px"].as_f64().unwrap(),
            p["stated_error_px"].as_f64().unwrap(),
        );
        assert!(
            (ours - stated).abs() < 0.005,
            "line {}: {ours} vs {stated}",
            p["line"]
        );
    }
    let mean = json["summary"]["mean_px"].as_f64().unwrap();
    assert!((mean - 0.82).abs() < 0.005, "{mean}");
    assert_eq!(
        json["summary"]["min_px"].as_f64().unwrap().to_string()[..4],
        *"0.50"
    );
    assert!((json["view"]["focal_px"].as_f64().unwrap() - 65.42).abs() < 0.01);
    assert_eq!(json["view"]["centre"], serde_json::json!([201.0, 201.0]));
}

#[test]
fn control_points_in_the_wrong_frame_are_noticed() {
    // The view's own centre, 199.5 counted from 0, is half a pixel from the report's: the file's
    // ideal positions no longer agree, and the tool says so.
    let env = TestEnv::new();
    env.copy_asset("fc-e8-control-points.csv", "control.csv");
    let text = env
        .lut([
            "check",
            "--control",
            "control.csv",
            "--fov",
            "142",
            "--radius",
            "190",
        ])
        .ok()
        .stdout;
    assert_contains(
        &text,
        "optical centre (189.5, 189.5), pixels counted from 0",
    );
    assert_contains(
        &text,
        "note: the file's x_ideal, y_ideal differ from the computed ideal",
    );
}

#[test]
fn bad_control_files_and_flags_get_clear_messages() {
    let env = TestEnv::new();
    let view = ["--fov", "142", "--radius", "190"];
    let run = |file: &str, contents: &str| {
        env.write(file, contents);
        let mut args = vec!["check", "--control", file];
        args.extend(view);
        env.lut(&args).failed().stderr
    };
    assert_eq!(
        run("a.csv", "# points\nphi_deg,theta_deg,x_measured,y\n").trim(),
        "error: a.csv: line 2: the header 'phi_deg,theta_deg,x_measured,y' has no column \
         'y_measured' (a control-point file needs phi_deg,theta_deg,x_measured,y_measured)"
    );
    assert_eq!(
        run(
            "b.csv",
            "phi_deg,theta_deg,x_measured,y_measured\n10,20,3,4\n10,20,abc,4\n"
        )
        .trim(),
        "error: b.csv: line 3: x_measured = 'abc' is not a number"
    );
    assert_eq!(
        run(
            "c.csv",
            "phi_deg,theta_deg,x_measured,y_measured\n10,400,3,4\n"
        )
        .trim(),
        "error: c.csv: line 2: theta_deg = 400 is outside [0, 360]"
    );
    assert_contains(
        &env.lut([
            "check",
            "--control",
            "none.csv",
            "--fov",
            "90",
            "--radius",
            "100",
        ])
        .failed()
        .stderr,
        "error: cannot read none.csv: ",
    );
    env.copy_asset("fc-e8-control-points.csv", "control.csv");
    let flags = |extra: &[&str]| {
        let mut args = vec!["check", "--control", "control.csv"];
        args.extend(extra);
        env.lut(&args)
    };
    assert_contains(
        &flags(&["--fov", "190", "--radius", "100"]).failed().stderr,
        "error: --fov 190: field of view 190 deg is outside (0, 180)",
    );
    assert_contains(
        &flags(&["--fov", "90", "--radius", "100", "--centre", "201"])
            .failed()
            .stderr,
        "error: --centre 201: expected X,Y in pixels",
    );
    assert_contains(
        &flags(&["--fov", "90", "--radius", "100", "--size", "0x3"])
            .failed()
            .stderr,
        "error: --size 0x3: expected WIDTHxHEIGHT",
    );
    // clap refuses these (exit status 2) and names the flag.
    let run = flags(&["--fov", "90"]);
    assert_eq!(run.status.code(), Some(2));
    assert_contains(&run.stderr, "--radius <PX>");
    let run = flags(&["--fov", "90", "--radius", "100", "--origin", "2"]);
    assert_eq!(run.status.code(), Some(2));
    assert_contains(&run.stderr, "--origin");
    let run = env.lut([
        "check",
        "x.csv",
        "--control",
        "control.csv",
        "--fov",
        "90",
        "--radius",
        "9",
    ]);
    assert_eq!(run.status.code(), Some(2));
}
