//! [`LutApp`]: the report's two-picture window. Left, the corrected view (drawn on the GPU);
//! right, the photo with the outline of what the view shows; the controls above.

use crate::error::PageError;
use crate::files::{self, Opened};
use crate::views;
use crate::{assets, export, gpu, overlay};
use eframe::egui::{self, Color32, Rect, Sense, Stroke, Vec2};
use eframe::egui_wgpu::RenderState;
use lut_core::measure::{DotLabel, FoundDot};
use lut_core::target::{Target, TargetOptions};
use lut_core::{Interpolation, Samples, Table, TableOptions};
use lut_core::{Mask, ViewKind, ViewSettings};
use std::sync::{Arc, Mutex};
use web_time::Instant;

/// The lenses the page ships with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Demo {
    /// The Samyang 12 mm samples with its street photo.
    Street,
    /// The report's Nikon FC-E8 samples, correcting a test pattern (no FC-E8 photo is shipped).
    FcE8,
}

impl Demo {
    /// The name the demo menu shows.
    pub fn label(self) -> &'static str {
        match self {
            Demo::Street => "Samyang 12 mm + street photo",
            Demo::FcE8 => "Nikon FC-E8 samples + test pattern",
        }
    }
}

/// The grid of the target a photo shows: rings every `phi_step_deg` to `phi_max_deg`, columns
/// every `theta_step_deg` (`lut target`'s defaults: 10, 90, 15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetGrid {
    /// Step between rings, degrees.
    pub phi_step_deg: f64,
    /// The last ring, degrees.
    pub phi_max_deg: f64,
    /// Step between columns, degrees.
    pub theta_step_deg: f64,
}

impl Default for TargetGrid {
    fn default() -> Self {
        let o = TargetOptions::default();
        TargetGrid {
            phi_step_deg: o.phi_step_deg,
            phi_max_deg: o.phi_max_deg,
            theta_step_deg: o.theta_step_deg,
        }
    }
}

struct Photo {
    name: String,
    full: image::RgbImage,
    texture: egui::TextureHandle,
}

struct Lens {
    name: String,
    table: Table,
}

/// A table scaled to the photo (and on the GPU).
struct Ready {
    table: Table,
}

/// Work that blocks the page for a moment; it runs one frame after it is asked for, so the
/// spinner that says so is on screen meanwhile.
enum Job {
    Demo(Demo),
    Open(Vec<(String, Result<Vec<u8>, String>)>),
    Download,
}

type Inbox = Arc<Mutex<Vec<(String, Result<Vec<u8>, String>)>>>;

/// Timings of the last changes, seconds.
#[derive(Debug, Default, Clone, Copy)]
struct Timings {
    table: Option<f64>,
    download: Option<f64>,
    update: f64,
    frame: f64,
}

/// The app: the state of the page and its drawing.
pub struct LutApp {
    gpu: Option<RenderState>,
    photo: Option<Photo>,
    lens: Option<Lens>,
    ready: Option<Ready>,
    demo: Option<Demo>,
    /// The view's settings; tests and the page's controls change them.
    pub settings: ViewSettings,
    /// How the photo is sampled; tests and the page's controls change it.
    pub interpolation: Interpolation,
    show_samples: bool,
    /// Photos opened alone are photos of the target (its dot layout), measured into the table
    /// that corrects them.
    pub measure_photos: bool,
    /// The measured target's grid, as `lut target --phi-step --phi-max --theta-step` gave it.
    pub target_grid: TargetGrid,
    /// The dots found in the photo shown, when it was measured.
    measured: Option<Vec<FoundDot>>,
    error: Option<String>,
    notice: Option<String>,
    jobs: Vec<Job>,
    job_shown: bool,
    inbox: Inbox,
    timings: Timings,
    last_frame: Option<Instant>,
    view_rect: Option<Rect>,
    fov_slider_rect: Option<Rect>,
    download_rect: Option<Rect>,
}

impl LutApp {
    /// Creates the app with the street photo and its samples loaded.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let gpu = cc.wgpu_render_state.clone();
        if let Some(gpu) = &gpu {
            gpu::init(gpu);
        }
        let mut app = LutApp {
            gpu,
            photo: None,
            lens: None,
            ready: None,
            demo: None,
            settings: views::default_settings(),
            interpolation: Interpolation::Bilinear,
            show_samples: false,
            measure_photos: false,
            target_grid: TargetGrid::default(),
            measured: None,
            error: None,
            notice: None,
            jobs: Vec::new(),
            job_shown: false,
            inbox: Inbox::default(),
            timings: Timings::default(),
            last_frame: None,
            view_rect: None,
            fov_slider_rect: None,
            download_rect: None,
        };
        app.load_demo(&cc.egui_ctx, Demo::Street);
        app
    }

    /// The notice the page shows (outliers left out, a measurement), if any.
    pub fn notice(&self) -> Option<&str> {
        self.notice.as_deref()
    }

    /// The error the page shows, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Where the corrected view was drawn in the last frame, points.
    pub fn view_rect(&self) -> Option<Rect> {
        self.view_rect
    }

    /// Whether a photo and a table that fits it are loaded (the view is drawn).
    pub fn is_ready(&self) -> bool {
        self.ready.is_some()
    }

    /// The corrected image the download gives, as PNG bytes.
    pub fn corrected_png(&self) -> Result<Vec<u8>, PageError> {
        let (Some(ready), Some(photo)) = (&self.ready, &self.photo) else {
            return Err(PageError::NothingToCorrect);
        };
        let view = views::page_view(&self.settings)?;
        export::corrected_png(&ready.table, &view, &photo.full, self.interpolation)
    }

    /// Opens files as if they were dropped on the page (the photo first, then the table).
    pub fn open_files(
        &mut self,
        ctx: &egui::Context,
        files: Vec<(String, Result<Vec<u8>, String>)>,
    ) {
        let mut photo = None;
        let mut lens = None;
        let mut errors = Vec::new();
        for (name, bytes) in files {
            let opened = bytes
                .map_err(|message| PageError::Read {
                    name: name.clone(),
                    message,
                })
                .and_then(|b| files::open(&name, &b));
            match opened {
                Ok(Opened::Photo(p)) => photo = Some((name, p)),
                Ok(Opened::Table(t)) => lens = Some(Lens { name, table: t }),
                Ok(Opened::Samples(s)) => match self.build_table(&name, &s, None) {
                    Ok(t) => lens = Some(Lens { name, table: t }),
                    Err(e) => errors.push(e),
                },
                Err(e) => errors.push(e),
            }
        }
        let mut measured = None;
        if let (true, None, Some((name, p))) = (self.measure_photos, &lens, &photo) {
            match self.measure(name, p) {
                Ok((l, dots, note)) => {
                    lens = Some(l);
                    measured = Some((dots, note));
                }
                Err(e) => {
                    errors.push(e);
                    photo = None;
                }
            }
        }
        if photo.is_some() || lens.is_some() {
            self.demo = None;
            self.measured = None;
        }
        if let Some((name, p)) = photo {
            self.set_photo(ctx, name, p);
        }
        if let Some(l) = lens {
            self.lens = Some(l);
        }
        self.notice = self.lens.as_ref().and_then(outliers_note);
        if let Some((dots, note)) = measured {
            self.measured = Some(dots);
            self.show_samples = true;
            self.notice = Some(note);
        }
        self.prepare();
        if !errors.is_empty() {
            let lines: Vec<String> = errors.iter().map(ToString::to_string).collect();
            self.error = Some(lines.join("\n"));
        }
    }

    /// Measures a photo of the target (of [`LutApp::target_grid`]) into the table that corrects
    /// it, the dots found and a note of what was measured.
    fn measure(
        &mut self,
        name: &str,
        photo: &image::RgbImage,
    ) -> Result<(Lens, Vec<FoundDot>, String), PageError> {
        let g = self.target_grid;
        let target = Target::new(TargetOptions {
            phi_step_deg: g.phi_step_deg,
            phi_max_deg: g.phi_max_deg,
            theta_step_deg: g.theta_step_deg,
            ..TargetOptions::default()
        })
        .map_err(|source| PageError::Control {
            control: "the target's grid",
            source,
        })?;
        let grey = image::DynamicImage::ImageRgb8(photo.clone()).to_luma32f();
        let m = lut_core::measure::measure(&grey, &target).map_err(|source| PageError::File {
            name: name.to_owned(),
            source,
        })?;
        let label = format!("{name} (measured)");
        let table = self.build_table(&label, &m.samples, None)?;
        let note = format!(
            "measured {} crossings and the end-cap dot in {name}: {} dots left out, {} crossings without a dot; the theta = 0 column at {:.1}° in the photo",
            m.samples.len() - 1,
            m.unlabelled(),
            m.missing,
            if m.roll_deg.abs() < 0.05 {
                0.0
            } else {
                m.roll_deg
            }
        );
        let step = target.options().phi_step_deg;
        let note = if m.ring_step_doubt(step) {
            format!(
                "{note}; the first ring's dots look like phi {:.1}° from their size, not the \
                 {step}° of the rings: does the grid match the sheet photographed?",
                m.first_ring_deg
            )
        } else {
            note
        };
        Ok((Lens { name: label, table }, m.dots, note))
    }

    fn build_table(
        &mut self,
        name: &str,
        samples: &Samples,
        max_phi_deg: Option<f64>,
    ) -> Result<Table, PageError> {
        let start = Instant::now();
        let options = TableOptions {
            max_phi_deg,
            ..TableOptions::default()
        };
        let table = Table::from_samples(samples, &options).map_err(|source| PageError::Table {
            name: name.to_owned(),
            source,
        })?;
        self.timings.table = Some(start.elapsed().as_secs_f64());
        Ok(table)
    }

    fn load_demo(&mut self, ctx: &egui::Context, demo: Demo) {
        let (name, text, max_phi) = match demo {
            Demo::Street => ("samyang-12mm/samples.csv", assets::STREET_SAMPLES, None),
            Demo::FcE8 => (
                "fc-e8-samples.csv",
                assets::FC_E8_SAMPLES,
                Some(assets::FC_E8_MAX_PHI_DEG),
            ),
        };
        let table = Samples::parse(text)
            .map_err(|source| PageError::File {
                name: name.to_owned(),
                source,
            })
            .and_then(|s| self.build_table(name, &s, max_phi));
        let photo = match demo {
            Demo::Street => crate::files::decode_photo("street.jpg", assets::STREET_PHOTO),
            Demo::FcE8 => Ok(assets::test_pattern(400, 400, 10)),
        };
        match (table, photo) {
            (Ok(table), Ok(photo)) => {
                let photo_name = match demo {
                    Demo::Street => "samyang-12mm/street.jpg",
                    Demo::FcE8 => "test pattern (400x400)",
                };
                self.set_photo(ctx, photo_name.to_owned(), photo);
                self.lens = Some(Lens {
                    name: name.to_owned(),
                    table,
                });
                self.demo = Some(demo);
                if demo == Demo::FcE8 {
                    self.settings = ViewSettings {
                        kind: ViewKind::Perspective,
                        fov_deg: 120.0,
                        radius_px: 200.0,
                        size: Some((600, 400)),
                        ..self.settings
                    };
                } else {
                    self.settings = views::default_settings();
                }
                self.notice = self.lens.as_ref().and_then(outliers_note);
                self.prepare();
            }
            (Err(e), _) | (_, Err(e)) => self.error = Some(e.to_string()),
        }
    }

    fn set_photo(&mut self, ctx: &egui::Context, name: String, full: image::RgbImage) {
        let limit = self
            .gpu
            .as_ref()
            .map_or(2048, gpu::max_texture_side)
            .min(4096);
        let shown = if full.width().max(full.height()) > limit {
            let s = f64::from(limit) / f64::from(full.width().max(full.height()));
            let w = ((f64::from(full.width()) * s).round() as u32).max(1);
            let h = ((f64::from(full.height()) * s).round() as u32).max(1);
            image::imageops::resize(&full, w, h, image::imageops::FilterType::Triangle)
        } else {
            full.clone()
        };
        let rgba = image::DynamicImage::ImageRgb8(shown).to_rgba8();
        if let Some(gpu) = &self.gpu {
            gpu::set_photo(gpu, &rgba);
        }
        let size = [rgba.width() as usize, rgba.height() as usize];
        let color = egui::ColorImage::from_rgba_unmultiplied(size, rgba.as_raw());
        let texture = ctx.load_texture("photo", color, egui::TextureOptions::LINEAR);
        self.photo = Some(Photo {
            name,
            full,
            texture,
        });
    }

    /// Scales the table to the photo and uploads it to the GPU.
    fn prepare(&mut self) {
        self.ready = None;
        self.error = None;
        let (Some(photo), Some(lens)) = (&self.photo, &self.lens) else {
            return;
        };
        let (w, h) = photo.full.dimensions();
        let table = if lens.table.image_size().is_some() {
            match lens.table.for_image_size(w, h) {
                Ok(t) => t,
                Err(source) => {
                    let e = PageError::Fit {
                        table: lens.name.clone(),
                        photo: photo.name.clone(),
                        source,
                    };
                    self.error = Some(e.to_string());
                    return;
                }
            }
        } else {
            lens.table.clone()
        };
        if let Some(gpu) = &self.gpu {
            gpu::set_table(gpu, &table);
        }
        self.ready = Some(Ready { table });
    }

    fn run_job(&mut self, ctx: &egui::Context, job: Job) {
        match job {
            Job::Demo(d) => self.load_demo(ctx, d),
            Job::Open(files) => self.open_files(ctx, files),
            Job::Download => {
                let start = Instant::now();
                let name = self.photo.as_ref().map_or("corrected".to_owned(), |p| {
                    let stem = p.name.rsplit('/').next().unwrap_or(&p.name);
                    let stem = stem.rsplit_once('.').map_or(stem, |(s, _)| s);
                    format!("{stem}-corrected")
                });
                let result = self
                    .corrected_png()
                    .and_then(|png| export::save(&format!("{name}.png"), &png));
                self.timings.download = Some(start.elapsed().as_secs_f64());
                match result {
                    Ok(Some(saved)) => self.notice = Some(format!("saved {saved}")),
                    Ok(None) => {}
                    Err(e) => self.error = Some(e.to_string()),
                }
            }
        }
    }

    fn receive_files(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        for file in dropped {
            let name = file.path().file_name().map_or_else(
                || file.path().display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            read_dropped(ctx, &self.inbox, name, file);
        }
        let received: Vec<_> =
            std::mem::take(&mut *self.inbox.lock().unwrap_or_else(|e| e.into_inner()));
        if !received.is_empty() {
            self.jobs.push(Job::Open(received));
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| self.file_row(ui));
        ui.horizontal_wrapped(|ui| self.view_row(ui));
        ui.horizontal_wrapped(|ui| self.orientation_row(ui));
        ui.horizontal_wrapped(|ui| {
            ui.small(self.describe());
        });
        if let Some(notice) = &self.notice {
            ui.small(notice.as_str());
        }
        if let Some(error) = self.error.clone() {
            ui.horizontal_wrapped(|ui| {
                ui.colored_label(ui.visuals().error_fg_color, format!("error: {error}"));
                if ui.small_button("dismiss").clicked() {
                    self.error = None;
                }
            });
        }
    }

    /// Opening files, the demos, the download and the spinner.
    fn file_row(&mut self, ui: &mut egui::Ui) {
        if ui.button("Open photo / samples / .lut…").clicked() {
            pick_files(ui.ctx(), &self.inbox);
        }
        let current = self.demo.map_or("your files", Demo::label);
        egui::ComboBox::from_label("demo")
            .selected_text(current)
            .show_ui(ui, |ui| {
                for d in [Demo::Street, Demo::FcE8] {
                    if ui
                        .selectable_label(self.demo == Some(d), d.label())
                        .clicked()
                    {
                        self.jobs.push(Job::Demo(d));
                    }
                }
            });
        let (w, h) = views::canvas(&self.settings);
        let download = ui.add_enabled(
            self.ready.is_some(),
            egui::Button::new(format!("Download PNG ({w}x{h})")),
        );
        self.download_rect = Some(download.rect);
        if download.clicked() {
            self.jobs.push(Job::Download);
        }
        if !self.jobs.is_empty() {
            ui.spinner();
            ui.label("working…");
        }
    }

    /// The view's kind, FOV, radius and canvas.
    fn view_row(&mut self, ui: &mut egui::Ui) {
        let s = &mut self.settings;
        egui::ComboBox::from_label("view")
            .selected_text(views::label(s.kind))
            .show_ui(ui, |ui| {
                for kind in ViewKind::ALL {
                    ui.selectable_value(&mut s.kind, kind, views::label(kind));
                }
            });
        let max_fov = views::max_fov_deg(s.kind);
        s.fov_deg = s.fov_deg.min(max_fov);
        let fov_name = if !s.kind.is_panorama() {
            "FOV (deg)"
        } else {
            "horizontal FOV (deg)"
        };
        let fov = ui.add(
            egui::Slider::new(&mut s.fov_deg, 1.0..=max_fov)
                .text(fov_name)
                .fixed_decimals(1),
        );
        self.fov_slider_rect = Some(fov.rect);
        ui.add_enabled(
            !s.kind.is_panorama(),
            egui::Slider::new(&mut s.radius_px, 10.0..=2000.0)
                .logarithmic(true)
                .text("radius W (px)")
                .fixed_decimals(0),
        );
        ui.label("canvas");
        let (width, height) = s.size.get_or_insert(views::CANVAS);
        ui.add(egui::DragValue::new(width).range(16..=8192).suffix(" px"));
        ui.label("x");
        ui.add(egui::DragValue::new(height).range(16..=8192).suffix(" px"));
    }

    /// Where the view looks, its mask, the sampling and the sample points.
    fn orientation_row(&mut self, ui: &mut egui::Ui) {
        let s = &mut self.settings;
        ui.add(
            egui::DragValue::new(&mut s.orientation.yaw_deg)
                .range(-180.0..=180.0)
                .speed(0.5)
                .prefix("yaw ")
                .suffix("°"),
        );
        ui.add(
            egui::DragValue::new(&mut s.orientation.pitch_deg)
                .range(-90.0..=90.0)
                .speed(0.5)
                .prefix("pitch ")
                .suffix("°"),
        );
        if ui.button("look ahead").clicked() {
            s.orientation = lut_core::Orientation::default();
        }
        let mut circle = s.mask == Mask::Circle;
        ui.add_enabled(
            !s.kind.is_panorama(),
            egui::Checkbox::new(&mut circle, "circle mask"),
        );
        s.mask = if circle { Mask::Circle } else { Mask::Full };
        egui::ComboBox::from_label("sampling")
            .selected_text(interpolation_name(self.interpolation))
            .show_ui(ui, |ui| {
                for i in Interpolation::ALL {
                    ui.selectable_value(&mut self.interpolation, i, interpolation_name(i));
                }
            });
        ui.checkbox(&mut self.show_samples, "sample points");
        ui.checkbox(&mut self.measure_photos, "measure target photos")
            .on_hover_text(
                "a photo opened alone is a photo of the target (lut target's dot layout): its \
                 dots are measured into the table that corrects it",
            );
        if self.measure_photos {
            let g = &mut self.target_grid;
            ui.label("rings every");
            ui.add(
                egui::DragValue::new(&mut g.phi_step_deg)
                    .range(1.0..=90.0)
                    .suffix("°"),
            );
            ui.label("to");
            ui.add(
                egui::DragValue::new(&mut g.phi_max_deg)
                    .range(1.0..=179.0)
                    .suffix("°"),
            );
            ui.label("columns every");
            ui.add(
                egui::DragValue::new(&mut g.theta_step_deg)
                    .range(1.0..=120.0)
                    .suffix("°"),
            );
        }
    }

    fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let (Some(photo), Some(lens)) = (&self.photo, &self.lens) {
            // A noisy set's table is smoothed (`lut build` prints the same choice).
            let smoothing = match lens.table.smoothing() {
                Some(s) if s.weight > 0.0 => format!(
                    ", smoothed for {:.2} px of noise",
                    s.noise_px.unwrap_or(f64::NAN)
                ),
                _ => String::new(),
            };
            parts.push(format!(
                "{} ({}x{}) with {}: {} samples, {} outliers left out{smoothing}, max phi {:.1}°",
                photo.name,
                photo.full.width(),
                photo.full.height(),
                lens.name,
                lens.table.samples().len(),
                lens.table.excluded().len(),
                lens.table.max_phi_deg()
            ));
        }
        let t = self.timings;
        let ms = |s: f64| format!("{:.1} ms", s * 1000.0);
        if let Some(s) = t.table {
            parts.push(format!("table built in {}", ms(s)));
        }
        parts.push(format!(
            "update {} on the CPU, frame every {}",
            ms(t.update),
            ms(t.frame)
        ));
        if let Some(s) = t.download {
            parts.push(format!("last download {}", ms(s)));
        }
        parts.join(" · ")
    }

    fn corrected_view(&mut self, ui: &mut egui::Ui) {
        let (w, h) = views::canvas(&self.settings);
        let (w, h) = (f64::from(w), f64::from(h));
        let rect = fit(ui.available_rect_before_wrap(), w / h);
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.view_rect = Some(rect);
        if response.dragged() {
            // Dragging moves the picture with the pointer: the camera turns the other way.
            let deg_per_pixel =
                views::page_view(&self.settings).map_or(0.0, |v| views::deg_per_pixel(&v));
            let deg_per_point = deg_per_pixel * w / f64::from(rect.width());
            let d = response.drag_delta();
            let o = &mut self.settings.orientation;
            o.yaw_deg = wrap_180(o.yaw_deg - f64::from(d.x) * deg_per_point);
            o.pitch_deg = (o.pitch_deg + f64::from(d.y) * deg_per_point).clamp(-90.0, 90.0);
        }
        if response.double_clicked() {
            self.settings.orientation = lut_core::Orientation::default();
        }
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, Color32::BLACK);
        match (&self.ready, &self.photo, views::page_view(&self.settings)) {
            (Some(_), Some(photo), Ok(view)) if self.gpu.is_some() => {
                let params =
                    gpu::ViewParams::new(&view, photo.full.dimensions(), self.interpolation);
                painter.add(eframe::egui_wgpu::Callback::new_paint_callback(
                    rect,
                    gpu::ViewCallback(params),
                ));
            }
            (_, _, Err(e)) => {
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    e,
                    egui::FontId::proportional(14.0),
                    Color32::LIGHT_RED,
                );
            }
            _ => {
                let why = if self.gpu.is_none() {
                    "no wgpu renderer: the view cannot be drawn"
                } else {
                    "open a photo and a table that fits it"
                };
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    why,
                    egui::FontId::proportional(14.0),
                    Color32::GRAY,
                );
            }
        }
    }

    fn photo_view(&self, ui: &mut egui::Ui) {
        let Some(photo) = &self.photo else {
            return;
        };
        let (pw, ph) = photo.full.dimensions();
        let rect = fit(
            ui.available_rect_before_wrap(),
            f64::from(pw) / f64::from(ph),
        );
        ui.allocate_rect(rect, Sense::hover());
        let painter = ui.painter_at(rect);
        painter.image(
            photo.texture.id(),
            rect,
            Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            Color32::WHITE,
        );
        let to_screen = |p: nalgebra::Point2<f64>| {
            rect.min
                + Vec2::new(
                    ((p.x + 0.5) / f64::from(pw)) as f32 * rect.width(),
                    ((p.y + 0.5) / f64::from(ph)) as f32 * rect.height(),
                )
        };
        let (Some(ready), Ok(view)) = (&self.ready, views::page_view(&self.settings)) else {
            return;
        };
        let outlines = overlay::Outlines::new(&ready.table, &view);
        for line in outlines.canvas {
            painter.add(egui::Shape::line(
                line.into_iter().map(to_screen).collect(),
                Stroke::new(1.0, Color32::LIGHT_BLUE),
            ));
        }
        for line in outlines.half_fov {
            painter.add(egui::Shape::line(
                line.into_iter().map(to_screen).collect(),
                Stroke::new(2.0, Color32::YELLOW),
            ));
        }
        if let (true, Some(dots)) = (self.show_samples, &self.measured) {
            // The dots left out of the measurement, the cap and direction dots.
            for d in dots {
                let colour = match d.label {
                    DotLabel::Crossing(_) => continue,
                    DotLabel::Unlabelled => Color32::RED,
                    _ => Color32::LIGHT_BLUE,
                };
                painter.circle_stroke(to_screen(d.centre), 5.0, Stroke::new(2.0, colour));
            }
        }
        if let (true, Some(lens)) = (self.show_samples, &self.lens) {
            let scale = overlay::sample_scale(&lens.table, pw, ph);
            for s in lens.table.samples() {
                painter.circle_filled(to_screen(scale(s.pixel)), 2.0, Color32::GREEN);
            }
            for s in lens.table.excluded() {
                painter.circle_stroke(
                    to_screen(scale(s.pixel)),
                    5.0,
                    Stroke::new(2.0, Color32::RED),
                );
            }
        }
    }
}

#[cfg(target_arch = "wasm32")]
impl LutApp {
    /// Writes where the corrected view and the FOV slider are (CSS pixels), which graphics
    /// backend draws and how long the table took to build, as `data-` attributes of the page's body, for the end-to-end test.
    fn publish_layout(&self) {
        let Some(body) = web_sys::window()
            .and_then(|w| w.document())
            .and_then(|d| d.body())
        else {
            return;
        };
        let rect = |r: Option<Rect>| {
            r.map_or(String::new(), |r| {
                format!("{},{},{},{}", r.min.x, r.min.y, r.width(), r.height())
            })
        };
        let backend = self.gpu.as_ref().map_or("none".to_owned(), |g| {
            format!("{:?}", g.adapter.get_info().backend)
        });
        let data = body.dataset();
        let _ = data.set("view", &rect(self.view_rect));
        let _ = data.set("fovSlider", &rect(self.fov_slider_rect));
        let _ = data.set("download", &rect(self.download_rect));
        let _ = data.set("backend", &backend);
        let _ = data.set("fov", &self.settings.fov_deg.to_string());
        let table_ms = self.timings.table.map(|s| format!("{:.1}", s * 1000.0));
        let _ = data.set("tableMs", table_ms.as_deref().unwrap_or(""));
        let _ = data.set(
            "ready",
            if self.ready.is_some() && self.jobs.is_empty() {
                "1"
            } else {
                "0"
            },
        );
        let _ = data.set("error", self.error.as_deref().unwrap_or(""));
    }
}

fn outliers_note(lens: &Lens) -> Option<String> {
    let excluded = lens.table.excluded();
    if excluded.is_empty() {
        return None;
    }
    let lines: Vec<String> = excluded.iter().map(lut_core::Sample::origin).collect();
    Some(format!(
        "{}: {} outlier(s) left out of the table ({}); tick 'sample points' to see them in red",
        lens.name,
        lines.len(),
        lines.join(", ")
    ))
}

fn interpolation_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Nearest => "nearest",
        Interpolation::Bilinear => "bilinear",
        Interpolation::Area => "area (antialiased)",
        _ => "bicubic",
    }
}

fn wrap_180(deg: f64) -> f64 {
    (deg + 180.0).rem_euclid(360.0) - 180.0
}

/// The largest rect of aspect ratio `aspect` (width / height) centred in `outer`.
fn fit(outer: Rect, aspect: f64) -> Rect {
    let aspect = aspect as f32;
    let size = if outer.width() / outer.height().max(1.0) > aspect {
        Vec2::new(outer.height() * aspect, outer.height())
    } else {
        Vec2::new(outer.width(), outer.width() / aspect)
    };
    Rect::from_center_size(outer.center(), size)
}

#[cfg(not(target_arch = "wasm32"))]
fn read_dropped(_ctx: &egui::Context, inbox: &Inbox, name: String, file: egui::DroppedFileHandle) {
    let bytes = file.bytes();
    inbox
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push((name, bytes));
}

#[cfg(target_arch = "wasm32")]
fn read_dropped(ctx: &egui::Context, inbox: &Inbox, name: String, file: egui::DroppedFileHandle) {
    let (ctx, inbox) = (ctx.clone(), inbox.clone());
    wasm_bindgen_futures::spawn_local(async move {
        let bytes = file.bytes_async().await;
        inbox
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((name, bytes));
        ctx.request_repaint();
    });
}

#[cfg(not(target_arch = "wasm32"))]
fn pick_files(_ctx: &egui::Context, inbox: &Inbox) {
    let Some(paths) = rfd::FileDialog::new().pick_files() else {
        return;
    };
    let mut inbox = inbox.lock().unwrap_or_else(|e| e.into_inner());
    for path in paths {
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        inbox.push((name, std::fs::read(&path).map_err(|e| e.to_string())));
    }
}

#[cfg(target_arch = "wasm32")]
fn pick_files(ctx: &egui::Context, inbox: &Inbox) {
    let (ctx, inbox) = (ctx.clone(), inbox.clone());
    wasm_bindgen_futures::spawn_local(async move {
        let Some(files) = rfd::AsyncFileDialog::new().pick_files().await else {
            return;
        };
        for f in files {
            let bytes = f.read().await;
            inbox
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push((f.file_name(), Ok(bytes)));
        }
        ctx.request_repaint();
    });
}

impl eframe::App for LutApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let start = Instant::now();
        if let Some(last) = self.last_frame.replace(start) {
            self.timings.frame = start.duration_since(last).as_secs_f64();
        }
        let ctx = ui.ctx().clone();
        self.receive_files(&ctx);
        if !self.jobs.is_empty() {
            if self.job_shown {
                let job = self.jobs.remove(0);
                self.run_job(&ctx, job);
                self.job_shown = false;
            } else {
                self.job_shown = true;
            }
            ctx.request_repaint();
        }
        egui::Panel::top("controls").show(ui, |ui| self.controls(ui));
        egui::CentralPanel::default().show(ui, |ui| {
            if ctx.input(|i| !i.raw.hovered_files.is_empty()) {
                ui.label("drop a photo, a samples CSV or a .lut table to open it");
            }
            ui.columns(2, |columns| {
                self.corrected_view(&mut columns[0]);
                self.photo_view(&mut columns[1]);
            });
        });
        self.timings.update = start.elapsed().as_secs_f64();
        #[cfg(target_arch = "wasm32")]
        self.publish_layout();
    }
}
