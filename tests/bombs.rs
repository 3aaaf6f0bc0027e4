//! Memory from a few bytes: inputs whose size on disk is small and whose expansion is huge
//! (YAML aliases, compressed metadata). Each is refused by name, or skipped, within a bounded
//! amount of memory, and a batch goes on past it.

use crate::bomb_png::png_with_profile;
use crate::util::*;

/// Nine nested anchors, each used nine times: 9^9 (387 million) values once expanded, from a
/// few hundred bytes (the count passes a million on its seventh line). `head` is the start of a file of the format, `tail` its end.
fn alias_bomb(head: &str, tail: &str) -> String {
    let mut text = String::from(head);
    text.push_str("a0: &a0 [x, x, x, x, x, x, x, x, x]\n");
    for level in 1..9 {
        let previous = format!("*a{}", level - 1);
        let items = [previous.as_str(); 9].join(", ");
        text.push_str(&format!("a{level}: &a{level} [{items}]\n"));
    }
    text.push_str(tail);
    text
}

#[test]
fn yaml_aliases_that_expand_to_gigabytes_are_refused_by_name() {
    let env = TestEnv::new();
    let kalibr = alias_bomb(
        "",
        "cam0:\n  camera_model: pinhole\n  intrinsics: *a8\n  distortion_model: equidistant\n  \
         distortion_coeffs: [0, 0, 0, 0]\n  resolution: [640, 480]\n",
    );
    let opencv = alias_bomb("%YAML:1.0\n---\n", "camera_matrix: *a8\n");
    let camodocal = alias_bomb(
        "model_type: KANNALA_BRANDT\n",
        "projection_parameters: *a8\n",
    );
    for (name, text, line) in [
        ("camchain.yaml", &kalibr, 7),
        ("opencv.yml", &opencv, 9),
        ("camodocal.yaml", &camodocal, 8),
    ] {
        assert!(text.len() < 1000, "{name}: {} bytes", text.len());
        env.write(name, text);
        let run = env.lut(["samples", "--from", name, "-o", "s.csv"]).failed();
        assert_contains(&run.stderr, name);
        assert_contains(
            &run.stderr,
            &format!("{name}: line {line}: the YAML's aliases (*name) expand it past"),
        );
        assert!(!env.path("s.csv").exists());
    }
}

#[test]
fn aliases_of_a_real_size_still_read() {
    // A camchain that shares its distortion coefficients through an anchor.
    let env = TestEnv::new();
    env.write(
        "camchain.yaml",
        "cam0:\n  camera_model: pinhole\n  intrinsics: [380.0, 381.0, 320.0, 240.0]\n  \
         distortion_model: equidistant\n  distortion_coeffs: &d [0.01, -0.002, 0.0003, -0.00002]\n  \
         resolution: [640, 480]\ncam1:\n  camera_model: pinhole\n  intrinsics: [380.0, 381.0, 320.0, 240.0]\n  \
         distortion_model: equidistant\n  distortion_coeffs: *d\n  resolution: [640, 480]\n",
    );
    env.lut([
        "samples",
        "--from",
        "camchain.yaml",
        "--camera",
        "cam1",
        "-o",
        "s.csv",
    ])
    .ok();
    assert!(env.path("s.csv").exists());
}

/// Runs `lut` with at most `limit_mib` of address space (`ulimit -v`), so that an allocation
/// past it fails instead of being made.
fn lut_within(env: &TestEnv, limit_mib: u64, args: &[&str]) -> std::process::Output {
    std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {} && exec \"$0\" \"$@\"",
            limit_mib << 10
        ))
        .arg(env!("CARGO_BIN_EXE_lut"))
        .args(args)
        .current_dir(env.path(""))
        .env("MALLOC_ARENA_MAX", "2")
        .output()
        .unwrap()
}

/// `lut undistort` of `photos` with `samples.csv` into `out`, within 900 MiB of address space;
/// its output and its stderr.
fn undistort_within_900_mib(env: &TestEnv, photos: &[&str]) -> (std::process::Output, String) {
    let mut args = vec!["undistort", "samples.csv"];
    args.extend(photos);
    args.extend(["-o", "out", "--fov", "100", "--radius", "120", "-j", "1"]);
    let run = lut_within(env, 900, &args);
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    (run, stderr)
}

#[test]
fn an_icc_profile_that_inflates_to_a_gigabyte_is_skipped_within_bounded_memory() {
    let env = TestEnv::new();
    let photo = png_with_profile(722, 482, 1 << 30);
    assert!(photo.len() < 8 << 20, "{} bytes", photo.len());
    env.write("bomb.png", &photo);
    env.write("plain.png", png_with_profile(722, 482, 1000));
    env.copy_asset("samyang-12mm/samples.csv", "samples.csv");
    // A run of `lut` takes well under 1 GiB of address space; the profile alone would take 1.
    let (run, stderr) = undistort_within_900_mib(&env, &["bomb.png", "plain.png"]);
    assert!(run.status.success(), "{stderr}");
    assert_contains(&stderr, "corrected 2 of 2");
    let bomb = image::open(env.path("out/bomb.png")).unwrap().to_rgb8();
    let plain = image::open(env.path("out/plain.png")).unwrap().to_rgb8();
    assert!(bomb == plain, "the profile changed the pixels");
}

#[test]
fn a_huge_file_that_starts_like_a_jpeg_is_refused_before_it_is_read() {
    // The JPEG decoder reads its whole input to find the header: a photo's file was read
    // whole before its size was checked.
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samples.csv");
    let path = env.copy_asset("samyang-12mm/street.jpg", "huge.jpg");
    // 3 GiB, sparse: no disk is used.
    std::fs::OpenOptions::new()
        .write(true)
        .open(&path)
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    let (run, stderr) = undistort_within_900_mib(&env, &["huge.jpg"]);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert_contains(
        &stderr,
        "failed: huge.jpg: the file holds 3072 MB, more than a 722x482 photo can take",
    );
}
