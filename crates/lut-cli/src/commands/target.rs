//! `lut target`: the printable calibration target for a tube, as SVG or PDF at true scale: the
//! two writers of lut-core's drawings side by side.

use anyhow::{Result, anyhow, bail};
use lut_core::Parameter;
use lut_core::target::{
    Layout, LineRole, MM_PER_INCH, Target, TargetItem, TargetOptions, TargetPage,
};
use pdf_writer::{Content, Finish, Name, Pdf, Rect, Ref, Str};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::{GridArgs, TargetArgs};
use crate::files::check_output;
use crate::outputs::{Partial, commit, write_atomically};

pub fn run(args: &TargetArgs, out: &mut dyn Write) -> Result<()> {
    let extension = args
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let pdf = match extension.as_str() {
        "pdf" => true,
        "svg" => false,
        _ => bail!(
            "-o {}: the name must end in .svg or .pdf",
            args.output.display()
        ),
    };
    let page_mm = match &args.page {
        Some(p) => parse_page(p)?,
        None => (210.0, 297.0),
    };
    let target = Target::new(TargetOptions {
        diameter_mm: args.diameter_mm,
        phi_step_deg: args.grid.phi_step,
        theta_step_deg: args.grid.theta_step,
        phi_max_deg: args.grid.phi_max,
        page_mm,
        margin_mm: args.margin_mm,
        layout: if args.report_grid {
            Layout::Report
        } else {
            Layout::Dots
        },
    })
    .map_err(|e| flagged(e, &args.grid, Some(args.diameter_mm)))?;
    let (w, h) = target.sheet_mm();
    if pdf {
        check_output(&args.output, &[])?;
        let pages = target.pages();
        let bytes = to_pdf(&pages);
        write_atomically(&args.output, |f| Ok(f.write_all(&bytes)?))?;
        writeln!(
            out,
            "wrote {}: the {w:.1} x {h:.1} mm sheet on {} page(s) of {} x {} mm and the end cap",
            args.output.display(),
            pages.len() - 1,
            page_mm.0,
            page_mm.1
        )?;
    } else if args.page.is_none() {
        check_output(&args.output, &[])?;
        let page = target.whole_sheet();
        write_atomically(&args.output, |f| Ok(f.write_all(to_svg(&page).as_bytes())?))?;
        writeln!(
            out,
            "wrote {}: the {w:.1} x {h:.1} mm sheet and the end cap on one {:.1} x {:.1} mm page",
            args.output.display(),
            page.width_mm,
            page.height_mm
        )?;
    } else {
        let pages = target.pages();
        let names: Vec<PathBuf> = (1..=pages.len())
            .map(|k| numbered(&args.output, k))
            .collect();
        for name in &names {
            check_output(name, &[])?;
        }
        // The pages appear together or not at all.
        let parts = pages
            .iter()
            .zip(&names)
            .map(|(page, name)| {
                Partial::written(name, |f| Ok(f.write_all(to_svg(page).as_bytes())?))
            })
            .collect::<Result<_>>()?;
        commit(parts)?;
        writeln!(
            out,
            "wrote {} to {}: the {w:.1} x {h:.1} mm sheet on {} page(s) and the end cap",
            names[0].display(),
            names[names.len() - 1].display(),
            pages.len() - 1
        )?;
    }
    Ok(())
}

/// A target's error prefixed with the flag it is about (`--diameter-mm 0: tube diameter ...`).
pub fn flagged(e: lut_core::Error, grid: &GridArgs, diameter_mm: Option<f64>) -> anyhow::Error {
    let flag = match &e {
        lut_core::Error::Parameter { parameter, .. } => match parameter {
            Parameter::TubeDiameter => match diameter_mm {
                Some(d) => format!("--diameter-mm {d}"),
                None => return e.into(),
            },
            Parameter::PhiStep => format!("--phi-step {}", grid.phi_step),
            Parameter::ThetaStep => format!("--theta-step {}", grid.theta_step),
            Parameter::LastRing => format!("--phi-max {}", grid.phi_max),
            Parameter::Page => "--page/--margin-mm".into(),
            _ => return e.into(),
        },
        _ => return e.into(),
    };
    anyhow!("{flag}: {e}")
}

/// `NAME.svg` -> `NAME-k.svg`.
fn numbered(path: &Path, k: usize) -> PathBuf {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!("{stem}-{k}.svg"))
}

/// `a4`, `a3`, `letter` or `WxH` in millimetres.
fn parse_page(text: &str) -> Result<(f64, f64)> {
    let named = match text.to_ascii_lowercase().as_str() {
        "a4" => Some((210.0, 297.0)),
        "a3" => Some((297.0, 420.0)),
        "letter" => Some((215.9, 279.4)),
        _ => None,
    };
    if let Some(size) = named {
        return Ok(size);
    }
    let parsed = text
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse::<f64>().ok()?, h.trim().parse::<f64>().ok()?)));
    match parsed {
        Some((w, h)) if w > 0.0 && h > 0.0 && w.is_finite() && h.is_finite() => Ok((w, h)),
        _ => bail!("--page {text}: expected a4, a3, letter or WIDTHxHEIGHT in millimetres"),
    }
}

/// Points per millimetre.
const PT_PER_MM: f32 = (72.0 / MM_PER_INCH) as f32;

/// The page as an SVG document at true scale (`width="210mm"`, one user unit a
/// millimetre). Lines carry `class="ring" data-phi-deg=...`, `class="column"
/// data-theta-deg=...` or `class="lens"`, and the root `data-sheet-origin-mm="s,y"`.
fn to_svg(page: &TargetPage) -> String {
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}mm\" height=\"{h}mm\" \
         viewBox=\"0 0 {w} {h}\"{origin}>\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n",
        w = num(page.width_mm),
        h = num(page.height_mm),
        origin = match page.sheet_origin_mm {
            Some((x, y)) => format!(" data-sheet-origin-mm=\"{},{}\"", num(x), num(y)),
            None => String::new(),
        }
    );
    for item in &page.items {
        match item {
            TargetItem::Line {
                from,
                to,
                width_mm,
                dashed,
                role,
            } => {
                let class = match role {
                    LineRole::Ring(phi) => {
                        format!(" class=\"ring\" data-phi-deg=\"{}\"", num(*phi))
                    }
                    LineRole::Column(t) => {
                        format!(" class=\"column\" data-theta-deg=\"{}\"", num(*t))
                    }
                    LineRole::Lens => " class=\"lens\"".into(),
                    LineRole::Mark => " class=\"mark\"".into(),
                    _ => String::new(),
                };
                s += &format!(
                    "<line{class} x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\" \
                     stroke-width=\"{}\"{}/>\n",
                    num(from.0),
                    num(from.1),
                    num(to.0),
                    num(to.1),
                    num(*width_mm),
                    if *dashed {
                        " stroke-dasharray=\"2 1\""
                    } else {
                        ""
                    }
                );
            }
            TargetItem::Circle {
                centre,
                radius_mm,
                filled,
            } => {
                s += &format!(
                    "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" {}/>\n",
                    num(centre.0),
                    num(centre.1),
                    num(*radius_mm),
                    if *filled {
                        "fill=\"black\""
                    } else {
                        "fill=\"none\" stroke=\"black\" stroke-width=\"0.3\""
                    }
                );
            }
            TargetItem::Polygon { points } => {
                let list: Vec<String> = points
                    .iter()
                    .map(|p| format!("{},{}", num(p.0), num(p.1)))
                    .collect();
                s += &format!(
                    "<polygon class=\"dot\" points=\"{}\" fill=\"black\"/>\n",
                    list.join(" ")
                );
            }
            TargetItem::Text {
                at,
                size_mm,
                centred,
                text,
            } => {
                s += &format!(
                    "<text x=\"{}\" y=\"{}\" font-family=\"Helvetica, Arial, sans-serif\" \
                     font-size=\"{}\"{}>{}</text>\n",
                    num(at.0),
                    num(at.1),
                    num(*size_mm),
                    if *centred {
                        " text-anchor=\"middle\""
                    } else {
                        ""
                    },
                    escape_xml(text)
                );
            }
            _ => {}
        }
    }
    s += "</svg>\n";
    s
}

/// A coordinate with a micrometre's precision and no trailing zeros.
fn num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn escape_xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The pages as one PDF, each at true scale, text in the standard Helvetica font.
fn to_pdf(pages: &[TargetPage]) -> Vec<u8> {
    let catalog = Ref::new(1);
    let tree = Ref::new(2);
    let font = Ref::new(3);
    let font_name = Name(b"F1");
    let page_ids: Vec<Ref> = (0..pages.len())
        .map(|k| Ref::new(4 + 2 * k as i32))
        .collect();
    let mut pdf = Pdf::new();
    pdf.catalog(catalog).pages(tree);
    pdf.pages(tree)
        .kids(page_ids.iter().copied())
        .count(pages.len() as i32);
    pdf.type1_font(font).base_font(Name(b"Helvetica"));
    for (page, &id) in pages.iter().zip(&page_ids) {
        let contents_id = Ref::new(id.get() + 1);
        let (w, h) = (page.width_mm as f32, page.height_mm as f32);
        let mut p = pdf.page(id);
        p.parent(tree)
            .media_box(Rect::new(0.0, 0.0, w * PT_PER_MM, h * PT_PER_MM))
            .contents(contents_id);
        p.resources().fonts().pair(font_name, font);
        p.finish();
        let mut c = Content::new();
        // Millimetres, y down from the top-left corner, as the drawing is given.
        c.transform([PT_PER_MM, 0.0, 0.0, -PT_PER_MM, 0.0, h * PT_PER_MM]);
        for item in &page.items {
            draw(&mut c, item, font_name);
        }
        pdf.stream(contents_id, &c.finish());
    }
    pdf.finish()
}

fn draw(c: &mut Content, item: &TargetItem, font: Name) {
    let pt = |v: f64| v as f32;
    match item {
        TargetItem::Line {
            from,
            to,
            width_mm,
            dashed,
            ..
        } => {
            c.set_line_width(pt(*width_mm));
            if *dashed {
                c.set_dash_pattern([2.0, 1.0], 0.0);
            } else {
                c.set_dash_pattern([], 0.0);
            }
            c.move_to(pt(from.0), pt(from.1))
                .line_to(pt(to.0), pt(to.1))
                .stroke();
        }
        TargetItem::Circle {
            centre,
            radius_mm,
            filled,
        } => {
            // Four cubic Beziers, kappa = 4 (sqrt 2 - 1) / 3.
            let (x, y, r) = (pt(centre.0), pt(centre.1), pt(*radius_mm));
            let k = 0.552_284_8 * r;
            c.move_to(x + r, y)
                .cubic_to(x + r, y + k, x + k, y + r, x, y + r)
                .cubic_to(x - k, y + r, x - r, y + k, x - r, y)
                .cubic_to(x - r, y - k, x - k, y - r, x, y - r)
                .cubic_to(x + k, y - r, x + r, y - k, x + r, y)
                .close_path();
            if *filled {
                c.fill_nonzero();
            } else {
                c.set_line_width(0.3).set_dash_pattern([], 0.0).stroke();
            }
        }
        TargetItem::Polygon { points } => {
            if let Some((first, rest)) = points.split_first() {
                c.move_to(pt(first.0), pt(first.1));
                for p in rest {
                    c.line_to(pt(p.0), pt(p.1));
                }
                c.close_path().fill_nonzero();
            }
        }
        TargetItem::Text {
            at,
            size_mm,
            centred,
            text,
        } => {
            // Helvetica's average advance is about half the font size: close enough to centre a
            // short label.
            let size = pt(*size_mm);
            let width = if *centred {
                0.5 * size * text.chars().count() as f32
            } else {
                0.0
            };
            let ascii: String = text
                .chars()
                .map(|ch| if ch.is_ascii() { ch } else { '?' })
                .collect();
            c.begin_text()
                .set_font(font, size)
                // Undo the page's y flip for the glyphs.
                .set_text_matrix([1.0, 0.0, 0.0, -1.0, pt(at.0) - width / 2.0, pt(at.1)])
                .show(Str(ascii.as_bytes()))
                .end_text();
        }
        _ => {}
    }
}
