//! The `ffmpeg` and `ffprobe` programs as child processes: what a clip holds (ffprobe), its
//! frames decoded to raw 4:2:0 on a pipe, and corrected frames encoded from a pipe together
//! with the clip's audio and metadata. Each child runs in its own process group, so Ctrl-C
//! reaches `lut` alone and `lut` stops them; a child still running when its handle is dropped
//! is killed.

use anyhow::{Context, Result, anyhow, bail};
use lut_core::ChromaSiting;
use serde_json::Value;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex};

/// How much of a child's error output is kept for its error message.
const STDERR_TAIL_BYTES: usize = 8 << 10;

/// The ffmpeg and ffprobe a run uses.
#[derive(Debug)]
pub struct Ffmpeg {
    ffmpeg: PathBuf,
    ffprobe: PathBuf,
    /// Major and minor version; (99, 0) for a development build.
    version: (u32, u32),
}

/// How to get ffmpeg, for the error that says it is missing.
const INSTALL: &str = "install it (Debian and Ubuntu: `apt-get install ffmpeg`; macOS: `brew \
                       install ffmpeg`; Windows: `winget install ffmpeg`) or give its path with \
                       --ffmpeg";

impl Ffmpeg {
    /// `given` (`--ffmpeg`), or `ffmpeg` on `PATH`; ffprobe is the one beside it, or the one
    /// on `PATH`.
    pub fn find(given: Option<&Path>) -> Result<Self> {
        let ffmpeg = given.map_or_else(|| PathBuf::from("ffmpeg"), Path::to_path_buf);
        let output = Command::new(&ffmpeg).arg("-version").output();
        let output = match output {
            Ok(output) if output.status.success() => output,
            Ok(output) => bail!(
                "{} -version failed ({}): {}",
                ffmpeg.display(),
                output.status,
                tail(&output.stderr)
            ),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => match given {
                Some(path) => bail!("--ffmpeg {}: no such program; {INSTALL}", path.display()),
                None => bail!(
                    "clips are decoded and encoded by the ffmpeg program, which is not on PATH: \
                     {INSTALL}"
                ),
            },
            Err(e) => bail!("cannot run {}: {e}", ffmpeg.display()),
        };
        let beside = given
            .and_then(Path::parent)
            .filter(|dir| !dir.as_os_str().is_empty())
            .map(|dir| dir.join(format!("ffprobe{}", std::env::consts::EXE_SUFFIX)))
            .filter(|p| p.is_file());
        let ffprobe = beside.unwrap_or_else(|| PathBuf::from("ffprobe"));
        if Command::new(&ffprobe).arg("-version").output().is_err() {
            bail!(
                "{} was found but not ffprobe, which comes with it and reads what a clip holds; \
                 {INSTALL}",
                ffmpeg.display()
            );
        }
        let version = parse_version(&String::from_utf8_lossy(&output.stdout));
        Ok(Ffmpeg {
            ffmpeg,
            ffprobe,
            version,
        })
    }

    /// What the clip at `path` holds.
    pub fn probe(&self, path: &Path) -> Result<Probe> {
        let output = Command::new(&self.ffprobe)
            .args(["-v", "error", "-show_entries"])
            .arg(
                "stream=index,codec_type,codec_name,width,height,pix_fmt,r_frame_rate,\
                 avg_frame_rate,nb_frames,duration,start_time,color_space,color_range,\
                 color_primaries,color_transfer,chroma_location:stream_disposition=attached_pic:\
                 stream_side_data=rotation:stream_tags:format=start_time,duration:format_tags",
            )
            .args(["-of", "json", "--"])
            .arg(path)
            .stdin(Stdio::null())
            .output()
            .with_context(|| format!("cannot run {}", self.ffprobe.display()))?;
        if !output.status.success() {
            let said = tail(&output.stderr);
            if said.contains("moov atom not found") {
                bail!(
                    "ffmpeg cannot read it: it has no index (an MP4's or MOV's moov box, which \
                     is written last unless the file was made for streaming), so the file is \
                     cut short or its recording never finished ({said})"
                );
            }
            bail!("ffmpeg cannot read it: {said}");
        }
        let json: Value = serde_json::from_slice(&output.stdout)
            .map_err(|e| anyhow!("ffprobe's answer is not JSON: {e}"))?;
        Probe::from_json(&json)
    }

    /// Starts decoding the clip's video stream into raw 8-bit 4:2:0 frames, one after the
    /// other, in the coded orientation (a rotation is written back by the encoder), every
    /// frame once. The same ffmpeg lists when each frame it decoded is shown (a second output:
    /// each frame cut to 2x2 pixels, as `framecrc` lines in a temporary folder), so that
    /// [`Decoder::reached`] can tell how far into the clip the frames went without reading it
    /// twice.
    pub fn decoder(&self, clip: &Path, probe: &Probe) -> Result<Decoder> {
        let times = tempfile::Builder::new()
            .prefix("lut-frames-")
            .tempdir()
            .context("cannot create a temporary folder for the list of decoded frames")?;
        let list = times.path().join(FRAME_LIST);
        let mut command = self.command();
        command.args(["-autorotate", "0", "-i"]).arg(clip);
        let map = format!("0:{}", probe.index);
        command.args(["-map", &map, self.fps_mode(), "passthrough"]);
        command.args(["-f", "rawvideo", "-pix_fmt", "yuv420p", "pipe:1"]);
        command.args(["-map", &map, self.fps_mode(), "passthrough"]);
        command.args(["-vf", "crop=2:2:0:0", "-f", "framecrc"]);
        // `file:` keeps a folder name with a colon from being read as a protocol.
        let mut target = std::ffi::OsString::from("file:");
        target.push(&list);
        command.arg(target);
        let mut child = spawn(command.stdout(Stdio::piped()), &self.ffmpeg)?;
        let stdout = child.stdout.take().expect("piped");
        let stderr = Tail::collect(&mut child);
        Ok(Decoder {
            child: Running(child),
            stdout: Some(stdout),
            stderr,
            times,
        })
    }

    /// Starts encoding raw 4:2:0 frames of `size` into `output` (MP4), with the audio and the
    /// metadata of `clip`.
    pub fn encoder(
        &self,
        clip: &Path,
        probe: &Probe,
        size: (u32, u32),
        encoding: &Encoding,
        output: &Path,
    ) -> Result<Encoder> {
        let mut command = self.command();
        let (num, den) = probe.rate;
        command.args(["-f", "rawvideo", "-pix_fmt", "yuv420p"]);
        command.args(["-s", &format!("{}x{}", size.0, size.1)]);
        command.args(["-framerate", &format!("{num}/{den}")]);
        // ffmpeg starts each input at 0; the video keeps its offset from the clip's first
        // stream (the audio's, often), so that picture and sound stay in step.
        if probe.start > 0.0 {
            command.args(["-itsoffset", &format!("{}", probe.start)]);
        }
        if probe.rotation != 0 && self.version >= (6, 0) {
            command.args(["-display_rotation", &probe.rotation.to_string()]);
        }
        command.args(["-i", "pipe:0", "-i"]).arg(clip);
        command.args(["-map", "0:v:0", "-map", "1:a?", "-map_metadata", "1"]);
        if probe.audio.iter().all(|audio| {
            audio
                .codec
                .as_deref()
                .is_none_or(|codec| MP4_AUDIO.contains(&codec))
        }) {
            command.args(["-c:a", "copy"]);
        } else {
            command.args(["-c:a", "aac", "-b:a", "192k"]);
        }
        // Every frame once, at its own time: an MP4 is otherwise filled to a constant rate from
        // time 0, which would repeat the first frame over a start offset.
        command.args([self.fps_mode(), "passthrough"]);
        command.args(["-c:v", encoding.encoder, "-crf", &encoding.crf.to_string()]);
        command.args(encoding.extra);
        command.args(["-pix_fmt", "yuv420p"]);
        for (flag, value) in [
            ("-color_primaries", &probe.colour.primaries),
            ("-color_trc", &probe.colour.transfer),
            ("-colorspace", &probe.colour.space),
        ] {
            if let Some(value) = value {
                command.args([flag, value]);
            }
        }
        command.args([
            "-color_range",
            if probe.colour.full_range { "pc" } else { "tv" },
        ]);
        command
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(output);
        let mut child = spawn(command.stdin(Stdio::piped()), &self.ffmpeg)?;
        let stdin = child.stdin.take().expect("piped");
        let stderr = Tail::collect(&mut child);
        Ok(Encoder {
            child: Running(child),
            stdin: Some(stdin),
            stderr,
        })
    }

    /// Whether the rotation of `probe` must be written by [`Ffmpeg::rotate`] after encoding:
    /// before version 6 ffmpeg writes a rotation only when it copies a stream.
    pub fn rotates_after_encoding(&self, probe: &Probe) -> bool {
        probe.rotation != 0 && self.version < (6, 0)
    }

    /// Copies the MP4 `encoded` into `output` with the display rotation of `probe`.
    pub fn rotate(&self, encoded: &Path, probe: &Probe, output: &Path) -> Result<()> {
        let mut command = self.command();
        command.arg("-i").arg(encoded);
        command.args(["-map", "0", "-c", "copy", "-map_metadata", "0"]);
        command.args(["-metadata:s:v:0", &format!("rotate={}", probe.rotation)]);
        command
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(output);
        let output = command
            .output()
            .with_context(|| format!("cannot run {}", self.ffmpeg.display()))?;
        if !output.status.success() {
            bail!(
                "ffmpeg could not write the rotation ({}): {}",
                output.status,
                tail(&output.stderr)
            );
        }
        Ok(())
    }

    /// The option that says how frames are timed (`-vsync` before ffmpeg 5.1).
    fn fps_mode(&self) -> &'static str {
        if self.version >= (5, 1) {
            "-fps_mode"
        } else {
            "-vsync"
        }
    }

    /// ffmpeg, quiet but for errors, never reading the terminal.
    fn command(&self) -> Command {
        let mut command = Command::new(&self.ffmpeg);
        command.args(["-hide_banner", "-nostdin", "-v", "error", "-y"]);
        command.stdin(Stdio::null());
        command
    }
}

/// The audio codecs an MP4 takes as they are; other audio is encoded to AAC.
const MP4_AUDIO: [&str; 6] = ["aac", "mp3", "ac3", "eac3", "alac", "opus"];

/// How the corrected video is encoded.
#[derive(Debug, Clone)]
pub struct Encoding {
    /// ffmpeg's name of the encoder.
    pub encoder: &'static str,
    /// The constant rate factor.
    pub crf: u8,
    /// The encoder's other options.
    pub extra: &'static [&'static str],
}

/// A time ffprobe gives (as text), seconds.
fn seconds(value: &Value) -> Option<f64> {
    value
        .as_str()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite())
}

/// Major and minor version from `ffmpeg -version`'s first line (`ffmpeg version 5.1.9-0+...`,
/// `ffmpeg version n7.0`); a development build (`N-112345-g...`) counts as the newest.
fn parse_version(text: &str) -> (u32, u32) {
    let word = text
        .split_whitespace()
        .nth(2)
        .unwrap_or("")
        .trim_start_matches('n');
    let mut parts = word.split(['.', '-']).map(|p| p.parse::<u32>());
    match (parts.next(), parts.next()) {
        (Some(Ok(major)), Some(Ok(minor))) => (major, minor),
        (Some(Ok(major)), _) => (major, 0),
        _ => (99, 0),
    }
}

fn spawn(command: &mut Command, program: &Path) -> Result<Child> {
    command.stderr(Stdio::piped());
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        command.process_group(0);
    }
    command
        .spawn()
        .with_context(|| format!("cannot run {}", program.display()))
}

/// The last lines of a program's error output, on one line.
fn tail(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let last = &lines[lines.len().saturating_sub(3)..];
    if last.is_empty() {
        "(it said nothing)".into()
    } else {
        last.join("; ")
    }
}

/// A child's error output, read as it comes (so the child never blocks on it), the end kept.
struct Tail {
    kept: Arc<Mutex<Vec<u8>>>,
    /// The reader, until it has reached the end of the output.
    reader: Mutex<Option<std::thread::JoinHandle<()>>>,
}

impl Tail {
    fn collect(child: &mut Child) -> Self {
        let kept: Arc<Mutex<Vec<u8>>> = Arc::default();
        let reader = child.stderr.take().map(|mut stderr| {
            let kept = kept.clone();
            std::thread::spawn(move || {
                let mut chunk = [0u8; 4096];
                while let Ok(n @ 1..) = stderr.read(&mut chunk) {
                    let mut kept = kept.lock().unwrap_or_else(|e| e.into_inner());
                    kept.extend_from_slice(&chunk[..n]);
                    let excess = kept.len().saturating_sub(STDERR_TAIL_BYTES);
                    kept.drain(..excess);
                }
            })
        });
        Tail {
            kept,
            reader: Mutex::new(reader),
        }
    }

    /// The output kept, once the child has ended (its output ends with it).
    fn ended(&self) -> std::sync::MutexGuard<'_, Vec<u8>> {
        let reader = self.reader.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(reader) = reader {
            let _ = reader.join();
        }
        self.kept.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn text(&self) -> String {
        tail(&self.ended())
    }

    fn is_empty(&self) -> bool {
        self.ended().is_empty()
    }
}

/// A child process, killed if it is still running when dropped.
struct Running(Child);

impl Running {
    /// Waits for the child; an error with what it said unless it succeeded.
    fn wait(&mut self, what: &str, stderr: &Tail) -> Result<()> {
        let status = self
            .0
            .wait()
            .with_context(|| format!("cannot wait for the {what}"))?;
        if !status.success() {
            bail!("the {what} (ffmpeg) failed ({status}): {}", stderr.text());
        }
        Ok(())
    }

    fn kill(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            self.kill();
        }
    }
}

/// The name of the decoder's list of frames in its temporary folder.
const FRAME_LIST: &str = "frames.crc";

/// The decoder of a clip; its frames come from [`Decoder::frames`].
pub struct Decoder {
    child: Running,
    stdout: Option<ChildStdout>,
    stderr: Tail,
    /// The folder of the list of decoded frames, removed with the decoder.
    times: tempfile::TempDir,
}

impl Decoder {
    /// The decoded frames (once).
    pub fn frames(&mut self) -> Frames {
        Frames(self.stdout.take().expect("taken once"))
    }

    /// Waits for the decoder to end: an error with what ffmpeg said if it failed; otherwise
    /// what it reported about damaged data, if anything.
    pub fn finish(&mut self) -> Result<Option<String>> {
        self.child.wait("decoder", &self.stderr)?;
        Ok((!self.stderr.is_empty()).then(|| self.stderr.text()))
    }

    /// Stops the decoder.
    pub fn kill(&mut self) {
        self.child.kill();
    }

    /// When the last frame decoded ends (its time plus its duration), seconds after the
    /// clip's first stream starts; `None` if no frame was decoded. Read once the decoder has
    /// finished.
    pub fn reached(&self) -> Result<Option<f64>> {
        let path = self.times.path().join(FRAME_LIST);
        let text = match std::fs::read_to_string(&path) {
            // ffmpeg writes the list once its first frame is decoded.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            read => read.with_context(|| {
                format!("cannot read ffmpeg's list of frames {}", path.display())
            })?,
        };
        parse_frame_list(&text)
            .with_context(|| format!("ffmpeg's list of frames {}", path.display()))
    }
}

/// When the last frame of a `framecrc` list ends, seconds: its lines are `#tb 0: NUM/DEN`
/// (the time base) and then `stream, dts, pts, duration, size, checksum` for each frame, in
/// time-base units.
fn parse_frame_list(text: &str) -> Result<Option<f64>> {
    let mut base = None;
    let mut end: Option<i64> = None;
    for (number, line) in text.lines().enumerate() {
        let line = line.trim();
        if let Some(fraction) = line.strip_prefix("#tb 0:") {
            let (num, den) = fraction
                .trim()
                .split_once('/')
                .and_then(|(n, d)| Some((n.parse::<u32>().ok()?, d.parse::<u32>().ok()?)))
                .filter(|&(_, d)| d > 0)
                .ok_or_else(|| anyhow!("line {}: {line:?} is not a time base", number + 1))?;
            base = Some(f64::from(num) / f64::from(den));
        } else if !line.is_empty() && !line.starts_with('#') {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let value = |i: usize| fields.get(i).and_then(|f| f.parse::<i64>().ok());
            let (Some(pts), Some(duration)) = (value(2), value(3)) else {
                bail!("line {}: {line:?} is not a frame", number + 1);
            };
            end = end.max(Some(pts.saturating_add(duration)));
        }
    }
    match (end, base) {
        (None, _) => Ok(None),
        (Some(end), Some(base)) => Ok(Some(end as f64 * base)),
        (Some(_), None) => bail!("it lists frames but no time base"),
    }
}

/// Raw frames from the decoder, plane after plane.
pub struct Frames(ChildStdout);

impl Frames {
    /// Reads the next frame's planes; `false` at the end of the clip.
    pub fn read(&mut self, planes: [&mut [u8]; 3]) -> Result<bool> {
        let total: usize = planes.iter().map(|p| p.len()).sum();
        let mut filled = 0;
        for plane in planes {
            let mut got = 0;
            while got < plane.len() {
                match self.0.read(&mut plane[got..]) {
                    Ok(0) => break,
                    Ok(n) => got += n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => bail!("cannot read the decoded frames: {e}"),
                }
            }
            filled += got;
            if got < plane.len() {
                break;
            }
        }
        match filled {
            0 => Ok(false),
            n if n == total => Ok(true),
            n => bail!("the decoder's last frame is cut short ({n} of {total} bytes)"),
        }
    }
}

/// The encoder of the corrected frames, which come through [`Encoder::input`].
pub struct Encoder {
    child: Running,
    stdin: Option<ChildStdin>,
    stderr: Tail,
}

impl Encoder {
    /// Where the frames go (once); the encoder ends when it is dropped.
    pub fn input(&mut self) -> Input {
        Input(self.stdin.take().expect("taken once"))
    }

    /// Waits for the encoder to write the whole file, after its input was dropped.
    pub fn finish(&mut self) -> Result<()> {
        drop(self.stdin.take());
        self.child.wait("encoder", &self.stderr)
    }

    /// Stops the encoder (what it wrote is incomplete).
    pub fn kill(&mut self) {
        drop(self.stdin.take());
        self.child.kill();
    }
}

/// The encoder's input.
pub struct Input(ChildStdin);

impl Input {
    /// Sends one frame's planes.
    pub fn write(&mut self, planes: [&[u8]; 3]) -> std::io::Result<()> {
        planes.iter().try_for_each(|p| self.0.write_all(p))
    }
}

/// The colour description of a clip's video, carried over to the corrected clip.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Colour {
    pub space: Option<String>,
    pub primaries: Option<String>,
    pub transfer: Option<String>,
    /// Full-range (0-255) levels rather than video levels (16-235).
    pub full_range: bool,
}

/// What a clip holds, as ffprobe reads it.
#[derive(Debug, Clone)]
pub struct Probe {
    /// The index of its video stream (cover pictures are passed over).
    pub index: u64,
    pub width: u32,
    pub height: u32,
    /// Frames per second, as a fraction.
    pub rate: (u64, u64),
    /// How many frames it has, where the container says (MP4, MOV and AVI do; Matroska files
    /// that mkvmerge wrote say it in a NUMBER_OF_FRAMES tag).
    pub frames: Option<u64>,
    /// How long its video lasts from its first frame, seconds, where the clip says (see
    /// [`stated_length`]).
    pub length: Option<f64>,
    /// When its first frame is shown, seconds after the clip's first stream starts.
    pub start: f64,
    /// The display rotation, degrees (as ffprobe gives it).
    pub rotation: i64,
    pub siting: ChromaSiting,
    pub colour: Colour,
    /// Its audio streams, in order.
    pub audio: Vec<Audio>,
    /// The container's tags and then its video stream's, `(key, value)` as ffprobe names them
    /// (`make`, `com.apple.quicktime.camera.lens_model`, ...): what the clip says of its camera.
    pub tags: Vec<(String, String)>,
}

/// An audio stream of a clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Audio {
    /// Its codec, where ffprobe knows it.
    pub codec: Option<String>,
    /// How long it lasts, seconds, where the clip says (see [`stated_length`]).
    pub length: Option<f64>,
}

/// How long `stream` lasts from its first frame, seconds, as its container says: the
/// stream's duration (MP4, MOV, AVI, MPEG), or Matroska's DURATION tag less the stream's
/// start. ffmpeg writes that tag as the time the stream's last frame ends, mkvmerge as the
/// stream's length; read as the first, it is never longer than the stream is, so a whole clip
/// is never taken for a cut one.
fn stated_length(stream: &Value) -> Option<f64> {
    seconds(&stream["duration"]).or_else(|| {
        let end = tag(stream, "DURATION").and_then(clock_seconds)?;
        Some(end - seconds(&stream["start_time"]).unwrap_or(0.0))
    })
}

/// The tag `name` of `stream`, in any case; Matroska's statistics tags may carry a language
/// (`DURATION-eng`).
fn tag<'a>(stream: &'a Value, name: &str) -> Option<&'a str> {
    stream["tags"]
        .as_object()?
        .iter()
        .find(|(key, _)| {
            let key = key.split_once('-').map_or(key.as_str(), |(key, _)| key);
            key.eq_ignore_ascii_case(name)
        })
        .and_then(|(_, value)| value.as_str())
}

/// A time written `HH:MM:SS.fraction` (as in Matroska's DURATION tag), seconds.
fn clock_seconds(text: &str) -> Option<f64> {
    let mut parts = text.trim().rsplitn(3, ':');
    let seconds: f64 = parts.next()?.parse().ok()?;
    let minutes: f64 = parts.next().map_or(Some(0.0), |m| m.parse().ok())?;
    let hours: f64 = parts.next().map_or(Some(0.0), |h| h.parse().ok())?;
    Some(hours * 3600.0 + minutes * 60.0 + seconds).filter(|s| s.is_finite() && *s >= 0.0)
}

impl Probe {
    fn from_json(json: &Value) -> Result<Self> {
        let streams = json["streams"].as_array().map_or(&[][..], Vec::as_slice);
        let video = streams
            .iter()
            .find(|s| s["codec_type"] == "video" && s["disposition"]["attached_pic"] != 1)
            .ok_or_else(|| anyhow!("it has no video stream"))?;
        let text = |key: &str| {
            video[key]
                .as_str()
                .filter(|v| !v.is_empty() && *v != "unknown" && *v != "N/A")
                .map(str::to_string)
        };
        let number = |v: &Value| {
            v.as_u64()
                .or_else(|| v.as_str().and_then(|s| s.parse().ok()))
        };
        let (Some(width), Some(height)) = (number(&video["width"]), number(&video["height"]))
        else {
            bail!("its video stream has no frame size");
        };
        let fraction = |key: &str| {
            text(key).and_then(|t| {
                let (n, d) = t.split_once('/')?;
                let (n, d) = (n.parse::<u64>().ok()?, d.parse::<u64>().ok()?);
                (n > 0 && d > 0).then_some((n, d))
            })
        };
        // The mean rate keeps a variable-rate clip's length; the two agree for a constant one.
        let rate = fraction("avg_frame_rate")
            .or_else(|| fraction("r_frame_rate"))
            .ok_or_else(|| anyhow!("its video stream has no frame rate"))?;
        let rotation = video["side_data_list"]
            .as_array()
            .and_then(|list| list.iter().find_map(|d| d["rotation"].as_f64()))
            .or_else(|| {
                video["tags"]["rotate"]
                    .as_str()
                    .and_then(|r| r.parse().ok())
            })
            .map_or(0, |r: f64| r.round() as i64);
        let siting = match text("chroma_location").as_deref() {
            Some("center") => ChromaSiting::Center,
            Some("topleft") => ChromaSiting::TopLeft,
            _ => ChromaSiting::Left,
        };
        // yuvj formats are full range, and ffmpeg converts them to video levels for yuv420p.
        let full_range = text("color_range").as_deref() == Some("pc")
            && !text("pix_fmt").is_some_and(|f| f.starts_with("yuvj"));
        Ok(Probe {
            index: number(&video["index"]).unwrap_or(0),
            width: u32::try_from(width)
                .map_err(|_| anyhow!("its frame width {width} is too large"))?,
            height: u32::try_from(height)
                .map_err(|_| anyhow!("its frame height {height} is too large"))?,
            rate,
            frames: number(&video["nb_frames"])
                .or_else(|| tag(video, "NUMBER_OF_FRAMES").and_then(|n| n.trim().parse().ok())),
            // The file's duration spans all its streams: it is the video's only where the
            // video is all the clip holds.
            length: stated_length(video).or_else(|| {
                (streams.len() == 1)
                    .then(|| seconds(&json["format"]["duration"]))
                    .flatten()
            }),
            start: seconds(&video["start_time"]).map_or(0.0, |video| {
                video - seconds(&json["format"]["start_time"]).unwrap_or(video)
            }),
            rotation,
            siting,
            colour: Colour {
                space: text("color_space"),
                primaries: text("color_primaries"),
                transfer: text("color_transfer"),
                full_range,
            },
            audio: streams
                .iter()
                .filter(|s| s["codec_type"] == "audio")
                .map(|s| Audio {
                    codec: s["codec_name"].as_str().map(str::to_string),
                    length: stated_length(s),
                })
                .collect(),
            tags: [&json["format"], video]
                .into_iter()
                .filter_map(|v| v["tags"].as_object())
                .flatten()
                .filter_map(|(k, v)| Some((k.clone(), v.as_str()?.to_owned())))
                .collect(),
        })
    }

    /// Seconds per frame.
    pub fn frame_time(&self) -> f64 {
        self.rate.1 as f64 / self.rate.0 as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions() {
        assert_eq!(
            parse_version("ffmpeg version 5.1.9-0+deb12u1 Copyright"),
            (5, 1)
        );
        assert_eq!(parse_version("ffmpeg version n7.0.2 Copyright"), (7, 0));
        assert_eq!(parse_version("ffmpeg version 6 Copyright"), (6, 0));
        assert_eq!(
            parse_version("ffmpeg version N-112345-gabc Copyright"),
            (99, 0)
        );
    }

    #[test]
    fn a_probe_reads_what_ffprobe_says() {
        let json: Value = serde_json::from_str(
            r#"{"streams": [
                {"index": 0, "codec_type": "video", "disposition": {"attached_pic": 1},
                 "width": 300, "height": 300, "r_frame_rate": "90000/1"},
                {"index": 1, "codec_type": "video", "codec_name": "h264", "width": 1920,
                 "height": 1080, "pix_fmt": "yuvj420p", "color_range": "pc",
                 "color_space": "bt709", "color_primaries": "unknown",
                 "chroma_location": "center", "r_frame_rate": "30000/1001",
                 "avg_frame_rate": "30000/1001", "start_time": "10.033367", "nb_frames": "300",
                 "side_data_list": [{"rotation": -90}]},
                {"index": 2, "codec_type": "audio", "codec_name": "pcm_s16le"}
            ], "format": {"start_time": "10.000000"}}"#,
        )
        .unwrap();
        let probe = Probe::from_json(&json).unwrap();
        assert_eq!((probe.index, probe.width, probe.height), (1, 1920, 1080));
        assert_eq!(
            (probe.rate, probe.frames, probe.rotation),
            ((30000, 1001), Some(300), -90)
        );
        assert!((probe.start - 0.033367).abs() < 1e-9);
        assert_eq!(probe.siting, ChromaSiting::Center);
        assert_eq!(
            probe.colour,
            Colour {
                space: Some("bt709".into()),
                primaries: None,
                transfer: None,
                full_range: false,
            }
        );
        assert_eq!(
            probe.audio,
            [Audio {
                codec: Some("pcm_s16le".into()),
                length: None,
            }]
        );
        assert_eq!(probe.length, None);
        let audio_only: Value =
            serde_json::from_str(r#"{"streams": [{"codec_type": "audio"}]}"#).unwrap();
        assert_eq!(
            Probe::from_json(&audio_only).unwrap_err().to_string(),
            "it has no video stream"
        );
    }

    #[test]
    fn a_probe_reads_the_stated_count_and_lengths() {
        // An MP4: the count and the lengths are the streams' own.
        let mp4: Value = serde_json::from_str(
            r#"{"streams": [
                {"index": 0, "codec_type": "video", "width": 640, "height": 480,
                 "avg_frame_rate": "10/1", "start_time": "0.100000", "duration": "3.000000",
                 "nb_frames": "30"},
                {"index": 1, "codec_type": "audio", "codec_name": "aac",
                 "start_time": "0.000000", "duration": "3.021333", "nb_frames": "142"}
            ], "format": {"start_time": "0.000000", "duration": "3.100000"}}"#,
        )
        .unwrap();
        let probe = Probe::from_json(&mp4).unwrap();
        assert_eq!((probe.frames, probe.length), (Some(30), Some(3.0)));
        assert!((probe.start - 0.1).abs() < 1e-9);
        assert_eq!(probe.audio[0].length, Some(3.021333));
        // Matroska as ffmpeg writes it: DURATION tags, the time each stream ends.
        let mkv: Value = serde_json::from_str(
            r#"{"streams": [
                {"index": 0, "codec_type": "video", "width": 640, "height": 480,
                 "avg_frame_rate": "10/1", "start_time": "0.021000",
                 "tags": {"ENCODER": "Lavc59", "DURATION": "00:00:03.021000000"}},
                {"index": 1, "codec_type": "audio", "codec_name": "opus",
                 "start_time": "-0.007000", "tags": {"DURATION": "01:02:03.500000000"}}
            ], "format": {"start_time": "-0.007000", "duration": "3.028000"}}"#,
        )
        .unwrap();
        let probe = Probe::from_json(&mkv).unwrap();
        assert_eq!(probe.frames, None);
        assert!((probe.length.unwrap() - 3.0).abs() < 1e-9);
        assert!((probe.start - 0.028).abs() < 1e-9);
        assert!((probe.audio[0].length.unwrap() - 3723.507).abs() < 1e-9);
        // mkvmerge's statistics tags carry a language and a frame count.
        let mkvmerge: Value = serde_json::from_str(
            r#"{"streams": [
                {"index": 0, "codec_type": "video", "width": 640, "height": 480,
                 "avg_frame_rate": "30000/1001",
                 "tags": {"NUMBER_OF_FRAMES-eng": "1798", "DURATION-eng": "00:01:00.026000000"}}
            ], "format": {"duration": "61.000000"}}"#,
        )
        .unwrap();
        let probe = Probe::from_json(&mkvmerge).unwrap();
        assert_eq!(probe.frames, Some(1798));
        assert!((probe.length.unwrap() - 60.026).abs() < 1e-9);
        // No stream says: the file's duration is the video's where the video is alone, and
        // no one's beside a stream that may run longer.
        let alone: Value = serde_json::from_str(
            r#"{"streams": [{"index": 0, "codec_type": "video", "width": 640, "height": 480,
                "avg_frame_rate": "25/1"}], "format": {"duration": "4.000000"}}"#,
        )
        .unwrap();
        assert_eq!(Probe::from_json(&alone).unwrap().length, Some(4.0));
        let beside: Value = serde_json::from_str(
            r#"{"streams": [{"index": 0, "codec_type": "video", "width": 640, "height": 480,
                "avg_frame_rate": "25/1"}, {"index": 1, "codec_type": "audio"}],
                "format": {"duration": "4.000000"}}"#,
        )
        .unwrap();
        let probe = Probe::from_json(&beside).unwrap();
        assert_eq!(probe.length, None);
        assert_eq!(
            probe.audio,
            [Audio {
                codec: None,
                length: None,
            }]
        );
    }

    #[test]
    fn times_are_read_as_matroska_writes_them() {
        assert_eq!(clock_seconds("00:00:03.021000000"), Some(3.021));
        assert_eq!(clock_seconds("01:02:03.5"), Some(3723.5));
        assert_eq!(clock_seconds("4.25"), Some(4.25));
        assert_eq!(clock_seconds("later"), None);
        assert_eq!(clock_seconds("00:-1:00"), None);
    }

    #[test]
    fn the_list_of_frames_says_when_the_last_one_ends() {
        let list = "#software: Lavf59.27.100\n#tb 0: 1/30\n#media_type 0: video\n\
                    0,          0,          0,        1,        6, 0x02a00140\n\
                    0,         87,         87,        1,        6, 0x02a00140\n\
                    0,         84,         84,        1,        6, 0x02a00140\n";
        assert_eq!(parse_frame_list(list).unwrap(), Some(88.0 / 30.0));
        assert_eq!(parse_frame_list("#tb 0: 1/30\n").unwrap(), None);
        assert_eq!(
            parse_frame_list("#tb 0: 1/0\n").unwrap_err().to_string(),
            "line 1: \"#tb 0: 1/0\" is not a time base"
        );
        assert_eq!(
            parse_frame_list("#tb 0: 1/30\n0, 1\n")
                .unwrap_err()
                .to_string(),
            "line 2: \"0, 1\" is not a frame"
        );
        assert_eq!(
            parse_frame_list("0, 0, 0, 1, 6, 0x0\n")
                .unwrap_err()
                .to_string(),
            "it lists frames but no time base"
        );
    }
}
