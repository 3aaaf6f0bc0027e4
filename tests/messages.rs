//! Messages that say what was given where (faults, round three): each case named what was
//! wrong with the input only by a symptom of it before.

use crate::util::*;

/// A small view, so that the runs are quick.
const VIEW: [&str; 6] = ["--fov", "100", "--radius", "80", "--size", "200x150"];

#[test]
fn a_photo_a_clip_or_a_table_given_where_text_goes_is_named_for_what_it_is() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samples.csv");
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    env.lut(["build", "samples.csv", "-o", "street.lut"]).ok();
    // The photo and the table swapped.
    let run = env
        .lut(
            ["undistort", "street.jpg", "street.lut", "-o", "out"]
                .into_iter()
                .chain(VIEW),
        )
        .failed();
    assert_contains(
        &run.stderr,
        "street.jpg is a photo (JPG), where the table (a .lut file or a samples CSV; it comes \
         before the photos) was expected",
    );
    // A built table where samples go.
    for command in ["build", "check"] {
        let mut args = vec![command, "street.lut"];
        if command == "build" {
            args.extend(["-o", "again.lut"]);
        }
        let run = env.lut(args).failed();
        assert_contains(
            &run.stderr,
            "street.lut is a built .lut table, where a samples CSV (phi_deg,theta_deg,x,y) was \
             expected",
        );
    }
    // A clip (an MP4's first bytes) where a calibration file goes.
    let mut mp4 = b"\x00\x00\x00\x18ftypisom\x00\x00\x02\x00isomiso2".to_vec();
    mp4.extend([0x80u8; 300]);
    env.write("clip.json", &mp4);
    let run = env
        .lut(["samples", "--from", "clip.json", "-o", "s.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "clip.json is a clip, where a calibration file was expected",
    );
}

#[test]
fn a_long_line_of_a_files_from_list_is_quoted_short_with_its_line() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samples.csv");
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    let long = "x".repeat(100_000);
    // A list as a spreadsheet saves it: a byte-order mark first.
    env.write("list.txt", format!("\u{feff}street.jpg\n{long}\n"));
    let run = env.lut(
        [
            "undistort",
            "samples.csv",
            "--files-from",
            "list.txt",
            "-o",
            "out",
        ]
        .into_iter()
        .chain(VIEW),
    );
    assert_contains(
        &run.stderr,
        &format!(
            "--files-from list.txt, line 2: '{}... (100000 characters)'",
            "x".repeat(40)
        ),
    );
    assert!(run.stderr.len() < 2000, "{} bytes", run.stderr.len());
    assert_contains(&run.stderr, "corrected 1 of 1 photo(s)");
    assert!(env.path("out/street.png").exists());
}

#[test]
fn calibration_and_model_mistakes_name_the_field_or_the_matrix() {
    let env = TestEnv::new();
    env.write(
        "calib.json",
        r#"{"value0": {"T_imu_cam": [], "resolution": [[640, 480]]}}"#,
    );
    let run = env
        .lut(["samples", "--from", "calib.json", "-o", "s.csv"])
        .failed();
    assert_contains(&run.stderr, "value0.intrinsics: missing");
    let run = env
        .lut([
            "samples",
            "--model",
            "ocam",
            "--poly",
            "300,-0.001",
            "--centre",
            "320,240",
            "--affine",
            "0,0,0",
            "--size",
            "640x480",
            "-o",
            "s.csv",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "affine matrix [[c, d], [e, 1]] = [[0, 0], [0, 1]] is singular",
    );
}

#[test]
fn flags_out_of_range_are_named_not_their_consequences() {
    let env = TestEnv::new();
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    let run = env
        .lut(["build", "fc-e8.csv", "-o", "t.lut", "--smoothing", "1e308"])
        .failed();
    assert_contains(
        &run.stderr,
        "--smoothing 1e308: smoothing weight 1e308 must be above 0 and at most 1e9",
    );
    env.lut(["build", "fc-e8.csv", "-o", "t.lut", "--smoothing", "1e9"])
        .ok();
    let run = env
        .lut([
            "target",
            "-o",
            "t.pdf",
            "--diameter-mm",
            "100",
            "--margin-mm",
            "-5",
        ])
        .failed();
    assert_contains(&run.stderr, "margin -5 mm must be 0 or more");
}

#[test]
fn a_view_path_saved_with_a_byte_order_mark_reads() {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samples.csv");
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    env.write(
        "path.csv",
        "\u{feff}time,yaw,pitch,roll\n0,0,0,0\n1,10,0,0\n",
    );
    env.lut(
        [
            "undistort",
            "samples.csv",
            "street.jpg",
            "-o",
            "out",
            "--path",
            "path.csv",
        ]
        .into_iter()
        .chain(VIEW),
    )
    .ok();
}
