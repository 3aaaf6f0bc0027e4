//! `GpuRemapper` (the `gpu` feature) against the CPU's `remap`: the same pictures within one
//! grey level, for every sampling method and 8-bit pixel type, on whatever adapter wgpu finds
//! (Mesa's lavapipe on machines without a GPU). Skipped, saying why, only where no adapter can
//! be opened at all, and never when `LUT_REQUIRE_TEST_TOOLS` is set (as in CI).
#![cfg(feature = "gpu")]
#![allow(clippy::print_stderr)]

use image::{Luma, LumaA, Pixel, Rgb, Rgba};
use lut_core::{
    GpuRemapper, Image, Interpolation, Map, Orientation, Perspective, RemapOptions, Samples, Table,
    TableOptions,
};
use std::sync::OnceLock;

/// The photo's side, pixels.
const PHOTO: u32 = 601;

fn gpu() -> Option<&'static GpuRemapper> {
    static GPU: OnceLock<Option<GpuRemapper>> = OnceLock::new();
    GPU.get_or_init(|| match GpuRemapper::new() {
        Ok(gpu) => {
            eprintln!("GPU tests on {}", gpu.adapter_name());
            Some(gpu)
        }
        Err(e) if std::env::var_os("LUT_REQUIRE_TEST_TOOLS").is_some() => {
            panic!("LUT_REQUIRE_TEST_TOOLS is set but {e}")
        }
        Err(e) => {
            eprintln!("skipping the GPU tests: {e}");
            None
        }
    })
    .as_ref()
}

/// The FC-E8 table and a map of a turned view that also looks past the lens' coverage, so
/// that some pixels show the fill; odd sizes, so that neither the photo's bytes nor the
/// output's pixels come in whole words or groups of four.
fn map() -> Map {
    let text = include_str!("../../../assets/fc-e8-samples.csv");
    let samples = Samples::parse(text).unwrap();
    let options = TableOptions {
        max_phi_deg: Some(91.5),
        ..TableOptions::default()
    };
    let table = Table::from_samples(&samples, &options).unwrap();
    let view = Perspective::with_canvas(300.0, 130.0, 641, 399)
        .unwrap()
        .with_orientation(Orientation {
            yaw_deg: 35.0,
            pitch_deg: 10.0,
            roll_deg: 5.0,
        })
        .unwrap();
    Map::new(&table, &view, PHOTO, PHOTO).unwrap()
}

/// A photo with detail at every scale: rings, a checkerboard and noise, per channel.
fn photo<P: Pixel<Subpixel = u8>>() -> Image<P> {
    Image::<P>::from_fn(PHOTO, PHOTO, |x, y| {
        let channels: Vec<u8> = (0..u32::from(P::CHANNEL_COUNT))
            .map(|k| {
                let (dx, dy) = (f64::from(x) - 300.0, f64::from(y) - 300.0);
                let rings = (dx.hypot(dy) / (3.0 + f64::from(k))).sin() * 60.0;
                let check = if (x / 7 + y / 11 + k) % 2 == 0 {
                    40.0
                } else {
                    -40.0
                };
                let noise = f64::from((x * 31 + y * 17 + k * 7).wrapping_mul(2_654_435_761) >> 27);
                (128.0 + rings + check + noise).clamp(0.0, 255.0) as u8
            })
            .collect();
        *P::from_slice(&channels)
    })
}

/// The largest difference of any channel, and the share of channel values that differ.
fn compare<P: Pixel<Subpixel = u8>>(a: &Image<P>, b: &Image<P>) -> (u8, f64) {
    assert_eq!(a.dimensions(), b.dimensions());
    let diffs: Vec<u8> = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y))
        .collect();
    let differ = diffs.iter().filter(|&&d| d > 0).count();
    (
        diffs.iter().copied().max().unwrap_or(0),
        differ as f64 / diffs.len() as f64,
    )
}

fn check<P>(gpu: &GpuRemapper, map: &Map, fill: P)
where
    P: Pixel<Subpixel = u8> + Send + Sync + std::fmt::Debug,
{
    let photo = photo::<P>();
    for interpolation in [
        Interpolation::Nearest,
        Interpolation::Bilinear,
        Interpolation::Bicubic,
    ] {
        let options = RemapOptions {
            interpolation,
            fill,
        };
        let cpu = lut_core::remap(&photo, map, &options).unwrap();
        let on_gpu = gpu.remap(&photo, map, &options).unwrap();
        let (max, share) = compare(&cpu, &on_gpu);
        let what = format!("{interpolation:?}, {} channel(s)", P::CHANNEL_COUNT);
        assert!(max <= 1, "{what}: the GPU differs by up to {max} levels");
        // Nearest and the fixed-point bilinear are the same integer arithmetic on both; only
        // floating-point sums (bicubic, the photo's edge) may round the other way.
        let allowed = if interpolation == Interpolation::Bicubic {
            1e-3
        } else {
            1e-5
        };
        assert!(share <= allowed, "{what}: {share} of the values differ");
        // The fill is where the CPU puts it.
        let filled = |img: &Image<P>| {
            img.pixels()
                .filter(|p| p.channels() == fill.channels())
                .count()
        };
        assert!(
            filled(&cpu) > 1000,
            "{what}: the view should look past the lens"
        );
        assert_eq!(filled(&cpu), filled(&on_gpu), "{what}");
    }
}

#[test]
fn the_gpu_remaps_like_the_cpu_for_every_method_and_pixel_type() {
    let Some(gpu) = gpu() else { return };
    let map = map();
    check(gpu, &map, Rgb([255, 0, 255]));
    check(gpu, &map, Rgba([1, 2, 3, 4]));
    check(gpu, &map, Luma([77]));
    check(gpu, &map, LumaA([5, 200]));
}

#[test]
fn a_photo_of_another_size_is_refused() {
    let Some(gpu) = gpu() else { return };
    let map = map();
    let small = image::RgbImage::new(300, 300);
    let options = RemapOptions {
        interpolation: Interpolation::Bilinear,
        fill: Rgb([0, 0, 0]),
    };
    let e = gpu.remap(&small, &map, &options).unwrap_err().to_string();
    assert_eq!(e, "the photo is 300x300 but the map was built for 601x601");
    // A map of no pixels gives an empty image, as on the CPU.
    let empty = Map::from_fn(0, 5, PHOTO, PHOTO, |_, _| None);
    let photo = photo::<Rgb<u8>>();
    let out = gpu.remap(&photo, &empty, &options).unwrap();
    assert_eq!(out.dimensions(), (0, 5));
    assert_eq!(
        lut_core::remap(&photo, &empty, &options)
            .unwrap()
            .dimensions(),
        (0, 5)
    );
}

/// Every view kind the shaders know, on a 1200x1200 photo of the FC-E8 and a 1444x964 photo of
/// the Samyang (and a folding model's): `GpuCorrector`'s map (the table evaluated in `f32` at every pixel) against
/// `Map::new` on the CPU, and its corrected picture against `remap` through that map.
#[test]
fn the_gpu_maps_and_corrects_every_view_like_the_cpu() {
    use lut_core::{Cylindrical, Equirectangular, Fisheye, IdealProjection, Mask, View};
    let Some(gpu) = gpu() else { return };
    let turned = Orientation {
        yaw_deg: 25.0,
        pitch_deg: -10.0,
        roll_deg: 7.0,
    };
    let views: Vec<(&str, Box<dyn View>)> = vec![
        (
            "perspective",
            Box::new(Perspective::with_canvas(300.0, 120.0, 641, 399).unwrap()),
        ),
        (
            "masked turned perspective",
            Box::new(
                Perspective::new(150.0, 100.0)
                    .unwrap()
                    .with_mask(Mask::Circle)
                    .with_orientation(turned)
                    .unwrap(),
            ),
        ),
        (
            "cylindrical",
            Box::new(Cylindrical::filling(200.0, 700, 300).unwrap()),
        ),
        (
            "turned equirectangular",
            Box::new(
                Equirectangular::filling(360.0, 720, 360)
                    .unwrap()
                    .with_orientation(turned)
                    .unwrap(),
            ),
        ),
        (
            "equidistant fisheye",
            Box::new(Fisheye::new(IdealProjection::Equidistant, 250.0, 185.0).unwrap()),
        ),
        (
            "equisolid fisheye",
            Box::new(Fisheye::new(IdealProjection::Equisolid, 200.0, 160.0).unwrap()),
        ),
        (
            "stereographic fisheye",
            Box::new(Fisheye::new(IdealProjection::Stereographic, 200.0, 190.0).unwrap()),
        ),
        (
            "turned orthographic fisheye",
            Box::new(
                Fisheye::new(IdealProjection::Orthographic, 200.0, 180.0)
                    .unwrap()
                    .with_orientation(turned)
                    .unwrap(),
            ),
        ),
    ];
    let fc_e8 = include_str!("../../../assets/fc-e8-samples.csv");
    let samyang = include_str!("../../../assets/samyang-12mm/samples.csv");
    // And a pinhole calibration that folds back at 58-62 degrees, by azimuth: the shader keeps
    // to the table's limit by azimuth.
    let folding = lut_core::models::OpenCvPinhole::new(
        lut_core::models::Intrinsics::new(300.0, 300.0, 999.5, 999.5),
        [-0.12, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.01, -0.02],
        [0.0; 4],
    )
    .unwrap();
    let folding = lut_core::models::model_samples(
        &folding,
        lut_core::ImageSize::new(2000, 2000),
        &lut_core::models::SampleGrid::default(),
    )
    .unwrap();
    assert!(folding.phi_limit().unwrap().degrees().len() > 1);
    for (samples, (pw, ph)) in [
        (Samples::parse(fc_e8).unwrap(), (1200, 1200)),
        (Samples::parse(samyang).unwrap(), (1444, 964)),
        (folding, (1000, 1000)),
    ] {
        let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
        let corrector = gpu.corrector(&table, pw, ph).unwrap();
        let photo = Image::<Rgb<u8>>::from_fn(pw, ph, |x, y| {
            let v = |k: u32| ((x * (3 + k) + y * (5 + 2 * k)) % 251) as u8;
            Rgb([v(0), v(1), v(2)])
        });
        for (name, view) in &views {
            let cpu = Map::new(&table, view, pw, ph).unwrap();
            let on_gpu = corrector.map(view).unwrap();
            let (w, h) = cpu.size();
            let (mut worst, mut mismatched, mut covered) = (0f32, 0usize, 0usize);
            let mut disagree = Vec::new();
            for r in 0..h {
                for c in 0..w {
                    match (cpu.get(c, r), on_gpu.get(c, r)) {
                        (Some(a), Some(b)) => {
                            covered += 1;
                            worst = worst.max((a - b).norm());
                        }
                        (None, None) => {}
                        _ => {
                            mismatched += 1;
                            disagree.push((c, r));
                        }
                    }
                }
            }
            eprintln!("{name}: GPU map within {worst:.4} px, {mismatched} of {covered} disagree");
            assert!(covered > 10_000, "{name}: {covered}");
            assert!(worst < 0.02, "{name}: {worst} px");
            // Only at the coverage's edge can f32 and f64 disagree on whether a ray is covered.
            assert!(
                mismatched * 1000 <= covered,
                "{name}: {mismatched} of {covered}"
            );
            let options = RemapOptions {
                interpolation: Interpolation::Bilinear,
                fill: Rgb([0, 0, 0]),
            };
            let mut expected = lut_core::remap(&photo, &cpu, &options).unwrap();
            let mut got = corrector.correct(&photo, view, &options).unwrap();
            // Where the maps disagree on coverage one picture has the fill: not compared.
            for &(c, r) in &disagree {
                got.put_pixel(c, r, Rgb([0, 0, 0]));
                expected.put_pixel(c, r, Rgb([0, 0, 0]));
            }
            let (largest, share) = compare(&expected, &got);
            eprintln!("{name}: pictures differ by at most {largest}, in {share:.2e} of values");
            // The photo changes by up to 13 levels a pixel, so a position a few thousandths of
            // a pixel away changes a value by one level now and then, never by more than two.
            assert!(largest <= 2 && share < 0.02, "{name}: {largest}, {share}");
        }
    }
    // A photo of another size than the corrector's is refused.
    let table =
        Table::from_samples(&Samples::parse(fc_e8).unwrap(), &TableOptions::default()).unwrap();
    let corrector = gpu.corrector(&table, 400, 400).unwrap();
    let e = corrector
        .correct(
            &Image::<Rgb<u8>>::new(800, 800),
            &Perspective::new(100.0, 90.0).unwrap(),
            &RemapOptions {
                interpolation: Interpolation::Nearest,
                fill: Rgb([0, 0, 0]),
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("800x800"), "{e}");
}

/// Area sampling on the GPU against the CPU's: through a CPU map (`GpuRemapper::remap`) and
/// from the table (`GpuCorrector`), on views that shrink the photo 2-6x and 10-30x (the
/// pyramid's levels).
#[test]
fn the_gpu_filters_like_the_cpu_in_area_sampling() {
    let Some(gpu) = gpu() else { return };
    let text = include_str!("../../../assets/fc-e8-samples.csv");
    let table =
        Table::from_samples(&Samples::parse(text).unwrap(), &TableOptions::default()).unwrap();
    let photo = photo::<Rgb<u8>>();
    let options = RemapOptions {
        interpolation: Interpolation::Area,
        fill: Rgb([0, 0, 0]),
    };
    let corrector = gpu.corrector(&table, PHOTO, PHOTO).unwrap();
    for (name, view) in [
        (
            "2-6x",
            Perspective::with_canvas(40.0, 120.0, 97, 71).unwrap(),
        ),
        (
            "10-30x",
            Perspective::with_canvas(8.0, 120.0, 19, 15).unwrap(),
        ),
    ] {
        let map = Map::new(&table, &view, PHOTO, PHOTO).unwrap();
        let cpu = lut_core::remap(&photo, &map, &options).unwrap();
        let bilinear = lut_core::remap(
            &photo,
            &map,
            &RemapOptions {
                interpolation: Interpolation::Bilinear,
                ..options
            },
        )
        .unwrap();
        assert!(
            compare(&cpu, &bilinear).1 > 0.5,
            "{name}: the view should shrink"
        );
        let through_map = gpu.remap(&photo, &map, &options).unwrap();
        let (max, share) = compare(&cpu, &through_map);
        eprintln!("area {name}, through the map: up to {max} levels apart, in {share:.2e}");
        assert!(max <= 1 && share <= 1e-3, "{name}: {max} levels, {share}");
        // From the table the positions differ by thousandths of a pixel, and so do the
        // footprints: a pixel at the threshold may be filtered on one side only.
        let from_table = corrector.correct(&photo, &view, &options).unwrap();
        let (max, share) = compare(&cpu, &from_table);
        eprintln!("area {name}, from the table: up to {max} levels apart, in {share:.2e}");
        assert!(max <= 2 && share <= 1e-2, "{name}: {max} levels, {share}");
    }
}
