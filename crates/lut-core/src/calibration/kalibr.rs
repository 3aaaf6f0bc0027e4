//! Kalibr camchains (YAML): `camN: {camera_model, intrinsics, distortion_model,
//! distortion_coeffs, resolution}` with the models pinhole (radtan, equidistant, none), omni
//! (radtan, none), ds and eucm (none).

use crate::Result;
use crate::models::{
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
    let entry = Camera::read(name, cam)?;
    Ok(Calibration {
        model: entry.model()?,
        image_size: Some(entry.size),
        description: format!(
            "Kalibr {name}, {}-{}",
            entry.camera_model, entry.distortion_model
        ),
    })
}

/// One camera of a camchain, its fields read.
struct Camera<'a> {
    name: &'a str,
    camera_model: String,
    /// `none` when the camera has no `distortion_model`.
    distortion_model: String,
    intrinsics: Vec<f64>,
    coefficients: Vec<f64>,
    size: (u32, u32),
}

impl<'a> Camera<'a> {
    fn read(name: &'a str, cam: &Yaml) -> Result<Self> {
        let text_of = |key: &str| -> Result<String> {
            cam[key].as_str().map(str::to_owned).ok_or_else(|| {
                fail!(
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
        let intrinsics = yaml_numbers(&cam["intrinsics"], &format!("{name}.intrinsics"))?;
        let coefficients = if cam["distortion_coeffs"].is_badvalue() {
            Vec::new()
        } else {
            yaml_numbers(
                &cam["distortion_coeffs"],
                &format!("{name}.distortion_coeffs"),
            )?
        };
        let rkey = format!("{name}.resolution");
        let size = match yaml_numbers(&cam["resolution"], &rkey)?[..] {
            [w, h] => image_size(w, h, &rkey)?,
            ref other => bail!("{rkey}: expected [width, height], found {other:?}"),
        };
        Ok(Camera {
            name,
            camera_model,
            distortion_model,
            intrinsics,
            coefficients,
            size,
        })
    }

    /// The intrinsics, which must be `n` (`what`).
    fn intrinsics(&self, n: usize, what: &str) -> Result<&[f64]> {
        if self.intrinsics.len() != n {
            bail!(
                "{}.intrinsics: the {} model has {n} intrinsics ({what}), found {}",
                self.name,
                self.camera_model,
                self.intrinsics.len()
            );
        }
        Ok(&self.intrinsics)
    }

    /// The distortion coefficients, which must be `n`.
    fn coefficients(&self, n: usize) -> Result<&[f64]> {
        if self.coefficients.len() != n {
            bail!(
                "{}.distortion_coeffs: the {} distortion has {n} coefficients, found {}",
                self.name,
                self.distortion_model,
                self.coefficients.len()
            );
        }
        Ok(&self.coefficients)
    }

    fn model(&self) -> Result<Box<dyn LensModel>> {
        let pinhole = |v: &[f64]| Intrinsics::new(v[0], v[1], v[2], v[3]);
        Ok(
            match (self.camera_model.as_str(), self.distortion_model.as_str()) {
                ("pinhole", "radtan") => {
                    let i = self.intrinsics(4, "fu, fv, pu, pv")?;
                    let d = self.coefficients(4)?;
                    Box::new(OpenCvPinhole::new(
                        pinhole(i),
                        [d[0], d[1], 0.0, 0.0, 0.0, 0.0],
                        [d[2], d[3]],
                        [0.0; 4],
                    )?)
                }
                ("pinhole", "equidistant") => {
                    let i = self.intrinsics(4, "fu, fv, pu, pv")?;
                    let d = self.coefficients(4)?;
                    Box::new(KannalaBrandt::new(pinhole(i), [d[0], d[1], d[2], d[3]])?)
                }
                ("pinhole", "none") => {
                    let i = self.intrinsics(4, "fu, fv, pu, pv")?;
                    self.coefficients(0)?;
                    Box::new(OpenCvPinhole::new(
                        pinhole(i),
                        [0.0; 6],
                        [0.0; 2],
                        [0.0; 4],
                    )?)
                }
                ("omni", d @ ("radtan" | "none")) => {
                    let i = self.intrinsics(5, "xi, fu, fv, pu, pv")?;
                    let (k, p) = if d == "radtan" {
                        let d = self.coefficients(4)?;
                        ([d[0], d[1]], [d[2], d[3]])
                    } else {
                        self.coefficients(0)?;
                        ([0.0; 2], [0.0; 2])
                    };
                    Box::new(Unified::new(pinhole(&i[1..]), i[0], k, p)?)
                }
                ("ds", "none") => {
                    let i = self.intrinsics(6, "xi, alpha, fu, fv, pu, pv")?;
                    self.coefficients(0)?;
                    Box::new(DoubleSphere::new(pinhole(&i[2..]), i[0], i[1])?)
                }
                ("eucm", "none") => {
                    let i = self.intrinsics(6, "alpha, beta, fu, fv, pu, pv")?;
                    self.coefficients(0)?;
                    Box::new(ExtendedUnified::new(pinhole(&i[2..]), i[0], i[1])?)
                }
                (c, d) => bail!(
                    "{}: camera_model '{c}' with distortion_model '{d}' is not supported (pinhole \
                 with radtan, equidistant or none; omni with radtan or none; ds and eucm with \
                 none)",
                    self.name
                ),
            },
        )
    }
}
