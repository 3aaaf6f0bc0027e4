//! `lut export`: the maps work in the real consumers. ffmpeg's `remap` filter with the PGM maps
//! must give exactly `lut undistort --interp nearest`; `cv2.remap` with the .npy maps must give
//! `lut undistort --interp bilinear` within one grey level; and the re-distorting maps must
//! put a corrected view back where the photo had it.
//!
//! ffmpeg and the Python environment come from `scripts/test-tools.sh`; `scripts/check.sh`
//! sets `LUT_REQUIRE_TEST_TOOLS=1` so that CI fails rather than skips without them.

use crate::util::*;
use image::RgbImage;
use std::path::PathBuf;
use std::process::Command;

/// The view of these tests, on the street photo (722x482).
const VIEW: [&str; 6] = ["--fov", "120", "--radius", "300", "--size", "640x480"];

/// The Python with numpy and OpenCV.
fn python() -> Option<PathBuf> {
    let python = std::env::var_os("LUT_TEST_PYTHON").map_or_else(
        || repo_root().join("target/test-venv/bin/python"),
        PathBuf::from,
    );
    let works = Command::new(&python)
        .args(["-c", "import cv2, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    available("Python with cv2 and numpy", works).then_some(python)
}

/// A folder with the street table and the street photo as a PNG (so that every tool decodes
/// the same pixels).
fn street() -> TestEnv {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    env.lut(["build", "samyang.csv", "-o", "street.lut"]).ok();
    image::open(asset("samyang-12mm/street.jpg"))
        .unwrap()
        .to_rgb8()
        .save(env.path("street.png"))
        .unwrap();
    env
}

fn run_ok(command: &mut Command) {
    let output = command.output().expect("the tool runs");
    assert!(
        output.status.success(),
        "{command:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn ffmpeg_remap(env: &TestEnv, input: &str, prefix: &str, output: &str) -> RgbImage {
    run_ok(
        Command::new("ffmpeg")
            .current_dir(env.dir.path())
            .args(["-y", "-loglevel", "error", "-i", input])
            .args(["-i", &format!("{prefix}_xmap.pgm")])
            .args(["-i", &format!("{prefix}_ymap.pgm")])
            .args(["-lavfi", "remap", "-frames:v", "1", output]),
    );
    image::open(env.path(output)).unwrap().to_rgb8()
}

fn export(env: &TestEnv, extra: &[&str]) {
    env.lut(
        [
            "export",
            "street.lut",
            "--for",
            "722x482",
            "-o",
            "maps/street",
        ]
        .iter()
        .chain(extra)
        .chain(&VIEW),
    )
    .ok();
}

#[test]
fn ffmpeg_applies_the_pgm_maps_exactly_as_lut_does() {
    if !ffmpeg() {
        return;
    }
    let env = street();
    std::fs::create_dir(env.path("maps")).unwrap();
    export(&env, &["--to", "ffmpeg"]);
    assert_eq!(env.list("maps"), ["street_xmap.pgm", "street_ymap.pgm"]);
    env.lut(
        [
            "undistort",
            "street.lut",
            "street.png",
            "-o",
            "lut",
            "--interp",
            "nearest",
        ]
        .iter()
        .chain(&VIEW),
    )
    .ok();
    let ours = image::open(env.path("lut/street.png")).unwrap().to_rgb8();
    let theirs = ffmpeg_remap(&env, "street.png", "maps/street", "ffmpeg.png");
    let Differences { mean, max } = differences(&ours, &theirs);
    assert_eq!(max, 0, "ffmpeg differs from lut: mean {mean}, max {max}");
    // The view is not all fill: the comparison means something.
    assert!(ours.pixels().filter(|p| p.0 != [0, 0, 0]).count() > 640 * 480 / 2);
}

/// Runs `cv2.remap` with the .npy maps of `prefix` on `input`, bilinear, into `output`.
fn cv2_remap(env: &TestEnv, python: &PathBuf, input: &str, prefix: &str, output: &str) -> RgbImage {
    let script = format!(
        "import cv2, numpy as np\n\
         mx = np.load('{prefix}_map_x.npy'); my = np.load('{prefix}_map_y.npy')\n\
         assert mx.dtype == np.float32 and mx.shape == my.shape, (mx.dtype, mx.shape)\n\
         img = cv2.imread('{input}', cv2.IMREAD_COLOR)\n\
         out = cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)\n\
         cv2.imwrite('{output}', out)\n"
    );
    run_ok(
        Command::new(python)
            .current_dir(env.dir.path())
            .args(["-c", &script]),
    );
    image::open(env.path(output)).unwrap().to_rgb8()
}

#[test]
fn opencv_applies_the_npy_maps_within_one_grey_level() {
    let Some(python) = python() else {
        return;
    };
    let env = street();
    std::fs::create_dir(env.path("maps")).unwrap();
    export(&env, &["--to", "opencv"]);
    assert_eq!(env.list("maps"), ["street_map_x.npy", "street_map_y.npy"]);
    env.lut(
        ["undistort", "street.lut", "street.png", "-o", "lut"]
            .iter()
            .chain(&VIEW),
    )
    .ok();
    let ours = image::open(env.path("lut/street.png")).unwrap().to_rgb8();
    let theirs = cv2_remap(&env, &python, "street.png", "maps/street", "cv2.png");
    let Differences { mean, max } = differences(&ours, &theirs);
    eprintln!("cv2.remap vs lut bilinear: mean {mean:.4}, max {max} grey levels");
    assert!(
        max <= 1,
        "cv2.remap differs from lut: mean {mean}, max {max}"
    );
}

#[test]
fn redistorting_maps_put_the_view_back_into_the_photo() {
    let Some(python) = python() else {
        return;
    };
    if !ffmpeg() {
        return;
    }
    let env = street();
    std::fs::create_dir(env.path("maps")).unwrap();
    // A view finer than the photo, so that going there and back loses little.
    let view = ["--fov", "120", "--radius", "700", "--size", "1400x1400"];
    env.lut(
        ["undistort", "street.lut", "street.png", "-o", "view"]
            .iter()
            .chain(&view),
    )
    .ok();
    env.lut(
        [
            "export",
            "street.lut",
            "--for",
            "722x482",
            "-o",
            "maps/back",
            "--redistort",
        ]
        .iter()
        .chain(&["--to", "opencv,ffmpeg,stmap"])
        .chain(&view),
    )
    .ok();
    let photo = image::open(env.path("street.png")).unwrap().to_rgb8();
    let xmap = image::open(env.path("maps/back_xmap.pgm"))
        .unwrap()
        .to_luma16();
    assert_eq!(xmap.dimensions(), (722, 482));
    // Compare where the view reached back; elsewhere both tools fill black.
    let shown = |image: &RgbImage| -> RgbImage {
        RgbImage::from_fn(722, 482, |x, y| {
            if xmap.get_pixel(x, y).0[0] == u16::MAX {
                image::Rgb([0, 0, 0])
            } else {
                *image.get_pixel(x, y)
            }
        })
    };
    let covered = xmap.pixels().filter(|p| p.0[0] != u16::MAX).count();
    assert!(
        covered > 722 * 482 / 3,
        "the view covers {covered} photo pixels"
    );
    let ffmpeg_back = ffmpeg_remap(&env, "view/street.png", "maps/back", "back-ffmpeg.png");
    let cv2_back = cv2_remap(
        &env,
        &python,
        "view/street.png",
        "maps/back",
        "back-cv2.png",
    );
    for (tool, back) in [("ffmpeg", &ffmpeg_back), ("cv2", &cv2_back)] {
        let mean = differences(&shown(&photo), back).mean;
        // Mean over the whole frame; the shown region carries it all.
        let mean_shown = mean * (722.0 * 482.0) / covered as f64;
        eprintln!("{tool}: photo -> view -> photo differs by {mean_shown:.2} grey levels");
        assert!(mean_shown < 3.0, "{tool}: {mean_shown}");
    }

    // The STMap holds the same positions as the .npy maps, normalised, v from the bottom.
    let st = image::open(env.path("maps/back_stmap.exr"))
        .unwrap()
        .to_rgba32f();
    assert_eq!(st.dimensions(), (722, 482));
    let load = |name: &str| -> Vec<f32> {
        let bytes = std::fs::read(env.path(name)).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.shape(), &[482, 722]);
        npy.into_vec::<f32>().unwrap()
    };
    let (mx, my) = (load("maps/back_map_x.npy"), load("maps/back_map_y.npy"));
    for (i, p) in st.pixels().enumerate() {
        let [u, v, _, a] = p.0;
        if mx[i] < 0.0 {
            assert_eq!(a, 0.0);
            continue;
        }
        assert_eq!(a, 1.0);
        let x = (u * 1400.0 - 0.5).clamp(0.0, 1399.0);
        let y = ((1.0 - v) * 1400.0 - 0.5).clamp(0.0, 1399.0);
        assert!(
            (x - mx[i]).abs() < 1e-3 && (y - my[i]).abs() < 1e-3,
            "pixel {i}"
        );
    }
}

#[test]
fn export_checks_its_flags_and_never_replaces_an_input() {
    let env = street();
    let run = env.lut(
        ["export", "street.lut", "--for", "722", "-o", "m"]
            .iter()
            .chain(&VIEW),
    );
    assert_eq!(run.status.code(), Some(1));
    assert_contains(&run.stderr, "--for 722: expected WIDTHxHEIGHT");
    let run = env.lut(
        [
            "export",
            "street.lut",
            "--for",
            "722x482",
            "-o",
            "nowhere/m",
        ]
        .iter()
        .chain(&VIEW),
    );
    assert_contains(
        &run.stderr,
        "cannot write nowhere/m_map_x.npy: the folder nowhere does not exist",
    );
    std::fs::copy(env.path("street.lut"), env.path("t_stmap.exr")).unwrap();
    let run = env.lut(
        [
            "export",
            "t_stmap.exr",
            "--for",
            "722x482",
            "-o",
            "t",
            "--to",
            "stmap",
        ]
        .iter()
        .chain(&VIEW),
    );
    assert_contains(&run.stderr, "would replace the input t_stmap.exr");
    assert_eq!(
        std::fs::read(env.path("t_stmap.exr")).unwrap(),
        std::fs::read(env.path("street.lut")).unwrap()
    );
    let run = env.lut(
        [
            "export",
            "street.lut",
            "--for",
            "722x482",
            "-o",
            "m",
            "--to",
            "nuke",
        ]
        .iter()
        .chain(&VIEW),
    );
    assert_eq!(run.status.code(), Some(2));
    assert_contains(&run.stderr, "possible values: opencv, ffmpeg, stmap");
}
