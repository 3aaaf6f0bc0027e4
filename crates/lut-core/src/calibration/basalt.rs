//! Basalt's calibration JSON (`calib.json`): `value0.intrinsics[i]` with a `camera_type` and its
//! `intrinsics` by name, `value0.resolution[i]` as `[width, height]`. Camera types: `ds`
//! (double sphere), `eucm`, `ucm` (the unified model in Basalt's alpha form: EUCM with beta = 1),
//! `kb4` (Kannala-Brandt), `pinhole`, `pinhole-radtan8` (OpenCV's rational model with tangential
//! terms, bounded by `rpmax`).

use crate::Result;
use crate::models::{
    Capped, DoubleSphere, ExtendedUnified, Intrinsics, KannalaBrandt, LensModel, OpenCvPinhole,
};
use serde_json::Value;

use super::{Calibration, image_size};

/// Whether the JSON is Basalt's: it has a `value0` (cereal's name for the one object saved),
/// whatever else it lacks, so that a damaged one is told what it is missing.
pub fn is_basalt(json: &Value) -> bool {
    json.get("value0").is_some()
}

pub fn read(json: &Value, camera: Option<&str>) -> Result<Calibration> {
    let name = camera.unwrap_or("cam0");
    let index: usize = name
        .strip_prefix("cam")
        .and_then(|n| n.parse().ok())
        .ok_or_else(|| fail!("--camera {name}: expected cam0, cam1, ..."))?;
    let value = &json["value0"];
    let cameras = match &value["intrinsics"] {
        Value::Null => bail!(
            "value0.intrinsics: missing (a Basalt calibration lists its cameras there, each \
             with a camera_type and its intrinsics)"
        ),
        v => v
            .as_array()
            .ok_or_else(|| fail!("value0.intrinsics: expected a list of cameras"))?,
    };
    let Some(cam) = cameras.get(index) else {
        bail!(
            "no camera '{name}' (the file has {} camera(s), cam0 on)",
            cameras.len()
        );
    };
    let key = format!("value0.intrinsics[{index}]");
    let camera_type = cam["camera_type"]
        .as_str()
        .ok_or_else(|| fail!("{key}.camera_type: expected a name"))?;
    let p = &cam["intrinsics"];
    let number = |field: &str| -> Result<f64> {
        p[field]
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| fail!("{key}.intrinsics.{field}: '{}' is not a number", p[field]))
    };
    let intrinsics = Intrinsics::new(number("fx")?, number("fy")?, number("cx")?, number("cy")?);
    let model: Box<dyn LensModel> = match camera_type {
        "ds" => Box::new(DoubleSphere::new(
            intrinsics,
            number("xi")?,
            number("alpha")?,
        )?),
        "eucm" => Box::new(ExtendedUnified::new(
            intrinsics,
            number("alpha")?,
            number("beta")?,
        )?),
        "ucm" => Box::new(ExtendedUnified::new(intrinsics, number("alpha")?, 1.0)?),
        "kb4" => Box::new(KannalaBrandt::new(
            intrinsics,
            [number("k1")?, number("k2")?, number("k3")?, number("k4")?],
        )?),
        "pinhole" => Box::new(OpenCvPinhole::new(
            intrinsics, [0.0; 6], [0.0; 2], [0.0; 4],
        )?),
        // OpenCV's rational model (radial (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 +
        // k6 r^6), tangential p1, p2), valid up to `rpmax`, the largest undistorted normalised
        // radius (tan phi): past it the rational polynomial turns back, and Basalt refuses to
        // project. An `rpmax` of 0 sets no bound.
        "pinhole-radtan8" => {
            let k = ["k1", "k2", "k3", "k4", "k5", "k6"].map(number);
            let [k1, k2, k3, k4, k5, k6] = k;
            let rational = OpenCvPinhole::new(
                intrinsics,
                [k1?, k2?, k3?, k4?, k5?, k6?],
                [number("p1")?, number("p2")?],
                [0.0; 4],
            )?;
            let rpmax = number("rpmax")?;
            if rpmax < 0.0 {
                bail!("{key}.intrinsics.rpmax: {rpmax} is below 0");
            } else if rpmax == 0.0 {
                Box::new(rational)
            } else {
                Box::new(Capped::new(Box::new(rational), rpmax.atan())?)
            }
        }
        other => bail!(
            "{key}.camera_type '{other}' is not supported (ds, eucm, ucm, kb4, pinhole, \
             pinhole-radtan8 are)"
        ),
    };
    let rkey = format!("value0.resolution[{index}]");
    let size = match value["resolution"].get(index).and_then(Value::as_array) {
        Some(wh) if wh.len() == 2 => {
            let n = |v: &Value| {
                v.as_f64()
                    .ok_or_else(|| fail!("{rkey}: '{v}' is not a number"))
            };
            Some(image_size(n(&wh[0])?, n(&wh[1])?, &rkey)?)
        }
        Some(_) => bail!("{rkey}: expected [width, height]"),
        None => None,
    };
    Ok(Calibration {
        model,
        image_size: size,
        description: format!("Basalt {name}, {camera_type}"),
    })
}
