//! [`Region`]: where a vehicle can be over the next step, in the position plane.
//!
//! Per eq. (61), a vehicle with index `l` tracking waypoint `r̄` is over the next step in
//! `⋃_{l' ≤ max(l−1, 0)} T^{l'}(r̄)`, a single set `T^{max(l−1,0)}(r̄)` for nested
//! families. Its projection onto the position plane (the vehicle's own selector `C_i`)
//! is a convex polygon ([`stmpc_geometry::ops::projection::project_shadow_2d`]).
//!
//! A [`Shape`] keeps that polygon as an [`ExactPolygon`] (its exact convex hull, which
//! can only be larger) and a bounding box; a [`Region`] places a shape at an `f64`
//! offset. [`conflict`] decides whether two regions are within `d_min` of each other
//! with the exact test [`farther_than`]: the offsets are never rounded into the
//! decision, so a granted move is one whose regions are strictly farther apart than
//! `d_min` in exact arithmetic on the stored coordinates. Bounding boxes are rounded
//! outward ([`Region::aabb`]) so that the broad phases built on them never drop a
//! conflicting pair.
//!
//! parry2d's `f32` distance ([`parry_distance`]) is kept as the library reference for
//! benchmarks and tests only: it overestimates distances of overlapping or nearly
//! touching polygons, so it never takes part in a decision.

use crate::{GraphError, Result};
use parry2d::math::{Pose, Vector};
use parry2d::shape::ConvexPolygon as ParryPolygon;
use std::sync::Arc;
use stmpc_geometry::ops::projection::project_shadow_2d;
use stmpc_geometry::planar::separation::{farther_than, sum_down, sum_up, ExactPolygon};
use stmpc_geometry::planar::ConvexPolygon;
use stmpc_geometry::{HPolytope, Tolerance};

/// A shape in the plane, shared between all vehicles of a class, placed by an offset.
#[derive(Debug, Clone)]
pub struct Shape {
    exact: ExactPolygon,
    /// Bounding box `[min, max]` in the shape's frame (exact: vertex coordinates).
    bbox: [[f64; 2]; 2],
    /// parry2d's copy (`f32`), for the library baseline only; `None` where parry2d
    /// rejects the polygon (it drops nearly collinear `f32` vertices).
    parry: Option<ParryPolygon>,
}

impl Shape {
    /// From a convex polygon: its exact convex hull (which contains it).
    ///
    /// # Errors
    /// [`GraphError::FlatRegion`] if the hull has no area.
    pub fn from_polygon(p: &ConvexPolygon, what: &str) -> Result<Self> {
        Self::from_vertices(p.vertices(), what)
    }

    /// From any points: the shape is their exact convex hull.
    ///
    /// # Errors
    /// [`GraphError::FlatRegion`] if the hull has no area or a point is not finite.
    pub fn from_vertices(points: &[[f64; 2]], what: &str) -> Result<Self> {
        let flat = || GraphError::FlatRegion {
            what: what.to_string(),
        };
        let exact = ExactPolygon::hull(points).ok_or_else(flat)?;
        let mut bbox = [[f64::INFINITY; 2], [f64::NEG_INFINITY; 2]];
        for v in exact.vertices() {
            for k in 0..2 {
                bbox[0][k] = bbox[0][k].min(v[k]);
                bbox[1][k] = bbox[1][k].max(v[k]);
            }
        }
        let pts: Vec<Vector> = exact
            .vertices()
            .iter()
            .map(|v| Vector::new(v[0] as f32, v[1] as f32))
            .collect();
        let parry = ParryPolygon::from_convex_polyline(pts);
        Ok(Shape { exact, bbox, parry })
    }

    /// Vertices, counter-clockwise, in the shape's own frame (strictly convex).
    pub fn vertices(&self) -> &[[f64; 2]] {
        self.exact.vertices()
    }

    /// The exact polygon.
    pub fn polygon(&self) -> &ExactPolygon {
        &self.exact
    }

    /// Bounding box `[min, max]` in the shape's frame.
    pub fn bbox(&self) -> [[f64; 2]; 2] {
        self.bbox
    }

    /// The position-plane projection of a state-space set onto coordinates `pos`,
    /// grown by the projection's accuracy so that it contains the exact projection.
    ///
    /// The polygon's vertices come from line intersections (2-D) or support LPs (the
    /// shadow), each accurate to the tolerance `t = 10·tol.distance(set.scale())`; the
    /// shape is the exact hull of the vertices shifted by `±t′` in both coordinates
    /// (`t′ = t` plus the rounding of the shifted points), i.e. a superset of the
    /// computed polygon ⊕ `[−t, t]²`, which contains every point within `t` of it.
    ///
    /// # Errors
    /// Projection failures (empty, unbounded or flat set).
    pub fn from_set(set: &HPolytope, pos: [usize; 2], tol: &Tolerance, what: &str) -> Result<Self> {
        let poly = if set.dim() == 2 && pos == [0, 1] {
            stmpc_geometry::planar::polygon_of(set, tol)?.0
        } else {
            project_shadow_2d(set, pos, tol)?
        };
        let grow = 10.0 * tol.distance(set.scale());
        Self::from_vertices(&grown(poly.vertices(), grow), what)
    }

    /// An axis box (tests, scenarios).
    ///
    /// # Errors
    /// [`GraphError::FlatRegion`] if the box has no area.
    pub fn rectangle(lo: [f64; 2], hi: [f64; 2]) -> Result<Self> {
        Self::from_vertices(&[lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]], "rectangle")
    }
}

/// The vertices shifted by `±(t + rounding)` along both axes: their hull contains the
/// hull of `v` ⊕ `[−t, t]²` although the shifted points are rounded (each is within
/// `ulp/2` of its exact value, which the extra `4ε·|v|` covers).
fn grown(v: &[[f64; 2]], t: f64) -> Vec<[f64; 2]> {
    let r = v.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let s = t + 4.0 * f64::EPSILON * (r + t) + f64::MIN_POSITIVE;
    v.iter()
        .flat_map(|p| [[-s, -s], [s, -s], [s, s], [-s, s]].map(|c| [p[0] + c[0], p[1] + c[1]]))
        .collect()
}

/// A shape placed at an offset: the region of one vehicle for one step.
#[derive(Debug, Clone)]
pub struct Region {
    /// The shared shape.
    pub shape: Arc<Shape>,
    /// Where its frame's origin sits.
    pub offset: [f64; 2],
}

impl Region {
    /// A shape at an offset.
    pub fn new(shape: Arc<Shape>, offset: [f64; 2]) -> Self {
        Region { shape, offset }
    }

    /// Bounding box `[min, max]` in world coordinates, rounded outward: it contains
    /// the exactly placed shape.
    pub fn aabb(&self) -> [[f64; 2]; 2] {
        let (b, o) = (&self.shape.bbox, &self.offset);
        [
            [sum_down(b[0][0], o[0]), sum_down(b[0][1], o[1])],
            [sum_up(b[1][0], o[0]), sum_up(b[1][1], o[1])],
        ]
    }

    /// World vertices (rounded to `f64`; for plots and reports, not for decisions).
    pub fn vertices(&self) -> Vec<[f64; 2]> {
        self.shape
            .vertices()
            .iter()
            .map(|v| [v[0] + self.offset[0], v[1] + self.offset[1]])
            .collect()
    }
}

/// `true` unless the outward-rounded boxes are provably more than `d` apart along `x`
/// or `y`: the broad-phase test, conservative (it never drops a pair within `d`, and
/// a NaN anywhere keeps the pair for the narrow phase, which then conflicts).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > y)` is true for NaN, on purpose
pub fn boxes_within(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2], d: f64) -> bool {
    (0..2).all(|k| !(b[0][k] > sum_up(a[1][k], d)) && !(a[0][k] > sum_up(b[1][k], d)))
}

/// `true` when the regions are not strictly farther apart than `d_min`: the thesis's
/// `‖pᵢ − pⱼ‖ > 0` condition for `d_min = 0` (touching regions conflict), and
/// `dist > d_min` in general. Exact ([`farther_than`]): a pair within `d_min` in exact
/// arithmetic on the stored vertices and offsets always conflicts, and a pair farther
/// apart never does. Non-finite offsets or `d_min` conflict.
pub fn conflict(a: &Region, b: &Region, d_min: f64) -> bool {
    !farther_than(&a.shape.exact, a.offset, &b.shape.exact, b.offset, d_min)
}

/// parry2d's `f32` distance between two regions (its GJK/EPA query, the relative
/// placement rounded to `f32`). **Not a safety test**: on overlapping or nearly touching
/// polygons it can return a positive distance (see the module docs); kept as the
/// library baseline of the benchmarks and tests. `None` if parry2d fails or rejected
/// one of the polygons.
pub fn parry_distance(a: &Region, b: &Region) -> Option<f64> {
    let rel = [b.offset[0] - a.offset[0], b.offset[1] - a.offset[1]];
    let p2 = Pose::translation(rel[0] as f32, rel[1] as f32);
    let (pa, pb) = (a.shape.parry.as_ref()?, b.shape.parry.as_ref()?);
    parry2d::query::distance(&Pose::IDENTITY, pa, &p2, pb)
        .ok()
        .map(|d| f64::from(d.distance))
}
