//! Redundancy removal from the incidence alone.
//!
//! Row `i` is a facet iff its tight vertices `V(i)` number at least `n` and no other row
//! `k` has `V(k) ⊋ V(i)` (the face `{aᵢ·x = bᵢ} ∩ P` would then be a proper face of the
//! facet `k`). Two rows with the same `V(i)` are the same facet; the one with the smaller
//! right-hand side (the inner one) is kept. A row `k` with `V(k) ⊇ V(i)` is tight at
//! every vertex of `V(i)`, so it is searched only among the rows tight at one of them.

use super::{Bits, DdPolytope};
use crate::{Deadline, GeometryError, HPolytope, Result};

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
    /// polytope is left unchanged; recompute it by another method), or an LP failure.
    pub fn prune(&mut self) -> Result<usize> {
        self.prune_until(Deadline::NONE)
    }

    /// [`DdPolytope::prune`], checking `deadline` before each LP.
    ///
    /// # Errors
    /// Those of [`DdPolytope::prune`], and [`GeometryError::Interrupted`] once `deadline`
    /// has passed (the polytope is then unchanged).
    pub fn prune_until(&mut self, deadline: Deadline) -> Result<usize> {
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
    /// the rows are exact whatever the vertices, so nothing is lost but time. Returns
    /// whether it rebuilt.
    ///
    /// # Errors
    /// An LP failure, or those of [`DdPolytope::from_hpolytope`].
    pub fn prune_or_rebuild(&mut self) -> Result<bool> {
        self.prune_or_rebuild_until(Deadline::NONE)
    }

    /// [`DdPolytope::prune_or_rebuild`], checking `deadline` before each LP of the
    /// pruning and as [`DdPolytope::from_hpolytope_until`] does in the rebuild.
    ///
    /// # Errors
    /// Those of [`DdPolytope::prune_or_rebuild`], and [`GeometryError::Interrupted`] once
    /// `deadline` has passed (the polytope is then unchanged).
    pub fn prune_or_rebuild_until(&mut self, deadline: Deadline) -> Result<bool> {
        match self.prune_until(deadline) {
            Ok(_) => Ok(false),
            Err(GeometryError::IncidenceLost { .. }) => {
                *self =
                    DdPolytope::from_hpolytope_until(&self.to_hpolytope(), &self.tol, deadline)?;
                Ok(true)
            }
            Err(e) => Err(e),
        }
    }

    /// Every dropped row that is tight at some vertex is implied by the kept rows.
    fn confirm_redundant(
        &self,
        keep: &[bool],
        lists: &[Vec<usize>],
        deadline: Deadline,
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
