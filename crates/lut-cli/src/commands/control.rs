//! `lut check --control`: control points measured in a corrected view against their ideal
//! positions (the report's appendix 3).

use anyhow::{Context, Result, anyhow, bail};
use lut_core::{
    Perspective,
    check::control::{ControlFrame, ControlReport, parse_control_points},
};
use nalgebra::Point2;
use serde_json::{Value, json};
use std::io::Write;

use crate::cli::CheckArgs;
use crate::files::{parse_size, read_text};
use crate::report_text::{fmt_num, summary_line};

/// The stated ideal positions may differ from the computed ones by their rounding; past this,
/// the view given is probably not the one the file was measured in.
const STATED_IDEAL_TOLERANCE_PX: f64 = 0.5;

pub fn run(args: &CheckArgs, out: &mut dyn Write) -> Result<()> {
    let path = args
        .control
        .as_deref()
        .ok_or_else(|| anyhow!("`lut check` needs a samples file or --control"))?;
    let (Some(fov), Some(radius)) = (args.fov, args.radius) else {
        bail!("--control needs --fov and --radius: the view the points were measured in");
    };
    let mut view = Perspective::new(radius, fov).map_err(|e| {
        let flag = match &e {
            lut_core::Error::Parameter {
                parameter: lut_core::Parameter::FieldOfView,
                ..
            } => format!("--fov {fov}"),
            _ => format!("--radius {radius}"),
        };
        anyhow!("{flag}: {e}")
    })?;
    if let Some(size) = &args.size {
        let (w, h) = parse_size(size, "--size")?;
        view = view
            .with_size(w, h)
            .map_err(|e| anyhow!("--size {size}: {e}"))?;
    }
    let frame = ControlFrame {
        origin_px: f64::from(args.origin),
        centre: args.centre.as_deref().map(parse_centre).transpose()?,
    };
    let text = read_text(path, "a control points CSV")?;
    let points = parse_control_points(&text).with_context(|| format!("{}", path.display()))?;
    let report = ControlReport::new(&points, &view, &frame)?;
    let centre = frame
        .centre
        .unwrap_or(view.centre() + nalgebra::Vector2::repeat(frame.origin_px));
    if args.json {
        let value = to_json(&report, &view, &frame, centre);
        writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
        return Ok(());
    }
    let (w, h) = view.size();
    writeln!(
        out,
        "control points: {} in {}; view FOV {} deg, W {} px (f = {:.2} px), {w}x{h}, optical \
         centre ({}, {}), pixels counted from {}",
        report.points.len(),
        path.display(),
        fmt_num(fov),
        fmt_num(radius),
        view.focal_px(),
        fmt_num(centre.x),
        fmt_num(centre.y),
        args.origin
    )?;
    for c in &report.points {
        let p = &c.point;
        let head = format!(
            "line {}: phi {} deg, theta {} deg: measured ({}, {})",
            p.line,
            fmt_num(p.ray.phi_deg()),
            fmt_num(p.ray.theta_deg()),
            fmt_num(p.measured.x),
            fmt_num(p.measured.y)
        );
        let Some(ideal) = c.ideal else {
            writeln!(
                out,
                "  {head}: no ideal position (a perspective view shows only phi < 90 deg)"
            )?;
            continue;
        };
        let error = c.error_px.unwrap_or(f64::NAN);
        let stated = p
            .stated_error_px
            .map_or(String::new(), |e| format!(" (the file says {e:.2} px)"));
        writeln!(
            out,
            "  {head}, ideal ({:.2}, {:.2}): {:.2} px{stated}",
            ideal.x, ideal.y, error
        )?;
    }
    let s = &report.summary;
    if s.count > 0 {
        writeln!(
            out,
            "error against the ideal positions: {:.2}-{:.2} px, {}",
            min_error(&report),
            s.max_px,
            summary_line(s)
        )?;
    } else {
        writeln!(out, "error against the ideal positions: no point has one")?;
    }
    if let Some(d) = report.max_stated_ideal_difference_px {
        if d > STATED_IDEAL_TOLERANCE_PX {
            writeln!(
                out,
                "note: the file's x_ideal, y_ideal differ from the computed ideal positions by up \
                 to {d:.2} px: is this the view (--fov, --radius, --size, --origin, --centre) the \
                 points were measured in?"
            )?;
        } else {
            writeln!(
                out,
                "the file's x_ideal, y_ideal agree with the computed ideal positions within \
                 {d:.2} px"
            )?;
        }
    }
    Ok(())
}

fn min_error(report: &ControlReport) -> f64 {
    report
        .points
        .iter()
        .filter_map(|c| c.error_px)
        .fold(f64::INFINITY, f64::min)
}

/// Parses `X,Y` for `--centre`.
fn parse_centre(text: &str) -> Result<Point2<f64>> {
    let parsed = text.split_once(',').and_then(|(x, y)| {
        let (x, y) = (x.trim().parse::<f64>().ok()?, y.trim().parse::<f64>().ok()?);
        (x.is_finite() && y.is_finite()).then_some(Point2::new(x, y))
    });
    parsed.ok_or_else(|| anyhow!("--centre {text}: expected X,Y in pixels, e.g. 201,201"))
}

fn to_json(
    report: &ControlReport,
    view: &Perspective,
    frame: &ControlFrame,
    centre: Point2<f64>,
) -> Value {
    let (w, h) = view.size();
    let points: Vec<Value> = report
        .points
        .iter()
        .map(|c| {
            let p = &c.point;
            json!({
                "line": p.line,
                "phi_deg": (p.ray.phi_deg() * 1e9).round() / 1e9,
                "theta_deg": (p.ray.theta_deg() * 1e9).round() / 1e9,
                "x_measured": p.measured.x,
                "y_measured": p.measured.y,
                "x_ideal": c.ideal.map(|q| q.x),
                "y_ideal": c.ideal.map(|q| q.y),
                "error_px": c.error_px,
                "stated_error_px": p.stated_error_px,
            })
        })
        .collect();
    let mut summary = report.summary.to_json();
    summary["min_px"] = if report.summary.count > 0 {
        json!(min_error(report))
    } else {
        Value::Null
    };
    json!({
        "view": {
            "fov_deg": view.fov_deg(),
            "radius_px": view.radius_px(),
            "width": w,
            "height": h,
            "focal_px": view.focal_px(),
            "origin": frame.origin_px,
            "centre": [centre.x, centre.y],
        },
        "points": points,
        "summary": summary,
        "max_stated_ideal_difference_px": report.max_stated_ideal_difference_px,
    })
}
