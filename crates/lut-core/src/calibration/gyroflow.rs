//! Gyroflow lens profiles (JSON): `calib_dimension {w, h}`, `fisheye_params.camera_matrix`
//! (3x3) and `distortion_coeffs`, with `distortion_model` `opencv_fisheye` (the default when
//! absent) or `opencv_standard`. As gyroflow's own shaders do, `radial_distortion_limit` (at the
//! top level or in `fisheye_params`) bounds the undistorted radius `tan(phi)`, so no ray beyond
//! `atan(limit)` is imaged, and `input_horizontal_stretch` / `input_vertical_stretch` (an
//! anamorphic lens, or a squeezed recording) divide the model's pixel: the camera matrix works
//! in the stretched frame, the profile's `calib_dimension` is the recorded one. A digital lens
//! (`digital_lens`, GoPro SuperView) is refused by name: lut does not apply it.

use crate::Result;
use serde_json::Value;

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

pub fn read(json: &Value) -> Result<Calibration> {
    let number = |v: &Value, key: &str| -> Result<f64> {
        v.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| fail!("{key}: '{v}' is not a number"))
    };
    let dim = json
        .get("calib_dimension")
        .ok_or_else(|| fail!("no calib_dimension: is this a gyroflow lens profile?"))?;
    let size = image_size(
        number(&dim["w"], "calib_dimension.w")?,
        number(&dim["h"], "calib_dimension.h")?,
        "calib_dimension",
    )?;
    // gyroflow writes 0 (or nothing) for no stretch.
    let stretch = |key: &str| -> Result<f64> {
        match json.get(key) {
            None | Some(Value::Null) => Ok(1.0),
            Some(v) => match number(v, key)? {
                s if s.abs() <= 0.001 => Ok(1.0),
                s if s > 0.0 => Ok(s),
                s => bail!("{key} = {s}: a stretch must be positive"),
            },
        }
    };
    let (sx, sy) = (
        stretch("input_horizontal_stretch")?,
        stretch("input_vertical_stretch")?,
    );
    // Fields that change where rays land and that lut does not apply: refused by name, never
    // ignored.
    if let Some(lens) = json.get("digital_lens").filter(|v| !is_empty(v)) {
        bail!(
            "digital_lens = {lens}: the profile adds a digital lens (e.g. GoPro SuperView's \
             non-linear horizontal stretch) after the optical one, which lut does not apply; \
             use a profile of the unstretched mode"
        );
    }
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
    let matrix = params
        .get("camera_matrix")
        .and_then(Value::as_array)
        .ok_or_else(|| fail!("fisheye_params.camera_matrix: expected a 3x3 list"))?;
    let mut k = Vec::new();
    for (r, row) in matrix.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| fail!("fisheye_params.camera_matrix: row {r} is not a list"))?;
        for v in row {
            k.push(number(v, "fisheye_params.camera_matrix")?);
        }
    }
    let intrinsics = intrinsics_of_matrix(&k, "fisheye_params.camera_matrix")?;
    // u / sx = (fx / sx) x + (skew / sx) y + cx / sx, and v / sy likewise.
    let intrinsics = crate::models::Intrinsics {
        fx: intrinsics.fx / sx,
        skew: intrinsics.skew / sx,
        cx: intrinsics.cx / sx,
        fy: intrinsics.fy / sy,
        cy: intrinsics.cy / sy,
    };
    let d = params
        .get("distortion_coeffs")
        .and_then(Value::as_array)
        .ok_or_else(|| fail!("fisheye_params.distortion_coeffs: expected a list"))?
        .iter()
        .map(|v| number(v, "fisheye_params.distortion_coeffs"))
        .collect::<Result<Vec<f64>>>()?;
    let model_name = match json.get("distortion_model") {
        None | Some(Value::Null) => "opencv_fisheye",
        Some(Value::String(s)) => s.as_str(),
        Some(other) => bail!("distortion_model: '{other}' is not a name"),
    };
    let key = "fisheye_params.distortion_coeffs";
    let model = match model_name {
        "opencv_fisheye" => opencv_fisheye(intrinsics, &d, key)?,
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
    let name = json
        .get("name")
        .and_then(Value::as_str)
        .map_or(String::new(), |n| format!(" '{n}'"));
    let mut description = format!("gyroflow profile{name}, {model_name}");
    if (sx, sy) != (1.0, 1.0) {
        description.push_str(&format!(", input stretch {sx} x {sy}"));
    }
    let model = match limit {
        Some(l) => {
            description.push_str(&format!(
                ", radial distortion limit {l} (phi up to {:.2} deg)",
                l.atan().to_degrees()
            ));
            Box::new(crate::models::Capped::new(model, l.atan())?)
        }
        None => model,
    };
    Ok(Calibration {
        model,
        image_size: Some(size),
        description,
    })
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
