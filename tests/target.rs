//! `lut target`: the drawn rings and columns sit where the tube's geometry puts them, at true
//! scale, on one sheet or split over pages.

use crate::util::*;

/// A line of a drawn target: its class, its angle attribute, its ends (mm).
struct Line {
    class: String,
    angle_deg: Option<f64>,
    x1: f64,
    y1: f64,
    x2: f64,
    y2: f64,
}

/// The lines of an SVG page, its size attributes and viewBox, its sheet origin.
struct Svg {
    width: String,
    height: String,
    view_box: Vec<f64>,
    origin: Option<(f64, f64)>,
    lines: Vec<Line>,
    dots: usize,
}

fn parse_svg(text: &str) -> Svg {
    let doc = roxmltree::Document::parse(text).expect("the SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let number = |n: roxmltree::Node, a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
    let lines = root
        .children()
        .filter(|n| n.has_tag_name("line"))
        .map(|n| Line {
            class: n.attribute("class").unwrap_or("").to_owned(),
            angle_deg: n
                .attribute("data-phi-deg")
                .or(n.attribute("data-theta-deg"))
                .map(|v| v.parse().unwrap()),
            x1: number(n, "x1"),
            y1: number(n, "y1"),
            x2: number(n, "x2"),
            y2: number(n, "y2"),
        })
        .collect();
    let dots = root
        .children()
        .filter(|n| n.has_tag_name("circle") && n.attribute("fill") == Some("black"))
        .count();
    Svg {
        width: root.attribute("width").unwrap().to_owned(),
        height: root.attribute("height").unwrap().to_owned(),
        view_box: root
            .attribute("viewBox")
            .unwrap()
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect(),
        origin: root.attribute("data-sheet-origin-mm").map(|o| {
            let (x, y) = o.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        }),
        lines,
        dots,
    }
}

#[test]
fn the_whole_sheet_has_rings_at_r_cot_phi_and_columns_at_r_theta() {
    let env = TestEnv::new();
    let run = env
        .lut([
            "target",
            "--report-grid",
            "--diameter-mm",
            "170",
            "--phi-step",
            "10",
            "--theta-step",
            "15",
            "-o",
            "t.svg",
        ])
        .ok();
    assert_contains(
        &run.stdout,
        "the 534.1 x 502.1 mm sheet and the end cap on one",
    );
    let svg = parse_svg(&std::fs::read_to_string(env.path("t.svg")).unwrap());
    // True scale: the page is as many millimetres as its user units.
    assert_eq!(svg.width, format!("{}mm", svg.view_box[2]));
    assert_eq!(svg.height, format!("{}mm", svg.view_box[3]));
    let r = 85.0;
    let lens = svg
        .lines
        .iter()
        .find(|l| l.class == "lens")
        .expect("the lens' height is marked");
    assert_eq!(lens.y1, lens.y2);
    let rings: Vec<&Line> = svg.lines.iter().filter(|l| l.class == "ring").collect();
    let columns: Vec<&Line> = svg.lines.iter().filter(|l| l.class == "column").collect();
    assert_eq!(rings.len(), 9);
    assert_eq!(columns.len(), 24);
    let left = rings[0].x1;
    for ring in &rings {
        let phi = ring.angle_deg.unwrap().to_radians();
        // Horizontal, the whole circumference long, (D / 2) cot(phi) above the lens' height.
        assert_eq!(ring.y1, ring.y2);
        assert!((ring.x2 - ring.x1 - std::f64::consts::PI * 170.0).abs() < 1e-3);
        let height = lens.y1 - ring.y1;
        assert!(
            (height - r / phi.tan()).abs() < 1e-3,
            "phi {}: {height} mm",
            phi.to_degrees()
        );
    }
    let top = rings.iter().map(|l| l.y1).fold(f64::INFINITY, f64::min);
    for column in &columns {
        let theta = column.angle_deg.unwrap().to_radians();
        // Vertical, from the first ring to the lens' height, at arc length (D / 2) theta.
        assert_eq!(column.x1, column.x2);
        assert!((column.x1 - left - r * theta).abs() < 1e-3);
        assert!((column.y1 - top).abs() < 1e-3 && (column.y2 - lens.y1).abs() < 1e-3);
    }
    // A dot at every crossing, and the end cap's dot.
    assert_eq!(svg.dots, 9 * 24 + 1);
}

#[test]
fn pages_tile_the_sheet_and_the_pdf_has_them_all() {
    let env = TestEnv::new();
    let run = env
        .lut([
            "target",
            "--report-grid",
            "--diameter-mm",
            "170",
            "--phi-max",
            "100",
            "--page",
            "a4",
            "-o",
            "p.svg",
        ])
        .ok();
    assert_contains(&run.stdout, "wrote p-1.svg to p-7.svg");
    let mut segments: Vec<(f64, f64, f64)> = Vec::new();
    let mut lens_heights = Vec::new();
    let mut columns: Vec<(f64, f64)> = Vec::new();
    for k in 1..=7 {
        let svg = parse_svg(&std::fs::read_to_string(env.path(&format!("p-{k}.svg"))).unwrap());
        assert_eq!(
            (svg.width.as_str(), svg.height.as_str()),
            ("210mm", "297mm")
        );
        let Some((ox, oy)) = svg.origin else {
            assert_eq!(k, 7, "only the end cap's page is off the sheet");
            continue;
        };
        for l in &svg.lines {
            // Every line lies inside the page's margins.
            for (x, y) in [(l.x1, l.y1), (l.x2, l.y2)] {
                assert!(
                    (9.99..=200.01).contains(&x) && (9.99..=287.01).contains(&y),
                    "{x} {y}"
                );
            }
            match l.class.as_str() {
                "ring" => segments.push((l.angle_deg.unwrap(), l.y1 + oy, l.x2 - l.x1)),
                "lens" => lens_heights.push(l.y1 + oy),
                "column" => columns.push((l.angle_deg.unwrap(), l.x1 + ox)),
                _ => {}
            }
        }
    }
    // In sheet coordinates each ring is one line, pi D long in all, (D / 2) cot(phi) above
    // the lens' height (phi 100 is below it).
    let lens_y = lens_heights[0];
    assert!(lens_heights.iter().all(|y| (y - lens_y).abs() < 1e-9));
    for k in 1..=10 {
        let phi = f64::from(k) * 10.0;
        let parts: Vec<&(f64, f64, f64)> = segments.iter().filter(|s| s.0 == phi).collect();
        let length: f64 = parts.iter().map(|s| s.2).sum();
        assert!(
            (length - std::f64::consts::PI * 170.0).abs() < 1e-3,
            "phi {phi}: {length}"
        );
        for p in &parts {
            let height = lens_y - p.1;
            assert!(
                (height - 85.0 / phi.to_radians().tan()).abs() < 1e-3,
                "phi {phi}: {height}"
            );
        }
    }

    // Each column, on whichever page it falls, at arc length (D / 2) theta from the seam.
    let seam = columns.iter().find(|c| c.0 == 0.0).unwrap().1;
    assert_eq!(
        columns.len(),
        2 * 24,
        "24 columns, each on two rows of pages"
    );
    for (theta, x) in &columns {
        assert!(
            (x - seam - 85.0 * theta.to_radians()).abs() < 1e-3,
            "theta {theta}: {x}"
        );
    }

    env.lut([
        "target",
        "--report-grid",
        "--diameter-mm",
        "170",
        "--phi-max",
        "100",
        "-o",
        "t.pdf",
    ])
    .ok();
    let pdf = std::fs::read(env.path("t.pdf")).unwrap();
    assert!(pdf.starts_with(b"%PDF-"));
    let text = String::from_utf8_lossy(&pdf);
    let pages = text.lines().filter(|l| l.trim() == "/Type /Page").count();
    assert_eq!(pages, 7);
    assert!(text.lines().any(|l| l.trim() == "/Count 7"));
    // Every page is A4 in points (72 per inch).
    let boxes: Vec<Vec<f64>> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("/MediaBox ["))
        .map(|b| {
            b.trim_end_matches(']')
                .split(' ')
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(boxes.len(), 7);
    for b in &boxes {
        assert!((b[2] - 210.0 / 25.4 * 72.0).abs() < 1e-3, "{b:?}");
        assert!((b[3] - 297.0 / 25.4 * 72.0).abs() < 1e-3, "{b:?}");
    }

    let run = env
        .lut(["target", "--diameter-mm", "0", "-o", "x.pdf"])
        .failed();
    assert_contains(
        &run.stderr,
        "--diameter-mm 0: tube diameter 0 mm must be positive",
    );
    let run = env
        .lut([
            "target",
            "--diameter-mm",
            "170",
            "--phi-max",
            "180",
            "-o",
            "x.pdf",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "--phi-max 180: phi max 180 deg is outside (0, 180)",
    );
    let run = env
        .lut(["target", "--diameter-mm", "170", "-o", "x.png"])
        .failed();
    assert_contains(&run.stderr, "-o x.png: the name must end in .svg or .pdf");
    let run = env
        .lut([
            "target",
            "--diameter-mm",
            "170",
            "--page",
            "b5",
            "-o",
            "x.pdf",
        ])
        .failed();
    assert_contains(
        &run.stderr,
        "--page b5: expected a4, a3, letter or WIDTHxHEIGHT",
    );
}
