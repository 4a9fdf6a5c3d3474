//! `P ∩ {x : a·x ≤ β}` by one double-description step.
//!
//! The vertices with `a·v − β > ε` (outside) go, those within `ε` of the hyperplane
//! become tight at the new row, and each *edge* `uw` from an outside vertex `u` to an
//! inside vertex `w` gives the crossing point, tight at the rows `Z(u) ∩ Z(w)` and at the
//! new row. `u` and `w` are adjacent iff `|Z(u) ∩ Z(w)| ≥ n − 1` and no third vertex `r`
//! has `Z(r) ⊇ Z(u) ∩ Z(w)`. Candidates `w` are only the vertices sharing a row with `u`,
//! and `r` is searched only among the vertices of one row of `Z(u) ∩ Z(w)`, so a cut that
//! touches few vertices costs little however large `P` is.
//!
//! A long sequence of cuts goes through [`CutBatch`] ([`DdPolytope::cuts`]): the
//! row→vertex lists are built once and kept up to date, the vertices cut off stay in
//! place, marked dead, until they are as many as the live ones, and the batch compacts
//! them away when it is dropped. Each cut then costs what it changes plus one pass of
//! dot products, instead of a rebuild of the lists of every row it touches.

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
        self.cut_in(a, beta, false, None)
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
        self.cut_in(a, beta, true, None)
    }

    /// A batch of cuts sharing their row→vertex lists (see the module docs): cut by
    /// [`CutBatch::cut`] and [`CutBatch::cut_keep`], with the same results as
    /// [`DdPolytope::cut`] and [`DdPolytope::cut_keep`] one after the other. `self` is
    /// compacted when the batch is dropped, also after an error.
    pub fn cuts(&mut self) -> CutBatch<'_> {
        let lists = self.vertex_lists(None);
        let dead = vec![false; self.inc.len()];
        let b_scale = self.b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let mut live = Live {
            lists,
            dead,
            n_dead: 0,
            b_scale,
            v_scale: (0.0, 0),
            s: Vec::new(),
            seen: Vec::new(),
        };
        live.v_scale = self.vertex_scale(&live.dead);
        CutBatch { p: self, live }
    }

    /// One cut; with `live`, on the batch's lists and dead marks.
    fn cut_in(
        &mut self,
        a: &[f64],
        beta: f64,
        always: bool,
        mut live: Option<&mut Live>,
    ) -> Result<()> {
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
        let eps = match &live {
            // `eps()` over the live vertices, from the batch's running maxima
            Some(l) => 10.0 * self.tol.distance(l.b_scale.max(l.v_scale.0)),
            None => self.eps(),
        };
        // a dead vertex's distance is NaN: neither outside, nor on, nor strictly inside;
        // in a batch, the buffers of the previous cut are reused
        let (mut s, mut seen) = match live.as_deref_mut() {
            Some(l) => (std::mem::take(&mut l.s), std::mem::take(&mut l.seen)),
            None => (Vec::new(), Vec::new()),
        };
        distances_into(
            &self.verts,
            (&a, beta),
            live.as_ref().map(|l| &l.dead[..]),
            &mut s,
        );
        let new_row = self.n_rows();
        // outside (beyond eps), on the hyperplane (within eps), and whether any vertex is
        // strictly inside, in one pass (a NaN, a dead vertex, is none of these)
        let (mut outside, mut on, mut inside) = (Vec::new(), Vec::new(), false);
        for (k, &x) in s.iter().enumerate() {
            // most vertices are strictly inside: one branch, rarely taken
            inside |= x < -eps;
            if x >= -eps {
                if x > eps {
                    outside.push(k);
                } else {
                    on.push(k);
                }
            }
        }
        if outside.is_empty() {
            if always || on.len() >= n {
                on.iter().for_each(|&k| self.inc[k].set(new_row));
                self.push_row(&a, beta);
                if let Some(l) = live.as_deref_mut() {
                    l.lists.push(on);
                    l.b_scale = l.b_scale.max(beta.abs());
                }
            }
            if let Some(l) = live {
                (l.s, l.seen) = (s, seen);
            }
            return Ok(());
        }
        if !inside {
            return Err(GeometryError::EmptySet {
                what: "intersection with a half-space (no vertex strictly inside)",
            });
        }
        let born = match live.as_deref_mut() {
            Some(l) => self.crossings(&s, &outside, eps, new_row, &l.lists, &mut seen),
            None => {
                let mut touched = Bits::new(self.n_rows());
                for &u in &outside {
                    for i in self.inc[u].ones() {
                        touched.set(i);
                    }
                }
                let lists = self.vertex_lists(Some(&touched));
                self.crossings(&s, &outside, eps, new_row, &lists, &mut seen)
            }
        };
        let n_live = match live {
            Some(l) => {
                self.mark_inside(on, new_row, born, &outside, l);
                self.push_row(&a, beta);
                l.b_scale = l.b_scale.max(beta.abs());
                (l.s, l.seen) = (s, seen);
                if l.n_dead > self.inc.len() - l.n_dead {
                    self.compact(l);
                    l.lists = self.vertex_lists(None);
                    l.v_scale = self.vertex_scale(&l.dead);
                }
                self.inc.len() - l.n_dead
            }
            None => {
                self.keep_inside(&s, eps, new_row, born);
                self.push_row(&a, beta);
                self.n_vertices()
            }
        };
        if n_live <= n {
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
        lists: &[Vec<usize>],
        seen: &mut Vec<usize>,
    ) -> Vec<(Vec<f64>, Bits)> {
        let n = self.n;
        // `seen[w] == u`: `w` was tried as `u`'s partner. Entries left by earlier cuts of a
        // batch name vertices cut off then, never an outside vertex of this cut (the
        // batch clears them when it renumbers the vertices)
        seen.resize(s.len(), usize::MAX);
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
                    // a dead vertex (NaN) is no partner
                    if seen[w] == u || s[w].is_nan() || s[w] >= -eps {
                        continue;
                    }
                    seen[w] = u;
                    if self.inc[u].and_count(&self.inc[w]) + 1 < n as u32
                        || !self.adjacent(u, w, lists, s)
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
    /// the vertices of the row of `Z(u) ∩ Z(w)` with the fewest; a dead vertex, whose
    /// distance in `s` is NaN, does not count).
    fn adjacent(&self, u: usize, w: usize, lists: &[Vec<usize>], s: &[f64]) -> bool {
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
            .any(|&r| r != u && r != w && !s[r].is_nan() && self.inc[r].contains_and(zu, zw))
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

    /// The batch's [`DdPolytope::keep_inside`]: marks the outside vertices dead, those on
    /// the hyperplane (`on`) tight, appends `born`, and keeps the lists up to date.
    fn mark_inside(
        &mut self,
        mut on: Vec<usize>,
        new_row: usize,
        born: Vec<(Vec<f64>, Bits)>,
        outside: &[usize],
        l: &mut Live,
    ) {
        for &k in outside {
            l.dead[k] = true;
        }
        l.n_dead += outside.len();
        on.iter().for_each(|&k| self.inc[k].set(new_row));
        for (x, z) in born {
            let k = self.inc.len();
            z.ones()
                .filter(|&i| i < new_row)
                .for_each(|i| l.lists[i].push(k));
            // a crossing is between two vertices, but rounding may take it an ulp out
            let big = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if big > l.v_scale.0 {
                l.v_scale = (big, k);
            }
            on.push(k);
            self.verts.extend(x);
            self.inc.push(z);
            l.dead.push(false);
        }
        l.lists.push(on);
        if l.dead[l.v_scale.1] {
            l.v_scale = self.vertex_scale(&l.dead);
        }
    }

    /// Drops the dead vertices (the lists are stale afterwards).
    fn compact(&mut self, l: &mut Live) {
        if l.n_dead == 0 {
            return;
        }
        let n = self.n;
        let mut k = 0;
        self.verts.retain(|_| {
            let keep = !l.dead[k / n];
            k += 1;
            keep
        });
        let mut k = 0;
        self.inc.retain(|_| {
            let keep = !l.dead[k];
            k += 1;
            keep
        });
        l.dead = vec![false; self.inc.len()];
        l.n_dead = 0;
        l.seen.clear();
    }

    /// The largest `|coordinate|` of a live vertex, and a vertex where it is reached.
    fn vertex_scale(&self, dead: &[bool]) -> (f64, usize) {
        let mut best = (0.0f64, 0);
        for (k, v) in self.verts.chunks(self.n).enumerate() {
            let big = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if !dead[k] && big > best.0 {
                best = (big, k);
            }
        }
        best
    }

    fn push_row(&mut self, a: &[f64], beta: f64) {
        self.rows.extend_from_slice(a);
        self.b.push(beta);
    }
}

/// `a·v − β` for every vertex `v` of `verts` (row-major, `a.len()` coordinates each)
/// into `out`, `NaN` for a vertex marked in `dead`; each distance as `dot(a, v) − β`, in
/// 2, 3 and 4 dimensions by a loop over arrays of that length.
fn distances_into(
    verts: &[f64],
    (a, beta): (&[f64], f64),
    dead: Option<&[bool]>,
    out: &mut Vec<f64>,
) {
    let n = a.len().max(1);
    out.clear();
    out.resize(verts.len() / n, 0.0);
    match a.len() {
        2 => distances_n::<2>(verts, (a, beta), out),
        3 => distances_n::<3>(verts, (a, beta), out),
        4 => distances_n::<4>(verts, (a, beta), out),
        _ => {
            for (x, v) in out.iter_mut().zip(verts.chunks(n)) {
                *x = dot(a, v) - beta;
            }
        }
    }
    if let Some(dead) = dead {
        for (x, &d) in out.iter_mut().zip(dead) {
            if d {
                *x = f64::NAN;
            }
        }
    }
}

fn distances_n<const N: usize>(verts: &[f64], (a, beta): (&[f64], f64), out: &mut [f64]) {
    let Ok(a) = <&[f64; N]>::try_from(a) else {
        return;
    };
    for (x, v) in out.iter_mut().zip(verts.chunks_exact(N)) {
        // the products summed left to right, as `dot`
        let mut s = a[0] * v[0];
        for j in 1..N {
            s += a[j] * v[j];
        }
        *x = s - beta;
    }
}

/// The lists and dead marks of a [`CutBatch`].
struct Live {
    /// `lists[i]`: the vertices (dead ones included) tight at row `i`.
    lists: Vec<Vec<usize>>,
    dead: Vec<bool>,
    n_dead: usize,
    /// `max(1, maxᵢ |bᵢ|)`.
    b_scale: f64,
    /// The largest `|coordinate|` of a live vertex and a vertex where it is reached:
    /// recomputed only when that vertex dies.
    v_scale: (f64, usize),
    /// The signed distances of the last cut, and the partner marks of
    /// [`DdPolytope::crossings`], kept for the next cut's buffers.
    s: Vec<f64>,
    seen: Vec<usize>,
}

/// A batch of cuts on one [`DdPolytope`] ([`DdPolytope::cuts`]).
pub struct CutBatch<'a> {
    p: &'a mut DdPolytope,
    live: Live,
}

impl CutBatch<'_> {
    /// [`DdPolytope::cut`] within the batch.
    ///
    /// # Errors
    /// Those of [`DdPolytope::cut`].
    pub fn cut(&mut self, a: &[f64], beta: f64) -> Result<()> {
        self.p.cut_in(a, beta, false, Some(&mut self.live))
    }

    /// [`DdPolytope::cut_keep`] within the batch.
    ///
    /// # Errors
    /// Those of [`DdPolytope::cut`].
    pub fn cut_keep(&mut self, a: &[f64], beta: f64) -> Result<()> {
        self.p.cut_in(a, beta, true, Some(&mut self.live))
    }

    /// The number of rows so far.
    pub fn n_rows(&self) -> usize {
        self.p.n_rows()
    }

    /// The number of live vertices.
    pub fn n_vertices(&self) -> usize {
        self.p.n_vertices() - self.live.n_dead
    }
}

impl Drop for CutBatch<'_> {
    fn drop(&mut self) {
        self.p.compact(&mut self.live);
    }
}
