//! `lut check --plot`: the picture of the accuracy report, on the shipped data.

use crate::util::{TestEnv, assert_contains};
use image::{Rgb, RgbImage};

/// The picture's layout (crates/lut-cli/src/commands/plot.rs): 1600x960, the samples' image
/// fitted into an 800x800 box at (20, 50), outliers ringed at radius 12 px in red.
const SIZE: (u32, u32) = (1600, 960);
const BOX: (f64, f64, f64) = (20.0, 50.0, 800.0);
const RING_PX: f64 = 12.0;

fn is_red(p: &Rgb<u8>) -> bool {
    p[0] > 170 && p[1] < 90 && p[2] < 90
}

/// How many of 72 points on the ring of radius `RING_PX` about `at` are red.
fn red_on_ring(picture: &RgbImage, at: (f64, f64)) -> usize {
    (0..72)
        .filter(|k| {
            let a = f64::from(*k) * 5f64.to_radians();
            let (x, y) = (at.0 + RING_PX * a.cos(), at.1 + RING_PX * a.sin());
            is_red(picture.get_pixel(x.round() as u32, y.round() as u32))
        })
        .count()
}

/// Where a sample pixel of an image of `size` appears in the picture.
fn in_picture(size: (f64, f64), x: f64, y: f64) -> (f64, f64) {
    let scale = BOX.2 / size.0.max(size.1);
    let corner = (
        (BOX.0 + (BOX.2 - size.0 * scale) / 2.0).round(),
        (BOX.1 + (BOX.2 - size.1 * scale) / 2.0).round(),
    );
    (corner.0 + (x + 0.5) * scale, corner.1 + (y + 0.5) * scale)
}

#[test]
fn plot_rings_the_fc_e8_outliers_and_maps_both_surfaces() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    let run = env
        .lut(["check", "fc-e8.csv", "--plot", "report.png", "--json"])
        .ok();
    let json: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(json["plot"]["file"], "report.png");
    assert_eq!(json["plot"]["arrow_scale"], 10.0);
    // Written whole under its name, nothing else left behind.
    assert_eq!(env.list(""), ["fc-e8.csv", "report.png"]);
    let picture = image::open(env.path("report.png")).unwrap().to_rgb8();
    assert_eq!(picture.dimensions(), SIZE);

    // Not blank: the colour maps alone have hundreds of colours.
    let mut colours: Vec<[u8; 3]> = picture.pixels().map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 500, "{} colours", colours.len());

    // Each of the three outliers is ringed in red; the other samples are not.
    let samples = json["samples"].as_array().unwrap();
    let position = |s: &serde_json::Value| {
        in_picture(
            (400.0, 400.0),
            s["x"].as_f64().unwrap(),
            s["y"].as_f64().unwrap(),
        )
    };
    let outliers: Vec<_> = samples.iter().filter(|s| s["outlier"] == true).collect();
    assert_eq!(outliers.len(), 3);
    for s in &outliers {
        let red = red_on_ring(&picture, position(s));
        assert!(red >= 60, "line {}: {red} of 72 ring points red", s["line"]);
    }
    let mut ringed_kept = 0;
    for s in samples.iter().filter(|s| s["outlier"] == false) {
        if red_on_ring(&picture, position(s)) >= 36 {
            ringed_kept += 1;
        }
    }
    assert_eq!(ringed_kept, 0, "samples that are not outliers look ringed");

    // The surfaces (right column, theta 0..360 across x = 880..1490 roughly, the colour bars
    // beyond): viridis runs from purple (small) to yellow (large). x(phi, theta) on top is
    // smallest at theta 180 (the middle) and largest at theta 0 and 360 (the sides); y(phi,
    // theta) below is smallest at theta 90 (top of the photo) and largest at theta 270.
    let near = |p: &Rgb<u8>, c: [i32; 3]| (0..3).all(|i| (i32::from(p[i]) - c[i]).abs() < 40);
    let (purple, yellow) = ([68, 1, 84], [253, 231, 37]);
    let columns = |rows: std::ops::Range<u32>, colour: [i32; 3]| -> Vec<f64> {
        let mut xs = Vec::new();
        for y in rows {
            for x in 870..1490 {
                if near(picture.get_pixel(x, y), colour) {
                    xs.push(f64::from(x));
                }
            }
        }
        xs
    };
    let middle = 1185.0;
    let (x_low, x_high) = (columns(60..470, purple), columns(60..470, yellow));
    assert!(x_low.len() > 200 && x_high.len() > 200);
    assert!(x_low.iter().all(|x| (x - middle).abs() < 120.0));
    assert!(x_high.iter().all(|x| (x - middle).abs() > 200.0));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (y_low, y_high) = (columns(490..950, purple), columns(490..950, yellow));
    assert!(y_low.len() > 200 && y_high.len() > 200);
    assert!(mean(&y_low) < middle - 100.0 && mean(&y_high) > middle + 100.0);

    // The text report says where the plot is and how much the arrows are magnified.
    let text = env
        .lut(["check", "fc-e8.csv", "--plot", "report.png"])
        .ok()
        .stdout;
    assert_contains(
        &text,
        "plot: report.png (1600x960, residual arrows magnified 10x)",
    );
}

#[test]
fn plot_without_an_image_size_shows_the_samples_bounding_box() {
    let env = TestEnv::new();
    let text: String = crate::util::asset_text("fc-e8-samples.csv")
        .lines()
        .filter(|l| !l.starts_with("# image:"))
        .map(|l| format!("{l}\n"))
        .collect();
    env.write("no-size.csv", text);
    let run = env
        .lut(["check", "no-size.csv", "--plot", "p.png", "--json"])
        .ok();
    let json: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let picture = image::open(env.path("p.png")).unwrap().to_rgb8();
    assert_eq!(picture.dimensions(), SIZE);
    // The panel shows the samples' bounding box with a margin of 5% of its larger side.
    let samples = json["samples"].as_array().unwrap();
    let xy = |s: &serde_json::Value| (s["x"].as_f64().unwrap(), s["y"].as_f64().unwrap());
    let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
    for s in samples {
        let (x, y) = xy(s);
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let margin = 0.05 * (hi.0 - lo.0).max(hi.1 - lo.1);
    let size = (hi.0 - lo.0 + 2.0 * margin, hi.1 - lo.1 + 2.0 * margin);
    for s in samples.iter().filter(|s| s["outlier"] == true) {
        let (x, y) = xy(s);
        // `in_picture` takes pixels of an image whose corner is at (-0.5, -0.5).
        let at = in_picture(size, x - (lo.0 - margin) - 0.5, y - (lo.1 - margin) - 0.5);
        let red = red_on_ring(&picture, at);
        assert!(red >= 60, "line {}: {red} of 72 ring points red", s["line"]);
    }
}

#[test]
fn plot_draws_the_samples_over_the_photo() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samples.csv");
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    let run = env
        .lut([
            "check",
            "samples.csv",
            "--plot",
            "out.png",
            "--image",
            "street.jpg",
            "--arrow-scale",
            "50",
            "--json",
        ])
        .ok();
    let json: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(json["plot"]["arrow_scale"], 50.0);
    let picture = image::open(env.path("out.png")).unwrap().to_rgb8();
    assert_eq!(picture.dimensions(), SIZE);
    // The panel shows the photo, lightened (c * 3/5 + 102): compare at 400 points; the median
    // difference ignores the few that a mark covers.
    let photo = image::open(env.path("street.jpg")).unwrap().to_rgb8();
    let mut differences = Vec::new();
    for i in 0..20 {
        for j in 0..20 {
            let (x, y) = (18.0 + 36.0 * f64::from(i), 12.0 + 24.0 * f64::from(j));
            let source = photo.get_pixel(x as u32, y as u32);
            let (px, py) = in_picture((722.0, 482.0), x, y);
            let shown = picture.get_pixel(px.round() as u32, py.round() as u32);
            let expected = source.0.map(|c| f64::from(c) * 0.6 + 102.0);
            let d = (0..3)
                .map(|c| (f64::from(shown[c]) - expected[c]).abs())
                .sum::<f64>()
                / 3.0;
            differences.push(d);
        }
    }
    differences.sort_by(f64::total_cmp);
    let median = differences[differences.len() / 2];
    assert!(median < 12.0, "median difference {median} grey levels");
}

#[test]
fn plot_inputs_are_checked_and_never_replaced() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    env.write("notes.txt", "not a photo\n");
    let samples_before = std::fs::read(env.path("fc-e8.csv")).unwrap();

    let run = env
        .lut([
            "check",
            "fc-e8.csv",
            "--plot",
            "p.png",
            "--image",
            "notes.txt",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "error: --image notes.txt: not an image in a format `lut` reads",
    );
    let run = env
        .lut([
            "check",
            "fc-e8.csv",
            "--plot",
            "p.png",
            "--image",
            "none.jpg",
        ])
        .failed();
    assert_contains(&run.stderr, "error: --image none.jpg: cannot open: ");
    // The photo's size limit is one that `check` has (it pointed to a flag only `undistort`
    // and `measure` had).
    let run = env
        .lut([
            "check",
            "fc-e8.csv",
            "--plot",
            "p.png",
            "--image",
            "street.jpg",
            "--max-megapixels",
            "0.2",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "error: --image street.jpg: the image is 722x482 (0.35 megapixels), more than the limit \
         of 0.2 megapixels (--max-megapixels)",
    );
    let run = env
        .lut([
            "check",
            "fc-e8.csv",
            "--plot",
            "p.png",
            "--image",
            "street.jpg",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "error: --image street.jpg: the photo is 722x482, which does not have the aspect ratio \
         of the samples' image 400x400",
    );
    let run = env
        .lut([
            "check",
            "fc-e8.csv",
            "--plot",
            "p.png",
            "--arrow-scale",
            "-2",
        ])
        .failed();
    assert_contains(&run.stderr, "--arrow-scale -2: the magnification must be");
    let run = env.lut(["check", "fc-e8.csv", "--plot", "p.jpg"]).failed();
    assert_contains(&run.stderr, "--plot p.jpg: the plot is a PNG picture");
    assert!(!env.path("p.png").exists() && !env.path("p.jpg").exists());

    // The plot may replace neither the samples nor the photo.
    let run = env
        .lut(["check", "fc-e8.csv", "--plot", "fc-e8.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "the output fc-e8.csv would replace the input fc-e8.csv",
    );
    let run = env
        .lut([
            "check",
            "fc-e8.csv",
            "--plot",
            "street.jpg",
            "--image",
            "street.jpg",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "the output street.jpg would replace the input street.jpg",
    );
    assert_eq!(
        std::fs::read(env.path("fc-e8.csv")).unwrap(),
        samples_before
    );
    assert!(image::open(env.path("street.jpg")).is_ok());
    let run = env
        .lut(["check", "fc-e8.csv", "--plot", "no/such/dir/p.png"])
        .failed();
    assert_contains(&run.stderr, "the folder no/such/dir does not exist");
    // --image without --plot is refused rather than ignored.
    let run = env.lut(["check", "fc-e8.csv", "--image", "street.jpg"]);
    assert!(!run.status.success());
    assert_contains(&run.stderr, "--plot <FILE.png>");
}
