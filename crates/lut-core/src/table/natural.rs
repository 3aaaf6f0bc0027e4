//! The residual field: what the samples say beyond the base model, interpolated with Sibson's
//! C1 natural-neighbour interpolant (spade) in the azimuthal plane, and held constant outside
//! the samples' convex hull.

use crate::error::{Error, Result};
use spade::handles::FixedVertexHandle;
use spade::{
    DelaunayTriangulation, HasPosition, HintGenerator, Point2 as SpadePoint, Triangulation,
};
use std::cell::Cell;

/// Coordinates closer to zero than this are zero: spade refuses magnitudes below about
/// 1e-43, and a ray this close to the axis is the axis (the samples merge rays to a
/// micro-degree).
const SNAP_RAD: f64 = 1e-30;

fn spade_point(p: [f64; 2]) -> SpadePoint<f64> {
    let snap = |c: f64| if c.abs() < SNAP_RAD { 0.0 } else { c };
    SpadePoint::new(snap(p[0]), snap(p[1]))
}

/// A triangulation vertex: an azimuthal-plane point, the residual there (x, y) and its
/// estimated gradients.
#[derive(Debug, Clone, Copy)]
struct Node {
    position: SpadePoint<f64>,
    value: [f64; 2],
    gradient: [[f64; 2]; 2],
}

impl HasPosition for Node {
    type Scalar = f64;
    fn position(&self) -> SpadePoint<f64> {
        self.position
    }
}

/// A smooth field `(u, v) -> (dx, dy)` that passes through the given values.
/// The triangulation of the samples, with the walk's hint kept per thread.
type Delaunay = DelaunayTriangulation<Node, (), (), (), ThreadHint>;

/// spade's default hint (start each point location's walk at the vertex the last one found),
/// kept per thread instead of in the shared triangulation, so that threads querying one table
/// neither write to one shared cache line on every query nor start from each other's far-away
/// vertices. A hint left by another table is only a worse start: spade checks every hint.
#[derive(Debug, Default, Clone, Copy)]
struct ThreadHint;

thread_local! {
    static LAST_VERTEX: Cell<usize> = const { Cell::new(0) };
}

impl HintGenerator<f64> for ThreadHint {
    fn get_hint(&self, _: SpadePoint<f64>) -> FixedVertexHandle {
        FixedVertexHandle::from_index(LAST_VERTEX.with(Cell::get))
    }

    fn notify_vertex_lookup(&self, vertex: FixedVertexHandle) {
        LAST_VERTEX.with(|last| last.set(vertex.index()));
    }

    fn notify_vertex_inserted(&mut self, vertex: FixedVertexHandle, _: SpadePoint<f64>) {
        self.notify_vertex_lookup(vertex);
    }

    fn notify_vertex_removed(
        &mut self,
        _: Option<SpadePoint<f64>>,
        _: FixedVertexHandle,
        _: SpadePoint<f64>,
    ) {
        self.notify_vertex_lookup(FixedVertexHandle::from_index(0));
    }

    fn initialize_from_triangulation<TR, V>(_: &TR) -> Self
    where
        TR: Triangulation<Vertex = V>,
        V: HasPosition<Scalar = f64>,
    {
        ThreadHint
    }
}

#[derive(Debug, Clone)]
pub(crate) struct ResidualField {
    triangulation: Delaunay,
    /// The convex hull, counter-clockwise.
    hull: Vec<[f64; 2]>,
    /// A point inside the hull, towards which points on the hull are nudged.
    inside: [f64; 2],
}

/// How the field estimates its values' gradients at the points, which Sibson's C1 interpolant
/// blends between them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Gradients {
    /// spade's estimate from each point's natural neighbours (a weighted plane): for measured
    /// samples, whose noise a higher-order fit would amplify.
    Linear,
    /// A least-squares quadratic through each point's value, fitted to the points within two
    /// edges of it ([`quadratic_gradients`]; the linear estimate where that is degenerate): for
    /// a model's exact samples, where it is right to second order on either side of the hull
    /// too, so that the interpolant is right to third order between the samples.
    Quadratic,
}

/// Reusable buffers for queries on one thread (spade's natural-neighbour search keeps
/// scratch space that is not `Sync`).
pub(crate) struct Query<'a> {
    field: &'a ResidualField,
    nn: spade::NaturalNeighbor<'a, Delaunay>,
    weights: Vec<(spade::handles::FixedVertexHandle, f64)>,
}

impl ResidualField {
    /// Builds the field through `points` (azimuthal-plane positions and values), which must hold
    /// at least three points, not all on one line, no two at the same position.
    pub(crate) fn new(points: &[([f64; 2], [f64; 2])], estimate: Gradients) -> Result<Self> {
        let nodes: Vec<Node> = points
            .iter()
            .map(|(p, value)| Node {
                position: spade_point(*p),
                value: *value,
                gradient: [[0.0; 2]; 2],
            })
            .collect();
        // Validated samples are finite and within (-pi, pi), and positions are snapped away from
        // spade's underflow limit, so this refusal is for samples that skipped validation.
        let mut triangulation = Delaunay::bulk_load_stable(nodes).map_err(|e| {
            Error::InsufficientSamples(format!("the samples cannot be triangulated: {e:?}"))
        })?;
        let gradients: Vec<[[f64; 2]; 2]> = {
            let nn = triangulation.natural_neighbor();
            triangulation
                .vertices()
                .map(|v| {
                    [
                        nn.estimate_gradient(v, |w| w.data().value[0]),
                        nn.estimate_gradient(v, |w| w.data().value[1]),
                    ]
                })
                .collect()
        };
        let gradients: Vec<[[f64; 2]; 2]> = match estimate {
            Gradients::Linear => gradients,
            Gradients::Quadratic => quadratic_gradients(&triangulation)
                .into_iter()
                .zip(gradients)
                .map(|(q, l)| q.unwrap_or(l))
                .collect(),
        };
        let handles: Vec<_> = triangulation.fixed_vertices().collect();
        for (handle, gradient) in handles.into_iter().zip(gradients) {
            triangulation.vertex_data_mut(handle).gradient = gradient;
        }
        // The convex hull: outer edges, walked so that the inside is on the left.
        let mut hull: Vec<[f64; 2]> = triangulation
            .convex_hull()
            .map(|e| {
                let p = e.from().position();
                [p.x, p.y]
            })
            .collect();
        if signed_area(&hull) < 0.0 {
            hull.reverse();
        }
        let n = triangulation.num_vertices() as f64;
        let inside = triangulation.vertices().fold([0.0, 0.0], |acc, v| {
            let p = v.position();
            [acc[0] + p.x / n, acc[1] + p.y / n]
        });
        Ok(ResidualField {
            triangulation,
            hull,
            inside,
        })
    }

    /// A query handle for one thread.
    pub(crate) fn query(&self) -> Query<'_> {
        Query {
            field: self,
            nn: self.triangulation.natural_neighbor(),
            weights: Vec::new(),
        }
    }

    /// How many points the field passes through (fewer than given if two shared a position).
    pub(crate) fn len(&self) -> usize {
        self.triangulation.num_vertices()
    }

    /// The points the field passes through and its values there.
    pub(crate) fn points(&self) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
        self.triangulation.vertices().map(|v| {
            let p = v.position();
            ([p.x, p.y], v.data().value)
        })
    }

    /// The points within `depth` edges of point `index` (in the order given to
    /// [`ResidualField::new`]), without it: those whose part of the field changes when it is
    /// left out are within 2, and their own neighbours within 3.
    pub(crate) fn neighbourhood(&self, index: usize, depth: usize) -> Vec<usize> {
        let mut found = vec![index];
        let mut frontier = vec![index];
        for _ in 0..depth {
            let mut next = Vec::new();
            for &k in &frontier {
                let v = self.triangulation.vertex(FixedVertexHandle::from_index(k));
                for e in v.out_edges() {
                    let to = e.to().fix().index();
                    if !found.contains(&to) {
                        found.push(to);
                        next.push(to);
                    }
                }
            }
            frontier = next;
        }
        found.remove(0);
        found
    }

    /// Whether point `index` is a corner of the convex hull (or on it).
    pub(crate) fn on_hull(&self, index: usize) -> bool {
        self.triangulation
            .vertex(FixedVertexHandle::from_index(index))
            .out_edges()
            .any(|e| e.face().is_outer() || e.rev().face().is_outer())
    }

    /// The convex hull of the samples' azimuthal-plane points, counter-clockwise.
    #[cfg(test)]
    pub(crate) fn hull(&self) -> &[[f64; 2]] {
        &self.hull
    }

    /// The point of the hull nearest to `p` (p itself if inside).
    fn nearest_on_hull(&self, p: [f64; 2]) -> [f64; 2] {
        let mut best = p;
        let mut best_d2 = f64::INFINITY;
        for (a, b) in self.hull.iter().zip(self.hull.iter().cycle().skip(1)) {
            let ab = [b[0] - a[0], b[1] - a[1]];
            let len2 = ab[0] * ab[0] + ab[1] * ab[1];
            let t = if len2 > 0.0 {
                (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
            let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
            if d2 < best_d2 {
                best_d2 = d2;
                best = q;
            }
        }
        best
    }
}

impl Query<'_> {
    /// The residual at `p`. Inside the hull: Sibson's C1 natural-neighbour interpolant of the
    /// values with their gradients. Outside: the value at the nearest point of the hull, so the
    /// field is continuous and the base model carries the shape beyond the samples.
    pub(crate) fn residual(&mut self, p: [f64; 2]) -> [f64; 2] {
        self.residual_and_inside(p).0
    }

    /// [`Query::residual`], and whether `p` is inside the samples' hull.
    pub(crate) fn residual_and_inside(&mut self, p: [f64; 2]) -> ([f64; 2], bool) {
        if let Some(r) = self.interpolate(p) {
            return (r, true);
        }
        let q = self.field.nearest_on_hull(p);
        (self.hull_value(q), false)
    }

    /// The interpolant at the hull point `q`, nudged inwards by a hair so that rounding cannot
    /// leave it outside.
    fn hull_value(&mut self, q: [f64; 2]) -> [f64; 2] {
        let c = self.field.inside;
        let nudged = [q[0] + (c[0] - q[0]) * 1e-9, q[1] + (c[1] - q[1]) * 1e-9];
        self.interpolate(nudged)
            .or_else(|| self.interpolate(q))
            .unwrap_or_else(|| self.nearest_vertex_value(q))
    }

    fn nearest_vertex_value(&self, p: [f64; 2]) -> [f64; 2] {
        self.field
            .triangulation
            .nearest_neighbor(spade_point(p))
            .map_or([0.0, 0.0], |v| v.data().value)
    }

    /// Sibson's C1 interpolant (as spade's `NaturalNeighbor::interpolate_gradient`), for both
    /// channels from one natural-neighbour search instead of two.
    fn interpolate(&mut self, p: [f64; 2]) -> Option<[f64; 2]> {
        let position = spade_point(p);
        self.nn.get_weights(position, &mut self.weights);
        if self.weights.is_empty() {
            return None;
        }
        let mut sum_c0 = [0.0; 2];
        let mut sum_c1 = [0.0; 2];
        let mut sum_c1_weights = 0.0;
        let mut alpha = 0.0;
        let mut beta = 0.0;
        for &(handle, weight) in &self.weights {
            let node = *self.field.triangulation.vertex(handle).data();
            let d = [position.x - node.position.x, position.y - node.position.y];
            let r2 = d[0] * d[0] + d[1] * d[1];
            if r2 == 0.0 {
                return Some(node.value);
            }
            // Sibson's original C1 interpolant, spade's `flatness` 0.5: the weight over
            // r2^0.5, as a square root: `powf` took about 7 % of a map's time.
            let c1_weight = weight / r2.sqrt();
            alpha += c1_weight * r2;
            beta += weight * r2;
            sum_c1_weights += c1_weight;
            for ch in 0..2 {
                let zeta =
                    node.value[ch] + d[0] * node.gradient[ch][0] + d[1] * node.gradient[ch][1];
                sum_c1[ch] += zeta * c1_weight;
                sum_c0[ch] += node.value[ch] * weight;
            }
        }
        alpha /= sum_c1_weights;
        Some(std::array::from_fn(|ch| {
            let c1 = sum_c1[ch] / sum_c1_weights;
            (alpha * sum_c0[ch] + beta * c1) / (alpha + beta)
        }))
    }
}

/// Each vertex's gradient, both channels, from a least-squares quadratic through its value
/// fitted to the vertices within two edges of it (weighted by the inverse square distance);
/// `None` where fewer than six such vertices, or ones on a conic, leave it undetermined.
fn quadratic_gradients(triangulation: &Delaunay) -> Vec<Option<[[f64; 2]; 2]>> {
    triangulation
        .vertices()
        .map(|v| {
            let c = v.position();
            let value = v.data().value;
            let mut found = vec![v.fix()];
            let mut frontier = vec![v.fix()];
            for _ in 0..2 {
                let mut next = Vec::new();
                for &k in &frontier {
                    for e in triangulation.vertex(k).out_edges() {
                        let to = e.to().fix();
                        if !found.contains(&to) {
                            found.push(to);
                            next.push(to);
                        }
                    }
                }
                frontier = next;
            }
            let mut scale = 0f64;
            for &k in &found[1..] {
                let p = triangulation.vertex(k).position();
                scale = scale.max((p.x - c.x).abs()).max((p.y - c.y).abs());
            }
            if found.len() < 7 || scale == 0.0 {
                return None;
            }
            let mut a = nalgebra::SMatrix::<f64, 5, 5>::zeros();
            let mut b = [nalgebra::SVector::<f64, 5>::zeros(); 2];
            for &k in &found[1..] {
                let w = triangulation.vertex(k);
                let p = w.position();
                let (dx, dy) = ((p.x - c.x) / scale, (p.y - c.y) / scale);
                let weight = 1.0 / (dx * dx + dy * dy);
                let row =
                    nalgebra::SVector::<f64, 5>::new(dx, dy, 0.5 * dx * dx, dx * dy, 0.5 * dy * dy);
                a += weight * row * row.transpose();
                for ch in 0..2 {
                    b[ch] += weight * (w.data().value[ch] - value[ch]) * row;
                }
            }
            let lu = a.lu();
            let g = [lu.solve(&b[0])?, lu.solve(&b[1])?];
            Some([
                [g[0][0] / scale, g[0][1] / scale],
                [g[1][0] / scale, g[1][1] / scale],
            ])
        })
        .collect()
}

fn signed_area(polygon: &[[f64; 2]]) -> f64 {
    polygon
        .iter()
        .zip(polygon.iter().cycle().skip(1))
        .map(|(a, b)| a[0] * b[1] - a[1] * b[0])
        .sum::<f64>()
        / 2.0
}
