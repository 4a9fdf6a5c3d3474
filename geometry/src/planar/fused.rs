//! The 2-D kernels of a set recursion on reused buffers ([`PlanarScratch`]), each linear
//! in the edge counts:
//!
//! * [`intersect_sorted_halfplanes`], [`intersect_halfplanes`](super::intersect_halfplanes)
//!   for rows already in cyclic angle order (a polygon's rows, offset), `O(m)` without
//!   the sort and its test of a vertex against a row without a division (the same set to
//!   the rounding), with the same verification;
//! * [`sum_mapped_clipped`], `(M (P ⊕ Z)) ∩ {x : aᵢ·x ≤ bᵢ}` for a 2-D zonotope `Z`
//!   ([`PlanarZonotope`]): one edge merge by angle, one map and one clipping pass per row
//!   that cuts, `O(V + k)` per pass;
//! * [`rows_of_edges`], the H-polytope of such an intersection from its input rows;
//! * [`margin_sorted`], `maxᵢ (h_P(aᵢ) − bᵢ)` for rows in cyclic angle order, by one walk
//!   around the polygon, `O(V + m)`.
//!
//! The general operations of [`ConvexPolygon`] stay the reference; the tests require
//! both to agree (`tests/it/planar_fused.rs`).

pub use super::polygon::HalfplaneScratch;
use super::polygon::{
    clip_pass, intersect_halfplanes_in, pseudo_angle, simplify_into, sub, upper_generators,
    FULL_TURN,
};
use super::{ConvexPolygon, PlanarCut};
use crate::{HPolytope, Result, Tolerance};

/// Buffers reused by [`sum_mapped_clipped`] (empty until first used).
#[derive(Debug, Clone, Default)]
pub struct PlanarScratch {
    angles: Vec<f64>,
    pts: Vec<[f64; 2]>,
    tmp: Vec<[f64; 2]>,
}

/// [`intersect_halfplanes`](super::intersect_halfplanes) for rows in cyclic angle order
/// (checked in `O(m)`; other rows are sorted, as there), on the buffers `s`: the same
/// half-plane sweep (its test of a vertex against a row without the division, so the
/// same set up to rounding), the same verification of the vertices against every row,
/// and the same robust fallback, without the `O(m log m)` sort. The edges' angles are left in
/// [`HalfplaneScratch::edge_angles`].
///
/// # Errors
/// [`crate::GeometryError::Unbounded`] when the intersection is unbounded.
pub fn intersect_sorted_halfplanes(
    rows: &[f64],
    b: &[f64],
    tol: &Tolerance,
    s: &mut HalfplaneScratch,
) -> Result<PlanarCut> {
    intersect_halfplanes_in(rows, b, tol, true, s)
}

/// The minimal H-polytope of the polygon of a half-plane intersection from its edges'
/// input rows (`PlanarCut::Polygon`'s `edges`): row `edges[k]` of `p` with the
/// right-hand side `rhs[edges[k]]`, unchanged (unit rows, no normal recomputed from the
/// vertices). `None` if an index is out of range or `p` is not 2-D.
pub fn rows_of_edges(p: &HPolytope, edges: &[usize], rhs: &[f64]) -> Option<HPolytope> {
    let rows = p.rows_flat();
    if p.dim() != 2
        || edges
            .iter()
            .any(|&i| 2 * i + 1 >= rows.len() || i >= rhs.len())
    {
        return None;
    }
    let a = edges
        .iter()
        .flat_map(|&i| [rows[2 * i], rows[2 * i + 1]])
        .collect();
    Some(HPolytope::from_normalized(
        2,
        a,
        edges.iter().map(|&i| rhs[i]).collect(),
    ))
}

/// A 2-D zonotope `Z = c + Σⱼ [−gⱼ, gⱼ]` as its edge loop from the bottom vertex, ready
/// for [`sum_mapped_clipped`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarZonotope {
    /// Vertices from the bottom one, counter-clockwise, the first repeated at the end.
    vertices: Vec<[f64; 2]>,
    /// Angle of the edge leaving each vertex, in `[0, 4)` pseudo-angle units.
    angles: Vec<f64>,
}

impl PlanarZonotope {
    /// The zonotope of centre `center` and generators `gens` (zero generators dropped;
    /// their signs do not matter).
    pub fn from_generators(center: [f64; 2], gens: &[[f64; 2]]) -> PlanarZonotope {
        // edges: 2g for g in the upper half-plane by increasing angle, then −2g
        let g = upper_generators(gens);
        let bottom = g.iter().fold(center, |p, v| [p[0] - v[0], p[1] - v[1]]);
        let edges = g
            .iter()
            .map(|v| [2.0 * v[0], 2.0 * v[1]])
            .chain(g.iter().map(|v| [-2.0 * v[0], -2.0 * v[1]]));
        let mut vertices = vec![bottom];
        let mut angles = Vec::with_capacity(2 * g.len());
        for e in edges {
            let p = vertices[vertices.len() - 1];
            vertices.push([p[0] + e[0], p[1] + e[1]]);
            angles.push(edge_angle(e));
        }
        // the loop closes on the bottom vertex itself, not on the rounded sum
        let last = vertices.len() - 1;
        vertices[last] = bottom;
        PlanarZonotope { vertices, angles }
    }
}

/// The angle of an edge direction in `[0, 4)` pseudo-angle units (from the positive `x`
/// axis).
fn edge_angle(e: [f64; 2]) -> f64 {
    let a = pseudo_angle(e[1], e[0]);
    if a < 0.0 {
        a + FULL_TURN
    } else {
        a
    }
}

/// `(M (P ⊕ Z)) ∩ {x : aᵢ·x ≤ bᵢ ∀i}`: the exact sum by merging the edge sequences by
/// angle (each vertex `v + z` computed from a vertex of each, not by accumulating edges),
/// repeated and collinear vertices removed as in [`ConvexPolygon::minkowski_sum_zonotope`],
/// mapped by the 2×2 matrix `m` (row-major; a negative determinant's reversed order is
/// restored), then one clipping pass for each row that cuts, as
/// [`ConvexPolygon::into_clipped`]. `edge_angles`, when it has one entry per edge of `P`
/// (e.g. [`HalfplaneScratch::edge_angles`] of the intersection that gave `P`), are the
/// pseudo-angles of `P`'s edges (edge `k` from vertex `k`), else they are computed.
/// `None` when `m` is singular or the result has no area.
pub fn sum_mapped_clipped(
    p: &ConvexPolygon,
    edge_angles: &[f64],
    z: &PlanarZonotope,
    m: [[f64; 2]; 2],
    clip: &[([f64; 2], f64)],
    tol: &Tolerance,
    s: &mut PlanarScratch,
) -> Option<ConvexPolygon> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let v = p.vertices();
    let (na, ia) = (v.len(), p.bottom());
    // vertex `i` counted from the bottom one (`i ≤ na`)
    let vert = |i: usize| v[if ia + i >= na { ia + i - na } else { ia + i }];
    s.angles.clear();
    if edge_angles.len() == na {
        // from the bottom vertex, in [0, FULL_TURN)
        let turn = |t: f64| if t < 0.0 { t + FULL_TURN } else { t };
        s.angles.extend(
            (0..na).map(|i| turn(edge_angles[if ia + i >= na { ia + i - na } else { ia + i }])),
        );
    } else {
        s.angles
            .extend((0..na).map(|i| edge_angle(sub(vert(i + 1), vert(i)))));
    }
    let nz = z.angles.len();
    s.pts.clear();
    let (mut i, mut j) = (0, 0);
    while i < na || j < nz {
        let (q, o) = (vert(i), z.vertices[j]);
        s.pts.push([q[0] + o[0], q[1] + o[1]]);
        if j >= nz || (i < na && s.angles[i] <= z.angles[j]) {
            i += 1;
        } else {
            j += 1;
        }
    }
    if !simplify_into(&s.pts, tol, &mut s.tmp) {
        return None;
    }
    let mut out: Vec<[f64; 2]> = s
        .tmp
        .iter()
        .map(|p| {
            [
                m[0][0] * p[0] + m[0][1] * p[1],
                m[1][0] * p[0] + m[1][1] * p[1],
            ]
        })
        .collect();
    if det < 0.0 {
        out.reverse();
    }
    for &(a, b) in clip {
        if out.iter().all(|p| a[0] * p[0] + a[1] * p[1] <= b) {
            continue;
        }
        clip_pass(&out, a, b, &mut s.tmp);
        if !simplify_into(&s.tmp, tol, &mut out) {
            return None;
        }
    }
    Some(ConvexPolygon::from_loop(out))
}

/// `maxᵢ (h_P(aᵢ) − bᵢ)` for the polygon with vertices `v` (CCW) and the rows `aᵢ·x ≤ bᵢ`
/// (row-major pairs) when the rows turn once around counter-clockwise in order (each
/// consecutive pair strictly, by less than a half turn; checked): the vertex extreme in
/// `aᵢ` only moves forward as `i` grows, so one walk finds them all, `O(V + m)`. `None`
/// when the rows are not in that order (or fewer than three on either side).
pub fn margin_sorted(v: &[[f64; 2]], rows: &[f64], b: &[f64]) -> Option<f64> {
    margin_walk(v, rows, b, f64::INFINITY)
}

/// Whether [`margin_sorted`] exceeds `threshold`, stopping at the first row that shows
/// it (every value the walk finds is `aᵢ·v − bᵢ` at a vertex `v`, a lower bound of the
/// row's margin whatever the order of the rows, so an early `true` needs no order
/// check). `None` as [`margin_sorted`].
pub fn margin_sorted_exceeds(
    v: &[[f64; 2]],
    rows: &[f64],
    b: &[f64],
    threshold: f64,
) -> Option<bool> {
    margin_walk(v, rows, b, threshold).map(|m| m > threshold)
}

/// The walk of [`margin_sorted`], returning as soon as the margin exceeds `stop`.
fn margin_walk(v: &[[f64; 2]], rows: &[f64], b: &[f64], stop: f64) -> Option<f64> {
    let (k, m) = (v.len(), b.len());
    if k < 3 || m < 3 || rows.len() != 2 * m {
        return None;
    }
    let row = |j: usize| [rows[2 * j], rows[2 * j + 1]];
    // angle in [0, π) or [π, 2π): one full turn crosses from the first to the second once
    let upper = |a: [f64; 2]| a[1] > 0.0 || (a[1] == 0.0 && a[0] > 0.0);
    let dot = |a: [f64; 2], p: [f64; 2]| a[0] * p[0] + a[1] * p[1];
    let a0 = row(0);
    let (mut i, mut best) = (0, dot(a0, v[0]));
    for (x, p) in v.iter().enumerate().skip(1) {
        let h = dot(a0, *p);
        if h > best {
            (i, best) = (x, h);
        }
    }
    let (mut worst, mut turns) = (f64::NEG_INFINITY, 0usize);
    // the walk goes around at most once more than the rows do
    let mut budget = 2 * k + m;
    for (j, &bj) in b.iter().enumerate() {
        let (a, next_row) = (row(j), row(if j + 1 == m { 0 } else { j + 1 }));
        if a[0] * next_row[1] - a[1] * next_row[0] <= 0.0 {
            return None;
        }
        turns += usize::from(upper(a) && !upper(next_row));
        let mut h = dot(a, v[i]);
        loop {
            let next = if i + 1 == k { 0 } else { i + 1 };
            let hn = dot(a, v[next]);
            if hn <= h {
                break;
            }
            if budget == 0 {
                return None;
            }
            budget -= 1;
            (i, h) = (next, hn);
        }
        worst = worst.max(h - bj);
        if worst > stop {
            return Some(worst);
        }
    }
    (turns == 1).then_some(worst)
}
