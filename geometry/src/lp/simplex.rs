//! Dense revised simplex on the dual of `max cᵀx s.t. Ax ≤ b`.
//!
//! The dual is the standard-form LP
//!
//! ```text
//! minimize bᵀy   s.t.  Aᵀy = c,  y ≥ 0          (n equality rows, m columns)
//! ```
//!
//! solved by the two-phase revised simplex method with an explicit `n × n` basis
//! inverse. The simplex multipliers of the dual are the primal point: with basis `B`
//! (a set of `n` rows of `A`), `π = B⁻ᵀ c_B` solves `a_j·π = b_j` for `j ∈ B`, and the
//! reduced cost `d_j = b_j − a_j·π` is the slack of primal row `j`. Optimality
//! (`d ≥ 0`) is therefore primal feasibility of `π`, which is checked again on exit.
//!
//! * Phase 1 minimises the sum of `n` artificial variables; a positive optimum proves
//!   that `c` is not a non-negative combination of the rows, so the primal is
//!   infeasible or unbounded. A second LP with `c = 0` tells which (Farkas).
//! * Phase 2 unbounded proves the primal infeasible.
//! * Pricing is Dantzig's rule; after a streak of degenerate pivots it switches to
//!   Bland's rule, which cannot cycle. The basis inverse is refactorised from scratch
//!   every [`REFACTOR_EVERY`] pivots and once more at the optimum, which is then
//!   re-priced and certified from the rows themselves (dual point non-negative and
//!   reproducing `c`, primal point feasible, no duality gap); a basis that fails the
//!   certificate, or that a refactorisation finds singular, is a solver breakdown, on
//!   which the default chain ([`super::CertifiedSimplex`]) re-solves with microlp.

use super::{LpSolution, LpSolver, LpStatus, RowSource};
use crate::{GeometryError, Result, Tolerance};

/// The crate's dense revised simplex on the dual (module `lp::simplex`): fast for few
/// variables, its optimum certified from the rows. A failed certificate is a breakdown
/// ([`GeometryError::Solver`] naming `"simplex"`); use it inside
/// [`CertifiedSimplex`](super::CertifiedSimplex) to have microlp take over then.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DenseSimplex;

impl LpSolver for DenseSimplex {
    fn name(&self) -> &'static str {
        "simplex"
    }

    fn maximize<S: RowSource + ?Sized>(
        &self,
        rows: &S,
        c: &[f64],
        tol: &Tolerance,
    ) -> Result<LpSolution> {
        maximize(rows, c, tol)
    }
}

/// A solver breakdown of this backend (the default chain then re-solves with microlp).
fn breakdown(reason: impl Into<String>) -> GeometryError {
    GeometryError::Solver {
        backend: "simplex",
        reason: reason.into(),
    }
}

/// Pivots between two refactorisations of the basis inverse.
const REFACTOR_EVERY: usize = 40;

/// Solves the LP; see the module docs.
fn maximize<S: RowSource + ?Sized>(src: &S, c: &[f64], tol: &Tolerance) -> Result<LpSolution> {
    let n = src.dim();
    let m = src.n_rows();
    let cnorm = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m == 0 {
        return Ok(if cnorm == 0.0 {
            LpSolution {
                status: LpStatus::Optimal,
                x: vec![0.0; n],
                value: 0.0,
            }
        } else {
            LpSolution::unbounded(c.to_vec())
        });
    }
    let mut t = Tableau::new(src, c, tol);
    match t.phase1()? {
        Phase1::Feasible => {}
        Phase1::Infeasible(direction) => {
            // Primal infeasible or unbounded: decide by a pure feasibility LP.
            if cnorm == 0.0 {
                return Ok(LpSolution::infeasible());
            }
            let zero = vec![0.0; n];
            let feas = maximize(src, &zero, tol)?;
            return Ok(match feas.status {
                LpStatus::Optimal => LpSolution::unbounded(direction),
                _ => LpSolution::infeasible(),
            });
        }
    }
    if !t.phase2()? {
        return Ok(LpSolution::infeasible());
    }
    // a fresh basis inverse, priced again: drift in the updated inverse can make a
    // non-optimal basis look optimal
    t.refactor();
    if !t.phase2()? {
        return Ok(LpSolution::infeasible());
    }
    t.certify_dual()?;
    let x = t.multipliers(false);
    let value = c.iter().zip(&x).map(|(a, b)| a * b).sum();
    Ok(LpSolution {
        status: LpStatus::Optimal,
        x,
        value,
    })
}

enum Phase1 {
    Feasible,
    Infeasible(Vec<f64>),
}

struct Tableau<'a, S: RowSource + ?Sized> {
    src: &'a S,
    n: usize,
    m: usize,
    c: &'a [f64],
    sign: Vec<f64>,
    /// Basis column ids: `< m` a row of A, `m + k` the k-th artificial.
    basis: Vec<usize>,
    in_basis: Vec<bool>,
    /// Row-major basis inverse.
    binv: Vec<f64>,
    xb: Vec<f64>,
    tol: Tolerance,
    pivots: usize,
    work: Vec<f64>,
    pi: Vec<f64>,
    /// Set when a refactorisation found the basis singular.
    singular: bool,
}

impl<'a, S: RowSource + ?Sized> Tableau<'a, S> {
    fn new(src: &'a S, c: &'a [f64], tol: &Tolerance) -> Self {
        let n = src.dim();
        let m = src.n_rows();
        let sign: Vec<f64> = c
            .iter()
            .map(|v| if *v < 0.0 { -1.0 } else { 1.0 })
            .collect();
        let mut binv = vec![0.0; n * n];
        for k in 0..n {
            binv[k * n + k] = sign[k];
        }
        Tableau {
            src,
            n,
            m,
            c,
            xb: c.iter().map(|v| v.abs()).collect(),
            sign,
            basis: (m..m + n).collect(),
            in_basis: vec![false; m],
            binv,
            tol: *tol,
            pivots: 0,
            work: vec![0.0; n],
            pi: vec![0.0; n],
            singular: false,
        }
    }

    fn cost(&self, j: usize, phase1: bool) -> f64 {
        match (j < self.m, phase1) {
            (true, true) => 0.0,
            (true, false) => self.src.rhs(j),
            (false, true) => 1.0,
            (false, false) => 0.0,
        }
    }

    /// `π = B⁻ᵀ c_B`.
    fn multipliers(&self, phase1: bool) -> Vec<f64> {
        let n = self.n;
        let mut pi = vec![0.0; n];
        for r in 0..n {
            let cb = self.cost(self.basis[r], phase1);
            if cb != 0.0 {
                let row = &self.binv[r * n..(r + 1) * n];
                for (p, v) in pi.iter_mut().zip(row) {
                    *p += cb * v;
                }
            }
        }
        pi
    }

    /// `w = B⁻¹ a_j` into `self.work`.
    fn ftran(&mut self, j: usize) {
        let n = self.n;
        if j < self.m {
            let a = self.src.row(j);
            for r in 0..n {
                let row = &self.binv[r * n..(r + 1) * n];
                self.work[r] = row.iter().zip(a).map(|(x, y)| x * y).sum();
            }
        } else {
            let k = j - self.m;
            for r in 0..n {
                self.work[r] = self.binv[r * n + k] * self.sign[k];
            }
        }
    }

    /// The optimality certificate, from the rows themselves rather than from the updated
    /// basis inverse: the dual point `y = B⁻¹c` of the final basis must be non-negative
    /// (zero on artificials) and reproduce `c` (`‖Σᵣ yᵣ a_{Bᵣ} − c‖∞` small), the primal
    /// point `π` must make the basic rows tight (the others hold by the last pricing
    /// pass), and the duality gap `Σᵣ yᵣ b_{Bᵣ} − cᵀπ` must vanish; then `π` is optimal by
    /// weak duality. All of it costs `O(n²)`. After long degenerate pivot sequences
    /// round-off can leave a basis whose inverse no longer matches it: `π` prices out and
    /// `y ≥ 0`, yet `cᵀπ` is far below the maximum (seen on nearly parallel facet pairs,
    /// `tests/it/lp_backends.rs`). Any failed check is reported as a solver breakdown so
    /// that the caller uses another backend.
    fn certify_dual(&self) -> Result<()> {
        let n = self.n;
        let scale = self.c.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let mut residual = self.c.to_vec();
        let mut dual_value = 0.0;
        for r in 0..n {
            let y: f64 = (0..n).map(|k| self.binv[r * n + k] * self.c[k]).sum();
            let j = self.basis[r];
            let artificial = j >= self.m;
            if (artificial && y.abs() > 1e-9 * scale) || (!artificial && y < -1e-9 * scale) {
                return Err(breakdown(format!(
                    "final basis not dual feasible (y = {y:e})"
                )));
            }
            if !artificial {
                for (res, a) in residual.iter_mut().zip(self.src.row(j)) {
                    *res -= y * a;
                }
                dual_value += y * self.src.rhs(j);
            }
        }
        let res = residual.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if res > 1e-7 * scale {
            return Err(breakdown(format!("dual residual ‖Aᵀy − c‖ = {res:e}")));
        }
        // the non-basic rows hold at π by the last pricing pass (their reduced costs are
        // their slacks); the basic rows must be tight, which a drifted inverse breaks
        let pi = self.multipliers(false);
        let basic = || self.basis.iter().filter(|&&j| j < self.m);
        let bscale = basic().fold(1.0f64, |a, &j| a.max(self.src.rhs(j).abs()));
        let worst = basic()
            .map(|&j| {
                let a = self.src.row(j);
                (a.iter().zip(&pi).map(|(x, y)| x * y).sum::<f64>() - self.src.rhs(j)).abs()
            })
            .fold(0.0f64, f64::max);
        if worst > 1e-7 * bscale {
            return Err(breakdown(format!(
                "a basic row is off by {worst:e} at the primal point"
            )));
        }
        let primal_value: f64 = self.c.iter().zip(&pi).map(|(a, b)| a * b).sum();
        let gap = dual_value - primal_value;
        if gap.abs() > 1e-7 * scale * bscale {
            return Err(breakdown(format!("duality gap {gap:e}")));
        }
        Ok(())
    }

    fn artificial_sum(&self) -> f64 {
        self.basis
            .iter()
            .zip(&self.xb)
            .filter(|(j, _)| **j >= self.m)
            .map(|(_, v)| *v)
            .sum()
    }

    fn phase1(&mut self) -> Result<Phase1> {
        let thresh = self.tol.eps * (1.0 + self.c.iter().map(|v| v.abs()).sum::<f64>());
        loop {
            if self.artificial_sum() <= thresh {
                break;
            }
            if !self.iterate(true)? {
                break;
            }
        }
        if self.artificial_sum() > thresh {
            return Ok(Phase1::Infeasible(self.multipliers(true)));
        }
        self.drive_out_artificials();
        Ok(Phase1::Feasible)
    }

    /// Returns `false` if the dual is unbounded (primal infeasible).
    fn phase2(&mut self) -> Result<bool> {
        loop {
            match self.step(false)? {
                Step::Optimal => return Ok(true),
                Step::Unbounded => return Ok(false),
                Step::Pivoted => {}
            }
        }
    }

    /// One phase-1 iteration; `false` when optimal.
    fn iterate(&mut self, phase1: bool) -> Result<bool> {
        match self.step(phase1)? {
            Step::Pivoted => Ok(true),
            Step::Optimal => Ok(false),
            // Phase 1 is bounded below by 0; an unbounded ray means breakdown.
            Step::Unbounded => Err(breakdown("phase 1 reported an unbounded ray")),
        }
    }

    fn step(&mut self, phase1: bool) -> Result<Step> {
        if self.singular {
            return Err(breakdown("the basis became numerically singular"));
        }
        let limit = 50 * (self.m + self.n) + 1000;
        if self.pivots > limit {
            return Err(breakdown(format!("iteration limit {limit} reached")));
        }
        if crate::deadline::lp_deadline_passed() {
            return Err(GeometryError::Interrupted {
                what: "LP (simplex pivots)",
            });
        }
        self.pi = self.multipliers(phase1);
        let bland = self.pivots > 4 * (self.n + 10);
        let mut enter = None;
        let mut best = 0.0;
        for j in 0..self.m {
            if self.in_basis[j] {
                continue;
            }
            let a = self.src.row(j);
            let cost = self.cost(j, phase1);
            let d = cost - a.iter().zip(&self.pi).map(|(x, y)| x * y).sum::<f64>();
            // reduced costs are primal slacks in phase 2: relative to |b_j|
            if d < -self.tol.optimality * (1.0 + cost.abs()) && d < best {
                enter = Some(j);
                if bland {
                    break;
                }
                best = d;
            }
        }
        let Some(q) = enter else {
            return Ok(Step::Optimal);
        };
        self.ftran(q);
        let mut leave: Option<(usize, f64)> = None;
        for r in 0..self.n {
            let w = self.work[r];
            if w > self.tol.pivot {
                let ratio = self.xb[r].max(0.0) / w;
                let better = match leave {
                    None => true,
                    Some((lr, lv)) => {
                        ratio < lv - 1e-14 || (ratio <= lv + 1e-14 && self.prefer_leaving(r, lr))
                    }
                };
                if better {
                    leave = Some((r, ratio));
                }
            }
        }
        let Some((p, _)) = leave else {
            return Ok(Step::Unbounded);
        };
        self.pivot(p, q);
        Ok(Step::Pivoted)
    }

    /// Tie-break in the ratio test: artificials leave first, then the smaller index.
    fn prefer_leaving(&self, r: usize, current: usize) -> bool {
        let (a, b) = (self.basis[r], self.basis[current]);
        (a >= self.m && b < self.m) || ((a >= self.m) == (b >= self.m) && a < b)
    }

    /// Pivots column `q` into basis row `p`, using `self.work = B⁻¹ a_q`.
    fn pivot(&mut self, p: usize, q: usize) {
        let n = self.n;
        let wp = self.work[p];
        let theta = self.xb[p] / wp;
        for r in 0..n {
            if r != p {
                self.xb[r] -= theta * self.work[r];
            }
        }
        self.xb[p] = theta;
        for k in 0..n {
            self.binv[p * n + k] /= wp;
        }
        for r in 0..n {
            let f = self.work[r];
            if r != p && f != 0.0 {
                for k in 0..n {
                    self.binv[r * n + k] -= f * self.binv[p * n + k];
                }
            }
        }
        let old = self.basis[p];
        if old < self.m {
            self.in_basis[old] = false;
        }
        self.basis[p] = q;
        if q < self.m {
            self.in_basis[q] = true;
        }
        self.pivots += 1;
        if self.pivots % REFACTOR_EVERY == 0 {
            self.refactor();
        }
    }

    /// Recomputes `B⁻¹` and `x_B = B⁻¹ c` from scratch (Gauss–Jordan, partial pivoting).
    fn refactor(&mut self) {
        let n = self.n;
        let mut bmat = vec![0.0; n * n];
        for (col, &j) in self.basis.iter().enumerate() {
            if j < self.m {
                for (r, v) in self.src.row(j).iter().enumerate() {
                    bmat[r * n + col] = *v;
                }
            } else {
                let k = j - self.m;
                bmat[k * n + col] = self.sign[k];
            }
        }
        if let Some(inv) = invert(&bmat, n, self.tol.pivot) {
            self.binv = inv;
            for r in 0..n {
                self.xb[r] = (0..n).map(|k| self.binv[r * n + k] * self.c[k]).sum();
            }
        } else {
            // the basis is numerically singular (nearly parallel rows entered on tiny
            // pivots): the updated inverse cannot be trusted any more
            self.singular = true;
        }
    }

    /// After phase 1, pivots every artificial still basic (at level 0) out of the basis
    /// where a real column can replace it.
    fn drive_out_artificials(&mut self) {
        for p in 0..self.n {
            if self.basis[p] < self.m {
                continue;
            }
            let mut best: Option<(usize, f64)> = None;
            for j in 0..self.m {
                if self.in_basis[j] {
                    continue;
                }
                let a = self.src.row(j);
                let w: f64 = self.binv[p * self.n..(p + 1) * self.n]
                    .iter()
                    .zip(a)
                    .map(|(x, y)| x * y)
                    .sum();
                if w.abs() > self.tol.pivot.max(1e-9) && best.is_none_or(|(_, b)| w.abs() > b) {
                    best = Some((j, w.abs()));
                }
            }
            if let Some((j, _)) = best {
                self.ftran(j);
                self.xb[p] = 0.0;
                self.pivot(p, j);
            }
        }
    }
}

enum Step {
    Pivoted,
    Optimal,
    Unbounded,
}

/// Inverse of a dense row-major `n × n` matrix by Gauss–Jordan elimination with partial
/// pivoting; `None` if a pivot falls below `pivot_tol`.
pub(crate) fn invert(a: &[f64], n: usize, pivot_tol: f64) -> Option<Vec<f64>> {
    let mut m = a.to_vec();
    let mut inv = vec![0.0; n * n];
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    for col in 0..n {
        let piv =
            (col..n).max_by(|&x, &y| m[x * n + col].abs().total_cmp(&m[y * n + col].abs()))?;
        if m[piv * n + col].abs() < pivot_tol {
            return None;
        }
        if piv != col {
            for k in 0..n {
                m.swap(piv * n + k, col * n + k);
                inv.swap(piv * n + k, col * n + k);
            }
        }
        let d = m[col * n + col];
        for k in 0..n {
            m[col * n + k] /= d;
            inv[col * n + k] /= d;
        }
        for r in 0..n {
            let f = m[r * n + col];
            if r != col && f != 0.0 {
                for k in 0..n {
                    m[r * n + k] -= f * m[col * n + k];
                    inv[r * n + k] -= f * inv[col * n + k];
                }
            }
        }
    }
    Some(inv)
}
