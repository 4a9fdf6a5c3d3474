//! Exact simplification and the **outer** complexity reduction.
//!
//! * [`ConstrainedZonotope::simplified`] (exact): drops factors whose lifted generator
//!   `(gⱼ, aⱼ)` (column `j` of `[G; A]`) is zero, merges factors whose lifted generators
//!   are parallel (`ĝₖ = α ĝⱼ` gives `(1 + |α|) ĝⱼ`: `ξⱼ + αξₖ` ranges over
//!   `[−1 − |α|, 1 + |α|]`), and drops equality rows that are linear combinations of
//!   the others when the system is consistent.
//! * [`ConstrainedZonotope::reduced_outer`] (outer, `Z ⊆ Z'`):
//!   1. **constraint elimination** (Scott et al. 2016, §4.2): constraint `i` is solved for
//!      a factor `ξⱼ` (`aᵢⱼ ≠ 0`), `ξⱼ` is substituted into `c`, `G` and the other rows,
//!      and column `j` and row `i` go. Every point of `Z` stays (its factors satisfy the
//!      substituted system); what is lost is the bound `|ξⱼ| ≤ 1`, so the result is a
//!      superset, equal to `Z` when row `i` implies that bound
//!      (`(|bᵢ| + Σ_{k≠j}|aᵢₖ|)/|aᵢⱼ| ≤ 1`). The pair `(i, j)` chosen is the one of least
//!      excess of that interval bound over 1 times `‖ĝⱼ‖₂` (zero first: exact
//!      eliminations);
//!   2. **generator reduction of the lifted zonotope** (Scott et al. 2016, §4.3, with
//!      Girard's box method): the lifted zonotope `{(c, −b) + [G; A]ξ}` contains `Z × {0}`
//!      as its slice; its generators of smallest `‖ĝ‖₁ − ‖ĝ‖∞` are replaced by the box
//!      `diag(Σ|ĝ|)` of their sum (a superset of their Minkowski sum), and slicing the
//!      outer lifted zonotope at `0` gives a superset of `Z`. The result has at most
//!      `max_generators` generators, which must be at least `n + n_c`.
//!
//! The inner reduction is in [`super::reduce_inner`].

use super::ConstrainedZonotope;
use crate::{GeometryError, Result, Tolerance};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// A complexity limit for [`ConstrainedZonotope::reduced_outer`] and
/// [`ConstrainedZonotope::reduced_inner`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Complexity {
    /// At most this many generators (`n_g`).
    pub max_generators: usize,
    /// At most this many equality constraints (`n_c`).
    pub max_constraints: usize,
}

impl ConstrainedZonotope {
    /// The same set with zero factors dropped, parallel lifted generators merged and
    /// dependent equality rows dropped (exact up to rounding; module docs).
    ///
    /// ```
    /// use stmpc_geometry::{ConstrainedZonotope, Tolerance};
    /// let z = ConstrainedZonotope::from_rows(
    ///     &[0.0, 0.0], &[vec![1.0, 2.0, 0.0], vec![0.0, 0.0, 0.0]], &[], &[]).unwrap();
    /// let s = z.simplified(&Tolerance::DEFAULT).unwrap();
    /// assert_eq!(s.n_generators(), 1); // (1,0) and (2,0) merged to (3,0), zero dropped
    /// ```
    ///
    /// # Errors
    /// SVD breakdown.
    pub fn simplified(&self, tol: &Tolerance) -> Result<ConstrainedZonotope> {
        let z = self.merged_factors();
        z.without_dependent_rows(tol)
    }

    /// Drops zero lifted columns and merges parallel ones.
    fn merged_factors(&self) -> ConstrainedZonotope {
        let lifted = self.stacked_matrix();
        let (rows, ng) = (lifted.nrows(), lifted.ncols());
        let col = |j: usize| (0..rows).map(|i| lifted[(i, j)]).collect::<Vec<f64>>();
        let mut kept: Vec<Vec<f64>> = Vec::new();
        for j in 0..ng {
            let v = col(j);
            let vv: f64 = v.iter().map(|x| x * x).sum();
            if vv == 0.0 {
                continue;
            }
            let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let slot = kept.iter_mut().find_map(|u| {
                let uu: f64 = u.iter().map(|x| x * x).sum();
                let alpha = u.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() / uu;
                let off = v
                    .iter()
                    .zip(u.iter())
                    .map(|(b, a)| (b - alpha * a).abs())
                    .fold(0.0f64, f64::max);
                (off <= PARALLEL * scale).then_some((u, alpha))
            });
            match slot {
                Some((u, alpha)) => u.iter_mut().for_each(|a| *a *= 1.0 + alpha.abs()),
                None => kept.push(v),
            }
        }
        let n = self.dim();
        let g = Mat::from_fn(n, kept.len(), |i, j| kept[j][i]);
        let a = Mat::from_fn(self.n_constraints(), kept.len(), |i, j| kept[j][n + i]);
        ConstrainedZonotope::from_parts(self.c.clone(), g, a, self.b.clone())
    }

    /// Drops rows of `A` in the span of earlier rows when `Aξ = b` is consistent
    /// (Gram–Schmidt with the tolerance's relative threshold).
    fn without_dependent_rows(&self, tol: &Tolerance) -> Result<ConstrainedZonotope> {
        let (nc, ng) = (self.n_constraints(), self.n_generators());
        if nc == 0 || self.factors(tol)?.is_none() {
            return Ok(self.clone());
        }
        let mut basis: Vec<Vec<f64>> = Vec::new();
        let mut keep = Vec::new();
        for i in 0..nc {
            let mut r: Vec<f64> = (0..ng).map(|j| self.a[(i, j)]).collect();
            for q in &basis {
                let p: f64 = q.iter().zip(&r).map(|(a, b)| a * b).sum();
                r.iter_mut().zip(q).for_each(|(x, y)| *x -= p * y);
            }
            let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > tol.eps.sqrt() {
                basis.push(r.iter().map(|x| x / norm).collect());
                keep.push(i);
            }
        }
        if keep.len() == nc {
            return Ok(self.clone());
        }
        let a = Mat::from_fn(keep.len(), ng, |r, j| self.a[(keep[r], j)]);
        let b = keep.iter().map(|&i| self.b[i]).collect();
        Ok(ConstrainedZonotope::from_parts(
            self.c.clone(),
            self.g.clone(),
            a,
            b,
        ))
    }

    /// A superset with at most `limit.max_generators` generators and
    /// `limit.max_constraints` constraints (module docs: constraint elimination, then the
    /// lifted box method).
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, HPolytope, Numerics, Support};
    /// use stmpc_geometry::constrained::Complexity;
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap())
    ///     .intersection_hpolytope(&HPolytope::from_halfspaces(&[vec![1.0, 1.0]], &[0.5]).unwrap())
    ///     .unwrap();
    /// let limit = Complexity { max_generators: 2, max_constraints: 0 };
    /// let outer = z.reduced_outer(limit, &Numerics::default()).unwrap();
    /// assert_eq!(outer.n_constraints(), 0);
    /// assert!(outer.support_value(&[1.0, 1.0]).unwrap() >= z.support_value(&[1.0, 1.0]).unwrap() - 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`GeometryError::InvalidArgument`] naming `Complexity.max_generators` when it is
    /// below `n + max_constraints` (the box generators of step 2);
    /// [`GeometryError::EmptySet`] when an equality reads `0 = bᵢ ≠ 0`; SVD breakdown.
    pub fn reduced_outer(
        &self,
        limit: Complexity,
        num: &crate::Numerics,
    ) -> Result<ConstrainedZonotope> {
        let mut z = self.simplified(&num.tol)?;
        while z.n_constraints() > limit.max_constraints {
            // only rows `0 = bᵢ ≠ 0` (an empty set) have no pivot
            let (i, j) = z.outer_pivot().ok_or(GeometryError::EmptySet {
                what: "constrained zonotope (an equality 0 = b with b ≠ 0)",
            })?;
            z = z.eliminated(i, j);
        }
        if z.n_generators() <= limit.max_generators {
            return Ok(z);
        }
        let boxed = z.dim() + z.n_constraints();
        if limit.max_generators < boxed {
            return Err(GeometryError::InvalidArgument {
                what: "Complexity.max_generators",
                value: limit.max_generators as f64,
                reason: "below n + n_c, the box generators of the outer reduction",
            });
        }
        Ok(z.boxed_generators(limit.max_generators - boxed))
    }

    /// The `(row, column)` of least outer excess (module docs), `None` without a usable
    /// pivot.
    fn outer_pivot(&self) -> Option<(usize, usize)> {
        let (nc, ng) = (self.n_constraints(), self.n_generators());
        let lifted_norm: Vec<f64> = (0..ng).map(|j| self.lifted_norm(j)).collect();
        let mut best: Option<(f64, usize, usize)> = None;
        for i in 0..nc {
            let total: f64 = (0..ng).map(|j| self.a[(i, j)].abs()).sum();
            let amax = (0..ng).map(|j| self.a[(i, j)].abs()).fold(0.0f64, f64::max);
            for (j, len) in lifted_norm.iter().enumerate() {
                let p = self.a[(i, j)].abs();
                if p < PIVOT * amax || p == 0.0 {
                    continue;
                }
                let bound = (self.b[i].abs() + total - p) / p;
                let score = (bound - 1.0).max(0.0) * len;
                if best.is_none_or(|(s, _, _)| score < s) {
                    best = Some((score, i, j));
                }
            }
        }
        best.map(|(_, i, j)| (i, j))
    }

    /// `‖(gⱼ, aⱼ)‖₂`.
    pub(crate) fn lifted_norm(&self, j: usize) -> f64 {
        let g: f64 = (0..self.dim()).map(|i| self.g[(i, j)].powi(2)).sum();
        let a: f64 = (0..self.n_constraints())
            .map(|i| self.a[(i, j)].powi(2))
            .sum();
        (g + a).sqrt()
    }

    /// Row `i` solved for factor `j` and substituted (Scott et al. 2016, §4.2): the set
    /// without the bound `|ξⱼ| ≤ 1`.
    pub(crate) fn eliminated(&self, i: usize, j: usize) -> ConstrainedZonotope {
        let (n, nc, ng) = (self.dim(), self.n_constraints(), self.n_generators());
        let p = self.a[(i, j)];
        let ai: Vec<f64> = (0..ng).map(|k| self.a[(i, k)] / p).collect();
        let bi = self.b[i] / p;
        let cols: Vec<usize> = (0..ng).filter(|&k| k != j).collect();
        let rows: Vec<usize> = (0..nc).filter(|&r| r != i).collect();
        let c = (0..n).map(|r| self.c[r] + self.g[(r, j)] * bi).collect();
        let g = Mat::from_fn(n, ng - 1, |r, k| {
            self.g[(r, cols[k])] - self.g[(r, j)] * ai[cols[k]]
        });
        let a = Mat::from_fn(nc - 1, ng - 1, |r, k| {
            self.a[(rows[r], cols[k])] - self.a[(rows[r], j)] * ai[cols[k]]
        });
        let b = rows
            .iter()
            .map(|&r| self.b[r] - self.a[(r, j)] * bi)
            .collect();
        ConstrainedZonotope::from_parts(c, g, a, b)
    }

    /// Keeps the `keep` lifted generators of largest `‖ĝ‖₁ − ‖ĝ‖∞` and boxes the others.
    fn boxed_generators(&self, keep: usize) -> ConstrainedZonotope {
        let (n, nc, ng) = (self.dim(), self.n_constraints(), self.n_generators());
        let lifted = self.stacked_matrix();
        let score = |j: usize| {
            let (s1, si) = (0..n + nc).fold((0.0f64, 0.0f64), |(s, m), i| {
                let v = lifted[(i, j)].abs();
                (s + v, m.max(v))
            });
            s1 - si
        };
        let mut order: Vec<usize> = (0..ng).collect();
        order.sort_by(|&x, &y| score(y).total_cmp(&score(x)));
        let (kept, boxed) = order.split_at(keep.min(ng));
        let radii: Vec<f64> = (0..n + nc)
            .map(|i| boxed.iter().map(|&j| lifted[(i, j)].abs()).sum())
            .collect();
        let extra: Vec<usize> = (0..n + nc).filter(|&i| radii[i] > 0.0).collect();
        let total = kept.len() + extra.len();
        let entry = |i: usize, k: usize| {
            if k < kept.len() {
                lifted[(i, kept[k])]
            } else if extra[k - kept.len()] == i {
                radii[i]
            } else {
                0.0
            }
        };
        let g = Mat::from_fn(n, total, entry);
        let a = Mat::from_fn(nc, total, |i, k| entry(n + i, k));
        ConstrainedZonotope::from_parts(self.c.clone(), g, a, self.b.clone())
    }
}

/// Lifted generators whose components off the line of another are below this (relative to
/// their largest entry) are parallel to it: rounding only.
const PARALLEL: f64 = 8.0 * f64::EPSILON;

/// Pivots below this fraction of their row's largest entry are not used (stability).
pub(crate) const PIVOT: f64 = 0.1;
