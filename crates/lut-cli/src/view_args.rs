//! The view flags of `lut undistort` and `lut export` (`--view`, `--fov`, `--radius`,
//! `--size`, `--mask`, `--yaw/--pitch/--roll` and the panoramas' and fisheye's own), checked
//! into a `lut_core::View` with errors that name the flag.

use anyhow::{Result, anyhow, bail};
use lut_core::{
    Cylindrical, Equirectangular, Fisheye, FisheyeProjection, Mask, Orientation, Parameter,
    Perspective, View,
};

use crate::cli::{FisheyeArg, MaskArg, ViewArgs, ViewKind};
use crate::files::parse_size;

/// The view the flags describe.
pub fn build_view(args: &ViewArgs) -> Result<Box<dyn View>> {
    let v = args;
    let size = args
        .size
        .as_deref()
        .map(|s| parse_size(s, "--size"))
        .transpose()?;
    let orientation = Orientation {
        yaw_deg: args.yaw,
        pitch_deg: args.pitch,
        roll_deg: args.roll,
    };
    let mask = match args.mask {
        MaskArg::Circle => Mask::Circle,
        MaskArg::None => Mask::Full,
    };
    let panorama = matches!(v.view, ViewKind::Cylindrical | ViewKind::Equirectangular);
    if v.vfov.is_some() && !panorama {
        bail!("--vfov applies to --view cylindrical and equirectangular");
    }
    if v.fisheye.is_some() && v.view != ViewKind::Fisheye {
        bail!("--fisheye applies to --view fisheye");
    }
    if panorama && args.mask == MaskArg::Circle {
        bail!("--mask circle applies to --view perspective and fisheye");
    }
    let flag = |e| flagged(e, args);
    Ok(match v.view {
        ViewKind::Perspective => Box::new(
            perspective(args, size)?
                .with_mask(mask)
                .with_orientation(orientation)
                .map_err(flag)?,
        ),
        ViewKind::Fisheye => {
            let projection = match v.fisheye.unwrap_or(FisheyeArg::Equidistant) {
                FisheyeArg::Equidistant => FisheyeProjection::Equidistant,
                FisheyeArg::Equisolid => FisheyeProjection::Equisolid,
            };
            let view = match size {
                Some((w, h)) => Fisheye::with_canvas(projection, args.radius, args.fov, w, h),
                None => Fisheye::new(projection, args.radius, args.fov),
            };
            Box::new(
                view.map_err(flag)?
                    .with_mask(mask)
                    .with_orientation(orientation)
                    .map_err(flag)?,
            )
        }
        ViewKind::Cylindrical | ViewKind::Equirectangular => {
            let cylindrical = v.view == ViewKind::Cylindrical;
            let hfov = args.fov;
            let name = if cylindrical {
                "cylindrical"
            } else {
                "equirectangular"
            };
            // With --size and no --vfov, the vertical FOV is what fits the height with square
            // pixels; with --vfov and no --size, the width is 2W and the height follows.
            macro_rules! panorama {
                ($view:ident) => {
                    match (size, v.vfov) {
                        (Some((w, h)), None) => $view::filling(hfov, w, h),
                        (Some((w, h)), Some(vfov)) => $view::with_canvas(hfov, vfov, w, h),
                        (None, Some(vfov)) => $view::new(hfov, vfov, panorama_width(args)?),
                        (None, None) => {
                            bail!("--view {name}: give --vfov or --size for the vertical extent")
                        }
                    }
                    .map_err(flag)?
                    .with_orientation(orientation)
                    .map_err(flag)?
                };
            }
            if cylindrical {
                Box::new(panorama!(Cylindrical))
            } else {
                Box::new(panorama!(Equirectangular))
            }
        }
    })
}

/// A panorama's width without --size: 2W.
fn panorama_width(args: &ViewArgs) -> Result<u32> {
    let width = (2.0 * args.radius).round();
    if !(width >= 1.0 && width <= f64::from(u32::MAX)) {
        bail!(
            "--radius {}: the panorama would be {width} px wide",
            args.radius
        );
    }
    Ok(width as u32)
}

/// A view's error, prefixed with the flag (and its value) of the parameter it names.
fn flagged(e: lut_core::Error, args: &ViewArgs) -> anyhow::Error {
    let size = || format!("--size {}", args.size.as_deref().unwrap_or_default());
    let flag = match &e {
        lut_core::Error::Parameter { parameter, .. } => match parameter {
            Parameter::FieldOfView => format!("--fov {}", args.fov),
            // A panorama's vertical extent comes from --vfov, or else from --size.
            Parameter::VerticalFieldOfView => match args.vfov {
                Some(d) => format!("--vfov {d}"),
                None => size(),
            },
            Parameter::Radius => format!("--radius {}", args.radius),
            Parameter::Canvas => size(),
            Parameter::Orientation => "--yaw/--pitch/--roll".into(),
            _ => return e.into(),
        },
        _ => return e.into(),
    };
    anyhow!("{flag}: {e}")
}

/// The perspective view of `--fov`, `--radius` and `--size`.
fn perspective(args: &ViewArgs, size: Option<(u32, u32)>) -> Result<Perspective> {
    match size {
        Some((w, h)) => Perspective::with_canvas(args.radius, args.fov, w, h),
        None => Perspective::new(args.radius, args.fov),
    }
    .map_err(|e| flagged(e, args))
}
