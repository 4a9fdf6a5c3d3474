//! Minkowski sums `Z ⊕ W = {c_Z + c_W + [G_Z G_W]ξ : diag(A_Z, A_W)ξ = (b_Z, b_W)}`, exact
//! (Scott et al. 2016, Prop. 1): generators concatenated, constraints block-diagonal.
//! Zonotopes and boxes enter as constrained zonotopes without constraints.

use super::blocks::{block_diag, hcat};
use super::ConstrainedZonotope;
use crate::error::check_dim;
use crate::{AxisBox, Result, Zonotope};

impl ConstrainedZonotope {
    /// `Z ⊕ W` (exact).
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, Support};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap());
    /// let s = z.minkowski_sum(&z).unwrap();
    /// assert_eq!(s.n_generators(), 4);
    /// assert!((s.support_value(&[1.0, 1.0]).unwrap() - 4.0).abs() < 1e-12);
    /// ```
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] when the dimensions differ.
    pub fn minkowski_sum(&self, other: &ConstrainedZonotope) -> Result<ConstrainedZonotope> {
        check_dim(
            "Minkowski sum: dimension of the second operand",
            self.dim(),
            other.dim(),
        )?;
        let c = self.c.iter().zip(&other.c).map(|(a, b)| a + b).collect();
        Ok(ConstrainedZonotope::from_parts(
            c,
            hcat(self.g.as_ref(), other.g.as_ref()),
            block_diag(self.a.as_ref(), other.a.as_ref()),
            [self.b.as_slice(), other.b.as_slice()].concat(),
        ))
    }

    /// `Z ⊕ W` for a zonotope `W` (exact; its generators are appended, no constraint
    /// added).
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] when the dimensions differ.
    pub fn minkowski_sum_zonotope(&self, w: &Zonotope) -> Result<ConstrainedZonotope> {
        self.minkowski_sum(&ConstrainedZonotope::from_zonotope(w))
    }

    /// `Z ⊕ B` for a box `B` (exact; one generator per side of positive width).
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] when the dimensions differ.
    pub fn minkowski_sum_box(&self, b: &AxisBox) -> Result<ConstrainedZonotope> {
        self.minkowski_sum(&ConstrainedZonotope::from_box(b))
    }
}
