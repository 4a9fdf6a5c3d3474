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
//!   [`crate::ops::volume`]. The cuts are [`DdPolytope::cut`]'s, which looks for the
//!   partners of an outside vertex only among the vertices sharing a row with it (on
//!   vehicle4_coupled's `T²`, 1,512 facets and 3,484 vertices in 4-D: 1.06 s, against
//!   17.8 s for a search over all vertex pairs).

use crate::dd::DdPolytope;
use crate::sets::hpolytope::dot;
use crate::{Context, Deadline, HPolytope, Result, Tolerance};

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
///
/// # Errors
/// Those of [`vertices`], and [`crate::GeometryError::Interrupted`] once the context's
/// deadline has passed (checked between the rounds of the minimisation's LPs and between
/// the double description's cuts).
pub fn enumerate<'a>(p: &HPolytope, ctx: impl Into<Context<'a>>) -> Result<VertexEnumeration> {
    let ctx = ctx.into();
    let facets = crate::ops::minimize::minimized(p, ctx)?;
    enumerate_minimal(facets, ctx)
}

/// [`enumerate`] of a polytope whose rows are minimal already.
pub(crate) fn enumerate_minimal(facets: HPolytope, ctx: Context<'_>) -> Result<VertexEnumeration> {
    let Context { tol, deadline } = ctx;
    if facets.dim() == 1 {
        let bb = crate::ops::bounding_box::bounding_box(&facets, tol)?;
        let vertices = vec![vec![bb.lo()[0]], vec![bb.hi()[0]]];
        let incidence = vertices.iter().map(|v| tight(&facets, v, tol)).collect();
        return Ok(VertexEnumeration {
            vertices,
            incidence,
            facets,
        });
    }
    if facets.dim() == 2 {
        let (poly, _) = crate::planar::polygon_of(&facets, tol)?;
        return Ok(planar_enumeration(&poly, facets, tol));
    }
    enumerate_dd(facets, tol, COARSE, deadline)
}

/// The general (double-description) path of [`enumerate`], also in 1-D and 2-D; for
/// cross-checking the exact planar path.
pub fn enumerate_general(p: &HPolytope, tol: &Tolerance) -> Result<VertexEnumeration> {
    enumerate_dd(
        crate::ops::minimize::minimized(p, tol)?,
        tol,
        COARSE,
        &Deadline::NONE,
    )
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
    enumerate_dd(
        crate::ops::minimize::minimized(p, tol)?,
        tol,
        FINE,
        &Deadline::NONE,
    )
}

/// [`enumerate_fine`] without removing redundant rows first: the cutting-plane double
/// description on the rows as given. A redundant row cuts no vertex off and a weakly
/// redundant one only marks the vertices on it, so the vertices are the same; the
/// incidence and `facets` of the result refer to the rows as given. For rows that are
/// minimal or nearly so (the sets of a stored family), this saves the LPs of the
/// removal, which were three quarters of certifying a 4-D family with 500 facets per
/// set.
///
/// ```
/// use stmpc_geometry::{HPolytope, Tolerance};
/// use stmpc_geometry::ops::vertices::{enumerate_fine, enumerate_fine_as_given};
/// // the unit square, with a redundant row and a duplicate
/// let p = HPolytope::from_halfspaces(
///     &[vec![1.0, 0.0], vec![-1.0, 0.0], vec![0.0, 1.0], vec![0.0, -1.0], vec![1.0, 1.0], vec![1.0, 0.0]],
///     &[1.0, 1.0, 1.0, 1.0, 5.0, 1.0],
/// ).unwrap();
/// let tol = Tolerance::default();
/// let mut a = enumerate_fine_as_given(&p, &tol).unwrap().vertices;
/// let mut b = enumerate_fine(&p, &tol).unwrap().vertices;
/// a.sort_by(|x, y| x.partial_cmp(y).unwrap());
/// b.sort_by(|x, y| x.partial_cmp(y).unwrap());
/// assert_eq!(a, b);
/// ```
///
/// # Errors
/// Those of [`enumerate`]: an empty, flat or unbounded polytope.
pub fn enumerate_fine_as_given(p: &HPolytope, tol: &Tolerance) -> Result<VertexEnumeration> {
    if p.dim() == 2 {
        // the half-plane intersection drops redundant rows itself
        let (poly, edges) = crate::planar::polygon_of(p, tol)?;
        let facets = HPolytope::from_halfspaces(
            &edges.iter().map(|&i| p.row(i).to_vec()).collect::<Vec<_>>(),
            &edges.iter().map(|&i| p.b()[i]).collect::<Vec<_>>(),
        )?;
        return Ok(planar_enumeration(&poly, facets, tol));
    }
    if p.dim() < 2 {
        return enumerate(p, tol);
    }
    enumerate_dd(p.clone(), tol, FINE, &Deadline::NONE)
}

/// The vertices of [`enumerate_fine_as_given`] alone, for callers that need no facets
/// or incidence (in 2-D the half-plane intersection's polygon, counter-clockwise, without
/// the `O(vertices × rows)` incidence pass).
///
/// ```
/// use stmpc_geometry::ops::vertices::{enumerate_fine_as_given, vertices_fine_as_given};
/// use stmpc_geometry::{HPolytope, Tolerance};
/// let p = HPolytope::from_box(&[-1.0, -2.0], &[1.0, 2.0]).unwrap();
/// let tol = Tolerance::default();
/// let mut a = vertices_fine_as_given(&p, &tol).unwrap();
/// let mut b = enumerate_fine_as_given(&p, &tol).unwrap().vertices;
/// a.sort_by(|x, y| x.partial_cmp(y).unwrap());
/// b.sort_by(|x, y| x.partial_cmp(y).unwrap());
/// assert_eq!(a, b);
/// ```
///
/// # Errors
/// As [`enumerate_fine_as_given`].
pub fn vertices_fine_as_given(p: &HPolytope, tol: &Tolerance) -> Result<Vec<Vec<f64>>> {
    if p.dim() == 2 {
        let (poly, _) = crate::planar::polygon_of(p, tol)?;
        return Ok(poly.vertices().iter().map(|v| v.to_vec()).collect());
    }
    Ok(enumerate_fine_as_given(p, tol)?.vertices)
}

/// The double-description threshold of [`enumerate`], in multiples of `tol.distance`.
const COARSE: f64 = 10.0;
/// The threshold of [`enumerate_fine`].
const FINE: f64 = 0.1;

fn enumerate_dd(
    facets: HPolytope,
    tol: &Tolerance,
    factor: f64,
    deadline: &Deadline,
) -> Result<VertexEnumeration> {
    let center = crate::ops::chebyshev::interior_point(&facets, tol)?.center;
    let bbox = crate::ops::bounding_box::bounding_box(&facets, tol)?;
    let (vertices, incidence) = dd_with(
        &facets,
        &center,
        bbox.lo(),
        bbox.hi(),
        tol,
        factor,
        deadline,
    )?;
    Ok(VertexEnumeration {
        vertices,
        incidence,
        facets,
    })
}

/// The enumeration of a polygon whose edges are the rows of `facets`.
fn planar_enumeration(
    poly: &crate::planar::ConvexPolygon,
    facets: HPolytope,
    tol: &Tolerance,
) -> VertexEnumeration {
    let vertices: Vec<Vec<f64>> = poly.vertices().iter().map(|v| v.to_vec()).collect();
    let incidence = vertices.iter().map(|v| tight(&facets, v, tol)).collect();
    VertexEnumeration {
        vertices,
        incidence,
        facets,
    }
}

fn tight(p: &HPolytope, v: &[f64], tol: &Tolerance) -> Vec<usize> {
    let eps = 1e3 * tol.distance(p.scale());
    p.halfspaces()
        .enumerate()
        .filter(|(_, (a, b))| (dot(a, v) - b).abs() <= eps)
        .map(|(i, _)| i)
        .collect()
}

/// Vertices, and the rows tight at each.
pub(crate) type VerticesAndIncidence = (Vec<Vec<f64>>, Vec<Vec<usize>>);

/// The cutting-plane double-description method (see the module docs). `p` must be
/// minimal, bounded and contain `center` in its interior; `[lo, hi]` must contain `p`.
pub(crate) fn double_description(
    p: &HPolytope,
    center: &[f64],
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerance,
) -> Result<VerticesAndIncidence> {
    dd_with(p, center, lo, hi, tol, COARSE, &Deadline::NONE)
}

/// [`double_description`] deciding "on the hyperplane" within `factor · tol.distance`:
/// the box `[lo, hi]` (grown by a tenth of its width) as a [`DdPolytope`], in coordinates
/// centred at `center`, cut by each row of `p` in turn ([`DdPolytope::cut`]).
fn dd_with(
    p: &HPolytope,
    center: &[f64],
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerance,
    factor: f64,
    deadline: &Deadline,
) -> Result<VerticesAndIncidence> {
    let n = p.dim();
    let b: Vec<f64> = p.halfspaces().map(|(a, bi)| bi - dot(a, center)).collect();
    let scale = b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let (blo, bhi): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|j| {
            let margin = 0.1 * (hi[j] - lo[j]) + 1e-3 * scale;
            (lo[j] - center[j] - margin, hi[j] - center[j] + margin)
        })
        .unzip();
    // `DdPolytope::eps` is `10 · tol.distance`
    let cut_tol = Tolerance {
        eps: tol.eps * factor / 10.0,
        ..*tol
    };
    let mut q = DdPolytope::from_box(&blo, &bhi, &cut_tol);
    // the row of `p` behind each row of `q` (`None`: the box's)
    let mut source: Vec<Option<usize>> = vec![None; 2 * n];
    let mut cuts = q.cuts();
    for (i, &bi) in b.iter().enumerate() {
        deadline.check("vertex enumeration (cuts)")?;
        let before = cuts.n_rows();
        // `p` is minimal, bounded and has `center` inside: no cut empties or flattens
        // it, short of a numerical breakdown, which is returned as the error
        cuts.cut(p.row(i), bi)?;
        if cuts.n_rows() > before {
            source.push(Some(i));
        }
    }
    drop(cuts);
    let vertices = (0..q.n_vertices())
        .map(|k| q.vertex(k).iter().zip(center).map(|(x, c)| x + c).collect())
        .collect();
    let incidence = (0..q.n_vertices())
        .map(|k| {
            let mut z: Vec<usize> = q
                .incidence(k)
                .into_iter()
                .filter_map(|r| source[r])
                .collect();
            z.sort_unstable();
            z
        })
        .collect();
    Ok((vertices, incidence))
}
