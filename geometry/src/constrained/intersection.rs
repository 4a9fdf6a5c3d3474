//! Intersections, exact (Scott et al. 2016, Prop. 1; Raghuraman and Koeln 2022 for
//! half-spaces):
//!
//! * generalised intersection `Z ∩_R Y = {z ∈ Z : Rz ∈ Y}`:
//!   `G = [G_Z 0]`, `A = [A_Z 0; 0 A_Y; R G_Z −G_Y]`, `b = (b_Z, b_Y, c_Y − R c_Z)`;
//!   `R = I` is `Z ∩ Y`;
//! * with an H-polytope `{x : Hx ≤ k}`, one row at a time: a row that the zonotope
//!   `{c + Gξ : ‖ξ‖∞ ≤ 1}` already satisfies (`hᵀc + ‖Gᵀh‖₁ ≤ k`) is skipped; any other
//!   adds the equality `hᵀGξ + σ ξ_s = k − hᵀc − σ` with a new slack factor `ξ_s` and
//!   `σ = max(0, k − hᵀc + ‖Gᵀh‖₁)/2`, so that `hᵀx = k − σ(1 + ξ_s) ∈ [k − 2σ, k]`,
//!   and `hᵀx ≥ k − 2σ` holds on the zonotope anyway (with `σ = 0` the row reads
//!   `hᵀx = k`, which is the intersection when `min hᵀx = k` and empty when above).
//!
//! A bounded H-polytope is the intersection of its bounding box with its rows
//! ([`ConstrainedZonotope::from_hpolytope`]): `n` box generators, one slack generator and
//! one constraint per row that cuts the box.

use super::blocks::{block_diag, hcat, mat_vec, vcat};
use super::ConstrainedZonotope;
use crate::error::{check_dim, check_finite};
use crate::{Context, HPolytope, Result};
use faer::{Mat, MatRef};

impl ConstrainedZonotope {
    /// `Z ∩ Y` (exact).
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] when the dimensions differ.
    pub fn intersection(&self, y: &ConstrainedZonotope) -> Result<ConstrainedZonotope> {
        check_dim(
            "intersection: dimension of the second operand",
            self.dim(),
            y.dim(),
        )?;
        Ok(self.intersect_mapped(Mat::identity(self.dim(), self.dim()).as_ref(), y))
    }

    /// `Z ∩_R Y = {z ∈ Z : Rz ∈ Y}` for a `k × n` matrix `R` and `Y ⊂ ℝᵏ` (exact).
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, Support};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[2.0, 2.0]).unwrap());
    /// let y = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0]).unwrap());
    /// // {x ∈ Z : x₁ + x₂ ∈ [−1, 1]}
    /// let w = z.generalized_intersection(faer::mat![[1.0, 1.0]].as_ref(), &y).unwrap();
    /// assert!((w.support_value(&[1.0, 1.0]).unwrap() - 1.0).abs() < 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] naming `R` (columns vs `n`, rows vs
    /// the dimension of `Y`), [`crate::GeometryError::NonFinite`] naming `R`.
    pub fn generalized_intersection(
        &self,
        r: MatRef<'_, f64>,
        y: &ConstrainedZonotope,
    ) -> Result<ConstrainedZonotope> {
        self.check_map(r, y.dim())?;
        Ok(self.intersect_mapped(r, y))
    }

    /// `R` is `k × n` and finite.
    fn check_map(&self, r: MatRef<'_, f64>, k: usize) -> Result<()> {
        check_dim(
            "generalized intersection: columns of R vs set dimension",
            self.dim(),
            r.ncols(),
        )?;
        check_dim(
            "generalized intersection: rows of R vs dimension of the other set",
            k,
            r.nrows(),
        )?;
        check_finite(
            "generalized intersection R",
            r.nrows(),
            |i, j| r[(i, j)],
            r.ncols(),
        )
    }

    fn intersect_mapped(&self, r: MatRef<'_, f64>, y: &ConstrainedZonotope) -> ConstrainedZonotope {
        let (ngz, ngy) = (self.n_generators(), y.n_generators());
        let g = hcat(self.g.as_ref(), Mat::zeros(self.dim(), ngy).as_ref());
        let coupling = hcat((r * self.g.as_ref()).as_ref(), (-&y.g).as_ref());
        let a = vcat(
            block_diag(self.a.as_ref(), y.a.as_ref()).as_ref(),
            coupling.as_ref(),
        );
        debug_assert_eq!(a.ncols(), ngz + ngy);
        let rc = mat_vec(r, &self.c);
        let b = [
            self.b.as_slice(),
            y.b.as_slice(),
            &y.c.iter().zip(&rc).map(|(a, b)| a - b).collect::<Vec<_>>(),
        ]
        .concat();
        ConstrainedZonotope::from_parts(self.c.clone(), g, a, b)
    }

    /// `Z ∩ P` for an H-polytope `P` (exact; module docs).
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] when the dimensions differ.
    pub fn intersection_hpolytope(&self, p: &HPolytope) -> Result<ConstrainedZonotope> {
        check_dim(
            "intersection: dimension of the polytope",
            self.dim(),
            p.dim(),
        )?;
        Ok(self.intersect_rows(p.halfspaces()))
    }

    /// `{z ∈ Z : Rz ∈ P}` for a `k × n` matrix `R` and an H-polytope `P ⊂ ℝᵏ` (exact).
    ///
    /// # Errors
    /// [`crate::GeometryError::DimensionMismatch`] naming `R`, [`crate::GeometryError::NonFinite`] naming `R`.
    pub fn generalized_intersection_hpolytope(
        &self,
        r: MatRef<'_, f64>,
        p: &HPolytope,
    ) -> Result<ConstrainedZonotope> {
        self.check_map(r, p.dim())?;
        let rows: Vec<(Vec<f64>, f64)> = p
            .halfspaces()
            .map(|(h, k)| {
                let hr = (0..self.dim())
                    .map(|j| (0..h.len()).map(|i| h[i] * r[(i, j)]).sum())
                    .collect();
                (hr, k)
            })
            .collect();
        Ok(self.intersect_rows(rows.iter().map(|(h, k)| (h.as_slice(), *k))))
    }

    /// Adds one slack factor and one equality per row `hᵀx ≤ k` that cuts the zonotope
    /// envelope.
    fn intersect_rows<'r>(
        &self,
        rows: impl Iterator<Item = (&'r [f64], f64)>,
    ) -> ConstrainedZonotope {
        let (n, ng) = (self.dim(), self.n_generators());
        let mut new_rows: Vec<(Vec<f64>, f64, f64)> = Vec::new();
        for (h, k) in rows {
            let hg = self.pull_back(h);
            let hc: f64 = h.iter().zip(&self.c).map(|(a, b)| a * b).sum();
            let spread: f64 = hg.iter().map(|v| v.abs()).sum();
            if hc + spread <= k {
                continue;
            }
            let sigma = 0.5 * (k - hc + spread).max(0.0);
            new_rows.push((hg, sigma, k - hc - sigma));
        }
        let s = new_rows.len();
        let g = hcat(self.g.as_ref(), Mat::zeros(n, s).as_ref());
        let nc = self.n_constraints();
        let a = Mat::from_fn(nc + s, ng + s, |i, j| match (i < nc, j < ng) {
            (true, true) => self.a[(i, j)],
            (true, false) => 0.0,
            (false, true) => new_rows[i - nc].0[j],
            (false, false) => {
                if j - ng == i - nc {
                    new_rows[i - nc].1
                } else {
                    0.0
                }
            }
        });
        let b = self
            .b
            .iter()
            .copied()
            .chain(new_rows.iter().map(|r| r.2))
            .collect();
        ConstrainedZonotope::from_parts(self.c.clone(), g, a, b)
    }

    /// A bounded H-polytope as a constrained zonotope (exact): its bounding box
    /// ([`crate::ops::bounding_box`], `2n` LPs unless `P` is a box) intersected with
    /// its rows.
    ///
    /// ```
    /// use stmpc_geometry::{ConstrainedZonotope, HPolytope, Support, Tolerance};
    /// let tri = HPolytope::from_halfspaces(
    ///     &[vec![-1.0, 0.0], vec![0.0, -1.0], vec![1.0, 1.0]], &[0.0, 0.0, 1.0]).unwrap();
    /// let z = ConstrainedZonotope::from_hpolytope(&tri, &Tolerance::DEFAULT).unwrap();
    /// assert_eq!(z.n_constraints(), 1);
    /// assert!((z.support_value(&[1.0, 1.0]).unwrap() - 1.0).abs() < 1e-9);
    /// ```
    ///
    /// # Errors
    /// [`crate::GeometryError::EmptySet`] or [`crate::GeometryError::Unbounded`] from the
    /// bounding box; [`crate::GeometryError::Interrupted`] at the context's deadline.
    pub fn from_hpolytope<'a>(p: &HPolytope, ctx: impl Into<Context<'a>>) -> Result<Self> {
        let bb = crate::ops::bounding_box::bounding_box(p, ctx)?;
        Ok(ConstrainedZonotope::from_box(&bb).intersect_rows(p.halfspaces()))
    }
}
