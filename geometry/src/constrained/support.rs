//! The support function `h_Z(d) = dᵀc + max{(Gᵀd)ᵀξ : Aξ = b, ‖ξ‖∞ ≤ 1}`: one LP in the
//! factors, solved by the bounded-variable simplex [`crate::lp::maximize_bounded`]
//! (the null-space LP of [`ConstrainedZonotope::support_null_space_with`] if that hits
//! its pivot cap), closed form without constraints (`h_Z(d) = dᵀc + ‖Gᵀd‖₁`). Exact up
//! to the LP tolerance.

use super::ConstrainedZonotope;
use crate::lp::{maximize_bounded, BoundedStatus};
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
        let (w, base) = self.support_setup(d)?;
        if self.n_constraints() == 0 {
            return Ok(self.support_unconstrained(&w, base));
        }
        let ones = vec![1.0; self.n_generators()];
        let minus: Vec<f64> = ones.iter().map(|v| -v).collect();
        let s = maximize_bounded(self.a.as_ref(), &self.b, &minus, &ones, &w, &num.tol)?;
        match s.status {
            BoundedStatus::Optimal => Ok((base + s.value, self.point_of(&s.x))),
            BoundedStatus::Infeasible => Err(EMPTY),
            BoundedStatus::IterationLimit => self.support_null_space_with(d, num),
        }
    }

    /// The support function by the null-space LP (module docs of [`crate::constrained`]):
    /// the same value as [`ConstrainedZonotope::support_with`], through the general
    /// simplex (or the context's LP backend) over `2·n_g` inequality rows; the reference
    /// path of the tests and benches.
    ///
    /// ```
    /// use stmpc_geometry::{ConstrainedZonotope, Numerics};
    /// let z = ConstrainedZonotope::from_rows(&[0.0], &[vec![1.0, 1.0]], &[vec![1.0, -1.0]], &[1.0]).unwrap();
    /// let (h, _) = z.support_null_space_with(&[1.0], &Numerics::default()).unwrap();
    /// assert!((h - 1.0).abs() < 1e-9);
    /// ```
    ///
    /// # Errors
    /// As [`ConstrainedZonotope::support_with`].
    pub fn support_null_space_with(&self, d: &[f64], num: &Numerics) -> Result<(f64, Vec<f64>)> {
        let (w, base) = self.support_setup(d)?;
        if self.n_constraints() == 0 {
            return Ok(self.support_unconstrained(&w, base));
        }
        let factors = self.factors(&num.tol)?;
        let slice = factors.as_ref().as_ref().ok_or(EMPTY)?;
        let (v, xi) = slice.maximize(&w, num)?.ok_or(EMPTY)?;
        Ok((base + v, self.point_of(&xi)))
    }

    /// Checks `d` and returns `(Gᵀd, dᵀc)`.
    fn support_setup(&self, d: &[f64]) -> Result<(Vec<f64>, f64)> {
        check_direction(self.dim(), d)?;
        crate::error::check_finite_vec("support direction", d)?;
        let base = d.iter().zip(&self.c).map(|(a, b)| a * b).sum();
        Ok((self.pull_back(d), base))
    }

    /// `h_Z(d) = dᵀc + ‖Gᵀd‖₁` and its maximiser, without constraints.
    fn support_unconstrained(&self, w: &[f64], base: f64) -> (f64, Vec<f64>) {
        let xi: Vec<f64> = w
            .iter()
            .map(|v| if *v >= 0.0 { 1.0 } else { -1.0 })
            .collect();
        let h = base + w.iter().map(|v| v.abs()).sum::<f64>();
        (h, self.point_of(&xi))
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
