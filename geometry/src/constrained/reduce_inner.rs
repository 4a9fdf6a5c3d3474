//! The **inner** complexity reduction: every result is a subset of the input, by
//! construction from a point `ξ*` of its factors (`Aξ* = b`, `‖ξ*‖∞ ≤ 1`, the least-norm
//! factors of [`ConstrainedZonotope::interior_point`]).
//!
//! * **Inner constraint elimination** (after Scott et al. 2016, §4.2, made inner): row `i`
//!   is solved for `ξⱼ` and substituted as in the outer elimination, which is exact when
//!   row `i` implies `|ξⱼ| ≤ 1`. When it does not, the other factors of the row are first
//!   confined to boxes `ξₖ = ξ*ₖ + sₖηₖ`, `|ηₖ| ≤ 1`, with
//!   `sₖ = θ(1 − |ξ*ₖ|)` and the largest `θ ≤ 1` for which
//!   `|bᵢ − Σ_{k≠j} aᵢₖξ*ₖ| + Σ_{k≠j}|aᵢₖ|sₖ ≤ |aᵢⱼ|`: on those boxes row `i` implies
//!   `|ξⱼ| ≤ 1`, so the elimination loses nothing, and the boxes lie in `[−1, 1]`, so the
//!   confined set is a subset of `Z`. (`ξ*` stays a point of the result, which is
//!   therefore non-empty.) The pair `(i, j)` chosen loses the least generator length
//!   `Σₖ ‖ĝₖ‖(1 − sₖ)`; exact eliminations first.
//! * **Generator removal**: fixing a factor, `ξⱼ = ξ*ⱼ` (`c += gⱼξ*ⱼ`, `b −= aⱼξ*ⱼ`,
//!   column `j` dropped), gives the subset of `Z` with that factor fixed; the factor of
//!   smallest lifted norm `‖(gⱼ, aⱼ)‖₂` goes first.
//! * [`ConstrainedZonotope::inner_zonotope`]: all constraints at once. With `ξ = ξ* + Nη`
//!   (`N` a basis of `ker A`), the box `|ηₖ| ≤ sₖ` with `|ξ*ᵢ| + Σₖ|Nᵢₖ|sₖ ≤ 1` for every
//!   `i` keeps `ξ` in the factor box, so the zonotope `{c + Gξ* + GN diag(s) θ : ‖θ‖∞ ≤ 1}`
//!   is a subset of `Z`; `s` maximises `Σₖ ‖GNₖ‖ sₖ` by LP, each `sₖ` at least the uniform
//!   value `minᵢ (1 − |ξ*ᵢ|)/Σₖ|Nᵢₖ|`, and is scaled to meet the rows exactly after the LP.
//!
//! The equalities hold for the constructed factors up to the residual of `Aξ* = b`
//! (below the tolerance, [`crate::tolerance`]) and rounding.

use super::reduce::{Complexity, PIVOT};
use super::ConstrainedZonotope;
use crate::lp::{DenseRows, LpStatus};
use crate::{GeometryError, Numerics, Result};
use faer::Mat;

impl ConstrainedZonotope {
    /// A subset with at most `limit.max_constraints` constraints and
    /// `limit.max_generators` generators (module docs: inner constraint elimination, then
    /// generator removal), containing the point of [`ConstrainedZonotope::interior_point`].
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, HPolytope, Numerics, Support};
    /// use stmpc_geometry::constrained::Complexity;
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap())
    ///     .intersection_hpolytope(&HPolytope::from_halfspaces(&[vec![1.0, 1.0]], &[0.5]).unwrap())
    ///     .unwrap();
    /// let num = Numerics::default();
    /// let inner = z.reduced_inner(Complexity { max_generators: 2, max_constraints: 0 }, &num).unwrap();
    /// assert_eq!(inner.n_constraints(), 0);
    /// assert!(inner.support_value(&[1.0, 1.0]).unwrap() <= z.support_value(&[1.0, 1.0]).unwrap() + 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`GeometryError::EmptySet`] when `Z = ∅`; [`GeometryError::Flat`] when every
    /// pivot factor of every row sits at its bound (`|ξ*ⱼ| = 1`); LP or SVD breakdown.
    pub fn reduced_inner(&self, limit: Complexity, num: &Numerics) -> Result<ConstrainedZonotope> {
        let mut z = self.simplified(&num.tol)?;
        let mut xi = z.interior_point(num)?.factors;
        while z.n_constraints() > limit.max_constraints {
            let (i, j, theta) = z.inner_pivot(&xi).ok_or(GeometryError::Flat {
                what: "constrained zonotope (inner constraint elimination: every pivot factor at its bound)",
                radius: 0.0,
            })?;
            if let Some(theta) = theta {
                (z, xi) = z.confined(i, j, theta, xi);
            }
            z = z.eliminated(i, j);
            xi.remove(j);
        }
        while z.n_generators() > limit.max_generators {
            let j = (0..z.n_generators())
                .min_by(|&x, &y| z.lifted_norm(x).total_cmp(&z.lifted_norm(y)))
                .unwrap_or(0);
            z = z.fixed(j, xi[j]);
            xi.remove(j);
        }
        z.simplified(&num.tol)
    }

    /// The pivot `(i, j)` of least loss and the confinement factor `θ` it needs (`None`:
    /// the elimination is exact as it stands).
    fn inner_pivot(&self, m: &[f64]) -> Option<(usize, usize, Option<f64>)> {
        let (nc, ng) = (self.n_constraints(), self.n_generators());
        let len: Vec<f64> = (0..ng).map(|j| self.lifted_norm(j)).collect();
        let mut best: Option<(f64, usize, usize, Option<f64>)> = None;
        for i in 0..nc {
            let row: Vec<f64> = (0..ng).map(|k| self.a[(i, k)]).collect();
            let amax = row.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let total: f64 = row.iter().map(|v| v.abs()).sum();
            let tb: f64 = row.iter().zip(m).map(|(a, x)| a * x).sum();
            let w: f64 = row
                .iter()
                .zip(m)
                .map(|(a, x)| a.abs() * (1.0 - x.abs()))
                .sum();
            let support = |k: usize| if row[k] != 0.0 { 1.0 } else { 0.0 };
            let l: f64 = (0..ng).map(|k| len[k] * support(k)).sum();
            let lm: f64 = (0..ng)
                .map(|k| len[k] * (1.0 - m[k].abs()) * support(k))
                .sum();
            for j in 0..ng {
                let p = row[j].abs();
                if p == 0.0 || p < PIVOT * amax {
                    continue;
                }
                let (loss, theta) = if self.b[i].abs() + total - p <= p {
                    (0.0, None)
                } else {
                    let b1 = (self.b[i] - (tb - row[j] * m[j])).abs();
                    if b1 >= p {
                        continue;
                    }
                    let wj = w - p * (1.0 - m[j].abs());
                    let theta = if wj > 0.0 {
                        ((p - b1) / wj).min(1.0)
                    } else {
                        1.0
                    };
                    let theta = theta * (1.0 - SAFETY);
                    let loss = (l - len[j]) - theta * (lm - len[j] * (1.0 - m[j].abs()));
                    (loss, Some(theta))
                };
                if best.as_ref().is_none_or(|b| loss < b.0) {
                    best = Some((loss, i, j, theta));
                }
            }
        }
        best.map(|(_, i, j, t)| (i, j, t))
    }

    /// Confines the factors `k ≠ j` of row `i` to `ξₖ = mₖ + θ(1 − |mₖ|)ηₖ` (a subset); the
    /// point `m` becomes `ηₖ = 0`.
    fn confined(
        &self,
        i: usize,
        j: usize,
        theta: f64,
        mut m: Vec<f64>,
    ) -> (ConstrainedZonotope, Vec<f64>) {
        let (n, nc, ng) = (self.dim(), self.n_constraints(), self.n_generators());
        let moved: Vec<bool> = (0..ng).map(|k| k != j && self.a[(i, k)] != 0.0).collect();
        let shift: Vec<f64> = (0..ng).map(|k| if moved[k] { m[k] } else { 0.0 }).collect();
        let s: Vec<f64> = (0..ng)
            .map(|k| {
                if moved[k] {
                    theta * (1.0 - m[k].abs())
                } else {
                    1.0
                }
            })
            .collect();
        let c = super::blocks::mat_vec(self.g.as_ref(), &shift);
        let c = self.c.iter().zip(&c).map(|(a, b)| a + b).collect();
        let ab = super::blocks::mat_vec(self.a.as_ref(), &shift);
        let b = self.b.iter().zip(&ab).map(|(a, b)| a - b).collect();
        let g = Mat::from_fn(n, ng, |r, k| self.g[(r, k)] * s[k]);
        let a = Mat::from_fn(nc, ng, |r, k| self.a[(r, k)] * s[k]);
        (0..ng).filter(|&k| moved[k]).for_each(|k| m[k] = 0.0);
        (ConstrainedZonotope::from_parts(c, g, a, b), m)
    }

    /// The subset with factor `j` fixed at `v` (`|v| ≤ 1`).
    pub(crate) fn fixed(&self, j: usize, v: f64) -> ConstrainedZonotope {
        let (n, nc, ng) = (self.dim(), self.n_constraints(), self.n_generators());
        let cols: Vec<usize> = (0..ng).filter(|&k| k != j).collect();
        let c = (0..n).map(|r| self.c[r] + self.g[(r, j)] * v).collect();
        let b = (0..nc).map(|r| self.b[r] - self.a[(r, j)] * v).collect();
        let g = Mat::from_fn(n, ng - 1, |r, k| self.g[(r, cols[k])]);
        let a = Mat::from_fn(nc, ng - 1, |r, k| self.a[(r, cols[k])]);
        ConstrainedZonotope::from_parts(c, g, a, b)
    }

    /// A zonotope (no constraints) inside `Z` (module docs), around the point of
    /// [`ConstrainedZonotope::interior_point`].
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, HPolytope, Numerics};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap())
    ///     .intersection_hpolytope(&HPolytope::from_halfspaces(&[vec![1.0, 1.0]], &[0.0]).unwrap())
    ///     .unwrap();
    /// let num = Numerics::default();
    /// let inner = z.inner_zonotope(&num).unwrap();
    /// assert_eq!(inner.n_constraints(), 0);
    /// assert!(z.contains(inner.center(), &num).unwrap());
    /// ```
    ///
    /// # Errors
    /// [`GeometryError::EmptySet`] when `Z = ∅`; LP or SVD breakdown.
    pub fn inner_zonotope(&self, num: &Numerics) -> Result<ConstrainedZonotope> {
        let z = self.simplified(&num.tol)?;
        let centre = z.interior_point(num)?;
        let factors = z.factors(&num.tol)?;
        let slice = factors.as_ref().as_ref().ok_or(GeometryError::EmptySet {
            what: "constrained zonotope",
        })?;
        let nmat = &slice.basis;
        let (ng, k) = (nmat.nrows(), nmat.ncols());
        let xi = &centre.factors;
        let room: Vec<f64> = xi.iter().map(|v| (1.0 - v.abs()).max(0.0)).collect();
        let abs_row = |i: usize| (0..k).map(|q| nmat[(i, q)].abs()).collect::<Vec<f64>>();
        let uniform = (0..ng)
            .filter_map(|i| {
                let t: f64 = abs_row(i).iter().sum();
                (t > 0.0).then(|| room[i] / t)
            })
            .fold(f64::INFINITY, f64::min);
        let uniform = if uniform.is_finite() { uniform } else { 0.0 };
        let gn = z.g.as_ref() * nmat.as_ref();
        let weight: Vec<f64> = (0..k)
            .map(|q| (0..z.dim()).map(|r| gn[(r, q)].powi(2)).sum::<f64>().sqrt())
            .collect();
        let mut s = vec![uniform; k];
        if k > 0 && uniform > 0.0 {
            let mut rows = DenseRows::new(k);
            for (i, room_i) in room.iter().enumerate() {
                let r = abs_row(i);
                let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
                if norm > 0.0 {
                    rows.push(
                        &r.iter().map(|v| v / norm).collect::<Vec<_>>(),
                        room_i / norm,
                    );
                }
            }
            for q in 0..k {
                let mut e = vec![0.0; k];
                e[q] = -1.0;
                rows.push(&e, -uniform);
            }
            let sol = num.maximize(&rows, &weight)?;
            if sol.status == LpStatus::Optimal {
                s = sol.x.iter().map(|v| v.max(0.0)).collect();
            }
        }
        // meet every row exactly (the LP's point may be off by its tolerance)
        let mut scale = 1.0f64;
        for (i, &room_i) in room.iter().enumerate() {
            let used: f64 = abs_row(i).iter().zip(&s).map(|(a, b)| a * b).sum();
            if used > room_i {
                scale = scale.min(room_i / used);
            }
        }
        let s: Vec<f64> = s.iter().map(|v| v * scale * (1.0 - SAFETY)).collect();
        let g = Mat::from_fn(z.dim(), k, |r, q| gn[(r, q)] * s[q]);
        Ok(ConstrainedZonotope::from_parts(
            centre.point,
            g,
            Mat::zeros(0, k),
            Vec::new(),
        ))
    }
}

/// Relative margin by which confinement factors stay below their bound (rounding of the
/// products that follow).
const SAFETY: f64 = 1e-12;
