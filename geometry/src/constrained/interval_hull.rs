//! The interval hull (tightest axis box) `loⱼ = −h_Z(−eⱼ)`, `hiⱼ = h_Z(eⱼ)`: `2n` support
//! LPs, run in parallel once `n_g` makes an LP cost more than the fork (closed form
//! without constraints). Exact up to the LP tolerance.

use super::ConstrainedZonotope;
use crate::{AxisBox, Numerics, Result};
use rayon::prelude::*;

/// Generators from which the `2n` LPs of [`ConstrainedZonotope::interval_hull`] run in
/// parallel (below, one LP takes microseconds and the fork costs more).
pub const PARALLEL_FROM_GENERATORS: usize = 16;

impl ConstrainedZonotope {
    /// The tightest axis box containing `Z`.
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, HPolytope, Numerics};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap())
    ///     .intersection_hpolytope(&HPolytope::from_halfspaces(&[vec![1.0, 1.0]], &[0.0]).unwrap())
    ///     .unwrap();
    /// let h = z.interval_hull(&Numerics::default()).unwrap();
    /// assert!((h.hi()[0] - 1.0).abs() < 1e-9 && (h.lo()[0] + 1.0).abs() < 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`crate::GeometryError::EmptySet`] when `Z = ∅`; LP or SVD breakdown.
    pub fn interval_hull(&self, num: &Numerics) -> Result<AxisBox> {
        let n = self.dim();
        let one = |k: usize| {
            let mut d = vec![0.0; n];
            d[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
            self.support_with(&d, num).map(|(v, _)| v)
        };
        let vals: Vec<Result<f64>> = if self.n_generators() >= PARALLEL_FROM_GENERATORS {
            (0..2 * n).into_par_iter().map(one).collect()
        } else {
            (0..2 * n).map(one).collect()
        };
        crate::ops::bounding_box::box_of_supports(n, vals)
    }
}
