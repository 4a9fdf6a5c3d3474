//! The support function of an H-polytope, by one LP: `h_P(d) = max{d·x : Ax ≤ b}`.
//!
//! Exact up to the LP tolerance. 2-D polytopes could use their polygon, but a single
//! support query is cheaper as one LP than as a half-plane intersection.

use crate::lp::{maximize, LpBackend, LpStatus};
use crate::support::check_direction;
use crate::{GeometryError, HPolytope, Result, Support, Tolerance};

/// `(h_P(d), x*)` with the given LP backend.
///
/// # Errors
/// [`GeometryError::EmptySet`] if `P = ∅`, [`GeometryError::Unbounded`] if `h_P(d) = ∞`.
pub fn support_lp(
    p: &HPolytope,
    d: &[f64],
    backend: LpBackend,
    tol: &Tolerance,
) -> Result<(f64, Vec<f64>)> {
    check_direction(p.dim(), d)?;
    let s = maximize(p, d, backend, tol)?;
    match s.status {
        LpStatus::Optimal => Ok((s.value, s.x)),
        LpStatus::Infeasible => Err(GeometryError::EmptySet {
            what: "polytope in support query",
        }),
        LpStatus::Unbounded => Err(GeometryError::Unbounded {
            what: "polytope in support query",
            direction: d.to_vec(),
        }),
    }
}

impl Support for HPolytope {
    fn dim(&self) -> usize {
        self.dim()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        support_lp(self, d, LpBackend::Simplex, &Tolerance::DEFAULT)
    }
}
