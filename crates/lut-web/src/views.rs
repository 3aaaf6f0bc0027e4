//! What the page adds to `lut-core`'s views: the settings its controls start from, the names
//! and ranges its controls show, and the view its settings make (with errors naming the
//! control to change).

use crate::error::PageError;
use lut_core::{AnyView, IdealProjection, Mask, Parameter, View, ViewKind, ViewSettings};

/// The canvas the page corrects into unless set, pixels.
pub const CANVAS: (u32, u32) = (960, 560);

/// The README's correction: perspective, FOV 130, W = 360, on a 960x560 canvas.
pub fn default_settings() -> ViewSettings {
    ViewSettings {
        size: Some(CANVAS),
        ..ViewSettings::new(ViewKind::Perspective, 130.0, 360.0)
    }
}

/// The canvas of the settings (the page always sets one).
pub fn canvas(settings: &ViewSettings) -> (u32, u32) {
    settings.size.unwrap_or(CANVAS)
}

/// The name the view menu shows.
pub fn label(kind: ViewKind) -> &'static str {
    match kind {
        ViewKind::Perspective => "perspective",
        ViewKind::Cylindrical => "cylindrical panorama",
        ViewKind::Equirectangular => "equirectangular panorama",
        ViewKind::Fisheye(IdealProjection::Equidistant) => "fisheye, equidistant",
        ViewKind::Fisheye(IdealProjection::Equisolid) => "fisheye, equisolid",
        ViewKind::Fisheye(IdealProjection::Stereographic) => "fisheye, stereographic",
        ViewKind::Fisheye(_) => "fisheye, orthographic",
    }
}

/// The largest FOV the FOV slider offers for a kind, degrees (horizontal for the panoramas).
pub fn max_fov_deg(kind: ViewKind) -> f64 {
    match kind {
        ViewKind::Perspective => 179.0,
        ViewKind::Fisheye(IdealProjection::Orthographic) => 180.0,
        ViewKind::Fisheye(IdealProjection::Stereographic) => 359.0,
        _ => 360.0,
    }
}

/// The view the settings make, or why they make none, starting with the control to change.
/// The page's circle mask applies to the views that have a radius W; a panorama ignores it.
pub fn page_view(settings: &ViewSettings) -> Result<AnyView, PageError> {
    let settings = ViewSettings {
        mask: if settings.kind.is_panorama() {
            Mask::Full
        } else {
            settings.mask
        },
        ..*settings
    };
    settings.build().map_err(|source| {
        let control = match &source {
            lut_core::Error::Parameter { parameter, .. } => match parameter {
                Parameter::FieldOfView => "FOV",
                // A panorama's vertical extent follows from its canvas on the page.
                Parameter::VerticalFieldOfView | Parameter::Canvas => "canvas",
                Parameter::Radius => "radius W",
                Parameter::Orientation => "yaw/pitch",
                _ => return PageError::Core(source),
            },
            _ => return PageError::Core(source),
        };
        PageError::Control { control, source }
    })
}

/// About how many degrees one canvas pixel spans at the view's centre (dragging the view turns
/// it by this much per pixel).
pub fn deg_per_pixel(view: &dyn View) -> f64 {
    let (w, h) = view.size();
    let centre = nalgebra::Point2::new((f64::from(w) - 1.0) / 2.0, (f64::from(h) - 1.0) / 2.0);
    let beside = centre + nalgebra::Vector2::new(1.0, 0.0);
    match (view.ray(centre), view.ray(beside)) {
        (Some(a), Some(b)) => a.direction().angle(&b.direction()).to_degrees(),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_makes_its_view_and_has_a_name() {
        let mut names = std::collections::HashSet::new();
        for kind in ViewKind::ALL {
            let s = ViewSettings {
                kind,
                fov_deg: 120.0,
                mask: Mask::Circle,
                ..default_settings()
            };
            let view = page_view(&s).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
            assert_eq!(view.size(), CANVAS);
            assert!(deg_per_pixel(&view) > 0.0, "{kind:?}");
            assert!(names.insert(label(kind)), "{kind:?}");
            assert!(max_fov_deg(kind) >= 120.0);
        }
    }

    #[test]
    fn settings_outside_a_kind_say_why() {
        let s = ViewSettings {
            fov_deg: 200.0,
            ..default_settings()
        };
        let e = page_view(&s).unwrap_err().to_string();
        assert!(e.starts_with("FOV: ") && e.contains("200"), "{e}");
        // 360 degrees across 960x560 would need 210 degrees vertically: the canvas to change.
        let s = ViewSettings {
            kind: ViewKind::Equirectangular,
            fov_deg: 360.0,
            ..default_settings()
        };
        let e = page_view(&s).unwrap_err().to_string();
        assert!(
            e.starts_with("canvas: ") && e.contains("outside (0, 180]"),
            "{e}"
        );
        let s = ViewSettings {
            kind: ViewKind::Fisheye(IdealProjection::Equisolid),
            fov_deg: 360.0,
            ..default_settings()
        };
        assert!(page_view(&s).is_ok());
    }
}
