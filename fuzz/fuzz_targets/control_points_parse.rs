//! `parse_control_points` on arbitrary text: an error or points, never a panic; points are
//! checked against a view.

#![no_main]

use libfuzzer_sys::fuzz_target;
use lut_core::{
    Perspective,
    check::control::{ControlFrame, ControlReport, parse_control_points},
};

fuzz_target!(|text: &str| {
    let Ok(points) = parse_control_points(text) else {
        return;
    };
    let view = Perspective::with_canvas(190.0, 142.0, 400, 400).expect("a valid view");
    let report =
        ControlReport::new(&points, &view, &ControlFrame::default()).expect("a finite frame");
    assert_eq!(report.points.len(), points.len());
});
