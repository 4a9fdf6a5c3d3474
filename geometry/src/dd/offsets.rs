//! Moving every facet at once while the combinatorial type stays: `{x : Ax ≤ b'}` from
//! `{x : Ax ≤ b}` when `b'` is close to `b`.
//!
//! Each vertex `v`, tight at the rows `Z(v)`, moves to the solution `v'` of
//! `a_i·v' = b'_i (i ∈ Z(v))`. If every `v'` exists, is tight at exactly `Z(v)` and lies
//! strictly inside every other row, then `v'` has the normal cone `cone{aᵢ : i ∈ Z(v)}`
//! of `v`, these cones cover `ℝⁿ` as before, so `h_{P'}(c) = max c·v'` in every
//! direction: the `v'` are all the vertices of `P'`, with the same incidence, and every
//! row is still a facet. Otherwise the type changes and the caller cuts instead.

use super::DdPolytope;
use crate::sets::hpolytope::dot;

impl DdPolytope {
    /// The polytope with right-hand sides `b`, when its combinatorial type is that of
    /// `self` (then with the same incidence); `None` when the type changes (or `b` has
    /// the wrong length), in which case cut by the rows instead.
    pub fn with_offsets(&self, b: &[f64]) -> Option<DdPolytope> {
        let n = self.n;
        if b.len() != self.n_rows() || b.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut out = self.clone();
        out.b = b.to_vec();
        let eps = out.eps();
        for k in 0..self.n_vertices() {
            let z: Vec<usize> = self.inc[k].ones().collect();
            let v = solve_tight(self, &z, b, eps)?;
            out.verts[k * n..(k + 1) * n].copy_from_slice(&v);
        }
        // strictly inside every row that is not tight
        let mut inside = true;
        crate::ops::containment::scan_violations(
            &out.verts,
            &out.to_hpolytope(),
            -eps,
            |k, i, _| {
                inside = out.inc[k].get(i);
                inside
            },
        );
        inside.then_some(out)
    }
}

impl DdPolytope {
    /// Recomputes every vertex from its tight rows (the solution of `aᵢ·v = bᵢ` for
    /// `i ∈ Z(v)`), so that rounding carried through maps and sums does not accumulate
    /// in the vertices: the incidence decides the combinatorics, and the vertices must
    /// stay within the tolerance of their rows for the next cut to read it right. A
    /// vertex whose rows do not determine a point within the tolerance keeps its
    /// coordinates. Returns how many vertices were kept as they were.
    pub fn refine(&mut self) -> usize {
        let n = self.n;
        let eps = self.eps();
        let mut kept = 0;
        for k in 0..self.n_vertices() {
            let z: Vec<usize> = self.inc[k].ones().collect();
            match solve_tight(self, &z, &self.b, eps) {
                Some(v) => self.verts[k * n..(k + 1) * n].copy_from_slice(&v),
                None => kept += 1,
            }
        }
        kept
    }
}

/// The point tight at the rows `z` (at right-hand sides `b`), from `n` pivot rows by
/// Gaussian elimination with partial pivoting; `None` when the rows have rank `< n` or a
/// row of `z` is not tight at the solution.
fn solve_tight(p: &DdPolytope, z: &[usize], b: &[f64], eps: f64) -> Option<Vec<f64>> {
    let n = p.n;
    let mut m: Vec<Vec<f64>> = z
        .iter()
        .map(|&i| p.row(i).iter().copied().chain([b[i]]).collect())
        .collect();
    let mut pivots = Vec::with_capacity(n);
    for (r, c) in (0..n).enumerate() {
        let best = (r..m.len()).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))?;
        if m[best][c].abs() <= 1e-12 {
            return None;
        }
        m.swap(r, best);
        let row_r = m[r].clone();
        for (x, row) in m.iter_mut().enumerate() {
            if x != r {
                let f = row[c] / row_r[c];
                row.iter_mut().zip(&row_r).for_each(|(a, b)| *a -= f * b);
            }
        }
        pivots.push(r);
    }
    let v: Vec<f64> = (0..n).map(|c| m[pivots[c]][n] / m[pivots[c]][c]).collect();
    z.iter()
        .all(|&i| (dot(p.row(i), &v) - b[i]).abs() <= eps)
        .then_some(v)
}
