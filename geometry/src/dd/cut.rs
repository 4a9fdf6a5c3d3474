//! `P ∩ {x : a·x ≤ β}` by one double-description step.
//!
//! The vertices with `a·v − β > ε` (outside) go, those within `ε` of the hyperplane
//! become tight at the new row, and each *edge* `uw` from an outside vertex `u` to an
//! inside vertex `w` gives the crossing point, tight at the rows `Z(u) ∩ Z(w)` and at the
//! new row. `u` and `w` are adjacent iff `|Z(u) ∩ Z(w)| ≥ n − 1` and no third vertex `r`
//! has `Z(r) ⊇ Z(u) ∩ Z(w)`. Candidates `w` are only the vertices sharing a row with `u`,
//! and `r` is searched only among the vertices of one row of `Z(u) ∩ Z(w)`, so a cut that
//! touches few vertices costs little however large `P` is.

use super::{Bits, DdPolytope};
use crate::sets::hpolytope::dot;
use crate::{GeometryError, Result};

impl DdPolytope {
    /// Intersects with `{x : a·x ≤ β}` (`a` any non-zero normal; it is normalised). A row
    /// that cuts nothing off is added only when at least `n` vertices lie on it.
    ///
    /// # Errors
    /// A dimension mismatch, a non-finite or zero `a`, [`GeometryError::EmptySet`] when
    /// no vertex is strictly inside, and [`GeometryError::Flat`] when fewer than `n + 1`
    /// vertices remain.
    pub fn cut(&mut self, a: &[f64], beta: f64) -> Result<()> {
        self.cut_with(a, beta, false)
    }

    /// [`DdPolytope::cut`], adding the row also when it cuts nothing off and fewer than
    /// `n` vertices lie on it. For rows that must be in the H-representation whatever the
    /// vertices say (a Pontryagin difference lowers every row a little, often by less
    /// than [`DdPolytope::eps`]; a vertex set that misses some vertices of the face would
    /// otherwise drop the lowered row); [`DdPolytope::prune`] then removes it, with an LP
    /// check, when it is not a facet.
    ///
    /// # Errors
    /// Those of [`DdPolytope::cut`].
    pub fn cut_keep(&mut self, a: &[f64], beta: f64) -> Result<()> {
        self.cut_with(a, beta, true)
    }

    fn cut_with(&mut self, a: &[f64], beta: f64, always: bool) -> Result<()> {
        let n = self.n;
        crate::error::check_dim("cut normal", n, a.len())?;
        crate::error::check_finite_vec("cut normal", a)?;
        let norm = dot(a, a).sqrt();
        if norm.is_nan() || norm <= f64::MIN_POSITIVE.sqrt() || !beta.is_finite() {
            return Err(GeometryError::NonFinite {
                what: "cut (zero normal or non-finite offset)",
                row: 0,
                col: 0,
                value: beta,
            });
        }
        let a: Vec<f64> = a.iter().map(|x| x / norm).collect();
        let beta = beta / norm;
        let eps = self.eps();
        let s: Vec<f64> = self.verts.chunks(n).map(|v| dot(&a, v) - beta).collect();
        let new_row = self.n_rows();
        let outside: Vec<usize> = (0..s.len()).filter(|&k| s[k] > eps).collect();
        if outside.is_empty() {
            let on: Vec<usize> = (0..s.len()).filter(|&k| s[k].abs() <= eps).collect();
            if always || on.len() >= n {
                on.iter().for_each(|&k| self.inc[k].set(new_row));
                self.push_row(&a, beta);
            }
            return Ok(());
        }
        if s.iter().all(|&v| v >= -eps) {
            return Err(GeometryError::EmptySet {
                what: "intersection with a half-space (no vertex strictly inside)",
            });
        }
        let born = self.crossings(&s, &outside, eps, new_row);
        self.keep_inside(&s, eps, new_row, born);
        self.push_row(&a, beta);
        if self.n_vertices() <= n {
            return Err(GeometryError::Flat {
                what: "intersection with a half-space",
                radius: 0.0,
            });
        }
        Ok(())
    }

    /// The crossing points of the edges from `outside` vertices to strictly inside ones.
    fn crossings(
        &self,
        s: &[f64],
        outside: &[usize],
        eps: f64,
        new_row: usize,
    ) -> Vec<(Vec<f64>, Bits)> {
        let n = self.n;
        let mut touched = Bits::new(self.n_rows());
        for &u in outside {
            for i in self.inc[u].ones() {
                touched.set(i);
            }
        }
        let lists = self.vertex_lists(Some(&touched));
        let mut seen = vec![usize::MAX; s.len()];
        let mut born = Vec::new();
        if n == 1 {
            // an interval: its two vertices are adjacent, with no row in common
            for &u in outside {
                for w in (0..s.len()).filter(|&w| s[w] < -eps) {
                    born.push((self.crossing(u, w, s), self.inc[u].and(&self.inc[w])));
                }
            }
            born.iter_mut().for_each(|(_, z)| z.set(new_row));
            return born;
        }
        let mut scan = Vec::new();
        for &u in outside {
            // a neighbour shares `n − 1` rows of `Z(u)`, so it is tight at one of any
            // `|Z(u)| − n + 2` of them: the shortest lists suffice
            scan.clear();
            scan.extend(self.inc[u].ones());
            scan.sort_unstable_by_key(|&i| lists[i].len());
            scan.truncate((scan.len() + 2).saturating_sub(n));
            for &i in &scan {
                for &w in &lists[i] {
                    if seen[w] == u || s[w] >= -eps {
                        continue;
                    }
                    seen[w] = u;
                    if self.inc[u].and_count(&self.inc[w]) + 1 < n as u32
                        || !self.adjacent(u, w, &lists)
                    {
                        continue;
                    }
                    let mut z = self.inc[u].and(&self.inc[w]);
                    z.set(new_row);
                    born.push((self.crossing(u, w, s), z));
                }
            }
        }
        born
    }

    /// The point where the edge `uw` crosses the hyperplane (`s`: signed distances).
    fn crossing(&self, u: usize, w: usize, s: &[f64]) -> Vec<f64> {
        let t = s[u] / (s[u] - s[w]);
        self.vertex(u)
            .iter()
            .zip(self.vertex(w))
            .map(|(pu, pw)| pu + t * (pw - pu))
            .collect()
    }

    /// No vertex but `u` and `w` is tight at every row of `Z(u) ∩ Z(w)` (searched among
    /// the vertices of the row of `Z(u) ∩ Z(w)` with the fewest).
    fn adjacent(&self, u: usize, w: usize, lists: &[Vec<usize>]) -> bool {
        let (zu, zw) = (&self.inc[u], &self.inc[w]);
        let Some(f) = zu
            .ones()
            .filter(|&i| zw.get(i))
            .min_by_key(|&i| lists[i].len())
        else {
            return false;
        };
        !lists[f]
            .iter()
            .any(|&r| r != u && r != w && self.inc[r].contains_and(zu, zw))
    }

    /// Drops the outside vertices, marks those on the hyperplane, appends `born`.
    fn keep_inside(&mut self, s: &[f64], eps: f64, new_row: usize, born: Vec<(Vec<f64>, Bits)>) {
        let n = self.n;
        let mut verts = Vec::with_capacity(self.verts.len());
        let mut inc = Vec::with_capacity(self.inc.len());
        for (k, mut z) in std::mem::take(&mut self.inc).into_iter().enumerate() {
            if s[k] > eps {
                continue;
            }
            if s[k] >= -eps {
                z.set(new_row);
            }
            verts.extend_from_slice(&self.verts[k * n..(k + 1) * n]);
            inc.push(z);
        }
        for (x, z) in born {
            verts.extend(x);
            inc.push(z);
        }
        self.verts = verts;
        self.inc = inc;
    }

    fn push_row(&mut self, a: &[f64], beta: f64) {
        self.rows.extend_from_slice(a);
        self.b.push(beta);
    }
}

