//! [`ConvexPolygon`]: the exact 2-D representation behind every `n = 2` fast path.

use crate::{GeometryError, Result, Tolerance};

/// A convex polygon as its vertices in counter-clockwise order, without repeated or
/// collinear vertices. Flat polygons (segments, points) are not represented: the
/// constructors report them.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPolygon {
    v: Vec<[f64; 2]>,
}

pub(super) fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// True when `a` lies within distance `d` of the chord `o → q` or right of it:
/// `cross(o, a, q) ≤ d·‖q − o‖` (cross = chord length × signed distance), compared in
/// squares so that no square root (or `hypot`) is taken on the hot path; `hypot` only
/// when the squares leave the finite range.
fn within_chord(o: [f64; 2], a: [f64; 2], q: [f64; 2], d: f64) -> bool {
    let c = cross(o, a, q);
    if c <= 0.0 {
        return true;
    }
    let (dx, dy) = (q[0] - o[0], q[1] - o[1]);
    // ‖q − o‖ ≤ |dx| + |dy|: a vertex this far from the chord is kept without the squares
    if c > d * (dx.abs() + dy.abs()) {
        return false;
    }
    let (lhs, rhs) = (c * c, d * d * (dx * dx + dy * dy));
    if lhs.is_finite() && rhs.is_finite() {
        lhs <= rhs
    } else {
        c <= d * dx.hypot(dy)
    }
}

impl ConvexPolygon {
    /// Vertices, counter-clockwise.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.v
    }

    /// Convex hull of points (Andrew's monotone chain, `O(k log k)`); collinear and
    /// repeated points are dropped. `None` when the hull has no area (all points on a
    /// line, within `tol`).
    pub fn hull(points: &[[f64; 2]], tol: &Tolerance) -> Option<ConvexPolygon> {
        let mut p: Vec<[f64; 2]> = points.to_vec();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        if p.len() < 3 {
            return None;
        }
        let scale = p
            .iter()
            .fold(1.0f64, |m, q| m.max(q[0].abs()).max(q[1].abs()));
        let tol_d = tol.distance(scale);
        let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
        for pass in 0..2 {
            let start = h.len();
            let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
                Box::new(p.iter())
            } else {
                Box::new(p.iter().rev())
            };
            for &q in iter {
                // drop h[-1] when it lies within `tol` of the chord h[-2] → q
                // (cross = chord length × distance)
                while h.len() >= start + 2 && {
                    within_chord(h[h.len() - 2], h[h.len() - 1], q, tol_d)
                } {
                    h.pop();
                }
                h.push(q);
            }
            h.pop();
        }
        let poly = ConvexPolygon { v: h };
        (poly.v.len() >= 3 && poly.area() > tol_d * scale).then_some(poly)
    }

    /// Signed area (positive for CCW), by the shoelace formula.
    pub fn area(&self) -> f64 {
        loop_area(&self.v)
    }

    /// The polygon of a loop that is already a strictly convex CCW polygon (the fused
    /// kernels' outputs, [`super::fused`]).
    pub(super) fn from_loop(v: Vec<[f64; 2]>) -> ConvexPolygon {
        ConvexPolygon { v }
    }

    /// `max_v d·v` and the maximising vertex (exact).
    pub fn support(&self, d: [f64; 2]) -> (f64, [f64; 2]) {
        let mut best = (f64::NEG_INFINITY, [0.0, 0.0]);
        for &v in &self.v {
            let h = d[0] * v[0] + d[1] * v[1];
            if h > best.0 {
                best = (h, v);
            }
        }
        best
    }

    /// `h(aᵢ)` for many directions: the extreme vertex in direction `a` starts the first
    /// edge turning past `a`'s edge angle. Directions already sorted by angle (cyclically;
    /// e.g. another polygon's rows) are swept in one merge, `O(V + m)`; others use a
    /// binary search on the edge angles each, `O(V + m log V)`.
    pub fn support_many(&self, dirs: impl Iterator<Item = [f64; 2]>) -> Vec<f64> {
        let k = self.v.len();
        let start = self.bottom();
        // vertex `i` counted from the bottom one (`i < 2k`), without integer division
        let vert = |i: usize| {
            let i = start + i;
            self.v[if i >= k { i - k } else { i }]
        };
        // from the bottom vertex, edge angles increase in [0, FULL_TURN)
        let ang = |e: [f64; 2]| {
            let a = pseudo_angle(e[1], e[0]);
            if a < 0.0 {
                a + FULL_TURN
            } else {
                a
            }
        };
        let edge_angle: Vec<f64> = (0..k).map(|i| ang(sub(vert(i + 1), vert(i)))).collect();
        // (direction, angle of the edge with outward normal a: a rotated by +90°)
        let dirs: Vec<([f64; 2], f64)> = dirs.map(|a| (a, ang([-a[1], a[0]]))).collect();
        // `j ≤ k`; the neighbours wrap without integer division
        let value = |a: [f64; 2], j: usize| {
            let j = if j >= k { j - k } else { j };
            let prev = if j == 0 { k - 1 } else { j - 1 };
            let next = if j + 1 == k { 0 } else { j + 1 };
            let dot = |v: [f64; 2]| a[0] * v[0] + a[1] * v[1];
            dot(vert(j)).max(dot(vert(prev))).max(dot(vert(next)))
        };
        let q = dirs.len();
        // a descent larger than rounding is the wrap; rounding-sized ones (nearly parallel
        // neighbours) are harmless: the value looks at the neighbouring vertices too
        const ROUNDING: f64 = 1e-9;
        let (mut descents, mut first_descent) = (0usize, 0usize);
        for i in 0..q.saturating_sub(1) {
            if dirs[i + 1].1 < dirs[i].1 - ROUNDING {
                descents += 1;
                first_descent = i;
            }
        }
        let cyclic = match descents {
            0 => Some(0),
            1 if dirs[q - 1].1 <= dirs[0].1 + ROUNDING => Some(first_descent + 1),
            _ => None,
        };
        let Some(first) = cyclic else {
            // unsorted directions: one binary search each
            return dirs
                .iter()
                .map(|&(a, phi)| value(a, edge_angle.partition_point(|t| *t < phi)))
                .collect();
        };
        // directions sorted by angle (e.g. the rows of another polygon, in order): one
        // merge-like sweep, O(V + m)
        let mut out = vec![0.0; q];
        let mut j = 0usize;
        for step in 0..q {
            let i = if first + step >= q {
                first + step - q
            } else {
                first + step
            };
            let (a, phi) = dirs[i];
            while j < k && edge_angle[j] < phi {
                j += 1;
            }
            out[i] = value(a, j);
        }
        out
    }

    /// The exact minimal H-representation: one unit outward normal per edge, as
    /// row-major `[a₀, a₁]` rows and right-hand sides.
    pub fn halfplanes(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.v.len();
        let mut rows = Vec::with_capacity(2 * n);
        let mut b = Vec::with_capacity(n);
        for i in 0..n {
            let (p, q) = (self.v[i], self.v[if i + 1 == n { 0 } else { i + 1 }]);
            let (ex, ey) = (q[0] - p[0], q[1] - p[1]);
            let len = (ex * ex + ey * ey).sqrt();
            let a = [ey / len, -ex / len];
            rows.extend_from_slice(&a);
            b.push(a[0] * p[0] + a[1] * p[1]);
        }
        (rows, b)
    }

    /// Removes repeated and collinear vertices from a CCW convex loop in one pass (`O(k)`);
    /// `None` if fewer than three vertices or no area remain.
    fn simplify_loop(pts: Vec<[f64; 2]>, tol: &Tolerance) -> Option<ConvexPolygon> {
        let mut v = Vec::with_capacity(pts.len());
        simplify_into(&pts, tol, &mut v).then_some(ConvexPolygon { v })
    }

    /// Index of the bottom-most (then left-most) vertex.
    pub(super) fn bottom(&self) -> usize {
        (0..self.v.len())
            .min_by(|&i, &j| {
                self.v[i][1]
                    .total_cmp(&self.v[j][1])
                    .then(self.v[i][0].total_cmp(&self.v[j][0]))
            })
            .unwrap_or(0)
    }

    /// Exact Minkowski sum by merging the two edge sequences by angle, `O(n + m)`.
    pub fn minkowski_sum(&self, other: &ConvexPolygon, tol: &Tolerance) -> Option<ConvexPolygon> {
        let (a, b) = (&self.v, &other.v);
        let (ia, ib) = (self.bottom(), other.bottom());
        let (na, nb) = (a.len(), b.len());
        let mut out = Vec::with_capacity(na + nb);
        let (mut i, mut j) = (0, 0);
        while i < na || j < nb {
            let p = a[(ia + i) % na];
            let q = b[(ib + j) % nb];
            out.push([p[0] + q[0], p[1] + q[1]]);
            let ea = sub(a[(ia + i + 1) % na], p);
            let eb = sub(b[(ib + j + 1) % nb], q);
            let c = ea[0] * eb[1] - ea[1] * eb[0];
            if j >= nb || (i < na && c > 0.0) {
                i += 1;
            } else if i >= na || c < 0.0 {
                j += 1;
            } else {
                i += 1;
                j += 1;
            }
        }
        ConvexPolygon::hull(&out, tol)
    }

    /// Exact `P ⊕ Z` for the 2-D zonotope `Z = c + Σ[−gⱼ, gⱼ]` (a segment when there is
    /// one generator) by merging edge sequences, `O(V + k log k)`.
    pub fn minkowski_sum_zonotope(
        &self,
        center: [f64; 2],
        gens: &[[f64; 2]],
        tol: &Tolerance,
    ) -> Option<ConvexPolygon> {
        // zonotope edges: 2g for g in the upper half-plane by increasing angle, then −2g
        let g = upper_generators(gens);
        let zb = g.iter().fold(center, |p, v| [p[0] - v[0], p[1] - v[1]]);
        let zedges: Vec<[f64; 2]> = g
            .iter()
            .map(|v| [2.0 * v[0], 2.0 * v[1]])
            .chain(g.iter().map(|v| [-2.0 * v[0], -2.0 * v[1]]))
            .collect();
        let (na, ia) = (self.v.len(), self.bottom());
        let pedges: Vec<[f64; 2]> = (0..na)
            .map(|i| sub(self.v[(ia + i + 1) % na], self.v[(ia + i) % na]))
            .collect();
        let start = self.v[ia];
        let mut p = [start[0] + zb[0], start[1] + zb[1]];
        let mut out = Vec::with_capacity(na + zedges.len());
        let (mut i, mut j) = (0, 0);
        // edge angles measured from the positive x axis in [0, 2π): pseudo angle + 4 mod 4
        let ang = |e: [f64; 2]| {
            let a = pseudo_angle(e[1], e[0]);
            if a < 0.0 {
                a + FULL_TURN
            } else {
                a
            }
        };
        let zang: Vec<f64> = zedges.iter().map(|&e| ang(e)).collect();
        // the angle of the polygon's next edge, computed once per edge
        let mut pang = pedges.first().map_or(f64::INFINITY, |&e| ang(e));
        while i < pedges.len() || j < zedges.len() {
            out.push(p);
            let take_p = j >= zedges.len() || (i < pedges.len() && pang <= zang[j]);
            let e = if take_p {
                i += 1;
                pang = pedges.get(i).map_or(f64::INFINITY, |&e| ang(e));
                pedges[i - 1]
            } else {
                j += 1;
                zedges[j - 1]
            };
            p = [p[0] + e[0], p[1] + e[1]];
        }
        Self::simplify_loop(out, tol)
    }

    /// `P ∩ {x : a·x ≤ b}` by one Sutherland–Hodgman pass, `O(V)`; `None` when the
    /// result has no area.
    pub fn clipped(&self, a: [f64; 2], b: f64, tol: &Tolerance) -> Option<ConvexPolygon> {
        let f = |p: [f64; 2]| a[0] * p[0] + a[1] * p[1] - b;
        if self.v.iter().all(|p| f(*p) <= 0.0) {
            return Some(self.clone());
        }
        let mut out = Vec::with_capacity(self.v.len() + 1);
        clip_pass(&self.v, a, b, &mut out);
        Self::simplify_loop(out, tol)
    }

    /// [`ConvexPolygon::clipped`], consuming `self`: a half-plane that cuts nothing returns
    /// the polygon itself, without a copy.
    pub fn into_clipped(self, a: [f64; 2], b: f64, tol: &Tolerance) -> Option<ConvexPolygon> {
        if self.v.iter().all(|p| a[0] * p[0] + a[1] * p[1] <= b) {
            Some(self)
        } else {
            self.clipped(a, b, tol)
        }
    }

    /// Maps every vertex by the 2×2 matrix `m` (row-major) plus `t`; a map with negative
    /// determinant reverses the order, which is restored. `None` if `m` is singular.
    pub fn mapped(&self, m: [[f64; 2]; 2], t: [f64; 2]) -> Option<ConvexPolygon> {
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let mut v: Vec<[f64; 2]> = self
            .v
            .iter()
            .map(|p| {
                [
                    m[0][0] * p[0] + m[0][1] * p[1] + t[0],
                    m[1][0] * p[0] + m[1][1] * p[1] + t[1],
                ]
            })
            .collect();
        if det < 0.0 {
            v.reverse();
        }
        Some(ConvexPolygon { v })
    }
}

/// [`ConvexPolygon::simplify_loop`] into `v` (cleared first): repeated and collinear
/// vertices of the CCW convex loop `pts` removed in one pass (`O(k)`); `false` if fewer
/// than three vertices or no area remain.
pub(super) fn simplify_into(pts: &[[f64; 2]], tol: &Tolerance, v: &mut Vec<[f64; 2]>) -> bool {
    let scale = pts
        .iter()
        .fold(1.0f64, |m, q| m.max(q[0].abs()).max(q[1].abs()));
    let d = tol.distance(scale);
    v.clear();
    for &q in pts {
        if v.last()
            .is_some_and(|p: &[f64; 2]| (p[0] - q[0]).abs() <= d && (p[1] - q[1]).abs() <= d)
        {
            continue;
        }
        while v.len() >= 2 {
            if within_chord(v[v.len() - 2], v[v.len() - 1], q, d) {
                v.pop();
            } else {
                break;
            }
        }
        v.push(q);
    }
    // close the loop: drop a last vertex equal to the first, then collinear ends
    while v.len() >= 2
        && (v[0][0] - v[v.len() - 1][0]).abs() <= d
        && (v[0][1] - v[v.len() - 1][1]).abs() <= d
    {
        v.pop();
    }
    loop {
        let k = v.len();
        if k < 3 {
            return false;
        }
        if within_chord(v[k - 2], v[k - 1], v[0], d) {
            v.pop();
        } else if within_chord(v[k - 1], v[0], v[1], d) {
            v.remove(0);
        } else {
            break;
        }
    }
    loop_area(v) > d * scale
}

/// Signed area of a loop (positive for CCW), by the shoelace formula.
pub(super) fn loop_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    0.5 * (0..n)
        .map(|i| cross([0.0, 0.0], v[i], v[if i + 1 == n { 0 } else { i + 1 }]))
        .sum::<f64>()
}

/// One Sutherland–Hodgman pass of the loop `v` against `a·x ≤ b`, into `out` (cleared
/// first), `O(V)`.
pub(super) fn clip_pass(v: &[[f64; 2]], a: [f64; 2], b: f64, out: &mut Vec<[f64; 2]>) {
    let f = |p: [f64; 2]| a[0] * p[0] + a[1] * p[1] - b;
    let k = v.len();
    out.clear();
    for i in 0..k {
        let (p, q) = (v[i], v[if i + 1 == k { 0 } else { i + 1 }]);
        let (fp, fq) = (f(p), f(q));
        if fp <= 0.0 {
            out.push(p);
        }
        if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
            let t = fp / (fp - fq);
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    }
}

/// The non-zero generators of a 2-D zonotope, each signed into the upper half-plane,
/// by increasing angle: the zonotope's edges are `2g` for these, then `−2g`.
pub(super) fn upper_generators(gens: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut g: Vec<[f64; 2]> = gens
        .iter()
        .filter(|v| v[0] != 0.0 || v[1] != 0.0)
        .map(|v| {
            if v[1] < 0.0 || (v[1] == 0.0 && v[0] < 0.0) {
                [-v[0], -v[1]]
            } else {
                *v
            }
        })
        .collect();
    g.sort_by(|a, b| pseudo_angle(a[1], a[0]).total_cmp(&pseudo_angle(b[1], b[0])));
    g
}

pub(super) fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// The result of a half-plane intersection.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanarCut {
    /// A polygon with non-empty interior; `edges[k]` is the input row supporting the edge
    /// from vertex `k` to vertex `k + 1`.
    Polygon {
        /// The polygon.
        polygon: ConvexPolygon,
        /// Input row of each edge.
        edges: Vec<usize>,
    },
    /// The intersection is empty.
    Empty,
    /// The intersection is a segment or a point (no interior).
    Flat,
}

/// Intersects the half-planes `aᵢ·x ≤ bᵢ` (unit-norm rows, row-major) exactly, by sorting
/// them by angle and sweeping with a deque, `O(m log m)`.
///
/// The rows of every edge of the result are input rows, unchanged, so the returned
/// representation is the exact minimal one. The vertices are checked against every
/// row; if the sweep was misled by near-parallel rows the computation is redone by
/// robust clipping (`O(m·k)`).
///
/// # Errors
/// [`GeometryError::Unbounded`] when the intersection is unbounded.
pub fn intersect_halfplanes(rows: &[f64], b: &[f64], tol: &Tolerance) -> Result<PlanarCut> {
    intersect_halfplanes_in(rows, b, tol, false, &mut HalfplaneScratch::default())
}

/// The buffers of a half-plane intersection, reused across calls by
/// [`super::fused::intersect_sorted_halfplanes`] (empty until first used).
#[derive(Debug, Clone, Default)]
pub struct HalfplaneScratch {
    angle: Vec<f64>,
    sorted: Vec<(f64, usize)>,
    uniq: Vec<(f64, usize)>,
    dq: Vec<usize>,
    theta: Vec<f64>,
}

impl HalfplaneScratch {
    /// The pseudo-angle of each edge direction of the last polygon computed on these
    /// buffers (edge `k` from vertex `k` to `k + 1`), or nothing when the last call did
    /// not end with a verified sweep.
    pub fn edge_angles(&self) -> &[f64] {
        &self.theta
    }
}

/// Rotates `order` (rows as `(pseudo-angle, index)`) to increasing angle when it is a
/// rotation of a strictly increasing sequence (e.g. a polygon's rows in edge order), in
/// `O(m)`; `false` (unchanged) otherwise.
fn rotate_if_cyclically_sorted(order: &mut [(f64, usize)]) -> bool {
    let m = order.len();
    let start = (0..m)
        .min_by(|&i, &j| order[i].0.total_cmp(&order[j].0))
        .unwrap_or(0);
    let increasing = (1..m).all(|s| {
        let (i, j) = (wrap(start + s - 1, m), wrap(start + s, m));
        order[j].0 > order[i].0
    });
    if increasing {
        order.rotate_left(start);
    }
    increasing
}

/// [`intersect_halfplanes`] on the buffers `s`; with `presorted`, rows already in
/// cyclic angle order (checked, `O(m)`) skip the sort, and the sweep tests a vertex against a
/// row without the division (the same set up to rounding).
pub(super) fn intersect_halfplanes_in(
    rows: &[f64],
    b: &[f64],
    tol: &Tolerance,
    presorted: bool,
    s: &mut HalfplaneScratch,
) -> Result<PlanarCut> {
    let m = b.len();
    let scale = b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let eps = tol.distance(scale);
    s.theta.clear();
    s.angle.clear();
    s.angle
        .extend((0..m).map(|i| pseudo_angle(rows[2 * i], -rows[2 * i + 1])));
    let order = &mut s.sorted;
    order.clear();
    order.extend(s.angle.iter().enumerate().map(|(i, &t)| (t, i)));
    if !(presorted && rotate_if_cyclically_sorted(order)) {
        order.sort_by(|x, y| x.0.total_cmp(&y.0).then(b[x.1].total_cmp(&b[y.1])));
    }
    // keep the tightest row of each direction (near-equal angles need not sort by b,
    // and the directions −π and π are the same)
    let uniq = &mut s.uniq;
    uniq.clear();
    for &(theta, i) in order.iter() {
        match uniq.last_mut() {
            Some(last) if theta - last.0 <= tol.angle => {
                if b[i] < b[last.1] {
                    *last = (last.0, i);
                }
            }
            _ => uniq.push((theta, i)),
        }
    }
    if uniq.len() >= 2 && uniq[0].0 + FULL_TURN - uniq[uniq.len() - 1].0 <= tol.angle {
        let (first, last) = (uniq[0].1, uniq[uniq.len() - 1].1);
        if b[last] < b[first] {
            uniq[0].1 = last;
        }
        uniq.pop();
    }
    let order = &s.uniq;
    if !covers_all_directions(order) {
        let dir = unbounded_direction(rows, order);
        return Err(GeometryError::Unbounded {
            what: "intersection of half-planes",
            direction: dir.to_vec(),
        });
    }
    let line = |i: usize| ([rows[2 * i], rows[2 * i + 1]], b[i]);
    let meet = |i: usize, j: usize| -> Option<[f64; 2]> {
        let ((a1, b1), (a2, b2)) = (line(i), line(j));
        let det = a1[0] * a2[1] - a1[1] * a2[0];
        if det.abs() <= tol.angle {
            return None;
        }
        Some([
            (b1 * a2[1] - b2 * a1[1]) / det,
            (a1[0] * b2 - a2[0] * b1) / det,
        ])
    };
    let outside = |p: Option<[f64; 2]>, k: usize| -> bool {
        p.is_none_or(|p| {
            let (a, bk) = line(k);
            a[0] * p[0] + a[1] * p[1] - bk > eps
        })
    };
    // `outside(meet(i, j), k)` without the division (the sorted path): the sign of
    // `a_k·(x, y) − b_k·det` against `eps·det`, for `meet(i, j) = (x, y) / det`
    let cut_off = |i: usize, j: usize, k: usize| -> bool {
        let ((a1, b1), (a2, b2)) = (line(i), line(j));
        let det = a1[0] * a2[1] - a1[1] * a2[0];
        if det.abs() <= tol.angle {
            return true;
        }
        let (x, y) = (b1 * a2[1] - b2 * a1[1], a1[0] * b2 - a2[0] * b1);
        let (a, bk) = line(k);
        let f = a[0] * x + a[1] * y - bk * det;
        if det > 0.0 {
            f > eps * det
        } else {
            f < eps * det
        }
    };
    let head = if presorted {
        sweep(order, cut_off, &mut s.dq)
    } else {
        sweep(order, |i, j, k| outside(meet(i, j), k), &mut s.dq)
    };
    let cut = finish(rows, b, tol, &meet, s, head);
    if cut.is_none() {
        s.theta.clear();
    }
    cut.or_else(|| Some(clip(rows, b, tol)))
        .ok_or(GeometryError::Solver {
            backend: "planar",
            reason: "half-plane intersection failed".into(),
        })
}

/// The deque sweep over the rows `order` (by increasing angle), with `cut_off(i, j, k)`:
/// row `k` cuts off the meeting point of lines `i` and `j`. The bounding lines are left
/// in `dq[head..]` (the deque as a vector, rows only pushed at the back); returns `head`.
fn sweep(
    order: &[(f64, usize)],
    cut_off: impl Fn(usize, usize, usize) -> bool,
    dq: &mut Vec<usize>,
) -> usize {
    dq.clear();
    let mut head = 0usize;
    for &(_, k) in order {
        while dq.len() - head >= 2 && cut_off(dq[dq.len() - 2], dq[dq.len() - 1], k) {
            dq.pop();
        }
        while dq.len() - head >= 2 && cut_off(dq[head], dq[head + 1], k) {
            head += 1;
        }
        dq.push(k);
    }
    while dq.len() - head >= 3 && cut_off(dq[dq.len() - 2], dq[dq.len() - 1], dq[head]) {
        dq.pop();
    }
    while dq.len() - head >= 3 && cut_off(dq[head], dq[head + 1], dq[dq.len() - 1]) {
        head += 1;
    }
    head
}

/// A monotone stand-in for `atan2(y, x)` with range `(−2, 2]` (a full turn is 4, a half
/// turn exactly 2): the "diamond angle", without trigonometry.
pub(crate) fn pseudo_angle(y: f64, x: f64) -> f64 {
    let p = y / (x.abs() + y.abs());
    if x >= 0.0 {
        p
    } else if y >= 0.0 {
        2.0 - p
    } else {
        -2.0 - p
    }
}

/// A full turn in [`pseudo_angle`] units.
pub(super) const FULL_TURN: f64 = 4.0;

/// True if the normals leave no closed half-circle of directions uncovered (the
/// intersection is then bounded, if non-empty).
fn covers_all_directions(order: &[(f64, usize)]) -> bool {
    let k = order.len();
    k >= 3
        && (0..k).all(|i| {
            let next = if i + 1 < k {
                order[i + 1].0
            } else {
                order[0].0 + FULL_TURN
            };
            next - order[i].0 < FULL_TURN / 2.0 - 1e-12
        })
}

/// A recession direction of an unbounded intersection: the bisector of the largest gap
/// between consecutive normals.
fn unbounded_direction(rows: &[f64], order: &[(f64, usize)]) -> [f64; 2] {
    let k = order.len();
    if k == 0 {
        return [1.0, 0.0];
    }
    let normal = |i: usize| f64::atan2(rows[2 * order[i].1 + 1], rows[2 * order[i].1]);
    let mut best = (f64::NEG_INFINITY, 0.0);
    for i in 0..k {
        let next = if i + 1 < k {
            order[i + 1].0
        } else {
            order[0].0 + FULL_TURN
        };
        if next - order[i].0 > best.0 {
            let (a, mut b) = (normal(i), normal((i + 1) % k));
            if b <= a {
                b += 2.0 * std::f64::consts::PI;
            }
            best = (next - order[i].0, 0.5 * (a + b));
        }
    }
    // the normals' gap bisector points where no row constrains the set
    [best.1.cos(), best.1.sin()]
}

/// `i mod k` for `i < 2k`, without an integer division.
fn wrap(i: usize, k: usize) -> usize {
    if i >= k {
        i - k
    } else {
        i
    }
}

type Meet<'a> = dyn Fn(usize, usize) -> Option<[f64; 2]> + 'a;

/// Builds the polygon from the deque's lines and verifies it against every row
/// (`sorted`: every row as `(pseudo-angle, index)`, by increasing angle).
fn finish(
    rows: &[f64],
    b: &[f64],
    tol: &Tolerance,
    meet: &Meet<'_>,
    s: &mut HalfplaneScratch,
    head: usize,
) -> Option<PlanarCut> {
    let (sorted, lines, angle, theta) = (&s.sorted, &s.dq[head..], &s.angle, &mut s.theta);
    let scale = b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let eps = tol.distance(scale);
    if lines.len() < 3 {
        return None;
    }
    let k = lines.len();
    let mut verts = Vec::with_capacity(k);
    let mut edges = Vec::with_capacity(k);
    for i in 0..k {
        let p = meet(lines[wrap(i + k - 1, k)], lines[i])?;
        // vertex p starts edge along line i
        if verts
            .last()
            .is_some_and(|q: &[f64; 2]| (q[0] - p[0]).abs() <= eps && (q[1] - p[1]).abs() <= eps)
        {
            edges.pop();
            verts.pop();
        }
        verts.push(p);
        edges.push(lines[i]);
    }
    if verts.len() >= 2 {
        let (f, l) = (verts[0], verts[verts.len() - 1]);
        if (f[0] - l[0]).abs() <= eps && (f[1] - l[1]).abs() <= eps {
            verts.pop();
            edges.pop();
        }
    }
    // verification: the polygon is strictly convex and every input row holds at the
    // vertex extreme in its normal direction. The rows come by increasing angle, so that
    // vertex is found by one merge with the edge angles (`O(m + k)`, instead of checking
    // every vertex against every row)
    let k = verts.len();
    if k < 3 {
        return None;
    }
    for i in 0..k {
        let (p, q, r) = (verts[i], verts[wrap(i + 1, k)], verts[wrap(i + 2, k)]);
        if cross(p, q, r) <= 0.0 {
            return None;
        }
    }
    theta.clear();
    theta.extend(edges.iter().map(|&e| angle[e]));
    if theta.windows(2).any(|w| w[1] <= w[0]) {
        return None;
    }
    // `first`: the first edge whose angle exceeds the row's (`partition_point`)
    let mut first = 0usize;
    for &(phi, i) in sorted {
        while first < k && theta[first] <= phi {
            first += 1;
        }
        let j = if first == k { 0 } else { first };
        for v in [verts[j], verts[wrap(j + 1, k)], verts[wrap(j + k - 1, k)]] {
            if rows[2 * i] * v[0] + rows[2 * i + 1] * v[1] - b[i] > 10.0 * eps {
                return None;
            }
        }
    }
    let poly = ConvexPolygon { v: verts };
    if poly.v.len() < 3 || poly.area() <= eps * scale {
        return None;
    }
    Some(PlanarCut::Polygon {
        polygon: poly,
        edges,
    })
}

/// Robust fallback: Sutherland–Hodgman clipping of a large box by every row.
fn clip(rows: &[f64], b: &[f64], tol: &Tolerance) -> PlanarCut {
    let scale = b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let eps = tol.distance(scale);
    let r = 1e6 * scale;
    let mut poly: Vec<([f64; 2], usize)> = vec![
        ([-r, -r], usize::MAX),
        ([r, -r], usize::MAX),
        ([r, r], usize::MAX),
        ([-r, r], usize::MAX),
    ];
    for i in 0..b.len() {
        let a = [rows[2 * i], rows[2 * i + 1]];
        let f = |p: [f64; 2]| a[0] * p[0] + a[1] * p[1] - b[i];
        let mut out = Vec::with_capacity(poly.len() + 1);
        for k in 0..poly.len() {
            let (p, ep) = poly[k];
            let (q, _) = poly[(k + 1) % poly.len()];
            let (fp, fq) = (f(p), f(q));
            if fp <= 0.0 {
                out.push((p, ep));
            }
            if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
                let t = fp / (fp - fq);
                let x = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
                // the new vertex starts an edge along row i if we are leaving, else along ep
                out.push((x, if fp < 0.0 { i } else { ep }));
            }
        }
        poly = out;
        if poly.len() < 3 {
            return if poly.is_empty() {
                PlanarCut::Empty
            } else {
                PlanarCut::Flat
            };
        }
    }
    // drop near-duplicate vertices
    let mut v: Vec<([f64; 2], usize)> = Vec::with_capacity(poly.len());
    for (p, e) in poly {
        if v.last()
            .is_some_and(|(q, _)| (q[0] - p[0]).abs() <= eps && (q[1] - p[1]).abs() <= eps)
        {
            v.pop();
        }
        v.push((p, e));
    }
    while v.len() >= 2 {
        let (f, l) = (v[0].0, v[v.len() - 1].0);
        if (f[0] - l[0]).abs() <= eps && (f[1] - l[1]).abs() <= eps {
            v.pop();
        } else {
            break;
        }
    }
    let polygon = ConvexPolygon {
        v: v.iter().map(|x| x.0).collect(),
    };
    if polygon.v.len() < 3 || polygon.area() <= eps * scale {
        return if polygon.v.is_empty() {
            PlanarCut::Empty
        } else {
            PlanarCut::Flat
        };
    }
    PlanarCut::Polygon {
        polygon,
        edges: v.iter().map(|x| x.1).collect(),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod support_tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// `support_many` against the brute-force maximum over the vertices, for directions
    /// sorted by angle from every starting offset (the merge path) and in random order
    /// (the binary-search path).
    #[test]
    fn support_many_matches_brute_force() {
        let mut r = StdRng::seed_from_u64(23);
        let tol = Tolerance::DEFAULT;
        for case in 0..200 {
            let pts: Vec<[f64; 2]> = (0..3 + case % 50)
                .map(|_| [100.0 * r.random::<f64>() - 50.0, 3.0 * r.random::<f64>()])
                .collect();
            let Some(p) = ConvexPolygon::hull(&pts, &tol) else {
                continue;
            };
            let other = ConvexPolygon::hull(
                &(0..40)
                    .map(|_| [r.random::<f64>() - 0.5, r.random::<f64>() - 0.5])
                    .collect::<Vec<_>>(),
                &tol,
            )
            .unwrap();
            let (rows, _) = other.halfplanes();
            let mut dirs: Vec<[f64; 2]> = rows.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
            let brute = |a: [f64; 2]| {
                p.vertices()
                    .iter()
                    .map(|v| a[0] * v[0] + a[1] * v[1])
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            for shift in [0, 1, dirs.len() / 2] {
                dirs.rotate_left(shift);
                let h = p.support_many(dirs.iter().copied());
                for (a, hv) in dirs.iter().zip(&h) {
                    assert!(
                        (hv - brute(*a)).abs() <= 1e-9 * (1.0 + hv.abs()),
                        "sorted, case {case}"
                    );
                }
            }
            // random order
            for i in (1..dirs.len()).rev() {
                dirs.swap(i, r.random_range(0..=i));
            }
            let h = p.support_many(dirs.iter().copied());
            for (a, hv) in dirs.iter().zip(&h) {
                assert!(
                    (hv - brute(*a)).abs() <= 1e-9 * (1.0 + hv.abs()),
                    "random, case {case}"
                );
            }
        }
    }
}
