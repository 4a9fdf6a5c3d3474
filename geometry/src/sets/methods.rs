//! Method forms of the operations in [`crate::ops`], with the default tolerance.

use crate::ops;
use crate::{AxisBox, HPolytope, Result, Support, Tolerance, VPolytope, Zonotope};
use faer::Mat;

const TOL: Tolerance = Tolerance::DEFAULT;

impl HPolytope {
    /// The minimal H-polytope of `conv(points)`; see [`ops::facets`].
    pub fn from_vertices(points: &[Vec<f64>]) -> Result<HPolytope> {
        ops::facets::from_vertices(points, &TOL)
    }
    /// `conv(points)` of any affine dimension; see [`ops::hull`].
    pub fn convex_hull(points: &[Vec<f64>]) -> Result<HPolytope> {
        ops::hull::convex_hull(points, &TOL)
    }
    /// `conv(P₁ ∪ … ∪ P_r)`; see [`ops::hull`].
    pub fn convex_hull_of_union(sets: &[HPolytope]) -> Result<HPolytope> {
        ops::hull::convex_hull_of_union(sets, &TOL)
    }
    /// `MP + t` for any `k × n` matrix `M`; see [`ops::image`].
    pub fn linear_image(&self, m: &Mat<f64>, t: Option<&[f64]>) -> Result<HPolytope> {
        ops::image::linear_image(self, m, t, &TOL)
    }
    /// The slice at `x[dims] = values`; see [`ops::slice`].
    pub fn slice(&self, dims: &[usize], values: &[f64]) -> Result<HPolytope> {
        ops::slice::slice(self, dims, values, &TOL)
    }
    /// The interval hull: the bounding box as an H-polytope; see [`ops::bounding_box`].
    pub fn interval_hull(&self) -> Result<HPolytope> {
        Ok(self.bounding_box()?.to_hpolytope())
    }
    /// `k` uniform points, seeded; see [`ops::sample`].
    pub fn sample_uniform(
        &self,
        k: usize,
        settings: &ops::sample::SampleSettings,
    ) -> Result<Vec<Vec<f64>>> {
        ops::sample::sample_uniform(self, k, settings, &TOL)
    }
    /// `P ∩ Q`; see [`ops::intersection`].
    pub fn intersection(&self, q: &HPolytope) -> Result<HPolytope> {
        ops::intersection::intersection(self, q)
    }
    /// `{x : Mx + t ∈ P}`; see [`ops::affine_map`].
    pub fn affine_preimage(&self, m: &Mat<f64>, t: Option<&[f64]>) -> Result<HPolytope> {
        ops::affine_map::affine_preimage(self, m, t)
    }
    /// `MP + t` for invertible `M`; see [`ops::affine_map`].
    pub fn affine_image(&self, m: &Mat<f64>, t: Option<&[f64]>) -> Result<HPolytope> {
        ops::affine_map::affine_image(self, m, t, &TOL)
    }
    /// `P ⊕ Q`; see [`ops::minkowski_sum`].
    pub fn minkowski_sum(&self, q: &HPolytope) -> Result<HPolytope> {
        ops::minkowski_sum::minkowski_sum(self, q, &TOL)
    }
    /// `P ⊕ Z` for a zonotope; see [`ops::minkowski_sum`].
    pub fn minkowski_sum_zonotope(&self, z: &Zonotope) -> Result<HPolytope> {
        ops::minkowski_sum::minkowski_sum_zonotope(self, z, &TOL)
    }
    /// `P ⊖ Q`; see [`ops::pontryagin`].
    pub fn pontryagin_difference<S: Support + ?Sized>(&self, q: &S) -> Result<HPolytope> {
        ops::pontryagin::pontryagin_difference(self, q, &TOL)
    }
    /// Projection onto the coordinates `keep`; see [`ops::projection`].
    pub fn projection(&self, keep: &[usize]) -> Result<HPolytope> {
        ops::projection::projection(self, keep, &TOL)
    }
    /// Minimal H-representation; see [`ops::minimize`].
    pub fn minimized(&self) -> Result<HPolytope> {
        ops::minimize::minimized(self, &TOL)
    }
    /// `S ⊆ P`; see [`ops::containment`].
    pub fn contains_set<S: Support + ?Sized>(&self, s: &S) -> Result<bool> {
        ops::containment::is_subset(s, self, &TOL)
    }
    /// Chebyshev ball; see [`ops::chebyshev`].
    pub fn chebyshev_ball(&self) -> Result<ops::chebyshev::ChebyshevBall> {
        ops::chebyshev::chebyshev_ball(self, &TOL)
    }
    /// `P = ∅`; see [`ops::chebyshev`].
    pub fn is_empty(&self) -> Result<bool> {
        Ok(self.chebyshev_ball()?.is_empty(self.scale(), &TOL))
    }
    /// `P` is bounded (every coordinate has a finite support value both ways).
    /// An empty set counts as bounded.
    pub fn is_bounded(&self) -> Result<bool> {
        match ops::bounding_box::bounding_box(self, &TOL) {
            Ok(_) | Err(crate::GeometryError::EmptySet { .. }) => Ok(true),
            Err(crate::GeometryError::Unbounded { .. }) => Ok(false),
            Err(e) => Err(e),
        }
    }
    /// Bounding box; see [`ops::bounding_box`].
    pub fn bounding_box(&self) -> Result<AxisBox> {
        ops::bounding_box::bounding_box(self, &TOL)
    }
    /// Batched membership of the columns of `points`; see [`ops::membership`].
    pub fn contains_batch(&self, points: &Mat<f64>) -> Result<Vec<bool>> {
        ops::membership::contains_batch(self, points, &TOL)
    }
    /// Vertices; see [`ops::vertices`].
    pub fn vertices(&self) -> Result<Vec<Vec<f64>>> {
        ops::vertices::vertices(self, &TOL)
    }
    /// The V-representation; see [`ops::vertices`].
    pub fn to_vpolytope(&self) -> Result<VPolytope> {
        VPolytope::from_points(&self.vertices()?)
    }
    /// Volume; see [`ops::volume`].
    pub fn volume(&self) -> Result<f64> {
        ops::volume::volume(self, &TOL)
    }
    /// `P × Q`; see [`ops::product`].
    pub fn cartesian_product(&self, q: &HPolytope) -> HPolytope {
        ops::product::cartesian_product(self, q)
    }
    /// `P + t`; see [`ops::transform`].
    pub fn translated(&self, t: &[f64]) -> Result<HPolytope> {
        ops::transform::translated(self, t)
    }
    /// `sP`; see [`ops::transform`].
    pub fn scaled(&self, s: f64) -> Result<HPolytope> {
        ops::transform::scaled(self, s)
    }
}

impl VPolytope {
    /// The minimal H-representation of the hull; see [`ops::facets`].
    pub fn to_hpolytope(&self) -> Result<HPolytope> {
        ops::facets::from_vertices(&self.points(), &TOL)
    }
}
