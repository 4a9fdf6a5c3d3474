//! Chebyshev ball, emptiness and interior point.
//!
//! The Chebyshev ball of `P = {x : aᵢ·x ≤ bᵢ}` (unit rows) is the largest ball inside it:
//!
//! ```text
//! maximize r  s.t.  aᵢ·x + r ≤ bᵢ  ∀i          (an LP in (x, r))
//! ```
//!
//! The LP is always feasible (`r` may be negative). Its optimum classifies `P`:
//! `r < −tol` empty, `|r| ≤ tol` flat (non-empty, no interior), `r > tol` full-dimensional
//! with the centre as a certified interior point. Exact (up to the LP's tolerance).

use crate::lp::{maximize, DenseRows, LpBackend, LpStatus};
use crate::{GeometryError, HPolytope, Result, Tolerance};

/// The Chebyshev ball of a polyhedron.
#[derive(Debug, Clone, PartialEq)]
pub struct ChebyshevBall {
    /// Centre `x_c`.
    pub center: Vec<f64>,
    /// Radius `r` (negative when the polyhedron is empty: the least violation).
    pub radius: f64,
}

/// Largest radius reported for polyhedra whose inscribed balls are unbounded.
const RADIUS_CAP: f64 = 1e6;

/// Computes the Chebyshev ball (capped at 10⁶·scale for unbounded inradius).
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let p = HPolytope::from_box(&[0.0, 0.0], &[4.0, 2.0]).unwrap();
/// let c = p.chebyshev_ball().unwrap();
/// assert!((c.radius - 1.0).abs() < 1e-9);
/// assert!((c.center[1] - 1.0).abs() < 1e-9);
/// ```
pub fn chebyshev_ball(p: &HPolytope, tol: &Tolerance) -> Result<ChebyshevBall> {
    let n = p.dim();
    let mut rows = DenseRows::new(n + 1);
    let mut buf = vec![1.0; n + 1];
    for (a, b) in p.halfspaces() {
        buf[..n].copy_from_slice(a);
        buf[n] = 1.0;
        rows.push(&buf, b);
    }
    buf.iter_mut().for_each(|v| *v = 0.0);
    buf[n] = 1.0;
    rows.push(&buf, RADIUS_CAP * p.scale());
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    let s = maximize(&rows, &c, LpBackend::Simplex, tol)?;
    match s.status {
        LpStatus::Optimal => Ok(ChebyshevBall {
            radius: s.x[n],
            center: s.x[..n].to_vec(),
        }),
        other => Err(GeometryError::Solver {
            backend: "simplex",
            reason: format!("Chebyshev LP ended {other:?}"),
        }),
    }
}

impl ChebyshevBall {
    /// `P = ∅`: the radius is below `−tol`.
    pub fn is_empty(&self, scale: f64, tol: &Tolerance) -> bool {
        self.radius < -tol.distance(scale)
    }
    /// `P` has no interior (empty or flat).
    pub fn is_degenerate(&self, scale: f64, tol: &Tolerance) -> bool {
        self.radius <= tol.distance(scale)
    }
}

/// A certified interior point of a full-dimensional `P`.
///
/// # Errors
/// [`GeometryError::EmptySet`] or [`GeometryError::Flat`].
pub fn interior_point(p: &HPolytope, tol: &Tolerance) -> Result<ChebyshevBall> {
    let c = chebyshev_ball(p, tol)?;
    if c.is_empty(p.scale(), tol) {
        return Err(GeometryError::EmptySet { what: "polytope" });
    }
    if c.is_degenerate(p.scale(), tol) {
        return Err(GeometryError::Flat {
            what: "polytope",
            radius: c.radius,
        });
    }
    Ok(c)
}
