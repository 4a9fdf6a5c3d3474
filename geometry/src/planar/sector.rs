//! [`SectorPolygon`]: `O(log k)` point membership in a convex polygon.
//!
//! The vertices are indexed by their angle around a fixed interior point `c`; the rays
//! from `c` through the vertices cut the plane into sectors, and sector `i` meets the
//! polygon's boundary only on edge `i` (from `vᵢ` to `vᵢ₊₁`). So
//!
//! `x ∈ P ⟺ aᵢ·x ≤ bᵢ` for the edge `i` of the sector holding `x`,
//!
//! one half-plane test after a binary search over the vertex angles, against the `k`
//! tests of the row-by-row path (`HPolytope::contains_tol`, kept and tested against this
//! one). Angles are "diamond" pseudo-angles (monotone in the true angle, no
//! trigonometry), and one angle serves every polygon sharing `c`: nested families
//! ([`SectorPolygon::contains_at`]).

use super::polygon::pseudo_angle;
use super::ConvexPolygon;
use crate::{GeometryError, Result};

/// A convex polygon prepared for membership queries from an interior point.
#[derive(Debug, Clone, PartialEq)]
pub struct SectorPolygon {
    c: [f64; 2],
    /// Pseudo-angles of the vertices around `c`, increasing from `angles[0]`.
    angles: Vec<f64>,
    /// Edge `i` (from vertex `i` to `i + 1`) as `(a₀, a₁, b)` with `a·x ≤ b` inside.
    edges: Vec<[f64; 3]>,
}

impl SectorPolygon {
    /// Indexes `poly` around `c`.
    ///
    /// # Errors
    /// [`GeometryError::InvalidArgument`] unless `c` is strictly inside `poly`.
    pub fn new(poly: &ConvexPolygon, c: [f64; 2]) -> Result<Self> {
        let v = poly.vertices();
        let k = v.len();
        let mut edges = Vec::with_capacity(k);
        for i in 0..k {
            let (p, q) = (v[i], v[(i + 1) % k]);
            // outward normal of a counter-clockwise edge
            let (a0, a1) = (q[1] - p[1], p[0] - q[0]);
            let len = a0.hypot(a1);
            let (a0, a1) = (a0 / len, a1 / len);
            let b = a0 * p[0] + a1 * p[1];
            let slack = a0 * c[0] + a1 * c[1] - b;
            if slack >= 0.0 || slack.is_nan() {
                return Err(GeometryError::InvalidArgument {
                    what: "SectorPolygon centre: signed distance to an edge",
                    value: slack,
                    reason: "the centre must lie strictly inside the polygon",
                });
            }
            edges.push([a0, a1, b]);
        }
        let raw: Vec<f64> = v
            .iter()
            .map(|p| pseudo_angle(p[1] - c[1], p[0] - c[0]))
            .collect();
        // rotate so that the angles increase from index 0 (they wrap once)
        let start = (0..k)
            .min_by(|&i, &j| raw[i].total_cmp(&raw[j]))
            .unwrap_or(0);
        let angles: Vec<f64> = (0..k).map(|i| raw[(start + i) % k]).collect();
        let edges: Vec<[f64; 3]> = (0..k).map(|i| edges[(start + i) % k]).collect();
        Ok(SectorPolygon { c, angles, edges })
    }

    /// The centre.
    pub fn center(&self) -> [f64; 2] {
        self.c
    }

    /// The pseudo-angle of `x` around the centre (pass it to [`Self::contains_at`]).
    #[inline]
    pub fn angle(c: [f64; 2], x: [f64; 2]) -> f64 {
        let (dx, dy) = (x[0] - c[0], x[1] - c[1]);
        if dx == 0.0 && dy == 0.0 {
            return 0.0;
        }
        pseudo_angle(dy, dx)
    }

    /// `x ∈ P`, with `theta = angle(center, x)` computed once for several polygons
    /// sharing the centre.
    #[inline]
    pub fn contains_at(&self, x: [f64; 2], theta: f64) -> bool {
        // the sector: the last vertex angle ≤ theta (cyclically: before the first vertex
        // angle, the sector is the last one, which wraps around)
        let j = self.angles.partition_point(|a| *a <= theta);
        let e = self.edges[if j == 0 { self.edges.len() - 1 } else { j - 1 }];
        e[0] * x[0] + e[1] * x[1] <= e[2]
    }

    /// `x ∈ P`.
    pub fn contains(&self, x: [f64; 2]) -> bool {
        self.contains_at(x, Self::angle(self.c, x))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::Tolerance;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// Against the row-by-row test on random polygons and points, including points
    /// near the boundary and on the rays through the vertices.
    #[test]
    fn agrees_with_the_halfplane_test() {
        let mut r = StdRng::seed_from_u64(17);
        let tol = Tolerance::DEFAULT;
        for case in 0..300 {
            let k = 3 + case % 40;
            let pts: Vec<[f64; 2]> = (0..k)
                .map(|_| {
                    let t = r.random::<f64>() * std::f64::consts::TAU;
                    let rad = 1.0 + 9.0 * r.random::<f64>();
                    [rad * t.cos() * 20.0, rad * t.sin()]
                })
                .collect();
            let Some(poly) = ConvexPolygon::hull(&pts, &tol) else {
                continue;
            };
            let v = poly.vertices();
            let c = [
                v.iter().map(|p| p[0]).sum::<f64>() / v.len() as f64,
                v.iter().map(|p| p[1]).sum::<f64>() / v.len() as f64,
            ];
            let s = SectorPolygon::new(&poly, c).unwrap();
            let (rows, b) = poly.halfplanes();
            let by_rows = |x: [f64; 2]| {
                (0..b.len()).all(|i| rows[2 * i] * x[0] + rows[2 * i + 1] * x[1] <= b[i])
            };
            let dist = |x: [f64; 2]| {
                (0..b.len())
                    .map(|i| rows[2 * i] * x[0] + rows[2 * i + 1] * x[1] - b[i])
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            for q in 0..400 {
                let x = match q % 4 {
                    // on the ray through a vertex, inside and outside
                    0 => {
                        let p = v[q % v.len()];
                        let f = 0.5 + r.random::<f64>();
                        [c[0] + f * (p[0] - c[0]), c[1] + f * (p[1] - c[1])]
                    }
                    // near an edge
                    1 => {
                        let (p, w) = (v[q % v.len()], v[(q + 1) % v.len()]);
                        let t = r.random::<f64>();
                        let f = 1.0 + 1e-6 * (2.0 * r.random::<f64>() - 1.0);
                        let m = [p[0] + t * (w[0] - p[0]), p[1] + t * (w[1] - p[1])];
                        [c[0] + f * (m[0] - c[0]), c[1] + f * (m[1] - c[1])]
                    }
                    _ => [
                        400.0 * (r.random::<f64>() - 0.5),
                        24.0 * (r.random::<f64>() - 0.5),
                    ],
                };
                if dist(x).abs() > 1e-9 {
                    assert_eq!(s.contains(x), by_rows(x), "case {case}, x = {x:?}");
                }
            }
            assert!(s.contains(c));
            let outside = [c[0] + 1e6, c[1]];
            assert!(!s.contains(outside));
        }
    }

    #[test]
    fn a_centre_outside_is_an_error() {
        let tol = Tolerance::DEFAULT;
        let sq =
            ConvexPolygon::hull(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], &tol).unwrap();
        assert!(SectorPolygon::new(&sq, [2.0, 0.5]).is_err());
        assert!(SectorPolygon::new(&sq, [1.0, 0.5]).is_err());
        assert!(SectorPolygon::new(&sq, [0.5, 0.5]).is_ok());
    }
}
