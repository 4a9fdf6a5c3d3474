//! The inner Pontryagin difference `Z ⊖ D = {x : x + D ⊆ Z}` for a zonotope (or box)
//! `D = {c_D + G_D θ : ‖θ‖∞ ≤ 1}` (Vinod, Weiss, Di Cairano 2024, Table 1, with the
//! least-norm solution; Yang, Zhang, Jeannin, Ozay 2022 for the construction).
//!
//! With `Γ` solving `[G; A] Γ = [G_D; 0]` (here `Γ = [G; A]⁺ [G_D; 0]`) and
//! `Δ = diag(1 − ‖Γ_{j,:}‖₁)` (all `≥ 0`), the set
//! `Z' = {c − c_D + GΔη : AΔη = b, ‖η‖∞ ≤ 1}` satisfies `Z' ⊕ D ⊆ Z`: for `x ∈ Z'` and
//! `d = c_D + G_Dθ`, `x + d = c + G(Δη + Γθ)` with `A(Δη + Γθ) = b` and
//! `|Δⱼⱼηⱼ + Γ_{j,:}θ| ≤ Δⱼⱼ + ‖Γ_{j,:}‖₁ = 1`. So `Z' ⊆ Z ⊖ D` (inner). When some row of `Γ`
//! has `‖Γ_{j,:}‖₁ > 1`, or `[G_D; 0]` is not in the range of `[G; A]` (residual above the
//! tolerance), the construction certifies nothing and the result is `None`.

use super::ConstrainedZonotope;
use crate::error::check_dim;
use crate::{AxisBox, Numerics, Result, Zonotope};
use faer::Mat;

impl ConstrainedZonotope {
    /// An inner approximation of `Z ⊖ D` (module docs), `None` when the construction
    /// certifies no point.
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, Numerics, Support};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[2.0, 2.0]).unwrap());
    /// let d = AxisBox::symmetric(&[0.5, 0.5]).unwrap().to_zonotope();
    /// let inner = z.pontryagin_difference_inner(&d, &Numerics::default()).unwrap().unwrap();
    /// assert!((inner.support_value(&[1.0, 0.0]).unwrap() - 1.5).abs() < 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] naming `D`; SVD breakdown.
    pub fn pontryagin_difference_inner(
        &self,
        d: &Zonotope,
        num: &Numerics,
    ) -> Result<Option<ConstrainedZonotope>> {
        check_dim(
            "Pontryagin difference: dimension of D",
            self.dim(),
            d.center().len(),
        )?;
        let (n, nc, ng) = (self.dim(), self.n_constraints(), self.n_generators());
        let gd = d.generators();
        if gd.is_empty() {
            return self
                .translated(&d.center().iter().map(|v| -v).collect::<Vec<_>>())
                .map(Some);
        }
        let rhs = Mat::from_fn(n + nc, gd.len(), |i, k| if i < n { gd[k][i] } else { 0.0 });
        let sol = self.stacked(&num.tol)?;
        let gamma = &sol.pinv * &rhs;
        let residual = &self.stacked_matrix() * &gamma - &rhs;
        let res = (0..n + nc)
            .flat_map(|i| (0..gd.len()).map(move |k| (i, k)))
            .map(|(i, k)| residual[(i, k)].abs())
            .fold(0.0f64, f64::max);
        if res > num.tol.distance(self.scale()) {
            return Ok(None);
        }
        let shrink: Vec<f64> = (0..ng)
            .map(|j| 1.0 - (0..gd.len()).map(|k| gamma[(j, k)].abs()).sum::<f64>())
            .collect();
        if shrink.iter().any(|v| *v < 0.0) {
            return Ok(None);
        }
        let c = self.c.iter().zip(d.center()).map(|(a, b)| a - b).collect();
        let g = Mat::from_fn(n, ng, |i, j| self.g[(i, j)] * shrink[j]);
        let a = Mat::from_fn(nc, ng, |i, j| self.a[(i, j)] * shrink[j]);
        Ok(Some(ConstrainedZonotope::from_parts(
            c,
            g,
            a,
            self.b.clone(),
        )))
    }

    /// [`ConstrainedZonotope::pontryagin_difference_inner`] for a box `D`.
    ///
    /// # Errors
    /// As [`ConstrainedZonotope::pontryagin_difference_inner`].
    pub fn pontryagin_difference_box_inner(
        &self,
        d: &AxisBox,
        num: &Numerics,
    ) -> Result<Option<ConstrainedZonotope>> {
        self.pontryagin_difference_inner(&d.to_zonotope(), num)
    }
}
