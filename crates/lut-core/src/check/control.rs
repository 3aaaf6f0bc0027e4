//! Control points: rays that are not samples, located in a corrected view, and how far each
//! lies from where a distortion-free view puts it (the report's appendix 3).

use crate::check::stats::ErrorSummary;
use crate::error::{Error, Parameter, Result, excerpt};
use crate::ray::Ray;
use crate::samples::{csv_fields, data_lines, parse_number, ray_in_range};
use crate::views::Perspective;
use nalgebra::Point2;

/// The columns a control-point file must have (in any order, among others).
pub const CONTROL_COLUMNS: [&str; 4] = ["phi_deg", "theta_deg", "x_measured", "y_measured"];

/// One control point as read from a file. Pixels are in the file's own coordinates (see
/// [`ControlFrame`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlPoint {
    /// The 1-based line it was read from.
    pub line: usize,
    /// The ray it represents.
    pub ray: Ray,
    /// Where it was found in the corrected view.
    pub measured: Point2<f64>,
    /// The ideal position the file states (columns `x_ideal`, `y_ideal`), if it has them.
    pub stated_ideal: Option<Point2<f64>>,
    /// The error the file states (column `error_px`), if it has it.
    pub stated_error_px: Option<f64>,
}

/// Parses a control-point file: CSV whose header names at least the columns
/// `phi_deg,theta_deg,x_measured,y_measured` (any order). The optional columns `x_ideal`,
/// `y_ideal` (both or neither) and `error_px` are read too, other columns are ignored. Blank
/// lines and lines starting with `#` are comments. Errors name the line and the value.
pub fn parse_control_points(text: &str) -> Result<Vec<ControlPoint>> {
    let mut columns: Option<Columns> = None;
    let mut points = Vec::new();
    for (line, trimmed) in data_lines(text) {
        let fields = csv_fields(trimmed);
        let Some(cols) = &columns else {
            columns = Some(Columns::from_header(&fields, line)?);
            continue;
        };
        if fields.len() != cols.count {
            return Err(Error::parse(
                line,
                format!(
                    "expected {} fields as in the header, found {}: '{}'",
                    cols.count,
                    fields.len(),
                    excerpt(trimmed)
                ),
            ));
        }
        let number = |i: usize| parse_number(fields[i], cols.names[i], line);
        let ray = ray_in_range(number(cols.phi)?, number(cols.theta)?, line)?;
        let measured = Point2::new(number(cols.x)?, number(cols.y)?);
        let stated_ideal = match cols.ideal {
            Some((x, y)) => Some(Point2::new(number(x)?, number(y)?)),
            None => None,
        };
        let stated_error_px = cols.error.map(number).transpose()?;
        points.push(ControlPoint {
            line,
            ray,
            measured,
            stated_ideal,
            stated_error_px,
        });
    }
    if columns.is_none() {
        return Err(Error::parse(
            1,
            format!("no header naming the columns {}", CONTROL_COLUMNS.join(",")),
        ));
    }
    if points.is_empty() {
        return Err(Error::InsufficientSamples(
            "no control points: the file has a header but no rows".into(),
        ));
    }
    Ok(points)
}

/// The columns that are read.
const KNOWN_COLUMNS: [&str; 7] = [
    "phi_deg",
    "theta_deg",
    "x_measured",
    "y_measured",
    "x_ideal",
    "y_ideal",
    "error_px",
];

/// Where the columns are.
struct Columns {
    names: Vec<&'static str>,
    count: usize,
    phi: usize,
    theta: usize,
    x: usize,
    y: usize,
    ideal: Option<(usize, usize)>,
    error: Option<usize>,
}

impl Columns {
    fn from_header(fields: &[&str], line: usize) -> Result<Self> {
        let find = |name: &str| fields.iter().position(|f| *f == name);
        let mut required = [0; 4];
        for (slot, name) in required.iter_mut().zip(CONTROL_COLUMNS) {
            *slot = find(name).ok_or_else(|| {
                Error::parse(
                    line,
                    format!(
                        "the header '{}' has no column '{name}' (a control-point file needs {})",
                        excerpt(&fields.join(",")),
                        CONTROL_COLUMNS.join(",")
                    ),
                )
            })?;
        }
        for (i, f) in fields.iter().enumerate() {
            if fields[..i].contains(f) {
                return Err(Error::parse(
                    line,
                    format!("the header names the column '{}' twice", excerpt(f)),
                ));
            }
        }
        let ideal = match (find("x_ideal"), find("y_ideal")) {
            (Some(x), Some(y)) => Some((x, y)),
            (None, None) => None,
            _ => {
                return Err(Error::parse(
                    line,
                    "the header has only one of the columns 'x_ideal', 'y_ideal'",
                ));
            }
        };
        // Names for error messages; unknown columns are never parsed.
        let names = fields
            .iter()
            .map(|f| {
                KNOWN_COLUMNS
                    .into_iter()
                    .find(|known| known == f)
                    .unwrap_or("column")
            })
            .collect();
        Ok(Columns {
            names,
            count: fields.len(),
            phi: required[0],
            theta: required[1],
            x: required[2],
            y: required[3],
            ideal,
            error: find("error_px"),
        })
    }
}

/// How a control-point file counts pixels: from `origin` (0 as this project does, 1 as the
/// report's program did), with the view's optical centre at `centre` (in the file's
/// coordinates) or, if `None`, at the view's own centre `((w - 1) / 2, (h - 1) / 2)` (plus
/// `origin`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlFrame {
    /// The coordinate of the first pixel's centre: 0 or 1.
    pub origin_px: f64,
    /// The optical centre in the file's coordinates; `None` for the view's own.
    pub centre: Option<Point2<f64>>,
}

impl Default for ControlFrame {
    fn default() -> Self {
        ControlFrame {
            origin_px: 0.0,
            centre: None,
        }
    }
}

/// One control point checked against its ideal position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlCheck {
    /// The point.
    pub point: ControlPoint,
    /// Where a distortion-free view puts its ray, in the file's coordinates; `None` for a ray
    /// of phi 90 degrees or more, which a perspective view cannot show.
    pub ideal: Option<Point2<f64>>,
    /// The distance from `ideal` to the measured position, pixels; `None` without `ideal`.
    pub error_px: Option<f64>,
}

/// Every control point's error against its ideal position in a view.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlReport {
    /// The points, in file order.
    pub points: Vec<ControlCheck>,
    /// The errors of the points that have an ideal position.
    pub summary: ErrorSummary,
    /// The largest distance between a stated ideal position (`x_ideal`, `y_ideal`) and the
    /// computed one, pixels; `None` if the file states none. A large value says that the view
    /// or the frame given is not the one the file was made with.
    pub max_stated_ideal_difference_px: Option<f64>,
}

impl ControlReport {
    /// Projects every point's ray with `view` (in the file's coordinates given by `frame`) and
    /// measures how far the measured position is from it.
    pub fn new(points: &[ControlPoint], view: &Perspective, frame: &ControlFrame) -> Result<Self> {
        if !(frame.origin_px.is_finite()
            && frame
                .centre
                .is_none_or(|c| c.x.is_finite() && c.y.is_finite()))
        {
            return Err(Error::parameter(
                Parameter::ControlFrame,
                format!("control-point frame {frame:?} is not finite"),
            ));
        }
        let origin = nalgebra::Vector2::new(frame.origin_px, frame.origin_px);
        let centre = frame.centre.unwrap_or(view.centre() + origin);
        let checks: Vec<ControlCheck> = points
            .iter()
            .map(|p| {
                // A ray at 90 degrees or more has no place in a perspective view (at exactly 90
                // degrees `view.pixel` would give a position some 1e16 focal lengths out).
                let ideal = (p.ray.phi_rad < std::f64::consts::FRAC_PI_2)
                    .then(|| view.pixel(p.ray))
                    .flatten()
                    .map(|q| centre + (q - view.centre()));
                ControlCheck {
                    point: *p,
                    ideal,
                    error_px: ideal
                        .map(|q| (p.measured - q).norm())
                        .filter(|e| e.is_finite()),
                }
            })
            .collect();
        let errors: Vec<f64> = checks.iter().filter_map(|c| c.error_px).collect();
        let max_stated_ideal_difference_px = checks
            .iter()
            .filter_map(|c| Some((c.point.stated_ideal? - c.ideal?).norm()))
            .reduce(f64::max);
        Ok(ControlReport {
            points: checks,
            summary: ErrorSummary::new(&errors),
            max_stated_ideal_difference_px,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REPORT: &str = "# appendix 3\n\
        phi_deg,theta_deg,x_ideal,y_ideal,x_measured,y_measured,error_px\n\
        65,70,249.0,69.2,249,70,0.84\n\
        55,130,140.9,129.4,141,130,0.58\n\
        35,200,158.0,216.7,159,217,1.10\n\
        25,260,195.7,231.0,196,230,1.08\n\
        15,310,212.3,214.4,212,214,0.51\n";

    #[test]
    fn the_reports_view_reproduces_its_errors() {
        let points = parse_control_points(REPORT).unwrap();
        assert_eq!(points.len(), 5);
        assert_eq!(points[0].line, 3);
        assert_eq!(points[2].stated_error_px, Some(1.10));
        // The report's program: W = 190, FOV = 142 on a 400x400 canvas counted from 1 with its
        // centre at pixel 201.
        let view = Perspective::with_canvas(190.0, 142.0, 400, 400).unwrap();
        let frame = ControlFrame {
            origin_px: 1.0,
            centre: Some(Point2::new(201.0, 201.0)),
        };
        let report = ControlReport::new(&points, &view, &frame).unwrap();
        for c in &report.points {
            let stated = c.point.stated_error_px.unwrap();
            assert!((c.error_px.unwrap() - stated).abs() < 0.005, "{c:?}");
        }
        assert!((report.summary.mean_px - 0.822).abs() < 0.005);
        // The file's ideal positions are rounded to 0.1 px.
        let d = report.max_stated_ideal_difference_px.unwrap();
        assert!(d < 0.071, "{d}");
        // The view's own centre (200.5 counted from 1) is half a pixel off the report's.
        let own = ControlReport::new(
            &points,
            &view,
            &ControlFrame {
                origin_px: 1.0,
                centre: None,
            },
        )
        .unwrap();
        assert!(own.max_stated_ideal_difference_px.unwrap() > 0.6);
    }

    #[test]
    fn rays_behind_the_view_have_no_ideal_position() {
        let points =
            parse_control_points("x_measured,y_measured,theta_deg,phi_deg\n1,2,0,90\n5,5,0,0\n")
                .unwrap();
        let view = Perspective::new(100.0, 90.0).unwrap();
        let report = ControlReport::new(&points, &view, &ControlFrame::default()).unwrap();
        assert_eq!(report.points[0].ideal, None);
        assert_eq!(report.points[0].error_px, None);
        assert_eq!(report.summary.count, 1);
        // The axis is at the centre (99.5, 99.5) of the 200x200 canvas.
        assert!((report.summary.mean_px - 94.5 * 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(report.max_stated_ideal_difference_px, None);
    }

    #[test]
    fn bad_files_name_line_and_value() {
        let e = |t: &str| parse_control_points(t).unwrap_err().to_string();
        assert_eq!(
            e("phi_deg,theta_deg,x_measured\n"),
            "line 1: the header 'phi_deg,theta_deg,x_measured' has no column 'y_measured' \
             (a control-point file needs phi_deg,theta_deg,x_measured,y_measured)"
        );
        let head = "phi_deg,theta_deg,x_measured,y_measured,note\n";
        assert_eq!(
            e(&format!("{head}10,20,abc,4,x\n")),
            "line 2: x_measured = 'abc' is not a number"
        );
        assert_eq!(
            e(&format!("{head}10,20,3,4\n")),
            "line 2: expected 5 fields as in the header, found 4: '10,20,3,4'"
        );
        assert_eq!(
            e(&format!("{head}# c\n190,20,3,4,x\n")),
            "line 3: phi_deg = 190 is outside [0, 180)"
        );
        assert_eq!(
            e(head),
            "no control points: the file has a header but no rows"
        );
        assert!(e("# only comments\n").starts_with("line 1: no header"));
        assert_eq!(
            e("phi_deg,theta_deg,x_measured,y_measured,x_ideal\n"),
            "line 1: the header has only one of the columns 'x_ideal', 'y_ideal'"
        );
        assert_eq!(
            e("phi_deg,theta_deg,x_measured,y_measured,error_px\n1,2,3,4,NaN\n"),
            "line 2: error_px = 'NaN' is not a finite number"
        );
        assert_eq!(
            e("phi_deg,phi_deg,theta_deg,x_measured,y_measured\n"),
            "line 1: the header names the column 'phi_deg' twice"
        );
    }
}
