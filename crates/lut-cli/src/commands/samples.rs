//! `lut samples`: the samples a lens model predicts, from parameters on the command line or a
//! calibration file (gyroflow, Kalibr, OpenCV).

use anyhow::{Context, Result, anyhow, bail};
use lut_core::{
    ImageSize, Parameter, Table, TableOptions,
    models::{
        ExtendedUnified, Fidelity, Ideal, IdealProjection, Intrinsics, LensModel, OCam,
        OpenCvPinhole, SampleGrid, faithful_samples, model_agreement, model_samples,
    },
};
use nalgebra::Point2;
use std::io::Write;

use crate::cli::{CalibrationFormat, ModelArg, SamplesArgs};
use crate::files::{check_output, parse_size, read_text};
use crate::lensfun;
use crate::outputs::write_atomically;
use lut_core::calibration;

pub fn run(args: &SamplesArgs, out: &mut dyn Write) -> Result<()> {
    let Lens {
        model,
        size,
        source,
    } = lens(args)?;
    let fidelity = Fidelity::default();
    let image = ImageSize::new(size.0, size.1);
    let (samples, agreement, how) = sample(model.as_ref(), image, args, &source, &fidelity)?;
    let csv = format!(
        "# samples of the lens model {source}, {how}; the table they make is within {} px RMS, \
         {} px max of the model\n{}",
        px(agreement.rms_px),
        px(agreement.max_px),
        samples.to_csv()
    );
    write_atomically(&args.output, |w| Ok(w.write_all(csv.as_bytes())?))?;
    let top = samples
        .as_slice()
        .iter()
        .map(|s| s.ray.phi_deg())
        .fold(0.0, f64::max);
    writeln!(
        out,
        "wrote {} rays of {source} in a {}x{} image to {} (phi up to {top:.1} deg)",
        samples.len(),
        size.0,
        size.1,
        args.output.display()
    )?;
    writeln!(
        out,
        "the table they make is the model within {} px RMS, {} px max, over {} rays in the frame \
         (edges and corners included){}",
        px(agreement.rms_px),
        px(agreement.max_px),
        agreement.rays,
        match (agreement.missing, agreement.invented) {
            (0, 0) => String::new(),
            (m, i) => format!("; {m} of them not covered, {i} covered beyond the model's reach"),
        }
    )?;
    if !agreement.meets(&fidelity) {
        let hint = if args.step.is_some() {
            "a finer --step, or no --step to refine the samples where needed"
        } else {
            "the lens has detail finer than the table resolves (see README, \"Lens models\")"
        };
        writeln!(
            out,
            "warning: that is short of {} px RMS and {} px max: {hint}",
            fidelity.rms_px, fidelity.max_px
        )?;
    }
    Ok(())
}

/// The lens model the flags describe, for images of one size.
struct Lens {
    model: Box<dyn LensModel>,
    /// The image size, pixels.
    size: (u32, u32),
    /// How the samples file names the model.
    source: String,
}

/// The lens `--from` a calibration file, or `--model` and its parameters, describe.
fn lens(args: &SamplesArgs) -> Result<Lens> {
    let size = args
        .size
        .as_deref()
        .map(|s| parse_size(s, "--size"))
        .transpose()?;
    if let Some(name) = &args.lensfun {
        return lensfun_lens(args, name, size);
    }
    let wanted = calibration::gyroflow::Wanted {
        size,
        setting: args.setting.as_deref(),
    };
    if let (Some(dir), Some(query)) = (&args.gyroflow_db, &args.gyroflow) {
        refuse_parameters(args, "--gyroflow")?;
        if args.camera.is_some() {
            bail!("--camera applies to --from a Kalibr camchain or a Basalt calibration");
        }
        if let Some(m) = args.model {
            bail!(
                "--model {}: a gyroflow profile says its own model",
                m.name()
            );
        }
        check_output(&args.output, &[])?;
        let db = crate::gyroflow_db::load(dir)?;
        let (path, setting) = crate::gyroflow_db::find(&db, query, wanted)?;
        let cal = calibration::gyroflow::calibration(setting)
            .with_context(|| format!("{}", path.display()))?;
        return Ok(Lens {
            model: cal.model,
            size: setting.size,
            source: format!("{} ({})", path.display(), cal.description),
        });
    }
    Ok(match &args.from {
        Some(path) => {
            refuse_parameters(args, "--from")?;
            check_output(&args.output, &[path])?;
            let text = read_text(path, "a calibration file")?;
            let cal = calibration::read_wanted(
                path,
                &text,
                args.model.map(ModelArg::kind),
                args.camera.as_deref(),
                args.format.map(CalibrationFormat::format),
                wanted,
            )
            .with_context(|| format!("{}", path.display()))?;
            let size = match (cal.image_size, size) {
                (Some(file), Some(flag)) if file != flag => bail!(
                    "--size {}: {} is a calibration of {}x{} images; a calibration applies to \
                     its own image size",
                    args.size.as_deref().unwrap_or_default(),
                    path.display(),
                    file.0,
                    file.1
                ),
                (Some(s), _) | (None, Some(s)) => s,
                (None, None) => bail!(
                    "{} gives no image size: add --size WIDTHxHEIGHT",
                    path.display()
                ),
            };
            Lens {
                model: cal.model,
                size,
                source: format!("{} ({})", path.display(), cal.description),
            }
        }
        None => {
            let Some(kind) = args.model else {
                bail!(
                    "give --model with its parameters, or --from a calibration file (or \
                     --gyroflow-db with --gyroflow)"
                );
            };
            if let Some(words) = &args.setting {
                bail!("--setting {words}: applies to a gyroflow profile (--from or --gyroflow)");
            }
            if args.camera.is_some() {
                bail!("--camera applies to --from a Kalibr camchain or a Basalt calibration");
            }
            check_output(&args.output, &[])?;
            let Some(size) = size else {
                bail!(
                    "--model {}: add --size WIDTHxHEIGHT, the image size",
                    kind.name()
                );
            };
            Lens {
                model: model_from_flags(kind, args, size).map_err(|e| flagged(e, args))?,
                size,
                source: format!("--model {}", kind.name()),
            }
        }
    })
}

/// The lens `--lensfun` names (or `--image`'s EXIF), on `--camera`'s frame of `size` (or
/// `--image`'s).
fn lensfun_lens(args: &SamplesArgs, name: &str, size: Option<(u32, u32)>) -> Result<Lens> {
    if let Some(flag) = given(args).into_iter().find(|f| *f != "--focal") {
        bail!(
            "{flag} does not apply to --lensfun: the lens' parameters come from lensfun's database"
        );
    }
    if args.format.is_some() {
        bail!("--format applies to --from a calibration file");
    }
    let focal_mm = match args.focal.as_deref() {
        Some(text) => match parse_list(text, "--focal")?[..] {
            [f] => Some(f),
            _ => bail!("--focal {text}: with --lensfun, one focal length in mm"),
        },
        None => None,
    };
    let inputs: Vec<&std::path::Path> = args.image.iter().map(|p| p.as_path()).collect();
    check_output(&args.output, &inputs)?;
    let wanted = lensfun::Wanted::new(name, args.camera.as_deref(), focal_mm);
    let (exif, photo_size) = match &args.image {
        Some(path) => {
            let exif = lensfun::read_exif(path)?;
            let dims = image::image_dimensions(path)
                .with_context(|| format!("--image {}: cannot read its size", path.display()))?;
            (exif, Some(dims))
        }
        None if wanted.lens.is_none() => {
            bail!("--lensfun auto: give --image PHOTO, whose EXIF names the lens")
        }
        None => (None, None),
    };
    let size = match (size, photo_size) {
        (Some(flag), Some(photo)) if flag != photo => bail!(
            "--size {}: --image is {}x{}; the samples are for the photo's frame",
            args.size.as_deref().unwrap_or_default(),
            photo.0,
            photo.1
        ),
        (Some(s), _) | (None, Some(s)) => s,
        (None, None) => bail!("--lensfun: add --size WIDTHxHEIGHT (or --image PHOTO)"),
    };
    let db = lensfun::load_database(args.lensfun_db.as_deref())?;
    let chosen =
        lensfun::choose(&db, &wanted, exif.as_ref(), size).with_context(|| match &args.image {
            Some(p) => format!("--lensfun {name} --image {}", p.display()),
            None => format!("--lensfun {name}"),
        })?;
    let model = chosen.model()?;
    let source = chosen.describe(&model);
    Ok(Lens {
        model: Box::new(model),
        size,
        source,
    })
}

/// The samples of `model` in an `image`: on the `--step` grid, or refined until the table is
/// the model within `fidelity`; how the table of them agrees with the model, and how they were
/// chosen.
fn sample(
    model: &dyn LensModel,
    image: ImageSize,
    args: &SamplesArgs,
    source: &str,
    fidelity: &Fidelity,
) -> Result<(lut_core::Samples, lut_core::models::ModelAgreement, String)> {
    let grid = args.step.as_deref().map(parse_step).transpose()?;
    Ok(match grid {
        Some(grid) => {
            let grid = SampleGrid {
                max_phi_deg: args.max_phi,
                ..grid
            };
            let samples = model_samples(model, image, &grid)
                .map_err(|e| flagged(e.into(), args))
                .with_context(|| source.to_owned())?;
            let table = Table::from_samples(&samples, &TableOptions::default())
                .with_context(|| source.to_owned())?;
            let agreement = model_agreement(model, image, args.max_phi, &table);
            let how = format!(
                "phi step {} deg, theta step {} deg, and the frame's edge",
                grid.phi_step_deg, grid.theta_step_deg
            );
            (samples, agreement, how)
        }
        None => {
            let (samples, agreement) = faithful_samples(model, image, args.max_phi, fidelity)
                .map_err(|e| flagged(e.into(), args))
                .with_context(|| source.to_owned())?;
            (
                samples,
                agreement,
                "refined until the table is the model".into(),
            )
        }
    })
}

/// An error of the model or of its samples, prefixed with the flag (and its value) of the
/// parameter it names, when a flag gave that parameter.
fn flagged(e: anyhow::Error, args: &SamplesArgs) -> anyhow::Error {
    let Some(lut_core::Error::Parameter { parameter, .. }) = e.downcast_ref() else {
        return e;
    };
    let number = |v: Option<f64>| v.map(|v| v.to_string());
    let (flag, value) = match parameter {
        Parameter::FocalLength => ("--focal", args.focal.clone()),
        Parameter::PrincipalPoint => ("--centre", args.centre.clone()),
        Parameter::Xi => ("--xi", number(args.xi)),
        Parameter::Alpha => ("--alpha", number(args.alpha)),
        Parameter::Beta => ("--beta", number(args.beta)),
        Parameter::ImageCircle => ("--circle", number(args.circle)),
        Parameter::FieldOfView => ("--fov", number(args.fov)),
        Parameter::GridStep => ("--step", args.step.clone()),
        Parameter::MaxPhi => ("--max-phi", number(args.max_phi)),
        _ => return e,
    };
    match value {
        Some(value) => anyhow!("{flag} {value}: {e}"),
        None => e,
    }
}

/// A distance in pixels to a ten-thousandth.
fn px(distance: f64) -> String {
    format!("{distance:.4}")
}

/// `PHIxTHETA` steps in degrees.
fn parse_step(text: &str) -> Result<SampleGrid> {
    let parsed = text
        .split_once(['x', 'X'])
        .and_then(|(p, t)| Some((p.trim().parse::<f64>().ok()?, t.trim().parse::<f64>().ok()?)));
    match parsed {
        Some((p, t)) if p.is_finite() && t.is_finite() => Ok(SampleGrid {
            phi_step_deg: p,
            theta_step_deg: t,
            max_phi_deg: None,
        }),
        _ => bail!("--step {text}: expected PHI_DEGxTHETA_DEG, e.g. 5x10"),
    }
}

/// Comma-separated numbers for `flag`.
pub fn parse_list(text: &str, flag: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|v| {
            let v = v.trim();
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| anyhow!("{flag} {text}: '{v}' is not a number"))
        })
        .collect()
}

/// The model parameter flags that were given, by name.
fn given(args: &SamplesArgs) -> Vec<&'static str> {
    let flags = [
        ("--focal", args.focal.is_some()),
        ("--centre", args.centre.is_some()),
        ("--skew", args.skew.is_some()),
        ("--circle", args.circle.is_some()),
        ("--fov", args.fov.is_some()),
        ("--k", args.k.is_some()),
        ("--p", args.p.is_some()),
        ("--xi", args.xi.is_some()),
        ("--alpha", args.alpha.is_some()),
        ("--beta", args.beta.is_some()),
        ("--poly", args.poly.is_some()),
        ("--affine", args.affine.is_some()),
    ];
    flags.iter().filter(|f| f.1).map(|f| f.0).collect()
}

fn refuse_parameters(args: &SamplesArgs, with: &str) -> Result<()> {
    if let Some(flag) = given(args).first() {
        bail!("{flag}: with {with} the parameters come from the file");
    }
    Ok(())
}

/// A model from the parameter flags; flags the model does not take are refused.
/// The model that `--model` and its parameter flags describe, for an image of `size`.
fn model_from_flags(
    kind: ModelArg,
    args: &SamplesArgs,
    size: (u32, u32),
) -> Result<Box<dyn LensModel>> {
    use ModelArg::*;
    let accepted = kind.flags();
    if let Some(flag) = given(args).into_iter().find(|f| !accepted.contains(f)) {
        bail!(
            "{flag} does not apply to --model {} (it takes {})",
            kind.name(),
            accepted.join(", ")
        );
    }
    let p = Parameters::new(args, kind.name(), size)?;
    Ok(match kind {
        Equidistant => p.ideal(IdealProjection::Equidistant)?,
        Equisolid => p.ideal(IdealProjection::Equisolid)?,
        Stereographic => p.ideal(IdealProjection::Stereographic)?,
        Orthographic => p.ideal(IdealProjection::Orthographic)?,
        KannalaBrandt => {
            let k = p.coefficients(&args.k, "--k", 4)?;
            Box::new(lut_core::models::KannalaBrandt::new(
                p.intrinsics()?,
                [k[0], k[1], k[2], k[3]],
            )?)
        }
        Opencv => {
            let k = p.coefficients(&args.k, "--k", 6)?;
            let tangential = p.coefficients(&args.p, "--p", 2)?;
            Box::new(OpenCvPinhole::new(
                p.intrinsics()?,
                [k[0], k[1], k[2], k[3], k[4], k[5]],
                [tangential[0], tangential[1]],
                [0.0; 4],
            )?)
        }
        Unified => {
            let k = p.coefficients(&args.k, "--k", 2)?;
            let tangential = p.coefficients(&args.p, "--p", 2)?;
            Box::new(lut_core::models::Unified::new(
                p.intrinsics()?,
                p.need(args.xi, "--xi")?,
                [k[0], k[1]],
                [tangential[0], tangential[1]],
            )?)
        }
        DoubleSphere => Box::new(lut_core::models::DoubleSphere::new(
            p.intrinsics()?,
            p.need(args.xi, "--xi")?,
            p.need(args.alpha, "--alpha")?,
        )?),
        Eucm => Box::new(ExtendedUnified::new(
            p.intrinsics()?,
            p.need(args.alpha, "--alpha")?,
            p.need(args.beta, "--beta")?,
        )?),
        Ocam => p.ocam()?,
    })
}

/// The parameter flags of one `--model`, read as its model needs them.
struct Parameters<'a> {
    args: &'a SamplesArgs,
    /// The model's name, for errors.
    name: &'static str,
    /// `--centre`, or the image's centre.
    centre: Point2<f64>,
}

impl<'a> Parameters<'a> {
    fn new(args: &'a SamplesArgs, name: &'static str, size: (u32, u32)) -> Result<Self> {
        let centre = match &args.centre {
            Some(text) => match parse_list(text, "--centre")?[..] {
                [x, y] => Point2::new(x, y),
                _ => bail!("--centre {text}: expected X,Y"),
            },
            None => Point2::new(
                (f64::from(size.0) - 1.0) / 2.0,
                (f64::from(size.1) - 1.0) / 2.0,
            ),
        };
        Ok(Parameters { args, name, centre })
    }

    fn need(&self, value: Option<f64>, flag: &str) -> Result<f64> {
        value.ok_or_else(|| anyhow!("--model {} needs {flag}", self.name))
    }

    fn focal(&self) -> Result<(f64, f64)> {
        let text = self
            .args
            .focal
            .as_deref()
            .ok_or_else(|| anyhow!("--model {} needs --focal", self.name))?;
        match parse_list(text, "--focal")?[..] {
            [f] => Ok((f, f)),
            [fx, fy] => Ok((fx, fy)),
            _ => bail!("--focal {text}: expected F or FX,FY"),
        }
    }

    fn intrinsics(&self) -> Result<Intrinsics> {
        let (fx, fy) = self.focal()?;
        Ok(Intrinsics {
            skew: self.args.skew.unwrap_or(0.0),
            ..Intrinsics::new(fx, fy, self.centre.x, self.centre.y)
        })
    }

    /// Up to `n` values of a list flag, the rest zero.
    fn coefficients(&self, text: &Option<String>, flag: &str, n: usize) -> Result<Vec<f64>> {
        let values = match text {
            Some(t) => parse_list(t, flag)?,
            None => Vec::new(),
        };
        if values.len() > n {
            bail!(
                "{flag}: --model {} takes at most {n} values, not {}",
                self.name,
                values.len()
            );
        }
        Ok((0..n)
            .map(|i| values.get(i).copied().unwrap_or(0.0))
            .collect())
    }

    /// An ideal fisheye from `--focal`, or from `--circle` and `--fov`.
    fn ideal(&self, projection: IdealProjection) -> Result<Box<dyn LensModel>> {
        let args = self.args;
        match (&args.focal, args.circle, args.fov) {
            (Some(_), None, None) => {
                let (fx, fy) = self.focal()?;
                if fx != fy {
                    bail!("--focal: an ideal fisheye has one focal length");
                }
                Ok(Box::new(Ideal::new(projection, fx, self.centre)?))
            }
            (None, Some(d), Some(fov)) => Ok(Box::new(Ideal::from_image_circle(
                projection,
                d,
                fov,
                self.centre,
            )?)),
            _ => bail!("--model {} needs --focal, or --circle and --fov", self.name),
        }
    }

    fn ocam(&self) -> Result<Box<dyn LensModel>> {
        let poly = self
            .args
            .poly
            .as_deref()
            .ok_or_else(|| anyhow!("--model ocam needs --poly"))?;
        let affine = match &self.args.affine {
            Some(t) => match parse_list(t, "--affine")?[..] {
                [c, d, e] => [c, d, e],
                _ => bail!("--affine {t}: expected C,D,E"),
            },
            None => [1.0, 0.0, 0.0],
        };
        Ok(Box::new(OCam::new(
            parse_list(poly, "--poly")?,
            self.centre,
            affine,
        )?))
    }
}
