//! Outputs written whole or not at all: each into a hidden temporary file beside it, renamed
//! over the destination when whole; a set of files (a map's `map_x` and `map_y`) renamed
//! together, after all of them are written; and the temporary files of runs that were killed,
//! removed by the next run that writes into their folder.
//!
//! A temporary file is named `.lut-partial-HOST.PID.RANDOM`. Ctrl-C and SIGTERM remove this
//! process's own ([`crate::interrupt`]); one that a killed process left is removed when its
//! process is known to be gone (same host, no such process). Any other (another machine's on a
//! shared folder, or an older version's) is left alone and named by [`unclaimed_leftovers`].

use anyhow::{Context, Result, anyhow};
use std::collections::HashSet;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::interrupt;

/// The start of every temporary file's name.
const PREFIX: &str = ".lut-partial-";

/// Folders already cleaned of leftovers by this process, and the leftovers left alone there.
static CLEANED: Mutex<Option<Cleaned>> = Mutex::new(None);

#[derive(Default)]
struct Cleaned {
    folders: HashSet<PathBuf>,
    unclaimed: Vec<PathBuf>,
}

/// One output being written.
pub struct Partial {
    file: Option<tempfile::NamedTempFile>,
    path: PathBuf,
}

impl Partial {
    fn create(path: &Path) -> Result<Self> {
        let dir = parent_dir(path);
        clean_leftovers(dir);
        let prefix = format!("{PREFIX}{}.{}.", host(), std::process::id());
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix);
        // tempfile makes private (0600) files; an output is an ordinary file (0666 less the
        // umask).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let file = interrupt::create_partial(|| {
            let file = builder.tempfile_in(dir)?;
            let temp = file.path().to_path_buf();
            Ok((file, temp))
        })
        .map_err(|e| cannot_write(path, e))?;
        Ok(Partial {
            file: Some(file),
            path: path.to_path_buf(),
        })
    }

    /// A temporary file beside `path` with the content `write` writes (buffered), made
    /// durable, to be renamed over `path` by [`commit`].
    pub fn written(
        path: &Path,
        write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
    ) -> Result<Self> {
        let mut part = Partial::create(path)?;
        let file = part.file.as_mut().expect("just created");
        {
            let mut writer = BufWriter::new(file.as_file_mut());
            write(&mut writer).with_context(|| format!("cannot write {}", path.display()))?;
            writer
                .flush()
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        file.as_file()
            .sync_all()
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(part)
    }

    /// An empty temporary file beside `path` for another program to write (by
    /// [`Partial::temp_path`]), to be made durable with [`Partial::sync`] and renamed over
    /// `path` by [`commit`].
    pub fn for_program(path: &Path) -> Result<Self> {
        Partial::create(path)
    }

    /// Where the temporary file is.
    pub fn temp_path(&self) -> &Path {
        self.file.as_ref().expect("not committed yet").path()
    }

    /// Makes what was written into the temporary file (by this process or another) durable.
    pub fn sync(&self) -> Result<()> {
        self.file
            .as_ref()
            .expect("not committed yet")
            .as_file()
            .sync_all()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            let temp = file.path().to_path_buf();
            drop(file);
            interrupt::forget(&temp);
        }
    }
}

/// The error a caller sees when the process was interrupted before its outputs were renamed
/// into place (none of them was).
#[derive(Debug)]
pub struct Interrupted;

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted")
    }
}

impl std::error::Error for Interrupted {}

/// What a commit does where a file is already at an output's path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Replace it: the output is written again on purpose.
    Replace,
    /// Keep it, and fail with [`AlreadyThere`]: another run wrote it after this one looked.
    /// The rename never replaces (`renameat2` with `RENAME_NOREPLACE`, or a link and an
    /// unlink where the file system lacks it), so two runs into one folder cannot mix.
    Keep,
}

/// The error of a commit that kept a file another run had written at an output's path.
#[derive(Debug)]
pub struct AlreadyThere(pub PathBuf);

impl std::fmt::Display for AlreadyThere {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} was written by another run meanwhile; it is kept",
            self.0.display()
        )
    }
}

impl std::error::Error for AlreadyThere {}

/// Renames written outputs into place, all of them or (after Ctrl-C) none, replacing files
/// already there. Should a rename fail, the outputs of the set renamed before it are removed
/// again.
pub fn commit(parts: Vec<Partial>) -> Result<()> {
    commit_as(parts, Existing::Replace)
}

/// [`commit`], doing with files already at the outputs' paths what `existing` says.
pub fn commit_as(mut parts: Vec<Partial>, existing: Existing) -> Result<()> {
    let temps: Vec<PathBuf> = parts
        .iter()
        .filter_map(|p| p.file.as_ref().map(|f| f.path().to_path_buf()))
        .collect();
    let temps: Vec<&Path> = temps.iter().map(PathBuf::as_path).collect();
    interrupt::commit(&temps, || {
        let mut renamed: Vec<&Path> = Vec::new();
        for part in &mut parts {
            let file = part.file.take().expect("committed once");
            let persisted = match existing {
                Existing::Replace => file.persist(&part.path),
                Existing::Keep => file.persist_noclobber(&part.path),
            };
            if let Err(e) = persisted {
                for path in renamed {
                    let _ = std::fs::remove_file(path);
                }
                // The temporary file goes when the error does.
                if e.error.kind() == std::io::ErrorKind::AlreadyExists {
                    return Err(AlreadyThere(part.path.clone()).into());
                }
                return Err(cannot_write(&part.path, e.error));
            }
            renamed.push(&part.path);
        }
        Ok(())
    })
    .unwrap_or_else(|| Err(Interrupted.into()))
}

/// Writes a file whole or not at all, replacing one already there; `write` gets the open
/// temporary file.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    commit(vec![Partial::written(path, write)?])
}

/// The temporary files this process found and could not tell to be leftovers of a finished
/// process (another machine's, or an older version's), for the user to judge.
pub fn unclaimed_leftovers() -> Vec<PathBuf> {
    CLEANED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .as_ref()
        .map_or_else(Vec::new, |c| c.unclaimed.clone())
}

/// tempfile's errors name the temporary file; the user knows the destination.
fn cannot_write(path: &Path, e: std::io::Error) -> anyhow::Error {
    anyhow!(
        "cannot write {}: {}",
        path.display(),
        std::io::Error::from(e.kind())
    )
}

pub fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// This machine's name as it goes into a temporary file's name (letters, digits, `-`, `_`).
fn host() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_default();
        let name: String = name
            .trim()
            .chars()
            .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_'))
            .collect();
        if name.is_empty() {
            "host".to_string()
        } else {
            name
        }
    })
}

/// What a temporary file's name says of the process that made it.
#[derive(Debug, PartialEq, Eq)]
enum Owner {
    /// A process of this machine: running or not.
    Here { running: bool },
    /// Another machine's, or a name without one: nothing is known.
    Unknown,
}

fn owner(name: &str) -> Option<Owner> {
    let rest = name.strip_prefix(PREFIX)?;
    let parsed = rest
        .rsplit_once('.')
        .and_then(|(made_by, _random)| made_by.rsplit_once('.'))
        .and_then(|(host, pid)| Some((host, pid.parse::<u32>().ok()?)));
    Some(match parsed {
        // Where processes are listed under /proc, a missing entry means the process is gone.
        Some((h, pid)) if h == self::host() && Path::new("/proc/self").exists() => Owner::Here {
            running: pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists(),
        },
        _ => Owner::Unknown,
    })
}

/// Removes the temporary files in `dir` of processes of this machine that are gone, once per
/// folder and process; remembers the ones it cannot judge.
fn clean_leftovers(dir: &Path) {
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    {
        let mut cleaned = CLEANED.lock().unwrap_or_else(|e| e.into_inner());
        if !cleaned.get_or_insert_default().folders.insert(key) {
            return;
        }
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut unclaimed = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name();
        match owner(&name.to_string_lossy()) {
            Some(Owner::Here { running: false }) => {
                let _ = std::fs::remove_file(entry.path());
            }
            Some(Owner::Unknown) => unclaimed.push(entry.path()),
            Some(Owner::Here { running: true }) | None => {}
        }
    }
    let mut cleaned = CLEANED.lock().unwrap_or_else(|e| e.into_inner());
    cleaned.get_or_insert_default().unclaimed.extend(unclaimed);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_tell_their_owner() {
        let me = format!("{PREFIX}{}.{}.aB3xYz", host(), std::process::id());
        assert_eq!(owner(&me), Some(Owner::Here { running: true }));
        // No process has the largest pid.
        let gone = format!("{PREFIX}{}.{}.aB3xYz", host(), u32::MAX);
        assert_eq!(owner(&gone), Some(Owner::Here { running: false }));
        let other = format!("{PREFIX}elsewhere.example.42.aB3xYz");
        if host() != "elsewhere" {
            assert_eq!(owner(&other), Some(Owner::Unknown));
        }
        // The names of older versions carry neither host nor process.
        assert_eq!(owner(".lut-partial-aB3xYz"), Some(Owner::Unknown));
        assert_eq!(owner("photo.png"), None);
    }

    #[test]
    fn a_kept_output_is_never_replaced_by_a_later_commit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("photo.png");
        let mine = Partial::written(&path, |w| Ok(w.write_all(b"mine")?)).unwrap();
        // Another run writes the output after this one planned to.
        std::fs::write(&path, b"theirs").unwrap();
        let e = commit_as(vec![mine], Existing::Keep).unwrap_err();
        assert!(e.downcast_ref::<AlreadyThere>().is_some(), "{e:#}");
        assert_eq!(std::fs::read(&path).unwrap(), b"theirs");
        // Nothing of this run is left behind.
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
        let again = Partial::written(&path, |w| Ok(w.write_all(b"again")?)).unwrap();
        commit_as(vec![again], Existing::Replace).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"again");
    }
}
