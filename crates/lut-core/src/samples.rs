//! Measured samples: rays with the pixel where each lands, and their file formats
//! (METHOD.md section 3).

use crate::error::{Error, Line, Parameter, Result, excerpt};
use crate::phi_limit::PhiLimit;
use crate::ray::Ray;
use nalgebra::Point2;
use std::collections::HashMap;

/// The size of the image that sample pixels refer to. It may be fractional (a scaled copy).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageSize {
    /// Width, pixels.
    pub width: f64,
    /// Height, pixels.
    pub height: f64,
}

impl ImageSize {
    /// A size in whole pixels.
    pub fn new(width: u32, height: u32) -> Self {
        ImageSize {
            width: f64::from(width),
            height: f64::from(height),
        }
    }

    /// Whether a pixel lies on the image: pixel centres are whole numbers from 0, so the image
    /// covers `[-0.5, width - 0.5] x [-0.5, height - 0.5]`.
    pub fn contains(&self, p: Point2<f64>) -> bool {
        self.contains_within(p, 0.0)
    }

    /// Whether a pixel lies on the image widened by `margin` pixels on every side.
    pub(crate) fn contains_within(&self, p: Point2<f64>, margin: f64) -> bool {
        p.x >= -0.5 - margin
            && p.y >= -0.5 - margin
            && p.x <= self.width - 0.5 + margin
            && p.y <= self.height - 0.5 + margin
    }

    /// Why this size cannot be an image's: a side not positive and finite, or more pixels than
    /// any image may have ([`MAX_CANVAS_PIXELS`](crate::MAX_CANVAS_PIXELS), as for photos and
    /// views); `None` if it can.
    pub(crate) fn problem(&self) -> Option<String> {
        let (w, h) = (self.width, self.height);
        if !(w > 0.0 && h > 0.0 && w.is_finite() && h.is_finite()) {
            Some(format!("image size {self} must be positive"))
        } else if w * h > crate::MAX_CANVAS_PIXELS as f64 {
            Some(format!(
                "image size {self} is {:.0} megapixels, more than the {:.0} an image may have",
                w * h / 1e6,
                crate::MAX_CANVAS_PIXELS as f64 / 1e6
            ))
        } else {
            None
        }
    }

    /// How far beyond this image's edges a model's exact samples may lie, pixels
    /// ([`EXACT_MARGIN`] of its larger side).
    pub fn exact_margin(&self) -> f64 {
        EXACT_MARGIN * self.width.max(self.height)
    }
}

/// How far beyond the declared image a model's exact samples may lie, as a fraction of the
/// image's larger side: [`model_samples`](crate::models::model_samples) writes a ring of rays
/// just beyond the frame's edge, so that the natural-neighbour interpolant has samples on
/// both sides of it and the table is as close to the model at the edge as inside.
pub const EXACT_MARGIN: f64 = 0.05;

impl std::fmt::Display for ImageSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

/// One measured sample: a ray and the pixel of the fisheye photo where it lands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The incident ray.
    pub ray: Ray,
    /// Where it lands, pixel coordinates (x right, y down, `(0, 0)` the centre of the
    /// top-left pixel).
    pub pixel: Point2<f64>,
    /// The 1-based line of the input it was read from (the first one, if rows were merged);
    /// `None` for samples that were not read from text.
    pub line: Option<usize>,
}

impl Sample {
    /// Where the sample came from, as messages name it: "line 12", or "a sample not read from
    /// text".
    pub fn origin(&self) -> String {
        crate::error::row(&self.line.map(Line))
    }

    /// An error about this sample: at its line if it was read from text, else naming its ray.
    fn error(&self, message: String) -> Error {
        match self.line {
            Some(line) => Error::parse(line, message),
            None => Error::Sample {
                phi_deg: self.ray.phi_deg(),
                theta_deg: self.ray.theta_deg(),
                message,
            },
        }
    }
}

/// Rows for the same ray are merged when their pixels are at most this far apart.
pub const MERGE_TOLERANCE_PX: f64 = 1.0;

/// A validated set of samples: every ray once, all inside the declared image, enough of them,
/// not all on one line.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    samples: Vec<Sample>,
    image_size: Option<ImageSize>,
    /// The samples are a lens model's exact projections (`# exact`), not measurements.
    exact: bool,
    /// The largest `phi` the lens images, by azimuth (`# phi limit:`).
    phi_limit: Option<PhiLimit>,
}

/// The comment that marks a samples file as a model's exact projections.
const EXACT_COMMENT: &str = "exact";

/// The comment that gives the samples' [`PhiLimit`].
const PHI_LIMIT_COMMENT: &str = "phi limit:";

impl Samples {
    /// Validates samples: angles in range, pixels finite and inside `image_size` (if given),
    /// rows for the same ray merged when they agree within 1 px (theta 360 is
    /// theta 0, and every theta of phi 0 is the same ray) and refused when they do not, at least
    /// three rays, not all on one line.
    pub fn new(rows: Vec<Sample>, image_size: Option<ImageSize>) -> Result<Self> {
        Self::validated(rows, image_size, false)
    }

    /// A lens model's exact projections ([`Samples::exact`]), validated as [`Samples::new`]
    /// validates samples, except that their pixels may lie up to [`EXACT_MARGIN`] of the image's
    /// larger side beyond its edges.
    pub fn exact_projections(rows: Vec<Sample>, image_size: Option<ImageSize>) -> Result<Self> {
        Self::validated(rows, image_size, true)
    }

    fn validated(rows: Vec<Sample>, image_size: Option<ImageSize>, exact: bool) -> Result<Self> {
        if let Some(problem) = image_size.and_then(|size| size.problem()) {
            return Err(Error::parameter(Parameter::ImageSize, problem));
        }
        for s in &rows {
            check_sample(s, image_size, exact)?;
        }
        let samples = merge_duplicates(rows)?;
        check_geometry(&samples)?;
        Ok(Samples {
            samples,
            image_size,
            exact,
            phi_limit: None,
        })
    }

    /// The same samples marked as a lens model's exact projections (what
    /// [`model_samples`](crate::models::model_samples) gives): the table neither screens them for
    /// outliers nor lets the report flag any, since their leave-one-out errors measure the
    /// interpolation, not slips. Written and read as the comment `# exact`.
    pub fn exact(mut self) -> Self {
        self.exact = true;
        self
    }

    /// Whether the samples are a model's exact projections ([`Samples::exact`]).
    pub fn is_exact(&self) -> bool {
        self.exact
    }

    /// The same samples with the largest `phi` the lens images at each azimuth (where a model's
    /// image folds back): the table covers no ray beyond it. Written and read as the comment
    /// `# phi limit:` with one value in degrees, or one a degree of azimuth from theta = 0.
    /// Fails if a sample lies beyond it, unless the samples are a model's exact projections
    /// ([`Samples::exact`]): [`model_samples`](crate::models::model_samples) writes a ring of
    /// them past the fold, which the model images too, so that the interpolant is smooth up
    /// to it.
    pub fn with_phi_limit(mut self, limit: PhiLimit) -> Result<Self> {
        let beyond = |s: &&Sample| !self.exact && !limit.admits(s.ray);
        if let Some(s) = self.samples.iter().find(beyond) {
            return Err(s.error(format!(
                "ray (phi {}, theta {}) lies beyond the phi limit at its azimuth, {} deg",
                s.ray.phi_deg(),
                s.ray.theta_deg(),
                limit.at(s.ray.theta_rad).to_degrees()
            )));
        }
        self.phi_limit = Some(limit);
        Ok(self)
    }

    /// The largest `phi` the lens images by azimuth, if the samples give it.
    pub fn phi_limit(&self) -> Option<&PhiLimit> {
        self.phi_limit.as_ref()
    }

    /// Parses a samples file: the CSV of METHOD.md section 3 (header `phi_deg,theta_deg,x,y`),
    /// or the report's appendix form, `(10 , 15) --> (221 , 194)` several to a line. Blank lines
    /// and lines starting with `#` are comments; `# image: WxH` declares the image size.
    ///
    /// In the appendix form, a line that starts with `(` must hold nothing but entries; a line
    /// with `-->` or a comma-separated row of plain numbers that does not is an error; other
    /// lines are the tables' headings and are skipped.
    pub fn parse(text: &str) -> Result<Self> {
        let mut image_size = None;
        let mut exact = false;
        let mut phi_limit = None;
        let mut rows = Vec::new();
        let mut format = None;
        for (line, trimmed) in text_lines(text) {
            if let Some(comment) = trimmed.strip_prefix('#') {
                let word = comment.trim();
                if word == EXACT_COMMENT || word.starts_with("exact:") {
                    exact = true;
                } else if let Some(values) = word.strip_prefix(PHI_LIMIT_COMMENT) {
                    if phi_limit.is_some() {
                        return Err(Error::parse(line, "a second '# phi limit:' line"));
                    }
                    phi_limit = Some((parse_phi_limit(values, line)?, line));
                } else if let Some(size) = parse_image_comment(comment, line)? {
                    if image_size.is_some() {
                        return Err(Error::parse(line, "a second '# image:' line"));
                    }
                    image_size = Some(size);
                }
                continue;
            }
            match format {
                None if is_csv_header(trimmed) => format = Some(Format::Csv),
                None | Some(Format::Appendix) if is_appendix_entry(trimmed) => {
                    format = Some(Format::Appendix);
                    parse_appendix_line(trimmed, line, &mut rows)?;
                }
                None if looks_like_csv_row(trimmed) => {
                    return Err(Error::parse(
                        line,
                        format!(
                            "expected the header 'phi_deg,theta_deg,x,y', found '{}'",
                            excerpt(trimmed)
                        ),
                    ));
                }
                Some(Format::Appendix)
                    if trimmed.contains("-->") || looks_like_csv_row(trimmed) =>
                {
                    return Err(Error::parse(
                        line,
                        format!(
                            "expected entries '(phi , theta) --> (x , y)', found '{}'",
                            excerpt(trimmed)
                        ),
                    ));
                }
                // Headings of the report's tables, before and between entry lines.
                None | Some(Format::Appendix) => {}
                Some(Format::Csv) => rows.push(parse_csv_row(trimmed, line)?),
            }
        }
        if format.is_none() {
            return Err(Error::InsufficientSamples(
                "no samples: the text has neither a 'phi_deg,theta_deg,x,y' header nor \
                 '(phi , theta) --> (x , y)' entries"
                    .into(),
            ));
        }
        let samples = if exact {
            Self::exact_projections(rows, image_size)?
        } else {
            Self::new(rows, image_size)?
        };
        match phi_limit {
            Some((limit, line)) => samples.with_phi_limit(limit).map_err(|e| match e {
                Error::Parse { line: row, message } => Error::Parse {
                    line: row,
                    message: format!("{message} (the '# phi limit:' of line {line})"),
                },
                other => other,
            }),
            None => Ok(samples),
        }
    }

    /// The samples, each ray once.
    pub fn as_slice(&self) -> &[Sample] {
        &self.samples
    }

    /// How many distinct rays there are.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Never true for a validated set; here for API completeness.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The declared image size, if the input had one.
    pub fn image_size(&self) -> Option<ImageSize> {
        self.image_size
    }

    /// Writes the samples as the project's CSV (with the `# image:` line if known, and the
    /// `# exact` line for a model's projections).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        if let Some(size) = self.image_size {
            out.push_str(&format!("# image: {size}\n"));
        }
        if self.exact {
            out.push_str(&format!(
                "# {EXACT_COMMENT}: a lens model's projections, not measurements (not screened \
                 for outliers)\n"
            ));
        }
        if let Some(limit) = &self.phi_limit {
            let values: Vec<String> = limit.degrees().iter().map(f64::to_string).collect();
            out.push_str(&format!("# {PHI_LIMIT_COMMENT} {}\n", values.join(" ")));
        }
        out.push_str("phi_deg,theta_deg,x,y\n");
        // Angles to 12 decimals, so that 30 degrees (stored in radians) is written as 30, not
        // 29.999999999999996; a change of at most 5e-13 degrees.
        let clean = |deg: f64| (deg * 1e12).round() / 1e12;
        for s in &self.samples {
            out.push_str(&format!(
                "{},{},{},{}\n",
                clean(s.ray.phi_deg()),
                clean(s.ray.theta_deg()),
                s.pixel.x,
                s.pixel.y
            ));
        }
        out
    }
}

#[derive(Clone, Copy)]
enum Format {
    Csv,
    Appendix,
}

fn is_csv_header(line: &str) -> bool {
    let fields = csv_fields(line);
    fields == ["phi_deg", "theta_deg", "x", "y"]
}

/// A line of the report's appendix starts with its first entry's `(`; its tables' headings
/// (`$(\Phi = 0^\circ, \Theta) \rightarrow (x, y)$`) do not.
fn is_appendix_entry(line: &str) -> bool {
    line.starts_with('(')
}

/// Comma-separated plain words or numbers: a CSV row or header, but not ours. (The report's
/// headings hold `$`, `\`, `(` and `=`.)
fn looks_like_csv_row(line: &str) -> bool {
    let fields = csv_fields(line);
    fields.len() >= 2
        && fields.iter().all(|f| {
            !f.is_empty()
                && f.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '+' | '-' | ' '))
        })
}

/// The values of a `# phi limit:` comment: degrees separated by spaces.
fn parse_phi_limit(values: &str, line: usize) -> Result<PhiLimit> {
    let degrees = values
        .split_whitespace()
        .map(|v| {
            v.parse::<f64>().map_err(|_| {
                Error::parse(
                    line,
                    format!("'# phi limit:' value '{}' is not a number", excerpt(v)),
                )
            })
        })
        .collect::<Result<Vec<f64>>>()?;
    PhiLimit::from_degrees(&degrees).map_err(|e| Error::parse(line, format!("'# phi limit:': {e}")))
}

fn parse_image_comment(comment: &str, line: usize) -> Result<Option<ImageSize>> {
    let comment = comment.trim();
    let Some(rest) = comment
        .strip_prefix("image:")
        .or_else(|| comment.strip_prefix("image :"))
    else {
        return Ok(None);
    };
    let rest = rest.trim();
    let bad = || {
        Error::parse(
            line,
            format!(
                "'# image: {}' is not a size: expected WIDTHxHEIGHT, e.g. '# image: 400x400'",
                excerpt(rest)
            ),
        )
    };
    let (w, h) = rest.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let w: f64 = w.trim().parse().map_err(|_| bad())?;
    let h: f64 = h.trim().parse().map_err(|_| bad())?;
    if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
        return Err(bad());
    }
    let size = ImageSize {
        width: w,
        height: h,
    };
    match size.problem() {
        Some(problem) => Err(Error::parse(line, problem)),
        None => Ok(Some(size)),
    }
}

pub(crate) fn parse_number(field: &str, name: &str, line: usize) -> Result<f64> {
    let field = field.trim();
    let value: f64 = field.parse().map_err(|_| {
        Error::parse(
            line,
            format!("{name} = '{}' is not a number", excerpt(field)),
        )
    })?;
    if !value.is_finite() {
        return Err(Error::parse(
            line,
            format!("{name} = '{}' is not a finite number", excerpt(field)),
        ));
    }
    Ok(value)
}

fn parse_csv_row(text: &str, line: usize) -> Result<Sample> {
    let fields: Vec<&str> = text.split(',').collect();
    if fields.len() != 4 {
        return Err(Error::parse(
            line,
            format!(
                "expected 4 fields (phi_deg,theta_deg,x,y), found {}: '{}'",
                fields.len(),
                excerpt(text)
            ),
        ));
    }
    raw_sample(
        [
            parse_number(fields[0], "phi_deg", line)?,
            parse_number(fields[1], "theta_deg", line)?,
            parse_number(fields[2], "x", line)?,
            parse_number(fields[3], "y", line)?,
        ],
        line,
    )
}

/// Checks the angles' ranges and makes the sample. Pixels are checked against the image size
/// later, since the `# image:` line may come after some rows.
fn raw_sample([phi_deg, theta_deg, x, y]: [f64; 4], line: usize) -> Result<Sample> {
    Ok(Sample {
        ray: ray_in_range(phi_deg, theta_deg, line)?,
        pixel: Point2::new(x, y),
        line: Some(line),
    })
}

/// The ray of angles read from text: phi in `[0, 180)`, theta in `[0, 360]`.
pub(crate) fn ray_in_range(phi_deg: f64, theta_deg: f64, line: usize) -> Result<Ray> {
    if !(0.0..180.0).contains(&phi_deg) {
        return Err(Error::parse(
            line,
            format!("phi_deg = {phi_deg} is outside [0, 180)"),
        ));
    }
    if !(0.0..=360.0).contains(&theta_deg) {
        return Err(Error::parse(
            line,
            format!("theta_deg = {theta_deg} is outside [0, 360]"),
        ));
    }
    Ok(Ray::from_degrees(phi_deg, theta_deg))
}

/// One row of a rays file (`phi_deg,theta_deg`), with its fields as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RayRow {
    /// The 1-based line it was read from.
    pub line: usize,
    /// The ray.
    pub ray: Ray,
    /// The `phi_deg` field as written.
    pub phi_text: String,
    /// The `theta_deg` field as written.
    pub theta_text: String,
}

/// Parses a rays file: CSV with the header `phi_deg,theta_deg`, one ray per line, comments and
/// blank lines as in samples files. Errors name the line and value.
pub fn parse_rays(text: &str) -> Result<Vec<RayRow>> {
    let mut rows = Vec::new();
    let mut header = false;
    for (line, trimmed) in data_lines(text) {
        let fields = csv_fields(trimmed);
        if !header {
            if fields != ["phi_deg", "theta_deg"] {
                return Err(Error::parse(
                    line,
                    format!(
                        "expected the header 'phi_deg,theta_deg', found '{}'",
                        excerpt(trimmed)
                    ),
                ));
            }
            header = true;
            continue;
        }
        let [phi, theta] = fields[..] else {
            return Err(Error::parse(
                line,
                format!(
                    "expected 2 fields (phi_deg,theta_deg), found {}: '{}'",
                    fields.len(),
                    excerpt(trimmed)
                ),
            ));
        };
        let ray = ray_in_range(
            parse_number(phi, "phi_deg", line)?,
            parse_number(theta, "theta_deg", line)?,
            line,
        )?;
        rows.push(RayRow {
            line,
            ray,
            phi_text: phi.to_string(),
            theta_text: theta.to_string(),
        });
    }
    if !header {
        return Err(Error::parse(1, "no header 'phi_deg,theta_deg'"));
    }
    Ok(rows)
}

/// Every line of a text file that is not blank, numbered from 1 and trimmed (of a byte-order
/// mark too).
fn text_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(index, raw)| (index + 1, raw.trim().trim_start_matches('\u{feff}')))
        .filter(|(_, line)| !line.is_empty())
}

/// The lines of a CSV file that hold data: [`text_lines`] without the `#` comments.
pub(crate) fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text_lines(text).filter(|(_, line)| !line.starts_with('#'))
}

/// A CSV line's fields, trimmed.
pub(crate) fn csv_fields(line: &str) -> Vec<&str> {
    line.split(',').map(str::trim).collect()
}

/// One line of the report's appendix: entries `(phi , theta) --> (x , y)` separated by
/// whitespace.
fn parse_appendix_line(text: &str, line: usize, rows: &mut Vec<Sample>) -> Result<()> {
    let mut rest = text.trim();
    while !rest.is_empty() {
        let (pair_in, after) = parse_pair(rest, line)?;
        let after = after.trim_start();
        let after = after.strip_prefix("-->").ok_or_else(|| {
            Error::parse(line, format!("expected '-->' before '{}'", excerpt(after)))
        })?;
        let (pair_out, after) = parse_pair(after.trim_start(), line)?;
        let [phi, theta] = [
            parse_number(pair_in.0, "phi_deg", line)?,
            parse_number(pair_in.1, "theta_deg", line)?,
        ];
        let [x, y] = [
            parse_number(pair_out.0, "x", line)?,
            parse_number(pair_out.1, "y", line)?,
        ];
        rows.push(raw_sample([phi, theta, x, y], line)?);
        rest = after.trim_start();
    }
    Ok(())
}

fn parse_pair(text: &str, line: usize) -> Result<((&str, &str), &str)> {
    let inner = text
        .strip_prefix('(')
        .ok_or_else(|| Error::parse(line, format!("expected '(' at '{}'", excerpt(text))))?;
    let close = inner
        .find(')')
        .ok_or_else(|| Error::parse(line, format!("missing ')' in '{}'", excerpt(text))))?;
    let (a, b) = inner[..close].split_once(',').ok_or_else(|| {
        Error::parse(
            line,
            format!(
                "expected two numbers separated by ',' in '({})'",
                &inner[..close]
            ),
        )
    })?;
    Ok(((a, b), &inner[close + 1..]))
}

/// Checks one sample's values: finite, `phi` in `[0, 180)`, the pixel inside the image (or,
/// for a model's `exact` samples, within [`EXACT_MARGIN`] of it).
pub(crate) fn check_sample(s: &Sample, image_size: Option<ImageSize>, exact: bool) -> Result<()> {
    let fail = |message: String| s.error(message);
    for (name, v) in [("x", s.pixel.x), ("y", s.pixel.y)] {
        if !v.is_finite() {
            return Err(fail(format!("{name} = {v} is not a finite number")));
        }
    }
    if !(s.ray.phi_rad.is_finite() && (0.0..std::f64::consts::PI).contains(&s.ray.phi_rad)) {
        return Err(fail(format!(
            "phi_deg = {} is outside [0, 180)",
            s.ray.phi_deg()
        )));
    }
    if !s.ray.theta_rad.is_finite() {
        return Err(fail(format!(
            "theta_deg = {} is not a finite number",
            s.ray.theta_deg()
        )));
    }
    if let Some(size) = image_size {
        let margin = if exact { size.exact_margin() } else { 0.0 };
        if !size.contains_within(s.pixel, margin) {
            let within = if exact {
                format!(" or the {margin} px beyond it that a model's exact samples may reach")
            } else {
                String::new()
            };
            return Err(fail(format!(
                "pixel ({}, {}) is outside the declared image {size}{within} \
                 (x in [{}, {}], y in [{}, {}])",
                s.pixel.x,
                s.pixel.y,
                -0.5 - margin,
                size.width - 0.5 + margin,
                -0.5 - margin,
                size.height - 0.5 + margin
            )));
        }
    }
    Ok(())
}

/// A key that is equal for rows of the same ray: theta 360 is theta 0 (done by `Ray`), and
/// every theta at phi 0 is the same ray. Angles are compared to a micro-degree.
fn ray_key(ray: &Ray) -> (i64, i64) {
    let phi = (ray.phi_deg() * 1e6).round() as i64;
    let theta = if phi == 0 {
        0
    } else {
        ((ray.theta_deg() * 1e6).round() as i64).rem_euclid(360_000_000)
    };
    (phi, theta)
}

fn merge_duplicates(rows: Vec<Sample>) -> Result<Vec<Sample>> {
    // For each distinct ray: the first row, and the sum and count of the pixels merged into it.
    let mut index: HashMap<(i64, i64), usize> = HashMap::with_capacity(rows.len());
    let mut merged: Vec<(Sample, Point2<f64>, f64)> = Vec::with_capacity(rows.len());
    for row in rows {
        match index.get(&ray_key(&row.ray)) {
            Some(&i) => {
                let (first, sum, count) = &mut merged[i];
                let distance = (first.pixel - row.pixel).norm();
                if distance > MERGE_TOLERANCE_PX {
                    return Err(Error::ConflictingSamples {
                        first: first.line.map(Line),
                        second: row.line.map(Line),
                        phi_deg: round6(row.ray.phi_deg()),
                        theta_deg: round6(row.ray.theta_deg()),
                        distance_px: distance,
                        tolerance_px: MERGE_TOLERANCE_PX,
                    });
                }
                *sum += row.pixel.coords;
                *count += 1.0;
            }
            None => {
                index.insert(ray_key(&row.ray), merged.len());
                merged.push((row, row.pixel, 1.0));
            }
        }
    }
    Ok(merged
        .into_iter()
        .map(|(mut s, sum, count)| {
            s.pixel = Point2::from(sum.coords / count);
            if ray_key(&s.ray).0 == 0 {
                s.ray = Ray::from_radians(0.0, 0.0);
            }
            s
        })
        .collect())
}

fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

fn check_geometry(samples: &[Sample]) -> Result<()> {
    if samples.len() < 3 {
        return Err(Error::InsufficientSamples(format!(
            "{} distinct ray(s): a table needs at least 3, not all on one line",
            samples.len()
        )));
    }
    let rays: Vec<[f64; 2]> = samples.iter().map(|s| s.ray.azimuthal()).collect();
    if on_one_line(&rays) {
        return Err(Error::InsufficientSamples(format!(
            "all {} rays lie on one line of the (phi cos theta, phi sin theta) plane \
             (one azimuth, or its opposite): a table needs rays spread around the axis",
            samples.len()
        )));
    }
    let pixels: Vec<[f64; 2]> = samples.iter().map(|s| [s.pixel.x, s.pixel.y]).collect();
    if on_one_line(&pixels) {
        return Err(Error::InsufficientSamples(format!(
            "the pixels of all {} samples lie on one line of the image (from ({}, {}) to \
             ({}, {})): a lens images rays spread around its axis onto an area, so these are \
             not a lens's samples (a column read twice, or x and y swapped for one of them?)",
            samples.len(),
            pixels[0][0],
            pixels[0][1],
            pixels[pixels.len() - 1][0],
            pixels[pixels.len() - 1][1],
        )));
    }
    Ok(())
}

/// Whether all `points` lie on one straight line (to rounding).
fn on_one_line(points: &[[f64; 2]]) -> bool {
    let p0 = points[0];
    let far = points
        .iter()
        .copied()
        .max_by(|a, b| dist2(p0, *a).total_cmp(&dist2(p0, *b)))
        .unwrap_or(p0);
    let scale = dist2(p0, far);
    !points.iter().any(|p| {
        let cross = (far[0] - p0[0]) * (p[1] - p0[1]) - (far[1] - p0[1]) * (p[0] - p0[0]);
        cross.abs() > 1e-9 * scale
    })
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        Samples::parse(text).unwrap_err().to_string()
    }

    const GOOD: &str =
        "# image: 400x400\nphi_deg,theta_deg,x,y\n0,0,200,200\n10,0,220,200\n10,90,200,180\n";

    #[test]
    fn parses_csv_with_image_size() {
        let s = Samples::parse(GOOD).unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s.image_size(), Some(ImageSize::new(400, 400)));
        assert_eq!(s.as_slice()[1].line, Some(4));
        assert_eq!(s.as_slice()[2].pixel, Point2::new(200.0, 180.0));
    }

    #[test]
    fn parses_the_appendix_form() {
        let text = "$(\\Phi = 0^\\circ, \\Theta) \\rightarrow (x, y)$\t$(\\Phi = 10^\\circ, \\Theta)$\n\
                    (0 , 0) --> (199 , 200)\t(10 , 0) --> (222 , 200)\n\
                    (0 , 15) --> (199 , 200)\t(10 , 15) --> (221 , 194)\n";
        let s = Samples::parse(text).unwrap();
        // The two phi = 0 rows are one ray.
        assert_eq!(s.len(), 3);
        assert_eq!(s.as_slice()[2].pixel, Point2::new(221.0, 194.0));
        assert_eq!(s.as_slice()[2].line, Some(3));
    }

    #[test]
    fn bad_numbers_name_line_and_field() {
        let e = err("phi_deg,theta_deg,x,y\n0,0,1,1\n10,abc,2,2\n");
        assert_eq!(e, "line 3: theta_deg = 'abc' is not a number");
        let e = err("phi_deg,theta_deg,x,y\n0,0,NaN,1\n");
        assert_eq!(e, "line 2: x = 'NaN' is not a finite number");
        let e = err("phi_deg,theta_deg,x,y\n0,0,1,inf\n");
        assert_eq!(e, "line 2: y = 'inf' is not a finite number");
        let e = err("phi_deg,theta_deg,x,y\n0,0,1\n");
        assert!(e.starts_with("line 2: expected 4 fields"), "{e}");
    }

    #[test]
    fn angle_ranges() {
        assert_eq!(
            err("phi_deg,theta_deg,x,y\n180,0,1,1\n"),
            "line 2: phi_deg = 180 is outside [0, 180)"
        );
        assert_eq!(
            err("phi_deg,theta_deg,x,y\n-1,0,1,1\n"),
            "line 2: phi_deg = -1 is outside [0, 180)"
        );
        assert_eq!(
            err("phi_deg,theta_deg,x,y\n10,360.5,1,1\n"),
            "line 2: theta_deg = 360.5 is outside [0, 360]"
        );
        assert!(err("(10 , 400) --> (1 , 1)\n").contains("line 1: theta_deg = 400"));
    }

    #[test]
    fn pixels_outside_the_declared_image() {
        let e = err("phi_deg,theta_deg,x,y\n# image: 400x300\n0,0,1,1\n10,0,401,1\n10,90,5,5\n");
        assert!(
            e.starts_with("line 4: pixel (401, 1) is outside the declared image 400x300"),
            "{e}"
        );
        let e = err("# image: 400 by 300\nphi_deg,theta_deg,x,y\n");
        assert!(
            e.starts_with("line 1: '# image: 400 by 300' is not a size"),
            "{e}"
        );
        // A size no photo may have (a table of it would shrink any photo to a point).
        let e = err("# image: 99999999x99999999\nphi_deg,theta_deg,x,y\n0,0,1,1\n");
        assert!(
            e.starts_with(
                "line 1: image size 99999999x99999999 is 9999999800 megapixels, more than the \
                 268 an image may have"
            ),
            "{e}"
        );
        let rows = vec![Sample {
            ray: Ray::from_degrees(0.0, 0.0),
            pixel: Point2::new(1.0, 1.0),
            line: None,
        }];
        let e = Samples::new(rows, Some(ImageSize::new(100_000, 100_000)))
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than the 268 an image may have"), "{e}");
    }

    #[test]
    fn duplicates_merge_or_conflict() {
        // theta 360 is theta 0: agreeing rows merge (to their mean), disagreeing rows are named.
        let s = Samples::parse(
            "phi_deg,theta_deg,x,y\n10,0,220,200\n10,360,220.5,200\n0,0,200,200\n10,90,200,180\n",
        )
        .unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s.as_slice()[0].pixel, Point2::new(220.25, 200.0));
        let e = err(
            "phi_deg,theta_deg,x,y\n10,0,220,200\n0,0,200,200\n10,90,200,180\n10,360,223,200\n",
        );
        assert_eq!(
            e,
            "line 2 and line 5 give the same ray (phi 10 deg, theta 0 deg) but pixels 3.00 px apart (more than 1 px)"
        );
        // Every theta of phi = 0 is the axis.
        let e = err("phi_deg,theta_deg,x,y\n0,0,200,200\n0,90,210,200\n10,90,200,180\n");
        assert!(
            e.starts_with("line 2 and line 3 give the same ray (phi 0 deg"),
            "{e}"
        );
    }

    #[test]
    fn too_few_or_collinear() {
        let e = err("phi_deg,theta_deg,x,y\n0,0,200,200\n10,0,220,200\n");
        assert!(
            e.contains("2 distinct ray(s): a table needs at least 3"),
            "{e}"
        );
        // phi = 0 and two rays of opposite azimuth lie on one line.
        let e = err("phi_deg,theta_deg,x,y\n0,0,200,200\n10,0,220,200\n20,180,160,200\n");
        assert!(e.contains("lie on one line"), "{e}");
        let e = err("# nothing here\n\n");
        assert!(e.starts_with("no samples"), "{e}");
    }

    #[test]
    fn unknown_text_is_refused() {
        let e = err("phi,theta,x,y\n0,0,1,1\n");
        assert_eq!(
            e,
            "line 1: expected the header 'phi_deg,theta_deg,x,y', found 'phi,theta,x,y'"
        );
        let e = err("# a comment\n0,0,1,1\n");
        assert!(e.starts_with("line 2: expected the header"), "{e}");
    }

    #[test]
    fn appendix_lines_that_are_not_entries_or_headings() {
        let head = "(0 , 0) --> (199 , 200)\t(10 , 0) --> (222 , 200)\n";
        let e = err(&format!("{head}10 , 15) --> (221 , 194)\n"));
        assert_eq!(
            e,
            "line 2: expected entries '(phi , theta) --> (x , y)', found '10 , 15) --> (221 , 194)'"
        );
        let e = err(&format!("{head}10,15,221,194\n"));
        assert!(e.starts_with("line 2: expected entries"), "{e}");
    }

    #[test]
    fn samples_made_in_code_are_named_by_their_ray() {
        let rows = vec![Sample {
            ray: Ray::from_degrees(10.0, 20.0),
            pixel: Point2::new(500.0, 1.0),
            line: None,
        }];
        let e = Samples::new(rows, Some(ImageSize::new(400, 400)))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("the sample for phi 10 deg, theta 20 deg: pixel (500, 1) is outside"),
            "{e}"
        );
        let rows = vec![Sample {
            ray: Ray {
                phi_rad: 0.2,
                theta_rad: f64::NAN,
            },
            pixel: Point2::new(5.0, 1.0),
            line: Some(4),
        }];
        let e = Samples::new(rows, None).unwrap_err().to_string();
        assert_eq!(e, "line 4: theta_deg = NaN is not a finite number");
    }

    #[test]
    fn appendix_syntax_errors() {
        let e = err("(10 , 15) -> (221 , 194)\n(0,0) --> (1,1)\n");
        assert!(e.starts_with("line 1: expected '-->'"), "{e}");
        let e = err("(10 , 15) --> (221 ; 194)\n");
        assert!(e.starts_with("line 1: expected two numbers"), "{e}");
    }

    #[test]
    fn rays_next_to_the_axis_are_the_axis() {
        // Far below a micro-degree: the same ray as phi = 0, and no trouble for the
        // triangulation (spade refuses coordinates below about 1e-43).
        let text =
            "phi_deg,theta_deg,x,y\n1e-45,30,200.2,200\n0,0,200,200\n10,0,220,200\n10,90,200,180\n";
        let s = Samples::parse(text).unwrap();
        assert_eq!(s.len(), 3);
        let text = "phi_deg,theta_deg,x,y\n1e-20,30,200.2,200\n3e-7,0,200,200\n10,0,220,200\n10,90,200,180\n";
        let s = Samples::parse(text).unwrap();
        let t = crate::Table::from_samples(&s, &crate::TableOptions::default()).unwrap();
        assert!(t.pixel(crate::Ray::from_degrees(1e-40, 0.0)).is_some());
    }

    #[test]
    fn rays_files() {
        let rows = parse_rays("# rays\nphi_deg,theta_deg\n10 , 20.50\n").unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(
            (
                rows[0].line,
                rows[0].phi_text.as_str(),
                rows[0].theta_text.as_str()
            ),
            (3, "10", "20.50")
        );
        let e = |t: &str| parse_rays(t).unwrap_err().to_string();
        assert_eq!(
            e("phi_deg,theta_deg\n10,x\n"),
            "line 2: theta_deg = 'x' is not a number"
        );
        assert!(e("phi,theta\n").starts_with("line 1: expected the header"));
        assert!(e("phi_deg,theta_deg\n1,2,3\n").starts_with("line 2: expected 2 fields"));
        assert_eq!(
            e("phi_deg,theta_deg\n180,2\n"),
            "line 2: phi_deg = 180 is outside [0, 180)"
        );
        assert!(e("").contains("no header"));
    }

    #[test]
    fn csv_round_trip() {
        let s = Samples::parse(GOOD).unwrap();
        assert_eq!(Samples::parse(&s.to_csv()).unwrap(), s);
    }

    #[test]
    fn a_phi_limit_is_read_written_and_checked_against_the_samples() {
        let with = |limit: &str| {
            GOOD.replace(
                "# image: 400x400\n",
                &format!("# image: 400x400\n# phi limit: {limit}\n"),
            )
        };
        let s = Samples::parse(&with("12.5")).unwrap();
        assert_eq!(s.phi_limit().unwrap().degrees(), vec![12.5]);
        assert!(s.to_csv().contains("# phi limit: 12.5\n"));
        assert_eq!(Samples::parse(&s.to_csv()).unwrap(), s);
        let varying: Vec<String> = (0..360)
            .map(|k| format!("{}", 11.0 + f64::from(k) / 360.0))
            .collect();
        let s = Samples::parse(&with(&varying.join(" "))).unwrap();
        let again = Samples::parse(&s.to_csv()).unwrap();
        assert_eq!(again.as_slice(), s.as_slice());
        assert_eq!(
            again.phi_limit().unwrap().degrees(),
            s.phi_limit().unwrap().degrees()
        );
        let e = err(&with("12.5 x"));
        assert!(
            e.starts_with("line 2: '# phi limit:' value 'x' is not a number"),
            "{e}"
        );
        let e = err(&with("12 13"));
        assert!(
            e.starts_with("line 2: '# phi limit:': a phi limit has 1 value or 360"),
            "{e}"
        );
        let e = err(&with("9.5"));
        assert!(
            e.starts_with("line 5: ray (phi 10, theta 0) lies beyond the phi limit")
                && e.ends_with("(the '# phi limit:' of line 2)"),
            "{e}"
        );
        let twice = with("12").replace("phi_deg", "# phi limit: 12\nphi_deg");
        assert!(err(&twice).contains("a second '# phi limit:' line"));
    }
}
