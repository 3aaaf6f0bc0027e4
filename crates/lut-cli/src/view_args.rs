//! The view flags of `lut undistort` and `lut export` (`--view`, `--fov`, `--radius`,
//! `--size`, `--mask`, `--yaw/--pitch/--roll` and the panoramas' and fisheye's own), checked
//! into a `lut_core::View` with errors that name the flag.

use anyhow::{Result, anyhow, bail};
use lut_core::{
    Cylindrical, Equirectangular, Fisheye, FisheyeProjection, Mask, Orientation, Perspective, View,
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
    let turn = |e: lut_core::Error| anyhow!("--yaw/--pitch/--roll: {e}");
    Ok(match v.view {
        ViewKind::Perspective => Box::new(
            perspective(args, size)?
                .with_mask(mask)
                .with_orientation(orientation)
                .map_err(turn)?,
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
            let flag = if !(args.fov > 0.0 && args.fov <= 360.0) {
                format!("--fov {}", args.fov)
            } else {
                format!("--radius {}", args.radius)
            };
            Box::new(
                view.map_err(|e| anyhow!("{flag}: {e}"))?
                    .with_mask(mask)
                    .with_orientation(orientation)
                    .map_err(turn)?,
            )
        }
        ViewKind::Cylindrical | ViewKind::Equirectangular => {
            let cylindrical = v.view == ViewKind::Cylindrical;
            let hfov = args.fov;
            if !(hfov > 0.0 && hfov <= 360.0) {
                bail!("--fov {hfov}: a panorama's horizontal field of view is in (0, 360]");
            }
            let name = if cylindrical {
                "cylindrical"
            } else {
                "equirectangular"
            };
            let vflag = |e: lut_core::Error| {
                anyhow!(
                    "{}: {e}",
                    match v.vfov {
                        Some(d) => format!("--vfov {d}"),
                        None => format!("--size {}", args.size.as_deref().unwrap_or_default()),
                    }
                )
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
                    .map_err(vflag)?
                    .with_orientation(orientation)
                    .map_err(turn)?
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

/// The perspective view of `--fov`, `--radius` and `--size`.
fn perspective(args: &ViewArgs, size: Option<(u32, u32)>) -> Result<Perspective> {
    let view = match size {
        Some((w, h)) => Perspective::with_canvas(args.radius, args.fov, w, h),
        None => Perspective::new(args.radius, args.fov),
    };
    let flag = if !(args.fov > 0.0 && args.fov < 180.0) {
        format!("--fov {}", args.fov)
    } else if size.is_some() && args.radius > 0.0 && args.radius.is_finite() {
        format!("--size {}", args.size.as_deref().unwrap_or_default())
    } else {
        format!("--radius {}", args.radius)
    };
    view.map_err(|e| anyhow!("{flag}: {e}"))
}
