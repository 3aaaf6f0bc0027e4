//! lensfun's database read from its files, a photo's EXIF, and the lens a photo (or the flags)
//! names, as a lens model on the photo's frame; with the tables of those models built once per
//! lens, focal length and frame (`lut undistort --lens auto`).

use anyhow::{Context, Result, anyhow, bail};
use lut_core::lensfun::{Camera, Database, Frame, Lens, LensQuery, LensfunModel};
use lut_core::models::{Fidelity, faithful_samples};
use lut_core::{ImageSize, Table, TableOptions};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

/// Where Debian's `liblensfun-data-v1` puts lensfun 0.3's database.
pub const DEFAULT_DB: &str = "/usr/share/lensfun/version_1";

/// How many candidates a message about an unknown name lists.
const CANDIDATES: usize = 5;

/// The database of `--lensfun-db` (a folder of lensfun's XML files, or one file), or of
/// [`DEFAULT_DB`].
pub fn load_database(dir: Option<&Path>) -> Result<Database> {
    let path = dir.map_or_else(|| PathBuf::from(DEFAULT_DB), Path::to_path_buf);
    let flag = || match dir {
        Some(d) => format!("--lensfun-db {}", d.display()),
        None => format!(
            "lensfun's database {DEFAULT_DB} (Debian's liblensfun-data-v1; or give --lensfun-db)"
        ),
    };
    let files: Vec<PathBuf> = if path.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&path)
            .with_context(|| format!("{}: cannot list the folder", flag()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("xml")))
            .collect();
        files.sort();
        if files.is_empty() {
            bail!("{}: the folder has no .xml file", flag());
        }
        files
    } else if path.is_file() {
        vec![path.clone()]
    } else {
        bail!("{}: no such folder or file", flag());
    };
    let mut db = Database::new();
    for file in &files {
        let text = crate::files::read_text(file, "a lensfun XML file")?;
        db.add_xml(&file.display().to_string(), &text)?;
    }
    if db.lenses.is_empty() {
        bail!("{}: no lens in {} file(s)", flag(), files.len());
    }
    Ok(db)
}

/// What a photo's EXIF, or a clip's tags, say of its camera and lens.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Exif {
    /// Whether this is a clip's container tags ([`Exif::of_clip`]), not a photo's EXIF.
    pub clip: bool,
    /// `Make`.
    pub make: Option<String>,
    /// `Model`.
    pub model: Option<String>,
    /// `LensMake`.
    pub lens_make: Option<String>,
    /// `LensModel`.
    pub lens_model: Option<String>,
    /// `FocalLength`, mm.
    pub focal_mm: Option<f64>,
    /// `FocalLengthIn35mmFilm`, mm.
    pub focal_35mm: Option<f64>,
}

/// The container tags (as ffprobe names them, case aside) that say a clip's camera maker, its
/// model, its lens and the 35 mm equivalent focal length: QuickTime's (an iPhone's) and
/// Android's, and the `make` and `model` of MP4's and MOV's user data.
const CLIP_MAKE: [&str; 3] = [
    "make",
    "com.apple.quicktime.make",
    "com.android.manufacturer",
];
const CLIP_MODEL: [&str; 3] = ["model", "com.apple.quicktime.model", "com.android.model"];
const CLIP_LENS: [&str; 2] = ["com.apple.quicktime.camera.lens_model", "lens_model"];
const CLIP_FOCAL_35MM: [&str; 1] = ["com.apple.quicktime.camera.focal_length.35mm_equivalent"];

impl Exif {
    /// What a clip's tags (`(key, value)`, the container's first) say.
    pub fn of_clip(tags: &[(String, String)]) -> Self {
        let text = |keys: &[&str]| {
            keys.iter().find_map(|key| {
                tags.iter()
                    .find(|(k, v)| k.eq_ignore_ascii_case(key) && !v.trim().is_empty())
                    .map(|(_, v)| v.trim().to_owned())
            })
        };
        Exif {
            clip: true,
            make: text(&CLIP_MAKE),
            model: text(&CLIP_MODEL),
            lens_make: None,
            lens_model: text(&CLIP_LENS),
            focal_mm: None,
            focal_35mm: text(&CLIP_FOCAL_35MM)
                .and_then(|t| t.parse::<f64>().ok())
                .filter(|f| *f > 0.0 && f.is_finite()),
        }
    }

    /// What it is, for messages: "EXIF" or "tags".
    pub fn noun(&self) -> &'static str {
        if self.clip { "tags" } else { "EXIF" }
    }

    /// What EXIF (or the clip's tags) said, for messages.
    pub fn describe(&self) -> String {
        if self.clip {
            let text = |v: &Option<String>, keys: &[&str]| match v {
                Some(v) => format!("{} '{v}'", keys[0]),
                None => format!("no {}", keys[0]),
            };
            let focal = match self.focal_35mm {
                Some(f) => format!("a 35 mm equivalent focal length of {f} mm"),
                None => "no focal length".to_owned(),
            };
            return format!(
                "the clip's tags: {}, {}, {}, {focal}",
                text(&self.make, &CLIP_MAKE),
                text(&self.model, &CLIP_MODEL),
                text(&self.lens_model, &CLIP_LENS),
            );
        }
        let text = |name: &str, v: &Option<String>| match v {
            Some(v) => format!("{name} '{v}'"),
            None => format!("no {name}"),
        };
        let number = |name: &str, v: Option<f64>| match v {
            Some(v) => format!("{name} {v} mm"),
            None => format!("no {name}"),
        };
        let lens_make = match &self.lens_make {
            Some(m) => format!(", LensMake '{m}'"),
            None => String::new(),
        };
        format!(
            "EXIF: {}, {}{lens_make}, {}, {}",
            text("Make", &self.make),
            text("Model", &self.model),
            text("LensModel", &self.lens_model),
            number("FocalLength", self.focal_mm)
        )
    }
}

/// The EXIF of the photo at `path`; `None` for a photo without EXIF.
pub fn read_exif(path: &Path) -> Result<Option<Exif>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut reader = std::io::BufReader::new(file);
    let exif = match exif::Reader::new().read_from_container(&mut reader) {
        Ok(e) => e,
        Err(exif::Error::NotFound(_)) => return Ok(None),
        Err(exif::Error::Io(e)) => {
            return Err(anyhow!(e).context(format!("cannot read {}", path.display())));
        }
        Err(e) => bail!("{}: its EXIF cannot be read: {e}", path.display()),
    };
    let text = |tag| {
        exif.get_field(tag, exif::In::PRIMARY)
            .and_then(|f| match &f.value {
                exif::Value::Ascii(parts) => parts
                    .iter()
                    .map(|p| String::from_utf8_lossy(p).trim().to_owned())
                    .find(|s| !s.is_empty()),
                _ => None,
            })
    };
    let number = |tag| {
        exif.get_field(tag, exif::In::PRIMARY)
            .and_then(|f| match &f.value {
                exif::Value::Rational(v) => v.first().map(|r| r.to_f64()),
                exif::Value::Short(v) => v.first().map(|&s| f64::from(s)),
                exif::Value::Long(v) => v.first().map(|&s| f64::from(s)),
                _ => None,
            })
    };
    Ok(Some(Exif {
        clip: false,
        make: text(exif::Tag::Make),
        model: text(exif::Tag::Model),
        lens_make: text(exif::Tag::LensMake),
        lens_model: text(exif::Tag::LensModel),
        focal_mm: number(exif::Tag::FocalLength).filter(|f| *f > 0.0 && f.is_finite()),
        focal_35mm: number(exif::Tag::FocalLengthIn35mmFilm).filter(|f| *f > 0.0),
    }))
}

/// What picks a photo's lens: `--lens`/`--lensfun` (a name, or `auto` for the EXIF's),
/// `--camera` and `--focal`.
#[derive(Debug, Clone)]
pub struct Wanted {
    /// The lens' name, or `None` for the one EXIF names (`auto`).
    pub lens: Option<String>,
    /// The camera's name, or `None` for the EXIF's (or none).
    pub camera: Option<String>,
    /// The focal length, mm, or `None` for the EXIF's (or a prime's own).
    pub focal_mm: Option<f64>,
}

impl Wanted {
    /// From the flags' values: `lens` is `auto` or a name.
    pub fn new(lens: &str, camera: Option<&str>, focal_mm: Option<f64>) -> Self {
        Wanted {
            lens: (!lens.trim().eq_ignore_ascii_case("auto")).then(|| lens.to_owned()),
            camera: camera.map(str::to_owned),
            focal_mm,
        }
    }
}

/// A lens chosen for a photo, at its focal length on its frame.
pub struct Chosen<'a> {
    /// The lens.
    pub lens: &'a Lens,
    /// Its index in the database (for caching).
    pub index: usize,
    /// The camera, where known.
    pub camera: Option<&'a Camera>,
    /// The focal length, mm.
    pub focal_mm: f64,
    /// The frame.
    pub frame: Frame,
    /// Where the crop factor came from, for the description.
    pub crop_source: &'static str,
}

impl Chosen<'_> {
    /// The model.
    pub fn model(&self) -> Result<LensfunModel> {
        Ok(self.lens.model(self.focal_mm, self.frame)?)
    }

    /// One line on the lens, camera and frame, and the model's numbers (for the samples file,
    /// which the agreement test reads).
    pub fn describe(&self, model: &LensfunModel) -> String {
        let camera = match self.camera {
            Some(c) => format!(
                "on the camera '{}' ({}, crop factor {})",
                c.name(),
                c.origin,
                c.crop_factor
            ),
            None => format!(
                "on a frame of crop factor {} ({})",
                self.frame.crop_factor, self.crop_source
            ),
        };
        let p = model.centre();
        format!(
            "lensfun lens '{}' ({}, {}, calibrated at crop factor {}) at {} mm {camera}, {}x{}: real \
             focal length {} mm, f = {} px, centre ({}, {}) px, distortion {:?}",
            self.lens.name(),
            self.lens.origin,
            self.lens.lens_type.name(),
            self.lens.crop_factor,
            self.focal_mm,
            self.frame.width,
            self.frame.height,
            model.real_focal_mm(),
            model.focal_px(),
            p.x,
            p.y,
            model.distortion()
        )
    }
}

/// The lens, camera and focal length for a photo of `size`, from the flags and what its EXIF
/// says (the caller names the photo in messages).
pub fn choose<'a>(
    db: &'a Database,
    wanted: &Wanted,
    exif: Option<&Exif>,
    size: (u32, u32),
) -> Result<Chosen<'a>> {
    let said = || exif.map_or_else(|| "no EXIF".to_owned(), Exif::describe);
    let camera = match (&wanted.camera, exif) {
        (Some(name), _) => {
            Some(find_camera(db, None, name).with_context(|| format!("--camera {name}"))?)
        }
        (
            None,
            Some(Exif {
                model: Some(model),
                make,
                ..
            }),
        ) => find_camera(db, make.as_deref(), model).ok(),
        _ => None,
    };
    let lens_name = match (&wanted.lens, exif) {
        (Some(name), _) => name.clone(),
        (
            None,
            Some(Exif {
                lens_model: Some(name),
                ..
            }),
        ) => name.clone(),
        (None, Some(e)) => bail!(
            "its {} no lens ({}); give the lens' name with --lens",
            if e.clip { "tags name" } else { "EXIF names" },
            e.describe()
        ),
        (None, None) => bail!("it has no EXIF to name its lens; give the lens' name with --lens"),
    };
    let found = db.find_lenses(&LensQuery {
        model: &lens_name,
        camera,
        ..LensQuery::default()
    });
    let Some(best) = found.first() else {
        let near: Vec<String> = db
            .nearest_lenses(&lens_name, CANDIDATES)
            .iter()
            .map(|l| format!("'{}'", l.name()))
            .collect();
        let mount = camera.map_or(String::new(), |c| {
            format!(" for the {} mount of the camera '{}'", c.mount, c.name())
        });
        bail!(
            "no lens in lensfun's database matches '{lens_name}'{mount} ({}); nearest: {}",
            said(),
            if near.is_empty() {
                "none".into()
            } else {
                near.join(", ")
            }
        );
    };
    let tied: Vec<String> = found
        .iter()
        .filter(|m| m.score == best.score && m.lens.name() != best.lens.name())
        .map(|m| format!("'{}'", m.lens.name()))
        .collect();
    if !tied.is_empty() {
        bail!(
            "'{lens_name}' is ambiguous in lensfun's database: '{}' and {} match as well; \
             give more of the name",
            best.lens.name(),
            tied.join(", ")
        );
    }
    let lens = best.lens;
    let index = db
        .lenses
        .iter()
        .position(|l| std::ptr::eq(l, lens))
        .expect("the lens is the database's");
    // A 35 mm equivalent alone (what a phone's clip says) gives the focal length on a known
    // camera.
    let from_35mm = exif
        .and_then(|e| e.focal_35mm)
        .zip(camera)
        .map(|(f35, c)| f35 / c.crop_factor);
    let focal_mm = match (wanted.focal_mm, exif.and_then(|e| e.focal_mm).or(from_35mm)) {
        (Some(f), _) | (None, Some(f)) => f,
        (None, None) if lens.is_prime() && lens.focal_mm.0 > 0.0 => lens.focal_mm.0,
        (None, None) => bail!(
            "'{}' is a zoom ({} to {} mm) and {} gives no focal length: add --focal MM",
            lens.name(),
            lens.focal_mm.0,
            lens.focal_mm.1,
            exif.map_or("nothing", Exif::noun)
        ),
    };
    let (crop_factor, crop_source) = match (camera, exif) {
        (Some(c), _) => (c.crop_factor, "the camera's"),
        (
            None,
            Some(Exif {
                focal_mm: Some(f),
                focal_35mm: Some(f35),
                ..
            }),
        ) => (
            f35 / f,
            "EXIF's 35 mm equivalent focal length over its focal length",
        ),
        _ => (lens.crop_factor, "the lens' calibration's: no camera known"),
    };
    Ok(Chosen {
        lens,
        index,
        camera,
        focal_mm,
        frame: Frame {
            width: size.0,
            height: size.1,
            crop_factor,
        },
        crop_source,
    })
}

/// The best camera for `model` (and `maker`), or an error listing the nearest.
fn find_camera<'a>(db: &'a Database, maker: Option<&str>, model: &str) -> Result<&'a Camera> {
    let found = db.find_cameras(maker, model);
    match found.first() {
        Some(m) => Ok(m.camera),
        None => {
            let near: Vec<String> = db
                .nearest_cameras(&format!("{} {model}", maker.unwrap_or("")), CANDIDATES)
                .iter()
                .map(|c| format!("'{}'", c.name()))
                .collect();
            bail!(
                "no camera in lensfun's database matches '{model}'; nearest: {}",
                if near.is_empty() {
                    "none".into()
                } else {
                    near.join(", ")
                }
            )
        }
    }
}

/// The table of a lens model's exact samples on its frame (what `lut samples` writes, built).
pub fn table_of(model: &LensfunModel, frame: &Frame) -> Result<Table> {
    let image = ImageSize::new(frame.width, frame.height);
    let (samples, _) = faithful_samples(model, image, None, &Fidelity::default())?;
    Ok(Table::from_samples(&samples, &TableOptions::default())?)
}

/// The key of one table: the lens, focal length and frame.
pub type Key = (usize, u64, u32, u32, u64);

/// A table built once, or why it could not be.
type TableCell = OnceLock<Result<Arc<Table>, String>>;

/// Tables built on first use, one per lens, focal length and frame, shared by the photos that
/// need the same one (each built once even when several threads ask at the same time).
pub struct Tables {
    db: Database,
    wanted: Wanted,
    built: Mutex<HashMap<Key, Arc<TableCell>>>,
}

/// The table for one photo, and what it is of.
pub struct PhotoTable {
    /// The table.
    pub table: Arc<Table>,
    /// The key the maps are cached under with it.
    pub key: Key,
    /// The lens, focal length and camera, for messages.
    pub description: String,
}

impl Tables {
    /// The tables of `db`'s lenses as `wanted` picks them.
    pub fn new(db: Database, wanted: Wanted) -> Self {
        Tables {
            db,
            wanted,
            built: Mutex::new(HashMap::new()),
        }
    }

    /// The table for the photo at `path` of `size` (its EXIF read here), building it if no
    /// photo before needed it.
    pub fn for_photo(&self, path: &Path, size: (u32, u32)) -> Result<PhotoTable> {
        let exif = if self.wanted.lens.is_none()
            || self.wanted.focal_mm.is_none()
            || self.wanted.camera.is_none()
        {
            read_exif(path)?
        } else {
            None
        };
        self.for_exif(exif.as_ref(), size)
    }

    /// The table for a photo or clip of `size` whose EXIF (or tags) say `exif`.
    pub fn for_exif(&self, exif: Option<&Exif>, size: (u32, u32)) -> Result<PhotoTable> {
        let chosen = choose(&self.db, &self.wanted, exif, size)?;
        let key = (
            chosen.index,
            chosen.focal_mm.to_bits(),
            size.0,
            size.1,
            chosen.frame.crop_factor.to_bits(),
        );
        let description = format!("'{}' at {} mm", chosen.lens.name(), chosen.focal_mm);
        let cell = self
            .built
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .entry(key)
            .or_default()
            .clone();
        let table = cell.get_or_init(|| {
            chosen
                .model()
                .and_then(|m| table_of(&m, &chosen.frame))
                .map(Arc::new)
                .map_err(|e| format!("{description}: {e:#}"))
        });
        match table {
            Ok(t) => Ok(PhotoTable {
                table: t.clone(),
                key,
                description,
            }),
            Err(e) => bail!("{e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clips_tags_say_its_camera_lens_and_focal_length() {
        let tags = |pairs: &[(&str, &str)]| -> Vec<(String, String)> {
            pairs
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        };
        // A MOV's user data (©mak, ©mod), and the container's key before Android's.
        let said = Exif::of_clip(&tags(&[
            ("major_brand", "qt  "),
            ("make", "Canon"),
            ("com.android.model", "Pixel 8"),
            ("model", "EOS R5"),
        ]));
        assert_eq!(said.make.as_deref(), Some("Canon"));
        assert_eq!(said.model.as_deref(), Some("EOS R5"));
        assert_eq!((said.lens_model.as_deref(), said.focal_35mm), (None, None));
        assert_eq!(
            said.describe(),
            "the clip's tags: make 'Canon', model 'EOS R5', no \
             com.apple.quicktime.camera.lens_model, no focal length"
        );
        // An iPhone's QuickTime keys, any case; an empty or unreadable value is none.
        let said = Exif::of_clip(&tags(&[
            ("com.apple.quicktime.make", "Apple"),
            ("COM.APPLE.QUICKTIME.MODEL", "iPhone 15 Pro"),
            (
                "com.apple.quicktime.camera.lens_model",
                " iPhone 15 Pro back camera 2.22mm f/2.2 ",
            ),
            (
                "com.apple.quicktime.camera.focal_length.35mm_equivalent",
                "13",
            ),
            ("make", " "),
        ]));
        assert_eq!(said.make.as_deref(), Some("Apple"));
        assert_eq!(said.model.as_deref(), Some("iPhone 15 Pro"));
        assert_eq!(
            said.lens_model.as_deref(),
            Some("iPhone 15 Pro back camera 2.22mm f/2.2")
        );
        assert_eq!(said.focal_35mm, Some(13.0));
        let odd = Exif::of_clip(&tags(&[(
            "com.apple.quicktime.camera.focal_length.35mm_equivalent",
            "wide",
        )]));
        assert_eq!(odd.focal_35mm, None);
        assert!(odd.clip && odd.noun() == "tags");
    }
}
