//! The samples a lens model predicts: on a grid of rays and along the edge of what the model
//! images inside the frame ([`model_samples`]), or refined until the table built from them is
//! the model to a stated accuracy ([`faithful_samples`], checked by [`model_agreement`]).

use super::LensModel;
use crate::error::{Error, Parameter, Result};
use crate::parallel::map_range;
use crate::phi_limit::PhiLimit;
use crate::ray::Ray;
use crate::samples::{ImageSize, Sample, Samples};
use crate::table::{Fit, Table, TableOptions};
use nalgebra::Point2;
use std::cell::RefCell;
use std::collections::HashMap;

/// The grid of rays [`model_samples`] takes, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleGrid {
    /// Step between rings of constant phi, degrees (phi = 0, step, 2 step, ...).
    pub phi_step_deg: f64,
    /// Step between columns of constant theta, degrees (theta = 0, step, ... below 360).
    pub theta_step_deg: f64,
    /// The largest phi to sample, degrees; `None` for as far as the model images.
    pub max_phi_deg: Option<f64>,
}

impl Default for SampleGrid {
    fn default() -> Self {
        SampleGrid {
            phi_step_deg: 5.0,
            theta_step_deg: 10.0,
            max_phi_deg: None,
        }
    }
}

/// The step of the walks along an azimuth that look for where a model's image folds back or
/// leaves the frame (each then refined by bisection), radians (half a degree).
const FOLD_SEARCH_STEP_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// Where the orientation of a model's image next to the axis is taken, radians (0.05 deg).
const AXIS_STEP_RAD: f64 = 0.05 * std::f64::consts::PI / 180.0;

/// The largest phi at azimuth `theta_rad` up to which the model's image does not fold back:
/// its Jacobian keeps the orientation it has next to the axis (past a fold, the rays land on
/// pixels that rays before it have taken), the image moves steadily away from the axis' pixel,
/// and the model gives a pixel. A walk in steps of half a degree to the first step where one of
/// these fails, refined to about 1e-10 rad (where the orientation turns, the farthest point, or
/// the last ray the model images), so that the limit is a smooth function of the azimuth.
///
/// A radially symmetric model folds where its image stops moving away from the axis; a
/// decentred one (tangential or thin-prism terms, an OCamCalib affine part) may fold before,
/// which only the orientation shows.
pub fn unfolded_phi_rad<M: LensModel + ?Sized>(model: &M, theta_rad: f64, limit_rad: f64) -> f64 {
    let Some(axis) = model.project(Ray::from_radians(0.0, theta_rad)) else {
        return 0.0;
    };
    let pixel = |phi: f64| model.project(Ray::from_radians(phi, theta_rad));
    let distance = |phi: f64| pixel(phi).map(|p| (p - axis).norm());
    // The orientation of the image at a ray: the cross product of its derivatives along phi
    // (central differences, so that a radially symmetric model's turns exactly where its
    // image stops moving out; one-sided at the last ray a model images) and along the azimuth
    // (`at` is the ray's own pixel).
    let orientation = |phi: f64, at: Point2<f64>| -> Option<f64> {
        const STEP: f64 = 1e-7;
        let along = pixel(phi + STEP).unwrap_or(at) - pixel(phi - STEP)?;
        let across = model.project(Ray::from_radians(phi, theta_rad + STEP))? - at;
        Some(along.x * across.y - along.y * across.x)
    };
    let first = AXIS_STEP_RAD.min(limit_rad);
    let reference = pixel(first)
        .and_then(|p| orientation(first, p))
        .map_or(0.0, f64::signum);
    let turned = |phi: f64| {
        pixel(phi)
            .and_then(|p| orientation(phi, p))
            .is_none_or(|o| o * reference <= 0.0)
    };
    let (mut before, mut last_phi, mut last_distance) = (0.0, 0.0, 0.0);
    let steps = (limit_rad / FOLD_SEARCH_STEP_RAD).ceil() as usize;
    for k in 1..=steps {
        let phi = (k as f64 * FOLD_SEARCH_STEP_RAD).min(limit_rad);
        let Some(at) = pixel(phi) else {
            // The last ray imaged, between the last step and this one.
            let (mut lo, mut hi) = (last_phi, phi);
            while hi - lo > 1e-10 {
                let mid = 0.5 * (lo + hi);
                match distance(mid) {
                    Some(d) if d > last_distance => lo = mid,
                    _ => hi = mid,
                }
            }
            return lo;
        };
        let d = (at - axis).norm();
        let stopped = d.partial_cmp(&last_distance) != Some(std::cmp::Ordering::Greater);
        let turn = (reference != 0.0 && turned(phi)).then(|| {
            // The orientation turns between the last step and this one.
            let (mut lo, mut hi) = (last_phi, phi);
            while hi - lo > 1e-10 {
                let mid = 0.5 * (lo + hi);
                if turned(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            lo
        });
        // The farthest point lies between the step before the last and this one.
        let peak = stopped.then(|| farthest(|phi| distance(phi).unwrap_or(0.0), before, phi));
        match (turn, peak) {
            (Some(t), Some(p)) => return t.min(p),
            (Some(t), None) => return t,
            (None, Some(p)) => return p,
            (None, None) => {}
        }
        before = last_phi;
        last_phi = phi;
        last_distance = d;
    }
    limit_rad
}

/// Where `f`, which rises then falls on `lo..hi`, is largest (a golden-section search).
fn farthest(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let mut a = hi - INV_PHI * (hi - lo);
    let mut b = lo + INV_PHI * (hi - lo);
    let (mut fa, mut fb) = (f(a), f(b));
    while hi - lo > 1e-10 {
        if fa < fb {
            lo = a;
            a = b;
            fa = fb;
            b = lo + INV_PHI * (hi - lo);
            fb = f(b);
        } else {
            hi = b;
            b = a;
            fb = fa;
            a = hi - INV_PHI * (hi - lo);
            fa = f(a);
        }
    }
    // The near end of the interval, so that the image still grows up to the answer.
    lo
}

/// The samples a model predicts on a `grid` of rays, keeping only the rays that land inside an
/// image of `image` size and lie before the model's image folds back (see
/// [`unfolded_phi_rad`]), and along the edge of that region: at every azimuth step of the grid
/// (at most 1 degree apart) the ray farthest from the axis that still lands in the frame, before
/// the fold and `grid.max_phi_deg`. The edge is what lets a table built from them reach the
/// frame's edges and corners instead of extrapolating there. The samples declare `image` as
/// their image size, are marked [`Samples::exact`], and carry the fold (and `max_phi_deg`) as
/// their [`PhiLimit`], so that the table covers no ray beyond it.
///
/// Fails for steps that are not positive, a grid so fine that it would give more than a
/// million rays, and a model that puts fewer than three rays in the image.
pub fn model_samples<M: LensModel + ?Sized>(
    model: &M,
    image: ImageSize,
    grid: &SampleGrid,
) -> Result<Samples> {
    let SampleGrid {
        phi_step_deg,
        theta_step_deg,
        max_phi_deg,
    } = *grid;
    if !(phi_step_deg > 0.0 && theta_step_deg > 0.0 && phi_step_deg.is_finite()) {
        return Err(Error::parameter(
            Parameter::GridStep,
            format!("grid steps phi {phi_step_deg} x theta {theta_step_deg} deg must be positive"),
        ));
    }
    if let Some(m) = max_phi_deg
        && !(m > 0.0 && m <= 180.0)
    {
        return Err(Error::parameter(
            Parameter::MaxPhi,
            format!("largest phi {m} deg is outside (0, 180]"),
        ));
    }
    let limit_rad = sampling_limit_rad(model, max_phi_deg);
    let folds = Folds::new(model, limit_rad);
    let rings = (limit_rad.to_degrees() / phi_step_deg).floor() as usize + 1;
    let columns = (360.0 / theta_step_deg).ceil() as usize;
    if rings.saturating_mul(columns) > 1_000_000 {
        return Err(Error::parameter(
            Parameter::GridStep,
            format!(
                "grid steps phi {phi_step_deg} x theta {theta_step_deg} deg give more than a \
                 million rays"
            ),
        ));
    }
    let mut rows = Vec::new();
    for j in 0..columns {
        let theta_deg = j as f64 * theta_step_deg;
        if theta_deg >= 360.0 {
            break;
        }
        let unfolded = folds.at(theta_deg.to_radians());
        for i in 0..rings {
            let phi_deg = i as f64 * phi_step_deg;
            let ray = Ray::from_degrees(phi_deg, theta_deg);
            // A ring exactly at the limit is kept despite rounding in degrees -> radians.
            // Samples hold phi below 180 degrees (the ray straight back has no azimuth).
            if ray.phi_rad > unfolded + 1e-12 || (phi_deg == 0.0 && j > 0) || phi_deg >= 180.0 {
                continue;
            }
            if let Some(pixel) = model.project(ray).filter(|p| image.contains(*p)) {
                rows.push(Sample {
                    ray,
                    pixel,
                    line: None,
                });
            }
        }
    }
    // An edge ray that is a grid ray (a ring at the limit) would be merged with it.
    let on_grid = |s: &Sample| {
        let near = |deg: f64, step: f64| (deg - (deg / step).round() * step).abs() < 1e-6;
        near(s.ray.phi_deg(), phi_step_deg) && near(s.ray.theta_deg(), theta_step_deg)
    };
    let edge_step = theta_step_deg.min(EDGE_STEP_DEG);
    rows.extend(
        edge_samples(&folds, Frame::of(image), edge_step)
            .into_iter()
            .filter(|s| !on_grid(s)),
    );
    // And beyond it, a ring of rays just off the frame: so that the interpolant has samples on
    // both sides of the frame's edge (its hull, where the residual starts to be held, and the
    // slivers where the edge is concave are then off the frame), and follows the model up to it.
    let guard = (GUARD_MARGIN * image.width.max(image.height)).max(GUARD_MARGIN_MIN_PX);
    rows.extend(
        edge_samples(&folds, Frame::of(image).widened(guard), edge_step)
            .into_iter()
            .filter(|s| !image.contains(s.pixel)),
    );
    let phi_limit = folds.limit()?;
    rows.retain(|s| phi_limit.admits(s.ray));
    // And where the edge is the fold, a ring past it: the model still images those rays (on
    // pixels that rays before the fold have taken, which the table does not cover), and the
    // interpolant is then as smooth across the fold as across the frame's edge.
    let past_fold: Vec<Sample> = rows
        .iter()
        .filter(|s| {
            let fold = folds.at(s.ray.theta_rad);
            // A fold, not the limit asked for or the model's own.
            fold < limit_rad - 1e-9 && (s.ray.phi_rad - fold).abs() < 1e-8
        })
        .filter_map(|s| {
            let ray = Ray::from_radians(s.ray.phi_rad + PAST_FOLD_RAD, s.ray.theta_rad);
            let pixel = model
                .project(ray)
                .filter(|p| image.contains_within(*p, guard))?;
            (ray.phi_rad <= MAX_SAMPLE_PHI_RAD).then_some(Sample {
                ray,
                pixel,
                line: None,
            })
        })
        .collect();
    rows.extend(past_fold);
    if rows.len() < 3 {
        return Err(Error::InsufficientSamples(format!(
            "only {} ray(s) of the grid land in the {image} image: is the image size right?",
            rows.len()
        )));
    }
    Samples::exact_projections(rows, Some(image))?.with_phi_limit(phi_limit)
}

/// How far beyond the frame [`model_samples`] puts its ring of rays off the frame, as a fraction
/// of the frame's larger side (within [`EXACT_MARGIN`](crate::EXACT_MARGIN)) ...
const GUARD_MARGIN: f64 = 0.02;

/// ... and at least, pixels.
const GUARD_MARGIN_MIN_PX: f64 = 4.0;

/// How far past the fold [`model_samples`] puts its ring of rays there, radians (a degree).
const PAST_FOLD_RAD: f64 = std::f64::consts::PI / 180.0;

/// Where a model's image folds back ([`unfolded_phi_rad`]) up to a limit, by azimuth, each
/// azimuth worked out once: [`model_samples`] asks again for the same ones.
struct Folds<'a, M: ?Sized> {
    model: &'a M,
    limit_rad: f64,
    known: RefCell<HashMap<u64, f64>>,
}

impl<'a, M: LensModel + ?Sized> Folds<'a, M> {
    fn new(model: &'a M, limit_rad: f64) -> Self {
        Folds {
            model,
            limit_rad,
            known: RefCell::new(HashMap::new()),
        }
    }

    fn at(&self, theta_rad: f64) -> f64 {
        *self
            .known
            .borrow_mut()
            .entry(theta_rad.to_bits())
            .or_insert_with(|| unfolded_phi_rad(self.model, theta_rad, self.limit_rad))
    }

    /// The largest `phi` the model images at each whole degree of azimuth.
    fn limit(&self) -> Result<PhiLimit> {
        // An azimuth along which the model images nothing past the axis gets the least limit.
        PhiLimit::from_fn(|theta| self.at(theta).max(1e-9))
    }
}

/// A frame of pixels, `lo..=hi` each way (an image's is `-0.5 ..= size - 0.5`).
#[derive(Debug, Clone, Copy)]
struct Frame {
    lo: [f64; 2],
    hi: [f64; 2],
}

impl Frame {
    fn of(image: ImageSize) -> Self {
        Frame {
            lo: [-0.5, -0.5],
            hi: [image.width - 0.5, image.height - 0.5],
        }
    }

    /// The frame widened by `margin` pixels on every side.
    fn widened(self, margin: f64) -> Self {
        Frame {
            lo: [self.lo[0] - margin, self.lo[1] - margin],
            hi: [self.hi[0] + margin, self.hi[1] + margin],
        }
    }

    fn contains(&self, p: Point2<f64>) -> bool {
        (self.lo[0]..=self.hi[0]).contains(&p.x) && (self.lo[1]..=self.hi[1]).contains(&p.y)
    }
}

/// The azimuth step of [`model_samples`]' edge rays at most, degrees.
const EDGE_STEP_DEG: f64 = 1.0;

/// Samples keep `phi` at most this (the ray straight back has no azimuth, and a table covers
/// at most 179 degrees), radians.
const MAX_SAMPLE_PHI_RAD: f64 = 179.0 * std::f64::consts::PI / 180.0;

/// How far inside the edge [`edge_sample`] takes its ray, radians.
const EDGE_INSET_RAD: f64 = 1e-9;

/// The sample at azimuth `theta_rad` on the edge of what `model` images inside `image`: the
/// largest `phi` up to `limit_rad` and the fold (as [`unfolded_phi_rad`] finds it) whose
/// pixel, and every pixel before it along the azimuth, lies in the frame; found to 1e-12 rad.
fn edge_sample<M: LensModel + ?Sized>(
    folds: &Folds<M>,
    image: Frame,
    theta_rad: f64,
) -> Option<Sample> {
    let model = folds.model;
    let unfolded = folds.at(theta_rad);
    let inside = |phi: f64| {
        model
            .project(Ray::from_radians(phi, theta_rad))
            .filter(|p| image.contains(*p))
    };
    inside(0.0)?;
    let steps = (unfolded / FOLD_SEARCH_STEP_RAD).ceil() as usize;
    let (mut lo, mut hi) = (0.0, None);
    for k in 1..=steps {
        let phi = (k as f64 * FOLD_SEARCH_STEP_RAD).min(unfolded);
        if inside(phi).is_none() {
            hi = Some(phi);
            break;
        }
        lo = phi;
    }
    if let Some(mut hi) = hi {
        while hi - lo > 1e-12 {
            let mid = 0.5 * (lo + hi);
            if inside(mid).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    // The edge of the frame or the fold, a hair inside so that the angle as written (to 12
    // decimals of a degree) is still imaged and on the frame; the axis is a grid ray already.
    let lo = lo - EDGE_INSET_RAD;
    if lo <= 0.0 {
        return None;
    }
    let ray = Ray::from_radians(lo, theta_rad);
    inside(lo).map(|pixel| Sample {
        ray,
        pixel,
        line: None,
    })
}

/// The samples along the edge of what `model` images inside `image`: one every `step_deg` of
/// azimuth ([`edge_sample`]), and more between two of them wherever the edge bends away from
/// the straight line between them in the azimuthal plane by more than
/// [`EDGE_TOLERANCE_RAD`] (the frame's corners, where the frame meets the fold or the limit, a
/// round image circle), so that the samples' hull follows the edge.
fn edge_samples<M: LensModel + ?Sized>(
    folds: &Folds<M>,
    image: Frame,
    step_deg: f64,
) -> Vec<Sample> {
    let columns = (360.0 / step_deg).ceil() as usize;
    let step_rad = std::f64::consts::TAU / columns as f64;
    let at = |theta: f64| edge_sample(folds, image, theta);
    let edge: Vec<Option<Sample>> = (0..columns).map(|j| at(j as f64 * step_rad)).collect();
    let mut out = Vec::new();
    for j in 0..columns {
        let (Some(a), Some(b)) = (edge[j], edge[(j + 1) % columns]) else {
            continue;
        };
        out.push(a);
        let theta = j as f64 * step_rad;
        split_edge(&at, (theta, a), (theta + step_rad, b), 0, &mut out);
    }
    out
}

/// How far the edge may bend outside the line between two of its samples before
/// [`edge_samples`] puts one between them, radians of the azimuthal plane.
const EDGE_TOLERANCE_RAD: f64 = 2e-5;

/// Halvings of a step of the edge at most.
const EDGE_DEPTH: usize = 16;

/// Adds the edge samples between `a` and `b` (azimuth, sample) that [`edge_samples`] needs.
fn split_edge(
    at: &impl Fn(f64) -> Option<Sample>,
    (ta, a): (f64, Sample),
    (tb, b): (f64, Sample),
    depth: usize,
    out: &mut Vec<Sample>,
) {
    if depth == EDGE_DEPTH {
        return;
    }
    let tm = 0.5 * (ta + tb);
    let Some(m) = at(tm) else {
        return;
    };
    let [pa, pb, pm] = [a, b, m].map(|s| {
        let [u, v] = s.ray.azimuthal();
        nalgebra::Vector2::new(u, v)
    });
    let chord = pb - pa;
    let length = chord.norm();
    // Counter-clockwise, the axis is on the left of the chord and the outside on its right.
    let outside = if length > 0.0 {
        -(chord.x * (pm - pa).y - chord.y * (pm - pa).x) / length
    } else {
        (pm - pa).norm()
    };
    if outside > EDGE_TOLERANCE_RAD {
        split_edge(at, (ta, a), (tm, m), depth + 1, out);
        out.push(m);
        split_edge(at, (tm, m), (tb, b), depth + 1, out);
    }
}

/// How closely a table must reproduce the model it was sampled from ([`faithful_samples`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fidelity {
    /// Root-mean-square distance over the rays checked, pixels.
    pub rms_px: f64,
    /// Largest distance, pixels.
    pub max_px: f64,
}

impl Default for Fidelity {
    /// 0.01 px RMS and 0.05 px at most.
    fn default() -> Self {
        Fidelity {
            rms_px: 0.01,
            max_px: 0.05,
        }
    }
}

/// How closely a table reproduces a lens model over every ray the model images inside its
/// frame, as [`model_agreement`] measures it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelAgreement {
    /// The rays checked that the model (before its fold) or the table puts inside the frame.
    pub rays: usize,
    /// Root-mean-square distance between the table's and the model's pixel over those rays
    /// that both give a pixel (on the frame or just off it, where one of them crosses its edge),
    /// pixels.
    pub rms_px: f64,
    /// Largest such distance, pixels.
    pub max_px: f64,
    /// Rays the model images in the frame that the table does not cover.
    pub missing: usize,
    /// Rays the table puts in the frame that the model does not image (beyond its fold).
    pub invented: usize,
}

impl ModelAgreement {
    /// Whether the distances are within `fidelity` and no ray is missing or invented.
    pub fn meets(&self, fidelity: &Fidelity) -> bool {
        self.rms_px <= fidelity.rms_px
            && self.max_px <= fidelity.max_px
            && self.missing == 0
            && self.invented == 0
    }
}

/// The check grid of [`model_agreement`]: every 0.25 degree of `phi` and 0.5 degree of
/// azimuth, offset from the sampling grids by 0.37 of a step so that no check ray is a sample.
const CHECK_PHI_STEP_DEG: f64 = 0.25;
const CHECK_THETA_STEP_DEG: f64 = 0.5;
const CHECK_OFFSET: f64 = 0.37;

/// Check rays this close to the model's fold are not counted, radians (0.006 degrees).
const FOLD_MARGIN_RAD: f64 = 1e-4;

/// One ray of the check grid where the table is off, or missing (`error_px` infinite).
struct Miss {
    error_px: f64,
    ray: Ray,
    truth: Point2<f64>,
}

/// Where a table, or the interpolant it stores, puts a ray (on the frame or off it), for
/// [`compare`]: each column of the check grid takes its own lookup.
trait Lookup: Sync {
    fn lookup(&self) -> Box<dyn FnMut(Ray) -> Option<Point2<f64>> + '_>;
}

impl Lookup for Table {
    fn lookup(&self) -> Box<dyn FnMut(Ray) -> Option<Point2<f64>> + '_> {
        Box::new(|ray| self.pixel_off_image(ray))
    }
}

/// The natural-neighbour fit of a model's exact samples, over the coverage a table of them
/// has (up to the outermost sample and within their limit): what the table stores, without
/// storing it.
struct Interpolant {
    fit: Fit,
    max_phi_rad: f64,
    limit: PhiLimit,
}

impl Interpolant {
    fn new(samples: &Samples) -> Result<Self> {
        Ok(Interpolant {
            fit: Fit::exact(samples.as_slice())?,
            max_phi_rad: samples
                .as_slice()
                .iter()
                .map(|s| s.ray.phi_rad)
                .fold(0.0, f64::max),
            limit: samples
                .phi_limit()
                .cloned()
                .expect("model samples carry a limit"),
        })
    }
}

impl Lookup for Interpolant {
    fn lookup(&self) -> Box<dyn FnMut(Ray) -> Option<Point2<f64>> + '_> {
        let mut query = self.fit.query();
        Box::new(move |ray| {
            let p = ray.azimuthal();
            (ray.phi_rad <= self.max_phi_rad && self.limit.covers(p)).then(|| query.pixel(p))
        })
    }
}

/// The check grid of [`model_agreement`] for one model, frame and limit, with the model's pixel
/// of each ray before its fold: worked out once for the rounds of [`faithful_samples`].
struct CheckGrid {
    image: ImageSize,
    /// Each column's rays and their truth, the rays within a hair of the fold left out (either
    /// answer is right there: the fold is found by a walk and the samples' limit is linear
    /// between whole degrees).
    columns: Vec<Vec<(Ray, Option<Point2<f64>>)>>,
}

impl CheckGrid {
    /// The rays with `phi` up to `limit_rad`; the truth of those before the model's fold.
    fn new<M: LensModel + ?Sized>(model: &M, image: ImageSize, limit_rad: f64) -> Self {
        let columns = (360.0 / CHECK_THETA_STEP_DEG).round() as usize;
        let rings = (180.0 / CHECK_PHI_STEP_DEG).round() as usize;
        let columns = map_range(columns, |j| {
            let theta = ((j as f64 + CHECK_OFFSET) * CHECK_THETA_STEP_DEG).to_radians();
            let unfolded = unfolded_phi_rad(model, theta, limit_rad);
            (0..rings)
                .map(|i| {
                    let phi = ((i as f64 + CHECK_OFFSET) * CHECK_PHI_STEP_DEG).to_radians();
                    Ray::from_radians(phi, theta)
                })
                .filter(|ray| (ray.phi_rad - unfolded).abs() >= FOLD_MARGIN_RAD)
                .map(|ray| {
                    let truth = (ray.phi_rad <= unfolded)
                        .then(|| model.project(ray))
                        .flatten();
                    (ray, truth)
                })
                .collect()
        });
        CheckGrid { image, columns }
    }
}

/// Compares `table` with the model on its check grid: the rays the model images inside the
/// frame, and the others, which the table must not put in it. Returns the figures and the
/// rays off by more than `report_px`.
fn compare(grid: &CheckGrid, table: &dyn Lookup, report_px: f64) -> (ModelAgreement, Vec<Miss>) {
    compare_every(grid, table, report_px, 1)
}

/// [`compare`] against `fidelity`, with the rays to refine at: those off by more than half
/// its maximum, or, where none is but the RMS is over, those off by more than the RMS (an
/// error spread evenly below half the maximum, as on a long rectilinear lens, has no worst
/// ray to take).
/// Returns the figures, the rays and whether they are the latter.
fn compare_to_refine(
    grid: &CheckGrid,
    table: &dyn Lookup,
    fidelity: &Fidelity,
) -> (ModelAgreement, Vec<Miss>, bool) {
    let (agreement, misses) = compare(grid, table, 0.5 * fidelity.max_px);
    if misses.is_empty() && agreement.rms_px > fidelity.rms_px {
        return (agreement, compare(grid, table, fidelity.rms_px).1, true);
    }
    (agreement, misses, false)
}

/// [`compare`] on every `stride`-th column and every `stride`-th ray of each: a quick look at
/// where a table is far off.
fn compare_every(
    grid: &CheckGrid,
    table: &dyn Lookup,
    report_px: f64,
    stride: usize,
) -> (ModelAgreement, Vec<Miss>) {
    let image = grid.image;
    let per_column = map_range(grid.columns.len().div_ceil(stride), |j| {
        let mut lookup = table.lookup();
        let (mut sum, mut max, mut rays, mut missing, mut invented) = (0.0, 0.0f64, 0, 0, 0);
        let mut misses = Vec::new();
        for &(ray, truth) in grid.columns[j * stride].iter().step_by(stride) {
            // The model's pixel before the fold and the table's where it covers the ray, on
            // the frame or off it: a ray either puts in the frame is compared (one that
            // crosses the frame's edge is off by a fraction of a pixel, not missing).
            let got = lookup(ray);
            let in_frame = |p: &Option<Point2<f64>>| p.is_some_and(|p| image.contains(p));
            if !in_frame(&truth) && !in_frame(&got) {
                continue;
            }
            match (truth, got) {
                (Some(truth), Some(got)) => {
                    let e = (got - truth).norm();
                    rays += 1;
                    sum += e * e;
                    max = max.max(e);
                    if e > report_px && image.contains(truth) {
                        misses.push(Miss {
                            error_px: e,
                            ray,
                            truth,
                        });
                    }
                }
                (Some(truth), None) => {
                    rays += 1;
                    missing += 1;
                    misses.push(Miss {
                        error_px: f64::INFINITY,
                        ray,
                        truth,
                    });
                }
                (None, _) => invented += 1,
            }
        }
        (sum, max, rays, missing, invented, misses)
    });
    let mut agreement = ModelAgreement {
        rays: 0,
        rms_px: 0.0,
        max_px: 0.0,
        missing: 0,
        invented: 0,
    };
    let mut sum = 0.0;
    let mut misses = Vec::new();
    for (s, max, rays, missing, invented, m) in per_column {
        sum += s;
        agreement.max_px = agreement.max_px.max(max);
        agreement.rays += rays;
        agreement.missing += missing;
        agreement.invented += invented;
        misses.extend(m);
    }
    let compared = agreement.rays - agreement.missing;
    agreement.rms_px = if compared > 0 {
        (sum / compared as f64).sqrt()
    } else {
        0.0
    };
    (agreement, misses)
}

/// The largest `phi` that sampling `model` considers, radians: `max_phi_deg` if given, the
/// model's own limit, and below the ray straight back.
fn sampling_limit_rad<M: LensModel + ?Sized>(model: &M, max_phi_deg: Option<f64>) -> f64 {
    max_phi_deg
        .map_or(f64::INFINITY, f64::to_radians)
        .min(model.max_phi_rad())
        .min(MAX_SAMPLE_PHI_RAD)
}

/// How closely `table` reproduces `model` over the rays that the model images inside the
/// `image` frame with `phi` up to `max_phi_deg` (all if `None`) and before its fold: a check
/// grid of every 0.25 degree of `phi` and 0.5 degree of azimuth, which also counts the rays
/// the table misses or covers wrongly.
pub fn model_agreement<M: LensModel + ?Sized>(
    model: &M,
    image: ImageSize,
    max_phi_deg: Option<f64>,
    table: &Table,
) -> ModelAgreement {
    let limit = sampling_limit_rad(model, max_phi_deg);
    compare(&CheckGrid::new(model, image, limit), table, f64::INFINITY).0
}

/// Rounds of refinement of [`faithful_samples`] against the interpolant at most, and the
/// cells of the first (the image's larger side over [`FIRST_CELLS`]; each round halves them,
/// down to [`FINEST_CELLS`]).
const INTERPOLANT_ROUNDS: usize = 10;
const FIRST_CELLS: f64 = 20.0;
const FINEST_CELLS: f64 = 320.0;

/// Rounds with cells larger than the image's larger side over this look at every other ray of
/// the check grid each way.
const QUICK_LOOK_CELLS: f64 = 160.0;

/// The cells of a round against the stored table where its error is spread evenly (see
/// [`compare_to_refine`]): the image's larger side over this.
const SPREAD_CELLS: f64 = 40.0;

/// Rounds against the stored table after those at most.
const TABLE_ROUNDS: usize = 3;

/// What [`faithful_samples`] asks of the interpolant, so that the table that stores it (within
/// 0.01 px at most and 0.002 px RMS of it) meets the fidelity.
fn interpolant_fidelity(fidelity: &Fidelity) -> Fidelity {
    Fidelity {
        rms_px: (fidelity.rms_px - 0.002).max(0.5 * fidelity.rms_px),
        max_px: (fidelity.max_px - 0.01).max(0.5 * fidelity.max_px),
    }
}

/// [`faithful_samples`] stops adding samples beyond this many.
const MAX_FAITHFUL_SAMPLES: usize = 150_000;

/// Samples of `model` from which [`Table::from_samples`] builds a table that reproduces the
/// model within `fidelity` over every ray it images inside the frame (up to `max_phi_deg`),
/// edges and corners included, with the agreement of that table ([`model_agreement`]).
///
/// Starts from [`model_samples`] on the default grid (5 x 10 degrees, the frame's edge and
/// the ring beyond it), and adds the model's sample at the worst check ray of every cell of the
/// image where the natural-neighbour interpolant of the samples is off by more than half the
/// allowed maximum: cells a twentieth of the image's larger side the first round, halved each
/// round down to 1/320, until the interpolant meets the fidelity with the margin its stored
/// table takes. The interpolant of exact samples, with its gradients from local quadratic
/// fits, is right to third order in their spacing, so each round cuts its error about eightfold
/// where it adds samples. Then the table they make is built and checked, and refined the same
/// way for at most three rounds more while it is off (where no ray is off by half the maximum
/// but the RMS is over, at the rays over the RMS). Where the target is not reached the
/// samples and their agreement are still returned: the caller says so.
pub fn faithful_samples<M: LensModel + ?Sized>(
    model: &M,
    image: ImageSize,
    max_phi_deg: Option<f64>,
    fidelity: &Fidelity,
) -> Result<(Samples, ModelAgreement)> {
    if !(fidelity.rms_px > 0.0 && fidelity.max_px > 0.0) {
        return Err(Error::parameter(
            Parameter::Fidelity,
            format!(
                "the accuracy {} px RMS, {} px max must be positive",
                fidelity.rms_px, fidelity.max_px
            ),
        ));
    }
    let grid = SampleGrid {
        max_phi_deg,
        ..SampleGrid::default()
    };
    let mut samples = model_samples(model, image, &grid)?;
    let checks = CheckGrid::new(model, image, sampling_limit_rad(model, max_phi_deg));
    let larger = image.width.max(image.height);
    let target = interpolant_fidelity(fidelity);
    let (mut cells, mut rounds) = (FIRST_CELLS, 0);
    // Against the interpolant: cheap to evaluate, and what the table follows.
    loop {
        let interpolant = Interpolant::new(&samples)?;
        // Where cells are large, the interpolant is far off, and half the check grid each way
        // finds where; from then on, all of it.
        let stride = if cells < QUICK_LOOK_CELLS { 2 } else { 1 };
        let (mut agreement, mut misses) =
            compare_every(&checks, &interpolant, 0.5 * fidelity.max_px, stride);
        if stride > 1 && agreement.meets(&target) {
            (agreement, misses) = compare(&checks, &interpolant, 0.5 * fidelity.max_px);
        }
        if agreement.meets(&target) || samples.len() >= MAX_FAITHFUL_SAMPLES {
            break;
        }
        // At the finest cells, few rays are left off: each gets its sample.
        let cell_px = if cells >= FINEST_CELLS {
            0.0
        } else {
            larger / cells
        };
        match with_worst_misses(&samples, misses, cell_px, image, &|r| model.project(r))? {
            Some(more) => samples = more,
            None => break,
        }
        rounds += 1;
        if rounds == INTERPOLANT_ROUNDS {
            break;
        }
        cells = (2.0 * cells).min(FINEST_CELLS);
    }
    // Against the table they make.
    let mut round = 0;
    loop {
        round += 1;
        let table = Table::from_samples(&samples, &TableOptions::default())?;
        let (agreement, misses, spread) = compare_to_refine(&checks, &table, fidelity);
        if agreement.meets(fidelity)
            || round > TABLE_ROUNDS
            || samples.len() >= MAX_FAITHFUL_SAMPLES
        {
            return Ok((samples, agreement));
        }
        // An error spread evenly takes a sample in fewer, larger cells a round.
        let cell_px = larger / if spread { SPREAD_CELLS } else { FINEST_CELLS };
        match with_worst_misses(&samples, misses, cell_px, image, &|r| model.project(r))? {
            Some(more) => samples = more,
            // Where the worst rays are samples already, more samples cannot help.
            None => return Ok((samples, agreement)),
        }
    }
}

/// `samples` and the model's sample at the worst of `misses` in each cell of `cell_px` pixels
/// (at every one of them for 0; within the samples' limit); `None` if that adds none.
fn with_worst_misses(
    samples: &Samples,
    misses: Vec<Miss>,
    cell_px: f64,
    image: ImageSize,
    project: &dyn Fn(Ray) -> Option<Point2<f64>>,
) -> Result<Option<Samples>> {
    let mut worst: HashMap<(i64, i64), Miss> = HashMap::new();
    for (k, miss) in misses.into_iter().enumerate() {
        let cell = if cell_px > 0.0 {
            (
                (miss.truth.x / cell_px).floor() as i64,
                (miss.truth.y / cell_px).floor() as i64,
            )
        } else {
            (k as i64, 0)
        };
        match worst.get(&cell) {
            Some(w) if w.error_px >= miss.error_px => {}
            _ => {
                worst.insert(cell, miss);
            }
        }
    }
    let phi_limit = samples
        .phi_limit()
        .cloned()
        .expect("model samples carry a limit");
    let mut rows = samples.as_slice().to_vec();
    // At every ray left off (cells of 0), its neighbours half a check step away each way too:
    // what is left off there is a bend between the samples, which one sample seldom settles.
    let spread: &[(f64, f64)] = if cell_px > 0.0 {
        &[(0.0, 0.0)]
    } else {
        &[(0.0, 0.0), (-0.5, 0.0), (0.5, 0.0), (0.0, -0.5), (0.0, 0.5)]
    };
    for m in worst.into_values() {
        for &(dp, dt) in spread {
            let ray = Ray::from_radians(
                m.ray.phi_rad + (dp * CHECK_PHI_STEP_DEG).to_radians(),
                m.ray.theta_rad + (dt * CHECK_THETA_STEP_DEG).to_radians(),
            );
            let before_fold = ray.phi_rad <= phi_limit.at(ray.theta_rad) - FOLD_MARGIN_RAD
                || (dp, dt) == (0.0, 0.0);
            let pixel = if (dp, dt) == (0.0, 0.0) {
                Some(m.truth)
            } else {
                project(ray).filter(|p| image.contains_within(*p, image.exact_margin()))
            };
            if let Some(pixel) = pixel.filter(|_| before_fold && phi_limit.admits(ray)) {
                rows.push(Sample {
                    ray,
                    pixel,
                    line: None,
                });
            }
        }
    }
    let more = Samples::exact_projections(rows, Some(image))?.with_phi_limit(phi_limit)?;
    Ok((more.len() > samples.len()).then_some(more))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{Ideal, IdealProjection, Intrinsics, OpenCvPinhole};

    /// Whether `p` lies on the border of `image` (within 1e-4 px).
    fn on_border(image: ImageSize, p: Point2<f64>) -> bool {
        let near = |a: f64, b: f64| (a - b).abs() < 1e-4;
        image.contains(p)
            && (near(p.x, -0.5)
                || near(p.y, -0.5)
                || near(p.x, image.width - 0.5)
                || near(p.y, image.height - 0.5))
    }

    #[test]
    fn samples_keep_only_rays_in_the_image_and_before_the_limit() {
        // Equidistant, 100 px per radian, centred in 400x300: rays beyond rho = 149.5 px
        // vertically leave the image.
        let lens = Ideal::new(
            IdealProjection::Equidistant,
            100.0,
            Point2::new(199.5, 149.5),
        )
        .unwrap();
        let grid = SampleGrid {
            phi_step_deg: 10.0,
            theta_step_deg: 90.0,
            max_phi_deg: Some(120.0),
        };
        let image = ImageSize::new(400, 300);
        let s = model_samples(&lens, image, &grid).unwrap();
        // The rays of the grid, those on the frame's border or, towards the corners, at the
        // 120-degree limit (209 px from the centre), the ring beyond the frame: on the border
        // of the frame widened by 8 px (2 % of 400) or at the limit; none past a limit asked
        // for (only a fold gets a ring past it).
        assert!(s.as_slice().iter().all(|s| s.ray.phi_deg() <= 120.0 + 1e-6));
        let (on_frame, beyond): (Vec<&Sample>, Vec<&Sample>) = s
            .as_slice()
            .iter()
            .filter(|s| s.ray.phi_deg() <= 120.0 + 1e-6)
            .partition(|s| image.contains(s.pixel));
        let (grid_rays, edge): (Vec<&Sample>, Vec<&Sample>) = on_frame.iter().partition(|s| {
            let (p, t) = (s.ray.phi_deg(), s.ray.theta_deg());
            (p - (p / 10.0).round() * 10.0).abs() < 1e-9
                && (t - (t / 90.0).round() * 90.0).abs() < 1e-9
        });
        let at_limit = |s: &Sample| (s.ray.phi_deg() - 120.0).abs() < 1e-6;
        assert!(
            edge.iter()
                .all(|s| on_border(image, s.pixel) || at_limit(s))
        );
        let widened = ImageSize::new(416, 316);
        assert!(beyond.len() >= 180, "{}", beyond.len());
        assert!(beyond.iter().all(|s| {
            let shifted = s.pixel + nalgebra::Vector2::new(8.0, 8.0);
            on_border(widened, shifted) || at_limit(s)
        }));
        assert!(edge.iter().any(|s| at_limit(s)) && edge.iter().any(|s| !at_limit(s)));
        assert!(edge.len() >= 360, "{}", edge.len());
        // Where the 120-degree circle crosses the frame, the edge has a corner: the crossing is
        // found, not cut across by the 1-degree steps (phi 120 at y = -0.5: x = 199.5 +- 96.3...).
        let r = 100.0 * 120f64.to_radians();
        let crossing = Point2::new(199.5 + (r * r - 150.0f64.powi(2)).sqrt(), -0.5);
        {
            let corner = crossing;
            let nearest = edge
                .iter()
                .map(|s| (s.pixel - corner).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 0.01, "the crossing {corner:?}: {nearest} px");
        }
        assert_eq!(s.phi_limit().unwrap().degrees(), vec![120.0]);
        let mut found: Vec<(i64, i64)> = grid_rays
            .iter()
            .map(|s| {
                (
                    s.ray.phi_deg().round() as i64,
                    s.ray.theta_deg().round() as i64,
                )
            })
            .collect();
        found.sort();
        // Along theta 0 and 180: 100 phi <= 199.5 -> phi <= 114 deg -> 10..110 (and 0 once);
        // along 90 and 270: 100 phi <= 149.5 -> phi <= 85.6 deg -> 10..80.
        let mut expected = vec![(0, 0)];
        for t in [0, 90, 180, 270] {
            let top = if t % 180 == 0 { 110 } else { 80 };
            expected.extend((1..=top / 10).map(|k| (k * 10, t)));
        }
        expected.sort();
        assert_eq!(found, expected);
        for s in s.as_slice() {
            let r = 100.0 * s.ray.phi_rad;
            let t = s.ray.theta_rad;
            assert!(
                (s.pixel - Point2::new(199.5 + r * t.cos(), 149.5 - r * t.sin())).norm() < 1e-9
            );
        }
        assert_eq!(s.image_size(), Some(ImageSize::new(400, 300)));
    }

    #[test]
    fn a_folding_model_stops_at_the_fold() {
        // r = f tan(phi) (1 + k1 r^2) with k1 < 0 peaks where d/dr (r + k1 r^3) = 0:
        // r^2 = -1 / (3 k1); with k1 = -0.12, r = 1.667, phi = atan(1.667) = 59.04 deg.
        let lens = OpenCvPinhole::new(
            Intrinsics::new(100.0, 100.0, 999.5, 999.5),
            [-0.12, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0],
            [0.0; 4],
        )
        .unwrap();
        let fold = unfolded_phi_rad(&lens, 0.3, lens.max_phi_rad()).to_degrees();
        let expected = (1.0f64 / (3.0 * 0.12)).sqrt().atan().to_degrees();
        assert!((fold - expected).abs() < 0.06, "{fold} vs {expected}");
        let grid = SampleGrid {
            phi_step_deg: 5.0,
            theta_step_deg: 30.0,
            max_phi_deg: None,
        };
        let s = model_samples(&lens, ImageSize::new(2000, 2000), &grid).unwrap();
        // The grid's last ring is at 55 degrees; the edge rays and the limit are at the fold,
        // and a ring of rays a degree past it.
        let ring = |p: f64| (p / 5.0 - (p / 5.0).round()).abs() < 1e-9;
        let (phis, past): (Vec<f64>, Vec<f64>) = s
            .as_slice()
            .iter()
            .map(|s| s.ray.phi_deg())
            .partition(|p| *p < expected + 0.5);
        assert!(
            past.iter().all(|p| (p - expected - 1.0).abs() < 1e-5),
            "{past:?}"
        );
        assert!(past.len() >= 360, "{}", past.len());
        let top_ring = phis
            .iter()
            .copied()
            .filter(|p| ring(*p))
            .fold(0.0, f64::max);
        assert!((top_ring - 55.0).abs() < 1e-9, "{top_ring}");
        let top = phis.iter().copied().fold(0.0, f64::max);
        assert!((top - expected).abs() < 1e-6, "{top} vs {expected}");
        let limit = s.phi_limit().unwrap().degrees();
        assert_eq!(limit.len(), 1, "a round lens folds at one phi");
        assert!((limit[0] - expected).abs() < 1e-6, "{limit:?}");
    }

    #[test]
    fn bad_grids() {
        let lens = Ideal::new(
            IdealProjection::Equidistant,
            100.0,
            Point2::new(199.5, 199.5),
        )
        .unwrap();
        let image = ImageSize::new(400, 400);
        let grid = |p, t| SampleGrid {
            phi_step_deg: p,
            theta_step_deg: t,
            max_phi_deg: None,
        };
        assert!(model_samples(&lens, image, &grid(0.0, 10.0)).is_err());
        assert!(model_samples(&lens, image, &grid(0.001, 0.001)).is_err());
        let e = model_samples(&lens, ImageSize::new(1, 1), &grid(5.0, 5.0)).unwrap_err();
        assert!(e.to_string().contains("land in the 1x1 image"), "{e}");
    }

    /// A strongly distorted pinhole calibration (barrel, k1 = -0.3) in a 1280x720 frame.
    fn barrel() -> (OpenCvPinhole, ImageSize) {
        let lens = OpenCvPinhole::new(
            Intrinsics::new(700.0, 700.0, 640.0, 360.0),
            [-0.3, 0.1, 0.0, 0.0, 0.0, 0.0],
            [0.001, -0.0005],
            [0.0; 4],
        )
        .unwrap();
        (lens, ImageSize::new(1280, 720))
    }

    #[test]
    fn faithful_samples_make_a_table_that_is_the_model_to_the_frames_corners() {
        let (lens, image) = barrel();
        let options = TableOptions::default();
        let grid = model_samples(&lens, image, &SampleGrid::default()).unwrap();
        let before = model_agreement(
            &lens,
            image,
            None,
            &Table::from_samples(&grid, &options).unwrap(),
        );
        assert!(before.max_px > 0.3 && before.rms_px > 0.02, "{before:?}");
        let fidelity = Fidelity::default();
        let (samples, after) = faithful_samples(&lens, image, None, &fidelity).unwrap();
        assert!(after.meets(&fidelity), "{after:?}");
        assert!(samples.is_exact() && samples.len() > grid.len());
        assert!(after.rays > 100_000, "{after:?}");
        // The figures are those of the table built from the samples.
        let table = Table::from_samples(&samples, &options).unwrap();
        assert_eq!(model_agreement(&lens, image, None, &table), after);
        // The frame's corner pixels are covered, and where the model puts them.
        for corner in [(0.0, 0.0), (1279.0, 0.0), (0.0, 719.0), (1279.0, 719.0)] {
            let corner = Point2::new(corner.0, corner.1);
            let ray = table.ray(corner).expect("a corner has a ray");
            let model = lens.project(ray).unwrap();
            assert!(
                (model - corner).norm() < 0.05,
                "{corner}: the model puts its ray at {model}"
            );
        }
    }

    /// Barrel k1 = -0.12 with decentring: the image folds back between about 58 and 62 degrees,
    /// depending on the azimuth, well inside the 2000x2000 frame.
    fn folding() -> (OpenCvPinhole, ImageSize) {
        let lens = OpenCvPinhole::new(
            Intrinsics::new(300.0, 300.0, 999.5, 999.5),
            [-0.12, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.01, -0.02],
            [0.0; 4],
        )
        .unwrap();
        (lens, ImageSize::new(2000, 2000))
    }

    #[test]
    fn a_table_of_a_folding_model_covers_exactly_what_it_images_at_every_azimuth() {
        let (lens, image) = folding();
        let samples = model_samples(&lens, image, &SampleGrid::default()).unwrap();
        let limit = samples.phi_limit().unwrap().degrees();
        let (lo, hi) = limit
            .iter()
            .fold((180.0f64, 0.0f64), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
        assert!(limit.len() == 360 && hi - lo > 2.0, "{lo} to {hi}");
        let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
        let a = model_agreement(&lens, image, None, &table);
        assert_eq!((a.missing, a.invented), (0, 0), "{a:?}");
        // Through the samples file and a .lut, the same coverage.
        let read = Samples::parse(&samples.to_csv()).unwrap();
        let table = Table::from_bytes(
            &Table::from_samples(&read, &TableOptions::default())
                .unwrap()
                .to_bytes(),
        )
        .unwrap();
        let b = model_agreement(&lens, image, None, &table);
        assert_eq!((b.missing, b.invented), (0, 0), "{b:?}");
        assert!((a.max_px - b.max_px).abs() < 1e-6, "{a:?} {b:?}");
    }

    type Lens = (&'static str, Box<dyn LensModel>, ImageSize, Option<f64>);

    /// The lenses of README's table of models.
    fn lenses() -> Vec<Lens> {
        use crate::models::{DoubleSphere, ExtendedUnified, KannalaBrandt, OCam, Unified};
        let c = (639.5, 479.5);
        let wide = ImageSize::new(1280, 960);
        let h = std::f64::consts::FRAC_PI_2;
        // rho = 300 u - 15 u^2 + 2 u^3 in the angle u from the axis (tests/models.rs).
        let ocam = || {
            let poly = vec![
                300.0 * h - 15.0 * h * h + 2.0 * h.powi(3),
                300.0 - 30.0 * h + 6.0 * h * h,
                -15.0 + 6.0 * h,
                2.0,
            ];
            OCam::new(poly, Point2::new(c.0, c.1), [1.0, 0.001, -0.002]).unwrap()
        };
        let pinhole = |f: f64, k: [f64; 2], p: [f64; 2], (w, hh): (u32, u32)| {
            let centre = (f64::from(w) / 2.0, f64::from(hh) / 2.0);
            let k = [k[0], k[1], 0.0, 0.0, 0.0, 0.0];
            OpenCvPinhole::new(Intrinsics::new(f, f, centre.0, centre.1), k, p, [0.0; 4]).unwrap()
        };
        vec![
            (
                "kannala-brandt 1920x1080",
                Box::new(
                    KannalaBrandt::new(
                        Intrinsics::new(900.0, 900.0, 955.0, 545.0),
                        [0.05, -0.01, 0.003, -0.0005],
                    )
                    .unwrap(),
                ),
                ImageSize::new(1920, 1080),
                None,
            ),
            (
                "double sphere",
                Box::new(
                    DoubleSphere::new(Intrinsics::new(260.0, 262.0, c.0, c.1), -0.2, 0.59).unwrap(),
                ),
                wide,
                None,
            ),
            (
                "eucm",
                Box::new(
                    ExtendedUnified::new(Intrinsics::new(330.0, 331.0, c.0, c.1), 0.6, 1.1)
                        .unwrap(),
                ),
                wide,
                None,
            ),
            ("ocam to 100 deg", Box::new(ocam()), wide, Some(100.0)),
            ("ocam to 140 deg", Box::new(ocam()), wide, Some(140.0)),
            ("ocam to 179 deg", Box::new(ocam()), wide, None),
            (
                "mei xi 1.79 512x512",
                Box::new(
                    Unified::new(
                        Intrinsics::new(533.3, 533.1, 254.6, 256.6),
                        1.79,
                        [-0.05, 0.01],
                        [0.0, 0.0],
                    )
                    .unwrap(),
                ),
                ImageSize::new(512, 512),
                None,
            ),
            (
                "mei xi 0.9",
                Box::new(
                    Unified::new(
                        Intrinsics::new(420.0, 420.0, c.0, c.1),
                        0.9,
                        [-0.05, 0.01],
                        [0.0005, -0.0003],
                    )
                    .unwrap(),
                ),
                wide,
                None,
            ),
            (
                "mei xi 0.7, 105 deg corners",
                Box::new(
                    Unified::new(
                        Intrinsics::new(380.0, 380.0, 640.0, 512.0),
                        0.7,
                        [-0.1, 0.02],
                        [0.0005, -0.0003],
                    )
                    .unwrap(),
                ),
                ImageSize::new(1280, 1024),
                None,
            ),
            (
                "pinhole k1 -0.3",
                Box::new(pinhole(700.0, [-0.3, 0.1], [0.001, -0.0005], (1280, 720))),
                ImageSize::new(1280, 720),
                None,
            ),
            (
                "pinhole folding at 58-62 deg",
                Box::new(folding().0),
                folding().1,
                None,
            ),
            (
                "pinhole k1 -0.3 k2 0.08",
                Box::new(pinhole(400.0, [-0.3, 0.08], [0.0, 0.0], (1280, 720))),
                ImageSize::new(1280, 720),
                None,
            ),
            (
                "rational pinhole folding in the frame",
                Box::new(
                    OpenCvPinhole::new(
                        Intrinsics::new(520.0, 500.0, 645.0, 395.0),
                        [-0.45, 0.2, -0.03, -0.15, 0.05, 0.0],
                        [0.002, -0.001],
                        [0.0; 4],
                    )
                    .unwrap(),
                ),
                ImageSize::new(1280, 800),
                None,
            ),
            (
                "thin-prism pinhole folding in the frame",
                Box::new(
                    OpenCvPinhole::new(
                        Intrinsics::new(610.0, 600.0, 638.0, 482.0),
                        [-0.3, 0.02, 0.0, 0.0, 0.0, 0.0],
                        [0.0015, 0.001],
                        [0.004, -0.001, -0.003, 0.0008],
                    )
                    .unwrap(),
                ),
                ImageSize::new(1280, 960),
                None,
            ),
            (
                "brown pinhole 8000x6000 folding at its corners",
                Box::new(pinhole(
                    4000.0,
                    [-0.22, 0.01],
                    [0.0004, -0.0002],
                    (8000, 6000),
                )),
                ImageSize::new(8000, 6000),
                None,
            ),
            (
                "strong barrel 320x240",
                Box::new(pinhole(150.0, [-0.35, 0.09], [0.0, 0.0], (320, 240))),
                ImageSize::new(320, 240),
                None,
            ),
            (
                "mei xi 1.5, corners past 120 deg",
                Box::new(
                    Unified::new(
                        Intrinsics::new(640.0, 640.0, 640.0, 480.0),
                        1.5,
                        [-0.05, 0.01],
                        [0.0003, -0.0002],
                    )
                    .unwrap(),
                ),
                ImageSize::new(1280, 960),
                None,
            ),
            ("ocam to 195 deg", Box::new(ocam()), wide, Some(97.5)),
        ]
    }

    /// A model's samples on a grid of `phi_step` x `theta_step` degrees (without the edge),
    /// as if measured: not marked exact, and with normal noise of `noise_px` per coordinate.
    fn as_measured(
        lens: &dyn LensModel,
        image: ImageSize,
        max_phi_deg: Option<f64>,
        (phi_step_deg, theta_step_deg): (f64, f64),
        noise_px: f64,
    ) -> Vec<Sample> {
        let grid = SampleGrid {
            phi_step_deg,
            theta_step_deg,
            max_phi_deg,
        };
        let exact = model_samples(lens, image, &grid).unwrap();
        // A fixed linear congruential generator and Box-Muller: the same noise every run.
        let mut state = 12345u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let mut normal = move || {
            let (u, v) = (uniform(), uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        // On the grid's rings, and on the frame (the ring beyond it is the model's alone).
        let on_grid = |s: &Sample| {
            let k = s.ray.phi_deg() / phi_step_deg;
            (k - k.round()).abs() < 1e-6 && image.contains(s.pixel)
        };
        let mut rows: Vec<Sample> = exact.as_slice().iter().copied().filter(on_grid).collect();
        for (k, r) in rows.iter_mut().enumerate() {
            r.line = Some(k + 2);
            r.pixel += nalgebra::Vector2::new(noise_px * normal(), noise_px * normal());
        }
        rows
    }

    /// Moves the samples at `at` (indices) by `by` pixels, each in another direction.
    fn slip(rows: &mut [Sample], at: &[usize], by: &[f64]) {
        for (k, (&i, d)) in at.iter().zip(by).enumerate() {
            let a = k as f64 * 2.1;
            rows[i].pixel += nalgebra::Vector2::new(d * a.cos(), d * a.sin());
        }
    }

    fn flagged_lines(rows: Vec<Sample>) -> Vec<Option<usize>> {
        let samples = Samples::new(rows, None).unwrap();
        let screening = crate::table::screen(&samples);
        let lines = screening.outliers.iter();
        lines.map(|&i| samples.as_slice()[i].line).collect()
    }

    /// True samples where the table is hard to predict (near a fold, in a wide frame's
    /// corners) are not taken for slips: read as measurements, a strongly distorted pinhole
    /// model's samples on a 5 x 10 degree grid lost 14 of 401 to the screening, a unified
    /// model's seeing 105 degrees in the corners on a 2 x 5 grid 118 of 3,547.
    #[test]
    fn exact_samples_screened_as_measurements_are_not_slips() {
        let lenses = lenses();
        for (name, grid) in [
            ("pinhole k1 -0.3 k2 0.08", (5.0, 10.0)),
            ("mei xi 0.7, 105 deg corners", (2.0, 5.0)),
        ] {
            let (_, lens, image, max_phi) = lenses.iter().find(|l| l.0 == name).unwrap();
            let rows = as_measured(lens.as_ref(), *image, *max_phi, grid, 0.0);
            assert!(rows.len() > 400, "{name}");
            assert_eq!(flagged_lines(rows), Vec::new(), "{name}");
        }
    }

    /// Slips of 3 px and more in measurements with 0.4 px of noise are flagged, and nothing
    /// else, on the report's sparse 10 x 15 degree grid and on a 5 x 10 grid. The 3 px slips are
    /// just over the threshold; on the two OCam sets only the threshold made from the smoothed
    /// table's leave-one-out catches them (the interpolating table's passes on its neighbours'
    /// noise and missed both).
    #[test]
    fn slips_in_noisy_samples_are_flagged() {
        let lenses = lenses();
        for (name, grid) in [
            ("kannala-brandt 1920x1080", (10.0, 15.0)),
            ("double sphere", (5.0, 10.0)),
            ("ocam to 140 deg", (10.0, 15.0)),
            ("ocam to 179 deg", (5.0, 10.0)),
        ] {
            let (_, lens, image, max_phi) = lenses.iter().find(|l| l.0 == name).unwrap();
            let mut rows = as_measured(lens.as_ref(), *image, *max_phi, grid, 0.4);
            let n = rows.len();
            let at = [n / 7, 2 * n / 7, 3 * n / 7, 4 * n / 7, 5 * n / 7, 6 * n / 7];
            slip(&mut rows, &at, &[3.0, 4.0, 5.0, 6.0, 8.0, 12.0]);
            let lines: Vec<_> = at.iter().map(|&i| rows[i].line).collect();
            assert_eq!(flagged_lines(rows), lines, "{name} {grid:?}");
        }
    }

    /// The figures of BENCHMARKS.md, "Outlier screening": `cargo test -p lut-core --release --lib
    /// measure_screening -- --ignored --nocapture`.
    #[test]
    #[ignore = "a measurement, not a test"]
    #[allow(clippy::print_stderr)]
    fn measure_screening() {
        for (name, lens, image, max_phi) in &lenses() {
            for grid in [(5.0, 10.0), (2.0, 5.0)] {
                let rows = as_measured(lens.as_ref(), *image, *max_phi, grid, 0.0);
                let n = rows.len();
                let flagged = flagged_lines(rows).len();
                eprintln!("{name} {grid:?}, exact: {flagged} of {n} flagged");
            }
        }
        for (name, lens, image, max_phi) in lenses().iter().take(6) {
            for grid in [(10.0, 15.0), (5.0, 10.0)] {
                let mut rows = as_measured(lens.as_ref(), *image, *max_phi, grid, 0.4);
                let n = rows.len();
                let at: Vec<usize> = (1..7).map(|k| k * n / 7).collect();
                let by = [3.0, 4.0, 5.0, 6.0, 8.0, 12.0];
                slip(&mut rows, &at, &by);
                let planted: Vec<_> = at.iter().map(|&i| rows[i].line).collect();
                let flagged = flagged_lines(rows);
                eprintln!(
                    "{name} {grid:?}, 0.4 px noise: slips of {by:?} px at {planted:?}, flagged {flagged:?}"
                );
            }
        }
    }

    /// The stored-table contract for a model's exact samples, on every lens of README's table
    /// (the hard kinds among them: rational and thin-prism pinholes folding in the frame, a Brown
    /// pinhole on an 8000 x 6000 frame folding just inside its corners, a strong barrel on a
    /// 320 x 240 frame, unified models with corners past 100 and 120 degrees, OCam to 179 and to
    /// 195 degrees): the samples `faithful_samples` writes make a table that is the model within
    /// 0.01 px RMS and 0.05 px at most over every ray the model images in the frame, with none
    /// missing and none invented past the fold, which loads again from the bytes it is saved as
    /// and answers the same, and whose `.lut` is below 2 MB.
    #[test]
    fn every_model_lens_is_its_model_to_the_corners_and_the_fold() {
        let results = map_range(lenses().len(), |k| {
            let lenses = lenses();
            let (name, lens, image, max_phi) = &lenses[k];
            let (samples, reached) =
                faithful_samples(lens.as_ref(), *image, *max_phi, &Fidelity::default()).unwrap();
            let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
            let a = model_agreement(lens.as_ref(), *image, *max_phi, &table);
            let bytes = table.to_bytes();
            let back = Table::from_bytes(&bytes)
                .unwrap_or_else(|e| panic!("{name}: the .lut it writes is refused: {e}"));
            let same = (0..2000).all(|i| {
                let ray = Ray::from_degrees(f64::from(i % 180) * 0.7, f64::from(i) * 7.3);
                back.pixel(ray) == table.pixel(ray)
            });
            (*name, samples.len(), reached, a, bytes.len(), same)
        });
        for (name, rays, reached, a, bytes, same) in results {
            assert!(a.meets(&Fidelity::default()), "{name} ({rays} rays): {a:?}");
            assert_eq!(a, reached, "{name}: the agreement faithful_samples reports");
            assert!(same, "{name}: the loaded table answers otherwise");
            assert!(bytes < 2_000_000, "{name}: a {bytes}-byte .lut");
        }
    }

    /// The figures of README's table of models: `cargo test -p lut-core --release --lib
    /// measure_model_agreement -- --ignored --nocapture`.
    #[test]
    #[ignore = "a measurement, not a test"]
    #[allow(clippy::print_stderr)]
    fn measure_model_agreement() {
        let lenses = lenses();
        for (name, lens, image, max_phi) in &lenses {
            let grid = model_samples(
                lens.as_ref(),
                *image,
                &SampleGrid {
                    max_phi_deg: *max_phi,
                    ..SampleGrid::default()
                },
            )
            .unwrap();
            let g = model_agreement(
                lens.as_ref(),
                *image,
                *max_phi,
                &Table::from_samples(&grid, &TableOptions::default()).unwrap(),
            );
            let start = std::time::Instant::now();
            let (samples, a) =
                faithful_samples(lens.as_ref(), *image, *max_phi, &Fidelity::default()).unwrap();
            let seconds = start.elapsed().as_secs_f64();
            let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
            eprintln!(
                "{name}: grid {} rays {:.4} / {:.3} px; refined {} rays {:.4} / {:.4} px, {} missing, {} invented, {seconds:.1} s; .lut {} bytes, {:?}",
                grid.len(),
                g.rms_px,
                g.max_px,
                samples.len(),
                a.rms_px,
                a.max_px,
                a.missing,
                a.invented,
                table.to_bytes().len(),
                table.stored_detail()
            );
        }
    }

    /// A table of samples with `noise_px` of noise against the lens they were drawn from, over
    /// the samples' field (rays up to the outermost sample), with the smoothing it chose and
    /// the sample count.
    fn noisy_table_error(
        lens: &dyn LensModel,
        image: ImageSize,
        max_phi: Option<f64>,
        (grid, noise_px): ((f64, f64), f64),
        smoothing: crate::Smoothing,
    ) -> (ModelAgreement, crate::SmoothingChoice, usize) {
        // Noise can push a sample at the frame's edge off it: such a sample is not measured.
        let mut rows = as_measured(lens, image, max_phi, grid, noise_px);
        rows.retain(|s| image.contains(s.pixel));
        let n = rows.len();
        let outermost = rows.iter().map(|s| s.ray.phi_deg()).fold(0.0, f64::max);
        let samples = Samples::new(rows, Some(image)).unwrap();
        let options = crate::TableOptions {
            smoothing,
            ..Default::default()
        };
        let table = Table::from_samples(&samples, &options).unwrap();
        let agreement = model_agreement(lens, image, Some(outermost), &table);
        (agreement, *table.smoothing().unwrap(), n)
    }

    /// Measured samples are noisy: with 0.4 px of noise per coordinate on the report's
    /// 10 x 15 degree grid and on a 5 x 10 grid, the table through every sample is about the
    /// noise itself from the lens (0.40-0.42 px RMS); the smoothing chosen from the samples
    /// brings it within 0.2 px (0.07-0.17) and estimates the noise within 0.03 px. The same
    /// lenses' exact samples, read as measurements, are not smoothed.
    #[test]
    fn noisy_samples_are_smoothed_towards_the_lens() {
        use crate::{Smoothing, SmoothingReason};
        let lenses = lenses();
        for name in ["double sphere", "eucm", "mei xi 1.79 512x512"] {
            let (_, lens, image, max_phi) = lenses.iter().find(|l| l.0 == name).unwrap();
            let (lens, image, max_phi) = (lens.as_ref(), *image, *max_phi);
            for grid in [(10.0, 15.0), (5.0, 10.0)] {
                let case = format!("{name} {grid:?}");
                let noisy = (grid, 0.4);
                let (plain, _, _) = noisy_table_error(lens, image, max_phi, noisy, Smoothing::Off);
                let (smoothed, choice, _) =
                    noisy_table_error(lens, image, max_phi, noisy, Smoothing::Auto);
                assert!(plain.rms_px > 0.38, "{case}: {plain:?}");
                assert!(smoothed.rms_px <= 0.2, "{case}: {smoothed:?}");
                assert!(choice.weight > 0.0 && choice.reason == SmoothingReason::Chosen);
                let noise = choice.noise_px.unwrap();
                assert!((noise - 0.4).abs() <= 0.03, "{case}: {choice:?}");
                let (exact, choice, _) =
                    noisy_table_error(lens, image, max_phi, (grid, 0.0), Smoothing::Auto);
                assert_eq!(choice.weight, 0.0, "{case}: {choice:?}");
                assert!(exact.rms_px < 0.01, "{case}: {exact:?}");
            }
        }
    }

    /// `cargo test -p lut-core --release --lib measure_smoothing -- --ignored --nocapture`.
    #[test]
    #[ignore = "a measurement, not a test"]
    #[allow(clippy::print_stderr)]
    fn measure_smoothing() {
        for (name, lens, image, max_phi) in &lenses() {
            for grid in [(10.0, 15.0), (5.0, 10.0)] {
                let start = std::time::Instant::now();
                let (lens, image, max_phi) = (lens.as_ref(), *image, *max_phi);
                let noisy = (grid, 0.4);
                let (smoothed, choice, n) =
                    noisy_table_error(lens, image, max_phi, noisy, crate::Smoothing::Auto);
                let took = start.elapsed().as_secs_f64();
                let (plain, _, _) =
                    noisy_table_error(lens, image, max_phi, noisy, crate::Smoothing::Off);
                let (exact, exact_choice, _) =
                    noisy_table_error(lens, image, max_phi, (grid, 0.0), crate::Smoothing::Auto);
                eprintln!(
                    "{name} {grid:?} exact, as measured: weight {}, {:.4}/{:.4} px RMS/max",
                    exact_choice.weight, exact.rms_px, exact.max_px
                );
                eprintln!(
                    "{name} {grid:?} ({n} samples, 0.4 px noise): interpolated {:.3}/{:.3}, \
                     smoothed {:.3}/{:.3} px RMS/max; weight {:.3}, noise {:.3} px; {took:.2} s",
                    plain.rms_px,
                    plain.max_px,
                    smoothed.rms_px,
                    smoothed.max_px,
                    choice.weight,
                    choice.noise_px.unwrap_or(f64::NAN)
                );
            }
        }
    }
}
