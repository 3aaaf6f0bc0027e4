//! The database reader, lensfun's interpolation, its frame and the lookups. The agreement with
//! lensfun itself (lensfunpy, on Debian's whole database) is `tests/lensfun.rs` and
//! `scripts/lensfun_check.sh`.

use super::*;
use crate::models::LensModel;
use crate::ray::Ray;

/// Two entries in lensfun's own form, shortened from Debian's `liblensfun-data-v1`
/// (CC-BY-SA 3.0), plus a zoom made up for the interpolation.
const XML: &str = r#"<lensdatabase version="1">
    <mount>
        <name>Nikon F AF</name>
        <compat>Nikon F</compat>
        <compat>Nikon F AI</compat>
    </mount>
    <camera>
        <maker>Nikon Corporation</maker>
        <maker lang="en">Nikon</maker>
        <model>Nikon D7100</model>
        <mount>Nikon F AF</mount>
        <cropfactor>1.523</cropfactor>
    </camera>
    <lens>
        <maker>Samyang</maker>
        <model>Samyang 8mm f/3.5 Fish-Eye CS</model>
        <model lang="de">Samyang 8mm f/3.5 Fischauge CS</model>
        <mount>Nikon F AI</mount>
        <type>stereographic</type>
        <cropfactor>1.534</cropfactor>
        <calibration>
            <tca model="poly3" focal="8" br="-0.0007764" vr="1.0000228"/>
            <distortion model="ptlens" focal="8" a="0.04098" b="-0.15413" c="0.11977"/>
        </calibration>
    </lens>
    <lens>
        <maker>Made up</maker>
        <model>Made up 10-40mm f/4</model>
        <mount>Nikon F AF</mount>
        <cropfactor>1.5</cropfactor>
        <aspect-ratio>4:3</aspect-ratio>
        <calibration>
            <distortion model="poly3" focal="10" k1="-0.04"/>
            <distortion model="poly3" focal="20" k1="-0.01"/>
            <distortion model="poly3" focal="30" k1="0.005"/>
            <distortion model="poly3" focal="40" k1="0.01"/>
            <distortion model="poly3" focal="20" k1="-0.02"/>
        </calibration>
    </lens>
</lensdatabase>
"#;

fn db() -> Database {
    Database::from_xml([("test.xml", XML)]).unwrap()
}

#[test]
fn entries_are_read_with_lensfuns_defaults() {
    let db = db();
    assert_eq!(db.cameras.len(), 1);
    assert_eq!(db.lenses.len(), 2);
    let sam = &db.lenses[0];
    assert_eq!(sam.lens_type, LensType::FisheyeStereographic);
    assert_eq!(sam.crop_factor, 1.534);
    assert_eq!(sam.aspect_ratio, 1.5);
    // No <focal>: from its name, and its one calibration.
    assert_eq!(sam.focal_mm, (8.0, 8.0));
    assert_eq!(sam.aperture.0, Some(3.5));
    assert_eq!(sam.tca_calibrations, 1);
    assert_eq!(sam.origin.line, 14);
    assert_eq!(sam.model.all().collect::<Vec<_>>().len(), 2);
    let zoom = &db.lenses[1];
    assert!((zoom.aspect_ratio - 4.0 / 3.0).abs() < 1e-15);
    assert_eq!(zoom.focal_mm, (10.0, 40.0));
    // The second calibration at 20 mm replaced the first, in its place.
    assert_eq!(zoom.distortion.len(), 4);
    assert_eq!(
        zoom.distortion[1].model,
        DistortionModel::Poly3 { k1: -0.02 }
    );
    assert_eq!(db.compatible_mounts("Nikon F AF").len(), 3);
}

#[test]
fn bad_entries_are_named_with_their_line() {
    let bad = XML.replace(r#"a="0.04098""#, r#"a="x0.04""#);
    let e = Database::from_xml([("slr-samyang.xml", bad.as_str())])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("slr-samyang.xml, line 14") && e.contains("'x0.04'"),
        "{e}"
    );
    let e = Database::from_xml([("a.xml", "<lensdatabase version=\"2\"></lensdatabase>")])
        .unwrap_err()
        .to_string();
    assert!(e.contains("database version 2"), "{e}");
    let no_mount = XML.replace("<mount>Nikon F AI</mount>\n", "");
    let e = Database::from_xml([("a.xml", no_mount.as_str())])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("Samyang 8mm f/3.5 Fish-Eye CS' needs a <model> and a <mount>"),
        "{e}"
    );
    let e = Database::from_xml([("b.xml", "<lensdatabase")]).unwrap_err();
    assert!(e.to_string().starts_with("b.xml: not valid XML"), "{e}");
}

/// Between calibrations the terms follow lensfun's Hermite spline of each term times its focal
/// length: at 15 mm (t = 0.5 from 20 mm down to 10 mm, with no calibration below 10) the value
/// is written out here.
#[test]
fn focal_lengths_are_interpolated_as_lensfun_does() {
    let zoom = &db().lenses[1];
    let k1 = |f| match zoom.distortion_at(f) {
        Some(DistortionModel::Poly3 { k1 }) => k1,
        d => panic!("{d:?}"),
    };
    assert_eq!(k1(20.0), -0.02);
    // Outside the calibrations: the nearest, as it is.
    assert_eq!(k1(8.0), -0.04);
    assert_eq!(k1(55.0), 0.01);
    // y1 = 30 k1(30) (next above), y2 = 20 k1(20), y3 = 10 k1(10), y4 missing.
    let (y1, y2, y3) = (30.0 * 0.005, 20.0 * -0.02, 10.0 * -0.04);
    let (tg2, tg3) = ((y3 - y1) * 0.5, y3 - y2);
    let t: f64 = 0.5;
    let want = ((2.0 * t.powi(3) - 3.0 * t * t + 1.0) * y2
        + (t.powi(3) - 2.0 * t * t + t) * tg2
        + (-2.0 * t.powi(3) + 3.0 * t * t) * y3
        + (t.powi(3) - t * t) * tg3)
        / 15.0;
    assert!((k1(15.0) - want).abs() < 1e-15, "{} {want}", k1(15.0));
    // Not the linear interpolation of the terms.
    assert!((k1(15.0) - (-0.03)).abs() > 1e-3);
}

/// lensfun's frame: the axis at the image's centre, one normalised unit half the shorter side
/// of the calibration's frame; a camera of another crop factor scales the image by their
/// ratio.
#[test]
fn the_frame_follows_lensfuns_normalisation() {
    let db = db();
    let sam = &db.lenses[0];
    let on = |w, h, crop| {
        sam.model(
            8.0,
            Frame {
                width: w,
                height: h,
                crop_factor: crop,
            },
        )
        .unwrap()
    };
    let m = on(3001, 2001, 1.534);
    assert_eq!(m.centre(), nalgebra::Point2::new(1500.0, 1000.0));
    // Same crop factor and aspect ratio as the calibration: 1 unit is half the short side.
    assert!((m.px_per_unit() - 1000.0).abs() < 1e-9);
    // Half the crop factor (a larger sensor): the lens' image is half as large in pixels.
    let big = on(3001, 2001, 0.767);
    assert!((big.px_per_unit() - 500.0).abs() < 1e-9);
    // A 4:3 frame (2400 x 1800 between its outer pixels' centres): lensfun matches the
    // diagonals, so the half diagonal of 1500 px is that of the 3:2 calibration frame,
    // sqrt(1.5^2 + 1) units.
    let four_three = on(2401, 1801, 1.534);
    let want = 1500.0 / 1.5f64.hypot(1.0);
    assert!(
        (four_three.px_per_unit() - want).abs() < 1e-9,
        "{}",
        four_three.px_per_unit()
    );
    // Without a real focal length lensfun projects with the nominal one, in units of
    // 21.63 mm / sqrt(1.5^2 + 1) / 1.534.
    let unit_mm = 36f64.hypot(24.0) / 2.0 / 1.5f64.hypot(1.0) / 1.534;
    assert!((m.focal_px() - 8.0 / unit_mm * 1000.0).abs() < 1e-9);
    // A ray: stereographic, then ptlens, along +x (theta = 0).
    let phi = 40f64.to_radians();
    let r = 2.0 * 8.0 / unit_mm * (phi / 2.0).tan();
    let (a, b, c) = (0.04098, -0.15413, 0.11977);
    let rd = r * (a * r.powi(3) + b * r * r + c * r + 1.0 - a - b - c);
    let p = m.project(Ray::from_radians(phi, 0.0)).unwrap();
    assert!((p.x - (1500.0 + 1000.0 * rd)).abs() < 1e-9 && (p.y - 1000.0).abs() < 1e-9);
    // theta = 90 is up: y decreases.
    let up = m
        .project(Ray::from_radians(phi, std::f64::consts::FRAC_PI_2))
        .unwrap();
    assert!((up.y - (1000.0 - 1000.0 * rd)).abs() < 1e-9 && (up.x - 1500.0).abs() < 1e-9);
    assert!(m.project(Ray::from_degrees(181.0, 0.0)).is_none());
}

#[test]
fn real_focal_lengths_take_the_hugin_correction() {
    let xml = XML.replace(
        r#"<distortion model="ptlens" focal="8""#,
        r#"<real-focal-length focal="8" real-focal="7.5"/>
            <distortion model="ptlens" focal="8""#,
    );
    let db = Database::from_xml([("t.xml", xml.as_str())]).unwrap();
    let frame = Frame {
        width: 3001,
        height: 2001,
        crop_factor: 1.534,
    };
    let m = db.lenses[0].model(8.0, frame).unwrap();
    let hugin = 1.0 - 0.04098 - -0.15413 - 0.11977;
    assert!((m.real_focal_mm() - 7.5 / hugin).abs() < 1e-12);
}

#[test]
fn lenses_and_cameras_are_found_as_lensfun_finds_them() {
    let db = db();
    let camera = db.find_cameras(Some("NIKON CORPORATION"), "NIKON D7100");
    assert_eq!(camera.len(), 1);
    assert_eq!(camera[0].score, 200);
    let camera = camera[0].camera;
    // The same words in another order score the same; the exact name comes first.
    let twin = XML.replace("<model>Nikon D7100</model>", "<model>Nikon 7100D</model>");
    let twin = twin.replace("<camera>", "<camera>\n<maker>Nikon Corporation</maker><model>Nikon D7100</model><mount>Nikon F AF</mount><cropfactor>1.5</cropfactor></camera>\n<camera>");
    let twins = Database::from_xml([("t.xml", twin.as_str())]).unwrap();
    let found = twins.find_cameras(None, "Nikon 7100D");
    assert_eq!(found.len(), 2);
    assert_eq!(found[0].score, found[1].score);
    assert_eq!(found[0].camera.model.default, "Nikon 7100D");
    // A camera named so by default comes before one translated so (Debian's database: Leica's
    // compact D-LUX 3 is the Digilux 3 in English, and the Digilux 3 is a Four Thirds camera).
    let leica = r#"<lensdatabase version="1">
        <camera><maker>Leica</maker><model>D-LUX 3</model><model lang="en">Digilux 3</model>
            <mount>panasonicLX3</mount><cropfactor>4.33</cropfactor></camera>
        <camera><maker>Leica</maker><model>Digilux 3</model><mount>4/3 System</mount>
            <cropfactor>2</cropfactor></camera>
    </lensdatabase>"#;
    let leica = Database::from_xml([("test.xml", XML), ("leica.xml", leica)]).unwrap();
    for (maker, model) in [(Some("Leica"), "Digilux 3"), (None, "Leica Digilux 3")] {
        let found = leica.find_cameras(maker, model);
        assert_eq!(found.len(), 2);
        assert_eq!(found[0].camera.mount, "4/3 System", "{model}");
    }
    // EXIF's name, another case, punctuation and word order.
    let found = db.find_lenses(&LensQuery {
        model: "samyang fish-eye 8mm F/3.5 cs",
        camera: Some(camera),
        ..LensQuery::default()
    });
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].lens.name(), "Samyang 8mm f/3.5 Fish-Eye CS");
    // Crop 1.523 >= 1.534 * 0.96 (3), 8 mm twice and f/3.5 (30), a compatible mount (9),
    // all of its words (100 * 4 / 10).
    assert_eq!(found[0].score, 3 + 30 + 9 + 40);
    // A word the lens' name lacks: not found strictly, found loosely.
    let q = LensQuery {
        model: "Samyang 8mm f/3.5 UMC Fish-Eye CS II",
        ..LensQuery::default()
    };
    assert!(db.find_lenses(&q).is_empty());
    assert_eq!(db.find_lenses(&LensQuery { loose: true, ..q }).len(), 1);
    // Another focal length in the name rules the lens out.
    let q = LensQuery {
        model: "Samyang 10mm f/3.5",
        loose: true,
        ..LensQuery::default()
    };
    assert!(db.find_lenses(&q).is_empty());
    // The German name is a name of the lens too.
    let q = LensQuery {
        model: "Fischauge",
        ..LensQuery::default()
    };
    assert_eq!(db.find_lenses(&q).len(), 1);
    let near = db.nearest_lenses("Samyang 12mm fisheye", 5);
    assert_eq!(near[0].name(), "Samyang 8mm f/3.5 Fish-Eye CS");
}

#[test]
fn lenses_lut_does_not_use_are_refused_by_name() {
    let pano = XML.replace("<type>stereographic</type>", "<type>panoramic</type>");
    let db = Database::from_xml([("p.xml", pano.as_str())]).unwrap();
    let frame = Frame {
        width: 300,
        height: 200,
        crop_factor: 1.5,
    };
    let e = db.lenses[0].model(8.0, frame).unwrap_err().to_string();
    assert!(
        e.contains("Samyang 8mm f/3.5 Fish-Eye CS (p.xml, line 14): a panoramic"),
        "{e}"
    );
    assert!(db.lenses[0].model(-1.0, frame).is_err());
}

#[test]
fn a_long_rectilinear_lens_gets_a_table_within_the_contract() {
    // The Canon EF-S 10-22mm at 22 mm on a 1.62 crop, 3000 x 2000 (Debian's database): its
    // table's error is spread evenly below half the allowed maximum, so refinement at the worst
    // rays found none, and the table stopped at 0.0104 px RMS. The RMS now picks the rays.
    let xml = r#"<lensdatabase version="1"><lens>
        <maker>Canon</maker>
        <model>Canon EF-S 10-22mm f/3.5-4.5 USM</model>
        <mount>Canon EF-S</mount>
        <cropfactor>1.613</cropfactor>
        <calibration>
            <distortion model="ptlens" focal="22" a="0.00459" b="-0.00356" c="-0.01271"/>
        </calibration>
    </lens></lensdatabase>"#;
    let db = Database::from_xml([("slr-canon.xml", xml)]).unwrap();
    let frame = Frame {
        width: 3000,
        height: 2000,
        crop_factor: 1.62,
    };
    let model = db.lenses[0].model(22.0, frame).unwrap();
    let image = crate::samples::ImageSize::new(3000, 2000);
    let fidelity = crate::models::Fidelity::default();
    let (_, agreement) = crate::models::faithful_samples(&model, image, None, &fidelity).unwrap();
    assert!(agreement.meets(&fidelity), "{agreement:?}");
}
