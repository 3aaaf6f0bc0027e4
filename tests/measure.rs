//! `lut measure` on photos the suite renders itself: the sheet as `lut target` draws it, on the
//! tube's inner wall, photographed through known lenses (`lut_core::rig`), then blurred,
//! unevenly lit, vignetted, noisy and JPEG-compressed as a real photo is. The targets (issue
//! 13): crossings within 0.1 px RMS (0.3 px max) of where the lens puts them, at least 98 % of
//! the visible crossings labelled, none wrongly, and a table built from them within 0.15 px
//! RMS of the lens over its field.

use crate::util::{TestEnv, assert_contains, rms_max};
use image::{ImageBuffer, Luma};
use lut_core::measure::Photo;
use lut_core::models::{
    Capped, Ideal, IdealProjection, Intrinsics, KannalaBrandt, LensModel, Unified,
};
use lut_core::rig::Rig;
use lut_core::target::{DOT_RADIUS_RAD, MARKED_DOT_SCALE, Target, TargetOptions};
use lut_core::{Ray, Samples, Table, TableOptions};
use nalgebra::Point2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// How a rendered photo is spoiled.
#[derive(Clone, Copy)]
struct Spoil {
    /// Gaussian blur, pixels.
    blur_px: f32,
    /// Light falling off to this fraction at the frame's corners.
    vignetting: f32,
    /// Light rising by this fraction from the left edge to the right.
    gradient: f32,
    /// Gaussian noise, in units of full scale, before the gamma.
    noise: f32,
    /// JPEG quality, or PNG.
    jpeg: Option<u8>,
}

/// What a real photo does to the sheet: blurred, unevenly lit, noisy, saved as JPEG.
const REAL_PHOTO: Spoil = Spoil {
    blur_px: 0.8,
    vignetting: 0.6,
    gradient: 0.3,
    noise: 0.01,
    jpeg: Some(90),
};

struct Case {
    name: &'static str,
    lens: Box<dyn LensModel>,
    size: (u32, u32),
    spoil: Spoil,
    /// The sheet's last ring, degrees.
    phi_max: f64,
}

/// An ideal equidistant lens of `2 half_fov` degrees filling the frame's height.
fn equidistant(width: u32, height: u32, half_fov: f64) -> Box<dyn LensModel> {
    let f = 0.5 * f64::from(height) / half_fov.to_radians();
    let centre = Point2::new(f64::from(width - 1) / 2.0, f64::from(height - 1) / 2.0);
    let lens = Box::new(Ideal::new(IdealProjection::Equidistant, f, centre).unwrap());
    Box::new(Capped::new(lens, half_fov.to_radians()).unwrap())
}

/// A Kannala-Brandt lens whose image circle of 190 degrees just fits the frame's height.
fn kannala_brandt(width: u32, height: u32) -> Box<dyn LensModel> {
    let f = 0.47 * f64::from(height) / 1.75;
    let c = (f64::from(width) / 2.0 - 3.3, f64::from(height) / 2.0 + 2.1);
    let k = [0.02, -0.003, 0.0004, -0.00003];
    capped(Box::new(
        KannalaBrandt::new(Intrinsics::new(f, f, c.0, c.1), k).unwrap(),
    ))
}

/// A Kannala-Brandt lens whose image circle is larger than the frame (a full-frame fisheye):
/// the frame's edges cut the outer rings.
fn full_frame(width: u32, height: u32) -> Box<dyn LensModel> {
    let f = 0.5 * f64::from(width) / 1.3;
    let c = (f64::from(width) / 2.0 + 1.7, f64::from(height) / 2.0 - 2.4);
    let k = [0.02, -0.003, 0.0004, -0.00003];
    capped(Box::new(
        KannalaBrandt::new(Intrinsics::new(f, f, c.0, c.1), k).unwrap(),
    ))
}

/// An asymmetric unified (Mei) lens with tangential terms, fx != fy and an off-centre
/// principal point.
fn unified(width: u32, height: u32) -> Box<dyn LensModel> {
    let s = f64::from(height) / 400.0;
    let i = Intrinsics::new(
        180.0 * s,
        176.0 * s,
        f64::from(width) / 2.0 + 3.2 * s,
        f64::from(height) / 2.0 - 3.3 * s,
    );
    capped(Box::new(
        Unified::new(i, 0.9, [-0.05, 0.01], [0.002, -0.0015]).unwrap(),
    ))
}

/// The lens cut off at 95 degrees from its axis: a 190-degree fisheye.
fn capped(lens: Box<dyn LensModel>) -> Box<dyn LensModel> {
    Box::new(Capped::new(lens, 95f64.to_radians()).unwrap())
}

/// The photo, spoiled, as the bytes of its file.
fn spoiled(photo: &Photo, spoil: Spoil, seed: u64) -> (Vec<u8>, &'static str) {
    let (w, h) = photo.dimensions();
    let blurred: Photo = if spoil.blur_px > 0.0 {
        image::imageops::blur(photo, spoil.blur_px)
    } else {
        photo.clone()
    };
    let mut rng = StdRng::seed_from_u64(seed);
    let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
    let corner = cx.hypot(cy);
    let grey: ImageBuffer<Luma<u8>, Vec<u8>> = ImageBuffer::from_fn(w, h, |x, y| {
        let r = (x as f32 - cx).hypot(y as f32 - cy) / corner;
        let light = (1.0 - (1.0 - spoil.vignetting) * r * r)
            * (1.0 - spoil.gradient / 2.0 + spoil.gradient * x as f32 / w as f32);
        // Box-Muller.
        let (u1, u2): (f32, f32) = (rng.random::<f32>().max(1e-9), rng.random());
        let n = (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos();
        let v = (0.85 * light * blurred.get_pixel(x, y)[0] + spoil.noise * n).clamp(0.0, 1.0);
        Luma([(255.0 * v.powf(1.0 / 2.2)).round() as u8])
    });
    let mut bytes = Vec::new();
    match spoil.jpeg {
        Some(q) => {
            let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, q);
            grey.write_with_encoder(encoder).unwrap();
            (bytes, "jpg")
        }
        None => {
            grey.write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .unwrap();
            (bytes, "png")
        }
    }
}

/// Whether the whole of the crossing's dot (and its halo) is inside the frame and the lens'
/// field: a crossing the photo shows.
fn visible(lens: &dyn LensModel, size: (u32, u32), phi_deg: f64, theta_deg: f64) -> bool {
    let reach = 2.0 * MARKED_DOT_SCALE * DOT_RADIUS_RAD;
    if phi_deg.to_radians() + reach > lens.max_phi_rad() {
        return false;
    }
    (0..16).all(|k| {
        let (s, c) = (std::f64::consts::TAU * f64::from(k) / 16.0).sin_cos();
        let ray = Ray::from_radians(
            phi_deg.to_radians() + reach * c,
            theta_deg.to_radians() + reach * s / phi_deg.to_radians().sin().max(1e-3),
        );
        lens.project(ray).is_some_and(|p| {
            p.x >= 1.0
                && p.y >= 1.0
                && p.x <= f64::from(size.0) - 2.0
                && p.y <= f64::from(size.1) - 2.0
        })
    })
}

/// Renders, spoils and measures one case with `lut measure`; checks the crossings and the
/// table built from them.
fn check(case: &Case, env: &TestEnv) {
    let target = Target::new(TargetOptions {
        phi_max_deg: case.phi_max,
        ..TargetOptions::default()
    })
    .unwrap();
    let rig = Rig::new(target.clone());
    let (w, h) = case.size;
    let photo = rig.render(case.lens.as_ref(), w, h, 3).unwrap();
    let (bytes, ext) = spoiled(&photo, case.spoil, 7);
    let name = format!("{}.{ext}", case.name);
    env.write(&name, bytes);
    let csv = format!("{}.csv", case.name);
    let overlay = format!("{}-overlay.png", case.name);
    let run = env
        .lut([
            "measure",
            &name,
            "--phi-max",
            &case.phi_max.to_string(),
            "-o",
            &csv,
            "--plot",
            &overlay,
        ])
        .ok();
    assert_contains(&run.stdout, "labelled");
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    let drawn = image::open(env.path(&overlay)).unwrap();
    assert_eq!((drawn.width(), drawn.height()), (w, h));
    if let Ok(dir) = std::env::var("LUT_MEASURE_KEEP") {
        for f in [&name, &overlay] {
            std::fs::copy(env.path(f), std::path::Path::new(&dir).join(f)).unwrap();
        }
    }
    let text = std::fs::read_to_string(env.path(&csv)).unwrap();
    assert_contains(&text, &format!("# image: {w}x{h}"));
    assert_contains(&text, &format!("from {name}"));
    let samples = Samples::parse(&text).unwrap();

    let errors: Vec<f64> = samples
        .as_slice()
        .iter()
        .map(|s| {
            let truth = case.lens.project(s.ray).unwrap();
            (s.pixel - truth).norm()
        })
        .collect();
    let wrong = errors.iter().filter(|&&e| e > 2.0).count();
    let (rms, max) = rms_max(&errors);
    let shown = target
        .rings_deg()
        .iter()
        .flat_map(|&phi| {
            target
                .columns_deg()
                .into_iter()
                .map(move |theta| (phi, theta))
        })
        .filter(|&(phi, theta)| visible(case.lens.as_ref(), case.size, phi, theta))
        .collect::<Vec<_>>();
    let labelled = shown
        .iter()
        .filter(|&&(phi, theta)| {
            samples.as_slice().iter().any(|s| {
                (s.ray.phi_deg() - phi).abs() < 1e-6 && (s.ray.theta_deg() - theta).abs() < 1e-6
            })
        })
        .count();

    let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(11);
    let mut table_errors = Vec::new();
    while table_errors.len() < 2000 {
        let phi = 88f64.to_radians() * rng.random::<f64>().sqrt();
        let ray = Ray::from_radians(phi, std::f64::consts::TAU * rng.random::<f64>());
        let inside =
            |t: Point2<f64>| t.x > 0.0 && t.y > 0.0 && t.x < f64::from(w) && t.y < f64::from(h);
        if let (Some(p), Some(truth)) = (table.pixel(ray), case.lens.project(ray))
            && inside(truth)
        {
            table_errors.push((p - truth).norm());
        }
    }
    let (table_rms, table_max) = rms_max(&table_errors);
    eprintln!(
        "{}: {} samples, crossings {rms:.3} px RMS / {max:.3} max, {labelled} of {} visible \
         labelled, {wrong} wrong; table {table_rms:.3} px RMS / {table_max:.3} max",
        case.name,
        samples.len(),
        shown.len()
    );
    assert_eq!(wrong, 0, "{}: wrongly labelled crossings", case.name);
    assert!(
        rms <= 0.1 && max <= 0.3,
        "{}: crossings {rms} px RMS, {max} max",
        case.name
    );
    assert!(
        labelled as f64 >= 0.98 * shown.len() as f64,
        "{}: {labelled} of {} visible crossings labelled",
        case.name,
        shown.len()
    );
    assert!(table_rms <= 0.15, "{}: table {table_rms} px RMS", case.name);
}

#[test]
fn crossings_measured_from_rendered_photos() {
    let env = TestEnv::new();
    let sharp = Spoil {
        blur_px: 0.0,
        vignetting: 1.0,
        gradient: 0.0,
        noise: 0.0,
        jpeg: None,
    };
    let real = REAL_PHOTO;
    let rough = Spoil {
        blur_px: 2.0,
        vignetting: 0.4,
        gradient: 0.5,
        noise: 0.02,
        jpeg: Some(75),
    };
    let cases = [
        Case {
            name: "equidistant-210-1000",
            lens: equidistant(1000, 1000, 105.0),
            size: (1000, 1000),
            spoil: sharp,
            phi_max: 100.0,
        },
        Case {
            name: "equidistant-190-1200",
            lens: equidistant(1200, 1200, 95.0),
            size: (1200, 1200),
            spoil: real,
            phi_max: 90.0,
        },
        Case {
            name: "kb-1600",
            lens: kannala_brandt(1600, 1200),
            size: (1600, 1200),
            spoil: real,
            phi_max: 90.0,
        },
        Case {
            name: "unified-2000",
            lens: unified(2000, 1500),
            size: (2000, 1500),
            spoil: real,
            phi_max: 90.0,
        },
        Case {
            name: "kb-full-frame-1600",
            lens: full_frame(1600, 1200),
            size: (1600, 1200),
            spoil: real,
            phi_max: 90.0,
        },
        Case {
            name: "kb-4000-rough",
            lens: kannala_brandt(4000, 3000),
            size: (4000, 3000),
            spoil: rough,
            phi_max: 90.0,
        },
    ];
    for case in &cases {
        check(case, &env);
    }
}

/// A plain photo: no blur, light or noise, PNG.
const PLAIN: Spoil = Spoil {
    blur_px: 0.0,
    vignetting: 1.0,
    gradient: 0.0,
    noise: 0.0,
    jpeg: None,
};

#[test]
fn a_photo_of_a_sheet_seen_from_its_back_is_measured_in_the_cameras_theta() {
    // The photo flipped left to right is what a lens sees of a sheet rolled the wrong way
    // round (printed side out, seen through a clear tube) in a mirrored lens.
    let env = TestEnv::new();
    let target = Target::new(TargetOptions::default()).unwrap();
    let lens = equidistant(900, 900, 95.0);
    let photo = Rig::new(target).render(lens.as_ref(), 900, 900, 2).unwrap();
    let flipped = image::imageops::flip_horizontal(&photo);
    let (bytes, _) = spoiled(&flipped, PLAIN, 1);
    env.write("flipped.png", bytes);
    let run = env.lut(["measure", "flipped.png", "-o", "s.csv"]).ok();
    assert_contains(&run.stdout, "sheet seen from its back (mirrored)");
    assert_contains(&run.stdout, "theta = 0 column at 180.0 deg");
    let samples = Samples::parse(&std::fs::read_to_string(env.path("s.csv")).unwrap()).unwrap();
    assert_eq!(samples.len(), 217);
    // Theta grows counter-clockwise in the photo from the theta = 0 column, now on the left:
    // the crossing labelled (phi, theta) is the flipped lens' ray (phi, 180 - theta) seen
    // from the theta = 0 column at 180 degrees, that is the sheet's column -theta.
    for s in samples.as_slice() {
        let original = Ray::from_radians(s.ray.phi_rad, -s.ray.theta_rad);
        let truth = lens.project(original).unwrap();
        let mirrored = Point2::new(899.0 - truth.x, truth.y);
        assert!(
            (s.pixel - mirrored).norm() < 0.3,
            "{:?}: {} vs {}",
            s.ray,
            s.pixel,
            mirrored
        );
    }
}

#[test]
fn photos_that_cannot_be_measured_say_why() {
    let env = TestEnv::new();
    let target = Target::new(TargetOptions::default()).unwrap();
    let lens = equidistant(800, 800, 95.0);
    let photo = Rig::new(target).render(lens.as_ref(), 800, 800, 2).unwrap();
    let write = |name: &str, photo: &Photo, spoil: Spoil| {
        env.write(name, spoiled(photo, spoil, 3).0);
    };

    let mut dark = photo.clone();
    dark.pixels_mut().for_each(|p| p[0] *= 0.002);
    write("dark.png", &dark, PLAIN);
    let run = env.lut(["measure", "dark.png", "-o", "s.csv"]).failed();
    assert_contains(&run.stderr, "dark.png: the photo is too dark");

    write(
        "blurred.png",
        &photo,
        Spoil {
            blur_px: 6.0,
            ..PLAIN
        },
    );
    let run = env.lut(["measure", "blurred.png", "-o", "s.csv"]).failed();
    assert_contains(&run.stderr, "blurred.png: only");
    assert_contains(&run.stderr, "out of focus");

    write("sharp.png", &photo, PLAIN);
    let run = env
        .lut(["measure", "sharp.png", "--theta-step", "20", "-o", "s.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "no dot is ringed by 18 evenly spread dots (the target's first ring); the photo shows \
         rings of 24 dots",
    );

    // A geometry of another ring step: the dots' size gives it away.
    let run = env
        .lut(["measure", "sharp.png", "--phi-step", "15", "-o", "s.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "sharp.png: the first ring lies where a 10.5-degree ring step would put it",
    );
    assert_contains(&run.stderr, "--phi-step 15 says 15");

    let report = Target::new(TargetOptions {
        layout: lut_core::target::Layout::Report,
        ..TargetOptions::default()
    })
    .unwrap();
    let hand = Rig::new(report).render(lens.as_ref(), 800, 800, 2).unwrap();
    write("report.png", &hand, PLAIN);
    let run = env.lut(["measure", "report.png", "-o", "s.csv"]).failed();
    assert_contains(&run.stderr, "the sheet of the dot layout");

    // Nothing is written when the photo cannot be measured; an existing output is kept.
    assert!(!env.path("s.csv").exists());
    env.write("kept.csv", "phi_deg,theta_deg,x,y\n");
    env.lut(["measure", "dark.png", "-o", "kept.csv"]).failed();
    assert_eq!(
        std::fs::read_to_string(env.path("kept.csv")).unwrap(),
        "phi_deg,theta_deg,x,y\n"
    );
    let run = env
        .lut(["measure", "sharp.png", "-o", "sharp.png"])
        .failed();
    assert_contains(&run.stderr, "would replace the input sharp.png");
    let run = env
        .lut(["measure", "sharp.png", "--phi-step", "0", "-o", "s.csv"])
        .failed();
    assert_contains(&run.stderr, "--phi-step 0: phi step 0 deg must be positive");
    let run = env
        .lut(["measure", "sharp.png", "-o", "s.csv", "--plot", "o.jpg"])
        .failed();
    assert_contains(&run.stderr, "--plot o.jpg: the overlay is a PNG");
    let run = env.lut(["measure", "missing.jpg", "-o", "s.csv"]).failed();
    assert_contains(&run.stderr, "missing.jpg");
}

/// A photo of a sheet of 10-degree rings, as a real one (blurred, unevenly lit, noisy, JPEG),
/// through the equidistant 190-degree lens; and of one of 20-degree rings.
fn ring_step_photos(env: &TestEnv) {
    let real = REAL_PHOTO;
    let lens = equidistant(1000, 1000, 95.0);
    for (name, step) in [("ten.jpg", 10.0), ("twenty.jpg", 20.0)] {
        let target = Target::new(TargetOptions {
            phi_step_deg: step,
            ..TargetOptions::default()
        })
        .unwrap();
        let photo = Rig::new(target)
            .render(lens.as_ref(), 1000, 1000, 2)
            .unwrap();
        env.write(name, spoiled(&photo, real, 5).0);
    }
}

#[test]
fn a_ring_step_the_dots_contradict_is_refused_unless_trusted() {
    let env = TestEnv::new();
    ring_step_photos(&env);
    // The 10-degree sheet read as a 20-degree one: every sample's phi would be twice the
    // truth. Refused, with the estimate and the step to pass; nothing written.
    let run = env
        .lut(["measure", "ten.jpg", "--phi-step", "20", "-o", "s.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "error: ten.jpg: the first ring lies where a 11.4-degree ring step would put it (its \
         distance from the cap dot over its dots' size); --phi-step 20 says 20: print and \
         photograph the sheet made with the step you give, or pass the sheet's step (about 8.7 \
         to 11.4 degrees by this estimate, e.g. --phi-step 10); --trust-phi-step measures with \
         20 all the same",
    );
    assert!(!env.path("s.csv").exists());
    // The step it suggests measures the photo without a word.
    let run = env
        .lut(["measure", "ten.jpg", "--phi-step", "10", "-o", "s.csv"])
        .ok();
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    let right = Samples::parse(&std::fs::read_to_string(env.path("s.csv")).unwrap()).unwrap();
    // With --trust-phi-step the user's step is taken: the same dots, every phi doubled.
    let run = env
        .lut([
            "measure",
            "ten.jpg",
            "--phi-step",
            "20",
            "--trust-phi-step",
            "-o",
            "t.csv",
        ])
        .ok();
    assert_contains(
        &run.stdout,
        "warning: the first ring's dots look like phi 11.4 deg from their size, not the 20 deg \
         of --phi-step; measured with 20 as --trust-phi-step says",
    );
    let trusted = Samples::parse(&std::fs::read_to_string(env.path("t.csv")).unwrap()).unwrap();
    assert_eq!(trusted.len(), 1 + 4 * 24);
    for s in trusted.as_slice() {
        let twin = right
            .as_slice()
            .iter()
            .find(|r| (r.pixel - s.pixel).norm() < 1e-9)
            .expect("the same dot");
        assert!((s.ray.phi_deg() - 2.0 * twin.ray.phi_deg()).abs() < 1e-9);
    }

    // The 20-degree sheet read as a 10-degree one: the estimate reads high, as blur makes it
    // read, and the message says so.
    let run = env
        .lut(["measure", "twenty.jpg", "--phi-step", "10", "-o", "s.csv"])
        .failed();
    assert_contains(
        &run.stderr,
        "twenty.jpg: the first ring lies where a 23.0-degree ring step would put it",
    );
    assert_contains(
        &run.stderr,
        "(about 17.7 to 23.0 degrees by this estimate, e.g. --phi-step 20); a photo blurred \
         over small dots reads high too: if the sheet was made with --phi-step 10, \
         --trust-phi-step measures it",
    );
    env.lut(["measure", "twenty.jpg", "--phi-step", "20", "-o", "s.csv"])
        .ok();
}

/// An ideal equidistant lens that sees `half_fov` degrees off its axis, its image circle
/// `fill` of the frame's height across, centred in a square frame of `size` pixels.
fn circle(size: u32, half_fov: f64, fill: f64) -> Box<dyn LensModel> {
    let f = 0.5 * fill * f64::from(size) / half_fov.to_radians();
    let c = f64::from(size - 1) / 2.0;
    let lens = Box::new(Ideal::new(IdealProjection::Equidistant, f, Point2::new(c, c)).unwrap());
    Box::new(Capped::new(lens, half_fov.to_radians()).unwrap())
}

#[test]
fn crossings_outside_the_image_circle_are_not_counted_without_a_dot() {
    // The image circle cuts the sheet: on its edge (the 70-degree ring's dots cut in half),
    // just past a ring (the 70-degree ring 2 degrees outside it, where the paper's white
    // reaches the black), inside the frame or filling its height. The photo is black past
    // it: no crossing there is on the paper.
    let env = TestEnv::new();
    let target = Target::new(TargetOptions::default()).unwrap();
    let real = REAL_PHOTO;
    let cases = [
        ("edge.png", 900, circle(900, 70.0, 1.0), PLAIN, 6),
        ("past.jpg", 900, circle(900, 68.0, 1.0), real, 6),
        ("small.jpg", 1000, circle(1000, 70.0, 0.7), real, 6),
        ("wide.png", 900, circle(900, 85.0, 0.95), PLAIN, 8),
    ];
    for (name, size, lens, spoil, rings) in &cases {
        let photo = Rig::new(target.clone())
            .render(lens.as_ref(), *size, *size, 2)
            .unwrap();
        env.write(name, spoiled(&photo, *spoil, 2).0);
        let run = env.lut(["measure", name, "-o", "s.csv"]).ok();
        assert_contains(
            &run.stdout,
            &format!(
                "{name}: {} crossings and the end-cap dot labelled; 0 dots left out, 0 \
                 crossings on the paper without a dot",
                rings * 24
            ),
        );
        let text = std::fs::read_to_string(env.path("s.csv")).unwrap();
        assert_contains(
            &text,
            "0 dots left out; 0 crossings on the paper without a dot",
        );
    }

    // Crossings whited out on the paper are counted, and only they.
    let lens = circle(900, 70.0, 1.0);
    let mut photo = Rig::new(target).render(lens.as_ref(), 900, 900, 2).unwrap();
    let gone = [(30.0, 45.0), (50.0, 120.0), (60.0, 300.0)];
    for &(phi, theta) in &gone {
        let p = lens.project(Ray::from_degrees(phi, theta)).unwrap();
        for y in (p.y - 12.0) as u32..=(p.y + 12.0) as u32 {
            for x in (p.x - 12.0) as u32..=(p.x + 12.0) as u32 {
                photo.put_pixel(x, y, Luma([1.0]));
            }
        }
    }
    env.write("gone.png", spoiled(&photo, PLAIN, 2).0);
    let run = env.lut(["measure", "gone.png", "-o", "s.csv"]).ok();
    assert_contains(
        &run.stdout,
        "gone.png: 141 crossings and the end-cap dot labelled; 0 dots left out, 3 crossings on \
         the paper without a dot",
    );
    let text = std::fs::read_to_string(env.path("s.csv")).unwrap();
    assert_contains(
        &text,
        "141 crossings and the end-cap dot; 0 dots left out; 3 crossings",
    );
}

#[test]
fn the_samples_and_the_overlay_need_two_files() {
    let env = TestEnv::new();
    let target = Target::new(TargetOptions::default()).unwrap();
    let photo = Rig::new(target)
        .render(equidistant(600, 600, 95.0).as_ref(), 600, 600, 1)
        .unwrap();
    env.write("p.png", spoiled(&photo, PLAIN, 1).0);
    std::fs::create_dir(env.path("real")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(env.path("real"), env.path("link")).unwrap();
    let mut pairs = vec![
        ("x.png", "x.png"),
        ("x.png", "./x.png"),
        ("x.png", "real/../x.png"),
    ];
    if cfg!(unix) {
        pairs.push(("real/x.png", "link/x.png"));
    }
    for (output, plot) in pairs {
        let run = env
            .lut(["measure", "p.png", "-o", output, "--plot", plot])
            .failed();
        assert_contains(
            &run.stderr,
            &format!(
                "-o {output} and --plot {plot} name the same file: each output needs a name of \
                 its own"
            ),
        );
        assert!(!env.path(output).exists() && !env.path(plot).exists());
    }
    // Once the file exists too (check_output's comparison of existing files).
    env.write("y.png", "old");
    let run = env
        .lut(["measure", "p.png", "-o", "y.png", "--plot", "./y.png"])
        .failed();
    assert_contains(&run.stderr, "y.png");
    assert_eq!(std::fs::read_to_string(env.path("y.png")).unwrap(), "old");
    env.lut(["measure", "p.png", "-o", "x.png", "--plot", "y.png"])
        .ok();
}

/// The rig's own error: the table built from a photo taken with the lens' projection centre
/// 1 mm off the tube's axis, or 1 mm along it, against the true lens (README, "Measuring a
/// lens"). Run with `cargo test --release -p lut-cli --test workspace measure_rig_offset --
/// --ignored --nocapture`.
#[test]
#[ignore = "a measurement: prints the table error per millimetre of rig offset"]
fn measure_rig_offset() {
    let target = Target::new(TargetOptions::default()).unwrap();
    let (w, h) = (1600, 1200);
    let lens = kannala_brandt(w, h);
    for (what, offset) in [
        ("on the axis", nalgebra::Vector3::zeros()),
        (
            "1 mm across the axis",
            nalgebra::Vector3::new(1.0, 0.0, 0.0),
        ),
        (
            "1 mm along the axis (towards the cap)",
            nalgebra::Vector3::new(0.0, 0.0, 1.0),
        ),
        (
            "0.2 mm across the axis",
            nalgebra::Vector3::new(0.2, 0.0, 0.0),
        ),
        (
            "0.2 mm along the axis",
            nalgebra::Vector3::new(0.0, 0.0, 0.2),
        ),
    ] {
        let rig = Rig::new(target.clone()).with_lens_offset_mm(offset);
        let photo = rig.render(lens.as_ref(), w, h, 3).unwrap();
        let m = lut_core::measure::measure(&photo, &target).unwrap();
        let table = Table::from_samples(&m.samples, &TableOptions::default()).unwrap();
        let mut rng = StdRng::seed_from_u64(5);
        let (mut errors, mut inner) = (Vec::new(), Vec::new());
        while errors.len() < 4000 {
            let phi = 90f64.to_radians() * rng.random::<f64>().sqrt();
            let ray = Ray::from_radians(phi, std::f64::consts::TAU * rng.random::<f64>());
            if let (Some(p), Some(truth)) = (table.pixel(ray), lens.project(ray)) {
                let e = (p - truth).norm();
                errors.push(e);
                if phi <= 60f64.to_radians() {
                    inner.push(e);
                }
            }
        }
        let (rms, max) = rms_max(&errors);
        let (inner_rms, inner_max) = rms_max(&inner);
        eprintln!(
            "{what}: {} samples; table {rms:.2} px RMS / {max:.2} max to phi 90, \
             {inner_rms:.2} / {inner_max:.2} to phi 60",
            m.samples.len()
        );
    }
}

/// Writes the README's example: a rendered photo of the target through the Kannala-Brandt
/// lens, spoiled as a real one, and `lut measure`'s overlay of it. Run with `cargo test
/// --release -p lut-cli --test workspace write_readme_example -- --ignored`.
#[test]
#[ignore = "writes docs/measure-photo.jpg and docs/measure-overlay.jpg"]
fn write_readme_example() {
    let env = TestEnv::new();
    let target = Target::new(TargetOptions::default()).unwrap();
    let (w, h) = (1200, 900);
    let lens = kannala_brandt(w, h);
    let photo = Rig::new(target).render(lens.as_ref(), w, h, 3).unwrap();
    let spoil = Spoil {
        blur_px: 0.8,
        vignetting: 0.6,
        gradient: 0.3,
        noise: 0.01,
        jpeg: Some(85),
    };
    let docs = crate::util::repo_root().join("docs");
    std::fs::write(docs.join("measure-photo.jpg"), spoiled(&photo, spoil, 7).0).unwrap();
    let photo_path = docs.join("measure-photo.jpg");
    let photo_arg = photo_path.to_str().unwrap();
    env.lut(["measure", photo_arg, "-o", "s.csv", "--plot", "overlay.png"])
        .ok();
    let overlay = image::open(env.path("overlay.png")).unwrap().to_rgb8();
    let mut bytes = Vec::new();
    let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 85);
    overlay.write_with_encoder(encoder).unwrap();
    std::fs::write(docs.join("measure-overlay.jpg"), bytes).unwrap();
}
