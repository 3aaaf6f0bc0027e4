//! Times the stages of one correction in-process (building the map, remapping with each
//! sampling method, encoding PNG), medians of 5 runs, for `BENCHMARKS.md`:
//!
//! ```sh
//! cargo run --release -p lut-cli --example stage_timings
//! ```

#![allow(clippy::print_stdout)]

use lut_core::{Interpolation, Map, Perspective, RemapOptions, Samples, Table, TableOptions};
use std::time::Instant;

const RUNS: usize = 5;

/// The median time of `RUNS` calls of `f`, seconds, and its last result.
fn median_time<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::with_capacity(RUNS);
    let mut last = None;
    for _ in 0..RUNS {
        let start = Instant::now();
        last = Some(f());
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    (times[RUNS / 2], last.expect("RUNS > 0"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/samyang-12mm");
    let samples = Samples::parse(&std::fs::read_to_string(root.join("samples.csv"))?)?;
    let (t, table) = median_time(|| Table::from_samples(&samples, &TableOptions::default()));
    let table = table?;
    println!("table from {} samples: {t:.3} s", samples.len());
    let photo = image::open(root.join("street.jpg"))?.to_rgb8();
    for (w, h, radius) in [(960u32, 560u32, 360.0), (2400, 1400, 900.0)] {
        let mpx = f64::from(w * h) / 1e6;
        let view = Perspective::new(radius, 130.0)?.with_size(w, h)?;
        let (t, map) = median_time(|| Map::new(&table, &view, photo.width(), photo.height()));
        let map = map?;
        println!("{w}x{h}: map {t:.3} s ({:.2} Mpx/s)", mpx / t);
        for interpolation in Interpolation::ALL {
            let options = RemapOptions {
                interpolation,
                fill: image::Rgb([0, 0, 0]),
            };
            let (t, out) = median_time(|| lut_core::remap(&photo, &map, &options));
            let out = out?;
            let (te, _) = median_time(|| {
                let mut buf = std::io::Cursor::new(Vec::new());
                out.write_to(&mut buf, image::ImageFormat::Png)
                    .map(|()| buf)
            });
            println!(
                "{w}x{h}: remap RGB8 {interpolation:?} {t:.4} s ({:.1} Mpx/s), PNG encoding {te:.3} s",
                mpx / t
            );
        }
    }
    Ok(())
}
