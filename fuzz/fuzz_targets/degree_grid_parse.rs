//! `DegreeGrid::parse` (the report's `datax.txt` / `datay.txt`) on arbitrary text pairs: an
//! error or a grid, never a panic; a grid is written back and becomes samples.

#![no_main]

use libfuzzer_sys::fuzz_target;
use lut_core::DegreeGrid;

fuzz_target!(|input: (&str, &str)| {
    let (datax, datay) = input;
    let Ok(grid) = DegreeGrid::parse(datax, datay) else {
        return;
    };
    if let Ok((x, y)) = grid.to_text() {
        let again = DegreeGrid::parse(&x, &y).expect("a written grid parses");
        assert_eq!(again.to_text().ok(), Some((x, y)));
    }
    let _ = grid.to_samples(None);
});
