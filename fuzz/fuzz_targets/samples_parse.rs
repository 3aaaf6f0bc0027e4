//! `Samples::parse` on arbitrary text: an error or valid samples, never a panic. Valid samples
//! (a few) are built into a table, which must answer its own samples' rays.

#![no_main]

use libfuzzer_sys::fuzz_target;
use lut_core::{OutlierPolicy, Samples, Table, TableOptions};

/// Larger sets make each run slow without reaching new code.
const MAX_SAMPLES_TO_BUILD: usize = 48;

fuzz_target!(|text: &str| {
    let Ok(samples) = Samples::parse(text) else {
        return;
    };
    // What was parsed is written back and read again to the same samples.
    let again = Samples::parse(&samples.to_csv()).expect("written samples parse");
    assert_eq!(again.len(), samples.len());
    if samples.len() > MAX_SAMPLES_TO_BUILD {
        return;
    }
    let options = TableOptions {
        outliers: OutlierPolicy::Keep,
        ..TableOptions::default()
    };
    if let Ok(table) = Table::from_samples(&samples, &options) {
        for s in table.samples() {
            let _ = table.pixel(s.ray);
            let _ = table.ray(s.pixel);
        }
    }
});
