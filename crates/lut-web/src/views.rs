//! The views the page offers ([`ViewKind`]), the settings its controls set ([`ViewSettings`])
//! and the `lut-core` view they make ([`PageView`]), which both the GPU drawing and the CPU
//! download use.

use lut_core::{
    Cylindrical, Equirectangular, Fisheye, FisheyeProjection, Interpolation, Mask, Orientation,
    Perspective, View,
};

/// The geometry of the corrected view, as the view menu offers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewKind {
    /// A pinhole view (the report's): straight lines stay straight, FOV below 180 degrees.
    #[default]
    Perspective,
    /// Longitude across, tan(latitude) down: verticals stay vertical, up to 360 degrees across.
    Cylindrical,
    /// Longitude across, latitude down: up to 360 x 180 degrees.
    Equirectangular,
    /// An ideal equidistant fisheye, `rho = f phi`: up to 360 degrees.
    FisheyeEquidistant,
    /// An ideal equisolid fisheye, `rho = 2 f sin(phi / 2)`: up to 360 degrees.
    FisheyeEquisolid,
}

impl ViewKind {
    /// Every kind, in the menu's order.
    pub const ALL: [ViewKind; 5] = [
        ViewKind::Perspective,
        ViewKind::Cylindrical,
        ViewKind::Equirectangular,
        ViewKind::FisheyeEquidistant,
        ViewKind::FisheyeEquisolid,
    ];

    /// The name the view menu shows.
    pub fn label(self) -> &'static str {
        match self {
            ViewKind::Perspective => "perspective",
            ViewKind::Cylindrical => "cylindrical panorama",
            ViewKind::Equirectangular => "equirectangular panorama",
            ViewKind::FisheyeEquidistant => "fisheye, equidistant",
            ViewKind::FisheyeEquisolid => "fisheye, equisolid",
        }
    }

    /// The largest FOV the kind can show, degrees (horizontal for the panoramas).
    pub fn max_fov_deg(self) -> f64 {
        match self {
            ViewKind::Perspective => 179.0,
            _ => 360.0,
        }
    }

    /// Whether the view has a radius W (the panoramas are set by their FOV and canvas alone).
    pub fn has_radius(self) -> bool {
        !matches!(self, ViewKind::Cylindrical | ViewKind::Equirectangular)
    }
}

/// The settings of the view, as the controls set them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewSettings {
    /// Which view.
    pub kind: ViewKind,
    /// Field of view, degrees (the horizontal one for the panoramas).
    pub fov_deg: f64,
    /// Radius W, pixels (perspective and fisheye).
    pub radius_px: f64,
    /// Canvas width, pixels.
    pub width: u32,
    /// Canvas height, pixels.
    pub height: u32,
    /// Fill only the disc of radius W (perspective and fisheye).
    pub circle_mask: bool,
    /// Turn right, degrees.
    pub yaw_deg: f64,
    /// Tilt up, degrees.
    pub pitch_deg: f64,
    /// How the photo is sampled.
    pub interpolation: Interpolation,
}

impl Default for ViewSettings {
    /// The README's correction: perspective, FOV 130, W = 360, 960x560.
    fn default() -> Self {
        ViewSettings {
            kind: ViewKind::Perspective,
            fov_deg: 130.0,
            radius_px: 360.0,
            width: 960,
            height: 560,
            circle_mask: false,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            interpolation: Interpolation::Bilinear,
        }
    }
}

impl ViewSettings {
    /// The `lut-core` view, or why the settings make none.
    pub fn view(&self) -> Result<PageView, String> {
        let mask = if self.circle_mask && self.kind.has_radius() {
            Mask::Circle
        } else {
            Mask::Full
        };
        let orientation = Orientation {
            yaw_deg: self.yaw_deg,
            pitch_deg: self.pitch_deg,
            roll_deg: 0.0,
        };
        let (fov, w, h, radius) = (self.fov_deg, self.width, self.height, self.radius_px);
        let fisheye = |projection| {
            Fisheye::with_canvas(projection, radius, fov, w, h)
                .and_then(|v| v.with_mask(mask).with_orientation(orientation))
                .map(PageView::Fisheye)
        };
        match self.kind {
            ViewKind::Perspective => Perspective::with_canvas(radius, fov, w, h)
                .and_then(|v| v.with_mask(mask).with_orientation(orientation))
                .map(PageView::Perspective),
            ViewKind::Cylindrical => Cylindrical::filling(fov, w, h)
                .and_then(|v| v.with_orientation(orientation))
                .map(PageView::Cylindrical),
            ViewKind::Equirectangular => Equirectangular::filling(fov, w, h)
                .and_then(|v| v.with_orientation(orientation))
                .map(PageView::Equirectangular),
            ViewKind::FisheyeEquidistant => fisheye(FisheyeProjection::Equidistant),
            ViewKind::FisheyeEquisolid => fisheye(FisheyeProjection::Equisolid),
        }
        .map_err(|e| {
            // The control to change, as the page labels it.
            let control = match &e {
                lut_core::Error::Parameter { parameter, .. } => match parameter {
                    lut_core::Parameter::FieldOfView => "FOV",
                    // A panorama's vertical extent follows from its canvas on the page.
                    lut_core::Parameter::VerticalFieldOfView | lut_core::Parameter::Canvas => {
                        "canvas"
                    }
                    lut_core::Parameter::Radius => "radius W",
                    lut_core::Parameter::Orientation => "yaw/pitch",
                    _ => return e.to_string(),
                },
                _ => return e.to_string(),
            };
            format!("{control}: {e}")
        })
    }
}

/// A view the page draws: one of `lut-core`'s, with what the shader needs to know of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PageView {
    /// [`ViewKind::Perspective`].
    Perspective(Perspective),
    /// [`ViewKind::Cylindrical`].
    Cylindrical(Cylindrical),
    /// [`ViewKind::Equirectangular`].
    Equirectangular(Equirectangular),
    /// Both fisheye kinds.
    Fisheye(Fisheye),
}

impl PageView {
    /// The view as `lut-core` uses it (for `Map::new` and the outlines).
    pub fn as_view(&self) -> &dyn View {
        match self {
            PageView::Perspective(v) => v,
            PageView::Cylindrical(v) => v,
            PageView::Equirectangular(v) => v,
            PageView::Fisheye(v) => v,
        }
    }

    /// The same view without its circle mask, so rays at exactly `rho = W` are not cut.
    pub fn unmasked(&self) -> PageView {
        match *self {
            PageView::Perspective(v) => PageView::Perspective(v.with_mask(Mask::Full)),
            PageView::Fisheye(v) => PageView::Fisheye(v.with_mask(Mask::Full)),
            other => other,
        }
    }

    /// About how many degrees one canvas pixel spans at the view's centre (dragging the view
    /// turns it by this much per pixel).
    pub fn deg_per_pixel(&self) -> f64 {
        let rad = match self {
            PageView::Perspective(v) => v.focal_px().recip().atan(),
            PageView::Fisheye(v) => v.focal_px().recip(),
            PageView::Cylindrical(v) => v.hfov_deg().to_radians() / f64::from(v.size().0),
            PageView::Equirectangular(v) => v.hfov_deg().to_radians() / f64::from(v.size().0),
        };
        rad.to_degrees()
    }

    /// The radius W of the disc that holds `phi <= FOV / 2`; `None` for the panoramas.
    pub fn radius_px(&self) -> Option<f64> {
        match self {
            PageView::Perspective(v) => Some(v.radius_px()),
            PageView::Fisheye(v) => Some(v.radius_px()),
            PageView::Cylindrical(_) | PageView::Equirectangular(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    #[test]
    fn every_kind_makes_its_view_and_dragging_turns_by_about_a_pixel() {
        for kind in ViewKind::ALL {
            let s = ViewSettings {
                kind,
                fov_deg: 120.0,
                ..ViewSettings::default()
            };
            let view = s.view().unwrap_or_else(|e| panic!("{kind:?}: {e}"));
            let v = view.as_view();
            assert_eq!(v.size(), (960, 560));
            let (cx, cy) = (479.5, 279.5);
            let a = v.ray(Point2::new(cx, cy)).unwrap();
            let b = v.ray(Point2::new(cx + 1.0, cy)).unwrap();
            let step = (a.direction().angle(&b.direction())).to_degrees();
            assert!(
                (step - view.deg_per_pixel()).abs() < 1e-3 * step,
                "{kind:?}: {step} vs {}",
                view.deg_per_pixel()
            );
        }
    }

    #[test]
    fn settings_outside_a_kind_say_why() {
        let s = ViewSettings {
            fov_deg: 200.0,
            ..ViewSettings::default()
        };
        let e = s.view().unwrap_err();
        assert!(e.starts_with("FOV: ") && e.contains("200"), "{e}");
        // 360 degrees across 960x560 would need 210 degrees vertically: the canvas to change.
        let s = ViewSettings {
            kind: ViewKind::Equirectangular,
            fov_deg: 360.0,
            ..ViewSettings::default()
        };
        let e = s.view().unwrap_err();
        assert!(
            e.starts_with("canvas: ") && e.contains("outside (0, 180]"),
            "{e}"
        );
        let s = ViewSettings {
            kind: ViewKind::FisheyeEquisolid,
            fov_deg: 360.0,
            ..ViewSettings::default()
        };
        assert!(s.view().is_ok());
    }
}
