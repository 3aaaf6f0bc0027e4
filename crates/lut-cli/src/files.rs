//! File input and output for the commands: reading with the file's name in every error,
//! loading tables, and writing outputs whole or not at all.

use anyhow::{Context, Result, anyhow, bail};
use lut_core::{Samples, Smoothing, Table, TableOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::{SmoothingArgs, TableArgs};

/// Reads a file; errors name it.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

/// What a file is by its first bytes, when it is one of the binary kinds `lut` knows (a photo,
/// a clip, a built table) and so not text: for messages that say what was given where.
fn binary_kind(bytes: &[u8]) -> Option<String> {
    if bytes.starts_with(lut_core::MAGIC) {
        return Some("a built .lut table".into());
    }
    if crate::video::looks_like_a_clip(&bytes[..bytes.len().min(192)]) {
        return Some("a clip".into());
    }
    image::guess_format(bytes)
        .ok()
        .map(|f| format!("a photo ({})", f.extensions_str()[0].to_ascii_uppercase()))
}

/// The text of a file that was read as bytes, which should be `expected`, without a leading
/// byte-order mark; errors name the file, and what it is if it is a photo, a clip or a table
/// given where text goes.
fn text_of(path: &Path, bytes: Vec<u8>, expected: &str) -> Result<String> {
    if let Some(kind) = binary_kind(&bytes) {
        bail!(
            "{} is {kind}, where {expected} was expected",
            path.display()
        );
    }
    let text = String::from_utf8(bytes).with_context(|| {
        format!(
            "{} is not UTF-8 text, where {expected} was expected",
            path.display()
        )
    })?;
    // Spreadsheets and some editors start UTF-8 text with a byte-order mark; no reader wants it.
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_owned(),
        None => text,
    })
}

/// Reads a text file, which should be `expected` ("a samples CSV"); errors name the file.
pub fn read_text(path: &Path, expected: &str) -> Result<String> {
    text_of(path, read_bytes(path)?, expected)
}

/// What a samples file is, for messages.
const SAMPLES: &str = "a samples CSV (phi_deg,theta_deg,x,y)";

/// Parses a samples file; errors name the file and line.
pub fn read_samples(path: &Path) -> Result<Samples> {
    let text = read_text(path, SAMPLES)?;
    Samples::parse(&text).with_context(|| format!("{}", path.display()))
}

/// From this many samples on, the outlier screening takes long enough to say so: a round of
/// leave-one-out costs about 30 µs a sample, and there is a round per outlier found.
const SLOW_SCREENING_SAMPLES: usize = 20_000;

/// Tells `notes` that screening `samples` will take a while, if it will, and (for commands
/// that have the flag) that `--keep-outliers` skips it.
pub fn note_slow_screening(
    path: &Path,
    samples: &Samples,
    can_skip: bool,
    notes: &mut dyn Write,
) -> Result<()> {
    if samples.len() >= SLOW_SCREENING_SAMPLES {
        writeln!(
            notes,
            "{}: screening {} samples for outliers takes a while (a leave-one-out round over \
             all of them per outlier found){}",
            path.display(),
            samples.len(),
            if can_skip {
                "; --keep-outliers skips it"
            } else {
                ""
            }
        )?;
    }
    Ok(())
}

/// Table options from the `--max-phi` and `--keep-outliers` flags and the smoothing, checked.
pub fn table_options(
    max_phi: Option<f64>,
    keep_outliers: bool,
    smoothing: Smoothing,
) -> Result<TableOptions> {
    let options = TableOptions {
        outliers: if keep_outliers {
            lut_core::OutlierPolicy::Keep
        } else {
            lut_core::OutlierPolicy::Exclude
        },
        max_phi_deg: max_phi,
        smoothing,
    };
    options.check().map_err(|e| match (&e, smoothing) {
        (
            lut_core::Error::Parameter {
                parameter: lut_core::Parameter::SmoothingWeight,
                ..
            },
            Smoothing::Weight(w),
        ) => anyhow!("--smoothing {w}: {e}"),
        _ => anyhow!(
            "--max-phi {}: {e}",
            max_phi.map_or(String::new(), |v| v.to_string())
        ),
    })?;
    Ok(options)
}

impl TableArgs {
    pub fn options(&self) -> Result<TableOptions> {
        table_options(self.max_phi, self.keep_outliers, self.smoothing.setting()?)
    }
}

impl SmoothingArgs {
    /// The smoothing `--smoothing` states (none for `--exact`), checked.
    pub fn setting(&self) -> Result<Smoothing> {
        match self.smoothing {
            None if self.exact => Ok(Smoothing::Off),
            None => Ok(Smoothing::Auto),
            Some(0.0) => Ok(Smoothing::Off),
            Some(w) if w > 0.0 => Ok(Smoothing::Weight(w)),
            Some(w) => bail!("--smoothing {w}: the weight must be 0 or above"),
        }
    }

    /// The samples, marked exact if `--exact` says so.
    pub fn samples(&self, samples: Samples) -> Samples {
        if self.exact { samples.exact() } else { samples }
    }
}

/// Loads a table: a `.lut` file (recognised by its signature), or a samples file that is built
/// on the fly with `args`; then `notes` is told which outliers were left out.
pub fn load_table(path: &Path, args: &TableArgs, notes: &mut dyn Write) -> Result<Table> {
    let options = args.options()?;
    let bytes = read_bytes(path)?;
    let is_lut_name = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("lut"));
    if bytes.starts_with(lut_core::MAGIC) || is_lut_name {
        let s = &args.smoothing;
        if args.max_phi.is_some() || args.keep_outliers || s.exact || s.smoothing.is_some() {
            bail!(
                "--max-phi, --keep-outliers, --exact and --smoothing apply when a table is built \
                 from samples, and {} is a built table: rebuild it with `lut build` and those \
                 options",
                path.display()
            );
        }
        return Table::from_bytes(&bytes).with_context(|| format!("{}", path.display()));
    }
    let samples = Samples::parse(&text_of(
        path,
        bytes,
        "the table (a .lut file or a samples CSV; it comes before the photos)",
    )?)
    .with_context(|| format!("{}", path.display()))?;
    let samples = args.smoothing.samples(samples);
    if !args.keep_outliers {
        note_slow_screening(path, &samples, true, notes)?;
    }
    let table = Table::from_samples(&samples, &options)
        .with_context(|| format!("cannot build a table from {}", path.display()))?;
    if !table.excluded().is_empty() {
        let lines: Vec<String> = table
            .excluded()
            .iter()
            .map(lut_core::Sample::origin)
            .collect();
        writeln!(
            notes,
            "{}: {} outlier(s) left out of the table ({}); `lut check` shows why, \
             --keep-outliers keeps them",
            path.display(),
            lines.len(),
            lines.join(", ")
        )?;
    }
    if let Some(choice) = table.smoothing().filter(|c| c.weight > 0.0) {
        writeln!(
            notes,
            "{}: {} (--smoothing 0 passes the table through every sample)",
            path.display(),
            crate::report_text::smoothing_line(choice)
        )?;
    }
    Ok(table)
}

/// Checks, before any long work, that `path` can be written as a file: its folder exists, it
/// is not a folder itself, and it is none of `inputs` (which are never overwritten).
pub fn check_output(path: &Path, inputs: &[&Path]) -> Result<()> {
    let dir = crate::outputs::parent_dir(path);
    if !dir.is_dir() {
        bail!(
            "cannot write {}: the folder {} does not exist",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!("cannot write {}: it is a folder", path.display());
    }
    // An output replaces what is there by renaming a new file over it: never a device, pipe
    // or socket (`-o /dev/null` would replace the device itself).
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        bail!(
            "cannot write {}: it is not a regular file (a device, pipe or socket); outputs are \
             files",
            path.display()
        );
    }
    if let Ok(target) = std::fs::canonicalize(path) {
        for input in inputs {
            if std::fs::canonicalize(input).is_ok_and(|i| i == target) {
                bail!(
                    "the output {} would replace the input {}; choose another name",
                    path.display(),
                    input.display()
                );
            }
        }
    }
    Ok(())
}

/// Refuses outputs of one command (each with the flag that names it) that would be one file,
/// before any is written: otherwise the last one written replaces the others.
pub fn distinct_outputs(outputs: &[(&str, &Path)]) -> Result<()> {
    for (i, (flag, path)) in outputs.iter().enumerate() {
        for (other_flag, other) in &outputs[..i] {
            if same_file(path, other) {
                bail!(
                    "{other_flag} {} and {flag} {} name the same file: each output needs a \
                     name of its own",
                    other.display(),
                    path.display()
                );
            }
        }
    }
    Ok(())
}

/// Whether writing `a` and `b` would write one file: the same name in the same folder (the
/// folders resolved through `.`, `..` and symbolic links, so that `x.png` and `./x.png` are
/// one), or two names of one existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    let entry = |p: &Path| {
        let dir = std::fs::canonicalize(crate::outputs::parent_dir(p)).ok()?;
        Some(dir.join(p.file_name()?))
    };
    let resolved = |p: &Path| std::fs::canonicalize(p).ok();
    let same = |x: Option<PathBuf>, y: Option<PathBuf>| x.zip(y).is_some_and(|(x, y)| x == y);
    same(entry(a), entry(b)) || same(resolved(a), resolved(b))
}

/// Parses `WIDTHxHEIGHT` for the flag `flag`: whole pixels, neither side 0, and at most
/// [`lut_core::MAX_CANVAS_PIXELS`] in all (checked here, before anything that size is made).
pub fn parse_size(text: &str, flag: &str) -> Result<(u32, u32)> {
    let parsed = text
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if u64::from(w) * u64::from(h) > lut_core::MAX_CANVAS_PIXELS => bail!(
            "{flag} {text}: {:.1} megapixels, more than the {:.1} megapixels `lut` allows an \
             image",
            (u64::from(w) * u64::from(h)) as f64 / 1e6,
            lut_core::MAX_CANVAS_PIXELS as f64 / 1e6
        ),
        Some((w, h)) if w > 0 && h > 0 => Ok((w, h)),
        _ => bail!("{flag} {text}: expected WIDTHxHEIGHT in whole pixels, e.g. 800x600"),
    }
}
