//! gyroflow's digital lenses and a folder of its profiles (`--gyroflow-db`), through the `lut`
//! binary, on the published GoPro profiles in `assets/calibrations/gyroflow/` (CC0; the
//! setting-by-setting check against gyroflow's formulas is in
//! crates/lut-core/src/calibration/gyroflow.rs).

use crate::util::{TestEnv, assert_contains, repo_root};
use lut_core::Samples;

fn db() -> String {
    repo_root()
        .join("assets/calibrations/gyroflow")
        .display()
        .to_string()
}

fn profile(name: &str) -> String {
    format!("{}/{name}", db())
}

/// The table the samples make, as `lut samples` measured it: (RMS, max) px.
fn agreement(env: &TestEnv, name: &str) -> (f64, f64) {
    let text = std::fs::read_to_string(env.path(name)).unwrap();
    let head = text.lines().next().unwrap();
    let within = head.split("within ").nth(1).unwrap();
    let mut numbers = within
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().unwrap());
    let rms = numbers.next().unwrap();
    let max = numbers.next().unwrap();
    Samples::parse(&text).unwrap();
    (rms, max)
}

/// A SuperView setting of a 4:3 profile: `--size` alone leaves three crops (no EIS, HS EIS,
/// HS Boost), listed; `--setting` picks one, and the table of its samples is the profile's
/// lens within the stored table's contract over the whole 16:9 frame.
#[test]
fn a_superview_setting_of_a_wide_profile_converts_within_the_table_contract() {
    let env = TestEnv::new();
    let file = profile("GoPro_HERO10 Black_Wide_4by3.json");
    let run = env
        .lut([
            "samples",
            "--from",
            &file,
            "--size",
            "2704x1520",
            "-o",
            "s.csv",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "3 settings of the profile are of size 2704x1520",
    );
    assert_contains(&run.stderr, "digital lens gopro_superview, crop 0.745");
    assert_contains(
        &run.stderr,
        "gopro-hero10black-super-2704x1520@23976-hsboost",
    );
    let run = env
        .lut([
            "samples",
            "--from",
            &file,
            "--size",
            "2704x1520",
            "--setting",
            "hsboost",
            "-o",
            "s.csv",
        ])
        .ok();
    assert_contains(&run.stdout, "digital lens gopro_superview");
    assert_contains(&run.stdout, "crop 0.745");
    assert_contains(&run.stdout, "in a 2704x1520 image");
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    let (rms, max) = agreement(&env, "s.csv");
    assert!(rms <= 0.01 && max <= 0.05, "{rms} {max}");
    // A size the profile does not list names those it does.
    let run = env
        .lut([
            "samples", "--from", &file, "--size", "640x480", "-o", "s.csv",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "no setting of the profile is of size 640x480; its sizes are 1920x1080, 1920x1440, 2704x1520",
    );
}

/// The folder searched by camera and lens: HyperView found by its words, its table within
/// the contract; an ambiguous query lists the lenses that fit, an unknown one the nearest.
#[test]
fn a_folder_of_profiles_is_searched_by_camera_lens_and_setting() {
    let env = TestEnv::new();
    let db = db();
    let run = env
        .lut([
            "samples",
            "--gyroflow-db",
            &db,
            "--gyroflow",
            "hero12 hyperview",
            "-o",
            "h.csv",
        ])
        .ok();
    assert_contains(&run.stdout, "digital lens gopro_hyperview");
    assert_contains(&run.stdout, "in a 3840x2160 image");
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    let (rms, max) = agreement(&env, "h.csv");
    assert!(rms <= 0.01 && max <= 0.05, "{rms} {max}");

    let run = env
        .lut([
            "samples",
            "--gyroflow-db",
            &db,
            "--gyroflow",
            "HERO10 Black Superview",
            "--size",
            "2704x1520",
            "-o",
            "a.csv",
        ])
        .failed();
    assert_contains(&run.stderr, "of size 2704x1520: 3 lenses fit");
    assert_contains(&run.stderr, "crop 0.928");
    let run = env
        .lut([
            "samples",
            "--gyroflow-db",
            &db,
            "--gyroflow",
            "gopro hero10-BLACK superview",
            "--size",
            "2704x1520",
            "--setting",
            "hseis",
            "--step",
            "10x30",
            "-o",
            "a.csv",
        ])
        .ok();
    assert_contains(&run.stdout, "crop 0.928");
    assert_contains(&run.stdout, "GoPro_HERO10 Black_Wide_4by3.json");

    let run = env
        .lut([
            "samples",
            "--gyroflow-db",
            &db,
            "--gyroflow",
            "HERO10 Blak Superview",
            "-o",
            "n.csv",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "no profile in the folder names that camera and lens",
    );
    assert_contains(&run.stderr, "GoPro HERO10 Black Superview");
    let run = env
        .lut([
            "samples",
            "--gyroflow-db",
            &db,
            "--gyroflow",
            "HERO10 Black Superview",
            "--size",
            "640x480",
            "-o",
            "n.csv",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "no setting of size 640x480 of that camera and lens; its sizes are 1920x1080",
    );
    // The folder is required with --gyroflow, and --gyroflow with the folder.
    let run = env.lut(["samples", "--gyroflow", "HERO10", "-o", "n.csv"]);
    assert!(!run.status.success());
    assert_contains(&run.stderr, "--gyroflow-db");
    assert!(!env.path("n.csv").exists());
}
