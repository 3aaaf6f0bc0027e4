//! A turning virtual camera: 30 frames of a 1920x1080 perspective view (FOV 100) sweeping its
//! yaw from -30 to +30 degrees over one photo, map and bilinear remap per frame, on the CPU
//! (`Map::new` + `remap`) and on the GPU (`GpuCorrector`, the table uploaded once, uploads of
//! the photo and read-back of each frame included). Prints the median time per frame of each
//! and the adapter's name as JSON.
//!
//! ```sh
//! cargo run --release -p lut-cli --example gpu_sweep -- SAMPLES PHOTO
//! ```

#![allow(clippy::print_stdout)]

use lut_core::{
    GpuRemapper, Interpolation, Map, Orientation, Perspective, RemapOptions, Samples, Table,
    TableOptions,
};
use std::time::Instant;

const FRAMES: u32 = 30;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [samples, photo] = &args[..] else {
        return Err("usage: gpu_sweep SAMPLES PHOTO".into());
    };
    let samples = Samples::parse(&std::fs::read_to_string(samples)?)?;
    let table = Table::from_samples(&samples, &TableOptions::default())?;
    let photo = image::open(photo)?.to_rgb8();
    let (pw, ph) = photo.dimensions();
    let view = |frame: u32| -> Result<Perspective, lut_core::Error> {
        let yaw_deg = -30.0 + 60.0 * f64::from(frame) / f64::from(FRAMES - 1);
        Perspective::with_canvas(960.0, 100.0, 1920, 1080)?.with_orientation(Orientation {
            yaw_deg,
            ..Orientation::default()
        })
    };
    let options = RemapOptions {
        interpolation: Interpolation::Bilinear,
        fill: image::Rgb([0, 0, 0]),
    };
    let median = |mut times: Vec<f64>| {
        times.sort_by(f64::total_cmp);
        times[times.len() / 2]
    };
    let mut cpu = Vec::new();
    for frame in 0..FRAMES {
        let start = Instant::now();
        let map = Map::new(&table, &view(frame)?, pw, ph)?;
        lut_core::remap(&photo, &map, &options)?;
        cpu.push(start.elapsed().as_secs_f64());
    }
    let gpu = GpuRemapper::new()?;
    let corrector = gpu.corrector(&table, pw, ph)?;
    let mut on_gpu = Vec::new();
    for frame in 0..FRAMES {
        let start = Instant::now();
        corrector.correct(&photo, &view(frame)?, &options)?;
        on_gpu.push(start.elapsed().as_secs_f64());
    }
    println!(
        "{{\"frames\": {FRAMES}, \"cpu_frame\": {}, \"gpu_frame\": {}, \"gpu\": {:?}}}",
        median(cpu),
        median(on_gpu),
        gpu.adapter_name()
    );
    Ok(())
}
