//! File input and output for the commands: reading with the file's name in every error,
//! loading tables, and writing outputs whole or not at all.

use anyhow::{Context, Result, anyhow, bail};
use lut_core::{Samples, Table, TableOptions};
use std::io::Write;
use std::path::Path;

use crate::cli::TableArgs;

/// Reads a file; errors name it.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

/// The text of a file that was read as bytes; errors name the file.
fn text_of(path: &Path, bytes: Vec<u8>) -> Result<String> {
    String::from_utf8(bytes).with_context(|| format!("{} is not UTF-8 text", path.display()))
}

/// Reads a text file; errors name the file.
pub fn read_text(path: &Path) -> Result<String> {
    text_of(path, read_bytes(path)?)
}

/// Parses a samples file; errors name the file and line.
pub fn read_samples(path: &Path) -> Result<Samples> {
    let text = read_text(path)?;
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

/// Table options from the `--max-phi` and `--keep-outliers` flags, checked.
pub fn table_options(max_phi: Option<f64>, keep_outliers: bool) -> Result<TableOptions> {
    let options = TableOptions {
        outliers: if keep_outliers {
            lut_core::OutlierPolicy::Keep
        } else {
            lut_core::OutlierPolicy::Exclude
        },
        max_phi_deg: max_phi,
    };
    options.check().map_err(|e| {
        anyhow!(
            "--max-phi {}: {e}",
            max_phi.map_or(String::new(), |v| v.to_string())
        )
    })?;
    Ok(options)
}

impl TableArgs {
    pub fn options(&self) -> Result<TableOptions> {
        table_options(self.max_phi, self.keep_outliers)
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
        if args.max_phi.is_some() || args.keep_outliers {
            bail!(
                "--max-phi and --keep-outliers apply when a table is built from samples, and {} \
                 is a built table: rebuild it with `lut build` and those options",
                path.display()
            );
        }
        return Table::from_bytes(&bytes).with_context(|| format!("{}", path.display()));
    }
    let samples =
        Samples::parse(&text_of(path, bytes)?).with_context(|| format!("{}", path.display()))?;
    if !args.keep_outliers {
        note_slow_screening(path, &samples, true, notes)?;
    }
    let table = Table::from_samples(&samples, &options)
        .with_context(|| format!("cannot build a table from {}", path.display()))?;
    if !table.excluded().is_empty() {
        let lines: Vec<String> = table
            .excluded()
            .iter()
            .map(|s| format!("line {}", s.line))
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
    Ok(table)
}

/// Checks, before any long work, that `path` can be written as a file: its folder exists, it
/// is not a folder itself, and it is none of `inputs` (which are never overwritten).
pub fn check_output(path: &Path, inputs: &[&Path]) -> Result<()> {
    let dir = parent_dir(path);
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

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes a file whole or not at all: into a temporary file beside it, then renamed over the
/// destination. `write` gets the open temporary file. A process killed in between can leave
/// the hidden temporary file (`.lut-partial-*`), never a partial file under `path`.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    let dir = parent_dir(path);
    let mut builder = tempfile::Builder::new();
    builder.prefix(".lut-partial-");
    // tempfile makes private (0600) files; an output is an ordinary file (0666 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    // tempfile's errors name the temporary file; the user knows the destination.
    let cannot_write = |e: std::io::Error| {
        anyhow!(
            "cannot write {}: {}",
            path.display(),
            std::io::Error::from(e.kind())
        )
    };
    let mut tmp = builder.tempfile_in(dir).map_err(cannot_write)?;
    {
        let mut writer = std::io::BufWriter::new(tmp.as_file_mut());
        write(&mut writer).with_context(|| format!("cannot write {}", path.display()))?;
        writer
            .flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    tmp.as_file()
        .sync_all()
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.persist(path).map_err(|e| cannot_write(e.error))?;
    Ok(())
}

/// Parses `WIDTHxHEIGHT` for the flag `flag`.
pub fn parse_size(text: &str, flag: &str) -> Result<(u32, u32)> {
    let parsed = text
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if w > 0 && h > 0 => Ok((w, h)),
        _ => bail!("{flag} {text}: expected WIDTHxHEIGHT in whole pixels, e.g. 800x600"),
    }
}
