//! The ideal fisheye projections of the textbooks: the distance `r` of a ray's pixel from the
//! centre depends only on `phi`, in the direction `theta` (counter-clockwise, y up).

use super::LensModel;
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;
use std::f64::consts::{FRAC_PI_2, PI};

/// The projection of an ideal fisheye lens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum IdealProjection {
    /// `r = f phi` (equal angle per pixel), up to phi = 180 degrees.
    Equidistant,
    /// `r = 2 f sin(phi / 2)` (equal area), up to phi = 180 degrees.
    Equisolid,
    /// `r = 2 f tan(phi / 2)` (conformal), below phi = 180 degrees.
    Stereographic,
    /// `r = f sin(phi)`, up to phi = 90 degrees.
    Orthographic,
}

impl IdealProjection {
    /// `r / f` at `phi_rad`.
    pub fn radius(self, phi_rad: f64) -> f64 {
        match self {
            IdealProjection::Equidistant => phi_rad,
            IdealProjection::Equisolid => 2.0 * (phi_rad / 2.0).sin(),
            IdealProjection::Stereographic => 2.0 * (phi_rad / 2.0).tan(),
            IdealProjection::Orthographic => phi_rad.sin(),
        }
    }

    /// The angle from the axis, radians, at `r / f = rho_over_f` (the inverse of
    /// [`radius`](Self::radius)); `None` beyond what the projection images.
    pub fn angle(self, rho_over_f: f64) -> Option<f64> {
        let phi = match self {
            IdealProjection::Equidistant => rho_over_f,
            IdealProjection::Equisolid if rho_over_f <= 2.0 => 2.0 * (rho_over_f / 2.0).asin(),
            IdealProjection::Stereographic => 2.0 * (rho_over_f / 2.0).atan(),
            IdealProjection::Orthographic if rho_over_f <= 1.0 => rho_over_f.asin(),
            IdealProjection::Equisolid | IdealProjection::Orthographic => return None,
        };
        (phi <= self.max_phi_rad()).then_some(phi)
    }

    /// The largest phi the projection images, radians.
    pub fn max_phi_rad(self) -> f64 {
        match self {
            IdealProjection::Equidistant | IdealProjection::Equisolid => PI,
            // tan(phi / 2) grows without bound towards 180 degrees.
            IdealProjection::Stereographic => PI * (1.0 - 1e-9),
            IdealProjection::Orthographic => FRAC_PI_2,
        }
    }
}

/// An ideal fisheye lens: a projection, a focal length and the pixel of the optical axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ideal {
    projection: IdealProjection,
    focal_px: f64,
    centre: Point2<f64>,
    max_phi_rad: f64,
}

impl Ideal {
    /// A lens of focal length `focal_px` with its axis at `centre`.
    pub fn new(projection: IdealProjection, focal_px: f64, centre: Point2<f64>) -> Result<Self> {
        if !(focal_px > 0.0 && focal_px.is_finite()) {
            return Err(Error::parameter(
                Parameter::FocalLength,
                format!("focal length {focal_px} px must be positive"),
            ));
        }
        if !(centre.x.is_finite() && centre.y.is_finite()) {
            return Err(Error::parameter(
                Parameter::PrincipalPoint,
                format!("centre ({}, {}) must be finite", centre.x, centre.y),
            ));
        }
        Ok(Ideal {
            projection,
            focal_px,
            centre,
            max_phi_rad: projection.max_phi_rad(),
        })
    }

    /// The lens whose image circle of `diameter_px` holds a field of view of `fov_deg`: the
    /// focal length puts `phi = FOV / 2` at `r = diameter / 2`, and the lens sees no ray
    /// beyond `FOV / 2`.
    pub fn from_image_circle(
        projection: IdealProjection,
        diameter_px: f64,
        fov_deg: f64,
        centre: Point2<f64>,
    ) -> Result<Self> {
        let half = fov_deg.to_radians() / 2.0;
        if !(half > 0.0 && half <= projection.max_phi_rad() + 1e-12) {
            return Err(Error::parameter(
                Parameter::FieldOfView,
                format!(
                    "field of view {fov_deg} deg is outside (0, {}] for the {projection:?} \
                     projection",
                    (2.0 * projection.max_phi_rad()).to_degrees().round()
                ),
            ));
        }
        if !(diameter_px > 0.0 && diameter_px.is_finite()) {
            return Err(Error::parameter(
                Parameter::ImageCircle,
                format!("image circle diameter {diameter_px} px must be positive"),
            ));
        }
        let half = half.min(projection.max_phi_rad());
        let lens = Self::new(
            projection,
            diameter_px / 2.0 / projection.radius(half),
            centre,
        )?;
        Ok(Ideal {
            max_phi_rad: half,
            ..lens
        })
    }

    /// The projection.
    pub fn projection(&self) -> IdealProjection {
        self.projection
    }

    /// Focal length, pixels.
    pub fn focal_px(&self) -> f64 {
        self.focal_px
    }

    /// The pixel of the optical axis.
    pub fn centre(&self) -> Point2<f64> {
        self.centre
    }
}

impl LensModel for Ideal {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        if ray.phi_rad > self.max_phi_rad {
            return None;
        }
        let r = self.focal_px * self.projection.radius(ray.phi_rad);
        let (s, c) = ray.theta_rad.sin_cos();
        Some(Point2::new(self.centre.x + r * c, self.centre.y - r * s))
    }

    fn max_phi_rad(&self) -> f64 {
        self.max_phi_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radii_by_hand() {
        let c = Point2::new(500.0, 400.0);
        // f = 300 px, phi = 60 deg, theta = 90 (straight up).
        let expect = [
            (
                IdealProjection::Equidistant,
                300.0 * std::f64::consts::FRAC_PI_3,
            ),
            (IdealProjection::Equisolid, 600.0 * 0.5),
            (IdealProjection::Stereographic, 600.0 / 3f64.sqrt()),
            (IdealProjection::Orthographic, 300.0 * 3f64.sqrt() / 2.0),
        ];
        for (projection, r) in expect {
            let lens = Ideal::new(projection, 300.0, c).unwrap();
            let p = lens.project(Ray::from_degrees(60.0, 90.0)).unwrap();
            assert!(
                (p - Point2::new(500.0, 400.0 - r)).norm() < 1e-9,
                "{projection:?}: {p}"
            );
        }
        let ortho = Ideal::new(IdealProjection::Orthographic, 300.0, c).unwrap();
        assert!(ortho.project(Ray::from_degrees(91.0, 0.0)).is_none());
    }

    #[test]
    fn image_circle_and_fov() {
        // A 185 degree equidistant lens with a 1000 px circle: f = 500 / (92.5 deg in rad).
        let lens = Ideal::from_image_circle(
            IdealProjection::Equidistant,
            1000.0,
            185.0,
            Point2::new(0.0, 0.0),
        )
        .unwrap();
        assert!((lens.focal_px() - 500.0 / 92.5f64.to_radians()).abs() < 1e-9);
        let p = lens.project(Ray::from_degrees(92.5, 180.0)).unwrap();
        assert!((p - Point2::new(-500.0, 0.0)).norm() < 1e-9);
        assert!(lens.project(Ray::from_degrees(92.6, 180.0)).is_none());
        let e = Ideal::from_image_circle(
            IdealProjection::Orthographic,
            1000.0,
            185.0,
            Point2::new(0.0, 0.0),
        )
        .unwrap_err();
        assert!(e.to_string().contains("outside (0, 180]"), "{e}");
    }
}
