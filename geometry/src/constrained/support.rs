//! The support function `h_Z(d) = dᵀc + max{(Gᵀd)ᵀξ : Aξ = b, ‖ξ‖∞ ≤ 1}`: one LP in the
//! null-space variables of `Aξ = b` (module docs of [`crate::constrained`]), closed form without constraints
//! (`h_Z(d) = dᵀc + ‖Gᵀd‖₁`). Exact up to the LP tolerance.

use super::ConstrainedZonotope;
use crate::support::check_direction;
use crate::{GeometryError, Numerics, Result, Support};

impl ConstrainedZonotope {
    /// `(h_Z(d), x*)` with `x* ∈ Z` and `dᵀx* = h_Z(d)`, with the context's LP backend and
    /// tolerance.
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, HPolytope, Numerics};
    /// let b = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap());
    /// let half = HPolytope::from_halfspaces(&[vec![1.0, 1.0]], &[0.0]).unwrap();
    /// let z = b.intersection_hpolytope(&half).unwrap();
    /// let (h, x) = z.support_with(&[1.0, 0.0], &Numerics::default()).unwrap();
    /// assert!((h - 1.0).abs() < 1e-9 && x[1] <= -1.0 + 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`GeometryError::DimensionMismatch`] for a direction of the wrong length,
    /// [`GeometryError::NonFinite`] naming the direction, [`GeometryError::EmptySet`] when
    /// `Z = ∅`, and LP breakdown.
    pub fn support_with(&self, d: &[f64], num: &Numerics) -> Result<(f64, Vec<f64>)> {
        check_direction(self.dim(), d)?;
        crate::error::check_finite_vec("support direction", d)?;
        let w = self.pull_back(d);
        let base: f64 = d.iter().zip(&self.c).map(|(a, b)| a * b).sum();
        if self.n_constraints() == 0 {
            let xi: Vec<f64> = w
                .iter()
                .map(|v| if *v >= 0.0 { 1.0 } else { -1.0 })
                .collect();
            let h = base + w.iter().map(|v| v.abs()).sum::<f64>();
            return Ok((h, self.point_of(&xi)));
        }
        let factors = self.factors(&num.tol)?;
        let slice = factors.as_ref().as_ref().ok_or(EMPTY)?;
        let (v, xi) = slice.maximize(&w, num)?.ok_or(EMPTY)?;
        Ok((base + v, self.point_of(&xi)))
    }

    /// `Gᵀd`.
    pub(crate) fn pull_back(&self, d: &[f64]) -> Vec<f64> {
        (0..self.n_generators())
            .map(|j| (0..self.dim()).map(|i| self.g[(i, j)] * d[i]).sum())
            .collect()
    }

    /// `c + Gξ`.
    pub(crate) fn point_of(&self, xi: &[f64]) -> Vec<f64> {
        (0..self.dim())
            .map(|i| self.c[i] + (0..xi.len()).map(|j| self.g[(i, j)] * xi[j]).sum::<f64>())
            .collect()
    }
}

const EMPTY: GeometryError = GeometryError::EmptySet {
    what: "constrained zonotope in support query",
};

impl Support for ConstrainedZonotope {
    fn dim(&self) -> usize {
        self.c.len()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        self.support_with(d, &Numerics::default())
    }
    fn is_closed_form(&self) -> bool {
        self.n_constraints() == 0
    }
}
