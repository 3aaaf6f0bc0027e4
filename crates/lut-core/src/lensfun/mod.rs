//! lensfun's lens database (the `version_1` XML of lensfun 0.3, as Debian's
//! `liblensfun-data-v1` installs it): cameras, lenses and their calibrations, the lenses found
//! by name as lensfun finds them, and each lens on a camera's frame as a
//! [`LensModel`](crate::models::LensModel) ([`LensfunModel`]), so that its exact samples and
//! table come from the same code as every other model's
//! ([`faithful_samples`](crate::models::faithful_samples)).
//!
//! The rules are lensfun 0.3.4's, read in its source and written anew here:
//! - **Coordinates.** lensfun's normalised coordinates put the origin at the image's centre
//!   (`(w - 1) / 2, (h - 1) / 2` in pixels, moved by the lens' `<center>`) and 1 at half the
//!   shorter side of the *calibration's* frame: a photo of another crop factor or aspect
//!   ratio than the calibration's is scaled by the ratio of their diagonals
//!   ([`Frame`]).
//! - **Projection.** The lens' `type` maps the angle `a` of a ray from the axis to the radius
//!   in units of the real focal length: `tan a` (rectilinear), `a` (fisheye), `2 sin(a / 2)`
//!   (equisolid), `2 tan(a / 2)` (stereographic), `sin a` (orthographic), `1.47 sin(0.713 a)`
//!   (Thoby); the real focal length is the calibration's `<real-focal-length>` (divided by the
//!   Hugin correction `1 - a - b - c` of ptlens, `1 - k1` of poly3), else the one its
//!   `<field_of_view>` gives, else the nominal one.
//! - **Distortion**, applied to those radii: poly3 `r (1 - k1 + k1 r^2)`, poly5
//!   `r (1 + k1 r^2 + k2 r^4)`, ptlens `r (a r^3 + b r^2 + c r + 1 - a - b - c)`.
//! - **Focal lengths** between calibrated ones are interpolated term by term with lensfun's
//!   Hermite spline through the two calibrations either side (tangents from the next ones out),
//!   a distortion term as the term times its focal length (divided by the focal length after);
//!   outside them the nearest calibration is used as it is.
//!
//! lensfun 0.4's `acm` model (database version 2) is read but not used: a lens calibrated with
//! it is refused by name. So are `panoramic` and `equirectangular` lenses, which are not
//! fisheyes. Vignetting and TCA calibrations are counted ([`Lens::tca_calibrations`]) but not
//! applied.

mod model;
mod names;
mod xml;

pub use model::{Frame, LensfunModel};

use crate::error::{Error, Result};

/// A name in its default spelling and in the other languages the database gives.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Names {
    /// The name without a `lang` attribute (or the first one given).
    pub default: String,
    /// `(language, name)` of the other spellings.
    pub translations: Vec<(String, String)>,
}

impl Names {
    /// Every spelling, the default first.
    pub fn all(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.default.as_str()).chain(self.translations.iter().map(|t| t.1.as_str()))
    }
}

/// Where in the database an entry was read: the name the front end gave its file, and the line.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Origin {
    /// The file's name (or whatever the front end called the text).
    pub source: String,
    /// The 1-based line of the entry's opening tag.
    pub line: usize,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}, line {}", self.source, self.line)
    }
}

/// A mount and the mounts whose lenses fit it (`<mount><name>..<compat>..`).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Mount {
    /// The mount's name.
    pub name: String,
    /// The mounts it takes lenses of.
    pub compatible: Vec<String>,
}

/// A camera of the database.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Camera {
    /// Its maker (`NIKON CORPORATION`, as EXIF writes it, and translations).
    pub maker: Names,
    /// Its model.
    pub model: Names,
    /// A variant of the model (`<variant>`), if the database tells two apart.
    pub variant: Option<String>,
    /// The mount its lenses have.
    pub mount: String,
    /// The sensor's crop factor (a 36 x 24 mm frame's diagonal over the sensor's).
    pub crop_factor: f64,
    /// Where it was read.
    pub origin: Origin,
}

impl Camera {
    /// Its name for messages: the model, after the maker unless the model starts with the
    /// maker's first word (`Nikon D7100`, `Olympus Imaging Corp. E-M5`).
    pub fn name(&self) -> String {
        let maker = self.maker.default.split_whitespace().next().unwrap_or("");
        let model = &self.model.default;
        let first = model.split_whitespace().next().unwrap_or("");
        if !maker.is_empty() && first.eq_ignore_ascii_case(maker) {
            model.clone()
        } else {
            format!("{} {model}", self.maker.default)
        }
    }
}

/// A lens' projection (lensfun's `<type>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LensType {
    /// A pinhole lens: `r = f tan a` (lensfun's default).
    Rectilinear,
    /// The equidistant fisheye: `r = f a`.
    Fisheye,
    /// `r = 2 f sin(a / 2)`.
    FisheyeEquisolid,
    /// `r = 2 f tan(a / 2)`.
    FisheyeStereographic,
    /// `r = f sin a`.
    FisheyeOrthographic,
    /// Thoby's fit of a Nikkor fisheye: `r = 1.47 f sin(0.713 a)`.
    FisheyeThoby,
    /// A cylindrical panorama (not used: not a fisheye).
    Panoramic,
    /// An equirectangular panorama (not used: not a fisheye).
    Equirectangular,
}

impl LensType {
    /// The type of a `<type>` element's text (lensfun's names, and its enum's
    /// `fisheye_equisolid` spellings).
    pub fn from_name(text: &str) -> Option<Self> {
        Some(match text.trim().to_ascii_lowercase().as_str() {
            "rectilinear" => LensType::Rectilinear,
            "fisheye" => LensType::Fisheye,
            "equisolid" | "fisheye_equisolid" => LensType::FisheyeEquisolid,
            "stereographic" | "fisheye_stereographic" => LensType::FisheyeStereographic,
            "orthographic" | "fisheye_orthographic" => LensType::FisheyeOrthographic,
            "fisheye_thoby" | "thoby" => LensType::FisheyeThoby,
            "panoramic" => LensType::Panoramic,
            "equirectangular" => LensType::Equirectangular,
            _ => return None,
        })
    }

    /// lensfun's name of the type, as its `<type>` element spells it.
    pub fn name(self) -> &'static str {
        match self {
            LensType::Rectilinear => "rectilinear",
            LensType::Fisheye => "fisheye",
            LensType::FisheyeEquisolid => "equisolid",
            LensType::FisheyeStereographic => "stereographic",
            LensType::FisheyeOrthographic => "orthographic",
            LensType::FisheyeThoby => "fisheye_thoby",
            LensType::Panoramic => "panoramic",
            LensType::Equirectangular => "equirectangular",
        }
    }

    /// Whether the type is one of the fisheye projections.
    pub fn is_fisheye(self) -> bool {
        !matches!(
            self,
            LensType::Rectilinear | LensType::Panoramic | LensType::Equirectangular
        )
    }
}

/// A distortion model's name and terms at one focal length.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum DistortionModel {
    /// `model="none"`: no distortion at this focal length.
    None,
    /// `r_d = r (1 - k1 + k1 r^2)`.
    Poly3 {
        /// k1.
        k1: f64,
    },
    /// `r_d = r (1 + k1 r^2 + k2 r^4)`.
    Poly5 {
        /// k1.
        k1: f64,
        /// k2.
        k2: f64,
    },
    /// `r_d = r (a r^3 + b r^2 + c r + 1 - a - b - c)` (Panorama Tools).
    PtLens {
        /// a.
        a: f64,
        /// b.
        b: f64,
        /// c.
        c: f64,
    },
    /// lensfun 0.4's Adobe camera model (database version 2): read, not used.
    Acm,
}

impl DistortionModel {
    /// lensfun's name of the model.
    pub fn name(&self) -> &'static str {
        match self {
            DistortionModel::None => "none",
            DistortionModel::Poly3 { .. } => "poly3",
            DistortionModel::Poly5 { .. } => "poly5",
            DistortionModel::PtLens { .. } => "ptlens",
            DistortionModel::Acm => "acm",
        }
    }

    /// The terms as lensfun keeps them (`Terms[0..3]`), unused ones zero.
    fn terms(&self) -> [f64; 3] {
        match *self {
            DistortionModel::Poly3 { k1 } => [k1, 0.0, 0.0],
            DistortionModel::Poly5 { k1, k2 } => [k1, k2, 0.0],
            DistortionModel::PtLens { a, b, c } => [a, b, c],
            DistortionModel::None | DistortionModel::Acm => [0.0; 3],
        }
    }

    /// The model of the same kind with `terms`.
    fn with_terms(&self, t: [f64; 3]) -> Self {
        match self {
            DistortionModel::Poly3 { .. } => DistortionModel::Poly3 { k1: t[0] },
            DistortionModel::Poly5 { .. } => DistortionModel::Poly5 { k1: t[0], k2: t[1] },
            DistortionModel::PtLens { .. } => DistortionModel::PtLens {
                a: t[0],
                b: t[1],
                c: t[2],
            },
            other => *other,
        }
    }

    /// The Hugin focal-length correction lensfun divides a real focal length by.
    fn hugin_correction(&self) -> f64 {
        match *self {
            DistortionModel::Poly3 { k1 } => 1.0 - k1,
            DistortionModel::PtLens { a, b, c } => 1.0 - a - b - c,
            _ => 1.0,
        }
    }
}

/// A distortion calibration at one focal length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distortion {
    /// The focal length it was calibrated at, mm.
    pub focal_mm: f64,
    /// Its model and terms.
    pub model: DistortionModel,
}

/// A lens of the database.
#[derive(Debug, Clone, PartialEq)]
pub struct Lens {
    /// Its maker.
    pub maker: Names,
    /// Its model (lensfun's names usually start with the maker).
    pub model: Names,
    /// The mounts it is made for.
    pub mounts: Vec<String>,
    /// The crop factor of the camera it was calibrated on.
    pub crop_factor: f64,
    /// The aspect ratio (long side over short) of the calibration's frame (lensfun's default
    /// 1.5).
    pub aspect_ratio: f64,
    /// Its projection.
    pub lens_type: LensType,
    /// The optical axis' offset from the frame's centre, lensfun's normalised units.
    pub centre: (f64, f64),
    /// Its focal lengths, mm (`<focal>`, or guessed from its name and calibrations as lensfun
    /// guesses them); equal for a prime.
    pub focal_mm: (f64, f64),
    /// Its smallest and largest f-number, where known (`<aperture>` or its name).
    pub aperture: (Option<f64>, Option<f64>),
    /// Its distortion calibrations, in the file's order, one per focal length (a later one at
    /// the same focal length replaces an earlier one, as in lensfun).
    pub distortion: Vec<Distortion>,
    /// `(focal length, real focal length)`, mm (`<real-focal-length>`).
    pub real_focal: Vec<(f64, f64)>,
    /// `(focal length, field of view in degrees)` (the deprecated `<field_of_view>`).
    pub field_of_view: Vec<(f64, f64)>,
    /// How many TCA calibrations the lens has (not applied).
    pub tca_calibrations: usize,
    /// How many vignetting calibrations the lens has (not applied).
    pub vignetting_calibrations: usize,
    /// Where it was read.
    pub origin: Origin,
}

impl Lens {
    /// Its model name as lensfun shows it.
    pub fn name(&self) -> &str {
        &self.model.default
    }

    /// Whether it is a prime (one focal length).
    pub fn is_prime(&self) -> bool {
        self.focal_mm.0 == self.focal_mm.1
    }

    /// Its shortest focal length on a 36 x 24 mm frame, mm.
    pub fn equivalent_focal_mm(&self) -> f64 {
        self.focal_mm.0 * self.crop_factor
    }

    /// The distortion at `focal_mm` as lensfun interpolates it (see the module); `None` for a
    /// lens without distortion calibrations. A lens with two models is taken with the first
    /// one, as lensfun does.
    pub fn distortion_at(&self, focal_mm: f64) -> Option<DistortionModel> {
        let first = self
            .distortion
            .iter()
            .find(|d| d.model != DistortionModel::None)?
            .model;
        // lensfun interpolates each term times its focal length, and divides by the focal
        // length asked for after (its `__parameter_scales` leaves the focal lengths as the
        // scales of poly3, poly5 and ptlens).
        let points: Vec<(f64, [f64; 3])> = self
            .distortion
            .iter()
            .filter(|d| std::mem::discriminant(&d.model) == std::mem::discriminant(&first))
            .map(|d| (d.focal_mm, d.model.terms().map(|t| t * d.focal_mm)))
            .collect();
        let (scaled, taken) = interpolate(&points, focal_mm)?;
        // A calibration taken as it is (exact, or the nearest outside them) is its own terms.
        let f = taken.unwrap_or(focal_mm);
        Some(first.with_terms(scaled.map(|t| t / f)))
    }

    /// The real focal length at `focal_mm` (before the Hugin correction lensfun applies to a
    /// geometry's focal length; see the module), or `None` where the lens has neither real
    /// focal lengths nor fields of view; `unit_mm` is lensfun's millimetres per normalised
    /// unit.
    fn calibrated_focal_mm(&self, focal_mm: f64, unit_mm: f64) -> Option<FocalSource> {
        let one = |v: &[(f64, f64)]| {
            let points: Vec<(f64, [f64; 1])> = v
                .iter()
                .filter(|p| p.1 != 0.0)
                .map(|&(f, x)| (f, [x]))
                .collect();
            interpolate(&points, focal_mm).map(|x| x.0[0])
        };
        if let Some(real) = one(&self.real_focal) {
            return Some(FocalSource::Real(real));
        }
        let fov = one(&self.field_of_view)?.to_radians();
        let half_width_mm = unit_mm * self.aspect_ratio;
        let f = match self.lens_type {
            LensType::Rectilinear => half_width_mm / (fov / 2.0).tan(),
            LensType::Fisheye | LensType::Panoramic | LensType::Equirectangular => {
                half_width_mm / (fov / 2.0)
            }
            LensType::FisheyeOrthographic => half_width_mm / (fov / 2.0).sin(),
            LensType::FisheyeStereographic => half_width_mm / (2.0 * (fov / 4.0).tan()),
            LensType::FisheyeEquisolid => half_width_mm / (2.0 * (fov / 4.0).sin()),
            LensType::FisheyeThoby => half_width_mm / (1.47 * (0.713 * fov / 2.0).sin()),
        };
        Some(FocalSource::FromFieldOfView(f))
    }

    /// The lens at `focal_mm` on `frame` (a photo's size on a camera's crop factor), as a model
    /// of where each ray lands in that photo.
    pub fn model(&self, focal_mm: f64, frame: Frame) -> Result<LensfunModel> {
        LensfunModel::new(self, focal_mm, frame)
    }
}

/// Where a lens' real focal length came from.
enum FocalSource {
    /// `<real-focal-length>`.
    Real(f64),
    /// `<field_of_view>`.
    FromFieldOfView(f64),
}

/// lensfun's interpolation between calibrations at `points` (focal length, terms), in the
/// order given: an exact focal length is taken as it is; else the nearest calibration either
/// side and the next ones out feed a Hermite spline with Catmull-Rom tangents in the spline's
/// own parameter (lensfun's `_lf_interpolate`); with calibrations on one side only, the nearest
/// one. With the values, the focal length of the calibration taken as it is, if one was.
fn interpolate<const N: usize>(
    points: &[(f64, [f64; N])],
    focal: f64,
) -> Option<([f64; N], Option<f64>)> {
    // lensfun keeps [next above, nearest above, nearest below, next below].
    let mut spline: [Option<&(f64, [f64; N])>; 4] = [None; 4];
    let mut dist = [f64::MIN, f64::MIN, f64::MAX, f64::MAX];
    for p in points {
        let df = focal - p.0;
        if df == 0.0 {
            return Some((p.1, Some(p.0)));
        }
        if df < 0.0 {
            if df > dist[1] {
                dist[0] = dist[1];
                spline[0] = spline[1];
                dist[1] = df;
                spline[1] = Some(p);
            } else if df > dist[0] {
                dist[0] = df;
                spline[0] = Some(p);
            }
        } else if df < dist[2] {
            dist[3] = dist[2];
            spline[3] = spline[2];
            dist[2] = df;
            spline[2] = Some(p);
        } else if df < dist[3] {
            dist[3] = df;
            spline[3] = Some(p);
        }
    }
    let (Some(above), Some(below)) = (spline[1], spline[2]) else {
        return spline[1].or(spline[2]).map(|p| (p.1, Some(p.0)));
    };
    let t = (focal - above.0) / (below.0 - above.0);
    let mut out = [0.0; N];
    for (i, o) in out.iter_mut().enumerate() {
        *o = hermite(
            spline[0].map(|p| p.1[i]),
            above.1[i],
            below.1[i],
            spline[3].map(|p| p.1[i]),
            t,
        );
    }
    Some((out, None))
}

/// lensfun's `_lf_interpolate`: the Hermite cubic from `y2` (t = 0) to `y3` (t = 1), with
/// tangents `(y3 - y1) / 2` and `(y4 - y2) / 2`, or `y3 - y2` where the outer point is missing.
fn hermite(y1: Option<f64>, y2: f64, y3: f64, y4: Option<f64>, t: f64) -> f64 {
    let tg2 = y1.map_or(y3 - y2, |y1| (y3 - y1) * 0.5);
    let tg3 = y4.map_or(y3 - y2, |y4| (y4 - y2) * 0.5);
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * y2
        + (t3 - 2.0 * t2 + t) * tg2
        + (-2.0 * t3 + 3.0 * t2) * y3
        + (t3 - t2) * tg3
}

/// A lensfun database: the mounts, cameras and lenses of its XML files.
#[derive(Debug, Clone, Default)]
pub struct Database {
    /// The mounts with their compatible mounts.
    pub mounts: Vec<Mount>,
    /// The cameras.
    pub cameras: Vec<Camera>,
    /// The lenses.
    pub lenses: Vec<Lens>,
}

impl Database {
    /// An empty database.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the entries of one XML file's `text`; `source` names it in errors and in each
    /// entry's [`Origin`]. A camera or lens already read (same maker, model and crop factor) is
    /// replaced, as lensfun replaces it.
    pub fn add_xml(&mut self, source: &str, text: &str) -> Result<()> {
        xml::read(self, source, text)
    }

    /// The database of several files' texts, `(name, text)`, in the order given.
    pub fn from_xml<'a>(files: impl IntoIterator<Item = (&'a str, &'a str)>) -> Result<Self> {
        let mut db = Database::new();
        for (name, text) in files {
            db.add_xml(name, text)?;
        }
        if db.lenses.is_empty() {
            return Err(Error::Lensfun(
                "the lensfun database has no lens at all".into(),
            ));
        }
        Ok(db)
    }
}

pub use names::{CameraMatch, LensMatch, LensQuery};

#[cfg(test)]
mod tests;
