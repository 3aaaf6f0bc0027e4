//! Golden image: the shipped street photo corrected with its samples. Regenerate on purpose
//! with `LUT_BLESS=1 cargo test -p lut-cli --test workspace golden`.

use crate::util::*;
use lut_core::{Interpolation, Map, Perspective, RemapOptions, Samples, Table, TableOptions};

const GOLDEN: &str = "tests/golden/street-fov120.png";

#[test]
fn golden_street_correction() {
    let samples = Samples::parse(&asset_text("samyang-12mm/samples.csv")).unwrap();
    let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
    let photo = image::open(asset("samyang-12mm/street.jpg"))
        .unwrap()
        .to_rgb8();
    let view = Perspective::new(160.0, 120.0)
        .unwrap()
        .with_size(480, 300)
        .unwrap();
    let map = Map::new(&table, &view, photo.width(), photo.height()).unwrap();
    let options = RemapOptions {
        interpolation: Interpolation::Bilinear,
        fill: image::Rgb([0, 0, 0]),
    };
    let corrected = lut_core::remap(&photo, &map, &options).unwrap();
    let path = repo_root().join(GOLDEN);
    if std::env::var_os("LUT_BLESS").is_some() {
        corrected.save(&path).unwrap();
        return;
    }
    let golden = image::open(&path)
        .unwrap_or_else(|e| panic!("{GOLDEN}: {e} (LUT_BLESS=1 writes it)"))
        .to_rgb8();
    let Differences { mean, max } = differences(&golden, &corrected);
    assert!(
        mean < 0.25 && max <= 8,
        "differs from {GOLDEN}: mean {mean:.3}, max {max}"
    );
}
