//! `Table::from_bytes` (the `.lut` loader) on arbitrary bytes: an error or a table, never a
//! panic. The payload's CRC-32 is recomputed first (when the input is long enough to have one),
//! so that mutations reach the decoder instead of stopping at the checksum; a loaded table is
//! queried and saved again.

#![no_main]

use libfuzzer_sys::fuzz_target;
use lut_core::{Ray, Table};

/// Magic (8 bytes), version (4) and payload length (8) come before the payload.
const HEADER: usize = 20;

fuzz_target!(|data: &[u8]| {
    let mut bytes = data.to_vec();
    if bytes.len() >= HEADER + 4 {
        let end = bytes.len() - 4;
        let crc = crc32fast::hash(&bytes[HEADER..end]);
        bytes[end..].copy_from_slice(&crc.to_le_bytes());
    }
    let Ok(table) = Table::from_bytes(&bytes) else {
        return;
    };
    for (phi, theta) in [(0.0, 0.0), (30.0, 40.0), (89.0, 200.0), (120.0, 359.0)] {
        if let Some(p) = table.pixel(Ray::from_degrees(phi, theta)) {
            let _ = table.ray(p);
        }
    }
    let saved = table.to_bytes();
    let reloaded = Table::from_bytes(&saved).expect("a saved table loads");
    assert_eq!(reloaded.to_bytes(), saved);
});
