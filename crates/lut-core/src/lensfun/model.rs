//! A lensfun lens on a photo's frame as a [`LensModel`]: lensfun's normalised coordinates,
//! projection and distortion (the module above says which rules).

use super::{DistortionModel, FocalSource, Lens, LensType};
use crate::error::{Error, Parameter, Result};
use crate::models::LensModel;
use crate::ray::Ray;
use nalgebra::Point2;
use std::f64::consts::{FRAC_PI_2, PI};

/// A photo's frame: its size in pixels and the crop factor of the camera that took it (the
/// lens' own calibration crop factor where the camera is not known).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// The camera's crop factor.
    pub crop_factor: f64,
}

/// lensfun's scales between pixels, normalised units and millimetres for one lens on one
/// frame (its `lfModifier` constructor).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scales {
    /// Pixels per normalised unit (lensfun's `NormUnScale`).
    px_per_unit: f64,
    /// The pixel of the optical axis.
    centre: Point2<f64>,
    /// Millimetres per normalised unit on the calibration's sensor
    /// (`NormalizedInMillimeters`).
    unit_mm: f64,
}

impl Scales {
    fn new(lens: &Lens, frame: &Frame) -> Self {
        // lensfun measures the frame between its outer pixels' centres.
        let w = f64::from(frame.width.max(2) - 1);
        let h = f64::from(frame.height.max(2) - 1);
        let size = w.min(h);
        let image_aspect = w.max(h) / size;
        let aspect_correction = (lens.aspect_ratio * lens.aspect_ratio + 1.0).sqrt();
        // From this frame's normalised units to the calibration frame's: through the
        // diagonals, which the crop factors are defined by.
        let correction = aspect_correction / (image_aspect * image_aspect + 1.0).sqrt()
            * lens.crop_factor
            / frame.crop_factor;
        Scales {
            px_per_unit: size / 2.0 / correction,
            centre: Point2::new(
                w / 2.0 + lens.centre.0 * size / 2.0,
                h / 2.0 + lens.centre.1 * size / 2.0,
            ),
            unit_mm: (36.0f64.hypot(24.0)) / 2.0 / aspect_correction / lens.crop_factor,
        }
    }
}

/// A lensfun lens at one focal length on one frame: where each ray lands in the photo.
#[derive(Debug, Clone, PartialEq)]
pub struct LensfunModel {
    lens_type: LensType,
    distortion: DistortionModel,
    /// The focal length of the projection, normalised units.
    focal_units: f64,
    /// The focal length the projection uses, mm.
    real_focal_mm: f64,
    scales: Scales,
    max_phi_rad: f64,
}

impl LensfunModel {
    pub(super) fn new(lens: &Lens, focal_mm: f64, frame: Frame) -> Result<Self> {
        if !(focal_mm > 0.0 && focal_mm.is_finite()) {
            return Err(Error::parameter(
                Parameter::FocalLength,
                format!("focal length {focal_mm} mm must be positive"),
            ));
        }
        if !(frame.crop_factor > 0.0 && frame.crop_factor.is_finite()) {
            return Err(Error::parameter(
                Parameter::ImageSize,
                format!("crop factor {} must be positive", frame.crop_factor),
            ));
        }
        if frame.width == 0 || frame.height == 0 {
            return Err(Error::parameter(
                Parameter::ImageSize,
                format!("a {}x{} frame is empty", frame.width, frame.height),
            ));
        }
        let name = lens.name();
        if matches!(
            lens.lens_type,
            LensType::Panoramic | LensType::Equirectangular
        ) {
            return Err(Error::Lensfun(format!(
                "{name} ({}): a {} lens is neither a fisheye nor a rectilinear lens; lut does not \
                 use it",
                lens.origin,
                lens.lens_type.name()
            )));
        }
        let distortion = lens
            .distortion_at(focal_mm)
            .unwrap_or(DistortionModel::None);
        if distortion == DistortionModel::Acm {
            return Err(Error::Lensfun(format!(
                "{name} ({}): its distortion is calibrated with lensfun 0.4's acm model, which \
                 lut does not read",
                lens.origin
            )));
        }
        let scales = Scales::new(lens, &frame);
        let real_focal_mm = match lens.calibrated_focal_mm(focal_mm, scales.unit_mm) {
            Some(FocalSource::Real(real)) => real / distortion.hugin_correction(),
            Some(FocalSource::FromFieldOfView(f)) => f,
            None => focal_mm,
        };
        if !(real_focal_mm > 0.0 && real_focal_mm.is_finite()) {
            return Err(Error::Lensfun(format!(
                "{name} ({}): its real focal length at {focal_mm} mm comes to {real_focal_mm} mm",
                lens.origin
            )));
        }
        let max_phi_rad = match lens.lens_type {
            LensType::Rectilinear => FRAC_PI_2 * (1.0 - 1e-9),
            LensType::Fisheye | LensType::FisheyeEquisolid => PI,
            LensType::FisheyeStereographic => PI * (1.0 - 1e-9),
            LensType::FisheyeOrthographic => FRAC_PI_2,
            // sin(0.713 a) turns back at a = 126 degrees.
            LensType::FisheyeThoby => FRAC_PI_2 / THOBY_K2,
            LensType::Panoramic | LensType::Equirectangular => unreachable!("refused above"),
        };
        Ok(LensfunModel {
            lens_type: lens.lens_type,
            distortion,
            focal_units: real_focal_mm / scales.unit_mm,
            real_focal_mm,
            scales,
            max_phi_rad,
        })
    }

    /// The focal length of the projection, pixels of the frame.
    pub fn focal_px(&self) -> f64 {
        self.focal_units * self.scales.px_per_unit
    }

    /// The focal length of the projection, mm (lensfun's real focal length over its Hugin
    /// correction).
    pub fn real_focal_mm(&self) -> f64 {
        self.real_focal_mm
    }

    /// The pixel of the optical axis.
    pub fn centre(&self) -> Point2<f64> {
        self.scales.centre
    }

    /// The distortion at this focal length (interpolated).
    pub fn distortion(&self) -> DistortionModel {
        self.distortion
    }

    /// Pixels per lensfun normalised unit on this frame.
    pub fn px_per_unit(&self) -> f64 {
        self.scales.px_per_unit
    }

    /// The projection.
    pub fn lens_type(&self) -> LensType {
        self.lens_type
    }

    /// The undistorted radius, normalised units, of a ray `phi_rad` from the axis.
    fn radius(&self, phi_rad: f64) -> f64 {
        let f = self.focal_units;
        match self.lens_type {
            LensType::Rectilinear => f * phi_rad.tan(),
            LensType::Fisheye => f * phi_rad,
            LensType::FisheyeEquisolid => 2.0 * f * (phi_rad / 2.0).sin(),
            LensType::FisheyeStereographic => 2.0 * f * (phi_rad / 2.0).tan(),
            LensType::FisheyeOrthographic => f * phi_rad.sin(),
            LensType::FisheyeThoby => THOBY_K1 * f * (THOBY_K2 * phi_rad).sin(),
            LensType::Panoramic | LensType::Equirectangular => f64::NAN,
        }
    }

    /// The distorted radius over the undistorted one, at the undistorted radius `r`.
    fn distortion_factor(&self, r: f64) -> f64 {
        let r2 = r * r;
        match self.distortion {
            DistortionModel::Poly3 { k1 } => 1.0 - k1 + k1 * r2,
            DistortionModel::Poly5 { k1, k2 } => 1.0 + k1 * r2 + k2 * r2 * r2,
            DistortionModel::PtLens { a, b, c } => a * r2 * r + b * r2 + c * r + 1.0 - a - b - c,
            DistortionModel::None | DistortionModel::Acm => 1.0,
        }
    }
}

/// Thoby's constants as lensfun keeps them (single-precision literals).
const THOBY_K1: f64 = 1.47f32 as f64;
const THOBY_K2: f64 = 0.713f32 as f64;

impl LensModel for LensfunModel {
    fn project(&self, ray: Ray) -> Option<Point2<f64>> {
        if ray.phi_rad.is_nan() || ray.phi_rad > self.max_phi_rad {
            return None;
        }
        let r = self.radius(ray.phi_rad);
        let d = ray.direction();
        let (ux, uy) = crate::models::unit_in_plane(d.x, d.y);
        let scale = r * self.distortion_factor(r) * self.scales.px_per_unit;
        Some(Point2::new(
            self.scales.centre.x + scale * ux,
            self.scales.centre.y + scale * uy,
        ))
    }

    fn max_phi_rad(&self) -> f64 {
        self.max_phi_rad
    }
}
