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
    /// The first ring's phi as its dots' size says, degrees: a check of the geometry given
    /// (rendered photos read 4-28 % above the truth, more the more the photo is blurred), not a
    /// measurement. See [`Measurement::ring_step_doubt`].
    pub first_ring_deg: f64,
}

impl Measurement {
    /// Whether the first ring's dots look too small or too large for `phi_step_deg`: the
    /// estimate [`Measurement::first_ring_deg`] outside 0.88 to 1.45 times it, which no
    /// rendered photo of the right geometry gave and a sheet of 1.5 times the step, or two
    /// thirds of it, does.
    pub fn ring_step_doubt(&self, phi_step_deg: f64) -> bool {
        let ratio = self.first_ring_deg / phi_step_deg;
        !(0.88..=1.45).contains(&ratio)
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
