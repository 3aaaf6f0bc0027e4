//! A folder of gyroflow lens profiles (gyroflow's `lens_profiles` repository, or the app's
//! `camera_presets`), searched by camera, lens and setting: `lut samples --gyroflow-db DIR
//! --gyroflow "CAMERA LENS" [--size WxH] [--setting WORDS]`.
//!
//! Every `.json` file under the folder is read with its compatible settings
//! ([`lut_core::calibration::gyroflow::settings`]); files that are not gyroflow profiles are
//! counted and left out. The query is matched against each setting's "camera lens", its brand
//! in front or not, as lensfun matches lens names ([`lut_core::lens_names`]: every word of
//! the query in the name, case and punctuation aside; the best score wins); among those,
//! `--size` and `--setting` pick the setting as they do in a single profile, and settings that
//! differ in nothing that moves a ray are one lens (a profile lists one per frame rate).

use anyhow::{Context, Result, bail};
use lut_core::lens_names::{NamePattern, Words, nearest, score_model};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

use lut_core::calibration::gyroflow::{self, Setting, Wanted};

/// The profiles of a folder, each setting with the file it comes from.
pub struct Database {
    /// Every setting of every profile read.
    pub settings: Vec<(PathBuf, Setting)>,
    /// `.json` files that are not gyroflow profiles (or not readable ones).
    pub skipped: usize,
}

/// Reads every `.json` file under `dir`.
pub fn load(dir: &Path) -> Result<Database> {
    if !dir.is_dir() {
        bail!("--gyroflow-db {}: not a folder", dir.display());
    }
    let mut files = Vec::new();
    for entry in walkdir::WalkDir::new(dir).follow_links(true) {
        let entry = entry.with_context(|| format!("--gyroflow-db {}", dir.display()))?;
        let is_json = entry
            .path()
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if entry.file_type().is_file() && is_json {
            files.push(entry.into_path());
        }
    }
    files.sort();
    let read: Vec<Option<Vec<(PathBuf, Setting)>>> = files
        .par_iter()
        .map(|path| {
            let text = std::fs::read_to_string(path).ok()?;
            let all = gyroflow::settings(&gyroflow::parse(&text).ok()?).ok()?;
            Some(all.into_iter().map(|s| (path.clone(), s)).collect())
        })
        .collect();
    let skipped = read.iter().filter(|r| r.is_none()).count();
    let settings: Vec<(PathBuf, Setting)> = read.into_iter().flatten().flatten().collect();
    if settings.is_empty() {
        bail!(
            "--gyroflow-db {}: no gyroflow lens profile in the folder ({} .json files)",
            dir.display(),
            files.len()
        );
    }
    Ok(Database { settings, skipped })
}

/// A setting's name for the search: "camera lens" (its brand is the maker, which a query may
/// leave out).
pub fn name_of(s: &Setting) -> String {
    format!("{} {}", s.camera, s.lens)
}

/// A setting's full name for messages: "brand camera lens".
fn full_name(s: &Setting) -> String {
    format!("{} {}", s.brand, name_of(s))
}

/// How well `pattern` names a setting, as lensfun scores a lens name
/// ([`lut_core::lens_names`]): every word of the query in the name, its maker in front or
/// not; 0 for none.
fn score(pattern: &NamePattern, s: &Setting) -> u32 {
    score_model(pattern, &s.brand, &name_of(s), Words::All)
}

/// The one lens that `query`, `wanted.size` and `wanted.setting` name in `db`; else an error
/// listing the nearest candidates (an unknown name), or every one that fits (an ambiguous
/// one).
pub fn find<'a>(db: &'a Database, query: &str, wanted: Wanted) -> Result<&'a (PathBuf, Setting)> {
    let pattern = NamePattern::new(query);
    let scored: Vec<(u32, &(PathBuf, Setting))> = db
        .settings
        .iter()
        .map(|e| (score(&pattern, &e.1), e))
        .filter(|(s, _)| *s > 0)
        .collect();
    if scored.is_empty() {
        let mut names: Vec<String> = db.settings.iter().map(|(_, s)| full_name(s)).collect();
        names.sort();
        names.dedup();
        let near: Vec<&str> = nearest(
            &pattern,
            names.iter().map(|n| (n.as_str(), vec![n.as_str()])),
            8,
        )
        .into_iter()
        .map(|(n, _)| n)
        .collect();
        bail!(
            "--gyroflow {query:?}: no profile in the folder names that camera and lens{}{}",
            if near.is_empty() {
                String::new()
            } else {
                format!("; the nearest are:\n  {}", near.join("\n  "))
            },
            skipped_note(db)
        );
    }
    let best = scored.iter().map(|(s, _)| *s).max().unwrap_or(0);
    let named: Vec<&(PathBuf, Setting)> = scored
        .iter()
        .filter(|(s, _)| *s == best)
        .map(|(_, e)| *e)
        .collect();
    let fits: Vec<&(PathBuf, Setting)> = named
        .iter()
        .copied()
        .filter(|(_, s)| wanted.size.is_none_or(|size| s.size == size))
        .filter(|(_, s)| wanted.setting.is_none_or(|w| s.has_words(w)))
        .collect();
    let mut lenses: Vec<&(PathBuf, Setting)> = Vec::new();
    for e in &fits {
        if !lenses.iter().any(|l| l.1.geometry() == e.1.geometry()) {
            lenses.push(e);
        }
    }
    let list = |entries: &[&(PathBuf, Setting)]| -> String {
        let mut lines: Vec<String> = entries
            .iter()
            .map(|(p, s)| format!("{} in {}", s.summary(), file_name(p)))
            .collect();
        lines.sort();
        lines.dedup();
        let more = lines.len().saturating_sub(30);
        lines.truncate(30);
        if more > 0 {
            lines.push(format!("... and {more} more"));
        }
        lines.join("\n  ")
    };
    match lenses.as_slice() {
        [one] => Ok(one),
        [] => {
            let mut sizes: Vec<(u32, u32)> = named.iter().map(|(_, s)| s.size).collect();
            sizes.sort_unstable();
            sizes.dedup();
            let sizes: Vec<String> = sizes.iter().map(|(w, h)| format!("{w}x{h}")).collect();
            bail!(
                "--gyroflow {query:?}: no setting {} of that camera and lens; its sizes are {}",
                gyroflow::describe_wanted(wanted),
                sizes.join(", ")
            )
        }
        many => bail!(
            "--gyroflow {query:?}{}: {} lenses fit (add --size, --setting or more words):\n  {}",
            match gyroflow::describe_wanted(wanted) {
                w if w.is_empty() => String::new(),
                w => format!(" {w}"),
            },
            many.len(),
            list(many)
        ),
    }
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
}

fn skipped_note(db: &Database) -> String {
    match db.skipped {
        0 => String::new(),
        n => format!(" ({n} .json files in the folder are not gyroflow profiles)"),
    }
}
