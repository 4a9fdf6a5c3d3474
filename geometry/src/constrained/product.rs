//! The Cartesian product `Z × W = {(c_Z, c_W) + diag(G_Z, G_W)ξ : diag(A_Z, A_W)ξ = (b_Z, b_W)}`
//! (exact).

use super::blocks::block_diag;
use super::ConstrainedZonotope;

impl ConstrainedZonotope {
    /// `Z × W ⊂ ℝ^{n_Z + n_W}` (exact).
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0]).unwrap());
    /// assert_eq!(z.cartesian_product(&z).dim(), 2);
    /// ```
    pub fn cartesian_product(&self, other: &ConstrainedZonotope) -> ConstrainedZonotope {
        ConstrainedZonotope::from_parts(
            [self.c.as_slice(), other.c.as_slice()].concat(),
            block_diag(self.g.as_ref(), other.g.as_ref()),
            block_diag(self.a.as_ref(), other.a.as_ref()),
            [self.b.as_slice(), other.b.as_slice()].concat(),
        )
    }
}
