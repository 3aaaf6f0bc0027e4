//! The perspective (pinhole) view of METHOD.md section 2.

use super::{Frame, Mask, View, framed_view};
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use crate::shader::{ShaderViewKind, ViewUniforms};
use nalgebra::{Point2, Vector3};

/// A perspective (pinhole) view: radius `W` pixels, field of view `FOV`, so the focal length is
/// `f = W / tan(FOV / 2)`. The canvas is `2W x 2W` unless set, with its optical centre at
/// `((w - 1) / 2, (h - 1) / 2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perspective {
    radius_px: f64,
    fov_deg: f64,
    frame: Frame,
}

framed_view!(masked Perspective { frame });

/// Checks a perspective view's field of view.
fn check_fov(fov_deg: f64) -> Result<()> {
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
    Ok(())
}

impl Perspective {
    /// A view of radius `radius_px` (W) and field of view `fov_deg`, on a `2W x 2W` canvas
    /// (rounded to whole pixels), unmasked, looking along the lens' axis.
    ///
    /// Fails for a FOV outside (0, 180), a radius that is not positive, and a canvas that would
    /// be empty or larger than [`MAX_CANVAS_PIXELS`](crate::MAX_CANVAS_PIXELS).
    pub fn new(radius_px: f64, fov_deg: f64) -> Result<Self> {
        check_fov(fov_deg)?;
        Ok(Perspective {
            radius_px,
            fov_deg,
            frame: Frame::square(radius_px)?,
        })
    }

    /// A view of radius `radius_px` (W) and field of view `fov_deg` on a `width x height`
    /// canvas (not empty, at most [`MAX_CANVAS_PIXELS`](crate::MAX_CANVAS_PIXELS)), unmasked,
    /// looking along the axis.
    pub fn with_canvas(radius_px: f64, fov_deg: f64, width: u32, height: u32) -> Result<Self> {
        check_fov(fov_deg)?;
        super::check_radius(radius_px)?;
        Ok(Perspective {
            radius_px,
            fov_deg,
            frame: Frame::new(width, height)?,
        })
    }

    /// Radius W, pixels.
    pub fn radius_px(&self) -> f64 {
        self.radius_px
    }

    /// Field of view, degrees.
    pub fn fov_deg(&self) -> f64 {
        self.fov_deg
    }

    /// Focal length `f = W / tan(FOV / 2)`, pixels.
    pub fn focal_px(&self) -> f64 {
        self.radius_px / (self.fov_deg.to_radians() / 2.0).tan()
    }

    /// The ray that the output pixel at column `c`, row `r` (any real position) shows; `None`
    /// where the mask leaves the canvas empty.
    pub fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        let centre = self.centre();
        let d = Vector3::new(pixel.x - centre.x, pixel.y - centre.y, self.focal_px());
        if self.mask() == Mask::Circle && d.x.hypot(d.y) > self.radius_px {
            return None;
        }
        self.frame.lens_ray(&d)
    }

    /// Where a ray appears in the view (any real position, possibly off the canvas); `None`
    /// for rays at or behind the virtual camera's image plane.
    pub fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        let d = self.frame.view_direction(ray);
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

impl View for Perspective {
    fn size(&self) -> (u32, u32) {
        self.frame.size()
    }
    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        Perspective::ray(self, pixel)
    }
    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        Perspective::pixel(self, ray)
    }
    fn shader_view(&self) -> Option<ViewUniforms> {
        Some(self.frame.uniforms(
            ShaderViewKind::Perspective,
            [self.focal_px(), 0.0],
            self.radius_px,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Orientation;
    use std::f64::consts::PI;

    /// Out-of-range view and table parameters say which parameter they are, so that a front
    /// end names its own flag or control without repeating the checks.
    #[test]
    fn errors_name_their_parameter() {
        use crate::{Cylindrical, Fisheye, IdealProjection, Smoothing, TableOptions};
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
        let fisheye = Fisheye::new(IdealProjection::Equidistant, 100.0, 400.0);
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
