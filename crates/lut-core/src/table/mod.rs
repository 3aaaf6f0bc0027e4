//! The relation-mapping table: ray -> pixel for one lens, built from measured samples.

mod base_model;
mod file;
mod fit;
mod grid;
mod natural;
mod outliers;
mod refine;
mod smoothing;
mod stored;
mod tiles;

pub use file::MAGIC;
pub(crate) use fit::Fit;

pub(crate) use outliers::screen;
pub(crate) use smoothing::decide as decide_smoothing;
pub use smoothing::{
    MAX_SMOOTHING_WEIGHT, SMOOTHING_MAX_SAMPLES, SMOOTHING_MIN_SAMPLES, Smoothing, SmoothingChoice,
    SmoothingReason,
};
pub(crate) use tiles::{NO_TILE, TILE_BLOCK};

use crate::error::{Error, Parameter, Result};
use crate::phi_limit::PhiLimit;
use crate::ray::Ray;
use crate::samples::{ImageSize, Sample, Samples};
use base_model::{BaseModel, jacobian};
use nalgebra::{Point2, Vector2};
use refine::Coverage;
use std::sync::Arc;
use stored::{Roughness, StoredResidual};

/// How far beyond the outermost sample ray the table extrapolates when the lens' field of view
/// is not stated ([`TableOptions::max_phi_deg`]), degrees.
pub const DEFAULT_EXTRAPOLATION_DEG: f64 = 5.0;

/// What to do with samples that the leave-one-out check flags as outliers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum OutlierPolicy {
    /// Leave them out of the table (the caller can list them with [`Table::excluded`]).
    #[default]
    Exclude,
    /// Keep every sample; the table then passes through the outliers too.
    Keep,
}

/// How to build a [`Table`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TableOptions {
    /// What to do with outliers.
    pub outliers: OutlierPolicy,
    /// The largest `phi` the lens sees (half its field of view), degrees, in (0, 180) and not
    /// below the outermost kept sample; rays beyond it have no pixel. Default: the outermost
    /// sample's `phi` plus 5 degrees, or the outermost sample's for a
    /// model's exact samples ([`Samples::is_exact`]), which reach as far as the model images.
    pub max_phi_deg: Option<f64>,
    /// How much to smooth the residual of noisy samples (default: chosen from the samples).
    pub smoothing: Smoothing,
}

impl TableOptions {
    /// Checks the options on their own (the build checks them against the samples too).
    pub fn check(&self) -> Result<()> {
        if let Some(deg) = self.max_phi_deg
            && !(deg > 0.0 && deg < 180.0)
        {
            return Err(Error::parameter(
                Parameter::MaxPhi,
                format!("max phi {deg} deg is outside (0, 180)"),
            ));
        }
        match self.smoothing {
            Smoothing::Weight(w) if !(w > 0.0 && w <= MAX_SMOOTHING_WEIGHT) => {
                Err(Error::parameter(
                    Parameter::SmoothingWeight,
                    format!(
                        "smoothing weight {w} must be above 0 and at most {MAX_SMOOTHING_WEIGHT:e} \
                         (from there on the table is the smooth base model alone)"
                    ),
                ))
            }
            _ => Ok(()),
        }
    }
}

/// A lens' relation-mapping table: answers where a ray lands in the photo, and which ray a
/// pixel saw.
///
/// The table is a smooth base model fitted to the samples plus the natural-neighbour
/// interpolation of what the base model leaves (smoothed, for noisy samples: [`Smoothing`]),
/// stored as a coarse cubic B-spline grid refined by finer tiles where the interpolant bends
/// ([`StoredDetail`]), which follows it within 0.002 px RMS and 0.01 px (see
/// `ARCHITECTURE.md`, "The stored table"). Unsmoothed, it passes within 0.01 px of every
/// sample it keeps. It covers the rays with `phi` up to [`Table::max_phi_deg`] that land inside
/// the image (when the samples declare its size); beyond the samples' convex hull the base model
/// extrapolates, with the residual held at its value on the hull.
///
/// Cloning is cheap: clones share the fitted model.
#[derive(Debug, Clone)]
pub struct Table {
    model: Arc<Model>,
    derived: Arc<Derived>,
    /// `pixel_out = (pixel_samples + 0.5) * scale - 0.5`: the table answers for a photo this
    /// many times the size of the samples' image.
    scale: [f64; 2],
}

#[derive(Debug)]
pub(crate) struct Model {
    pub(crate) kept: Vec<Sample>,
    pub(crate) excluded: Vec<Sample>,
    pub(crate) image_size: Option<ImageSize>,
    pub(crate) max_phi_rad: f64,
    /// The samples' [`PhiLimit`]; the table covers rays within it and `max_phi_rad`.
    pub(crate) phi_limit: Option<PhiLimit>,
    pub(crate) base: BaseModel,
    /// The natural-neighbour residual of the kept samples over `base`, as stored: a coarse grid
    /// refined where it bends.
    pub(crate) residual: StoredResidual,
    /// The smoothing the table was built with; `None` for a table read from a file (which
    /// stores the smoothed grid, not how it was smoothed).
    pub(crate) smoothing: Option<SmoothingChoice>,
    /// Whether the samples are a model's exact projections ([`Samples::is_exact`]).
    pub(crate) exact: bool,
}

/// How finely a table stores its residual ([`Table::stored_detail`]): a coarse grid everywhere,
/// refined by square tiles of B-spline corrections, each level halving the spacing, only where
/// the coarse grid misses the natural-neighbour interpolant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StoredDetail {
    /// Nodes per side of the coarse grid.
    pub coarse_nodes: usize,
    /// Refinement tiles, over all levels.
    pub tiles: usize,
    /// Levels of refinement (0 for the coarse grid alone); the finest spacing is the coarse
    /// one over `2^levels`.
    pub levels: usize,
}

/// What a table derives from its model on building or loading.
#[derive(Debug)]
struct Derived {
    roughness: Roughness,
    /// The largest norm of the table's Jacobian over the coverage, samples' pixels per radian.
    px_per_rad: f64,
}

impl Model {
    /// The fit the table's residual was stored from (for a table read from a file, that of its
    /// kept samples unsmoothed, over the base model fitted to them).
    #[cfg(test)]
    pub(crate) fn fit(&self) -> Fit {
        let weight = self.smoothing.map_or(0.0, |s| s.weight);
        if self.exact && weight == 0.0 {
            Fit::exact(&self.kept)
        } else {
            Fit::smoothed(&self.kept, weight)
        }
        .expect("the samples made a table")
    }

    /// What the table covers, as its refinement judged it.
    #[cfg(test)]
    pub(crate) fn coverage(&self) -> Coverage<'_> {
        Coverage {
            max_phi_rad: self.max_phi_rad,
            phi_limit: self.phi_limit.as_ref(),
            image: self.image_size,
            base: &self.base,
            within_hull: self.exact,
            tolerance_px: refine::tolerance(self.exact),
        }
    }

    /// Whether the azimuthal-plane point `p` is within the coverage's `phi` limits.
    fn covers(&self, p: [f64; 2]) -> bool {
        let max = self.max_phi_rad;
        p[0] * p[0] + p[1] * p[1] <= max * max
            && self.phi_limit.as_ref().is_none_or(|l| l.covers(p))
    }

    /// The table's pixel at an azimuthal-plane point, in the samples' frame, unbounded.
    fn pixel(&self, p: [f64; 2]) -> Point2<f64> {
        let r = self.residual.residual(p);
        self.base.pixel(p) + Vector2::new(r[0], r[1])
    }
}

impl Table {
    /// Builds the table from samples, screening them for outliers first unless
    /// `options.outliers` says to keep them, and smoothing them as `options.smoothing` says.
    pub fn from_samples(samples: &Samples, options: &TableOptions) -> Result<Self> {
        options.check()?;
        let (outliers, decided) = match options.outliers {
            OutlierPolicy::Exclude => {
                let screening = screen(samples);
                (screening.outliers, screening.smoothing)
            }
            OutlierPolicy::Keep => (Vec::new(), None),
        };
        // The screening's last round decided the automatic smoothing of what it keeps.
        let smoothing = decided
            .filter(|_| options.smoothing == Smoothing::Auto)
            .map(|d| d.choice);
        Self::build(samples, &outliers, options, smoothing)
    }

    /// The table of `samples` without those at `excluded_idx`, smoothed as `smoothing` says,
    /// or as `options.smoothing` decides if `None`.
    pub(crate) fn build(
        samples: &Samples,
        excluded_idx: &[usize],
        options: &TableOptions,
        smoothing: Option<SmoothingChoice>,
    ) -> Result<Self> {
        let all = samples.as_slice();
        let (mut kept, mut excluded) = (Vec::new(), Vec::new());
        for (i, s) in all.iter().enumerate() {
            if excluded_idx.contains(&i) {
                excluded.push(*s);
            } else {
                kept.push(*s);
            }
        }
        // What is left after the outliers must still support a table.
        let kept = if samples.is_exact() {
            Samples::exact_projections(kept, samples.image_size())?
        } else {
            Samples::new(kept, samples.image_size())?
        }
        .as_slice()
        .to_vec();
        let smoothing = match smoothing {
            Some(choice) => choice,
            None => decide_smoothing(&kept, samples.is_exact(), options.smoothing)?.choice,
        };
        let fit = if samples.is_exact() && smoothing.weight == 0.0 {
            Fit::exact(&kept)?
        } else {
            Fit::smoothed(&kept, smoothing.weight)?
        };
        // The outermost sample the table covers (a model's exact samples may reach past its
        // fold, where the table covers nothing).
        let outermost = kept
            .iter()
            .filter(|s| samples.phi_limit().is_none_or(|l| l.admits(s.ray)))
            .map(|s| s.ray.phi_rad)
            .fold(0.0, f64::max);
        let max_phi_rad = match options.max_phi_deg {
            Some(deg) => deg.to_radians(),
            // A model's exact samples reach as far as it images (model_samples' edge rays).
            None if samples.is_exact() => outermost,
            None => (outermost + DEFAULT_EXTRAPOLATION_DEG.to_radians()).min(179f64.to_radians()),
        };
        if max_phi_rad < outermost {
            return Err(Error::parameter(
                Parameter::MaxPhi,
                format!(
                    "the stated max phi, {} deg, is below the outermost sample (phi {} deg): the \
                 table must cover the samples it keeps",
                    options.max_phi_deg.unwrap_or(max_phi_rad.to_degrees()),
                    (outermost.to_degrees() * 1e6).round() / 1e6
                ),
            ));
        }
        let max_phi_rad = fold_free_limit(&fit.base, outermost, max_phi_rad);
        // The samples' own limit as they gave it, which every kept sample is within (a limit
        // cut at `max_phi`, linear between whole degrees, could leave a sample beyond it): the
        // coverage is within both, and `max_phi` no farther than the limit reaches.
        let phi_limit = samples.phi_limit().cloned();
        let max_phi_rad = phi_limit
            .as_ref()
            .map_or(max_phi_rad, |l| max_phi_rad.min(l.max_rad()).max(outermost));
        let (residual, _) = refine::stored_residual(
            &fit,
            &Coverage {
                max_phi_rad,
                phi_limit: phi_limit.as_ref(),
                image: samples.image_size(),
                base: &fit.base,
                within_hull: samples.is_exact(),
                tolerance_px: refine::tolerance(samples.is_exact()),
            },
        )?;
        Ok(Self::from_model(Model {
            kept,
            excluded,
            image_size: samples.image_size(),
            max_phi_rad,
            phi_limit,
            base: fit.base,
            residual,
            smoothing: Some(smoothing),
            exact: samples.is_exact(),
        }))
    }

    pub(crate) fn from_model(model: Model) -> Self {
        let roughness = Roughness::new(&model.residual);
        let px_per_rad = largest_jacobian(&model);
        Table {
            model: Arc::new(model),
            derived: Arc::new(Derived {
                roughness,
                px_per_rad,
            }),
            scale: [1.0, 1.0],
        }
    }

    pub(crate) fn model(&self) -> &Model {
        &self.model
    }

    /// Photo pixels per samples' pixel, in x and y ([`Table::for_image_size`]).
    pub(crate) fn scale(&self) -> [f64; 2] {
        self.scale
    }

    /// The same table for a photo of another size with the samples' aspect ratio (a scaled
    /// copy): pixels scale about the image's corner, `x' = (x + 0.5) * s - 0.5`.
    ///
    /// Fails if the aspect ratio differs by more than a pixel's rounding, or if the samples did
    /// not declare the size of their image.
    pub fn for_image_size(&self, width: u32, height: u32) -> Result<Table> {
        let Some(base) = self.model.image_size else {
            return Err(Error::SizeMismatch(format!(
                "cannot scale the table to {width}x{height}: its samples do not declare the size \
                 of their image (add a '# image: WxH' line)"
            )));
        };
        if width == 0 || height == 0 {
            return Err(Error::SizeMismatch(format!(
                "image size {width}x{height} is empty"
            )));
        }
        let (w, h) = (f64::from(width), f64::from(height));
        let sx = w / base.width;
        let sy = h / base.height;
        // A scaled copy rounds each side to whole pixels, which moves each scale by up to half
        // a pixel's worth, on either image: allow that much and no more.
        let tolerance = 0.5 * (1.0 / base.width + 1.0 / base.height + 1.0 / w + 1.0 / h) + 1e-9;
        if (sx - sy).abs() / sx.max(sy) > tolerance {
            return Err(Error::SizeMismatch(format!(
                "the image is {width}x{height} (aspect ratio {:.4}) but the table's samples were \
                 read on a {base} image (aspect ratio {:.4}); a table applies only to photos and \
                 video frames of the same aspect ratio",
                f64::from(width) / f64::from(height),
                base.width / base.height
            )));
        }
        Ok(Table {
            model: Arc::clone(&self.model),
            derived: Arc::clone(&self.derived),
            scale: [sx, sy],
        })
    }

    /// The size of the photo this table answers for: the samples' image, scaled by
    /// [`Table::for_image_size`]. `None` if the samples did not declare it.
    pub fn image_size(&self) -> Option<ImageSize> {
        self.model.image_size.map(|s| ImageSize {
            width: s.width * self.scale[0],
            height: s.height * self.scale[1],
        })
    }

    /// The largest `phi` the table covers, degrees.
    pub fn max_phi_deg(&self) -> f64 {
        self.model.max_phi_rad.to_degrees()
    }

    /// The largest `phi` the lens images at each azimuth, where its samples gave one
    /// ([`Samples::with_phi_limit`]): the table covers the rays within it and within
    /// [`Table::max_phi_deg`].
    pub fn phi_limit(&self) -> Option<&PhiLimit> {
        self.model.phi_limit.as_ref()
    }

    /// The samples the table passes through, in the samples' own pixel frame.
    pub fn samples(&self) -> &[Sample] {
        &self.model.kept
    }

    /// The smoothing the table was built with; `None` for a table read from a `.lut` file.
    pub fn smoothing(&self) -> Option<&SmoothingChoice> {
        self.model.smoothing.as_ref()
    }

    /// How finely the residual is stored (what the `.lut` file's size follows).
    pub fn stored_detail(&self) -> StoredDetail {
        let residual = &self.model.residual;
        StoredDetail {
            coarse_nodes: residual.grid.nodes(),
            tiles: residual.tiles.tiles().len(),
            levels: residual.tiles.depth(),
        }
    }

    /// The samples left out as outliers, in the samples' own pixel frame.
    pub fn excluded(&self) -> &[Sample] {
        &self.model.excluded
    }

    /// Where `ray` lands in the photo; `None` if the table does not cover it (beyond
    /// [`Table::max_phi_deg`], or outside the image).
    pub fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        self.pixel_and_plane(ray).map(|(pixel, _)| pixel)
    }

    /// [`Table::pixel`], and the ray's azimuthal-plane point ([`Ray::azimuthal`]) with it.
    pub(crate) fn pixel_and_plane(&self, ray: Ray) -> Option<(Point2<f64>, [f64; 2])> {
        // NaN and negative angles are no rays (a negative phi would reflect to the opposite
        // azimuth).
        if !(0.0..=self.model.max_phi_rad).contains(&ray.phi_rad) || !ray.theta_rad.is_finite() {
            return None;
        }
        let p = ray.azimuthal();
        if self.model.phi_limit.as_ref().is_some_and(|l| !l.covers(p)) {
            return None;
        }
        Some((self.pixel_at(p)?, p))
    }

    /// Where `ray` lands if the table covers its `phi`, on the image or off it.
    pub(crate) fn pixel_off_image(&self, ray: Ray) -> Option<Point2<f64>> {
        let p = ray.azimuthal();
        (ray.phi_rad >= 0.0 && self.model.covers(p))
            .then(|| self.samples_to_photo(self.model.pixel(p)))
    }

    /// Where the azimuthal-plane point `p` (`phi cos theta, phi sin theta`, radians, with
    /// `phi <= max_phi`) lands in the photo, if on the image.
    fn pixel_at(&self, p: [f64; 2]) -> Option<Point2<f64>> {
        let p = self.model.pixel(p);
        self.on_image(p).then(|| self.samples_to_photo(p))
    }

    /// [`Table::pixel`] of the ray at the azimuthal-plane point `p`; `None` if not covered.
    pub(crate) fn pixel_of_azimuthal(&self, p: [f64; 2]) -> Option<Point2<f64>> {
        self.model.covers(p).then(|| self.pixel_at(p)).flatten()
    }

    /// The largest third difference of the stored residual over the box `lo..hi` of the
    /// azimuthal plane, in the photo's pixels (see [`Roughness`]), and the grid's spacing,
    /// radians.
    pub(crate) fn roughness(&self, lo: [f64; 2], hi: [f64; 2]) -> (f64, f64) {
        let r = f64::from(self.derived.roughness.max_over(lo, hi));
        (
            r * self.scale[0].max(self.scale[1]),
            self.derived.roughness.spacing_rad(),
        )
    }

    /// At most how many of the photo's pixels one radian of the azimuthal plane spans, over
    /// the coverage.
    pub(crate) fn px_per_rad(&self) -> f64 {
        self.derived.px_per_rad * self.scale[0].max(self.scale[1])
    }

    /// The ray that the photo's pixel `pixel` saw; `None` if no covered ray lands there.
    pub fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        let target = self.photo_to_samples(pixel);
        if !(target.x.is_finite() && target.y.is_finite() && self.on_image(target)) {
            return None;
        }
        let base = &self.model.base;
        // Start from the base model's linear part, refine on the base model, then on the table.
        let origin = base.pixel([0.0, 0.0]);
        let start = newton(
            |p| base.pixel(p),
            target,
            linear_guess(base, origin, target),
        )?;
        let solution = newton(|p| self.model.pixel(p), target, start)?;
        self.model
            .covers(solution)
            .then(|| Ray::from_azimuthal(solution))
    }

    fn samples_to_photo(&self, p: Point2<f64>) -> Point2<f64> {
        Point2::new(
            (p.x + 0.5) * self.scale[0] - 0.5,
            (p.y + 0.5) * self.scale[1] - 0.5,
        )
    }

    fn photo_to_samples(&self, p: Point2<f64>) -> Point2<f64> {
        Point2::new(
            (p.x + 0.5) / self.scale[0] - 0.5,
            (p.y + 0.5) / self.scale[1] - 0.5,
        )
    }

    /// Whether a pixel of the samples' frame is on the image (always, if its size is unknown).
    fn on_image(&self, p: Point2<f64>) -> bool {
        self.model.image_size.is_none_or(|s| s.contains(p))
    }
}

fn linear_guess(base: &BaseModel, origin: Point2<f64>, target: Point2<f64>) -> [f64; 2] {
    let j = jacobian(|p| base.pixel(p), [0.0, 0.0]);
    match j.try_inverse() {
        Some(inv) => {
            let d = inv * (target - origin);
            [d.x, d.y]
        }
        None => [0.0, 0.0],
    }
}

/// Damped Newton iteration for `f(p) = target`; `None` if it does not converge to within
/// a micro-pixel.
fn newton(
    mut f: impl FnMut([f64; 2]) -> Point2<f64>,
    target: Point2<f64>,
    start: [f64; 2],
) -> Option<[f64; 2]> {
    const TOLERANCE_PX: f64 = 1e-6;
    let mut p = start;
    let mut error: Vector2<f64> = target - f(p);
    for _ in 0..60 {
        if error.norm() < TOLERANCE_PX {
            return Some(p);
        }
        let step = jacobian(&mut f, p).try_inverse()? * error;
        let mut t = 1.0;
        loop {
            let candidate = [p[0] + t * step.x, p[1] + t * step.y];
            // Stay within a turn of the axis: beyond that the plane wraps round.
            if candidate[0].hypot(candidate[1]) < std::f64::consts::PI {
                let e = target - f(candidate);
                if e.norm() < error.norm() {
                    p = candidate;
                    error = e;
                    break;
                }
            }
            t *= 0.5;
            if t < 1e-6 {
                return None;
            }
        }
    }
    (error.norm() < TOLERANCE_PX).then_some(p)
}

/// The largest Frobenius norm of the table's Jacobian over its coverage (an upper bound of how
/// far a step in the azimuthal plane moves the pixel), samples' pixels per radian, with a
/// quarter more for what falls between the points it is measured at.
fn largest_jacobian(model: &Model) -> f64 {
    let mut largest = 0f64;
    for a in 0..=32 {
        let phi = model.max_phi_rad * f64::from(a) / 32.0;
        for b in 0..72 {
            let theta = f64::from(b) * 5f64.to_radians();
            let j = jacobian(|p| model.pixel(p), [phi * theta.cos(), phi * theta.sin()]);
            largest = largest.max(j.norm());
        }
    }
    1.25 * largest
}

/// The largest `phi <= wanted` up to which the fit does not fold over (its Jacobian keeps the
/// sign it has at the axis), checked beyond the outermost sample where the base model
/// extrapolates alone.
fn fold_free_limit(base: &BaseModel, outermost_rad: f64, wanted_rad: f64) -> f64 {
    let sign = base.jacobian_det([0.0, 0.0]).signum();
    let step = 0.25f64.to_radians();
    let mut phi = outermost_rad;
    while phi < wanted_rad {
        let next = (phi + step).min(wanted_rad);
        let folds = (0..360).any(|k| {
            let theta = f64::from(k).to_radians();
            let p = [next * theta.cos(), next * theta.sin()];
            base.jacobian_det(p) * sign <= 0.0
        });
        if folds {
            return phi;
        }
        phi = next;
    }
    wanted_rad
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    const FC_E8: &str = include_str!("../../../../assets/fc-e8-samples.csv");
    const SAMYANG: &str = include_str!("../../../../assets/samyang-12mm/samples.csv");

    fn table(text: &str) -> Table {
        Table::from_samples(&Samples::parse(text).unwrap(), &TableOptions::default()).unwrap()
    }

    /// The table through every sample it keeps ([`Smoothing::Off`]).
    fn unsmoothed(text: &str) -> Table {
        let options = TableOptions {
            smoothing: Smoothing::Off,
            ..Default::default()
        };
        Table::from_samples(&Samples::parse(text).unwrap(), &options).unwrap()
    }

    /// The stored table against the natural-neighbour fit it samples (smoothed as the table
    /// was), over the covered field: (RMS, max) of the distance, pixels, on a polar grid of rays
    /// every 0.1 degree of phi and 0.5 of theta.
    fn grid_error(t: &Table) -> (f64, f64) {
        let m = t.model();
        let fit = m.fit();
        assert_eq!(fit.base, m.base);
        let mut query = fit.query();
        let (mut sum, mut max, mut n) = (0.0, 0f64, 0);
        let phis = (m.max_phi_rad.to_degrees() * 10.0).floor() as usize;
        for a in 0..=phis {
            for b in 0..720 {
                let ray = Ray::from_degrees(a as f64 / 10.0, b as f64 / 2.0);
                if t.pixel(ray).is_none() {
                    continue;
                }
                let p = ray.azimuthal();
                let e = (m.pixel(p) - query.pixel(p)).norm();
                sum += e * e;
                max = max.max(e);
                n += 1;
            }
        }
        ((sum / n as f64).sqrt(), max)
    }

    /// The stored table against the natural-neighbour fit at many points: 400,000 at random
    /// over the covered field and 48 round every kept sample, within a degree of it, and along
    /// both sides of the samples' hull: (RMS, max, where the max is).
    pub(crate) fn dense_error(t: &Table) -> (f64, f64, [f64; 2]) {
        let m = t.model();
        let fit = m.fit();
        let mut points: Vec<[f64; 2]> = Vec::new();
        let mut state = 987654321u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let r = m.max_phi_rad;
        while points.len() < 400_000 {
            let p = [(2.0 * uniform() - 1.0) * r, (2.0 * uniform() - 1.0) * r];
            points.push(p);
        }
        for s in &m.kept {
            let [u, v] = s.ray.azimuthal();
            for k in 0..48 {
                let radius =
                    (0.05 + 0.95 * uniform()).to_radians() * if k % 3 == 0 { 0.2 } else { 1.0 };
                let a = std::f64::consts::TAU * uniform();
                points.push([u + radius * a.cos(), v + radius * a.sin()]);
            }
        }
        let hull = fit.residual.hull();
        for (a, b) in hull.iter().zip(hull.iter().cycle().skip(1)) {
            let d = [b[0] - a[0], b[1] - a[1]];
            let len = d[0].hypot(d[1]);
            if len == 0.0 {
                continue;
            }
            let out = [d[1] / len, -d[0] / len];
            for _ in 0..(len / 2e-4) as usize {
                let t = uniform();
                let o = (uniform() - 0.5) * 0.02;
                points.push([a[0] + t * d[0] + o * out[0], a[1] + t * d[1] + o * out[1]]);
            }
        }
        points.retain(|p| t.pixel_of_azimuthal(*p).is_some());
        let errors = crate::parallel::map_range(points.len().div_ceil(1000), |c| {
            let mut q = fit.query();
            points[c * 1000..((c + 1) * 1000).min(points.len())]
                .iter()
                .map(|p| ((m.pixel(*p) - q.pixel(*p)).norm(), *p))
                .collect::<Vec<_>>()
        });
        let (mut sum, mut max, mut at, mut n) = (0.0, 0f64, [0.0; 2], 0);
        for (e, p) in errors.into_iter().flatten() {
            sum += e * e;
            n += 1;
            if e > max {
                max = e;
                at = p;
            }
        }
        ((sum / n as f64).sqrt(), max, at)
    }

    /// The table's contract: the stored residual is within 0.002 px RMS and 0.01 px at most of
    /// the natural-neighbour fit over the covered field: on a polar grid of rays, and at points
    /// at random, round every sample and along both sides of the samples' hull. And the
    /// refinement that holds it to that makes a `.lut` of at most half a megabyte.
    #[test]
    fn the_stored_table_follows_the_natural_neighbour_fit() {
        for (name, text) in [("fc-e8", FC_E8), ("samyang", SAMYANG)] {
            let t = table(text);
            let (rms, max) = grid_error(&t);
            assert!(
                rms <= 0.002 && max <= 0.01,
                "{name}: RMS {rms} px, max {max} px"
            );
            let (rms, max, at) = dense_error(&t);
            assert!(
                rms <= 0.002 && max <= 0.01,
                "{name}: RMS {rms} px, max {max} px at {at:?}"
            );
            let bytes = t.to_bytes().len();
            assert!(bytes <= 500_000, "{name}: {bytes} bytes");
        }
    }

    /// Exact samples of a lens in the base model's span leave no residual: the coarse grid
    /// follows it, unrefined.
    #[test]
    fn a_residual_free_table_is_not_refined() {
        let t = crate::map::tests::equidistant();
        assert_eq!(t.model().residual.tiles.depth(), 0);
        let (rms, max) = grid_error(&t);
        assert!(rms <= 1e-6 && max <= 1e-5, "RMS {rms} px, max {max} px");
    }

    /// Prints what the stored residual's refinement takes and gives on the shipped tables
    /// (`BENCHMARKS.md`, "The stored table"): `cargo test --release -p lut-core --lib
    /// measure_refinement -- --ignored --nocapture`.
    #[test]
    #[ignore = "a measurement, not a test"]
    #[allow(clippy::print_stderr)]
    fn measure_refinement() {
        for (name, text) in [("fc-e8", FC_E8), ("samyang", SAMYANG)] {
            let samples = Samples::parse(text).unwrap();
            let t = table(text);
            let m = t.model();
            let fit = m.fit();
            let cover = m.coverage();
            let mut times = Vec::new();
            let mut stats = None;
            for _ in 0..5 {
                let start = std::time::Instant::now();
                stats = Some(refine::stored_residual(&fit, &cover).unwrap().1);
                times.push(start.elapsed().as_secs_f64());
            }
            times.sort_by(f64::total_cmp);
            let start = std::time::Instant::now();
            let _ = Table::from_samples(&samples, &TableOptions::default()).unwrap();
            let whole = start.elapsed();
            let (rms, max) = grid_error(&t);
            let (drms, dmax, at) = dense_error(&t);
            eprintln!(
                "{name}: {stats:?}; residual {:.1} ms (median of 5), whole build {whole:?}; \
                 error against the fit RMS {rms:.2e} max {max:.2e} px, dense RMS {drms:.2e} \
                 max {dmax:.2e} at {at:?}; {} bytes",
                times[2] * 1e3,
                t.to_bytes().len()
            );
        }
    }

    /// A lookup reads the deepest tile's merged block: the same spline as the coarse grid plus
    /// every level's correction, to the rounding of `f32` coefficients.
    #[test]
    fn merged_blocks_are_the_sum_of_the_levels() {
        for text in [FC_E8, SAMYANG] {
            let t = table(text);
            let stored = &t.model().residual;
            assert!(stored.tiles.depth() >= 4);
            let max_phi = t.max_phi_deg().to_radians();
            let (mut worst, mut refined) = (0f64, 0);
            for k in 0..200_000u32 {
                // A low-discrepancy spiral over the disc of the coverage.
                let r = max_phi * (f64::from(k) / 200_000.0).sqrt();
                let a = f64::from(k) * 2.399_963_229_728_653;
                let p = [r * a.cos(), r * a.sin()];
                let (merged, summed) = (stored.residual(p), stored.summed_residual(p));
                worst = worst.max((merged[0] - summed[0]).hypot(merged[1] - summed[1]));
                refined += usize::from(stored.tiles.deepest(stored.grid_coordinates(p)).is_some());
            }
            assert!(refined > 10_000, "{refined} points in tiles");
            assert!(worst < 1e-5, "{worst} px");
        }
    }

    /// Prints where a build's time goes on the shipped tables (`BENCHMARKS.md`, "The stored
    /// table"): `RAYON_NUM_THREADS=1 cargo test --release -p lut-core --lib
    /// measure_build_stages -- --ignored --nocapture`; medians of 7.
    #[test]
    #[ignore = "a measurement; prints timings"]
    #[allow(clippy::print_stderr)]
    fn measure_build_stages() {
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2] * 1e3
        };
        for (name, text) in [("fc-e8", FC_E8), ("samyang", SAMYANG)] {
            let samples = Samples::parse(text).unwrap();
            let mut times: [Vec<f64>; 5] = Default::default();
            for _ in 0..7 {
                let start = std::time::Instant::now();
                let screening = outliers::screen(&samples);
                times[0].push(start.elapsed().as_secs_f64());
                let start = std::time::Instant::now();
                let t = Table::from_samples(
                    &samples,
                    &TableOptions {
                        outliers: OutlierPolicy::Keep,
                        ..TableOptions::default()
                    },
                )
                .unwrap();
                times[1].push(start.elapsed().as_secs_f64());
                let m = t.model();
                let start = std::time::Instant::now();
                let fit = m.fit();
                times[2].push(start.elapsed().as_secs_f64());
                let start = std::time::Instant::now();
                let _ = refine::stored_residual(&fit, &m.coverage()).unwrap();
                times[3].push(start.elapsed().as_secs_f64());
                let start = std::time::Instant::now();
                let _ = Table::from_samples(&samples, &TableOptions::default()).unwrap();
                times[4].push(start.elapsed().as_secs_f64());
                assert!(screening.outliers.len() < samples.len());
            }
            let [screen, kept, fit, residual, whole] = times.map(median);
            eprintln!(
                "{name}: screening {screen:.1} ms; a build of the samples unscreened {kept:.1} ms \
                 (its fit {fit:.1} ms, its stored residual {residual:.1} ms); the whole build \
                 {whole:.1} ms"
            );
        }
    }

    #[test]
    fn passes_through_every_kept_sample() {
        for text in [FC_E8, SAMYANG] {
            let t = unsmoothed(text);
            for s in t.samples() {
                let p = t.pixel(s.ray).expect("a sample is covered");
                assert!(
                    (p - s.pixel).norm() <= 0.01,
                    "line {:?}: {p} vs {}",
                    s.line,
                    s.pixel
                );
            }
        }
    }

    #[test]
    fn continuous_across_the_seam_and_at_the_pole() {
        let t = table(FC_E8);
        let eps = 1e-7;
        for phi_deg in [0.5, 5.0, 10.0, 37.0, 60.0, 89.0] {
            let phi = f64::to_radians(phi_deg);
            let below = t
                .pixel(Ray::from_radians(phi, std::f64::consts::TAU - eps))
                .unwrap();
            let above = t.pixel(Ray::from_radians(phi, eps)).unwrap();
            assert!(
                (below - above).norm() < 1e-4,
                "seam at phi {phi_deg}: {below} vs {above}"
            );
        }
        let axis = t.pixel(Ray::from_degrees(0.0, 0.0)).unwrap();
        for k in 0..36 {
            let near = t
                .pixel(Ray::from_radians(1e-7, f64::from(k) * 10f64.to_radians()))
                .unwrap();
            assert!(
                (near - axis).norm() < 1e-4,
                "pole, theta {}: {near} vs {axis}",
                k * 10
            );
        }
        // No wedge: along a circle, neighbouring pixels 0.1 deg apart stay close together
        // everywhere, the seam included.
        let ring: Vec<_> = (0..=3600)
            .map(|k| {
                t.pixel(Ray::from_degrees(45.0, f64::from(k) / 10.0))
                    .unwrap()
            })
            .collect();
        let steps: Vec<f64> = ring.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let max_step = steps.iter().copied().fold(0.0, f64::max);
        assert!(
            max_step < 0.5,
            "largest step along phi = 45 deg: {max_step} px"
        );
    }

    #[test]
    fn rays_it_cannot_see_have_no_pixel() {
        let t = table(FC_E8);
        assert!((t.max_phi_deg() - 95.0).abs() < 1e-9);
        assert!(t.pixel(Ray::from_degrees(96.0, 180.0)).is_none());
        // Beyond the outermost ring but inside the image: covered by extrapolation.
        assert!(t.pixel(Ray::from_degrees(91.0, 135.0)).is_some());
        // Off the 400x400 image.
        assert!(t.pixel(Ray::from_degrees(94.0, 0.0)).is_none());
        let stated = Table::from_samples(
            &Samples::parse(FC_E8).unwrap(),
            &TableOptions {
                max_phi_deg: Some(91.5),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(stated.pixel(Ray::from_degrees(91.0, 135.0)).is_some());
        assert!(stated.pixel(Ray::from_degrees(92.0, 135.0)).is_none());
        let e = Table::from_samples(
            &Samples::parse(FC_E8).unwrap(),
            &TableOptions {
                max_phi_deg: Some(180.0),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("outside (0, 180)"), "{e}");
        let e = Table::from_samples(
            &Samples::parse(FC_E8).unwrap(),
            &TableOptions {
                max_phi_deg: Some(80.0),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "the stated max phi, 80 deg, is below the outermost sample (phi 90 deg): the table must cover the samples it keeps"
        );
        // Negative or NaN angles are no rays.
        let negative = Ray {
            phi_rad: -0.1,
            theta_rad: 0.0,
        };
        assert!(t.pixel(negative).is_none());
        let nan = Ray {
            phi_rad: 0.1,
            theta_rad: f64::NAN,
        };
        assert!(t.pixel(nan).is_none());
    }

    #[test]
    fn inverse_lookup_round_trips() {
        let t = table(SAMYANG);
        for (x, y) in [
            (360.0, 239.0),
            (10.0, 10.0),
            (700.0, 470.0),
            (100.5, 300.25),
            (721.4, 0.0),
        ] {
            let p = Point2::new(x, y);
            let ray = t.ray(p).unwrap_or_else(|| panic!("no ray for {p}"));
            let back = t.pixel(ray).unwrap();
            assert!((back - p).norm() < 1e-5, "{p} -> {ray:?} -> {back}");
        }
        assert!(t.ray(Point2::new(-3.0, 10.0)).is_none());
    }

    #[test]
    fn inverse_lookup_finds_every_covered_ray_of_the_measured_tables() {
        for text in [FC_E8, SAMYANG] {
            let t = table(text);
            let mut covered = 0;
            for phi in 0..=95 {
                for theta in (0..360).step_by(5) {
                    let ray = Ray::from_degrees(f64::from(phi), f64::from(theta));
                    let Some(p) = t.pixel(ray) else { continue };
                    covered += 1;
                    let back = t.ray(p).unwrap_or_else(|| panic!("{ray:?} -> {p} -> none"));
                    assert!(back.angle_to(&ray) < 1e-6, "{ray:?} -> {p} -> {back:?}");
                }
            }
            assert!(covered > 3000, "{covered}");
        }
    }

    #[test]
    fn scales_to_photos_of_the_same_aspect_ratio() {
        let t = table(FC_E8);
        let big = t.for_image_size(1200, 1200).unwrap();
        assert_eq!(big.image_size(), Some(ImageSize::new(1200, 1200)));
        let ray = Ray::from_degrees(40.0, 100.0);
        let (small, large) = (t.pixel(ray).unwrap(), big.pixel(ray).unwrap());
        assert!((large.x - ((small.x + 0.5) * 3.0 - 0.5)).abs() < 1e-9);
        assert!((large.y - ((small.y + 0.5) * 3.0 - 0.5)).abs() < 1e-9);
        let back = big.ray(large).unwrap();
        assert!(back.angle_to(&ray) < 1e-9);
        let e = t.for_image_size(1600, 1200).unwrap_err().to_string();
        assert!(e.contains("1600x1200") && e.contains("400x400"), "{e}");
        // The Samyang samples were read on a 0.12 copy of a 6016x4016 frame.
        let s = table(SAMYANG);
        assert!(s.for_image_size(6016, 4016).is_ok());
        assert!(s.for_image_size(6016, 4100).is_err());
    }

    #[test]
    fn lut_bytes_round_trip() {
        let t = table(FC_E8);
        let bytes = t.to_bytes();
        let back = Table::from_bytes(&bytes).unwrap();
        assert_eq!(back.samples(), t.samples());
        assert_eq!(back.excluded(), t.excluded());
        assert_eq!(back.max_phi_deg(), t.max_phi_deg());
        for k in 0..200 {
            let ray = Ray::from_degrees(f64::from(k % 93), f64::from(k * 37 % 360));
            assert_eq!(back.pixel(ray), t.pixel(ray), "ray {ray:?}");
        }
    }

    /// The bytes of a version-1 `.lut` of `t`: no grid, the residual rebuilt on loading.
    fn version_1_bytes(t: &Table) -> Vec<u8> {
        let m = t.model();
        let mut p = Vec::new();
        let size = m.image_size.expect("a declared size");
        p.push(1u8);
        p.extend_from_slice(&size.width.to_le_bytes());
        p.extend_from_slice(&size.height.to_le_bytes());
        p.extend_from_slice(&m.max_phi_rad.to_le_bytes());
        let (cx, cy) = m.base.coefficients();
        p.extend_from_slice(&(cx.len() as u32).to_le_bytes());
        cx.iter()
            .chain(cy)
            .for_each(|c| p.extend_from_slice(&c.to_le_bytes()));
        for set in [&m.kept, &m.excluded] {
            p.extend_from_slice(&(set.len() as u32).to_le_bytes());
            for s in set.iter() {
                for v in [s.ray.phi_rad, s.ray.theta_rad, s.pixel.x, s.pixel.y] {
                    p.extend_from_slice(&v.to_le_bytes());
                }
                p.extend_from_slice(&s.line.map_or(0u32, |l| l as u32).to_le_bytes());
            }
        }
        framed(1, &p)
    }

    /// A `.lut` file of `version` around `payload`: magic, version, length, payload, CRC-32.
    fn framed(version: u32, payload: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&version.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(payload);
        out.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
        out
    }

    /// `.lut` bytes whose payload was changed, with its checksum made right again (so that the
    /// decoder, not the checksum, meets the change).
    fn with_crc(mut b: Vec<u8>) -> Vec<u8> {
        let end = b.len() - 4;
        let crc = crc32fast::hash(&b[20..end]);
        b[end..].copy_from_slice(&crc.to_le_bytes());
        b
    }

    #[test]
    fn version_1_files_are_converted_on_loading() {
        // Version 1 had no smoothing: its tables pass through their samples.
        let t = unsmoothed(FC_E8);
        let old = Table::from_bytes(&version_1_bytes(&t)).unwrap();
        assert_eq!(old.samples(), t.samples());
        assert_eq!(old.excluded(), t.excluded());
        // The same samples and base model make the same grid, so the same answers.
        assert_eq!(old.model().residual, t.model().residual);
        for k in 0..200 {
            let ray = Ray::from_degrees(f64::from(k % 93), f64::from(k * 37 % 360));
            assert_eq!(old.pixel(ray), t.pixel(ray), "ray {ray:?}");
        }
        // Saved again, it is a file of the current version.
        assert_eq!(old.to_bytes()[8..12], file::FORMAT_VERSION.to_le_bytes());
        assert_eq!(old.to_bytes(), t.to_bytes());
    }

    #[test]
    fn damaged_lut_bytes_are_refused() {
        let bytes = table(FC_E8).to_bytes();
        let err = |b: &[u8]| Table::from_bytes(b).unwrap_err().to_string();
        let mut flipped = bytes.clone();
        flipped[100] ^= 0x40;
        assert!(
            err(&flipped).contains("damaged: checksum"),
            "{}",
            err(&flipped)
        );
        assert!(
            err(&bytes[..bytes.len() - 10]).contains("truncated"),
            "{}",
            err(&bytes[..bytes.len() - 10])
        );
        assert!(err(&bytes[..12]).contains("truncated"));
        assert!(err(b"\x89PNG\r\n\x1a\n rest of a picture").contains("signature"));
        assert!(err(b"").contains("signature"));
        let mut newer = bytes.clone();
        newer[8] = 5;
        assert!(err(&newer).contains("format version 5"), "{}", err(&newer));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(err(&longer).contains("trailing"), "{}", err(&longer));
        // Damage inside a payload whose checksum matches is refused with the byte it is at.
        let coefficients = t_coefficient_count(&bytes);
        // The grid's node count (after flag, size, max phi, limit flag, count and coefficients).
        let nodes_at = 20 + 1 + 16 + 8 + 1 + 4 + 16 * coefficients;
        let mut b = bytes.clone();
        b[nodes_at..nodes_at + 4].copy_from_slice(&5000u32.to_le_bytes());
        let e = err(&with_crc(b));
        assert!(
            e.contains(&format!("at byte {nodes_at}: a residual grid of 5000x5000")),
            "{e}"
        );
        let mut b = bytes.clone();
        let first_value = nodes_at + 4 + 8;
        b[first_value..first_value + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        let e = err(&with_crc(b));
        assert!(
            e.contains(&format!("at byte {}", nodes_at + 4 + 8)) && e.contains("node 0"),
            "{e}"
        );
        let mut b = bytes.clone();
        b[20] = 7;
        let e = err(&with_crc(b));
        assert!(e.contains("at byte 20: image-size flag 7"), "{e}");
        let mut b = bytes.clone();
        b[20 + 1 + 16 + 8] = 2;
        let e = err(&with_crc(b));
        assert!(e.contains("at byte 45: phi-limit flag 2"), "{e}");
    }

    /// `.lut` bytes of `t` as version 3 wrote them: its coarse grid was the whole stored
    /// residual (the refinement's tile count and tiles are left out).
    fn version_3_bytes(t: &Table) -> Vec<u8> {
        let bytes = t.to_bytes();
        let m = t.model();
        let limit = if m.phi_limit.is_some() { 8 * 360 } else { 0 };
        let grid = &m.residual.grid;
        let tiles_at = 20
            + 1
            + 16
            + 8
            + 1
            + limit
            + 4
            + 16 * m.base.coefficients().0.len()
            + 4
            + 8
            + 8 * grid.nodes() * grid.nodes();
        // The tiles, and the exact flag after them.
        let tiles_len = 4 + m.residual.tiles.tiles().len() * file::TILE_RECORD_LEN + 1;
        let mut p = bytes[20..tiles_at].to_vec();
        p.extend_from_slice(&bytes[tiles_at + tiles_len..bytes.len() - 4]);
        framed(3, &p)
    }

    /// `.lut` bytes of a table without a phi limit as version 2 wrote them.
    fn version_2_bytes(t: &Table) -> Vec<u8> {
        assert!(t.phi_limit().is_none());
        let bytes = version_3_bytes(t);
        let limit_flag = 20 + 1 + 16 + 8;
        let mut p = bytes[20..bytes.len() - 4].to_vec();
        p.remove(limit_flag - 20);
        framed(2, &p)
    }

    /// `t` with its refinement dropped: its coarse grid alone, as a version 2 or 3 file holds
    /// its table.
    fn coarse_only(t: &Table) -> Table {
        let m = t.model();
        Table::from_model(Model {
            kept: m.kept.clone(),
            excluded: m.excluded.clone(),
            image_size: m.image_size,
            max_phi_rad: m.max_phi_rad,
            phi_limit: m.phi_limit.clone(),
            base: m.base.clone(),
            residual: StoredResidual::coarse(m.residual.grid.clone()),
            smoothing: None,
            exact: false,
        })
    }

    /// Version 2 and 3 files load as they were: their grid is the stored residual (the B-spline
    /// of its nodes, with no refinement), and saved again they are version 4 files of the same
    /// table.
    #[test]
    fn version_2_and_3_files_load_as_they_were() {
        let t = table(FC_E8);
        assert!(t.model().residual.tiles.depth() > 0, "a refined table");
        let coarse = coarse_only(&t);
        for old in [version_2_bytes(&t), version_3_bytes(&t)] {
            let old = Table::from_bytes(&old).unwrap();
            assert_eq!(old.model().residual.tiles.depth(), 0);
            assert_eq!(old.to_bytes(), coarse.to_bytes());
            for k in 0..200 {
                let ray = Ray::from_degrees(f64::from(k % 93), f64::from(k * 37 % 360));
                let Some((pixel, p)) = old.pixel_and_plane(ray) else {
                    continue;
                };
                let r = t.model().residual.grid.residual(p);
                let expected = t.model().base.pixel(p) + Vector2::new(r[0], r[1]);
                assert_eq!(pixel, expected, "ray {ray:?}");
            }
        }
        // A version 3 file with a phi limit too.
        let limited = limited_table();
        let old = Table::from_bytes(&version_3_bytes(&limited)).unwrap();
        assert_eq!(old.phi_limit(), limited.phi_limit());
        assert_eq!(old.to_bytes(), coarse_only(&limited).to_bytes());
    }

    /// The FC-E8's samples out to 45 degrees, and a limit that dips to 37 degrees towards
    /// theta = 90 (some of the samples lie beyond it).
    fn samples_to_45_and_a_limit() -> (Samples, PhiLimit) {
        let samples = Samples::parse(FC_E8)
            .unwrap()
            .as_slice()
            .iter()
            .filter(|s| s.ray.phi_deg() <= 45.0)
            .copied()
            .collect();
        let samples = Samples::new(samples, Some(ImageSize::new(400, 400))).unwrap();
        let limit =
            PhiLimit::from_fn(|t| (45.0 - 8.0 * t.sin().max(0.0).powi(8)).to_radians()).unwrap();
        (samples, limit)
    }

    /// [`samples_to_45_and_a_limit`] with the samples beyond the limit left out and the limit
    /// theirs, and the limit itself.
    fn limited_samples() -> (Samples, PhiLimit) {
        let (samples, limit) = samples_to_45_and_a_limit();
        let kept: Vec<Sample> = samples
            .as_slice()
            .iter()
            .filter(|s| limit.admits(s.ray))
            .copied()
            .collect();
        let samples = Samples::new(kept, samples.image_size())
            .unwrap()
            .with_phi_limit(limit.clone())
            .unwrap();
        (samples, limit)
    }

    fn limited_table() -> Table {
        Table::from_samples(&limited_samples().0, &TableOptions::default()).unwrap()
    }

    #[test]
    fn a_phi_limit_is_kept_in_the_file_and_covers_no_ray_beyond_it() {
        // A limit that dips to 37 degrees towards theta = 90 on samples out to 45.
        let (samples, limit) = samples_to_45_and_a_limit();
        let far = samples
            .as_slice()
            .iter()
            .filter(|s| !limit.admits(s.ray))
            .count();
        assert!(far > 0, "some samples lie beyond the limit");
        let e = samples.clone().with_phi_limit(limit.clone()).unwrap_err();
        assert!(e.to_string().contains("beyond the phi limit"), "{e}");
        let (samples, _) = limited_samples();
        let t = Table::from_samples(&samples, &TableOptions::default()).unwrap();
        // Kept as the samples gave it, the coverage within it and max phi.
        assert_eq!(t.phi_limit(), Some(&limit));
        assert!(t.max_phi_deg() <= limit.max_rad().to_degrees() + 1e-9);
        let at = |phi: f64, theta: f64| t.pixel(Ray::from_degrees(phi, theta));
        assert!(at(40.0, 0.0).is_some() && at(40.0, 270.0).is_some());
        assert!(at(38.0, 90.0).is_none() && at(36.0, 90.0).is_some());
        // Its inverse refuses the pixels beyond the limit too.
        let beyond = t.model().pixel(Ray::from_degrees(39.0, 90.0).azimuthal());
        assert!(t.ray(beyond).is_none());
        // Saved and loaded, it answers the same, and a damaged limit is refused by offset.
        let bytes = t.to_bytes();
        let loaded = Table::from_bytes(&bytes).unwrap();
        assert_eq!(loaded.phi_limit(), t.phi_limit());
        assert_eq!(loaded.to_bytes(), bytes);
        let mut b = bytes.clone();
        let first = 20 + 1 + 16 + 8 + 1;
        b[first..first + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        let e = Table::from_bytes(&with_crc(b)).unwrap_err().to_string();
        assert!(
            e.contains(&format!("at byte {first}")) && e.contains("phi limit"),
            "{e}"
        );
    }

    /// The number of base-model coefficients per axis in `.lut` bytes.
    fn t_coefficient_count(bytes: &[u8]) -> usize {
        let at = 20 + 1 + 16 + 8 + 1;
        u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize
    }
}
