//! Gyroflow lens profiles (JSON): `calib_dimension {w, h}`, `fisheye_params.camera_matrix`
//! (3x3) and `distortion_coeffs`, with `distortion_model` `opencv_fisheye` (the default when
//! absent) or `opencv_standard`; and the `compatible_settings` a profile lists (other sizes,
//! crops and digital lenses of the same calibration).
//!
//! Each setting is resolved as gyroflow resolves it (its `src/core/lens_profile.rs`,
//! `get_all_matching_profiles`, `resolve_interpolations` and `get_camera_matrix`, read at
//! commit `b5e8828f`):
//! - a compatible setting's `width` x `height` scales `calib_dimension` (rounded, then down to
//!   an even number) and, where it keeps the aspect ratio (the two ratios within 0.001), the
//!   camera matrix; its horizontal ratio is first divided by 4/3 (SuperView) or 14/9
//!   (HyperView) where the setting names that `digital_lens`, since the calibration is of the
//!   optical image. Its `crop`, `digital_lens`, `lens_model`, stretches and
//!   `distortion_coeffs` replace the profile's; other keys change no geometry.
//! - a SuperView or HyperView setting whose frame is 4:3 (8:7 for HyperView) is widened by
//!   4/3 (14/9) to the 16:9 frame the camera records;
//! - the principal point is the frame's centre `(w / 2, h / 2)` unless the profile says
//!   `"asymmetrical": true` (gyroflow ignores the matrix's `cx, cy` otherwise); `crop` divides
//!   the focal lengths;
//! - the digital lens ([`DigitalLens`]) re-maps the optical model's pixel
//!   in the recorded frame.
//!
//! As gyroflow's shaders do, `radial_distortion_limit` (at the top level or in
//! `fisheye_params`) bounds the undistorted radius `tan(phi)`, so no ray beyond `atan(limit)`
//! is imaged. `input_horizontal_stretch` / `input_vertical_stretch` (an anamorphic lens, or a
//! squeezed recording) change no pixel: gyroflow calibrates on the recorded frames, so the
//! camera matrix is in the recorded frame's pixels (the Laowa Nanomorph's `fx` is its `fy` over
//! 1.56, about its stretch of 1.5), and its shaders multiply the matrix by the stretch and divide the pixel
//! by it again; the stretch sizes the de-squeezed output, which `lut undistort`'s view sets.
//! A digital lens with a stretch is refused (no published profile has both, and gyroflow applies
//! the digital lens between the two).

use crate::Result;
use crate::models::{Capped, DigitalLens, LensModel, WithDigitalLens};
use serde_json::{Map, Value};

use super::{Calibration, image_size, intrinsics_of_matrix, opencv_fisheye, opencv_pinhole};

/// Parses JSON text; errors give the line and column.
pub fn parse(text: &str) -> Result<Value> {
    serde_json::from_str(text).map_err(|e| {
        fail!(
            "line {}, column {}: not valid JSON: {e}",
            e.line(),
            e.column()
        )
    })
}

/// Which of a profile's settings to read: the one of an image size, and with these words in
/// its identifier, note or camera setting (e.g. `hsboost`, `no-eis`). Neither: the profile's
/// own.
#[derive(Debug, Default, Clone, Copy)]
pub struct Wanted<'a> {
    /// The image size, pixels.
    pub size: Option<(u32, u32)>,
    /// Words the setting must hold.
    pub setting: Option<&'a str>,
}

/// One setting of a profile (the profile itself or one of its compatible settings), resolved
/// as gyroflow resolves it.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The profile's `name`.
    pub name: String,
    /// `camera_brand`.
    pub brand: String,
    /// `camera_model`.
    pub camera: String,
    /// `lens_model` (gyroflow renames a SuperView setting's lens "Superview", a HyperView's
    /// "Hyperview").
    pub lens: String,
    /// `camera_setting` and `note`.
    pub setting: String,
    /// `identifier` (e.g. `gopro-hero10black-super-2704x1520@29970-hsboost`).
    pub identifier: String,
    /// Which compatible setting, `None` for the profile's own.
    pub index: Option<usize>,
    /// The recorded frame, pixels.
    pub size: (u32, u32),
    /// Frames per second, where the profile says.
    pub fps: Option<f64>,
    /// The camera matrix as resolved (principal point and crop not yet applied), row-major.
    matrix: Vec<f64>,
    coeffs: Vec<f64>,
    model_name: String,
    stretch: (f64, f64),
    limit: Option<f64>,
    crop: Option<f64>,
    digital: Option<String>,
    digital_params: Vec<f64>,
    asymmetrical: bool,
}

impl Setting {
    /// Where it comes from, for messages: `'NAME'`, or `'NAME' setting IDENTIFIER`.
    pub fn label(&self) -> String {
        let mut s = format!("'{}'", self.name);
        if self.index.is_some() {
            let id = if self.identifier.is_empty() {
                format!("{}x{}", self.size.0, self.size.1)
            } else {
                self.identifier.clone()
            };
            s.push_str(&format!(" setting {id}"));
        }
        s
    }

    /// What changes where rays land: two settings the same here are the same lens.
    pub fn geometry(&self) -> String {
        format!(
            "{:?} {:?} {:?} {} {:?} {:?} {:?} {:?} {:?} {}",
            self.size,
            self.matrix,
            self.coeffs,
            self.model_name,
            self.stretch,
            self.limit,
            self.crop,
            self.digital,
            self.digital_params,
            self.asymmetrical
        )
    }

    /// One line for a list of candidates: camera, lens, size and what sets it apart.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} {} | {} | {}x{}",
            self.brand, self.camera, self.lens, self.size.0, self.size.1
        );
        if let Some(d) = &self.digital {
            s.push_str(&format!(", digital lens {d}"));
        }
        if let Some(c) = self.crop {
            s.push_str(&format!(", crop {c}"));
        }
        if !self.setting.trim().is_empty() {
            s.push_str(&format!(", {}", self.setting.trim()));
        }
        s.push_str(&format!(" ({})", self.label()));
        s
    }

    /// Whether every word of `words` is in its identifier, setting, note or lens (case and
    /// punctuation aside).
    pub fn has_words(&self, words: &str) -> bool {
        let hay = format!(
            "{} {} {} {}",
            self.identifier, self.setting, self.lens, self.name
        )
        .to_lowercase();
        words
            .to_lowercase()
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|w| !w.is_empty())
            .all(|w| hay.contains(w))
    }
}

/// A profile's settings: its own first, then its compatible settings in order.
pub fn settings(json: &Value) -> Result<Vec<Setting>> {
    let own = own_setting(json)?;
    let mut all = vec![own.clone()];
    if let Some(list) = json.get("compatible_settings").filter(|v| !is_empty(v)) {
        let list = list
            .as_array()
            .ok_or_else(|| fail!("compatible_settings: expected a list"))?;
        for (i, entry) in list.iter().enumerate() {
            let entry = entry
                .as_object()
                .ok_or_else(|| fail!("compatible_settings[{i}]: expected an object"))?;
            all.push(
                compatible(&own, entry, i).map_err(|e| fail!("compatible_settings[{i}]: {e}"))?,
            );
        }
    }
    for s in &mut all {
        adjust_for_digital_lens(s);
    }
    Ok(all)
}

/// Reads the setting `wanted` picks: the profile's own without a size or words, else the one
/// lens among the settings of that size and with those words. None or several: an error that
/// lists them.
pub fn read(json: &Value, wanted: Wanted) -> Result<Calibration> {
    let all = settings(json)?;
    let chosen = pick(&all, wanted)?;
    calibration(chosen)
}

/// The setting `wanted` picks among `all` (a profile's, or a database's).
pub fn pick<'a>(all: &'a [Setting], wanted: Wanted) -> Result<&'a Setting> {
    let own = &all[0];
    if wanted.size.is_none() && wanted.setting.is_none() {
        return Ok(own);
    }
    // A profile without compatible settings is read at its own size, so that the caller
    // names the mismatch.
    if all.len() == 1 && wanted.setting.is_none() {
        return Ok(own);
    }
    let matching: Vec<&Setting> = all
        .iter()
        .filter(|s| wanted.size.is_none_or(|size| s.size == size))
        .filter(|s| wanted.setting.is_none_or(|w| s.has_words(w)))
        .collect();
    let mut lenses: Vec<&Setting> = Vec::new();
    for s in &matching {
        if !lenses.iter().any(|l| l.geometry() == s.geometry()) {
            lenses.push(s);
        }
    }
    let what = describe_wanted(wanted);
    match lenses.as_slice() {
        [one] => Ok(one),
        [] => {
            let mut sizes: Vec<(u32, u32)> = all.iter().map(|s| s.size).collect();
            sizes.sort_unstable();
            sizes.dedup();
            let sizes: Vec<String> = sizes.iter().map(|(w, h)| format!("{w}x{h}")).collect();
            bail!(
                "no setting of the profile is {what}; its sizes are {}",
                sizes.join(", ")
            )
        }
        many => bail!(
            "{} settings of the profile are {what} and differ in where rays land: add --setting \
             with a word of the one you mean (from its identifier or setting):\n  {}",
            many.len(),
            many.iter()
                .map(|s| s.summary())
                .collect::<Vec<_>>()
                .join("\n  ")
        ),
    }
}

/// "of size 2704x1520 with 'hsboost'", for messages.
pub fn describe_wanted(wanted: Wanted) -> String {
    let mut parts = Vec::new();
    if let Some((w, h)) = wanted.size {
        parts.push(format!("of size {w}x{h}"));
    }
    if let Some(s) = wanted.setting {
        parts.push(format!("with '{s}'"));
    }
    parts.join(" ")
}

/// The lens model of a resolved setting.
pub fn calibration(s: &Setting) -> Result<Calibration> {
    let (sx, sy) = s.stretch;
    let (w, h) = s.size;
    let mut intrinsics = intrinsics_of_matrix(&s.matrix, "fisheye_params.camera_matrix")?;
    if !s.asymmetrical {
        intrinsics.cx = f64::from(w) / 2.0;
        intrinsics.cy = f64::from(h) / 2.0;
    }
    if let Some(crop) = s.crop {
        intrinsics.fx /= crop;
        intrinsics.fy /= crop;
        intrinsics.skew /= crop;
    }
    let key = "fisheye_params.distortion_coeffs";
    let d = &s.coeffs;
    let model = match s.model_name.as_str() {
        "opencv_fisheye" => opencv_fisheye(intrinsics, d, key)?,
        "opencv_standard" => {
            // Gyroflow pads the vector with zeros; OpenCV's lengths are 4, 5, 8, 12.
            let len = [4, 5, 8, 12]
                .into_iter()
                .find(|&n| n >= d.len() || d[n..].iter().all(|v| *v == 0.0))
                .unwrap_or(d.len());
            opencv_pinhole(intrinsics, &d[..len.min(d.len())], key)?
        }
        other => bail!(
            "distortion_model '{other}' is not supported (opencv_fisheye and opencv_standard are)"
        ),
    };
    let mut description = format!("gyroflow profile {}, {}", s.label(), s.model_name);
    if (sx, sy) != (1.0, 1.0) {
        description.push_str(&format!(
            ", input stretch {sx} x {sy} (its matrix is the recorded frame's: no pixel moves)"
        ));
    }
    if let Some(c) = s.crop {
        description.push_str(&format!(", crop {c}"));
    }
    let mut model = match s.limit {
        Some(l) => {
            description.push_str(&format!(
                ", radial distortion limit {l} (phi up to {:.2} deg)",
                l.atan().to_degrees()
            ));
            Box::new(Capped::new(model, l.atan())?) as Box<dyn LensModel>
        }
        None => model,
    };
    if let Some(name) = &s.digital {
        if (sx, sy) != (1.0, 1.0) {
            bail!(
                "digital_lens = \"{name}\" with input stretch {sx} x {sy}: lut does not apply a \
                 digital lens to a stretched profile"
            );
        }
        let lens = DigitalLens::from_gyroflow(name, &s.digital_params)
            .map_err(|e| fail!("digital_lens: {e}"))?;
        description.push_str(&format!(", digital lens {name}"));
        model = Box::new(WithDigitalLens::new(
            model,
            lens,
            (f64::from(w), f64::from(h)),
        )?);
    }
    Ok(Calibration {
        model,
        image_size: Some(s.size),
        description,
    })
}

/// A JSON value as a finite number; `key` names it in errors.
fn number(v: &Value, key: &str) -> Result<f64> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| fail!("{key}: '{v}' is not a number"))
}

/// A stretch: gyroflow writes 0 (or nothing) for none.
fn stretch(v: Option<&Value>, key: &str) -> Result<Option<f64>> {
    match v {
        None | Some(Value::Null) => Ok(None),
        Some(v) => match number(v, key)? {
            s if s.abs() <= 0.001 => Ok(Some(1.0)),
            s if s > 0.0 => Ok(Some(s)),
            s => bail!("{key} = {s}: a stretch must be positive"),
        },
    }
}

fn string(json: &Value, key: &str) -> String {
    json.get(key)
        .and_then(Value::as_str)
        .unwrap_or_default()
        .to_string()
}

fn crop(v: Option<&Value>, key: &str) -> Result<Option<f64>> {
    match v.filter(|v| !v.is_null()) {
        None => Ok(None),
        Some(v) => match number(v, key)? {
            c if c > 0.0 => Ok(Some(c)),
            c => bail!("{key} = {c}: a crop must be positive"),
        },
    }
}

fn digital_name(v: Option<&Value>, key: &str) -> Result<Option<String>> {
    match v.filter(|v| !is_empty(v)) {
        None => Ok(None),
        Some(Value::String(s)) => Ok(Some(s.clone())),
        Some(other) => bail!("{key}: '{other}' is not a name"),
    }
}

/// The profile's own setting.
fn own_setting(json: &Value) -> Result<Setting> {
    let dim = json
        .get("calib_dimension")
        .ok_or_else(|| fail!("no calib_dimension: is this a gyroflow lens profile?"))?;
    let size = image_size(
        number(&dim["w"], "calib_dimension.w")?,
        number(&dim["h"], "calib_dimension.h")?,
        "calib_dimension",
    )?;
    let stretch = (
        stretch(
            json.get("input_horizontal_stretch"),
            "input_horizontal_stretch",
        )?
        .unwrap_or(1.0),
        stretch(json.get("input_vertical_stretch"), "input_vertical_stretch")?.unwrap_or(1.0),
    );
    let params = json
        .get("fisheye_params")
        .ok_or_else(|| fail!("no fisheye_params"))?;
    let mut limit = None;
    for (v, key) in [
        (
            json.get("radial_distortion_limit"),
            "radial_distortion_limit",
        ),
        (
            params.get("radial_distortion_limit"),
            "fisheye_params.radial_distortion_limit",
        ),
    ] {
        if let Some(v) = v.filter(|v| !is_empty(v)) {
            match number(v, key)? {
                l if l > 0.0 => limit = Some(limit.map_or(l, |m: f64| m.min(l))),
                l => bail!("{key} = {l}: the limit of tan(phi) must be positive"),
            }
        }
    }
    let rows = params
        .get("camera_matrix")
        .and_then(Value::as_array)
        .ok_or_else(|| fail!("fisheye_params.camera_matrix: expected a 3x3 list"))?;
    let mut matrix = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| fail!("fisheye_params.camera_matrix: row {r} is not a list"))?;
        for v in row {
            matrix.push(number(v, "fisheye_params.camera_matrix")?);
        }
    }
    intrinsics_of_matrix(&matrix, "fisheye_params.camera_matrix")?;
    let coeffs = params
        .get("distortion_coeffs")
        .and_then(Value::as_array)
        .ok_or_else(|| fail!("fisheye_params.distortion_coeffs: expected a list"))?
        .iter()
        .map(|v| number(v, "fisheye_params.distortion_coeffs"))
        .collect::<Result<Vec<f64>>>()?;
    let model_name = match json.get("distortion_model") {
        None | Some(Value::Null) => "opencv_fisheye".to_string(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => bail!("distortion_model: '{other}' is not a name"),
    };
    let digital_params = match json.get("digital_lens_params").filter(|v| !v.is_null()) {
        None => Vec::new(),
        Some(v) => v
            .as_array()
            .ok_or_else(|| fail!("digital_lens_params: expected a list"))?
            .iter()
            .map(|v| number(v, "digital_lens_params"))
            .collect::<Result<Vec<f64>>>()?,
    };
    let asymmetrical = match json.get("asymmetrical") {
        None | Some(Value::Null) => false,
        Some(Value::Bool(b)) => *b,
        Some(other) => bail!("asymmetrical: '{other}' is not true or false"),
    };
    let setting = [string(json, "camera_setting"), string(json, "note")]
        .into_iter()
        .filter(|s| !s.trim().is_empty())
        .collect::<Vec<_>>()
        .join(", ");
    Ok(Setting {
        name: string(json, "name"),
        brand: string(json, "camera_brand"),
        camera: string(json, "camera_model"),
        lens: string(json, "lens_model"),
        setting,
        identifier: string(json, "identifier"),
        index: None,
        size,
        fps: json.get("fps").and_then(Value::as_f64),
        matrix,
        coeffs,
        model_name,
        stretch,
        limit,
        crop: crop(json.get("crop"), "crop")?,
        digital: digital_name(json.get("digital_lens"), "digital_lens")?,
        digital_params,
        asymmetrical,
    })
}

/// gyroflow's horizontal factor between the optical image and a digital lens' frame.
fn digital_factor(name: Option<&str>) -> f64 {
    match name {
        Some("gopro_superview" | "gopro6_superview") => 1.333_333_333_33,
        Some("gopro_hyperview") => 1.555_555_555_55,
        _ => 1.0,
    }
}

/// Compatible setting `i` of the profile whose own setting is `own`.
fn compatible(own: &Setting, entry: &Map<String, Value>, i: usize) -> Result<Setting> {
    let mut s = own.clone();
    s.index = Some(i);
    let get = |key: &str| entry.get(key);
    if let (Some(w), Some(h)) = (get("width"), get("height")) {
        let (w, h) = (number(w, "width")?, number(h, "height")?);
        if w > 0.0 && h > 0.0 {
            let digital = get("digital_lens").and_then(Value::as_str);
            let ratio_w = w / f64::from(own.size.0) / digital_factor(digital);
            let ratio_h = h / f64::from(own.size.1);
            // Rounded, then down to an even number, as gyroflow's `scale(.., pad = true)`.
            let scale = |v: u32, ratio: f64| {
                let v = (f64::from(v) * ratio).round() as u32;
                if v % 2 == 1 { v - 1 } else { v }
            };
            s.size = (scale(own.size.0, ratio_w), scale(own.size.1, ratio_h));
            if s.size.0 == 0 || s.size.1 == 0 {
                bail!("width, height = {w}, {h}: the setting's frame would be empty");
            }
            // The same ratio both ways is a sub- or super-sampled frame: the camera matrix
            // scales with it. Otherwise the sensor is cropped and it does not.
            if (ratio_w - ratio_h).abs() < 0.001 {
                s.matrix[0] *= ratio_w;
                s.matrix[2] *= ratio_w;
                s.matrix[4] *= ratio_h;
                s.matrix[5] *= ratio_h;
            }
        }
    }
    if let Some(fps) = get("fps").and_then(Value::as_f64) {
        s.fps = Some(fps);
    }
    if entry.contains_key("crop") {
        s.crop = crop(get("crop"), "crop")?;
    }
    if entry.contains_key("digital_lens") {
        s.digital = digital_name(get("digital_lens"), "digital_lens")?;
    }
    if let Some(v) = stretch(get("input_horizontal_stretch"), "input_horizontal_stretch")? {
        s.stretch.0 = v;
    }
    if let Some(v) = stretch(get("input_vertical_stretch"), "input_vertical_stretch")? {
        s.stretch.1 = v;
    }
    if let Some(v) = get("lens_model").and_then(Value::as_str) {
        s.lens = v.to_string();
    }
    if let Some(row) = get("distortion_coeffs") {
        let row = row
            .as_array()
            .ok_or_else(|| fail!("distortion_coeffs: expected a list"))?;
        for (j, v) in row.iter().enumerate() {
            let v = number(v, "distortion_coeffs")?;
            match s.coeffs.get_mut(j) {
                Some(c) => *c = v,
                None => bail!(
                    "distortion_coeffs[{j}]: the profile has {} coefficients",
                    s.coeffs.len()
                ),
            }
        }
    }
    if let Some(id) = get("identifier").and_then(Value::as_str) {
        s.identifier = id.to_string();
    }
    Ok(s)
}

/// gyroflow's `adjust_lens_profile`: a SuperView (HyperView) setting on a 4:3 (8:7) frame is
/// widened to the frame the camera records, and its lens named after the mode.
fn adjust_for_digital_lens(s: &mut Setting) {
    let (w, h) = (f64::from(s.size.0), f64::from(s.size.1));
    let aspect = (w / h * 100.0) as u32;
    match s.digital.as_deref() {
        Some("gopro_superview" | "gopro6_superview") => {
            if aspect == 133 {
                s.size.0 = (w * 1.333_333_333_333_3).round() as u32;
            }
            s.lens = "Superview".into();
        }
        Some("gopro_hyperview") => {
            if aspect == 114 {
                s.size.0 = (w * 1.555_555_555_55).round() as u32;
            }
            s.lens = "Hyperview".into();
        }
        _ => {}
    }
}

/// Whether a JSON field says nothing (null, false, 0, an empty string or list).
fn is_empty(v: &Value) -> bool {
    match v {
        Value::Null => true,
        Value::Bool(b) => !b,
        Value::Number(n) => n.as_f64() == Some(0.0),
        Value::String(s) => s.is_empty(),
        Value::Array(a) => a.is_empty(),
        Value::Object(o) => o.is_empty(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Ray;
    use nalgebra::Point2;
    use std::path::PathBuf;

    fn profiles() -> Vec<(String, Value)> {
        let dir =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/calibrations/gyroflow");
        let mut all: Vec<(String, Value)> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .map(|p| {
                let text = std::fs::read_to_string(&p).unwrap();
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    parse(&text).unwrap(),
                )
            })
            .collect();
        all.sort_by(|a, b| a.0.cmp(&b.0));
        all
    }

    /// gyroflow's recorded-to-wide map S of each mode (gyroflow's `superview(uv)`,
    /// `hyperview(uv)` and the HERO6's own, from its distortion_models/), written out here
    /// apart from lut-core's, with the horizontal factor a.
    fn gyroflow_s(mode: &str, x: f64, y: f64) -> ((f64, f64), f64) {
        let (x2, y2) = (x * x, y * y);
        match mode {
            "gopro_superview" => (
                (
                    x * (1.2100393 + x2 * (-1.2758402 + x2 * 1.7751845)),
                    y * (0.9364505
                        + (0.4465308 - 0.7683315 * y2) * y2
                        + (-0.3574087 + 1.1584653 * y2 + 0.3529348 * x2) * x2),
                ),
                1.333333333,
            ),
            "gopro6_superview" => {
                let mut u = x * (1.0 - 0.48 * x.abs());
                u *= 0.943396 * (1.0 + 0.157895 * u.abs());
                ((u, y * 0.943396 * (1.0 + 0.06 * (y * 2.0).abs())), 1.0)
            }
            "gopro_hyperview" => (
                (
                    x * (1.5805143
                        + x2 * (-8.1668825
                            + x2 * (74.5198746
                                + x2 * (-451.5002441
                                    + x2 * (1551.2922363
                                        + x2 * (-2735.5422363 + x2 * 1923.1572266)))))
                        + y2 * -0.1086027),
                    y * (1.0238225 + y2 * -0.1025671 + x2 * (-0.2639930 + x2 * 0.2979266)),
                ),
                1.555555555,
            ),
            other => panic!("no digital lens {other} in the published profiles"),
        }
    }

    /// gyroflow's resolution of setting `entry` (None: the profile's own) of `json`, written
    /// out from its lens_profile.rs: the frame W x H, fx, fy, the digital lens.
    fn gyroflow_setting(
        json: &Value,
        entry: Option<&Value>,
    ) -> ((f64, f64), (f64, f64), Option<String>) {
        let w0 = json["calib_dimension"]["w"].as_f64().unwrap();
        let h0 = json["calib_dimension"]["h"].as_f64().unwrap();
        let k = &json["fisheye_params"]["camera_matrix"];
        let (mut fx, mut fy) = (k[0][0].as_f64().unwrap(), k[1][1].as_f64().unwrap());
        let mut digital = json["digital_lens"].as_str().map(String::from);
        let mut crop = json["crop"].as_f64();
        let (mut w, mut h) = (w0, h0);
        if let Some(e) = entry {
            let mut rw = e["width"].as_f64().unwrap() / w0;
            let rh = e["height"].as_f64().unwrap() / h0;
            match e["digital_lens"].as_str() {
                Some("gopro_superview" | "gopro6_superview") => rw /= 1.33333333333,
                Some("gopro_hyperview") => rw /= 1.55555555555,
                _ => {}
            }
            let even = |v: f64| {
                let v = v.round();
                if v % 2.0 == 1.0 { v - 1.0 } else { v }
            };
            (w, h) = (even(w0 * rw), even(h0 * rh));
            if (rw - rh).abs() < 0.001 {
                (fx, fy) = (fx * rw, fy * rh);
            }
            if let Some(o) = e.as_object() {
                if o.contains_key("digital_lens") {
                    digital = e["digital_lens"].as_str().map(String::from);
                }
                if o.contains_key("crop") {
                    crop = e["crop"].as_f64();
                }
            }
        }
        let aspect = (w / h * 100.0) as i64;
        match digital.as_deref() {
            Some("gopro_superview" | "gopro6_superview") if aspect == 133 => {
                w = (w * 1.3333333333333).round()
            }
            Some("gopro_hyperview") if aspect == 114 => w = (w * 1.55555555555).round(),
            _ => {}
        }
        if let Some(c) = crop {
            (fx, fy) = (fx / c, fy / c);
        }
        ((w, h), (fx, fy), digital)
    }

    /// Every setting of the published GoPro profiles that uses a digital lens (468 in 22
    /// files) converts, and every sample ray lands where gyroflow's own chain puts it: the
    /// profile's camera matrix resolved for the setting and centred on the frame, OpenCV's
    /// fisheye model, then the recorded pixel r whose S(r) is the optical pixel (checked in
    /// S's direct form, so that no inverse is needed here).
    #[test]
    fn every_digital_lens_setting_of_the_published_gopro_profiles_is_gyroflows() {
        let (mut settings_checked, mut rays_checked) = (0, 0);
        let mut modes = std::collections::BTreeSet::new();
        for (file, json) in profiles() {
            assert!(json["asymmetrical"].as_bool() != Some(true), "{file}");
            let all = settings(&json).unwrap_or_else(|e| panic!("{file}: {e:#}"));
            let entries: Vec<Option<&Value>> = std::iter::once(None)
                .chain(
                    json["compatible_settings"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .map(Some),
                )
                .collect();
            assert_eq!(all.len(), entries.len(), "{file}");
            let d: Vec<f64> = json["fisheye_params"]["distortion_coeffs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            for (setting, entry) in all.iter().zip(entries) {
                let ((w, h), (fx, fy), digital) = gyroflow_setting(&json, entry);
                assert_eq!(
                    setting.size,
                    (w as u32, h as u32),
                    "{file} {}",
                    setting.label()
                );
                let Some(mode) = digital else {
                    assert_eq!(setting.digital, None);
                    continue;
                };
                let cal = calibration(setting).unwrap_or_else(|e| panic!("{file}: {e:#}"));
                assert_eq!(cal.image_size, Some((w as u32, h as u32)));
                assert!(cal.description.contains(&format!("digital lens {mode}")));
                modes.insert(mode.clone());
                let mut imaged = 0;
                for phi_deg in (0..=80).step_by(5) {
                    for theta_deg in (0..360).step_by(15) {
                        let (phi, theta) = (
                            f64::from(phi_deg).to_radians(),
                            f64::from(theta_deg).to_radians(),
                        );
                        let t2 = phi * phi;
                        let theta_d =
                            phi * (1.0 + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3]))));
                        let optical = Point2::new(
                            fx * theta_d * theta.cos() + w / 2.0,
                            -fy * theta_d * theta.sin() + h / 2.0,
                        );
                        // Not imaged: far outside the frame (the grid below checks that the
                        // whole frame is).
                        let Some(r) = cal
                            .model
                            .project(Ray::from_degrees(f64::from(phi_deg), f64::from(theta_deg)))
                        else {
                            continue;
                        };
                        let ((sx, sy), a) = gyroflow_s(&mode, r.x / w - 0.5, r.y / h - 0.5);
                        let expected = ((optical.x / w - 0.5) * a, optical.y / h - 0.5);
                        let miss = (sx - expected.0).abs().max((sy - expected.1).abs()) * w.max(h);
                        assert!(
                            miss < 1e-6,
                            "{file} {}: ray {phi_deg}, {theta_deg} at {r}, {miss} px off",
                            setting.label()
                        );
                        if (0.0..w).contains(&r.x) && (0.0..h).contains(&r.y) {
                            imaged += 1;
                        }
                        rays_checked += 1;
                    }
                }
                assert!(
                    imaged > 100,
                    "{file} {}: {imaged} rays in the frame",
                    setting.label()
                );
                // The other way: every pixel of a grid over the frame, corners included, is
                // the image of the ray gyroflow's chain gives it (S, then OpenCV's fisheye
                // model inverted here by Newton's method).
                for i in 0..=16 {
                    for j in 0..=16 {
                        let r = Point2::new(w * f64::from(i) / 16.0, h * f64::from(j) / 16.0);
                        let ((sx, sy), a) = gyroflow_s(&mode, r.x / w - 0.5, r.y / h - 0.5);
                        let (xn, yn) = (
                            ((sx / a + 0.5) * w - w / 2.0) / fx,
                            ((sy + 0.5) * h - h / 2.0) / fy,
                        );
                        let theta_d = xn.hypot(yn);
                        let mut t = theta_d;
                        for _ in 0..100 {
                            let t2 = t * t;
                            let f = t * (1.0 + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3]))))
                                - theta_d;
                            let df = 1.0
                                + t2 * (3.0 * d[0]
                                    + t2 * (5.0 * d[1] + t2 * (7.0 * d[2] + t2 * 9.0 * d[3])));
                            t -= f / df;
                        }
                        let azimuth = (-yn).atan2(xn).to_degrees().rem_euclid(360.0);
                        let ray = Ray::from_degrees(t.to_degrees(), azimuth);
                        let back = cal.model.project(ray).unwrap_or_else(|| {
                            panic!(
                                "{file} {}: pixel {r} (ray {ray:?}) not imaged",
                                setting.label()
                            )
                        });
                        assert!(
                            (back - r).norm() < 1e-6,
                            "{file} {}: pixel {r} comes back at {back}",
                            setting.label()
                        );
                    }
                }
                settings_checked += 1;
            }
        }
        assert_eq!(settings_checked, 468);
        assert_eq!(
            modes.into_iter().collect::<Vec<_>>(),
            ["gopro6_superview", "gopro_hyperview", "gopro_superview"]
        );
        // 364 rays each, less those far outside the frame.
        assert!(rays_checked > 150_000, "{rays_checked}");
    }
}
