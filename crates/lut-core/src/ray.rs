//! Incident rays: `(phi, theta)` as METHOD.md section 1 defines them.

use nalgebra::Vector3;
use std::f64::consts::TAU;

/// An incident ray. `phi` is the angle from the optical axis, `theta` the azimuth,
/// counter-clockwise from the image's +x direction with the image's y axis pointing up.
///
/// Stored in radians; build one from degrees with [`Ray::from_degrees`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Angle from the optical axis, radians, in `[0, pi]`.
    pub phi_rad: f64,
    /// Azimuth, radians, in `[0, 2 pi)`.
    pub theta_rad: f64,
}

impl Ray {
    /// A ray from angles in degrees. `theta` is wrapped into `[0, 360)`.
    pub fn from_degrees(phi_deg: f64, theta_deg: f64) -> Self {
        Self::from_radians(phi_deg.to_radians(), theta_deg.to_radians())
    }

    /// A ray from angles in radians. `theta` is wrapped into `[0, 2 pi)`.
    pub fn from_radians(phi_rad: f64, theta_rad: f64) -> Self {
        Ray {
            phi_rad,
            theta_rad: wrap_tau(theta_rad),
        }
    }

    /// Angle from the optical axis, degrees.
    pub fn phi_deg(&self) -> f64 {
        self.phi_rad.to_degrees()
    }

    /// Azimuth, degrees, in `[0, 360)`.
    pub fn theta_deg(&self) -> f64 {
        self.theta_rad.to_degrees()
    }

    /// The unit direction in camera coordinates (x right, y down, z forward, as in OpenCV):
    /// `(sin phi cos theta, -sin phi sin theta, cos phi)`.
    pub fn direction(&self) -> Vector3<f64> {
        let (sp, cp) = self.phi_rad.sin_cos();
        let (st, ct) = self.theta_rad.sin_cos();
        Vector3::new(sp * ct, -sp * st, cp)
    }

    /// The ray along a direction in camera coordinates (x right, y down, z forward); `None`
    /// for the zero vector or a direction that is not finite.
    pub fn from_direction(d: &Vector3<f64>) -> Option<Self> {
        let n = d.norm();
        if !n.is_finite() || n == 0.0 {
            return None;
        }
        let sideways = d.x.hypot(d.y);
        let phi_rad = sideways.atan2(d.z);
        let theta_rad = if sideways == 0.0 {
            0.0
        } else {
            (-d.y).atan2(d.x)
        };
        Some(Self::from_radians(phi_rad, theta_rad))
    }

    /// The ray's point in the azimuthal equidistant plane, `(phi cos theta, phi sin theta)` in
    /// radians: the plane in which the table interpolates. It has no seam at theta = 0/360 and no
    /// pole at phi = 0 (every theta of phi = 0 is the origin).
    pub fn azimuthal(&self) -> [f64; 2] {
        let (st, ct) = self.theta_rad.sin_cos();
        [self.phi_rad * ct, self.phi_rad * st]
    }

    /// The ray at a point of the azimuthal equidistant plane (see [`Ray::azimuthal`]).
    pub fn from_azimuthal(p: [f64; 2]) -> Self {
        let phi_rad = p[0].hypot(p[1]);
        let theta_rad = if phi_rad == 0.0 {
            0.0
        } else {
            p[1].atan2(p[0])
        };
        Self::from_radians(phi_rad, theta_rad)
    }

    /// The angle between two rays, radians.
    pub fn angle_to(&self, other: &Ray) -> f64 {
        let a = self.direction();
        let b = other.direction();
        a.cross(&b).norm().atan2(a.dot(&b))
    }
}

/// Wraps an angle into `[0, 2 pi)`.
fn wrap_tau(angle_rad: f64) -> f64 {
    let w = angle_rad.rem_euclid(TAU);
    // rem_euclid can return TAU itself for tiny negative inputs.
    if w >= TAU { 0.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_round_trip() {
        for &(p, t) in &[
            (0.0, 0.0),
            (10.0, 15.0),
            (90.0, 270.0),
            (120.0, 359.0),
            (45.0, 180.0),
        ] {
            let r = Ray::from_degrees(p, t);
            let back = Ray::from_direction(&r.direction()).unwrap();
            assert!((back.phi_deg() - p).abs() < 1e-9, "{p} {t} -> {back:?}");
            if p > 0.0 {
                assert!((back.theta_deg() - t).abs() < 1e-9, "{p} {t} -> {back:?}");
            }
        }
    }

    #[test]
    fn theta_90_points_up_in_the_image() {
        // y is down in camera coordinates, so "up" is -y.
        let d = Ray::from_degrees(30.0, 90.0).direction();
        assert!(d.y < 0.0 && d.x.abs() < 1e-12);
    }

    #[test]
    fn theta_360_is_theta_0() {
        let a = Ray::from_degrees(40.0, 360.0);
        assert_eq!(a.theta_rad, 0.0);
        let b = Ray::from_degrees(40.0, -1e-17);
        assert!(b.theta_rad < TAU);
    }

    #[test]
    fn azimuthal_round_trip_and_pole() {
        let r = Ray::from_degrees(33.0, 250.0);
        let back = Ray::from_azimuthal(r.azimuthal());
        assert!(r.angle_to(&back) < 1e-12);
        assert_eq!(Ray::from_degrees(0.0, 123.0).azimuthal(), [0.0, 0.0]);
    }
}
