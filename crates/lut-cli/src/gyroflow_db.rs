//! A folder of gyroflow lens profiles (gyroflow's `lens_profiles` repository, or the app's
//! `camera_presets`), searched by camera, lens and setting: `lut samples --gyroflow-db DIR
//! --gyroflow "CAMERA LENS" [--size WxH] [--setting WORDS]`.
//!
//! Every `.json` file under the folder is read with its compatible settings
//! ([`lut_core::calibration::gyroflow::settings`]); files that are not gyroflow profiles are counted
//! and left out. The query's words are matched against each setting's "brand camera lens"
//! ([`name_score`]); among the best-matching names, `--size` and `--setting` pick the setting
//! as they do in a single profile, and settings that differ in nothing that moves a ray are
//! one lens (a profile lists one per frame rate).

use anyhow::{Context, Result, bail};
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

/// A setting's name for the search: "brand camera lens".
pub fn name_of(s: &Setting) -> String {
    format!("{} {} {}", s.brand, s.camera, s.lens)
}

/// How well `query` names `name`: `None` unless every word of the query is a word of the
/// name (case and punctuation aside), else the share of the name's words the query names,
/// so that "HERO10 Black" prefers "GoPro HERO10 Black Wide" over a longer name.
pub fn name_score(query: &str, name: &str) -> Option<f64> {
    let words = |s: &str| -> Vec<String> {
        s.split(|c: char| !c.is_alphanumeric())
            .filter(|w| !w.is_empty())
            .map(str::to_lowercase)
            .collect()
    };
    let (q, n) = (words(query), words(name));
    if q.is_empty() || n.is_empty() {
        return None;
    }
    q.iter()
        .all(|w| n.contains(w))
        .then(|| q.len() as f64 / n.len() as f64)
}

/// How many of the query's words a name holds, to rank near misses.
fn words_in(query: &str, name: &str) -> usize {
    let name = name.to_lowercase();
    query
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty() && name.contains(&w.to_lowercase()))
        .count()
}

/// The one lens that `query`, `wanted.size` and `wanted.setting` name in `db`; else an error
/// listing the nearest candidates (an unknown name), or every one that fits (an ambiguous
/// one).
pub fn find<'a>(db: &'a Database, query: &str, wanted: Wanted) -> Result<&'a (PathBuf, Setting)> {
    let scored: Vec<(f64, &(PathBuf, Setting))> = db
        .settings
        .iter()
        .filter_map(|e| name_score(query, &name_of(&e.1)).map(|s| (s, e)))
        .collect();
    if scored.is_empty() {
        let mut near: Vec<(usize, String)> = db
            .settings
            .iter()
            .map(|(_, s)| (words_in(query, &name_of(s)), name_of(s)))
            .filter(|(n, _)| *n > 0)
            .collect();
        near.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        near.dedup_by(|a, b| a.1 == b.1);
        let near: Vec<String> = near.into_iter().take(8).map(|(_, n)| n).collect();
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
    let best = scored.iter().map(|(s, _)| *s).fold(0.0, f64::max);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_query_names_a_lens_by_all_its_words() {
        let name = "GoPro HERO10 Black Superview";
        assert_eq!(name_score("hero10 black superview", name), Some(0.75));
        assert_eq!(name_score("GoPro, HERO10-Black", name), Some(0.75));
        assert_eq!(name_score("hero10 superview", name), Some(0.5));
        assert_eq!(name_score("hero11 superview", name), None);
        assert_eq!(name_score("", name), None);
        assert_eq!(words_in("HERO11 Superview", name), 1);
    }
}
