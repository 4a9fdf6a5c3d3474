//! A bounded-variable primal simplex for `max dᵀx s.t. A x = b, lo ≤ x ≤ hi` with
//! `A` of size `m × n`, `m ≪ n` (the factor LPs of constrained zonotopes).
//!
//! Textbook method (Chvátal, *Linear Programming*, ch. 8): a basis of `m` columns,
//! every nonbasic variable at one of its bounds, an explicit `m × m` basis inverse
//! updated per pivot (Gauss–Jordan on the pivot column) and recomputed from scratch
//! every [`REFACTOR_EVERY`] pivots. Phase 1 starts from all structurals at a bound and
//! one artificial per row (`±eᵢ`, bounds `[0, ∞)`), maximising `−Σ artificials`; an
//! artificial that leaves the basis never re-enters, one still basic at zero is kept
//! with bounds `[0, 0]` (a redundant row). Pricing is Dantzig's largest reduced cost;
//! after `m + 10` consecutive degenerate pivots the phase switches to Bland's rule
//! (smallest index enters and leaves), which cannot cycle. The work is bounded up
//! front: at most `50·(m + n)` pivots (bound flips included) in both phases together.
//!
//! Tolerances come from [`Tolerance`]: `pivot` bounds the admissible pivot element,
//! `optimality·max(1, ‖d‖∞)` the reduced costs, and the feasibility of phase 1 is
//! decided at `eps·max(1, ‖b‖∞, ‖lo‖∞, ‖hi‖∞)` per row ([`Tolerance::distance`]).

use crate::error::{check_dim, check_finite, check_finite_vec};
use crate::{GeometryError, Result, Tolerance};
use faer::MatRef;

/// Pivots between two recomputations of the basis inverse.
pub const REFACTOR_EVERY: usize = 50;

/// How [`maximize_bounded`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundedStatus {
    /// An optimal `x` was found.
    Optimal,
    /// No `x` satisfies `Ax = b, lo ≤ x ≤ hi` (to the tolerance).
    Infeasible,
    /// The pivot cap `50·(m + n)` was reached; `x` is empty.
    IterationLimit,
}

/// The result of [`maximize_bounded`].
#[derive(Debug, Clone, PartialEq)]
pub struct BoundedSolution {
    /// How the LP ended.
    pub status: BoundedStatus,
    /// The optimal point (status `Optimal`, inside `[lo, hi]`), otherwise empty.
    pub x: Vec<f64>,
    /// `dᵀx` (status `Optimal`), `−∞` otherwise.
    pub value: f64,
    /// Pivots and bound flips done in both phases.
    pub pivots: usize,
}

/// Solves `max dᵀx s.t. A x = b, lo ≤ x ≤ hi` with the bounded-variable simplex
/// (module docs). The feasible set is bounded, so the LP is optimal or infeasible; a
/// zero `d` runs phase 1 only (a feasibility test).
///
/// ```
/// use faer::mat;
/// use stmpc_geometry::lp::{maximize_bounded, BoundedStatus};
/// use stmpc_geometry::Tolerance;
/// // max x₁ + 2x₂ s.t. x₁ + x₂ = 0.5, −1 ≤ x ≤ 1: x = (−0.5, 1), value 1.5
/// let a = mat![[1.0, 1.0]];
/// let (lo, hi) = ([-1.0; 2], [1.0; 2]);
/// let s = maximize_bounded(a.as_ref(), &[0.5], &lo, &hi, &[1.0, 2.0], &Tolerance::DEFAULT).unwrap();
/// assert_eq!(s.status, BoundedStatus::Optimal);
/// assert!((s.value - 1.5).abs() < 1e-12);
/// ```
///
/// # Errors
/// [`GeometryError::DimensionMismatch`] naming `b`, `lo`, `hi` or `d`;
/// [`GeometryError::NonFinite`] naming `A`, `b`, `lo`, `hi` or `d`;
/// [`GeometryError::InvalidArgument`] for a bound `loⱼ > hiⱼ`.
pub fn maximize_bounded(
    a: MatRef<'_, f64>,
    b: &[f64],
    lo: &[f64],
    hi: &[f64],
    d: &[f64],
    tol: &Tolerance,
) -> Result<BoundedSolution> {
    let (m, n) = (a.nrows(), a.ncols());
    check_dim("bounded LP: length of b vs rows of A", m, b.len())?;
    check_dim("bounded LP: length of lo vs columns of A", n, lo.len())?;
    check_dim("bounded LP: length of hi vs columns of A", n, hi.len())?;
    check_dim("bounded LP: length of d vs columns of A", n, d.len())?;
    check_finite("bounded LP matrix A", m, |i, j| a[(i, j)], n)?;
    for (what, v) in [
        ("bounded LP b", b),
        ("bounded LP lo", lo),
        ("bounded LP hi", hi),
        ("bounded LP objective d", d),
    ] {
        check_finite_vec(what, v)?;
    }
    if let Some(j) = (0..n).find(|&j| lo[j] > hi[j]) {
        return Err(GeometryError::InvalidArgument {
            what: "bounded LP: lower bound above upper bound",
            value: lo[j] - hi[j],
            reason: "every lo[j] must be ≤ hi[j]",
        });
    }
    Ok(Tableau::new(a, b, lo, hi, d, tol).solve())
}

/// The state of the method: variables `0..n` structural, `n..n+m` artificial.
struct Tableau<'a> {
    m: usize,
    n: usize,
    /// `A`, column-major.
    cols: Vec<f64>,
    /// Sign of artificial `i`'s column `±eᵢ`.
    art_sign: Vec<f64>,
    b: &'a [f64],
    lo: Vec<f64>,
    hi: Vec<f64>,
    d: &'a [f64],
    x: Vec<f64>,
    /// `basis[r]`: the variable basic in row `r`.
    basis: Vec<usize>,
    /// `row_of[j]`: the basis row of variable `j`, `usize::MAX` when nonbasic.
    row_of: Vec<usize>,
    /// `B⁻¹`, row-major `m × m`.
    binv: Vec<f64>,
    pivots: usize,
    cap: usize,
    since_refactor: usize,
    tol: Tolerance,
}

const NONBASIC: usize = usize::MAX;

/// Why a phase stopped.
enum PhaseEnd {
    Optimal,
    Cap,
}

impl<'a> Tableau<'a> {
    fn new(
        a: MatRef<'_, f64>,
        b: &'a [f64],
        lo: &[f64],
        hi: &[f64],
        d: &'a [f64],
        tol: &Tolerance,
    ) -> Self {
        let (m, n) = (a.nrows(), a.ncols());
        let cols: Vec<f64> = (0..n)
            .flat_map(|j| (0..m).map(move |i| a[(i, j)]))
            .collect();
        // start each structural at the bound its objective prefers
        let mut x: Vec<f64> = (0..n)
            .map(|j| if d[j] > 0.0 { hi[j] } else { lo[j] })
            .collect();
        let mut art_sign = vec![1.0; m];
        for i in 0..m {
            let r = b[i] - (0..n).map(|j| cols[j * m + i] * x[j]).sum::<f64>();
            art_sign[i] = if r >= 0.0 { 1.0 } else { -1.0 };
            x.push(r.abs());
        }
        let mut lo2 = lo.to_vec();
        let mut hi2 = hi.to_vec();
        lo2.extend(std::iter::repeat_n(0.0, m));
        hi2.extend(std::iter::repeat_n(f64::INFINITY, m));
        let mut row_of = vec![NONBASIC; n + m];
        let mut binv = vec![0.0; m * m];
        for i in 0..m {
            row_of[n + i] = i;
            binv[i * m + i] = art_sign[i];
        }
        Tableau {
            m,
            n,
            cols,
            art_sign,
            b,
            lo: lo2,
            hi: hi2,
            d,
            x,
            basis: (n..n + m).collect(),
            row_of,
            binv,
            pivots: 0,
            cap: 50 * (m + n),
            since_refactor: 0,
            tol: *tol,
        }
    }

    fn solve(mut self) -> BoundedSolution {
        let fail = |status, pivots| BoundedSolution {
            status,
            x: Vec::new(),
            value: f64::NEG_INFINITY,
            pivots,
        };
        if let PhaseEnd::Cap = self.phase(true) {
            return fail(BoundedStatus::IterationLimit, self.pivots);
        }
        let scale = self
            .b
            .iter()
            .chain(&self.lo[..self.n])
            .chain(&self.hi[..self.n])
            .fold(1.0f64, |s, v| s.max(v.abs()));
        let feas = self.tol.distance(scale);
        if (self.n..self.n + self.m).any(|k| self.x[k] > feas) {
            return fail(BoundedStatus::Infeasible, self.pivots);
        }
        for k in self.n..self.n + self.m {
            self.hi[k] = 0.0;
        }
        if self.d.iter().any(|v| *v != 0.0) {
            if let PhaseEnd::Cap = self.phase(false) {
                return fail(BoundedStatus::IterationLimit, self.pivots);
            }
        }
        let x: Vec<f64> = (0..self.n)
            .map(|j| self.x[j].clamp(self.lo[j], self.hi[j]))
            .collect();
        let value = x.iter().zip(self.d).map(|(a, b)| a * b).sum();
        BoundedSolution {
            status: BoundedStatus::Optimal,
            x,
            value,
            pivots: self.pivots,
        }
    }

    fn cost(&self, j: usize, phase1: bool) -> f64 {
        match (phase1, j < self.n) {
            (true, true) => 0.0,
            (true, false) => -1.0,
            (false, true) => self.d[j],
            (false, false) => 0.0,
        }
    }

    /// `yᵀ A_j` for the column of variable `j`.
    fn dot_col(&self, y: &[f64], j: usize) -> f64 {
        if j < self.n {
            let c = &self.cols[j * self.m..(j + 1) * self.m];
            c.iter().zip(y).map(|(a, b)| a * b).sum()
        } else {
            self.art_sign[j - self.n] * y[j - self.n]
        }
    }

    /// `B⁻¹ A_j`.
    fn ftran(&self, j: usize) -> Vec<f64> {
        let m = self.m;
        (0..m)
            .map(|r| {
                let row = &self.binv[r * m..(r + 1) * m];
                if j < self.n {
                    let c = &self.cols[j * m..(j + 1) * m];
                    row.iter().zip(c).map(|(a, b)| a * b).sum()
                } else {
                    row[j - self.n] * self.art_sign[j - self.n]
                }
            })
            .collect()
    }

    /// One phase; `true` for phase 1 (maximise `−Σ artificials`).
    fn phase(&mut self, phase1: bool) -> PhaseEnd {
        let dmax = if phase1 {
            1.0
        } else {
            self.d.iter().fold(1.0f64, |s, v| s.max(v.abs()))
        };
        let opt_tol = self.tol.optimality * dmax;
        let mut degenerate = 0usize;
        loop {
            if self.pivots >= self.cap {
                return PhaseEnd::Cap;
            }
            let bland = degenerate > self.m + 10;
            let Some((j, dj)) = self.price(phase1, opt_tol, bland) else {
                return PhaseEnd::Optimal;
            };
            let step = self.step(j, dj, bland);
            degenerate = if step > 0.0 { 0 } else { degenerate + 1 };
        }
    }

    /// The entering variable and its reduced cost, or `None` at optimality.
    fn price(&self, phase1: bool, opt_tol: f64, bland: bool) -> Option<(usize, f64)> {
        let m = self.m;
        let mut y = vec![0.0; m];
        for r in 0..m {
            let cb = self.cost(self.basis[r], phase1);
            if cb != 0.0 {
                let row = &self.binv[r * m..(r + 1) * m];
                y.iter_mut().zip(row).for_each(|(yi, v)| *yi += cb * v);
            }
        }
        let mut best: Option<(usize, f64)> = None;
        // artificials never re-enter
        for j in 0..self.n {
            if self.row_of[j] != NONBASIC || self.lo[j] == self.hi[j] {
                continue;
            }
            let dj = self.cost(j, phase1) - self.dot_col(&y, j);
            let at_lower = self.x[j] <= self.lo[j];
            let improving = (at_lower && dj > opt_tol) || (!at_lower && dj < -opt_tol);
            if !improving {
                continue;
            }
            if bland {
                return Some((j, dj));
            }
            if best.is_none_or(|(_, bd)| dj.abs() > bd.abs()) {
                best = Some((j, dj));
            }
        }
        best
    }

    /// Moves `j` in its improving direction as far as the bounds allow; returns the step.
    fn step(&mut self, j: usize, dj: f64, bland: bool) -> f64 {
        let sigma = if dj > 0.0 { 1.0 } else { -1.0 };
        let alpha = self.ftran(j);
        let mut t = self.hi[j] - self.lo[j];
        let mut leave: Option<(usize, f64)> = None; // (row, bound the leaving var goes to)
        for (r, &ar) in alpha.iter().enumerate() {
            let s = sigma * ar;
            if s.abs() <= self.tol.pivot {
                continue;
            }
            let k = self.basis[r];
            let (ti, bound) = if s > 0.0 {
                ((self.x[k] - self.lo[k]).max(0.0) / s, self.lo[k])
            } else {
                ((self.hi[k] - self.x[k]).max(0.0) / -s, self.hi[k])
            };
            let better = match leave {
                _ if ti < t - self.tol.pivot => true,
                Some((r0, _)) if ti <= t + self.tol.pivot => {
                    if bland {
                        k < self.basis[r0]
                    } else {
                        ar.abs() > alpha[r0].abs()
                    }
                }
                _ => false,
            };
            if better {
                t = ti.min(t);
                leave = Some((r, bound));
            }
        }
        self.pivots += 1;
        // t is finite: structurals have finite bounds and artificials never enter
        self.x[j] += sigma * t;
        for (r, &ar) in alpha.iter().enumerate() {
            let k = self.basis[r];
            self.x[k] -= sigma * t * ar;
        }
        if let Some((r, bound)) = leave {
            let k = self.basis[r];
            self.x[k] = bound;
            self.row_of[k] = NONBASIC;
            self.basis[r] = j;
            self.row_of[j] = r;
            self.update_inverse(r, &alpha);
        } else {
            // a bound flip: j lands exactly on its other bound
            self.x[j] = if sigma > 0.0 { self.hi[j] } else { self.lo[j] };
        }
        t
    }

    /// Gauss–Jordan update of `B⁻¹` after column `alpha = B⁻¹A_j` replaced row `r`.
    fn update_inverse(&mut self, r: usize, alpha: &[f64]) {
        let m = self.m;
        let p = alpha[r];
        for c in 0..m {
            self.binv[r * m + c] /= p;
        }
        for (i, &ai) in alpha.iter().enumerate() {
            if i == r || ai == 0.0 {
                continue;
            }
            for c in 0..m {
                self.binv[i * m + c] -= ai * self.binv[r * m + c];
            }
        }
        self.since_refactor += 1;
        if self.since_refactor >= REFACTOR_EVERY {
            self.refactor();
        }
    }

    /// Recomputes `B⁻¹` by Gauss–Jordan with partial pivoting and the basic values from
    /// the nonbasic ones; keeps the updated inverse if the basis looks singular.
    fn refactor(&mut self) {
        let m = self.m;
        self.since_refactor = 0;
        // [B | I] → [I | B⁻¹]
        let mut w = vec![0.0; m * 2 * m];
        for (r, &k) in self.basis.iter().enumerate() {
            for i in 0..m {
                w[i * 2 * m + r] = if k < self.n {
                    self.cols[k * m + i]
                } else if i == k - self.n {
                    self.art_sign[i]
                } else {
                    0.0
                };
            }
        }
        for i in 0..m {
            w[i * 2 * m + m + i] = 1.0;
        }
        for c in 0..m {
            let Some(p) =
                (c..m).max_by(|&x, &y| w[x * 2 * m + c].abs().total_cmp(&w[y * 2 * m + c].abs()))
            else {
                return;
            };
            let pv = w[p * 2 * m + c];
            if pv.abs() <= self.tol.pivot {
                return;
            }
            if p != c {
                for k in 0..2 * m {
                    w.swap(p * 2 * m + k, c * 2 * m + k);
                }
            }
            for k in 0..2 * m {
                w[c * 2 * m + k] /= pv;
            }
            for i in 0..m {
                let f = w[i * 2 * m + c];
                if i != c && f != 0.0 {
                    for k in 0..2 * m {
                        w[i * 2 * m + k] -= f * w[c * 2 * m + k];
                    }
                }
            }
        }
        for i in 0..m {
            self.binv[i * m..(i + 1) * m].copy_from_slice(&w[i * 2 * m + m..(i + 1) * 2 * m]);
        }
        // x_B = B⁻¹ (b − N x_N)
        let mut rhs = self.b.to_vec();
        for j in 0..self.n + self.m {
            if self.row_of[j] == NONBASIC && self.x[j] != 0.0 {
                for (i, ri) in rhs.iter_mut().enumerate() {
                    *ri -= self.column_entry(j, i) * self.x[j];
                }
            }
        }
        for r in 0..m {
            let row = &self.binv[r * m..(r + 1) * m];
            self.x[self.basis[r]] = row.iter().zip(&rhs).map(|(a, b)| a * b).sum();
        }
    }

    fn column_entry(&self, j: usize, i: usize) -> f64 {
        if j < self.n {
            self.cols[j * self.m + i]
        } else if i == j - self.n {
            self.art_sign[i]
        } else {
            0.0
        }
    }
}
