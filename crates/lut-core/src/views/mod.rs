//! Output geometries: which ray each pixel of the corrected picture shows.
//!
//! - [`View`], the trait every geometry implements ([`Map::new`](crate::Map::new) takes any);
//! - the canvas, [`Mask`] and [`Orientation`] every view has (one `Frame` each);
//! - one file per geometry: the perspective view of METHOD.md section 2 ([`Perspective`]), the
//!   panoramas ([`Cylindrical`], [`Equirectangular`]) and the ideal fisheye ([`Fisheye`]);
//! - [`ViewSettings`], any of them described by its kind and numbers, which the command line's
//!   flags and the web page's controls fill in, and [`AnyView`], the view it builds.

mod fisheye;
mod panorama;
mod perspective;
mod settings;

pub use fisheye::Fisheye;
pub use panorama::{Cylindrical, Equirectangular};
pub use perspective::Perspective;
pub use settings::{AnyView, ViewKind, ViewSettings};

use crate::error::{Error, Parameter, Result};
use crate::ray::Ray;
use crate::shader::{ShaderViewKind, ViewUniforms};
use nalgebra::{Point2, Rotation3, Vector3};

/// The largest canvas a view may have, pixels (2^28, about 268 million: its map alone takes
/// 2 GiB).
pub const MAX_CANVAS_PIXELS: u64 = 1 << 28;

/// An output geometry: which ray each output pixel shows, and where a ray appears.
///
/// [`Map::new`](crate::Map::new) takes any view; it calls [`View::ray`] once per output pixel.
pub trait View: Sync {
    /// Canvas width and height, pixels.
    fn size(&self) -> (u32, u32);
    /// The ray that the output pixel at column `c`, row `r` (any real position) shows; `None`
    /// where the view shows nothing there (masked, or beyond what the geometry can show).
    fn ray(&self, pixel: Point2<f64>) -> Option<Ray>;
    /// Where a ray appears in the view (possibly off the canvas); `None` for a ray the
    /// geometry cannot show.
    fn pixel(&self, ray: Ray) -> Option<Point2<f64>>;
    /// The view as a shader draws it ([`TABLE_WGSL`](crate::shader::TABLE_WGSL)); `None` for a view
    /// the shaders do not know (the default).
    fn shader_view(&self) -> Option<ViewUniforms> {
        None
    }
}

/// A boxed view is a view (a front end that picks the view at run time keeps a
/// `Box<dyn View>`).
impl<V: View + ?Sized> View for Box<V> {
    fn size(&self) -> (u32, u32) {
        (**self).size()
    }
    fn ray(&self, pixel: Point2<f64>) -> Option<Ray> {
        (**self).ray(pixel)
    }
    fn pixel(&self, ray: Ray) -> Option<Point2<f64>> {
        (**self).pixel(ray)
    }
    fn shader_view(&self) -> Option<ViewUniforms> {
        (**self).shader_view()
    }
}

/// Which output pixels the view fills.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Mask {
    /// Every pixel of the canvas.
    #[default]
    Full,
    /// Only the disc of radius W about the optical centre, as the report's program did.
    Circle,
}

/// The virtual camera's orientation relative to the lens, degrees. Applied as yaw, then
/// pitch, then roll (`R = R_yaw * R_pitch * R_roll` acting on the view's directions).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Orientation {
    /// Turn to the right (positive) or left, about the lens' vertical axis.
    pub yaw_deg: f64,
    /// Tilt up (positive) or down, about the horizontal axis.
    pub pitch_deg: f64,
    /// Turn about the viewing direction; positive turns the virtual camera clockwise as seen
    /// from behind it, so the picture's content turns counter-clockwise.
    pub roll_deg: f64,
}

impl Orientation {
    /// The rotation that turns the view's own directions (x right, y down, z ahead) into
    /// the lens' directions.
    pub fn rotation(&self) -> Rotation3<f64> {
        let yaw = Rotation3::from_axis_angle(&Vector3::y_axis(), self.yaw_deg.to_radians());
        // y points down, so a positive rotation about +x turns +z towards -y: up.
        let pitch = Rotation3::from_axis_angle(&Vector3::x_axis(), self.pitch_deg.to_radians());
        let roll = Rotation3::from_axis_angle(&Vector3::z_axis(), self.roll_deg.to_radians());
        yaw * pitch * roll
    }
}

/// The largest turn an orientation angle may be, degrees, either way: one whole turn (larger
/// values are typing slips, and lose the angle's precision).
const MAX_TURN_DEG: f64 = 360.0;

/// What every view has: its canvas, its mask and its orientation (with the rotation it gives).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    width: u32,
    height: u32,
    mask: Mask,
    orientation: Orientation,
    rotation: Rotation3<f64>,
}

impl Frame {
    /// A `width x height` canvas (not empty, at most [`MAX_CANVAS_PIXELS`]), unmasked, looking
    /// along the lens' axis.
    pub(crate) fn new(width: u32, height: u32) -> Result<Self> {
        check_canvas(width, height)?;
        Ok(Frame {
            width,
            height,
            mask: Mask::Full,
            orientation: Orientation::default(),
            rotation: Rotation3::identity(),
        })
    }

    /// The square `2W x 2W` canvas of a view of radius `radius_px` (rounded to whole pixels).
    pub(crate) fn square(radius_px: f64) -> Result<Self> {
        check_radius(radius_px)?;
        let side = (2.0 * radius_px).round();
        if side < 1.0 {
            return Err(Error::parameter(
                Parameter::Radius,
                format!("radius W = {radius_px} px gives an empty canvas"),
            ));
        }
        if side * side > MAX_CANVAS_PIXELS as f64 {
            return Err(Error::parameter(
                Parameter::Radius,
                format!(
                    "radius W = {radius_px} px gives a {side}x{side} canvas, more than the \
                     {MAX_CANVAS_PIXELS} pixels a view may have"
                ),
            ));
        }
        Frame::new(side as u32, side as u32)
    }

    pub(crate) fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The optical centre `((w - 1) / 2, (h - 1) / 2)`.
    pub(crate) fn centre(&self) -> Point2<f64> {
        Point2::new(
            (f64::from(self.width) - 1.0) / 2.0,
            (f64::from(self.height) - 1.0) / 2.0,
        )
    }

    pub(crate) fn mask(&self) -> Mask {
        self.mask
    }

    pub(crate) fn orientation(&self) -> Orientation {
        self.orientation
    }

    pub(crate) fn resized(self, width: u32, height: u32) -> Result<Self> {
        check_canvas(width, height)?;
        Ok(Frame {
            width,
            height,
            ..self
        })
    }

    pub(crate) fn masked(self, mask: Mask) -> Self {
        Frame { mask, ..self }
    }

    /// The frame turned; each angle must be within a whole turn.
    pub(crate) fn turned(self, orientation: Orientation) -> Result<Self> {
        let o = &orientation;
        if ![o.yaw_deg, o.pitch_deg, o.roll_deg]
            .iter()
            .all(|a| a.abs() <= MAX_TURN_DEG)
        {
            return Err(Error::parameter(
                Parameter::Orientation,
                format!(
                    "orientation yaw {:?} / pitch {:?} / roll {:?} deg: each angle must be \
                     within -{MAX_TURN_DEG}..{MAX_TURN_DEG}",
                    o.yaw_deg, o.pitch_deg, o.roll_deg
                ),
            ));
        }
        Ok(Frame {
            orientation,
            rotation: orientation.rotation(),
            ..self
        })
    }

    /// A direction in the view's own frame (x right, y down, z ahead) as a ray of the lens.
    pub(crate) fn lens_ray(&self, direction: &Vector3<f64>) -> Option<Ray> {
        Ray::from_direction(&(self.rotation * direction))
    }

    /// A ray of the lens as a direction in the view's own frame.
    pub(crate) fn view_direction(&self, ray: Ray) -> Vector3<f64> {
        self.rotation.inverse() * ray.direction()
    }

    /// The view's uniforms for the shader, with `scale` as `View.scale` there and `radius_px`
    /// its W (0 for the panoramas).
    pub(crate) fn uniforms(
        &self,
        kind: ShaderViewKind,
        scale: [f64; 2],
        radius_px: f64,
    ) -> ViewUniforms {
        ViewUniforms::new(
            kind,
            scale,
            self.size(),
            radius_px,
            self.mask == Mask::Circle,
            &self.rotation,
        )
    }
}

/// Checks that a canvas is not empty and at most [`MAX_CANVAS_PIXELS`].
pub(crate) fn check_canvas(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::parameter(
            Parameter::Canvas,
            format!("canvas {width}x{height} is empty"),
        ));
    }
    if u64::from(width) * u64::from(height) > MAX_CANVAS_PIXELS {
        return Err(Error::parameter(
            Parameter::Canvas,
            format!(
                "canvas {width}x{height} has more than the {MAX_CANVAS_PIXELS} pixels a view may have"
            ),
        ));
    }
    Ok(())
}

/// Checks that a radius W is positive and finite.
pub(crate) fn check_radius(radius_px: f64) -> Result<()> {
    if !(radius_px > 0.0 && radius_px.is_finite()) {
        return Err(Error::parameter(
            Parameter::Radius,
            format!("radius W = {radius_px} px must be positive"),
        ));
    }
    Ok(())
}

/// The builder methods and accessors every view has through its [`Frame`] (the field path in
/// braces): `with_size`, `with_orientation`, `size`, `centre`, `orientation`, and for a
/// `masked` view also `with_mask` and `mask`.
macro_rules! framed_view {
    ($view:ident { $($frame:tt)+ }) => {
        impl $view {
            /// The same view on a `width x height` canvas (not empty, at most
            /// [`MAX_CANVAS_PIXELS`](crate::MAX_CANVAS_PIXELS)).
            pub fn with_size(mut self, width: u32, height: u32) -> $crate::Result<Self> {
                self.$($frame)+ = self.$($frame)+.resized(width, height)?;
                Ok(self)
            }

            /// The same view, turned (yaw, then pitch, then roll: see
            /// [`Orientation`](crate::Orientation)); each angle within a whole turn.
            pub fn with_orientation(
                mut self,
                orientation: $crate::Orientation,
            ) -> $crate::Result<Self> {
                self.$($frame)+ = self.$($frame)+.turned(orientation)?;
                Ok(self)
            }

            /// Canvas width and height, pixels.
            pub fn size(&self) -> (u32, u32) {
                self.$($frame)+.size()
            }

            /// The optical centre `((w - 1) / 2, (h - 1) / 2)`.
            pub fn centre(&self) -> nalgebra::Point2<f64> {
                self.$($frame)+.centre()
            }

            /// The orientation.
            pub fn orientation(&self) -> $crate::Orientation {
                self.$($frame)+.orientation()
            }
        }
    };
    (masked $view:ident { $($frame:tt)+ }) => {
        framed_view!($view { $($frame)+ });

        impl $view {
            /// The same view with a mask ([`Mask::Circle`](crate::Mask::Circle) keeps the disc
            /// of radius W).
            pub fn with_mask(mut self, mask: $crate::Mask) -> Self {
                self.$($frame)+ = self.$($frame)+.masked(mask);
                self
            }

            /// The mask.
            pub fn mask(&self) -> $crate::Mask {
                self.$($frame)+.mask()
            }
        }
    };
}
pub(crate) use framed_view;
