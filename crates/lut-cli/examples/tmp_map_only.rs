#![allow(clippy::print_stdout)]
use lut_core::{Map, Perspective, Samples, Table, TableOptions};
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let samples = Samples::parse(&std::fs::read_to_string(&args[0]).unwrap()).unwrap();
    let table = Table::from_samples(
        &samples,
        &TableOptions {
            outliers: lut_core::OutlierPolicy::Keep,
            ..TableOptions::default()
        },
    )
    .unwrap();
    let (pw, ph): (u32, u32) = (args[1].parse().unwrap(), args[2].parse().unwrap());
    let w: u32 = args[3].parse().unwrap();
    let runs: usize = args[4].parse().unwrap();
    let view = Perspective::with_canvas(f64::from(w) / 2.0, 120.0, w, w).unwrap();
    let mut t = Vec::new();
    for _ in 0..runs {
        let s = Instant::now();
        let m = Map::new(&table, &view, pw, ph).unwrap();
        t.push(s.elapsed().as_secs_f64());
        std::hint::black_box(m);
    }
    t.sort_by(f64::total_cmp);
    let m = Map::new(&table, &view, pw, ph).unwrap();
    let mut h: u64 = 1469598103934665603;
    for p in m.positions() {
        for v in p {
            h = (h ^ u64::from(v.to_bits())).wrapping_mul(1099511628211);
        }
    }
    println!("hash {h:x}");
    for kind in lut_core::ViewKind::ALL {
        let mut s = lut_core::ViewSettings::new(kind, 170.0, 500.0);
        if kind.is_panorama() {
            s.vfov_deg = Some(120.0);
        }
        s.orientation.yaw_deg = 12.0;
        let v = s.build().unwrap();
        let m = Map::new(&table, &v, pw, ph).unwrap();
        for p in m.positions() {
            for v in p {
                h = (h ^ u64::from(v.to_bits())).wrapping_mul(1099511628211);
            }
        }
    }
    println!("all views hash {h:x}");
    println!(
        "map median {:.2} ms min {:.2} ms",
        t[runs / 2] * 1e3,
        t[0] * 1e3
    );
}
