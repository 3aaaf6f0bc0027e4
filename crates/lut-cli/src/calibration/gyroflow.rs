//! Gyroflow lens profiles (JSON): `calib_dimension {w, h}`, `fisheye_params.camera_matrix`
//! (3x3) and `distortion_coeffs`, with `distortion_model` `opencv_fisheye` (the default when
//! absent) or `opencv_standard`. A digital lens (`digital_lens`), a `radial_distortion_limit`
//! and an anamorphic stretch are refused by name: lut does not apply them.

use anyhow::{Result, anyhow, bail};
use serde_json::Value;

use super::{Calibration, image_size, intrinsics_of_matrix, opencv_fisheye, opencv_pinhole};

/// Parses JSON text; errors give the line and column.
pub fn parse(text: &str) -> Result<Value> {
    serde_json::from_str(text).map_err(|e| {
        anyhow!(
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
            .ok_or_else(|| anyhow!("{key}: '{v}' is not a number"))
    };
    let dim = json
        .get("calib_dimension")
        .ok_or_else(|| anyhow!("no calib_dimension: is this a gyroflow lens profile?"))?;
    let size = image_size(
        number(&dim["w"], "calib_dimension.w")?,
        number(&dim["h"], "calib_dimension.h")?,
        "calib_dimension",
    )?;
    for key in ["input_horizontal_stretch", "input_vertical_stretch"] {
        if let Some(v) = json.get(key)
            && !v.is_null()
            && number(v, key)? != 1.0
        {
            bail!("{key} = {v}: profiles of stretched (anamorphic) input are not supported");
        }
    }
    // Fields that change where rays land and that lut does not apply: refused by name, never
    // ignored.
    if let Some(lens) = json.get("digital_lens").filter(|v| !is_empty(v)) {
        bail!(
            "digital_lens = {lens}: the profile adds a digital lens (e.g. GoPro SuperView's \
             non-linear horizontal stretch) after the optical one, which lut does not apply; \
             use a profile of the unstretched mode"
        );
    }
    if let Some(limit) = json.get("radial_distortion_limit").filter(|v| !is_empty(v)) {
        bail!(
            "radial_distortion_limit = {limit}: the profile limits the distortion model's \
             radius, which lut does not apply (the samples would go past it)"
        );
    }
    let params = json
        .get("fisheye_params")
        .ok_or_else(|| anyhow!("no fisheye_params"))?;
    let matrix = params
        .get("camera_matrix")
        .and_then(Value::as_array)
        .ok_or_else(|| anyhow!("fisheye_params.camera_matrix: expected a 3x3 list"))?;
    let mut k = Vec::new();
    for (r, row) in matrix.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| anyhow!("fisheye_params.camera_matrix: row {r} is not a list"))?;
        for v in row {
            k.push(number(v, "fisheye_params.camera_matrix")?);
        }
    }
    let intrinsics = intrinsics_of_matrix(&k, "fisheye_params.camera_matrix")?;
    let d = params
        .get("distortion_coeffs")
        .and_then(Value::as_array)
        .ok_or_else(|| anyhow!("fisheye_params.distortion_coeffs: expected a list"))?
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
    Ok(Calibration {
        model,
        image_size: Some(size),
        description: format!("gyroflow profile{name}, {model_name}"),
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
