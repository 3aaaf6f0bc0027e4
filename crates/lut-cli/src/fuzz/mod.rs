//! Fuzzing on stable Rust: every reader of untrusted input (samples, rays, control points, the
//! report's grid files, `.lut` tables, calibration files, photos) is run on inputs made by
//! mutating real ones (proptest generates the mutations and shrinks a failing input to a small
//! one), for a time budget each: `LUT_FUZZ_SECONDS` (2 by default, what CI runs;
//! `scripts/fuzz.sh` gives minutes). A reader may refuse an input, never panic, and never take
//! more than [`MEMORY_LIMIT`] for it (metered by [`metered_alloc`]); what it accepts must
//! survive being written back where the format allows.

#[path = "../../../../tests/bomb_png.rs"]
mod bomb_png;
mod metered_alloc;

use proptest::prelude::*;
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, TestRunner};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lut_core::{Ray, Samples, Table, degree_grid::DegreeGrid};

/// One change to an input.
#[derive(Debug, Clone)]
enum Mutation {
    /// Flips a bit of the byte at a fraction of the way through.
    Flip(f64, u8),
    /// Sets a byte to an interesting value.
    Set(f64, u8),
    /// Inserts bytes.
    Insert(f64, Vec<u8>),
    /// Removes up to so many bytes.
    Remove(f64, usize),
    /// Repeats a stretch of the input after itself.
    Repeat(f64, usize),
    /// Cuts the input short.
    Cut(f64),
}

/// Bytes that parsers treat specially, more likely than others.
const INTERESTING: &[u8] = b"\x00\xff\x7f\x80-+.,;:eEnN0129 \t\r\n#()<>[]{}\"'x";

fn byte() -> impl Strategy<Value = u8> {
    prop_oneof![proptest::sample::select(INTERESTING), any::<u8>()]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    // Where in the input, as a fraction of its length: anywhere, or (half the time) near the
    // start, where binary formats keep their headers.
    let at = prop_oneof![0.0..1.0f64, (0.0..1.0f64).prop_map(|f| f.powi(4))];
    prop_oneof![
        (at.clone(), 0..8u8).prop_map(|(a, b)| Mutation::Flip(a, b)),
        (at.clone(), byte()).prop_map(|(a, b)| Mutation::Set(a, b)),
        (at.clone(), proptest::collection::vec(byte(), 1..16))
            .prop_map(|(a, b)| Mutation::Insert(a, b)),
        (at.clone(), 1..64usize).prop_map(|(a, n)| Mutation::Remove(a, n)),
        (at.clone(), 1..256usize).prop_map(|(a, n)| Mutation::Repeat(a, n)),
        at.prop_map(Mutation::Cut),
    ]
}

impl Mutation {
    fn apply(&self, bytes: &mut Vec<u8>) {
        let at = |f: f64, len: usize| ((f * len as f64) as usize).min(len);
        match self {
            Mutation::Flip(f, bit) if !bytes.is_empty() => {
                let i = at(*f, bytes.len() - 1);
                bytes[i] ^= 1 << bit;
            }
            Mutation::Set(f, b) if !bytes.is_empty() => {
                let i = at(*f, bytes.len() - 1);
                bytes[i] = *b;
            }
            Mutation::Insert(f, new) => {
                let i = at(*f, bytes.len());
                bytes.splice(i..i, new.iter().copied());
            }
            Mutation::Remove(f, n) => {
                let i = at(*f, bytes.len());
                bytes.drain(i..(i + n).min(bytes.len()));
            }
            Mutation::Repeat(f, n) => {
                let i = at(*f, bytes.len());
                let stretch = bytes[i..(i + n).min(bytes.len())].to_vec();
                let end = i + stretch.len();
                bytes.splice(end..end, stretch);
            }
            Mutation::Cut(f) => bytes.truncate(at(*f, bytes.len())),
            _ => {}
        }
    }
}

/// The most a reader may have live for one fuzz input: every reader's limits (1 megapixel for
/// photos here, the sizes the formats allow) keep a real one far below.
const MEMORY_LIMIT: usize = 256 << 20;

/// The memory limit of the fuzz target that builds tables (see its comment).
const BUILD_MEMORY_LIMIT: usize = 1 << 30;

/// A seed (its index) and the mutations made to it.
fn inputs(seeds: usize) -> impl Strategy<Value = (usize, Vec<Mutation>)> {
    (0..seeds, proptest::collection::vec(mutation(), 0..12))
}

fn budget() -> Duration {
    let seconds = std::env::var("LUT_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(2.0);
    Duration::from_secs_f64(seconds)
}

/// Runs `target` on mutated `seeds` (name, bytes) for the budget. A panic, or more than
/// [`MEMORY_LIMIT`] live, is shrunk to the smallest input that still fails, saved under
/// `target/fuzz-findings/`, and fails the test.
fn fuzz(name: &str, seeds: &[(String, Vec<u8>)], target: impl Fn(&str, &[u8])) {
    fuzz_within(name, seeds, MEMORY_LIMIT, target);
}

/// [`fuzz`] with a memory limit of its own.
fn fuzz_within(
    name: &str,
    seeds: &[(String, Vec<u8>)],
    memory_limit: usize,
    target: impl Fn(&str, &[u8]),
) {
    let mut runner = TestRunner::new(Config {
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = inputs(seeds.len());
    let run = |(seed, mutations): &(usize, Vec<Mutation>)| {
        let (seed_name, bytes) = &seeds[*seed];
        let mut bytes = bytes.clone();
        for m in mutations {
            m.apply(&mut bytes);
        }
        let (result, peak) = metered_alloc::metered(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| target(seed_name, &bytes)))
        });
        (result.is_err() || peak > memory_limit, bytes)
    };
    let (started, mut count, mut slowest) = (Instant::now(), 0u64, Duration::ZERO);
    while started.elapsed() < budget() {
        let mut tree = strategy
            .new_tree(&mut runner)
            .expect("the strategy has no filters");
        let one = Instant::now();
        let (failed, mut bytes) = run(&tree.current());
        slowest = slowest.max(one.elapsed());
        count += 1;
        if failed {
            // Shrink: simpler inputs as long as they still fail. The last one that failed is
            // kept (where shrinking ends, the tree's current value may be one that passed).
            let mut seed = tree.current().0;
            while tree.simplify() {
                let (failed, simpler) = run(&tree.current());
                if failed {
                    (bytes, seed) = (simpler, tree.current().0);
                } else if !tree.complicate() {
                    break;
                }
            }
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fuzz-findings");
            let _ = std::fs::create_dir_all(&dir);
            let file = dir.join(format!("{name}-{count}"));
            let _ = std::fs::write(&file, &bytes);
            panic!(
                "{name}: a panic or more than {} MiB live on {} bytes from the seed {} (saved as {})",
                memory_limit >> 20,
                bytes.len(),
                seeds[seed].0,
                file.display()
            );
        }
    }
    #[allow(clippy::print_stderr)]
    {
        eprintln!(
            "fuzz {name}: {count} inputs in {:.1} s, none panicked; the slowest took {:.1} ms",
            started.elapsed().as_secs_f64(),
            slowest.as_secs_f64() * 1e3
        );
    }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The files of a folder under the repository, as seeds.
fn seeds_in(folders: &[&str]) -> Vec<(String, Vec<u8>)> {
    let mut seeds = Vec::new();
    for folder in folders {
        let dir = repo().join(folder);
        let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("a readable entry").path())
            .filter(|p| p.is_file())
            .collect();
        paths.sort();
        for path in paths {
            let name = path.file_name().expect("a file").to_string_lossy().into();
            seeds.push((name, std::fs::read(&path).expect("a readable seed")));
        }
    }
    seeds
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn fuzz_samples_and_tables_built_from_them() {
    let mut seeds = seeds_in(&["fuzz/seeds/samples_parse"]);
    seeds.extend(
        seeds_in(&["assets/samyang-12mm"])
            .into_iter()
            .filter(|(n, _)| n.ends_with(".csv")),
    );
    // A handful of wild samples (pixels thousands apart) drives the stored table's refinement
    // to its cap of tiles: about 430 MB and 3 s for 4 samples. Until the refinement bounds
    // that by the samples, building has a limit of its own.
    fuzz_within("samples", &seeds, BUILD_MEMORY_LIMIT, |_, bytes| {
        let Ok(samples) = Samples::parse(&text(bytes)) else {
            return;
        };
        let again = Samples::parse(&samples.to_csv()).expect("written samples parse");
        assert_eq!(again.len(), samples.len());
        // Building runs the screening: only on small sets, to keep inputs quick.
        let options = lut_core::TableOptions::default();
        if samples.len() <= 60
            && let Ok(table) = Table::from_samples(&samples, &options)
        {
            let _ = table.pixel(Ray::from_degrees(10.0, 20.0));
        }
    });
}

#[test]
fn fuzz_rays_and_control_points() {
    let mut seeds = seeds_in(&["fuzz/seeds/control_points_parse"]);
    seeds.push((
        "rays.csv".into(),
        b"phi_deg,theta_deg\n0,0\n10.5,-20\n89.9,359\n".to_vec(),
    ));
    fuzz("rays and control points", &seeds, |_, bytes| {
        let text = text(bytes);
        if let Ok(rays) = lut_core::parse_rays(&text) {
            assert!(rays.iter().all(|r| r.ray.phi_rad.is_finite()));
        }
        let _ = lut_core::check::control::parse_control_points(&text);
    });
}

#[test]
fn fuzz_view_paths() {
    let seeds = seeds_in(&["fuzz/seeds/view_path"]);
    fuzz("--path files", &seeds, |_, bytes| {
        let file = std::path::Path::new("path.csv");
        if let Ok(path) = crate::video::path::ViewPath::parse(&text(bytes), file) {
            let keys = path.keys();
            assert!(keys.windows(2).all(|k| k[0].time < k[1].time));
            let (first, last) = (keys[0].time, keys[keys.len() - 1].time);
            for t in [0.0, first, (first + last) / 2.0, last, last + 1.0] {
                let key = path.at(t);
                assert!(key.yaw.is_finite() && key.pitch.is_finite() && key.roll.is_finite());
            }
        }
    });
}

#[test]
fn fuzz_lut_files() {
    // The shipped seeds (a version-1 file, converted on loading), files of the current version
    // made here (a coarse one, a refined one), and one with a phi limit by azimuth (a folding
    // pinhole model's).
    let mut seeds = seeds_in(&["fuzz/seeds/table_from_bytes"]);
    let small = std::fs::read(repo().join("fuzz/seeds/samples_parse/small.csv")).expect("a seed");
    let table = Samples::parse(&text(&small))
        .and_then(|s| Table::from_samples(&s, &lut_core::TableOptions::default()))
        .expect("a table of the small samples");
    seeds.push(("small.lut".into(), table.to_bytes()));
    // A measured lens' table, refined on several levels (its tiles are most of the file).
    let fc_e8 = std::fs::read(repo().join("assets/fc-e8-samples.csv")).expect("the FC-E8 samples");
    let refined = Samples::parse(&text(&fc_e8))
        .and_then(|s| Table::from_samples(&s, &lut_core::TableOptions::default()))
        .expect("a table of the FC-E8 samples");
    assert!(refined.stored_detail().levels >= 2);
    seeds.push(("fc-e8.lut".into(), refined.to_bytes()));
    let folding = lut_core::models::OpenCvPinhole::new(
        lut_core::models::Intrinsics::new(60.0, 60.0, 199.5, 199.5),
        [-0.12, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.01, -0.02],
        [0.0; 4],
    )
    .and_then(|lens| {
        let grid = lut_core::models::SampleGrid {
            phi_step_deg: 10.0,
            theta_step_deg: 30.0,
            max_phi_deg: None,
        };
        lut_core::models::model_samples(&lens, lut_core::ImageSize::new(400, 400), &grid)
    })
    .and_then(|s| Table::from_samples(&s, &lut_core::TableOptions::default()))
    .expect("a table of a folding model");
    assert!(folding.phi_limit().is_some());
    seeds.push(("folding.lut".into(), folding.to_bytes()));
    fuzz(".lut", &seeds, |_, bytes| {
        // The payload's checksum is made right, so that mutations reach the decoder: the
        // magic (8 bytes), version (4) and length (8) come before the payload, its CRC-32 after.
        let mut bytes = bytes.to_vec();
        if bytes.len() >= 24 {
            let end = bytes.len() - 4;
            let crc = crc32fast::hash(&bytes[20..end]);
            bytes[end..].copy_from_slice(&crc.to_le_bytes());
        }
        let Ok(table) = Table::from_bytes(&bytes) else {
            return;
        };
        let _ = table.pixel(Ray::from_degrees(30.0, 40.0));
        let saved = table.to_bytes();
        assert_eq!(
            Table::from_bytes(&saved)
                .expect("a saved table loads")
                .to_bytes(),
            saved
        );
    });
}

#[test]
fn fuzz_the_reports_grid_files() {
    let samples = Samples::parse(&text(
        &std::fs::read(repo().join("assets/fc-e8-samples.csv")).expect("the FC-E8 samples"),
    ))
    .expect("valid samples");
    let table = Table::from_samples(&samples, &lut_core::TableOptions::default()).expect("a table");
    let (x, y) = DegreeGrid::from_table(&table)
        .to_text()
        .expect("the grid fits its fields");
    let seeds = [
        ("datax.txt".to_string(), x.into_bytes()),
        ("datay.txt".to_string(), y.into_bytes()),
    ];
    fuzz("grid files", &seeds, |name, bytes| {
        let other = if name == "datax.txt" {
            &seeds[1].1
        } else {
            &seeds[0].1
        };
        let (x, y) = if name == "datax.txt" {
            (text(bytes), text(other))
        } else {
            (text(other), text(bytes))
        };
        if let Ok(grid) = DegreeGrid::parse(&x, &y) {
            let _ = grid.to_samples(None);
        }
    });
}

#[test]
fn fuzz_calibration_files() {
    let seeds = seeds_in(&["fuzz/seeds/calibration"]);
    fuzz("calibration files", &seeds, |name, bytes| {
        // The reader is chosen by the name, as for `lut samples --from`.
        let path = Path::new(name);
        let model = name
            .ends_with(".xml")
            .then_some(lut_core::models::ModelKind::KannalaBrandt);
        let Ok(calibration) = lut_core::calibration::read(path, &text(bytes), model, None, None)
        else {
            return;
        };
        for phi in [0.0, 10.0, 45.0, 89.0, 120.0] {
            for theta in [0.0, 100.0, 250.0] {
                let _ = calibration.model.project(Ray::from_degrees(phi, theta));
            }
        }
    });
}

/// Small photos in every format and kind `lut` reads, made here.
fn photo_seeds() -> Vec<(String, Vec<u8>)> {
    let rgb = image::RgbImage::from_fn(40, 30, |x, y| {
        image::Rgb([(x * 6) as u8, (y * 8) as u8, 90])
    });
    let photo = image::DynamicImage::ImageRgb8(rgb);
    let mut seeds = Vec::new();
    let mut encoded = |name: &str, image: &image::DynamicImage, format: image::ImageFormat| {
        let mut bytes = Vec::new();
        image
            .write_to(&mut std::io::Cursor::new(&mut bytes), format)
            .expect("encodes");
        seeds.push((name.to_string(), bytes));
    };
    encoded("rgb.png", &photo, image::ImageFormat::Png);
    encoded(
        "gray16.png",
        &image::DynamicImage::ImageLuma16(photo.to_luma16()),
        image::ImageFormat::Png,
    );
    encoded(
        "rgba.tiff",
        &image::DynamicImage::ImageRgba8(photo.to_rgba8()),
        image::ImageFormat::Tiff,
    );
    encoded("rgb.webp", &photo, image::ImageFormat::WebP);
    for progressive in [false, true] {
        let encode = if progressive {
            libjpeg_turbo_rs::compress_progressive
        } else {
            libjpeg_turbo_rs::compress
        };
        let bytes = encode(
            photo.as_bytes(),
            40,
            30,
            libjpeg_turbo_rs::PixelFormat::Rgb,
            80,
            libjpeg_turbo_rs::Subsampling::S420,
        )
        .expect("encodes");
        seeds.push((format!("progressive-{progressive}.jpg"), bytes));
    }
    // A PNG whose ICC profile inflates to 300 MiB: the decoder must not allocate it.
    seeds.push((
        "icc-bomb.png".into(),
        bomb_png::png_with_profile(40, 30, 300 << 20),
    ));
    seeds
}

#[test]
fn fuzz_photo_decoding() {
    fuzz("photos", &photo_seeds(), |_, bytes| {
        // A small limit keeps inputs quick: a mutated header can claim any size. The buffer
        // is a last photo's, of another size and full of its pixels, as a batch hands it back.
        if let Ok(photo) = crate::photo::decode_into(bytes, 1 << 20, vec![0x5A; 5000]) {
            assert!(u64::from(photo.width()) * u64::from(photo.height()) <= 1 << 20);
        }
    });
}

#[test]
#[should_panic(expected = "planted: a panic or more than 256 MiB live on")]
fn the_fuzzer_finds_a_planted_panic() {
    let seeds = [("seed".to_string(), b"phi_deg,theta_deg\n10,20\n".to_vec())];
    fuzz("planted", &seeds, |_, bytes| {
        assert!(!bytes.contains(&0xFF), "a planted bug");
    });
}

#[test]
#[should_panic(expected = "planted bomb: a panic or more than 256 MiB live on")]
fn the_fuzzer_finds_a_planted_memory_bomb() {
    let seeds = [("seed".to_string(), b"phi_deg,theta_deg\n10,20\n".to_vec())];
    fuzz("planted bomb", &seeds, |_, bytes| {
        // A "reader" that takes 312 MiB when it finds a 0xFF byte.
        let n = bytes.iter().filter(|&&b| b == 0xFF).count();
        let taken: Vec<Vec<u8>> = (0..n.min(1) * 5000).map(|_| vec![1; 64 << 10]).collect();
        assert!(taken.len() < usize::MAX);
    });
}
