//! Lens and camera names matched the way lensfun matches them (its `lfFuzzyStrCmp` and
//! `_lf_strcmp`, read in lensfun 0.3.4 and written anew here), so that a name from a photo's
//! EXIF, a user's `--lensfun "Samyang 8mm"` or a gyroflow profile finds the entry those tools
//! would find.
//!
//! - A name is split into words by character class: a run of digits (with the dots inside a
//!   number, `3.5`), a run of punctuation, or a run of anything else up to a space, a digit or
//!   punctuation; so `EF8-15mm f/4L` is `ef`, `8`, `15`, `mm`, `4`, `l`. A lone punctuation
//!   mark and a lone `f` are dropped, except `*` and `+`, which some lens names need. Case does
//!   not count (words are lower-cased).
//! - A pattern's score against a name is `200 * shared / (pattern words + name words)`, in
//!   whole numbers: 100 when both have the same words, in any order. In the strict mode
//!   ([`Words::All`], lensfun's default) a name missing any of the pattern's words scores 0.
//! - A maker's name in front of a model is common in EXIF and in databases, but not in all of
//!   them: [`score_model`] scores a pattern against the model both with and without its maker
//!   in front and keeps the better score.

use std::cmp::Reverse;

/// Whether every word of a pattern must be in a name for it to score at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Words {
    /// Every word of the pattern must be in the name (lensfun's default search).
    All,
    /// The words the two share count, whatever else either has (lensfun's `LF_SEARCH_LOOSE`),
    /// as for listing the nearest candidates to an unknown name.
    Any,
}

/// A name split into lensfun's words, to be scored against many names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamePattern {
    words: Vec<String>,
}

impl NamePattern {
    /// The pattern of `text`'s words.
    pub fn new(text: &str) -> Self {
        NamePattern { words: split(text) }
    }

    /// The pattern's words, lower-cased and sorted.
    pub fn words(&self) -> &[String] {
        &self.words
    }

    /// Whether the pattern has no word at all (it then scores 0 against every name).
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// How well `name` matches, 0 (not at all) to 100 (the same words); see the module.
    pub fn score(&self, name: &str, mode: Words) -> u32 {
        let theirs = split(name);
        if theirs.is_empty() || self.words.is_empty() {
            return 0;
        }
        let shared = shared_words(&self.words, &theirs);
        if mode == Words::All && shared < self.words.len() {
            return 0;
        }
        // Both lists are far shorter than u32::MAX words.
        let total = (self.words.len() + theirs.len()) as u32;
        (shared as u32 * 200) / total
    }

    /// The best score over several spellings of one name (lensfun keeps a name in several
    /// languages and takes the best).
    pub fn score_any<'a>(&self, names: impl IntoIterator<Item = &'a str>, mode: Words) -> u32 {
        names
            .into_iter()
            .map(|n| self.score(n, mode))
            .max()
            .unwrap_or(0)
    }
}

/// How many words two sorted lists share, each word counted as often as both have it.
fn shared_words(a: &[String], b: &[String]) -> usize {
    let (mut i, mut j, mut n) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Equal => {
                n += 1;
                i += 1;
                j += 1;
            }
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
        }
    }
    n
}

/// lensfun's words of `text`, lower-cased and sorted (see the module).
pub fn split(text: &str) -> Vec<String> {
    // lensfun uses the C library's classes in the C locale: ASCII only.
    let punct = |c: char| c.is_ascii_punctuation();
    let digit = |c: char| c.is_ascii_digit();
    let space = |c: char| c.is_ascii_whitespace() || c == '\u{b}';
    let chars: Vec<char> = text.chars().collect();
    let mut words = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        if space(chars[i]) {
            i += 1;
            continue;
        }
        let start = i;
        let first = chars[i];
        i += 1;
        if digit(first) {
            while i < chars.len() && (digit(chars[i]) || chars[i] == '.') {
                i += 1;
            }
        } else if punct(first) {
            while i < chars.len() && punct(chars[i]) {
                i += 1;
            }
        } else {
            while i < chars.len() && !space(chars[i]) && !digit(chars[i]) && !punct(chars[i]) {
                i += 1;
            }
        }
        let lone = i - start == 1;
        if lone
            && (punct(first) || first.eq_ignore_ascii_case(&'f'))
            && first != '*'
            && first != '+'
        {
            continue;
        }
        words.push(chars[start..i].iter().collect::<String>().to_lowercase());
    }
    words.sort();
    words
}

/// Whether two names are the same to lensfun's `_lf_strcmp`: case does not count, and neither
/// do spaces at either end or how many spaces stand between two words (makers and mounts are
/// compared this way).
pub fn same_name(a: &str, b: &str) -> bool {
    let squeeze = |s: &str| {
        s.split_whitespace()
            .map(str::to_lowercase)
            .collect::<Vec<_>>()
            .join(" ")
    };
    squeeze(a) == squeeze(b)
}

/// The score of `pattern` against a model of `maker`: the better of the model as it is and the
/// model with its maker in front (EXIF's `LensModel` has the maker in front for some makers
/// and not for others, and so do the databases).
pub fn score_model(pattern: &NamePattern, maker: &str, model: &str, mode: Words) -> u32 {
    let with_maker = format!("{maker} {model}");
    pattern.score_any([model, with_maker.as_str()], mode)
}

/// The `count` candidates nearest `pattern` by their [`Words::Any`] score, best first (ties in
/// the order given), leaving out those that share no word with it: for the message about an
/// unknown or ambiguous name. Each candidate is an item with the names it is known by.
pub fn nearest<'a, T: Copy>(
    pattern: &NamePattern,
    candidates: impl IntoIterator<Item = (T, Vec<&'a str>)>,
    count: usize,
) -> Vec<(T, u32)> {
    let mut scored: Vec<(T, u32)> = candidates
        .into_iter()
        .map(|(item, names)| (item, pattern.score_any(names, Words::Any)))
        .filter(|&(_, s)| s > 0)
        .collect();
    // A stable sort keeps the given order among equal scores.
    scored.sort_by_key(|&(_, s)| Reverse(s));
    scored.truncate(count);
    scored
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_follow_lensfuns_character_classes() {
        assert_eq!(
            split("Canon EF8-15mm f/4L FISHEYE USM"),
            ["15", "4", "8", "canon", "ef", "fisheye", "l", "mm", "usm"]
        );
        // Digits keep their dots; a lone "f", a lone punctuation mark are dropped, but not
        // "+" and "*", nor a run of punctuation.
        assert_eq!(split("f/3.5 + *"), ["*", "+", "3.5"]);
        assert_eq!(
            split("Fisheye-Nikkor 8mm -- F"),
            ["--", "8", "fisheye", "mm", "nikkor"]
        );
        assert!(split("  - / f ").is_empty());
    }

    #[test]
    fn scores_are_lensfuns() {
        let p = NamePattern::new("EF8-15mm f/4L FISHEYE USM");
        // 8 words of the pattern, all in the 9 of the model: 200 * 8 / 17.
        assert_eq!(
            p.score("Canon EF 8-15mm f/4L Fisheye USM", Words::All),
            200 * 8 / 17
        );
        assert_eq!(p.score("ef 8-15mm F/4l fisheye usm", Words::All), 100);
        // A word the model lacks: nothing in the strict mode, the shared words in the loose.
        let q = NamePattern::new("Samyang 8mm f/3.5 Fish-Eye CS II");
        let model = "Samyang 8mm f/3.5 Fish-Eye CS";
        assert_eq!(q.score(model, Words::All), 0);
        // samyang, 8, mm, 3.5, fish, eye, cs, ii: "f", "/" and "-" stand alone.
        assert_eq!(q.words().len(), 8);
        assert_eq!(q.score(model, Words::Any), 200 * 7 / (8 + 7));
        assert_eq!(NamePattern::new("").score(model, Words::Any), 0);
        assert_eq!(q.score("", Words::Any), 0);
        // A word twice counts twice only where both have it twice.
        assert_eq!(NamePattern::new("8 8").score("8", Words::Any), 200 / 3);
        assert_eq!(NamePattern::new("8 8").score("8", Words::All), 0);
    }

    #[test]
    fn the_maker_in_front_or_not() {
        let p = NamePattern::new("Samyang 8mm f/3.5");
        assert_eq!(p.score("8mm f/3.5 Fish-Eye", Words::All), 0);
        assert_eq!(
            score_model(&p, "Samyang", "8mm f/3.5 Fish-Eye", Words::All),
            200 * 4 / (4 + 6)
        );
        let q = NamePattern::new("8mm f/3.5 fish-eye");
        assert_eq!(
            score_model(&q, "Samyang", "8mm f/3.5 Fish-Eye", Words::All),
            100
        );
    }

    #[test]
    fn names_compare_without_case_or_spacing() {
        assert!(same_name("  NIKON   Corporation ", "Nikon corporation"));
        assert!(!same_name("Nikon", "Nikon Corporation"));
        assert!(!same_name("Canon EF", "CanonEF"));
    }

    #[test]
    fn nearest_ranks_by_shared_words() {
        let names = [
            ("Nikon AF DX Fisheye-Nikkor 10.5mm f/2.8G ED", 0),
            ("Sigma 8mm f/3.5 EX DG Circular Fisheye", 1),
            ("Samyang 8mm f/3.5 Fish-Eye CS", 2),
            ("Canon EF 50mm f/1.8", 3),
        ];
        let p = NamePattern::new("samyang 8mm fisheye");
        let found = nearest(&p, names.iter().map(|&(n, i)| (i, vec![n])), 2);
        let order: Vec<_> = found.iter().map(|f| f.0).collect();
        // Of the pattern's 4 words the Samyang (7 words) shares "samyang", "8", "mm", the
        // Sigma (8 words) "8", "mm", "fisheye".
        assert_eq!(order, [2, 1]);
        assert_eq!(found[0].1, 200 * 3 / (4 + 7));
        assert_eq!(found[1].1, 200 * 3 / (4 + 8));
        assert!(nearest(&p, [(9, vec!["Zeiss Otus"])], 3).is_empty());
    }
}
