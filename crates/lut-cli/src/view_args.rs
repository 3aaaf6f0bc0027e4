//! The view flags (`--fov`, `--radius`, `--size`, `--mask`, `--yaw/--pitch/--roll`) checked
//! into a view, with errors that name the flag.

use anyhow::{Result, anyhow};
use lut_core::{Mask, Orientation, Perspective};

use crate::cli::{MaskArg, ViewArgs};
use crate::files::parse_size;

impl ViewArgs {
    /// The perspective view these flags describe.
    pub fn perspective(&self) -> Result<Perspective> {
        let size = self
            .size
            .as_deref()
            .map(|s| parse_size(s, "--size"))
            .transpose()?;
        let view = match size {
            Some((w, h)) => Perspective::with_canvas(self.radius, self.fov, w, h),
            None => Perspective::new(self.radius, self.fov),
        };
        let flag = if !(self.fov > 0.0 && self.fov < 180.0) {
            format!("--fov {}", self.fov)
        } else if size.is_some() && self.radius > 0.0 && self.radius.is_finite() {
            format!("--size {}", self.size.as_deref().unwrap_or_default())
        } else {
            format!("--radius {}", self.radius)
        };
        view.map_err(|e| anyhow!("{flag}: {e}"))?
            .with_mask(match self.mask {
                MaskArg::Circle => Mask::Circle,
                MaskArg::None => Mask::Full,
            })
            .with_orientation(Orientation {
                yaw_deg: self.yaw,
                pitch_deg: self.pitch,
                roll_deg: self.roll,
            })
            .map_err(|e| anyhow!("--yaw/--pitch/--roll: {e}"))
    }
}
