//! The largest `phi` a lens images, azimuth by azimuth: where a lens model's image folds back
//! (a pinhole calibration whose distortion turns round), which need not be the same all round.
//! A model's samples carry it ([`crate::model_samples`]), and the table built from them covers
//! no ray beyond it.

use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;

/// How far beyond its [`PhiLimit`] a sample may lie, radians.
pub const PHI_LIMIT_TOLERANCE_RAD: f64 = 1e-7;

/// How many azimuths a [`PhiLimit`] holds: one a degree, from theta = 0.
pub const PHI_LIMIT_AZIMUTHS: usize = 360;

/// The index of the whole degree `theta_rad` that [`PhiLimit::from_fn`] passes.
pub(crate) fn azimuth_index(theta_rad: f64) -> usize {
    theta_rad.to_degrees().round() as usize
}

/// The largest `phi` covered at each azimuth: a value a degree from theta = 0, linear in between
/// (and from 359 back to 0).
#[derive(Debug, Clone, PartialEq)]
pub struct PhiLimit {
    rad: Box<[f64; PHI_LIMIT_AZIMUTHS]>,
}

impl PhiLimit {
    /// The limit `phi_rad(theta_rad)` at theta = 0, 1, ..., 359 degrees. Fails unless every
    /// value is in (0, pi).
    pub fn from_fn(mut phi_rad: impl FnMut(f64) -> f64) -> Result<Self> {
        let mut rad = Box::new([0.0; PHI_LIMIT_AZIMUTHS]);
        for (k, v) in rad.iter_mut().enumerate() {
            *v = phi_rad((k as f64).to_radians());
            if !(*v > 0.0 && *v < std::f64::consts::PI) {
                return Err(Error::parameter(
                    Parameter::ModelLimit,
                    format!(
                        "the phi limit at theta {k} deg, {} deg, is outside (0, 180)",
                        v.to_degrees()
                    ),
                ));
            }
        }
        Ok(PhiLimit { rad })
    }

    /// The limit from degrees: one value for all azimuths, or one a degree from theta = 0
    /// (360 of them).
    pub fn from_degrees(deg: &[f64]) -> Result<Self> {
        match deg.len() {
            1 => Self::from_fn(|_| deg[0].to_radians()),
            PHI_LIMIT_AZIMUTHS => Self::from_fn(|theta| deg[azimuth_index(theta)].to_radians()),
            n => Err(Error::parameter(
                Parameter::ModelLimit,
                format!(
                    "a phi limit has 1 value or {PHI_LIMIT_AZIMUTHS} (one a degree of azimuth), \
                     not {n}"
                ),
            )),
        }
    }

    /// The limit at azimuth `theta_rad`, radians.
    pub fn at(&self, theta_rad: f64) -> f64 {
        let t = theta_rad.to_degrees().rem_euclid(360.0);
        let k = (t.floor() as usize).min(PHI_LIMIT_AZIMUTHS - 1);
        let f = t - k as f64;
        let next = self.rad[(k + 1) % PHI_LIMIT_AZIMUTHS];
        self.rad[k] + f * (next - self.rad[k])
    }

    /// Whether the azimuthal-plane point `p` (`phi cos theta, phi sin theta`) is within the limit.
    pub fn covers(&self, p: [f64; 2]) -> bool {
        let phi = p[0].hypot(p[1]);
        phi == 0.0 || phi <= self.at(p[1].atan2(p[0]))
    }

    /// Whether `ray` is within the limit, allowing 1e-7 rad (the limit is
    /// written in degrees to 12 decimals, and is linear between whole degrees).
    pub fn admits(&self, ray: Ray) -> bool {
        ray.phi_rad <= self.at(ray.theta_rad) + PHI_LIMIT_TOLERANCE_RAD
    }

    /// The largest value, radians.
    pub fn max_rad(&self) -> f64 {
        self.rad.iter().copied().fold(0.0, f64::max)
    }

    /// The values at theta = 0, 1, ..., 359 degrees, radians.
    pub fn radians(&self) -> &[f64; PHI_LIMIT_AZIMUTHS] {
        &self.rad
    }

    /// The values in degrees as [`PhiLimit::from_degrees`] reads them: one (the least) if they
    /// all agree within 5e-8 rad, else one a degree; each to 12
    /// decimals.
    pub fn degrees(&self) -> Vec<f64> {
        let clean = |rad: f64| (rad.to_degrees() * 1e12).round() / 1e12;
        let least = self.rad.iter().copied().fold(f64::INFINITY, f64::min);
        if self.max_rad() - least < 0.5 * PHI_LIMIT_TOLERANCE_RAD {
            vec![clean(least)]
        } else {
            self.rad.iter().map(|v| clean(*v)).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_is_linear_between_degrees_and_wraps_round() {
        let limit = PhiLimit::from_fn(|t| 1.0 + 0.1 * t.to_degrees().round() / 359.0).unwrap();
        assert!((limit.at(0.0) - 1.0).abs() < 1e-12);
        assert!((limit.at(10.5f64.to_radians()) - (1.0 + 0.1 * 10.5 / 359.0)).abs() < 1e-12);
        // Between 359 and 360 (= 0) degrees it goes back to the value at 0.
        assert!((limit.at(359.5f64.to_radians()) - 1.05).abs() < 1e-12);
        assert!((limit.at(-0.5f64.to_radians()) - 1.05).abs() < 1e-12);
        assert!((limit.max_rad() - 1.1).abs() < 1e-12);
        let p = |phi: f64, theta: f64| [phi * theta.cos(), phi * theta.sin()];
        assert!(limit.covers(p(1.0, 0.0)));
        assert!(!limit.covers(p(1.001, 0.0)));
        assert!(limit.covers(p(1.09, 359f64.to_radians())));
        assert!(limit.covers([0.0, 0.0]));
    }

    #[test]
    fn degrees_round_trip_and_bad_values_are_refused() {
        let constant = PhiLimit::from_degrees(&[66.05]).unwrap();
        assert_eq!(constant.degrees(), vec![66.05]);
        let varying: Vec<f64> = (0..360).map(|k| 60.0 + f64::from(k) / 100.0).collect();
        let limit = PhiLimit::from_degrees(&varying).unwrap();
        assert_eq!(limit.degrees(), varying);
        let e = PhiLimit::from_degrees(&[60.0, 61.0]).unwrap_err();
        assert!(e.to_string().contains("not 2"), "{e}");
        let e = PhiLimit::from_degrees(&[180.0]).unwrap_err();
        assert!(e.to_string().contains("outside (0, 180)"), "{e}");
        assert!(PhiLimit::from_degrees(&[f64::NAN]).is_err());
    }
}
