//! camodocal's camera YAML (VINS-Mono, VINS-Fusion): `model_type` `KANNALA_BRANDT`
//! (`projection_parameters` k2..k5, mu, mv, u0, v0: OpenCV's fisheye model with k1..k4 = k2..k5;
//! some published files put k2..k5 under `distortion_parameters`, which is read too),
//! `MEI` (`mirror_parameters.xi`, `distortion_parameters` k1, k2, p1, p2,
//! `projection_parameters` gamma1, gamma2, u0, v0: the unified model) or `PINHOLE`
//! (`distortion_parameters` k1, k2, p1, p2, `projection_parameters` fx, fy, cx, cy), with
//! `image_width` and `image_height`.

use crate::Result;
use crate::models::{Intrinsics, LensModel, Unified};
use yaml_rust2::Yaml;

use super::{Calibration, image_size, opencv_fisheye, opencv_pinhole, yaml_number, yaml_text};

/// Whether a YAML document is a camodocal camera file.
pub fn is_camodocal(doc: &Yaml) -> bool {
    !doc["model_type"].is_badvalue()
}

/// The numbers `names` of the mapping `section`, in order; errors name the key.
fn numbers<const N: usize>(doc: &Yaml, section: &str, names: [&str; N]) -> Result<[f64; N]> {
    let block = &doc[section];
    if block.as_hash().is_none() {
        bail!("no {section}: a camodocal {} file has one", model_type(doc));
    }
    let mut values = [0.0; N];
    for (value, name) in values.iter_mut().zip(names) {
        let y = &block[name];
        *value = yaml_number(y).ok_or_else(|| {
            if y.is_badvalue() {
                fail!("{section}.{name}: missing")
            } else {
                fail!("{section}.{name}: '{}' is not a number", yaml_text(y))
            }
        })?;
    }
    Ok(values)
}

/// A KANNALA_BRANDT file's k2..k5 and the section they are in: camodocal writes them under
/// `projection_parameters`, some published files under `distortion_parameters`; a file with
/// both must agree.
fn kannala_brandt_coefficients(doc: &Yaml) -> Result<([f64; 4], &'static str)> {
    const NAMES: [&str; 4] = ["k2", "k3", "k4", "k5"];
    let has = |section: &str| !doc[section]["k2"].is_badvalue();
    match (has("projection_parameters"), has("distortion_parameters")) {
        (true, true) => {
            let p = numbers(doc, "projection_parameters", NAMES)?;
            let d = numbers(doc, "distortion_parameters", NAMES)?;
            if p != d {
                bail!(
                    "k2..k5 are given twice, differently: projection_parameters {p:?}, \
                     distortion_parameters {d:?}"
                );
            }
            Ok((p, "projection_parameters"))
        }
        (false, true) => Ok((
            numbers(doc, "distortion_parameters", NAMES)?,
            "distortion_parameters",
        )),
        _ => match numbers(doc, "projection_parameters", NAMES) {
            Err(e) if !has("projection_parameters") => Err(fail!(
                "{e} (KANNALA_BRANDT's k2..k5 go under projection_parameters, or \
                 distortion_parameters: neither has them)"
            )),
            other => other.map(|k| (k, "projection_parameters")),
        },
    }
}

fn model_type(doc: &Yaml) -> String {
    doc["model_type"].as_str().unwrap_or_default().to_string()
}

pub fn read(doc: &Yaml) -> Result<Calibration> {
    let kind = model_type(doc);
    let width = yaml_number(&doc["image_width"]).ok_or_else(|| fail!("no image_width"))?;
    let height = yaml_number(&doc["image_height"]).ok_or_else(|| fail!("no image_height"))?;
    let size = image_size(width, height, "image_width, image_height")?;
    let key = "projection_parameters";
    let model: Box<dyn LensModel> = match kind.as_str() {
        "KANNALA_BRANDT" => {
            let [mu, mv, u0, v0] = numbers(doc, key, ["mu", "mv", "u0", "v0"])?;
            let (k, section) = kannala_brandt_coefficients(doc)?;
            opencv_fisheye(Intrinsics::new(mu, mv, u0, v0), &k, section)?
        }
        "MEI" => {
            let [xi] = numbers(doc, "mirror_parameters", ["xi"])?;
            let [k1, k2, p1, p2] = numbers(doc, "distortion_parameters", ["k1", "k2", "p1", "p2"])?;
            let [g1, g2, u0, v0] = numbers(doc, key, ["gamma1", "gamma2", "u0", "v0"])?;
            let intrinsics = Intrinsics::new(g1, g2, u0, v0);
            Box::new(
                Unified::new(intrinsics, xi, [k1, k2], [p1, p2])
                    .map_err(|e| fail!("{key}: {e}"))?,
            )
        }
        "PINHOLE" => {
            let d = numbers(doc, "distortion_parameters", ["k1", "k2", "p1", "p2"])?;
            let [fx, fy, cx, cy] = numbers(doc, key, ["fx", "fy", "cx", "cy"])?;
            opencv_pinhole(Intrinsics::new(fx, fy, cx, cy), &d, "distortion_parameters")?
        }
        other => bail!(
            "model_type '{other}': camodocal files of KANNALA_BRANDT, MEI and PINHOLE are read \
             (SCARAMUZZA: convert it with OCamCalib's calib_results.txt)"
        ),
    };
    let name = doc["camera_name"]
        .as_str()
        .map_or(String::new(), |n| format!(" '{n}'"));
    Ok(Calibration {
        model,
        image_size: Some(size),
        description: format!("camodocal camera{name}, {kind}"),
    })
}
