//! # lut-core
//!
//! Fisheye correction with a measured relation-mapping table instead of a fitted distortion
//! polynomial: measure where known rays land in a fisheye photo ([`Samples`]), interpolate them
//! into a dense ray -> pixel [`Table`], then correct any photo from that lens by computing each
//! output pixel's ray in a perspective view ([`Perspective`]), looking it up ([`Map`]) and
//! resampling the photo ([`remap`]).
//!
//! The conventions (angles, pixel coordinates, file formats) are those of the project's
//! `METHOD.md`: a ray is `(phi, theta)`, `phi` from the optical axis, `theta` counter-clockwise
//! from +x with y up; pixel `(0, 0)` is the centre of the top-left pixel, y down.
//!
//! Besides the perspective view, [`Map::new`] takes any [`View`]: the panoramas
//! [`Cylindrical`] and [`Equirectangular`] and the ideal [`Fisheye`] (module [`views`]).
//! [`ViewSettings`] describes any of them by its kind and numbers, as a front end's controls
//! set them, and builds it.
//!
//! The rest is in modules:
//! - [`models`]: published lens models ([`KannalaBrandt`](models::KannalaBrandt),
//!   [`OpenCvPinhole`](models::OpenCvPinhole), [`Unified`](models::Unified),
//!   [`DoubleSphere`](models::DoubleSphere), [`ExtendedUnified`](models::ExtendedUnified),
//!   [`OCam`](models::OCam), [`Ideal`](models::Ideal)), and
//!   [`model_samples`](models::model_samples), samples from a model without a measurement;
//! - [`target`]: the printable calibration target for a tube;
//! - [`measure`]: a photo of that target, taken inside the tube, measured into samples;
//! - [`rig`]: the tube lined with the target, photographed by a lens model (rendered photos);
//! - [`check`]: how good a table is: the accuracy report ([`CheckReport`](check::CheckReport)),
//!   and [`control`](check::control) points, rays located in a corrected view, against their
//!   ideal place;
//! - [`degree_grid`]: the report's own 1-degree table files;
//! - [`shader`]: the table and the views in WGSL, for a GPU of one's own;
//! - [`lensfun`]: lensfun's lens database (XML text in, cameras and lenses out), each lens on a
//!   camera's frame a lens model with lensfun's own conventions;
//! - [`lens_names`]: lens and camera names matched as lensfun matches them (words, case,
//!   punctuation, a maker in front), to find a database entry from EXIF or a user's spelling;
//! - [`photo`]: photos decoded from their bytes within limits of size and memory, damage refused;
//! - `calibration` (feature `calibration`): calibration files' text (gyroflow, Basalt, Kalibr,
//!   OpenCV, camodocal, OCamCalib) read into lens models.
//!
//! This crate does no file I/O and prints nothing: it takes text, bytes and in-memory images and
//! returns tables, maps and images.
//!
//! ```
//! use lut_core::{Interpolation, Map, Perspective, RemapOptions, Samples, Table, TableOptions};
//!
//! // An ideal equidistant lens, 100 px per radian, centred in a 400x400 image.
//! let mut csv = String::from("# image: 400x400\nphi_deg,theta_deg,x,y\n");
//! for phi in (0..=90).step_by(10) {
//!     for theta in (0..360).step_by(15) {
//!         let (p, t) = (f64::from(phi).to_radians(), f64::from(theta).to_radians());
//!         csv += &format!("{phi},{theta},{},{}\n", 199.5 + 100.0 * p * t.cos(), 199.5 - 100.0 * p * t.sin());
//!     }
//! }
//! let samples = Samples::parse(&csv)?;
//! let table = Table::from_samples(&samples, &TableOptions::default())?;
//!
//! let view = Perspective::new(100.0, 90.0)?; // W = 100 px, FOV = 90 degrees, 200x200
//! let map = Map::new(&table, &view, 400, 400)?;
//! let photo = image::RgbImage::from_pixel(400, 400, image::Rgb([90, 120, 200]));
//! let options = RemapOptions { interpolation: Interpolation::Bilinear, fill: image::Rgb([0, 0, 0]) };
//! let corrected = lut_core::remap(&photo, &map, &options)?;
//! assert_eq!(corrected.dimensions(), (200, 200));
//! assert_eq!(corrected.get_pixel(100, 100), &image::Rgb([90, 120, 200]));
//! # Ok::<(), lut_core::Error>(())
//! ```
//!
//! ## Cargo features
//!
//! - `parallel` (default): build maps, remap and run the leave-one-out checks over rows in
//!   parallel with rayon. Without it the crate builds for `wasm32-unknown-unknown`.
//! - `gpu`: `GpuRemapper` (remap through a map on the GPU) and `GpuCorrector` (map and remap on
//!   the GPU from the table, for any view with a [`View::shader_view`]), through wgpu. The WGSL
//!   they share with the web page, [`shader::TABLE_WGSL`], and its uniforms need no feature.
//! - `calibration` (default): the module `calibration`, calibration files' text read into lens
//!   models (with serde_json, yaml-rust2 and roxmltree).
//! - `json` (default): `CheckReport::to_json`, the accuracy report as `lut check --json` writes
//!   it (with serde_json).

#[cfg(feature = "calibration")]
pub mod calibration;
pub mod check;
mod chroma;
pub mod degree_grid;
mod error;
#[cfg(feature = "gpu")]
mod gpu;
mod huge_pages;
mod kernel;
pub mod lens_names;
pub mod lensfun;
mod map;
pub mod measure;
pub mod models;
mod parallel;
mod phi_limit;
pub mod photo;
mod ray;
mod remap;
pub mod rig;
mod samples;
pub mod shader;
mod table;
pub mod target;
pub mod views;

pub use chroma::{ChromaSiting, chroma_size};
pub use error::{EXCERPT_CHARS, Error, Line, Parameter, Result, excerpt};
#[cfg(feature = "gpu")]
pub use gpu::{GpuCorrector, GpuRemapper};
pub use map::Map;
pub use models::IdealProjection;
pub use phi_limit::PhiLimit;
pub use ray::Ray;
pub use remap::{Channel, Image, Interpolation, RemapOptions, area_pyramid, remap, remap_into};
pub use samples::{EXACT_MARGIN, ImageSize, RayRow, Sample, Samples, parse_rays};
pub use table::{
    MAGIC, MAX_SMOOTHING_WEIGHT, OutlierPolicy, SMOOTHING_MAX_SAMPLES, SMOOTHING_MIN_SAMPLES,
    Smoothing, SmoothingChoice, SmoothingReason, StoredDetail, Table, TableOptions,
};
pub use views::{
    AnyView, Cylindrical, Equirectangular, Fisheye, MAX_CANVAS_PIXELS, Mask, Orientation,
    Perspective, View, ViewKind, ViewSettings,
};
