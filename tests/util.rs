//! Helpers for the workspace tests: ground-truth lenses, sample grids, temporary folders.

#![allow(dead_code)]

use lut_core::{ImageSize, Ray, Sample, Samples};
use nalgebra::Point2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};

/// A ground-truth lens: the true pixel of every ray.
pub trait Lens {
    /// Where the ray lands (may be off the image).
    fn project(&self, ray: Ray) -> Point2<f64>;
    /// The largest phi the lens sees, degrees.
    fn max_phi_deg(&self) -> f64;
}

/// Kannala-Brandt (OpenCV fisheye): `r = f theta_d`, `theta_d = phi (1 + k1 phi^2 + ... + k4 phi^8)`,
/// radially symmetric about `c`.
pub struct KannalaBrandt {
    pub f: f64,
    pub c: Point2<f64>,
    pub k: [f64; 4],
    pub max_phi_deg: f64,
}

impl Lens for KannalaBrandt {
    fn project(&self, ray: Ray) -> Point2<f64> {
        let p = ray.phi_rad;
        let p2 = p * p;
        let theta_d =
            p * (1.0 + p2 * (self.k[0] + p2 * (self.k[1] + p2 * (self.k[2] + p2 * self.k[3]))));
        let (s, c) = ray.theta_rad.sin_cos();
        Point2::new(
            self.c.x + self.f * theta_d * c,
            self.c.y - self.f * theta_d * s,
        )
    }
    fn max_phi_deg(&self) -> f64 {
        self.max_phi_deg
    }
}

/// The unified (Mei) model with radial k1, k2 and tangential p1, p2 distortion, fx != fy,
/// skew and an off-centre principal point (OpenCV's `omnidir` model).
pub struct Mei {
    pub xi: f64,
    pub k: [f64; 2],
    pub p: [f64; 2],
    pub fx: f64,
    pub fy: f64,
    pub skew: f64,
    pub c: Point2<f64>,
    pub max_phi_deg: f64,
}

impl Lens for Mei {
    fn project(&self, ray: Ray) -> Point2<f64> {
        let d = ray.direction();
        let denom = d.z + self.xi;
        let (x, y) = (d.x / denom, d.y / denom);
        let r2 = x * x + y * y;
        let radial = 1.0 + self.k[0] * r2 + self.k[1] * r2 * r2;
        let [p1, p2] = self.p;
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        Point2::new(
            self.fx * xd + self.skew * yd + self.c.x,
            self.fy * yd + self.c.y,
        )
    }
    fn max_phi_deg(&self) -> f64 {
        self.max_phi_deg
    }
}

/// The test image of the accuracy targets: 400x400, as the report's.
pub const IMAGE: ImageSize = ImageSize {
    width: 400.0,
    height: 400.0,
};

/// A radially symmetric 190-degree lens whose image circle the 400x400 frame cuts a little.
pub fn symmetric_lens() -> KannalaBrandt {
    KannalaBrandt {
        f: 115.0,
        c: Point2::new(199.5, 199.5),
        k: [0.03, -0.004, 0.0006, -0.00004],
        max_phi_deg: 95.0,
    }
}

/// An asymmetric 190-degree lens: unified model with tangential terms, fx != fy, skew and an
/// off-centre principal point.
pub fn asymmetric_lens() -> Mei {
    Mei {
        xi: 0.9,
        k: [-0.05, 0.01],
        p: [0.002, -0.0015],
        fx: 180.0,
        fy: 176.0,
        skew: 0.4,
        c: Point2::new(203.2, 196.7),
        max_phi_deg: 95.0,
    }
}

/// Samples of a lens on the report's grid (phi every `phi_step` degrees up to 90, theta every
/// `theta_step`), keeping those that land inside the image.
pub fn grid_samples(lens: &dyn Lens, phi_step: usize, theta_step: usize) -> Samples {
    let mut rows = Vec::new();
    for phi in (0..=90).step_by(phi_step) {
        for theta in (0..360).step_by(theta_step) {
            let ray = Ray::from_degrees(phi as f64, theta as f64);
            let pixel = lens.project(ray);
            if IMAGE.contains(pixel) {
                rows.push(Sample {
                    ray,
                    pixel,
                    line: None,
                });
            }
        }
    }
    Samples::new(rows, Some(IMAGE)).expect("valid grid samples")
}

/// `n` random rays, uniform over the sphere's cap the lens sees, whose true pixel lies inside
/// the image by at least `margin_px`.
pub fn random_rays_in_image(lens: &dyn Lens, n: usize, margin_px: f64, seed: u64) -> Vec<Ray> {
    let mut rng = StdRng::seed_from_u64(seed);
    let cos_max = lens.max_phi_deg().to_radians().cos();
    let mut rays = Vec::with_capacity(n);
    while rays.len() < n {
        let cos_phi: f64 = rng.random_range(cos_max..1.0);
        let theta: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let ray = Ray::from_radians(cos_phi.acos(), theta);
        let p = lens.project(ray);
        if p.x >= margin_px - 0.5
            && p.y >= margin_px - 0.5
            && p.x <= IMAGE.width - 0.5 - margin_px
            && p.y <= IMAGE.height - 0.5 - margin_px
        {
            rays.push(ray);
        }
    }
    rays
}

/// Panics, showing `text`, unless it contains `needle`.
#[track_caller]
pub fn assert_contains(text: &str, needle: &str) {
    assert!(text.contains(needle), "{needle:?} missing from:\n{text}");
}

/// How two 8-bit images of one size differ, channel value by channel value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Differences {
    /// The mean difference, levels.
    pub mean: f64,
    /// The largest difference, levels.
    pub max: u8,
}

/// The [`Differences`] of two images of the same size and layout.
#[track_caller]
pub fn differences<P: image::Pixel<Subpixel = u8>>(
    a: &image::ImageBuffer<P, Vec<u8>>,
    b: &image::ImageBuffer<P, Vec<u8>>,
) -> Differences {
    assert_eq!(a.dimensions(), b.dimensions(), "images of different sizes");
    let (mut sum, mut max) = (0u64, 0u8);
    for (x, y) in a.as_raw().iter().zip(b.as_raw()) {
        let d = x.abs_diff(*y);
        sum += u64::from(d);
        max = max.max(d);
    }
    Differences {
        mean: sum as f64 / a.as_raw().len().max(1) as f64,
        max,
    }
}

/// Root mean square and maximum of a set of errors.
pub fn rms_max(errors: &[f64]) -> (f64, f64) {
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    (rms, errors.iter().copied().fold(0.0, f64::max))
}

/// The repository's root folder.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file of the shipped demo data.
pub fn asset(name: &str) -> PathBuf {
    repo_root().join("assets").join(name)
}

/// The text of a shipped demo file.
pub fn asset_text(name: &str) -> String {
    std::fs::read_to_string(asset(name)).expect("asset readable")
}

/// A temporary folder to run `lut` in (fd's `TestEnv`).
pub struct TestEnv {
    pub dir: tempfile::TempDir,
}

/// What a run of `lut` did.
pub struct Run {
    pub status: std::process::ExitStatus,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// Panics with the run's output unless it succeeded.
    pub fn ok(self) -> Self {
        assert!(
            self.status.success(),
            "lut failed:\nstdout: {}\nstderr: {}",
            self.stdout,
            self.stderr
        );
        self
    }

    /// Panics unless it failed with exit status 1.
    pub fn failed(self) -> Self {
        assert_eq!(
            self.status.code(),
            Some(1),
            "expected failure:\nstdout: {}\nstderr: {}",
            self.stdout,
            self.stderr
        );
        self
    }
}

impl TestEnv {
    pub fn new() -> Self {
        TestEnv {
            dir: tempfile::tempdir().expect("temporary folder"),
        }
    }

    /// A path inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Writes a file into the folder.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let path = self.path(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(&path, contents).unwrap();
        path
    }

    /// Copies a shipped asset into the folder.
    pub fn copy_asset(&self, asset_name: &str, name: &str) -> PathBuf {
        let path = self.path(name);
        std::fs::copy(asset(asset_name), &path).unwrap();
        path
    }

    /// Runs `lut` with the folder as its working directory.
    pub fn lut<I, S>(&self, args: I) -> Run
    where
        I: IntoIterator<Item = S>,
        S: AsRef<std::ffi::OsStr>,
    {
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_lut"))
            .args(args)
            .current_dir(self.dir.path())
            .output()
            .expect("lut runs");
        Run {
            status: output.status,
            stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        }
    }

    /// Starts `lut` with the folder as its working directory, its output piped.
    pub fn spawn<'a>(&self, args: impl IntoIterator<Item = &'a str>) -> std::process::Child {
        std::process::Command::new(env!("CARGO_BIN_EXE_lut"))
            .args(args)
            .current_dir(self.dir.path())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    }

    /// The names of the files in a subfolder, sorted.
    pub fn list(&self, sub: &str) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.path(sub))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

/// `true` if `tool` can be used; otherwise says why the test is skipped, or fails if the tools
/// are required (`scripts/check.sh` sets `LUT_REQUIRE_TEST_TOOLS`).
pub fn available(tool: &str, works: bool) -> bool {
    if !works {
        assert!(
            std::env::var_os("LUT_REQUIRE_TEST_TOOLS").is_none(),
            "{tool} is required (LUT_REQUIRE_TEST_TOOLS is set); scripts/test-tools.sh installs it"
        );
        eprintln!("skipped: {tool} is not installed (scripts/test-tools.sh installs it)");
    }
    works
}

/// Whether ffmpeg (and ffprobe) can be used, as [`available`] says.
pub fn ffmpeg() -> bool {
    let works = ["ffmpeg", "ffprobe"].iter().all(|tool| {
        std::process::Command::new(tool)
            .arg("-version")
            .output()
            .is_ok_and(|o| o.status.success())
    });
    available("ffmpeg", works)
}

/// Sends the signal `name` (`INT`, `TERM`, ...) to `child`.
pub fn signal(child: &std::process::Child, name: &str) {
    let sent = std::process::Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
}

/// Waits (up to two minutes) until `ready` holds.
pub fn wait_until(what: &str, mut ready: impl FnMut() -> bool) {
    let started = std::time::Instant::now();
    while !ready() {
        assert!(
            started.elapsed() < std::time::Duration::from_secs(120),
            "{what}"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// The names of the entries of `dir`, sorted (none if it cannot be read).
pub fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Whether `dir` holds a temporary file of `lut`'s.
pub fn has_partial(dir: &Path) -> bool {
    names(dir).iter().any(|n| n.starts_with(".lut-partial-"))
}
