//! Which photos a batch corrects: files, folders, glob patterns and `--files-from` lists,
//! expanded into a sorted list of jobs, each with the relative path its output keeps, and cut
//! into a shard with `--shard K/N`.

use anyhow::{Context, Result, anyhow, bail};
use std::collections::HashSet;
use std::io::BufRead;
use std::path::{Component, Path, PathBuf};

/// File extensions `lut undistort` reads when it looks through folders and patterns (lower
/// case). Files named directly are read whatever their name.
pub const PHOTO_EXTENSIONS: [&str; 6] = ["jpg", "jpeg", "png", "tif", "tiff", "webp"];

/// File extensions of clips, which `lut undistort` takes from folders and patterns beside the
/// photos (lower case). A file named directly is a clip if its name or its first bytes say so.
pub const CLIP_EXTENSIONS: [&str; 12] = [
    "mp4", "mov", "m4v", "mkv", "webm", "avi", "mts", "m2ts", "ts", "mpg", "mpeg", "3gp",
];

/// One photo to correct.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// Where the photo is read from.
    pub input: PathBuf,
    /// The path its output keeps under the output folder (the extension is replaced).
    pub relative: PathBuf,
}

/// What the inputs expanded to: the jobs in order, and the inputs that named nothing to
/// correct, each with its reason.
#[derive(Debug, Default)]
pub struct Expanded {
    pub jobs: Vec<Job>,
    pub problems: Vec<(String, String)>,
}

/// Where the inputs come from.
pub struct Sources<'a> {
    /// Files, folders and glob patterns from the command line.
    pub paths: &'a [PathBuf],
    /// A list of paths, one per line (`-` for standard input).
    pub files_from: Option<&'a Path>,
    /// Look through sub-folders of folders.
    pub recursive: bool,
    /// The output folder. Files under it are not taken from a folder or pattern it lies
    /// inside (earlier outputs are not read back as photos); files named directly always are.
    /// A folder input that is the output folder itself is refused.
    pub output: Option<&'a Path>,
}

/// Expands `sources` into jobs: a file named directly keeps its file name; a file found in a
/// folder keeps its path below that folder; a file matched by a pattern keeps its path below
/// the pattern's leading folders (those without wildcards); a relative path in a list keeps
/// that path (an absolute one, or one that climbs with `..`, keeps its file name). Folders are
/// read in name order, patterns give their matches in name order, and a list keeps its order.
/// The same file reached twice is corrected once.
pub fn expand(sources: &Sources) -> Result<Expanded> {
    let output = sources.output.and_then(|p| std::fs::canonicalize(p).ok());
    for path in sources.paths {
        if path.is_dir() && std::fs::canonicalize(path).ok() == output {
            bail!(
                "{} is both an input folder and the output folder: the corrected photos would \
                 be read as photos by the next run; choose another output folder (a sub-folder \
                 of it will do)",
                path.display()
            );
        }
    }
    let mut expanded = Expanded::default();
    let mut seen = HashSet::new();
    // `root` is the folder a found file was searched for in (None for a file named directly).
    let mut push = |expanded: &mut Expanded, job: Job, root: Option<&Path>| {
        let key = std::fs::canonicalize(&job.input).unwrap_or_else(|_| job.input.clone());
        let searched_output = output.as_ref().zip(root).is_some_and(|(out, root)| {
            std::fs::canonicalize(root)
                .is_ok_and(|root| out != &root && out.starts_with(root) && key.starts_with(out))
        });
        if !searched_output && seen.insert(key) {
            expanded.jobs.push(job);
        }
    };
    for path in sources.paths {
        expand_one(path, sources.recursive, &mut expanded, &mut push);
    }
    if let Some(list) = sources.files_from {
        for (line, path) in read_list(list)? {
            // A listed path that is not there is the list's problem, named by its line (the
            // line may be any length: it is quoted short).
            if let Err(e) = std::fs::symlink_metadata(&path) {
                expanded.problems.push((
                    format!("--files-from {}, line {line}", list_name(list)),
                    format!("'{}': {e}", lut_core::excerpt(&path.to_string_lossy())),
                ));
                continue;
            }
            let relative = if path.is_relative()
                && path.components().all(|c| matches!(c, Component::Normal(_)))
            {
                path.clone()
            } else {
                file_name(&path)
            };
            push(
                &mut expanded,
                Job {
                    input: path,
                    relative,
                },
                None,
            );
        }
    }
    Ok(expanded)
}

fn expand_one(
    path: &Path,
    recursive: bool,
    expanded: &mut Expanded,
    push: &mut impl FnMut(&mut Expanded, Job, Option<&Path>),
) {
    let text = path.to_string_lossy();
    let found = if path.is_dir() {
        Ok(folder_photos(path, recursive))
    } else if !path.exists() && text.contains(['*', '?', '[']) {
        pattern_photos(&text)
    } else {
        // A file named directly; a missing one fails when it is read, in its turn.
        push(
            expanded,
            Job {
                input: path.to_path_buf(),
                relative: file_name(path),
            },
            None,
        );
        return;
    };
    match found {
        Ok(found) if found.jobs.is_empty() && found.unreadable.is_empty() => {
            let reason = if !path.is_dir() {
                "the pattern matches no photos or clips".to_string()
            } else {
                let hint = if !recursive && has_subfolders(path) {
                    "; it has sub-folders, which --recursive looks through"
                } else {
                    ""
                };
                format!(
                    "the folder has no photos ({}) or clips ({}){hint}",
                    PHOTO_EXTENSIONS.join(", "),
                    CLIP_EXTENSIONS.join(", ")
                )
            };
            expanded.problems.push((text.into_owned(), reason));
        }
        Ok(found) => {
            // Each entry that cannot be read is one problem; the other photos go on.
            expanded.problems.extend(found.unreadable);
            for job in found.jobs {
                push(expanded, job, Some(&found.base));
            }
        }
        Err(e) => expanded
            .problems
            .push((text.into_owned(), format!("{e:#}"))),
    }
}

fn file_name(path: &Path) -> PathBuf {
    path.file_name()
        .map_or_else(|| path.to_path_buf(), PathBuf::from)
}

/// A visible file whose extension is a photo's or a clip's.
fn is_media(path: &Path) -> bool {
    let visible = path
        .file_name()
        .is_some_and(|n| !n.to_string_lossy().starts_with('.'));
    let known = path.extension().is_some_and(|e| {
        PHOTO_EXTENSIONS
            .iter()
            .chain(&CLIP_EXTENSIONS)
            .any(|known| e.eq_ignore_ascii_case(known))
    });
    visible && known
}

fn has_subfolders(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| entries.flatten().any(|e| e.path().is_dir()))
}

/// The photos in a folder (and its sub-folders if `recursive`), in name order, skipping
/// hidden files and folders; and each entry that could not be read (an unreadable sub-folder,
/// a symbolic link loop), with its reason. A symbolic link to nothing that is named as a photo
/// is kept as a photo: it fails, by name, when it is read.
fn folder_photos(dir: &Path, recursive: bool) -> Found {
    let walk = walkdir::WalkDir::new(dir)
        .min_depth(1)
        .max_depth(if recursive { usize::MAX } else { 1 })
        .follow_links(true)
        .sort_by_file_name();
    let mut found = Found {
        base: dir.to_path_buf(),
        ..Found::default()
    };
    let hidden =
        |e: &walkdir::DirEntry| e.depth() > 0 && e.file_name().to_string_lossy().starts_with('.');
    let job = |path: PathBuf| {
        let relative = path
            .strip_prefix(dir)
            .map_or_else(|_| file_name(&path), Path::to_path_buf);
        Job {
            input: path,
            relative,
        }
    };
    for entry in walk.into_iter().filter_entry(|e| !hidden(e)) {
        match entry {
            Ok(entry) if entry.file_type().is_file() && is_media(entry.path()) => {
                found.jobs.push(job(entry.into_path()));
            }
            Ok(_) => {}
            Err(e) => {
                let at = e.path().unwrap_or(dir).to_path_buf();
                let dangling =
                    std::fs::symlink_metadata(&at).is_ok_and(|m| m.is_symlink()) && !at.exists();
                if dangling && is_media(&at) {
                    found.jobs.push(job(at));
                    continue;
                }
                let reason = if e.loop_ancestor().is_some() {
                    "a symbolic link loop (it leads back to a folder above it)".to_string()
                } else if dangling {
                    "a symbolic link to nothing".to_string()
                } else {
                    e.io_error()
                        .map_or_else(|| e.to_string(), |io| io.kind().to_string())
                };
                found.unreadable.push((
                    at.display().to_string(),
                    format!("cannot read it: {reason}"),
                ));
            }
        }
    }
    found
}

/// The photos a glob pattern matches, in name order, each keeping its path below the
/// pattern's leading folders without wildcards (returned too); and each entry that could not
/// be read. A symbolic link to nothing named as a photo is kept, as in a folder.
fn pattern_photos(pattern: &str) -> Result<Found> {
    let options = glob::MatchOptions {
        require_literal_leading_dot: true,
        ..Default::default()
    };
    let paths = glob::glob_with(pattern, options)
        .map_err(|e| anyhow!("not a valid pattern: {} at character {}", e.msg, e.pos + 1))?;
    let base: PathBuf = Path::new(pattern)
        .components()
        .take_while(|c| !c.as_os_str().to_string_lossy().contains(['*', '?', '[']))
        .collect();
    let mut found = Found {
        base: if base.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            base.clone()
        },
        ..Found::default()
    };
    for path in paths {
        let path = match path {
            Ok(path) => path,
            Err(e) => {
                found.unreadable.push((
                    e.path().display().to_string(),
                    format!("cannot read it: {}", e.error().kind()),
                ));
                continue;
            }
        };
        let dangling = !path.exists() && std::fs::symlink_metadata(&path).is_ok();
        if (path.is_file() || dangling) && is_media(&path) {
            let relative = path
                .strip_prefix(&base)
                .map_or_else(|_| file_name(&path), Path::to_path_buf);
            found.jobs.push(Job {
                input: path,
                relative,
            });
        }
    }
    Ok(found)
}

/// What a folder or a pattern found.
#[derive(Default)]
struct Found {
    jobs: Vec<Job>,
    /// The folder searched (for a pattern, its leading folders without wildcards).
    base: PathBuf,
    /// The entries that could not be read, each with its reason.
    unreadable: Vec<(String, String)>,
}

/// How messages name a `--files-from` list.
fn list_name(list: &Path) -> String {
    if list == Path::new("-") {
        "standard input".to_string()
    } else {
        list.display().to_string()
    }
}

/// The paths of a `--files-from` list with their line numbers: one per line, blank lines and
/// lines starting with `#` skipped, surrounding spaces kept (file names may have them), `\r` of
/// Windows line ends and a leading byte-order mark dropped.
fn read_list(list: &Path) -> Result<Vec<(usize, PathBuf)>> {
    let name = list_name(list);
    let reader: Box<dyn BufRead> = if list == Path::new("-") {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::io::BufReader::new(
            std::fs::File::open(list)
                .with_context(|| format!("--files-from: cannot read {name}"))?,
        ))
    };
    let mut paths = Vec::new();
    for (index, line) in reader.lines().enumerate() {
        let line = line.with_context(|| format!("--files-from {name}, line {}", index + 1))?;
        let line = line.strip_suffix('\r').unwrap_or(&line);
        let line = if index == 0 {
            line.trim_start_matches('\u{feff}')
        } else {
            line
        };
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        paths.push((index + 1, PathBuf::from(line)));
    }
    Ok(paths)
}

/// A shard `K/N`: the jobs K, K + N, K + 2N, ... of the whole list, counted from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `K/N` with `0 <= K < N`.
    pub fn parse(text: &str) -> Result<Self> {
        let parsed = text
            .split_once('/')
            .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((index, count)) if index < count => Ok(Shard { index, count }),
            _ => bail!(
                "--shard {text}: expected K/N with 0 <= K < N, e.g. 0/4 for the first of four \
                 machines"
            ),
        }
    }

    /// Whether the job at `position` in the whole list belongs to this shard.
    pub fn takes(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_a_list_without_overlap() {
        let shards: Vec<Shard> = (0..3)
            .map(|k| Shard::parse(&format!("{k}/3")).unwrap())
            .collect();
        for position in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.takes(position)).count(), 1);
        }
        assert!(shards[1].takes(4));
        for bad in ["3/3", "1", "a/2", "1/0", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
