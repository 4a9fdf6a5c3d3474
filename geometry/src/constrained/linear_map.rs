//! Linear and affine images `MZ + t = {Mc + t + (MG)ξ : Aξ = b, ‖ξ‖∞ ≤ 1}`, exact for
//! every `k × n` matrix `M` (square or not, singular or not): the constraints are
//! untouched.

use super::blocks::mat_vec;
use super::ConstrainedZonotope;
use crate::error::{check_dim, check_finite, check_finite_vec};
use crate::{GeometryError, Result};
use faer::MatRef;

impl ConstrainedZonotope {
    /// The image `MZ` for a `k × n` matrix `M` (exact).
    ///
    /// ```
    /// use stmpc_geometry::{AxisBox, ConstrainedZonotope, Support};
    /// let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 2.0]).unwrap());
    /// let m = faer::mat![[1.0, 1.0]];
    /// let y = z.linear_map(m.as_ref()).unwrap();
    /// assert_eq!(y.dim(), 1);
    /// assert!((y.support_value(&[1.0]).unwrap() - 3.0).abs() < 1e-12);
    /// ```
    ///
    /// # Errors
    /// [`GeometryError::DimensionMismatch`] when `M` has not `n` columns,
    /// [`GeometryError::ZeroDimension`] when it has no rows, [`GeometryError::NonFinite`]
    /// naming the map.
    pub fn linear_map(&self, m: MatRef<'_, f64>) -> Result<ConstrainedZonotope> {
        check_dim(
            "linear map: columns of M vs set dimension",
            self.dim(),
            m.ncols(),
        )?;
        if m.nrows() == 0 {
            return Err(GeometryError::ZeroDimension {
                what: "linear map M (no rows)",
            });
        }
        check_finite("linear map M", m.nrows(), |i, j| m[(i, j)], m.ncols())?;
        Ok(ConstrainedZonotope::from_parts(
            mat_vec(m, &self.c),
            m * self.g.as_ref(),
            self.a.clone(),
            self.b.clone(),
        ))
    }

    /// The image `MZ + t` (exact).
    ///
    /// # Errors
    /// As [`ConstrainedZonotope::linear_map`], and a translation of the wrong length or
    /// with non-finite entries (named `translation`).
    pub fn affine_map(&self, m: MatRef<'_, f64>, t: &[f64]) -> Result<ConstrainedZonotope> {
        let mut z = self.linear_map(m)?;
        check_dim(
            "affine map: translation length vs rows of M",
            m.nrows(),
            t.len(),
        )?;
        check_finite_vec("affine map translation", t)?;
        z.c.iter_mut().zip(t).for_each(|(a, b)| *a += b);
        Ok(z)
    }

    /// `Z + t` (exact).
    ///
    /// # Errors
    /// A translation of the wrong length or with non-finite entries.
    pub fn translated(&self, t: &[f64]) -> Result<ConstrainedZonotope> {
        check_dim("translation length vs set dimension", self.dim(), t.len())?;
        check_finite_vec("translation", t)?;
        let mut z = self.clone();
        z.c.iter_mut().zip(t).for_each(|(a, b)| *a += b);
        Ok(z)
    }
}
