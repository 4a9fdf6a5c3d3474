//! good_lp backends (clarabel, microlp): the library path of the LP layer.
//!
//! Status mapping happens in exactly one place, [`map_clarabel_status`], because good_lp's
//! clarabel backend returns `Ok` for `DualInfeasible` (an unbounded primal).

use super::{LpSolution, LpSolver, LpStatus, RowSource};
use crate::{GeometryError, Result, Tolerance};
use good_lp::solvers::clarabel::clarabel;
use good_lp::solvers::microlp::microlp;
use good_lp::variable::UnsolvedProblem;
use good_lp::{
    variable, Constraint, Expression, ProblemVariables, ResolutionError, Solution, SolverModel,
    Variable,
};

/// good_lp with the clarabel interior-point solver (the library path). Its
/// `DualInfeasible` status (an unbounded primal, which good_lp reports as success) is
/// mapped here; the primal's feasibility is then decided separately.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Clarabel;

/// good_lp with the pure-Rust microlp simplex (a second independent reference, and the
/// fallback of [`CertifiedSimplex`](super::CertifiedSimplex)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Microlp;

impl LpSolver for Clarabel {
    fn name(&self) -> &'static str {
        "clarabel"
    }

    fn maximize<S: RowSource + ?Sized>(
        &self,
        src: &S,
        c: &[f64],
        tol: &Tolerance,
    ) -> Result<LpSolution> {
        let (problem, x, rows) = model(src, c);
        let mut model = problem.using(clarabel);
        model
            .settings()
            .verbose(false)
            .tol_feas(1e-10)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10);
        for r in rows {
            model.add_constraint(r);
        }
        let solution = match model.solve() {
            Ok(s) => s,
            Err(e) => return map_resolution_error(e, self.name()),
        };
        let mut status = map_clarabel_status(solution.inner().status)?;
        let xs: Vec<f64> = x.iter().map(|v| solution.value(*v)).collect();
        if status == LpStatus::Unbounded && c.iter().any(|v| *v != 0.0) {
            // A dual-infeasibility certificate does not prove the primal feasible
            // (both may be infeasible): decide with the pure feasibility problem.
            let zero = vec![0.0; src.dim()];
            if self.maximize(src, &zero, tol)?.status == LpStatus::Infeasible {
                status = LpStatus::Infeasible;
            }
        }
        Ok(finish(status, xs, c))
    }
}

impl LpSolver for Microlp {
    fn name(&self) -> &'static str {
        "microlp"
    }

    fn maximize<S: RowSource + ?Sized>(
        &self,
        src: &S,
        c: &[f64],
        _tol: &Tolerance,
    ) -> Result<LpSolution> {
        let (problem, x, rows) = model(src, c);
        let mut model = problem.using(microlp);
        for r in rows {
            model.add_constraint(r);
        }
        match model.solve() {
            Ok(s) => {
                let xs: Vec<f64> = x.iter().map(|v| s.value(*v)).collect();
                Ok(finish(LpStatus::Optimal, xs, c))
            }
            Err(e) => map_resolution_error(e, self.name()),
        }
    }
}

/// The good_lp problem `max cᵀx`, its variables and its rows `aᵢ·x ≤ bᵢ`.
fn model<S: RowSource + ?Sized>(
    src: &S,
    c: &[f64],
) -> (UnsolvedProblem, Vec<Variable>, Vec<Constraint>) {
    let mut vars = ProblemVariables::new();
    let x: Vec<Variable> = (0..src.dim()).map(|_| vars.add(variable())).collect();
    let objective: Expression = x.iter().zip(c).map(|(v, ci)| *ci * *v).sum();
    let rows = (0..src.n_rows())
        .map(|i| {
            let lhs: Expression = x.iter().zip(src.row(i)).map(|(v, a)| *a * *v).sum();
            lhs.leq(src.rhs(i))
        })
        .collect();
    (vars.maximise(objective), x, rows)
}

fn finish(status: LpStatus, x: Vec<f64>, c: &[f64]) -> LpSolution {
    match status {
        LpStatus::Optimal => {
            let value = c.iter().zip(&x).map(|(a, b)| a * b).sum();
            LpSolution { status, x, value }
        }
        LpStatus::Unbounded => LpSolution::unbounded(x),
        LpStatus::Infeasible => LpSolution::infeasible(),
    }
}

/// The audited status map for clarabel.
fn map_clarabel_status(status: clarabel::solver::SolverStatus) -> Result<LpStatus> {
    use clarabel::solver::SolverStatus as S;
    match status {
        S::Solved | S::AlmostSolved => Ok(LpStatus::Optimal),
        // good_lp maps these to Ok; they mean the primal is unbounded.
        S::DualInfeasible | S::AlmostDualInfeasible => Ok(LpStatus::Unbounded),
        S::PrimalInfeasible | S::AlmostPrimalInfeasible => Ok(LpStatus::Infeasible),
        other => Err(GeometryError::Solver {
            backend: "clarabel",
            reason: format!("{other:?}"),
        }),
    }
}

fn map_resolution_error(e: ResolutionError, backend: &'static str) -> Result<LpSolution> {
    match e {
        ResolutionError::Infeasible => Ok(LpSolution::infeasible()),
        ResolutionError::Unbounded => Ok(LpSolution::unbounded(Vec::new())),
        other => Err(GeometryError::Solver {
            backend,
            reason: other.to_string(),
        }),
    }
}
