//! Calibration files read into lens models: gyroflow lens profiles and Basalt calibrations
//! (JSON), Kalibr camchains
//! (YAML), OpenCV calibrations (`cv::FileStorage` YAML or XML, ROS `camera_info` YAML),
//! camodocal camera files (YAML: VINS-Mono, VINS-Fusion) and OCamCalib's `calib_results.txt`.
//! Each reader takes the file's text; errors say which key or line holds the bad value.
//! (This module needs the `calibration` feature.)

/// An [`Error::Calibration`](crate::Error::Calibration) of a formatted message.
macro_rules! fail {
    ($($arg:tt)*) => {
        $crate::Error::Calibration(format!($($arg)*))
    };
}

/// Returns an [`Error::Calibration`](crate::Error::Calibration) of a formatted message.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err(fail!($($arg)*))
    };
}

mod basalt;
mod camodocal;
pub mod gyroflow;
mod kalibr;
mod ocamcalib;
mod opencv;

use crate::Result;
use crate::models::{Intrinsics, KannalaBrandt, LensModel, ModelKind, OpenCvPinhole};
use std::path::Path;

/// The calibration file formats [`read`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    /// A gyroflow lens profile (JSON).
    Gyroflow,
    /// A Basalt calibration (JSON, `value0.intrinsics`).
    Basalt,
    /// A Kalibr camchain (YAML).
    Kalibr,
    /// An OpenCV calibration in YAML (`cv::FileStorage`, or ROS `camera_info`).
    OpencvYaml,
    /// An OpenCV calibration in XML (`cv::FileStorage`).
    OpencvXml,
    /// camodocal's camera YAML (VINS-Mono, VINS-Fusion).
    Camodocal,
    /// OCamCalib's `calib_results.txt`.
    Ocamcalib,
}

/// A lens model read from a calibration file.
pub struct Calibration {
    /// The model.
    pub model: Box<dyn LensModel>,
    /// The image size the calibration is for, if the file says.
    pub image_size: Option<(u32, u32)>,
    /// What was read, for messages ("Kalibr cam0, pinhole-equidistant").
    pub description: String,
}

/// Reads a calibration file's `text` (`path` is its name; nothing is read from it) in `format`, or (without one) the format its name and
/// contents say: `.json`, a Basalt calibration if it has a `value0`, else a gyroflow
/// profile; `.xml`, OpenCV; `.yaml` or `.yml`, a Kalibr camchain if it has `camN` entries with
/// a `camera_model`, camodocal if it has a `model_type`, else OpenCV; `.txt`, OCamCalib.
/// `model` settles an OpenCV file's 4 coefficients; `camera` picks a Kalibr or Basalt camera.
/// A gyroflow profile is read at its own setting ([`read_wanted`] picks another).
pub fn read(
    path: &Path,
    text: &str,
    model: Option<ModelKind>,
    camera: Option<&str>,
    format: Option<Format>,
) -> Result<Calibration> {
    read_wanted(
        path,
        text,
        model,
        camera,
        format,
        gyroflow::Wanted::default(),
    )
}

/// [`read`], with `wanted` picking one of a gyroflow profile's compatible settings (by size
/// and words; refused for other formats).
pub fn read_wanted(
    path: &Path,
    text: &str,
    model: Option<ModelKind>,
    camera: Option<&str>,
    format: Option<Format>,
    wanted: gyroflow::Wanted,
) -> Result<Calibration> {
    let format = match format {
        Some(f) => f,
        None => guess(path, text)?,
    };
    let refuse_model = |what: &str| -> Result<()> {
        if let Some(m) = model {
            bail!(
                "--model {}: a {what} says its own model; leave --model out",
                m.name()
            );
        }
        Ok(())
    };
    if let Some(words) = wanted.setting
        && format != Format::Gyroflow
    {
        bail!("--setting {words}: only a gyroflow lens profile has settings to pick");
    }
    match format {
        Format::Gyroflow => {
            refuse_model("gyroflow lens profile")?;
            refuse_camera(camera, "a gyroflow lens profile")?;
            gyroflow::read(&gyroflow::parse(text)?, wanted)
        }
        Format::Basalt => {
            refuse_model("Basalt calibration")?;
            basalt::read(&gyroflow::parse(text)?, camera)
        }
        Format::Kalibr => {
            refuse_model("Kalibr camchain")?;
            kalibr::read(&yaml_document(text)?, camera)
        }
        Format::OpencvYaml => {
            refuse_camera(camera, "an OpenCV file")?;
            opencv::read_yaml(&yaml_document(text)?, model)
        }
        Format::OpencvXml => {
            refuse_camera(camera, "an OpenCV file")?;
            opencv::read_xml(text, model)
        }
        Format::Camodocal => {
            refuse_model("camodocal camera file")?;
            refuse_camera(camera, "a camodocal camera file")?;
            camodocal::read(&yaml_document(text)?)
        }
        Format::Ocamcalib => {
            refuse_model("OCamCalib file")?;
            refuse_camera(camera, "an OCamCalib file")?;
            ocamcalib::read(text)
        }
    }
}

/// The format a file's name and contents say it is in.
fn guess(path: &Path, text: &str) -> Result<Format> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    Ok(match extension.as_str() {
        "json" if basalt::is_basalt(&gyroflow::parse(text)?) => Format::Basalt,
        "json" => Format::Gyroflow,
        "txt" => Format::Ocamcalib,
        "xml" => Format::OpencvXml,
        "yaml" | "yml" => {
            let yaml = yaml_document(text)?;
            if kalibr::is_camchain(&yaml) {
                Format::Kalibr
            } else if camodocal::is_camodocal(&yaml) {
                Format::Camodocal
            } else {
                Format::OpencvYaml
            }
        }
        _ => bail!(
            "cannot tell the format from the name: expected .json (gyroflow lens profile, Basalt), \
             .yaml / .yml (Kalibr camchain, camodocal, OpenCV), .xml (OpenCV) or .txt \
             (OCamCalib's calib_results.txt); or name it with --format"
        ),
    })
}

fn refuse_camera(camera: Option<&str>, what: &str) -> Result<()> {
    if let Some(c) = camera {
        bail!("--camera {c}: {what} holds one camera");
    }
    Ok(())
}

/// Parses YAML text into its first document. OpenCV writes a `%YAML:1.0` directive that
/// YAML parsers refuse; it is blanked (keeping the line numbers).
pub(crate) fn yaml_document(text: &str) -> Result<yaml_rust2::Yaml> {
    let cleaned: String = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("%YAML") {
                ""
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let invalid = |e: yaml_rust2::ScanError| {
        fail!("line {}: not valid YAML: {}", e.marker().line(), e.info())
    };
    // Aliases copy what their anchor holds, so a few hundred bytes of nested anchors expand to
    // gigabytes in the loader: the expansion is counted on the parser's events first.
    let mut expansion = Expansion::default();
    yaml_rust2::parser::Parser::new_from_str(&cleaned)
        .load(&mut expansion, false)
        .map_err(invalid)?;
    if let Some(line) = expansion.over_at {
        bail!(
            "line {line}: the YAML's aliases (*name) expand it past {MAX_YAML_VALUES} values \
             (a calibration is a few hundred): refusing a file that would take that much memory"
        );
    }
    let docs = yaml_rust2::YamlLoader::load_from_str(&cleaned).map_err(invalid)?;
    match docs.into_iter().next() {
        Some(doc) => Ok(doc),
        None => bail!("the file is empty"),
    }
}

/// The most values (scalars, lists and mappings) a YAML calibration may hold once its aliases
/// are expanded: the largest real calibration holds a few hundred.
const MAX_YAML_VALUES: u64 = 1_000_000;

/// Counts the values a YAML document expands to, aliases included, from the parser's events,
/// without building the document.
#[derive(Default)]
struct Expansion {
    /// The values so far, each alias counted as the values its anchor holds.
    values: u64,
    /// The values each anchor holds, by the parser's anchor id.
    anchored: std::collections::HashMap<usize, u64>,
    /// For each open list or mapping: its anchor id, and `values` when it opened.
    open: Vec<(usize, u64)>,
    /// The line where the count passed [`MAX_YAML_VALUES`].
    over_at: Option<usize>,
}

impl yaml_rust2::parser::MarkedEventReceiver for Expansion {
    fn on_event(&mut self, event: yaml_rust2::Event, mark: yaml_rust2::scanner::Marker) {
        use yaml_rust2::Event;
        let added = match event {
            Event::Scalar(_, _, anchor, _) => {
                if anchor != 0 {
                    self.anchored.insert(anchor, 1);
                }
                1
            }
            Event::Alias(anchor) => self.anchored.get(&anchor).copied().unwrap_or(1),
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) => {
                self.open.push((anchor, self.values));
                1
            }
            Event::SequenceEnd | Event::MappingEnd => {
                if let Some((anchor, start)) = self.open.pop()
                    && anchor != 0
                {
                    self.anchored.insert(anchor, self.values - start);
                }
                0
            }
            _ => 0,
        };
        self.values = self.values.saturating_add(added);
        if self.values > MAX_YAML_VALUES && self.over_at.is_none() {
            self.over_at = Some(mark.line());
        }
    }
}

/// A YAML value as a number (integers, reals, and numbers written as strings).
pub(crate) fn yaml_number(y: &yaml_rust2::Yaml) -> Option<f64> {
    use yaml_rust2::Yaml;
    match y {
        Yaml::Real(s) | Yaml::String(s) => s.trim().parse::<f64>().ok().filter(|v| v.is_finite()),
        Yaml::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A YAML list of numbers; `key` names it in errors.
pub(crate) fn yaml_numbers(y: &yaml_rust2::Yaml, key: &str) -> Result<Vec<f64>> {
    let Some(items) = y.as_vec() else {
        bail!("{key}: expected a list of numbers, found {}", yaml_text(y));
    };
    items
        .iter()
        .map(|v| yaml_number(v).ok_or_else(|| fail!("{key}: '{}' is not a number", yaml_text(v))))
        .collect()
}

/// A short rendering of a YAML value for messages.
pub(crate) fn yaml_text(y: &yaml_rust2::Yaml) -> String {
    use yaml_rust2::Yaml;
    match y {
        Yaml::Real(s) | Yaml::String(s) => s.clone(),
        Yaml::Integer(i) => i.to_string(),
        Yaml::Boolean(b) => b.to_string(),
        Yaml::Null => "null".into(),
        Yaml::BadValue => "nothing".into(),
        Yaml::Array(a) => format!("a list of {}", a.len()),
        Yaml::Hash(_) => "a mapping".into(),
        _ => "an unsupported value".into(),
    }
}

/// A 3x3 camera matrix (row-major) as intrinsics; `key` names it in errors. The last row
/// must be `0 0 1`.
pub(crate) fn intrinsics_of_matrix(m: &[f64], key: &str) -> Result<Intrinsics> {
    if m.len() != 9 {
        bail!("{key}: a camera matrix has 9 values, found {}", m.len());
    }
    if m[3] != 0.0 || m[6] != 0.0 || m[7] != 0.0 || m[8] != 1.0 {
        bail!("{key}: expected a camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]], found {m:?}");
    }
    let i = Intrinsics {
        skew: m[1],
        ..Intrinsics::new(m[0], m[4], m[2], m[5])
    };
    i.check().map_err(|e| fail!("{key}: {e}"))?;
    Ok(i)
}

/// OpenCV's fisheye model from `K` and 4 coefficients.
pub(crate) fn opencv_fisheye(i: Intrinsics, d: &[f64], key: &str) -> Result<Box<dyn LensModel>> {
    let &[k1, k2, k3, k4] = d else {
        bail!(
            "{key}: OpenCV's fisheye model has 4 coefficients k1..k4, found {}",
            d.len()
        );
    };
    Ok(Box::new(KannalaBrandt::new(i, [k1, k2, k3, k4])?))
}

/// OpenCV's pinhole model from `K` and its distortion vector.
pub(crate) fn opencv_pinhole(i: Intrinsics, d: &[f64], key: &str) -> Result<Box<dyn LensModel>> {
    if i.skew != 0.0 {
        bail!(
            "{key}: the camera matrix has skew {}, which OpenCV's pinhole projection ignores",
            i.skew
        );
    }
    Ok(Box::new(
        OpenCvPinhole::from_opencv(i, d).map_err(|e| fail!("{key}: {e}"))?,
    ))
}

/// A positive whole image size.
pub(crate) fn image_size(w: f64, h: f64, key: &str) -> Result<(u32, u32)> {
    let ok = |v: f64| v >= 1.0 && v <= f64::from(u32::MAX) && v.fract() == 0.0;
    if !(ok(w) && ok(h)) {
        bail!("{key}: image size {w}x{h} is not two positive whole numbers");
    }
    Ok((w as u32, h as u32))
}
