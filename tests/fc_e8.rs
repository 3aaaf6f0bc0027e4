//! The report's own data: the Nikon FC-E8 samples of appendix 1.

use crate::util::asset_text;
use lut_core::check::CheckReport;
use lut_core::{Samples, Smoothing, SmoothingReason, Table, TableOptions};

fn report_with(smoothing: Smoothing) -> CheckReport {
    let samples = Samples::parse(&asset_text("fc-e8-samples.csv")).unwrap();
    CheckReport::new(&samples, smoothing).unwrap()
}

fn report() -> CheckReport {
    report_with(Smoothing::Auto)
}

/// The FC-E8's samples were read by hand to whole pixels (a rounding noise of 0.29 px per
/// coordinate, besides the reading's own): the smoothing chosen from them estimates that noise
/// and predicts each clean sample better than the table through all of them (0.491 px) and
/// the base model alone (0.474 px).
#[test]
fn the_reading_noise_is_estimated_and_smoothed() {
    let smoothed = report();
    let s = smoothed.smoothing;
    assert_eq!(s.reason, SmoothingReason::Chosen);
    assert!(s.weight > 0.0, "{s:?}");
    let noise = s.noise_px.unwrap();
    assert!((0.25..0.35).contains(&noise), "{s:?}");
    assert!(smoothed.table.mean_px <= 0.465, "{:?}", smoothed.table);
    let plain = report_with(Smoothing::Off);
    assert!(
        (plain.table.mean_px - 0.491).abs() < 0.001,
        "{:?}",
        plain.table
    );
    assert_eq!(plain.smoothing.weight, 0.0);
    // The same outliers either way.
    let lines = |r: &CheckReport| r.outliers().map(|s| s.sample.line).collect::<Vec<_>>();
    assert_eq!(lines(&smoothed), lines(&plain));
}

#[test]
fn exactly_the_three_slips_are_flagged() {
    let report = report();
    let mut flagged: Vec<(f64, f64, f64, f64)> = report
        .outliers()
        .map(|s| {
            let (r, p) = (s.sample.ray, s.sample.pixel);
            (r.phi_deg().round(), r.theta_deg().round(), p.x, p.y)
        })
        .collect();
    flagged.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(
        flagged,
        vec![
            (30.0, 300.0, 232.0, 267.0),
            (50.0, 105.0, 170.0, 85.0),
            (90.0, 30.0, 369.0, 110.0),
        ]
    );
    // Each is about 10 px from where its neighbours put it.
    for s in report.outliers() {
        assert!((8.0..12.0).contains(&s.loo_error_px.unwrap()), "{s:?}");
    }
}

#[test]
fn leave_one_out_error_beats_the_polynomial_baseline() {
    let report = report();
    assert_eq!(report.table.count, 217 - 3);
    eprintln!("table {:?}\nbaseline {:?}", report.table, report.baseline);
    assert!(report.table.mean_px <= 0.5, "{:?}", report.table);
    assert!(
        report.table.mean_px < report.baseline.mean_px,
        "{:?} vs {:?}",
        report.table,
        report.baseline
    );
}

#[test]
fn the_table_leaves_the_outliers_out_unless_told_to_keep_them() {
    let samples = Samples::parse(&asset_text("fc-e8-samples.csv")).unwrap();
    let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
    assert_eq!(table.excluded().len(), 3);
    assert_eq!(table.samples().len(), 214);
    // Built from a report, the same table without screening twice.
    let from_report = Table::from_report(&samples, &report(), &TableOptions::default()).unwrap();
    assert_eq!(from_report.samples(), table.samples());
    // Kept and not smoothed, a slip is passed through.
    let keep = TableOptions {
        outliers: lut_core::OutlierPolicy::Keep,
        smoothing: Smoothing::Off,
        ..TableOptions::default()
    };
    let kept = Table::from_samples(&samples, &keep).unwrap();
    assert!(kept.excluded().is_empty());
    let slip = lut_core::Ray::from_degrees(50.0, 105.0);
    let through_slip = kept.pixel(slip).unwrap();
    assert!((through_slip - nalgebra::Point2::new(170.0, 85.0)).norm() < 0.01);
    assert!((table.pixel(slip).unwrap() - through_slip).norm() > 8.0);
}

#[test]
fn the_appendix_form_reads_the_same_samples() {
    // Appendix 1 as printed in the report: entries in columns, with headings.
    let csv = Samples::parse(&asset_text("fc-e8-samples.csv")).unwrap();
    let mut appendix = String::from("# image: 400x400\n");
    for chunk in csv.as_slice().chunks(5) {
        appendix.push_str("$(\\Phi = 0^\\circ, \\Theta) \\rightarrow (x, y)$\n");
        let entries: Vec<String> = chunk
            .iter()
            .map(|s| {
                format!(
                    "({} , {}) --> ({} , {})",
                    s.ray.phi_deg().round(),
                    s.ray.theta_deg().round(),
                    s.pixel.x,
                    s.pixel.y
                )
            })
            .collect();
        appendix.push_str(&entries.join("\t"));
        appendix.push('\n');
    }
    let parsed = Samples::parse(&appendix).unwrap();
    assert_eq!(parsed.len(), csv.len());
    for (a, b) in parsed.as_slice().iter().zip(csv.as_slice()) {
        assert!(a.ray.angle_to(&b.ray) < 1e-12 && a.pixel == b.pixel);
    }
}
