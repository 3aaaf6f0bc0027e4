//! Digital lenses: the re-mapping some cameras apply to the optical image before they record
//! it (GoPro's SuperView and HyperView stretch a 4:3 or 8:7 sensor image non-linearly onto a
//! 16:9 frame), as gyroflow models them. [`WithDigitalLens`] composes an optical model with
//! one, so the samples, tables and checks of any model apply unchanged.
//!
//! # What gyroflow does (read from its source, GPL-3.0; this is our own code)
//!
//! Files read: gyroflow `src/core/stabilization/distortion_models/{gopro_superview,
//! gopro6_superview, gopro_hyperview, gopro_warp, digital_stretch}.rs` and
//! `src/core/stabilization/cpu_undistort.rs` at commit `b5e8828f` (2026-07-16). The current
//! gyroflow has one SuperView (the polynomial `superview(uv)` of gyroflow issue 43), not the
//! older piecewise "superview to wide"; the HERO6's own SuperView is a separate mode
//! (`gopro6_superview`).
//!
//! Each mode is a map `S` from the *recorded* frame to the optical (*wide*) one, in
//! coordinates normalised by the recorded frame's size `W x H`: `n = (u / W - 0.5, v / H -
//! 0.5)` for the pixel `(u, v)` (gyroflow's `undistort_point`, "from superview to wide").
//! gyroflow's `distort_point` ("from wide to superview"), the direction a ray takes, inverts
//! it by iteration: the optical model puts the ray at pixel `p` of a `W x H` frame (its
//! camera matrix centred there), `t = ((p.x / W - 0.5) a, p.y / H - 0.5)`, and the recorded
//! pixel is `((q.x + 0.5) W, (q.y + 0.5) H)` for the `q` with `S(q) = t`. `a` is the
//! mode's horizontal factor (4/3 for SuperView, 14/9 for HyperView, 1 where `S` holds it).
//! The digital lens comes after the optical model's pixel and before gyroflow divides by a
//! profile's input stretch. gyroflow iterates a fixed point in `f32` to 1e-6 of the frame;
//! this module solves `S(q) = t` by Newton's method in `f64` to 1e-13.
//!
//! - `gopro_superview`: `S(x, y) = (x (1.2100393 - 1.2758402 x^2 + 1.7751845 x^4), y
//!   (0.9364505 + 0.4465308 y^2 - 0.7683315 y^4 + x^2 (-0.3574087 + 1.1584653 y^2 +
//!   0.3529348 x^2)))`, `a = 4/3`.
//! - `gopro6_superview`: `x1 = x (1 - 0.48 |x|)`, `S(x, y) = (0.943396 x1 (1 + 0.157895
//!   |x1|), 0.943396 y (1 + 0.06 |2 y|))`, `a = 1`.
//! - `gopro_hyperview`: `S(x, y) = (x (1.5805143 - 8.1668825 x^2 + 74.5198746 x^4 -
//!   451.5002441 x^6 + 1551.2922363 x^8 - 2735.5422363 x^10 + 1923.1572266 x^12 - 0.1086027
//!   y^2), y (1.0238225 - 0.1025671 y^2 + x^2 (-0.2639930 + 0.2979266 x^2)))`, `a = 14/9`
//!   (gyroflow writes 1.555555555).
//! - `gopro_warp`: the camera's own MAPX / MAPY polynomials from `digital_lens_params`
//!   (`c0..c7`, `d0..d5`, the factor `a`; a = 1 when 0): with `x, y` clamped to [-0.5, 0.5],
//!   `S = (x (c0 + c1 x^2 + ... + c6 x^12 + c7 y^2) + (X - x), y (d0 + d1 y^2 + d2 y^4 + x^2
//!   (d3 + d4 y^2 + d5 x^2)) + (Y - y))` for the unclamped `(X, Y)`. gyroflow sends a point
//!   whose inverse misses by more than 0.02 to the background; so does this module.
//! - `digital_stretch`: pixels scaled about the frame's origin (its top-left corner), not
//!   normalised: recorded `= (p.x sx, p.y sy)`, with `digital_lens_params[0..2]`.
//!
//! A solution beyond a quarter of the frame outside it (`|q| > 0.75`), or where `S` stops
//! being one-to-one, is not imaged: the polynomials are fits to the frame and fold back far
//! outside it.

use super::LensModel;
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use nalgebra::{Matrix2, Point2, Vector2};

/// A digital lens mode, as gyroflow names it in a profile's `digital_lens`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum DigitalLens {
    /// `gopro_superview`: GoPro SuperView (HERO5, HERO7 and later), 4:3 onto 16:9.
    GoProSuperview,
    /// `gopro6_superview`: the HERO6 Black's SuperView.
    GoPro6Superview,
    /// `gopro_hyperview`: GoPro HyperView, 8:7 onto 16:9.
    GoProHyperview,
    /// `gopro_warp`: the camera's own MAPX / MAPY polynomials (from its metadata).
    GoProWarp {
        /// MAPX coefficients `c0..c7`.
        mapx: [f64; 8],
        /// MAPY coefficients `d0..d5`.
        mapy: [f64; 6],
        /// The horizontal factor `a` (ARWA / ARUW: 4/3 for SuperView, 1 for Wide).
        factor: f64,
    },
    /// `digital_stretch`: recorded pixel = optical pixel times `(x, y)`.
    DigitalStretch {
        /// Horizontal scale.
        x: f64,
        /// Vertical scale.
        y: f64,
    },
}

/// The 4:3-to-16:9 factor gyroflow's SuperView uses.
const SUPERVIEW_FACTOR: f64 = 1.333333333;
/// The 8:7-to-16:9 factor gyroflow's HyperView uses.
const HYPERVIEW_FACTOR: f64 = 1.555555555;
/// How far outside the frame (normalised) a solution may lie and still be imaged.
const DOMAIN: f64 = 0.75;

impl DigitalLens {
    /// The mode gyroflow calls `name`, with its `digital_lens_params` (16 values at most;
    /// missing ones are 0).
    pub fn from_gyroflow(name: &str, params: &[f64]) -> Result<Self> {
        let bad = |message: String| Error::parameter(Parameter::DigitalLens, message);
        if params.len() > 16 || params.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!(
                "digital_lens_params {params:?}: gyroflow takes up to 16 finite values"
            )));
        }
        let at = |i: usize| params.get(i).copied().unwrap_or(0.0);
        Ok(match name {
            "gopro_superview" => DigitalLens::GoProSuperview,
            "gopro6_superview" => DigitalLens::GoPro6Superview,
            "gopro_hyperview" => DigitalLens::GoProHyperview,
            "gopro_warp" => {
                let factor = match at(14) {
                    0.0 => 1.0,
                    f if f > 0.0 => f,
                    f => return Err(bad(format!("gopro_warp's factor {f} must be positive"))),
                };
                let lens = DigitalLens::GoProWarp {
                    mapx: std::array::from_fn(at),
                    mapy: std::array::from_fn(|i| at(8 + i)),
                    factor,
                };
                if lens.jacobian(Vector2::zeros()).determinant() <= 0.0 {
                    return Err(bad(format!(
                        "gopro_warp's maps c0 = {}, d0 = {} do not keep the frame's centre \
                         one-to-one",
                        at(0),
                        at(8)
                    )));
                }
                lens
            }
            "digital_stretch" => {
                let (x, y) = (at(0), at(1));
                if !(x > 0.0 && y > 0.0) {
                    return Err(bad(format!(
                        "digital_stretch's scales {x}, {y} (digital_lens_params[0], [1]) must \
                         be positive"
                    )));
                }
                DigitalLens::DigitalStretch { x, y }
            }
            other => {
                return Err(bad(format!(
                    "digital lens '{other}' is not known (gopro_superview, gopro6_superview, \
                     gopro_hyperview, gopro_warp, digital_stretch are)"
                )));
            }
        })
    }

    /// gyroflow's name of the mode.
    pub fn gyroflow_name(&self) -> &'static str {
        match self {
            DigitalLens::GoProSuperview => "gopro_superview",
            DigitalLens::GoPro6Superview => "gopro6_superview",
            DigitalLens::GoProHyperview => "gopro_hyperview",
            DigitalLens::GoProWarp { .. } => "gopro_warp",
            DigitalLens::DigitalStretch { .. } => "digital_stretch",
        }
    }

    /// The horizontal factor `a` between the normalised optical frame and `S`'s output.
    fn factor(&self) -> f64 {
        match self {
            DigitalLens::GoProSuperview => SUPERVIEW_FACTOR,
            DigitalLens::GoProHyperview => HYPERVIEW_FACTOR,
            DigitalLens::GoProWarp { factor, .. } => *factor,
            DigitalLens::GoPro6Superview | DigitalLens::DigitalStretch { .. } => 1.0,
        }
    }

    /// `S`: normalised recorded coordinates to normalised (times `a`) optical ones.
    fn map(&self, q: Vector2<f64>) -> Vector2<f64> {
        let (x, y) = (q.x, q.y);
        match self {
            DigitalLens::GoProSuperview => {
                let (x2, y2) = (x * x, y * y);
                Vector2::new(
                    x * (1.2100393 + x2 * (-1.2758402 + x2 * 1.7751845)),
                    y * (0.9364505
                        + (0.4465308 - 0.7683315 * y2) * y2
                        + (-0.3574087 + 1.1584653 * y2 + 0.3529348 * x2) * x2),
                )
            }
            DigitalLens::GoPro6Superview => {
                let x1 = x * (1.0 - 0.48 * x.abs());
                Vector2::new(
                    x1 * 0.943396 * (1.0 + 0.157895 * x1.abs()),
                    y * 0.943396 * (1.0 + 0.06 * (2.0 * y).abs()),
                )
            }
            DigitalLens::GoProHyperview => {
                let (x2, y2) = (x * x, y * y);
                let c = [
                    1.5805143,
                    -8.1668825,
                    74.5198746,
                    -451.5002441,
                    1551.2922363,
                    -2735.5422363,
                    1923.1572266,
                ];
                let poly = c.iter().rev().fold(0.0, |acc, ci| acc * x2 + ci);
                Vector2::new(
                    x * (poly - 0.1086027 * y2),
                    y * (1.0238225 - 0.1025671 * y2 + x2 * (-0.2639930 + 0.2979266 * x2)),
                )
            }
            DigitalLens::GoProWarp { mapx, mapy, .. } => {
                let (cx, cy) = (x.clamp(-0.5, 0.5), y.clamp(-0.5, 0.5));
                let (x2, y2) = (cx * cx, cy * cy);
                let poly = mapx[..7].iter().rev().fold(0.0, |acc, ci| acc * x2 + ci);
                let d = mapy;
                Vector2::new(
                    cx * (poly + mapx[7] * y2) + (x - cx),
                    cy * (d[0] + d[1] * y2 + d[2] * y2 * y2 + x2 * (d[3] + d[4] * y2 + d[5] * x2))
                        + (y - cy),
                )
            }
            DigitalLens::DigitalStretch { .. } => q,
        }
    }

    /// `S`'s Jacobian by central differences (Newton's step; the residual is exact).
    fn jacobian(&self, q: Vector2<f64>) -> Matrix2<f64> {
        let h = 1e-6;
        let dx =
            (self.map(q + Vector2::new(h, 0.0)) - self.map(q - Vector2::new(h, 0.0))) / (2.0 * h);
        let dy =
            (self.map(q + Vector2::new(0.0, h)) - self.map(q - Vector2::new(0.0, h))) / (2.0 * h);
        Matrix2::from_columns(&[dx, dy])
    }

    /// The optical pixel (in a `frame` = `(W, H)` pixels frame) of the recorded pixel `p`:
    /// gyroflow's `undistort_point`.
    pub fn recorded_to_optical(&self, p: Point2<f64>, frame: (f64, f64)) -> Point2<f64> {
        if let DigitalLens::DigitalStretch { x, y } = self {
            return Point2::new(p.x / x, p.y / y);
        }
        let (w, h) = frame;
        let s = self.map(Vector2::new(p.x / w - 0.5, p.y / h - 0.5));
        Point2::new((s.x / self.factor() + 0.5) * w, (s.y + 0.5) * h)
    }

    /// The recorded pixel of the optical pixel `p` (gyroflow's `distort_point`), or `None`
    /// where the mode does not image it.
    pub fn optical_to_recorded(&self, p: Point2<f64>, frame: (f64, f64)) -> Option<Point2<f64>> {
        if let DigitalLens::DigitalStretch { x, y } = self {
            return Some(Point2::new(p.x * x, p.y * y));
        }
        let (w, h) = frame;
        let n = Vector2::new(p.x / w - 0.5, p.y / h - 0.5);
        let target = Vector2::new(n.x * self.factor(), n.y);
        // Start from the unstretched point: inside the frame where the polynomials hold, and
        // near the solution (S is close to a times the identity horizontally).
        let mut q = n;
        for _ in 0..60 {
            let residual = self.map(q) - target;
            if residual.amax() < 1e-13 {
                break;
            }
            let j = self.jacobian(q);
            if j.determinant() <= 0.0 {
                return None;
            }
            let step = j.try_inverse()? * residual;
            // A damped step keeps Newton's method from leaving the region it converges in.
            let scale = (0.25 / step.amax()).min(1.0);
            q -= step * scale;
            if q.amax() > 2.0 * DOMAIN {
                return None;
            }
        }
        let miss = (self.map(q) - target).amax();
        let limit = match self {
            // gyroflow's own rejection of a warp that did not invert.
            DigitalLens::GoProWarp { .. } => 0.02,
            _ => 1e-9,
        };
        (miss <= limit && q.amax() <= DOMAIN && self.jacobian(q).determinant() > 0.0)
            .then(|| Point2::new((q.x + 0.5) * w, (q.y + 0.5) * h))
    }
}

/// An optical model followed by a digital lens on a `W x H` recorded frame.
#[derive(Debug)]
pub struct WithDigitalLens {
    optical: Box<dyn LensModel>,
    lens: DigitalLens,
    frame: (f64, f64),
}

impl WithDigitalLens {
    /// `optical`'s pixels (in the recorded frame's coordinates, `frame_px` = `(W, H)`)
    /// re-mapped by `lens`.
    pub fn new(
        optical: Box<dyn LensModel>,
        lens: DigitalLens,
        frame_px: (f64, f64),
    ) -> Result<Self> {
        if !(frame_px.0 > 0.0
            && frame_px.1 > 0.0
            && frame_px.0.is_finite()
            && frame_px.1.is_finite())
        {
            return Err(Error::parameter(
                Parameter::DigitalLens,
                format!(
                    "a digital lens' frame of {} x {} px must have a positive size",
                    frame_px.0, frame_px.1
                ),
            ));
        }
        Ok(WithDigitalLens {
            optical,
            lens,
            frame: frame_px,
        })
    }

    /// The digital lens.
    pub fn lens(&self) -> DigitalLens {
        self.lens
    }
}

impl LensModel for WithDigitalLens {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        let p = self.optical.project(ray)?;
        self.lens.optical_to_recorded(p, self.frame)
    }

    fn max_phi_rad(&self) -> f64 {
        self.optical.max_phi_rad()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FRAME: (f64, f64) = (2704.0, 1520.0);

    fn modes() -> Vec<DigitalLens> {
        vec![
            DigitalLens::GoProSuperview,
            DigitalLens::GoPro6Superview,
            DigitalLens::GoProHyperview,
            // A warp close to SuperView's (its MAPX / MAPY fit), factor 4/3.
            DigitalLens::from_gyroflow(
                "gopro_warp",
                &[
                    1.21, -1.27, 1.77, 0.0, 0.0, 0.0, 0.0, 0.0, 0.936, 0.446, -0.768, -0.357,
                    1.158, 0.353, 1.3333, 0.0,
                ],
            )
            .unwrap(),
            DigitalLens::from_gyroflow("digital_stretch", &[1.25, 0.9]).unwrap(),
        ]
    }

    /// The inverse lands on the recorded pixel that the direct map takes back to the optical
    /// one, over the whole frame and a margin beyond it.
    #[test]
    fn distort_inverts_undistort_across_the_frame() {
        for lens in modes() {
            let mut worst: f64 = 0.0;
            for i in -2..=22 {
                for j in -2..=22 {
                    let recorded =
                        Point2::new(FRAME.0 * i as f64 / 20.0, FRAME.1 * j as f64 / 20.0);
                    let optical = lens.recorded_to_optical(recorded, FRAME);
                    let back = lens
                        .optical_to_recorded(optical, FRAME)
                        .unwrap_or_else(|| panic!("{lens:?}: {recorded} not imaged"));
                    worst = worst.max((back - recorded).norm());
                }
            }
            assert!(worst < 1e-8, "{lens:?}: {worst} px");
        }
    }

    /// SuperView keeps the centre and the middle row and column, and squeezes the optical
    /// image's 4:3 into the frame's full width: the frame's right edge is the optical
    /// point at S(0.5, 0) / (4/3) of the width.
    #[test]
    fn superview_keeps_the_axes_and_fills_the_frame() {
        let lens = DigitalLens::GoProSuperview;
        let c = Point2::new(FRAME.0 / 2.0, FRAME.1 / 2.0);
        assert!((lens.optical_to_recorded(c, FRAME).unwrap() - c).norm() < 1e-9);
        let x = 0.5 * (1.2100393 + 0.25 * (-1.2758402 + 0.25 * 1.7751845));
        let edge = Point2::new((x / 1.333333333 + 0.5) * FRAME.0, c.y);
        let r = lens.optical_to_recorded(edge, FRAME).unwrap();
        assert!((r - Point2::new(FRAME.0, c.y)).norm() < 1e-8, "{r}");
    }

    #[test]
    fn unknown_modes_and_bad_parameters_are_refused() {
        let message = |r: Result<DigitalLens>| r.unwrap_err().to_string();
        assert!(
            message(DigitalLens::from_gyroflow("fisheye_magic", &[]))
                .contains("'fisheye_magic' is not known")
        );
        assert!(
            message(DigitalLens::from_gyroflow("digital_stretch", &[0.0, 1.0]))
                .contains("must be positive")
        );
        assert!(
            message(DigitalLens::from_gyroflow("gopro_warp", &[0.0; 16])).contains("one-to-one")
        );
        assert!(
            message(DigitalLens::from_gyroflow("gopro_superview", &[f64::NAN])).contains("finite")
        );
    }

    /// Far outside the frame the polynomials fold; such points are not imaged rather than
    /// put somewhere wrong.
    #[test]
    fn points_far_outside_the_frame_are_not_imaged() {
        for lens in [DigitalLens::GoProSuperview, DigitalLens::GoProHyperview] {
            let far = Point2::new(FRAME.0 * 3.0, FRAME.1 / 2.0);
            assert_eq!(lens.optical_to_recorded(far, FRAME), None, "{lens:?}");
        }
    }
}
