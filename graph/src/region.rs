//! [`Region`]: where a vehicle can be over the next step, in the position plane.
//!
//! Per eq. (61), a vehicle with index `l` tracking waypoint `r̄` is over the next step in
//! `⋃_{l' ≤ max(l−1, 0)} T^{l'}(r̄)`, a single set `T^{max(l−1,0)}(r̄)` for nested
//! families. Its projection onto the position plane (the vehicle's own selector `C_i`)
//! is an exact convex polygon ([`stmpc_geometry::ops::projection::project_shadow_2d`]).
//! A region keeps that polygon in `f64` (exact tests), its bounding box (broad phase)
//! and a parry2d [`ConvexPolygon`](parry2d::shape::ConvexPolygon) for the fast distance
//! query.

use crate::{GraphError, Result};
use parry2d::math::{Pose, Vector};
use parry2d::shape::ConvexPolygon as ParryPolygon;
use std::sync::Arc;
use stmpc_geometry::ops::projection::project_shadow_2d;
use stmpc_geometry::planar::ConvexPolygon;
use stmpc_geometry::{HPolytope, Tolerance};

/// A shape in the plane, shared between all vehicles of a class, placed by an offset.
#[derive(Debug, Clone)]
pub struct Shape {
    /// Vertices, counter-clockwise, in the shape's own frame.
    pub vertices: Vec<[f64; 2]>,
    /// Bounding box `[min, max]` in the shape's frame.
    pub bbox: [[f64; 2]; 2],
    parry: ParryPolygon,
}

impl Shape {
    /// From a convex polygon.
    ///
    /// # Errors
    /// [`GraphError::FlatRegion`] if parry2d rejects the polygon (no area).
    pub fn from_polygon(p: &ConvexPolygon, what: &str) -> Result<Self> {
        let vertices = p.vertices().to_vec();
        let mut bbox = [[f64::INFINITY; 2], [f64::NEG_INFINITY; 2]];
        for v in &vertices {
            for k in 0..2 {
                bbox[0][k] = bbox[0][k].min(v[k]);
                bbox[1][k] = bbox[1][k].max(v[k]);
            }
        }
        let pts: Vec<Vector> = vertices
            .iter()
            .map(|v| Vector::new(v[0] as f32, v[1] as f32))
            .collect();
        let parry =
            ParryPolygon::from_convex_polyline(pts).ok_or_else(|| GraphError::FlatRegion {
                what: what.to_string(),
            })?;
        Ok(Shape {
            vertices,
            bbox,
            parry,
        })
    }

    /// The position-plane projection of a state-space set onto coordinates `pos`.
    ///
    /// # Errors
    /// Projection failures (empty, unbounded or flat set).
    pub fn from_set(set: &HPolytope, pos: [usize; 2], tol: &Tolerance, what: &str) -> Result<Self> {
        let poly = if set.dim() == 2 && pos == [0, 1] {
            stmpc_geometry::planar::polygon_of(set, tol)?.0
        } else {
            project_shadow_2d(set, pos, tol)?
        };
        Self::from_polygon(&poly, what)
    }

    /// An axis box (tests, scenarios).
    pub fn rectangle(lo: [f64; 2], hi: [f64; 2]) -> Result<Self> {
        let p = ConvexPolygon::hull(
            &[lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]],
            &Tolerance::DEFAULT,
        )
        .ok_or_else(|| GraphError::FlatRegion {
            what: "rectangle".into(),
        })?;
        Self::from_polygon(&p, "rectangle")
    }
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

    /// Bounding box `[min, max]` in world coordinates.
    pub fn aabb(&self) -> [[f64; 2]; 2] {
        let b = &self.shape.bbox;
        [
            [b[0][0] + self.offset[0], b[0][1] + self.offset[1]],
            [b[1][0] + self.offset[0], b[1][1] + self.offset[1]],
        ]
    }

    /// World vertices.
    pub fn vertices(&self) -> Vec<[f64; 2]> {
        self.shape
            .vertices
            .iter()
            .map(|v| [v[0] + self.offset[0], v[1] + self.offset[1]])
            .collect()
    }

    /// `true` if a world point lies in the region (closed).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let v = self.vertices();
        let k = v.len();
        (0..k).all(|i| {
            let (a, b) = (v[i], v[(i + 1) % k]);
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-12
        })
    }
}

/// `true` when the regions are closer than `d_min` (for `d_min = 0`: when they
/// intersect, the seed's `‖pᵢ − pⱼ‖ > 0` condition). parry2d's distance query (in `f32`)
/// decides unless its answer lies within the `f32` error band of the threshold; then the
/// exact `f64` test ([`exact_distance`]) decides.
pub fn conflict(a: &Region, b: &Region, d_min: f64) -> bool {
    // relative placement in f64, so that large world coordinates cost no f32 precision
    let rel = [b.offset[0] - a.offset[0], b.offset[1] - a.offset[1]];
    let p1 = Pose::IDENTITY;
    let p2 = Pose::translation(rel[0] as f32, rel[1] as f32);
    let scale = a
        .shape
        .bbox
        .iter()
        .chain(&b.shape.bbox)
        .flatten()
        .fold(1.0f64, |m, v| m.max(v.abs()))
        + rel[0].abs().max(rel[1].abs());
    let band = 1e-5 * scale;
    if let Ok(d) = parry2d::query::distance(&p1, &a.shape.parry, &p2, &b.shape.parry) {
        let d = d.distance as f64;
        if d > d_min + band {
            return false;
        }
        if d_min > 0.0 && d < d_min - band {
            return true;
        }
    }
    let e = exact_distance(&a.vertices(), &b.vertices());
    if d_min == 0.0 {
        e <= 0.0
    } else {
        e < d_min
    }
}

/// Exact `f64` distance between two convex polygons (CCW vertices): 0 if they
/// intersect (no separating edge normal), else the smallest vertex–edge distance.
pub fn exact_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let separated = |p: &[[f64; 2]], q: &[[f64; 2]]| {
        let k = p.len();
        (0..k).any(|i| {
            let (s, t) = (p[i], p[(i + 1) % k]);
            let n = [t[1] - s[1], s[0] - t[0]];
            q.iter()
                .all(|v| n[0] * (v[0] - s[0]) + n[1] * (v[1] - s[1]) > 0.0)
        })
    };
    if !separated(a, b) && !separated(b, a) {
        return 0.0;
    }
    let seg = |p: [f64; 2], s: [f64; 2], t: [f64; 2]| {
        let (dx, dy) = (t[0] - s[0], t[1] - s[1]);
        let len2 = dx * dx + dy * dy;
        let u = if len2 > 0.0 {
            (((p[0] - s[0]) * dx + (p[1] - s[1]) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((p[0] - s[0] - u * dx).powi(2) + (p[1] - s[1] - u * dy).powi(2)).sqrt()
    };
    let one_way = |p: &[[f64; 2]], q: &[[f64; 2]]| {
        let k = q.len();
        p.iter()
            .flat_map(|v| (0..k).map(move |i| (v, i)))
            .map(|(v, i)| seg(*v, q[i], q[(i + 1) % k]))
            .fold(f64::INFINITY, f64::min)
    };
    one_way(a, b).min(one_way(b, a))
}
