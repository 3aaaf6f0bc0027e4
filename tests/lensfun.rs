//! lensfun's lenses by name and by EXIF, on the shipped excerpt of its database
//! (`tests/lensfun/lenses.xml`): `lut samples --lensfun` and `lut undistort --lens auto` on
//! photos with real EXIF tags written into them. The agreement with lensfun itself, on the
//! whole database, is `scripts/lensfun_check.sh`.

use crate::util::{TestEnv, assert_contains, repo_root};
use std::path::{Path, PathBuf};

fn database() -> PathBuf {
    repo_root().join("tests/lensfun/lenses.xml")
}

/// What EXIF tags a test photo gets.
#[derive(Default)]
struct Tags<'a> {
    make: Option<&'a str>,
    model: Option<&'a str>,
    lens_model: Option<&'a str>,
    focal_mm: Option<(u32, u32)>,
}

/// A JPEG of `w` x `h` (a gradient) with `tags` in an APP1 EXIF segment, as cameras write it;
/// no segment at all when `tags` is `None`.
fn photo(env: &TestEnv, name: &str, w: u32, h: u32, tags: Option<Tags>) -> PathBuf {
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb([
            (x * 255 / w) as u8,
            (y * 255 / h) as u8,
            ((x + y) % 256) as u8,
        ])
    });
    let mut jpeg = Vec::new();
    image::DynamicImage::ImageRgb8(img)
        .write_to(
            &mut std::io::Cursor::new(&mut jpeg),
            image::ImageFormat::Jpeg,
        )
        .unwrap();
    let Some(tags) = tags else {
        return env.write(name, jpeg);
    };
    let ascii = |tag, text: &str| exif::Field {
        tag,
        ifd_num: exif::In::PRIMARY,
        value: exif::Value::Ascii(vec![text.as_bytes().to_vec()]),
    };
    let mut fields = Vec::new();
    if let Some(v) = tags.make {
        fields.push(ascii(exif::Tag::Make, v));
    }
    if let Some(v) = tags.model {
        fields.push(ascii(exif::Tag::Model, v));
    }
    if let Some(v) = tags.lens_model {
        fields.push(ascii(exif::Tag::LensModel, v));
    }
    if let Some((num, denom)) = tags.focal_mm {
        fields.push(exif::Field {
            tag: exif::Tag::FocalLength,
            ifd_num: exif::In::PRIMARY,
            value: exif::Value::Rational(vec![exif::Rational { num, denom }]),
        });
    }
    let mut writer = exif::experimental::Writer::new();
    for f in &fields {
        writer.push_field(f);
    }
    let mut tiff = std::io::Cursor::new(Vec::new());
    writer.write(&mut tiff, false).unwrap();
    let tiff = tiff.into_inner();
    // SOI, then APP1 "Exif\0\0" + the TIFF structure, then the rest of the JPEG.
    let mut out = jpeg[..2].to_vec();
    out.extend([0xFF, 0xE1]);
    out.extend(u16::try_from(tiff.len() + 8).unwrap().to_be_bytes());
    out.extend(b"Exif\0\0");
    out.extend(&tiff);
    out.extend(&jpeg[2..]);
    env.write(name, out)
}

fn header(csv: &Path) -> String {
    std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_owned()
}

/// The photos of one shoot: three makers' cameras and lenses as their EXIF names them (Canon
/// without the maker in front of the lens, Olympus with its own short name), one manual lens
/// that EXIF does not name, one lens lensfun does not know, one photo without EXIF.
fn shoot(env: &TestEnv) {
    let tags = |make, model, lens, focal| Tags {
        make: Some(make),
        model: Some(model),
        lens_model: lens,
        focal_mm: Some(focal),
    };
    let d = "photos";
    photo(
        env,
        &format!("{d}/canon.jpg"),
        240,
        160,
        Some(tags(
            "Canon",
            "Canon EOS 5D Mark III",
            Some("EF8-15mm f/4L FISHEYE USM"),
            (12, 1),
        )),
    );
    photo(
        env,
        &format!("{d}/nikon.jpg"),
        240,
        160,
        Some(tags(
            "NIKON CORPORATION",
            "NIKON D7100",
            Some("AF DX Fisheye-Nikkor 10.5mm f/2.8G ED"),
            (105, 10),
        )),
    );
    photo(
        env,
        &format!("{d}/olympus.jpg"),
        200,
        150,
        Some(tags(
            "OLYMPUS IMAGING CORP.",
            "E-M5",
            Some("OLYMPUS M.8mm F1.8"),
            (8, 1),
        )),
    );
    photo(
        env,
        &format!("{d}/samyang.jpg"),
        240,
        160,
        Some(tags("NIKON CORPORATION", "NIKON D7100", None, (8, 1))),
    );
    photo(
        env,
        &format!("{d}/ttartisan.jpg"),
        240,
        160,
        Some(tags(
            "Canon",
            "Canon EOS 5D Mark III",
            Some("TTArtisan 7.5mm f/2 Fisheye"),
            (75, 10),
        )),
    );
    photo(env, &format!("{d}/plain.jpg"), 240, 160, None);
}

#[test]
fn photos_are_corrected_with_the_lens_their_exif_names() {
    let env = TestEnv::new();
    shoot(&env);
    let db = database();
    let run = env
        .lut([
            "undistort",
            "--lens",
            "auto",
            "photos",
            "-o",
            "out",
            "--verbose",
            "--lensfun-db",
            db.to_str().unwrap(),
            "--fov",
            "100",
            "--radius",
            "80",
        ])
        .failed();
    // Each lens picked, the zoom at the focal length EXIF gives.
    assert_contains(&run.stderr, "'Canon EF 8-15mm f/4L Fisheye USM' at 12 mm");
    assert_contains(
        &run.stderr,
        "'Nikon AF DX Fisheye-Nikkor 10.5mm f/2.8G ED' at 10.5 mm",
    );
    assert_contains(
        &run.stderr,
        "'Olympus M.Zuiko Digital ED 8mm f/1.8 Fisheye Pro' at 8 mm",
    );
    let mut written = crate::util::names(&env.path("out"));
    written.sort();
    assert_eq!(written, ["canon.png", "nikon.png", "olympus.png"]);
    // The others fail by name, with what EXIF said.
    assert_contains(
        &run.stderr,
        "samyang.jpg: its EXIF names no lens (EXIF: Make 'NIKON CORPORATION', Model 'NIKON \
         D7100', no LensModel, FocalLength 8 mm)",
    );
    assert_contains(
        &run.stderr,
        "ttartisan.jpg: no lens in lensfun's database matches 'TTArtisan 7.5mm f/2 Fisheye' for \
         the Canon EF mount of the camera 'Canon EOS 5D Mark III' (EXIF: Make 'Canon', Model \
         'Canon EOS 5D Mark III', LensModel 'TTArtisan 7.5mm f/2 Fisheye', FocalLength 7.5 mm); \
         nearest: ",
    );
    assert_contains(&run.stderr, "plain.jpg: it has no EXIF to name its lens");

    // A lens named on the command line corrects the photo EXIF left unnamed.
    env.lut([
        "undistort",
        "--lens",
        "samyang 8mm fish-eye",
        "photos/samyang.jpg",
        "-o",
        "out",
        "--lensfun-db",
        db.to_str().unwrap(),
        "--fov",
        "100",
        "--radius",
        "80",
    ])
    .ok();
    assert!(env.path("out/samyang.png").exists());
}

/// `--lens auto` corrects a photo as the table of `lut samples --lensfun auto --image`
/// of that photo does: the same lens, focal length and frame, the same table.
#[test]
fn lens_auto_is_the_table_of_the_photos_own_samples() {
    let env = TestEnv::new();
    shoot(&env);
    let db = database();
    let db = db.to_str().unwrap();
    let run = env
        .lut([
            "samples",
            "--lensfun",
            "auto",
            "--image",
            "photos/canon.jpg",
            "--lensfun-db",
            db,
            "-o",
            "canon.csv",
        ])
        .ok();
    assert_contains(&run.stdout, "in a 240x160 image");
    let head = header(&env.path("canon.csv"));
    assert_contains(&head, "lensfun lens 'Canon EF 8-15mm f/4L Fisheye USM' (");
    assert_contains(
        &head,
        "equisolid, calibrated at crop factor 1) at 12 mm on the camera 'Canon EOS 5D Mark III'",
    );
    env.lut([
        "undistort",
        "canon.csv",
        "photos/canon.jpg",
        "-o",
        "by-table",
        "--fov",
        "100",
        "--radius",
        "80",
    ])
    .ok();
    env.lut([
        "undistort",
        "--lens",
        "auto",
        "photos/canon.jpg",
        "-o",
        "by-lens",
        "--lensfun-db",
        db,
        "--fov",
        "100",
        "--radius",
        "80",
    ])
    .ok();
    let a = image::open(env.path("by-table/canon.png"))
        .unwrap()
        .to_rgb8();
    let b = image::open(env.path("by-lens/canon.png"))
        .unwrap()
        .to_rgb8();
    // The samples file keeps its pixels to the digits it prints, so the two tables differ in
    // rounding only: a level here and there.
    let d = crate::util::differences(&a, &b);
    assert!(
        d.max <= 2 && d.mean < 0.01,
        "the two corrections differ: {d:?}"
    );
}

#[test]
fn names_are_matched_as_lensfun_matches_them() {
    let env = TestEnv::new();
    let db = database();
    let db = db.to_str().unwrap();
    let samples = |lens: &str, extra: &[&str]| {
        let mut args = vec![
            "samples",
            "--lensfun",
            lens,
            "--size",
            "300x200",
            "--lensfun-db",
            db,
            "-o",
            "s.csv",
        ];
        args.extend(extra);
        env.lut(args)
    };
    // Case, punctuation, word order and the maker in front do not count.
    samples("fisheye-NIKKOR 10.5MM nikon", &["--camera", "nikon d7100"]).ok();
    let head = header(&env.path("s.csv"));
    assert_contains(&head, "'Nikon AF DX Fisheye-Nikkor 10.5mm f/2.8G ED'");
    assert_contains(&head, "on the camera 'Nikon D7100'");
    // No camera: the lens' own crop factor; a zoom needs its focal length.
    let run = samples("canon 8-15", &[]).failed();
    assert_contains(
        &run.stderr,
        "'Canon EF 8-15mm f/4L Fisheye USM' is a zoom (8 to 15 mm)",
    );
    samples("canon 8-15", &["--focal", "9"]).ok();
    assert_contains(
        &header(&env.path("s.csv")),
        "at 9 mm on a frame of crop factor 1 (the lens' calibration's",
    );
    // An unknown name lists the nearest; a camera whose mount the lens lacks rules it out.
    let run = samples("Zeiss 15mm fisheye", &[]).failed();
    assert_contains(
        &run.stderr,
        "no lens in lensfun's database matches 'Zeiss 15mm fisheye'",
    );
    assert_contains(&run.stderr, "nearest: '");
    let run = samples("Nikkor 10.5mm", &["--camera", "EOS 5D Mark III"]).failed();
    assert_contains(&run.stderr, "for the Canon EF mount of the camera");
    let run = samples("samyang", &["--camera", "Pentax K-1"]).failed();
    assert_contains(
        &run.stderr,
        "--camera Pentax K-1: no camera in lensfun's database matches",
    );
    // Flags of other models do not apply.
    let run = samples("samyang", &["--k", "0.1"]).failed();
    assert_contains(&run.stderr, "--k does not apply to --lensfun");
}

/// A clip's container tags pick its lens as a photo's EXIF does: the QuickTime keys an iPhone
/// writes (make, model, lens, 35 mm equivalent focal length) give the same lens, camera and
/// focal length, so the same clip, as naming them on the command line; a clip without them
/// fails by name with what it said.
#[test]
fn a_clips_tags_pick_its_lens_as_exif_does() {
    if !crate::util::ffmpeg() {
        return;
    }
    let env = TestEnv::new();
    let db = database();
    let db = db.to_str().unwrap();
    let make = |name: &str, tags: &[&str]| {
        let mut command = std::process::Command::new("ffmpeg");
        command
            .args(["-v", "error", "-y", "-nostdin", "-f", "lavfi", "-i"])
            .args([
                "testsrc2=size=240x160:rate=10",
                "-frames:v",
                "5",
                "-c:v",
                "libx264",
            ])
            .args(["-pix_fmt", "yuv420p", "-movflags", "use_metadata_tags"])
            .current_dir(env.dir.path());
        for tag in tags {
            command.args(["-metadata", tag]);
        }
        assert!(command.arg(name).status().unwrap().success());
    };
    make(
        "tagged.mov",
        &[
            "com.apple.quicktime.make=Canon",
            "com.apple.quicktime.model=Canon EOS 5D Mark III",
            "com.apple.quicktime.camera.lens_model=Canon EF 8-15mm f/4L Fisheye USM",
            "com.apple.quicktime.camera.focal_length.35mm_equivalent=12",
        ],
    );
    make("plain.mov", &[]);
    let view = ["--fov", "100", "--radius", "80", "--size", "240x160"];
    let lens = |more: &[&str]| {
        let mut args = vec!["undistort", "--lens"];
        args.extend(more);
        args.extend(["--lensfun-db", db, "--verbose"]);
        args.extend(view);
        env.lut(args)
    };
    let run = lens(&["auto", "tagged.mov", "plain.mov", "-o", "auto"]).failed();
    assert_contains(
        &run.stderr,
        "tagged.mov: 'Canon EF 8-15mm f/4L Fisheye USM' at 12 mm",
    );
    assert_contains(
        &run.stderr,
        "plain.mov: its tags name no lens (the clip's tags: no make, no model, no \
         com.apple.quicktime.camera.lens_model, no focal length); give the lens' name with \
         --lens",
    );
    lens(&[
        "canon 8-15 fisheye",
        "--camera",
        "Canon EOS 5D Mark III",
        "--focal",
        "12",
        "tagged.mov",
        "-o",
        "named",
    ])
    .ok();
    let frames = |clip: &str| {
        let out = std::process::Command::new("ffmpeg")
            .args(["-v", "error", "-nostdin", "-i", clip, "-f", "rawvideo", "-"])
            .current_dir(env.dir.path())
            .output()
            .unwrap();
        assert!(out.status.success());
        out.stdout
    };
    let (a, b) = (frames("auto/tagged.mp4"), frames("named/tagged.mp4"));
    assert_eq!(a.len(), 5 * 240 * 160 * 3 / 2);
    assert!(a == b, "the two clips differ");
}
