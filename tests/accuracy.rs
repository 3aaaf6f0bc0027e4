//! The accuracy targets of the relation-mapping table, on ground-truth lenses.

use crate::util::*;
use lut_core::{Table, TableOptions};

/// The table's errors on 20,000 random rays that land inside the image. Every one must have a
/// pixel, except that a ray whose true pixel lies within 0.1 px of the frame's edge may be put
/// just outside by the table's own error (at most 10 of them).
fn errors(lens: &dyn Lens, table: &Table) -> Vec<f64> {
    let mut errors = Vec::new();
    for ray in random_rays_in_image(lens, 20_000, 0.0, 7) {
        let truth = lens.project(ray);
        match table.pixel(ray) {
            Some(got) => errors.push((got - truth).norm()),
            None => {
                let to_edge = [
                    truth.x + 0.5,
                    truth.y + 0.5,
                    IMAGE.width - 0.5 - truth.x,
                    IMAGE.height - 0.5 - truth.y,
                ]
                .into_iter()
                .fold(f64::INFINITY, f64::min);
                assert!(
                    to_edge < 0.1,
                    "ray {:.3}/{:.3} deg lands {to_edge:.3} px inside the image but is not covered",
                    ray.phi_deg(),
                    ray.theta_deg()
                );
            }
        }
    }
    assert!(
        errors.len() >= 19_990,
        "only {} of 20000 rays covered",
        errors.len()
    );
    errors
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
