//! Panoramic views: [`Cylindrical`] and [`Equirectangular`]. Both spread the longitude (the
//! turn about the lens' vertical axis) evenly over the columns, so their horizontal field of
//! view may reach 360 degrees and show what a lens of more than 180 degrees sees beside and
//! behind it.
//!
//! Longitude `lon` and latitude `lat` (up positive) are measured in the virtual camera's frame
//! (x right, y down, z forward): the direction `(cos lat sin lon, -sin lat, cos lat cos lon)`,
//! so `lon = lat = 0` is the view's axis. Column `c` sees `lon = (c - cx) hfov / w`; row `r` sees
//! `lat = (cy - r) vfov / h` (equirectangular) or `tan lat = (cy - r) / sy` with
//! `sy = (h / 2) / tan(vfov / 2)` (cylindrical), `(cx, cy) = ((w - 1) / 2, (h - 1) / 2)`.

use super::{Frame, View, framed_view};
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use crate::shader::{ShaderViewKind, ViewUniforms};
use nalgebra::{Point2, Vector3};
use std::f64::consts::FRAC_PI_2;

/// How rows map to latitude.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rows {
    /// Latitude proportional to the row.
    Linear,
    /// `tan(latitude)` proportional to the row.
    Tangent,
}

/// What the two panoramas share: fields of view and the frame (never masked).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Panorama {
    rows: Rows,
    hfov_deg: f64,
    vfov_deg: f64,
    frame: Frame,
}

impl Panorama {
    fn new(rows: Rows, hfov_deg: f64, vfov_deg: f64, width: u32, height: u32) -> Result<Self> {
        if !(hfov_deg > 0.0 && hfov_deg <= 360.0) {
            return Err(Error::parameter(
                Parameter::FieldOfView,
                format!("horizontal field of view {hfov_deg} deg is outside (0, 360]"),
            ));
        }
        let vertical_ok = match rows {
            Rows::Linear => vfov_deg > 0.0 && vfov_deg <= 180.0,
            Rows::Tangent => vfov_deg > 0.0 && vfov_deg < 180.0,
        };
        if !vertical_ok {
            return Err(Error::parameter(
                Parameter::VerticalFieldOfView,
                format!(
                    "vertical field of view {vfov_deg} deg is outside {}",
                    match rows {
                        Rows::Linear => "(0, 180]",
                        Rows::Tangent => "(0, 180): a cylindrical view cannot show 180 deg or more",
                    }
                ),
            ));
        }
        Ok(Panorama {
            rows,
            hfov_deg,
            vfov_deg,
            frame: Frame::new(width, height)?,
        })
    }

    /// The height that gives square pixels (equal angular scale across and, at the horizon,
    /// along the columns) for a canvas `width` wide.
    fn square_height(rows: Rows, hfov_deg: f64, vfov_deg: f64, width: u32) -> Result<u32> {
        // Validate the angles first, on a canvas that is surely fine.
        Panorama::new(rows, hfov_deg, vfov_deg, width.max(1), 1)?;
        let px_per_rad = f64::from(width) / hfov_deg.to_radians();
        let half = (vfov_deg.to_radians() / 2.0).min(FRAC_PI_2);
        let height = match rows {
            Rows::Linear => 2.0 * px_per_rad * half,
            Rows::Tangent => 2.0 * px_per_rad * half.tan(),
        }
        .round()
        .max(1.0);
        if height > f64::from(u32::MAX) {
            return Err(Error::parameter(
                Parameter::VerticalFieldOfView,
                format!(
                    "a {width} px wide view of {vfov_deg} deg vertically would be {height} px high"
                ),
            ));
        }
        Ok(height as u32)
    }

    /// The vertical FOV that a `width x height` canvas of `hfov_deg` across shows with square
    /// pixels at the horizon.
    fn square_vfov_deg(rows: Rows, hfov_deg: f64, width: u32, height: u32) -> Result<f64> {
        Panorama::new(rows, hfov_deg, 90.0, width, height)?;
        let half = f64::from(height) / 2.0 * hfov_deg.to_radians() / f64::from(width);
        Ok(match rows {
            Rows::Linear => 2.0 * half.to_degrees(),
            Rows::Tangent => 2.0 * half.atan().to_degrees(),
        })
    }

    /// Vertical scale: radians of latitude per pixel (linear) or pixels per unit of
    /// `tan(latitude)` (tangent).
    fn vertical_scale(&self) -> f64 {
        let h = f64::from(self.frame.size().1);
        let half = self.vfov_deg.to_radians() / 2.0;
        match self.rows {
            Rows::Linear => self.vfov_deg.to_radians() / h,
            Rows::Tangent => (h / 2.0) / half.tan(),
        }
    }

    /// `View.scale` in the shader: longitude per pixel across, and latitude per pixel
    /// (equirectangular) or pixels per unit of `tan(latitude)` (cylindrical) down.
    fn shader_view(&self) -> ViewUniforms {
        let across = self.hfov_deg.to_radians() / f64::from(self.frame.size().0);
        let kind = match self.rows {
            Rows::Linear => ShaderViewKind::Equirectangular,
            Rows::Tangent => ShaderViewKind::Cylindrical,
        };
        self.frame
            .uniforms(kind, [across, self.vertical_scale()], 0.0)
    }

    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        let centre = self.frame.centre();
        let width = f64::from(self.frame.size().0);
        let lon = (pixel.x - centre.x) * self.hfov_deg.to_radians() / width;
        let lat = match self.rows {
            Rows::Linear => (centre.y - pixel.y) * self.vertical_scale(),
            Rows::Tangent => ((centre.y - pixel.y) / self.vertical_scale()).atan(),
        };
        if lat.abs() > FRAC_PI_2 {
            return None;
        }
        let (sl, cl) = lat.sin_cos();
        let (so, co) = lon.sin_cos();
        self.frame.lens_ray(&Vector3::new(cl * so, -sl, cl * co))
    }

    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        let d = self.frame.view_direction(ray);
        let lon = d.x.atan2(d.z);
        let lat = (-d.y).atan2(d.x.hypot(d.z));
        let centre = self.frame.centre();
        let row = match self.rows {
            Rows::Linear => centre.y - lat / self.vertical_scale(),
            Rows::Tangent => {
                if lat.abs() >= FRAC_PI_2 {
                    return None;
                }
                centre.y - lat.tan() * self.vertical_scale()
            }
        };
        Some(Point2::new(
            centre.x + lon * f64::from(self.frame.size().0) / self.hfov_deg.to_radians(),
            row,
        ))
    }
}

macro_rules! panorama_view {
    ($name:ident, $rows:expr, $what:literal, $vrange:literal) => {
        impl $name {
            #[doc = concat!("A ", $what, " view `width` pixels wide of `hfov_deg` horizontally \
                (in (0, 360]) and `vfov_deg` vertically (in ", $vrange, "), with square pixels \
                at the horizon; the height follows from the angles.")]
            pub fn new(hfov_deg: f64, vfov_deg: f64, width: u32) -> Result<Self> {
                let height = Panorama::square_height($rows, hfov_deg, vfov_deg, width)?;
                Self::with_canvas(hfov_deg, vfov_deg, width, height)
            }

            #[doc = concat!("A ", $what, " view of `hfov_deg` x `vfov_deg` on a `width x height` \
                canvas (pixels need not be square).")]
            pub fn with_canvas(hfov_deg: f64, vfov_deg: f64, width: u32, height: u32) -> Result<Self> {
                Ok($name(Panorama::new($rows, hfov_deg, vfov_deg, width, height)?))
            }

            #[doc = concat!("A ", $what, " view of `hfov_deg` across a `width x height` \
                canvas with square pixels at the horizon; the vertical FOV follows from the \
                height (and must be in ", $vrange, ").")]
            pub fn filling(hfov_deg: f64, width: u32, height: u32) -> Result<Self> {
                let vfov_deg = Panorama::square_vfov_deg($rows, hfov_deg, width, height)?;
                Self::with_canvas(hfov_deg, vfov_deg, width, height)
            }

            /// Horizontal field of view, degrees.
            pub fn hfov_deg(&self) -> f64 {
                self.0.hfov_deg
            }

            /// Vertical field of view, degrees.
            pub fn vfov_deg(&self) -> f64 {
                self.0.vfov_deg
            }
        }

        impl View for $name {
            fn size(&self) -> (u32, u32) {
                self.0.frame.size()
            }
            fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
                self.0.ray(pixel)
            }
            fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
                self.0.pixel(ray)
            }
            fn shader_view(&self) -> Option<ViewUniforms> {
                Some(self.0.shader_view())
            }
        }
    };
}

/// A cylindrical panorama: longitude evenly over the columns, `tan(latitude)` evenly over the
/// rows, so vertical lines stay straight and vertical. The vertical field of view is below 180
/// degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylindrical(Panorama);

/// An equirectangular panorama: longitude evenly over the columns, latitude evenly over the
/// rows. Up to 360 x 180 degrees: the whole sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equirectangular(Panorama);

panorama_view!(Cylindrical, Rows::Tangent, "cylindrical", "(0, 180)");
panorama_view!(Equirectangular, Rows::Linear, "equirectangular", "(0, 180]");
framed_view!(Cylindrical { 0.frame });
framed_view!(Equirectangular { 0.frame });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Orientation;

    fn canvas_centre(w: u32, h: u32) -> Point2<f64> {
        Frame::new(w, h).unwrap().centre()
    }

    #[test]
    fn equirectangular_columns_and_rows_are_even_in_angle() {
        // 360 x 180 degrees on 720 x 360: half a degree per pixel.
        let v = Equirectangular::new(360.0, 180.0, 720).unwrap();
        assert_eq!(v.size(), (720, 360));
        let c = canvas_centre(720, 360);
        assert_eq!(v.ray(c).unwrap().phi_rad, 0.0);
        // 90 degrees right of the axis: phi 90, theta 0.
        let r = v.ray(Point2::new(c.x + 180.0, c.y)).unwrap();
        assert!((r.phi_deg() - 90.0).abs() < 1e-9 && r.theta_deg().abs() < 1e-9);
        // 150 degrees left of the axis: behind the lens, phi 150 on the left (theta 180).
        let r = v.ray(Point2::new(c.x - 300.0, c.y)).unwrap();
        assert!((r.phi_deg() - 150.0).abs() < 1e-9, "{}", r.phi_deg());
        assert!((r.theta_deg() - 180.0).abs() < 1e-9);
        // 30 degrees up: theta 90.
        let r = v.ray(Point2::new(c.x, c.y - 60.0)).unwrap();
        assert!((r.phi_deg() - 30.0).abs() < 1e-9 && (r.theta_deg() - 90.0).abs() < 1e-9);
        // 45 right and 45 up: the direction (cos45 sin45, -sin45, cos45 cos45).
        let r = v.ray(Point2::new(c.x + 90.0, c.y - 90.0)).unwrap();
        let d = r.direction();
        let h = 0.5f64.sqrt();
        assert!((d - Vector3::new(h * h, -h, h * h)).norm() < 1e-12);
    }

    #[test]
    fn cylindrical_rows_follow_the_tangent() {
        let v = Cylindrical::new(180.0, 90.0, 400).unwrap();
        // 400 px over pi: sy = 400 / pi px per unit tan; 90 deg vertically gives 2 sy tan 45.
        let expected = (2.0 * 400.0 / std::f64::consts::PI).round() as u32;
        assert_eq!(v.size(), (400, expected));
        let (w, h) = v.size();
        let c = canvas_centre(w, h);
        let sy = (f64::from(h) / 2.0) / 45f64.to_radians().tan();
        let r = v.ray(Point2::new(c.x, c.y - 50.0)).unwrap();
        assert!((r.phi_rad - (50.0 / sy).atan()).abs() < 1e-12);
        assert!((r.theta_deg() - 90.0).abs() < 1e-9);
        // A vertical line of the scene (constant longitude) is one column.
        for lat_deg in [-40.0f64, -10.0, 0.0, 25.0, 44.0] {
            let (sl, cl) = lat_deg.to_radians().sin_cos();
            let (so, co) = 30f64.to_radians().sin_cos();
            let ray = Ray::from_direction(&Vector3::new(cl * so, -sl, cl * co)).unwrap();
            let p = v.pixel(ray).unwrap();
            assert!((p.x - (c.x + 30f64.to_radians() * 400.0 / 180f64.to_radians())).abs() < 1e-9);
        }
    }

    #[test]
    fn pixel_inverts_ray_even_turned() {
        let o = Orientation {
            yaw_deg: 20.0,
            pitch_deg: -15.0,
            roll_deg: 5.0,
        };
        let views: [Box<dyn View>; 2] = [
            Box::new(
                Cylindrical::new(300.0, 120.0, 600)
                    .unwrap()
                    .with_orientation(o)
                    .unwrap(),
            ),
            Box::new(
                Equirectangular::new(360.0, 180.0, 600)
                    .unwrap()
                    .with_orientation(o)
                    .unwrap(),
            ),
        ];
        for v in &views {
            let (w, h) = v.size();
            for (fx, fy) in [(0.1, 0.2), (0.5, 0.5), (0.93, 0.71), (0.02, 0.98)] {
                let p = Point2::new(fx * f64::from(w), fy * f64::from(h));
                let back = v.pixel(v.ray(p).unwrap()).unwrap();
                assert!((back - p).norm() < 1e-7, "{p} -> {back}");
            }
        }
    }

    #[test]
    fn filling_a_canvas_gives_square_pixels_at_the_horizon() {
        let v = Equirectangular::filling(360.0, 720, 360).unwrap();
        assert!((v.vfov_deg() - 180.0).abs() < 1e-12);
        let e = Equirectangular::filling(360.0, 720, 400).unwrap_err();
        assert!(e.to_string().contains("200 deg is outside (0, 180]"), "{e}");
        let v = Cylindrical::filling(120.0, 960, 560).unwrap();
        let (w, h) = v.size();
        let c = canvas_centre(w, h);
        // One pixel right of the centre and one pixel up are the same angle (to first order,
        // atan(x) = x) from it.
        let right = v.ray(Point2::new(c.x + 1.0, c.y)).unwrap();
        let up = v.ray(Point2::new(c.x, c.y - 1.0)).unwrap();
        assert!((right.phi_rad - up.phi_rad).abs() < 1e-5 * right.phi_rad);
        // And the top row is at the vertical FOV's edge.
        let top = v.ray(Point2::new(c.x, -0.5)).unwrap();
        assert!((top.phi_deg() - v.vfov_deg() / 2.0).abs() < 1e-9);
        // It is the height that `new` would derive for that vertical FOV.
        assert_eq!(
            Cylindrical::new(120.0, v.vfov_deg(), 960).unwrap().size(),
            (960, 560)
        );
    }

    #[test]
    fn bad_fields_of_view() {
        let e = Cylindrical::new(90.0, 180.0, 100).unwrap_err().to_string();
        assert!(e.contains("cannot show 180"), "{e}");
        let e = Equirectangular::new(400.0, 90.0, 100)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "horizontal field of view 400 deg is outside (0, 360]");
        assert!(Equirectangular::new(90.0, f64::NAN, 100).is_err());
        assert!(Equirectangular::with_canvas(90.0, 90.0, 0, 10).is_err());
    }
}
