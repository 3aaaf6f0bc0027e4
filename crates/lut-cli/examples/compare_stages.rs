//! lut's side of `bench/compare.sh`: times the stages of one correction in-process and prints
//! the medians as JSON, so that the script can set them beside OpenCV's.
//!
//! ```sh
//! cargo run --release -p lut-cli --example compare_stages -- SAMPLES PHOTO FOV WxH RUNS OUT.png
//! ```
//!
//! Stages: building the map for the view (`map`), remapping with it (`remap_nearest`,
//! `remap_bilinear`) and both together for one photo (`whole`: map + bilinear remap). The
//! bilinear output is written to OUT.png for the agreement check. With `LUT_BENCH_GPU=1`,
//! also `remap_gpu` (`GpuRemapper`, bilinear, uploads and read-back included) and the
//! adapter's name.

#![allow(clippy::print_stdout)]

use lut_core::{Interpolation, Map, Perspective, RemapOptions, Samples, Table, TableOptions};
use std::time::Instant;

fn median_time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let start = Instant::now();
        last = Some(f());
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    (times[runs / 2], last.expect("at least one run"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [samples, photo, fov, size, runs, out] = &args[..] else {
        return Err("usage: compare_stages SAMPLES PHOTO FOV WxH RUNS OUT.png".into());
    };
    let fov: f64 = fov.parse()?;
    let (w, h) = size.split_once('x').ok_or("size is WxH")?;
    let (w, h): (u32, u32) = (w.parse()?, h.parse()?);
    let runs: usize = runs.parse()?;
    let samples = Samples::parse(&std::fs::read_to_string(samples)?)?;
    let table = Table::from_samples(
        &samples,
        &TableOptions {
            outliers: lut_core::OutlierPolicy::Keep,
            ..TableOptions::default()
        },
    )?;
    let photo = image::open(photo)?.to_rgb8();
    let (pw, ph) = photo.dimensions();
    let view = Perspective::with_canvas(f64::from(w) / 2.0, fov, w, h)?;
    let (map_s, map) = median_time(runs, || Map::new(&table, &view, pw, ph));
    let map = map?;
    let options = |interpolation| RemapOptions {
        interpolation,
        fill: image::Rgb([0, 0, 0]),
    };
    let mut output = image::RgbImage::new(w, h);
    let (nearest_s, _) = median_time(runs, || {
        lut_core::remap_into(&photo, &map, &options(Interpolation::Nearest), &mut output)
    });
    let (bilinear_s, _) = median_time(runs, || {
        lut_core::remap_into(&photo, &map, &options(Interpolation::Bilinear), &mut output)
    });
    output.save(out)?;
    let (area_s, _) = median_time(runs, || {
        lut_core::remap_into(&photo, &map, &options(Interpolation::Area), &mut output)
    });
    let (whole_s, _) = median_time(runs, || -> Result<_, lut_core::Error> {
        let map = Map::new(&table, &view, pw, ph)?;
        lut_core::remap(&photo, &map, &options(Interpolation::Bilinear))
    });
    // With LUT_BENCH_GPU set: the GPU's bilinear remap too, uploads and read-back included.
    let gpu = match std::env::var_os("LUT_BENCH_GPU") {
        Some(_) => {
            let gpu = lut_core::GpuRemapper::new()?;
            let (s, result) = median_time(runs, || {
                gpu.remap(&photo, &map, &options(Interpolation::Bilinear))
            });
            result?;
            format!(", \"remap_gpu\": {s}, \"gpu\": {:?}", gpu.adapter_name())
        }
        None => String::new(),
    };
    println!(
        "{{\"map\": {map_s}, \"remap_nearest\": {nearest_s}, \"remap_bilinear\": {bilinear_s}, \"remap_area\": {area_s}, \"whole\": {whole_s}{gpu}}}"
    );
    Ok(())
}
