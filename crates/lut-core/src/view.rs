//! Output geometry: the [`View`] trait every output geometry implements, and the perspective
//! view of METHOD.md section 2. The panoramas are in `panorama.rs`, the ideal fisheye view in
//! `fisheye_view.rs`.

use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use crate::shader::{ShaderViewKind, ViewUniforms};
use nalgebra::{Point2, Rotation3, Vector3};

/// The largest canvas a view may have, pixels (2^28, about 268 million: its map alone takes
/// 2 GiB).
pub const MAX_CANVAS_PIXELS: u64 = 1 << 28;

/// An output geometry: which ray each output pixel shows, and where a ray appears.
///
/// [`Map::new`](crate::Map::new) takes any view; it calls [`View::ray`] once per output pixel.
pub trait View: Sync {
    /// Canvas width and height, pixels.
    fn size(&self) -> (u32, u32);
    /// The ray that the output pixel at column `c`, row `r` (any real position) shows; `None`
    /// where the view shows nothing there (masked, or beyond what the geometry can show).
    fn ray(&self, pixel: Point2<f64>) -> Option<Ray>;
    /// Where a ray appears in the view (possibly off the canvas); `None` for a ray the
    /// geometry cannot show.
    fn pixel(&self, ray: Ray) -> Option<Point2<f64>>;
    /// The view as a shader draws it ([`TABLE_WGSL`](crate::shader::TABLE_WGSL)); `None` for a view
    /// the shaders do not know (the default).
    fn shader_view(&self) -> Option<ViewUniforms> {
        None
    }
}

/// A boxed view is a view (a front end that picks the view at run time keeps a
/// `Box<dyn View>`).
impl<V: View + ?Sized> View for Box<V> {
    fn size(&self) -> (u32, u32) {
        (**self).size()
    }
    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        (**self).ray(pixel)
    }
    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        (**self).pixel(ray)
    }
    fn shader_view(&self) -> Option<ViewUniforms> {
        (**self).shader_view()
    }
}

impl View for Perspective {
    fn size(&self) -> (u32, u32) {
        Perspective::size(self)
    }
    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        Perspective::ray(self, pixel)
    }
    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        Perspective::pixel(self, ray)
    }
    fn shader_view(&self) -> Option<ViewUniforms> {
        Some(ViewUniforms::new(
            ShaderViewKind::Perspective,
            [self.focal_px(), 0.0],
            self.size(),
            self.radius_px,
            self.mask,
            &self.rotation,
        ))
    }
}

/// The centre `((w - 1) / 2, (h - 1) / 2)` of a `w x h` canvas.
pub(crate) fn canvas_centre(width: u32, height: u32) -> Point2<f64> {
    Point2::new(
        (f64::from(width) - 1.0) / 2.0,
        (f64::from(height) - 1.0) / 2.0,
    )
}

/// The largest turn an orientation angle may be, degrees, either way: one whole turn (larger
/// values are typing slips, and lose the angle's precision).
const MAX_TURN_DEG: f64 = 360.0;

/// Checks that an orientation's angles are within a whole turn.
pub(crate) fn check_orientation(o: &Orientation) -> Result<()> {
    if ![o.yaw_deg, o.pitch_deg, o.roll_deg]
        .iter()
        .all(|a| a.abs() <= MAX_TURN_DEG)
    {
        return Err(Error::parameter(
            Parameter::Orientation,
            format!(
                "orientation yaw {:?} / pitch {:?} / roll {:?} deg: each angle must be within \
             -{MAX_TURN_DEG}..{MAX_TURN_DEG}",
                o.yaw_deg, o.pitch_deg, o.roll_deg
            ),
        ));
    }
    Ok(())
}

pub(crate) fn check_canvas(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::parameter(
            Parameter::Canvas,
            format!("canvas {width}x{height} is empty"),
        ));
    }
    if u64::from(width) * u64::from(height) > MAX_CANVAS_PIXELS {
        return Err(Error::parameter(
            Parameter::Canvas,
            format!(
                "canvas {width}x{height} has more than the {MAX_CANVAS_PIXELS} pixels a view may have"
            ),
        ));
    }
    Ok(())
}

fn check_radius_and_fov(radius_px: f64, fov_deg: f64) -> Result<()> {
    if !(fov_deg > 0.0 && fov_deg < 180.0) {
        return Err(Error::parameter(
            Parameter::FieldOfView,
            format!(
                "field of view {fov_deg} deg is outside (0, 180){}",
                if fov_deg >= 180.0 {
                    ": a perspective view cannot show 180 deg or more"
                } else {
                    ""
                }
            ),
        ));
    }
    if !(radius_px > 0.0 && radius_px.is_finite()) {
        return Err(Error::parameter(
            Parameter::Radius,
            format!("radius W = {radius_px} px must be positive"),
        ));
    }
    Ok(())
}

/// Which output pixels the view fills.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Mask {
    /// Every pixel of the canvas.
    #[default]
    Full,
    /// Only the disc of radius W about the optical centre, as the report's program did.
    Circle,
}

/// The virtual camera's orientation relative to the lens, degrees. Applied as yaw, then
/// pitch, then roll (`R = R_yaw * R_pitch * R_roll` acting on the view's directions).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Orientation {
    /// Turn to the right (positive) or left, about the lens' vertical axis.
    pub yaw_deg: f64,
    /// Tilt up (positive) or down, about the horizontal axis.
    pub pitch_deg: f64,
    /// Turn about the viewing direction; positive turns the virtual camera clockwise as seen
    /// from behind it, so the picture's content turns counter-clockwise.
    pub roll_deg: f64,
}

impl Orientation {
    /// The rotation that turns the view's own directions (x right, y down, z ahead) into
    /// the lens' directions.
    pub fn rotation(&self) -> Rotation3<f64> {
        let yaw = Rotation3::from_axis_angle(&Vector3::y_axis(), self.yaw_deg.to_radians());
        // y points down, so a positive rotation about +x turns +z towards -y: up.
        let pitch = Rotation3::from_axis_angle(&Vector3::x_axis(), self.pitch_deg.to_radians());
        let roll = Rotation3::from_axis_angle(&Vector3::z_axis(), self.roll_deg.to_radians());
        yaw * pitch * roll
    }
}

/// A perspective (pinhole) view: radius `W` pixels, field of view `FOV`, so the focal length is
/// `f = W / tan(FOV / 2)`. The canvas is `2W x 2W` unless set, with its optical centre at
/// `((w - 1) / 2, (h - 1) / 2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perspective {
    radius_px: f64,
    fov_deg: f64,
    width: u32,
    height: u32,
    mask: Mask,
    orientation: Orientation,
    rotation: Rotation3<f64>,
}

impl Perspective {
    /// A view of radius `radius_px` (W) and field of view `fov_deg`, on a `2W x 2W` canvas
    /// (rounded to whole pixels), unmasked, looking along the lens' axis.
    ///
    /// Fails for a FOV outside (0, 180), a radius that is not positive, and a canvas that would
    /// be empty or larger than [`MAX_CANVAS_PIXELS`].
    pub fn new(radius_px: f64, fov_deg: f64) -> Result<Self> {
        check_radius_and_fov(radius_px, fov_deg)?;
        let side = (2.0 * radius_px).round();
        if side < 1.0 {
            return Err(Error::parameter(
                Parameter::Radius,
                format!("radius W = {radius_px} px gives an empty canvas"),
            ));
        }
        if side * side > MAX_CANVAS_PIXELS as f64 {
            return Err(Error::parameter(
                Parameter::Radius,
                format!(
                    "radius W = {radius_px} px gives a {side}x{side} canvas, more than the \
                 {MAX_CANVAS_PIXELS} pixels a view may have"
                ),
            ));
        }
        Self::with_canvas(radius_px, fov_deg, side as u32, side as u32)
    }

    /// A view of radius `radius_px` (W) and field of view `fov_deg` on a `width x height`
    /// canvas (not empty, at most [`MAX_CANVAS_PIXELS`]), unmasked, looking along the axis.
    pub fn with_canvas(radius_px: f64, fov_deg: f64, width: u32, height: u32) -> Result<Self> {
        check_radius_and_fov(radius_px, fov_deg)?;
        check_canvas(width, height)?;
        Ok(Perspective {
            radius_px,
            fov_deg,
            width,
            height,
            mask: Mask::Full,
            orientation: Orientation::default(),
            rotation: Rotation3::identity(),
        })
    }

    /// The same view on a `width x height` canvas (not empty, at most [`MAX_CANVAS_PIXELS`]).
    pub fn with_size(mut self, width: u32, height: u32) -> Result<Self> {
        check_canvas(width, height)?;
        self.width = width;
        self.height = height;
        Ok(self)
    }

    /// The same view with a mask.
    pub fn with_mask(mut self, mask: Mask) -> Self {
        self.mask = mask;
        self
    }

    /// The same view, turned.
    pub fn with_orientation(mut self, orientation: Orientation) -> Result<Self> {
        check_orientation(&orientation)?;
        self.orientation = orientation;
        self.rotation = orientation.rotation();
        Ok(self)
    }

    /// Radius W, pixels.
    pub fn radius_px(&self) -> f64 {
        self.radius_px
    }

    /// Field of view, degrees.
    pub fn fov_deg(&self) -> f64 {
        self.fov_deg
    }

    /// The mask.
    pub fn mask(&self) -> Mask {
        self.mask
    }

    /// The orientation.
    pub fn orientation(&self) -> Orientation {
        self.orientation
    }

    /// Canvas width and height, pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Focal length `f = W / tan(FOV / 2)`, pixels.
    pub fn focal_px(&self) -> f64 {
        self.radius_px / (self.fov_deg.to_radians() / 2.0).tan()
    }

    /// The optical centre `((w - 1) / 2, (h - 1) / 2)`.
    pub fn centre(&self) -> Point2<f64> {
        Point2::new(
            (f64::from(self.width) - 1.0) / 2.0,
            (f64::from(self.height) - 1.0) / 2.0,
        )
    }

    /// The ray that the output pixel at column `c`, row `r` (any real position) shows; `None`
    /// where the mask leaves the canvas empty.
    pub fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        let centre = self.centre();
        let d = Vector3::new(pixel.x - centre.x, pixel.y - centre.y, self.focal_px());
        if self.mask == Mask::Circle && d.x.hypot(d.y) > self.radius_px {
            return None;
        }
        Ray::from_direction(&(self.rotation * d))
    }

    /// Where a ray appears in the view (any real position, possibly off the canvas); `None`
    /// for rays at or behind the virtual camera's image plane.
    pub fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        let d = self.rotation.inverse() * ray.direction();
        if d.z <= 0.0 {
            return None;
        }
        let f = self.focal_px();
        let centre = self.centre();
        Some(Point2::new(
            centre.x + f * d.x / d.z,
            centre.y + f * d.y / d.z,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Out-of-range view and table parameters say which parameter they are, so that a front
    /// end names its own flag or control without repeating the checks.
    #[test]
    fn errors_name_their_parameter() {
        use crate::{Cylindrical, Fisheye, FisheyeProjection, Smoothing, TableOptions};
        fn which<T: std::fmt::Debug>(r: Result<T>) -> Parameter {
            match r.unwrap_err() {
                Error::Parameter { parameter, .. } => parameter,
                e => panic!("not a parameter error: {e}"),
            }
        }
        assert_eq!(
            which(Perspective::new(100.0, 190.0)),
            Parameter::FieldOfView
        );
        assert_eq!(which(Perspective::new(-3.0, 90.0)), Parameter::Radius);
        assert_eq!(which(Perspective::new(1e6, 90.0)), Parameter::Radius);
        assert_eq!(
            which(Perspective::with_canvas(100.0, 90.0, 0, 10)),
            Parameter::Canvas
        );
        let turned = Perspective::new(100.0, 90.0)
            .unwrap()
            .with_orientation(Orientation {
                yaw_deg: 1e308,
                ..Orientation::default()
            });
        assert_eq!(which(turned), Parameter::Orientation);
        let fisheye = Fisheye::new(FisheyeProjection::Equidistant, 100.0, 400.0);
        assert_eq!(which(fisheye), Parameter::FieldOfView);
        assert_eq!(
            which(Cylindrical::new(90.0, 180.0, 100)),
            Parameter::VerticalFieldOfView
        );
        assert_eq!(
            which(Cylindrical::filling(400.0, 100, 100)),
            Parameter::FieldOfView
        );
        let options = |max_phi_deg, smoothing| TableOptions {
            max_phi_deg,
            smoothing,
            ..TableOptions::default()
        };
        assert_eq!(
            which(options(Some(200.0), Smoothing::Auto).check()),
            Parameter::MaxPhi
        );
        assert_eq!(
            which(options(None, Smoothing::Weight(-1.0)).check()),
            Parameter::SmoothingWeight
        );
    }

    #[test]
    fn half_fov_lands_at_radius_w() {
        let view = Perspective::new(200.0, 120.0).unwrap();
        assert_eq!(view.size(), (400, 400));
        for k in 0..24 {
            let theta = f64::from(k) * 15.0;
            let p = view.pixel(Ray::from_degrees(60.0, theta)).unwrap();
            let rho = (p - view.centre()).norm();
            assert!((rho - 200.0).abs() < 1e-9, "theta {theta}: rho {rho}");
        }
    }

    #[test]
    fn report_formula_and_quadrants() {
        // phi = atan(tan(FOV/2) rho / W), theta counter-clockwise with y up.
        let view = Perspective::new(100.0, 90.0).unwrap();
        let c = view.centre();
        let ray = view.ray(Point2::new(c.x + 30.0, c.y - 40.0)).unwrap();
        assert!((ray.phi_rad - (1.0f64 * 50.0 / 100.0).atan()).abs() < 1e-12);
        assert!((ray.theta_rad - (40.0f64).atan2(30.0)).abs() < 1e-12);
        let ray = view.ray(Point2::new(c.x - 30.0, c.y + 40.0)).unwrap();
        assert!((ray.theta_rad - (PI + (40.0f64).atan2(30.0))).abs() < 1e-12);
        assert_eq!(view.ray(c).unwrap().phi_rad, 0.0);
    }

    #[test]
    fn centre_of_an_even_canvas_is_between_pixels() {
        let view = Perspective::new(2.0, 90.0)
            .unwrap()
            .with_size(4, 3)
            .unwrap();
        assert_eq!(view.centre(), Point2::new(1.5, 1.0));
    }

    #[test]
    fn circle_mask() {
        let view = Perspective::new(10.0, 90.0)
            .unwrap()
            .with_mask(Mask::Circle);
        let c = view.centre();
        assert!(view.ray(Point2::new(c.x + 9.9, c.y)).is_some());
        assert!(view.ray(Point2::new(c.x + 7.5, c.y + 7.5)).is_none());
    }

    #[test]
    fn orientation_conventions() {
        let turn = |o: Orientation| {
            let v = Perspective::new(10.0, 90.0)
                .unwrap()
                .with_orientation(o)
                .unwrap();
            v.ray(v.centre()).unwrap()
        };
        // Yaw right: the centre looks towards +x (theta 0).
        let r = turn(Orientation {
            yaw_deg: 30.0,
            ..Default::default()
        });
        assert!((r.phi_deg() - 30.0).abs() < 1e-9 && r.theta_deg().abs() < 1e-9);
        // Pitch up: the centre looks up (theta 90).
        let r = turn(Orientation {
            pitch_deg: 20.0,
            ..Default::default()
        });
        assert!((r.phi_deg() - 20.0).abs() < 1e-9 && (r.theta_deg() - 90.0).abs() < 1e-9);
        // Roll: a point right of the centre moves down in the lens' frame (clockwise turn of
        // the camera, y down).
        let v = Perspective::new(10.0, 90.0)
            .unwrap()
            .with_orientation(Orientation {
                roll_deg: 90.0,
                ..Default::default()
            })
            .unwrap();
        let r = v
            .ray(v.centre() + nalgebra::Vector2::new(5.0, 0.0))
            .unwrap();
        assert!((r.theta_deg() - 270.0).abs() < 1e-9, "{}", r.theta_deg());
        // pixel() inverts ray().
        let p = Point2::new(3.25, 17.5);
        let back = v.pixel(v.ray(p).unwrap()).unwrap();
        assert!((back - p).norm() < 1e-9);
    }

    #[test]
    fn bad_parameters() {
        for fov in [0.0, 180.0, -5.0, f64::NAN] {
            let e = Perspective::new(10.0, fov).unwrap_err().to_string();
            assert!(e.contains("outside (0, 180)"), "{e}");
        }
        assert!(
            Perspective::new(0.0, 90.0)
                .unwrap_err()
                .to_string()
                .contains("must be positive")
        );
        assert!(
            Perspective::new(0.2, 90.0)
                .unwrap_err()
                .to_string()
                .contains("empty")
        );
        assert!(
            Perspective::new(10.0, 90.0)
                .unwrap()
                .with_size(0, 5)
                .is_err()
        );
        let e = Perspective::new(2e9, 90.0).unwrap_err().to_string();
        assert!(e.contains("more than the 268435456 pixels"), "{e}");
        // A large radius is fine on a canvas of a stated size.
        let v = Perspective::with_canvas(2e9, 90.0, 800, 600).unwrap();
        assert_eq!(v.size(), (800, 600));
        let e = Perspective::new(10.0, 0.0).unwrap_err().to_string();
        assert_eq!(e, "field of view 0 deg is outside (0, 180)");
        let e = Perspective::new(10.0, 90.0)
            .unwrap()
            .with_size(100_000, 100_000)
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than the 268435456 pixels"), "{e}");
    }
}
