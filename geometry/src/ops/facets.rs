//! Facet enumeration: the minimal H-representation of `conv{v₁, …, v_k}`.
//!
//! * 1-D and 2-D: exact (interval; Andrew's monotone-chain hull).
//! * n-D: polar duality. With `c` the centroid of the points (interior when the points
//!   span `ℝⁿ`), the polar `Q = {y : (vⱼ − c)·y ≤ 1 ∀j}` is a bounded polytope whose
//!   vertices `y_k` are exactly the facets `y_k·(x − c) ≤ 1` of the hull. `Q`'s vertices
//!   come from the double-description method ([`crate::ops::vertices`]), with `0` as
//!   its known interior point. Exact up to floating point.

use crate::error::{check_dim, check_finite_vec};
use crate::sets::hpolytope::dot;
use crate::{GeometryError, HPolytope, Result, Tolerance};

/// The minimal H-polytope of the convex hull of `points`.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let pts = vec![vec![0.0, 0.0, 0.0], vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0], vec![0.1, 0.1, 0.1]];
/// let simplex = HPolytope::from_vertices(&pts).unwrap();
/// assert_eq!(simplex.n_rows(), 4);
/// ```
///
/// # Errors
/// No points, mismatched or non-finite coordinates, or [`GeometryError::Flat`] when the
/// points do not span `ℝⁿ`.
pub fn from_vertices(points: &[Vec<f64>], tol: &Tolerance) -> Result<HPolytope> {
    let first = points.first().ok_or(GeometryError::EmptySet {
        what: "vertex list",
    })?;
    let n = first.len();
    if n == 0 {
        return Err(GeometryError::ZeroDimension { what: "vertices" });
    }
    for p in points {
        check_dim("vertex length", n, p.len())?;
        check_finite_vec("vertex", p)?;
    }
    let scale = points.iter().flatten().fold(1.0f64, |a, v| a.max(v.abs()));
    let eps = tol.distance(scale);
    if n == 1 {
        let lo = points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        let hi = points
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max);
        if hi - lo <= eps {
            return Err(GeometryError::Flat {
                what: "hull of vertices",
                radius: 0.0,
            });
        }
        return HPolytope::from_box(&[lo], &[hi]);
    }
    if n == 2 {
        let pts: Vec<[f64; 2]> = points.iter().map(|p| [p[0], p[1]]).collect();
        let poly = crate::planar::ConvexPolygon::hull(&pts, tol).ok_or(GeometryError::Flat {
            what: "hull of vertices",
            radius: 0.0,
        })?;
        return Ok(crate::planar::hpolytope_of(&poly));
    }
    let k = points.len() as f64;
    let c: Vec<f64> = (0..n)
        .map(|j| points.iter().map(|p| p[j]).sum::<f64>() / k)
        .collect();
    if affine_rank(points, eps) < n {
        return Err(GeometryError::Flat {
            what: "hull of vertices",
            radius: 0.0,
        });
    }
    let mut rows = Vec::with_capacity(points.len() * n);
    let mut b = Vec::with_capacity(points.len());
    for p in points {
        let d: Vec<f64> = p.iter().zip(&c).map(|(x, y)| x - y).collect();
        if dot(&d, &d).sqrt() > eps {
            rows.extend_from_slice(&d);
            b.push(1.0);
        }
    }
    let polar =
        crate::ops::minimize::minimized(&HPolytope::from_rows_unchecked(n, &rows, &b), tol)?;
    let bbox = crate::ops::bounding_box::bounding_box(&polar, tol)?;
    let zero = vec![0.0; n];
    let (ys, _) =
        crate::ops::vertices::double_description(&polar, &zero, bbox.lo(), bbox.hi(), tol)?;
    let mut frows = Vec::with_capacity(ys.len() * n);
    let mut fb = Vec::with_capacity(ys.len());
    for y in &ys {
        frows.extend_from_slice(y);
        fb.push(1.0 + dot(y, &c));
    }
    crate::ops::minimize::minimized(&HPolytope::from_rows_unchecked(n, &frows, &fb), tol)
}

/// Affine rank of a point set (Gram–Schmidt on differences from the first point).
pub(crate) fn affine_rank(points: &[Vec<f64>], eps: f64) -> usize {
    let Some(p0) = points.first() else { return 0 };
    orthonormal_basis(
        points
            .iter()
            .map(|p| p.iter().zip(p0).map(|(a, b)| a - b).collect()),
        eps,
    )
    .len()
}

/// Orthonormal basis of the span of `vs` (modified Gram–Schmidt, re-orthogonalised).
pub(crate) fn orthonormal_basis(vs: impl Iterator<Item = Vec<f64>>, eps: f64) -> Vec<Vec<f64>> {
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for mut v in vs {
        for _ in 0..2 {
            for q in &basis {
                let d = dot(&v, q);
                v.iter_mut().zip(q).for_each(|(x, y)| *x -= d * y);
            }
        }
        let norm = dot(&v, &v).sqrt();
        if norm > eps {
            basis.push(v.iter().map(|x| x / norm).collect());
        }
    }
    basis
}
