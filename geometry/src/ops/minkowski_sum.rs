//! Minkowski sum `P ⊕ Q = {p + q : p ∈ P, q ∈ Q}` in H-representation.
//!
//! * 2-D: exact `O(n + m)` merge of the two polygons' edge sequences by angle
//!   ([`crate::planar::ConvexPolygon::minkowski_sum`]).
//! * `P ⊕ Z` for a zonotope or box `Z = c + Σ[−gⱼ, gⱼ]`: one exact one-variable
//!   Fourier–Motzkin step per generator, since
//!   `P ⊕ [−g, g] = π_x{(x, t) : A(x − t g) ≤ b, |t| ≤ 1}`; then minimised.
//! * General `P ⊕ Q` (n-D): the projection `π_x{(x, y) : A_Q y ≤ b_Q, A_P(x − y) ≤ b_P}`,
//!   by Fourier–Motzkin with minimisation ([`crate::ops::projection`]).
//!
//! All three are exact; for lazy sums that are only queried through their support
//! function, use [`crate::MinkowskiSum`] instead.

use crate::error::check_dim;
use crate::{HPolytope, Result, Tolerance, Zonotope};

/// `P ⊕ Q` for two H-polytopes, minimised.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let p = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let q = HPolytope::from_box(&[0.0, 0.0], &[1.0, 2.0]).unwrap();
/// let s = p.minkowski_sum(&q).unwrap();
/// assert!(s.contains(&[2.0, 3.0]) && !s.contains(&[2.1, 0.0]));
/// ```
pub fn minkowski_sum(p: &HPolytope, q: &HPolytope, tol: &Tolerance) -> Result<HPolytope> {
    check_dim("Minkowski sum operand dimensions", p.dim(), q.dim())?;
    let n = p.dim();
    if n == 1 {
        let (bp, bq) = (
            crate::ops::bounding_box::bounding_box(p, tol)?,
            crate::ops::bounding_box::bounding_box(q, tol)?,
        );
        return HPolytope::from_box(&[bp.lo()[0] + bq.lo()[0]], &[bp.hi()[0] + bq.hi()[0]]);
    }
    if n == 2 {
        let (a, _) = crate::planar::polygon_of(p, tol)?;
        let (b, _) = crate::planar::polygon_of(q, tol)?;
        let s = a.minkowski_sum(&b, tol).ok_or(crate::GeometryError::Flat {
            what: "Minkowski sum",
            radius: 0.0,
        })?;
        return Ok(crate::planar::hpolytope_of(&s));
    }
    minkowski_sum_lifted(p, q, tol)
}

/// The general path of [`minkowski_sum`] (lifted projection), in any dimension ≥ 2;
/// for cross-checking the 2-D edge merge.
pub fn minkowski_sum_lifted(p: &HPolytope, q: &HPolytope, tol: &Tolerance) -> Result<HPolytope> {
    check_dim("Minkowski sum operand dimensions", p.dim(), q.dim())?;
    let n = p.dim();
    // lifted variables (x, y): rows A_P x − A_P y ≤ b_P and A_Q y ≤ b_Q
    let mut rows = Vec::with_capacity((p.n_rows() + q.n_rows()) * 2 * n);
    let mut b = Vec::new();
    for (a, bi) in p.halfspaces() {
        rows.extend_from_slice(a);
        rows.extend(a.iter().map(|v| -v));
        b.push(bi);
    }
    for (a, bi) in q.halfspaces() {
        rows.extend(std::iter::repeat_n(0.0, n));
        rows.extend_from_slice(a);
        b.push(bi);
    }
    let lifted = HPolytope::from_rows_unchecked(2 * n, &rows, &b);
    let keep: Vec<usize> = (0..n).collect();
    crate::ops::projection::project_fourier_motzkin(&lifted, &keep, tol)
}

/// `P ⊕ Z` for a zonotope `Z`, minimised (exact).
pub fn minkowski_sum_zonotope(p: &HPolytope, z: &Zonotope, tol: &Tolerance) -> Result<HPolytope> {
    check_dim(
        "Minkowski sum operand dimensions",
        p.dim(),
        z.center().len(),
    )?;
    let n = p.dim();
    let mut cur = crate::ops::transform::translated(p, z.center())?;
    if n == 2 {
        let (poly, _) = crate::planar::polygon_of(&cur, tol)?;
        let mut acc = poly;
        for g in z.generators() {
            let seg = [[-g[0], -g[1]], [g[0], g[1]]];
            acc = minkowski_segment_2d(&acc, seg, tol)?;
        }
        return Ok(crate::planar::hpolytope_of(&acc));
    }
    for g in z.generators() {
        // variables (x, t): a·x − (a·g) t ≤ b, t ≤ 1, −t ≤ 1
        let mut rows = Vec::with_capacity((cur.n_rows() + 2) * (n + 1));
        let mut b = Vec::with_capacity(cur.n_rows() + 2);
        for (a, bi) in cur.halfspaces() {
            rows.extend_from_slice(a);
            rows.push(-crate::sets::hpolytope::dot(a, g));
            b.push(bi);
        }
        for s in [1.0, -1.0] {
            rows.extend(std::iter::repeat_n(0.0, n));
            rows.push(s);
            b.push(1.0);
        }
        let lifted = HPolytope::from_rows_unchecked(n + 1, &rows, &b);
        cur = crate::ops::minimize::minimized(&crate::ops::projection::eliminate(&lifted, n), tol)?;
    }
    crate::ops::minimize::minimized(&cur, tol)
}

fn minkowski_segment_2d(
    poly: &crate::planar::ConvexPolygon,
    seg: [[f64; 2]; 2],
    tol: &Tolerance,
) -> Result<crate::planar::ConvexPolygon> {
    let pts: Vec<[f64; 2]> = poly
        .vertices()
        .iter()
        .flat_map(|v| seg.iter().map(move |s| [v[0] + s[0], v[1] + s[1]]))
        .collect();
    crate::planar::ConvexPolygon::hull(&pts, tol).ok_or(crate::GeometryError::Flat {
        what: "Minkowski sum",
        radius: 0.0,
    })
}
