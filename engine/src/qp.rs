//! The on-line QP `min ½uᵀHu + qᵀu s.t. G u ≤ h` (a handful of variables).
//!
//! The public part is the backend choice of the controller ([`QpBackend`], with the
//! fault injection of [`QpFault`]); the solvers are internal to the crate.
//!
//! * `solve_dense` (`m ≤ 3`): with `H = LLᵀ` and `v = Lᵀu` the problem is the
//!   Euclidean projection of `v* = −L⁻¹q` onto `{v : G L⁻ᵀ v ≤ h}`, solved exactly by a
//!   dual active-set method. Starting from `v*`, the most violated row `j` is added;
//!   the new point is the KKT point of the rows seen so far, found among the subsets
//!   `T ∋ j` of the active set (at most `2ᵐ` tiny solves). The distance to `v*` grows
//!   strictly, so the method terminates, and the final point, feasible for every row,
//!   is the projection onto the whole polyhedron. `m = 1` reduces to clamping.
//! * `solve_clarabel`: clarabel's interior-point method, the library path.
//!
//! The tests require both to agree to 1e-7 on random problems.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use serde::{Deserialize, Serialize};

/// Which solver runs the on-line QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpBackend {
    /// The exact dense active-set method (`m ≤ 3`; falls back to clarabel above).
    #[default]
    Dense,
    /// clarabel.
    Clarabel,
    /// Fault injection: every solve fails in the given way, so that the controller's
    /// LP fallback (and its report in `Mode::Fallback`) can be exercised in tests and
    /// drills. Never the right choice in production.
    Injected(QpFault),
}

/// An injected QP failure ([`QpBackend::Injected`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpFault {
    /// The solver reports an error.
    Error,
    /// The solver returns a point that violates the constraints (here `u = 10⁶·1`).
    InfeasiblePoint,
}

/// A QP in `m` variables with `k` inequality rows, row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Qp<'a> {
    /// `H` (`m × m`, symmetric positive definite).
    pub h: &'a [f64],
    /// `q` (`m`).
    pub q: &'a [f64],
    /// `G` (`k × m`).
    pub g: &'a [f64],
    /// `h` (`k`).
    pub rhs: &'a [f64],
}

/// A breakdown of a QP solver: which one, and what it reported.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct QpFailure {
    /// `"dense QP"`, `"clarabel"` or `"injected"`.
    pub backend: &'static str,
    /// What the solver reported.
    pub reason: String,
}

impl QpFailure {
    pub(crate) fn new(backend: &'static str, reason: impl Into<String>) -> Self {
        QpFailure {
            backend,
            reason: reason.into(),
        }
    }
}

type Result<T> = std::result::Result<T, QpFailure>;

impl Qp<'_> {
    fn m(&self) -> usize {
        self.q.len()
    }
}

/// Lower Cholesky factor of a small SPD matrix (row-major), `None` if not PD.
pub(crate) fn cholesky(h: &[f64], m: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i * m + k] * l[j * m + k]).sum();
            if i == j {
                let d = h[i * m + i] - s;
                if d <= 1e-14 * h[i * m + i].abs().max(1e-300) {
                    return None;
                }
                l[i * m + i] = d.sqrt();
            } else {
                l[i * m + j] = (h[i * m + j] - s) / l[j * m + j];
            }
        }
    }
    Some(l)
}

/// Solves `L y = b` (forward substitution).
pub(crate) fn forward(l: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut y = vec![0.0; m];
    for i in 0..m {
        y[i] = (b[i] - (0..i).map(|k| l[i * m + k] * y[k]).sum::<f64>()) / l[i * m + i];
    }
    y
}

/// Solves `Lᵀ x = y` (back substitution).
pub(crate) fn backward(l: &[f64], y: &[f64], m: usize) -> Vec<f64> {
    let mut x = vec![0.0; m];
    for i in (0..m).rev() {
        x[i] = (y[i] - (i + 1..m).map(|k| l[k * m + i] * x[k]).sum::<f64>()) / l[i * m + i];
    }
    x
}

/// The projection of `v0` onto `{v : gv·v ≤ rhs}` (`gv` row-major `k × m`), exactly,
/// by the dual active-set method of the module docs. `None` if the polyhedron is empty
/// (detected as no KKT point) or the iteration cap is hit.
pub(crate) fn project(gv: &[f64], rhs: &[f64], v0: &[f64], tol: f64) -> Option<Vec<f64>> {
    let m = v0.len();
    let k = rhs.len();
    let row = |i: usize| &gv[i * m..(i + 1) * m];
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let viol = |v: &[f64], i: usize| dot(row(i), v) - rhs[i];
    if m == 1 {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..k {
            let g = gv[i];
            if g > 0.0 {
                hi = hi.min(rhs[i] / g);
            } else if g < 0.0 {
                lo = lo.max(rhs[i] / g);
            } else if rhs[i] < -tol {
                return None;
            }
        }
        if lo > hi + tol {
            return None;
        }
        return Some(vec![v0[0].clamp(lo, hi.max(lo))]);
    }
    let mut v = v0.to_vec();
    let mut active: Vec<usize> = Vec::new();
    for _ in 0..10 * (k + m) {
        let (mut worst, mut j) = (tol, usize::MAX);
        for i in 0..k {
            let e = viol(&v, i);
            if e > worst {
                worst = e;
                j = i;
            }
        }
        if j == usize::MAX {
            return Some(v);
        }
        let mut s = active.clone();
        s.push(j);
        let mut best: Option<(f64, Vec<f64>, Vec<usize>)> = None;
        // subsets T of s containing j (j is the last element), |T| ≤ m
        for mask in 0..(1usize << active.len()) {
            let t: Vec<usize> = active
                .iter()
                .enumerate()
                .filter(|(b, _)| mask >> b & 1 == 1)
                .map(|(_, &r)| r)
                .chain(std::iter::once(j))
                .collect();
            if t.len() > m {
                continue;
            }
            let Some(lambda) = kkt(gv, rhs, v0, &t, m) else {
                continue;
            };
            if lambda.iter().any(|l| *l < -tol) {
                continue;
            }
            let mut cand = v0.to_vec();
            for (idx, &r) in t.iter().enumerate() {
                cand.iter_mut()
                    .zip(row(r))
                    .for_each(|(c, g)| *c -= lambda[idx] * g);
            }
            if s.iter().any(|&r| viol(&cand, r) > tol) {
                continue;
            }
            let d: f64 = cand.iter().zip(v0).map(|(a, b)| (a - b).powi(2)).sum();
            if best.as_ref().is_none_or(|(bd, _, _)| d < *bd) {
                best = Some((d, cand, t));
            }
        }
        let (_, cand, t) = best?;
        v = cand;
        active = t;
    }
    None
}

/// Multipliers of the equality-constrained projection onto rows `t`:
/// `(G_T G_Tᵀ) λ = G_T v0 − h_T`.
fn kkt(gv: &[f64], rhs: &[f64], v0: &[f64], t: &[usize], m: usize) -> Option<Vec<f64>> {
    let p = t.len();
    let row = |i: usize| &gv[i * m..(i + 1) * m];
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut a = vec![0.0; p * p];
    let mut b = vec![0.0; p];
    for (x, &i) in t.iter().enumerate() {
        for (y, &j) in t.iter().enumerate() {
            a[x * p + y] = dot(row(i), row(j));
        }
        b[x] = dot(row(i), v0) - rhs[i];
    }
    solve_small(&mut a, &mut b, p)
}

/// Gaussian elimination with partial pivoting on a tiny system; `None` if singular.
fn solve_small(a: &mut [f64], b: &mut [f64], p: usize) -> Option<Vec<f64>> {
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    for c in 0..p {
        let piv = (c..p).max_by(|&x, &y| a[x * p + c].abs().total_cmp(&a[y * p + c].abs()))?;
        if a[piv * p + c].abs() < 1e-12 * scale {
            return None;
        }
        for k in 0..p {
            a.swap(piv * p + k, c * p + k);
        }
        b.swap(piv, c);
        for r in c + 1..p {
            let f = a[r * p + c] / a[c * p + c];
            for k in c..p {
                a[r * p + k] -= f * a[c * p + k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; p];
    for i in (0..p).rev() {
        x[i] = (b[i] - (i + 1..p).map(|k| a[i * p + k] * x[k]).sum::<f64>()) / a[i * p + i];
    }
    Some(x)
}

/// Dense exact solve (`m ≤ 3`, otherwise clarabel).
///
/// # Errors
/// A failure if `H` is not positive definite or the feasible set is empty.
pub(crate) fn solve_dense(qp: &Qp<'_>) -> Result<Vec<f64>> {
    let m = qp.m();
    if m > 3 {
        return solve_clarabel(qp);
    }
    let l = cholesky(qp.h, m)
        .ok_or_else(|| QpFailure::new("dense QP", "H is not positive definite"))?;
    let (gv, v0) = transform(qp, &l);
    let v = project(
        &gv,
        qp.rhs,
        &v0,
        1e-12 * qp.rhs.iter().fold(1.0f64, |a, b| a.max(b.abs())),
    )
    .ok_or_else(|| QpFailure::new("dense QP", "infeasible constraints"))?;
    Ok(backward(&l, &v, m))
}

/// `G L⁻ᵀ` (row-major) and `v* = −L⁻¹ q`.
fn transform(qp: &Qp<'_>, l: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let m = qp.m();
    let k = qp.rhs.len();
    let mut gv = Vec::with_capacity(k * m);
    for i in 0..k {
        // row gᵢ L⁻ᵀ = (L⁻¹ gᵢᵀ)ᵀ
        gv.extend(forward(l, &qp.g[i * m..(i + 1) * m], m));
    }
    let v0: Vec<f64> = forward(l, qp.q, m).iter().map(|x| -x).collect();
    (gv, v0)
}

/// clarabel solve.
///
/// # Errors
/// A failure for any status other than solved.
pub(crate) fn solve_clarabel(qp: &Qp<'_>) -> Result<Vec<f64>> {
    let m = qp.m();
    let k = qp.rhs.len();
    // scale the objective to unit Hessian norm: clarabel's stopping tests are relative,
    // and a flat objective (e.g. ‖Bu‖² with small B) would otherwise stop early
    let hs = qp.h.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
    let q_scaled: Vec<f64> = qp.q.iter().map(|v| v / hs).collect();
    let p_dense: Vec<Vec<f64>> = (0..m)
        .map(|i| {
            (0..m)
                .map(|j| if j >= i { qp.h[i * m + j] / hs } else { 0.0 })
                .collect()
        })
        .collect();
    let p = CscMatrix::from(&p_dense);
    let a_dense: Vec<Vec<f64>> = (0..k).map(|i| qp.g[i * m..(i + 1) * m].to_vec()).collect();
    let a = if k == 0 {
        CscMatrix::zeros((0, m))
    } else {
        CscMatrix::from(&a_dense)
    };
    let cones = [NonnegativeConeT(k)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .map_err(|e| QpFailure::new("clarabel", format!("{e:?}")))?;
    let mut solver = DefaultSolver::new(&p, &q_scaled, &a, qp.rhs, &cones, settings)
        .map_err(|e| QpFailure::new("clarabel", format!("{e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = solver.solution.x.clone();
            Ok(polish(qp, &x).unwrap_or(x))
        }
        s => Err(QpFailure::new("clarabel", format!("{s:?}"))),
    }
}

/// Active-set polishing of an interior-point solution: the rows (nearly) active at `u`
/// are made exactly active by solving the equality-constrained QP on them; the polished
/// point is returned only if it is feasible and its multipliers are non-negative (the
/// KKT conditions then certify it optimal). Interior-point methods stop at a relative
/// gap; on flat objectives such as `‖Bu‖²` with small `B` that leaves errors of 1e-5 in
/// `u`, which polishing removes.
fn polish(qp: &Qp<'_>, u: &[f64]) -> Option<Vec<f64>> {
    let m = qp.m();
    let k = qp.rhs.len();
    let scale = qp.rhs.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let slack = |i: usize, x: &[f64]| {
        qp.rhs[i]
            - qp.g[i * m..(i + 1) * m]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum::<f64>()
    };
    let active: Vec<usize> = (0..k).filter(|&i| slack(i, u) <= 1e-6 * scale).collect();
    if active.len() > m {
        return None;
    }
    let l = cholesky(qp.h, m)?;
    let (gv, v0) = transform(qp, &l);
    let v = if active.is_empty() {
        v0.clone()
    } else {
        let lambda = kkt(&gv, qp.rhs, &v0, &active, m)?;
        if lambda.iter().any(|x| *x < -1e-9) {
            return None;
        }
        let mut v = v0.clone();
        for (idx, &r) in active.iter().enumerate() {
            v.iter_mut()
                .zip(&gv[r * m..(r + 1) * m])
                .for_each(|(c, g)| *c -= lambda[idx] * g);
        }
        v
    };
    let x = backward(&l, &v, m);
    (0..k).all(|i| slack(i, &x) >= -1e-12 * scale).then_some(x)
}

/// Solves with the chosen backend.
pub(crate) fn solve(qp: &Qp<'_>, backend: QpBackend) -> Result<Vec<f64>> {
    match backend {
        QpBackend::Dense => solve_dense(qp),
        QpBackend::Clarabel => solve_clarabel(qp),
        QpBackend::Injected(QpFault::Error) => Err(QpFailure::new("injected", "injected failure")),
        QpBackend::Injected(QpFault::InfeasiblePoint) => Ok(vec![1e6; qp.m()]),
    }
}

#[cfg(test)]
#[allow(clippy::panic)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    #[test]
    fn dense_clamps_a_scalar_qp() {
        // min (u − 3)²  s.t.  u ≤ 1
        let s = solve_dense(&Qp {
            h: &[2.0],
            q: &[-6.0],
            g: &[1.0],
            rhs: &[1.0],
        });
        assert!(s.is_ok_and(|u| (u[0] - 1.0).abs() < 1e-12));
    }

    /// The dense active-set method against clarabel on random strictly convex QPs.
    #[test]
    fn random_dense_qps_agree_with_clarabel() {
        let mut r = StdRng::seed_from_u64(3);
        for case in 0..3000 {
            let m = 1 + case % 3;
            let k = m + 2 + r.random_range(0..20);
            let l: Vec<f64> = (0..m * m).map(|_| r.random::<f64>() - 0.5).collect();
            let mut h = vec![0.0; m * m];
            for i in 0..m {
                for j in 0..m {
                    h[i * m + j] = (0..m).map(|t| l[i * m + t] * l[j * m + t]).sum::<f64>()
                        + if i == j { 0.1 } else { 0.0 };
                }
            }
            let q: Vec<f64> = (0..m).map(|_| 4.0 * (r.random::<f64>() - 0.5)).collect();
            let g: Vec<f64> = (0..k * m).map(|_| r.random::<f64>() - 0.5).collect();
            let rhs: Vec<f64> = (0..k).map(|_| 0.1 + r.random::<f64>()).collect();
            let qp = Qp {
                h: &h,
                q: &q,
                g: &g,
                rhs: &rhs,
            };
            let (a, b) = (solve_dense(&qp), solve_clarabel(&qp));
            let (Ok(a), Ok(b)) = (&a, &b) else {
                panic!("case {case}: {a:?} vs {b:?}");
            };
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() < 1e-7, "case {case}: {a:?} vs {b:?}");
            }
        }
    }
}
