//! Exact 2-D paths: convex polygons with `O(m log m)` half-plane intersection, `O(k log k)`
//! hulls and `O(n + m)` Minkowski sums.
//!
//! Every 2-D operation of the crate ([`crate::ops`]) dispatches here; the general
//! LP-based paths are kept and the tests require both to agree on random polygons.
//!
//! Entry points: [`ConvexPolygon`], [`intersect_halfplanes`], [`polygon_of`],
//! [`hpolytope_of`], [`SectorPolygon`] (`O(log k)` membership).

mod polygon;
mod sector;

pub use polygon::{intersect_halfplanes, ConvexPolygon, PlanarCut};
pub use sector::SectorPolygon;

use crate::{GeometryError, HPolytope, Result, Tolerance};

/// The polygon of a 2-D H-polytope, with the polytope row supporting each edge.
///
/// # Errors
/// [`GeometryError::EmptySet`], [`GeometryError::Flat`], [`GeometryError::Unbounded`],
/// or a dimension mismatch if `p` is not 2-D.
pub fn polygon_of(p: &HPolytope, tol: &Tolerance) -> Result<(ConvexPolygon, Vec<usize>)> {
    crate::error::check_dim("planar path needs dimension 2", 2, p.dim())?;
    let mut rows = Vec::with_capacity(2 * p.n_rows());
    for i in 0..p.n_rows() {
        rows.extend_from_slice(p.row(i));
    }
    match intersect_halfplanes(&rows, p.b(), tol)? {
        PlanarCut::Polygon { polygon, edges } => Ok((polygon, edges)),
        PlanarCut::Empty => Err(GeometryError::EmptySet {
            what: "2-D polytope",
        }),
        PlanarCut::Flat => Err(GeometryError::Flat {
            what: "2-D polytope",
            radius: 0.0,
        }),
    }
}

/// The exact minimal H-polytope of a polygon.
pub fn hpolytope_of(poly: &ConvexPolygon) -> HPolytope {
    let (rows, b) = poly.halfplanes();
    HPolytope::from_normalized(2, rows, b)
}
