//! The soak test: a batch of small photos with damaged ones among them, killed at random points
//! (SIGKILL, SIGINT or SIGTERM) and restarted until a run completes. At the end every good photo
//! is corrected exactly once (an output, once there, is never written again), every damaged one
//! is reported, no temporary file is left anywhere, and the peak memory of a run does not grow
//! with the batch. CI runs 300 photos and 8 kills; `scripts/soak.sh` runs 2,000 and 40
//! (`LUT_SOAK_PHOTOS`, `LUT_SOAK_KILLS`, `LUT_SOAK_SEED`).

use crate::util::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::collections::HashMap;
use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

fn setting(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Every `BAD_EVERY`-th photo is damaged, in one of four ways.
const BAD_EVERY: usize = 23;

/// Writes the batch: `n` photos of 180x120 (the street table's aspect ratio), each different;
/// returns the names of the damaged ones.
fn batch(env: &TestEnv, n: usize) -> Vec<String> {
    let mut bad = Vec::new();
    for i in 0..n {
        let photo = image::RgbImage::from_fn(180, 120, |x, y| {
            image::Rgb([
                (x as usize + i) as u8,
                (y as usize * 2 + i / 7) as u8,
                (i * 13) as u8,
            ])
        });
        let mut png = Vec::new();
        image::DynamicImage::ImageRgb8(photo)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        if i % BAD_EVERY == BAD_EVERY - 1 {
            let (name, bytes): (String, Vec<u8>) = match (i / BAD_EVERY) % 4 {
                0 => (format!("p{i:04}.png"), png[..png.len() / 2].to_vec()),
                1 => (format!("p{i:04}.png"), b"not a photo".to_vec()),
                2 => (format!("p{i:04}.png"), Vec::new()),
                _ => {
                    let jpeg = std::fs::read(asset("samyang-12mm/street.jpg")).unwrap();
                    (format!("p{i:04}.jpg"), jpeg[..jpeg.len() * 3 / 4].to_vec())
                }
            };
            env.write(&format!("photos/{name}"), bytes);
            bad.push(name);
        } else {
            env.write(&format!("photos/p{i:04}.png"), png);
        }
    }
    bad
}

/// One run of the batch into `out`; `stop` sends a signal after a delay. Returns the exit code
/// (None if killed), its standard error and its peak resident memory (kB, from /proc).
fn run(
    env: &TestEnv,
    input: &str,
    out: &str,
    stop: Option<(Duration, &str)>,
) -> (Option<i32>, String, u64) {
    let child = Command::new(env!("CARGO_BIN_EXE_lut"))
        .args(["undistort", "street.lut", input, "-o", out, "--jobs", "2"])
        .args(["--format", "jpeg", "--quality", "85"])
        .args(["--fov", "100", "--radius", "60", "--size", "120x90"])
        .current_dir(env.dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let peak = Arc::new(AtomicU64::new(0));
    let watching = {
        let peak = Arc::clone(&peak);
        std::thread::spawn(move || {
            // VmHWM is the process's high-water mark so far: the last one read is its peak.
            while let Ok(status) = std::fs::read_to_string(format!("/proc/{pid}/status")) {
                if let Some(kb) = status
                    .lines()
                    .find_map(|l| l.strip_prefix("VmHWM:"))
                    .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
                {
                    peak.fetch_max(kb, Ordering::SeqCst);
                }
                std::thread::sleep(Duration::from_millis(2));
            }
        })
    };
    if let Some((after, name)) = stop {
        std::thread::sleep(after);
        let _ = Command::new("kill")
            .args([&format!("-{name}"), &pid.to_string()])
            .status();
    }
    let output = child.wait_with_output().unwrap();
    watching.join().unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
        peak.load(Ordering::SeqCst),
    )
}

/// Every file under `dir` (relative name -> inode and modification time).
fn files(dir: &Path) -> HashMap<String, (u64, i64, i64)> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| {
                    let m = e.metadata().unwrap();
                    let name = e.file_name().to_string_lossy().into_owned();
                    (name, (m.ino(), m.mtime(), m.mtime_nsec()))
                })
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_batch_killed_and_restarted_until_done_corrects_every_photo_once() {
    if !Path::new("/proc/self/status").exists() {
        eprintln!("skipped: the soak test reads memory from /proc");
        return;
    }
    let photos = setting("LUT_SOAK_PHOTOS", 300) as usize;
    let kills = setting("LUT_SOAK_KILLS", 8);
    let seed = setting("LUT_SOAK_SEED", 2026);
    let mut rng = StdRng::seed_from_u64(seed);
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    env.lut(["build", "samyang.csv", "-o", "street.lut"]).ok();
    let bad = batch(&env, photos);
    let good: Vec<String> = (0..photos)
        .map(|i| format!("p{i:04}.jpg"))
        .filter(|out| {
            !bad.iter()
                .any(|b| b.trim_end_matches(".png").trim_end_matches(".jpg") == &out[..5])
        })
        .collect();

    // The peak memory of a run over a small part of the batch, to compare with.
    std::fs::create_dir(env.path("few")).unwrap();
    for name in good.iter().take(40) {
        let photo = name.replace(".jpg", ".png");
        std::fs::copy(
            env.path(&format!("photos/{photo}")),
            env.path(&format!("few/{photo}")),
        )
        .unwrap();
    }
    let timed = Instant::now();
    let (code, stderr, few_peak) = run(&env, "few", "few-out", None);
    assert_eq!(code, Some(0), "{stderr}");
    let few_time = timed.elapsed();
    // A run that has nothing to do (its outputs exist): the start-up a stop can fall in.
    let timed = Instant::now();
    run(&env, "few", "few-out", None);
    let startup = timed.elapsed();
    let per_photo = few_time.saturating_sub(startup) / 40;

    let started = Instant::now();
    let (mut runs, mut stopped, mut peak) = (0, 0, 0);
    let mut seen: HashMap<String, (u64, i64, i64)> = HashMap::new();
    let final_stderr = loop {
        runs += 1;
        // A stop at a random moment of what the run has left to do.
        let left = good.len().saturating_sub(seen.len()) as u32;
        let stop = (runs <= kills).then(|| {
            let signal = ["KILL", "KILL", "INT", "TERM"][rng.random_range(0..4)];
            let length = startup + per_photo * left;
            (length.mul_f64(rng.random_range(0.05..1.0)), signal)
        });
        let (code, stderr, run_peak) = run(&env, "photos", "out", stop);
        if matches!(code, None | Some(130) | Some(143)) {
            stopped += 1;
        }
        peak = peak.max(run_peak);
        let now = files(&env.path("out"));
        // An output, once there, is never written again (reruns skip it): corrected once.
        for (name, id) in &seen {
            if !name.starts_with(".lut-partial-") {
                assert_eq!(
                    now.get(name),
                    Some(id),
                    "{name} was written again (run {runs})"
                );
            }
        }
        for name in now.keys() {
            let photo = name.trim_end_matches(".jpg");
            assert!(
                name.starts_with(".lut-partial-") || !bad.iter().any(|b| b.starts_with(photo)),
                "{name}: a damaged photo has an output"
            );
        }
        seen = now;
        match code {
            // A run that was not stopped, or finished before its signal: failures are the bad
            // photos.
            Some(1) if !stderr.contains("interrupted") => break stderr,
            Some(0) => panic!("the damaged photos were not reported:\n{stderr}"),
            _ => {}
        }
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "no run completed in ten minutes"
        );
    };

    let mut outputs: Vec<String> = seen.into_keys().collect();
    outputs.sort();
    assert_eq!(outputs, good, "outputs left after {runs} runs");
    for name in &good {
        let photo = image::open(env.path(&format!("out/{name}"))).unwrap();
        assert_eq!((photo.width(), photo.height()), (120, 90), "{name}");
    }
    for name in &bad {
        assert_contains(&final_stderr, &format!("failed: photos/{name}: "));
    }
    assert_contains(&final_stderr, &format!("{} failed, in ", bad.len()));
    // Memory is flat: a run over the whole batch peaks near one over 40 photos.
    assert!(
        peak < few_peak * 3 / 2 + 16_384,
        "peak {peak} kB over {photos} photos, {few_peak} kB over 40"
    );
    eprintln!(
        "soak: {photos} photos ({} damaged), {runs} runs ({stopped} stopped), seed {seed}: every \
         good photo corrected once, peak {} MB (40 photos: {} MB), {:.1} s",
        bad.len(),
        peak / 1024,
        few_peak / 1024,
        started.elapsed().as_secs_f64()
    );
}
