//! `DegreeGrid::parse` (the report's `datax.txt` / `datay.txt`): an error or a grid, never a
//! panic. Arbitrary text pairs rarely have the grid's 91 x 361 fields, so most inputs are
//! patches written over a valid pair (of an ideal lens) at a chosen place; a grid that parses is
//! written back and becomes samples.

#![no_main]

use libfuzzer_sys::fuzz_target;
use lut_core::{Samples, Table, TableOptions, degree_grid::DegreeGrid};
use std::sync::OnceLock;

/// A valid `datax.txt`, `datay.txt` pair: an equidistant lens of 120 px per radian, centred
/// in a 400x400 image.
fn valid_pair() -> &'static (String, String) {
    static PAIR: OnceLock<(String, String)> = OnceLock::new();
    PAIR.get_or_init(|| {
        let mut csv = String::from("# image: 400x400\nphi_deg,theta_deg,x,y\n");
        for phi in (0..=90).step_by(10) {
            for theta in (0..360).step_by(15) {
                let (p, t) = (f64::from(phi).to_radians(), f64::from(theta).to_radians());
                let (x, y) = (199.5 + 120.0 * p * t.cos(), 199.5 - 120.0 * p * t.sin());
                csv += &format!("{phi},{theta},{x},{y}\n");
            }
        }
        let samples = Samples::parse(&csv).expect("valid samples");
        let table = Table::from_samples(&samples, &TableOptions::default()).expect("a table");
        DegreeGrid::from_table(&table)
            .to_text()
            .expect("the grid fits its fields")
    })
}

/// `base` with `patch` written over it from byte `at` (the base is ASCII, so the result is
/// valid UTF-8); the patch may run past the end.
fn patched(base: &str, at: usize, patch: &str) -> String {
    let mut bytes = base.as_bytes().to_vec();
    let at = at % (bytes.len() + 1);
    let end = (at + patch.len()).min(bytes.len());
    bytes.splice(at..end, patch.bytes());
    String::from_utf8(bytes).expect("ASCII with a UTF-8 patch")
}

fuzz_target!(|input: (u8, u32, &str, &str)| {
    let (mode, at, a, b) = input;
    let at = at as usize;
    let (datax, datay) = match mode % 4 {
        0 => (a.to_string(), b.to_string()),
        1 => (patched(&valid_pair().0, at, a), valid_pair().1.clone()),
        2 => (valid_pair().0.clone(), patched(&valid_pair().1, at, a)),
        _ => (
            patched(&valid_pair().0, at, a),
            patched(&valid_pair().1, at.wrapping_mul(7), b),
        ),
    };
    let Ok(grid) = DegreeGrid::parse(&datax, &datay) else {
        return;
    };
    if let Ok((x, y)) = grid.to_text() {
        let again = DegreeGrid::parse(&x, &y).expect("a written grid parses");
        assert_eq!(again.to_text().ok(), Some((x, y)));
    }
    let _ = grid.to_samples(None);
});
