//! The calibration rig of METHOD.md section 1, photographed: a tube of inner diameter `D` lined
//! with the printed sheet of a [`Target`], closed by its end cap, and a lens inside it on the
//! tube's axis (or, to measure the rig's own error, a little off it).
//!
//! [`Rig::render`] gives the grayscale photo a [`LensModel`] takes of it, so that the suite can
//! test a detector of the sheet's dots on photos it makes itself.
//!
//! Camera coordinates are those of [`Ray::direction`]: x right, y down, z forward along the tube's
//! axis towards the end cap. The nominal projection centre is the origin; the sheet's point
//! `(s, y)` (arc length from the seam, depth below its top edge, as in [`Target::sheet_items`]) is
//! the wall point of azimuth `theta = s / (D / 2)` (counter-clockwise from +x with y up) and
//! height `z` with `y = target.sheet_y_mm(z)`.

use crate::error::{Error, Parameter, Result};
use crate::models::LensModel;
use crate::parallel::for_each_row;
use crate::ray::Ray;
use crate::target::{LineRole, Target, TargetItem};
use image::{ImageBuffer, Luma};
use nalgebra::{Matrix2, Vector2, Vector3};
use std::f64::consts::{PI, TAU};

/// The largest width or height [`Rig::render`] draws, pixels.
const MAX_SIDE_PX: u32 = 16384;
/// The largest supersampling [`Rig::render`] takes (rays per pixel along each axis).
const MAX_SUPERSAMPLING: u32 = 16;
/// The side of a bucket of the drawings' index, mm.
const CELL_MM: f64 = 4.0;
/// The stroke width of an outlined circle, mm.
const OUTLINE_MM: f64 = 0.3;
/// The most buckets of the drawings' index each way.
const MAX_CELLS: usize = 4096;

/// The tube, its lining and the lens: photographs the target as a lens model sees it.
#[derive(Debug, Clone)]
pub struct Rig {
    target: Target,
    /// The lens' projection centre, camera axes, mm from the nominal one.
    lens_offset_mm: Vector3<f64>,
    /// The end cap's height above the nominal projection centre, mm.
    cap_mm: f64,
    /// The tube's inner radius, mm.
    radius_mm: f64,
    /// The unrolled sheet's width (`pi D`) and height, mm.
    sheet_mm: (f64, f64),
    /// The sheet's depth of the nominal projection centre's height (`sheet_y_mm(0)`), mm.
    sheet_y0_mm: f64,
    /// The sheet's ink, in sheet coordinates `(s, y)`.
    sheet: Drawing,
    /// The end cap's ink, about the axis (x right, y down).
    cap: Drawing,
}

impl Rig {
    /// The lens at the nominal projection centre, the cap at the sheet's top edge.
    pub fn new(target: Target) -> Rig {
        let radius_mm = target.options().diameter_mm / 2.0;
        Rig {
            lens_offset_mm: Vector3::zeros(),
            cap_mm: target.cap_height_mm(),
            radius_mm,
            sheet_mm: target.sheet_mm(),
            sheet_y0_mm: target.sheet_y_mm(0.0),
            sheet: Drawing::new(&target.sheet_items()),
            cap: Drawing::new(&target.cap_items()),
            target,
        }
    }

    /// Moves the lens' projection centre by `offset_mm` (camera axes: x right, y down, z along
    /// the axis towards the cap). The lens is not tilted: its axes stay parallel to the tube's.
    /// The centre should stay inside the tube and below the cap; outside, the rig is not
    /// physical and what it shows is unspecified (but finite).
    pub fn with_lens_offset_mm(self, offset_mm: Vector3<f64>) -> Rig {
        Rig {
            lens_offset_mm: offset_mm,
            ..self
        }
    }

    /// The target that lines the tube.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// Ink seen along the ray direction `d` (need not be unit) from the lens: 1 where it meets
    /// ink, 0 on paper (and on the unprinted wall, and for a zero or non-finite `d`).
    ///
    /// The ray meets the wall, or the end cap where the wall point would lie above it. The
    /// sheet's dashed lines are drawn solid and its cut frame ([`LineRole::Mark`]) not at all:
    /// it is cut off in the real rig. Text is not drawn.
    pub fn ink(&self, d: &Vector3<f64>) -> f32 {
        if self.ink_at(d) { 1.0 } else { 0.0 }
    }

    /// Whether the ray along `d` from the lens meets ink.
    fn ink_at(&self, d: &Vector3<f64>) -> bool {
        let o = &self.lens_offset_mm;
        // The wall x^2 + y^2 = R^2: a t^2 + 2 b t + c = 0, the larger root.
        let a = d.x * d.x + d.y * d.y;
        if a > 0.0 {
            let b = o.x * d.x + o.y * d.y;
            let c = o.x * o.x + o.y * o.y - self.radius_mm * self.radius_mm;
            let disc = b * b - a * c;
            if disc >= 0.0 {
                let root = disc.sqrt();
                // Without cancellation: for b > 0, t+ = c / (-b - root).
                let t = if b > 0.0 {
                    c / (-b - root)
                } else {
                    (root - b) / a
                };
                if t > 0.0 {
                    let p = o + t * d;
                    if p.z <= self.cap_mm {
                        return self.sheet_ink(&p);
                    }
                }
            }
        }
        if d.z > 0.0 {
            let t = (self.cap_mm - o.z) / d.z;
            if t > 0.0 {
                return self.cap.ink(o.x + t * d.x, o.y + t * d.y);
            }
        }
        false
    }

    /// The sheet's ink at the wall point `p`.
    fn sheet_ink(&self, p: &Vector3<f64>) -> bool {
        let y = self.sheet_y0_mm - p.z;
        if !(y >= 0.0 && y <= self.sheet_mm.1) {
            return false;
        }
        let mut theta = (-p.y).atan2(p.x);
        if theta < 0.0 {
            theta += TAU;
        }
        let mut s = theta * self.radius_mm;
        if s >= self.sheet_mm.0 {
            s -= self.sheet_mm.0;
        }
        self.sheet.ink(s, y)
    }

    /// The photo `lens` takes: width x height, value 1 for paper and 0 for ink (linear light),
    /// each pixel the mean of `supersampling` x `supersampling` rays through it (on a regular
    /// grid inside the pixel); 0 (black) where no ray lands (outside the lens' image circle,
    /// beyond [`LensModel::max_phi_rad`] or where the model folds back on itself).
    ///
    /// The lens model only maps rays to pixels, so the rays are found by inverting it: Newton's
    /// method in the azimuthal plane of [`Ray::azimuthal`] (smooth, no pole on the axis) at the
    /// `(width + 1) x (height + 1)` pixel *corners*, to 1e-6 px, marching from the axis' pixel
    /// outward: down and up the corner column nearest the axis' pixel, then along each row.
    /// A row's march stops where two corners in a row have no ray, so the lens' image is taken
    /// to meet each row and that column in one stretch (true of every model's image circle or
    /// ellipse). A pixel whose four corners all have rays samples the rays bilinearly
    /// interpolated between them (in the azimuthal plane); a pixel on the image's edge, with
    /// only some, inverts the model at each of its samples instead, so that the image circle's
    /// edge is antialiased. A sample without a ray counts as black.
    ///
    /// Fails on a width or height of 0 or over 16384, a supersampling of 0 or over 16, or a
    /// lens model that does not image the ray on its axis.
    pub fn render(
        &self,
        lens: &dyn LensModel,
        width: u32,
        height: u32,
        supersampling: u32,
    ) -> Result<ImageBuffer<Luma<f32>, Vec<f32>>> {
        for (what, value) in [("width", width), ("height", height)] {
            if value == 0 || value > MAX_SIDE_PX {
                return Err(Error::parameter(
                    Parameter::Canvas,
                    format!("a rendered photo's {what} of {value} px is outside 1..={MAX_SIDE_PX}"),
                ));
            }
        }
        if supersampling == 0 || supersampling > MAX_SUPERSAMPLING {
            return Err(Error::parameter(
                Parameter::Supersampling,
                format!(
                    "a supersampling of {supersampling} rays per pixel side is outside \
                     1..={MAX_SUPERSAMPLING}"
                ),
            ));
        }
        let inverter = Inverter::new(lens)?;
        let corners = Corners::new(&inverter, width as usize, height as usize);
        let (w, n) = (width as usize, supersampling as usize);
        // Sample k of n along a pixel side, as a fraction of the side.
        let fractions: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) / n as f64).collect();
        let per_pixel = (n * n) as f32;
        let mut pixels = vec![0.0f32; w * height as usize];
        for_each_row(
            &mut pixels,
            w,
            || (),
            |_, j, row| {
                for (i, out) in row.iter_mut().enumerate() {
                    let c = [
                        corners.get(i, j),
                        corners.get(i + 1, j),
                        corners.get(i, j + 1),
                        corners.get(i + 1, j + 1),
                    ];
                    let mut paper = 0u32;
                    if let [Some(c00), Some(c10), Some(c01), Some(c11)] = c {
                        for &v in &fractions {
                            let left = lerp(c00, c01, v);
                            let right = lerp(c10, c11, v);
                            for &u in &fractions {
                                let az = lerp(left, right, u);
                                if !self.ink_at(&azimuthal_direction(az)) {
                                    paper += 1;
                                }
                            }
                        }
                    } else if let Some((k, az)) =
                        c.iter().enumerate().find_map(|(k, a)| a.map(|a| (k, a)))
                    {
                        // On the image's edge: each sample from a corner that has a ray.
                        let corner =
                            Vector2::new((i + k % 2) as f64 - 0.5, (j + k / 2) as f64 - 0.5);
                        let from = Solution {
                            az: Vector2::new(az[0], az[1]),
                            px: corner,
                        };
                        for &v in &fractions {
                            for &u in &fractions {
                                let target = Vector2::new(i as f64 - 0.5 + u, j as f64 - 0.5 + v);
                                let mut jinv = None;
                                if let Some(s) = inverter.solve(target, from, &mut jinv)
                                    && !self.ink_at(&azimuthal_direction([s.az.x, s.az.y]))
                                {
                                    paper += 1;
                                }
                            }
                        }
                    }
                    *out = paper as f32 / per_pixel;
                }
            },
        );
        Ok(ImageBuffer::from_raw(width, height, pixels).expect("one value per pixel"))
    }
}

/// `a + t (b - a)`.
fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// The unit direction of the azimuthal-plane point `az` (see [`Ray::azimuthal`]), without the
/// round trip through `theta`.
fn azimuthal_direction(az: [f64; 2]) -> Vector3<f64> {
    let phi = az[0].hypot(az[1]);
    if phi == 0.0 {
        return Vector3::new(0.0, 0.0, 1.0);
    }
    let (sp, cp) = phi.sin_cos();
    let k = sp / phi;
    Vector3::new(k * az[0], -k * az[1], cp)
}

// ---------------------------------------------------------------------------------------------
// The drawings' ink.

/// One inked shape, mm.
#[derive(Debug, Clone)]
enum Shape {
    /// A straight stroke with butt ends (SVG's default): from `a` along the unit `dir` for
    /// `length`, `half_width` either side.
    Stroke {
        a: [f64; 2],
        dir: [f64; 2],
        length: f64,
        half_width: f64,
    },
    /// A filled disc.
    Disc { centre: [f64; 2], radius2: f64 },
    /// A circle's outline: between the two radii (squared).
    Annulus {
        centre: [f64; 2],
        inner2: f64,
        outer2: f64,
    },
    /// A filled polygon, even-odd.
    Polygon { points: Vec<[f64; 2]> },
}

impl Shape {
    fn contains(&self, x: f64, y: f64) -> bool {
        match self {
            Shape::Stroke {
                a,
                dir,
                length,
                half_width,
            } => {
                let (vx, vy) = (x - a[0], y - a[1]);
                let along = vx * dir[0] + vy * dir[1];
                let across = vx * dir[1] - vy * dir[0];
                along >= 0.0 && along <= *length && across.abs() <= *half_width
            }
            Shape::Disc { centre, radius2 } => {
                let (dx, dy) = (x - centre[0], y - centre[1]);
                dx * dx + dy * dy <= *radius2
            }
            Shape::Annulus {
                centre,
                inner2,
                outer2,
            } => {
                let (dx, dy) = (x - centre[0], y - centre[1]);
                let r2 = dx * dx + dy * dy;
                r2 >= *inner2 && r2 <= *outer2
            }
            Shape::Polygon { points } => {
                let mut inside = false;
                let mut prev = points[points.len() - 1];
                for &p in points {
                    if (p[1] > y) != (prev[1] > y)
                        && x < p[0] + (y - p[1]) * (prev[0] - p[0]) / (prev[1] - p[1])
                    {
                        inside = !inside;
                    }
                    prev = p;
                }
                inside
            }
        }
    }
}

/// A drawing's inked shapes with a bucket grid of their bounding boxes, so that a point's ink
/// costs a few shape tests.
#[derive(Clone)]
struct Drawing {
    shapes: Vec<Shape>,
    /// Each shape's bounding box `[x0, y0, x1, y1]`.
    boxes: Vec<[f64; 4]>,
    /// The grid's top-left corner, mm.
    origin: [f64; 2],
    /// A cell's width and height, mm.
    cell_mm: [f64; 2],
    /// Cells across and down.
    cells: (usize, usize),
    /// Where each cell's shape indices start in `entries` (one more than there are cells).
    starts: Vec<u32>,
    entries: Vec<u32>,
}

impl std::fmt::Debug for Drawing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Drawing")
            .field("shapes", &self.shapes.len())
            .field("cells", &self.cells)
            .finish()
    }
}

impl Drawing {
    /// The ink of `items`: lines (dashed ones solid, [`LineRole::Mark`] ones left out), circles
    /// (an outline stroked [`OUTLINE_MM`] wide) and polygons; text and anything else is left out.
    fn new(items: &[TargetItem]) -> Drawing {
        let mut shapes = Vec::new();
        let mut boxes = Vec::new();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        for item in items {
            match item {
                TargetItem::Line {
                    from,
                    to,
                    width_mm,
                    role,
                    ..
                } => {
                    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
                    let length = dx.hypot(dy);
                    let hw = width_mm / 2.0;
                    if matches!(role, LineRole::Mark)
                        || !(length > 0.0 && hw > 0.0)
                        || !finite(&[from.0, from.1, to.0, to.1, hw])
                    {
                        continue;
                    }
                    shapes.push(Shape::Stroke {
                        a: [from.0, from.1],
                        dir: [dx / length, dy / length],
                        length,
                        half_width: hw,
                    });
                    boxes.push([
                        from.0.min(to.0) - hw,
                        from.1.min(to.1) - hw,
                        from.0.max(to.0) + hw,
                        from.1.max(to.1) + hw,
                    ]);
                }
                TargetItem::Circle {
                    centre,
                    radius_mm,
                    filled,
                } => {
                    let c = [centre.0, centre.1];
                    if !(finite(&[c[0], c[1], *radius_mm]) && *radius_mm > 0.0) {
                        continue;
                    }
                    let reach = if *filled {
                        shapes.push(Shape::Disc {
                            centre: c,
                            radius2: radius_mm * radius_mm,
                        });
                        *radius_mm
                    } else {
                        let inner = (radius_mm - OUTLINE_MM / 2.0).max(0.0);
                        let outer = radius_mm + OUTLINE_MM / 2.0;
                        shapes.push(Shape::Annulus {
                            centre: c,
                            inner2: inner * inner,
                            outer2: outer * outer,
                        });
                        outer
                    };
                    boxes.push([c[0] - reach, c[1] - reach, c[0] + reach, c[1] + reach]);
                }
                TargetItem::Polygon { points } => {
                    if points.len() < 3 || !points.iter().all(|p| finite(&[p.0, p.1])) {
                        continue;
                    }
                    let mut b = [
                        f64::INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::NEG_INFINITY,
                    ];
                    for p in points {
                        b = [b[0].min(p.0), b[1].min(p.1), b[2].max(p.0), b[3].max(p.1)];
                    }
                    shapes.push(Shape::Polygon {
                        points: points.iter().map(|p| [p.0, p.1]).collect(),
                    });
                    boxes.push(b);
                }
                // Text, and whatever the target draws that this rig does not know of.
                _ => {}
            }
        }
        let mut extent = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for b in &boxes {
            extent = [
                extent[0].min(b[0]),
                extent[1].min(b[1]),
                extent[2].max(b[2]),
                extent[3].max(b[3]),
            ];
        }
        if boxes.is_empty() {
            extent = [0.0; 4];
        }
        // Cells of CELL_MM, at most MAX_CELLS each way (a huge tube gets coarser ones).
        let size = |span: f64| (span / MAX_CELLS as f64).max(CELL_MM);
        let cell_mm = [size(extent[2] - extent[0]), size(extent[3] - extent[1])];
        let count = |span: f64, cell: f64| ((span / cell).floor() as usize + 1).min(MAX_CELLS);
        let cells = (
            count(extent[2] - extent[0], cell_mm[0]),
            count(extent[3] - extent[1], cell_mm[1]),
        );
        let origin = [extent[0], extent[1]];
        // Two passes: count each cell's shapes, then fill them in.
        let span_of = |b: &[f64; 4]| {
            let at = |v: f64, o: f64, c: f64, n: usize| {
                (((v - o) / c).floor().max(0.0) as usize).min(n - 1)
            };
            (
                at(b[0], origin[0], cell_mm[0], cells.0)..=at(b[2], origin[0], cell_mm[0], cells.0),
                at(b[1], origin[1], cell_mm[1], cells.1)..=at(b[3], origin[1], cell_mm[1], cells.1),
            )
        };
        let mut starts = vec![0u32; cells.0 * cells.1 + 1];
        for b in &boxes {
            let (xs, ys) = span_of(b);
            for cy in ys {
                for cx in xs.clone() {
                    starts[cy * cells.0 + cx + 1] += 1;
                }
            }
        }
        for k in 1..starts.len() {
            starts[k] += starts[k - 1];
        }
        let mut fill = starts.clone();
        let mut entries = vec![0u32; starts[starts.len() - 1] as usize];
        for (index, b) in boxes.iter().enumerate() {
            let (xs, ys) = span_of(b);
            for cy in ys {
                for cx in xs.clone() {
                    let slot = &mut fill[cy * cells.0 + cx];
                    entries[*slot as usize] = index as u32;
                    *slot += 1;
                }
            }
        }
        Drawing {
            shapes,
            boxes,
            origin,
            cell_mm,
            cells,
            starts,
            entries,
        }
    }

    /// Whether `(x, y)` is inked.
    fn ink(&self, x: f64, y: f64) -> bool {
        let fx = (x - self.origin[0]) / self.cell_mm[0];
        let fy = (y - self.origin[1]) / self.cell_mm[1];
        // Also false for NaN.
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.cells.0 as f64 && fy < self.cells.1 as f64) {
            return false;
        }
        let cell = fy as usize * self.cells.0 + fx as usize;
        let range = self.starts[cell] as usize..self.starts[cell + 1] as usize;
        self.entries[range].iter().any(|&k| {
            let b = &self.boxes[k as usize];
            x >= b[0]
                && x <= b[2]
                && y >= b[1]
                && y <= b[3]
                && self.shapes[k as usize].contains(x, y)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Pixel -> ray: the lens model inverted.

/// A pixel's residual below which its ray is found, pixels.
const TOLERANCE_PX: f64 = 1e-6;
/// The step of the Jacobian's central differences, radians in the azimuthal plane.
const DIFFERENCE_RAD: f64 = 1e-6;
/// Newton iterations before a pixel is given up.
const MAX_ITERATIONS: usize = 12;
/// The longest step of the march from the axis' pixel to the first corner, pixels.
const CONTINUATION_STEP_PX: f64 = 4.0;

/// A ray in the azimuthal plane and the pixel where the model puts it.
#[derive(Debug, Clone, Copy)]
struct Solution {
    az: Vector2<f64>,
    px: Vector2<f64>,
}

/// Finds the ray of a pixel: Newton's method on `project(Ray::from_azimuthal(az)) = pixel`.
struct Inverter<'a> {
    lens: &'a dyn LensModel,
    /// The model's `max_phi_rad`, at most pi.
    max_phi_rad: f64,
    /// The sign of the Jacobian's determinant on the axis: a solution where it has the other
    /// sign lies where the model folds back on itself.
    det_sign: f64,
    /// The axis' ray and pixel.
    axis: Solution,
}

impl<'a> Inverter<'a> {
    fn new(lens: &'a dyn LensModel) -> Result<Self> {
        let mut inverter = Inverter {
            lens,
            max_phi_rad: lens.max_phi_rad().min(PI),
            det_sign: 0.0,
            axis: Solution {
                az: Vector2::zeros(),
                px: Vector2::zeros(),
            },
        };
        let px = inverter.project(Vector2::zeros()).ok_or_else(|| {
            Error::parameter(
                Parameter::ModelLimit,
                format!("the lens model {lens:?} images no pixel for the ray on its axis"),
            )
        })?;
        inverter.axis.px = px;
        if let Some(m) = inverter.inverse_jacobian(&inverter.axis) {
            inverter.det_sign = m.determinant().signum();
        }
        Ok(inverter)
    }

    /// The pixel of the azimuthal-plane point `az`, if the model images it and it is within
    /// the model's largest phi.
    fn project(&self, az: Vector2<f64>) -> Option<Vector2<f64>> {
        let phi = az.x.hypot(az.y);
        if phi.is_nan() || phi > self.max_phi_rad {
            return None;
        }
        let p = self.lens.project(Ray::from_azimuthal([az.x, az.y]))?;
        (p.x.is_finite() && p.y.is_finite()).then(|| Vector2::new(p.x, p.y))
    }

    /// `az` pulled in to the model's largest phi, and whether it had to be.
    fn clamp(&self, az: Vector2<f64>) -> (Vector2<f64>, bool) {
        let phi = az.x.hypot(az.y);
        if phi > self.max_phi_rad {
            (az * (self.max_phi_rad / phi * (1.0 - 1e-12)), true)
        } else {
            (az, false)
        }
    }

    /// The inverse of d pixel / d az at `s`, by central differences (one-sided at the edge of
    /// what the model images).
    fn inverse_jacobian(&self, s: &Solution) -> Option<Matrix2<f64>> {
        let h = DIFFERENCE_RAD;
        let mut columns = [Vector2::zeros(); 2];
        for (k, column) in columns.iter_mut().enumerate() {
            let mut e = Vector2::zeros();
            e[k] = h;
            *column = match (self.project(s.az + e), self.project(s.az - e)) {
                (Some(p), Some(m)) => (p - m) / (2.0 * h),
                (Some(p), None) => (p - s.px) / h,
                (None, Some(m)) => (s.px - m) / h,
                (None, None) => return None,
            };
        }
        Matrix2::from_columns(&columns).try_inverse()
    }

    /// The ray of pixel `target`, starting from `from` (a nearby pixel's ray). `jinv` is the
    /// inverse Jacobian to use (`None`: compute one); it is updated, for the next pixel of a
    /// march to start from, and computed afresh whenever the steps it gives converge slowly.
    /// `None` if no ray within the model's largest phi converges to within [`TOLERANCE_PX`]
    /// (or it lies beyond a fold).
    fn solve(
        &self,
        target: Vector2<f64>,
        from: Solution,
        jinv: &mut Option<Matrix2<f64>>,
    ) -> Option<Solution> {
        let mut current = from;
        let mut residual = current.px - target;
        let mut norm = residual.norm();
        let mut clamped = 0;
        for _ in 0..MAX_ITERATIONS {
            if norm < TOLERANCE_PX {
                return match jinv {
                    Some(m) if m.determinant() * self.det_sign < 0.0 => None,
                    _ => Some(current),
                };
            }
            let fresh = jinv.is_none();
            let m = match *jinv {
                Some(m) => m,
                None => {
                    let m = self.inverse_jacobian(&current)?;
                    *jinv = Some(m);
                    m
                }
            };
            let step = -(m * residual);
            let mut scale = 1.0;
            let mut accepted = None;
            // A line search with a fresh Jacobian; a stale one that does not help is refreshed.
            for _ in 0..8 {
                let (az, was_clamped) = self.clamp(current.az + scale * step);
                if was_clamped {
                    // Twice pushed past the largest phi: the pixel is outside the image.
                    clamped += 1;
                    if clamped >= 2 {
                        return None;
                    }
                }
                if let Some(px) = self.project(az) {
                    let r = px - target;
                    let n = r.norm();
                    if n < norm {
                        accepted = Some((Solution { az, px }, r, n));
                        break;
                    }
                }
                if !fresh {
                    break;
                }
                scale *= 0.5;
            }
            match accepted {
                Some((s, r, n)) => {
                    if n > 0.1 * norm {
                        *jinv = None;
                    } else {
                        // Broyden's update: the inverse Jacobian that maps this step's change
                        // of pixel onto its change of ray (the next pixel of a march lies the
                        // same way).
                        let (ds, dy) = (s.az - current.az, s.px - current.px);
                        let hy = m * dy;
                        let denominator = ds.dot(&hy);
                        if denominator.abs() > 1e-300 {
                            *jinv = Some(m + (ds - hy) * (ds.transpose() * m) / denominator);
                        }
                    }
                    current = s;
                    residual = r;
                    norm = n;
                }
                None if fresh => return None,
                None => *jinv = None,
            }
        }
        None
    }

    /// Solves the pixels `targets` in turn, each from the last one solved (the first from
    /// `start`), and hands each solution to `found`; stops after two pixels in a row without a
    /// ray.
    fn march(
        &self,
        start: Solution,
        targets: impl Iterator<Item = (usize, Vector2<f64>)>,
        mut found: impl FnMut(usize, Solution),
    ) {
        let mut last = start;
        let mut jinv = None;
        let mut misses = 0;
        for (index, target) in targets {
            match self.solve(target, last, &mut jinv) {
                Some(s) => {
                    found(index, s);
                    last = s;
                    misses = 0;
                }
                None => {
                    jinv = None;
                    misses += 1;
                    if misses >= 2 {
                        return;
                    }
                }
            }
        }
    }
}

/// The rays of a photo's pixel corners: corner `(i, j)` is the pixel position
/// `(i - 0.5, j - 0.5)`, `i` in `0..=width`, `j` in `0..=height`.
struct Corners {
    /// Corners across (`width + 1`).
    across: usize,
    /// The azimuthal-plane point of each corner, row by row; NaN where it has none.
    az: Vec<[f64; 2]>,
}

impl Corners {
    /// Inverts the model at every corner of a `width` x `height` photo (see [`Rig::render`]).
    fn new(inverter: &Inverter, width: usize, height: usize) -> Corners {
        let (across, down) = (width + 1, height + 1);
        let mut az = vec![[f64::NAN; 2]; across * down];
        let position = |i: usize, j: usize| Vector2::new(i as f64 - 0.5, j as f64 - 0.5);
        // The corner nearest the axis' pixel (or the photo's corner nearest it).
        let nearest = |v: f64, n: usize| (v + 0.5).round().clamp(0.0, (n - 1) as f64) as usize;
        let axis = inverter.axis;
        let (i0, j0) = (nearest(axis.px.x, across), nearest(axis.px.y, down));
        // From the axis' pixel to that corner in short steps.
        let goal = position(i0, j0);
        let steps = ((goal - axis.px).norm() / CONTINUATION_STEP_PX)
            .ceil()
            .max(1.0) as usize;
        let mut seed = None;
        inverter.march(
            axis,
            (1..=steps).map(|k| (k, axis.px + (goal - axis.px) * (k as f64 / steps as f64))),
            |k, s| {
                if k == steps {
                    seed = Some(s);
                }
            },
        );
        let Some(seed) = seed else {
            return Corners { across, az };
        };
        // Down and up column i0.
        let mut column: Vec<Option<Solution>> = vec![None; down];
        column[j0] = Some(seed);
        inverter.march(
            seed,
            (j0 + 1..down).map(|j| (j, position(i0, j))),
            |j, s| column[j] = Some(s),
        );
        inverter.march(seed, (0..j0).rev().map(|j| (j, position(i0, j))), |j, s| {
            column[j] = Some(s)
        });
        // Along each row, right and left from the column.
        for_each_row(
            &mut az,
            across,
            || (),
            |_, j, row| {
                let Some(start) = column[j] else {
                    return;
                };
                row[i0] = [start.az.x, start.az.y];
                let mut put = |i: usize, s: Solution| row[i] = [s.az.x, s.az.y];
                inverter.march(
                    start,
                    (i0 + 1..across).map(|i| (i, position(i, j))),
                    &mut put,
                );
                inverter.march(start, (0..i0).rev().map(|i| (i, position(i, j))), &mut put);
            },
        );
        Corners { across, az }
    }

    /// Corner `(i, j)`'s azimuthal-plane point, if it has a ray.
    fn get(&self, i: usize, j: usize) -> Option<[f64; 2]> {
        let a = self.az[j * self.across + i];
        (!a[0].is_nan()).then_some(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{Ideal, IdealProjection, Intrinsics, KannalaBrandt};
    use crate::target::TargetOptions;
    use nalgebra::Point2;

    fn rig() -> Rig {
        Rig::new(Target::new(TargetOptions::default()).unwrap())
    }

    fn ink_deg(rig: &Rig, phi_deg: f64, theta_deg: f64) -> f32 {
        rig.ink(&Ray::from_degrees(phi_deg, theta_deg).direction())
    }

    /// A 190-degree equidistant lens whose image circle just fits a `side` x `side` photo.
    fn equidistant(side: u32) -> Ideal {
        let c = (f64::from(side) - 1.0) / 2.0;
        Ideal::from_image_circle(
            IdealProjection::Equidistant,
            f64::from(side),
            190.0,
            Point2::new(c, c),
        )
        .unwrap()
    }

    /// A Kannala-Brandt lens with real distortion, its axis off the photo's centre.
    fn kannala_brandt() -> KannalaBrandt {
        KannalaBrandt::new(
            Intrinsics::new(150.0, 152.0, 203.3, 148.1),
            [0.05, -0.01, 0.003, -0.0005],
        )
        .unwrap()
    }

    #[test]
    fn ink_on_dots_and_in_cells() {
        let rig = rig();
        // Crossings' dots, the theta = 0 column's larger ones, the direction dot and the cap dot.
        for (phi, theta) in [(40.0, 30.0), (10.0, 0.0), (90.0, 345.0), (50.0, 180.0)] {
            assert_eq!(ink_deg(&rig, phi, theta), 1.0, "{phi} {theta}");
        }
        let (phi, theta) = rig.target().direction_dot_deg().unwrap();
        assert_eq!(ink_deg(&rig, phi, theta), 1.0);
        assert_eq!(rig.ink(&Vector3::new(0.0, 0.0, 1.0)), 1.0);
        // The direction need not be unit.
        assert_eq!(
            rig.ink(&(5.0 * Ray::from_degrees(40.0, 30.0).direction())),
            1.0
        );
        // Cells' middles, away from every line; the cap around its dot.
        for (phi, theta) in [(45.0, 22.5), (25.0, 97.5), (85.0, 307.5), (3.0, 40.0)] {
            assert_eq!(ink_deg(&rig, phi, theta), 0.0, "{phi} {theta}");
        }
        // Just inside and outside the dot's angular radius (0.01 rad).
        let r = crate::target::DOT_RADIUS_RAD.to_degrees();
        assert_eq!(ink_deg(&rig, 40.0 + 0.9 * r, 30.0), 1.0);
        assert_eq!(ink_deg(&rig, 40.0 + 1.1 * r, 30.0), 0.0);
        // On a ring's line between two columns; below the sheet (behind the lens); degenerate.
        assert_eq!(ink_deg(&rig, 40.0, 22.5), 1.0);
        assert_eq!(ink_deg(&rig, 120.0, 22.5), 0.0);
        assert_eq!(ink_deg(&rig, 180.0, 0.0), 0.0);
        assert_eq!(rig.ink(&Vector3::zeros()), 0.0);
        assert_eq!(rig.ink(&Vector3::new(f64::NAN, 0.0, 1.0)), 0.0);
    }

    #[test]
    fn an_offset_lens_sees_the_dots_elsewhere() {
        let target = Target::new(TargetOptions::default()).unwrap();
        let (phi, theta) = (40.0f64, 30.0f64);
        let ring = target.ring_height_mm(phi);
        let r = target.options().diameter_mm / 2.0;
        let (st, ct) = theta.to_radians().sin_cos();
        let dot = Vector3::new(r * ct, -r * st, ring);
        // 3 mm up the axis: the nominal ray meets the wall 3 mm higher, in the column's gap
        // (the dot reaches about 2 mm up and down, the line stops about 5 mm away).
        let offset = Vector3::new(0.0, 0.0, 3.0);
        let moved = Rig::new(target.clone()).with_lens_offset_mm(offset);
        let nominal = Ray::from_degrees(phi, theta).direction();
        assert_eq!(moved.ink(&nominal), 0.0);
        assert_eq!(moved.ink(&(dot - offset)), 1.0);
        // 1 mm sideways, towards the dot: the ray to the dot's centre from there, and the
        // nominal ray meets the wall about 1.3 mm further along it, still on the dot.
        let offset = Vector3::new(ct, -st, 0.0);
        let moved = Rig::new(target.clone()).with_lens_offset_mm(offset);
        assert_eq!(moved.ink(&(dot - offset)), 1.0);
        assert_eq!(moved.ink(&nominal), 1.0);
        // 2 mm across the column: the nominal ray misses the dot (1.3 mm wide each side).
        let offset = Vector3::new(-2.0 * st, -2.0 * ct, 0.0);
        let moved = Rig::new(target).with_lens_offset_mm(offset);
        assert_eq!(moved.ink(&nominal), 0.0);
        assert_eq!(moved.ink(&(dot - offset)), 1.0);
        // The cap dot is still on the axis, seen from the offset centre.
        assert_eq!(moved.ink(&(Vector3::new(0.0, 0.0, 500.0) - offset)), 1.0);
    }

    #[test]
    fn a_photo_through_an_equidistant_lens() {
        let rig = rig();
        let lens = equidistant(600);
        let photo = rig.render(&lens, 600, 600, 2).unwrap();
        assert_eq!(photo.dimensions(), (600, 600));
        let at = |phi: f64, theta: f64| {
            let p = lens.project(Ray::from_degrees(phi, theta)).unwrap();
            photo.get_pixel(p.x.round() as u32, p.y.round() as u32).0[0]
        };
        for (phi, theta) in [(40.0, 30.0), (70.0, 135.0), (0.0, 0.0)] {
            assert!(at(phi, theta) < 0.2, "{phi} {theta}: {}", at(phi, theta));
        }
        for (phi, theta) in [(45.0, 22.5), (65.0, 232.5), (85.0, 352.5)] {
            assert!(at(phi, theta) > 0.9, "{phi} {theta}: {}", at(phi, theta));
        }
        // Outside the image circle; every pixel in [0, 1].
        for (x, y) in [(0, 0), (599, 0), (0, 599), (599, 599), (20, 40)] {
            assert_eq!(photo.get_pixel(x, y).0[0], 0.0);
        }
        assert!(photo.pixels().all(|p| (0.0..=1.0).contains(&p.0[0])));
        // No holes: pixels well inside the circle see paper or ink, those well outside none.
        let c = 299.5;
        for (x, y, p) in photo.enumerate_pixels() {
            let r = (f64::from(x) - c).hypot(f64::from(y) - c);
            if r > 301.5 {
                assert_eq!(p.0[0], 0.0, "{x} {y}");
            }
        }
        // Ink covers some of the inside, and most of it is paper.
        let inside: Vec<f32> = photo
            .enumerate_pixels()
            .filter(|(x, y, _)| (f64::from(*x) - c).hypot(f64::from(*y) - c) < 290.0)
            .map(|(_, _, p)| p.0[0])
            .collect();
        let dark = inside.iter().filter(|&&v| v < 0.5).count() as f64 / inside.len() as f64;
        assert!(dark > 0.01 && dark < 0.3, "{dark}");
        // The image circle's edge is antialiased: some pixels there are partly covered.
        let edge = photo
            .enumerate_pixels()
            .filter(|(x, y, p)| {
                let r = (f64::from(*x) - c).hypot(f64::from(*y) - c);
                (r - 300.0).abs() < 1.0 && p.0[0] > 0.0 && p.0[0] < 1.0
            })
            .count();
        assert!(edge > 0, "{edge}");
    }

    #[test]
    fn the_rays_project_back_to_their_pixels() {
        let lenses: [(&dyn LensModel, u32, u32); 2] =
            [(&equidistant(301), 301, 301), (&kannala_brandt(), 400, 300)];
        for (lens, w, h) in lenses {
            let inverter = Inverter::new(lens).unwrap();
            let corners = Corners::new(&inverter, w as usize, h as usize);
            let back = |az: [f64; 2], x: f64, y: f64| {
                let p = lens.project(Ray::from_azimuthal(az)).unwrap();
                (p - Point2::new(x, y)).norm()
            };
            let (mut found, mut worst, mut worst_sub) = (0, 0.0f64, 0.0f64);
            for j in 0..=h as usize {
                for i in 0..=w as usize {
                    let Some(az) = corners.get(i, j) else {
                        continue;
                    };
                    found += 1;
                    worst = worst.max(back(az, i as f64 - 0.5, j as f64 - 0.5));
                    // A pixel's interpolated samples.
                    if i < w as usize && j < h as usize {
                        let c = [
                            corners.get(i + 1, j),
                            corners.get(i, j + 1),
                            corners.get(i + 1, j + 1),
                        ];
                        if let [Some(c10), Some(c01), Some(c11)] = c {
                            for (u, v) in [(0.5, 0.5), (1.0 / 6.0, 5.0 / 6.0)] {
                                let a = lerp(lerp(az, c01, v), lerp(c10, c11, v), u);
                                let x = i as f64 - 0.5 + u;
                                worst_sub = worst_sub.max(back(a, x, j as f64 - 0.5 + v));
                            }
                        }
                    }
                }
            }
            assert!(worst < 1e-5, "{lens:?}: {worst}");
            assert!(worst_sub < 1e-3, "{lens:?}: {worst_sub}");
            let all = (w as usize + 1) * (h as usize + 1);
            if w == 301 {
                // The image circle of radius 150.5 px: pi r^2 of the corners, to a row or so.
                let expected = PI * 150.5 * 150.5;
                assert!(
                    (found as f64 - expected).abs() < 1000.0,
                    "{found} {expected}"
                );
                // Nothing outside it.
                for j in 0..=h as usize {
                    for i in 0..=w as usize {
                        let r = (i as f64 - 0.5 - 150.0).hypot(j as f64 - 0.5 - 150.0);
                        if r > 150.6 {
                            assert!(corners.get(i, j).is_none(), "{i} {j}");
                        } else if r < 150.4 {
                            assert!(corners.get(i, j).is_some(), "{i} {j}");
                        }
                    }
                }
            } else {
                // The Kannala-Brandt lens sees the whole photo.
                assert_eq!(found, all);
            }
        }
    }

    #[test]
    fn a_pixel_centre_and_its_sub_samples_by_newton() {
        // A single ray solved far from its start, by the same Newton steps.
        let lens = kannala_brandt();
        let inverter = Inverter::new(&lens).unwrap();
        let mut jinv = None;
        let target = Vector2::new(380.0, 20.0);
        let s = inverter.solve(target, inverter.axis, &mut jinv);
        // 200 px from the axis in one go may or may not converge; the march always does.
        if let Some(s) = s {
            assert!((inverter.project(s.az).unwrap() - target).norm() < 1e-5);
        }
        let mut last = None;
        inverter.march(
            inverter.axis,
            (1..=50).map(|k| {
                let t = f64::from(k) / 50.0;
                (
                    k as usize,
                    inverter.axis.px + (target - inverter.axis.px) * t,
                )
            }),
            |k, s| {
                if k == 50 {
                    last = Some(s);
                }
            },
        );
        let last = last.unwrap();
        assert!((inverter.project(last.az).unwrap() - target).norm() < 1e-5);
    }

    #[test]
    fn bad_parameters() {
        let rig = rig();
        let lens = equidistant(64);
        let message = |w, h, n| rig.render(&lens, w, h, n).unwrap_err().to_string();
        assert!(message(0, 10, 1).contains("width of 0 px"));
        assert!(message(10, 16385, 1).contains("height of 16385 px"));
        assert!(message(10, 10, 0).contains("supersampling of 0"));
        assert!(message(10, 10, 17).contains("supersampling of 17"));
        assert_eq!(rig.render(&lens, 1, 1, 16).unwrap().dimensions(), (1, 1));
    }

    #[test]
    fn a_lens_off_the_photo_and_a_folding_model() {
        let rig = rig();
        // The axis' pixel is off the photo: the march starts from the photo's nearest corner.
        let lens = Ideal::new(
            IdealProjection::Equidistant,
            100.0,
            Point2::new(-30.0, 50.0),
        )
        .unwrap();
        let photo = rig.render(&lens, 80, 60, 1).unwrap();
        assert!(photo.pixels().all(|p| (0.0..=1.0).contains(&p.0[0])));
        let lit = photo.pixels().filter(|p| p.0[0] > 0.0).count();
        assert!(lit > 80 * 60 / 2, "{lit}");
        // k1 < 0 folds back: r(phi) = phi (1 - 0.2 phi^2) peaks at phi = 1.29 rad, r = 0.86.
        let folding = KannalaBrandt::new(
            Intrinsics::new(100.0, 100.0, 100.0, 100.0),
            [-0.2, 0.0, 0.0, 0.0],
        )
        .unwrap();
        let inverter = Inverter::new(&folding).unwrap();
        let corners = Corners::new(&inverter, 200, 200);
        for j in 0..=200 {
            for i in 0..=200 {
                let r = (i as f64 - 100.5).hypot(j as f64 - 100.5);
                match corners.get(i, j) {
                    Some(az) => {
                        let phi = az[0].hypot(az[1]);
                        assert!(phi < 1.3, "{i} {j}: {phi}");
                        assert!(r < 86.2, "{i} {j}: {r}");
                    }
                    None => assert!(r > 85.0, "{i} {j}: {r}"),
                }
            }
        }
    }

    /// A 2000 x 1500 photo, supersampling 3: `cargo test --release -p lut-core --lib
    /// rig::tests::render_time -- --ignored --nocapture`.
    #[test]
    #[ignore]
    #[allow(clippy::print_stderr)]
    fn render_time() {
        let rig = rig();
        let circle = Ideal::from_image_circle(
            IdealProjection::Equidistant,
            1500.0,
            190.0,
            Point2::new(999.5, 749.5),
        )
        .unwrap();
        let frame = KannalaBrandt::new(
            Intrinsics::new(700.0, 700.0, 999.5, 749.5),
            [0.05, -0.01, 0.003, -0.0005],
        )
        .unwrap();
        let lenses: [(&str, &dyn LensModel); 2] =
            [("190-degree circle", &circle), ("full-frame KB", &frame)];
        for (name, lens) in lenses {
            let start = std::time::Instant::now();
            let inverter = Inverter::new(lens).unwrap();
            let corners = Corners::new(&inverter, 2000, 1500);
            let inverted = start.elapsed();
            drop(corners);
            let start = std::time::Instant::now();
            let photo = rig.render(lens, 2000, 1500, 3).unwrap();
            eprintln!(
                "{name}: corners {:.3} s, render {:.3} s ({} cores)",
                inverted.as_secs_f64(),
                start.elapsed().as_secs_f64(),
                std::thread::available_parallelism().map_or(1, |n| n.get())
            );
            assert_eq!(photo.dimensions(), (2000, 1500));
        }
    }
}
