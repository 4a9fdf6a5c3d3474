//! Redundancy removal from the incidence alone.
//!
//! Row `i` is a facet iff its tight vertices `V(i)` number at least `n` and no other row
//! `k` has `V(k) ⊋ V(i)` (the face `{aᵢ·x = bᵢ} ∩ P` would then be a proper face of the
//! facet `k`). Two rows with the same `V(i)` are the same facet; the one with the smaller
//! right-hand side (the inner one) is kept. A row `k` with `V(k) ⊇ V(i)` is tight at
//! every vertex of `V(i)`, so it is searched only among the rows tight at one of them.

use super::{Bits, DdPolytope};

impl DdPolytope {
    /// Drops every row that is not a facet; returns how many were dropped.
    pub fn prune(&mut self) -> usize {
        let n = self.n;
        let m = self.n_rows();
        let lists = self.vertex_lists(None);
        let keep: Vec<bool> = (0..m).map(|i| self.is_facet(i, &lists, n)).collect();
        let dropped = keep.iter().filter(|k| !**k).count();
        if dropped == 0 {
            return 0;
        }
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
        dropped
    }

    fn is_facet(&self, i: usize, lists: &[Vec<usize>], n: usize) -> bool {
        let vi = &lists[i];
        if vi.len() < n {
            return false;
        }
        let mut mask = Bits::new(self.n_vertices());
        vi.iter().for_each(|&k| mask.set(k));
        // rows tight at every vertex of V(i): candidates from its first vertex
        !self.inc[vi[0]].ones().any(|k| {
            k != i
                && lists[k].len() >= vi.len()
                && vi.iter().all(|&v| self.inc[v].get(k))
                && (lists[k].len() > vi.len() || (self.b[k], k) < (self.b[i], i))
        })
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
