//! Bad input never panics: arbitrary text for the samples parser, damaged `.lut` bytes (with
//! and without a matching checksum) for the table loader.

use lut_core::{Samples, Table, TableOptions, degree_grid::DegreeGrid};
use proptest::prelude::*;
use std::sync::OnceLock;

fn table_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let text = include_str!("../../../assets/fc-e8-samples.csv");
        let samples = Samples::parse(text).unwrap();
        Table::from_samples(&samples, &TableOptions::default())
            .unwrap()
            .to_bytes()
    })
}

/// The bytes with the payload's CRC-32 recomputed, so that damage reaches the decoder.
fn with_fixed_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    if bytes.len() >= 24 {
        let end = bytes.len() - 4;
        let crc = crc32fast::hash(&bytes[20..end]);
        bytes[end..].copy_from_slice(&crc.to_le_bytes());
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn samples_parser_never_panics(text in "(#[ -~]{0,20}\n|phi_deg,theta_deg,x,y\n|[-0-9., e]{0,30}\n|\\([0-9 ,.]{0,12}\\) *-->? *\\([0-9 ,.]{0,12}\\)\t?\n|[^\n]{0,20}\n){0,12}") {
        let _ = Samples::parse(&text);
    }

    #[test]
    fn rows_of_numbers_parse_or_name_a_line(rows in prop::collection::vec((-10.0f64..200.0, -10.0f64..400.0, -10.0f64..500.0, -10.0f64..500.0), 0..40)) {
        let mut text = String::from("# image: 400x400\nphi_deg,theta_deg,x,y\n");
        for (p, t, x, y) in &rows {
            text += &format!("{p},{t},{x},{y}\n");
        }
        if let Err(e) = Samples::parse(&text) {
            let message = e.to_string();
            prop_assert!(
                message.starts_with("line ") || message.contains("distinct ray") || message.contains("one line"),
                "{message}"
            );
        }
    }

    #[test]
    fn damaged_tables_are_errors_not_panics(
        flips in prop::collection::vec((0usize..10_000, any::<u8>()), 1..8),
        cut in prop::option::of(0usize..10_000),
        fix_checksum in any::<bool>(),
    ) {
        let mut bytes = table_bytes().to_vec();
        for (at, value) in flips {
            let i = at % bytes.len();
            bytes[i] ^= value | 1;
        }
        if let Some(cut) = cut {
            bytes.truncate(cut % (bytes.len() + 1));
        }
        if fix_checksum {
            bytes = with_fixed_checksum(bytes);
        }
        // Either a clear error, or (a flip that happens to leave a valid table) a table that answers.
        if let Ok(table) = Table::from_bytes(&bytes) {
            let _ = table.pixel(lut_core::Ray::from_degrees(30.0, 40.0));
        }
    }

    #[test]
    fn degree_grid_parser_never_panics(x in "[ 0-9.\nNa-]{0,300}", y in "[ 0-9.\nNa-]{0,300}") {
        let _ = DegreeGrid::parse(&x, &y);
    }
}
