//! `lut undistort` as a batch tool, run as a user would: folders, patterns, lists, shards,
//! naming, skipping, formats, bad inputs, full and read-only disks, and Ctrl-C.

use crate::util::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The view every test here asks for: small, so that the tests are quick.
const VIEW: [&str; 6] = ["--fov", "100", "--radius", "80", "--size", "200x150"];

/// A folder with the street photo's table built, and `photos` copies of the photo laid out
/// as `shoot/day1/a.jpg`, `shoot/day1/b.jpg`, `shoot/day2/c.jpg`, ...
fn shoot(photos: usize) -> TestEnv {
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    env.lut(["build", "samyang.csv", "-o", "street.lut"]).ok();
    for i in 0..photos {
        let name = format!("shoot/day{}/{}.jpg", i / 2 + 1, (b'a' + i as u8) as char);
        env.write(
            &name,
            std::fs::read(asset("samyang-12mm/street.jpg")).unwrap(),
        );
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

/// Every file under `dir`, as paths relative to it, sorted.
fn tree(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                found.push(path.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    found.sort();
    found
}

#[test]
fn folders_keep_their_tree_and_existing_outputs_are_skipped() {
    let env = shoot(3);
    // Without --recursive a folder of folders has no photos, and says where they are.
    let run = undistort(&env, ["shoot", "-o", "out"]).failed();
    assert_contains(&run.stderr, "shoot: the folder has no photos");
    assert_contains(&run.stderr, "--recursive looks through");

    let run = undistort(&env, ["shoot", "-r", "-o", "out", "--suffix", "_rect"]).ok();
    assert_contains(&run.stderr, "corrected 3 of 3 photo(s), in ");
    assert_eq!(
        tree(&env.path("out")),
        ["day1/a_rect.png", "day1/b_rect.png", "day2/c_rect.png"]
    );
    let first = std::fs::read(env.path("out/day1/a_rect.png")).unwrap();

    // A second run skips what exists, and says how to replace it.
    std::fs::remove_file(env.path("out/day2/c_rect.png")).unwrap();
    let run = undistort(
        &env,
        ["shoot", "-r", "-o", "out", "--suffix", "_rect", "-v"],
    )
    .ok();
    assert_contains(
        &run.stderr,
        "corrected 1 of 3 photo(s), skipped 2 whose output exists (--overwrite replaces them)",
    );
    assert_contains(&run.stderr, "skipped, out/day1/a_rect.png exists");
    assert_contains(&run.stderr, "shoot/day2/c.jpg -> out/day2/c_rect.png");
    let run = undistort(
        &env,
        [
            "shoot",
            "-r",
            "-o",
            "out",
            "--suffix",
            "_rect",
            "--overwrite",
        ],
    )
    .ok();
    assert_contains(&run.stderr, "corrected 3 of 3 photo(s), in ");
    assert_eq!(
        std::fs::read(env.path("out/day1/a_rect.png")).unwrap(),
        first
    );

    // An output folder inside the input folder is not read back as input.
    let run = undistort(&env, ["shoot", "-r", "-o", "shoot/corrected"]).ok();
    assert_contains(&run.stderr, "corrected 3 of 3 photo(s)");
    let run = undistort(&env, ["shoot", "-r", "-o", "shoot/corrected"]).ok();
    assert_contains(&run.stderr, "corrected 0 of 3 photo(s), skipped 3");
}

#[test]
fn patterns_lists_and_shards_share_one_batch() {
    let env = shoot(5);
    // A pattern keeps the path below its leading folders.
    let run = undistort(&env, ["shoot/*/?.jpg", "-o", "by-pattern"]).ok();
    assert_contains(&run.stderr, "corrected 5 of 5 photo(s)");
    assert_eq!(
        tree(&env.path("by-pattern")),
        [
            "day1/a.png",
            "day1/b.png",
            "day2/c.png",
            "day2/d.png",
            "day3/e.png"
        ]
    );
    let run = undistort(&env, ["shoot/*/*.png", "-o", "x"]).failed();
    assert_contains(&run.stderr, "shoot/*/*.png: the pattern matches no photos");

    // A list keeps relative paths as written; three shards of it cover it exactly once.
    let list = "# made by find\nshoot/day3/e.jpg\nshoot/day1/a.jpg\n\nshoot/day2/c.jpg\r\nshoot/day2/d.jpg\n";
    env.write("list.txt", list);
    let mut seen = Vec::new();
    for k in 0..3 {
        let shard = format!("{k}/3");
        let run = undistort(
            &env,
            [
                "--files-from",
                "list.txt",
                "--shard",
                &shard,
                "-o",
                "sharded",
            ],
        )
        .ok();
        let expected = [2, 1, 1][k];
        assert_contains(
            &run.stderr,
            &format!("corrected {expected} of {expected} photo(s)"),
        );
        let now = tree(&env.path("sharded"));
        assert_eq!(now.len(), seen.len() + expected, "{now:?}");
        seen = now;
    }
    assert_eq!(
        seen,
        [
            "shoot/day1/a.png",
            "shoot/day2/c.png",
            "shoot/day2/d.png",
            "shoot/day3/e.png"
        ]
    );
    // The first shard of four took the list's first and fifth... here: e.jpg only.
    let run = undistort(
        &env,
        [
            "--files-from",
            "list.txt",
            "--shard",
            "0/4",
            "-o",
            "four",
            "-v",
        ],
    )
    .ok();
    assert_contains(&run.stderr, "shoot/day3/e.jpg -> four/shoot/day3/e.png");
    assert_eq!(tree(&env.path("four")), ["shoot/day3/e.png"]);

    // The list can come from standard input, and the outputs are those of named files.
    let mut child = Command::new(env!("CARGO_BIN_EXE_lut"))
        .args([
            "undistort",
            "street.lut",
            "--files-from",
            "-",
            "-o",
            "stdin",
        ])
        .args(VIEW)
        .current_dir(env.dir.path())
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"shoot/day1/b.jpg\n")
        .unwrap();
    assert!(child.wait_with_output().unwrap().status.success());
    assert_eq!(tree(&env.path("stdin")), ["shoot/day1/b.png"]);
    assert_eq!(
        std::fs::read(env.path("stdin/shoot/day1/b.png")).unwrap(),
        std::fs::read(env.path("by-pattern/day1/b.png")).unwrap()
    );

    let run = undistort(&env, ["shoot", "--shard", "3/3", "-o", "x"]);
    assert_eq!(run.status.code(), Some(1));
    assert_contains(&run.stderr, "--shard 3/3: expected K/N with 0 <= K < N");
}

#[test]
fn threads_change_nothing_in_the_outputs() {
    let env = shoot(4);
    undistort(&env, ["shoot", "-r", "-o", "one", "--jobs", "1"]).ok();
    undistort(&env, ["shoot", "-r", "-o", "two", "--jobs", "2"]).ok();
    for name in tree(&env.path("one")) {
        assert_eq!(
            std::fs::read(env.path(&format!("one/{name}"))).unwrap(),
            std::fs::read(env.path(&format!("two/{name}"))).unwrap(),
            "{name}"
        );
    }
    assert_eq!(tree(&env.path("one")).len(), 4);
}

#[test]
fn formats_quality_and_bit_depth() {
    let env = shoot(1);
    let photo = image::open(env.path("shoot/day1/a.jpg")).unwrap();
    image::DynamicImage::ImageRgb16(photo.to_rgb16())
        .save(env.path("deep.png"))
        .unwrap();
    undistort(&env, ["deep.png", "-o", "tiff", "--format", "tiff"]).ok();
    let tiff = image::open(env.path("tiff/deep.tiff")).unwrap();
    assert_eq!(tiff.color(), image::ColorType::Rgb16);

    undistort(&env, ["deep.png", "-o", "webp", "--format", "webp"]).ok();
    let webp = image::open(env.path("webp/deep.webp")).unwrap();
    assert_eq!(webp.color(), image::ColorType::Rgb8);
    // WebP is lossless: the same pixels as the 16-bit TIFF, brought to 8 bits.
    assert_eq!(webp.to_rgb8(), tiff.to_rgb8());

    undistort(
        &env,
        [
            "deep.png",
            "-o",
            "q30",
            "--format",
            "jpeg",
            "--quality",
            "30",
        ],
    )
    .ok();
    undistort(
        &env,
        [
            "deep.png",
            "-o",
            "q95",
            "--format",
            "jpeg",
            "--quality",
            "95",
        ],
    )
    .ok();
    let size = |p: &str| std::fs::metadata(env.path(p)).unwrap().len();
    assert!(size("q30/deep.jpg") * 2 < size("q95/deep.jpg"));
    let q95 = image::open(env.path("q95/deep.jpg")).unwrap().to_rgb8();
    let mean_diff = differences(&q95, &tiff.to_rgb8()).mean;
    assert!(
        mean_diff < 3.0,
        "JPEG q95 differs by {mean_diff} grey levels"
    );

    let run = undistort(&env, ["deep.png", "-o", "x", "--quality", "50"]);
    assert_eq!(run.status.code(), Some(1));
    assert_contains(&run.stderr, "--quality applies to JPEG");
    let run = undistort(&env, ["deep.png", "-o", "x", "--quality", "0"]);
    assert_eq!(run.status.code(), Some(2));
    assert_contains(&run.stderr, "--quality");
}

#[test]
fn every_bad_input_is_named_and_the_batch_goes_on() {
    let env = shoot(3);
    std::fs::create_dir(env.path("empty")).unwrap();
    env.write("notes.jpg", "this is a text file, not a photo");
    let png = {
        let mut bytes = Vec::new();
        image::open(env.path("shoot/day1/a.jpg"))
            .unwrap()
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .unwrap();
        bytes
    };
    env.write("truncated.png", &png[..png.len() / 2]);
    let jpeg = std::fs::read(env.path("shoot/day1/a.jpg")).unwrap();
    env.write("cut.jpg", &jpeg[..600]);
    // `out/day2` is a file, so the photo that belongs there cannot be written.
    env.write("out/day2", "in the way");
    let run = undistort(
        &env,
        [
            "missing.jpg",
            "empty",
            "notes.jpg",
            "truncated.png",
            "cut.jpg",
            "shoot/day1/a.jpg",
            "shoot/day2/c.jpg",
            "-o",
            "out",
        ],
    )
    .failed();
    // Six photos (corrected or failed) and one input that names none: the counts add up.
    assert_contains(
        &run.stderr,
        "corrected 2 of 6 photo(s), 4 failed, and 1 problem(s) with the inputs, in ",
    );
    assert_contains(&run.stderr, "input: empty: the folder has no photos");
    assert_contains(
        &run.stderr,
        "failed: missing.jpg: cannot open: No such file",
    );
    assert_contains(
        &run.stderr,
        "failed: notes.jpg: not an image in a format `lut` reads",
    );
    assert_contains(
        &run.stderr,
        "failed: truncated.png: cannot decode the image",
    );
    assert_contains(&run.stderr, "failed: cut.jpg: cannot decode the image");
    assert_eq!(tree(&env.path("out")), ["a.png", "c.png", "day2"]);

    // A folder's photo that cannot be written: the folder in the way is named.
    let run = undistort(&env, ["shoot", "-r", "-o", "out"]).failed();
    assert_contains(
        &run.stderr,
        "failed: shoot/day2/c.jpg: cannot create the folder out/day2",
    );
    assert_eq!(tree(&env.path("out/day1")), ["a.png", "b.png"]);

    // Photos above the pixel limit are refused before they are decoded.
    let run = undistort(&env, ["shoot/day1", "-o", "big", "--max-megapixels", "0.3"]).failed();
    assert_contains(
        &run.stderr,
        "failed: shoot/day1/a.jpg: the image is 722x482 (0.35 megapixels), more than the \
         limit of 0.3 megapixels (--max-megapixels)",
    );
    assert!(tree(&env.path("big")).is_empty());
}

/// Runs `script` with `sh` in a private mount namespace (as root of a user namespace), so
/// that it can mount a small or read-only tmpfs; `None` if this machine does not allow it.
fn in_private_mount(env: &TestEnv, script: &str) -> Option<std::process::Output> {
    let probe = Command::new("unshare")
        .args(["-rm", "sh", "-c", "mount -t tmpfs tmpfs /mnt"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: this machine does not allow a private tmpfs (unshare -rm)");
        return None;
    }
    Some(
        Command::new("unshare")
            .args(["-rm", "sh", "-c", script])
            .env("LUT", env!("CARGO_BIN_EXE_lut"))
            .current_dir(env.dir.path())
            .output()
            .unwrap(),
    )
}

#[test]
fn a_full_or_read_only_disk_leaves_no_partial_output() {
    let env = shoot(4);
    std::fs::create_dir_all(env.path("small")).unwrap();
    std::fs::create_dir_all(env.path("kept")).unwrap();
    // Each output is a 600x600 PNG of about 0.5 MB; the disk holds about two.
    let script = "mount -t tmpfs -o size=1200k tmpfs small && \
        $LUT undistort street.lut shoot -r -o small --jobs 1 --fov 100 --radius 300 --size 600x600; \
        echo \"status $?\"; ls -A small small/*; cp -r small/. kept/";
    let Some(output) = in_private_mount(&env, script) else {
        return;
    };
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_contains(&stdout, "status 1");
    assert_contains(&stderr, "No space left on device");
    let written = tree(&env.path("kept"));
    assert!(!written.is_empty() && written.len() < 4, "{written:?}");
    for name in &written {
        assert!(!name.contains(".lut-partial"), "{stdout}");
        // Whatever was written is whole.
        let photo = image::open(env.path(&format!("kept/{name}"))).unwrap();
        assert_eq!((photo.width(), photo.height()), (600, 600));
    }
    assert_contains(
        &stderr,
        &format!("corrected {} of 4 photo(s)", written.len()),
    );

    let script = "mount -t tmpfs -o ro tmpfs small && \
        $LUT undistort street.lut shoot/day1/a.jpg -o small --fov 100 --radius 80";
    let output = in_private_mount(&env, script).unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert_contains(&stderr, "cannot write small/a.png: read-only filesystem");
}

#[test]
fn ctrl_c_stops_cleanly_between_photos() {
    let env = shoot(0);
    for i in 0..40 {
        env.copy_asset("samyang-12mm/street.jpg", &format!("p{i:02}.jpg"));
    }
    let child = Command::new(env!("CARGO_BIN_EXE_lut"))
        .args(["undistort", "street.lut", ".", "-o", "out", "--jobs", "1"])
        .args(["--fov", "120", "--radius", "900", "--size", "1800x1800"])
        .args(["--interp", "bicubic"])
        .current_dir(env.dir.path())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while tree_or_empty(&env.path("out"))
        .iter()
        .filter(|n| n.ends_with(".png"))
        .count()
        < 2
    {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no output appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    let written = tree(&env.path("out"));
    assert!(written.len() >= 2 && written.len() < 40, "{written:?}");
    for name in &written {
        assert!(!name.starts_with(".lut-partial"), "left behind: {name}");
        let photo = image::open(env.path(&format!("out/{name}"))).unwrap();
        assert_eq!((photo.width(), photo.height()), (1800, 1800));
    }
    assert_contains(
        &stderr,
        &format!("corrected {} of 40 photo(s)", written.len()),
    );
    assert_contains(
        &stderr,
        &format!(
            "interrupted: {} photo(s) not corrected; nothing of them was written",
            40 - written.len()
        ),
    );
}

fn tree_or_empty(dir: &Path) -> Vec<String> {
    if dir.is_dir() { tree(dir) } else { Vec::new() }
}

#[test]
fn gpu_corrects_like_the_cpu_and_refuses_sixteen_bit_photos() {
    let env = shoot(2);
    let run = undistort(&env, ["shoot", "-r", "-o", "gpu", "--gpu", "-v"]);
    if run.status.code() != Some(0)
        && run.stderr.contains("no GPU adapter")
        && std::env::var_os("LUT_REQUIRE_TEST_TOOLS").is_none()
    {
        eprintln!("skipped: {}", run.stderr.trim());
        return;
    }
    let run = run.ok();
    assert_contains(&run.stderr, "correcting on ");
    undistort(&env, ["shoot", "-r", "-o", "cpu"]).ok();
    for name in ["day1/a.png", "day1/b.png"] {
        let gpu = image::open(env.path(&format!("gpu/{name}")))
            .unwrap()
            .to_rgb8();
        let cpu = image::open(env.path(&format!("cpu/{name}")))
            .unwrap()
            .to_rgb8();
        let max = differences(&gpu, &cpu).max;
        // The GPU evaluates the table in f32 at every pixel, a few thousandths of a pixel from
        // the CPU's map: now and then a level apart, never more than two.
        assert!(max <= 2, "{name}: the GPU differs by {max} levels");
    }
    // A 16-bit photo is refused with --gpu, by name, and the others are still corrected.
    let photo = image::open(env.path("shoot/day1/a.jpg")).unwrap();
    image::DynamicImage::ImageRgb16(photo.to_rgb16())
        .save(env.path("shoot/day1/deep.png"))
        .unwrap();
    let run = undistort(&env, ["shoot", "-r", "-o", "gpu2", "--gpu"]);
    assert_eq!(run.status.code(), Some(1));
    assert_contains(&run.stderr, "deep.png");
    assert_contains(
        &run.stderr,
        "--gpu corrects 8-bit photos; this one is Rgb16",
    );
    assert_eq!(tree(&env.path("gpu2")), ["day1/a.png", "day1/b.png"]);
}
