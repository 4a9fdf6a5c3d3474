//! The LP solver trait and the fallback chain.
//!
//! A backend is anything that implements [`LpSolver`]: the dense dual simplex
//! ([`DenseSimplex`](super::DenseSimplex)), clarabel ([`Clarabel`](super::Clarabel)) and
//! microlp ([`Microlp`](super::Microlp)). [`Fallback`] chains two of them: the second
//! solves the LP again when the first breaks down. The default backend,
//! [`CertifiedSimplex`], is the chain `Fallback(DenseSimplex, Microlp)`; longer chains
//! nest (`Fallback(a, Fallback(b, c))`).

use super::{LpSolution, LpStatus, RowSource};
use crate::{GeometryError, Result, Tolerance};

/// An LP backend: `maximize cᵀx s.t. aᵢ·x ≤ bᵢ` (all rows), `x ∈ ℝⁿ` free.
///
/// Called through [`maximize_with`](super::maximize_with), which checks the objective's
/// length and finiteness first. Outcomes of a well-posed LP (optimal, infeasible,
/// unbounded) are [`LpStatus`](super::LpStatus) values; `Err` means the backend broke
/// down ([`GeometryError::Solver`], or [`GeometryError::LpSolversFailed`] from a chain),
/// which is what sends the LP on to the next solver of a [`Fallback`].
///
/// ```
/// use stmpc_geometry::lp::{DenseRows, DenseSimplex, LpSolver, LpStatus};
/// use stmpc_geometry::Tolerance;
/// // max x  s.t.  x ≤ 2
/// let mut rows = DenseRows::new(1);
/// rows.push(&[1.0], 2.0);
/// let s = DenseSimplex.maximize(&rows, &[1.0], &Tolerance::DEFAULT).unwrap();
/// assert_eq!((s.status, s.value), (LpStatus::Optimal, 2.0));
/// assert_eq!(DenseSimplex.name(), "simplex");
/// ```
pub trait LpSolver {
    /// The name used in error messages (`"simplex"`, `"clarabel"`, `"microlp"`; a chain
    /// is named after its first solver).
    fn name(&self) -> &'static str;

    /// Solves the LP.
    ///
    /// # Errors
    /// A breakdown of the backend (see the trait docs).
    fn maximize<S: RowSource + ?Sized>(
        &self,
        rows: &S,
        c: &[f64],
        tol: &Tolerance,
    ) -> Result<LpSolution>;
}

/// One failed attempt of an LP chain: which solver, and what it reported.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SolverAttempt {
    /// The solver's [`LpSolver::name`].
    pub solver: &'static str,
    /// Its breakdown message.
    pub reason: String,
}

impl std::fmt::Display for SolverAttempt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.solver, self.reason)
    }
}

/// The solver `.0`, and `.1` on the same LP when `.0` breaks down or calls it infeasible.
///
/// A breakdown moves on ([`GeometryError::Solver`] or an inner chain's
/// [`GeometryError::LpSolversFailed`]); input errors, optima and unbounded rays are
/// returned as they are. When both break down the error is
/// [`GeometryError::LpSolversFailed`], listing every solver tried, in order.
///
/// An `Infeasible` verdict of `.0` is confirmed by `.1`: when `.1` finds a point (optimal
/// or unbounded), its answer is returned, otherwise the verdict stands (also when `.1`
/// breaks down). The dense simplex certifies its optima by a dual check but decides
/// infeasibility by a phase-1 threshold, and on a 1,948-row Fourier–Motzkin polytope
/// (`random4_m2`'s `T⁵`) it called a redundancy LP over a non-empty set infeasible;
/// LPs over empty sets are rare in set computations, so the second opinion costs little.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Fallback<A, B>(pub A, pub B);

/// The default backend: the dense dual simplex, whose optimum is certified, and microlp
/// when the simplex breaks down or its certificate fails (`LpBackend::Simplex`).
pub type CertifiedSimplex = Fallback<super::DenseSimplex, super::Microlp>;

/// The one value of [`CertifiedSimplex`].
pub const CERTIFIED_SIMPLEX: CertifiedSimplex = Fallback(super::DenseSimplex, super::Microlp);

impl<A: LpSolver, B: LpSolver> LpSolver for Fallback<A, B> {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn maximize<S: RowSource + ?Sized>(
        &self,
        rows: &S,
        c: &[f64],
        tol: &Tolerance,
    ) -> Result<LpSolution> {
        let tried = match self.0.maximize(rows, c, tol) {
            Ok(s) if s.status == LpStatus::Infeasible => {
                // confirmed by the second solver; a point it finds overrules the verdict
                return match self.1.maximize(rows, c, tol) {
                    Ok(t) if t.status != LpStatus::Infeasible => Ok(t),
                    _ => Ok(s),
                };
            }
            Ok(s) => return Ok(s),
            Err(e) => into_attempts(e)?,
        };
        match self.1.maximize(rows, c, tol) {
            Ok(s) => Ok(s),
            Err(e) => {
                let mut attempts = tried;
                attempts.extend(into_attempts(e)?);
                Err(GeometryError::LpSolversFailed { attempts })
            }
        }
    }
}

/// The attempts a breakdown stands for (one per solver that broke down), or the error
/// itself when it is not a breakdown (it is then returned unchanged).
fn into_attempts(e: GeometryError) -> Result<Vec<SolverAttempt>> {
    match e {
        GeometryError::Solver { backend, reason } => Ok(vec![SolverAttempt {
            solver: backend,
            reason,
        }]),
        GeometryError::LpSolversFailed { attempts } => Ok(attempts),
        other => Err(other),
    }
}

/// `"simplex (reason); microlp (reason)"`, for [`GeometryError::LpSolversFailed`].
pub(crate) fn list_attempts(attempts: &[SolverAttempt]) -> String {
    attempts
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}
