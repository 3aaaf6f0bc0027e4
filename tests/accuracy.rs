//! The accuracy targets of the relation-mapping table, on ground-truth lenses.

use crate::util::*;
use lut_core::{Table, TableOptions};

fn errors(lens: &dyn Lens, table: &Table) -> Vec<f64> {
    let mut lookup = table.lookup();
    random_rays_in_image(lens, 20_000, 1.0, 7)
        .into_iter()
        .map(|ray| {
            let got = lookup.pixel(ray).unwrap_or_else(|| {
                panic!(
                    "ray {:.3}/{:.3} deg is not covered",
                    ray.phi_deg(),
                    ray.theta_deg()
                )
            });
            (got - lens.project(ray)).norm()
        })
        .collect()
}

fn table_for(lens: &dyn Lens) -> Table {
    let samples = grid_samples(lens, 10, 15);
    let options = TableOptions {
        max_phi_deg: Some(lens.max_phi_deg()),
        ..TableOptions::default()
    };
    let table = Table::from_samples(&samples, &options).unwrap();
    assert!(
        table.excluded().is_empty(),
        "exact samples flagged: {:?}",
        table.excluded()
    );
    table
}

#[test]
fn symmetric_lens_rms_within_a_hundredth_of_a_pixel() {
    let lens = symmetric_lens();
    let (rms, max) = rms_max(&errors(&lens, &table_for(&lens)));
    eprintln!("symmetric: rms {rms:.5} px, max {max:.5} px");
    assert!(rms <= 0.01, "rms {rms}");
}

#[test]
fn asymmetric_lens_rms_and_max() {
    let lens = asymmetric_lens();
    let (rms, max) = rms_max(&errors(&lens, &table_for(&lens)));
    eprintln!("asymmetric: rms {rms:.5} px, max {max:.5} px");
    assert!(rms <= 0.05, "rms {rms}");
    assert!(max <= 1.0, "max {max}");
}
