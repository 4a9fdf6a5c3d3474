//! Exact separation of placed convex polygons: is `dist(P + o_P, Q + o_Q) > d`?
//!
//! The question decides whether two vehicles may collide, so the answer must never be
//! "farther" when the true distance of the `f64` inputs is `≤ d`. Here it is exact: the
//! inputs are the vertices of each polygon in its own frame, the two offsets and `d`,
//! all `f64`, and the answer is the one of exact real arithmetic on those values (the
//! offsets are never added in floating point for the decision).
//!
//! * [`ExactPolygon`]: a strictly convex polygon (counter-clockwise, no three vertices
//!   collinear in exact arithmetic), built by an exact hull whose orientation predicate
//!   is the `robust` crate's adaptive-precision `orient2d`, or big integers
//!   ([`super::exact`]) where that predicate's range assumptions (no underflow or
//!   overflow) do not hold. The hull contains its input points, so replacing a polygon
//!   by it can only enlarge it.
//! * [`farther_than`]: the separating-axis test (two disjoint convex polygons are
//!   strictly separated by a line parallel to an edge of one of them), then, for
//!   `d > 0`, the vertex–edge distances (the distance of disjoint convex polygons is
//!   attained between a vertex of one and an edge of the other). Each stage runs first
//!   in `f64` with a rigorous forward error bound and decides only when its answer
//!   clears the bound; what it cannot decide goes to the big-integer path, which decides
//!   everything.
//! * [`sum_up`] / [`sum_down`]: `a + b` rounded outward, for bounding boxes that must
//!   contain the exact placed polygon.
//!
//! The rule is strict separation: `farther_than(.., 0.0)` is `false` for polygons that
//! touch, and `farther_than(.., d)` is `false` when the distance is exactly `d`.

use super::exact::{cross_int, to_integers, IntPoint};
use num_bigint::BigInt;
use std::cmp::Ordering;

/// Unit roundoff of `f64` (`2⁻⁵³`).
const U: f64 = f64::EPSILON / 2.0;

/// A strictly convex polygon with `f64` vertices, counter-clockwise, no three vertices
/// collinear — checked in exact arithmetic, so that separating-axis tests on its edges
/// are valid.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactPolygon {
    v: Vec<[f64; 2]>,
    /// `maxᵢ max(|xᵢ|, |yᵢ|)`.
    radius: f64,
}

/// `true` when `robust::orient2d` is exact for these points: all nonzero coordinates
/// within `[2⁻³⁰⁰, 2³⁰⁰]` (its expansions then neither underflow nor overflow).
fn in_robust_range(p: &[[f64; 2]]) -> bool {
    let (lo, hi) = (2f64.powi(-300), 2f64.powi(300));
    p.iter()
        .flatten()
        .all(|&x| x == 0.0 || (lo..=hi).contains(&x.abs()))
}

/// The exact orientation of `a, b, c` (`Greater`: counter-clockwise).
fn orientation(a: [f64; 2], b: [f64; 2], c: [f64; 2], robust_ok: bool) -> Ordering {
    if robust_ok {
        let p = |q: [f64; 2]| robust::Coord { x: q[0], y: q[1] };
        robust::orient2d(p(a), p(b), p(c)).total_cmp(&0.0)
    } else {
        super::exact::orient(a, b, c)
    }
}

impl ExactPolygon {
    /// The convex hull of `points` (Andrew's monotone chain with exact orientation;
    /// collinear and repeated points dropped). `None` if a point is not finite or the
    /// hull has no area (fewer than three points not on one line).
    pub fn hull(points: &[[f64; 2]]) -> Option<ExactPolygon> {
        if points.iter().flatten().any(|x| !x.is_finite()) {
            return None;
        }
        let mut p: Vec<[f64; 2]> = points.iter().map(|q| [q[0] + 0.0, q[1] + 0.0]).collect();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        let robust_ok = in_robust_range(&p);
        let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
        for pass in 0..2 {
            let start = h.len();
            let mut push = |q: [f64; 2]| {
                while h.len() >= start + 2
                    && orientation(h[h.len() - 2], h[h.len() - 1], q, robust_ok)
                        != Ordering::Greater
                {
                    h.pop();
                }
                h.push(q);
            };
            if pass == 0 {
                p.iter().for_each(|&q| push(q));
            } else {
                p.iter().rev().for_each(|&q| push(q));
            }
            h.pop();
        }
        if h.len() < 3 {
            return None;
        }
        let radius = h.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        Some(ExactPolygon { v: h, radius })
    }

    /// Vertices, counter-clockwise.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.v
    }

    /// `maxᵢ max(|xᵢ|, |yᵢ|)` over the vertices.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Checks the invariant in exact arithmetic (for tests): at least three vertices,
    /// every consecutive triple strictly counter-clockwise, and the boundary winds once.
    pub fn assert_well_formed(&self) {
        let k = self.v.len();
        assert!(k >= 3, "{k} vertices");
        for i in 0..k {
            let (a, b, c) = (self.v[i], self.v[(i + 1) % k], self.v[(i + 2) % k]);
            assert_eq!(
                super::exact::orient(a, b, c),
                Ordering::Greater,
                "vertices {i}..{} are not strictly convex",
                i + 2
            );
        }
        // one turn: the edge directions' angles advance by 2π in all
        let angle = |i: usize| {
            let (a, b) = (self.v[i % k], self.v[(i + 1) % k]);
            (b[1] - a[1]).atan2(b[0] - a[0])
        };
        let turn: f64 = (0..k)
            .map(|i| (angle(i + 1) - angle(i)).rem_euclid(std::f64::consts::TAU))
            .sum();
        assert!(
            (turn - std::f64::consts::TAU).abs() < 1e-6,
            "winds {turn} rad"
        );
    }
}

/// `a + b` rounded up: a value `≥` the exact sum (for finite inputs).
pub fn sum_up(a: f64, b: f64) -> f64 {
    let s = a + b;
    s + (s.abs() * f64::EPSILON + f64::MIN_POSITIVE)
}

/// `a + b` rounded down: a value `≤` the exact sum (for finite inputs).
pub fn sum_down(a: f64, b: f64) -> f64 {
    let s = a + b;
    s - (s.abs() * f64::EPSILON + f64::MIN_POSITIVE)
}

/// Finite offsets and a finite `d ≥ 0`: the inputs the tests below can decide.
fn valid(oa: [f64; 2], ob: [f64; 2], d: f64) -> bool {
    oa.iter().chain(&ob).all(|x| x.is_finite()) && d.is_finite() && d >= 0.0
}

/// `true` iff the distance between `a + oa` and `b + ob` is `> d`, exactly (module
/// docs). Non-finite offsets or `d`, or a negative `d`, answer `false` (not provably
/// apart).
pub fn farther_than(
    a: &ExactPolygon,
    oa: [f64; 2],
    b: &ExactPolygon,
    ob: [f64; 2],
    d: f64,
) -> bool {
    if !valid(oa, ob, d) {
        return false;
    }
    match filtered(a, oa, b, ob, d) {
        Some(answer) => answer,
        None => exact(a, oa, b, ob, d),
    }
}

/// The floating-point filter alone: `Some(answer)` when its error bound lets it decide,
/// `None` otherwise. Public for tests that check it never contradicts the exact path.
pub fn farther_than_filtered(
    a: &ExactPolygon,
    oa: [f64; 2],
    b: &ExactPolygon,
    ob: [f64; 2],
    d: f64,
) -> Option<bool> {
    if !valid(oa, ob, d) {
        return Some(false);
    }
    filtered(a, oa, b, ob, d)
}

/// The big-integer path alone (for tests and benchmarks).
pub fn farther_than_exact(
    a: &ExactPolygon,
    oa: [f64; 2],
    b: &ExactPolygon,
    ob: [f64; 2],
    d: f64,
) -> bool {
    if !valid(oa, ob, d) {
        return false;
    }
    exact(a, oa, b, ob, d)
}

/// `b`'s vertices in `a`'s frame, rounded, with a bound `δ` on the error of every
/// coordinate.
struct Relative {
    q: Vec<[f64; 2]>,
    delta: f64,
    /// Bound on every coordinate magnitude of `a` and of `q`.
    radius: f64,
}

/// `x + y = s + e` exactly (Knuth's TwoSum), for finite `x + y`.
fn two_sum(x: f64, y: f64) -> (f64, f64) {
    let s = x + y;
    let bb = s - x;
    (s, (x - (s - bb)) + (y - bb))
}

fn relative(a: &ExactPolygon, oa: [f64; 2], b: &ExactPolygon, ob: [f64; 2]) -> Option<Relative> {
    let (hx, lx) = two_sum(ob[0], -oa[0]);
    let (hy, ly) = two_sum(ob[1], -oa[1]);
    let q: Vec<[f64; 2]> =
        b.v.iter()
            .map(|v| [(v[0] + hx) + lx, (v[1] + hy) + ly])
            .collect();
    let shift = hx.abs().max(hy.abs()) + lx.abs().max(ly.abs());
    let delta = 4.0 * U * (b.radius + shift) + f64::MIN_POSITIVE;
    let radius = q.iter().flatten().fold(a.radius, |m, x| m.max(x.abs())) + delta;
    // products of coordinates must stay finite for the bounds to hold
    (radius <= 1e150 && lx.is_finite() && ly.is_finite()).then_some(Relative { q, delta, radius })
}

/// What the `f64` separating-axis pass concluded.
enum Sat {
    /// An edge separates strictly; the best certified lower bound on the gap.
    Apart(f64),
    /// No edge can separate: the polygons intersect.
    Overlap,
    /// The bounds left an edge undecided.
    Unknown,
}

/// The separating-axis pass over the edges of one polygon, against the points `pts`
/// of the other. `own` are the polygon's vertices in its own frame (edge directions
/// are differences of these, so offsets do not enter them) and `anchor` the same
/// vertices in the common frame; `delta` bounds the coordinate error of whichever of
/// `anchor` and `pts` was rounded (never both), so that `pts[j] − anchor[i]` is off by
/// at most `delta` per coordinate before its own rounding.
fn sat_edges(own: &[[f64; 2]], anchor: &[[f64; 2]], pts: &[[f64; 2]], delta: f64) -> Sat {
    let k = own.len();
    let mut best: Option<f64> = None;
    let mut undecided = false;
    for i in 0..k {
        let (s, t) = (own[i], own[(i + 1) % k]);
        let e = [t[0] - s[0], t[1] - s[1]];
        let o = anchor[i];
        // |computed − exact| of cross(e, q − o): 4.1u(|p₁| + |p₂|) from the roundings
        // of e, w and the products, plus ‖e‖₁·δ(1 + u) from the rounded input
        let slack = 2.0 * (e[0].abs() + e[1].abs()) * delta + f64::MIN_POSITIVE;
        // certified lower bound of min_j −cross(e, q_j − o) (> 0: strictly outside)
        let mut low = f64::INFINITY;
        let mut some_inside = false;
        for q in pts {
            let w = [q[0] - o[0], q[1] - o[1]];
            let (p1, p2) = (e[0] * w[1], e[1] * w[0]);
            let c = p1 - p2;
            let bound = 8.0 * U * (p1.abs() + p2.abs()) + slack;
            if c > bound {
                some_inside = true;
                break;
            }
            low = low.min(-c - bound);
        }
        if some_inside {
            continue;
        }
        if low > 0.0 {
            // gap ≥ low / ‖e‖, with ‖e‖ rounded up and the quotient rounded down
            let norm = e[0].hypot(e[1]) * (1.0 + 8.0 * U);
            let gap = (low / norm) * (1.0 - 4.0 * U);
            best = Some(best.map_or(gap, |g: f64| g.max(gap)));
        } else {
            undecided = true;
        }
    }
    match best {
        Some(g) => Sat::Apart(g),
        None if undecided => Sat::Unknown,
        None => Sat::Overlap,
    }
}

/// `f64` distance from `p` to segment `[s, t]`.
fn point_segment(p: [f64; 2], s: [f64; 2], t: [f64; 2]) -> f64 {
    let (e, w) = ([t[0] - s[0], t[1] - s[1]], [p[0] - s[0], p[1] - s[1]]);
    let len2 = e[0] * e[0] + e[1] * e[1];
    let tau = if len2 > 0.0 {
        ((w[0] * e[0] + w[1] * e[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (w[0] - tau * e[0]).hypot(w[1] - tau * e[1])
}

/// Smallest vertex–edge distance, both ways.
fn vertex_edge_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let one_way = |p: &[[f64; 2]], q: &[[f64; 2]]| {
        let k = q.len();
        p.iter()
            .flat_map(|v| (0..k).map(move |i| point_segment(*v, q[i], q[(i + 1) % k])))
            .fold(f64::INFINITY, f64::min)
    };
    one_way(a, b).min(one_way(b, a))
}

fn filtered(
    a: &ExactPolygon,
    oa: [f64; 2],
    b: &ExactPolygon,
    ob: [f64; 2],
    d: f64,
) -> Option<bool> {
    if d > 1e150 {
        return None;
    }
    let rel = relative(a, oa, b, ob)?;
    if let Some(answer) = local_certificate(&a.v, &b.v, &rel, d) {
        return Some(answer);
    }
    let on_a = sat_edges(&a.v, &a.v, &rel.q, rel.delta);
    let gap = match on_a {
        Sat::Apart(g) => g,
        _ => match (on_a, sat_edges(&b.v, &rel.q, &a.v, rel.delta)) {
            (_, Sat::Apart(g)) => g,
            (Sat::Overlap, Sat::Overlap) => return Some(false),
            _ => return None,
        },
    };
    // strictly apart; a separating line's gap bounds the distance from below
    if gap > d {
        return Some(true);
    }
    let dist = vertex_edge_distance(&a.v, &rel.q);
    let err = 4.0 * rel.delta + 256.0 * U * rel.radius + f64::MIN_POSITIVE;
    if dist - err > d {
        Some(true)
    } else if dist + err <= d {
        Some(false)
    } else {
        None
    }
}

/// Extreme vertices along `n`: `(argmax n·p over p, certified upper bound of that max)`
/// for `sign = 1`, or `(argmin, certified lower bound of the min)` for `sign = −1`;
/// `delta` bounds the coordinate error of `p`.
fn extreme(p: &[[f64; 2]], n: [f64; 2], sign: f64, delta: f64) -> (usize, f64) {
    let slack = 2.0 * (n[0].abs() + n[1].abs()) * delta + f64::MIN_POSITIVE;
    let mut best = (0, f64::NEG_INFINITY);
    for (i, v) in p.iter().enumerate() {
        let (t0, t1) = (n[0] * v[0], n[1] * v[1]);
        // sign·(n·v) rounded outward: 4u(|t₀| + |t₁|) covers two products and a sum
        let value = sign * (t0 + t1) + 4.0 * U * (t0.abs() + t1.abs()) + slack;
        if value > best.1 {
            best = (i, value);
        }
    }
    (best.0, sign * best.1)
}

/// A certified lower bound on the distance from the gap of the two polygons along `n`
/// (`−∞` when they are not apart along `n`), with the extreme vertices.
fn gap_along(a: &[[f64; 2]], q: &[[f64; 2]], delta: f64, n: [f64; 2]) -> (f64, usize, usize) {
    let (ia, hi_a) = extreme(a, n, 1.0, 0.0);
    let (ib, lo_b) = extreme(q, n, -1.0, delta);
    let g = lo_b - hi_a;
    let g = g - 4.0 * U * (lo_b.abs() + hi_a.abs());
    let norm = n[0].hypot(n[1]) * (1.0 + 8.0 * U);
    let gap = if g > 0.0 && norm > 0.0 {
        (g / norm) * (1.0 - 4.0 * U)
    } else {
        f64::NEG_INFINITY
    };
    (gap, ia, ib)
}

/// `p` lies strictly inside the polygon whose edge directions come from `own` and whose
/// vertices in the common frame are `anchor`, certified; `delta` bounds the coordinate
/// error of whichever of `p` and `anchor` was rounded (never both).
fn strictly_inside(p: [f64; 2], own: &[[f64; 2]], anchor: &[[f64; 2]], delta: f64) -> bool {
    let k = own.len();
    (0..k).all(|i| {
        let (s, t) = (own[i], own[(i + 1) % k]);
        let e = [t[0] - s[0], t[1] - s[1]];
        let w = [p[0] - anchor[i][0], p[1] - anchor[i][1]];
        let (p1, p2) = (e[0] * w[1], e[1] * w[0]);
        let bound = 8.0 * U * (p1.abs() + p2.abs())
            + 2.0 * (e[0].abs() + e[1].abs()) * delta
            + f64::MIN_POSITIVE;
        p1 - p2 > bound
    })
}

/// The cheap stage of the filter, `O(k)` per probe: the gaps along a few directions
/// (the centroids' difference, then the vertex–vertex direction and the edge normals at
/// the extreme vertices, twice) bound the distance from below; point–edge distances at
/// the extreme vertices bound it from above; an extreme vertex strictly inside the other
/// polygon proves an overlap. `None` when none of these decides.
fn local_certificate(a: &[[f64; 2]], own_b: &[[f64; 2]], rel: &Relative, d: f64) -> Option<bool> {
    let q = &rel.q;
    let mean = |p: &[[f64; 2]]| {
        let s = p.iter().fold([0.0, 0.0], |s, v| [s[0] + v[0], s[1] + v[1]]);
        [s[0] / p.len() as f64, s[1] / p.len() as f64]
    };
    let (ca, cb) = (mean(a), mean(q));
    let mut n = [cb[0] - ca[0], cb[1] - ca[1]];
    let (ka, kb) = (a.len(), q.len());
    let normal = |p: &[[f64; 2]], i: usize, j: usize| {
        // outward normal of the counter-clockwise edge p[i] → p[j]
        [p[j][1] - p[i][1], p[i][0] - p[j][0]]
    };
    let mut best = f64::NEG_INFINITY;
    let (mut ia, mut ib) = (0, 0);
    for _ in 0..2 {
        let (g, i, j) = gap_along(a, q, rel.delta, n);
        (ia, ib) = (i, j);
        best = best.max(g);
        if best > d {
            return Some(true);
        }
        let candidates = [
            [q[ib][0] - a[ia][0], q[ib][1] - a[ia][1]],
            normal(a, ia, (ia + 1) % ka),
            normal(a, (ia + ka - 1) % ka, ia),
            // B's outward normals point towards A: their opposites separate
            normal(own_b, ib, (ib + 1) % kb).map(|x| -x),
            normal(own_b, (ib + kb - 1) % kb, ib).map(|x| -x),
        ];
        let mut next = n;
        let mut next_gap = f64::NEG_INFINITY;
        for c in candidates {
            let (g, _, _) = gap_along(a, q, rel.delta, c);
            if g > next_gap {
                (next, next_gap) = (c, g);
            }
        }
        best = best.max(next_gap);
        if best > d {
            return Some(true);
        }
        n = next;
    }
    // upper bounds: the extreme vertex of each against the other's edges at its extreme
    let err = 4.0 * rel.delta + 256.0 * U * rel.radius + f64::MIN_POSITIVE;
    let near = [
        point_segment(q[ib], a[ia], a[(ia + 1) % ka]),
        point_segment(q[ib], a[(ia + ka - 1) % ka], a[ia]),
        point_segment(a[ia], q[ib], q[(ib + 1) % kb]),
        point_segment(a[ia], q[(ib + kb - 1) % kb], q[ib]),
    ];
    if near.iter().any(|&t| t + err <= d) {
        return Some(false);
    }
    if strictly_inside(q[ib], a, a, rel.delta) || strictly_inside(a[ia], own_b, q, rel.delta) {
        return Some(false);
    }
    None
}

/// The exact decision, in big integers on the common scale of all inputs.
fn exact(a: &ExactPolygon, oa: [f64; 2], b: &ExactPolygon, ob: [f64; 2], d: f64) -> bool {
    let mut vals: Vec<f64> = Vec::with_capacity(2 * (a.v.len() + b.v.len()) + 5);
    vals.extend(a.v.iter().flatten());
    vals.extend(b.v.iter().flatten());
    vals.extend([oa[0], oa[1], ob[0], ob[1], d]);
    let ints = to_integers(&vals);
    let (na, nb) = (2 * a.v.len(), 2 * b.v.len());
    let off = &ints[na + nb..];
    let place = |c: &[BigInt], o: &[BigInt]| -> Vec<IntPoint> {
        c.chunks_exact(2)
            .map(|v| [&v[0] + &o[0], &v[1] + &o[1]])
            .collect()
    };
    let pa = place(&ints[..na], &off[0..2]);
    let pb = place(&ints[na..na + nb], &off[2..4]);
    if !separated(&pa, &pb) && !separated(&pb, &pa) {
        return false;
    }
    let d2 = &off[4] * &off[4];
    d2 == BigInt::ZERO || (!any_within(&pa, &pb, &d2) && !any_within(&pb, &pa, &d2))
}

/// Some edge of `p` has every point of `q` strictly on its outer side.
fn separated(p: &[IntPoint], q: &[IntPoint]) -> bool {
    let k = p.len();
    (0..k).any(|i| {
        let (s, t) = (&p[i], &p[(i + 1) % k]);
        q.iter().all(|v| cross_int(s, t, v) < BigInt::ZERO)
    })
}

/// Some vertex of `p` lies within squared distance `d2` of an edge of `q`.
fn any_within(p: &[IntPoint], q: &[IntPoint], d2: &BigInt) -> bool {
    let k = q.len();
    let dot = |a: &IntPoint, b: &IntPoint, c: &IntPoint, e: &IntPoint| {
        (&b[0] - &a[0]) * (&e[0] - &c[0]) + (&b[1] - &a[1]) * (&e[1] - &c[1])
    };
    p.iter().any(|v| {
        (0..k).any(|i| {
            let (s, t) = (&q[i], &q[(i + 1) % k]);
            let along = dot(s, v, s, t); // (v − s)·(t − s)
            let len2 = dot(s, t, s, t);
            if along <= BigInt::ZERO {
                dot(s, v, s, v) <= *d2
            } else if along >= len2 {
                dot(t, v, t, v) <= *d2
            } else {
                let c = cross_int(s, t, v);
                &c * &c <= d2 * &len2
            }
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(h: f64) -> ExactPolygon {
        ExactPolygon::hull(&[[-h, -h], [h, -h], [h, h], [-h, h]]).expect("square")
    }

    #[test]
    fn hull_drops_collinear_points_exactly() {
        // the middle point is 1 ulp left of the chord: kept; on the chord: dropped
        let on = ExactPolygon::hull(&[[0.0, 0.0], [0.5, 0.5], [1.0, 1.0], [1.0, 0.0]]);
        assert_eq!(on.map(|p| p.vertices().len()), Some(3));
        let off = ExactPolygon::hull(&[
            [0.0, 0.0],
            [0.5, 0.5000000000000001],
            [1.0, 1.0],
            [1.0, 0.0],
        ])
        .expect("hull");
        assert_eq!(off.vertices().len(), 4);
        off.assert_well_formed();
        assert!(ExactPolygon::hull(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_none());
        assert!(ExactPolygon::hull(&[[0.0, 0.0], [f64::NAN, 1.0], [2.0, 0.0]]).is_none());
    }

    #[test]
    fn touching_squares_are_not_apart_and_one_ulp_gap_is() {
        let s = square(0.5);
        assert!(!farther_than(&s, [0.0, 0.0], &s, [1.0, 0.0], 0.0));
        let gap = 1.0 + f64::EPSILON;
        assert!(farther_than(&s, [0.0, 0.0], &s, [gap, 0.0], 0.0));
        // the gap is ε: not farther than ε, farther than ε/2
        assert!(!farther_than(&s, [0.0, 0.0], &s, [gap, 0.0], f64::EPSILON));
        assert!(farther_than(
            &s,
            [0.0, 0.0],
            &s,
            [gap, 0.0],
            f64::EPSILON / 2.0
        ));
    }

    #[test]
    fn offsets_are_never_rounded_into_the_decision() {
        // 1e9 + 1 − 1e9 is exact, but 1e9 + 0.5 + 0.5 in f64 would lose the halves
        let s = square(0.25);
        let far = 1e9;
        assert!(!farther_than(&s, [far, 0.0], &s, [far + 0.5, 0.0], 0.0));
        assert!(farther_than(
            &s,
            [far, 0.0],
            &s,
            [far + 0.5000001192092896, 0.0],
            0.0
        ));
        // the decision at the threshold goes to the exact path and agrees
        for d in [0.0, 1e-9, 0.25, 1.0] {
            for dx in [0.5, 0.75, 1.25, 1.5] {
                let (oa, ob) = ([far, -far], [far + dx, -far]);
                assert_eq!(
                    farther_than(&s, oa, &s, ob, d),
                    farther_than_exact(&s, oa, &s, ob, d),
                    "d = {d}, dx = {dx}"
                );
            }
        }
    }

    #[test]
    fn bad_numbers_are_never_apart() {
        let s = square(1.0);
        for (o, d) in [
            ([f64::NAN, 0.0], 0.0),
            ([f64::INFINITY, 0.0], 0.0),
            ([100.0, 0.0], f64::NAN),
            ([100.0, 0.0], -1.0),
        ] {
            assert!(!farther_than(&s, [0.0, 0.0], &s, o, d));
        }
    }

    #[test]
    fn outward_sums_bracket_the_exact_sum() {
        for (a, b) in [(1e9, 0.1), (-3.0, 1e-20), (0.0, 0.0), (1e-310, 1e-310)] {
            let (lo, hi) = (sum_down(a, b), sum_up(a, b));
            assert!(lo < hi);
            // the exact sum a + b is bracketed: check with TwoSum's error term
            let (s, e) = two_sum(a, b);
            assert!(lo <= s && s <= hi);
            assert!((lo < s || e >= 0.0) && (hi > s || e <= 0.0));
        }
    }
}
