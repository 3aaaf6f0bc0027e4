//! The `lut` binary end to end, on temporary folders.

use crate::util::*;

#[test]
fn build_reports_outliers_and_writes_a_table() {
    let env = TestEnv::new();
    let samples = env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    let run = env.lut(["build", "fc-e8.csv", "-o", "fc-e8.lut"]).ok();
    assert_contains(&run.stdout, "samples: 217 distinct rays");
    assert_contains(&run.stdout, "outliers: 3 ");
    for line in [
        "line 105: phi 30 deg, theta 300 deg",
        "line 142: phi 50 deg, theta 105 deg",
        "line 237: phi 90 deg, theta 30 deg",
    ] {
        assert_contains(&run.stdout, line);
    }
    assert_contains(
        &run.stdout,
        "leave-one-out error of the 214 samples that are not outliers",
    );
    // The coarse grid refined where the interpolant bends: a table of a few hundred KB.
    assert_contains(&run.stdout, "stored: a 64 x 64 grid, refined by ");
    let bytes = std::fs::read(env.path("fc-e8.lut")).unwrap();
    assert!(bytes.starts_with(lut_core::MAGIC));
    assert!(bytes.len() <= 500_000, "{} bytes", bytes.len());
    assert_eq!(
        std::fs::read(samples).unwrap(),
        std::fs::read(asset("fc-e8-samples.csv")).unwrap()
    );
    // The hand-read samples' noise is estimated and smoothed.
    assert_contains(
        &run.stdout,
        "smoothing: weight 3.16, chosen by leave-one-out; estimated noise 0.303 px per coordinate",
    );
    // Nothing but the input and the table in the folder.
    assert_eq!(env.list("."), ["fc-e8.csv", "fc-e8.lut"]);
}

#[test]
fn lookup_prints_pixels_and_leaves_uncovered_rays_empty() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    // Unsmoothed, so that the table passes through the samples.
    env.lut(["build", "fc-e8.csv", "-o", "t.lut", "--smoothing", "0"])
        .ok();
    env.write("rays.csv", "phi_deg,theta_deg\n0,0\n20,0\n120,45\n");
    for table in ["t.lut", "fc-e8.csv"] {
        let run = if table.ends_with(".csv") {
            env.lut(["lookup", table, "rays.csv", "--smoothing", "0"])
        } else {
            env.lut(["lookup", table, "rays.csv"])
        }
        .ok();
        if table.ends_with(".csv") {
            assert_contains(
                &run.stderr,
                "fc-e8.csv: 3 outlier(s) left out of the table (line 105, line 142, line 237)",
            );
            // Not smoothed (--smoothing 0), so nothing is said about it.
            assert!(!run.stderr.contains("smoothing"), "{}", run.stderr);
        }
        let lines: Vec<&str> = run.stdout.lines().collect();
        assert_eq!(lines[0], "phi_deg,theta_deg,x,y");
        // The table passes within 0.01 px of every kept sample: the axis is at (199, 200).
        let axis: Vec<f64> = lines[1].split(',').map(|f| f.parse().unwrap()).collect();
        assert!(
            (axis[2] - 199.0).abs() < 0.01 && (axis[3] - 200.0).abs() < 0.01,
            "{}",
            lines[1]
        );
        let fields: Vec<f64> = lines[2].split(',').map(|f| f.parse().unwrap()).collect();
        assert!(
            (fields[2] - 243.0).abs() < 0.01 && (fields[3] - 200.0).abs() < 0.01,
            "{}",
            lines[2]
        );
        assert_eq!(lines[3], "120,45,,");
    }
    let run = env.write("bad.csv", "phi_deg,theta_deg\n10,abc\n");
    let run = env.lut(["lookup", "t.lut", run.to_str().unwrap()]).failed();
    assert_contains(
        &run.stderr,
        "bad.csv: line 2: theta_deg = 'abc' is not a number",
    );
}

#[test]
fn undistort_corrects_the_demo_photo() {
    let env = TestEnv::new();
    let photo = env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    let before = std::fs::read(&photo).unwrap();
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    let run = env
        .lut([
            "undistort",
            "samyang.csv",
            "street.jpg",
            "-o",
            "out",
            "--fov",
            "120",
            "--radius",
            "150",
            "--size",
            "400x300",
        ])
        .ok();
    assert_contains(&run.stderr, "corrected 1 of 1 photo(s), in ");
    let out = image::open(env.path("out/street.png")).unwrap();
    assert_eq!((out.width(), out.height()), (400, 300));
    assert_eq!(std::fs::read(&photo).unwrap(), before);
    assert_eq!(env.list("out"), ["street.png"]);
    // The centre of the view is the centre of the photo's lens axis: not the fill colour.
    let rgb = out.to_rgb8();
    assert_ne!(rgb.get_pixel(200, 150).0, [0, 0, 0]);
}

#[test]
fn undistort_keeps_going_past_bad_files_and_fails_at_the_end() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/street.jpg", "a.jpg");
    env.write("broken.jpg", b"\xff\xd8\xff\xe0 this is not really a JPEG");
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    let args = [
        "undistort",
        "samyang.csv",
        "broken.jpg",
        "missing.png",
        "a.jpg",
        "-o",
        "out",
        "--fov",
        "100",
        "--radius",
        "60",
    ];
    let run = env.lut(args).failed();
    assert_contains(&run.stderr, "corrected 1 of 3 photo(s), 2 failed, in ");
    assert_contains(&run.stderr, "  failed: broken.jpg: cannot decode the image");
    assert_contains(&run.stderr, "  failed: missing.png: cannot open");
    assert_eq!(env.list("out"), ["a.png"]);
}

#[test]
fn undistort_never_overwrites_an_input() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    let photo = image::open(asset("samyang-12mm/street.jpg")).unwrap();
    photo.save(env.path("street.png")).unwrap();
    let before = std::fs::read(env.path("street.png")).unwrap();
    let run = env
        .lut([
            "undistort",
            "samyang.csv",
            "street.png",
            "-o",
            ".",
            "--fov",
            "100",
            "--radius",
            "60",
        ])
        .failed();
    assert_contains(&run.stderr, "would replace an input");
    assert_eq!(std::fs::read(env.path("street.png")).unwrap(), before);
    // Two inputs with one base name would share an output: both are refused, whatever their
    // order, even with --overwrite, so neither replaces the other's.
    std::fs::create_dir(env.path("b")).unwrap();
    env.copy_asset("samyang-12mm/street.jpg", "b/street.jpg");
    env.write("out/street.png", "an earlier output");
    for inputs in [
        ["street.png", "b/street.jpg"],
        ["b/street.jpg", "street.png"],
    ] {
        let run = env
            .lut(
                ["undistort", "samyang.csv"]
                    .into_iter()
                    .chain(inputs)
                    .chain(["-o", "out", "--overwrite", "--fov", "100", "--radius", "60"]),
            )
            .failed();
        assert_contains(&run.stderr, "corrected 0 of 2 photo(s), 2 failed");
        assert_contains(
            &run.stderr,
            "failed: street.png: out/street.png would also be the output of b/street.jpg",
        );
        assert_contains(
            &run.stderr,
            "failed: b/street.jpg: out/street.png would also be the output of street.png",
        );
        assert_eq!(
            std::fs::read_to_string(env.path("out/street.png")).unwrap(),
            "an earlier output"
        );
    }
}

#[test]
fn undistort_options_are_validated_with_the_flag_named() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "s.csv");
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    let base = ["undistort", "s.csv", "street.jpg", "-o", "out"];
    let cases: [(&[&str], &str); 5] = [
        (
            &["--fov", "190", "--radius", "100"],
            "--fov 190: field of view 190 deg is outside (0, 180)",
        ),
        (
            &["--fov", "90", "--radius", "-3"],
            "--radius -3: radius W = -3 px must be positive",
        ),
        (
            &["--fov", "90", "--radius", "100", "--size", "10by10"],
            "--size 10by10: expected WIDTHxHEIGHT",
        ),
        (
            &["--fov", "90", "--radius", "100", "--fill", "300,0,0"],
            "--fill 300,0,0: expected GRAY, R,G,B or R,G,B,A",
        ),
        (
            &["--fov", "90", "--radius", "100", "--max-phi", "200"],
            "--max-phi 200: max phi 200 deg is outside (0, 180)",
        ),
    ];
    for (extra, message) in cases {
        let run = env.lut(base.iter().chain(extra)).failed();
        assert!(run.stderr.contains(message), "{extra:?}: {}", run.stderr);
    }
    // clap refuses unknown option values with its usage error (exit status 2).
    let run = env.lut(
        base.iter()
            .chain(&["--fov", "90", "--radius", "100", "--interp", "cubic"]),
    );
    assert_eq!(run.status.code(), Some(2));
    assert_contains(&run.stderr, "cubic");
}

#[test]
fn undistort_keeps_16_bit_and_writes_the_chosen_format() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "s.csv");
    let photo = image::open(asset("samyang-12mm/street.jpg")).unwrap();
    image::DynamicImage::ImageRgb16(photo.to_rgb16())
        .save(env.path("deep.png"))
        .unwrap();
    photo.to_luma8().save(env.path("gray.png")).unwrap();
    let common = [
        "--fov", "100", "--radius", "50", "-o", "out", "--interp", "bicubic", "--mask", "circle",
        "--fill", "255,0,0",
    ];
    env.lut(
        ["undistort", "s.csv", "deep.png", "gray.png"]
            .iter()
            .chain(&common),
    )
    .ok();
    let deep = image::open(env.path("out/deep.png")).unwrap();
    assert_eq!(deep.color(), image::ColorType::Rgb16);
    // Outside the circle: the fill colour, widened to 16 bits.
    assert_eq!(deep.to_rgb16().get_pixel(0, 0).0, [65535, 0, 0]);
    assert_eq!(
        image::open(env.path("out/gray.png")).unwrap().color(),
        image::ColorType::L8
    );
    env.lut(
        ["undistort", "s.csv", "deep.png", "--format", "jpeg"]
            .iter()
            .chain(&common),
    )
    .ok();
    let jpeg = image::open(env.path("out/deep.jpg")).unwrap();
    assert_eq!(jpeg.color(), image::ColorType::Rgb8);
    assert_eq!(env.list("out"), ["deep.jpg", "deep.png", "gray.png"]);
}

#[test]
fn check_json_lists_every_sample() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    let run = env.lut(["check", "fc-e8.csv", "--json"]).ok();
    let json: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let samples = json["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 217);
    let outliers: Vec<_> = samples.iter().filter(|s| s["outlier"] == true).collect();
    assert_eq!(outliers.len(), 3);
    assert_eq!(outliers[0]["phi_deg"], 30.0);
    assert_eq!(outliers[0]["theta_deg"], 300.0);
    assert!(outliers[0]["loo_error_px"].as_f64().unwrap() > 8.0);
    let mean = json["summary"]["mean_px"].as_f64().unwrap();
    let baseline = json["baseline"]["summary"]["mean_px"].as_f64().unwrap();
    assert!(mean <= 0.5 && mean < baseline, "{mean} vs {baseline}");
    assert_eq!(json["summary"]["outliers"], 3);
    let text = env.lut(["check", "fc-e8.csv"]).ok().stdout;
    assert_contains(
        &text,
        "largest leave-one-out errors of the samples that are not outliers",
    );
}

#[test]
fn bad_inputs_get_one_clear_message() {
    let env = TestEnv::new();
    env.write("bad.csv", "phi_deg,theta_deg,x,y\n0,0,1,1\n10,abc,2,2\n");
    let run = env.lut(["build", "bad.csv", "-o", "t.lut"]).failed();
    assert_eq!(
        run.stderr.trim(),
        "error: bad.csv: line 3: theta_deg = 'abc' is not a number"
    );
    assert!(!env.path("t.lut").exists());
    // An image no photo may be: refused where it is declared.
    env.write(
        "huge.csv",
        "# image: 99999999x99999999\nphi_deg,theta_deg,x,y\n0,0,1,1\n10,0,2,1\n10,90,1,0\n",
    );
    let run = env.lut(["build", "huge.csv", "-o", "t.lut"]).failed();
    assert_contains(
        &run.stderr,
        "huge.csv: line 1: image size 99999999x99999999 is 9999999800 megapixels",
    );
    assert!(!env.path("t.lut").exists());
    let run = env.lut(["build", "nope.csv", "-o", "t.lut"]).failed();
    assert!(
        run.stderr.starts_with("error: cannot read nope.csv: "),
        "{}",
        run.stderr
    );
    // A damaged table.
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    env.lut(["build", "fc-e8.csv", "-o", "t.lut"]).ok();
    let mut bytes = std::fs::read(env.path("t.lut")).unwrap();
    bytes[200] ^= 1;
    env.write("damaged.lut", &bytes);
    env.write("rays.csv", "phi_deg,theta_deg\n10,10\n");
    let run = env.lut(["lookup", "damaged.lut", "rays.csv"]).failed();
    assert_contains(
        &run.stderr,
        "damaged.lut: not a valid .lut table: damaged: checksum",
    );
    env.write("short.lut", &bytes[..40]);
    let run = env.lut(["lookup", "short.lut", "rays.csv"]).failed();
    assert_contains(&run.stderr, "short.lut: not a valid .lut table: truncated");
    // Options for building a table are refused for a built one, not ignored.
    let run = env
        .lut(["lookup", "t.lut", "rays.csv", "--max-phi", "91.5"])
        .failed();
    assert_contains(&run.stderr, "t.lut is a built table: rebuild it");
    let run = env.lut(["lookup", "rays.csv", "rays.csv"]).failed();
    assert_contains(
        &run.stderr,
        "rays.csv: line 1: expected the header 'phi_deg,theta_deg,x,y'",
    );
}

#[test]
fn report_grid_export_and_import() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    env.lut(["export-grid", "fc-e8.csv", "-o", "grid"]).ok();
    assert_eq!(env.list("grid"), ["datax.txt", "datay.txt"]);
    assert_eq!(
        std::fs::metadata(env.path("grid/datax.txt")).unwrap().len(),
        91 * 361 * 8
    );
    env.lut([
        "import-grid",
        "grid/datax.txt",
        "grid/datay.txt",
        "--image",
        "400x400",
        "-o",
        "grid.lut",
    ])
    .ok();
    env.write("rays.csv", "phi_deg,theta_deg\n45.5,100.5\n");
    let direct = env.lut(["lookup", "fc-e8.csv", "rays.csv"]).ok().stdout;
    let via_grid = env.lut(["lookup", "grid.lut", "rays.csv"]).ok().stdout;
    let xy = |s: &str| -> Vec<f64> {
        s.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .skip(2)
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let (a, b) = (xy(&direct), xy(&via_grid));
    assert!(
        (a[0] - b[0]).abs() < 0.05 && (a[1] - b[1]).abs() < 0.05,
        "{a:?} vs {b:?}"
    );
}

#[test]
fn no_command_overwrites_its_input() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "s.csv");
    let before = std::fs::read(env.path("s.csv")).unwrap();
    let run = env.lut(["build", "s.csv", "-o", "s.csv"]).failed();
    assert_contains(
        &run.stderr,
        "the output s.csv would replace the input s.csv",
    );
    assert_eq!(std::fs::read(env.path("s.csv")).unwrap(), before);
    env.lut(["export-grid", "s.csv", "-o", "grid"]).ok();
    let datax = std::fs::read(env.path("grid/datax.txt")).unwrap();
    let run = env
        .lut([
            "import-grid",
            "grid/datax.txt",
            "grid/datay.txt",
            "-o",
            "grid/datax.txt",
        ])
        .failed();
    assert_contains(&run.stderr, "would replace the input grid/datax.txt");
    assert_eq!(std::fs::read(env.path("grid/datax.txt")).unwrap(), datax);
    // Outputs in missing folders or on folders are refused before any work, without
    // temporary names in the message.
    let run = env.lut(["build", "s.csv", "-o", "nowhere/t.lut"]).failed();
    assert_eq!(
        run.stderr.trim(),
        "error: cannot write nowhere/t.lut: the folder nowhere does not exist"
    );
    let run = env.lut(["build", "s.csv", "-o", "grid"]).failed();
    assert_eq!(
        run.stderr.trim(),
        "error: cannot write grid: it is a folder"
    );
}

#[test]
fn undistort_reads_pipes_and_writes_gray_alpha_tiff() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "s.csv");
    let photo = image::open(asset("samyang-12mm/street.jpg")).unwrap();
    image::DynamicImage::ImageLumaA8(photo.to_luma_alpha8())
        .save(env.path("la.png"))
        .unwrap();
    let args = [
        "undistort",
        "s.csv",
        "la.png",
        "-o",
        "out",
        "--fov",
        "90",
        "--radius",
        "40",
        "--format",
        "tiff",
    ];
    env.lut(args).ok();
    let tiff = image::open(env.path("out/la.tiff")).unwrap();
    assert_eq!(tiff.color(), image::ColorType::Rgba8);
    // A photo from a pipe.
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_lut"))
        .args([
            "undistort",
            "s.csv",
            "/dev/stdin",
            "-o",
            "piped",
            "--fov",
            "90",
            "--radius",
            "40",
        ])
        .current_dir(env.dir.path())
        .stdin(std::fs::File::open(asset("samyang-12mm/street.jpg")).unwrap())
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(env.list("piped"), ["stdin.png"]);
}

#[test]
fn undistort_notes_samples_without_an_image_size() {
    let env = TestEnv::new();
    let text = asset_text("fc-e8-samples.csv").replace("# image: 400x400", "");
    env.write("nosize.csv", text);
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    // A radius far beyond a default canvas is fine on a stated size.
    let args = [
        "undistort",
        "nosize.csv",
        "street.jpg",
        "-o",
        "out",
        "--fov",
        "90",
        "--radius",
        "1e6",
        "--size",
        "64x48",
    ];
    let run = env.lut(args).ok();
    assert_contains(&run.stderr, "nosize.csv: the samples declare no image size");
    assert_eq!(image::open(env.path("out/street.png")).unwrap().width(), 64);
}

#[test]
fn smoothing_is_stated_or_left_out_by_flag() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    let run = env.lut(["check", "fc-e8.csv", "--smoothing", "50"]).ok();
    assert_contains(
        &run.stdout,
        "smoothing: weight 50 (--smoothing); estimated noise",
    );
    // A table built on the fly says how it was smoothed.
    env.write("rays.csv", "phi_deg,theta_deg\n0,0\n");
    let run = env.lut(["lookup", "fc-e8.csv", "rays.csv"]).ok();
    assert_contains(
        &run.stderr,
        "fc-e8.csv: smoothing: weight 3.16, chosen by leave-one-out; estimated noise 0.303 px per \
         coordinate (--smoothing 0 passes the table through every sample)",
    );
    let run = env.lut(["check", "fc-e8.csv", "--smoothing", "0"]).ok();
    assert_contains(&run.stdout, "smoothing: none (--smoothing)\n");
    assert_contains(&run.stdout, "mean 0.491 px");
    // --exact: nothing screened (the three slips stay) and nothing smoothed.
    let run = env
        .lut(["build", "fc-e8.csv", "-o", "exact.lut", "--exact"])
        .ok();
    assert_contains(&run.stdout, "outliers: not screened");
    assert_contains(&run.stdout, "smoothing: none: the samples are exact\n");
    let run = env.lut(["check", "fc-e8.csv", "--json"]).ok();
    let json: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let smoothing = &json["summary"]["smoothing"];
    assert_eq!(smoothing["reason"], "chosen");
    assert!(smoothing["weight"].as_f64().unwrap() > 0.0, "{smoothing}");
    // Bad weights name the flag; a built table refuses them.
    for bad in ["-1", "nan", "inf"] {
        let run = env
            .lut(["build", "fc-e8.csv", "-o", "t.lut", "--smoothing", bad])
            .failed();
        assert_contains(
            &run.stderr,
            &format!("--smoothing {}", bad.replace("nan", "NaN")),
        );
    }
    // A usage error (clap's exit status 2).
    let run = env.lut([
        "build",
        "fc-e8.csv",
        "-o",
        "t.lut",
        "--smoothing",
        "1",
        "--exact",
    ]);
    assert_eq!(run.status.code(), Some(2), "{}", run.stderr);
    assert_contains(&run.stderr, "cannot be used with");
    let run = env
        .lut(["lookup", "exact.lut", "rays.csv", "--smoothing", "1"])
        .failed();
    assert_contains(
        &run.stderr,
        "--exact and --smoothing apply when a table is built",
    );
    // Too few samples for a stated weight: the error says how many it takes.
    env.write(
        "few.csv",
        "phi_deg,theta_deg,x,y\n0,0,100,100\n10,0,120,100\n10,90,100,80\n10,180,80,100\n",
    );
    let run = env
        .lut(["build", "few.csv", "-o", "few.lut", "--smoothing", "1"])
        .failed();
    assert_contains(
        &run.stderr,
        "smoothing takes 48 to 1000 samples, and the table keeps 4",
    );
}
