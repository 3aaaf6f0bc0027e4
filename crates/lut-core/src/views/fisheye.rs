//! The ideal fisheye view: re-project a photo to a textbook fisheye (equidistant, equisolid,
//! stereographic or orthographic), e.g. to give a measured lens the geometry of an ideal one.
//!
//! A ray `(phi, theta)` lands at distance `rho = f g(phi)` from the optical centre in the
//! direction `theta` (counter-clockwise, y up), with the projection's `g`
//! ([`IdealProjection::radius`], the same as the ideal lens model's) and `f` chosen so that
//! `phi = FOV / 2` lands at `rho = W`.

use super::{Frame, Mask, View, framed_view};
use crate::error::{Error, Parameter, Result};
use crate::models::IdealProjection;
use crate::ray::Ray;
use crate::shader::{ShaderViewKind, ViewUniforms};
use nalgebra::{Point2, Vector3};

/// An ideal fisheye view: radius `W` pixels for field of view `FOV` (up to twice the largest
/// angle its projection images: 360 degrees, or 180 for the orthographic), on a `2W x 2W`
/// canvas unless set, optical centre at `((w - 1) / 2, (h - 1) / 2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fisheye {
    projection: IdealProjection,
    radius_px: f64,
    fov_deg: f64,
    frame: Frame,
}

framed_view!(masked Fisheye { frame });

/// Checks a fisheye view's field of view against what its projection images: up to 360
/// degrees (below it for the stereographic), 180 for the orthographic.
fn check_fov(projection: IdealProjection, fov_deg: f64) -> Result<()> {
    let (max, range) = match projection {
        IdealProjection::Orthographic => (180.0, "(0, 180]"),
        IdealProjection::Stereographic => (360.0, "(0, 360)"),
        _ => (360.0, "(0, 360]"),
    };
    let below = if projection == IdealProjection::Stereographic {
        fov_deg < max
    } else {
        fov_deg <= max
    };
    if !(fov_deg > 0.0 && below) {
        return Err(Error::parameter(
            Parameter::FieldOfView,
            format!("field of view {fov_deg} deg is outside {range}"),
        ));
    }
    Ok(())
}

impl Fisheye {
    /// A view of radius `radius_px` (W) for `fov_deg` on a `2W x 2W` canvas.
    pub fn new(projection: IdealProjection, radius_px: f64, fov_deg: f64) -> Result<Self> {
        check_fov(projection, fov_deg)?;
        Ok(Fisheye {
            projection,
            radius_px,
            fov_deg,
            frame: Frame::square(radius_px)?,
        })
    }

    /// A view of radius `radius_px` (W) for `fov_deg` on a `width x height` canvas.
    pub fn with_canvas(
        projection: IdealProjection,
        radius_px: f64,
        fov_deg: f64,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        check_fov(projection, fov_deg)?;
        super::check_radius(radius_px)?;
        Ok(Fisheye {
            projection,
            radius_px,
            fov_deg,
            frame: Frame::new(width, height)?,
        })
    }

    /// The projection.
    pub fn projection(&self) -> IdealProjection {
        self.projection
    }

    /// Radius W, pixels.
    pub fn radius_px(&self) -> f64 {
        self.radius_px
    }

    /// Field of view, degrees.
    pub fn fov_deg(&self) -> f64 {
        self.fov_deg
    }

    /// The focal length `f`, pixels: `phi = FOV / 2` lands at `rho = W`.
    pub fn focal_px(&self) -> f64 {
        self.radius_px / self.projection.radius(self.fov_deg.to_radians() / 2.0)
    }
}

impl View for Fisheye {
    fn size(&self) -> (u32, u32) {
        self.frame.size()
    }

    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        let centre = self.centre();
        let (x, y) = (pixel.x - centre.x, centre.y - pixel.y);
        let rho = x.hypot(y);
        if self.mask() == Mask::Circle && rho > self.radius_px {
            return None;
        }
        let phi = self.projection.angle(rho / self.focal_px())?;
        let theta = y.atan2(x);
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        self.frame.lens_ray(&Vector3::new(sp * ct, -sp * st, cp))
    }

    fn shader_view(&self) -> Option<ViewUniforms> {
        let kind = match self.projection {
            IdealProjection::Equidistant => ShaderViewKind::Equidistant,
            IdealProjection::Equisolid => ShaderViewKind::Equisolid,
            IdealProjection::Stereographic => ShaderViewKind::Stereographic,
            IdealProjection::Orthographic => ShaderViewKind::Orthographic,
        };
        Some(
            self.frame
                .uniforms(kind, [self.focal_px(), 0.0], self.radius_px),
        )
    }

    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        let turned = Ray::from_direction(&self.frame.view_direction(ray))?;
        if turned.phi_rad > self.projection.max_phi_rad() {
            return None;
        }
        let rho = self.focal_px() * self.projection.radius(turned.phi_rad);
        let (st, ct) = turned.theta_rad.sin_cos();
        let centre = self.centre();
        Some(Point2::new(centre.x + rho * ct, centre.y - rho * st))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Orientation;

    #[test]
    fn half_fov_lands_at_radius_w_for_both_projections() {
        for projection in [IdealProjection::Equidistant, IdealProjection::Equisolid] {
            let v = Fisheye::new(projection, 300.0, 200.0).unwrap();
            assert_eq!(v.size(), (600, 600));
            let c = Frame::new(600, 600).unwrap().centre();
            for theta in [0.0, 45.0, 190.0, 300.0] {
                let p = v.pixel(Ray::from_degrees(100.0, theta)).unwrap();
                assert!(((p - c).norm() - 300.0).abs() < 1e-9);
            }
        }
        // By hand: equidistant f = 300 / (100 deg in rad); equisolid f = 300 / (2 sin 50 deg).
        let v = Fisheye::new(IdealProjection::Equidistant, 300.0, 200.0).unwrap();
        assert!((v.focal_px() - 300.0 / 100f64.to_radians()).abs() < 1e-12);
        let v = Fisheye::new(IdealProjection::Equisolid, 300.0, 200.0).unwrap();
        assert!((v.focal_px() - 150.0 / 50f64.to_radians().sin()).abs() < 1e-12);
        // 30 deg at theta 90 (up): rho = 2 f sin 15 deg above the centre.
        let c = Frame::new(600, 600).unwrap().centre();
        let p = v.pixel(Ray::from_degrees(30.0, 90.0)).unwrap();
        let rho = 2.0 * v.focal_px() * 15f64.to_radians().sin();
        assert!((p - Point2::new(c.x, c.y - rho)).norm() < 1e-9);
    }

    #[test]
    fn ray_inverts_pixel_and_the_mask_cuts_at_w() {
        let v = Fisheye::new(IdealProjection::Equisolid, 100.0, 180.0)
            .unwrap()
            .with_orientation(Orientation {
                yaw_deg: 10.0,
                pitch_deg: 5.0,
                roll_deg: -20.0,
            })
            .unwrap();
        for p in [Point2::new(10.5, 120.0), Point2::new(150.0, 30.25)] {
            let back = v.pixel(v.ray(p).unwrap()).unwrap();
            assert!((back - p).norm() < 1e-8);
        }
        let masked = v.with_mask(Mask::Circle);
        assert!(masked.ray(Point2::new(1.0, 1.0)).is_none());
        assert!(v.ray(Point2::new(1.0, 1.0)).is_some());
        // Past phi = 180 there is nothing to show.
        let narrow =
            Fisheye::with_canvas(IdealProjection::Equidistant, 10.0, 60.0, 200, 200).unwrap();
        assert!(narrow.ray(Point2::new(0.0, 0.0)).is_none());
    }

    #[test]
    fn bad_parameters() {
        let e = Fisheye::new(IdealProjection::Equidistant, 10.0, 361.0).unwrap_err();
        assert_eq!(e.to_string(), "field of view 361 deg is outside (0, 360]");
        assert!(Fisheye::new(IdealProjection::Equidistant, -1.0, 90.0).is_err());
    }
}
