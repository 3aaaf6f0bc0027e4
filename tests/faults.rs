//! Faults and bad input, as a week of real use finds them: damaged photos, odd folders,
//! killed runs, signals, absurd sizes and flags, full output devices. Each test names what went
//! wrong before it was fixed.

use crate::util::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A small view, so that the tests are quick.
const VIEW: [&str; 6] = ["--fov", "100", "--radius", "80", "--size", "200x150"];

/// A folder with the street photo's table built and `photos/` holding `n` copies of the photo.
fn photos(n: usize) -> TestEnv {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    env.lut(["build", "samyang.csv", "-o", "street.lut"]).ok();
    let photo = std::fs::read(asset("samyang-12mm/street.jpg")).unwrap();
    for i in 0..n {
        env.write(&format!("photos/p{i}.jpg"), &photo);
    }
    env
}

fn undistort<'a>(env: &TestEnv, args: impl IntoIterator<Item = &'a str>) -> Run {
    env.lut(
        ["undistort", "street.lut"]
            .into_iter()
            .chain(args)
            .chain(VIEW),
    )
}

#[test]
fn a_cut_jpeg_is_a_failure_not_a_grey_photo() {
    let env = photos(1);
    let jpeg = std::fs::read(asset("samyang-12mm/street.jpg")).unwrap();
    for (name, percent) in [("half.jpg", 50), ("most.jpg", 90), ("nearly.jpg", 99)] {
        env.write(name, &jpeg[..jpeg.len() * percent / 100]);
    }
    let run = undistort(
        &env,
        [
            "half.jpg",
            "most.jpg",
            "nearly.jpg",
            "photos/p0.jpg",
            "-o",
            "out",
        ],
    )
    .failed();
    assert_contains(&run.stderr, "corrected 1 of 4 photo(s), 3 failed");
    for name in ["half.jpg", "most.jpg", "nearly.jpg"] {
        assert_contains(
            &run.stderr,
            &format!("failed: {name}: the JPEG data ends early, at byte "),
        );
    }
    assert_eq!(names(&env.path("out")), ["p0.png"]);
}

#[test]
fn one_bad_entry_in_a_folder_is_one_failure() {
    let env = photos(2);
    std::os::unix::fs::symlink("gone.jpg", env.path("photos/dangling.jpg")).unwrap();
    std::fs::create_dir_all(env.path("photos/sub")).unwrap();
    env.copy_asset("samyang-12mm/street.jpg", "photos/sub/deep.jpg");
    // Without --recursive the dangling link is one failure; the good photos are corrected.
    let run = undistort(&env, ["photos", "-o", "flat"]).failed();
    assert_contains(&run.stderr, "corrected 2 of 3 photo(s), 1 failed, in ");
    assert_contains(
        &run.stderr,
        "failed: photos/dangling.jpg: cannot open: it is a symbolic link to a file that does \
         not exist",
    );
    assert_eq!(names(&env.path("flat")), ["p0.png", "p1.png"]);
    // With it, a link back up the tree is a loop: one problem, and the rest goes on.
    std::os::unix::fs::symlink("..", env.path("photos/sub/up")).unwrap();
    let run = undistort(&env, ["photos", "-r", "-o", "deep"]).failed();
    assert_contains(
        &run.stderr,
        "corrected 3 of 4 photo(s), 1 failed, and 1 problem(s) with the inputs",
    );
    assert_contains(
        &run.stderr,
        "input: photos/sub/up: cannot read it: a symbolic link loop",
    );
    assert_eq!(names(&env.path("deep")), ["p0.png", "p1.png", "sub"]);
    assert_eq!(names(&env.path("deep/sub")), ["deep.png"]);
    // An unreadable sub-folder (not for root, who reads everything).
    let locked = env.path("photos/locked");
    std::fs::create_dir(&locked).unwrap();
    env.copy_asset("samyang-12mm/street.jpg", "photos/locked/hidden.jpg");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).unwrap();
    let unreadable = std::fs::read_dir(&locked).is_err();
    std::fs::remove_file(env.path("photos/sub/up")).unwrap();
    let run = undistort(&env, ["photos", "-r", "-o", "locked"]);
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    if unreadable {
        let run = run.failed();
        assert_contains(&run.stderr, "input: photos/locked: cannot read it: ");
        assert_contains(
            &run.stderr,
            "corrected 3 of 4 photo(s), 1 failed, and 1 problem",
        );
    }
}

#[test]
fn the_output_folder_is_never_an_input_folder_and_never_skipped_silently() {
    let env = photos(2);
    let run = undistort(&env, ["photos", "-o", "photos"]).failed();
    assert_contains(
        &run.stderr,
        "photos is both an input folder and the output folder",
    );
    assert_eq!(names(&env.path("photos")), ["p0.jpg", "p1.jpg"]);
    // The same folder by another name.
    let run = undistort(&env, ["photos", "-o", "photos/../photos/."]).failed();
    assert_contains(&run.stderr, "both an input folder and the output folder");
    // An output folder that holds the input folder (here: the current one) takes its photos;
    // before, every photo below it was skipped and the run said "corrected 0 of 0".
    let run = undistort(&env, ["photos", "-o", "."]).ok();
    assert_contains(&run.stderr, "corrected 2 of 2 photo(s)");
    assert!(env.path("p0.png").is_file() && env.path("p1.png").is_file());
    // An output folder inside the input folder is not read back.
    undistort(
        &env,
        ["photos", "-r", "-o", "photos/out", "--format", "jpeg"],
    )
    .ok();
    let run = undistort(
        &env,
        ["photos", "-r", "-o", "photos/out", "--format", "jpeg"],
    )
    .ok();
    assert_contains(
        &run.stderr,
        "corrected 0 of 2 photo(s), skipped 2 whose output exists",
    );
}

/// The name part a temporary file of this machine carries (as `lut` makes it).
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap_or_default()
        .trim()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_'))
        .collect()
}

#[test]
fn temporary_files_of_killed_runs_are_cleaned_up_by_the_next() {
    if !Path::new("/proc/self").exists() {
        eprintln!("skipped: no /proc to tell running processes");
        return;
    }
    let env = photos(1);
    // A run killed with SIGKILL mid-write leaves its temporary file.
    let child = env.spawn([
        "undistort",
        "street.lut",
        "photos",
        "-o",
        "out",
        "--fov",
        "120",
        "--radius",
        "1500",
        "--size",
        "3000x3000",
    ]);
    let mut child = child;
    wait_until("no temporary file appeared", || {
        has_partial(&env.path("out"))
    });
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        has_partial(&env.path("out")),
        "{:?}",
        names(&env.path("out"))
    );
    // One of another machine's (on a shared folder) and one of an older version: left alone,
    // and named.
    env.write("out/.lut-partial-elsewhere.42.aBcDeF", "another machine's");
    env.write("out/.lut-partial-Xy12Ab", "an older version's");
    let mut dead = format!(".lut-partial-{}.{}.QwErTy", host(), u32::MAX);
    env.write(&format!("out/{dead}"), "a process that is gone");
    let run = undistort(&env, ["photos", "-o", "out"]).ok();
    assert_contains(&run.stderr, "corrected 1 of 1 photo(s)");
    assert_contains(
        &run.stderr,
        "note: 2 temporary file(s) of another machine's",
    );
    assert_contains(&run.stderr, "out/.lut-partial-elsewhere.42.aBcDeF");
    assert_contains(&run.stderr, "out/.lut-partial-Xy12Ab");
    dead.insert_str(0, "out/");
    assert!(!env.path(&dead).exists());
    assert_eq!(
        names(&env.path("out")),
        [
            ".lut-partial-Xy12Ab",
            ".lut-partial-elsewhere.42.aBcDeF",
            "p0.png"
        ]
    );
}

#[test]
fn an_interrupted_export_leaves_no_part_of_its_set() {
    let env = photos(0);
    let args = [
        "export",
        "street.lut",
        "--for",
        "7220x4820",
        "--fov",
        "120",
        "--radius",
        "1500",
        "--size",
        "3000x3000",
        "-o",
        "maps/m",
    ];
    std::fs::create_dir(env.path("maps")).unwrap();
    // SIGHUP is a closed terminal or SSH connection.
    for (name, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let child = env.spawn(args);
        // Once the first file is being written, stop it.
        wait_until("no file was being written", || {
            has_partial(&env.path("maps"))
        });
        signal(&child, name);
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(code), "{stderr}");
        assert_contains(&stderr, "interrupted: stopped the work in progress");
        assert_eq!(names(&env.path("maps")), Vec::<String>::new());
    }
}

#[test]
fn an_interrupted_build_writes_nothing_and_stops_at_once() {
    let env = photos(0);
    // 63,561 samples: screening them takes seconds.
    env.lut([
        "samples",
        "--model",
        "equidistant",
        "--focal",
        "250",
        "--size",
        "800x600",
        "--step",
        "0.5x1",
        "-o",
        "many.csv",
    ])
    .ok();
    std::fs::write(env.path("rays.csv"), "phi_deg,theta_deg\n10,20\n").unwrap();
    // The commands that build a table from samples on the fly stop as promptly (they waited
    // for the build: the signal's message waited for stderr, which they held).
    let commands: [&[&str]; 3] = [
        &["build", "many.csv", "-o", "many.lut"],
        &["lookup", "many.csv", "rays.csv"],
        &[
            "undistort",
            "many.csv",
            "photos",
            "-o",
            "out",
            "--fov",
            "90",
            "--radius",
            "200",
        ],
    ];
    for args in commands {
        let child = env.spawn(args.iter().copied());
        std::thread::sleep(Duration::from_millis(300));
        let asked = Instant::now();
        signal(&child, "INT");
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(130), "{args:?}: {stderr}");
        // It stops at once, not after the screening.
        assert!(
            asked.elapsed() < Duration::from_millis(500),
            "{args:?}: {:?}",
            asked.elapsed()
        );
    }
    assert!(!env.path("many.lut").exists() && !env.path("out").exists());
    assert!(!has_partial(env.dir.path()));
}

#[test]
fn sigterm_and_sighup_stop_a_batch_and_a_slow_photo_is_not_waited_for() {
    let env = photos(3);
    // SIGHUP (the SSH connection closed) is handled as SIGTERM: a summary, no temporary file.
    for (name, code) in [("TERM", 143), ("HUP", 129)] {
        let child = env.spawn([
            "undistort",
            "street.lut",
            "photos",
            "-o",
            "out",
            "--jobs",
            "1",
            "--fov",
            "120",
            "--radius",
            "2500",
            "--size",
            "5000x5000",
            "--interp",
            "bicubic",
        ]);
        // Stop it while the first, slow photo is being written.
        wait_until("no output was being written", || {
            has_partial(&env.path("out"))
        });
        let asked = Instant::now();
        signal(&child, name);
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(code), "{stderr}");
        assert_contains(&stderr, "interrupted");
        assert!(
            asked.elapsed() < Duration::from_secs(10),
            "it took {:?} to stop",
            asked.elapsed()
        );
        assert!(
            !has_partial(&env.path("out")),
            "{:?}",
            names(&env.path("out"))
        );
    }
}

#[test]
fn sizes_and_threads_are_limited_before_anything_is_allocated() {
    let env = photos(1);
    let run = env
        .lut([
            "export",
            "street.lut",
            "--redistort",
            "--for",
            "72200x48200",
            "--fov",
            "100",
            "--radius",
            "300",
            "-o",
            "m",
        ])
        .failed();
    assert_eq!(run.status.code(), Some(1), "{}", run.stderr);
    assert_contains(
        &run.stderr,
        "--for 72200x48200: 3480.0 megapixels, more than the 268.4 megapixels",
    );
    let run = undistort(&env, ["photos", "-o", "out", "--jobs", "65535"]).failed();
    assert_contains(&run.stderr, "--jobs 65535: at most ");
    assert!(!env.path("out").exists());
}

#[test]
fn photos_are_refused_by_their_header_before_they_are_read() {
    let env = photos(0);
    // A 3 GB file (sparse: it takes no disk) that starts as the street photo does.
    let jpeg = std::fs::read(asset("samyang-12mm/street.jpg")).unwrap();
    let big = env.write("big.jpg", &jpeg);
    std::fs::File::options()
        .write(true)
        .open(&big)
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    // A 3 GB file of nothing named as a photo.
    let zeros = env.write("zeros.jpg", "");
    std::fs::File::options()
        .write(true)
        .open(&zeros)
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    let run = undistort(&env, ["big.jpg", "zeros.jpg", "/dev/zero", "-o", "out"]).failed();
    assert_contains(
        &run.stderr,
        "failed: big.jpg: the file holds 3072 MB, more than a 722x482 photo can take",
    );
    assert_contains(
        &run.stderr,
        "failed: zeros.jpg: not an image in a format `lut` reads",
    );
    assert_contains(&run.stderr, "failed: /dev/zero: not a regular file");
    // A photo through a real pipe still works.
    let mut child = Command::new(env!("CARGO_BIN_EXE_lut"))
        .args(["undistort", "street.lut", "/dev/stdin", "-o", "piped"])
        .args(VIEW)
        .current_dir(env.dir.path())
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    std::io::Write::write_all(&mut stdin, &jpeg).unwrap();
    drop(stdin);
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(names(&env.path("piped")), ["stdin.png"]);
}

#[test]
fn messages_are_short_single_lines_said_once() {
    let env = photos(1);
    // A 1 MB line is quoted by its start.
    let line = "7".repeat(1 << 20);
    env.write(
        "long.csv",
        format!("phi_deg,theta_deg,x,y\n10,20,{line}x,5\n"),
    );
    let run = env.lut(["build", "long.csv", "-o", "t.lut"]).failed();
    assert!(run.stderr.len() < 300, "{} bytes", run.stderr.len());
    assert_contains(&run.stderr, "(1048577 characters)");
    // A damaged PNG: the decoder's reason once, on one line.
    let mut png = Vec::new();
    image::open(asset("samyang-12mm/street.jpg"))
        .unwrap()
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    png[60..200].fill(0x55);
    env.write("damaged.png", &png);
    let run = undistort(&env, ["damaged.png", "-o", "out"]).failed();
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(lines.len(), 2, "{}", run.stderr);
    let reason = lines[1]
        .strip_prefix("  failed: damaged.png: cannot decode the image: ")
        .unwrap_or_else(|| panic!("{}", run.stderr));
    assert!(!reason.is_empty());
    for part in reason.split(": ") {
        assert_eq!(reason.matches(part).count(), 1, "repeated: {reason}");
    }
}

#[test]
fn standard_output_errors_say_it_was_standard_output() {
    let env = photos(0);
    let output = Command::new(env!("CARGO_BIN_EXE_lut"))
        .args(["build", "samyang.csv", "-o", "t2.lut"])
        .current_dir(env.dir.path())
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    assert_contains(
        &String::from_utf8_lossy(&output.stderr),
        "error: cannot write to standard output: No space left on device",
    );
    // A device, pipe or socket is never replaced by an output.
    let fifo = env.path("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let run = env.lut(["build", "samyang.csv", "-o", "fifo"]).failed();
    assert_contains(&run.stderr, "cannot write fifo: it is not a regular file");
    assert!(!std::fs::metadata(&fifo).unwrap().is_file());
}

#[test]
fn questionable_input_is_said_or_refused() {
    let env = photos(0);
    // No `# image:` line: the table is unscaled, and build says so.
    let text = asset_text("fc-e8-samples.csv").replace("# image: 400x400", "");
    env.write("nosize.csv", text);
    let run = env.lut(["build", "nosize.csv", "-o", "n.lut"]).ok();
    assert_contains(&run.stdout, "note: nosize.csv declares no image size");
    // Pixels all on one row are not a lens's samples.
    let mut rows = String::from("# image: 400x400\nphi_deg,theta_deg,x,y\n");
    for phi in (0..90).step_by(10) {
        for theta in (0..360).step_by(30) {
            rows += &format!("{phi},{theta},{},200\n", 200 + phi);
        }
    }
    env.write("row.csv", rows);
    let run = env.lut(["build", "row.csv", "-o", "r.lut"]).failed();
    assert_contains(&run.stderr, "lie on one line of the image");
    // An angle of 1e308 degrees.
    let run = undistort(&env, ["x.jpg", "-o", "out", "--yaw", "1e308"]).failed();
    assert_contains(
        &run.stderr,
        "--yaw/--pitch/--roll: orientation yaw 1e308 / pitch 0.0",
    );
    assert_contains(&run.stderr, "each angle must be within -360..360");
}

#[test]
fn lookup_reads_standard_input_and_build_can_skip_screening() {
    let env = photos(0);
    let mut child = Command::new(env!("CARGO_BIN_EXE_lut"))
        .args(["lookup", "street.lut", "-"])
        .current_dir(env.dir.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    std::io::Write::write_all(&mut stdin, b"phi_deg,theta_deg\n0,0\n").unwrap();
    drop(stdin);
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.starts_with("phi_deg,theta_deg,x,y\n0,0,"),
        "{stdout}"
    );
    // --keep-outliers keeps the FC-E8's three slips in the table without screening for them.
    env.copy_asset("fc-e8-samples.csv", "fc-e8.csv");
    let run = env
        .lut([
            "build",
            "fc-e8.csv",
            "-o",
            "kept.lut",
            "--keep-outliers",
            "--smoothing",
            "0",
        ])
        .ok();
    assert_contains(&run.stdout, "outliers: not screened (--keep-outliers)");
    assert!(!run.stdout.contains("leave-one-out"), "{}", run.stdout);
    // The slip of line 105 (phi 30, theta 300 -> (232, 267)) is in it, so the table, not
    // smoothed, passes through it.
    env.write("slip.csv", "phi_deg,theta_deg\n30,300\n");
    let run = env.lut(["lookup", "kept.lut", "slip.csv"]).ok();
    let pixel: Vec<f64> = run
        .stdout
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(2)
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (pixel[0] - 232.0).abs() < 0.01 && (pixel[1] - 267.0).abs() < 0.01,
        "{pixel:?}"
    );
}

#[test]
fn two_batches_into_one_folder_write_each_output_once_and_never_mix() {
    // Neither has --overwrite: an output the other wrote after this one looked is kept.
    let env = photos(24);
    let spawn = |fill: &str| {
        env.spawn(
            [
                "undistort",
                "street.lut",
                "photos",
                "-o",
                "out",
                "-j",
                "1",
                "--fill",
                fill,
            ]
            .into_iter()
            .chain(VIEW),
        )
    };
    let (red, blue) = (spawn("255,0,0"), spawn("0,0,255"));
    let (red, blue) = (
        red.wait_with_output().unwrap(),
        blue.wait_with_output().unwrap(),
    );
    let corrected = |out: &std::process::Output| -> usize {
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stderr);
        let n = text
            .split("corrected ")
            .nth(1)
            .and_then(|t| t.split(' ').next())
            .unwrap_or_else(|| panic!("no summary in {text}"));
        n.parse().unwrap()
    };
    // Each photo was corrected by one run (and skipped by the other), not by both.
    assert_eq!(corrected(&red) + corrected(&blue), 24);
    assert_eq!(names(&env.path("out")).len(), 24);
    assert!(!has_partial(&env.path("out")));
}

#[test]
fn corrupt_jpeg_data_is_a_failure_not_garbage() {
    // Damage that the decoder turned into garbage below it, rc 0, while ffmpeg reports errors.
    let env = photos(1);
    let jpeg = std::fs::read(asset("samyang-12mm/street.jpg")).unwrap();
    // The frame header and the scan's start, by walking the segments (an EXIF thumbnail has
    // markers of its own).
    let (mut at, mut sof) = (2, 0);
    let scan = loop {
        let length = usize::from(u16::from_be_bytes([jpeg[at + 2], jpeg[at + 3]]));
        match jpeg[at + 1] {
            0xC0 => sof = at,
            0xDA => break at + 2 + length,
            _ => {}
        }
        at += 2 + length;
    };
    let damaged = |name: &str, change: &dyn Fn(&mut Vec<u8>)| {
        let mut bytes = jpeg.clone();
        change(&mut bytes);
        env.write(name, bytes);
    };
    // Single bit flips (ffmpeg reports both): a coefficient run past its block, a code that
    // is no Huffman code.
    damaged("overrun.jpg", &|b| b[146_148] ^= 2);
    damaged("code.jpg", &|b| b[169_907] ^= 8);
    damaged("zeroed.jpg", &|b| {
        let at = scan + (b.len() - scan) / 3;
        b[at..at + 8192].fill(0);
    });
    // The header claims twice the rows the scan holds.
    damaged("tall.jpg", &|b| {
        let height = u16::from_be_bytes([b[sof + 5], b[sof + 6]]);
        b[sof + 5..sof + 7].copy_from_slice(&(2 * height).to_be_bytes());
    });
    let damaged_names = ["overrun.jpg", "code.jpg", "zeroed.jpg", "tall.jpg"];
    let run = undistort(
        &env,
        damaged_names
            .into_iter()
            .chain(["photos/p0.jpg", "-o", "out"]),
    )
    .failed();
    assert_contains(&run.stderr, "corrected 1 of 5 photo(s), 4 failed");
    for (name, why) in damaged_names.iter().zip([
        "coefficients past the end of a block",
        "an invalid Huffman code",
        "coefficients past the end of a block",
        "the data ends after 2806 of 5566 MCUs",
    ]) {
        assert_contains(
            &run.stderr,
            &format!("failed: {name}: corrupt JPEG data at byte "),
        );
        assert_contains(&run.stderr, why);
    }
    assert_eq!(names(&env.path("out")), ["p0.png"]);
}
