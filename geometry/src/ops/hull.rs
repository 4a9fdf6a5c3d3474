//! Convex hulls of any affine dimension: `conv{v₁, …, v_k}` and the hull of a union of
//! polytopes, `conv(P₁ ∪ … ∪ P_r)`.
//!
//! [`crate::ops::facets::from_vertices`] needs points that span `ℝⁿ`; [`convex_hull`]
//! takes any finite point set. With `c` the centroid and `U` an orthonormal basis of the
//! points' affine hull (dimension `d`, found by Gram–Schmidt at the tolerance's distance),
//! the hull is `{y : G Uᵀ(y − c) ≤ h}` for the facets `G u ≤ h` of the local points
//! `uⱼ = Uᵀ(vⱼ − c)` (exact, [`from_vertices`] in `ℝᵈ`), together with, for every unit
//! normal `w` of the affine hull, the slab `minⱼ w·vⱼ ≤ w·y ≤ maxⱼ w·vⱼ` (width below the
//! tolerance: the points lie in it exactly, so the result is an outer description by at
//! most the tolerance). A lower-dimensional hull is thus a *flat* polytope: membership,
//! support, containment and intersections work on it, volume and vertex enumeration
//! refuse it ([`crate::GeometryError::Flat`]).

use crate::ops::facets::{from_vertices, orthonormal_basis};
use crate::sets::hpolytope::dot;
use crate::{GeometryError, HPolytope, Result, Tolerance};

/// The convex hull of `points` (rows of one length `n`), of any affine dimension.
///
/// ```
/// use stmpc_geometry::ops::hull::convex_hull;
/// use stmpc_geometry::Tolerance;
/// // a segment in the plane: flat, described by its supporting slab and its two ends
/// let seg = convex_hull(&[vec![0.0, 0.0], vec![1.0, 1.0]], &Tolerance::DEFAULT).unwrap();
/// assert!(seg.contains(&[0.5, 0.5]) && !seg.contains(&[0.5, 0.4]) && !seg.contains(&[1.1, 1.1]));
/// ```
///
/// # Errors
/// No points, points of different lengths or of length 0, non-finite coordinates.
pub fn convex_hull(points: &[Vec<f64>], tol: &Tolerance) -> Result<HPolytope> {
    let first = points.first().ok_or(GeometryError::EmptySet {
        what: "point list of a convex hull",
    })?;
    let n = first.len();
    if n == 0 {
        return Err(GeometryError::ZeroDimension {
            what: "hull points",
        });
    }
    for p in points {
        crate::error::check_dim("hull point length", n, p.len())?;
        crate::error::check_finite_vec("hull point", p)?;
    }
    let scale = points.iter().flatten().fold(1.0f64, |a, v| a.max(v.abs()));
    if scale > 1.0 {
        // in units of the largest coordinate, so that no squared norm overflows
        let unit: Vec<Vec<f64>> = points
            .iter()
            .map(|p| p.iter().map(|x| x / scale).collect())
            .collect();
        return convex_hull_unit(&unit, tol)?.scaled(scale);
    }
    convex_hull_unit(points, tol)
}

/// [`convex_hull`] of checked points with coordinates in `[−1, 1]`.
fn convex_hull_unit(points: &[Vec<f64>], tol: &Tolerance) -> Result<HPolytope> {
    let n = points.first().map_or(0, Vec::len);
    let eps = tol.distance(1.0);
    let k = points.len() as f64;
    let c: Vec<f64> = (0..n)
        .map(|j| points.iter().map(|p| p[j]).sum::<f64>() / k)
        .collect();
    let centred = |p: &Vec<f64>| p.iter().zip(&c).map(|(x, y)| x - y).collect::<Vec<f64>>();
    let basis = orthonormal_basis(points.iter().map(centred), eps);
    if basis.len() == n {
        return from_vertices(points, tol);
    }
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    if !basis.is_empty() {
        let local: Vec<Vec<f64>> = points
            .iter()
            .map(|p| {
                let d = centred(p);
                basis.iter().map(|u| dot(u, &d)).collect()
            })
            .collect();
        let facets = from_vertices(&local, tol)?;
        for (g, h) in facets.halfspaces() {
            let row: Vec<f64> = (0..n)
                .map(|j| basis.iter().zip(g).map(|(u, gi)| u[j] * gi).sum())
                .collect();
            b.push(h + dot(&row, &c));
            rows.push(row);
        }
    }
    for w in normals(&basis, n) {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                let v = dot(&w, p);
                (l.min(v), h.max(v))
            });
        rows.push(w.iter().map(|x| -x).collect());
        b.push(-lo);
        rows.push(w);
        b.push(hi);
    }
    HPolytope::from_halfspaces(&rows, &b)
}

/// An orthonormal basis of the orthogonal complement of the orthonormal `basis` in
/// `ℝⁿ`: pivoted Gram–Schmidt on the unit vectors, the one with the largest residual
/// first (its norm is at least `√((n − r)/n)` with `r` vectors taken, so every normal is
/// well conditioned).
fn normals(basis: &[Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    let mut taken: Vec<Vec<f64>> = basis.to_vec();
    let mut out = Vec::with_capacity(n.saturating_sub(basis.len()));
    while taken.len() < n {
        let residual = |i: usize| {
            let mut v: Vec<f64> = (0..n).map(|j| f64::from(u8::from(i == j))).collect();
            for _ in 0..2 {
                for q in &taken {
                    let d = dot(&v, q);
                    v.iter_mut().zip(q).for_each(|(x, y)| *x -= d * y);
                }
            }
            v
        };
        let best = (0..n)
            .map(residual)
            .max_by(|a, b| dot(a, a).total_cmp(&dot(b, b)));
        let Some(v) = best else { break };
        let norm = dot(&v, &v).sqrt();
        let w: Vec<f64> = v.iter().map(|x| x / norm).collect();
        taken.push(w.clone());
        out.push(w);
    }
    out
}

/// `conv(P₁ ∪ … ∪ P_r)`: the hull of the union of the sets' vertices, of any affine
/// dimension ([`convex_hull`]).
///
/// ```
/// use stmpc_geometry::ops::hull::convex_hull_of_union;
/// use stmpc_geometry::{HPolytope, Tolerance};
/// let a = HPolytope::from_box(&[0.0, 0.0], &[1.0, 1.0]).unwrap();
/// let b = HPolytope::from_box(&[2.0, 0.0], &[3.0, 1.0]).unwrap();
/// let h = convex_hull_of_union(&[a, b], &Tolerance::DEFAULT).unwrap();
/// assert!(h.contains(&[1.5, 0.5]) && (h.volume().unwrap() - 3.0).abs() < 1e-9);
/// ```
///
/// # Errors
/// No sets, sets of different dimensions, or a set that is empty or unbounded (its
/// vertices are needed), or flat where its vertex enumeration refuses it.
pub fn convex_hull_of_union(sets: &[HPolytope], tol: &Tolerance) -> Result<HPolytope> {
    let first = sets.first().ok_or(GeometryError::EmptySet {
        what: "set list of a convex hull",
    })?;
    let mut points = Vec::new();
    for s in sets {
        crate::error::check_dim("hull of a union: set dimension", first.dim(), s.dim())?;
        points.extend(crate::ops::vertices::vertices(s, tol)?);
    }
    convex_hull(&points, tol)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance::DEFAULT;

    #[test]
    fn a_full_dimensional_hull_is_the_facet_enumeration() {
        let pts = vec![
            vec![0.0, 0.0, 0.0],
            vec![1.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0],
        ];
        assert_eq!(convex_hull(&pts, &TOL).unwrap().n_rows(), 4);
    }

    #[test]
    fn a_triangle_in_space_is_flat_and_exact() {
        let pts = vec![
            vec![0.0, 0.0, 1.0],
            vec![1.0, 0.0, 1.0],
            vec![0.0, 1.0, 1.0],
        ];
        let t = convex_hull(&pts, &TOL).unwrap();
        // 3 edges and the two rows of the slab z = 1
        assert_eq!(t.n_rows(), 5);
        assert!(t.contains(&[0.2, 0.2, 1.0]) && !t.contains(&[0.2, 0.2, 1.01]));
        assert!(!t.contains(&[0.6, 0.6, 1.0]));
        for p in &pts {
            assert!(t.contains(p));
        }
    }

    #[test]
    fn one_point_is_a_degenerate_box() {
        let t = convex_hull(&[vec![1.0, -2.0], vec![1.0, -2.0]], &TOL).unwrap();
        assert_eq!(t.n_rows(), 4);
        assert!(t.contains(&[1.0, -2.0]) && !t.contains(&[1.0, -1.99]));
    }

    /// `h(d) = maxⱼ d·vⱼ` in many directions, and every point inside, for seeded random
    /// point sets of every affine dimension `d ≤ n` (points `c + U ξ` on a random
    /// `d`-flat of `ℝⁿ`).
    #[test]
    fn supports_are_the_points_maxima_in_every_affine_dimension() {
        use crate::Support;
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(33);
        for n in 1..=4 {
            for d in 0..=n {
                let c: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                let u: Vec<Vec<f64>> = (0..d)
                    .map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect())
                    .collect();
                let points: Vec<Vec<f64>> = (0..3 * n + 2)
                    .map(|_| {
                        let xi: Vec<f64> = (0..d).map(|_| rng.random_range(-1.0..1.0)).collect();
                        (0..n)
                            .map(|i| c[i] + (0..d).map(|k| u[k][i] * xi[k]).sum::<f64>())
                            .collect()
                    })
                    .collect();
                let h = convex_hull(&points, &TOL).unwrap();
                assert!(
                    points.iter().all(|p| h.contains_eps(p, 1e-9)),
                    "n {n} d {d}"
                );
                for _ in 0..20 {
                    let dir: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                    let want = points.iter().map(|p| dot(&dir, p)).fold(f64::MIN, f64::max);
                    let got = h.support_value(&dir).unwrap();
                    assert!((got - want).abs() < 1e-8, "n {n} d {d}: {got} vs {want}");
                }
            }
        }
    }

    #[test]
    fn huge_coordinates_do_not_overflow() {
        let seg = convex_hull(&[vec![-1e300, 0.0], vec![1e300, 0.0]], &TOL).unwrap();
        assert!(seg.contains(&[5e299, 0.0]) && !seg.contains(&[1.1e300, 0.0]));
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(convex_hull(&[], &TOL).is_err());
        assert!(convex_hull(&[vec![]], &TOL).is_err());
        assert!(convex_hull(&[vec![0.0, 1.0], vec![0.0]], &TOL).is_err());
        assert!(convex_hull(&[vec![f64::NAN, 1.0]], &TOL).is_err());
        assert!(convex_hull_of_union(&[], &TOL).is_err());
    }
}
