//! Any view described by its kind and numbers ([`ViewSettings`]), as a front end's controls
//! set it, and the view it builds ([`AnyView`]).

use super::{Cylindrical, Equirectangular, Fisheye, Mask, Orientation, Perspective, View};
use crate::error::{Error, Parameter, Result};
use crate::models::IdealProjection;
use crate::ray::Ray;
use crate::shader::ViewUniforms;
use nalgebra::Point2;

/// The geometry of a view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewKind {
    /// [`Perspective`]: straight lines stay straight, FOV below 180 degrees.
    #[default]
    Perspective,
    /// [`Cylindrical`]: longitude across, tan(latitude) down; up to 360 degrees across.
    Cylindrical,
    /// [`Equirectangular`]: longitude across, latitude down; up to 360 x 180 degrees.
    Equirectangular,
    /// [`Fisheye`] of a projection.
    Fisheye(IdealProjection),
}

impl ViewKind {
    /// Every kind.
    pub const ALL: [ViewKind; 7] = [
        ViewKind::Perspective,
        ViewKind::Cylindrical,
        ViewKind::Equirectangular,
        ViewKind::Fisheye(IdealProjection::Equidistant),
        ViewKind::Fisheye(IdealProjection::Equisolid),
        ViewKind::Fisheye(IdealProjection::Stereographic),
        ViewKind::Fisheye(IdealProjection::Orthographic),
    ];

    /// Whether the kind is a panorama: set by its fields of view and canvas, with no radius W
    /// and no mask.
    pub fn is_panorama(self) -> bool {
        matches!(self, ViewKind::Cylindrical | ViewKind::Equirectangular)
    }
}

/// Any view, as numbers: what [`build`](Self::build) needs to make it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewSettings {
    /// The geometry.
    pub kind: ViewKind,
    /// Field of view, degrees (a panorama's horizontal one).
    pub fov_deg: f64,
    /// A panorama's vertical field of view, degrees; without it, the canvas' height gives it
    /// (square pixels at the horizon). Only for the panoramas.
    pub vfov_deg: Option<f64>,
    /// Radius W, pixels: where `phi = FOV / 2` lands, and `2W` the canvas' side (a panorama's
    /// width) when no size is given.
    pub radius_px: f64,
    /// Canvas width and height, pixels; `None` for the kind's own (see `radius_px`).
    pub size: Option<(u32, u32)>,
    /// Which pixels the view fills; [`Mask::Circle`] only for perspective and fisheye views.
    pub mask: Mask,
    /// Where the view looks.
    pub orientation: Orientation,
}

impl ViewSettings {
    /// A view of `kind` with field of view `fov_deg` and radius W `radius_px`, on its own
    /// canvas, unmasked, looking along the lens' axis.
    pub fn new(kind: ViewKind, fov_deg: f64, radius_px: f64) -> Self {
        ViewSettings {
            kind,
            fov_deg,
            vfov_deg: None,
            radius_px,
            size: None,
            mask: Mask::Full,
            orientation: Orientation::default(),
        }
    }

    /// The view, or the parameter that makes none (with its value and what it must be).
    pub fn build(&self) -> Result<AnyView> {
        let s = self;
        let panorama = s.kind.is_panorama();
        if s.vfov_deg.is_some() && !panorama {
            return Err(Error::parameter(
                Parameter::VerticalFieldOfView,
                "a vertical field of view applies to the cylindrical and equirectangular views"
                    .into(),
            ));
        }
        if panorama && s.mask != Mask::Full {
            return Err(Error::parameter(
                Parameter::Mask,
                "a circle mask applies to the perspective and fisheye views".into(),
            ));
        }
        let (fov, radius) = (s.fov_deg, s.radius_px);
        let view = match s.kind {
            ViewKind::Perspective => AnyView::Perspective(
                match s.size {
                    Some((w, h)) => Perspective::with_canvas(radius, fov, w, h),
                    None => Perspective::new(radius, fov),
                }?
                .with_mask(s.mask)
                .with_orientation(s.orientation)?,
            ),
            ViewKind::Fisheye(projection) => AnyView::Fisheye(
                match s.size {
                    Some((w, h)) => Fisheye::with_canvas(projection, radius, fov, w, h),
                    None => Fisheye::new(projection, radius, fov),
                }?
                .with_mask(s.mask)
                .with_orientation(s.orientation)?,
            ),
            ViewKind::Cylindrical | ViewKind::Equirectangular => {
                // With a size and no vertical FOV, the vertical FOV is what fits the height
                // with square pixels; with a vertical FOV and no size, the width is 2W and the
                // height follows.
                macro_rules! panorama {
                    ($view:ident) => {
                        match (s.size, s.vfov_deg) {
                            (Some((w, h)), None) => $view::filling(fov, w, h),
                            (Some((w, h)), Some(vfov)) => $view::with_canvas(fov, vfov, w, h),
                            (None, Some(vfov)) => $view::new(fov, vfov, panorama_width(radius)?),
                            (None, None) => Err(Error::parameter(
                                Parameter::VerticalFieldOfView,
                                "a panorama needs its vertical field of view or its canvas size"
                                    .into(),
                            )),
                        }?
                        .with_orientation(s.orientation)?
                    };
                }
                if s.kind == ViewKind::Cylindrical {
                    AnyView::Cylindrical(panorama!(Cylindrical))
                } else {
                    AnyView::Equirectangular(panorama!(Equirectangular))
                }
            }
        };
        Ok(view)
    }
}

/// A panorama's width when no size is given: 2W.
fn panorama_width(radius_px: f64) -> Result<u32> {
    let width = (2.0 * radius_px).round();
    if !(width >= 1.0 && width <= f64::from(u32::MAX)) {
        return Err(Error::parameter(
            Parameter::Radius,
            format!("radius W = {radius_px} px gives a panorama {width} px wide"),
        ));
    }
    Ok(width as u32)
}

/// One of the crate's views, picked at run time ([`ViewSettings::build`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnyView {
    /// [`ViewKind::Perspective`].
    Perspective(Perspective),
    /// [`ViewKind::Cylindrical`].
    Cylindrical(Cylindrical),
    /// [`ViewKind::Equirectangular`].
    Equirectangular(Equirectangular),
    /// [`ViewKind::Fisheye`].
    Fisheye(Fisheye),
}

impl AnyView {
    /// The view, as a trait object.
    pub fn as_view(&self) -> &dyn View {
        match self {
            AnyView::Perspective(v) => v,
            AnyView::Cylindrical(v) => v,
            AnyView::Equirectangular(v) => v,
            AnyView::Fisheye(v) => v,
        }
    }

    /// Its kind.
    pub fn kind(&self) -> ViewKind {
        match self {
            AnyView::Perspective(_) => ViewKind::Perspective,
            AnyView::Cylindrical(_) => ViewKind::Cylindrical,
            AnyView::Equirectangular(_) => ViewKind::Equirectangular,
            AnyView::Fisheye(v) => ViewKind::Fisheye(v.projection()),
        }
    }

    /// The radius W of the disc that holds `phi <= FOV / 2`; `None` for the panoramas.
    pub fn radius_px(&self) -> Option<f64> {
        match self {
            AnyView::Perspective(v) => Some(v.radius_px()),
            AnyView::Fisheye(v) => Some(v.radius_px()),
            AnyView::Cylindrical(_) | AnyView::Equirectangular(_) => None,
        }
    }

    /// The same view with `mask` (a panorama has none and stays as it is).
    pub fn with_mask(self, mask: Mask) -> Self {
        match self {
            AnyView::Perspective(v) => AnyView::Perspective(v.with_mask(mask)),
            AnyView::Fisheye(v) => AnyView::Fisheye(v.with_mask(mask)),
            other => other,
        }
    }
}

impl View for AnyView {
    fn size(&self) -> (u32, u32) {
        self.as_view().size()
    }
    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        self.as_view().ray(pixel)
    }
    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        self.as_view().pixel(ray)
    }
    fn shader_view(&self) -> Option<ViewUniforms> {
        self.as_view().shader_view()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn which(s: &ViewSettings) -> Parameter {
        match s.build().unwrap_err() {
            Error::Parameter { parameter, .. } => parameter,
            e => panic!("not a parameter error: {e}"),
        }
    }

    #[test]
    fn every_kind_builds_the_view_its_settings_describe() {
        for kind in ViewKind::ALL {
            let mut s = ViewSettings::new(kind, 120.0, 200.0);
            s.orientation.yaw_deg = 10.0;
            if kind.is_panorama() {
                s.vfov_deg = Some(60.0);
            } else {
                s.mask = Mask::Circle;
            }
            let view = s.build().unwrap_or_else(|e| panic!("{kind:?}: {e}"));
            assert_eq!(view.kind(), kind);
            assert_eq!(view.size().0, 400, "{kind:?}: 2W wide");
            assert_eq!(view.radius_px(), (!kind.is_panorama()).then_some(200.0));
            let expected: Box<dyn View> = match kind {
                ViewKind::Perspective => Box::new(
                    Perspective::new(200.0, 120.0)
                        .unwrap()
                        .with_mask(Mask::Circle)
                        .with_orientation(s.orientation)
                        .unwrap(),
                ),
                ViewKind::Fisheye(p) => Box::new(
                    Fisheye::new(p, 200.0, 120.0)
                        .unwrap()
                        .with_mask(Mask::Circle)
                        .with_orientation(s.orientation)
                        .unwrap(),
                ),
                ViewKind::Cylindrical => Box::new(
                    Cylindrical::new(120.0, 60.0, 400)
                        .unwrap()
                        .with_orientation(s.orientation)
                        .unwrap(),
                ),
                ViewKind::Equirectangular => Box::new(
                    Equirectangular::new(120.0, 60.0, 400)
                        .unwrap()
                        .with_orientation(s.orientation)
                        .unwrap(),
                ),
            };
            assert_eq!(view.size(), expected.size());
            for p in [Point2::new(150.0, 120.5), Point2::new(210.0, 20.0)] {
                assert_eq!(view.ray(p), expected.ray(p), "{kind:?} at {p}");
            }
        }
        // A panorama with a size and no vertical FOV fills the canvas.
        let mut s = ViewSettings::new(ViewKind::Equirectangular, 360.0, 1.0);
        s.size = Some((720, 360));
        let AnyView::Equirectangular(v) = s.build().unwrap() else {
            panic!("not equirectangular")
        };
        assert!((v.vfov_deg() - 180.0).abs() < 1e-12);
    }

    #[test]
    fn settings_that_make_no_view_name_their_parameter() {
        let base = ViewSettings::new(ViewKind::Perspective, 90.0, 100.0);
        let vfov = ViewSettings {
            vfov_deg: Some(30.0),
            ..base
        };
        assert_eq!(which(&vfov), Parameter::VerticalFieldOfView);
        let masked_panorama = ViewSettings {
            kind: ViewKind::Cylindrical,
            mask: Mask::Circle,
            vfov_deg: Some(30.0),
            ..base
        };
        assert_eq!(which(&masked_panorama), Parameter::Mask);
        let no_extent = ViewSettings {
            kind: ViewKind::Cylindrical,
            ..base
        };
        assert_eq!(which(&no_extent), Parameter::VerticalFieldOfView);
        let wide = ViewSettings {
            kind: ViewKind::Equirectangular,
            vfov_deg: Some(30.0),
            radius_px: 1e10,
            ..base
        };
        assert_eq!(which(&wide), Parameter::Radius);
        let orthographic = ViewSettings {
            kind: ViewKind::Fisheye(IdealProjection::Orthographic),
            fov_deg: 190.0,
            ..base
        };
        assert_eq!(which(&orthographic), Parameter::FieldOfView);
        let e = orthographic.build().unwrap_err().to_string();
        assert_eq!(e, "field of view 190 deg is outside (0, 180]");
    }
}
