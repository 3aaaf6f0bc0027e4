//! Measuring a lens from one photo of the target: finding the dots of the sheet's dot layout
//! ([`crate::target::Layout::Dots`]) to a fraction of a pixel and labelling each with the ray
//! `(phi, theta)` it stands for, which gives the samples a table is built from.
//!
//! [`measure`] takes the photo as grey levels and the target's geometry. The dots are found by
//! `dots.rs` (dark, round, isolated spots against the local white of the paper), labelled by
//! `label.rs` (the cap dot, the first ring round it, the marked theta = 0 column, then the grid
//! outwards). Crossings that cannot be labelled with certainty are left out and counted.

mod dots;
pub(crate) mod failure;
mod label;

pub use dots::Photo;
pub use failure::MeasureFailure;

use crate::error::Result;
use crate::ray::Ray;
use crate::samples::{ImageSize, Sample, Samples};
use crate::target::{DOT_RADIUS_RAD, Layout, Target};
use nalgebra::Point2;

/// What a found dot was taken for.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum DotLabel {
    /// The end cap's dot, phi = 0.
    Cap,
    /// The crossing of this ray.
    Crossing(Ray),
    /// The dot that marks theta's direction.
    Direction,
    /// A dark round spot that is no crossing the labelling could be certain of.
    Unlabelled,
}

/// A dot found in the photo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoundDot {
    /// The centroid of its ink, pixels (METHOD.md's pixel coordinates).
    pub centre: Point2<f64>,
    /// The radius of a disc of its area, pixels.
    pub radius_px: f64,
    /// What it was taken for.
    pub label: DotLabel,
}

/// The samples measured from a photo, and what was found on the way.
#[derive(Debug, Clone)]
pub struct Measurement {
    /// The cap dot and every labelled crossing, with the photo's size.
    pub samples: Samples,
    /// Every dot found, labelled or not.
    pub dots: Vec<FoundDot>,
    /// Crossings whose dot would lie whole on the paper the photo shows (inside the lens'
    /// image circle and the frame, clear of the black round the picture) but where no dot
    /// could be labelled.
    pub missing: usize,
    /// The angle of the theta = 0 column in the photo, counter-clockwise from the photo's +x
    /// axis, degrees: the rig's roll, which becomes the table's (the theta = 0 column should be
    /// set to the right of the photo, at 0).
    pub roll_deg: f64,
    /// Whether the direction dot says the sheet is seen from its back (its printed theta runs
    /// clockwise in the photo); `None` if the direction dot was not found. The samples' theta
    /// is the camera's either way: it grows counter-clockwise in the photo.
    pub mirrored: Option<bool>,
    /// The first ring's phi as its dots' size says, degrees: a check of the geometry given, not
    /// a measurement. Rendered photos of the right geometry read 1.01 to 1.04 times the truth
    /// sharp, 1.07 to 1.14 times it spoiled as a real photo (blur 0.8 px, noise, JPEG) and up
    /// to 1.28 times it blurred by 2 px with dots of 6 px radius; a blur of 2 px over dots of
    /// 3.6 px radius reads 1.53 to 1.60 times it. See [`Measurement::ring_step_doubt`].
    pub first_ring_deg: f64,
}

/// The window of [`Measurement::first_ring_deg`] over the ring step given outside which the
/// step is doubted: a sheet of twice the step, 1.5 times it or half of it reads outside it
/// (two thirds of it unless the photo is blurred), as does a photo blurred over dots of a few
/// pixels.
pub const RING_STEP_WINDOW: (f64, f64) = (0.88, 1.45);

/// How far above the sheet's ring step [`Measurement::first_ring_deg`] reads on the photos it
/// is likely to come from (sharp to blurred by 2 px), as ratios: the steps suggested when the
/// one given is doubted.
const FIRST_RING_READS: (f64, f64) = (1.0, 1.3);

impl Measurement {
    /// Whether the first ring's dots look too small or too large for `phi_step_deg`: the
    /// estimate [`Measurement::first_ring_deg`] outside [`RING_STEP_WINDOW`] times it.
    pub fn ring_step_doubt(&self, phi_step_deg: f64) -> bool {
        let ratio = self.first_ring_deg / phi_step_deg;
        !(RING_STEP_WINDOW.0..=RING_STEP_WINDOW.1).contains(&ratio)
    }

    /// The ring steps the sheet is likely to have by [`Measurement::first_ring_deg`], degrees:
    /// those it reads 1 to 1.3 times (sharp to blurred photos), lowest first.
    pub fn likely_ring_steps(&self) -> (f64, f64) {
        (
            self.first_ring_deg / FIRST_RING_READS.1,
            self.first_ring_deg / FIRST_RING_READS.0,
        )
    }

    /// A round ring step within [`Measurement::likely_ring_steps`] to suggest, degrees: the
    /// multiple of 5 degrees nearest to where a photo spoiled as a real one reads (1.1 times
    /// the step), else the whole degree nearest to it, else that step itself.
    pub fn suggested_ring_step(&self) -> f64 {
        let (lo, hi) = self.likely_ring_steps();
        let typical = self.first_ring_deg / 1.1;
        let round = |unit: f64| {
            let k = (typical / unit).round() * unit;
            [k - unit, k, k + unit]
                .into_iter()
                .filter(|&s| s > 0.0 && (lo..=hi).contains(&s))
                .min_by(|a, b| (a - typical).abs().total_cmp(&(b - typical).abs()))
        };
        round(5.0).or_else(|| round(1.0)).unwrap_or(typical)
    }

    /// The dots not labelled as the cap, a crossing or the direction dot.
    pub fn unlabelled(&self) -> usize {
        self.dots
            .iter()
            .filter(|d| d.label == DotLabel::Unlabelled)
            .count()
    }
}

/// The dots of a photo of `target`'s sheet (dot layout) in its tube, labelled, and the samples
/// they make.
pub fn measure(photo: &Photo, target: &Target) -> Result<Measurement> {
    if target.options().layout != Layout::Dots {
        return Err(MeasureFailure::ReportLayout.into());
    }
    let found = dots::find(photo)?;
    let rings = target.rings_deg();
    let columns = target.columns_deg();
    let grid = label::label(&found, rings.len(), columns.len())?;
    let first_ring_deg = first_ring_deg(&found.blobs, &grid);
    let mut labels = vec![DotLabel::Unlabelled; found.blobs.len()];
    labels[grid.cap] = DotLabel::Cap;
    let mut rows = vec![Sample {
        ray: Ray::from_degrees(0.0, 0.0),
        pixel: point(found.blobs[grid.cap].centre),
        line: None,
    }];
    for (ring, row) in grid.nodes.iter().enumerate() {
        for (column, node) in row.iter().enumerate() {
            if let Some(b) = *node {
                let ray = Ray::from_degrees(rings[ring], columns[column]);
                labels[b] = DotLabel::Crossing(ray);
                rows.push(Sample {
                    ray,
                    pixel: point(found.blobs[b].centre),
                    line: None,
                });
            }
        }
    }
    if let Some((b, _)) = grid.direction {
        labels[b] = DotLabel::Direction;
    }
    let size = ImageSize::new(photo.width(), photo.height());
    let samples = Samples::new(rows, Some(size))?;
    let dots = found
        .blobs
        .iter()
        .zip(labels)
        .map(|(b, label)| FoundDot {
            centre: point(b.centre),
            radius_px: b.radius_px,
            label,
        })
        .collect();
    Ok(Measurement {
        samples,
        dots,
        missing: grid.missing,
        roll_deg: grid.roll_deg,
        mirrored: grid.direction.map(|(_, m)| m),
        first_ring_deg,
    })
}

/// How far the first ring is from the axis by its dots' size: the dots are
/// [`DOT_RADIUS_RAD`] in radius and the ring is `phi_1` from the cap dot, and near the axis a
/// fisheye scales both alike, so `phi_1 ~ DOT_RADIUS_RAD * ring radius / dot radius` (the dot's
/// radius from its ink, which blur spreads; the theta = 0 dot left out).
fn first_ring_deg(blobs: &[dots::Blob], grid: &label::Grid) -> f64 {
    let c = blobs[grid.cap].centre;
    let ring: Vec<&dots::Blob> = grid.nodes[0][1..]
        .iter()
        .flatten()
        .map(|&b| &blobs[b])
        .collect();
    let n = ring.len().max(1) as f64;
    let radius = ring
        .iter()
        .map(|b| (b.centre.0 - c.0).hypot(b.centre.1 - c.1))
        .sum::<f64>()
        / n;
    let dot = ring
        .iter()
        .map(|b| (b.mass / std::f64::consts::PI).sqrt())
        .sum::<f64>()
        / n;
    (DOT_RADIUS_RAD * radius / dot).to_degrees()
}

fn point(p: (f64, f64)) -> Point2<f64> {
    Point2::new(p.0, p.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A measurement whose first ring's dots read `first_ring_deg`.
    fn reading(first_ring_deg: f64) -> Measurement {
        let sample = |phi: f64, theta: f64, x: f64, y: f64| Sample {
            ray: Ray::from_degrees(phi, theta),
            pixel: Point2::new(x, y),
            line: None,
        };
        let rows = vec![
            sample(0.0, 0.0, 500.0, 500.0),
            sample(10.0, 0.0, 550.0, 500.0),
            sample(10.0, 90.0, 500.0, 450.0),
        ];
        Measurement {
            samples: Samples::new(rows, None).unwrap(),
            dots: Vec::new(),
            missing: 0,
            roll_deg: 0.0,
            mirrored: None,
            first_ring_deg,
        }
    }

    #[test]
    fn a_doubted_ring_step_comes_with_the_steps_the_dots_suggest() {
        // A 10-degree sheet spoiled as a real photo reads 11.4 (tests/measure.rs).
        let m = reading(11.4);
        assert!(m.ring_step_doubt(20.0) && m.ring_step_doubt(15.0) && m.ring_step_doubt(7.5));
        assert!(!m.ring_step_doubt(10.0) && !m.ring_step_doubt(12.5));
        let (lo, hi) = m.likely_ring_steps();
        assert!(
            (lo - 8.769).abs() < 1e-3 && (hi - 11.4).abs() < 1e-12,
            "{lo} {hi}"
        );
        assert_eq!(m.suggested_ring_step(), 10.0);
        // Multiples of 5 first, nearest a real photo's 1.1 times the step; else whole degrees.
        assert_eq!(reading(23.0).suggested_ring_step(), 20.0);
        assert_eq!(reading(10.4).suggested_ring_step(), 10.0);
        assert_eq!(reading(8.3).suggested_ring_step(), 8.0);
        assert_eq!(reading(3.4).suggested_ring_step(), 3.0);
    }
}
