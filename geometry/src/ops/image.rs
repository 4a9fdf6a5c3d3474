//! The image `M P + t = {M x + t : x ∈ P}` under any `k × n` matrix `M`: non-square,
//! singular or invertible.
//!
//! An invertible square `M` keeps the exact H-path of [`crate::ops::affine_map`] (the
//! preimage under `M⁻¹`, no vertex enumeration). Any other `M` maps the vertices of `P`
//! and takes their hull in `ℝᵏ` ([`crate::ops::hull::convex_hull`]), which is exact and
//! of any affine dimension: the image under a singular or wide map is flat when its rank
//! is below `k`, and is then described as [`crate::ops::hull`] says.

use crate::error::{check_dim, check_finite, check_finite_vec};
use crate::{GeometryError, HPolytope, Result, Tolerance};
use faer::Mat;

/// `{M x + t : x ∈ P}` for `M` of size `k × n`, `n = dim P`, `t` of length `k`.
///
/// ```
/// use faer::mat;
/// use stmpc_geometry::ops::image::linear_image;
/// use stmpc_geometry::{HPolytope, Tolerance};
/// let cube = HPolytope::from_box(&[-1.0; 3], &[1.0; 3]).unwrap();
/// // the shadow of the cube on the plane x + y + z = 0: a regular hexagon
/// let m = mat![[1.0, -1.0, 0.0], [0.5, 0.5, -1.0]];
/// let hexagon = linear_image(&cube, &m, None, &Tolerance::DEFAULT).unwrap();
/// assert_eq!(hexagon.n_rows(), 6);
/// ```
///
/// # Errors
/// `M`'s column count differs from `dim P`, `t`'s length from `M`'s row count, a
/// non-finite entry, `M` without rows; an empty or unbounded `P` unless `M` is square
/// and invertible (the vertices of `P` are needed).
pub fn linear_image(
    p: &HPolytope,
    m: &Mat<f64>,
    t: Option<&[f64]>,
    tol: &Tolerance,
) -> Result<HPolytope> {
    let (k, n) = (m.nrows(), m.ncols());
    check_dim("image map columns vs polytope dimension", p.dim(), n)?;
    if k == 0 {
        return Err(GeometryError::ZeroDimension {
            what: "image map rows",
        });
    }
    check_finite("image map", k, |i, j| m[(i, j)], n)?;
    if let Some(t) = t {
        check_dim("image translation length", k, t.len())?;
        check_finite_vec("image translation", t)?;
    }
    if k == n {
        match crate::ops::affine_map::affine_image(p, m, t, tol) {
            Err(GeometryError::Singular { .. }) => {}
            other => return other,
        }
    }
    let vertices = crate::ops::vertices::vertices(p, tol)?;
    let mapped: Vec<Vec<f64>> = vertices
        .iter()
        .map(|v| {
            (0..k)
                .map(|i| {
                    let y: f64 = (0..n).map(|j| m[(i, j)] * v[j]).sum();
                    y + t.map_or(0.0, |t| t[i])
                })
                .collect()
        })
        .collect();
    crate::ops::hull::convex_hull(&mapped, tol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Support;
    use faer::mat;

    const TOL: Tolerance = Tolerance::DEFAULT;

    #[test]
    fn a_projection_matrix_gives_the_shadow() {
        let p = HPolytope::from_vertices(&[
            vec![0.0, 0.0, 0.0],
            vec![2.0, 0.0, 0.0],
            vec![0.0, 3.0, 0.0],
            vec![0.0, 0.0, 5.0],
        ])
        .unwrap();
        let shadow = linear_image(&p, &mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], None, &TOL).unwrap();
        let exact = p.projection(&[0, 1]).unwrap();
        for d in [
            [1.0, 0.0],
            [0.0, 1.0],
            [-1.0, -1.0],
            [1.0, 1.0],
            [0.3, -0.7],
        ] {
            let (a, b) = (
                shadow.support_value(&d).unwrap(),
                exact.support_value(&d).unwrap(),
            );
            assert!((a - b).abs() < 1e-9, "{d:?}: {a} vs {b}");
        }
    }

    #[test]
    fn a_singular_square_map_gives_a_flat_image() {
        let sq = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
        let seg =
            linear_image(&sq, &mat![[1.0, 1.0], [1.0, 1.0]], Some(&[1.0, 0.0]), &TOL).unwrap();
        assert!(seg.contains(&[3.0, 2.0]) && seg.contains(&[-1.0, -2.0]));
        assert!(!seg.contains(&[1.0, 0.5]) && !seg.contains(&[3.1, 2.1]));
    }

    #[test]
    fn a_tall_map_embeds_the_set() {
        let seg = HPolytope::from_box(&[0.0], &[1.0]).unwrap();
        let line = linear_image(&seg, &mat![[1.0], [2.0], [0.0]], None, &TOL).unwrap();
        assert!(line.contains(&[0.5, 1.0, 0.0]) && !line.contains(&[0.5, 1.1, 0.0]));
    }

    #[test]
    fn shapes_are_checked() {
        let sq = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
        assert!(linear_image(&sq, &mat![[1.0, 0.0, 0.0]], None, &TOL).is_err());
        assert!(linear_image(&sq, &mat![[1.0, 0.0]], Some(&[0.0, 0.0]), &TOL).is_err());
        assert!(linear_image(&sq, &mat![[f64::NAN, 0.0]], None, &TOL).is_err());
    }
}
