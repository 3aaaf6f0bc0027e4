//! `lut undistort`: correct batches of photos and clips into perspective views, panoramas or
//! ideal fisheyes (clips through [`crate::video`]).

use anyhow::{Context, Result, anyhow, bail};
use image::{DynamicImage, Luma, LumaA, Pixel, Rgb, Rgba};
use lut_core::{
    AnyView, GpuCorrector, GpuRemapper, Image, Interpolation, Map, RemapOptions, Table,
};
use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use crate::cli::{FormatArg, InterpArg, UndistortArgs};
use crate::files::load_table;
use crate::inputs::{self, Job, Shard};
use crate::interrupt;
use crate::outputs::{AlreadyThere, Existing, Interrupted, Partial, commit_as};
use crate::photo;
use crate::progress::Reporter;
use crate::video::{self, Clips};

/// `--jobs` may ask for at most this many threads per core.
const MAX_JOBS_PER_CORE: usize = 4;

/// JPEG quality when `--quality` is not given.
const DEFAULT_JPEG_QUALITY: u8 = 90;

/// Where the tables come from: one for every photo, or lensfun's database per photo.
enum Source {
    /// The table given.
    Table(Table),
    /// `--lens`: each photo's lens from lensfun's database, its table built on first use.
    Lensfun(Box<crate::lensfun::Tables>),
}

/// The validated settings of one run.
struct Settings {
    source: Source,
    view: AnyView,
    interpolation: Interpolation,
    fill: [u8; 4],
    format: FormatArg,
    quality: u8,
    max_pixels: u64,
    /// What to do with an output another run writes after this one planned its own: keep it,
    /// unless `--overwrite`.
    existing: Existing,
    /// The `--jobs` threads that build maps and remap.
    pool: rayon::ThreadPool,
    /// `--gpu`: the device that builds the maps and remaps instead of the pool.
    gpu: Option<GpuRemapper>,
    clips: Clips,
}

impl Settings {
    fn new(args: &UndistortArgs, log: &mut dyn Write) -> Result<Self> {
        // Every flag is checked before the table is loaded (which can mean building it).
        let fill = parse_fill(&args.fill)?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = args.jobs.map_or(cores, usize::from);
        if threads > MAX_JOBS_PER_CORE * cores {
            bail!(
                "--jobs {threads}: at most {} on this machine ({MAX_JOBS_PER_CORE} per core); \
                 more threads than that only add start-up time and memory",
                MAX_JOBS_PER_CORE * cores
            );
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .context("cannot start the worker threads")?;
        let view = crate::view_args::build_view(&args.view)?;
        let clips = Clips::new(args)?;
        let gpu = args
            .gpu
            .then(GpuRemapper::new)
            .transpose()
            .context("--gpu")?;
        if let (Some(gpu), true) = (&gpu, args.verbose) {
            writeln!(log, "correcting on {}", gpu.adapter_name())?;
        }
        let source = match (&args.lens, table_path(args)) {
            (Some(lens), _) => {
                if gpu.is_some() {
                    bail!(
                        "--gpu: with --lens the tables are built per photo on the CPU; build the \
                         lens' table with `lut samples --lensfun` and `lut build` to correct on \
                         the GPU"
                    );
                }
                let s = &args.table_args.smoothing;
                if args.table_args.max_phi.is_some()
                    || args.table_args.keep_outliers
                    || s.exact
                    || s.smoothing.is_some()
                {
                    bail!(
                        "--max-phi, --keep-outliers, --exact and --smoothing apply to a table \
                         built from a samples file, not to --lens"
                    );
                }
                let db = crate::lensfun::load_database(args.lensfun_db.as_deref())?;
                let wanted = crate::lensfun::Wanted::new(lens, args.camera.as_deref(), args.focal);
                Source::Lensfun(Box::new(crate::lensfun::Tables::new(db, wanted)))
            }
            (None, Some(path)) => {
                let table = load_table(path, &args.table_args, log)?;
                if table.image_size().is_none() {
                    writeln!(
                        log,
                        "{}: the samples declare no image size ('# image: WxH'), so the table is \
                         applied to every photo in the samples' own pixel coordinates, unscaled",
                        path.display()
                    )?;
                }
                Source::Table(table)
            }
            (None, None) => bail!(
                "give the table (a .lut file or a samples CSV) before the photos, or --lens auto \
                 to take each photo's lens from lensfun's database"
            ),
        };
        Ok(Settings {
            source,
            view,
            interpolation: match args.interp {
                InterpArg::Nearest => Interpolation::Nearest,
                InterpArg::Bilinear => Interpolation::Bilinear,
                InterpArg::Bicubic => Interpolation::Bicubic,
                InterpArg::Area => Interpolation::Area,
            },
            fill,
            format: args.format,
            quality: args.quality.unwrap_or(DEFAULT_JPEG_QUALITY),
            max_pixels: (args.max_megapixels * 1e6) as u64,
            existing: if args.overwrite {
                Existing::Replace
            } else {
                Existing::Keep
            },
            pool,
            gpu,
            clips,
        })
    }
}

/// `GRAY`, `R,G,B` or `R,G,B,A` (0-255; alpha defaults to opaque).
fn parse_fill(text: &str) -> Result<[u8; 4]> {
    let values: Vec<u8> = text
        .split(',')
        .map(|v| v.trim().parse::<u8>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| anyhow!("--fill {text}: expected GRAY, R,G,B or R,G,B,A with values 0-255"))?;
    Ok(match values[..] {
        [g] => [g, g, g, 255],
        [r, g, b] => [r, g, b, 255],
        [r, g, b, a] => [r, g, b, a],
        _ => bail!("--fill {text}: expected GRAY, R,G,B or R,G,B,A with values 0-255"),
    })
}

/// What became of one photo.
enum Outcome {
    Corrected,
    /// Its output exists and `--overwrite` was not given.
    Skipped,
    Failed(String),
    /// Ctrl-C came before it was finished; nothing of it was written.
    NotDone,
}

fn check_interrupt() -> Result<()> {
    if interrupt::interrupted() {
        return Err(Interrupted.into());
    }
    Ok(())
}

/// Where a photo's output goes, or why it has none.
enum Plan {
    Write(PathBuf),
    Skip(PathBuf),
    Refuse(String),
}

/// What correcting photos of one size takes: the view's map on the CPU, or with `--gpu` the
/// table on the GPU (which makes the map itself, per photo).
enum Prepared<'a> {
    Map(Map),
    Gpu(GpuCorrector<'a>),
}

/// What a run has prepared, one per distinct photo size, each made once even when several
/// threads need it at the same time.
#[derive(Default)]
struct Maps<'a> {
    by_size: Mutex<HashMap<MapKey, Arc<MapCell<'a>>>>,
}

/// A map's key: the lens table it is of (`None`: the run's one table) and the photo size.
type MapKey = (Option<crate::lensfun::Key>, (u32, u32));

/// A map (or GPU corrector) made once, or why it could not be.
type MapCell<'a> = OnceLock<Result<Prepared<'a>, String>>;

impl<'a> Maps<'a> {
    /// What photos of `size` need, made on first use: with the one table of the run, or with
    /// a lens' table (`lens`, under its key).
    fn get(
        &self,
        settings: &'a Settings,
        lens: Option<&crate::lensfun::PhotoTable>,
        size: (u32, u32),
        reporter: &Reporter,
    ) -> Arc<MapCell<'a>> {
        let cell = self
            .by_size
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .entry((lens.map(|l| l.key), size))
            .or_default()
            .clone();
        cell.get_or_init(|| {
            let table = match (lens, &settings.source) {
                (Some(l), _) => l.table.as_ref(),
                (None, Source::Table(t)) => t,
                (None, Source::Lensfun(_)) => return Err("no lens chosen for the photo".into()),
            };
            let prepared = match (&settings.gpu, &settings.source) {
                (Some(gpu), Source::Table(table)) => {
                    gpu.corrector(table, size.0, size.1).map(Prepared::Gpu)
                }
                (Some(_), Source::Lensfun(_)) => unreachable!("--gpu is refused with --lens"),
                (None, _) => {
                    reporter.status(&format!(
                        "building the map for {}x{} photos",
                        size.0, size.1
                    ));
                    let map = settings
                        .pool
                        .install(|| Map::new(table, &settings.view, size.0, size.1));
                    reporter.status("");
                    map.map(Prepared::Map)
                }
            };
            prepared.map_err(|e| e.to_string())
        });
        cell
    }
}

pub fn run(args: &UndistortArgs) -> Result<ExitCode> {
    let start = Instant::now();
    // Not locked: the signal handler writes to stderr while the table is built.
    let mut notes = std::io::stderr();
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    check_flags(args)?;
    let settings = Settings::new(args, &mut notes)?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create the output folder {}", args.output.display()))?;
    let paths = photo_paths(args);
    let expanded = inputs::expand(&inputs::Sources {
        paths: &paths,
        files_from: args.files_from.as_deref(),
        recursive: args.recursive,
        output: Some(&args.output),
    })?;
    let clips: Vec<bool> = expanded
        .jobs
        .iter()
        .map(|j| video::is_clip(&j.input))
        .collect();
    let plans = plan_outputs(
        &expanded.jobs,
        &clips,
        table_path(args),
        args,
        settings.format,
    )?;
    let work: Vec<(&Job, &Plan, bool)> = expanded
        .jobs
        .iter()
        .zip(&plans)
        .zip(&clips)
        .map(|((job, plan), &clip)| (job, plan, clip))
        .enumerate()
        .filter(|(position, _)| shard.is_none_or(|s| s.takes(*position)))
        .map(|(_, pair)| pair)
        .collect();

    let noun = match work.iter().filter(|(_, _, clip)| *clip).count() {
        0 => "photos",
        n if n == work.len() => "clips",
        _ => "files",
    };
    let reporter = Reporter::new(work.len(), noun, args.verbose);
    for (input, reason) in &expanded.problems {
        reporter.failure(&format!("error: {input}: {reason}"));
    }
    // From here a signal lets the batch stop between steps and report.
    interrupt::allow_grace(BATCH_GRACE);
    let outcomes = correct_all(&settings, &work, &reporter);
    interrupt::finishing();
    reporter.finish();
    summarise(&work, &outcomes, &expanded.problems, noun, start)
}

/// The table given, if any: with `--lens` the first name on the command line is a photo.
fn table_path(args: &UndistortArgs) -> Option<&Path> {
    match args.lens {
        Some(_) => None,
        None => args.table.as_deref(),
    }
}

/// The photos named on the command line (with `--lens`, the first name too).
fn photo_paths(args: &UndistortArgs) -> Vec<PathBuf> {
    match (&args.lens, &args.table) {
        (Some(_), Some(first)) => std::iter::once(first.clone())
            .chain(args.images.iter().cloned())
            .collect(),
        _ => args.images.clone(),
    }
}

/// How long a batch has after Ctrl-C (or SIGTERM, SIGHUP) to finish its steps in progress and
/// report; a photo still in progress then is abandoned, unwritten.
const BATCH_GRACE: Duration = Duration::from_secs(1);

/// Refuses flags that contradict each other or cannot be right.
fn check_flags(args: &UndistortArgs) -> Result<()> {
    if args.quality.is_some() && args.format != FormatArg::Jpeg {
        bail!(
            "--quality applies to JPEG; PNG, TIFF and WebP are written lossless (use --format jpeg)"
        );
    }
    if args.suffix.contains(['/', std::path::MAIN_SEPARATOR]) {
        bail!(
            "--suffix {}: must not contain a path separator",
            args.suffix
        );
    }
    Ok(())
}

/// Corrects every photo and clip of `work`, in list order, and says how each went (not done
/// for those an interruption left).
fn correct_all(
    settings: &Settings,
    work: &[(&Job, &Plan, bool)],
    reporter: &Reporter,
) -> Vec<Outcome> {
    let maps = Maps::default();
    let outcomes: Vec<Mutex<Option<Outcome>>> = work.iter().map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let threads = settings.pool.current_num_threads();
    // `threads + 1` workers (one with `--jobs 1`, one photo at a time) take photos in list
    // order, so the number of photos in memory is at most that; each photo's map and remap run
    // on the pool. The worker more than threads keeps the cores busy while a photo is read,
    // checked or written on one thread: 200 JPEGs on 2 cores took 2.80 s with 3 workers, 2.97 s
    // with 2 (BENCHMARKS.md). The workers stay outside the pool: a pool thread waiting inside a
    // parallel loop runs other queued pool jobs, which must never be whole photos (it could
    // start a second photo, or wait for the map it is itself building).
    std::thread::scope(|scope| {
        let workers = if threads > 1 { threads + 1 } else { 1 };
        for _ in 0..workers.min(work.len()) {
            scope.spawn(|| {
                loop {
                    let index = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&(job, plan, clip)) = work.get(index) else {
                        break;
                    };
                    let outcome = process(settings, &maps, job, plan, clip, reporter);
                    reporter.advance();
                    *outcomes[index].lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
                }
            });
        }
    });
    outcomes
        .into_iter()
        .map(|o| {
            o.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or(Outcome::NotDone)
        })
        .collect()
}

/// Writes the batch's summary (what was corrected, skipped, failed or not done, and the
/// problems with the inputs) and gives the exit code.
fn summarise(
    work: &[(&Job, &Plan, bool)],
    outcomes: &[Outcome],
    problems: &[(String, String)],
    noun: &str,
    start: Instant,
) -> Result<ExitCode> {
    let count = |f: fn(&Outcome) -> bool| outcomes.iter().filter(|o| f(o)).count();
    let corrected = count(|o| matches!(o, Outcome::Corrected));
    let skipped = count(|o| matches!(o, Outcome::Skipped));
    let not_done = count(|o| matches!(o, Outcome::NotDone));
    let failures: Vec<(&Job, &str)> = work
        .iter()
        .zip(outcomes)
        .filter_map(|((job, _, _), o)| match o {
            Outcome::Failed(reason) => Some((*job, reason.as_str())),
            _ => None,
        })
        .collect();
    // Every photo is counted once: corrected, skipped, failed or (after Ctrl-C) not done; the
    // inputs that gave no photo at all are counted apart.
    let mut log = std::io::stderr().lock();
    let noun = match noun {
        "photos" => "photo(s)",
        "clips" => "clip(s)",
        _ => "file(s)",
    };
    write!(log, "corrected {corrected} of {} {noun}", work.len())?;
    if skipped > 0 {
        write!(
            log,
            ", skipped {skipped} whose output exists (--overwrite replaces them)"
        )?;
    }
    if !failures.is_empty() {
        write!(log, ", {} failed", failures.len())?;
    }
    if !problems.is_empty() {
        write!(log, ", and {} problem(s) with the inputs", problems.len())?;
    }
    writeln!(log, ", in {:.2} s", start.elapsed().as_secs_f64())?;
    for (job, reason) in &failures {
        writeln!(log, "  failed: {}: {reason}", job.input.display())?;
    }
    for (input, reason) in problems {
        writeln!(log, "  input: {input}: {reason}")?;
    }
    let leftovers = crate::outputs::unclaimed_leftovers();
    if !leftovers.is_empty() {
        writeln!(
            log,
            "note: {} temporary file(s) of another machine's or an older version's run, left \
             alone (delete them when no `lut` is writing there):",
            leftovers.len()
        )?;
        for path in &leftovers {
            writeln!(log, "  {}", path.display())?;
        }
    }
    if interrupt::interrupted() {
        writeln!(
            log,
            "interrupted: {not_done} {noun} not corrected; nothing of them was written"
        )?;
        return Ok(interrupt::exit_code());
    }
    Ok(if failures.is_empty() && problems.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Corrects one photo or clip as planned, telling the reporter.
fn process<'a>(
    settings: &'a Settings,
    maps: &Maps<'a>,
    job: &Job,
    plan: &Plan,
    clip: bool,
    reporter: &Reporter,
) -> Outcome {
    let input = job.input.display();
    match plan {
        Plan::Skip(output) => {
            reporter.detail(&format!("{input}: skipped, {} exists", output.display()));
            Outcome::Skipped
        }
        Plan::Refuse(reason) => {
            reporter.failure(&format!("error: {input}: {reason}"));
            Outcome::Failed(reason.clone())
        }
        Plan::Write(output) => match if clip {
            correct_clip(settings, &job.input, output, reporter)
        } else {
            correct_one(settings, maps, &job.input, output, reporter)
        } {
            Ok(()) => {
                reporter.detail(&format!("{input} -> {}", output.display()));
                Outcome::Corrected
            }
            Err(e) if e.downcast_ref::<Interrupted>().is_some() => Outcome::NotDone,
            Err(e) if e.downcast_ref::<AlreadyThere>().is_some() => {
                reporter.detail(&format!("{input}: skipped, {e}"));
                Outcome::Skipped
            }
            Err(e) => {
                let reason = format!("{e:#}");
                reporter.failure(&format!("error: {input}: {reason}"));
                Outcome::Failed(reason)
            }
        },
    }
}

/// The output path of every job: its relative path under the output folder, with the suffix
/// and the format's extension (a clip's: MP4). An output that would replace an input (or the
/// table) is refused for that photo, one that several photos would share for each of them; one
/// that exists is skipped unless `--overwrite`.
fn plan_outputs(
    jobs: &[Job],
    clips: &[bool],
    table: Option<&Path>,
    args: &UndistortArgs,
    format: FormatArg,
) -> Result<Vec<Plan>> {
    let dir = &args.output;
    let inputs: HashSet<PathBuf> = jobs
        .iter()
        .map(|j| j.input.as_path())
        .chain(table)
        .filter_map(|p| std::fs::canonicalize(p).ok())
        .collect();
    // The output of every job, or why it has none.
    let outputs: Vec<std::result::Result<PathBuf, String>> = jobs
        .iter()
        .zip(clips)
        .map(|(job, &clip)| {
            let Some(stem) = job.relative.file_stem() else {
                return Err(format!("{} has no file name", job.input.display()));
            };
            let mut name = stem.to_os_string();
            name.push(&args.suffix);
            name.push(".");
            name.push(if clip {
                video::OUTPUT_EXTENSION
            } else {
                format.extension()
            });
            let output = dir.join(job.relative.with_file_name(name));
            let replaces_input = output
                .parent()
                .and_then(|p| std::fs::canonicalize(p).ok())
                .zip(output.file_name())
                .is_some_and(|(parent, name)| inputs.contains(&parent.join(name)));
            if replaces_input {
                return Err(format!(
                    "the output {} would replace an input; choose another output folder, \
                     --suffix or --format",
                    output.display()
                ));
            }
            Ok(output)
        })
        .collect();
    // An output that two photos would share is refused for all of them, so what is written
    // never depends on the order of the inputs.
    let mut claimants: HashMap<&Path, Vec<&Path>> = HashMap::new();
    for (job, output) in jobs.iter().zip(&outputs) {
        if let Ok(output) = output {
            claimants.entry(output).or_default().push(&job.input);
        }
    }
    Ok(jobs
        .iter()
        .zip(&outputs)
        .map(|(job, output)| match output {
            Err(reason) => Plan::Refuse(reason.clone()),
            Ok(output) => {
                let others: Vec<String> = claimants[output.as_path()]
                    .iter()
                    .filter(|&&input| input != job.input)
                    .map(|input| input.display().to_string())
                    .collect();
                if !others.is_empty() {
                    Plan::Refuse(format!(
                        "{} would also be the output of {}; give the photos distinct names, \
                         or correct them into different folders",
                        output.display(),
                        others.join(", ")
                    ))
                } else if output.exists() && !args.overwrite {
                    Plan::Skip(output.clone())
                } else {
                    Plan::Write(output.clone())
                }
            }
        })
        .collect())
}

fn correct_one<'a>(
    settings: &'a Settings,
    maps: &Maps<'a>,
    input: &Path,
    output: &Path,
    reporter: &Reporter,
) -> Result<()> {
    check_interrupt()?;
    // The caller names the input in every message; these say what went wrong with it.
    let photo = photo::read_into(input, settings.max_pixels, SPARE.with(|s| s.photo.take()))?;
    check_interrupt()?;
    let size = (photo.width(), photo.height());
    let lens = match &settings.source {
        Source::Lensfun(tables) => {
            let chosen = tables.for_photo(input, size)?;
            reporter.detail(&format!("{}: {}", input.display(), chosen.description));
            Some(chosen)
        }
        Source::Table(_) => None,
    };
    let cell = maps.get(settings, lens.as_ref(), size, reporter);
    let prepared = match cell.get() {
        Some(Ok(prepared)) => prepared,
        Some(Err(e)) => bail!("{e}"),
        None => unreachable!("the map was just built"),
    };
    let spare = SPARE.with(|s| s.output.take());
    let corrected = settings
        .pool
        .install(|| remap_dynamic(&photo, prepared, settings, spare))?;
    SPARE.with(|s| s.photo.set(pixels_8_bit(photo)));
    check_interrupt()?;
    if let Some(dir) = output.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the folder {}", dir.display()))?;
    }
    // After Ctrl-C the temporary file is removed and the output never appears.
    let part = Partial::written(output, |w| {
        photo::encode(&corrected, settings.format, settings.quality, w)
    })?;
    SPARE.with(|s| s.output.set(pixels_8_bit(corrected)));
    commit_as(vec![part], settings.existing)
}

/// A worker's buffers for 8-bit photos, kept from one photo to the next: the decoder and
/// `remap` write every pixel, so they are neither cleared nor allocated again (4.5 % of a
/// batch's CPU went to clearing new ones).
#[derive(Default)]
struct Spare {
    /// The decoded photo's.
    photo: std::cell::Cell<Vec<u8>>,
    /// The corrected one's.
    output: std::cell::Cell<Vec<u8>>,
}

thread_local! {
    static SPARE: Spare = Spare::default();
}

/// An 8-bit image's pixels, to be reused; none for other images.
fn pixels_8_bit(image: DynamicImage) -> Vec<u8> {
    match image {
        DynamicImage::ImageLuma8(i) => i.into_raw(),
        DynamicImage::ImageLumaA8(i) => i.into_raw(),
        DynamicImage::ImageRgb8(i) => i.into_raw(),
        DynamicImage::ImageRgba8(i) => i.into_raw(),
        _ => Vec::new(),
    }
}

/// Corrects a clip (see [`crate::video`]).
fn correct_clip(
    settings: &Settings,
    input: &Path,
    output: &Path,
    reporter: &Reporter,
) -> Result<()> {
    let [r, g, b, _] = settings.fill;
    // With --lens, what the clip's container says of its camera, lens and focal length (where
    // the flags leave them open) picks the table, as a photo's EXIF does.
    let pick;
    let table = match &settings.source {
        Source::Table(table) => video::ClipTable::Given(table),
        Source::Lensfun(tables) => {
            pick = |tags: &[(String, String)], size: (u32, u32)| {
                let tags = crate::lensfun::Exif::of_clip(tags);
                let chosen = tables.for_exif(Some(&tags), size)?;
                Ok((chosen.table, chosen.description))
            };
            video::ClipTable::Picked(&pick)
        }
    };
    video::correct(
        &video::Correction {
            table,
            view: &settings.view,
            interpolation: settings.interpolation,
            fill: [r, g, b],
            max_pixels: settings.max_pixels,
            existing: settings.existing,
            pool: &settings.pool,
            gpu: settings.gpu.as_ref(),
            clips: &settings.clips,
        },
        input,
        output,
        reporter,
    )
}

/// Remaps a decoded photo in its own pixel format (8- or 16-bit gray, gray+alpha, RGB, RGBA;
/// floating-point photos are corrected as 16-bit), on the GPU with `--gpu` (8-bit only); an
/// 8-bit photo on the CPU into `spare`'s memory.
fn remap_dynamic(
    photo: &DynamicImage,
    prepared: &Prepared,
    s: &Settings,
    spare: Vec<u8>,
) -> Result<DynamicImage> {
    let [r, g, b, a] = s.fill;
    let gray = ((u16::from(r) * 77 + u16::from(g) * 150 + u16::from(b) * 29) >> 8) as u8;
    let wide = |v: u8| u16::from(v) * 257;
    let map = match prepared {
        Prepared::Map(map) => map,
        Prepared::Gpu(gpu) => {
            return Ok(match photo {
                DynamicImage::ImageLuma8(src) => {
                    gpu.correct(src, &s.view, &options(s, Luma([gray])))?.into()
                }
                DynamicImage::ImageLumaA8(src) => gpu
                    .correct(src, &s.view, &options(s, LumaA([gray, a])))?
                    .into(),
                DynamicImage::ImageRgb8(src) => gpu
                    .correct(src, &s.view, &options(s, Rgb([r, g, b])))?
                    .into(),
                DynamicImage::ImageRgba8(src) => gpu
                    .correct(src, &s.view, &options(s, Rgba([r, g, b, a])))?
                    .into(),
                _ => bail!(
                    "--gpu corrects 8-bit photos; this one is {:?} (correct it without --gpu)",
                    photo.color()
                ),
            });
        }
    };
    Ok(match photo {
        DynamicImage::ImageLuma8(src) => go_into(src, map, s, Luma([gray]), spare)?.into(),
        DynamicImage::ImageLumaA8(src) => go_into(src, map, s, LumaA([gray, a]), spare)?.into(),
        DynamicImage::ImageRgb8(src) => go_into(src, map, s, Rgb([r, g, b]), spare)?.into(),
        DynamicImage::ImageRgba8(src) => go_into(src, map, s, Rgba([r, g, b, a]), spare)?.into(),
        DynamicImage::ImageLuma16(src) => go(src, map, s, Luma([wide(gray)]))?.into(),
        DynamicImage::ImageLumaA16(src) => go(src, map, s, LumaA([wide(gray), wide(a)]))?.into(),
        DynamicImage::ImageRgb16(src) => go(src, map, s, Rgb([wide(r), wide(g), wide(b)]))?.into(),
        DynamicImage::ImageRgba16(src) => {
            go(src, map, s, Rgba([wide(r), wide(g), wide(b), wide(a)]))?.into()
        }
        other if other.color().has_alpha() => go(
            &other.to_rgba16(),
            map,
            s,
            Rgba([wide(r), wide(g), wide(b), wide(a)]),
        )?
        .into(),
        other => go(&other.to_rgb16(), map, s, Rgb([wide(r), wide(g), wide(b)]))?.into(),
    })
}

/// `remap` on the CPU of an 8-bit photo, into `buffer`'s memory.
fn go_into<P>(
    src: &Image<P>,
    map: &Map,
    s: &Settings,
    fill: P,
    mut buffer: Vec<u8>,
) -> Result<Image<P>>
where
    P: Pixel<Subpixel = u8> + Send + Sync,
{
    let (w, h) = map.size();
    buffer.resize(w as usize * h as usize * usize::from(P::CHANNEL_COUNT), 0);
    let mut out = Image::<P>::from_raw(w, h, buffer).expect("the buffer has the image's size");
    lut_core::remap_into(src, map, &options(s, fill), &mut out)?;
    Ok(out)
}

/// `remap` on the CPU.
fn go<P>(src: &Image<P>, map: &Map, s: &Settings, fill: P) -> Result<Image<P>>
where
    P: Pixel + Send + Sync,
    P::Subpixel: lut_core::Channel,
{
    Ok(lut_core::remap(src, map, &options(s, fill))?)
}

/// The run's sampling with the fill in the photo's pixel type.
fn options<P: Pixel>(s: &Settings, fill: P) -> RemapOptions<P> {
    RemapOptions {
        interpolation: s.interpolation,
        fill,
    }
}
