//! Finding cameras and lenses by name as lensfun 0.3.4 finds them (`FindCamerasExt`,
//! `FindLenses` and `_lf_lens_compare_score`), with the word matching of
//! [`lens_names`](crate::lens_names).

use super::{Camera, Database, Lens};
use crate::lens_names::{NamePattern, Words, nearest, score_model};

pub(super) use crate::lens_names::same_name;

/// What a lens is looked up by: the name (a user's, or EXIF's `LensModel`), and what else is
/// known of it.
#[derive(Debug, Clone, Copy, Default)]
pub struct LensQuery<'a> {
    /// The lens' name.
    pub model: &'a str,
    /// Its maker, where known (EXIF's `LensMake`): a lens of another maker is not taken.
    pub maker: Option<&'a str>,
    /// The camera it is on: only lenses of its mount (or one its mount takes) are taken, and
    /// calibrations on a crop factor close to the camera's score best.
    pub camera: Option<&'a Camera>,
    /// Whether a name missing some of the query's words may still match (lensfun's loose
    /// search).
    pub loose: bool,
}

/// A lens found, with lensfun's score.
#[derive(Debug, Clone, Copy)]
pub struct LensMatch<'a> {
    /// The lens.
    pub lens: &'a Lens,
    /// lensfun's score: the name's words, mount, maker, crop factor and focal lengths.
    pub score: u32,
}

/// A camera found, with lensfun's score.
#[derive(Debug, Clone, Copy)]
pub struct CameraMatch<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// lensfun's score: its maker's and its model's words.
    pub score: u32,
}

/// The focal lengths and f-number a lens' name gives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct NameNumbers {
    pub min_focal: Option<f64>,
    pub max_focal: Option<f64>,
    pub min_aperture: Option<f64>,
}

/// The numbers of a lens name written `MIN[-MAX][mm] [f/|f|1/|1:]APERTURE[-APERTURE]` after a
/// space or at the start (lensfun's first pattern, which the names in its database follow),
/// where the name has one.
pub(super) fn parse_lens_name(name: &str) -> Option<NameNumbers> {
    let chars: Vec<char> = name.chars().collect();
    (0..chars.len())
        .filter(|&i| i == 0 || chars[i - 1].is_ascii_whitespace())
        .find_map(|i| numbers_at(&chars, i))
}

/// A run `[0-9][0-9.]*` (or `[0-9.]+` with `lead_dot`) from `i`: its number and its end.
fn run(chars: &[char], i: usize, lead_dot: bool) -> Option<(f64, usize)> {
    let first = *chars.get(i)?;
    if !(first.is_ascii_digit() || (lead_dot && first == '.')) {
        return None;
    }
    let mut j = i + 1;
    while j < chars.len() && (chars[j].is_ascii_digit() || chars[j] == '.') {
        j += 1;
    }
    let text: String = chars[i..j].iter().collect();
    // C's atof: the longest prefix that is a number.
    let value = (1..=text.len())
        .rev()
        .find_map(|n| text[..n].parse::<f64>().ok())
        .unwrap_or(0.0);
    Some((value, j))
}

fn numbers_at(chars: &[char], i: usize) -> Option<NameNumbers> {
    let (min_focal, mut j) = run(chars, i, false)?;
    let mut max_focal = None;
    if chars.get(j) == Some(&'-')
        && let Some((v, k)) = run(chars, j + 1, false)
    {
        max_focal = Some(v);
        j = k;
    }
    if chars.get(j).is_some_and(|c| c.eq_ignore_ascii_case(&'m'))
        && chars
            .get(j + 1)
            .is_some_and(|c| c.eq_ignore_ascii_case(&'m'))
    {
        j += 2;
    }
    let spaces = chars[j..]
        .iter()
        .take_while(|c| c.is_ascii_whitespace())
        .count();
    if spaces == 0 {
        return None;
    }
    j += spaces;
    let lower = |k: usize| chars.get(k).map(|c| c.to_ascii_lowercase());
    // The longest prefix after which an aperture follows.
    let prefixes: [&[char]; 5] = [&['f', '/'], &['1', '/'], &['1', ':'], &['f'], &[]];
    let aperture = prefixes.iter().find_map(|p| {
        let matches = p.iter().enumerate().all(|(n, c)| lower(j + n) == Some(*c));
        if matches {
            run(chars, j + p.len(), true).map(|r| r.0)
        } else {
            None
        }
    })?;
    Some(NameNumbers {
        min_focal: Some(min_focal),
        max_focal,
        min_aperture: Some(aperture),
    })
}

/// lensfun's comparison of two numbers of a lens: 0 where either is unknown, -1 where they
/// differ by 1 % or more, +1 where they agree.
fn compare_numbers(a: Option<f64>, b: Option<f64>) -> i32 {
    match (a, b) {
        (Some(a), Some(b)) if a != 0.0 && b != 0.0 => {
            let r = a / b;
            if r <= 0.99 || r >= 1.01 { -1 } else { 1 }
        }
        _ => 0,
    }
}

impl Database {
    /// The cameras whose maker and model match (every word of each, in any order), best first;
    /// among equal scores a camera of exactly that name first (`EOS D2000` and `EOS 2000D`
    /// have the same words), and one named so by default before one translated so (Leica's
    /// `D-LUX 3` is `Digilux 3` in English, and the `Digilux 3` is another camera, as in
    /// lensfun's exact search).
    pub fn find_cameras(&self, maker: Option<&str>, model: &str) -> Vec<CameraMatch<'_>> {
        let named = |c: &Camera, n: &str| {
            same_name(n, model) || same_name(&format!("{} {n}", c.maker.default), model)
        };
        let exact = |c: &Camera| {
            if named(c, &c.model.default) {
                0
            } else if c.model.translations.iter().any(|t| named(c, &t.1)) {
                1
            } else {
                2
            }
        };
        let maker = maker.map(NamePattern::new).filter(|p| !p.is_empty());
        let model = NamePattern::new(model);
        let mut found: Vec<CameraMatch> = self
            .cameras
            .iter()
            .filter_map(|c| {
                let m = match &maker {
                    Some(p) => match p.score_any(c.maker.all(), Words::All) {
                        0 => return None,
                        s => s,
                    },
                    None => 0,
                };
                let s = c
                    .model
                    .all()
                    .map(|n| score_model(&model, &c.maker.default, n, Words::All))
                    .max()
                    .unwrap_or(0);
                (s > 0).then_some(CameraMatch {
                    camera: c,
                    score: m + s,
                })
            })
            .collect();
        found.sort_by_key(|m| (std::cmp::Reverse(m.score), exact(m.camera)));
        found
    }

    /// The mounts whose lenses fit `mount`: itself and those its `<compat>` lists.
    pub fn compatible_mounts<'a>(&'a self, mount: &'a str) -> Vec<&'a str> {
        let mut out = vec![mount];
        if let Some(m) = self.mounts.iter().find(|m| same_name(&m.name, mount)) {
            for c in &m.compatible {
                if !out.iter().any(|o| same_name(o, c)) {
                    out.push(c);
                }
            }
        }
        out
    }

    /// The lenses that match `query`, best first (lensfun's `FindLenses`).
    pub fn find_lenses(&self, query: &LensQuery) -> Vec<LensMatch<'_>> {
        let pattern = NamePattern::new(query.model);
        let numbers = parse_lens_name(query.model).unwrap_or_default();
        let mode = if query.loose { Words::Any } else { Words::All };
        let mounts = query
            .camera
            .map(|c| self.compatible_mounts(&c.mount))
            .unwrap_or_default();
        let crop = query.camera.map_or(0.0, |c| c.crop_factor);
        let mut found: Vec<LensMatch> = self
            .lenses
            .iter()
            .filter_map(|lens| {
                let score = lens_score(lens, &pattern, mode, &numbers, query, &mounts, crop)?;
                Some(LensMatch { lens, score })
            })
            .collect();
        // lensfun walks its lenses by maker, model and crop factor: among equal scores the
        // calibration on the smallest crop factor comes first.
        found.sort_by(|a, b| {
            b.score
                .cmp(&a.score)
                .then(a.lens.crop_factor.total_cmp(&b.lens.crop_factor))
        });
        found
    }

    /// The `count` lenses nearest `name` by the words they share, best first, for a message
    /// about a name that matched nothing.
    pub fn nearest_lenses(&self, name: &str, count: usize) -> Vec<&Lens> {
        let pattern = NamePattern::new(name);
        let with_makers: Vec<Vec<String>> = self
            .lenses
            .iter()
            .map(|l| {
                l.model
                    .all()
                    .flat_map(|n| [n.to_owned(), format!("{} {n}", l.maker.default)])
                    .collect()
            })
            .collect();
        nearest(
            &pattern,
            with_makers
                .iter()
                .enumerate()
                .map(|(i, names)| (i, names.iter().map(String::as_str).collect())),
            count,
        )
        .into_iter()
        .map(|(i, _)| &self.lenses[i])
        .collect()
    }

    /// The `count` cameras nearest `name` by the words they share, best first.
    pub fn nearest_cameras(&self, name: &str, count: usize) -> Vec<&Camera> {
        let pattern = NamePattern::new(name);
        let names: Vec<Vec<String>> = self
            .cameras
            .iter()
            .map(|c| {
                c.model
                    .all()
                    .flat_map(|n| [n.to_owned(), format!("{} {n}", c.maker.default)])
                    .collect()
            })
            .collect();
        nearest(
            &pattern,
            names
                .iter()
                .enumerate()
                .map(|(i, n)| (i, n.iter().map(String::as_str).collect())),
            count,
        )
        .into_iter()
        .map(|(i, _)| &self.cameras[i])
        .collect()
    }
}

/// lensfun's `_lf_lens_compare_score` of a database lens against a query; `None` where it does
/// not match at all.
fn lens_score(
    lens: &Lens,
    pattern: &NamePattern,
    mode: Words,
    numbers: &NameNumbers,
    query: &LensQuery,
    mounts: &[&str],
    crop: f64,
) -> Option<u32> {
    let mut score = 0;
    if crop > 0.01 && crop < lens.crop_factor * 0.96 {
        return None;
    }
    let c = lens.crop_factor;
    score += if crop >= c * 1.41 {
        2
    } else if crop >= c * 1.31 {
        4
    } else if crop >= c * 1.21 {
        6
    } else if crop >= c * 1.11 {
        8
    } else if crop >= c * 1.01 {
        10
    } else if crop >= c {
        5
    } else if crop >= c * 0.96 {
        3
    } else {
        0
    };
    let pairs = [
        (numbers.min_focal, Some(lens.focal_mm.0)),
        // A name with one focal length is a prime (lensfun: MaxFocal = MinFocal).
        (
            numbers.max_focal.or(numbers.min_focal),
            Some(lens.focal_mm.1),
        ),
        (numbers.min_aperture, lens.aperture.0),
    ];
    for (a, b) in pairs {
        match compare_numbers(a, b) {
            -1 => return None,
            1 => score += 10,
            _ => {}
        }
    }
    if !mounts.is_empty() {
        let own = mounts[0];
        if lens.mounts.iter().any(|m| same_name(m, own)) {
            score += 10;
        } else if mounts[1..]
            .iter()
            .any(|c| lens.mounts.iter().any(|m| same_name(m, c)))
        {
            score += 9;
        } else {
            return None;
        }
    }
    if let Some(maker) = query.maker.filter(|m| !m.trim().is_empty()) {
        if !lens.maker.all().any(|m| same_name(m, maker)) {
            return None;
        }
        score += 10;
    }
    let words = lens
        .model
        .all()
        .map(|n| score_model(pattern, &lens.maker.default, n, mode))
        .max()
        .unwrap_or(0);
    if words == 0 {
        return None;
    }
    Some(score + (words * 4 / 10).max(1))
}
