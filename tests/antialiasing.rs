//! Antialiased sampling (`Interpolation::Area`) against the truth: a fine pattern on the sphere,
//! photographed through a known equidistant lens (each photo pixel the exact average of the
//! pattern over it), corrected into views that shrink the photo 3-5x; the truth is the same
//! view rendered from the pattern itself and box-filtered (8x8 points a pixel).

use image::{GrayImage, Luma};
use lut_core::{
    ImageSize, Interpolation, Map, Orientation, OutlierPolicy, Perspective, Ray, RemapOptions,
    Table, TableOptions, View,
    models::{Ideal, IdealProjection, SampleGrid, model_samples},
    remap,
};
use nalgebra::Point2;

/// The photo: 960x960, equidistant with 300 px per radian about its centre.
const PHOTO: u32 = 960;
const FOCAL_PX: f64 = 300.0;
/// The pattern's periods in the photo, pixels (a checkerboard of cosines): one the views below
/// cannot show at all (the truth is its mean), one they show at 2.4 to 4 pixels a period.
const PERIODS_PX: [f64; 2] = [4.0, 12.0];

fn centre() -> f64 {
    (f64::from(PHOTO) - 1.0) / 2.0
}

/// The pattern at a ray: a product of cosines in the azimuthal plane, `period` photo pixels
/// per period (the photo shows it as a grid of that period).
fn pattern(ray: Ray, period: f64) -> f64 {
    let [a, b] = ray.azimuthal();
    let k = std::f64::consts::TAU * FOCAL_PX / period;
    0.5 + 0.5 * (k * a).cos() * (k * b).cos()
}

/// The photo of the pattern: the exact average over each pixel (the pattern is separable in the
/// photo's x and y, and the box average of a cosine is the cosine times a sinc).
fn photo(period: f64) -> GrayImage {
    let t = 1.0 / period;
    let sinc = (std::f64::consts::PI * t).sin() / (std::f64::consts::PI * t);
    let k = std::f64::consts::TAU / period;
    GrayImage::from_fn(PHOTO, PHOTO, |x, y| {
        let (u, v) = (f64::from(x) - centre(), centre() - f64::from(y));
        let value = 0.5 + 0.5 * sinc * sinc * (k * u).cos() * (k * v).cos();
        Luma([(value * 255.0).round() as u8])
    })
}

fn table() -> Table {
    let lens = Ideal::new(
        IdealProjection::Equidistant,
        FOCAL_PX,
        Point2::new(centre(), centre()),
    )
    .unwrap();
    let grid = SampleGrid {
        phi_step_deg: 5.0,
        theta_step_deg: 10.0,
        max_phi_deg: Some(85.0),
    };
    let samples = model_samples(&lens, ImageSize::new(PHOTO, PHOTO), &grid).unwrap();
    let options = TableOptions {
        outliers: OutlierPolicy::Keep,
        ..TableOptions::default()
    };
    Table::from_samples(&samples, &options).unwrap()
}

/// The view rendered from the pattern, each pixel the mean of 8x8 points over it (grey levels).
fn truth(view: &impl View, period: f64) -> Vec<f64> {
    let (w, h) = view.size();
    let mut out = Vec::with_capacity((w * h) as usize);
    for r in 0..h {
        for c in 0..w {
            let mut sum = 0.0;
            for j in 0..8 {
                for i in 0..8 {
                    let p = Point2::new(
                        f64::from(c) + (f64::from(i) + 0.5) / 8.0 - 0.5,
                        f64::from(r) + (f64::from(j) + 0.5) / 8.0 - 0.5,
                    );
                    sum += view.ray(p).map_or(0.0, |ray| pattern(ray, period));
                }
            }
            out.push(sum / 64.0 * 255.0);
        }
    }
    out
}

fn corrected(table: &Table, photo: &GrayImage, view: &Perspective, how: Interpolation) -> Vec<f64> {
    let map = Map::new(table, view, PHOTO, PHOTO).unwrap();
    let options = RemapOptions {
        interpolation: how,
        fill: Luma([0]),
    };
    remap(photo, &map, &options)
        .unwrap()
        .as_raw()
        .iter()
        .map(|&v| f64::from(v))
        .collect()
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// FOV 60 on a 70x70 canvas: 60.6 px per unit of tan(phi), so the view shrinks the photo about
/// 5x at its centre and 3x in its corners.
fn shrinking(yaw_deg: f64) -> Perspective {
    Perspective::with_canvas(35.0, 60.0, 70, 70)
        .unwrap()
        .with_orientation(Orientation {
            yaw_deg,
            ..Orientation::default()
        })
        .unwrap()
}

#[test]
fn area_sampling_removes_the_moire_of_a_shrinking_view() {
    let table = table();
    let view = shrinking(0.0);
    for period in PERIODS_PX {
        let (photo, truth) = (photo(period), truth(&view, period));
        let bilinear_image = corrected(&table, &photo, &view, Interpolation::Bilinear);
        let area_image = corrected(&table, &photo, &view, Interpolation::Area);
        let (bilinear, area) = (rms(&bilinear_image, &truth), rms(&area_image, &truth));
        eprintln!(
            "period {period} px, shrunk 3-5x: RMS from the truth, bilinear {bilinear:.2}, \
             area {area:.2} levels"
        );
        assert!(
            bilinear > 10.0,
            "the pattern should alias under bilinear: {bilinear}"
        );
        assert!(
            area <= bilinear / 3.0,
            "area {area} against bilinear {bilinear}"
        );
        if let Some(dir) = std::env::var_os("LUT_FIGURES") {
            let name = format!("antialiasing-{period}px.png");
            save_figure(
                &std::path::Path::new(&dir).join(name),
                &view,
                [&truth, &bilinear_image, &area_image],
            );
        }
    }
}

/// With `LUT_FIGURES=DIR`: the truth, bilinear and area pictures side by side, each enlarged 4x
/// (README's figure).
fn save_figure(path: &std::path::Path, view: &Perspective, pictures: [&[f64]; 3]) {
    let (w, h) = view.size();
    let figure = GrayImage::from_fn(3 * 4 * w + 8, 4 * h, |x, y| {
        let (panel, x) = (x / (4 * w + 4), x % (4 * w + 4));
        if x >= 4 * w {
            return Luma([255]);
        }
        let v = pictures[panel as usize][((y / 4) * w + x / 4) as usize];
        Luma([v.round().clamp(0.0, 255.0) as u8])
    });
    figure.save(path).unwrap();
}

#[test]
fn area_sampling_reads_the_pyramid_where_the_view_shrinks_more_than_eight_times() {
    // 13.9 px per unit of tan(phi): the photo shrunk 15-22x, read from its pyramid's levels.
    let table = table();
    let view = Perspective::with_canvas(8.0, 60.0, 16, 16).unwrap();
    for period in PERIODS_PX {
        let (photo, truth) = (photo(period), truth(&view, period));
        let bilinear = rms(
            &corrected(&table, &photo, &view, Interpolation::Bilinear),
            &truth,
        );
        let area = rms(
            &corrected(&table, &photo, &view, Interpolation::Area),
            &truth,
        );
        eprintln!(
            "period {period} px, shrunk 15-22x: RMS from the truth, bilinear {bilinear:.2}, \
             area {area:.2} levels"
        );
        assert!(
            area <= bilinear / 3.0,
            "area {area} against bilinear {bilinear}"
        );
    }
}

#[test]
fn area_sampling_is_bilinear_where_the_view_magnifies() {
    let (table, photo) = (table(), photo(PERIODS_PX[0]));
    // 1039 px per unit of tan(phi): every pixel magnifies the photo.
    let view = Perspective::with_canvas(600.0, 60.0, 400, 300).unwrap();
    let bilinear = corrected(&table, &photo, &view, Interpolation::Bilinear);
    let area = corrected(&table, &photo, &view, Interpolation::Area);
    assert!(
        bilinear == area,
        "area sampling differs from bilinear where nothing shrinks"
    );
}

#[test]
fn area_sampling_halves_the_flicker_of_a_turning_view() {
    let period = PERIODS_PX[1];
    let (table, photo) = (table(), photo(period));
    // The error of each frame against its truth, frame after frame of a view turning by a
    // quarter of a degree (the truth carries the motion, so the change of error is the
    // flicker after motion compensation).
    let flicker = |how: Interpolation| {
        let errors: Vec<Vec<f64>> = (0..9)
            .map(|k| {
                let view = shrinking(0.25 * f64::from(k));
                let truth = truth(&view, period);
                corrected(&table, &photo, &view, how)
                    .iter()
                    .zip(&truth)
                    .map(|(a, t)| a - t)
                    .collect()
            })
            .collect();
        let changes: Vec<f64> = errors
            .windows(2)
            .map(|pair| {
                pair[0]
                    .iter()
                    .zip(&pair[1])
                    .map(|(a, b)| (a - b).abs())
                    .sum::<f64>()
                    / pair[0].len() as f64
            })
            .collect();
        changes.iter().sum::<f64>() / changes.len() as f64
    };
    let bilinear = flicker(Interpolation::Bilinear);
    let area = flicker(Interpolation::Area);
    eprintln!("turning view: mean frame-to-frame flicker, bilinear {bilinear:.2}, area {area:.2}");
    assert!(
        area <= bilinear / 2.0,
        "area {area} against bilinear {bilinear}"
    );
}

#[test]
fn lut_undistort_takes_interp_area() {
    let env = crate::util::TestEnv::new();
    env.copy_asset("samyang-12mm/samples.csv", "s.csv");
    env.copy_asset("samyang-12mm/street.jpg", "street.jpg");
    // A thumbnail: the 722x482 photo into 120x90.
    let view = ["--fov", "100", "--radius", "50", "--size", "120x90"];
    let run = |interp: &str, out: &str| {
        env.lut(
            [
                "undistort",
                "s.csv",
                "street.jpg",
                "-o",
                out,
                "--interp",
                interp,
            ]
            .into_iter()
            .chain(view),
        )
    };
    run("area", "area").ok();
    run("bilinear", "bilinear").ok();
    let area = image::open(env.path("area/street.png")).unwrap().to_rgb8();
    let bilinear = image::open(env.path("bilinear/street.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(area.dimensions(), (120, 90));
    assert_ne!(
        area, bilinear,
        "the thumbnail shrinks the photo: area sampling filters it"
    );
}
