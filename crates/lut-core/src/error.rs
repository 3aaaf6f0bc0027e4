//! The one error type of `lut-core`.

use std::fmt;

/// Where in a text input a problem was found: a 1-based line number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Line(pub usize);

impl fmt::Display for Line {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}", self.0)
    }
}

/// A row's line as messages name it; samples made in code rather than read from text have none.
pub(crate) fn row(line: &Option<Line>) -> String {
    line.map_or_else(|| "a sample not read from text".into(), |l| l.to_string())
}

/// Everything that can go wrong in `lut-core`. Messages carry the offending values and, for
/// parsed text, the line they came from.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A samples file (or another text input) could not be read.
    #[error("{line}: {message}")]
    Parse {
        /// Where the problem is.
        line: Line,
        /// What is wrong there, with the offending text.
        message: String,
    },
    /// Two rows give the same ray but pixels more than the tolerance apart.
    #[error(
        "{} and {} give the same ray (phi {phi_deg} deg, theta {theta_deg} deg) \
         but pixels {distance_px:.2} px apart (more than {tolerance_px} px)",
        row(.first),
        row(.second)
    )]
    ConflictingSamples {
        /// The earlier row (`None` for a sample not read from text).
        first: Option<Line>,
        /// The later row.
        second: Option<Line>,
        /// The ray, degrees.
        phi_deg: f64,
        /// The ray's azimuth, degrees.
        theta_deg: f64,
        /// How far apart the two pixels are.
        distance_px: f64,
        /// The largest distance at which rows are merged.
        tolerance_px: f64,
    },
    /// The samples cannot support a table (too few, or all on one line).
    #[error("{0}")]
    InsufficientSamples(String),
    /// A sample made in code (not read from text, so with no line to name) is unusable.
    #[error("the sample for phi {phi_deg} deg, theta {theta_deg} deg: {message}")]
    Sample {
        /// Its ray, degrees.
        phi_deg: f64,
        /// Its ray's azimuth, degrees.
        theta_deg: f64,
        /// What is wrong with it.
        message: String,
    },
    /// A leave-one-out report was given with samples other than the ones it was made of.
    #[error("the report is of other samples than the ones given")]
    ReportMismatch,
    /// A parameter that a front end sets (a view's field of view, radius or canvas, a table's
    /// options) is out of its range: which one, so that the front end can name its own flag or
    /// control, and what is wrong with it (the value and the range it must be in).
    #[error("{message}")]
    Parameter {
        /// Which parameter.
        parameter: Parameter,
        /// The value given and what was expected of it.
        message: String,
    },
    /// A photo of the target could not be measured.
    #[error("{0}")]
    Measure(#[from] crate::measure::failure::MeasureFailure),
    /// An image does not match what the table or the map expects.
    #[error("{0}")]
    SizeMismatch(String),
    /// A `.lut` file is truncated, damaged or not a table at all.
    #[error("not a valid .lut table: {0}")]
    BadTableFile(String),
    /// A `datax.txt` / `datay.txt` pair cannot be read or written.
    #[error("{0}")]
    BadGrid(String),
    /// A photo was refused before decoding, or its decoder failed.
    #[error("{0}")]
    Photo(crate::photo::PhotoProblem),
    /// A calibration file's text cannot be read into a lens model (the `calibration` module):
    /// the key or line that holds the bad value, and the value.
    #[error("{0}")]
    Calibration(String),
    /// A lensfun database could not be read (the message names the file and line), or a lens
    /// in it cannot be used.
    #[error("{0}")]
    Lensfun(String),
    /// The GPU path (the `gpu` feature) has no adapter, or cannot take the job.
    #[error("GPU: {0}")]
    Gpu(String),
}

/// A parameter that [`Error::Parameter`] names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Parameter {
    /// A view's field of view (a panorama's horizontal one), degrees.
    FieldOfView,
    /// A panorama's vertical field of view, degrees (given, or following from its canvas).
    VerticalFieldOfView,
    /// A view's radius W, pixels, and the canvas it gives when no size is stated.
    Radius,
    /// A view's stated canvas size.
    Canvas,
    /// A view's orientation (yaw, pitch and roll).
    Orientation,
    /// A view's mask.
    Mask,
    /// A table's largest `phi` ([`TableOptions::max_phi_deg`](crate::TableOptions::max_phi_deg)).
    MaxPhi,
    /// A table's smoothing weight ([`Smoothing::Weight`](crate::Smoothing::Weight)).
    SmoothingWeight,
    /// A target's tube diameter, mm.
    TubeDiameter,
    /// A target's step between rings, degrees.
    PhiStep,
    /// A target's step between columns, degrees.
    ThetaStep,
    /// A target's last ring, degrees.
    LastRing,
    /// A target's page size and margin, mm.
    Page,
    /// A rendered photo's rays per pixel side ([`Rig::render`](crate::rig::Rig::render)).
    Supersampling,
    /// A lens model's focal length, pixels.
    FocalLength,
    /// A lens model's principal point (or centre) and skew.
    PrincipalPoint,
    /// A lens model's distortion coefficients (their values or their number).
    Distortion,
    /// A unified or double-sphere model's `xi`.
    Xi,
    /// A double-sphere or extended unified model's `alpha`.
    Alpha,
    /// An extended unified model's `beta`.
    Beta,
    /// The largest `phi` a lens model is taken to image, or the limit by azimuth
    /// ([`PhiLimit`](crate::PhiLimit)).
    ModelLimit,
    /// A digital lens (gyroflow's `digital_lens`: GoPro SuperView, HyperView, ...) and its
    /// parameters ([`DigitalLens`](crate::models::DigitalLens)).
    DigitalLens,
    /// An ideal lens' image circle diameter, pixels.
    ImageCircle,
    /// A samples file's image size.
    ImageSize,
    /// The steps of a grid of sample rays, degrees.
    GridStep,
    /// The accuracy samples from a model are refined to
    /// ([`Fidelity`](crate::models::Fidelity)).
    Fidelity,
    /// A control-point file's pixel frame ([`ControlFrame`](crate::check::control::ControlFrame)).
    ControlFrame,
}

/// `Result` with the [`Error`] of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn parameter(parameter: Parameter, message: String) -> Self {
        Error::Parameter { parameter, message }
    }

    pub(crate) fn parse(line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            line: Line(line),
            message: message.into(),
        }
    }
}

/// The most characters of an input an error message quotes.
pub const EXCERPT_CHARS: usize = 40;

/// `text` as an error message quotes it: whole if short, else its start and how long it is
/// (a 50 MB line must not make a 50 MB message).
pub fn excerpt(text: &str) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(EXCERPT_CHARS) {
        None => text.into(),
        Some((end, _)) => {
            format!("{}... ({} characters)", &text[..end], text.chars().count()).into()
        }
    }
}
