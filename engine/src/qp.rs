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

/// A `k × m` matrix stored by column (`data[j·k + i]` is row `i`, column `j`), so that
/// the passes over all `k` rows of the on-line QP (`m ≤ 3`, `k` up to thousands) are
/// `m` vectorised sweeps instead of `k` short dot products.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Columns {
    k: usize,
    data: Vec<f64>,
}

impl Columns {
    /// The columns of `rows` (row-major, `m` columns).
    pub(crate) fn from_rows(rows: &[f64], m: usize) -> Self {
        let k = rows.len().checked_div(m).unwrap_or(0);
        let data = (0..m)
            .flat_map(|j| (0..k).map(move |i| rows[i * m + j]))
            .collect();
        Columns { k, data }
    }

    /// The number of columns.
    fn cols(&self) -> usize {
        self.data.len().checked_div(self.k).unwrap_or(0)
    }

    /// Entry `(i, j)`.
    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.k + i]
    }

    /// `row i · v`.
    #[inline]
    fn row_dot(&self, i: usize, v: &[f64]) -> f64 {
        v.iter().enumerate().map(|(j, vj)| self.at(i, j) * vj).sum()
    }

    /// `out[i] = row i · v − offset[i]` for every row, column by column.
    pub(crate) fn residuals_into(&self, v: &[f64], offset: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(offset.iter().map(|o| -o));
        for (col, vj) in self.data.chunks_exact(self.k.max(1)).zip(v) {
            out.iter_mut().zip(col).for_each(|(o, c)| *o += c * vj);
        }
    }

    /// The row with the largest `row i · v − offset[i]` above `floor`, and that value:
    /// [`largest_above`] of [`Columns::residuals_into`], each residual summed in the
    /// same order, in one pass without the buffer for `m ≤ 3` (four rows at a time in
    /// independent lanes).
    pub(crate) fn most_violated(
        &self,
        v: &[f64],
        offset: &[f64],
        floor: f64,
    ) -> Option<(usize, f64)> {
        match v.len() {
            1 => self.most_violated_n::<1>(v, offset, floor),
            2 => self.most_violated_n::<2>(v, offset, floor),
            3 => self.most_violated_n::<3>(v, offset, floor),
            _ => {
                let mut r = Vec::with_capacity(offset.len());
                self.residuals_into(v, offset, &mut r);
                largest_above(&r, floor)
            }
        }
    }

    #[inline]
    fn most_violated_n<const M: usize>(
        &self,
        v: &[f64],
        offset: &[f64],
        floor: f64,
    ) -> Option<(usize, f64)> {
        let k = self.k;
        let cols: [&[f64]; M] = std::array::from_fn(|j| &self.data[j * k..(j + 1) * k]);
        let mut lanes = Lanes::default();
        let blocks = k / 4;
        for c in 0..blocks {
            let i = 4 * c;
            let mut e: [f64; 4] = std::array::from_fn(|l| -offset[i + l]);
            for (col, vj) in cols.iter().zip(v) {
                let col = &col[i..i + 4];
                for l in 0..4 {
                    e[l] += col[l] * vj;
                }
            }
            lanes.add(&e, c as f64);
        }
        // one row's residual, summed in the blocks' order
        let residual = |i: usize| {
            let mut e = -offset[i];
            for (col, vj) in cols.iter().zip(v) {
                e += col[i] * vj;
            }
            e
        };
        let mut tail = [0.0; 3];
        for (t, i) in tail.iter_mut().zip(4 * blocks..k) {
            *t = residual(i);
        }
        lanes.finish(&tail[..k - 4 * blocks], 4 * blocks, floor, || {
            (0..k).find(|&i| residual(i).is_nan())
        })
    }
}

/// The running maximum of [`largest_above`]: four lanes, each with its largest value
/// and the block where it was first seen, and whether a NaN was seen.
struct Lanes {
    best: [f64; 4],
    // the block as f64 (exact below 2⁵³), so that the select works on one register type
    at: [f64; 4],
    nan: bool,
}

impl Default for Lanes {
    fn default() -> Self {
        Lanes {
            best: [f64::NEG_INFINITY; 4],
            at: [0.0; 4],
            nan: false,
        }
    }
}

impl Lanes {
    /// One block of four values, branch-free.
    #[inline]
    fn add(&mut self, e: &[f64; 4], block: f64) {
        for ((best, at), &x) in self.best.iter_mut().zip(&mut self.at).zip(e) {
            let up = x > *best;
            *best = if up { x } else { *best };
            *at = if up { block } else { *at };
            self.nan |= x.is_nan();
        }
    }

    /// The largest value above `floor` over the lanes and the values `tail` (positions
    /// from `start`), the first position on ties; a NaN's position (from `first_nan`)
    /// before anything else.
    #[inline]
    fn finish(
        self,
        tail: &[f64],
        start: usize,
        floor: f64,
        first_nan: impl FnOnce() -> Option<usize>,
    ) -> Option<(usize, f64)> {
        let mut found: Option<(usize, f64)> = None;
        for l in 0..4 {
            let (i, b) = (4 * self.at[l] as usize + l, self.best[l]);
            let better = match found {
                None => b > floor,
                Some((j, v)) => b > v || (b == v && i < j),
            };
            if better {
                found = Some((i, b));
            }
        }
        let mut nan = self.nan;
        for (i, &e) in tail.iter().enumerate() {
            nan |= e.is_nan();
            if e > found.map_or(floor, |(_, v)| v) {
                found = Some((start + i, e));
            }
        }
        if nan {
            return first_nan().map(|i| (i, f64::NAN));
        }
        found
    }
}

/// The index and value of the largest entry above `floor`, if any; a NaN entry (the
/// first one) is returned before any other, so that a NaN residual is never read as
/// feasible. The maximum and where it was seen are kept in four independent lanes
/// (branch-free selects, which vectorise); ties go to the first position.
pub(crate) fn largest_above(values: &[f64], floor: f64) -> Option<(usize, f64)> {
    let mut lanes = Lanes::default();
    let mut chunks = values.chunks_exact(4);
    for (c, chunk) in (&mut chunks).enumerate() {
        let e: [f64; 4] = std::array::from_fn(|l| chunk[l]);
        lanes.add(&e, c as f64);
    }
    let tail = chunks.remainder();
    lanes.finish(tail, values.len() - tail.len(), floor, || {
        values.iter().position(|e| e.is_nan())
    })
}

/// The largest `m` of the dense path.
const MAX_M: usize = 3;

/// The projection of `v0` onto `{v : gv·v ≤ rhs}`, exactly, by the dual active-set
/// method of the module docs (`m ≤ 3`, without allocations).
/// `None` if the polyhedron is empty (detected as no KKT point), the iteration cap is
/// hit, a residual is NaN or `m > 3`.
pub(crate) fn project(gv: &Columns, rhs: &[f64], v0: &[f64], tol: f64) -> Option<Vec<f64>> {
    let m = v0.len();
    let k = rhs.len();
    if m > MAX_M {
        return None;
    }
    if m == 1 {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (i, &ri) in rhs.iter().enumerate() {
            let g = gv.at(i, 0);
            if g > 0.0 {
                hi = hi.min(ri / g);
            } else if g < 0.0 {
                lo = lo.max(ri / g);
            } else if ri < -tol {
                return None;
            }
        }
        if lo > hi + tol {
            return None;
        }
        return Some(vec![v0[0].clamp(lo, hi.max(lo))]);
    }
    let viol = |v: &[f64], i: usize| gv.row_dot(i, v) - rhs[i];
    let mut v = [0.0; MAX_M];
    v[..m].copy_from_slice(v0);
    // the active rows; with the new row `j` they are `seen`
    let mut active = RowSet::default();
    for _ in 0..10 * (k + m) {
        let Some((j, worst)) = gv.most_violated(&v[..m], rhs, tol) else {
            return Some(v[..m].to_vec());
        };
        if worst.is_nan() {
            return None;
        }
        let mut seen = active;
        seen.push(j);
        let mut best: Option<(f64, [f64; MAX_M], RowSet)> = None;
        // subsets T of `seen` containing j (j is the last element), |T| ≤ m
        for mask in 0..(1usize << active.len) {
            let mut t = RowSet::default();
            for (b, &r) in active.rows().iter().enumerate() {
                if mask >> b & 1 == 1 {
                    t.push(r);
                }
            }
            if t.len >= m {
                continue;
            }
            t.push(j);
            let mut lambda = [0.0; MAX_M];
            if !kkt(gv, rhs, v0, t.rows(), &mut lambda) {
                continue;
            }
            if lambda[..t.len].iter().any(|l| *l < -tol) {
                continue;
            }
            let mut cand = [0.0; MAX_M];
            cand[..m].copy_from_slice(v0);
            step_along(gv, &mut cand[..m], t.rows(), &lambda);
            if seen.rows().iter().any(|&r| viol(&cand[..m], r) > tol) {
                continue;
            }
            let d: f64 = cand[..m].iter().zip(v0).map(|(a, b)| (a - b).powi(2)).sum();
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

/// At most `MAX_M + 1` row indices (the active set and the row being added).
#[derive(Debug, Clone, Copy, Default)]
struct RowSet {
    rows: [usize; MAX_M + 1],
    len: usize,
}

impl RowSet {
    fn push(&mut self, r: usize) {
        self.rows[self.len] = r;
        self.len += 1;
    }

    fn rows(&self) -> &[usize] {
        &self.rows[..self.len]
    }
}

/// `v ← v − Σ λ_r g_r` over the rows `t`.
fn step_along(gv: &Columns, v: &mut [f64], t: &[usize], lambda: &[f64]) {
    for (&r, l) in t.iter().zip(lambda) {
        v.iter_mut()
            .enumerate()
            .for_each(|(j, c)| *c -= l * gv.at(r, j));
    }
}

/// Multipliers of the equality-constrained projection onto rows `t`,
/// `(G_T G_Tᵀ) λ = G_T v0 − h_T`, written to `lambda`; `false` if singular. Allocation
/// free for `|t| ≤ 3`.
fn kkt(gv: &Columns, rhs: &[f64], v0: &[f64], t: &[usize], lambda: &mut [f64]) -> bool {
    let p = t.len();
    let m = gv.cols();
    let mut small = [0.0; MAX_M * MAX_M];
    let mut large = Vec::new();
    let a: &mut [f64] = if p <= MAX_M {
        &mut small[..p * p]
    } else {
        large.resize(p * p, 0.0);
        &mut large
    };
    for (x, &i) in t.iter().enumerate() {
        for (y, &j) in t.iter().enumerate() {
            a[x * p + y] = (0..m).map(|c| gv.at(i, c) * gv.at(j, c)).sum();
        }
        lambda[x] = gv.row_dot(i, v0) - rhs[i];
    }
    solve_small(a, &mut lambda[..p])
}

/// Gaussian elimination with partial pivoting on a tiny system `a x = b`, `x` written
/// to `b`; `false` if singular.
fn solve_small(a: &mut [f64], b: &mut [f64]) -> bool {
    let p = b.len();
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    for c in 0..p {
        let Some(piv) = (c..p).max_by(|&x, &y| a[x * p + c].abs().total_cmp(&a[y * p + c].abs()))
        else {
            return false;
        };
        if a[piv * p + c].abs() < 1e-12 * scale {
            return false;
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
    for i in (0..p).rev() {
        b[i] = (b[i] - (i + 1..p).map(|k| a[i * p + k] * b[k]).sum::<f64>()) / a[i * p + i];
    }
    true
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

/// `G L⁻ᵀ` (by column) and `v* = −L⁻¹ q`.
fn transform(qp: &Qp<'_>, l: &[f64]) -> (Columns, Vec<f64>) {
    let m = qp.m();
    // row gᵢ L⁻ᵀ = (L⁻¹ gᵢᵀ)ᵀ
    let rows: Vec<f64> =
        qp.g.chunks_exact(m)
            .flat_map(|g| forward(l, g, m))
            .collect();
    let v0: Vec<f64> = forward(l, qp.q, m).iter().map(|x| -x).collect();
    (Columns::from_rows(&rows, m), v0)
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
        let mut lambda = vec![0.0; active.len()];
        if !kkt(&gv, qp.rhs, &v0, &active, &mut lambda) {
            return None;
        }
        if lambda.iter().any(|x| *x < -1e-9) {
            return None;
        }
        let mut v = v0.clone();
        step_along(&gv, &mut v, &active, &lambda);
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

    /// The plain maximum: the first largest entry above `floor`, a NaN first.
    fn plain_largest(values: &[f64], floor: f64) -> Option<(usize, f64)> {
        if let Some(i) = values.iter().position(|e| e.is_nan()) {
            return Some((i, f64::NAN));
        }
        let mut best: Option<(usize, f64)> = None;
        for (i, &e) in values.iter().enumerate() {
            if e > best.map_or(floor, |(_, b)| b) {
                best = Some((i, e));
            }
        }
        best
    }

    fn same(a: Option<(usize, f64)>, b: Option<(usize, f64)>) -> bool {
        match (a, b) {
            (None, None) => true,
            (Some((i, x)), Some((j, y))) => i == j && (x == y || (x.is_nan() && y.is_nan())),
            _ => false,
        }
    }

    proptest::proptest! {
        /// The lane maximum is the plain loop's, on values drawn from a few levels (so
        /// that ties are common), with NaNs and infinities, at every length mod 4.
        #[test]
        fn lane_maximum_is_the_plain_maximum(
            picks in proptest::collection::vec(0usize..9, 0..40),
            floor_pick in 0usize..4,
        ) {
            let levels = [-3.0, -1.0, 0.0, 0.5, 2.0, 2.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
            let values: Vec<f64> = picks.iter().map(|&p| levels[p]).collect();
            let floor = [f64::NEG_INFINITY, -1.0, 0.5, 10.0][floor_pick];
            proptest::prop_assert!(same(largest_above(&values, floor), plain_largest(&values, floor)));
        }

        /// The fused scan of `Columns::most_violated` is `largest_above` of
        /// `residuals_into` (the residuals are summed in the same order, so the two
        /// agree exactly), for m = 1…4 and any number of rows; rows and offsets on a
        /// coarse grid so that ties occur.
        #[test]
        fn fused_scan_is_the_two_pass_scan(
            m in 1usize..5,
            k in 0usize..23,
            seed in 0u64..1000,
            floor_pick in 0usize..3,
        ) {
            let mut r = StdRng::seed_from_u64(seed);
            let grid = |r: &mut StdRng| f64::from(r.random_range(-4i32..5)) / 2.0;
            let rows: Vec<f64> = (0..k * m).map(|_| grid(&mut r)).collect();
            let offset: Vec<f64> = (0..k).map(|_| grid(&mut r)).collect();
            let v: Vec<f64> = (0..m).map(|_| grid(&mut r)).collect();
            let cols = Columns::from_rows(&rows, m);
            let mut res = Vec::new();
            cols.residuals_into(&v, &offset, &mut res);
            let floor = [f64::NEG_INFINITY, 0.0, 1.0][floor_pick];
            proptest::prop_assert!(same(cols.most_violated(&v, &offset, floor), largest_above(&res, floor)));
            // and the residuals are the row-major dot products
            for i in 0..k {
                let dot: f64 = -offset[i] + (0..m).map(|j| rows[i * m + j] * v[j]).sum::<f64>();
                proptest::prop_assert!((res[i] - dot).abs() <= 1e-12);
            }
        }
    }

    /// A NaN residual is reported as the most violated row, never as feasible.
    #[test]
    fn a_nan_row_is_never_feasible() {
        let cols = Columns::from_rows(&[1.0, 0.0, f64::NAN, 1.0, 0.0, 1.0], 2);
        let hit = cols.most_violated(&[0.0, 0.0], &[1.0, 1.0, 1.0], 0.0);
        assert!(hit.is_some_and(|(i, v)| i == 1 && v.is_nan()));
        assert!(project(&cols, &[1.0, 1.0, 1.0], &[0.0, 0.0], 1e-12).is_none());
    }

    /// `solve_dense` and `solve_clarabel` both solve the QP, to within `tol` of each other.
    fn dense_agrees_with_clarabel(
        h: &[f64],
        q: &[f64],
        g: &[f64],
        rhs: &[f64],
        tol: f64,
        case: usize,
    ) {
        let qp = Qp { h, q, g, rhs };
        let (a, b) = (solve_dense(&qp), solve_clarabel(&qp));
        let (Ok(a), Ok(b)) = (&a, &b) else {
            panic!("case {case}: {a:?} vs {b:?}");
        };
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < tol, "case {case}: {a:?} vs {b:?}");
        }
    }

    /// The dense active-set method against clarabel on QPs with hundreds of rows (the
    /// on-line targets have thousands), so that the lanes and the remainder of the
    /// scans are both exercised.
    #[test]
    fn dense_qps_with_many_rows_agree_with_clarabel() {
        let mut r = StdRng::seed_from_u64(11);
        for case in 0..60 {
            let m = 2 + case % 2;
            let k = 200 + r.random_range(0..203);
            let h: Vec<f64> = (0..m * m)
                .map(|i| {
                    if i % (m + 1) == 0 {
                        1.0 + r.random::<f64>()
                    } else {
                        0.0
                    }
                })
                .collect();
            let q: Vec<f64> = (0..m).map(|_| 40.0 * (r.random::<f64>() - 0.5)).collect();
            // rows tangent to the unit sphere: the optimum sits on a few of them
            let mut g = Vec::with_capacity(k * m);
            for _ in 0..k {
                let d: Vec<f64> = (0..m).map(|_| r.random::<f64>() - 0.5).collect();
                let n = d.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-9);
                g.extend(d.iter().map(|x| x / n));
            }
            let rhs = vec![1.0; k];
            dense_agrees_with_clarabel(&h, &q, &g, &rhs, 1e-6, case);
        }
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
            dense_agrees_with_clarabel(&h, &q, &g, &rhs, 1e-7, case);
        }
    }
}
