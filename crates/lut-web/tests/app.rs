//! The app driven by egui_kittest and drawn by wgpu (lavapipe on machines without a GPU):
//! the corrected view is the GPU's picture of what lut-core computes, follows the FOV slider,
//! and bad files give the CLI's error text in the page.

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use lut_core::{IdealProjection, ViewKind};
use lut_web::{Demo, LutApp};
use std::path::{Path, PathBuf};

fn harness() -> Harness<'static, LutApp> {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(1400.0, 800.0))
        .wgpu()
        .build_eframe(|cc| LutApp::new(cc));
    harness.run_ok();
    harness
}

/// The corrected view's pixels as rendered.
fn view_pixels(harness: &mut Harness<'_, LutApp>) -> image::RgbImage {
    let screen = harness.render().expect("the harness renders");
    let rect = harness.state().view_rect().expect("the view was laid out");
    // Leave the anti-aliased rim out.
    let (x, y) = (rect.min.x.ceil() as u32 + 1, rect.min.y.ceil() as u32 + 1);
    let (w, h) = (
        rect.width().floor() as u32 - 2,
        rect.height().floor() as u32 - 2,
    );
    image::DynamicImage::ImageRgba8(image::imageops::crop_imm(&screen, x, y, w, h).to_image())
        .to_rgb8()
}

fn luminance_spread(img: &image::RgbImage) -> f64 {
    let lum: Vec<f64> = img
        .pixels()
        .map(|p| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]))
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    (lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64).sqrt()
}

fn mean_difference(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: f64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| f64::from(x.abs_diff(*y)))
        .sum();
    sum / a.as_raw().len() as f64
}

/// What lut-core's CPU path (the downloaded PNG) gives, scaled to the view's size on screen.
fn cpu_picture(harness: &Harness<'_, LutApp>, size: (u32, u32)) -> image::RgbImage {
    let png = harness
        .state()
        .corrected_png()
        .expect("the CPU path corrects");
    let full = image::load_from_memory(&png).expect("a PNG").to_rgb8();
    image::imageops::resize(&full, size.0, size.1, image::imageops::FilterType::Triangle)
}

#[test]
fn opens_with_the_street_photo_corrected_like_the_cpu_path() {
    let mut harness = harness();
    assert!(harness.state().is_ready());
    assert_eq!(harness.state().error(), None);
    let gpu = view_pixels(&mut harness);
    let spread = luminance_spread(&gpu);
    assert!(
        spread > 20.0,
        "the view looks blank (luminance spread {spread:.1})"
    );
    let cpu = cpu_picture(&harness, gpu.dimensions());
    let d = mean_difference(&gpu, &cpu);
    assert!(
        d < 6.0,
        "GPU view and CPU correction differ by {d:.2} levels on average"
    );
}

#[test]
fn moving_the_fov_slider_changes_the_corrected_image() {
    let mut harness = harness();
    let before = view_pixels(&mut harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "FOV (deg)")
        .set_value_accesskit(90.0);
    harness.run_ok();
    assert_eq!(harness.state().settings.fov_deg, 90.0);
    let after = view_pixels(&mut harness);
    let d = mean_difference(&before, &after);
    assert!(
        d > 10.0,
        "FOV 130 -> 90 changed the view by only {d:.2} levels on average"
    );
    // And the new picture is still lut-core's.
    let cpu = cpu_picture(&harness, after.dimensions());
    let d = mean_difference(&after, &cpu);
    assert!(
        d < 6.0,
        "GPU view and CPU correction differ by {d:.2} levels at FOV 90"
    );
}

#[derive(Debug)]
struct Dropped {
    path: PathBuf,
    bytes: Vec<u8>,
}

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.path
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        Ok(self.bytes.clone())
    }
}

fn drop_file(harness: &mut Harness<'_, LutApp>, name: &str, bytes: Vec<u8>) {
    harness
        .input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped {
            path: PathBuf::from(name),
            bytes,
        }));
    harness.run_ok();
}

#[test]
fn a_bad_samples_file_shows_the_error_and_keeps_the_view() {
    let mut harness = harness();
    let bad = b"# image: 722x482\nphi_deg,theta_deg,x,y\n10,20,300,200\n10,abc,1,2\n".to_vec();
    drop_file(&mut harness, "bad-samples.csv", bad);
    let error = harness
        .state()
        .error()
        .expect("an error is shown")
        .to_owned();
    assert!(error.starts_with("bad-samples.csv: line 4"), "{error}");
    assert!(error.contains("'abc'"), "{error}");
    harness.get_by_label_contains("bad-samples.csv: line 4");
    // The last good correction stays on screen.
    assert!(harness.state().is_ready());
    let spread = luminance_spread(&view_pixels(&mut harness));
    assert!(
        spread > 20.0,
        "the view went blank (luminance spread {spread:.1})"
    );
}

#[test]
fn a_photo_of_another_aspect_ratio_is_refused_with_the_cli_message() {
    let mut harness = harness();
    let mut png = Vec::new();
    image::RgbImage::new(400, 400)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    drop_file(&mut harness, "square.png", png);
    let error = harness
        .state()
        .error()
        .expect("an error is shown")
        .to_owned();
    assert!(error.contains("the image is 400x400"), "{error}");
    assert!(error.contains("same aspect ratio"), "{error}");
    harness.get_by_label_contains("the image is 400x400");
    assert!(!harness.state().is_ready());
}

#[test]
fn the_fc_e8_demo_shows_its_three_outliers() {
    let mut harness = harness();
    harness.get_by_label("demo").click();
    harness.run_ok();
    harness.get_by_label(Demo::FcE8.label()).click();
    harness.run_ok();
    assert!(harness.state().is_ready());
    harness.get_by_label_contains("3 outlier(s) left out");
    let spread = luminance_spread(&view_pixels(&mut harness));
    assert!(
        spread > 20.0,
        "the FC-E8 view looks blank (luminance spread {spread:.1})"
    );
}

#[test]
fn the_view_menu_draws_every_view_like_the_cpu_path() {
    let mut harness = harness();
    let perspective = view_pixels(&mut harness);
    // Through the menu, as a user picks it.
    harness.get_by_label("view").click();
    harness.run_ok();
    harness
        .get_by_label(lut_web::views::label(ViewKind::Cylindrical))
        .click();
    harness.run_ok();
    assert_eq!(harness.state().settings.kind, ViewKind::Cylindrical);
    // Then each kind at a FOV only it can show (the Samyang sees about 180 degrees).
    for (kind, fov) in [
        (ViewKind::Cylindrical, 200.0),
        (ViewKind::Equirectangular, 190.0),
        (ViewKind::Fisheye(IdealProjection::Equidistant), 185.0),
        (ViewKind::Fisheye(IdealProjection::Equisolid), 185.0),
        (ViewKind::Fisheye(IdealProjection::Stereographic), 185.0),
        (ViewKind::Fisheye(IdealProjection::Orthographic), 180.0),
    ] {
        let settings = &mut harness.state_mut().settings;
        settings.kind = kind;
        settings.fov_deg = fov;
        harness.run_ok();
        assert_eq!(harness.state().error(), None, "{kind:?}");
        let gpu = view_pixels(&mut harness);
        let spread = luminance_spread(&gpu);
        assert!(spread > 20.0, "{kind:?} looks blank (spread {spread:.1})");
        let cpu = cpu_picture(&harness, gpu.dimensions());
        let d = mean_difference(&gpu, &cpu);
        assert!(
            d < 6.0,
            "{kind:?}: GPU view and CPU correction differ by {d:.2} levels on average"
        );
        let d = mean_difference(&gpu, &perspective);
        assert!(
            d > 10.0,
            "{kind:?} looks like the perspective view ({d:.2})"
        );
    }
}

#[test]
fn area_sampling_draws_like_the_cpu_path() {
    let mut harness = harness();
    // A view drawn small: the photo is shrunk and area sampling filters it.
    let app = harness.state_mut();
    app.interpolation = lut_core::Interpolation::Area;
    app.settings.radius_px = 60.0;
    harness.run_ok();
    assert_eq!(harness.state().error(), None);
    let gpu = view_pixels(&mut harness);
    let cpu = cpu_picture(&harness, gpu.dimensions());
    let d = mean_difference(&gpu, &cpu);
    assert!(
        d < 6.0,
        "area: GPU view and CPU correction differ by {d:.2} levels on average"
    );
    assert!(luminance_spread(&gpu) > 20.0, "the area view looks blank");
    // Bilinear draws the same view with its moire: further from the CPU's area picture.
    harness.state_mut().interpolation = lut_core::Interpolation::Bilinear;
    harness.run_ok();
    let bilinear = view_pixels(&mut harness);
    let from_bilinear = mean_difference(&bilinear, &cpu);
    assert!(
        from_bilinear > d,
        "bilinear {from_bilinear:.2}, area {d:.2}"
    );
}

/// A photo of the target through a Kannala-Brandt lens, rendered by lut-core's rig, as PNG.
fn target_photo(width: u32, height: u32) -> Vec<u8> {
    use lut_core::models::{Intrinsics, KannalaBrandt};
    let lens = KannalaBrandt::new(
        Intrinsics::new(
            0.27 * f64::from(height),
            0.27 * f64::from(height),
            f64::from(width) / 2.0,
            f64::from(height) / 2.0,
        ),
        [0.02, -0.003, 0.0004, -0.00003],
    )
    .unwrap();
    let target = lut_core::target::Target::new(Default::default()).unwrap();
    let photo = lut_core::rig::Rig::new(target)
        .render(&lens, width, height, 2)
        .unwrap();
    let grey = image::GrayImage::from_fn(width, height, |x, y| {
        image::Luma([(255.0 * photo.get_pixel(x, y)[0].powf(1.0 / 2.2)).round() as u8])
    });
    let mut png = Vec::new();
    grey.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    png
}

#[test]
fn a_target_photo_is_measured_into_the_table_that_corrects_it() {
    let mut harness = harness();
    harness.get_by_label("measure target photos").click();
    harness.run_ok();
    assert!(harness.state().measure_photos);
    drop_file(&mut harness, "target.png", target_photo(960, 720));
    assert_eq!(harness.state().error(), None);
    assert!(harness.state().is_ready());
    let notice = harness.state().notice().expect("a notice").to_owned();
    assert!(
        notice.starts_with("measured 216 crossings and the end-cap dot in target.png"),
        "{notice}"
    );
    harness.get_by_label_contains("target.png (measured): 217 samples");
    let spread = luminance_spread(&view_pixels(&mut harness));
    assert!(
        spread > 20.0,
        "the corrected target looks blank ({spread:.1})"
    );

    // The grid of another sheet: the page says what the photo shows instead.
    harness.state_mut().target_grid.theta_step_deg = 20.0;
    drop_file(&mut harness, "target.png", target_photo(960, 720));
    let error = harness.state().error().expect("an error").to_owned();
    assert!(
        error.contains("no dot is ringed by 18 evenly spread dots"),
        "{error}"
    );
    assert!(
        error.contains("the photo shows rings of 24 dots"),
        "{error}"
    );
    harness.state_mut().target_grid.theta_step_deg = 25.0;
    drop_file(&mut harness, "target.png", target_photo(960, 720));
    let error = harness.state().error().expect("an error").to_owned();
    assert!(
        error.starts_with("the target's grid: theta step 25 deg"),
        "{error}"
    );
    harness.state_mut().target_grid = lut_web::TargetGrid::default();
    assert!(harness.state().is_ready());

    // A photo that is not of the target says why, and the measured view stays.
    let mut png = Vec::new();
    image::RgbImage::from_pixel(960, 720, image::Rgb([200, 200, 200]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    drop_file(&mut harness, "grey.png", png);
    let error = harness.state().error().expect("an error").to_owned();
    assert!(
        error.starts_with("grey.png: only 0 dark round dots found"),
        "{error}"
    );
    assert!(harness.state().is_ready());
}
