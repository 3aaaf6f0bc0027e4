//! Clips through `lut undistort`: frames, timestamps, audio and rotation kept, a frame of the
//! corrected clip as the photo path corrects it, a moving view that turns the right way, Ctrl-C
//! and damaged clips, and a missing ffmpeg. The clips are made here with ffmpeg from the street
//! photo of the Samyang 12 mm (its real lens and table), with changing noise in every frame so
//! that the encoder has work to do.

use crate::util::*;
use image::RgbImage;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// The corrected view of these tests.
const VIEW: [&str; 6] = ["--fov", "120", "--radius", "320", "--size", "640x480"];

fn run(command: &mut Command) -> Vec<u8> {
    let output = command.output().expect("the tool runs");
    assert!(
        output.status.success(),
        "{command:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output.stdout
}

fn ffmpeg_in(env: &TestEnv) -> Command {
    let mut command = Command::new("ffmpeg");
    command
        .args(["-v", "error", "-y", "-nostdin"])
        .current_dir(env.dir.path());
    command
}

/// A folder with the lens' table (`street.lut`) and `clip.mp4`: 2 s at 10 frames a second of
/// the street photo (722x482), with a tone as AAC audio.
fn clip() -> Option<TestEnv> {
    if !ffmpeg() {
        return None;
    }
    let env = TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "samyang.csv");
    env.lut(["build", "samyang.csv", "-o", "street.lut"]).ok();
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    run(ffmpeg_in(&env).args([
        "-loop",
        "1",
        "-i",
        "street.jpg",
        "-f",
        "lavfi",
        "-i",
        "sine=frequency=440:sample_rate=48000",
        "-t",
        "2",
        "-r",
        "10",
        "-vf",
        "noise=alls=6:allf=t",
        "-c:v",
        "libx264",
        "-crf",
        "12",
        "-pix_fmt",
        "yuv420p",
        "-c:a",
        "aac",
        "clip.mp4",
    ]));
    Some(env)
}

/// Corrects `inputs` into `out` with the view of these tests and `more` flags.
fn undistort(env: &TestEnv, inputs: &[&str], out: &str, more: &[&str]) -> Run {
    let mut args = vec!["undistort", "street.lut"];
    args.extend(inputs);
    args.extend(["-o", out]);
    args.extend(VIEW);
    args.extend(more);
    env.lut(args)
}

fn probe(path: &Path, entries: &str) -> Value {
    serde_json::from_slice(&run(Command::new("ffprobe")
        .args(["-v", "error", "-show_entries", entries, "-of", "json"])
        .arg(path)))
    .unwrap()
}

/// The presentation times of a clip's packets of `kind` (`v` or `a`), in order.
fn times(path: &Path, kind: &str) -> Vec<f64> {
    let json: Value = serde_json::from_slice(&run(Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            kind,
            "-show_entries",
            "packet=pts_time",
        ])
        .args(["-of", "json"])
        .arg(path)))
    .unwrap();
    let mut times: Vec<f64> = json["packets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["pts_time"].as_str().unwrap().parse().unwrap())
        .collect();
    times.sort_by(f64::total_cmp);
    times
}

/// Frame `n` of a clip as RGB, in its coded orientation.
fn frame(env: &TestEnv, clip: &str, n: usize, png: &str) -> RgbImage {
    run(ffmpeg_in(env)
        .args([
            "-autorotate",
            "0",
            "-i",
            clip,
            "-vf",
            &format!("select=eq(n\\,{n})"),
        ])
        .args(["-fps_mode", "passthrough", "-frames:v", "1", png]));
    image::open(env.path(png)).unwrap().to_rgb8()
}

#[test]
fn a_clip_keeps_its_frames_timestamps_audio_and_rotation() {
    let Some(env) = clip() else { return };
    // A phone's clip: the frames stored sideways, a rotation for the player.
    run(ffmpeg_in(&env).args([
        "-i",
        "clip.mp4",
        "-c",
        "copy",
        "-metadata:s:v:0",
        "rotate=90",
        "turned.mp4",
    ]));
    let corrected = undistort(&env, &["turned.mp4"], "out", &[]).ok();
    assert_contains(&corrected.stderr, "corrected 1 of 1 clip(s)");
    let (input, output) = (env.path("turned.mp4"), env.path("out/turned.mp4"));
    assert_eq!(times(&output, "v"), times(&input, "v"));
    assert_eq!(times(&output, "v").len(), 20);
    assert_eq!(times(&output, "a"), times(&input, "a"));
    let streams = |path: &Path| {
        probe(
            path,
            "stream=codec_type,codec_name,width,height:stream_side_data=rotation",
        )["streams"]
            .clone()
    };
    let (before, after) = (streams(&input), streams(&output));
    assert_eq!(after[0]["codec_name"], "h264");
    assert_eq!(
        (after[0]["width"].as_u64(), after[0]["height"].as_u64()),
        (Some(640), Some(480))
    );
    assert_eq!(
        after[0]["side_data_list"][0]["rotation"],
        before[0]["side_data_list"][0]["rotation"]
    );
    assert_eq!(before[0]["side_data_list"][0]["rotation"], 90);
    assert_eq!(after[1]["codec_name"], "aac");
    assert!(!has_partial(&env.path("out")));
    // A broadcast stream's clock starts at 10 s: the clip keeps its 20 frames (not 100 more
    // repeats of the first over the offset) and its picture and sound start together.
    run(ffmpeg_in(&env)
        .args(["-i", "clip.mp4", "-c:v", "libx264", "-c:a", "aac"])
        .args(["-f", "mpegts", "-output_ts_offset", "10", "broadcast.ts"]));
    undistort(&env, &["broadcast.ts"], "out", &[]).ok();
    let (video, audio) = (
        times(&env.path("out/broadcast.mp4"), "v"),
        times(&env.path("out/broadcast.mp4"), "a"),
    );
    assert_eq!(video.len(), 20);
    assert!((video[19] - video[0] - 1.9).abs() < 1e-3, "{video:?}");
    assert!(
        (video[0] - audio[0]).abs() < 0.05,
        "{} {}",
        video[0],
        audio[0]
    );
}

/// The codec's own error on `picture`: the mean difference after a round trip through the
/// encoder as `lut` encodes (H.264, CRF 23, 4:2:0), uncorrected.
fn codec_error(env: &TestEnv, picture: &str) -> f64 {
    run(ffmpeg_in(env)
        .args(["-i", picture, "-c:v", "libx264", "-crf", "23"])
        .args(["-pix_fmt", "yuv420p", "round-trip.mp4"]));
    let back = frame(env, "round-trip.mp4", 0, "round-trip.png");
    differences(&back, &image::open(env.path(picture)).unwrap().to_rgb8()).mean
}

#[test]
fn a_frame_of_the_corrected_clip_is_the_photo_path_within_the_codecs_own_error() {
    let Some(env) = clip() else { return };
    undistort(&env, &["clip.mp4"], "out", &[]).ok();
    frame(&env, "clip.mp4", 10, "frame.png");
    undistort(&env, &["frame.png"], "photo", &[]).ok();
    let photo = image::open(env.path("photo/frame.png")).unwrap().to_rgb8();
    let corrected = frame(&env, "out/clip.mp4", 10, "corrected.png");
    let difference = differences(&corrected, &photo).mean;
    let codec = codec_error(&env, "photo/frame.png");
    eprintln!("clip against photo path: {difference:.3} levels; codec round trip {codec:.3}");
    assert!(difference < codec, "{difference} >= {codec}");
}

#[test]
fn a_moving_view_turns_the_picture_the_way_its_path_says() {
    let Some(env) = clip() else { return };
    // From 20 degrees left to 20 right over two seconds: frame 5 (0.5 s) looks 10 left,
    // frame 15 (1.5 s) 10 right, and the field of view narrows from 120 to 100 degrees.
    env.write(
        "pan.csv",
        "time,yaw,pitch,roll,fov\n0,-20,0,0,120\n2,20,0,0,100\n",
    );
    undistort(&env, &["clip.mp4"], "out", &["--path", "pan.csv"]).ok();
    let photo = |n: usize, yaw: &str, fov: &str| {
        let (png, dir) = (format!("f{n}.png"), format!("yaw{yaw}"));
        frame(&env, "clip.mp4", n, &png);
        env.lut([
            "undistort",
            "street.lut",
            &png,
            "-o",
            &dir,
            "--yaw",
            yaw,
            "--fov",
            fov,
            "--radius",
            "320",
            "--size",
            "640x480",
            "--overwrite",
        ])
        .ok();
        image::open(env.path(&format!("{dir}/{png}")))
            .unwrap()
            .to_rgb8()
    };
    let moved5 = frame(&env, "out/clip.mp4", 5, "m5.png");
    let moved15 = frame(&env, "out/clip.mp4", 15, "m15.png");
    let turned = photo(15, "10", "105");
    let right = differences(&moved15, &turned).mean;
    let codec = codec_error(&env, "yaw10/f15.png");
    let wrong = differences(&moved15, &photo(15, "-10", "105")).mean;
    let early = differences(&moved5, &photo(5, "-10", "115")).mean;
    eprintln!(
        "frame 15: {right:.2} levels from yaw 10, {wrong:.2} from yaw -10; frame 5: {early:.2}; \
         codec {codec:.2}"
    );
    assert!(right < codec && early < codec, "{right} {early} {codec}");
    assert!(wrong > 3.0 * right, "{wrong} {right}");
    // The same path with each frame's map made on the GPU (lavapipe without a card).
    let gpu = undistort(&env, &["clip.mp4"], "gpu", &["--path", "pan.csv", "--gpu"]);
    if !gpu.status.success()
        && gpu.stderr.contains("no GPU adapter")
        && std::env::var_os("LUT_REQUIRE_TEST_TOOLS").is_none()
    {
        eprintln!("skipped --gpu: {}", gpu.stderr.trim());
        return;
    }
    gpu.ok();
    let on_gpu = differences(&frame(&env, "gpu/clip.mp4", 15, "g15.png"), &turned).mean;
    assert!(on_gpu < codec, "{on_gpu} {codec}");
}

#[test]
fn ctrl_c_in_the_middle_of_a_clip_leaves_nothing() {
    let Some(env) = clip() else { return };
    // A large bicubic view, so that the clip takes a few seconds.
    let child = env.spawn([
        "undistort",
        "street.lut",
        "clip.mp4",
        "-o",
        "out",
        "--fov",
        "120",
        "--radius",
        "960",
        "--size",
        "1920x1440",
        "--interp",
        "bicubic",
    ]);
    let out = env.path("out");
    wait_until("the clip's temporary output appears", || has_partial(&out));
    std::thread::sleep(std::time::Duration::from_millis(200));
    signal(&child, "INT");
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert_contains(&stderr, "interrupted");
    // Nothing under the clip's name, no temporary file, and no encoder still writing.
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert_eq!(names(&out), Vec::<String>::new());
}

#[test]
fn a_damaged_clip_fails_by_name_and_the_rest_of_the_batch_is_corrected() {
    let Some(env) = clip() else { return };
    let whole = std::fs::read(env.path("clip.mp4")).unwrap();
    env.write("shoot/a_good.mp4", &whole);
    // Its index (at the end of the file) is cut off.
    env.write("shoot/b_cut.mp4", &whole[..whole.len() / 2]);
    frame(&env, "clip.mp4", 0, "shoot/c_photo.png");
    let run = undistort(&env, &["shoot"], "out", &[]).failed();
    assert_contains(&run.stderr, "corrected 2 of 3 file(s), 1 failed");
    assert_contains(
        &run.stderr,
        "failed: shoot/b_cut.mp4: ffmpeg cannot read it: it has no index (an MP4's or MOV's moov \
         box, which is written last unless the file was made for streaming), so the file is cut \
         short or its recording never finished (",
    );
    assert_contains(&run.stderr, "moov atom not found");
    assert_eq!(env.list("out"), ["a_good.mp4", "c_photo.png"]);
    // Run again, the outputs that exist are skipped, clips as photos.
    let run = undistort(&env, &["shoot"], "out", &[]).failed();
    assert_contains(
        &run.stderr,
        "corrected 0 of 3 file(s), skipped 2 whose output exists",
    );
}

/// How many frames of the clip at `path` ffmpeg decodes, as ffprobe counts them.
fn decodable_frames(path: &Path) -> usize {
    let json: Value = serde_json::from_slice(&run(Command::new("ffprobe")
        .args(["-v", "quiet", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=nb_read_frames", "-of", "json"])
        .arg(path)))
    .unwrap();
    json["streams"][0]["nb_read_frames"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap()
}

/// Where the last packet of the clip's video stream ends in the file, bytes.
fn video_bytes_end(path: &Path) -> usize {
    let json = probe(path, "packet=stream_index,pos,size");
    json["packets"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["stream_index"] == 0)
        .map(|p| {
            let number = |key: &str| p[key].as_str().unwrap().parse::<usize>().unwrap();
            number("pos") + number("size")
        })
        .max()
        .unwrap()
}

#[test]
fn a_clip_cut_short_fails_by_name_leaves_nothing_and_is_tried_again() {
    let Some(env) = clip() else { return };
    std::fs::create_dir(env.path("shoot")).unwrap();
    // clip.mp4 has its index at the end; a phone's or a camera's MP4 made for streaming and a
    // Matroska file have it at the start, so that the first half of one still reads as the
    // whole clip, 20 frames over 2 s.
    run(ffmpeg_in(&env)
        .args(["-i", "clip.mp4", "-c", "copy", "-movflags", "+faststart"])
        .arg("shoot/a_whole.mp4"));
    run(ffmpeg_in(&env).args(["-i", "clip.mp4", "-c", "copy", "shoot/b_whole.mkv"]));
    for (whole, cut) in [
        ("shoot/a_whole.mp4", "shoot/c_cut.mp4"),
        ("shoot/b_whole.mkv", "shoot/d_cut.mkv"),
    ] {
        let bytes = std::fs::read(env.path(whole)).unwrap();
        env.write(cut, &bytes[..bytes.len() / 2]);
    }
    // Whole clips that a count of frames, or a length at the nominal rate, would take for cut
    // ones. Trimmed without re-encoding: the MP4 keeps all 20 frames from the key frame at 0 s
    // and its edit list shows those from 0.55 s on.
    run(ffmpeg_in(&env)
        .args(["-ss", "0.55", "-i", "clip.mp4", "-c", "copy"])
        .arg("shoot/e_trimmed.mp4"));
    // A variable rate: every frame of the first second, then every third, in a Matroska file
    // that says 10 frames a second over 2 s.
    run(ffmpeg_in(&env)
        .args([
            "-i",
            "clip.mp4",
            "-an",
            "-vf",
            "select='lt(t,1)+not(mod(n,3))'",
        ])
        .args([
            "-fps_mode",
            "vfr",
            "-c:v",
            "libx264",
            "shoot/f_variable.mkv",
        ]));
    // Damaged inside a frame, mid-way: ffmpeg says so, and hides it, frame for frame.
    let mut damaged = std::fs::read(env.path("shoot/b_whole.mkv")).unwrap();
    let packets = probe(
        &env.path("shoot/b_whole.mkv"),
        "packet=stream_index,pos,size",
    );
    let middle = packets["packets"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["stream_index"] == 0)
        .nth(10)
        .unwrap();
    let number = |key: &str| middle[key].as_str().unwrap().parse::<usize>().unwrap();
    let inside = number("pos") + number("size") / 3;
    damaged[inside..inside + 200].fill(0xA5);
    env.write("shoot/g_damaged.mkv", &damaged);

    let frames = |name: &str| decodable_frames(&env.path(name));
    // Shown: the 14 frames from 0.6 s to 1.9 s.
    assert_eq!(frames("shoot/e_trimmed.mp4"), 14);
    assert_eq!(
        probe(&env.path("shoot/e_trimmed.mp4"), "stream=nb_frames")["streams"][0]["nb_frames"],
        "20"
    );
    let variable = frames("shoot/f_variable.mkv");
    assert!(variable < 15, "{variable}");
    let (cut_mp4, cut_mkv) = (frames("shoot/c_cut.mp4"), frames("shoot/d_cut.mkv"));
    assert!(cut_mp4 < 15 && cut_mkv < 15, "{cut_mp4} {cut_mkv}");

    let out = env.path("out");
    let whole = [
        "a_whole.mp4",
        "b_whole.mp4",
        "e_trimmed.mp4",
        "f_variable.mp4",
        "g_damaged.mp4",
    ];
    for attempt in ["first", "second"] {
        let run = undistort(&env, &["shoot"], "out", &[]).failed();
        let summary = match attempt {
            "first" => "corrected 5 of 7 clip(s), 2 failed",
            _ => {
                "corrected 0 of 7 clip(s), skipped 5 whose output exists (--overwrite replaces \
                  them), 2 failed"
            }
        };
        assert_contains(&run.stderr, summary);
        assert_contains(
            &run.stderr,
            &format!(
                "failed: shoot/c_cut.mp4: its frames run out early: {cut_mp4} read of the 20 it \
                 states, up to "
            ),
        );
        assert_contains(
            &run.stderr,
            &format!("failed: shoot/d_cut.mkv: its frames run out early: {cut_mkv} read, up to "),
        );
        // Nothing under a cut clip's name, and no temporary file: the next run tries again.
        assert_eq!(env.list("out"), whole, "{attempt} run");
        assert!(!has_partial(&out));
        if attempt == "first" {
            assert_contains(
                &run.stderr,
                "warning: shoot/g_damaged.mkv: ffmpeg reported damaged data while decoding; its \
                 20 frames came through and were corrected, but may show it",
            );
        }
    }
    for (input, output) in [
        ("shoot/a_whole.mp4", "out/a_whole.mp4"),
        ("shoot/b_whole.mkv", "out/b_whole.mp4"),
        ("shoot/g_damaged.mkv", "out/g_damaged.mp4"),
    ] {
        assert_eq!(times(&env.path(output), "v").len(), 20, "{output}");
        // Every packet of the sound (Matroska's times are rounded to milliseconds).
        assert_eq!(
            times(&env.path(output), "a").len(),
            times(&env.path(input), "a").len(),
            "{output}"
        );
    }
    assert_eq!(times(&env.path("out/e_trimmed.mp4"), "v").len(), 14);
    assert_eq!(times(&env.path("out/f_variable.mp4"), "v").len(), variable);
}

#[test]
fn a_clip_whose_audio_is_cut_off_after_its_picture_fails_by_name() {
    let Some(env) = clip() else { return };
    std::fs::create_dir(env.path("shoot")).unwrap();
    // The picture's 2 s, then 2 s more of sound alone, at the end of the file.
    run(ffmpeg_in(&env)
        .args(["-i", "clip.mp4", "-f", "lavfi", "-i"])
        .arg("sine=frequency=440:sample_rate=48000:duration=4")
        .args(["-map", "0:v", "-map", "1:a", "-c:v", "copy", "-c:a", "aac"])
        .arg("shoot/a_long.mkv"));
    let whole = std::fs::read(env.path("shoot/a_long.mkv")).unwrap();
    // Cut in the sound after the last frame: the picture is whole.
    let picture = video_bytes_end(&env.path("shoot/a_long.mkv"));
    env.write("shoot/b_cut.mkv", &whole[..(picture + whole.len()) / 2]);
    assert_eq!(decodable_frames(&env.path("shoot/b_cut.mkv")), 20);
    let heard = |path: &Path| {
        let json = probe(path, "stream=codec_type,duration:stream_tags=DURATION");
        json["streams"][1]["duration"].as_str().map_or_else(
            || {
                let tag = json["streams"][1]["tags"]["DURATION"].as_str().unwrap();
                tag.rsplit(':').next().unwrap().parse::<f64>().unwrap()
            },
            |d| d.parse().unwrap(),
        )
    };
    let stated = heard(&env.path("shoot/b_cut.mkv"));
    assert!((stated - 4.0).abs() < 0.05, "{stated}");
    // What is left of the sound: its packets, 1024 samples each.
    let left = times(&env.path("shoot/b_cut.mkv"), "a").len() as f64 * 1024.0 / 48000.0;
    assert!(left < stated - 0.5, "{left} {stated}");
    for attempt in ["first", "second"] {
        let run = undistort(&env, &["shoot"], "out", &[]).failed();
        let (_, message) = run
            .stderr
            .split_once("failed: shoot/b_cut.mkv: its audio runs out early: audio stream 1 has ")
            .unwrap_or_else(|| panic!("{}", run.stderr));
        let (came, rest) = message.split_once(" s of the ").unwrap();
        let came: f64 = came.parse().unwrap();
        assert!((came - left).abs() < 0.05, "{came} {left}");
        assert!(
            rest.starts_with(&format!(
                "{stated:.2} s it states; the file is cut short or damaged, so nothing was \
                 written; ffmpeg said: "
            )),
            "{rest}"
        );
        assert_eq!(env.list("out"), ["a_long.mp4"], "{attempt} run");
        assert!(!has_partial(&env.path("out")));
    }
    // The whole clip keeps its 4 s of sound.
    assert!((heard(&env.path("out/a_long.mp4")) - stated).abs() < 0.05);
}

#[test]
fn without_ffmpeg_clips_fail_with_how_to_get_it_and_photos_are_still_corrected() {
    let Some(env) = clip() else { return };
    frame(&env, "clip.mp4", 0, "photo.png");
    let empty = env.path("no-programs");
    std::fs::create_dir(&empty).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_lut"))
        .args([
            "undistort",
            "street.lut",
            "photo.png",
            "clip.mp4",
            "-o",
            "out",
        ])
        .args(VIEW)
        .env("PATH", &empty)
        .current_dir(env.dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert_contains(&stderr, "corrected 1 of 2 file(s), 1 failed");
    assert_contains(&stderr, "the ffmpeg program, which is not on PATH");
    assert_contains(&stderr, "apt-get install ffmpeg");
    assert_eq!(env.list("out"), ["photo.png"]);
    let run = undistort(&env, &["clip.mp4"], "out", &["--ffmpeg", "/nowhere/ffmpeg"]).failed();
    assert_contains(&run.stderr, "--ffmpeg /nowhere/ffmpeg: no such program");
}

#[test]
fn a_bad_path_or_view_for_a_clip_is_refused_before_any_work() {
    let Some(env) = clip() else { return };
    env.write(
        "pan.csv",
        "time,yaw,pitch,roll,fov\n0,0,0,0,100\n1,0,0,0,200\n",
    );
    let run = undistort(&env, &["clip.mp4"], "out", &["--path", "pan.csv"]).failed();
    assert_contains(&run.stderr, "pan.csv:3: --fov 200");
    assert!(!env.path("out").exists());
    let run = undistort(
        &env,
        &["clip.mp4"],
        "out",
        &["--path", "pan.csv", "--yaw", "5"],
    )
    .failed();
    assert_contains(&run.stderr, "--path gives the view's turn");
    // An odd size cannot be a 4:2:0 clip.
    let run = env
        .lut([
            "undistort",
            "street.lut",
            "clip.mp4",
            "-o",
            "out",
            "--fov",
            "100",
            "--radius",
            "160",
            "--size",
            "321x240",
        ])
        .failed();
    assert_contains(&run.stderr, "a 4:2:0 clip needs an even width and height");
    let run = undistort(&env, &["clip.mp4"], "out", &["--crf", "60"]).failed();
    assert_contains(&run.stderr, "--crf 60: libx264 takes 0 (best) to 51");
}
