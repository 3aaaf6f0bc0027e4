//! The relation-mapping table: ray -> pixel for one lens, built from measured samples.

use crate::base_model::{BaseModel, jacobian};
use crate::error::{Error, Result};
use crate::fit::{Fit, FitQuery};
use crate::outliers;
use crate::ray::Ray;
use crate::report::CheckReport;
use crate::samples::{ImageSize, Sample, Samples};
use nalgebra::{Point2, Vector2};
use std::sync::Arc;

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
    /// sample's `phi` plus [`DEFAULT_EXTRAPOLATION_DEG`].
    pub max_phi_deg: Option<f64>,
}

impl TableOptions {
    /// Checks the options on their own (the build checks them against the samples too).
    pub fn check(&self) -> Result<()> {
        match self.max_phi_deg {
            Some(deg) if !(deg > 0.0 && deg < 180.0) => Err(Error::InvalidParameter(format!(
                "max phi {deg} deg is outside (0, 180)"
            ))),
            _ => Ok(()),
        }
    }
}

/// A lens' relation-mapping table: answers where a ray lands in the photo, and which ray a
/// pixel saw.
///
/// The table is a smooth base model fitted to the samples plus the natural-neighbour
/// interpolation of what the base model leaves (see `ARCHITECTURE.md`). It passes through every
/// sample it keeps. It covers the rays with `phi` up to [`Table::max_phi_deg`] that land inside
/// the image (when the samples declare its size); beyond the samples' convex hull the base model
/// extrapolates, with the residual held at its value on the hull.
///
/// Cloning is cheap: clones share the fitted model.
#[derive(Debug, Clone)]
pub struct Table {
    model: Arc<Model>,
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
    pub(crate) fit: Fit,
}

impl Table {
    /// Builds the table from samples, screening them for outliers first unless
    /// `options.outliers` says to keep them.
    pub fn from_samples(samples: &Samples, options: &TableOptions) -> Result<Self> {
        options.check()?;
        let outliers = match options.outliers {
            OutlierPolicy::Exclude => outliers::screen(samples.as_slice()).outliers,
            OutlierPolicy::Keep => Vec::new(),
        };
        Self::build(samples, &outliers, options)
    }

    /// Builds the table from samples whose outliers a [`CheckReport`] of the same samples has
    /// already found, so the screening is not run twice.
    pub fn from_report(
        samples: &Samples,
        report: &CheckReport,
        options: &TableOptions,
    ) -> Result<Self> {
        options.check()?;
        let same = report.samples.len() == samples.len()
            && report
                .samples
                .iter()
                .zip(samples.as_slice())
                .all(|(check, sample)| check.sample == *sample);
        if !same {
            return Err(Error::InvalidParameter(
                "the report is of other samples than the ones given".into(),
            ));
        }
        let outliers: Vec<usize> = match options.outliers {
            OutlierPolicy::Exclude => (0..samples.len())
                .filter(|&i| report.samples[i].outlier)
                .collect(),
            OutlierPolicy::Keep => Vec::new(),
        };
        Self::build(samples, &outliers, options)
    }

    fn build(samples: &Samples, excluded_idx: &[usize], options: &TableOptions) -> Result<Self> {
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
        let kept = Samples::new(kept, samples.image_size())?
            .as_slice()
            .to_vec();
        let fit = Fit::new(&kept)?;
        let outermost = kept.iter().map(|s| s.ray.phi_rad).fold(0.0, f64::max);
        let max_phi_rad = match options.max_phi_deg {
            Some(deg) => deg.to_radians(),
            None => (outermost + DEFAULT_EXTRAPOLATION_DEG.to_radians()).min(179f64.to_radians()),
        };
        if max_phi_rad < outermost {
            return Err(Error::InvalidParameter(format!(
                "the stated max phi, {} deg, is below the outermost sample (phi {} deg): the \
                 table must cover the samples it keeps",
                options.max_phi_deg.unwrap_or(max_phi_rad.to_degrees()),
                (outermost.to_degrees() * 1e6).round() / 1e6
            )));
        }
        let max_phi_rad = fold_free_limit(&fit, outermost, max_phi_rad);
        Ok(Self::from_model(Model {
            kept,
            excluded,
            image_size: samples.image_size(),
            max_phi_rad,
            fit,
        }))
    }

    pub(crate) fn from_model(model: Model) -> Self {
        Table {
            model: Arc::new(model),
            scale: [1.0, 1.0],
        }
    }

    pub(crate) fn model(&self) -> &Model {
        &self.model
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
                "the photo is {width}x{height} (aspect ratio {:.4}) but the table's samples were \
                 read on a {base} image (aspect ratio {:.4}); a table applies only to photos of \
                 the same aspect ratio",
                f64::from(width) / f64::from(height),
                base.width / base.height
            )));
        }
        Ok(Table {
            model: Arc::clone(&self.model),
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

    /// The samples the table passes through, in the samples' own pixel frame.
    pub fn samples(&self) -> &[Sample] {
        &self.model.kept
    }

    /// The samples left out as outliers, in the samples' own pixel frame.
    pub fn excluded(&self) -> &[Sample] {
        &self.model.excluded
    }

    /// Where `ray` lands in the photo; `None` if the table does not cover it (beyond
    /// [`Table::max_phi_deg`], or outside the image).
    ///
    /// For many queries, [`Table::lookup`] reuses scratch space.
    pub fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        self.lookup().pixel(ray)
    }

    /// The ray that the photo's pixel `pixel` saw; `None` if no covered ray lands there.
    pub fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        self.lookup().ray(pixel)
    }

    /// A handle for many queries on one thread.
    pub fn lookup(&self) -> Lookup<'_> {
        Lookup {
            table: self,
            query: self.model.fit.query(),
        }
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

/// Table queries with reusable scratch space (one per thread; see [`Table::lookup`]).
pub struct Lookup<'a> {
    table: &'a Table,
    query: FitQuery<'a>,
}

impl Lookup<'_> {
    /// Where `ray` lands; see [`Table::pixel`].
    pub fn pixel(&mut self, ray: Ray) -> Option<Point2<f64>> {
        // NaN and negative angles are no rays (a negative phi would reflect to the opposite
        // azimuth).
        if !(0.0..=self.table.model.max_phi_rad).contains(&ray.phi_rad)
            || !ray.theta_rad.is_finite()
        {
            return None;
        }
        let p = self.query.pixel(ray.azimuthal());
        self.table
            .on_image(p)
            .then(|| self.table.samples_to_photo(p))
    }

    /// The ray a pixel saw; see [`Table::ray`].
    pub fn ray(&mut self, pixel: Point2<f64>) -> Option<Ray> {
        let target = self.table.photo_to_samples(pixel);
        if !(target.x.is_finite() && target.y.is_finite() && self.table.on_image(target)) {
            return None;
        }
        let base = &self.table.model.fit.base;
        // Start from the base model's linear part, refine on the base model, then on the table.
        let origin = base.pixel([0.0, 0.0]);
        let start = newton(
            |p| base.pixel(p),
            target,
            linear_guess(base, origin, target),
        )?;
        let query = &mut self.query;
        let solution = newton(|p| query.pixel(p), target, start)?;
        let ray = Ray::from_azimuthal(solution);
        (ray.phi_rad <= self.table.model.max_phi_rad).then_some(ray)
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

/// The largest `phi <= wanted` up to which the fit does not fold over (its Jacobian keeps the
/// sign it has at the axis), checked beyond the outermost sample where the base model
/// extrapolates alone.
fn fold_free_limit(fit: &Fit, outermost_rad: f64, wanted_rad: f64) -> f64 {
    let sign = fit.base.jacobian_det([0.0, 0.0]).signum();
    let step = 0.25f64.to_radians();
    let mut phi = outermost_rad;
    while phi < wanted_rad {
        let next = (phi + step).min(wanted_rad);
        let folds = (0..360).any(|k| {
            let theta = f64::from(k).to_radians();
            let p = [next * theta.cos(), next * theta.sin()];
            fit.base.jacobian_det(p) * sign <= 0.0
        });
        if folds {
            return phi;
        }
        phi = next;
    }
    wanted_rad
}

#[cfg(test)]
mod tests {
    use super::*;

    const FC_E8: &str = include_str!("../../../assets/fc-e8-samples.csv");
    const SAMYANG: &str = include_str!("../../../assets/samyang-12mm/samples.csv");

    fn table(text: &str) -> Table {
        Table::from_samples(&Samples::parse(text).unwrap(), &TableOptions::default()).unwrap()
    }

    #[test]
    fn passes_through_every_kept_sample() {
        for text in [FC_E8, SAMYANG] {
            let t = table(text);
            for s in t.samples() {
                let p = t.pixel(s.ray).expect("a sample is covered");
                assert!(
                    (p - s.pixel).norm() <= 0.01,
                    "line {}: {p} vs {}",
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
        let mut lookup = t.lookup();
        for (x, y) in [
            (360.0, 239.0),
            (10.0, 10.0),
            (700.0, 470.0),
            (100.5, 300.25),
            (721.4, 0.0),
        ] {
            let p = Point2::new(x, y);
            let ray = lookup.ray(p).unwrap_or_else(|| panic!("no ray for {p}"));
            let back = lookup.pixel(ray).unwrap();
            assert!((back - p).norm() < 1e-5, "{p} -> {ray:?} -> {back}");
        }
        assert!(lookup.ray(Point2::new(-3.0, 10.0)).is_none());
    }

    #[test]
    fn inverse_lookup_finds_every_covered_ray_of_the_measured_tables() {
        for text in [FC_E8, SAMYANG] {
            let t = table(text);
            let mut lookup = t.lookup();
            let mut covered = 0;
            for phi in 0..=95 {
                for theta in (0..360).step_by(5) {
                    let ray = Ray::from_degrees(f64::from(phi), f64::from(theta));
                    let Some(p) = lookup.pixel(ray) else { continue };
                    covered += 1;
                    let back = lookup
                        .ray(p)
                        .unwrap_or_else(|| panic!("{ray:?} -> {p} -> none"));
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
        let mut v2 = bytes.clone();
        v2[8] = 2;
        assert!(err(&v2).contains("format version 2"), "{}", err(&v2));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(err(&longer).contains("trailing"), "{}", err(&longer));
    }
}
