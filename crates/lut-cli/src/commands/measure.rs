//! `lut measure`: the samples of a lens from one photo of the target, and (--plot) the photo
//! with every dot found drawn on it.

use anyhow::{Context, Result, anyhow, bail};
use image::RgbImage;
use lut_core::measure::{DotLabel, Measurement, measure};
use lut_core::target::{Target, TargetOptions};
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;

use crate::cli::MeasureArgs;
use crate::commands::plot::{font, register_font};
use crate::commands::target::flagged;
use crate::files::{check_output, distinct_outputs};
use crate::outputs::{Partial, commit};
use crate::photo;

/// The labelled dots' colour in the overlay.
const LABELLED: RGBColor = RGBColor(0, 170, 60);
/// The dots left out.
const LEFT_OUT: RGBColor = RGBColor(230, 20, 20);
/// The cap dot and the direction dot.
const MARK: RGBColor = RGBColor(20, 90, 230);

pub fn run(args: &MeasureArgs, out: &mut dyn Write) -> Result<()> {
    let target = Target::new(TargetOptions {
        phi_step_deg: args.grid.phi_step,
        theta_step_deg: args.grid.theta_step,
        phi_max_deg: args.grid.phi_max,
        ..TargetOptions::default()
    })
    .map_err(|e| flagged(e, &args.grid, None))?;
    check_output(&args.output, &[&args.photo])?;
    if let Some(plot) = &args.plot {
        let png = plot
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"));
        if !png {
            bail!(
                "--plot {}: the overlay is a PNG; name it .png",
                plot.display()
            );
        }
        check_output(plot, &[&args.photo, &args.output])?;
        distinct_outputs(&[("-o", &args.output), ("--plot", plot)])?;
    }
    let image = photo::read(&args.photo, (args.max_megapixels * 1e6) as u64)
        .with_context(|| args.photo.display().to_string())?;
    let m = measure(&image.to_luma32f(), &target)
        .map_err(|e| anyhow!("{}: {e}", args.photo.display()))?;
    let step = args.grid.phi_step;
    let doubt = m.ring_step_doubt(step);
    if doubt && !args.trust_phi_step {
        bail!("{}: {}", args.photo.display(), ring_step_refusal(&m, step));
    }

    let crossings = m.samples.len() - 1;
    let csv = format!(
        "# measured by lut measure from {}: {crossings} crossings and the end-cap dot; {} dots \
         left out; {} crossings on the paper without a dot\n{}",
        args.photo.display(),
        m.unlabelled(),
        m.missing,
        m.samples.to_csv()
    );
    // The samples and the overlay appear together or not at all.
    let mut parts = vec![Partial::written(&args.output, |f| {
        Ok(f.write_all(csv.as_bytes())?)
    })?];
    if let Some(plot) = &args.plot {
        let overlay = draw_overlay(&image.to_rgb8(), &m)?;
        parts.push(Partial::written(plot, |f| {
            let mut png = Vec::new();
            overlay
                .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
                .context("cannot encode the PNG")?;
            Ok(f.write_all(&png)?)
        })?);
    }
    commit(parts)?;
    writeln!(out, "{}", summary(&m, &args.photo))?;
    if doubt {
        writeln!(
            out,
            "warning: the first ring's dots look like phi {:.1} deg from their size, not the \
             {step} deg of --phi-step; measured with {step} as --trust-phi-step says",
            m.first_ring_deg
        )?;
    }
    writeln!(out, "wrote {}", args.output.display())?;
    if let Some(plot) = &args.plot {
        writeln!(out, "wrote {}", plot.display())?;
    }
    Ok(())
}

/// Why a photo whose first ring contradicts `--phi-step` (see
/// [`Measurement::ring_step_doubt`]) is refused, and what to do.
fn ring_step_refusal(m: &Measurement, step: f64) -> String {
    let (lo, hi) = m.likely_ring_steps();
    let blur = if m.first_ring_deg > step {
        format!(
            "; a photo blurred over small dots reads high too: if the sheet was made with \
             --phi-step {step}, --trust-phi-step measures it"
        )
    } else {
        format!("; --trust-phi-step measures with {step} all the same")
    };
    format!(
        "the first ring lies where a {:.1}-degree ring step would put it (its distance from \
         the cap dot over its dots' size); --phi-step {step} says {step}: print and photograph \
         the sheet made with the step you give, or pass the sheet's step (about {lo:.1} to \
         {hi:.1} degrees by this estimate, e.g. --phi-step {}){blur}",
        m.first_ring_deg,
        degrees(m.suggested_ring_step()),
    )
}

/// A step in degrees as a flag takes it: whole degrees without a fraction.
fn degrees(step: f64) -> String {
    if step.fract() == 0.0 {
        format!("{step:.0}")
    } else {
        format!("{step:.1}")
    }
}

/// What was measured, in a few lines.
fn summary(m: &Measurement, photo: &Path) -> String {
    let crossings = m.samples.len() - 1;
    let mut text = format!(
        "{}: {crossings} crossings and the end-cap dot labelled; {} dots left out, {} \
         crossings on the paper without a dot",
        photo.display(),
        m.unlabelled(),
        m.missing
    );
    // No "-0.0".
    let roll = if m.roll_deg.abs() < 0.05 {
        0.0
    } else {
        m.roll_deg
    };
    text += &format!(
        "\ntheta = 0 column at {roll:.1} deg from the photo's +x axis{}",
        if m.roll_deg.abs() > 5.0 {
            " (turn the camera or the tube to put it at the right of the photo: the table's \
             theta is the rig's)"
        } else {
            ""
        }
    );
    text += match m.mirrored {
        Some(false) => "\nsheet seen from its printed side",
        Some(true) => {
            "\nsheet seen from its back (mirrored): the samples' theta is the camera's, \
             counter-clockwise in the photo"
        }
        None => "\ndirection dot not found",
    };
    text
}

/// The photo with a circle round every dot found (green: labelled, with its `phi,theta`;
/// blue: the cap and direction dots; red: left out).
fn draw_overlay(photo: &RgbImage, m: &Measurement) -> Result<RgbImage> {
    register_font();
    let (w, h) = photo.dimensions();
    let mut buffer = photo.as_raw().clone();
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        let size = (f64::from(w.max(h)) / 120.0).clamp(9.0, 30.0) as u32;
        let style = font(size);
        for dot in &m.dots {
            let (colour, text) = match dot.label {
                DotLabel::Crossing(ray) => (
                    LABELLED,
                    Some(format!("{:.0},{:.0}", ray.phi_deg(), ray.theta_deg())),
                ),
                DotLabel::Cap => (MARK, Some("phi 0".to_string())),
                DotLabel::Direction => (MARK, None),
                _ => (LEFT_OUT, None),
            };
            let at = (dot.centre.x.round() as i32, dot.centre.y.round() as i32);
            let r = (dot.radius_px * 1.6).ceil().max(4.0) as i32;
            root.draw(&Circle::new(at, r, colour.stroke_width(2)))
                .map_err(|e| anyhow!("drawing the overlay: {e}"))?;
            if let Some(text) = text {
                root.draw(&Text::new(
                    text,
                    (at.0 + r + 1, at.1 - size as i32 / 2),
                    style.clone().color(&colour),
                ))
                .map_err(|e| anyhow!("drawing the overlay: {e}"))?;
            }
        }
        root.present()
            .map_err(|e| anyhow!("drawing the overlay: {e}"))?;
    }
    RgbImage::from_raw(w, h, buffer)
        .ok_or_else(|| anyhow!("the overlay's buffer has the wrong size"))
}
