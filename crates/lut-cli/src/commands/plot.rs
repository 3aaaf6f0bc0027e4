//! `lut check --plot`: the accuracy report as a picture (plotters, bitmap backend).
//!
//! The picture is [`WIDTH`] x [`HEIGHT`] pixels, white:
//! - a title line across the top;
//! - on the left, the samples panel: the samples' image (the calibration photo given with
//!   `--image`, or a blank canvas of the samples' declared size or, without one, of their
//!   bounding box) scaled to fit a [`PANEL`] x [`PANEL`] box whose top-left corner is at
//!   ([`PAD`], [`TOP`]), centred in it; every sample a dot with its leave-one-out residual as an
//!   arrow from the sample to where the other samples put its ray, magnified by the arrow
//!   scale; every outlier circled (radius [`OUTLIER_RING_PX`], [`OUTLIER`] red) and labelled
//!   with its line and error; a legend below;
//! - on the right, the table's x(phi, theta) above its y(phi, theta) (the report's figures 9-1
//!   and 9-2) as colour maps (viridis) with contour lines and a colour bar; grey where the table
//!   gives no pixel.

use anyhow::{Context, Result, anyhow, bail};
use image::RgbImage;
use lut_core::{ImageSize, Ray, Samples, Table, check::CheckReport};
use nalgebra::{Point2, Vector2};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::{Path, PathBuf};
use std::sync::Once;

use crate::outputs::write_atomically;
use crate::photo;

/// The picture's width, pixels.
pub const WIDTH: u32 = 1600;
/// The picture's height, pixels.
pub const HEIGHT: u32 = 960;
/// Margin around the panels, pixels.
pub const PAD: u32 = 20;
/// Where the panels start below the title, pixels.
pub const TOP: u32 = 50;
/// The box the samples' image is fitted into, pixels.
pub const PANEL: u32 = 800;
/// Radius of the circle around an outlier, picture pixels.
pub const OUTLIER_RING_PX: i32 = 12;
/// The outliers' colour.
pub const OUTLIER: RGBColor = RGBColor(220, 20, 20);
/// The other samples' colour.
const SAMPLE: RGBColor = RGBColor(0, 80, 200);
/// Where the table gives no pixel.
const NO_PIXEL: RGBColor = RGBColor(200, 200, 200);
/// The length, picture pixels, that the default arrow scale gives the 90th percentile of the
/// leave-one-out errors of the samples that are not outliers.
const ARROW_TARGET_PX: f64 = 25.0;
/// The surfaces are sampled every this many degrees of theta and of phi.
const THETA_STEP_DEG: f64 = 1.0;
const PHI_STEP_DEG: f64 = 0.5;

/// The embedded font (DejaVu Sans, Bitstream Vera licence: `assets/fonts/LICENSE-DejaVu.txt`),
/// so that no system font is looked up at run time.
static FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is a fixed, known-good file; a failure here is a build defect.
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            unreachable!("the embedded DejaVu Sans font does not load");
        }
    });
}

/// What was checked before the long work: where to write, the photo, the arrow scale.
pub struct Setup {
    path: PathBuf,
    photo: Option<(PathBuf, RgbImage)>,
    arrow_scale: Option<f64>,
}

/// What was written.
pub struct Plotted {
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    pub arrow_scale: f64,
}

impl Setup {
    /// Reads the photo (if any) and checks the arrow scale.
    pub fn new(
        path: &Path,
        photo: Option<&Path>,
        max_pixels: u64,
        arrow_scale: Option<f64>,
    ) -> Result<Self> {
        if !path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            bail!(
                "--plot {}: the plot is a PNG picture; give it a name ending in .png",
                path.display()
            );
        }
        if let Some(k) = arrow_scale
            && !(k > 0.0 && k.is_finite())
        {
            bail!("--arrow-scale {k}: the magnification must be a positive number");
        }
        let photo = match photo {
            Some(p) => {
                let decoded = photo::read(p, max_pixels)
                    .with_context(|| format!("--image {}", p.display()))?;
                Some((p.to_path_buf(), decoded.to_rgb8()))
            }
            None => None,
        };
        Ok(Setup {
            path: path.to_path_buf(),
            photo,
            arrow_scale,
        })
    }

    /// Draws the report and writes it atomically as PNG.
    pub fn write(
        self,
        samples: &Samples,
        report: &CheckReport,
        table: &Table,
        title: &str,
    ) -> Result<Plotted> {
        let frame = Frame::new(samples, self.photo.as_ref())?;
        let arrow_scale = self
            .arrow_scale
            .unwrap_or_else(|| default_arrow_scale(report, frame.scale));
        let picture = draw(&Drawing {
            report,
            table,
            frame: &frame,
            photo: self.photo.as_ref().map(|(_, p)| p),
            arrow_scale,
            title,
        })
        .map_err(|e| anyhow!("cannot draw {}: {e}", self.path.display()))?;
        write_atomically(&self.path, |w| {
            picture.write_to(w, image::ImageFormat::Png)?;
            Ok(())
        })?;
        Ok(Plotted {
            path: self.path,
            width: WIDTH,
            height: HEIGHT,
            arrow_scale,
        })
    }
}

/// The part of the samples' image coordinates the panel shows, and how it is scaled.
struct Frame {
    /// The samples' coordinates of the panel's top-left corner.
    origin: Point2<f64>,
    /// Width and height in the samples' coordinates.
    size: Vector2<f64>,
    /// Picture pixels per sample pixel.
    scale: f64,
    /// The panel's top-left corner in the picture.
    corner: (i32, i32),
}

impl Frame {
    fn new(samples: &Samples, photo: Option<&(PathBuf, RgbImage)>) -> Result<Self> {
        let (origin, size) = match (samples.image_size(), photo) {
            (Some(s), photo) => {
                if let Some((path, p)) = photo {
                    check_aspect(s, p, path)?;
                }
                (Point2::new(-0.5, -0.5), Vector2::new(s.width, s.height))
            }
            // Without a declared size, the photo is the samples' image.
            (None, Some((_, p))) => (
                Point2::new(-0.5, -0.5),
                Vector2::new(f64::from(p.width()), f64::from(p.height())),
            ),
            (None, None) => bounding_box(samples),
        };
        let scale = f64::from(PANEL) / size.x.max(size.y);
        let (w, h) = (size.x * scale, size.y * scale);
        let corner = (
            (f64::from(PAD) + (f64::from(PANEL) - w) / 2.0).round() as i32,
            (f64::from(TOP) + (f64::from(PANEL) - h) / 2.0).round() as i32,
        );
        Ok(Frame {
            origin,
            size,
            scale,
            corner,
        })
    }

    /// The panel's size in the picture, pixels.
    fn panel_size(&self) -> (u32, u32) {
        (
            (self.size.x * self.scale).round() as u32,
            (self.size.y * self.scale).round() as u32,
        )
    }

    /// A sample pixel's position in the panel (relative to its corner).
    fn to_panel(&self, p: Point2<f64>) -> (i32, i32) {
        let q = (p - self.origin) * self.scale;
        (q.x.round() as i32, q.y.round() as i32)
    }
}

/// The photo must show the samples' image at some scale: the same aspect ratio, allowing the
/// half-pixel rounding of a scaled copy (as `Table::for_image_size` does).
fn check_aspect(size: ImageSize, photo: &RgbImage, path: &Path) -> Result<()> {
    let (w, h) = (f64::from(photo.width()), f64::from(photo.height()));
    let (sx, sy) = (w / size.width, h / size.height);
    let tolerance = 0.5 / size.width.min(size.height) + 0.5 / w.min(h);
    if ((sx - sy) / sx.max(sy)).abs() > tolerance {
        bail!(
            "--image {}: the photo is {}x{}, which does not have the aspect ratio of the samples' \
             image {size}",
            path.display(),
            photo.width(),
            photo.height()
        );
    }
    Ok(())
}

fn bounding_box(samples: &Samples) -> (Point2<f64>, Vector2<f64>) {
    let (mut lo, mut hi) = (
        Point2::new(f64::INFINITY, f64::INFINITY),
        Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for s in samples.as_slice() {
        lo = lo.inf(&s.pixel);
        hi = hi.sup(&s.pixel);
    }
    let extent = (hi - lo).max().max(1.0);
    let margin = Vector2::repeat(0.05 * extent);
    (lo - margin, hi - lo + 2.0 * margin)
}

/// The magnification that draws the 90th percentile of the kept samples' leave-one-out errors
/// about [`ARROW_TARGET_PX`] long, rounded down to 1, 2 or 5 times a power of ten (at least 1).
fn default_arrow_scale(report: &CheckReport, px_per_sample_px: f64) -> f64 {
    let mut errors: Vec<f64> = report
        .samples
        .iter()
        .filter(|s| !s.outlier)
        .filter_map(|s| s.loo_error_px)
        .collect();
    errors.sort_by(f64::total_cmp);
    let Some(&p90) = errors.get(errors.len() * 9 / 10) else {
        return 1.0;
    };
    if p90 <= 0.0 {
        return 1.0;
    }
    let raw = ARROW_TARGET_PX / (p90 * px_per_sample_px);
    if raw <= 1.0 {
        return 1.0;
    }
    let decade = 10f64.powf(raw.log10().floor());
    let mantissa = [5.0, 2.0, 1.0]
        .into_iter()
        .find(|m| m * decade <= raw)
        .unwrap_or(1.0);
    mantissa * decade
}

struct Drawing<'a> {
    report: &'a CheckReport,
    table: &'a Table,
    frame: &'a Frame,
    photo: Option<&'a RgbImage>,
    arrow_scale: f64,
    title: &'a str,
}

type DrawResult<T> = std::result::Result<T, Box<dyn std::error::Error + Send + Sync>>;

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

fn draw(d: &Drawing) -> DrawResult<RgbImage> {
    register_font();
    let mut buffer = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    if let Some(photo) = d.photo {
        blit_photo(&mut buffer, photo, d.frame);
    }
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH, HEIGHT)).into_drawing_area();
        let s = &d.report.table;
        let summary = if s.count > 0 {
            format!(
                "leave-one-out error: mean {:.3} px, median {:.3} px, max {:.2} px",
                s.mean_px, s.median_px, s.max_px
            )
        } else {
            "too few samples for leave-one-out errors".into()
        };
        root.draw(&Text::new(
            format!(
                "{}: {} rays, {} outliers; {summary}",
                d.title,
                d.report.samples.len(),
                d.report.outliers().count()
            ),
            (PAD as i32, 15),
            font(20),
        ))?;
        draw_samples_panel(&root, d)?;
        let right_x = (2 * PAD + PANEL) as i32;
        let right = root.clone().shrink(
            (right_x, TOP as i32 - 10),
            (WIDTH - right_x as u32 - PAD, HEIGHT - TOP + 10 - PAD),
        );
        let (upper, lower) = right.split_vertically(right.dim_in_pixel().1 / 2);
        let surfaces = Surfaces::sample(d.table);
        draw_surface(&upper, &surfaces, Channel::X)?;
        draw_surface(&lower, &surfaces, Channel::Y)?;
        root.present()?;
    }
    RgbImage::from_raw(WIDTH, HEIGHT, buffer).ok_or_else(|| "the picture buffer is short".into())
}

/// Copies the photo, scaled to the samples panel and lightened so that the marks stand out,
/// into the picture's RGB buffer.
fn blit_photo(buffer: &mut [u8], photo: &RgbImage, frame: &Frame) {
    let (pw, ph) = frame.panel_size();
    let scaled = image::imageops::resize(photo, pw, ph, image::imageops::FilterType::Triangle);
    for (x, y, p) in scaled.enumerate_pixels() {
        let (px, py) = (frame.corner.0 + x as i32, frame.corner.1 + y as i32);
        if px < 0 || py < 0 || px >= WIDTH as i32 || py >= HEIGHT as i32 {
            continue;
        }
        let at = 3 * (py as usize * WIDTH as usize + px as usize);
        for (dst, &c) in buffer[at..at + 3].iter_mut().zip(&p.0) {
            *dst = (u16::from(c) * 3 / 5 + 102) as u8;
        }
    }
}

fn draw_samples_panel(root: &DrawingArea<BitMapBackend, Shift>, d: &Drawing) -> DrawResult<()> {
    let f = d.frame;
    let (pw, ph) = f.panel_size();
    let panel = root.clone().shrink(f.corner, (pw, ph));
    // The photo is already in the buffer (see `blit_photo`).
    if d.photo.is_none() {
        panel.fill(&RGBColor(248, 248, 248))?;
    }
    panel.draw(&Rectangle::new(
        [(0, 0), (pw as i32 - 1, ph as i32 - 1)],
        BLACK.stroke_width(1),
    ))?;
    let k = d.arrow_scale * f.scale;
    // Kept samples first, so that the outliers' marks lie on top.
    let mut ordered: Vec<_> = d.report.samples.iter().collect();
    ordered.sort_by_key(|s| s.outlier);
    for s in &ordered {
        let colour = if s.outlier { OUTLIER } else { SAMPLE };
        let from = f.to_panel(s.sample.pixel);
        if let Some(r) = s.loo_residual_px {
            let to = clipped(from, (r.x * k, r.y * k), (pw, ph));
            draw_arrow(&panel, from, to, colour)?;
        }
        panel.draw(&Circle::new(from, 2, colour.filled()))?;
    }
    for s in d.report.outliers() {
        let at = f.to_panel(s.sample.pixel);
        panel.draw(&Circle::new(at, OUTLIER_RING_PX, OUTLIER.stroke_width(2)))?;
        let error = s.loo_error_px.unwrap_or(f64::NAN);
        let label = format!("{}: {error:.1} px", s.sample.origin());
        // Right of the ring, or left of it near the panel's right edge.
        let width = 8 * label.len() as i32;
        let x = if at.0 + OUTLIER_RING_PX + 4 + width < pw as i32 {
            at.0 + OUTLIER_RING_PX + 4
        } else {
            at.0 - OUTLIER_RING_PX - 4 - width
        };
        let y = (at.1 - 8).clamp(2, ph as i32 - 18);
        panel.draw(&Text::new(label, (x, y), font(15).color(&OUTLIER)))?;
    }
    let legend_y = (TOP + PANEL + 12) as i32;
    let background = match d.photo {
        Some(_) => "the calibration photo",
        None => "a blank canvas of the samples' image",
    };
    let lines = [
        format!(
            "Dots: the samples, over {background} ({}x{} sample pixels shown {:.3} times).",
            d.frame.size.x, d.frame.size.y, d.frame.scale
        ),
        format!(
            "Arrows: each sample's leave-one-out residual, from the sample to where the other \
             samples put its ray, magnified {}x.",
            d.arrow_scale
        ),
        match d.report.outliers().count() {
            0 => format!(
                "No outliers (no leave-one-out error above {:.2} px).",
                d.report.outlier_threshold_px
            ),
            n => format!(
                "Red rings: the {n} outliers (error above {:.2} px), labelled with their line.",
                d.report.outlier_threshold_px
            ),
        },
    ];
    for (i, line) in lines.iter().enumerate() {
        root.draw(&Text::new(
            line.clone(),
            (PAD as i32, legend_y + 22 * i as i32),
            font(15),
        ))?;
    }
    Ok(())
}

/// The end of an arrow from `from` by `(dx, dy)`, cut where it leaves a `(width, height)`
/// panel, along its direction (a large magnification would take it anywhere).
fn clipped(from: (i32, i32), (dx, dy): (f64, f64), (width, height): (u32, u32)) -> (i32, i32) {
    let (x, y) = (f64::from(from.0), f64::from(from.1));
    let (right, bottom) = (f64::from(width) - 1.0, f64::from(height) - 1.0);
    // The largest t in [0, 1] that keeps (x + t dx, y + t dy) in the panel.
    let mut t: f64 = 1.0;
    for (start, step, high) in [(x, dx, right), (y, dy, bottom)] {
        if start + step > high {
            t = t.min((high - start) / step);
        } else if start + step < 0.0 {
            t = t.min(-start / step);
        }
    }
    let t = if t.is_finite() { t.max(0.0) } else { 0.0 };
    ((x + t * dx).round() as i32, (y + t * dy).round() as i32)
}

fn draw_arrow(
    area: &DrawingArea<BitMapBackend, Shift>,
    from: (i32, i32),
    to: (i32, i32),
    colour: RGBColor,
) -> DrawResult<()> {
    let (dx, dy) = (f64::from(to.0 - from.0), f64::from(to.1 - from.1));
    let length = dx.hypot(dy);
    if length < 1.0 {
        return Ok(());
    }
    area.draw(&PathElement::new(vec![from, to], colour.stroke_width(1)))?;
    let head = (length * 0.35).min(6.0);
    let (ux, uy) = (dx / length, dy / length);
    let side = |sign: f64| {
        (
            (f64::from(to.0) - head * ux + sign * 0.5 * head * uy).round() as i32,
            (f64::from(to.1) - head * uy - sign * 0.5 * head * ux).round() as i32,
        )
    };
    area.draw(&Polygon::new(
        vec![to, side(1.0), side(-1.0)],
        colour.filled(),
    ))?;
    Ok(())
}

#[derive(Clone, Copy)]
enum Channel {
    X,
    Y,
}

/// The table sampled on a regular (theta, phi) grid: theta fastest, NaN where it gives no
/// pixel.
struct Surfaces {
    thetas: usize,
    phis: usize,
    x: Vec<f64>,
    y: Vec<f64>,
    max_phi_deg: f64,
}

impl Surfaces {
    fn sample(table: &Table) -> Self {
        let max_phi_deg = table.max_phi_deg();
        let thetas = (360.0 / THETA_STEP_DEG).round() as usize + 1;
        let phis = (max_phi_deg / PHI_STEP_DEG).floor() as usize + 1;
        let (mut x, mut y) = (
            Vec::with_capacity(thetas * phis),
            Vec::with_capacity(thetas * phis),
        );
        for j in 0..phis {
            for i in 0..thetas {
                let ray = Ray::from_degrees(j as f64 * PHI_STEP_DEG, i as f64 * THETA_STEP_DEG);
                let p = table.pixel(ray);
                x.push(p.map_or(f64::NAN, |p| p.x));
                y.push(p.map_or(f64::NAN, |p| p.y));
            }
        }
        Surfaces {
            thetas,
            phis,
            x,
            y,
            max_phi_deg,
        }
    }

    fn values(&self, channel: Channel) -> &[f64] {
        match channel {
            Channel::X => &self.x,
            Channel::Y => &self.y,
        }
    }
}

/// Contour levels: a round step giving about 8 to 16 lines over `[lo, hi]`.
fn contour_levels(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 {
        return Vec::new();
    }
    let rough = span / 10.0;
    let decade = 10f64.powf(rough.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|s| span / s <= 16.0)
        .unwrap_or(10.0 * decade);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn draw_surface(
    area: &DrawingArea<BitMapBackend, Shift>,
    surfaces: &Surfaces,
    channel: Channel,
) -> DrawResult<()> {
    let values = surfaces.values(channel);
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let (width, _) = area.dim_in_pixel();
    let (map_area, bar_area) = area.split_horizontally(width - 90);
    let (name, figure) = match channel {
        Channel::X => ("x", "9-1"),
        Channel::Y => ("y", "9-2"),
    };
    let mut chart = ChartBuilder::on(&map_area)
        .caption(
            format!(
                "{name}(phi, theta): the table's {name} pixel of each ray (the report's figure \
                 {figure})"
            ),
            font(16),
        )
        .margin(6)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..360.0, 0.0..surfaces.max_phi_deg)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("theta, degrees")
        .y_desc("phi, degrees")
        .x_labels(13)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(font(13))
        .axis_desc_style(font(14))
        .draw()?;
    let colour = |v: f64| -> RGBColor {
        if v.is_finite() {
            ViridisRGB.get_color_normalized(v, lo, hi.max(lo + 1e-9))
        } else {
            NO_PIXEL
        }
    };
    let (dt, dp) = (THETA_STEP_DEG, PHI_STEP_DEG);
    let top = surfaces.max_phi_deg;
    chart.draw_series((0..surfaces.phis).flat_map(|j| {
        (0..surfaces.thetas).map(move |i| {
            let v = values[j * surfaces.thetas + i];
            let (t, p) = (i as f64 * dt, j as f64 * dp);
            Rectangle::new(
                [
                    ((t - dt / 2.0).max(0.0), (p - dp / 2.0).max(0.0)),
                    ((t + dt / 2.0).min(360.0), (p + dp / 2.0).min(top)),
                ],
                colour(v).filled(),
            )
        })
    }))?;
    let levels = contour_levels(lo, hi);
    for line in contour_lines(surfaces, values, &levels)? {
        chart.draw_series(std::iter::once(PathElement::new(
            line,
            RGBColor(255, 255, 255).mix(0.85).stroke_width(1),
        )))?;
    }
    draw_colour_bar(&bar_area, lo, hi, &levels)?;
    Ok(())
}

/// Contour lines of a sampled surface in (theta, phi) degrees, leaving out the pieces along the
/// grid's border and next to rays without a pixel (marching squares closes its rings there).
fn contour_lines(
    surfaces: &Surfaces,
    values: &[f64],
    levels: &[f64],
) -> DrawResult<Vec<Vec<(f64, f64)>>> {
    let (nx, ny) = (surfaces.thetas, surfaces.phis);
    let builder = contour::ContourBuilder::new(nx, ny, true);
    let finite_at = |gx: f64, gy: f64| {
        // Grid values sit at cell centres: value (i, j) at (i + 0.5, j + 0.5).
        let (fx, fy) = (gx - 0.5, gy - 0.5);
        let xs = [fx.floor(), fx.ceil()];
        let ys = [fy.floor(), fy.ceil()];
        xs.iter().all(|&x| x >= 0.0 && (x as usize) < nx)
            && ys.iter().all(|&y| y >= 0.0 && (y as usize) < ny)
            && xs.iter().all(|&x| {
                ys.iter()
                    .all(|&y| values[y as usize * nx + x as usize].is_finite())
            })
    };
    let to_degrees = |gx: f64, gy: f64| ((gx - 0.5) * THETA_STEP_DEG, (gy - 0.5) * PHI_STEP_DEG);
    let mut out = Vec::new();
    for line in builder.lines(values, levels)? {
        for ring in line.geometry().0.iter() {
            let mut piece: Vec<(f64, f64)> = Vec::new();
            for w in ring.0.windows(2) {
                let (a, b) = (w[0], w[1]);
                let ok = a.x.is_finite()
                    && a.y.is_finite()
                    && b.x.is_finite()
                    && b.y.is_finite()
                    && finite_at((a.x + b.x) / 2.0, (a.y + b.y) / 2.0);
                if ok {
                    if piece.is_empty() {
                        piece.push(to_degrees(a.x, a.y));
                    }
                    piece.push(to_degrees(b.x, b.y));
                } else if !piece.is_empty() {
                    out.push(std::mem::take(&mut piece));
                }
            }
            if piece.len() > 1 {
                out.push(piece);
            }
        }
    }
    Ok(out)
}

fn draw_colour_bar(
    area: &DrawingArea<BitMapBackend, Shift>,
    lo: f64,
    hi: f64,
    levels: &[f64],
) -> DrawResult<()> {
    let (_, height) = area.dim_in_pixel();
    let (top, bottom) = (40i32, height as i32 - 45);
    let (left, right) = (8i32, 28i32);
    if !(hi - lo).is_finite() || hi <= lo || bottom <= top {
        return Ok(());
    }
    let y_of = |v: f64| bottom - ((v - lo) / (hi - lo) * f64::from(bottom - top)).round() as i32;
    for y in top..=bottom {
        let v = lo + (hi - lo) * f64::from(bottom - y) / f64::from(bottom - top);
        area.draw(&PathElement::new(
            vec![(left, y), (right, y)],
            ViridisRGB.get_color_normalized(v, lo, hi),
        ))?;
    }
    area.draw(&Rectangle::new([(left, top), (right, bottom)], BLACK))?;
    // Label every other level when they are crowded.
    let every = if levels.len() > 9 { 2 } else { 1 };
    for v in levels.iter().step_by(every) {
        let y = y_of(*v);
        area.draw(&PathElement::new(vec![(right, y), (right + 4, y)], BLACK))?;
        area.draw(&Text::new(format!("{v}"), (right + 7, y - 7), font(13)))?;
    }
    area.draw(&Text::new("pixels", (left - 4, top - 22), font(13)))?;
    area.draw(&Text::new("grey: none", (left - 6, bottom + 10), font(12)))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrows_are_cut_where_they_leave_the_panel_along_their_direction() {
        // Inside: unchanged.
        assert_eq!(clipped((50, 50), (10.0, -20.0), (100, 100)), (60, 30));
        // Past the right edge at 4 times the panel: cut at x = 99 on the same line.
        assert_eq!(clipped((50, 50), (400.0, 100.0), (100, 100)), (99, 62));
        // A magnification of a million up and left: to the top edge, not the corner.
        assert_eq!(clipped((80, 40), (-1e6, -2e6), (100, 100)), (60, 0));
    }
}
