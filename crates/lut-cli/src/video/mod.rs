//! Clips: `lut undistort` corrects videos as it corrects photos. ffmpeg decodes a clip into raw
//! 4:2:0 frames on a pipe and encodes the corrected frames from another, with the clip's audio
//! and metadata ([`ffmpeg`]); `lut` remaps each frame's brightness plane with the view's map and
//! its colour planes with the map's [`Map::chroma`], so a frame is never converted to RGB and
//! back. Decoding, correcting and encoding overlap, with a fixed number of frames in memory
//! ([`QUEUED`]). With `--path` the view moves ([`path`]): each frame gets its own map.

pub mod ffmpeg;
pub mod path;

use anyhow::{Context, Result, anyhow, bail};
use image::Luma;
use lut_core::{
    AnyView, GpuRemapper, Image, Interpolation, Map, RemapOptions, Table, View, remap_into,
};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::mpsc::{channel, sync_channel};

use crate::cli::{CodecArg, UndistortArgs, ViewArgs};
use crate::inputs::{CLIP_EXTENSIONS, PHOTO_EXTENSIONS};
use crate::interrupt;
use crate::outputs::{Existing, Interrupted, Partial, commit_as};
use crate::progress::Reporter;
use ffmpeg::{Encoding, Ffmpeg, Probe};
use path::ViewPath;

/// The extension of corrected clips (MP4, which every player plays).
pub const OUTPUT_EXTENSION: &str = "mp4";

/// How many frames wait between decoding and correcting, and between correcting and encoding.
/// With the one each stage works on, a clip has at most `2 * (QUEUED + 2)` frames in memory.
const QUEUED: usize = 2;

/// How many frames a whole clip's stated count or length may exceed what ffmpeg decodes of it.
/// Whole files now and then state a frame more than ffmpeg decodes: an edit list hides a frame
/// that is still counted, a B-frame delay moves the first frame on by one, a length is rounded to the
/// container's clock (Matroska's is milliseconds), and the last frame's own duration is not
/// known (ffmpeg's list of frames gives each one tick of the nominal rate). Two frames take in
/// any one of these with a frame to spare; a clip cut short misses far more.
const SHORT_BY_FRAMES: u64 = 2;

/// How much shorter a clip's audio may come out than the clip says it is, seconds: an audio
/// frame (AAC's 1024 samples are 21-23 ms) and the encoder's priming and padding, twice over.
const AUDIO_SHORT_BY: f64 = 0.1;

/// Whether `path` names a clip: by its extension, or by the first bytes of a video container
/// (MP4 and QuickTime, Matroska and WebM, AVI, MPEG transport and program streams).
pub fn is_clip(path: &Path) -> bool {
    let named = |extensions: &[&str]| {
        path.extension()
            .is_some_and(|e| extensions.iter().any(|known| e.eq_ignore_ascii_case(known)))
    };
    named(&CLIP_EXTENSIONS) || (!named(&PHOTO_EXTENSIONS) && starts_like_a_clip(path))
}

/// The brands of ISO media files that hold still images (HEIF, AVIF), which are photos.
const STILL_BRANDS: [&[u8; 4]; 5] = [b"heic", b"heix", b"mif1", b"msf1", b"avif"];

fn starts_like_a_clip(path: &Path) -> bool {
    if !path.is_file() {
        return false;
    }
    let mut head = [0u8; 192];
    let Ok(n) = std::fs::File::open(path).and_then(|f| f.take(192).read(&mut head)) else {
        return false;
    };
    looks_like_a_clip(&head[..n])
}

/// Whether the first bytes of a file (192 are enough) are those of a clip: ISO media (MP4,
/// MOV) that is not a still image, Matroska or WebM, AVI, MPEG program or transport stream.
pub fn looks_like_a_clip(head: &[u8]) -> bool {
    let iso_video = head.get(4..8) == Some(b"ftyp")
        && !head
            .get(8..12)
            .is_some_and(|brand| STILL_BRANDS.iter().any(|still| &still[..] == brand));
    iso_video
        || head.starts_with(&[0x1A, 0x45, 0xDF, 0xA3])
        || (head.starts_with(b"RIFF") && head.get(8..12) == Some(b"AVI "))
        || head.starts_with(&[0x00, 0x00, 0x01, 0xBA])
        || (head.first() == Some(&0x47) && head.get(188) == Some(&0x47))
}

/// The settings of a run that only clips use.
pub struct Clips {
    ffmpeg_flag: Option<PathBuf>,
    /// Found when the first clip needs it; every clip fails with the same reason without it.
    ffmpeg: OnceLock<std::result::Result<Ffmpeg, String>>,
    encoding: Encoding,
    path: Option<ViewPath>,
    /// The view flags, which a path's keys turn.
    view: ViewArgs,
}

impl CodecArg {
    /// The encoder, its default quality and its range.
    fn encoding(self, crf: Option<u8>) -> Result<Encoding> {
        let (encoder, default, most, extra): (_, _, u8, &'static [&'static str]) = match self {
            CodecArg::H264 => ("libx264", 23, 51, &[]),
            // Apple's players want HEVC in MP4 tagged hvc1.
            CodecArg::H265 => ("libx265", 28, 51, &["-tag:v", "hvc1"]),
            // Without a bit rate of 0, libvpx treats the CRF as a floor under a target rate.
            CodecArg::Vp9 => ("libvpx-vp9", 31, 63, &["-b:v", "0"]),
            CodecArg::Av1 => ("libsvtav1", 35, 63, &[]),
        };
        let crf = crf.unwrap_or(default);
        if crf > most {
            bail!("--crf {crf}: {encoder} takes 0 (best) to {most}");
        }
        Ok(Encoding {
            encoder,
            crf,
            extra,
        })
    }
}

impl Clips {
    /// The clip settings of `args`: the codec, the quality and the path, checked (every key's
    /// view is built once, so a bad key fails before any work, by its line).
    pub fn new(args: &UndistortArgs) -> Result<Self> {
        let encoding = args.codec.encoding(args.crf)?;
        let path = match &args.path {
            None => None,
            Some(file) => {
                let v = &args.view;
                if v.yaw != 0.0 || v.pitch != 0.0 || v.roll != 0.0 {
                    bail!("--path gives the view's turn; leave out --yaw, --pitch and --roll");
                }
                let text = crate::files::read_text(file, "a --path CSV (time,yaw,pitch,roll,...)")?;
                let path = ViewPath::parse(&text, file)?;
                for key in path.keys() {
                    key_view(&args.view, key)
                        .with_context(|| format!("{}:{}", file.display(), key.line))?;
                }
                Some(path)
            }
        };
        Ok(Clips {
            ffmpeg_flag: args.ffmpeg.clone(),
            ffmpeg: OnceLock::new(),
            encoding,
            path,
            view: args.view.clone(),
        })
    }

    fn ffmpeg(&self) -> Result<&Ffmpeg> {
        self.ffmpeg
            .get_or_init(|| Ffmpeg::find(self.ffmpeg_flag.as_deref()).map_err(|e| format!("{e:#}")))
            .as_ref()
            .map_err(|e| anyhow!("{e}"))
    }
}

/// The view of the flags turned (and zoomed) as `key` says.
fn key_view(args: &ViewArgs, key: &path::Key) -> Result<AnyView> {
    let mut args = args.clone();
    args.yaw = key.yaw;
    args.pitch = key.pitch;
    args.roll = key.roll;
    if let Some(fov) = key.fov {
        args.fov = fov;
    }
    crate::view_args::build_view(&args)
}

/// What correcting a clip takes from the run.
pub struct Correction<'a> {
    pub table: ClipTable<'a>,
    /// The view when it does not move.
    pub view: &'a dyn View,
    pub interpolation: Interpolation,
    /// The colour shown where the lens sees nothing, RGB.
    pub fill: [u8; 3],
    pub max_pixels: u64,
    /// What to do with a file another run wrote at the output's path meanwhile.
    pub existing: Existing,
    pub pool: &'a rayon::ThreadPool,
    pub gpu: Option<&'a GpuRemapper>,
    pub clips: &'a Clips,
}

/// Where a clip's table comes from.
pub enum ClipTable<'a> {
    /// The run's one table.
    Given(&'a Table),
    /// One picked by what the clip's tags say (`--lens`; [`ffmpeg::Probe::tags`]) and its
    /// frame size; with what it is, for the log.
    Picked(&'a PickTable<'a>),
}

/// The table for a clip's tags and frame size, and what it is.
pub type PickTable<'a> =
    dyn Fn(&[(String, String)], (u32, u32)) -> Result<(std::sync::Arc<Table>, String)> + Sync + 'a;

/// The three planes of a 4:2:0 frame.
struct Frame([Image<Luma<u8>>; 3]);

impl Frame {
    fn new((width, height): (u32, u32)) -> Self {
        let (cw, ch) = lut_core::chroma_size(width, height);
        Frame([
            Image::new(width, height),
            Image::new(cw, ch),
            Image::new(cw, ch),
        ])
    }
}

/// The maps of one view: for the brightness plane and for the colour planes.
struct FrameMaps {
    luma: Map,
    chroma: Map,
}

/// Corrects the clip `input` into `output` (an MP4), whole or not at all.
pub fn correct(c: &Correction, input: &Path, output: &Path, reporter: &Reporter) -> Result<()> {
    let ffmpeg = c.clips.ffmpeg()?;
    let probe = ffmpeg.probe(input)?;
    let size = (probe.width, probe.height);
    if u64::from(size.0) * u64::from(size.1) > c.max_pixels {
        bail!(
            "its frames are {}x{}, more than --max-megapixels {}",
            size.0,
            size.1,
            c.max_pixels as f64 / 1e6
        );
    }
    let picked;
    let table = match c.table {
        ClipTable::Given(table) => table,
        ClipTable::Picked(pick) => {
            let (table, what) = pick(&probe.tags, size)?;
            reporter.detail(&format!("{}: {what}", input.display()));
            picked = table;
            &*picked
        }
    };
    let out_size = c.view.size();
    if !out_size.0.is_multiple_of(2) || !out_size.1.is_multiple_of(2) {
        bail!(
            "the view is {}x{}; a 4:2:0 clip needs an even width and height (see --size)",
            out_size.0,
            out_size.1
        );
    }
    let gpu = c
        .gpu
        .map(|gpu| gpu.corrector(table, size.0, size.1))
        .transpose()?;
    let maps_of = |view: &dyn View| -> Result<FrameMaps> {
        let luma = match &gpu {
            Some(gpu) => gpu.map(view)?,
            None => c.pool.install(|| Map::new(table, view, size.0, size.1))?,
        };
        let chroma = c.pool.install(|| luma.chroma(probe.siting));
        Ok(FrameMaps { luma, chroma })
    };
    let fixed = match c.clips.path {
        None => Some(maps_of(c.view)?),
        Some(_) => None,
    };
    let fill = fill_yuv(c.fill, &probe);
    if let Some(dir) = output.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the folder {}", dir.display()))?;
    }
    let part = Partial::for_program(output)?;
    let mut decoder = ffmpeg.decoder(input, &probe)?;
    let mut encoder =
        ffmpeg.encoder(input, &probe, out_size, &c.clips.encoding, part.temp_path())?;
    let bar = reporter.frames(&input.display().to_string(), probe.frames);
    let mut moving = None;
    let stages = Stages {
        decoder: &mut decoder,
        encoder: &mut encoder,
        sizes: (size, out_size),
        bar,
    };
    let read = stages.run(|index, frame, out| {
        let maps = match (&fixed, &c.clips.path) {
            (Some(maps), _) => maps,
            (None, Some(path)) => {
                let key = path.at(index as f64 * probe.frame_time());
                let view = key_view(&c.clips.view, &key)?;
                &*moving.insert(maps_of(&view)?)
            }
            (None, None) => unreachable!("a view without a path is fixed"),
        };
        c.pool
            .install(|| remap_frame(frame, maps, c.interpolation, fill, out))
    })?;
    let said = decoder.finish()?;
    let reached = decoder.reached()?;
    // What ffmpeg said is the likeliest why, where the clip turns out not to be whole.
    let with_said = |why: String| match &said {
        Some(said) => anyhow!("{why}; ffmpeg said: {said}"),
        None => anyhow!("{why}"),
    };
    if let Some(why) = frames_short(&probe, read, reached, said.is_some()) {
        // The temporary output goes with `part`; nothing appears under the output's name.
        encoder.kill();
        return Err(with_said(why));
    }
    encoder.finish()?;
    let part = if ffmpeg.rotates_after_encoding(&probe) {
        let rotated = Partial::for_program(output)?;
        ffmpeg.rotate(part.temp_path(), &probe, rotated.temp_path())?;
        rotated
    } else {
        part
    };
    let written = ffmpeg
        .probe(part.temp_path())
        .context("cannot read the corrected clip back")?;
    if let Some(why) = audio_short(&probe, &written) {
        return Err(with_said(why));
    }
    // The frames are all there: damage that ffmpeg hid in them is for the user to look at.
    if let Some(said) = &said {
        reporter.line(&format!(
            "warning: {}: ffmpeg reported damaged data while decoding; its {read} frames came \
             through and were corrected, but may show it: {said}",
            input.display()
        ));
    }
    part.sync()?;
    commit_as(vec![part], c.existing)
}

/// Why the `read` frames that ffmpeg decoded of a clip, the last of them ending at `reached`
/// seconds, fall short of what the clip states (`probe`), if they do: the file is cut short, or
/// damaged past what the decoder can get over. `damaged`: ffmpeg reported damaged data.
///
/// A clip that states its frame count (MP4, MOV, AVI) falls short when fewer frames come than
/// it counts, and their times do not reach its stated length either; the count alone would
/// refuse a whole clip whose edit list hides frames that it still counts (a clip trimmed
/// without re-encoding, which keeps the frames from the key frame before the cut).
///
/// A clip that states only its length (Matroska and WebM that ffmpeg wrote) falls short when
/// the frames' times do not reach that length and ffmpeg reported damage: its nominal frame
/// rate cannot give a count (a variable-rate clip can have half the frames it says), and the
/// last frame's own duration is not known, so a whole clip whose last frame lasts long (a
/// screen recording's) would seem short; a cut one always makes ffmpeg say so ("File ended
/// prematurely"). A clip that states neither (a live recording's WebM) is taken as it comes,
/// unless no frame came at all.
fn frames_short(probe: &Probe, read: u64, reached: Option<f64>, damaged: bool) -> Option<String> {
    let reached = reached.unwrap_or(0.0);
    let slack = SHORT_BY_FRAMES as f64 * probe.frame_time();
    let end = probe.length.map(|length| probe.start + length);
    let count_short = probe.frames.map(|stated| read + SHORT_BY_FRAMES < stated);
    let time_short = end.map(|end| reached + slack < end);
    // No frame at all is short of anything, stated or not.
    let short = read == 0
        || match (count_short, time_short) {
            (Some(count), Some(time)) => count && time,
            (Some(count), None) => count,
            (None, Some(time)) => time && damaged,
            (None, None) => false,
        };
    if !short {
        return None;
    }
    let times = match end {
        Some(end) => format!(", up to {reached:.2} s of the {end:.2} s it states"),
        None => String::new(),
    };
    Some(match probe.frames {
        Some(stated) => format!(
            "its frames run out early: {read} read of the {stated} it states{times}; the file \
             is cut short or damaged, so nothing was written"
        ),
        None => format!(
            "its frames run out early: {read} read{times}; the file is cut short or damaged, \
             so nothing was written"
        ),
    })
}

/// Why the audio of the corrected clip (`written`, as ffprobe reads it) is shorter than the
/// clip says its audio is (`probe`), if it is: the encoder copies the audio from the clip, so
/// audio cut off there (with the video whole: a clip whose audio runs on after its picture)
/// comes out short.
fn audio_short(probe: &Probe, written: &Probe) -> Option<String> {
    probe
        .audio
        .iter()
        .zip(&written.audio)
        .enumerate()
        .find_map(|(index, (stated, came))| {
            let stated = stated.length?;
            let came = came.length.unwrap_or(0.0);
            (came + AUDIO_SHORT_BY < stated).then(|| {
                format!(
                    "its audio runs out early: audio stream {} has {came:.2} s of the \
                     {stated:.2} s it states; the file is cut short or damaged, so nothing was \
                     written",
                    index + 1
                )
            })
        })
}

/// Decoding, correcting and encoding a clip's frames, overlapped: a reader thread takes frames
/// from the decoder and a writer thread gives them to the encoder, with at most [`QUEUED`]
/// waiting on either side; frames are recycled, so a clip holds a fixed number.
struct Stages<'a> {
    decoder: &'a mut ffmpeg::Decoder,
    encoder: &'a mut ffmpeg::Encoder,
    /// The size of the clip's frames and of the corrected ones.
    sizes: ((u32, u32), (u32, u32)),
    bar: crate::progress::FrameBar,
}

impl Stages<'_> {
    /// Runs `correct(index, frame, out)` on every frame, in order, on this thread; stops the
    /// decoder and the encoder if it fails or Ctrl-C comes. The decoder and the encoder are
    /// still to be finished. Gives how many frames came from the decoder (all corrected).
    fn run(self, mut correct: impl FnMut(usize, &Frame, &mut Frame) -> Result<()>) -> Result<u64> {
        let Stages {
            decoder,
            encoder,
            sizes: (size, out_size),
            bar,
        } = self;
        let mut frames = decoder.frames();
        let mut sink = encoder.input();
        let (decoded_tx, decoded_rx) = sync_channel::<Frame>(QUEUED);
        let (corrected_tx, corrected_rx) = sync_channel::<Frame>(QUEUED);
        let (free_tx, free_rx) = channel::<Frame>();
        let (spare_tx, spare_rx) = channel::<Frame>();
        let (corrected, read, written) = std::thread::scope(|scope| {
            let reader = scope.spawn(move || -> Result<()> {
                loop {
                    let mut frame = free_rx.try_recv().unwrap_or_else(|_| Frame::new(size));
                    let [y, u, v] = &mut frame.0;
                    if !frames.read([y.as_mut(), u.as_mut(), v.as_mut()])? {
                        return Ok(());
                    }
                    if decoded_tx.send(frame).is_err() {
                        return Ok(());
                    }
                }
            });
            let writer = scope.spawn(move || -> Result<()> {
                for frame in corrected_rx {
                    let [y, u, v] = &frame.0;
                    sink.write([y.as_raw(), u.as_raw(), v.as_raw()])
                        .context("cannot send the frames to the encoder")?;
                    bar.advance();
                    let _ = spare_tx.send(frame);
                }
                Ok(())
            });
            let mut correct_all = || -> Result<u64> {
                let mut count = 0;
                for (index, frame) in decoded_rx.iter().enumerate() {
                    if interrupt::interrupted() {
                        return Err(Interrupted.into());
                    }
                    let mut out = spare_rx.try_recv().unwrap_or_else(|_| Frame::new(out_size));
                    correct(index, &frame, &mut out)?;
                    count += 1;
                    let _ = free_tx.send(frame);
                    if corrected_tx.send(out).is_err() {
                        // The writer stopped; its error says why.
                        break;
                    }
                }
                Ok(count)
            };
            let corrected = correct_all();
            if corrected.is_err() {
                decoder.kill();
                encoder.kill();
            }
            drop(corrected_tx);
            drop(decoded_rx);
            let written = writer.join().expect("the writer does not panic");
            let read = reader.join().expect("the reader does not panic");
            (corrected, read, written)
        });
        let count = corrected?;
        // An encoder or decoder that failed says why better than the broken pipe does.
        if written.is_err() {
            encoder.finish()?;
        }
        written?;
        if read.is_err() {
            decoder.finish()?;
        }
        read?;
        Ok(count)
    }
}

/// Remaps the three planes of `frame` into `out`.
fn remap_frame(
    frame: &Frame,
    maps: &FrameMaps,
    interpolation: Interpolation,
    fill: [u8; 3],
    out: &mut Frame,
) -> Result<()> {
    for (plane, ((source, target), value)) in frame.0.iter().zip(&mut out.0).zip(fill).enumerate() {
        let map = if plane == 0 { &maps.luma } else { &maps.chroma };
        let options = RemapOptions {
            interpolation,
            fill: Luma([value]),
        };
        remap_into(source, map, &options, target)?;
    }
    Ok(())
}

/// The fill colour in the clip's colour space (BT.709, BT.601 or BT.2020; unmarked clips of
/// 720 lines or more are taken to be BT.709, smaller ones BT.601) and levels.
fn fill_yuv([r, g, b]: [u8; 3], probe: &Probe) -> [u8; 3] {
    let (kr, kb) = match probe.colour.space.as_deref() {
        Some("bt709") => (0.2126, 0.0722),
        Some("bt2020nc" | "bt2020c") => (0.2627, 0.0593),
        Some(_) => (0.299, 0.114),
        None if probe.height >= 720 => (0.2126, 0.0722),
        None => (0.299, 0.114),
    };
    let [r, g, b] = [r, g, b].map(|v| f64::from(v) / 255.0);
    let luma = kr * r + (1.0 - kr - kb) * g + kb * b;
    let pb = (b - luma) / (2.0 * (1.0 - kb));
    let pr = (r - luma) / (2.0 * (1.0 - kr));
    let (black, white, colour) = if probe.colour.full_range {
        (0.0, 255.0, 255.0)
    } else {
        (16.0, 235.0, 224.0)
    };
    [
        black + (white - black) * luma,
        128.0 + colour * pb,
        128.0 + colour * pr,
    ]
    .map(|v| v.round().clamp(0.0, 255.0) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn probe(space: Option<&str>, height: u32, full_range: bool) -> Probe {
        Probe {
            index: 0,
            width: 2 * height,
            height,
            rate: (30, 1),
            frames: None,
            length: None,
            start: 0.0,
            rotation: 0,
            siting: lut_core::ChromaSiting::Left,
            colour: ffmpeg::Colour {
                space: space.map(str::to_string),
                full_range,
                ..ffmpeg::Colour::default()
            },
            audio: Vec::new(),
            tags: Vec::new(),
        }
    }

    #[test]
    fn the_fill_is_written_in_the_clips_colours() {
        let hd = probe(Some("bt709"), 1080, false);
        assert_eq!(fill_yuv([0, 0, 0], &hd), [16, 128, 128]);
        assert_eq!(fill_yuv([255, 255, 255], &hd), [235, 128, 128]);
        // BT.709 red: Y' = 0.2126, Cr at its top.
        assert_eq!(fill_yuv([255, 0, 0], &hd), [63, 102, 240]);
        // BT.601 red, for a small unmarked clip; full-range levels.
        assert_eq!(
            fill_yuv([255, 0, 0], &probe(None, 480, false)),
            [81, 90, 240]
        );
        assert_eq!(fill_yuv([0, 0, 0], &probe(None, 480, true)), [0, 128, 128]);
    }

    #[test]
    fn clips_are_known_by_name_or_by_their_first_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, bytes: &[u8]| {
            let path = dir.path().join(name);
            std::fs::write(&path, bytes).unwrap();
            path
        };
        assert!(is_clip(Path::new("missing.MOV")));
        assert!(is_clip(&write("clip.bin", b"\0\0\0\x20ftypisom\0\0\x02\0")));
        assert!(is_clip(&write("clip", &[0x1A, 0x45, 0xDF, 0xA3, 0x9F])));
        assert!(!is_clip(&write(
            "photo.heic",
            b"\0\0\0\x18ftypheic\0\0\0\0"
        )));
        assert!(!is_clip(&write("still", b"\0\0\0\x18ftypavif\0\0\0\0")));
        // A photo's extension is not second-guessed, whatever the file holds.
        assert!(!is_clip(&write("odd.jpg", &[0x1A, 0x45, 0xDF, 0xA3])));
        assert!(!is_clip(&write("short", b"ftyp")));
    }

    /// A probe of a 10 frames-a-second clip that states `frames` and `length` (seconds).
    fn stated(frames: Option<u64>, length: Option<f64>) -> Probe {
        Probe {
            rate: (10, 1),
            frames,
            length,
            ..probe(None, 480, false)
        }
    }

    #[test]
    fn a_clip_whose_frames_run_out_early_is_short() {
        // A faststart MP4 cut in half: 13 frames of 30, up to 1.3 s of 3 s.
        let cut = stated(Some(30), Some(3.0));
        assert_eq!(
            frames_short(&cut, 13, Some(1.3), true).unwrap(),
            "its frames run out early: 13 read of the 30 it states, up to 1.30 s of the 3.00 s \
             it states; the file is cut short or damaged, so nothing was written"
        );
        // Whole, or a frame or two off for an edit list, a B-frame delay or rounding.
        assert_eq!(frames_short(&cut, 30, Some(3.0), false), None);
        assert_eq!(frames_short(&cut, 28, Some(2.8), false), None);
        assert!(frames_short(&cut, 27, Some(2.7), false).is_some());
        // Trimmed without re-encoding: 60 frames kept from the key frame before the cut, 44
        // shown from 1.55 s on, which reach the edited length.
        let trimmed = stated(Some(60), Some(4.45));
        assert_eq!(frames_short(&trimmed, 44, Some(4.4), false), None);
        // Every frame there, the last one shown for 5 s: not short.
        let still_end = stated(Some(30), Some(8.0));
        assert_eq!(frames_short(&still_end, 30, Some(3.0), false), None);
        // A count alone.
        assert!(frames_short(&stated(Some(30), None), 13, Some(1.3), false).is_some());
        assert_eq!(
            frames_short(&stated(Some(30), None), 29, Some(2.9), false),
            None
        );
        // Nothing came: short of anything stated.
        assert!(frames_short(&cut, 0, None, true).is_some());
    }

    #[test]
    fn a_clip_that_states_only_its_length_is_short_where_ffmpeg_saw_damage() {
        // Matroska cut in half: ffmpeg says the file ended prematurely.
        let mkv = Probe {
            start: 0.021,
            ..stated(None, Some(3.0))
        };
        assert_eq!(
            frames_short(&mkv, 13, Some(1.3), true).unwrap(),
            "its frames run out early: 13 read, up to 1.30 s of the 3.02 s it states; the file is \
             cut short or damaged, so nothing was written"
        );
        // Whole, within two frames of its end.
        assert_eq!(frames_short(&mkv, 30, Some(2.9), true), None);
        assert_eq!(frames_short(&mkv, 29, Some(2.83), true), None);
        // A variable rate: 50 frames where the nominal rate would make 30.
        assert_eq!(frames_short(&mkv, 50, Some(3.021), false), None);
        // Short, but ffmpeg saw nothing wrong: a last frame that lasts long.
        assert_eq!(frames_short(&mkv, 20, Some(2.0), false), None);
        // Neither a count nor a length (a live recording's WebM), but for no frame at all.
        assert_eq!(frames_short(&stated(None, None), 3, Some(0.3), true), None);
        assert_eq!(
            frames_short(&stated(None, None), 0, None, false).unwrap(),
            "its frames run out early: 0 read; the file is cut short or damaged, so nothing was \
             written"
        );
    }

    #[test]
    fn audio_cut_off_after_the_picture_is_short() {
        let audio = |lengths: &[Option<f64>]| Probe {
            audio: lengths
                .iter()
                .map(|&length| ffmpeg::Audio {
                    codec: Some("aac".into()),
                    length,
                })
                .collect(),
            ..probe(None, 480, false)
        };
        let clip = audio(&[Some(4.021), Some(2.0)]);
        assert_eq!(
            audio_short(&clip, &audio(&[Some(4.0315), Some(1.41)])).unwrap(),
            "its audio runs out early: audio stream 2 has 1.41 s of the 2.00 s it states; the \
             file is cut short or damaged, so nothing was written"
        );
        // Whole: an audio frame shorter or longer is rounding and padding.
        assert_eq!(audio_short(&clip, &audio(&[Some(4.0), Some(1.98)])), None);
        // Audio shorter than the picture in the clip itself, as it says: whole.
        assert_eq!(
            audio_short(&audio(&[Some(1.5)]), &audio(&[Some(1.5)])),
            None
        );
        // A stream that states no length is taken as it comes.
        assert_eq!(audio_short(&audio(&[None]), &audio(&[Some(0.2)])), None);
    }
}
