//! The LP layer: `maximize cᵀx subject to A x ≤ b`, `x ∈ ℝⁿ` free.
//!
//! Backends implement one small trait, [`LpSolver`] (in the style of good_lp's
//! `Solver`), and are called through [`maximize_with`]; [`maximize`] picks one by its
//! serialisable selector [`LpBackend`]:
//!
//! * [`LpBackend::Simplex`] (default) runs [`CertifiedSimplex`], the chain
//!   [`Fallback`]`(`[`DenseSimplex`]`, `[`Microlp`]`)`. [`DenseSimplex`] is a dense
//!   revised simplex method run on the dual `min bᵀy s.t. Aᵀy = c, y ≥ 0` (module
//!   `lp::simplex`). Its basis has only `n` rows, so every iteration costs `O(m·n)`; for
//!   the 2–10 variable LPs that dominate set computations it is one to two orders of
//!   magnitude faster than an interior-point method (see the `lp` bench). The primal
//!   solution is read off the basis and *verified* from the rows: the last pricing pass
//!   shows it satisfies every row to the tolerance, the basic rows are tight, the dual
//!   point is non-negative and reproduces `c`, and the two objectives agree. An LP that
//!   fails any of these is a breakdown, and the chain solves it again with microlp.
//! * [`LpBackend::Clarabel`] runs [`Clarabel`]: good_lp's clarabel interior-point
//!   backend, the library path. good_lp reports clarabel's `DualInfeasible` (an
//!   unbounded primal) as success, so the raw clarabel status is mapped here, in module
//!   `good_lp_backend`, in one audited `match`.
//! * [`LpBackend::Microlp`] runs [`Microlp`]: good_lp's pure-Rust simplex, kept as a
//!   second independent reference.
//!
//! Equality-constrained LPs over a box, `max dᵀx s.t. Ax = b, lo ≤ x ≤ hi` (the
//! factor LPs of constrained zonotopes), have their own solver, [`maximize_bounded`], a
//! bounded-variable primal simplex (module `lp::bounded`).
//!
//! The tests solve random LPs with all three and require the same status and value.
//!
//! Outcomes of a well-posed LP (optimal, infeasible, unbounded) are [`LpStatus`] values;
//! only solver breakdown is a [`crate::GeometryError`] (`Solver` for one backend,
//! `LpSolversFailed` naming every solver of a chain that broke down).

pub mod bounded;
mod good_lp_backend;
pub(crate) mod simplex;
pub(crate) mod solver;

pub use bounded::{maximize_bounded, BoundedSolution, BoundedStatus};
pub use good_lp_backend::{Clarabel, Microlp};
pub use simplex::DenseSimplex;
pub use solver::{CertifiedSimplex, Fallback, LpSolver, SolverAttempt, CERTIFIED_SIMPLEX};

use crate::error::{check_dim, check_finite_vec};
use crate::{Result, Tolerance};
use serde::{Deserialize, Serialize};

/// Which solver runs an LP: the serialisable selector of [`maximize`] (each variant
/// names a [`LpSolver`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum LpBackend {
    /// The crate's dense dual simplex (default; fastest for few variables).
    #[default]
    Simplex,
    /// good_lp with the clarabel interior-point solver.
    Clarabel,
    /// good_lp with the pure-Rust microlp simplex.
    Microlp,
}

impl LpBackend {
    /// Every backend, for cross-checking.
    pub const ALL: [LpBackend; 3] = [LpBackend::Simplex, LpBackend::Clarabel, LpBackend::Microlp];

    /// Name used in error messages (its solver's [`LpSolver::name`]).
    pub fn name(self) -> &'static str {
        match self {
            LpBackend::Simplex => CERTIFIED_SIMPLEX.name(),
            LpBackend::Clarabel => Clarabel.name(),
            LpBackend::Microlp => Microlp.name(),
        }
    }
}

/// How an LP ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LpStatus {
    /// An optimal point was found.
    Optimal,
    /// No point satisfies the constraints.
    Infeasible,
    /// The objective is unbounded above on a non-empty feasible set.
    Unbounded,
}

/// The result of [`maximize`].
#[derive(Debug, Clone, PartialEq)]
pub struct LpSolution {
    /// How the LP ended.
    pub status: LpStatus,
    /// An optimal point (status `Optimal`), a feasible point along which the objective
    /// grows (status `Unbounded`, when the backend provides one) or empty.
    pub x: Vec<f64>,
    /// `cᵀx` at the optimum; `+∞` if unbounded, `−∞` if infeasible.
    pub value: f64,
}

impl LpSolution {
    pub(crate) fn infeasible() -> Self {
        LpSolution {
            status: LpStatus::Infeasible,
            x: Vec::new(),
            value: f64::NEG_INFINITY,
        }
    }
    pub(crate) fn unbounded(direction: Vec<f64>) -> Self {
        LpSolution {
            status: LpStatus::Unbounded,
            x: direction,
            value: f64::INFINITY,
        }
    }
}

/// A set of linear constraints `aᵢ·x ≤ bᵢ`, read row by row.
///
/// Implemented by [`HPolytope`](crate::HPolytope) and by [`DenseRows`], so LPs run on a
/// polytope without copying it.
pub trait RowSource: Sync {
    /// Number of variables `n`.
    fn dim(&self) -> usize;
    /// Number of rows `m`.
    fn n_rows(&self) -> usize;
    /// Row `i` of `A` (length `n`).
    fn row(&self, i: usize) -> &[f64];
    /// `bᵢ`.
    fn rhs(&self, i: usize) -> f64;
}

/// Constraints stored row-major, for LPs built on the fly (lifted sets, Chebyshev LPs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DenseRows {
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl DenseRows {
    /// An empty constraint list in `n` variables.
    pub fn new(n: usize) -> Self {
        DenseRows {
            n,
            a: Vec::new(),
            b: Vec::new(),
        }
    }
    /// Appends the row `a·x ≤ b`.
    ///
    /// # Panics
    /// Never on user input: callers inside the crate pass rows of length `n`; a wrong
    /// length is a programming error caught by a debug assertion and truncated/padded.
    pub fn push(&mut self, a: &[f64], b: f64) {
        debug_assert_eq!(a.len(), self.n);
        self.a
            .extend((0..self.n).map(|j| a.get(j).copied().unwrap_or(0.0)));
        self.b.push(b);
    }
}

impl RowSource for DenseRows {
    fn dim(&self) -> usize {
        self.n
    }
    fn n_rows(&self) -> usize {
        self.b.len()
    }
    fn row(&self, i: usize) -> &[f64] {
        &self.a[i * self.n..(i + 1) * self.n]
    }
    fn rhs(&self, i: usize) -> f64 {
        self.b[i]
    }
}

/// A row source with one row's right-hand side raised by `delta` (redundancy tests).
pub(crate) struct Relaxed<'a, S: RowSource> {
    pub inner: &'a S,
    pub row: usize,
    pub delta: f64,
}

impl<S: RowSource> RowSource for Relaxed<'_, S> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn n_rows(&self) -> usize {
        self.inner.n_rows()
    }
    fn row(&self, i: usize) -> &[f64] {
        self.inner.row(i)
    }
    fn rhs(&self, i: usize) -> f64 {
        self.inner.rhs(i) + if i == self.row { self.delta } else { 0.0 }
    }
}

/// Solves `maximize cᵀx s.t. aᵢ·x ≤ bᵢ (all rows)` with the chosen backend:
/// [`CertifiedSimplex`] for [`LpBackend::Simplex`], [`Clarabel`] or [`Microlp`].
///
/// ```
/// use stmpc_geometry::lp::{maximize, DenseRows, LpBackend, LpStatus};
/// use stmpc_geometry::Tolerance;
/// // max x + y  s.t.  x ≤ 1, y ≤ 2, −x − y ≤ 0
/// let mut rows = DenseRows::new(2);
/// rows.push(&[1.0, 0.0], 1.0);
/// rows.push(&[0.0, 1.0], 2.0);
/// rows.push(&[-1.0, -1.0], 0.0);
/// for backend in LpBackend::ALL {
///     let s = maximize(&rows, &[1.0, 1.0], backend, &Tolerance::DEFAULT).unwrap();
///     assert_eq!(s.status, LpStatus::Optimal);
///     assert!((s.value - 3.0).abs() < 1e-6);
/// }
/// ```
///
/// # Errors
/// A wrong-length or non-finite objective, or a breakdown of the backend.
pub fn maximize<S: RowSource + ?Sized>(
    rows: &S,
    c: &[f64],
    backend: LpBackend,
    tol: &Tolerance,
) -> Result<LpSolution> {
    match backend {
        LpBackend::Simplex => maximize_with(&CERTIFIED_SIMPLEX, rows, c, tol),
        LpBackend::Clarabel => maximize_with(&Clarabel, rows, c, tol),
        LpBackend::Microlp => maximize_with(&Microlp, rows, c, tol),
    }
}

/// Solves `maximize cᵀx s.t. aᵢ·x ≤ bᵢ (all rows)` with any [`LpSolver`], after checking
/// that `c` is finite and has one entry per variable.
///
/// ```
/// use stmpc_geometry::lp::{maximize_with, DenseRows, DenseSimplex, Fallback, Microlp};
/// use stmpc_geometry::Tolerance;
/// // max −x  s.t.  −x ≤ 1 (x ≥ −1)
/// let mut rows = DenseRows::new(1);
/// rows.push(&[-1.0], 1.0);
/// let chain = Fallback(DenseSimplex, Microlp);
/// let s = maximize_with(&chain, &rows, &[-1.0], &Tolerance::DEFAULT).unwrap();
/// assert!((s.value - 1.0).abs() < 1e-12);
/// ```
///
/// # Errors
/// A wrong-length or non-finite objective, or a breakdown of the solver.
pub fn maximize_with<L: LpSolver, S: RowSource + ?Sized>(
    solver: &L,
    rows: &S,
    c: &[f64],
    tol: &Tolerance,
) -> Result<LpSolution> {
    check_dim(
        "LP objective length vs number of variables",
        rows.dim(),
        c.len(),
    )?;
    check_finite_vec("LP objective", c)?;
    solver.maximize(rows, c, tol)
}
