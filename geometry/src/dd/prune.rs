//! Redundancy removal from the incidence alone.
//!
//! Row `i` is a facet iff its tight vertices `V(i)` number at least `n` and no other row
//! `k` has `V(k) ⊋ V(i)` (the face `{aᵢ·x = bᵢ} ∩ P` would then be a proper face of the
//! facet `k`). Two rows with the same `V(i)` are the same facet; the one with the smaller
//! right-hand side (the inner one) is kept. A row `k` with `V(k) ⊇ V(i)` is tight at
//! every vertex of `V(i)`, so it is searched only among the rows tight at one of them.

use super::{Bits, DdPolytope};
use crate::{Context, Deadline, GeometryError, HPolytope, Result};

impl DdPolytope {
    /// Drops every row that is not a facet; returns how many were dropped.
    ///
    /// A row with no tight vertex is dropped on the incidence alone. A row that is tight
    /// somewhere but whose vertices lie in another row's is dropped only after an LP
    /// confirms that the other rows imply it (within [`DdPolytope::eps`]): on polytopes
    /// with features below the tolerance the incidence can be incomplete, and a facet
    /// dropped on its word would make the set larger than it is.
    ///
    /// # Errors
    /// [`GeometryError::IncidenceLost`] when the LP finds such a row to be a facet (the
    /// polytope is left unchanged; recompute it by another method), or an LP failure;
    /// [`GeometryError::Interrupted`] once `deadline` has passed (checked before each LP;
    /// the polytope is then unchanged).
    pub fn prune(&mut self, deadline: &Deadline) -> Result<usize> {
        let n = self.n;
        let m = self.n_rows();
        let lists = self.vertex_lists(None);
        let keep: Vec<bool> = (0..m).map(|i| self.is_facet(i, &lists, n)).collect();
        let dropped = keep.iter().filter(|k| !**k).count();
        if dropped == 0 {
            return Ok(0);
        }
        self.confirm_redundant(&keep, &lists, deadline)?;
        let mut map = vec![None; m];
        let mut next = 0;
        let (mut rows, mut b) = (Vec::new(), Vec::new());
        for i in (0..m).filter(|&i| keep[i]) {
            map[i] = Some(next);
            next += 1;
            rows.extend_from_slice(self.row(i));
            b.push(self.b[i]);
        }
        self.rows = rows;
        self.b = b;
        self.inc = self.inc.iter().map(|z| z.remapped(&map, next)).collect();
        Ok(dropped)
    }

    /// [`DdPolytope::prune`], and when the incidence has lost track of a facet
    /// ([`GeometryError::IncidenceLost`]), both representations anew from the
    /// H-representation ([`DdPolytope::from_hpolytope`]):
    /// the rows are exact whatever the vertices, so nothing is lost but time. The
    /// vertices, inexact as they are, still point at the facets: the minimisation's
    /// certificate rays are shot towards the centroid of each row's tight vertices
    /// (the result is the same, sooner: on vehicle4_coupled's exact `T⁴`, rebuilt from
    /// 13,942 rows, 9,020 facets are certified so).
    /// Returns whether it rebuilt.
    ///
    /// # Errors
    /// An LP failure, or those of [`DdPolytope::from_hpolytope`];
    /// [`GeometryError::Interrupted`] once `deadline` has passed (checked before each LP
    /// of the pruning and as [`DdPolytope::from_hpolytope`] does in the rebuild; the
    /// polytope is then unchanged).
    pub fn prune_or_rebuild(&mut self, deadline: &Deadline) -> Result<bool> {
        match self.prune(deadline) {
            Ok(_) => Ok(false),
            Err(GeometryError::IncidenceLost { .. }) => {
                let targets: Vec<Option<Vec<f64>>> = self
                    .vertex_lists(None)
                    .iter()
                    .map(|l| (!l.is_empty()).then(|| self.mean_of(l)))
                    .collect();
                *self = DdPolytope::from_hpolytope_towards(
                    &self.to_hpolytope(),
                    &targets,
                    Context::new(&self.tol).until(deadline),
                )?;
                Ok(true)
            }
            Err(e) => Err(e),
        }
    }

    /// The mean of the vertices `vs`.
    fn mean_of(&self, vs: &[usize]) -> Vec<f64> {
        let mut c = vec![0.0; self.n];
        for &k in vs {
            c.iter_mut()
                .zip(self.vertex(k))
                .for_each(|(ci, x)| *ci += x);
        }
        c.iter_mut().for_each(|ci| *ci /= vs.len().max(1) as f64);
        c
    }

    /// Every dropped row that is tight at some vertex is implied by the kept rows.
    fn confirm_redundant(
        &self,
        keep: &[bool],
        lists: &[Vec<usize>],
        deadline: &Deadline,
    ) -> Result<()> {
        let doubtful: Vec<usize> = (0..keep.len())
            .filter(|&i| !keep[i] && !lists[i].is_empty())
            .collect();
        if doubtful.is_empty() {
            return Ok(());
        }
        let (mut rows, mut b) = (Vec::new(), Vec::new());
        for i in (0..keep.len()).filter(|&i| keep[i]) {
            rows.extend_from_slice(self.row(i));
            b.push(self.b[i]);
        }
        let kept = HPolytope::from_normalized(self.n, rows, b);
        let eps = self.eps();
        for i in doubtful {
            deadline.check("redundancy removal from the incidence (LP confirmations)")?;
            let s =
                crate::lp::maximize(&kept, self.row(i), crate::lp::LpBackend::Simplex, &self.tol)?;
            let excess = match s.status {
                crate::lp::LpStatus::Optimal => s.value - self.b[i],
                crate::lp::LpStatus::Unbounded => f64::INFINITY,
                crate::lp::LpStatus::Infeasible => continue,
            };
            if excess > eps {
                return Err(GeometryError::IncidenceLost { row: i, excess });
            }
        }
        Ok(())
    }

    fn is_facet(&self, i: usize, lists: &[Vec<usize>], n: usize) -> bool {
        let vi = &lists[i];
        if vi.len() < n {
            return false;
        }
        let mut mask = Bits::new(self.n_vertices());
        vi.iter().for_each(|&k| mask.set(k));
        // rows tight at every vertex of V(i): candidates from its first vertex
        let dominated = self.inc[vi[0]].ones().find(|&k| {
            k != i
                && lists[k].len() >= vi.len()
                && vi.iter().all(|&v| self.inc[v].get(k))
                && (lists[k].len() > vi.len() || (self.b[k], k) < (self.b[i], i))
        });
        match dominated {
            None => true,
            // The incidence says "not a facet". Near-degenerate vertices (closer to a
            // hyperplane than the tolerance) can be marked tight where they are not, so
            // the verdict is checked geometrically: a row whose tight vertices span a
            // hyperplane is a facet, unless it is the same hyperplane as `k`.
            Some(k) => self.spans_hyperplane(vi) && !self.same_hyperplane(i, k),
        }
    }

    /// The points `V(i)` have affine rank `n − 1` (Gaussian elimination of the
    /// differences with full pivoting, relative threshold `10⁻⁹`).
    fn spans_hyperplane(&self, vi: &[usize]) -> bool {
        let n = self.n;
        let v0 = self.vertex(vi[0]);
        let mut m: Vec<Vec<f64>> = vi[1..]
            .iter()
            .map(|&k| self.vertex(k).iter().zip(v0).map(|(a, b)| a - b).collect())
            .collect();
        let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        if scale == 0.0 {
            return n == 1;
        }
        let mut rank = 0;
        let mut cols: Vec<usize> = (0..n).collect();
        while rank < n && rank < m.len() {
            let (mut br, mut bc, mut best) = (rank, rank, 0.0);
            for (r, row) in m.iter().enumerate().skip(rank) {
                for (c, &col) in cols.iter().enumerate().skip(rank) {
                    if row[col].abs() > best {
                        (br, bc, best) = (r, c, row[col].abs());
                    }
                }
            }
            if best <= 1e-9 * scale {
                break;
            }
            m.swap(rank, br);
            cols.swap(rank, bc);
            let p = m[rank].clone();
            let pc = cols[rank];
            for row in m.iter_mut().skip(rank + 1) {
                let f = row[pc] / p[pc];
                row.iter_mut().zip(&p).for_each(|(a, b)| *a -= f * b);
            }
            rank += 1;
        }
        rank + 1 >= n
    }

    /// Rows `i` and `k` describe the same hyperplane (normals within the angle
    /// tolerance, offsets within [`DdPolytope::eps`]).
    fn same_hyperplane(&self, i: usize, k: usize) -> bool {
        let close = self
            .row(i)
            .iter()
            .zip(self.row(k))
            .all(|(a, b)| (a - b).abs() <= self.tol.angle.max(1e-9));
        close && (self.b[i] - self.b[k]).abs() <= self.eps()
    }

    /// The pairs of facets `(i, j)`, `i < j`, that meet in a ridge (an `(n − 2)`-face),
    /// among the pairs accepted by `wanted`: `|V(i) ∩ V(j)| ≥ n − 1` and no third row
    /// tight at all of `V(i) ∩ V(j)`. Assumes [`DdPolytope::prune`] has run.
    pub fn ridges(&self, wanted: impl Fn(usize, usize) -> bool) -> Vec<(usize, usize)> {
        let n = self.n;
        let lists = self.vertex_lists(None);
        let mut out = Vec::new();
        let mut seen = vec![usize::MAX; self.n_rows()];
        for i in 0..self.n_rows() {
            for &v in &lists[i] {
                for j in self.inc[v].ones() {
                    if j <= i || seen[j] == i || !wanted(i, j) {
                        continue;
                    }
                    seen[j] = i;
                    if self.meet_in_ridge(i, j, &lists, n) {
                        out.push((i, j));
                    }
                }
            }
        }
        out
    }

    fn meet_in_ridge(&self, i: usize, j: usize, lists: &[Vec<usize>], n: usize) -> bool {
        let (short, other) = if lists[i].len() <= lists[j].len() {
            (&lists[i], j)
        } else {
            (&lists[j], i)
        };
        let common: Vec<usize> = short
            .iter()
            .copied()
            .filter(|&v| self.inc[v].get(other))
            .collect();
        if common.len() + 1 < n {
            return false;
        }
        if n == 2 {
            return true;
        }
        !self.inc[common[0]]
            .ones()
            .any(|k| k != i && k != j && common.iter().all(|&v| self.inc[v].get(k)))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::Tolerance;
    use proptest::prelude::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn unit(r: &mut StdRng, n: usize) -> Vec<f64> {
        loop {
            let v: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 0.1 {
                return v.iter().map(|x| x / norm).collect();
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// The rebuild's certificate rays towards targets keep the rows that the rays
        /// along the normals keep, and give the same vertices, whatever the targets:
        /// the centroids of the facets' vertices (as in the rebuild), random points, or
        /// none. The input: tangent rows of the unit ball (every one a facet), its box,
        /// strictly redundant rows, duplicates and a near-duplicate.
        #[test]
        fn rays_towards_targets_keep_the_same_rows(seed in any::<u64>(), n in 3usize..6, k in 8usize..50) {
            let mut r = StdRng::seed_from_u64(seed);
            let tol = Tolerance::default();
            let (mut rows, mut b) = (Vec::new(), Vec::new());
            for j in 0..n {
                for s in [1.0, -1.0] {
                    let mut e = vec![0.0; n];
                    e[j] = s;
                    rows.push(e);
                    b.push(1.0);
                }
            }
            for _ in 0..k {
                rows.push(unit(&mut r, n));
                b.push(1.0);
            }
            let exact = DdPolytope::from_hpolytope(&HPolytope::from_halfspaces(&rows, &b).unwrap(), &tol).unwrap();
            let lists = exact.vertex_lists(None);
            let mut targets: Vec<Option<Vec<f64>>> = (0..exact.n_rows())
                .map(|i| match i % 3 {
                    0 => Some(exact.mean_of(&lists[i])),
                    1 => Some((0..n).map(|_| r.random_range(-2.0..2.0)).collect()),
                    _ => None,
                })
                .collect();
            let (mut rows, mut b): (Vec<Vec<f64>>, Vec<f64>) =
                exact.to_hpolytope().halfspaces().map(|(a, bi)| (a.to_vec(), bi)).unzip();
            for i in 0..3 {
                // redundant rows that the bounding box does not remove: just outside
                // `P`, and touching it at a vertex (weakly redundant), each with the
                // vertex of its support as the target
                let a = unit(&mut r, n);
                let (h, v) = (0..exact.n_vertices())
                    .map(|j| (a.iter().zip(exact.vertex(j)).map(|(x, y)| x * y).sum::<f64>(), j))
                    .fold((f64::NEG_INFINITY, 0), |m, c| if c.0 > m.0 { c } else { m });
                for lift in [0.02, 0.0] {
                    rows.push(a.clone());
                    b.push(h + lift);
                    targets.push(Some(exact.vertex(v).to_vec()));
                }
                // and a looser copy of a facet, aimed at that facet's centroid
                rows.push(rows[i].clone());
                b.push(b[i] + 0.25);
                targets.push(Some(exact.mean_of(&lists[i])));
            }
            let mut near = rows[3].clone();
            near[0] -= 1e-14;
            rows.push(near);
            b.push(b[3] + 0.3);
            targets.push(None);
            let h = HPolytope::from_halfspaces(&rows, &b).unwrap();
            let (along, _) = crate::ops::minimize::minimal_rows(&h, &tol).unwrap();
            let (towards, report) =
                crate::ops::minimize::minimal_rows_towards(&h, &targets, (&tol).into()).unwrap();
            prop_assert_eq!(&along, &towards);
            prop_assert_eq!(along.len(), exact.n_rows());
            prop_assert!(report.ray_certified > 0);
            let rebuilt = DdPolytope::from_hpolytope_towards(&h, &targets, (&tol).into()).unwrap();
            let plain = DdPolytope::from_hpolytope(&h, &tol).unwrap();
            prop_assert_eq!(rebuilt, plain);
        }
    }
}
