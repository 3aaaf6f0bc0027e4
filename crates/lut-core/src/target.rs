//! The calibration target of METHOD.md section 1: the printed sheet that lines the inside of a
//! tube of inner diameter `D`, laid out at true scale and split over pages.
//!
//! Unrolled, the tube's wall is a sheet `pi D` wide. The ring of `phi` is the horizontal line
//! at height `h = (D / 2) cot(phi)` above the lens' projection centre (phi = 90 degrees is at
//! the centre's height; beyond 90 below it), and the column of `theta` the vertical line at arc
//! length `s = theta D / 2` from the seam (theta = 0 at the left edge, 360 at the right edge,
//! where the sheet closes on itself). The end cap carries the phi = 0 dot on the axis.
//!
//! [`Target::pages`] gives drawings in millimetres, page by page (x right, y down from the
//! page's top-left corner), as plain data: the command-line tool writes them as SVG and PDF.
//! [`Target::sheet_items`] and [`Target::cap_items`] give the same drawing unpaged, in sheet and
//! cap coordinates, for [`crate::rig`] to photograph.
//!
//! The sheet has two layouts ([`Layout`]). The report's plain grid is read by hand. The dot
//! layout is what [`crate::measure`] finds in a photo: each crossing is a dot that every lens sees
//! as a small round spot (an angular circle of [`DOT_RADIUS_RAD`] seen from the projection
//! centre, so a tall ellipse-like outline near the far rings), the lines stop short of the dots so
//! that each dot stands alone, the dots of the theta = 0 column are larger, and one more dot in
//! the cell after it (between the first two rings) tells the direction theta grows in.

use crate::error::{Error, Parameter, Result};

/// Millimetres per inch, for formats that count in points.
pub const MM_PER_INCH: f64 = 25.4;

/// What the sheet shows and how it is paged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetOptions {
    /// The tube's inner diameter, millimetres.
    pub diameter_mm: f64,
    /// Step between rings, degrees: rings at phi = step, 2 step, ... up to `phi_max_deg`.
    pub phi_step_deg: f64,
    /// Step between columns, degrees: columns at theta = 0, step, ... below 360.
    pub theta_step_deg: f64,
    /// The last ring, degrees (below 180; over 90 for a lens that sees more than a hemisphere).
    pub phi_max_deg: f64,
    /// Page width and height, millimetres (A4 portrait: 210 x 297).
    pub page_mm: (f64, f64),
    /// The unprinted border of each page, millimetres.
    pub margin_mm: f64,
    /// What the sheet is drawn for.
    pub layout: Layout,
}

/// What the sheet is drawn for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// For [`crate::measure`]: a dot of angular radius [`DOT_RADIUS_RAD`] on every crossing,
    /// larger ones ([`MARKED_DOT_SCALE`]) on the theta = 0 column, the direction dot, lines that
    /// stop short of the dots and an end-cap dot of the same angular size.
    #[default]
    Dots,
    /// The report's plain grid, read by hand: 0.3 mm lines with a 0.8 mm dot on every crossing.
    Report,
}

/// The angular radius of the dot layout's dots, radians, seen from the projection centre.
pub const DOT_RADIUS_RAD: f64 = 0.01;
/// How much larger (in radius) the dots of the theta = 0 column are.
pub const MARKED_DOT_SCALE: f64 = 1.6;
/// The dot layout's line width, mm: thin beside the dots, so that no bit of line looks like one.
const DOTS_LINE_MM: f64 = 0.2;
/// The least angle between neighbouring dots of the dot layout, radians: a marked dot, a plain
/// one and room between them for blur.
pub const MIN_DOT_SPACING_RAD: f64 = 4.0 * DOT_RADIUS_RAD;
/// How far the lines stop from a dot's centre, in units of the dot's own radius.
const LINE_GAP: f64 = 2.5;
/// Vertices of a dot's outline.
const DOT_VERTICES: usize = 48;

impl Default for TargetOptions {
    fn default() -> Self {
        TargetOptions {
            diameter_mm: 170.0,
            phi_step_deg: 10.0,
            theta_step_deg: 15.0,
            phi_max_deg: 90.0,
            page_mm: (210.0, 297.0),
            margin_mm: 10.0,
            layout: Layout::Dots,
        }
    }
}

/// One drawing element, millimetres on its page.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TargetItem {
    /// A straight line.
    Line {
        /// Start `(x, y)`.
        from: (f64, f64),
        /// End `(x, y)`.
        to: (f64, f64),
        /// Stroke width.
        width_mm: f64,
        /// Dashed (the lens' height, the cut frame) or solid.
        dashed: bool,
        /// What the line is.
        role: LineRole,
    },
    /// A circle, filled or outlined.
    Circle {
        /// Centre `(x, y)`.
        centre: (f64, f64),
        /// Radius.
        radius_mm: f64,
        /// Filled (a dot) or outlined.
        filled: bool,
    },
    /// A filled polygon (a dot of the dot layout).
    Polygon {
        /// The vertices `(x, y)`, in order.
        points: Vec<(f64, f64)>,
    },
    /// A label, its baseline starting at `at` (or centred on it).
    Text {
        /// Anchor point.
        at: (f64, f64),
        /// Font size (the height of the em square).
        size_mm: f64,
        /// Centred on `at` instead of starting there.
        centred: bool,
        /// The words.
        text: String,
    },
}

/// What a line of the target is.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum LineRole {
    /// The ring of this phi, degrees.
    Ring(f64),
    /// The column of this theta, degrees.
    Column(f64),
    /// The height of the lens' projection centre.
    Lens,
    /// The frame to cut along, a scale bar, other marks.
    Mark,
}

/// One page of the target.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetPage {
    /// Page width, millimetres.
    pub width_mm: f64,
    /// Page height, millimetres.
    pub height_mm: f64,
    /// Where the page's origin lies on the unrolled sheet: the sheet point `(s, y)` (arc
    /// length from the seam, depth below the sheet's top edge) that is drawn at the page's
    /// `(0, 0)`; `None` for the end cap's page.
    pub sheet_origin_mm: Option<(f64, f64)>,
    /// The drawing.
    pub items: Vec<TargetItem>,
}

/// The target for a tube: its rings, columns and pages.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    options: TargetOptions,
}

impl Target {
    /// Checks the options: a positive diameter, steps that give at least one ring and two
    /// columns, `phi_max` in (0, 180), a page larger than twice its margin (and at least
    /// 50 mm of drawing each way) and no more than 10,000 pages.
    pub fn new(options: TargetOptions) -> Result<Self> {
        let o = options;
        let bad = |parameter, m: String| Err(Error::parameter(parameter, m));
        if !(o.diameter_mm > 0.0 && o.diameter_mm.is_finite()) {
            return bad(
                Parameter::TubeDiameter,
                format!("tube diameter {} mm must be positive", o.diameter_mm),
            );
        }
        if !(o.phi_max_deg > 0.0 && o.phi_max_deg < 180.0) {
            return bad(
                Parameter::LastRing,
                format!("phi max {} deg is outside (0, 180)", o.phi_max_deg),
            );
        }
        if !(o.phi_step_deg > 0.0 && o.phi_step_deg <= o.phi_max_deg) {
            return bad(
                Parameter::PhiStep,
                format!(
                    "phi step {} deg must be positive and at most phi max {} deg",
                    o.phi_step_deg, o.phi_max_deg
                ),
            );
        }
        if !(o.theta_step_deg > 0.0 && o.theta_step_deg <= 180.0) {
            return bad(
                Parameter::ThetaStep,
                format!("theta step {} deg is outside (0, 180]", o.theta_step_deg),
            );
        }
        let rings = o.phi_max_deg / o.phi_step_deg;
        let columns = 360.0 / o.theta_step_deg;
        if rings > MAX_LINES || columns > MAX_LINES {
            let step = if rings > MAX_LINES {
                Parameter::PhiStep
            } else {
                Parameter::ThetaStep
            };
            return bad(
                step,
                format!(
                    "a phi step of {} deg and a theta step of {} deg make {rings:.0} rings and \
                 {columns:.0} columns: at most {MAX_LINES} of each",
                    o.phi_step_deg, o.theta_step_deg
                ),
            );
        }
        if o.layout == Layout::Dots {
            Self::check_dots(&o)?;
        }
        let (w, h) = o.page_mm;
        if !(o.margin_mm >= 0.0 && o.margin_mm.is_finite()) {
            return bad(
                Parameter::Page,
                format!("margin {} mm must be 0 or more", o.margin_mm),
            );
        }
        let drawable = w - 2.0 * o.margin_mm >= 50.0 && h - 2.0 * o.margin_mm >= 50.0;
        if !(drawable && w.is_finite() && h.is_finite()) {
            return bad(
                Parameter::Page,
                format!(
                    "page {w} x {h} mm with margin {} mm leaves less than 50 x 50 mm to draw on",
                    o.margin_mm
                ),
            );
        }
        let target = Target { options };
        let (cols, rows) = target.tiles();
        if cols.saturating_mul(rows) > 10_000 {
            return bad(
                Parameter::Page,
                format!(
                    "the sheet needs {} pages of {w} x {h} mm: more than 10000",
                    cols * rows
                ),
            );
        }
        Ok(target)
    }

    /// The dot layout's own limits: columns that divide the circle evenly (at least three), and
    /// dots far enough apart to stand alone in a photo ([`MIN_DOT_SPACING_RAD`]) along the first
    /// ring and between rings.
    fn check_dots(o: &TargetOptions) -> Result<()> {
        let columns = 360.0 / o.theta_step_deg;
        if (columns - columns.round()).abs() > 1e-9 * columns || columns.round() < 3.0 {
            return Err(Error::parameter(
                Parameter::ThetaStep,
                format!(
                    "theta step {} deg does not divide 360 into 3 or more equal parts: the dot \
                     layout needs evenly spaced columns (the report's grid takes any step)",
                    o.theta_step_deg
                ),
            ));
        }
        let around = o.phi_step_deg.to_radians().sin() * o.theta_step_deg.to_radians();
        if around < MIN_DOT_SPACING_RAD {
            return Err(Error::parameter(
                Parameter::ThetaStep,
                format!(
                    "the first ring's dots would be {:.2} deg apart (phi {} deg, theta step {} \
                     deg), closer than the {:.2} deg the dot layout needs: use a larger theta \
                     step or phi step",
                    around.to_degrees(),
                    o.phi_step_deg,
                    o.theta_step_deg,
                    MIN_DOT_SPACING_RAD.to_degrees()
                ),
            ));
        }
        if o.phi_step_deg.to_radians() < MIN_DOT_SPACING_RAD {
            return Err(Error::parameter(
                Parameter::PhiStep,
                format!(
                    "phi step {} deg: the dot layout's rings need to be at least {:.2} deg apart",
                    o.phi_step_deg,
                    MIN_DOT_SPACING_RAD.to_degrees()
                ),
            ));
        }
        Ok(())
    }

    /// The options.
    pub fn options(&self) -> &TargetOptions {
        &self.options
    }

    /// The rings' phi, degrees, in order (phi = step, 2 step, ... up to phi max).
    pub fn rings_deg(&self) -> Vec<f64> {
        let o = &self.options;
        let n = (o.phi_max_deg / o.phi_step_deg + 1e-9).floor() as usize;
        (1..=n).map(|k| k as f64 * o.phi_step_deg).collect()
    }

    /// The columns' theta, degrees (0, step, ... below 360).
    pub fn columns_deg(&self) -> Vec<f64> {
        let step = self.options.theta_step_deg;
        let n = (360.0 / step - 1e-9).ceil() as usize;
        (0..n).map(|k| k as f64 * step).collect()
    }

    /// Height of the ring of `phi_deg` above the projection centre: `(D / 2) cot(phi)`, mm.
    pub fn ring_height_mm(&self, phi_deg: f64) -> f64 {
        self.options.diameter_mm / 2.0 / phi_deg.to_radians().tan()
    }

    /// Arc length of the column of `theta_deg` from the seam: `theta D / 2`, mm.
    pub fn column_arc_mm(&self, theta_deg: f64) -> f64 {
        theta_deg.to_radians() * self.options.diameter_mm / 2.0
    }

    /// The unrolled sheet's width (`pi D`) and height, mm. It reaches from the first ring
    /// down to the lens' height or the last ring, whichever is lower, with a band above and
    /// below for labels (10 mm, more where the dot layout's dots reach further).
    pub fn sheet_mm(&self) -> (f64, f64) {
        let (top, bottom) = self.height_range_mm();
        let (band_top, band_bottom) = self.bands_mm();
        (
            std::f64::consts::PI * self.options.diameter_mm,
            top - bottom + band_top + band_bottom,
        )
    }

    /// Heights above the projection centre of the first ring and of the lowest line.
    fn height_range_mm(&self) -> (f64, f64) {
        let rings = self.rings_deg();
        let top = self.ring_height_mm(rings[0]);
        let last = self.ring_height_mm(*rings.last().expect("at least one ring"));
        (top, last.min(0.0))
    }

    /// The bands above the first ring and below the lowest line, mm: 10 mm, or room for the
    /// dots (the theta = 0 column's reach furthest) and 8 mm for the labels.
    fn bands_mm(&self) -> (f64, f64) {
        if self.options.layout == Layout::Report {
            return (SHEET_BAND_MM, SHEET_BAND_MM);
        }
        let rings = self.rings_deg();
        let reach = MARKED_DOT_SCALE * DOT_RADIUS_RAD;
        let first = rings[0].to_radians();
        let last = rings.last().expect("at least one ring").to_radians();
        let height = |phi: f64| self.options.diameter_mm / 2.0 / phi.tan();
        let above = height(first - reach) - height(first);
        let below = height(last) - height(last + reach);
        let (_, bottom) = self.height_range_mm();
        let below = below - (height(last) - bottom);
        (
            SHEET_BAND_MM.max(above + 8.0),
            SHEET_BAND_MM.max(below + 8.0),
        )
    }

    /// The depth below the sheet's top edge of a height above the projection centre, mm.
    pub fn sheet_y_mm(&self, height_mm: f64) -> f64 {
        self.height_range_mm().0 + self.bands_mm().0 - height_mm
    }

    /// The height above the projection centre of the sheet's top edge, mm: where the end cap
    /// closes the tube.
    pub fn cap_height_mm(&self) -> f64 {
        self.height_range_mm().0 + self.bands_mm().0
    }

    /// The crossing that marks theta's direction in the dot layout, `(phi, theta)` degrees:
    /// halfway between the first two rings and between the columns theta = 0 and theta = step.
    /// `None` in the report's layout or with a single ring.
    pub fn direction_dot_deg(&self) -> Option<(f64, f64)> {
        let rings = self.rings_deg();
        (self.options.layout == Layout::Dots && rings.len() >= 2).then(|| {
            (
                (rings[0] + rings[1]) / 2.0,
                self.options.theta_step_deg / 2.0,
            )
        })
    }

    /// The angular radius, radians, of the dot-layout dot on the column of `theta_deg`.
    pub fn dot_radius_rad(&self, theta_deg: f64) -> f64 {
        if theta_deg == 0.0 {
            MARKED_DOT_SCALE * DOT_RADIUS_RAD
        } else {
            DOT_RADIUS_RAD
        }
    }

    /// The outline on the sheet `(s, y)` of the dot centred on the ray `(phi, theta)` degrees
    /// with angular radius `radius_rad`: the wall points whose rays from the projection centre
    /// are `radius_rad` from the dot's ray. `s` runs past the sheet's edges for a dot on the
    /// seam.
    fn dot_outline(&self, phi_deg: f64, theta_deg: f64, radius_rad: f64) -> Vec<(f64, f64)> {
        let (phi, theta) = (phi_deg.to_radians(), theta_deg.to_radians());
        let r = self.options.diameter_mm / 2.0;
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        // Camera axes (x right, y down, z along the tube): the ray, d/dphi and d/dtheta.
        let u = [sp * ct, -sp * st, cp];
        let e_phi = [cp * ct, -cp * st, -sp];
        let e_theta = [-st, -ct, 0.0];
        let (sa, ca) = radius_rad.sin_cos();
        (0..DOT_VERTICES)
            .map(|k| {
                let (sk, ck) = (std::f64::consts::TAU * k as f64 / DOT_VERTICES as f64).sin_cos();
                let v: Vec<f64> = (0..3)
                    .map(|i| ca * u[i] + sa * (ck * e_phi[i] + sk * e_theta[i]))
                    .collect();
                let sideways = v[0].hypot(v[1]);
                let azimuth = (-v[1]).atan2(v[0]);
                // Unwrapped next to the dot's own theta.
                let turn = ((azimuth - theta) / std::f64::consts::TAU).round();
                let azimuth = azimuth - turn * std::f64::consts::TAU;
                (azimuth * r, self.sheet_y_mm(r * v[2] / sideways))
            })
            .collect()
    }

    /// How many pages across and down the sheet takes.
    fn tiles(&self) -> (usize, usize) {
        let (w, h) = self.sheet_mm();
        let (aw, ah) = self.drawable_mm();
        (
            (w / aw - 1e-9).ceil() as usize,
            (h / ah - 1e-9).ceil() as usize,
        )
    }

    /// The part of a page that is drawn on, mm.
    fn drawable_mm(&self) -> (f64, f64) {
        let o = &self.options;
        (
            o.page_mm.0 - 2.0 * o.margin_mm,
            o.page_mm.1 - 2.0 * o.margin_mm - FOOTER_MM,
        )
    }

    /// The pages: the sheet in tiles, row by row from the top left, then the end cap.
    pub fn pages(&self) -> Vec<TargetPage> {
        let (cols, rows) = self.tiles();
        let total = cols * rows + 1;
        let mut pages = Vec::with_capacity(total);
        for row in 0..rows {
            for col in 0..cols {
                pages.push(self.tile(col, row, (cols, rows), pages.len() + 1, total));
            }
        }
        pages.push(self.end_cap(total));
        pages
    }

    fn tile(
        &self,
        col: usize,
        row: usize,
        tiles: (usize, usize),
        number: usize,
        total: usize,
    ) -> TargetPage {
        let o = &self.options;
        let (aw, ah) = self.drawable_mm();
        let (sheet_w, sheet_h) = self.sheet_mm();
        let x0 = col as f64 * aw;
        let y0 = row as f64 * ah;
        let region = (x0, y0, (x0 + aw).min(sheet_w), (y0 + ah).min(sheet_h));
        let mut items = Vec::new();
        self.sheet_part(region, (o.margin_mm, o.margin_mm), &mut items);
        self.footer(
            &mut items,
            o.page_mm.1,
            format!(
                "page {number} of {total}: sheet row {} of {}, column {} of {}; cut along the \
                 dashed frame",
                row + 1,
                tiles.1,
                col + 1,
                tiles.0
            ),
        );
        TargetPage {
            width_mm: o.page_mm.0,
            height_mm: o.page_mm.1,
            sheet_origin_mm: Some((x0 - o.margin_mm, y0 - o.margin_mm)),
            items,
        }
    }

    /// The whole sheet on one page of its own size, the end cap beside it (for a plotter or
    /// a print shop); [`TargetOptions::page_mm`] is not used.
    pub fn whole_sheet(&self) -> TargetPage {
        let o = &self.options;
        let m = o.margin_mm;
        let (sheet_w, sheet_h) = self.sheet_mm();
        let d = o.diameter_mm;
        let width = sheet_w + 3.0 * m + d;
        let height = sheet_h.max(d) + 2.0 * m + FOOTER_MM;
        let mut items = Vec::new();
        self.sheet_part((0.0, 0.0, sheet_w, sheet_h), (m, m), &mut items);
        items.extend(self.cap_items_at((2.0 * m + sheet_w + d / 2.0, m + d / 2.0)));
        self.footer(
            &mut items,
            height,
            "the whole sheet (left; cut along the dashed frame) and the end cap (right)".into(),
        );
        TargetPage {
            width_mm: width,
            height_mm: height,
            sheet_origin_mm: Some((-m, -m)),
            items,
        }
    }

    /// The whole sheet unpaged, in sheet coordinates: `(s, y)`, the arc length from the seam
    /// and the depth below the sheet's top edge, mm (see [`Target::sheet_y_mm`]).
    pub fn sheet_items(&self) -> Vec<TargetItem> {
        let (w, h) = self.sheet_mm();
        let mut items = Vec::new();
        self.sheet_part((0.0, 0.0, w, h), (0.0, 0.0), &mut items);
        items
    }

    /// The end cap's drawing about its centre (the tube's axis), mm.
    pub fn cap_items(&self) -> Vec<TargetItem> {
        self.cap_items_at((0.0, 0.0))
    }

    /// Draws the part `(x0, y0, x1, y1)` of the sheet (arc length, depth) with its top-left
    /// corner at `corner` on the page: its cut frame, the rings, the lens' height, the columns
    /// with their crossings, and the seam's note.
    fn sheet_part(
        &self,
        region: (f64, f64, f64, f64),
        corner: (f64, f64),
        items: &mut Vec<TargetItem>,
    ) {
        let mut part = SheetPart {
            target: self,
            region,
            corner,
            items,
        };
        part.cut_frame();
        part.rings();
        part.lens_height();
        part.columns();
        part.dots();
        part.seam();
    }

    /// The page's note, the title and a 50 mm scale bar (to check the print's scale), along
    /// the bottom margin.
    fn footer(&self, items: &mut Vec<TargetItem>, page_height_mm: f64, note: String) {
        let o = &self.options;
        let y = page_height_mm - o.margin_mm - 2.0;
        let x = o.margin_mm;
        items.push(TargetItem::Line {
            from: (x, y),
            to: (x + SCALE_BAR_MM, y),
            width_mm: 0.5,
            dashed: false,
            role: LineRole::Mark,
        });
        for end in [x, x + SCALE_BAR_MM] {
            items.push(TargetItem::Line {
                from: (end, y - 1.5),
                to: (end, y + 1.5),
                width_mm: 0.3,
                dashed: false,
                role: LineRole::Mark,
            });
        }
        let mut text = |at, text| {
            items.push(TargetItem::Text {
                at,
                size_mm: 3.0,
                centred: false,
                text,
            })
        };
        text(
            (x + SCALE_BAR_MM + 3.0, y + 1.0),
            format!("{SCALE_BAR_MM} mm: print at 100 % (no fit to page)"),
        );
        text(
            (x, y - 5.0),
            format!(
                "fisheye-lut target: tube D = {} mm, rings every {} deg to {} deg, columns every \
                 {} deg",
                fmt_deg(o.diameter_mm),
                fmt_deg(o.phi_step_deg),
                fmt_deg(o.phi_max_deg),
                fmt_deg(o.theta_step_deg)
            ),
        );
        text((x, y - 10.0), note);
    }

    /// The end cap: a disc of diameter `D` with the phi = 0 dot at its centre.
    fn end_cap(&self, total: usize) -> TargetPage {
        let o = &self.options;
        let (aw, ah) = self.drawable_mm();
        let centre = (o.margin_mm + aw / 2.0, o.margin_mm + ah / 2.0);
        let mut items = self.cap_items_at(centre);
        if o.diameter_mm > aw.min(ah) {
            items.push(TargetItem::Text {
                at: (centre.0, centre.1 + 8.0),
                size_mm: 3.0,
                centred: true,
                text: format!(
                    "the cap's {} mm circle is larger than the page",
                    fmt_deg(o.diameter_mm)
                ),
            });
        }
        self.footer(
            &mut items,
            o.page_mm.1,
            format!(
                "page {total} of {total}: the end cap; the dot goes on the tube's axis, facing \
                 the lens"
            ),
        );
        TargetPage {
            width_mm: o.page_mm.0,
            height_mm: o.page_mm.1,
            sheet_origin_mm: None,
            items,
        }
    }

    /// The end cap's circle, dot and label about `centre`. The dot layout's dot has the
    /// angular radius [`DOT_RADIUS_RAD`] seen from the projection centre with the cap at the
    /// sheet's top edge.
    fn cap_items_at(&self, centre: (f64, f64)) -> Vec<TargetItem> {
        let dot_mm = match self.options.layout {
            Layout::Dots => self.cap_height_mm() * DOT_RADIUS_RAD.tan(),
            Layout::Report => 1.5,
        };
        vec![
            TargetItem::Circle {
                centre,
                radius_mm: self.options.diameter_mm / 2.0,
                filled: false,
            },
            TargetItem::Circle {
                centre,
                radius_mm: dot_mm,
                filled: true,
            },
            TargetItem::Text {
                // Above the dot.
                at: (centre.0, centre.1 - 4.5 - dot_mm.max(1.5)),
                size_mm: 3.0,
                centred: true,
                text: "end cap, phi 0: the lens axis".into(),
            },
        ]
    }
}

/// The most rings, and the most columns, a sheet may have (a tenth of a degree apart round the
/// tube; the report's sheet has 9 and 24).
const MAX_LINES: f64 = 3600.0;

/// Room above the first ring and below the lowest line, for labels, mm (at least).
const SHEET_BAND_MM: f64 = 10.0;
/// Room at the bottom of each page for the footer, mm.
const FOOTER_MM: f64 = 16.0;
/// The scale bar's length, mm.
const SCALE_BAR_MM: f64 = 50.0;

/// A number of degrees or millimetres without needless decimals.
fn fmt_deg(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    if r.fract() == 0.0 {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

/// One part of the sheet being drawn onto a page (see [`Target::sheet_part`]).
struct SheetPart<'a> {
    target: &'a Target,
    /// `(x0, y0, x1, y1)` of the sheet: arc length and depth, millimetres.
    region: (f64, f64, f64, f64),
    /// Where the region's top-left corner lies on the page, mm.
    corner: (f64, f64),
    items: &'a mut Vec<TargetItem>,
}

impl SheetPart<'_> {
    /// Sheet `(s, y)` -> page `(x, y)`.
    fn at(&self, s: f64, y: f64) -> (f64, f64) {
        (
            self.corner.0 + s - self.region.0,
            self.corner.1 + y - self.region.1,
        )
    }

    fn inside_s(&self, s: f64) -> bool {
        s >= self.region.0 - 1e-9 && s <= self.region.2 + 1e-9
    }

    fn inside_y(&self, y: f64) -> bool {
        y >= self.region.1 - 1e-9 && y <= self.region.3 + 1e-9
    }

    fn dots_layout(&self) -> bool {
        self.target.options.layout == Layout::Dots
    }

    /// The rings' and columns' width, mm.
    fn line_mm(&self) -> f64 {
        if self.dots_layout() {
            DOTS_LINE_MM
        } else {
            0.3
        }
    }

    fn line(
        &mut self,
        from: (f64, f64),
        to: (f64, f64),
        width_mm: f64,
        dashed: bool,
        role: LineRole,
    ) {
        self.items.push(TargetItem::Line {
            from,
            to,
            width_mm,
            dashed,
            role,
        });
    }

    fn text(&mut self, at: (f64, f64), size_mm: f64, centred: bool, text: String) {
        self.items.push(TargetItem::Text {
            at,
            size_mm,
            centred,
            text,
        });
    }

    /// The cut frame: the edge of this part of the sheet.
    fn cut_frame(&mut self) {
        let (x0, y0, x1, y1) = self.region;
        let corners = [
            self.at(x0, y0),
            self.at(x1, y0),
            self.at(x1, y1),
            self.at(x0, y1),
        ];
        for k in 0..4 {
            self.line(corners[k], corners[(k + 1) % 4], 0.1, true, LineRole::Mark);
        }
    }

    /// A horizontal line at depth `y` across the part, broken (in the dot layout) where it
    /// passes the dots of the ring of `phi_deg`.
    fn ring_line(&mut self, y: f64, phi_deg: f64, dashed: bool, role: LineRole) {
        let (x0, _, x1, _) = self.region;
        let mut spans = vec![(x0, x1)];
        if self.dots_layout() {
            let t = self.target;
            let r = t.options.diameter_mm / 2.0;
            let sin_phi = phi_deg.to_radians().sin();
            let columns = t.columns_deg();
            let mut gaps: Vec<(f64, f64)> = columns
                .iter()
                .chain(std::iter::once(&360.0))
                .map(|&theta| {
                    let half = LINE_GAP * t.dot_radius_rad(theta % 360.0) * r / sin_phi;
                    let s = t.column_arc_mm(theta);
                    (s - half, s + half)
                })
                .collect();
            gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
            spans = between(&gaps, x0, x1);
        }
        let width = self.line_mm();
        for (a, b) in spans {
            self.line(self.at(a, y), self.at(b, y), width, dashed, role);
        }
    }

    /// Every ring in the part, labelled at the part's left edge (the report's layout) and a
    /// quarter-turn apart.
    fn rings(&mut self) {
        let t = self.target;
        let (x0, _, x1, _) = self.region;
        let half_step = 0.5 * t.column_arc_mm(t.options.theta_step_deg);
        let left_label = !self.dots_layout();
        for phi in t.rings_deg() {
            let y = t.sheet_y_mm(t.ring_height_mm(phi));
            if !self.inside_y(y) {
                continue;
            }
            self.ring_line(y, phi, false, LineRole::Ring(phi));
            let label = format!("phi {}", fmt_deg(phi));
            let quarter = (0..4).map(|q| t.column_arc_mm(90.0 * f64::from(q)) + half_step);
            let left = left_label.then_some(x0);
            for s in left.into_iter().chain(quarter) {
                if self.inside_s(s) && (s == x0 || s - x0 > 25.0) && x1 - s > 20.0 {
                    let (px, py) = self.at(s, y);
                    if left_label {
                        self.text((px + 1.0, py - 1.0), 3.0, false, label.clone());
                    } else {
                        // Centred between two columns' dots.
                        self.text((px, py + 1.0), 3.0, true, label.clone());
                    }
                }
            }
        }
    }

    /// The height of the lens' projection centre, dashed, if it falls in the part.
    fn lens_height(&mut self) {
        let (x0, _, _, _) = self.region;
        let lens_y = self.target.sheet_y_mm(0.0);
        if self.inside_y(lens_y) {
            self.ring_line(lens_y, 90.0, true, LineRole::Lens);
            let (px, py) = self.at(x0, lens_y);
            self.text(
                (px + 1.0, py + 4.0),
                3.0,
                false,
                "lens projection centre height".into(),
            );
        }
    }

    /// Every column in the part, over the grid's depth (broken at the dots in the dot layout),
    /// labelled above and below it, with the grid's crossings on it as dots in the report's
    /// layout.
    fn columns(&mut self) {
        let t = self.target;
        let (_, y0, _, y1) = self.region;
        let (top_h, bottom_h) = t.height_range_mm();
        let (grid_top, grid_bottom) = (t.sheet_y_mm(top_h), t.sheet_y_mm(bottom_h));
        let (band_top, band_bottom) = t.bands_mm();
        let (gy0, gy1) = (grid_top.max(y0), grid_bottom.min(y1));
        let rings = t.rings_deg();
        for theta in t.columns_deg() {
            let s = t.column_arc_mm(theta);
            if !(self.inside_s(s) && gy0 < gy1) {
                continue;
            }
            let spans = if self.dots_layout() {
                let gap = LINE_GAP * t.dot_radius_rad(theta);
                let gaps: Vec<(f64, f64)> = rings
                    .iter()
                    .map(|&phi| {
                        let phi = phi.to_radians();
                        let y = |p: f64| t.sheet_y_mm(t.ring_height_mm(p.to_degrees()));
                        (y(phi - gap), y(phi + gap))
                    })
                    .collect();
                between(&gaps, gy0, gy1)
            } else {
                vec![(gy0, gy1)]
            };
            let width = self.line_mm();
            for (a, b) in spans {
                self.line(
                    self.at(s, a),
                    self.at(s, b),
                    width,
                    false,
                    LineRole::Column(theta),
                );
            }
            for y in [grid_top - band_top + 7.0, grid_bottom + band_bottom - 1.0] {
                if y >= y0 && y <= y1 {
                    self.text(
                        self.at(s, y),
                        3.0,
                        true,
                        format!("theta {}", fmt_deg(theta)),
                    );
                }
            }
            if !self.dots_layout() {
                for &phi in &rings {
                    let y = t.sheet_y_mm(t.ring_height_mm(phi));
                    if self.inside_y(y) {
                        let centre = self.at(s, y);
                        self.items.push(TargetItem::Circle {
                            centre,
                            radius_mm: 0.8,
                            filled: true,
                        });
                    }
                }
            }
        }
    }

    /// The dot layout's dots: one on every crossing and the direction dot, each clipped to the
    /// part (a dot on the seam is drawn in two halves, one at each edge of the sheet).
    fn dots(&mut self) {
        if !self.dots_layout() {
            return;
        }
        let t = self.target;
        let sheet_w = t.sheet_mm().0;
        let mut dots: Vec<(f64, f64, f64)> = t
            .rings_deg()
            .into_iter()
            .flat_map(|phi| {
                t.columns_deg()
                    .into_iter()
                    .map(move |theta| (phi, theta, t.dot_radius_rad(theta)))
            })
            .collect();
        dots.extend(
            t.direction_dot_deg()
                .map(|(phi, theta)| (phi, theta, DOT_RADIUS_RAD)),
        );
        for (phi, theta, radius) in dots {
            let outline = t.dot_outline(phi, theta, radius);
            for shift in [-sheet_w, 0.0, sheet_w] {
                let moved: Vec<(f64, f64)> = outline.iter().map(|&(s, y)| (s + shift, y)).collect();
                let clipped = clip_to(&moved, self.region);
                if clipped.len() >= 3 {
                    let points = clipped.iter().map(|&(s, y)| self.at(s, y)).collect();
                    self.items.push(TargetItem::Polygon { points });
                }
            }
        }
    }

    /// The seam: theta 360 is theta 0, where the sheet's right edge meets its left.
    fn seam(&mut self) {
        let t = self.target;
        let sheet_w = t.sheet_mm().0;
        let grid_top = t.sheet_y_mm(t.height_range_mm().0);
        let y = grid_top - t.bands_mm().0 + 3.0;
        if self.inside_s(sheet_w) && self.inside_y(y) {
            let at = self.at(sheet_w - 30.0, y);
            self.text(at, 3.0, false, "seam: 360 = 0".into());
        }
    }
}

/// The spans of `[from, to]` outside the sorted intervals `gaps`.
fn between(gaps: &[(f64, f64)], from: f64, to: f64) -> Vec<(f64, f64)> {
    let mut spans = Vec::new();
    let mut start = from;
    for &(a, b) in gaps {
        if a > start {
            spans.push((start, a.min(to)));
        }
        start = start.max(b);
        if start >= to {
            break;
        }
    }
    if start < to {
        spans.push((start, to));
    }
    spans.retain(|(a, b)| b - a > 1e-9);
    spans
}

/// A polygon clipped to the rectangle `(x0, y0, x1, y1)` (Sutherland-Hodgman).
fn clip_to(points: &[(f64, f64)], (x0, y0, x1, y1): (f64, f64, f64, f64)) -> Vec<(f64, f64)> {
    type Edge = (fn((f64, f64)) -> f64, f64, bool);
    let edges: [Edge; 4] = [
        (|p| p.0, x0, true),
        (|p| p.0, x1, false),
        (|p| p.1, y0, true),
        (|p| p.1, y1, false),
    ];
    let mut poly = points.to_vec();
    for (coord, limit, lower) in edges {
        let inside = |p: (f64, f64)| {
            if lower {
                coord(p) >= limit
            } else {
                coord(p) <= limit
            }
        };
        let mut out = Vec::with_capacity(poly.len() + 2);
        for k in 0..poly.len() {
            let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
            let (pin, qin) = (inside(p), inside(q));
            if pin {
                out.push(p);
            }
            if pin != qin {
                let t = (limit - coord(p)) / (coord(q) - coord(p));
                out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
            }
        }
        poly = out;
        if poly.is_empty() {
            break;
        }
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_target_by_hand() {
        let t = Target::new(TargetOptions {
            layout: Layout::Report,
            ..TargetOptions::default()
        })
        .unwrap();
        assert_eq!(
            t.rings_deg(),
            (1..=9).map(|k| f64::from(k) * 10.0).collect::<Vec<_>>()
        );
        assert_eq!(t.columns_deg().len(), 24);
        // phi 45: h = D / 2 = 85 mm; phi 90: h = 0; phi 10: 85 cot 10 = 482.059 mm.
        assert!((t.ring_height_mm(45.0) - 85.0).abs() < 1e-9);
        assert!(t.ring_height_mm(90.0).abs() < 1e-9);
        assert!((t.ring_height_mm(10.0) - 482.059).abs() < 1e-3);
        // theta 90 is a quarter of the circumference.
        assert!((t.column_arc_mm(90.0) - std::f64::consts::PI * 170.0 / 4.0).abs() < 1e-9);
        // 534 mm x (482 + 20) mm on A4 drawing areas of 190 x 261 mm: 3 x 2 pages and the cap.
        let (w, h) = t.sheet_mm();
        assert!(
            (w - 534.07).abs() < 0.01 && (h - 502.059).abs() < 1e-3,
            "{w} {h}"
        );
        assert_eq!(t.pages().len(), 7);
    }

    #[test]
    fn the_dot_layout() {
        let t = Target::new(TargetOptions::default()).unwrap();
        let items = t.sheet_items();
        let polygons: Vec<&Vec<(f64, f64)>> = items
            .iter()
            .filter_map(|i| match i {
                TargetItem::Polygon { points } => Some(points),
                _ => None,
            })
            .collect();
        // 9 x 24 crossings, the direction dot, and the theta = 0 column's dots in two halves.
        assert_eq!(polygons.len(), 9 * 24 + 1 + 9);
        let r = t.options().diameter_mm / 2.0;
        // Sheet (s, y) -> the ray from the projection centre.
        let ray = |(s, y): (f64, f64)| {
            let h = t.sheet_y_mm(0.0) - y;
            crate::ray::Ray::from_radians(r.atan2(h), s / r).direction()
        };
        let angle = |a: nalgebra::Vector3<f64>, b: nalgebra::Vector3<f64>| a.angle(&b);
        // Each whole dot's outline is its angular radius from the crossing's ray.
        let dot = |phi: f64, theta: f64| crate::ray::Ray::from_degrees(phi, theta).direction();
        let (s40, y40) = (t.column_arc_mm(30.0), t.sheet_y_mm(t.ring_height_mm(40.0)));
        let found = polygons
            .iter()
            .find(|p| {
                let (cx, cy) = (
                    p.iter().map(|q| q.0).sum::<f64>() / p.len() as f64,
                    p.iter().map(|q| q.1).sum::<f64>() / p.len() as f64,
                );
                (cx - s40).abs() < 2.0 && (cy - y40).abs() < 5.0
            })
            .expect("the dot of (40, 30)");
        for &q in found.iter() {
            assert!((angle(ray(q), dot(40.0, 30.0)) - DOT_RADIUS_RAD).abs() < 1e-9);
        }
        // No line comes nearer a crossing than the gap, in angle.
        for item in &items {
            let TargetItem::Line { from, to, role, .. } = item else {
                continue;
            };
            if !matches!(
                role,
                LineRole::Ring(_) | LineRole::Column(_) | LineRole::Lens
            ) {
                continue;
            }
            for k in 0..=50 {
                let f = f64::from(k) / 50.0;
                let p = (from.0 + f * (to.0 - from.0), from.1 + f * (to.1 - from.1));
                for phi in t.rings_deg() {
                    for theta in t.columns_deg() {
                        let gap = LINE_GAP * t.dot_radius_rad(theta);
                        assert!(angle(ray(p), dot(phi, theta)) > 0.99 * gap, "{item:?}");
                    }
                }
            }
        }
        assert_eq!(t.direction_dot_deg(), Some((15.0, 7.5)));
    }

    #[test]
    fn bad_options() {
        let with = |f: fn(&mut TargetOptions)| {
            let mut o = TargetOptions::default();
            f(&mut o);
            Target::new(o).unwrap_err().to_string()
        };
        assert!(with(|o| o.diameter_mm = 0.0).contains("must be positive"));
        assert!(with(|o| o.phi_max_deg = 180.0).contains("outside (0, 180)"));
        assert!(with(|o| o.page_mm = (60.0, 60.0)).contains("less than 50 x 50"));
        assert!(with(|o| o.diameter_mm = 1e6).contains("more than 10000"));
        // Before the lines are counted (a theta step of 1e-9 degrees asked for 2.9 TB).
        assert!(with(|o| o.phi_step_deg = 0.001).contains("90000 rings"));
        assert!(with(|o| o.theta_step_deg = 1e-9).contains("at most 3600 of each"));
        // The dot layout's own limits; the report's grid takes them.
        assert!(with(|o| o.theta_step_deg = 25.0).contains("does not divide 360"));
        assert!(with(|o| o.theta_step_deg = 180.0).contains("does not divide 360 into 3"));
        assert!(with(|o| o.theta_step_deg = 10.0).contains("1.74 deg apart"));
        assert!(with(|o| o.phi_step_deg = 2.0).contains("closer than"));
        let report = |theta_step_deg| {
            Target::new(TargetOptions {
                theta_step_deg,
                layout: Layout::Report,
                ..TargetOptions::default()
            })
        };
        assert!(report(25.0).is_ok() && report(10.0).is_ok());
    }
}
