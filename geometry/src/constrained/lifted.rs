//! The factor space of a constrained zonotope: the solutions of `Mξ = r` written as
//! `ξ = ξ₀ + Nη` (`ξ₀` the least-norm solution, `N` an orthonormal basis of `ker M`,
//! both from one SVD), and the LPs over `{η : ‖ξ₀ + Nη‖∞ ≤ 1}`.
//!
//! Eliminating the equalities this way leaves LPs with inequality rows only, in
//! `n_g − rank M` variables, which every backend of [`crate::lp`] solves (the dense simplex
//! among them); an interior-point method would otherwise face pairs of opposite
//! inequalities without an interior. The residual `‖Mξ₀ − r‖∞` decides consistency of
//! the equalities, within the tolerance.

use super::ConstrainedZonotope;
use crate::lp::{DenseRows, LpStatus, RowSource};
use crate::{GeometryError, Numerics, Result, Tolerance};
use faer::{Mat, MatRef};
use std::sync::{Arc, OnceLock};

/// The pseudo-inverse and an orthonormal null-space basis of a matrix `M` (`m × n_g`).
#[derive(Debug, Clone)]
pub(crate) struct AffineSolution {
    /// `M⁺` (`n_g × m`).
    pub pinv: Mat<f64>,
    /// An orthonormal basis of `ker M` (`n_g × k`).
    pub basis: Mat<f64>,
}

impl AffineSolution {
    /// From the SVD of `M`; singular values `≤ eps·σ_max` count as zero.
    pub fn new(m: MatRef<'_, f64>, tol: &Tolerance) -> Result<Self> {
        let (rows, ng) = (m.nrows(), m.ncols());
        if rows == 0 || ng == 0 {
            return Ok(AffineSolution {
                pinv: Mat::zeros(ng, rows),
                basis: Mat::identity(ng, ng),
            });
        }
        let svd = m.svd().map_err(|e| GeometryError::Solver {
            backend: "faer svd",
            reason: format!("{e:?} on a {rows} × {ng} matrix"),
        })?;
        let s = svd.S().column_vector();
        let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0f64, f64::max);
        let thr = tol.eps * smax.max(f64::MIN_POSITIVE);
        let rank = (0..s.nrows()).filter(|&i| s[i] > thr).count();
        let (u, v) = (svd.U(), svd.V());
        let pinv = Mat::from_fn(ng, rows, |i, j| {
            (0..rank).map(|k| v[(i, k)] * u[(j, k)] / s[k]).sum()
        });
        let basis = Mat::from_fn(ng, ng - rank, |i, k| v[(i, rank + k)]);
        Ok(AffineSolution { pinv, basis })
    }

    /// The least-norm (least-squares) solution `ξ₀ = M⁺ r` and its residual `‖Mξ₀ − r‖∞`.
    pub fn particular(&self, m: MatRef<'_, f64>, r: &[f64]) -> (Vec<f64>, f64) {
        let xi: Vec<f64> = (0..self.pinv.nrows())
            .map(|i| (0..r.len()).map(|j| self.pinv[(i, j)] * r[j]).sum())
            .collect();
        let res = (0..m.nrows())
            .map(|i| ((0..m.ncols()).map(|j| m[(i, j)] * xi[j]).sum::<f64>() - r[i]).abs())
            .fold(0.0f64, f64::max);
        (xi, res)
    }
}

/// The polytope `{ξ = ξ₀ + Nη : ‖ξ‖∞ ≤ 1}` of factors, with its LP rows in `η`.
#[derive(Debug, Clone)]
pub(crate) struct BoxSlice {
    pub xi0: Vec<f64>,
    pub basis: Mat<f64>,
    /// `±Nᵢη ≤ 1 ∓ ξ₀ᵢ`, rows scaled to unit norm.
    rows: DenseRows,
    /// A factor fixed by the equalities (`Nᵢ = 0`) lies outside `[−1, 1]`.
    fixed_outside: bool,
}

/// `‖Nᵢ‖` below this: the factor is fixed by the equalities.
const FIXED: f64 = 1e-12;

impl BoxSlice {
    pub fn new(xi0: Vec<f64>, basis: Mat<f64>, tol: &Tolerance) -> Self {
        let k = basis.ncols();
        let mut rows = DenseRows::new(k);
        let mut fixed_outside = false;
        let mut buf = vec![0.0; k];
        for (i, &x0) in xi0.iter().enumerate() {
            let norm = (0..k).map(|j| basis[(i, j)].powi(2)).sum::<f64>().sqrt();
            if norm <= FIXED {
                fixed_outside |= x0.abs() > 1.0 + tol.eps;
                continue;
            }
            for s in [1.0, -1.0] {
                buf.iter_mut()
                    .enumerate()
                    .for_each(|(j, v)| *v = s * basis[(i, j)] / norm);
                rows.push(&buf, (1.0 - s * x0) / norm);
            }
        }
        BoxSlice {
            xi0,
            basis,
            rows,
            fixed_outside,
        }
    }

    /// `ξ₀ + Nη`.
    pub fn point(&self, eta: &[f64]) -> Vec<f64> {
        (0..self.xi0.len())
            .map(|i| {
                self.xi0[i]
                    + (0..eta.len())
                        .map(|j| self.basis[(i, j)] * eta[j])
                        .sum::<f64>()
            })
            .collect()
    }

    /// `max{wᵀξ}` over the slice with a maximiser, or `None` when the slice is empty.
    pub fn maximize(&self, w: &[f64], num: &Numerics) -> Result<Option<(f64, Vec<f64>)>> {
        if self.fixed_outside {
            return Ok(None);
        }
        let base: f64 = w.iter().zip(&self.xi0).map(|(a, b)| a * b).sum();
        let k = self.basis.ncols();
        if k == 0 {
            return Ok(Some((base, self.xi0.clone())));
        }
        let obj: Vec<f64> = (0..k)
            .map(|j| (0..w.len()).map(|i| self.basis[(i, j)] * w[i]).sum())
            .collect();
        let s = num.maximize(&self.rows, &obj)?;
        match s.status {
            LpStatus::Optimal => Ok(Some((base + s.value, self.point(&s.x)))),
            LpStatus::Infeasible => Ok(None),
            LpStatus::Unbounded => Err(GeometryError::Solver {
                backend: num.lp.name(),
                reason: "LP over a bounded box of factors reported unbounded".into(),
            }),
        }
    }

    /// `min{‖ξ‖∞}` over the affine solutions (the box dropped) and a minimiser: the set of
    /// factors is non-empty iff the minimum is `≤ 1`.
    pub fn min_inf_norm(&self, num: &Numerics) -> Result<(f64, Vec<f64>)> {
        let k = self.basis.ncols();
        let mut fixed = 0.0f64;
        let mut rows = DenseRows::new(k + 1);
        let mut buf = vec![0.0; k + 1];
        for (i, &x0) in self.xi0.iter().enumerate() {
            let nn = (0..k).map(|j| self.basis[(i, j)].powi(2)).sum::<f64>();
            if nn.sqrt() <= FIXED {
                fixed = fixed.max(x0.abs());
                continue;
            }
            let norm = (nn + 1.0).sqrt();
            for s in [1.0, -1.0] {
                (0..k).for_each(|j| buf[j] = s * self.basis[(i, j)] / norm);
                buf[k] = -1.0 / norm;
                rows.push(&buf, -s * x0 / norm);
            }
        }
        buf.iter_mut().for_each(|v| *v = 0.0);
        buf[k] = -1.0;
        rows.push(&buf, -fixed);
        if rows.n_rows() == 1 {
            return Ok((fixed, self.xi0.clone()));
        }
        let mut obj = vec![0.0; k + 1];
        obj[k] = -1.0;
        let s = num.maximize(&rows, &obj)?;
        match s.status {
            LpStatus::Optimal => Ok((s.x[k], self.point(&s.x[..k]))),
            other => Err(GeometryError::Solver {
                backend: num.lp.name(),
                reason: format!("min ‖ξ‖∞ LP (always feasible and bounded) ended {other:?}"),
            }),
        }
    }
}

/// What `Aξ = b` leaves of the factor box: the slice, or `None` when the equalities are
/// inconsistent (the set is empty).
pub(crate) type Factors = Option<BoxSlice>;

fn cached<T>(
    cell: &OnceLock<(Tolerance, Arc<T>)>,
    tol: &Tolerance,
    make: impl FnOnce() -> Result<T>,
) -> Result<Arc<T>> {
    if let Some((t, v)) = cell.get() {
        if t == tol {
            return Ok(v.clone());
        }
    }
    let v = Arc::new(make()?);
    // a concurrent first call may have won; either value is the same computation
    let _ = cell.set((*tol, v.clone()));
    Ok(v)
}

impl ConstrainedZonotope {
    /// The factors `{ξ : Aξ = b, ‖ξ‖∞ ≤ 1}` in null-space form (cached per tolerance).
    pub(crate) fn factors(&self, tol: &Tolerance) -> Result<Arc<Factors>> {
        cached(&self.constraints_cache, tol, || {
            let sol = AffineSolution::new(self.a.as_ref(), tol)?;
            let (xi0, res) = sol.particular(self.a.as_ref(), &self.b);
            let scale = self.b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            Ok((res <= tol.distance(scale)).then(|| BoxSlice::new(xi0, sol.basis, tol)))
        })
    }

    /// The pseudo-inverse and null space of `[G; A]` (cached per tolerance).
    pub(crate) fn stacked(&self, tol: &Tolerance) -> Result<Arc<AffineSolution>> {
        cached(&self.stacked_cache, tol, || {
            AffineSolution::new(self.stacked_matrix().as_ref(), tol)
        })
    }

    /// `[G; A]` (`(n + n_c) × n_g`).
    pub(crate) fn stacked_matrix(&self) -> Mat<f64> {
        let (n, ng) = (self.dim(), self.n_generators());
        Mat::from_fn(n + self.n_constraints(), ng, |i, j| {
            if i < n {
                self.g[(i, j)]
            } else {
                self.a[(i - n, j)]
            }
        })
    }
}
