//! Translation `P + t` and scaling `sP` (exact).

use crate::error::{check_dim, check_finite_vec};
use crate::{GeometryError, HPolytope, Result};

/// `P + t = {x : A x ≤ b + A t}`.
pub fn translated(p: &HPolytope, t: &[f64]) -> Result<HPolytope> {
    check_dim("translation length vs polytope dimension", p.dim(), t.len())?;
    check_finite_vec("translation", t)?;
    let b = p
        .halfspaces()
        .map(|(a, bi)| bi + crate::sets::hpolytope::dot(a, t))
        .collect();
    Ok(p.with_rhs(b))
}

/// `sP = {s x : x ∈ P}` for `s ≠ 0` (`s < 0` reflects through the origin).
///
/// # Errors
/// [`GeometryError::InvalidArgument`] for `s = 0` (a point, flat) or non-finite `s`.
pub fn scaled(p: &HPolytope, s: f64) -> Result<HPolytope> {
    if !(s.is_finite() && s != 0.0) {
        return Err(GeometryError::InvalidArgument {
            what: "scale factor",
            value: s,
            reason: "must be finite and non-zero",
        });
    }
    let sign = s.signum();
    let rows: Vec<f64> = (0..p.n_rows())
        .flat_map(|i| p.row(i).iter().map(|v| v * sign).collect::<Vec<_>>())
        .collect();
    let b = p.b().iter().map(|v| v * s.abs()).collect();
    Ok(HPolytope::from_normalized(p.dim(), rows, b))
}
