//! `--path FILE`: where the view looks during a clip. Keys at timestamps give the turn (yaw,
//! pitch, roll) and optionally the field of view; between keys each is interpolated linearly,
//! before the first key and after the last the view holds still.
//!
//! ```text
//! # pan across the frame and zoom in
//! time,yaw,pitch,roll,fov
//! 0,-40,0,0,100
//! 4.5,40,5,0,80
//! ```

use anyhow::{Result, bail};
use std::path::Path;

/// The view at one moment of a clip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key {
    /// Seconds from the clip's first frame.
    pub time: f64,
    pub yaw: f64,
    pub pitch: f64,
    pub roll: f64,
    /// The field of view, degrees, where the file gives one.
    pub fov: Option<f64>,
    /// The line of the file the key is on.
    pub line: usize,
}

/// The keys of a `--path` file, in time order.
#[derive(Debug, Clone)]
pub struct ViewPath {
    keys: Vec<Key>,
}

/// The columns a path file may have; `fov` is optional.
const COLUMNS: [&str; 5] = ["time", "yaw", "pitch", "roll", "fov"];

impl ViewPath {
    /// Parses a path file's text (a CSV with a header; `#` starts a comment); `file` names it
    /// in errors, which give the line and the value.
    pub fn parse(text: &str, file: &Path) -> Result<Self> {
        let file = file.display();
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim()))
            .filter(|(_, l)| !l.is_empty());
        let Some((header_line, header)) = lines.next() else {
            bail!(
                "{file}: the path is empty; it needs a header (time,yaw,pitch,roll[,fov]) and keys"
            );
        };
        let names: Vec<String> = header.split(',').map(|c| c.trim().to_lowercase()).collect();
        let mut column = [None; COLUMNS.len()];
        for (index, name) in names.iter().enumerate() {
            let Some(known) = COLUMNS.iter().position(|c| c == name) else {
                bail!(
                    "{file}:{header_line}: unknown column '{name}'; the columns are time \
                     (seconds), yaw, pitch, roll and optionally fov (degrees)"
                );
            };
            if column[known].replace(index).is_some() {
                bail!("{file}:{header_line}: the column '{name}' appears twice");
            }
        }
        if let Some(missing) = COLUMNS[..4].iter().zip(&column).find(|(_, c)| c.is_none()) {
            bail!(
                "{file}:{header_line}: no '{}' column; the header must name time, yaw, pitch and \
                 roll (and optionally fov)",
                missing.0
            );
        }
        let mut keys: Vec<Key> = Vec::new();
        for (line, text) in lines {
            let cells: Vec<&str> = text.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                bail!(
                    "{file}:{line}: {} values, but the header names {} columns",
                    cells.len(),
                    names.len()
                );
            }
            let value = |name: usize| -> Result<Option<f64>> {
                let Some(index) = column[name] else {
                    return Ok(None);
                };
                match cells[index].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(Some(v)),
                    _ => bail!(
                        "{file}:{line}: {} '{}' is not a number",
                        COLUMNS[name],
                        cells[index]
                    ),
                }
            };
            // Angles as the view flags take them; the view itself checks the rest.
            let angle = |name: usize| -> Result<Option<f64>> {
                match value(name)? {
                    Some(v) if v.abs() > 360.0 => bail!(
                        "{file}:{line}: {} {v} is out of range (-360 to 360 degrees)",
                        COLUMNS[name]
                    ),
                    v => Ok(v),
                }
            };
            let required = |name: usize| {
                let v = if name == 0 { value(name) } else { angle(name) };
                v.map(|v| v.expect("the column exists"))
            };
            let key = Key {
                time: required(0)?,
                yaw: required(1)?,
                pitch: required(2)?,
                roll: required(3)?,
                fov: angle(4)?,
                line,
            };
            if key.time < 0.0 {
                bail!(
                    "{file}:{line}: time {} is before the clip's start (0)",
                    key.time
                );
            }
            if let Some(before) = keys.last()
                && key.time <= before.time
            {
                bail!(
                    "{file}:{line}: time {} is not after the key before it ({}, line {}); keys \
                     go in time order",
                    key.time,
                    before.time,
                    before.line
                );
            }
            keys.push(key);
        }
        if keys.is_empty() {
            bail!("{file}: the path has a header but no keys");
        }
        Ok(ViewPath { keys })
    }

    /// Every key, in time order.
    pub fn keys(&self) -> &[Key] {
        &self.keys
    }

    /// The view at `time` seconds: the keys' values interpolated linearly between the keys
    /// around it, held before the first key and after the last. `line` is the key before it.
    pub fn at(&self, time: f64) -> Key {
        let after = self.keys.partition_point(|k| k.time <= time);
        let (Some(a), Some(b)) = (self.keys.get(after.wrapping_sub(1)), self.keys.get(after))
        else {
            let held = if after == 0 {
                self.keys[0]
            } else {
                self.keys[after - 1]
            };
            return Key { time, ..held };
        };
        let s = (time - a.time) / (b.time - a.time);
        let mix = |x: f64, y: f64| x + s * (y - x);
        Key {
            time,
            yaw: mix(a.yaw, b.yaw),
            pitch: mix(a.pitch, b.pitch),
            roll: mix(a.roll, b.roll),
            fov: a.fov.zip(b.fov).map(|(x, y)| mix(x, y)),
            line: a.line,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ViewPath> {
        ViewPath::parse(text, Path::new("pan.csv"))
    }

    #[test]
    fn keys_are_interpolated_linearly_and_held_at_the_ends() {
        let path = parse(
            "# a pan\ntime, yaw, pitch, roll, fov\n1, -40, 0, 0, 100\n\n3, 40, 10, -4, 80 # end\n",
        )
        .unwrap();
        assert_eq!(path.keys().len(), 2);
        let mid = path.at(2.5);
        assert!((mid.yaw - 20.0).abs() < 1e-12 && (mid.pitch - 7.5).abs() < 1e-12);
        assert!((mid.roll + 3.0).abs() < 1e-12 && (mid.fov.unwrap() - 85.0).abs() < 1e-12);
        assert_eq!((path.at(0.0).yaw, path.at(0.0).line), (-40.0, 3));
        assert_eq!((path.at(1.0).yaw, path.at(9.0).yaw), (-40.0, 40.0));
        // Columns in any order; fov is optional.
        let path = parse("yaw,time,roll,pitch\n5,0,0,0\n").unwrap();
        assert_eq!((path.at(7.0).yaw, path.at(7.0).fov), (5.0, None));
    }

    #[test]
    fn bad_files_are_refused_with_the_line_and_the_value() {
        let error = |text: &str| format!("{:#}", parse(text).unwrap_err());
        assert!(error("").contains("pan.csv: the path is empty"));
        assert!(error("time,yaw,pitch\n").contains("pan.csv:1: no 'roll' column"));
        assert!(error("time,yaw,pitch,roll,zoom\n").contains("unknown column 'zoom'"));
        assert!(error("time,yaw,pitch,roll,yaw\n").contains("'yaw' appears twice"));
        assert!(error("time,yaw,pitch,roll\n").contains("no keys"));
        assert!(error("time,yaw,pitch,roll\n0,1,2\n").contains("pan.csv:2: 3 values"));
        assert!(
            error("time,yaw,pitch,roll\n0,1,left,0\n")
                .contains("pan.csv:2: pitch 'left' is not a number")
        );
        assert!(error("time,yaw,pitch,roll\n0,inf,0,0\n").contains("yaw 'inf' is not a number"));
        assert!(error("time,yaw,pitch,roll\n-1,0,0,0\n").contains("before the clip's start"));
        assert!(
            error("time,yaw,pitch,roll\n0,0,400,0\n")
                .contains("pan.csv:2: pitch 400 is out of range")
        );
        assert!(
            error("time,yaw,pitch,roll\n2,0,0,0\n2,1,0,0\n")
                .contains("pan.csv:3: time 2 is not after the key before it (2, line 2)")
        );
    }
}
