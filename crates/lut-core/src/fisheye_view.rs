//! The ideal fisheye view: re-project a photo to a textbook equidistant or equisolid fisheye,
//! e.g. to give a measured lens the geometry of an ideal one.
//!
//! A ray `(phi, theta)` lands at distance `rho` from the optical centre in the direction
//! `theta` (counter-clockwise, y up): `rho = f phi` (equidistant) or `rho = 2 f sin(phi / 2)`
//! (equisolid), with `f` chosen so that `phi = FOV / 2` lands at `rho = W`.

use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use crate::shader::{ShaderViewKind, ViewUniforms};
use crate::view::{Mask, Orientation, View, canvas_centre, check_canvas, check_orientation};
use nalgebra::{Point2, Rotation3, Vector3};
use std::f64::consts::PI;

/// The projection of an ideal fisheye view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FisheyeProjection {
    /// `rho = f phi`.
    Equidistant,
    /// `rho = 2 f sin(phi / 2)` (equal area).
    Equisolid,
}

impl FisheyeProjection {
    /// `rho / f` for an angle `phi_rad` from the axis.
    fn radius(self, phi_rad: f64) -> f64 {
        match self {
            FisheyeProjection::Equidistant => phi_rad,
            FisheyeProjection::Equisolid => 2.0 * (phi_rad / 2.0).sin(),
        }
    }

    /// The angle from the axis at `rho / f`; `None` beyond `phi = pi`.
    fn angle(self, rho_over_f: f64) -> Option<f64> {
        let phi = match self {
            FisheyeProjection::Equidistant => rho_over_f,
            FisheyeProjection::Equisolid if rho_over_f <= 2.0 => 2.0 * (rho_over_f / 2.0).asin(),
            FisheyeProjection::Equisolid => return None,
        };
        (phi <= PI).then_some(phi)
    }
}

/// An ideal fisheye view: radius `W` pixels for field of view `FOV` (up to 360 degrees), on a
/// `2W x 2W` canvas unless set, optical centre at `((w - 1) / 2, (h - 1) / 2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fisheye {
    projection: FisheyeProjection,
    radius_px: f64,
    fov_deg: f64,
    width: u32,
    height: u32,
    mask: Mask,
    orientation: Orientation,
    rotation: Rotation3<f64>,
}

impl Fisheye {
    /// A view of radius `radius_px` (W) for `fov_deg` (in (0, 360]) on a `2W x 2W` canvas.
    pub fn new(projection: FisheyeProjection, radius_px: f64, fov_deg: f64) -> Result<Self> {
        if !(radius_px > 0.0 && radius_px.is_finite()) {
            return Err(Error::parameter(
                Parameter::Radius,
                format!("radius W = {radius_px} px must be positive"),
            ));
        }
        let side = (2.0 * radius_px).round();
        if side < 1.0 || side * side > crate::MAX_CANVAS_PIXELS as f64 {
            return Err(Error::parameter(
                Parameter::Radius,
                format!(
                    "radius W = {radius_px} px gives a {side}x{side} canvas, outside 1 to {} pixels",
                    crate::MAX_CANVAS_PIXELS
                ),
            ));
        }
        Self::with_canvas(projection, radius_px, fov_deg, side as u32, side as u32)
    }

    /// A view of radius `radius_px` (W) for `fov_deg` on a `width x height` canvas.
    pub fn with_canvas(
        projection: FisheyeProjection,
        radius_px: f64,
        fov_deg: f64,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        if !(fov_deg > 0.0 && fov_deg <= 360.0) {
            return Err(Error::parameter(
                Parameter::FieldOfView,
                format!("field of view {fov_deg} deg is outside (0, 360]"),
            ));
        }
        if !(radius_px > 0.0 && radius_px.is_finite()) {
            return Err(Error::parameter(
                Parameter::Radius,
                format!("radius W = {radius_px} px must be positive"),
            ));
        }
        check_canvas(width, height)?;
        Ok(Fisheye {
            projection,
            radius_px,
            fov_deg,
            width,
            height,
            mask: Mask::Full,
            orientation: Orientation::default(),
            rotation: Rotation3::identity(),
        })
    }

    /// The same view on a `width x height` canvas.
    pub fn with_size(mut self, width: u32, height: u32) -> Result<Self> {
        check_canvas(width, height)?;
        self.width = width;
        self.height = height;
        Ok(self)
    }

    /// The same view with a mask ([`Mask::Circle`] keeps the disc `rho <= W`, the FOV).
    pub fn with_mask(mut self, mask: Mask) -> Self {
        self.mask = mask;
        self
    }

    /// The same view, turned (yaw, pitch, roll as for [`Perspective`](crate::Perspective)).
    pub fn with_orientation(mut self, orientation: Orientation) -> Result<Self> {
        check_orientation(&orientation)?;
        self.orientation = orientation;
        self.rotation = orientation.rotation();
        Ok(self)
    }

    /// The mask.
    pub fn mask(&self) -> Mask {
        self.mask
    }

    /// The orientation.
    pub fn orientation(&self) -> Orientation {
        self.orientation
    }

    /// The projection.
    pub fn projection(&self) -> FisheyeProjection {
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
        (self.width, self.height)
    }

    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        let centre = canvas_centre(self.width, self.height);
        let (x, y) = (pixel.x - centre.x, centre.y - pixel.y);
        let rho = x.hypot(y);
        if self.mask == Mask::Circle && rho > self.radius_px {
            return None;
        }
        let phi = self.projection.angle(rho / self.focal_px())?;
        let theta = y.atan2(x);
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        Ray::from_direction(&(self.rotation * Vector3::new(sp * ct, -sp * st, cp)))
    }

    fn shader_view(&self) -> Option<ViewUniforms> {
        let kind = match self.projection {
            FisheyeProjection::Equidistant => ShaderViewKind::Equidistant,
            FisheyeProjection::Equisolid => ShaderViewKind::Equisolid,
        };
        Some(ViewUniforms::new(
            kind,
            [self.focal_px(), 0.0],
            (self.width, self.height),
            self.radius_px,
            self.mask,
            &self.rotation,
        ))
    }

    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        let d = self.rotation.inverse() * ray.direction();
        let turned = Ray::from_direction(&d)?;
        let rho = self.focal_px() * self.projection.radius(turned.phi_rad);
        let (st, ct) = turned.theta_rad.sin_cos();
        let centre = canvas_centre(self.width, self.height);
        Some(Point2::new(centre.x + rho * ct, centre.y - rho * st))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_fov_lands_at_radius_w_for_both_projections() {
        for projection in [FisheyeProjection::Equidistant, FisheyeProjection::Equisolid] {
            let v = Fisheye::new(projection, 300.0, 200.0).unwrap();
            assert_eq!(v.size(), (600, 600));
            let c = canvas_centre(600, 600);
            for theta in [0.0, 45.0, 190.0, 300.0] {
                let p = v.pixel(Ray::from_degrees(100.0, theta)).unwrap();
                assert!(((p - c).norm() - 300.0).abs() < 1e-9);
            }
        }
        // By hand: equidistant f = 300 / (100 deg in rad); equisolid f = 300 / (2 sin 50 deg).
        let v = Fisheye::new(FisheyeProjection::Equidistant, 300.0, 200.0).unwrap();
        assert!((v.focal_px() - 300.0 / 100f64.to_radians()).abs() < 1e-12);
        let v = Fisheye::new(FisheyeProjection::Equisolid, 300.0, 200.0).unwrap();
        assert!((v.focal_px() - 150.0 / 50f64.to_radians().sin()).abs() < 1e-12);
        // 30 deg at theta 90 (up): rho = 2 f sin 15 deg above the centre.
        let c = canvas_centre(600, 600);
        let p = v.pixel(Ray::from_degrees(30.0, 90.0)).unwrap();
        let rho = 2.0 * v.focal_px() * 15f64.to_radians().sin();
        assert!((p - Point2::new(c.x, c.y - rho)).norm() < 1e-9);
    }

    #[test]
    fn ray_inverts_pixel_and_the_mask_cuts_at_w() {
        let v = Fisheye::new(FisheyeProjection::Equisolid, 100.0, 180.0)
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
            Fisheye::with_canvas(FisheyeProjection::Equidistant, 10.0, 60.0, 200, 200).unwrap();
        assert!(narrow.ray(Point2::new(0.0, 0.0)).is_none());
    }

    #[test]
    fn bad_parameters() {
        let e = Fisheye::new(FisheyeProjection::Equidistant, 10.0, 361.0).unwrap_err();
        assert_eq!(e.to_string(), "field of view 361 deg is outside (0, 360]");
        assert!(Fisheye::new(FisheyeProjection::Equidistant, -1.0, 90.0).is_err());
    }
}
