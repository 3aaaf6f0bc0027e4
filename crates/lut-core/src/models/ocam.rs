//! OCamCalib's polynomial model (Scaramuzza, Martinelli and Siegwart, 2006; the `world2cam`
//! function of the toolbox's `ocam_functions.c`).
//!
//! OCamCalib's camera frame has its x axis along the image rows (down), its y axis along the
//! columns (right) and so its z axis pointing backwards: a point in front of the lens has
//! `z < 0`. A direction `(X, Y, Z)` of this project's frame (x right, y down, z forward) is
//! OCamCalib's `(Y, X, -Z)`. Then, as in `world2cam`:
//!
//! ```text
//! norm = sqrt(x^2 + y^2),  t = atan(z / norm)          (-pi/2 on the axis)
//! rho = a0 + a1 t + a2 t^2 + ...                        (the inverse polynomial `invpol`)
//! row = (x / norm) rho c + (y / norm) rho d + xc
//! col = (x / norm) rho e + (y / norm) rho + yc
//! ```
//!
//! and the pixel is `(col, row)`. The centre here is in this project's pixel coordinates
//! (x = column, y = row, from 0): the values of `calib_results.txt`, which counts from 0 ("C
//! convention"); the MATLAB toolbox's own `ocam_model.xc, yc` count from 1.

use super::{LensModel, check_finite, direction};
use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use nalgebra::Point2;
use std::f64::consts::PI;

/// The OCamCalib model: `invpol`, the centre, the affine `c, d, e`.
#[derive(Debug, Clone, PartialEq)]
pub struct OCam {
    invpol: Vec<f64>,
    centre: Point2<f64>,
    affine: [f64; 3],
}

impl OCam {
    /// The model with the world-to-camera polynomial `invpol` (`a0` first), the image
    /// `centre` (x = column, y = row, from 0) and the affine parameters `[c, d, e]` (`[1, 0, 0]`
    /// for none).
    pub fn new(invpol: Vec<f64>, centre: Point2<f64>, affine: [f64; 3]) -> Result<Self> {
        if invpol.is_empty() {
            return Err(Error::parameter(
                Parameter::Distortion,
                "the OCamCalib polynomial needs at least one coefficient".into(),
            ));
        }
        check_finite(Parameter::Distortion, "OCamCalib polynomial", &invpol)?;
        check_finite(
            Parameter::PrincipalPoint,
            "OCamCalib centre",
            &[centre.x, centre.y],
        )?;
        check_finite(
            Parameter::Distortion,
            "OCamCalib affine parameters c, d, e",
            &affine,
        )?;
        // The sensor plane maps to pixels through [[c, d], [e, 1]]: a singular matrix puts
        // every ray on one line of the image.
        let [c, d, e] = affine;
        if (c - d * e).abs() < 1e-6 {
            return Err(Error::parameter(
                Parameter::Distortion,
                format!(
                    "the OCamCalib affine matrix [[c, d], [e, 1]] = [[{c}, {d}], [{e}, 1]] is \
                     singular (c - d e = {}): it would put every ray on one line; an \
                     undistorted sensor has c = 1, d = e = 0",
                    c - d * e
                ),
            ));
        }
        Ok(OCam {
            invpol,
            centre,
            affine,
        })
    }
}

impl LensModel for OCam {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        let (dx, dy, dz) = direction(ray);
        let (x, y, z) = (dy, dx, -dz);
        let norm = x.hypot(y);
        if norm == 0.0 {
            // On the axis (or straight behind): the centre.
            return (z < 0.0).then_some(self.centre);
        }
        let t = (z / norm).atan();
        let rho = self.invpol.iter().rev().fold(0.0, |acc, a| acc * t + a);
        let [c, d, e] = self.affine;
        let (u, v) = (x / norm * rho, y / norm * rho);
        let row = u * c + v * d + self.centre.y;
        let col = u * e + v + self.centre.x;
        Some(Point2::new(col, row))
    }

    fn max_phi_rad(&self) -> f64 {
        PI * (1.0 - 1e-12)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn an_equidistant_polynomial_lands_where_it_should() {
        // phi = pi/2 + t, so rho = f (pi/2 + t) is an equidistant lens of f px per radian.
        let f = 250.0;
        let lens = OCam::new(
            vec![f * FRAC_PI_2, f],
            Point2::new(400.0, 300.0),
            [1.0, 0.0, 0.0],
        )
        .unwrap();
        for (phi, theta) in [(10.0, 0.0), (40.0, 90.0), (95.0, 200.0), (60.0, 315.0)] {
            let ray = Ray::from_degrees(phi, theta);
            let p = lens.project(ray).unwrap();
            let r = f * ray.phi_rad;
            let expected = Point2::new(
                400.0 + r * ray.theta_rad.cos(),
                300.0 - r * ray.theta_rad.sin(),
            );
            assert!(
                (p - expected).norm() < 1e-9,
                "{phi} {theta}: {p} vs {expected}"
            );
        }
        assert_eq!(
            lens.project(Ray::from_degrees(0.0, 0.0)),
            Some(Point2::new(400.0, 300.0))
        );
    }

    #[test]
    fn affine_terms_act_on_rows_and_columns() {
        // A ray straight right (theta 0) has OCam (x, y) = (0, rho): row = d rho, col = rho.
        // One straight down (theta 270) has (rho, 0): row = c rho, col = e rho.
        let f = 100.0;
        let lens = OCam::new(
            vec![f * FRAC_PI_2, f],
            Point2::new(0.0, 0.0),
            [1.1, 0.05, -0.02],
        )
        .unwrap();
        let rho = f * 0.5;
        let right = lens.project(Ray::from_radians(0.5, 0.0)).unwrap();
        assert!(
            (right - Point2::new(rho, 0.05 * rho)).norm() < 1e-9,
            "{right}"
        );
        let down = lens.project(Ray::from_radians(0.5, 1.5 * PI)).unwrap();
        assert!(
            (down - Point2::new(-0.02 * rho, 1.1 * rho)).norm() < 1e-9,
            "{down}"
        );
    }
}
