//! Exact 2-D paths: convex polygons with `O(m log m)` half-plane intersection, `O(k log k)`
//! hulls and `O(n + m)` Minkowski sums.
//!
//! Every 2-D operation of the crate ([`crate::ops`]) dispatches here; the general
//! LP-based paths are kept and the tests require both to agree on random polygons.
//!
//! Entry points: [`ConvexPolygon`], [`intersect_halfplanes`], [`polygon_of`],
//! [`pontryagin_polygon`], [`hpolytope_of`], [`SectorPolygon`] (`O(log k)` membership),
//! and the exact separation test of placed polygons, [`separation::farther_than`] on
//! [`separation::ExactPolygon`] (big-integer predicates in [`exact`]). The linear-time
//! kernels of a set recursion on reused buffers are in [`fused`].

pub mod exact;
pub mod fused;
mod polygon;
mod sector;
pub mod separation;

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
    cut_polygon(intersect_halfplanes(p.rows_flat(), p.b(), tol)?)
}

/// The polygon of `P ⊖ Q` for a 2-D `P`, in one pass on `P`'s rows: the right-hand sides
/// of [`crate::ops::pontryagin::pontryagin_rhs`] (`bᵢ − h_Q(aᵢ) − ε`, a sound inner
/// approximation), intersected exactly. The same set as
/// `polygon_of(&p.pontryagin_difference(q)?)`, without building that H-polytope; the
/// returned indices are `P`'s rows.
///
/// # Errors
/// As [`polygon_of`] (an empty result is [`GeometryError::EmptySet`]), and as `h_Q`.
pub fn pontryagin_polygon<S: crate::Support + ?Sized>(
    p: &HPolytope,
    q: &S,
    tol: &Tolerance,
) -> Result<(ConvexPolygon, Vec<usize>)> {
    crate::error::check_dim("planar path needs dimension 2", 2, p.dim())?;
    let rhs = crate::ops::pontryagin::pontryagin_rhs(p, q, tol)?;
    cut_polygon(intersect_halfplanes(p.rows_flat(), &rhs, tol)?)
}

fn cut_polygon(cut: PlanarCut) -> Result<(ConvexPolygon, Vec<usize>)> {
    match cut {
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
