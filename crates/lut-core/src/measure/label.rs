//! Labelling the dots: which crossing `(phi, theta)` of the sheet each one is.
//!
//! The end-cap dot (phi = 0) is the one dot ringed by as many dots as the sheet has columns,
//! all at about the same distance: the first ring. Round that ring, the larger dot is the
//! theta = 0 column, and theta grows counter-clockwise in the photo (the camera's convention,
//! whichever way the sheet was rolled). From there the grid grows outwards one crossing at a
//! time: each unlabelled crossing next to labelled ones is predicted from them (extrapolated
//! along its column, or from its ring neighbours), and takes the dot nearest the prediction
//! only if that dot is well within the grid's spacing there and no other dot is close. A
//! crossing without such a dot stays unlabelled; nothing is guessed.

use super::MeasureFailure;
use super::dots::{Blob, Dots};

/// A dot is taken for a predicted crossing within this fraction of the grid's local spacing.
const ACCEPT: f64 = 0.3;
/// ... and only if no other dot is within this fraction.
const RIVAL: f64 = 0.5;
/// The first ring: its dots' distances from the cap dot agree within this ratio ...
const RING_SPREAD: f64 = 1.35;
/// ... and the next dot out is at least this much further than the ring's farthest.
const RING_CLEAR: f64 = 1.1;
/// The theta = 0 dot's area is at least this many times the ring's median.
const MARK_AREA: f64 = 1.7;

/// The labelled grid.
pub(crate) struct Grid {
    /// The cap dot's blob.
    pub cap: usize,
    /// `nodes[ring][column]`: the blob of each crossing, rings from the first (phi = step).
    pub nodes: Vec<Vec<Option<usize>>>,
    /// The direction dot's blob and whether it says the sheet's theta runs clockwise in the
    /// photo (seen mirrored, from its back).
    pub direction: Option<(usize, bool)>,
    /// Crossings whose dot would lie whole on the paper in the photo but that got none
    /// ([`count_missing`]).
    pub missing: usize,
    /// The theta = 0 column's angle in the photo, counter-clockwise from +x, degrees.
    pub roll_deg: f64,
}

/// Labels the blobs for a sheet of `rings` rings and `columns` columns.
pub(crate) fn label(dots: &Dots, rings: usize, columns: usize) -> Result<Grid, MeasureFailure> {
    let blobs = &dots.blobs;
    if blobs.len() < columns + 1 {
        return Err(MeasureFailure::TooFewDots {
            found: blobs.len(),
            needed: columns + 1,
            darkest_ink: dots.darkest_ink,
            ink_needed: f64::from(super::dots::INK_THRESHOLD),
        });
    }
    if blobs.len() > MAX_SPOTS {
        return Err(MeasureFailure::TooManySpots {
            found: blobs.len(),
            most: MAX_SPOTS,
        });
    }
    let near = nearest(blobs, columns.max(MAX_RING) + 1);
    let (cap, ring) = find_cap(blobs, &near, columns).ok_or_else(|| MeasureFailure::NoCapDot {
        columns,
        ring_sizes: (MIN_RING..=MAX_RING)
            .filter(|&k| find_cap(blobs, &near, k).is_some())
            .collect(),
    })?;
    let c = blobs[cap].centre;
    let angle = |p: (f64, f64)| (-(p.1 - c.1)).atan2(p.0 - c.0);
    let mut first: Vec<usize> = ring;
    first.sort_by(|&a, &b| angle(blobs[a].centre).total_cmp(&angle(blobs[b].centre)));
    let mut areas: Vec<f64> = first.iter().map(|&b| blobs[b].radius_px.powi(2)).collect();
    let largest = (0..first.len())
        .max_by(|&a, &b| areas[a].total_cmp(&areas[b]))
        .expect("a full ring");
    let largest_area = areas[largest];
    areas.sort_by(f64::total_cmp);
    let median = areas[areas.len() / 2];
    let runner_up = areas[areas.len() - 2];
    if largest_area < MARK_AREA * median || runner_up > 0.5 * (largest_area + median) {
        return Err(MeasureFailure::NoThetaMark {
            ratio: largest_area / median,
            mark: crate::target::MARKED_DOT_SCALE.powi(2),
        });
    }
    let mut nodes = vec![vec![None; columns]; rings];
    for (k, &b) in first.iter().enumerate() {
        nodes[0][(k + columns - largest) % columns] = Some(b);
    }
    let zero = blobs[first[largest]].centre;
    // In (-180, 180].
    let roll_deg = angle(zero).to_degrees();
    let roll_deg = if roll_deg <= -180.0 {
        roll_deg + 360.0
    } else {
        roll_deg
    };

    let mut used = vec![false; blobs.len()];
    used[cap] = true;
    for &b in &first {
        used[b] = true;
    }
    let index = Buckets::new(blobs);
    grow(&mut nodes, &mut used, blobs, c, &index, dots);
    let direction = find_direction(&nodes, &used, blobs, &index);
    let missing = count_missing(&nodes, blobs, c, dots);
    Ok(Grid {
        cap,
        nodes,
        direction,
        missing,
        roll_deg,
    })
}

/// The ring sizes (dots round the cap) an error looks for when the target's is not found.
const MIN_RING: usize = 6;
const MAX_RING: usize = 120;
/// The most round spots a photo of the target may show (the densest sheet worth printing has
/// a few thousand crossings); more is a photo of something else.
const MAX_SPOTS: usize = 20_000;

/// Each blob's `k` nearest other blobs, nearest first, with their distances.
fn nearest(blobs: &[Blob], k: usize) -> Vec<Vec<(f64, usize)>> {
    let mut all = Vec::with_capacity(blobs.len());
    blobs
        .iter()
        .enumerate()
        .map(|(i, b)| {
            all.clear();
            all.extend(
                blobs
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(j, o)| (distance(b.centre, o.centre), j)),
            );
            if all.len() > k {
                all.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
            }
            let mut near = all[..k.min(all.len())].to_vec();
            near.sort_by(|a, b| a.0.total_cmp(&b.0));
            near
        })
        .collect()
}

/// The cap dot and its first ring: the blob whose `columns` nearest blobs (`near`, from
/// [`nearest`]) are at nearly the same distance, spread all round it, and clear of the blobs
/// further out.
fn find_cap(
    blobs: &[Blob],
    near: &[Vec<(f64, usize)>],
    columns: usize,
) -> Option<(usize, Vec<usize>)> {
    let mut best: Option<(f64, usize, Vec<usize>)> = None;
    for (i, b) in blobs.iter().enumerate() {
        let near = &near[i];
        if near.len() < columns {
            continue;
        }
        let (ring, rest) = near.split_at(columns);
        let inner = ring[0].0;
        let outer = ring[columns - 1].0;
        let next = rest.first().map_or(f64::INFINITY, |r| r.0);
        if outer > RING_SPREAD * inner || next < RING_CLEAR * outer {
            continue;
        }
        let mut angles: Vec<f64> = ring
            .iter()
            .map(|&(_, j)| {
                let p = blobs[j].centre;
                (p.1 - b.centre.1).atan2(p.0 - b.centre.0)
            })
            .collect();
        angles.sort_by(f64::total_cmp);
        let gap = angles
            .windows(2)
            .map(|w| w[1] - w[0])
            .chain(std::iter::once(
                angles[0] + std::f64::consts::TAU - angles[columns - 1],
            ))
            .fold(0.0, f64::max);
        let even = std::f64::consts::TAU / columns as f64;
        if gap > 1.6 * even {
            continue;
        }
        let score = outer / inner;
        if best.as_ref().is_none_or(|(s, _, _)| score < *s) {
            best = Some((score, i, ring.iter().map(|r| r.1).collect()));
        }
    }
    best.map(|(_, i, ring)| (i, ring))
}

fn distance(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// Blob centres bucketed on a square grid, for nearest-neighbour queries.
struct Buckets {
    cell: f64,
    map: std::collections::HashMap<(i64, i64), Vec<usize>>,
}

impl Buckets {
    fn new(blobs: &[Blob]) -> Self {
        let cell = 16.0;
        let mut map: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
        for (i, b) in blobs.iter().enumerate() {
            map.entry(Self::key(cell, b.centre)).or_default().push(i);
        }
        Buckets { cell, map }
    }

    fn key(cell: f64, p: (f64, f64)) -> (i64, i64) {
        ((p.0 / cell).floor() as i64, (p.1 / cell).floor() as i64)
    }

    /// The blobs within `radius` of `p` that `keep` accepts, nearest first.
    fn within(
        &self,
        blobs: &[Blob],
        p: (f64, f64),
        radius: f64,
        keep: impl Fn(usize) -> bool,
    ) -> Vec<(f64, usize)> {
        let (kx0, ky0) = Self::key(self.cell, (p.0 - radius, p.1 - radius));
        let (kx1, ky1) = Self::key(self.cell, (p.0 + radius, p.1 + radius));
        let mut out = Vec::new();
        for ky in ky0..=ky1 {
            for kx in kx0..=kx1 {
                for &i in self.map.get(&(kx, ky)).into_iter().flatten() {
                    let d = distance(p, blobs[i].centre);
                    if d <= radius && keep(i) {
                        out.push((d, i));
                    }
                }
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }
}

/// Where the crossing `(ring, column)` should be, from its labelled neighbours, and the grid's
/// spacing there; `None` if too few neighbours are labelled. `ring` 0 is the first ring; the
/// cap dot `c` stands in for every column's ring -1.
fn predict(
    places: &[Vec<Option<(f64, f64)>>],
    c: (f64, f64),
    ring: usize,
    column: usize,
) -> Option<((f64, f64), f64)> {
    let columns = places[0].len();
    let at = |r: isize, k: usize| -> Option<(f64, f64)> {
        if r < 0 {
            return Some(c);
        }
        let r = r as usize;
        (r < places.len()).then(|| places[r][k % columns]).flatten()
    };
    let r = ring as isize;
    let (left, right) = ((column + columns - 1) % columns, (column + 1) % columns);
    let lerp =
        |a: (f64, f64), b: (f64, f64), t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
    // Along the column: quadratic from three rings inside, linear from two.
    let along = match (at(r - 1, column), at(r - 2, column), at(r - 3, column)) {
        (Some(a), Some(b), Some(d)) if r >= 2 => Some((
            (3.0 * a.0 - 3.0 * b.0 + d.0, 3.0 * a.1 - 3.0 * b.1 + d.1),
            distance(a, b),
        )),
        (Some(a), Some(b), _) => Some((lerp(b, a, 2.0), distance(a, b))),
        _ => None,
    };
    // Across: a ring neighbour turned and scaled about the cap dot as the crossing inside it
    // is to the neighbour's (exact for a lens symmetric about the cap dot).
    let across = || {
        for side in [left, right] {
            if let (true, Some(n), Some(a), Some(an)) =
                (r >= 1, at(r, side), at(r - 1, column), at(r - 1, side))
            {
                let p = about(c, n, a, an)?;
                return Some((p, distance(n, p).min(distance(a, p))));
            }
        }
        None
    };
    // Between two ring neighbours (a crossing missed inside the grid): their midpoint pushed
    // out from the cap to their mean distance.
    let between = || match (at(r, left), at(r, right)) {
        (Some(a), Some(b)) => {
            let m = lerp(a, b, 0.5);
            let want = 0.5 * (distance(a, c) + distance(b, c));
            let have = distance(m, c);
            (have > 0.0).then(|| (lerp(c, m, want / have), 0.5 * distance(a, b)))
        }
        _ => None,
    };
    // Beside: the next step round the ring from two ring neighbours on one side, turned about
    // the cap dot (past a gap in the rings inside).
    let beside = || {
        for (near, far) in [
            (left, (column + columns - 2) % columns),
            (right, (column + 2) % columns),
        ] {
            if let (Some(n), Some(f)) = (at(r, near), at(r, far)) {
                let p = about(c, n, n, f)?;
                return Some((p, distance(n, p)));
            }
        }
        None
    };
    along
        .or_else(across)
        .or_else(between)
        .or_else(beside)
        .map(|(p, spacing)| {
            // The grid's spacing round the crossing: the shortest step between labelled
            // neighbours, along rings and along columns, among the crossings round it.
            let mut local = spacing;
            for dr in -1..=1 {
                for k in [left, column, right] {
                    let here = at(r + dr, k);
                    let steps = [at(r + dr - 1, k), at(r + dr, (k + 1) % columns)];
                    for (a, b) in steps.into_iter().filter_map(|o| here.zip(o)) {
                        local = local.min(distance(a, b));
                    }
                }
            }
            (p, local)
        })
}

/// `n` moved by the similarity about `c` that takes `from` to `to` (as complex numbers:
/// `c + (n - c) (to - c) / (from - c)`); `None` if `from` is `c`.
fn about(c: (f64, f64), n: (f64, f64), to: (f64, f64), from: (f64, f64)) -> Option<(f64, f64)> {
    let (nx, ny) = (n.0 - c.0, n.1 - c.1);
    let (tx, ty) = (to.0 - c.0, to.1 - c.1);
    let (fx, fy) = (from.0 - c.0, from.1 - c.1);
    let d = fx * fx + fy * fy;
    if d == 0.0 {
        return None;
    }
    // (to - c) / (from - c)
    let (qx, qy) = ((tx * fx + ty * fy) / d, (ty * fx - tx * fy) / d);
    Some((c.0 + nx * qx - ny * qy, c.1 + nx * qy + ny * qx))
}

/// Where the labelled crossings are.
fn places(nodes: &[Vec<Option<usize>>], blobs: &[Blob]) -> Vec<Vec<Option<(f64, f64)>>> {
    nodes
        .iter()
        .map(|row| row.iter().map(|n| n.map(|b| blobs[b].centre)).collect())
        .collect()
}

/// Labels crossing after crossing until no prediction finds its dot.
fn grow(
    nodes: &mut [Vec<Option<usize>>],
    used: &mut [bool],
    blobs: &[Blob],
    c: (f64, f64),
    index: &Buckets,
    dots: &Dots,
) {
    let mut at = places(nodes, blobs);
    loop {
        let mut progress = false;
        for ring in 0..nodes.len() {
            for column in 0..nodes[0].len() {
                if nodes[ring][column].is_some() {
                    continue;
                }
                let Some((p, spacing)) = predict(&at, c, ring, column) else {
                    continue;
                };
                if !dots.is_valid(p) {
                    continue;
                }
                let near = index.within(blobs, p, RIVAL * spacing, |i| !used[i]);
                if let [(d, b)] = near[..]
                    && d <= ACCEPT * spacing
                {
                    nodes[ring][column] = Some(b);
                    at[ring][column] = Some(blobs[b].centre);
                    used[b] = true;
                    progress = true;
                }
            }
        }
        if !progress {
            return;
        }
    }
}

/// The direction dot: an unused dot in the middle of the cell between the first two rings
/// and the columns 0 and 1 (theta grows counter-clockwise in the photo, as the camera's) or
/// 0 and the last (the sheet is seen from its back).
fn find_direction(
    nodes: &[Vec<Option<usize>>],
    used: &[bool],
    blobs: &[Blob],
    index: &Buckets,
) -> Option<(usize, bool)> {
    if nodes.len() < 2 {
        return None;
    }
    let columns = nodes[0].len();
    let mut found = Vec::new();
    for (side, mirrored) in [(1, false), (columns - 1, true)] {
        let corners: Option<Vec<(f64, f64)>> = [(0, 0), (0, side), (1, 0), (1, side)]
            .iter()
            .map(|&(r, k)| nodes[r][k].map(|b| blobs[b].centre))
            .collect();
        let Some(corners) = corners else { continue };
        let mid = (
            corners.iter().map(|p| p.0).sum::<f64>() / 4.0,
            corners.iter().map(|p| p.1).sum::<f64>() / 4.0,
        );
        let spacing = distance(corners[0], corners[1]).min(distance(corners[0], corners[2]));
        let near = index.within(blobs, mid, ACCEPT * spacing, |i| !used[i]);
        if let [(_, b)] = near[..] {
            found.push((b, mirrored));
        }
    }
    match found[..] {
        [one] => Some(one),
        _ => None,
    }
}

/// Crossings still unlabelled whose dot, at its predicted place (from labelled crossings, and
/// from the places predicted before) and of the size of its column's outermost labelled dot,
/// would lie whole on the paper: not past the frame, outside the lens' image circle or in the
/// black round it, where the photo shows no paper and no dot could have been found.
fn count_missing(
    nodes: &[Vec<Option<usize>>],
    blobs: &[Blob],
    c: (f64, f64),
    dots: &Dots,
) -> usize {
    let radius: Vec<f64> = (0..nodes[0].len())
        .map(|column| {
            nodes
                .iter()
                .rev()
                .find_map(|row| row[column])
                .map_or(0.0, |b| blobs[b].radius_px)
        })
        .collect();
    // Predicted places stand in for the dots not found, so that the inside of a patch with no
    // dot is reached and counted too.
    let mut at = places(nodes, blobs);
    let mut missing = 0;
    loop {
        let before = missing;
        for ring in 0..at.len() {
            for (column, &r) in radius.iter().enumerate() {
                if at[ring][column].is_none()
                    && let Some((p, _)) = predict(&at, c, ring, column)
                    && dots.on_paper(p, r)
                {
                    at[ring][column] = Some(p);
                    missing += 1;
                }
            }
        }
        if missing == before {
            return missing;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const COLUMNS: usize = 24;
    const RINGS: usize = 9;

    /// Where an equidistant lens (300 px a radian, centred at (500, 500)) puts `(phi, theta)`.
    fn at(phi_deg: f64, theta_deg: f64) -> (f64, f64) {
        let r = 300.0 * phi_deg.to_radians();
        let (s, c) = theta_deg.to_radians().sin_cos();
        (500.0 + r * c, 500.0 - r * s)
    }

    fn blob(centre: (f64, f64), radius_px: f64) -> Blob {
        Blob {
            centre,
            radius_px,
            mass: radius_px * radius_px * std::f64::consts::PI,
        }
    }

    /// The dots of the default sheet: the cap, every crossing (`skip` left out), the direction
    /// dot, and `extra`.
    fn sheet(skip: &[(usize, usize)], extra: &[(f64, f64)], marked: f64) -> Dots {
        let mut blobs = vec![blob(at(0.0, 0.0), 3.0)];
        for ring in 0..RINGS {
            for column in 0..COLUMNS {
                if !skip.contains(&(ring, column)) {
                    let p = at(10.0 * (ring + 1) as f64, 15.0 * column as f64);
                    blobs.push(blob(p, if column == 0 { marked } else { 3.0 }));
                }
            }
        }
        blobs.push(blob(at(15.0, 7.5), 3.0));
        blobs.extend(extra.iter().map(|&p| blob(p, 3.0)));
        Dots {
            blobs,
            valid: vec![true; 1000 * 1000],
            paper: vec![true; 1000 * 1000],
            width: 1000,
            height: 1000,
            darkest_ink: 1.0,
        }
    }

    /// Every labelled crossing's blob is the one at its `(phi, theta)`.
    fn check_labels(dots: &Dots, grid: &Grid) -> usize {
        let mut labelled = 0;
        for (ring, row) in grid.nodes.iter().enumerate() {
            for (column, node) in row.iter().enumerate() {
                if let Some(b) = node {
                    let want = at(10.0 * (ring + 1) as f64, 15.0 * column as f64);
                    assert!(
                        distance(dots.blobs[*b].centre, want) < 1e-9,
                        "{ring} {column}"
                    );
                    labelled += 1;
                }
            }
        }
        labelled
    }

    #[test]
    fn the_whole_grid_is_labelled() {
        let dots = sheet(&[], &[], 4.8);
        let grid = label(&dots, RINGS, COLUMNS).unwrap();
        assert_eq!(check_labels(&dots, &grid), RINGS * COLUMNS);
        assert_eq!(grid.cap, 0);
        assert_eq!(grid.missing, 0);
        assert_eq!(grid.direction.map(|d| d.1), Some(false));
        assert!(grid.roll_deg.abs() < 1e-9);
    }

    #[test]
    fn gaps_and_strays_are_left_out_never_guessed() {
        let skip = [(1, 3), (4, 10), (5, 10), (8, 20), (6, 0)];
        let strays = [at(55.0, 37.5), at(85.0, 200.0), at(25.0, 97.5)];
        let dots = sheet(&skip, &strays, 4.8);
        let grid = label(&dots, RINGS, COLUMNS).unwrap();
        assert_eq!(check_labels(&dots, &grid), RINGS * COLUMNS - skip.len());
        assert_eq!(grid.missing, skip.len());
        // A patch of 3 x 3 crossings whited out: the grid grows round it, and every crossing
        // of it is counted missing.
        let patch: Vec<(usize, usize)> = (3..6).flat_map(|r| (5..8).map(move |k| (r, k))).collect();
        let dots = sheet(&patch, &[], 4.8);
        let grid = label(&dots, RINGS, COLUMNS).unwrap();
        assert_eq!(check_labels(&dots, &grid), RINGS * COLUMNS - patch.len());
        assert_eq!(grid.missing, patch.len());
        // A stray 20 px from where a crossing is missing (0.39 of the grid's 52 px there) is
        // not taken for it; beside a crossing that is there, it makes that crossing ambiguous:
        // left out.
        let near = at(50.0, 150.0);
        let stray = [(near.0, near.1 + 20.0)];
        let dots = sheet(&[(4, 10)], &stray, 4.8);
        let grid = label(&dots, RINGS, COLUMNS).unwrap();
        assert_eq!(grid.nodes[4][10], None);
        check_labels(&dots, &grid);
        let dots = sheet(&[], &stray, 4.8);
        let grid = label(&dots, RINGS, COLUMNS).unwrap();
        assert_eq!(grid.nodes[4][10], None);
        assert_eq!(check_labels(&dots, &grid), RINGS * COLUMNS - 1);
    }

    #[test]
    fn crossings_off_the_paper_are_not_missing() {
        // The last ring (phi 90, 471 px from the centre) has no dots: past the image circle
        // (at phi 85, 445 px) the photo shows no paper, though its local white reaches there.
        let last: Vec<(usize, usize)> = (0..COLUMNS).map(|k| (RINGS - 1, k)).collect();
        let mut dots = sheet(&last, &[], 4.8);
        let rim = 300.0 * 85f64.to_radians();
        for (i, p) in dots.paper.iter_mut().enumerate() {
            *p = ((i % 1000) as f64 - 500.0).hypot((i / 1000) as f64 - 500.0) < rim;
        }
        let grid = label(&dots, RINGS, COLUMNS).unwrap();
        assert_eq!(check_labels(&dots, &grid), (RINGS - 1) * COLUMNS);
        assert_eq!(grid.missing, 0);
        // On the paper (the circle past them), the same empty ring is missing.
        dots.paper.fill(true);
        assert_eq!(label(&dots, RINGS, COLUMNS).unwrap().missing, COLUMNS);
        // A dot cut by the rim could not be found: the ring 1 px inside it is not missing
        // either, nor one at its own radius plus 2 px (the search's reach) less a pixel.
        for inside in [1.0, 3.0 + 2.0 - 1.0] {
            let rim = 300.0 * 90f64.to_radians() + inside;
            for (i, p) in dots.paper.iter_mut().enumerate() {
                *p = ((i % 1000) as f64 - 500.0).hypot((i / 1000) as f64 - 500.0) < rim;
            }
            assert_eq!(label(&dots, RINGS, COLUMNS).unwrap().missing, 0, "{inside}");
        }
    }

    #[test]
    fn no_mark_or_no_cap_is_an_error() {
        let dots = sheet(&[], &[], 3.0);
        assert!(matches!(
            label(&dots, RINGS, COLUMNS),
            Err(MeasureFailure::NoThetaMark { .. })
        ));
        let mut dots = sheet(&[], &[], 4.8);
        dots.blobs.remove(0);
        match label(&dots, RINGS, COLUMNS) {
            Err(MeasureFailure::NoCapDot { columns, .. }) => assert_eq!(columns, COLUMNS),
            other => panic!("{:?}", other.map(|g| g.cap)),
        }
        // A sheet of another column count: the photo's ring size is named.
        let dots = sheet(&[], &[], 4.8);
        match label(&dots, RINGS, 18) {
            Err(MeasureFailure::NoCapDot { ring_sizes, .. }) => {
                assert!(ring_sizes.contains(&24), "{ring_sizes:?}")
            }
            other => panic!("{:?}", other.map(|g| g.cap)),
        }
    }
}
