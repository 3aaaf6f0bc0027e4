//! File input and output for the commands: reading with the file's name in every error,
//! loading tables, and writing outputs whole or not at all.

use anyhow::{Context, Result, bail};
use lut_core::{Samples, Table, TableOptions};
use std::io::Write;
use std::path::Path;

use crate::cli::TableArgs;

/// Reads a text file; errors name the file.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    String::from_utf8(bytes).with_context(|| format!("{} is not UTF-8 text", path.display()))
}

/// Parses a samples file; errors name the file and line.
pub fn read_samples(path: &Path) -> Result<Samples> {
    let text = read_text(path)?;
    Samples::parse(&text).with_context(|| format!("{}", path.display()))
}

/// Checks `--max-phi`.
pub fn check_max_phi(max_phi: Option<f64>) -> Result<Option<f64>> {
    match max_phi {
        Some(deg) if !(deg > 0.0 && deg < 180.0) => {
            bail!("--max-phi {deg}: must be in (0, 180) degrees")
        }
        other => Ok(other),
    }
}

impl TableArgs {
    pub fn options(&self) -> Result<TableOptions> {
        check_max_phi(self.max_phi)?;
        Ok(TableOptions {
            outliers: if self.keep_outliers {
                lut_core::OutlierPolicy::Keep
            } else {
                lut_core::OutlierPolicy::Exclude
            },
            max_phi_deg: self.max_phi,
        })
    }
}

/// Loads a table: a `.lut` file (recognised by its signature), or a samples file that is built
/// on the fly with `args`; then `notes` is told which outliers were left out.
pub fn load_table(path: &Path, args: &TableArgs, notes: &mut dyn Write) -> Result<Table> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let is_lut_name = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("lut"));
    let options = args.options()?;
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
    let text = String::from_utf8(bytes).with_context(|| {
        format!(
            "{} is neither a .lut table nor a UTF-8 samples file",
            path.display()
        )
    })?;
    let samples = Samples::parse(&text).with_context(|| format!("{}", path.display()))?;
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

/// Writes a file whole or not at all: into a temporary file beside it, then renamed over the
/// destination. `write` gets the open temporary file.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".lut-partial-");
    // tempfile makes private (0600) files; an output is an ordinary file (0666 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a file in {}", dir.display()))?;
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
    tmp.persist(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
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
