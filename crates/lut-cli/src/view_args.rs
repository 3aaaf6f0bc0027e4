//! The view flags of `lut undistort` and `lut export` (`--view`, `--fov`, `--radius`,
//! `--size`, `--mask`, `--yaw/--pitch/--roll` and the panoramas' and fisheye's own): they fill
//! in a `lut_core::ViewSettings`, whose errors are then named by their flag.

use anyhow::{Result, anyhow, bail};
use lut_core::{AnyView, IdealProjection, Mask, Orientation, Parameter, ViewKind, ViewSettings};

use crate::cli::{FisheyeArg, MaskArg, ViewArgs, ViewKind as ViewArg};
use crate::files::parse_size;

/// The view the flags describe.
pub fn build_view(args: &ViewArgs) -> Result<AnyView> {
    if args.fisheye.is_some() && args.view != ViewArg::Fisheye {
        bail!("--fisheye applies to --view fisheye");
    }
    let kind = match args.view {
        ViewArg::Perspective => ViewKind::Perspective,
        ViewArg::Cylindrical => ViewKind::Cylindrical,
        ViewArg::Equirectangular => ViewKind::Equirectangular,
        ViewArg::Fisheye => ViewKind::Fisheye(match args.fisheye {
            None | Some(FisheyeArg::Equidistant) => IdealProjection::Equidistant,
            Some(FisheyeArg::Equisolid) => IdealProjection::Equisolid,
            Some(FisheyeArg::Stereographic) => IdealProjection::Stereographic,
            Some(FisheyeArg::Orthographic) => IdealProjection::Orthographic,
        }),
    };
    let settings = ViewSettings {
        kind,
        fov_deg: args.fov,
        vfov_deg: args.vfov,
        radius_px: args.radius,
        size: args
            .size
            .as_deref()
            .map(|s| parse_size(s, "--size"))
            .transpose()?,
        mask: match args.mask {
            MaskArg::Circle => Mask::Circle,
            MaskArg::None => Mask::Full,
        },
        orientation: Orientation {
            yaw_deg: args.yaw,
            pitch_deg: args.pitch,
            roll_deg: args.roll,
        },
    };
    settings.build().map_err(|e| flagged(e, args))
}

/// A view's error, prefixed with the flag (and its value) of the parameter it names.
fn flagged(e: lut_core::Error, args: &ViewArgs) -> anyhow::Error {
    let size = |s: &str| format!("--size {s}");
    let flag = match &e {
        lut_core::Error::Parameter { parameter, .. } => match parameter {
            Parameter::FieldOfView => format!("--fov {}", args.fov),
            // A panorama's vertical extent comes from --vfov, or else from --size.
            Parameter::VerticalFieldOfView => match (args.vfov, args.size.as_deref()) {
                (Some(d), _) => format!("--vfov {d}"),
                (None, Some(s)) => size(s),
                (None, None) => "--vfov or --size".into(),
            },
            Parameter::Radius => format!("--radius {}", args.radius),
            Parameter::Canvas => size(args.size.as_deref().unwrap_or_default()),
            Parameter::Orientation => "--yaw/--pitch/--roll".into(),
            Parameter::Mask => "--mask circle".into(),
            _ => return e.into(),
        },
        _ => return e.into(),
    };
    anyhow!("{flag}: {e}")
}
