//! Emptiness, a point inside, and membership, each by one LP: `min ‖ξ‖∞` over the
//! solutions of the equalities (`Aξ = b` for emptiness, `[G; A]ξ = [x − c; b]` for
//! `x ∈ Z`). The set (or the fibre of `x`) is non-empty iff the minimum is `≤ 1`;
//! decisions allow `1 + eps` and an equality residual of `eps·σ` (the tolerance policy,
//! [`crate::tolerance`]). Exact up to these tolerances.

use super::lifted::BoxSlice;
use super::ConstrainedZonotope;
use crate::{GeometryError, Numerics, Result};

/// A point of a constrained zonotope and its factors, from [`ConstrainedZonotope::interior_point`].
#[derive(Debug, Clone, PartialEq)]
pub struct FactorCentre {
    /// `x = c + Gξ ∈ Z`.
    pub point: Vec<f64>,
    /// The factors `ξ` (`Aξ = b`), of least ∞-norm.
    pub factors: Vec<f64>,
    /// `‖ξ‖∞`: below 1 the point is interior to the factor box (margin `1 − ‖ξ‖∞` in
    /// every factor); 1 means the set is a single point or flat in `ξ`.
    pub norm: f64,
}

impl ConstrainedZonotope {
    /// The factors of least ∞-norm, `ξ* = argmin{‖ξ‖∞ : Aξ = b}`, and their point
    /// `c + Gξ*`: the Chebyshev-like centre of `Z` in factor space (the centre of the
    /// largest box `‖ξ − ξ*‖∞ ≤ 1 − ‖ξ*‖∞` of factors inside `[−1, 1]^{n_g}` around it).
    ///
    /// ```
    /// use stmpc_geometry::{ConstrainedZonotope, Numerics};
    /// let z = ConstrainedZonotope::from_rows(&[0.0], &[vec![1.0, 1.0]], &[vec![1.0, -1.0]], &[1.0]).unwrap();
    /// let p = z.interior_point(&Numerics::default()).unwrap();
    /// assert!((p.norm - 0.5).abs() < 1e-9 && p.point[0].abs() < 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`GeometryError::EmptySet`] when `Z = ∅`; LP or SVD breakdown.
    pub fn interior_point(&self, num: &Numerics) -> Result<FactorCentre> {
        let factors = self.factors(&num.tol)?;
        let slice = factors.as_ref().as_ref().ok_or(EMPTY)?;
        let (norm, xi) = slice.min_inf_norm(num)?;
        if norm > 1.0 + num.tol.eps {
            return Err(EMPTY);
        }
        let xi: Vec<f64> = xi.iter().map(|v| v.clamp(-1.0, 1.0)).collect();
        Ok(FactorCentre {
            point: self.point_of(&xi),
            factors: xi,
            norm: norm.min(1.0),
        })
    }

    /// `Z = ∅`, decided by [`ConstrainedZonotope::interior_point`]'s LP.
    ///
    /// # Errors
    /// LP or SVD breakdown.
    pub fn is_empty(&self, num: &Numerics) -> Result<bool> {
        match self.interior_point(num) {
            Ok(_) => Ok(false),
            Err(GeometryError::EmptySet { .. }) => Ok(true),
            Err(e) => Err(e),
        }
    }

    /// `x ∈ Z`: `min{‖ξ‖∞ : Gξ = x − c, Aξ = b} ≤ 1 + eps`, the equalities met to
    /// `eps·σ` ([`ConstrainedZonotope::scale`]). A point of the wrong length or with a
    /// non-finite entry is not a member.
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, Numerics};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 2.0]).unwrap());
    /// let num = Numerics::default();
    /// assert!(z.contains(&[0.5, -2.0], &num).unwrap());
    /// assert!(!z.contains(&[1.1, 0.0], &num).unwrap());
    /// ```
    ///
    /// # Errors
    /// LP or SVD breakdown.
    pub fn contains(&self, x: &[f64], num: &Numerics) -> Result<bool> {
        Ok(self.membership_norm(x, num)? <= 1.0 + num.tol.eps)
    }

    /// `min{‖ξ‖∞ : Gξ = x − c, Aξ = b}`, `+∞` when no factors reproduce `x` (it is off the
    /// affine hull, or the equalities are inconsistent), or `x` has the wrong length or a
    /// non-finite entry. `x ∈ Z` iff it is `≤ 1`; the value is a gauge of `x` relative to
    /// the factor box.
    ///
    /// # Errors
    /// LP or SVD breakdown.
    pub fn membership_norm(&self, x: &[f64], num: &Numerics) -> Result<f64> {
        if x.len() != self.dim() || x.iter().any(|v| !v.is_finite()) {
            return Ok(f64::INFINITY);
        }
        let sol = self.stacked(&num.tol)?;
        let rhs: Vec<f64> = x
            .iter()
            .zip(&self.c)
            .map(|(a, b)| a - b)
            .chain(self.b.iter().copied())
            .collect();
        let (xi0, res) = sol.particular(self.stacked_matrix().as_ref(), &rhs);
        let scale = self
            .scale()
            .max(x.iter().fold(1.0f64, |m, v| m.max(v.abs())));
        if res > num.tol.distance(scale) {
            return Ok(f64::INFINITY);
        }
        let slice = BoxSlice::new(xi0, sol.basis.clone(), &num.tol);
        Ok(slice.min_inf_norm(num)?.0)
    }
}

const EMPTY: GeometryError = GeometryError::EmptySet {
    what: "constrained zonotope",
};
