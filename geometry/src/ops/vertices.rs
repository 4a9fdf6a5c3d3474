//! Vertex enumeration of a bounded, full-dimensional H-polytope.
//!
//! * 2-D: the vertices of the exact half-plane intersection ([`crate::planar`]).
//! * n-D: the cutting-plane form of the double-description method. Start from a box
//!   strictly containing `P` (its `2ⁿ` corners are known), and cut it by each row of
//!   the minimal H-representation in turn. A cut keeps the vertices on its inner side,
//!   and for every *adjacent* pair `(u, v)` with `u` strictly outside and `v` strictly
//!   inside adds the crossing point of the edge `uv`. Adjacency is decided
//!   combinatorially from the tight-row sets `Z(·)`: `u` and `v` are adjacent iff
//!   `|Z(u) ∩ Z(v)| ≥ n − 1` and no third vertex `w` has `Z(w) ⊇ Z(u) ∩ Z(v)`. The
//!   method is exact (up to floating point) also for degenerate vertices (more than `n`
//!   tight rows), and it returns the vertex-facet incidence, used by
//!   [`crate::ops::volume`].

use crate::dd::Bits;
use crate::sets::hpolytope::dot;
use crate::{HPolytope, Result, Tolerance};

/// The vertices of a polytope, with the rows (of the polytope as given) tight at each.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexEnumeration {
    /// Vertex coordinates.
    pub vertices: Vec<Vec<f64>>,
    /// `incidence[k]`: the rows tight at vertex `k` (indices into the minimised polytope
    /// returned alongside).
    pub incidence: Vec<Vec<usize>>,
    /// The minimised polytope whose rows `incidence` refers to.
    pub facets: HPolytope,
}

/// The vertices of `P`.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
/// assert_eq!(cube.vertices().unwrap().len(), 8);
/// ```
///
/// # Errors
/// The errors of minimisation: empty, flat or unbounded `P`.
pub fn vertices(p: &HPolytope, tol: &Tolerance) -> Result<Vec<Vec<f64>>> {
    enumerate(p, tol).map(|e| e.vertices)
}

/// Vertices, incidence and minimal facets of `P`.
pub fn enumerate(p: &HPolytope, tol: &Tolerance) -> Result<VertexEnumeration> {
    let facets = crate::ops::minimize::minimized(p, tol)?;
    if p.dim() == 1 {
        let bb = crate::ops::bounding_box::bounding_box(&facets, tol)?;
        let vertices = vec![vec![bb.lo()[0]], vec![bb.hi()[0]]];
        let incidence = vertices.iter().map(|v| tight(&facets, v, tol)).collect();
        return Ok(VertexEnumeration {
            vertices,
            incidence,
            facets,
        });
    }
    if p.dim() == 2 {
        let (poly, _) = crate::planar::polygon_of(&facets, tol)?;
        let vertices: Vec<Vec<f64>> = poly.vertices().iter().map(|v| v.to_vec()).collect();
        let incidence = vertices.iter().map(|v| tight(&facets, v, tol)).collect();
        return Ok(VertexEnumeration {
            vertices,
            incidence,
            facets,
        });
    }
    enumerate_dd(facets, tol, COARSE)
}

/// The general (double-description) path of [`enumerate`], also in 1-D and 2-D; for
/// cross-checking the exact planar path.
pub fn enumerate_general(p: &HPolytope, tol: &Tolerance) -> Result<VertexEnumeration> {
    enumerate_dd(crate::ops::minimize::minimized(p, tol)?, tol, COARSE)
}

/// [`enumerate`] with vertices accurate to a hundredth of the tolerance, for checks that
/// compare margins at vertices with the tolerance itself (certificates).
///
/// The double-description steps decide "on the hyperplane" within `ε = 10 ·
/// tol.distance(scale)`, and a vertex within `ε` outside a later row is kept where it
/// is: on polytopes with features smaller than `ε` (slivers, near-degenerate vertices)
/// [`enumerate`]'s vertices can lie outside `P` by up to `ε`. Here the threshold is
/// `tol.distance(scale) / 10`, so every vertex lies within about that of `P`; such
/// polytopes then have more (closely spaced) vertices. Minimisation uses `tol` as
/// [`enumerate`] does. In 1-D and 2-D this is [`enumerate`] (exact paths).
///
/// ```
/// use stmpc_geometry::{ops::vertices::enumerate_fine, HPolytope, Tolerance};
/// // the corner (1, 1, 1) of the cube, cut off by a sliver 10⁻⁸ deep
/// let s = 3f64.sqrt();
/// let mut rows = vec![vec![1.0 / s; 3]];
/// let mut b = vec![s - 1e-8];
/// for j in 0..3 {
///     let mut e = vec![0.0; 3];
///     e[j] = 1.0;
///     rows.push(e.clone());
///     b.push(1.0);
///     e[j] = -1.0;
///     rows.push(e);
///     b.push(1.0);
/// }
/// let p = HPolytope::from_halfspaces(&rows, &b).unwrap();
/// let e = enumerate_fine(&p, &Tolerance::default()).unwrap();
/// assert_eq!(e.vertices.len(), 10);
/// let outside = e.vertices.iter().map(|v| p.max_violation(v)).fold(f64::MIN, f64::max);
/// assert!(outside <= 1e-12);
/// ```
///
/// # Errors
/// Those of [`enumerate`].
pub fn enumerate_fine(p: &HPolytope, tol: &Tolerance) -> Result<VertexEnumeration> {
    if p.dim() <= 2 {
        return enumerate(p, tol);
    }
    enumerate_dd(crate::ops::minimize::minimized(p, tol)?, tol, FINE)
}

/// The double-description threshold of [`enumerate`], in multiples of `tol.distance`.
const COARSE: f64 = 10.0;
/// The threshold of [`enumerate_fine`].
const FINE: f64 = 0.1;

fn enumerate_dd(facets: HPolytope, tol: &Tolerance, factor: f64) -> Result<VertexEnumeration> {
    let center = crate::ops::chebyshev::interior_point(&facets, tol)?.center;
    let bbox = crate::ops::bounding_box::bounding_box(&facets, tol)?;
    let (vertices, incidence) = dd_with(&facets, &center, bbox.lo(), bbox.hi(), tol, factor);
    Ok(VertexEnumeration {
        vertices,
        incidence,
        facets,
    })
}

fn tight(p: &HPolytope, v: &[f64], tol: &Tolerance) -> Vec<usize> {
    let eps = 1e3 * tol.distance(p.scale());
    p.halfspaces()
        .enumerate()
        .filter(|(_, (a, b))| (dot(a, v) - b).abs() <= eps)
        .map(|(i, _)| i)
        .collect()
}

/// The cutting-plane double-description method (see the module docs). `p` must be
/// minimal, bounded and contain `center` in its interior; `[lo, hi]` must contain `p`.
pub(crate) fn double_description(
    p: &HPolytope,
    center: &[f64],
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerance,
) -> (Vec<Vec<f64>>, Vec<Vec<usize>>) {
    dd_with(p, center, lo, hi, tol, COARSE)
}

/// [`double_description`] deciding "on the hyperplane" within `factor · tol.distance`.
fn dd_with(
    p: &HPolytope,
    center: &[f64],
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerance,
    factor: f64,
) -> (Vec<Vec<f64>>, Vec<Vec<usize>>) {
    let n = p.dim();
    let m = p.n_rows();
    let b: Vec<f64> = p.halfspaces().map(|(a, bi)| bi - dot(a, center)).collect();
    let scale = b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let eps = tol.distance(scale) * factor;
    let total = m + 2 * n;
    let mut verts: Vec<(Vec<f64>, Bits)> = Vec::with_capacity(1 << n);
    let margin: Vec<f64> = (0..n)
        .map(|j| 0.1 * (hi[j] - lo[j]) + 1e-3 * scale)
        .collect();
    for mask in 0..(1usize << n) {
        let mut z = Bits::new(total);
        let v: Vec<f64> = (0..n)
            .map(|j| {
                if mask >> j & 1 == 1 {
                    z.set(m + 2 * j);
                    hi[j] - center[j] + margin[j]
                } else {
                    z.set(m + 2 * j + 1);
                    lo[j] - center[j] - margin[j]
                }
            })
            .collect();
        verts.push((v, z));
    }
    for (i, &bi) in b.iter().enumerate() {
        let a = p.row(i);
        let s: Vec<f64> = verts.iter().map(|(v, _)| dot(a, v) - bi).collect();
        let plus: Vec<usize> = (0..verts.len()).filter(|&k| s[k] > eps).collect();
        if plus.is_empty() {
            for (k, (_, z)) in verts.iter_mut().enumerate() {
                if s[k].abs() <= eps {
                    z.set(i);
                }
            }
            continue;
        }
        let minus: Vec<usize> = (0..verts.len()).filter(|&k| s[k] < -eps).collect();
        let mut born = Vec::new();
        for &u in &plus {
            for &w in &minus {
                let common = verts[u].1.and(&verts[w].1);
                if common.count() + 1 < n as u32 {
                    continue;
                }
                let blocked = verts
                    .iter()
                    .enumerate()
                    .any(|(r, (_, zr))| r != u && r != w && zr.contains(&common));
                if blocked {
                    continue;
                }
                let t = s[u] / (s[u] - s[w]);
                let x: Vec<f64> = verts[u]
                    .0
                    .iter()
                    .zip(&verts[w].0)
                    .map(|(pu, pw)| pu + t * (pw - pu))
                    .collect();
                let mut z = common;
                z.set(i);
                born.push((x, z));
            }
        }
        let mut keep = Vec::with_capacity(verts.len() - plus.len() + born.len());
        for (k, (v, mut z)) in verts.into_iter().enumerate() {
            if s[k] > eps {
                continue;
            }
            if s[k] >= -eps {
                z.set(i);
            }
            keep.push((v, z));
        }
        keep.extend(born);
        verts = keep;
    }
    let vertices = verts
        .iter()
        .map(|(v, _)| v.iter().zip(center).map(|(x, c)| x + c).collect())
        .collect();
    let incidence = verts
        .iter()
        .map(|(_, z)| (0..m).filter(|&i| z.get(i)).collect())
        .collect();
    (vertices, incidence)
}
