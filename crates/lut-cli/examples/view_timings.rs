//! Times building the map of each view (perspective called directly and through `&dyn View`,
//! the panoramas, the fisheye view) on the demo table, medians of 5 runs, for `BENCHMARKS.md`:
//!
//! ```sh
//! cargo run --release -p lut-cli --example view_timings
//! ```

#![allow(clippy::print_stdout)]

use lut_core::{
    Cylindrical, Equirectangular, Fisheye, IdealProjection, Map, Perspective, Samples, Table,
    TableOptions, View,
};
use std::time::Instant;

const RUNS: usize = 5;

/// The median time of `RUNS` calls of `f`, seconds.
fn median_time<T>(mut f: impl FnMut() -> T) -> f64 {
    let mut times: Vec<f64> = (0..RUNS)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(f());
            start.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[RUNS / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/samyang-12mm");
    let samples = Samples::parse(&std::fs::read_to_string(root.join("samples.csv"))?)?;
    let table = Table::from_samples(&samples, &TableOptions::default())?;
    let (pw, ph) = image::image_dimensions(root.join("street.jpg"))?;
    let perspective = Perspective::new(360.0, 130.0)?.with_size(960, 560)?;
    let t = median_time(|| Map::new(&table, &perspective, pw, ph));
    println!(
        "perspective 960x560, generic: {t:.3} s ({:.2} Mpx/s)",
        0.5376 / t
    );
    let views: Vec<(&str, Box<dyn View>)> = vec![
        ("perspective 960x560, &dyn View", Box::new(perspective)),
        (
            "cylindrical 960x560",
            Box::new(Cylindrical::with_canvas(180.0, 100.0, 960, 560)?),
        ),
        (
            "equirectangular 960x560",
            Box::new(Equirectangular::with_canvas(180.0, 105.0, 960, 560)?),
        ),
        (
            "equidistant fisheye 733x733",
            Box::new(Fisheye::new(IdealProjection::Equidistant, 366.5, 180.0)?),
        ),
    ];
    for (name, view) in &views {
        let (w, h) = view.size();
        let mpx = f64::from(w * h) / 1e6;
        let t = median_time(|| Map::new(&table, view.as_ref(), pw, ph));
        println!("{name}: {t:.3} s ({:.2} Mpx/s)", mpx / t);
    }
    Ok(())
}
