//! Kalibr camchains (YAML): `camN: {camera_model, intrinsics, distortion_model,
//! distortion_coeffs, resolution}` with the models pinhole (radtan, equidistant, none), omni
//! (radtan, none), ds and eucm (none).

use anyhow::{Result, anyhow, bail};
use lut_core::models::{
    DoubleSphere, ExtendedUnified, Intrinsics, KannalaBrandt, LensModel, OpenCvPinhole, Unified,
};
use yaml_rust2::Yaml;

use super::{Calibration, image_size, yaml_numbers, yaml_text};

/// Whether the document looks like a camchain: a mapping with a `camN` entry that has a
/// `camera_model`.
pub fn is_camchain(doc: &Yaml) -> bool {
    doc.as_hash().is_some_and(|h| {
        h.iter().any(|(k, v)| {
            let numbered = k
                .as_str()
                .and_then(|k| k.strip_prefix("cam"))
                .is_some_and(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()));
            numbered && !v["camera_model"].is_badvalue()
        })
    })
}

pub fn read(doc: &Yaml, camera: Option<&str>) -> Result<Calibration> {
    let name = camera.unwrap_or("cam0");
    let cam = &doc[name];
    if cam.is_badvalue() {
        let names: Vec<String> = doc
            .as_hash()
            .into_iter()
            .flatten()
            .filter_map(|(k, _)| k.as_str().map(str::to_owned))
            .collect();
        bail!("no camera '{name}' (the camchain has {})", names.join(", "));
    }
    let text_of = |key: &str| -> Result<String> {
        cam[key].as_str().map(str::to_owned).ok_or_else(|| {
            anyhow!(
                "{name}.{key}: expected a name, found {}",
                yaml_text(&cam[key])
            )
        })
    };
    let camera_model = text_of("camera_model")?;
    let distortion_model = if cam["distortion_model"].is_badvalue() {
        "none".to_owned()
    } else {
        text_of("distortion_model")?
    };
    let ikey = format!("{name}.intrinsics");
    let dkey = format!("{name}.distortion_coeffs");
    let intrinsics = yaml_numbers(&cam["intrinsics"], &ikey)?;
    let coeffs = if cam["distortion_coeffs"].is_badvalue() {
        Vec::new()
    } else {
        yaml_numbers(&cam["distortion_coeffs"], &dkey)?
    };
    let rkey = format!("{name}.resolution");
    let size = match yaml_numbers(&cam["resolution"], &rkey)?[..] {
        [w, h] => image_size(w, h, &rkey)?,
        ref other => bail!("{rkey}: expected [width, height], found {other:?}"),
    };
    let expect = |n: usize, what: &str| -> Result<()> {
        if intrinsics.len() != n {
            bail!(
                "{ikey}: the {camera_model} model has {n} intrinsics ({what}), found {}",
                intrinsics.len()
            );
        }
        Ok(())
    };
    let coefficients = |n: usize| -> Result<&[f64]> {
        if coeffs.len() != n {
            bail!(
                "{dkey}: the {distortion_model} distortion has {n} coefficients, found {}",
                coeffs.len()
            );
        }
        Ok(&coeffs)
    };
    let pinhole = |v: &[f64]| Intrinsics::new(v[0], v[1], v[2], v[3]);
    let model: Box<dyn LensModel> = match (camera_model.as_str(), distortion_model.as_str()) {
        ("pinhole", "radtan") => {
            expect(4, "fu, fv, pu, pv")?;
            let d = coefficients(4)?;
            Box::new(OpenCvPinhole::new(
                pinhole(&intrinsics),
                [d[0], d[1], 0.0, 0.0, 0.0, 0.0],
                [d[2], d[3]],
                [0.0; 4],
            )?)
        }
        ("pinhole", "equidistant") => {
            expect(4, "fu, fv, pu, pv")?;
            let d = coefficients(4)?;
            Box::new(KannalaBrandt::new(
                pinhole(&intrinsics),
                [d[0], d[1], d[2], d[3]],
            )?)
        }
        ("pinhole", "none") => {
            expect(4, "fu, fv, pu, pv")?;
            coefficients(0)?;
            Box::new(OpenCvPinhole::new(
                pinhole(&intrinsics),
                [0.0; 6],
                [0.0; 2],
                [0.0; 4],
            )?)
        }
        ("omni", "radtan" | "none") => {
            expect(5, "xi, fu, fv, pu, pv")?;
            let (k, p) = if distortion_model == "radtan" {
                let d = coefficients(4)?;
                ([d[0], d[1]], [d[2], d[3]])
            } else {
                coefficients(0)?;
                ([0.0; 2], [0.0; 2])
            };
            Box::new(Unified::new(
                pinhole(&intrinsics[1..]),
                intrinsics[0],
                k,
                p,
            )?)
        }
        ("ds", "none") => {
            expect(6, "xi, alpha, fu, fv, pu, pv")?;
            coefficients(0)?;
            Box::new(DoubleSphere::new(
                pinhole(&intrinsics[2..]),
                intrinsics[0],
                intrinsics[1],
            )?)
        }
        ("eucm", "none") => {
            expect(6, "alpha, beta, fu, fv, pu, pv")?;
            coefficients(0)?;
            Box::new(ExtendedUnified::new(
                pinhole(&intrinsics[2..]),
                intrinsics[0],
                intrinsics[1],
            )?)
        }
        (c, d) => bail!(
            "{name}: camera_model '{c}' with distortion_model '{d}' is not supported (pinhole with \
             radtan, equidistant or none; omni with radtan or none; ds and eucm with none)"
        ),
    };
    Ok(Calibration {
        model,
        image_size: Some(size),
        description: format!("Kalibr {name}, {camera_model}-{distortion_model}"),
    })
}
