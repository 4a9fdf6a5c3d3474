//! The crate's one error type.
//!
//! Errors are for *setup* problems (bad input, a set that is required to be non-empty but
//! is empty, a solver that broke down). Outcomes of a correct computation, such as an LP
//! being infeasible, are statuses ([`crate::lp::LpStatus`]) and never errors.

use thiserror::Error;

/// Everything that can go wrong in `stmpc-geometry`.
///
/// Each variant names the offending object precisely: which argument, which row, which
/// column, so that a caller several layers up can tell the user what to fix.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    /// An entry of a matrix or vector is NaN or infinite.
    #[error("{what}: entry ({row}, {col}) is not finite ({value})")]
    NonFinite {
        /// The argument that holds the entry (e.g. `"A"`, `"b"`, `"direction"`).
        what: &'static str,
        /// Row of the entry (0 for vectors).
        row: usize,
        /// Column of the entry (the index for vectors).
        col: usize,
        /// The value found.
        value: f64,
    },
    /// Two objects that must share a dimension do not.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// What was being matched (e.g. `"b rows vs A rows"`).
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// A set has ambient dimension zero, or a matrix has no columns.
    #[error("{what}: dimension must be at least 1")]
    ZeroDimension {
        /// The argument concerned.
        what: &'static str,
    },
    /// A half-space row `aᵢ·x ≤ bᵢ` has `aᵢ = 0` and `bᵢ < 0`: the set is empty by
    /// construction. (A zero row with `bᵢ ≥ 0` is dropped silently: it is `0 ≤ bᵢ`.)
    #[error(
        "row {row} of A is zero while b[{row}] = {b} < 0: the constraint 0 ≤ {b} is infeasible"
    )]
    InfeasibleZeroRow {
        /// Row index.
        row: usize,
        /// The offending right-hand side.
        b: f64,
    },
    /// An operation needs a non-empty set and received an empty one.
    #[error("{what} is empty")]
    EmptySet {
        /// The set concerned.
        what: &'static str,
    },
    /// An operation needs a bounded set (a polytope) and received an unbounded polyhedron.
    #[error("{what} is unbounded (in direction {direction:?})")]
    Unbounded {
        /// The set concerned.
        what: &'static str,
        /// A direction in which the set is unbounded, when known.
        direction: Vec<f64>,
    },
    /// The set is lower-dimensional (flat) where a full-dimensional one is required.
    #[error("{what} is flat: it has no interior (Chebyshev radius {radius:e})")]
    Flat {
        /// The set concerned.
        what: &'static str,
        /// Its Chebyshev radius.
        radius: f64,
    },
    /// A double description's incidence missed a facet (features of the polytope below
    /// the tolerance): the row would have been dropped although the other rows do not
    /// imply it.
    #[error("the double description lost track of row {row}: the other rows allow {excess:e} beyond it (features below the tolerance); recompute the set by LPs")]
    IncidenceLost {
        /// The row that is a facet.
        row: usize,
        /// How far the other rows allow past it.
        excess: f64,
    },
    /// An interval or box has a lower bound above its upper bound.
    #[error("{what}[{index}]: lower bound {lo} above upper bound {hi}")]
    InvertedBounds {
        /// The set concerned.
        what: &'static str,
        /// Coordinate index.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A scalar argument is out of its admissible range.
    #[error("{what} = {value} is invalid: {reason}")]
    InvalidArgument {
        /// The argument concerned.
        what: &'static str,
        /// Its value.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A coordinate index is out of range or repeated.
    #[error("coordinate index {index} invalid for dimension {dim} ({reason})")]
    InvalidCoordinate {
        /// The index.
        index: usize,
        /// The ambient dimension.
        dim: usize,
        /// Why.
        reason: &'static str,
    },
    /// A linear map that must be invertible is singular (or numerically so).
    #[error("{what} is singular (pivot {pivot:e} at column {column})")]
    Singular {
        /// The map concerned.
        what: &'static str,
        /// The column at which elimination failed.
        column: usize,
        /// The pivot magnitude found.
        pivot: f64,
    },
    /// An LP solver broke down (numerical trouble, iteration limit). Infeasible and
    /// unbounded LPs are *not* errors; see [`crate::lp::LpStatus`].
    #[error("LP solver {backend} failed: {reason}")]
    Solver {
        /// Backend name.
        backend: &'static str,
        /// What the solver reported.
        reason: String,
    },
    /// Every solver of an LP chain ([`crate::lp::Fallback`]) broke down on the same LP.
    #[error("every LP solver failed: {}", crate::lp::solver::list_attempts(.attempts))]
    LpSolversFailed {
        /// The solvers tried, in order, with what each reported.
        attempts: Vec<crate::lp::SolverAttempt>,
    },
    /// A long computation reached its [`crate::Deadline`] (its instant, or a stop
    /// request) and stopped, leaving its input as it was.
    #[error("{what}: stopped at the deadline or on request")]
    Interrupted {
        /// The computation that stopped.
        what: &'static str,
    },
    /// A computation was refused because its output would exceed a size cap.
    #[error("{what}: size {size} exceeds the cap {cap}")]
    TooLarge {
        /// The computation concerned.
        what: &'static str,
        /// Size that would be produced.
        size: usize,
        /// The cap.
        cap: usize,
    },
}

/// Shorthand for results in this crate.
pub type Result<T, E = GeometryError> = std::result::Result<T, E>;

/// Checks that every entry of `values` is finite.
pub(crate) fn check_finite(
    what: &'static str,
    rows: usize,
    values: impl Fn(usize, usize) -> f64,
    cols: usize,
) -> Result<()> {
    for i in 0..rows {
        for j in 0..cols {
            let v = values(i, j);
            if !v.is_finite() {
                return Err(GeometryError::NonFinite {
                    what,
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// Checks that a vector is finite, reporting the offending index as the column.
pub(crate) fn check_finite_vec(what: &'static str, v: &[f64]) -> Result<()> {
    check_finite(what, 1, |_, j| v[j], v.len())
}

/// Checks `found == expected`.
pub(crate) fn check_dim(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(GeometryError::DimensionMismatch {
            what,
            expected,
            found,
        })
    }
}
