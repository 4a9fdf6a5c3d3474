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
    /// coordinates, and so does one whose rows would move it beyond the tolerance to a
    /// point outside another row (nearly dependent tight rows). Returns how many
    /// vertices were kept as they were.
    pub fn refine(&mut self) -> usize {
        let n = self.n;
        let eps = self.eps();
        let mut kept = 0;
        for k in 0..self.n_vertices() {
            let z: Vec<usize> = self.inc[k].ones().collect();
            let old = &self.verts[k * n..(k + 1) * n];
            match solve_tight(self, &z, &self.b, eps) {
                // a move beyond the tolerance is kept only if the new point is inside
                // every row: nearly dependent tight rows do not pin a vertex down, and
                // their solution can lie far outside the polytope
                Some(v)
                    if v.iter().zip(old).all(|(a, b)| (a - b).abs() <= eps)
                        || (0..self.n_rows()).all(|i| dot(self.row(i), &v) <= self.b[i] + eps) =>
                {
                    self.verts[k * n..(k + 1) * n].copy_from_slice(&v);
                }
                _ => kept += 1,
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::dd::Bits;
    use crate::Tolerance;

    /// Two tight rows at a vertex that are nearly parallel pin it down only along one
    /// axis: solving them moves the vertex far along the other (here by ~500, outside
    /// another row), which is not rounding; `refine` keeps the vertex where it was. A
    /// well-posed vertex is recomputed exactly.
    #[test]
    fn refine_keeps_a_vertex_its_tight_rows_do_not_pin_down() {
        let d: f64 = 1e-11;
        let norm = (1.0 + d * d).sqrt();
        let near = [1.0 / norm, d / norm];
        let rows = vec![1.0, 0.0, near[0], near[1], 0.0, 1.0, 0.0, -1.0];
        // row 1 is tight at (1, 0) within the tolerance, exactly at (1, −500), which
        // row 3 (y ≥ −1) excludes
        let b = vec![1.0, near[0] - 5e-9, 2.0, 1.0];
        let mut inc = vec![Bits::new(4), Bits::new(4)];
        inc[0].set(0);
        inc[0].set(1);
        inc[1].set(0);
        inc[1].set(2);
        // the second vertex is (1, 2) up to a rounding-size error
        let verts = vec![1.0, 0.0, 1.0 + 1e-13, 2.0 - 1e-13];
        let mut p = DdPolytope::from_parts(2, rows, b, verts, inc, Tolerance::DEFAULT);
        assert!(p.eps() > 5e-9);
        assert_eq!(p.refine(), 1);
        assert_eq!(p.vertex(0), &[1.0, 0.0]);
        assert_eq!(p.vertex(1), &[1.0, 2.0]);
    }
}
