//! Volume (Lebesgue measure in `ℝⁿ`).
//!
//! * 1-D: length; 2-D: the shoelace formula on the exact polygon.
//! * n-D: exact cone decomposition over the face lattice. For a `k`-face `F` with
//!   centroid `c_F`, `vol_k(F) = (1/k) Σ_G dist(c_F, aff G) · vol_{k−1}(G)` over the
//!   facets `G` of `F`, down to segments. The faces are read off the vertex-facet
//!   incidence of [`crate::ops::vertices::enumerate`]: the facets of `F` are the maximal
//!   subsets `{v ∈ F : row i tight at v}` of affine dimension `k − 1`. The cost grows
//!   with the number of flags of the face lattice, which is modest for the polytopes of
//!   ST-MPC (n ≤ 6, tens of facets).

use crate::ops::facets::orthonormal_basis;
use crate::sets::hpolytope::dot;
use crate::{HPolytope, Result, Tolerance};

/// `vol(P)`.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let b = HPolytope::from_box(&[0.0, 0.0, 0.0], &[1.0, 2.0, 3.0]).unwrap();
/// assert!((b.volume().unwrap() - 6.0).abs() < 1e-9);
/// ```
///
/// # Errors
/// Empty, flat (volume 0 is reported as [`crate::GeometryError::Flat`]) or unbounded `P`.
pub fn volume(p: &HPolytope, tol: &Tolerance) -> Result<f64> {
    match p.dim() {
        1 => {
            let bb = crate::ops::bounding_box::bounding_box(
                &crate::ops::minimize::minimized(p, tol)?,
                tol,
            )?;
            Ok(bb.hi()[0] - bb.lo()[0])
        }
        2 => Ok(crate::planar::polygon_of(p, tol)?.0.area()),
        _ => volume_general(p, tol),
    }
}

/// The cone-decomposition path of [`volume`], in any dimension ≥ 2; for cross-checking
/// the shoelace formula.
pub fn volume_general(p: &HPolytope, tol: &Tolerance) -> Result<f64> {
    let e = crate::ops::vertices::enumerate_general(p, tol)?;
    let eps = 1e3 * tol.distance(e.facets.scale());
    let all: Vec<usize> = (0..e.vertices.len()).collect();
    Ok(face_volume(&e.vertices, &e.incidence, &all, p.dim(), eps))
}

fn face_volume(pts: &[Vec<f64>], inc: &[Vec<usize>], face: &[usize], k: usize, eps: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k == 1 {
        let mut best = 0.0f64;
        for &a in face {
            for &b in face {
                let d: f64 = pts[a]
                    .iter()
                    .zip(&pts[b])
                    .map(|(x, y)| (x - y).powi(2))
                    .sum();
                best = best.max(d.sqrt());
            }
        }
        return best;
    }
    let n = pts[face[0]].len();
    let centroid: Vec<f64> = (0..n)
        .map(|j| face.iter().map(|&v| pts[v][j]).sum::<f64>() / face.len() as f64)
        .collect();
    let mut rows: Vec<usize> = face.iter().flat_map(|&v| inc[v].iter().copied()).collect();
    rows.sort_unstable();
    rows.dedup();
    let mut subfaces: Vec<(Vec<usize>, f64)> = Vec::new();
    for r in rows {
        let g: Vec<usize> = face
            .iter()
            .copied()
            .filter(|&v| inc[v].contains(&r))
            .collect();
        if g.len() == face.len() || g.len() < k || subfaces.iter().any(|(h, _)| *h == g) {
            continue;
        }
        if let Some(height) = height_over(pts, &g, &centroid, k - 1, eps) {
            subfaces.push((g, height));
        }
    }
    subfaces
        .iter()
        .map(|(g, h)| h * face_volume(pts, inc, g, k - 1, eps) / k as f64)
        .sum()
}

/// Distance from `x` to the affine hull of the points `g`, if that hull has dimension
/// exactly `dim`.
fn height_over(pts: &[Vec<f64>], g: &[usize], x: &[f64], dim: usize, eps: f64) -> Option<f64> {
    let base = &pts[g[0]];
    let basis = orthonormal_basis(
        g.iter()
            .map(|&v| pts[v].iter().zip(base).map(|(a, b)| a - b).collect()),
        eps,
    );
    if basis.len() != dim {
        return None;
    }
    let mut d: Vec<f64> = x.iter().zip(base).map(|(a, b)| a - b).collect();
    for q in &basis {
        let t = dot(&d, q);
        d.iter_mut().zip(q).for_each(|(x, y)| *x -= t * y);
    }
    Some(dot(&d, &d).sqrt())
}
