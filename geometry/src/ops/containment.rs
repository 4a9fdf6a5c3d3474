//! Containment `S ⊆ P` for any supported `S`: `h_S(aᵢ) ≤ bᵢ` for every row of `P`.
//!
//! Exact characterisation (a convex set lies in a polyhedron iff it lies in each of its
//! half-spaces); decided with the tolerance of [`crate::tolerance`].

use crate::error::check_dim;
use crate::{Deadline, HPolytope, Result, Support, Tolerance};
use rayon::prelude::*;

/// `maxᵢ (h_S(aᵢ) − bᵢ)`: `≤ 0` iff `S ⊆ P` (`−∞` when `P = ℝⁿ`), checking `deadline`
/// between rounds of [`MARGIN_ROWS_PER_CHECK`] rows (one support value each: an LP unless
/// `s` has a closed form); the value does not depend on the deadline.
///
/// ```
/// use stmpc_geometry::{HPolytope, Ball, Deadline, ops::containment::containment_margin};
/// let p = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let b = Ball::new(&[0.0, 0.0], 0.5).unwrap();
/// let m = containment_margin(&b, &p, &Deadline::NONE).unwrap();
/// assert!((m + 0.5).abs() < 1e-12);
/// let passed = Deadline::at(std::time::Instant::now());
/// assert!(containment_margin(&b, &p, &passed).is_err());
/// ```
///
/// # Errors
/// A dimension mismatch, a support value's error, and [`crate::GeometryError::Interrupted`]
/// once `deadline` has passed.
pub fn containment_margin<S: Support + ?Sized>(
    s: &S,
    p: &HPolytope,
    deadline: &Deadline,
) -> Result<f64> {
    check_dim("containment operand dimensions", p.dim(), s.dim())?;
    let per_row = |i: usize| s.support_value(p.row(i)).map(|h| h - p.b()[i]);
    let rows: Vec<usize> = (0..p.n_rows()).collect();
    // without a deadline, one round over every row
    let round_len = if deadline.instant().is_none() && deadline.stop_check().is_none() {
        rows.len().max(1)
    } else {
        MARGIN_ROWS_PER_CHECK
    };
    let mut worst = f64::NEG_INFINITY;
    for round in rows.chunks(round_len) {
        deadline.check("containment margin")?;
        let margins: Vec<Result<f64>> = if !s.is_closed_form() && round.len() > 16 {
            round.par_iter().map(|&i| per_row(i)).collect()
        } else {
            round.iter().map(|&i| per_row(i)).collect()
        };
        for m in margins {
            worst = worst.max(m?);
        }
    }
    Ok(worst)
}

/// Rows of [`containment_margin`] between two deadline checks.
pub const MARGIN_ROWS_PER_CHECK: usize = 64;

/// Points per block of [`scan_violations`]: the block's values (`rows × 128`) stay in cache.
const BLOCK: usize = 128;

/// `aᵢ·p_k − bᵢ` for every point `p_k` of `points` (row-major, `n` coordinates each) and
/// every row `i` of `q`: calls `visit(k, i, value)` for each value above `floor` and
/// returns the largest value (`−∞` when there are no points or no rows). The values are
/// computed by blocks of points as one matrix product each (faer), which is what makes
/// vertex-based containment cheap on sets with thousands of rows and vertices.
///
/// `visit` returns `false` to stop the scan early; the value returned is then the
/// largest seen so far.
///
/// # Panics
/// Never; a `points` length that is not a multiple of `q.dim()` ignores the remainder.
///
/// ```
/// use stmpc_geometry::{HPolytope, ops::containment::scan_violations};
/// let q = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let pts = [0.0, 0.0, 2.0, 0.5];
/// let mut outside = Vec::new();
/// let worst = scan_violations(&pts, &q, 0.0, |k, i, v| { outside.push((k, i, v)); true });
/// assert_eq!(worst, 1.0);
/// assert_eq!(outside.len(), 1);
/// ```
pub fn scan_violations(
    points: &[f64],
    q: &HPolytope,
    floor: f64,
    mut visit: impl FnMut(usize, usize, f64) -> bool,
) -> f64 {
    let (n, m) = (q.dim(), q.n_rows());
    if n == 0 || m == 0 {
        return f64::NEG_INFINITY;
    }
    let total = points.len() / n;
    let rows = faer::MatRef::from_row_major_slice(q.rows_flat(), m, n);
    let b = q.b();
    let mut vals = faer::Mat::<f64>::zeros(m, BLOCK.min(total));
    let mut worst = f64::NEG_INFINITY;
    for k0 in (0..total).step_by(BLOCK) {
        let kb = BLOCK.min(total - k0);
        let pts = faer::MatRef::from_row_major_slice(&points[k0 * n..(k0 + kb) * n], kb, n);
        let mut dst = vals.as_mut().subcols_mut(0, kb);
        faer::linalg::matmul::matmul(
            &mut dst,
            faer::Accum::Replace,
            rows,
            pts.transpose(),
            1.0,
            faer::Par::Seq,
        );
        for j in 0..kb {
            let col = vals.col_as_slice(j);
            let top = column_max(col, b);
            worst = worst.max(top);
            if top <= floor {
                continue;
            }
            for (i, (v, bi)) in col.iter().zip(b).enumerate() {
                let d = v - bi;
                if d > floor && !visit(k0 + j, i, d) {
                    return worst;
                }
            }
        }
    }
    worst
}

/// `maxᵢ (vᵢ − bᵢ)` in four lanes (so that it vectorises); `−∞` for empty slices.
fn column_max(v: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [f64::NEG_INFINITY; 4];
    let (vc, bc) = (v.chunks_exact(4), b.chunks_exact(4));
    let (vr, br) = (vc.remainder(), bc.remainder());
    for (x, y) in vc.zip(bc) {
        for k in 0..4 {
            let d = x[k] - y[k];
            lanes[k] = if d > lanes[k] { d } else { lanes[k] };
        }
    }
    let tail = vr.iter().zip(br).map(|(x, y)| x - y);
    lanes
        .into_iter()
        .chain(tail)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// `max_k maxᵢ (aᵢ·p_k − bᵢ)` over `points` (row-major, `q.dim()` coordinates each):
/// `≤ 0` iff their hull lies in `q` (exact, no LP). See [`scan_violations`].
pub fn points_margin(points: &[f64], q: &HPolytope) -> f64 {
    scan_violations(points, q, f64::INFINITY, |_, _, _| true)
}

/// Whether some point of `points` violates a row of `q` by more than `threshold`
/// (stops at the first such point). See [`scan_violations`].
pub fn points_exceed(points: &[f64], q: &HPolytope, threshold: f64) -> bool {
    scan_violations(points, q, threshold, |_, _, _| false) > threshold
}

/// `S ⊆ P` within `tol.distance(scale of P)`.
pub fn is_subset<S: Support + ?Sized>(s: &S, p: &HPolytope, tol: &Tolerance) -> Result<bool> {
    Ok(containment_margin(s, p, &Deadline::NONE)? <= tol.distance(p.scale()))
}

/// `maxᵢ (h_P(aᵢ) − bᵢ)` for two H-polytopes `P` (inner) and `Q` (outer). In 2-D it
/// reads `h_P` off the exact polygon of `P` (one half-plane intersection, then
/// a binary search per row) instead of one LP per row of `Q`.
///
/// # Errors
/// As [`containment_margin`]; in 2-D also when `P` is empty, flat or unbounded.
pub fn hpolytope_margin(p: &HPolytope, q: &HPolytope, tol: &Tolerance) -> Result<f64> {
    check_dim("containment operand dimensions", q.dim(), p.dim())?;
    if p.dim() != 2 {
        return containment_margin(p, q, &Deadline::NONE);
    }
    let (poly, _) = crate::planar::polygon_of(p, tol)?;
    Ok(polygon_margin(&poly, q))
}

/// Whether [`polygon_margin`] exceeds `threshold`, by the walk of
/// [`polygon_margin_sorted`] stopping at the first row that shows it
/// ([`crate::planar::fused::margin_sorted_exceeds`]); other rows take [`polygon_margin`].
pub fn polygon_margin_exceeds(
    p: &crate::planar::ConvexPolygon,
    q: &HPolytope,
    threshold: f64,
) -> bool {
    crate::planar::fused::margin_sorted_exceeds(p.vertices(), q.rows_flat(), q.b(), threshold)
        .unwrap_or_else(|| polygon_margin(p, q) > threshold)
}

/// [`polygon_margin`] in `O(V + m)` when `Q`'s rows turn once around in order (e.g. the
/// rows of a polygon, [`crate::planar::hpolytope_of`]), by one walk around `P`
/// ([`crate::planar::fused::margin_sorted`]); other rows take [`polygon_margin`].
pub fn polygon_margin_sorted(p: &crate::planar::ConvexPolygon, q: &HPolytope) -> f64 {
    crate::planar::fused::margin_sorted(p.vertices(), q.rows_flat(), q.b())
        .unwrap_or_else(|| polygon_margin(p, q))
}

/// `maxᵢ (h_P(aᵢ) − bᵢ)` for a polygon `P` and a 2-D H-polytope `Q`, `O((V + m) log V)`.
pub fn polygon_margin(p: &crate::planar::ConvexPolygon, q: &HPolytope) -> f64 {
    let h = p.support_many(q.halfspaces().map(|(a, _)| [a[0], a[1]]));
    h.iter()
        .zip(q.b())
        .map(|(h, b)| h - b)
        .fold(f64::NEG_INFINITY, f64::max)
}
