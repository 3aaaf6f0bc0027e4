//! The stages of a correction, with criterion: building a table from the FC-E8 samples,
//! building a map for a view, remapping with each sampling method (8-bit gray and RGB), and
//! the whole correction of one photo (map and remap).
//!
//! ```sh
//! cargo bench -p lut-core --bench correction
//! ```
//!
//! The photo is synthetic (a deterministic pattern of the demo photo's size, 722x482), so the
//! benchmarks measure lut-core alone, without decoding.

#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use image::{GrayImage, Luma, Pixel, Rgb, RgbImage};
use lut_core::{
    Image, Interpolation, Map, Perspective, RemapOptions, Samples, Table, TableOptions,
};
use std::hint::black_box;

const FC_E8: &str = include_str!("../../../assets/fc-e8-samples.csv");
const SAMYANG: &str = include_str!("../../../assets/samyang-12mm/samples.csv");

fn samyang() -> Table {
    let samples = Samples::parse(SAMYANG).expect("shipped samples parse");
    Table::from_samples(&samples, &TableOptions::default()).expect("shipped samples build")
}

/// A photo with detail everywhere (so that no sampling method is flattered by flat areas).
fn photo_rgb(width: u32, height: u32) -> RgbImage {
    RgbImage::from_fn(width, height, |x, y| {
        let v = (x * 7 + y * 13) ^ (x * y);
        Rgb([v as u8, (v >> 3) as u8, (x ^ y) as u8])
    })
}

fn table(c: &mut Criterion) {
    let samples = Samples::parse(FC_E8).expect("shipped samples parse");
    c.bench_function("table/fc-e8 (with outlier screening)", |b| {
        b.iter(|| Table::from_samples(black_box(&samples), &TableOptions::default()))
    });
}

fn map(c: &mut Criterion) {
    let table = samyang();
    let mut group = c.benchmark_group("map");
    for (w, h, radius) in [(960u32, 560u32, 360.0), (2400, 1400, 900.0)] {
        let view = Perspective::new(radius, 130.0)
            .and_then(|v| v.with_size(w, h))
            .expect("valid view");
        group.throughput(Throughput::Elements(u64::from(w * h)));
        group.bench_function(BenchmarkId::from_parameter(format!("{w}x{h}")), |b| {
            b.iter(|| Map::new(&table, &view, 722, 482))
        });
    }
    group.finish();
}

fn remap_each<P>(c: &mut Criterion, name: &str, photo: &Image<P>, map: &Map, fill: P)
where
    P: Pixel + Send + Sync,
    P::Subpixel: lut_core::Channel,
{
    let (w, h) = map.size();
    let mut group = c.benchmark_group(format!("remap/{name}"));
    group.throughput(Throughput::Elements(u64::from(w * h)));
    for interpolation in [
        Interpolation::Nearest,
        Interpolation::Bilinear,
        Interpolation::Bicubic,
    ] {
        let options = RemapOptions {
            interpolation,
            fill,
        };
        let mut out = Image::<P>::new(w, h);
        group.bench_function(
            BenchmarkId::from_parameter(format!("{interpolation:?}")),
            |b| b.iter(|| lut_core::remap_into(black_box(photo), map, &options, &mut out)),
        );
    }
    group.finish();
}

fn remap(c: &mut Criterion) {
    let table = samyang();
    let view = Perspective::new(900.0, 130.0)
        .and_then(|v| v.with_size(2400, 1400))
        .expect("valid view");
    let map = Map::new(&table, &view, 722, 482).expect("map builds");
    let rgb = photo_rgb(722, 482);
    let gray: GrayImage = image::DynamicImage::ImageRgb8(rgb.clone()).to_luma8();
    remap_each(c, "rgb8 2400x1400", &rgb, &map, Rgb([0, 0, 0]));
    remap_each(c, "gray8 2400x1400", &gray, &map, Luma([0]));
}

fn whole(c: &mut Criterion) {
    let table = samyang();
    let view = Perspective::new(360.0, 130.0)
        .and_then(|v| v.with_size(960, 560))
        .expect("valid view");
    let photo = photo_rgb(722, 482);
    let options = RemapOptions {
        interpolation: Interpolation::Bilinear,
        fill: Rgb([0, 0, 0]),
    };
    c.bench_function("whole correction/960x560 bilinear (map + remap)", |b| {
        b.iter(|| {
            let map = Map::new(&table, &view, 722, 482).expect("map builds");
            lut_core::remap(black_box(&photo), &map, &options)
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = table, map, remap, whole
}
criterion_main!(benches);
