//! The one-step reach set `Reach(S) = A S ⊕ B U ⊕ D = {A x + B u + d : x ∈ S, u ∈ U,
//! d ∈ D}`, the forward counterpart of the family's `Pre`.
//!
//! Exact: the hull of the sums `A v + B w + e` over the vertices `v` of `S`, `w` of `U`
//! and `e` of `D` ([`stmpc_geometry::ops::hull::convex_hull`], of any affine dimension:
//! flat when `[A B]` with `D` does not span `ℝⁿ`). The number of sums is bounded up front
//! ([`REACH_MAX_SUMS`]).

use crate::{EngineError, LtiSystem, Result};
use stmpc_geometry::{HPolytope, Tolerance};

/// The cap on `|V(S)| · |V(U)| · |V(D)|`, the sums [`reach`] forms (10⁶).
pub const REACH_MAX_SUMS: usize = 1_000_000;

/// `A S ⊕ B U ⊕ D` (module docs).
///
/// ```
/// use stmpc_engine::{disturbance::Disturbance, reach::reach, LtiSystem};
/// use stmpc_geometry::{AxisBox, HPolytope, Tolerance};
/// let unit = |r: f64| HPolytope::from_box(&[-r], &[r]).unwrap();
/// let sys = LtiSystem::new(faer::mat![[2.0]], faer::mat![[1.0]], unit(10.0), unit(1.0),
///     Disturbance::Box(AxisBox::symmetric(&[0.5]).unwrap())).unwrap();
/// let r = reach(&sys, &unit(1.0), &Tolerance::DEFAULT).unwrap();
/// // [−2, 2] ⊕ [−1, 1] ⊕ [−0.5, 0.5]
/// assert!(r.contains(&[3.5]) && !r.contains(&[3.6]));
/// ```
///
/// # Errors
/// `S` in another dimension than the system's, an empty or unbounded `S` (its vertices
/// are needed), [`EngineError::InvalidCount`] naming the sums when there would be more
/// than [`REACH_MAX_SUMS`].
pub fn reach(sys: &LtiSystem, s: &HPolytope, tol: &Tolerance) -> Result<HPolytope> {
    let n = sys.n();
    crate::error::check_dimension("reach: the set S", n, s.dim())?;
    let vs = stmpc_geometry::ops::vertices::vertices(s, tol)?;
    let vu = stmpc_geometry::ops::vertices::vertices(sys.u_set(), tol)?;
    let vd = sys.disturbance().vertices()?;
    let sums = vs.len().saturating_mul(vu.len()).saturating_mul(vd.len());
    if sums > REACH_MAX_SUMS {
        return Err(EngineError::InvalidCount {
            what: "reach: vertex sums |V(S)|·|V(U)|·|V(D)|",
            value: sums,
            reason: "above the cap of 10⁶",
        });
    }
    let (a, b) = (sys.a(), sys.b());
    let image = |v: &[f64], w: &[f64], e: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| {
                let ax: f64 = (0..n).map(|j| a[(i, j)] * v[j]).sum();
                let bu: f64 = (0..sys.m()).map(|j| b[(i, j)] * w[j]).sum();
                ax + bu + e[i]
            })
            .collect()
    };
    let mut points = Vec::with_capacity(sums);
    for v in &vs {
        for w in &vu {
            points.extend(vd.iter().map(|e| image(v, w, e)));
        }
    }
    Ok(stmpc_geometry::ops::hull::convex_hull(&points, tol)?)
}
