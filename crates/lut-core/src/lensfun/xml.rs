//! Reading lensfun's XML (`<lensdatabase version="1">`): mounts, cameras and lenses, with the
//! defaults and checks lensfun 0.3 applies when it loads them.

use super::{
    Camera, Database, Distortion, DistortionModel, Lens, LensType, Mount, Names, Origin, names,
};
use crate::error::{Error, Result};
use roxmltree::{Document, Node};

/// The newest database version read: lensfun 0.3's. Version 2 (lensfun 0.4) moves to other
/// conventions.
const MAX_VERSION: u32 = 1;

/// Reads `text` (the file `source`) into `db`.
pub(super) fn read(db: &mut Database, source: &str, text: &str) -> Result<()> {
    let doc = Document::parse(text)
        .map_err(|e| Error::Lensfun(format!("{source}: not valid XML: {e}")))?;
    let at = |node: Node| Origin {
        source: source.to_owned(),
        line: doc.text_pos_at(node.range().start).row as usize,
    };
    let fail = |node: Node, message: String| Error::Lensfun(format!("{}: {message}", at(node)));
    let root = doc.root_element();
    if root.tag_name().name() != "lensdatabase" {
        return Err(fail(
            root,
            format!(
                "<{}> is not a lensfun database (<lensdatabase>)",
                root.tag_name().name()
            ),
        ));
    }
    if let Some(v) = root.attribute("version") {
        match v.trim().parse::<u32>() {
            Ok(n) if n <= MAX_VERSION => {}
            _ => {
                return Err(fail(
                    root,
                    format!(
                        "database version {v} is not lensfun 0.3's (version {MAX_VERSION} or \
                         earlier, the version_1 folder)"
                    ),
                ));
            }
        }
    }
    for node in root.children().filter(Node::is_element) {
        match node.tag_name().name() {
            "mount" => db.mounts.push(mount(node)),
            "camera" => {
                let camera = camera(node, at(node)).map_err(|m| fail(node, m))?;
                let same = |c: &Camera| {
                    names::same_name(&c.maker.default, &camera.maker.default)
                        && names::same_name(&c.model.default, &camera.model.default)
                        && c.variant == camera.variant
                };
                match db.cameras.iter_mut().find(|c| same(c)) {
                    Some(old) => *old = camera,
                    None => db.cameras.push(camera),
                }
            }
            "lens" => {
                let lens = lens(node, at(node)).map_err(|m| fail(node, m))?;
                let same = |l: &Lens| {
                    names::same_name(&l.maker.default, &lens.maker.default)
                        && names::same_name(&l.model.default, &lens.model.default)
                        && ((l.crop_factor - lens.crop_factor) * 100.0) as i64 == 0
                };
                match db.lenses.iter_mut().find(|l| same(l)) {
                    Some(old) => *old = lens,
                    None => db.lenses.push(lens),
                }
            }
            other => {
                return Err(fail(
                    node,
                    format!("<{other}> does not belong in <lensdatabase>"),
                ));
            }
        }
    }
    Ok(())
}

/// The element's text, trimmed.
fn text<'a>(node: Node<'a, '_>) -> &'a str {
    node.text().unwrap_or("").trim()
}

/// A number as C's `atof` reads it (lensfun's parser): the longest prefix that is a number, 0
/// where there is none. `None` only for text with no digit at all, which lensfun reads as 0
/// and this reader refuses.
fn number(value: &str) -> Option<f64> {
    let v = value.trim();
    (1..=v.len())
        .rev()
        .filter(|&n| v.is_char_boundary(n))
        .find_map(|n| v[..n].parse::<f64>().ok().filter(|x| x.is_finite()))
}

/// An attribute's number, or a message naming it.
fn attribute(node: Node, name: &str) -> std::result::Result<Option<f64>, String> {
    match node.attribute(name) {
        None => Ok(None),
        Some(v) => number(v).map(Some).ok_or_else(|| {
            format!(
                "<{} {name}=\"{v}\">: '{v}' is not a number",
                node.tag_name().name()
            )
        }),
    }
}

/// An element's number, or a message naming it.
fn element_number(node: Node) -> std::result::Result<f64, String> {
    let v = text(node);
    number(v).ok_or_else(|| format!("<{}>{v}<: '{v}' is not a number", node.tag_name().name()))
}

/// Adds a spelling to a name: the one without `lang` is the default.
fn add_name(names: &mut Names, node: Node) {
    let value = text(node).to_owned();
    match node.attribute("lang") {
        None => names.default = value,
        Some(lang) if names.default.is_empty() => {
            names.default = value.clone();
            names.translations.push((lang.to_owned(), value));
        }
        Some(lang) => names.translations.push((lang.to_owned(), value)),
    }
}

fn mount(node: Node) -> Mount {
    let mut m = Mount::default();
    for child in node.children().filter(Node::is_element) {
        match child.tag_name().name() {
            "name" if m.name.is_empty() || child.attribute("lang").is_none() => {
                m.name = text(child).to_owned()
            }
            "compat" => m.compatible.push(text(child).to_owned()),
            _ => {}
        }
    }
    m
}

fn camera(node: Node, origin: Origin) -> std::result::Result<Camera, String> {
    let mut c = Camera {
        origin,
        ..Camera::default()
    };
    for child in node.children().filter(Node::is_element) {
        match child.tag_name().name() {
            "maker" => add_name(&mut c.maker, child),
            "model" => add_name(&mut c.model, child),
            "variant" if child.attribute("lang").is_none() || c.variant.is_none() => {
                c.variant = Some(text(child).to_owned())
            }
            "mount" => c.mount = text(child).to_owned(),
            "cropfactor" => c.crop_factor = element_number(child)?,
            _ => {}
        }
    }
    if c.maker.default.is_empty() || c.model.default.is_empty() || c.mount.is_empty() {
        return Err(format!(
            "the camera '{} {}' needs a <maker>, a <model> and a <mount>",
            c.maker.default, c.model.default
        ));
    }
    if c.crop_factor <= 0.0 {
        return Err(format!(
            "the camera '{}' needs a positive <cropfactor>, not {}",
            c.name(),
            c.crop_factor
        ));
    }
    Ok(c)
}

fn lens(node: Node, origin: Origin) -> std::result::Result<Lens, String> {
    let mut l = Lens {
        maker: Names::default(),
        model: Names::default(),
        mounts: Vec::new(),
        crop_factor: 0.0,
        aspect_ratio: 1.5,
        lens_type: LensType::Rectilinear,
        centre: (0.0, 0.0),
        focal_mm: (0.0, 0.0),
        aperture: (None, None),
        distortion: Vec::new(),
        real_focal: Vec::new(),
        field_of_view: Vec::new(),
        tca_calibrations: 0,
        vignetting_calibrations: 0,
        origin,
    };
    let (mut min_focal, mut max_focal) = (0.0, 0.0);
    for child in node.children().filter(Node::is_element) {
        match child.tag_name().name() {
            "maker" => add_name(&mut l.maker, child),
            "model" => add_name(&mut l.model, child),
            "mount" => l.mounts.push(text(child).to_owned()),
            "cropfactor" => l.crop_factor = element_number(child)?,
            "aspect-ratio" => {
                let t = text(child);
                l.aspect_ratio = match t.split_once(':') {
                    Some((a, b)) => match (number(a), number(b)) {
                        (Some(a), Some(b)) if b != 0.0 => a / b,
                        _ => return Err(format!("<aspect-ratio>{t}<: expected W:H or a number")),
                    },
                    None => element_number(child)?,
                };
            }
            "type" => {
                let t = text(child);
                l.lens_type = LensType::from_name(t)
                    .ok_or_else(|| format!("<type>{t}<: not a lensfun lens type"))?;
            }
            "center" => {
                l.centre = (
                    attribute(child, "x")?.unwrap_or(0.0),
                    attribute(child, "y")?.unwrap_or(0.0),
                )
            }
            "focal" => {
                if let Some(v) = attribute(child, "value")? {
                    (min_focal, max_focal) = (v, v);
                }
                min_focal = attribute(child, "min")?.unwrap_or(min_focal);
                max_focal = attribute(child, "max")?.unwrap_or(max_focal);
            }
            "aperture" => {
                if let Some(v) = attribute(child, "value")? {
                    l.aperture = (Some(v), Some(v));
                }
                if let Some(v) = attribute(child, "min")? {
                    l.aperture.0 = Some(v);
                }
                if let Some(v) = attribute(child, "max")? {
                    l.aperture.1 = Some(v);
                }
            }
            "calibration" => calibration(&mut l, child)?,
            _ => {}
        }
    }
    if l.model.default.is_empty() || l.mounts.is_empty() {
        return Err(format!(
            "the lens '{}' needs a <model> and a <mount>",
            l.model.default
        ));
    }
    if l.crop_factor <= 0.0 {
        return Err(format!(
            "the lens '{}' needs a positive <cropfactor>, not {}",
            l.model.default, l.crop_factor
        ));
    }
    if l.aspect_ratio < 1.0 {
        return Err(format!(
            "the lens '{}': <aspect-ratio> {} is below 1 (lensfun gives the long side first)",
            l.model.default, l.aspect_ratio
        ));
    }
    l.focal_mm = guess_focal(&l, min_focal, max_focal);
    if l.aperture.0.is_none() {
        l.aperture.0 = names::parse_lens_name(&l.model.default).and_then(|n| n.min_aperture);
    }
    if l.focal_mm.0 > l.focal_mm.1 {
        return Err(format!(
            "the lens '{}': focal lengths {} to {} mm",
            l.model.default, l.focal_mm.0, l.focal_mm.1
        ));
    }
    Ok(l)
}

/// The lens' focal lengths as lensfun's `GuessParameters` finds them where `<focal>` does
/// not give them: from its name, widened by the focal lengths of its calibrations.
fn guess_focal(l: &Lens, min_focal: f64, max_focal: f64) -> (f64, f64) {
    if min_focal > 0.0 && l.aperture.0.is_some() {
        let max = if max_focal > 0.0 {
            max_focal
        } else {
            min_focal
        };
        return (min_focal, max);
    }
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    let excluded = ["adapter", "reducer", "booster", "extender", "converter"];
    if !excluded.iter().any(|w| l.model.default.contains(w))
        && let Some(n) = names::parse_lens_name(&l.model.default)
    {
        if let Some(f) = n.min_focal {
            lo = f;
        }
        if let Some(f) = n.max_focal {
            hi = f;
        }
    }
    let calibrated = l
        .distortion
        .iter()
        .map(|d| d.focal_mm)
        .chain(l.real_focal.iter().map(|p| p.0))
        .chain(l.field_of_view.iter().map(|p| p.0));
    for f in calibrated {
        lo = lo.min(f);
        hi = hi.max(f);
    }
    let min = if min_focal > 0.0 {
        min_focal
    } else if lo != f64::MAX {
        lo
    } else {
        0.0
    };
    let max = if max_focal > 0.0 {
        max_focal
    } else if hi != f64::MIN {
        hi
    } else {
        min
    };
    (min, if max == 0.0 { min } else { max })
}

fn calibration(l: &mut Lens, node: Node) -> std::result::Result<(), String> {
    for c in node.children().filter(Node::is_element) {
        let focal = || {
            attribute(c, "focal")?.ok_or_else(|| format!("<{}> has no focal", c.tag_name().name()))
        };
        match c.tag_name().name() {
            "distortion" => {
                let term = |names: &[&str]| -> std::result::Result<f64, String> {
                    for n in names {
                        if let Some(v) = attribute(c, n)? {
                            return Ok(v);
                        }
                    }
                    Ok(0.0)
                };
                let model = match c.attribute("model").unwrap_or("") {
                    "none" => DistortionModel::None,
                    "poly3" => DistortionModel::Poly3 {
                        k1: term(&["k1", "a"])?,
                    },
                    "poly5" => DistortionModel::Poly5 {
                        k1: term(&["k1", "a"])?,
                        k2: term(&["k2", "b"])?,
                    },
                    "ptlens" => DistortionModel::PtLens {
                        a: term(&["a", "k1"])?,
                        b: term(&["b", "k2"])?,
                        c: term(&["c"])?,
                    },
                    "acm" => DistortionModel::Acm,
                    other => {
                        return Err(format!(
                            "<distortion model=\"{other}\">: not a lensfun distortion model \
                             (none, poly3, poly5, ptlens)"
                        ));
                    }
                };
                let d = Distortion {
                    focal_mm: focal()?,
                    model,
                };
                // lensfun replaces a calibration at the same focal length in place.
                match l.distortion.iter_mut().find(|o| o.focal_mm == d.focal_mm) {
                    Some(old) => *old = d,
                    None => l.distortion.push(d),
                }
            }
            "real-focal-length" => {
                let pair = (focal()?, attribute(c, "real-focal")?.unwrap_or(0.0));
                replace_at(&mut l.real_focal, pair);
            }
            "field_of_view" => {
                let pair = (focal()?, attribute(c, "fov")?.unwrap_or(0.0));
                replace_at(&mut l.field_of_view, pair);
            }
            "tca" => l.tca_calibrations += 1,
            "vignetting" => l.vignetting_calibrations += 1,
            _ => {}
        }
    }
    Ok(())
}

/// Adds `(focal, value)`, replacing a value at the same focal length.
fn replace_at(list: &mut Vec<(f64, f64)>, pair: (f64, f64)) {
    match list.iter_mut().find(|p| p.0 == pair.0) {
        Some(old) => *old = pair,
        None => list.push(pair),
    }
}
