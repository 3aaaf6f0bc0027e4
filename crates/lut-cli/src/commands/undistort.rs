//! `lut undistort`: correct photos into perspective views, panoramas or ideal fisheyes.

use anyhow::{Context, Result, anyhow, bail};
use image::{DynamicImage, Luma, LumaA, Pixel, Rgb, Rgba};
use lut_core::{Image, Interpolation, Map, RemapOptions, Table, View};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::cli::{FormatArg, InterpArg, UndistortArgs};
use crate::files::{load_table, write_atomically};

/// The most memory one decoded photo may take (a 12 MP RGB8 photo takes 36 MB).
const MAX_DECODED_BYTES: u64 = 4 << 30;

/// The validated settings of one run.
struct Settings {
    table: Table,
    view: Box<dyn View>,
    interpolation: Interpolation,
    fill: [u8; 4],
    format: FormatArg,
}

impl Settings {
    fn new(args: &UndistortArgs, log: &mut dyn Write) -> Result<Self> {
        // Every flag is checked before the table is loaded (which can mean building it).
        let fill = parse_fill(&args.fill)?;
        let view = crate::view_args::build_view(args)?;
        let table = load_table(&args.table, &args.table_args, log)?;
        if table.image_size().is_none() {
            writeln!(
                log,
                "{}: the samples declare no image size ('# image: WxH'), so the table is applied \
                 to every photo in the samples' own pixel coordinates, unscaled",
                args.table.display()
            )?;
        }
        Ok(Settings {
            table,
            view,
            interpolation: match args.interp {
                InterpArg::Nearest => Interpolation::Nearest,
                InterpArg::Bilinear => Interpolation::Bilinear,
                InterpArg::Bicubic => Interpolation::Bicubic,
            },
            fill,
            format: args.format,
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

/// Outcome of the whole run, for the summary.
#[derive(Default)]
struct Tally {
    corrected: usize,
    failed: Vec<PathBuf>,
}

pub fn run(args: &UndistortArgs, log: &mut dyn Write) -> Result<bool> {
    let start = Instant::now();
    let settings = Settings::new(args, log)?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create the output folder {}", args.output.display()))?;
    let outputs = plan_outputs(&args.images, &args.output, settings.format)?;
    // One map per distinct source size.
    let mut maps: HashMap<(u32, u32), Map> = HashMap::new();
    let mut tally = Tally::default();
    for (input, output) in args.images.iter().zip(&outputs) {
        let result = match output {
            Ok(output) => correct_one(&settings, &mut maps, input, output),
            Err(e) => Err(anyhow!("{e}")),
        };
        match result {
            Ok(()) => {
                tally.corrected += 1;
                if let Ok(output) = output {
                    writeln!(log, "{} -> {}", input.display(), output.display())?;
                }
            }
            Err(e) => {
                writeln!(log, "error: {}: {e:#}", input.display())?;
                tally.failed.push(input.clone());
            }
        }
    }
    // Each failure's reason was given as it happened; the summary names the files.
    writeln!(
        log,
        "corrected {} of {} image(s) in {:.2} s{}",
        tally.corrected,
        args.images.len(),
        start.elapsed().as_secs_f64(),
        if tally.failed.is_empty() {
            String::new()
        } else {
            let names: Vec<String> = tally
                .failed
                .iter()
                .map(|p| p.display().to_string())
                .collect();
            format!("; {} failed: {}", names.len(), names.join(", "))
        }
    )?;
    Ok(tally.failed.is_empty())
}

/// The output path of every input: same base name in the output folder. An output that would
/// replace an input, or that two inputs would share, is refused for that input.
fn plan_outputs(
    inputs: &[PathBuf],
    dir: &Path,
    format: FormatArg,
) -> Result<Vec<std::result::Result<PathBuf, String>>> {
    let canonical_inputs: Vec<Option<PathBuf>> = inputs
        .iter()
        .map(|p| std::fs::canonicalize(p).ok())
        .collect();
    let canonical_dir = std::fs::canonicalize(dir)
        .with_context(|| format!("cannot open the output folder {}", dir.display()))?;
    let mut claimed: HashMap<PathBuf, &Path> = HashMap::new();
    Ok(inputs
        .iter()
        .map(|input| {
            let stem = input
                .file_stem()
                .ok_or_else(|| format!("{} has no file name", input.display()))?;
            let mut name = stem.to_os_string();
            name.push(".");
            name.push(format.extension());
            let output = dir.join(&name);
            if canonical_inputs.iter().flatten().any(|i| *i == canonical_dir.join(&name)) {
                return Err(format!(
                    "the output {} would replace an input; choose another output folder or --format",
                    output.display()
                ));
            }
            if let Some(first) = claimed.get(&output) {
                return Err(format!(
                    "the output {} is already written for {}",
                    output.display(),
                    first.display()
                ));
            }
            claimed.insert(output.clone(), input);
            Ok(output)
        })
        .collect())
}

fn correct_one(
    settings: &Settings,
    maps: &mut HashMap<(u32, u32), Map>,
    input: &Path,
    output: &Path,
) -> Result<()> {
    // The caller names the input in every message; these say what went wrong with it. The
    // whole file is read first, so that pipes (`/dev/stdin`) work too.
    let bytes = std::fs::read(input).context("cannot open")?;
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .context("cannot read")?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_DECODED_BYTES);
    reader.limits(limits);
    let photo = reader.decode().map_err(|e| match e {
        image::ImageError::Limits(_) => anyhow!(
            "cannot decode the image: it needs more than the {} GiB that `lut` allows one photo",
            MAX_DECODED_BYTES >> 30
        ),
        other => anyhow::Error::new(other).context("cannot decode the image"),
    })?;
    let size = (photo.width(), photo.height());
    let map = match maps.entry(size) {
        std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
        std::collections::hash_map::Entry::Vacant(e) => {
            e.insert(Map::new(&settings.table, &settings.view, size.0, size.1)?)
        }
    };
    let corrected = remap_dynamic(&photo, map, settings)?;
    let corrected = match (settings.format, corrected) {
        // JPEG holds neither alpha nor 16 bits.
        (FormatArg::Jpeg, image) => DynamicImage::ImageRgb8(image.to_rgb8()),
        // The TIFF encoder has no gray+alpha.
        (FormatArg::Tiff, image @ DynamicImage::ImageLumaA8(_)) => image.to_rgba8().into(),
        (FormatArg::Tiff, image @ DynamicImage::ImageLumaA16(_)) => image.to_rgba16().into(),
        (_, image) => image,
    };
    write_atomically(output, |w| {
        corrected.write_to(w, settings.format.image_format())?;
        Ok(())
    })
}

/// Remaps a decoded photo in its own pixel format (8- or 16-bit gray, gray+alpha, RGB, RGBA;
/// floating-point photos are corrected as 16-bit).
fn remap_dynamic(photo: &DynamicImage, map: &Map, s: &Settings) -> Result<DynamicImage> {
    let [r, g, b, a] = s.fill;
    let gray = ((u16::from(r) * 77 + u16::from(g) * 150 + u16::from(b) * 29) >> 8) as u8;
    let wide = |v: u8| u16::from(v) * 257;
    fn go<P>(src: &Image<P>, map: &Map, interpolation: Interpolation, fill: P) -> Result<Image<P>>
    where
        P: Pixel + Send + Sync,
        P::Subpixel: Send + Sync,
    {
        Ok(lut_core::remap(
            src,
            map,
            &RemapOptions {
                interpolation,
                fill,
            },
        )?)
    }
    let i = s.interpolation;
    Ok(match photo {
        DynamicImage::ImageLuma8(src) => go(src, map, i, Luma([gray]))?.into(),
        DynamicImage::ImageLumaA8(src) => go(src, map, i, LumaA([gray, a]))?.into(),
        DynamicImage::ImageRgb8(src) => go(src, map, i, Rgb([r, g, b]))?.into(),
        DynamicImage::ImageRgba8(src) => go(src, map, i, Rgba([r, g, b, a]))?.into(),
        DynamicImage::ImageLuma16(src) => go(src, map, i, Luma([wide(gray)]))?.into(),
        DynamicImage::ImageLumaA16(src) => go(src, map, i, LumaA([wide(gray), wide(a)]))?.into(),
        DynamicImage::ImageRgb16(src) => go(src, map, i, Rgb([wide(r), wide(g), wide(b)]))?.into(),
        DynamicImage::ImageRgba16(src) => {
            go(src, map, i, Rgba([wide(r), wide(g), wide(b), wide(a)]))?.into()
        }
        other if other.color().has_alpha() => go(
            &other.to_rgba16(),
            map,
            i,
            Rgba([wide(r), wide(g), wide(b), wide(a)]),
        )?
        .into(),
        other => go(&other.to_rgb16(), map, i, Rgb([wide(r), wide(g), wide(b)]))?.into(),
    })
}
