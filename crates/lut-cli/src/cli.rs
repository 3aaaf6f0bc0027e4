//! Command-line arguments (clap derive). Validation into typed settings happens in the
//! commands, with errors that name the flag.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// The default of `--max-megapixels`: the largest photo `lut` decodes, megapixels.
pub const DEFAULT_MAX_MEGAPIXELS: f64 = 250.0;

/// `--max-megapixels`: a positive number.
fn megapixels(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err("must be a positive number of megapixels".into()),
    }
}

/// Correct fisheye photos with a measured relation-mapping table.
#[derive(Debug, Parser)]
#[command(name = "lut", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build a table from a samples file and save it as a .lut file.
    Build(BuildArgs),
    /// Print where rays land: reads `phi_deg,theta_deg` CSV, writes `phi_deg,theta_deg,x,y`.
    Lookup(LookupArgs),
    /// Correct photos into perspective views (or panoramas, ideal fisheyes: see --view), one
    /// output per input: files, folders and glob patterns, in parallel, skipping outputs that
    /// exist.
    Undistort(UndistortArgs),
    /// Write the map of a view for other tools: OpenCV's `remap` (.npy), ffmpeg's `remap`
    /// filter (.pgm) and Nuke/Natron STMaps (.exr).
    Export(ExportArgs),
    /// Leave-one-out accuracy report of a samples file, with outliers, the polynomial
    /// baseline and (--plot) a picture; or (--control) the errors of control points in a
    /// corrected view.
    Check(CheckArgs),
    /// Write a table as the report's `datax.txt` and `datay.txt` (1-degree grid).
    ExportGrid(ExportGridArgs),
    /// Build a table from the report's `datax.txt` and `datay.txt`.
    ImportGrid(ImportGridArgs),
    /// Write the samples a lens model predicts (from parameters or a calibration file).
    Samples(SamplesArgs),
    /// Draw the printable calibration target for a tube (SVG or PDF, true scale).
    Target(TargetArgs),
    /// Measure a lens from a photo of the target: find the sheet's dots, label each with its
    /// ray and write them as samples.
    Measure(MeasureArgs),
}

#[derive(Debug, Args)]
pub struct BuildArgs {
    /// Samples: CSV `phi_deg,theta_deg,x,y` or the report's appendix form.
    pub samples: PathBuf,
    /// Where to write the table.
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub table: TableArgs,
}

#[derive(Debug, Args)]
pub struct LookupArgs {
    /// A .lut table, or a samples CSV (built on the fly).
    pub table: PathBuf,
    /// CSV with the header `phi_deg,theta_deg` (`-` for standard input).
    pub rays: PathBuf,
    #[command(flatten)]
    pub table_args: TableArgs,
}

#[derive(Debug, Args)]
pub struct ExportGridArgs {
    /// A .lut table, or a samples CSV.
    pub table: PathBuf,
    /// Folder for datax.txt and datay.txt.
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub table_args: TableArgs,
}

#[derive(Debug, Args)]
pub struct ImportGridArgs {
    /// The x table.
    pub datax: PathBuf,
    /// The y table.
    pub datay: PathBuf,
    /// The size of the image the grid's pixels refer to, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH")]
    pub image: Option<String>,
    /// Where to write the table.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The largest phi the lens sees (half its field of view), degrees.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub max_phi: Option<f64>,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Samples: CSV `phi_deg,theta_deg,x,y` or the report's appendix form.
    #[arg(required_unless_present = "control", conflicts_with = "control")]
    pub samples: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also draw the report as a PNG: the samples with their leave-one-out residuals and the
    /// outliers, and the table's x(phi, theta) and y(phi, theta) as colour maps.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// The calibration photo to draw the samples over (default: a blank canvas).
    #[arg(long, value_name = "PHOTO", requires = "plot")]
    pub image: Option<PathBuf>,
    /// How many times the residual arrows are magnified (default: chosen from the errors so
    /// that the arrows are visible; the plot's legend states it).
    #[arg(long, value_name = "K", requires = "plot", allow_hyphen_values = true)]
    pub arrow_scale: Option<f64>,
    /// Refuse a --image photo larger than this, megapixels.
    #[arg(long, value_name = "MPX", default_value_t = DEFAULT_MAX_MEGAPIXELS, value_parser = megapixels, requires = "image")]
    pub max_megapixels: f64,
    /// Control points: CSV with the columns phi_deg,theta_deg,x_measured,y_measured, positions
    /// measured in a corrected view of --fov and --radius.
    #[arg(long, value_name = "FILE.csv", requires_all = ["fov", "radius"], conflicts_with_all = ["plot"])]
    pub control: Option<PathBuf>,
    /// Field of view of the corrected view the control points were measured in, degrees.
    #[arg(
        long,
        value_name = "DEG",
        requires = "control",
        allow_hyphen_values = true
    )]
    pub fov: Option<f64>,
    /// Radius W of that view, pixels: f = W / tan(FOV / 2).
    #[arg(
        long,
        value_name = "PX",
        requires = "control",
        allow_hyphen_values = true
    )]
    pub radius: Option<f64>,
    /// That view's canvas, WIDTHxHEIGHT (default 2W x 2W); its centre ((w - 1) / 2,
    /// (h - 1) / 2) is the optical centre unless --centre says otherwise.
    #[arg(long, value_name = "WxH", requires = "control")]
    pub size: Option<String>,
    /// The coordinate of the first pixel in the control-point file: 0 (this project's
    /// convention) or 1 (the report's program).
    #[arg(long, value_name = "0|1", default_value_t = 0, requires = "control",
          value_parser = clap::value_parser!(u8).range(0..=1))]
    pub origin: u8,
    /// The optical centre X,Y in the control-point file's coordinates (the report's is
    /// 201,201 counted from 1).
    #[arg(
        long,
        value_name = "X,Y",
        requires = "control",
        allow_hyphen_values = true
    )]
    pub centre: Option<String>,
    #[command(flatten)]
    pub smoothing: SmoothingArgs,
}

/// How a table is built from samples (for commands that accept a samples CSV as the table).
#[derive(Debug, Args, Clone, Copy)]
pub struct TableArgs {
    /// Keep the samples that the leave-one-out check flags as outliers.
    #[arg(long)]
    pub keep_outliers: bool,
    /// The largest phi the lens sees (half its field of view), degrees. Default: the
    /// outermost sample plus 5 degrees.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub max_phi: Option<f64>,
    #[command(flatten)]
    pub smoothing: SmoothingArgs,
}

/// How a table treats the samples' noise.
#[derive(Debug, Args, Clone, Copy)]
pub struct SmoothingArgs {
    /// The samples are a lens model's exact projections, as a `# exact` line in their file
    /// says: none is screened as an outlier or smoothed, and the table passes through them all.
    #[arg(long, conflicts_with = "smoothing")]
    pub exact: bool,
    /// How much to smooth the samples' noise: a weight above 0, or 0 for none (the table then
    /// passes through every sample it keeps). Default: chosen from the samples by
    /// leave-one-out, none for exact ones.
    #[arg(long, value_name = "WEIGHT", allow_hyphen_values = true)]
    pub smoothing: Option<f64>,
}

#[derive(Debug, Args)]
pub struct UndistortArgs {
    /// A .lut table, or a samples CSV (built on the fly); none with --lens.
    #[arg(value_name = "TABLE")]
    pub table: Option<PathBuf>,
    /// Fisheye photos and clips: files, folders (their JPEG, PNG, TIFF and WebP photos and
    /// their MP4, MOV, MKV, WebM, AVI, MTS and MPEG clips) and glob patterns such as
    /// 'shoot/**/*.jpg' (quoted, so that `lut` expands them).
    #[arg(required_unless_present_any = ["files_from", "lens"])]
    pub images: Vec<PathBuf>,
    /// Instead of a table, the lens of lensfun's database: `auto` for the lens each photo's
    /// EXIF names (with its camera and focal length; a clip's container tags, where they say
    /// them), or a lens' name for every photo. One table is built per lens, focal length and
    /// photo size.
    #[arg(long, value_name = "auto|LENS")]
    pub lens: Option<String>,
    /// lensfun's database for --lens: a folder of its XML files, or one file [default:
    /// /usr/share/lensfun/version_1, Debian's liblensfun-data-v1].
    #[arg(long, value_name = "DIR", requires = "lens")]
    pub lensfun_db: Option<PathBuf>,
    /// With --lens: the camera, a name in lensfun's database [default: each photo's EXIF's, a
    /// clip's tags'].
    #[arg(long, value_name = "NAME", requires = "lens")]
    pub camera: Option<String>,
    /// With --lens: the focal length, mm [default: each photo's EXIF's, or a prime's own].
    #[arg(long, value_name = "MM", requires = "lens", allow_hyphen_values = true)]
    pub focal: Option<f64>,
    /// Also look through the sub-folders of folders.
    #[arg(short, long)]
    pub recursive: bool,
    /// Read more photo paths from FILE, one per line (`-` reads standard input).
    #[arg(long, value_name = "FILE")]
    pub files_from: Option<PathBuf>,
    /// Correct only every N-th photo of the whole list, starting with photo K (counted from
    /// 0), so that N machines can share one list.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Output folder (created if missing). Each output keeps its photo's path relative to the
    /// folder or pattern it was found through; a photo named directly keeps its name.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Added to each output's name before the extension (e.g. `_rect`).
    #[arg(long, default_value = "")]
    pub suffix: String,
    /// Replace outputs that exist (by default they are skipped).
    #[arg(long)]
    pub overwrite: bool,
    /// How many threads work on photos (default: one per core).
    #[arg(short, long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub jobs: Option<u16>,
    /// Print a line for every photo.
    #[arg(short, long)]
    pub verbose: bool,
    /// Refuse photos larger than this, megapixels.
    #[arg(long, value_name = "MPX", default_value_t = DEFAULT_MAX_MEGAPIXELS, value_parser = megapixels)]
    pub max_megapixels: f64,
    #[command(flatten)]
    pub view: ViewArgs,
    /// Sampling method.
    #[arg(long, value_enum, default_value_t = InterpArg::Bilinear)]
    pub interp: InterpArg,
    /// Build the maps and resample on the GPU (wgpu: Vulkan, Metal, DX12 or OpenGL;
    /// WGPU_BACKEND and WGPU_ADAPTER_NAME pick one), within two grey levels of the CPU. 8-bit
    /// photos only.
    #[arg(long)]
    pub gpu: bool,
    /// Colour for pixels the lens does not see: GRAY, R,G,B or R,G,B,A, 0-255.
    #[arg(long, value_name = "R,G,B", default_value = "0,0,0")]
    pub fill: String,
    /// Output format. PNG and TIFF keep 16-bit photos 16-bit; JPEG and WebP are 8-bit.
    #[arg(long, value_enum, default_value_t = FormatArg::Png)]
    pub format: FormatArg,
    /// JPEG quality, 1-100 (default 90). PNG, TIFF and WebP are written lossless.
    #[arg(long, value_name = "Q", value_parser = clap::value_parser!(u8).range(1..=100))]
    pub quality: Option<u8>,
    /// Video codec of corrected clips, which are written as MP4 with the clip's audio,
    /// metadata and rotation (4:2:0, 8-bit).
    #[arg(long, value_enum, default_value_t = CodecArg::H264)]
    pub codec: CodecArg,
    /// Quality of corrected clips, the encoder's constant rate factor: lower is better and
    /// larger (default 23 for h264, 28 for h265, 31 for vp9, 35 for av1).
    #[arg(long, value_name = "CRF")]
    pub crf: Option<u8>,
    /// Move the view through each clip: a CSV with the header `time,yaw,pitch,roll` (and
    /// optionally `fov`), one key a line (seconds from the first frame, degrees), interpolated
    /// linearly between keys.
    #[arg(long, value_name = "FILE")]
    pub path: Option<PathBuf>,
    /// The ffmpeg program that decodes and encodes clips (default: `ffmpeg` on PATH; ffprobe
    /// is taken from beside it). Photos do not need it.
    #[arg(long, value_name = "PROGRAM")]
    pub ffmpeg: Option<PathBuf>,
    #[command(flatten)]
    pub table_args: TableArgs,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A .lut table, or a samples CSV (built on the fly).
    pub table: PathBuf,
    /// The size of the fisheye photos the maps apply to, WIDTHxHEIGHT.
    #[arg(long = "for", value_name = "WxH")]
    pub source: String,
    /// Prefix of the files written: PREFIX_map_x.npy and PREFIX_map_y.npy, PREFIX_xmap.pgm
    /// and PREFIX_ymap.pgm, PREFIX_stmap.exr.
    #[arg(short, long, value_name = "PREFIX")]
    pub output: PathBuf,
    /// Which tools' maps to write, comma-separated (default: all three).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub to: Vec<ExportFormat>,
    /// Write the maps that re-distort a view back into the fisheye frame (their size is the
    /// photo's) instead of those that correct a photo into the view.
    #[arg(long)]
    pub redistort: bool,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub table_args: TableArgs,
}

/// A map format of another tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// `map_x`/`map_y` float32 `.npy` arrays for `cv2.remap`.
    Opencv,
    /// 16-bit binary PGM `xmap`/`ymap` for ffmpeg's `remap` filter.
    Ffmpeg,
    /// An OpenEXR STMap: normalised source coordinates in R and G, coverage in A.
    Stmap,
}

/// The view to correct into (and its geometry, `--view`).
#[derive(Debug, Clone, Args)]
pub struct ViewArgs {
    /// Field of view of the corrected view, degrees, in (0, 180) (horizontal, up to 360, for
    /// the panoramas and the fisheye view: see --view).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub fov: f64,
    /// Radius W of the corrected view, pixels: f = W / tan(FOV / 2) (half the width of a
    /// panorama).
    #[arg(long, value_name = "PX", allow_hyphen_values = true)]
    pub radius: f64,
    /// Output size WIDTHxHEIGHT (default 2W x 2W).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Fill only the disc of radius W (circle) or the whole canvas (none).
    #[arg(long, value_enum, default_value_t = MaskArg::None)]
    pub mask: MaskArg,
    /// Turn the view right (positive) or left, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub yaw: f64,
    /// Tilt the view up (positive) or down, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub pitch: f64,
    /// Turn the view about its axis, degrees (positive turns the camera clockwise).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub roll: f64,
    /// Output geometry. For the panoramas --fov is the horizontal field of view (up to 360)
    /// and the canvas is 2W wide; for fisheye --fov may reach 360.
    #[arg(long, value_enum, default_value_t = ViewKind::Perspective)]
    pub view: ViewKind,
    /// Vertical field of view of a panorama, degrees (default: from --size, square pixels).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub vfov: Option<f64>,
    /// Projection of --view fisheye [default: equidistant].
    #[arg(long, value_enum)]
    pub fisheye: Option<FisheyeArg>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MaskArg {
    Circle,
    None,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InterpArg {
    /// The nearest pixel.
    Nearest,
    /// Bilinear between the four nearest pixels.
    Bilinear,
    /// Catmull-Rom over the sixteen nearest pixels.
    Bicubic,
    /// Antialiased: filtered over each pixel's footprint where the view shrinks the photo
    /// (no moiré), bilinear where it magnifies.
    Area,
}

/// The video codecs of corrected clips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CodecArg {
    /// H.264 (libx264): plays everywhere.
    H264,
    /// H.265 / HEVC (libx265).
    H265,
    /// VP9 (libvpx-vp9).
    Vp9,
    /// AV1 (libsvtav1).
    Av1,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    Png,
    Jpeg,
    Tiff,
    Webp,
}

impl FormatArg {
    pub fn extension(self) -> &'static str {
        match self {
            FormatArg::Png => "png",
            FormatArg::Jpeg => "jpg",
            FormatArg::Tiff => "tiff",
            FormatArg::Webp => "webp",
        }
    }

    pub fn image_format(self) -> image::ImageFormat {
        match self {
            FormatArg::Png => image::ImageFormat::Png,
            FormatArg::Jpeg => image::ImageFormat::Jpeg,
            FormatArg::Tiff => image::ImageFormat::Tiff,
            FormatArg::Webp => image::ImageFormat::WebP,
        }
    }
}

/// Which geometry the corrected image has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ViewKind {
    /// A pinhole view: straight lines stay straight; FOV below 180 degrees.
    Perspective,
    /// Longitude across, tan(latitude) down: verticals stay vertical; up to 360 degrees across.
    Cylindrical,
    /// Longitude across, latitude down: up to 360 x 180 degrees.
    Equirectangular,
    /// An ideal fisheye (see --fisheye): up to 360 degrees.
    Fisheye,
}

/// The projection of `--view fisheye`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FisheyeArg {
    /// r = f phi.
    Equidistant,
    /// r = 2 f sin(phi / 2).
    Equisolid,
    /// r = 2 f tan(phi / 2).
    Stereographic,
    /// r = f sin(phi), up to 180 degrees across.
    Orthographic,
}

/// The lens models of `--model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// r = f phi (--focal, or --circle and --fov).
    Equidistant,
    /// r = 2 f sin(phi / 2).
    Equisolid,
    /// r = 2 f tan(phi / 2).
    Stereographic,
    /// r = f sin(phi).
    Orthographic,
    /// OpenCV fisheye: --focal, --centre, --k k1,k2,k3,k4.
    KannalaBrandt,
    /// OpenCV pinhole: --focal, --centre, --k k1[,...,k6], --p p1,p2 (radial terms in order,
    /// not OpenCV's D order, which puts p1, p2 after k2).
    Opencv,
    /// Unified (Mei): --focal, --centre, --xi, --k k1,k2, --p p1,p2.
    Unified,
    /// Double sphere: --focal, --centre, --xi, --alpha.
    DoubleSphere,
    /// Extended unified: --focal, --centre, --alpha, --beta.
    Eucm,
    /// OCamCalib: --poly a0,a1,... (world-to-camera), --centre, --affine c,d,e.
    Ocam,
}

impl ModelArg {
    /// The parameter flags the model takes.
    pub fn flags(self) -> &'static [&'static str] {
        use ModelArg::*;
        match self {
            Equidistant | Equisolid | Stereographic | Orthographic => {
                &["--focal", "--centre", "--circle", "--fov"]
            }
            KannalaBrandt => &["--focal", "--centre", "--skew", "--k"],
            Opencv => &["--focal", "--centre", "--skew", "--k", "--p"],
            Unified => &["--focal", "--centre", "--skew", "--xi", "--k", "--p"],
            DoubleSphere => &["--focal", "--centre", "--skew", "--xi", "--alpha"],
            Eucm => &["--focal", "--centre", "--skew", "--alpha", "--beta"],
            Ocam => &["--centre", "--poly", "--affine"],
        }
    }

    /// The lens model kind it names.
    pub fn kind(self) -> lut_core::models::ModelKind {
        use lut_core::models::ModelKind;
        match self {
            ModelArg::Equidistant => ModelKind::Equidistant,
            ModelArg::Equisolid => ModelKind::Equisolid,
            ModelArg::Stereographic => ModelKind::Stereographic,
            ModelArg::Orthographic => ModelKind::Orthographic,
            ModelArg::KannalaBrandt => ModelKind::KannalaBrandt,
            ModelArg::Opencv => ModelKind::Opencv,
            ModelArg::Unified => ModelKind::Unified,
            ModelArg::DoubleSphere => ModelKind::DoubleSphere,
            ModelArg::Eucm => ModelKind::Eucm,
            ModelArg::Ocam => ModelKind::Ocam,
        }
    }

    pub fn name(self) -> &'static str {
        self.kind().name()
    }
}

/// The arguments of `lut samples`.
#[derive(Debug, Args)]
pub struct SamplesArgs {
    /// The lens model (with its parameters below), or with --from the model of an OpenCV file
    /// whose 4 coefficients could be either kannala-brandt or opencv.
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// A calibration file: a gyroflow lens profile or Basalt calib (.json), a Kalibr camchain
    /// or a camodocal camera file (.yaml), an OpenCV calibration (.yaml, .yml or .xml with K
    /// and D), OCamCalib's calib_results.txt.
    #[arg(long, value_name = "FILE")]
    pub from: Option<PathBuf>,
    /// The calibration file's format, where its name does not say it (e.g. `cal.yml.iss`).
    #[arg(long, value_enum, requires = "from")]
    pub format: Option<CalibrationFormat>,
    /// A lens of lensfun's database, by name (matched as lensfun matches names: words in any
    /// order, case and punctuation aside), or `auto` for the lens --image's EXIF names; with
    /// --camera, --focal (mm) and --size (or --image's size).
    #[arg(long, value_name = "LENS|auto", conflicts_with_all = ["model", "from", "gyroflow"])]
    pub lensfun: Option<String>,
    /// lensfun's database: a folder of its XML files, or one file [default:
    /// /usr/share/lensfun/version_1, Debian's liblensfun-data-v1].
    #[arg(long, value_name = "DIR")]
    pub lensfun_db: Option<PathBuf>,
    /// The photo whose EXIF (camera, lens, focal length) and size --lensfun takes.
    #[arg(long, value_name = "PHOTO", requires = "lensfun")]
    pub image: Option<PathBuf>,
    /// The camera of a Kalibr camchain or a Basalt calibration [default: cam0]; with --lensfun,
    /// a camera of lensfun's database (its crop factor and mount) [default: --image's EXIF's].
    #[arg(long, value_name = "NAME")]
    pub camera: Option<String>,
    /// A folder of gyroflow lens profiles (gyroflow's lens_profiles), searched with
    /// --gyroflow.
    #[arg(long, value_name = "DIR", requires = "gyroflow")]
    pub gyroflow_db: Option<PathBuf>,
    /// The camera and lens to find in --gyroflow-db, e.g. "HERO10 Black Superview" (every
    /// word must be in the profile's brand, camera or lens); --size and --setting pick among
    /// its settings.
    #[arg(
        long,
        value_name = "CAMERA LENS",
        requires = "gyroflow_db",
        conflicts_with = "from"
    )]
    pub gyroflow: Option<String>,
    /// Words of the gyroflow setting to pick (from its identifier, note or camera setting,
    /// e.g. hsboost), with --from a gyroflow profile or --gyroflow.
    #[arg(long, value_name = "WORDS")]
    pub setting: Option<String>,
    /// Image size WIDTHxHEIGHT (required unless the calibration file gives it).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Sample a fixed grid, steps PHI_DEGxTHETA_DEG (and the frame's edge), instead of
    /// refining the samples until the table they make is the model within 0.01 px RMS and
    /// 0.05 px at most.
    #[arg(long, value_name = "PHIxTHETA")]
    pub step: Option<String>,
    /// Sample no ray beyond this phi, degrees.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub max_phi: Option<f64>,
    /// Focal length F or FX,FY, pixels; with --lensfun, the lens' focal length in mm
    /// [default: --image's EXIF's, or a prime's own].
    #[arg(long, value_name = "F[,FY]", allow_hyphen_values = true)]
    pub focal: Option<String>,
    /// Principal point (image centre) X,Y, pixels [default: the image's centre].
    #[arg(
        long,
        visible_alias = "center",
        value_name = "X,Y",
        allow_hyphen_values = true
    )]
    pub centre: Option<String>,
    /// Skew, pixels (u = fx x + skew y + cx).
    #[arg(long, value_name = "PX", allow_hyphen_values = true)]
    pub skew: Option<f64>,
    /// Image-circle diameter, pixels (ideal models, with --fov).
    #[arg(long, value_name = "PX", allow_hyphen_values = true)]
    pub circle: Option<f64>,
    /// The lens' field of view, degrees (ideal models, with --circle).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub fov: Option<f64>,
    /// Radial coefficients, comma-separated.
    #[arg(long, value_name = "K1,K2,...", allow_hyphen_values = true)]
    pub k: Option<String>,
    /// Tangential coefficients P1,P2.
    #[arg(long, value_name = "P1,P2", allow_hyphen_values = true)]
    pub p: Option<String>,
    /// xi (unified, double sphere).
    #[arg(long, allow_hyphen_values = true)]
    pub xi: Option<f64>,
    /// alpha (double sphere, eucm).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<f64>,
    /// beta (eucm).
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<f64>,
    /// OCamCalib's world-to-camera polynomial (invpol), a0 first.
    #[arg(long, value_name = "A0,A1,...", allow_hyphen_values = true)]
    pub poly: Option<String>,
    /// OCamCalib's affine parameters C,D,E [default: 1,0,0].
    #[arg(long, value_name = "C,D,E", allow_hyphen_values = true)]
    pub affine: Option<String>,
    /// Where to write the samples CSV.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// The calibration file formats `lut samples --from` reads (`--format` names one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CalibrationFormat {
    /// A gyroflow lens profile (JSON).
    Gyroflow,
    /// A Basalt calibration (JSON, `value0.intrinsics`).
    Basalt,
    /// A Kalibr camchain (YAML).
    Kalibr,
    /// An OpenCV calibration in YAML (`cv::FileStorage`, or ROS `camera_info`).
    OpencvYaml,
    /// An OpenCV calibration in XML (`cv::FileStorage`).
    OpencvXml,
    /// camodocal's camera YAML (VINS-Mono, VINS-Fusion).
    Camodocal,
    /// OCamCalib's `calib_results.txt`.
    Ocamcalib,
}

impl CalibrationFormat {
    /// The format lut-core's reader takes.
    pub fn format(self) -> lut_core::calibration::Format {
        use lut_core::calibration::Format;
        match self {
            CalibrationFormat::Gyroflow => Format::Gyroflow,
            CalibrationFormat::Basalt => Format::Basalt,
            CalibrationFormat::Kalibr => Format::Kalibr,
            CalibrationFormat::OpencvYaml => Format::OpencvYaml,
            CalibrationFormat::OpencvXml => Format::OpencvXml,
            CalibrationFormat::Camodocal => Format::Camodocal,
            CalibrationFormat::Ocamcalib => Format::Ocamcalib,
        }
    }
}

/// The arguments of `lut target`.
/// The target's grid of rings and columns, shared by `lut target` and `lut measure`.
#[derive(Debug, Args)]
pub struct GridArgs {
    /// Step between rings, degrees (rings at phi = step, 2 step, ...).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 10.0,
        allow_hyphen_values = true
    )]
    pub phi_step: f64,
    /// Step between columns, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 15.0,
        allow_hyphen_values = true
    )]
    pub theta_step: f64,
    /// The last ring, degrees (over 90 for a lens that sees more than a hemisphere).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 90.0,
        allow_hyphen_values = true
    )]
    pub phi_max: f64,
}

#[derive(Debug, Args)]
pub struct MeasureArgs {
    /// The photo of the target (the dot layout of `lut target`) taken from inside the tube.
    pub photo: PathBuf,
    /// The target's grid, as given to `lut target`.
    #[command(flatten)]
    pub grid: GridArgs,
    /// Where to write the samples (CSV).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also draw every dot found on the photo, labelled with its (phi, theta), the ones left
    /// out in red.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// Refuse photos larger than this, megapixels.
    #[arg(long, value_name = "MPX", default_value_t = DEFAULT_MAX_MEGAPIXELS, value_parser = megapixels)]
    pub max_megapixels: f64,
    /// Measure with --phi-step even where the first ring's dots say the sheet has another
    /// ring step (their size over their distance from the cap dot, which a photo blurred over
    /// small dots reads high); without it such a photo is refused.
    #[arg(long)]
    pub trust_phi_step: bool,
}

#[derive(Debug, Args)]
pub struct TargetArgs {
    /// The tube's inner diameter, millimetres.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub diameter_mm: f64,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Page size: a4, a3, letter, or WIDTHxHEIGHT in millimetres. PDF: default a4. SVG: without
    /// it, one SVG of the whole sheet; with it, one SVG per page (NAME-1.svg, ...).
    #[arg(long, value_name = "SIZE")]
    pub page: Option<String>,
    /// The unprinted border of each page, millimetres.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 10.0,
        allow_hyphen_values = true
    )]
    pub margin_mm: f64,
    /// Draw the report's plain grid (thin lines, a small dot on every crossing) to read by
    /// hand, instead of the dots `lut measure` finds.
    #[arg(long)]
    pub report_grid: bool,
    /// Where to write: NAME.svg or NAME.pdf.
    #[arg(short, long)]
    pub output: PathBuf,
}
