//! Affine preimage `{x : Mx + t ∈ P}` (always exact) and image `MP + t` (exact for
//! invertible `M`).

use crate::error::{check_dim, check_finite, check_finite_vec};
use crate::sets::hpolytope::dot;
use crate::{GeometryError, HPolytope, Result, Tolerance};
use faer::Mat;

/// `{x ∈ ℝⁿ : M x + t ∈ P}` for `M` of size `k × n` and `P ⊂ ℝᵏ`: rows `aᵢM`,
/// right-hand sides `bᵢ − aᵢ·t`. Exact.
///
/// ```
/// use faer::mat;
/// use stmpc_geometry::HPolytope;
/// let p = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let m = mat![[2.0, 0.0], [0.0, 1.0]];
/// let q = p.affine_preimage(&m, None).unwrap();
/// assert!(q.contains(&[0.5, 1.0]) && !q.contains(&[0.6, 0.0]));
/// ```
pub fn affine_preimage(p: &HPolytope, m: &Mat<f64>, t: Option<&[f64]>) -> Result<HPolytope> {
    check_dim(
        "preimage map rows vs polytope dimension",
        p.dim(),
        m.nrows(),
    )?;
    check_finite("preimage map", m.nrows(), |i, j| m[(i, j)], m.ncols())?;
    let n = m.ncols();
    if n == 0 {
        return Err(GeometryError::ZeroDimension {
            what: "preimage map columns",
        });
    }
    let mut rows = Vec::with_capacity(p.n_rows() * n);
    let mut b = Vec::with_capacity(p.n_rows());
    for (a, bi) in p.halfspaces() {
        rows.extend((0..n).map(|j| (0..m.nrows()).map(|i| a[i] * m[(i, j)]).sum::<f64>()));
        b.push(match t {
            Some(t) => {
                check_dim("preimage translation length", p.dim(), t.len())?;
                check_finite_vec("preimage translation", t)?;
                bi - dot(a, t)
            }
            None => bi,
        });
    }
    Ok(HPolytope::from_rows_unchecked(n, &rows, &b))
}

/// `{M x + t : x ∈ P}` for an invertible `n × n` matrix `M`: the preimage under
/// `y ↦ M⁻¹(y − t)`. Exact.
///
/// # Errors
/// [`GeometryError::Singular`] if `M` is (numerically) singular; project instead
/// ([`crate::ops::projection`]) for coordinate maps.
pub fn affine_image(
    p: &HPolytope,
    m: &Mat<f64>,
    t: Option<&[f64]>,
    tol: &Tolerance,
) -> Result<HPolytope> {
    let n = p.dim();
    check_dim("image map must be square: rows", n, m.nrows())?;
    check_dim("image map must be square: columns", n, m.ncols())?;
    check_finite("image map", n, |i, j| m[(i, j)], n)?;
    let inv = inverse(m, tol)?;
    let mut minv_t = None;
    if let Some(t) = t {
        check_dim("image translation length", n, t.len())?;
        check_finite_vec("image translation", t)?;
        minv_t = Some(
            (0..n)
                .map(|i| -(0..n).map(|j| inv[(i, j)] * t[j]).sum::<f64>())
                .collect::<Vec<_>>(),
        );
    }
    affine_preimage(p, &inv, minv_t.as_deref())
}

/// `M⁻¹` with a relative pivot test.
pub(crate) fn inverse(m: &Mat<f64>, tol: &Tolerance) -> Result<Mat<f64>> {
    let n = m.nrows();
    let norm = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .fold(0.0f64, |a, (i, j)| a.max(m[(i, j)].abs()));
    let flat: Vec<f64> = (0..n)
        .flat_map(|i| (0..n).map(move |j| m[(i, j)]))
        .collect();
    let inv = crate::lp::simplex::invert(&flat, n, tol.pivot * norm.max(1e-300)).ok_or(
        GeometryError::Singular {
            what: "linear map",
            column: 0,
            pivot: 0.0,
        },
    )?;
    Ok(Mat::from_fn(n, n, |i, j| inv[i * n + j]))
}
