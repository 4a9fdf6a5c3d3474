//! good_lp backends (clarabel, microlp): the library path of the LP layer.
//!
//! Status mapping happens in exactly one place, [`map_clarabel_status`], because good_lp's
//! clarabel backend returns `Ok` for `DualInfeasible` (an unbounded primal).

use super::{LpBackend, LpSolution, LpStatus, RowSource};
use crate::{GeometryError, Result, Tolerance};
use good_lp::solvers::clarabel::clarabel;
use good_lp::solvers::microlp::microlp;
use good_lp::{
    variable, Expression, ProblemVariables, ResolutionError, Solution, SolverModel, Variable,
};

/// Builds the good_lp model and solves it with `backend` (Clarabel or Microlp).
pub(crate) fn maximize<S: RowSource>(
    src: &S,
    c: &[f64],
    backend: LpBackend,
    tol: &Tolerance,
) -> Result<LpSolution> {
    let n = src.dim();
    let mut vars = ProblemVariables::new();
    let x: Vec<Variable> = (0..n).map(|_| vars.add(variable())).collect();
    let objective: Expression = x.iter().zip(c).map(|(v, ci)| *ci * *v).sum();
    let rows = (0..src.n_rows()).map(|i| {
        let lhs: Expression = x.iter().zip(src.row(i)).map(|(v, a)| *a * *v).sum();
        lhs.leq(src.rhs(i))
    });
    let problem = vars.maximise(objective);
    match backend {
        LpBackend::Clarabel => {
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
            let solved = model.solve();
            let solution = match solved {
                Ok(s) => s,
                Err(e) => return map_resolution_error(e, backend),
            };
            let mut status = map_clarabel_status(solution.inner().status)?;
            let xs: Vec<f64> = x.iter().map(|v| solution.value(*v)).collect();
            if status == LpStatus::Unbounded && c.iter().any(|v| *v != 0.0) {
                // A dual-infeasibility certificate does not prove the primal feasible
                // (both may be infeasible): decide with the pure feasibility problem.
                let zero = vec![0.0; n];
                if maximize(src, &zero, backend, tol)?.status == LpStatus::Infeasible {
                    status = LpStatus::Infeasible;
                }
            }
            Ok(finish(status, xs, c, tol))
        }
        LpBackend::Microlp | LpBackend::Simplex => {
            let mut model = problem.using(microlp);
            for r in rows {
                model.add_constraint(r);
            }
            match model.solve() {
                Ok(s) => {
                    let xs: Vec<f64> = x.iter().map(|v| s.value(*v)).collect();
                    Ok(finish(LpStatus::Optimal, xs, c, tol))
                }
                Err(e) => map_resolution_error(e, backend),
            }
        }
    }
}

fn finish(status: LpStatus, x: Vec<f64>, c: &[f64], _tol: &Tolerance) -> LpSolution {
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

fn map_resolution_error(e: ResolutionError, backend: LpBackend) -> Result<LpSolution> {
    match e {
        ResolutionError::Infeasible => Ok(LpSolution::infeasible()),
        ResolutionError::Unbounded => Ok(LpSolution::unbounded(Vec::new())),
        other => Err(GeometryError::Solver {
            backend: backend.name(),
            reason: other.to_string(),
        }),
    }
}
