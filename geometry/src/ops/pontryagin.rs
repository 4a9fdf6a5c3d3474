//! Pontryagin difference `P ⊖ Q = {x : x + q ∈ P ∀q ∈ Q}` for any supported `Q`.
//!
//! For `P = {x : aᵢ·x ≤ bᵢ}`,
//!
//! ```text
//! P ⊖ Q = {x : aᵢ·x ≤ bᵢ − h_Q(aᵢ)  ∀i}
//! ```
//!
//! which is exact; the computed right-hand sides are lowered by the working tolerance so
//! that the result is a sound **inner** approximation even when `h_Q` comes from an LP.
//! The result keeps `P`'s rows (some may become redundant) and may be empty: check with
//! [`HPolytope::chebyshev_ball`] or minimise.

use crate::error::check_dim;
use crate::{HPolytope, Result, Support, Tolerance};
use rayon::prelude::*;

/// `P ⊖ Q`.
///
/// ```
/// use stmpc_geometry::{AxisBox, HPolytope};
/// let p = HPolytope::from_box(&[-2.0, -2.0], &[2.0, 2.0]).unwrap();
/// let q = AxisBox::symmetric(&[0.5, 1.0]).unwrap();
/// let r = p.pontryagin_difference(&q).unwrap();
/// assert!(r.contains(&[1.49, 0.99]) && !r.contains(&[1.6, 0.0]) && !r.contains(&[0.0, 1.1]));
/// ```
pub fn pontryagin_difference<S: Support + ?Sized>(
    p: &HPolytope,
    q: &S,
    tol: &Tolerance,
) -> Result<HPolytope> {
    Ok(p.with_rhs(pontryagin_rhs(p, q, tol)?))
}

/// The right-hand sides of `P ⊖ Q` on `P`'s own rows, `bᵢ − h_Q(aᵢ) − ε` (for callers that
/// intersect the rows themselves, e.g. [`crate::planar::pontryagin_polygon`], and need no
/// copy of `A`).
///
/// # Errors
/// A dimension mismatch, or an error of `h_Q` (an empty or unbounded `Q`).
pub fn pontryagin_rhs<S: Support + ?Sized>(
    p: &HPolytope,
    q: &S,
    tol: &Tolerance,
) -> Result<Vec<f64>> {
    check_dim("Pontryagin difference operand dimensions", p.dim(), q.dim())?;
    let eps = tol.distance(p.scale());
    let shrink = |(a, b): (&[f64], f64)| q.support_value(a).map(|h| b - h - eps);
    if !q.is_closed_form() && p.n_rows() > 16 {
        let rows: Vec<(&[f64], f64)> = p.halfspaces().collect();
        rows.into_par_iter().map(shrink).collect()
    } else {
        p.halfspaces().map(shrink).collect()
    }
}
