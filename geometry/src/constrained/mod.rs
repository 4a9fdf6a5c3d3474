//! Constrained zonotopes `Z = {c + Gξ : Aξ = b, ‖ξ‖∞ ≤ 1}` (Scott, Raimondo, Marseglia,
//! Braatz, "Constrained zonotopes: a new tool for set-based estimation and fault
//! detection", Automatica 69, 2016) and their operations. Every bounded polytope is a
//! constrained zonotope; the representation grows linearly under the operations that
//! make H-representations explode (Minkowski sums, linear maps of high-dimensional sets).
//!
//! ## Entry points
//!
//! | operation | method | accuracy |
//! |---|---|---|
//! | from a box, zonotope, point | [`ConstrainedZonotope::from_box`], [`from_zonotope`](ConstrainedZonotope::from_zonotope), [`from_point`](ConstrainedZonotope::from_point) | exact |
//! | from a bounded H-polytope | [`ConstrainedZonotope::from_hpolytope`] | exact (bounding box by LP) |
//! | linear / affine image (any `k × n` matrix) | [`linear_map`](ConstrainedZonotope::linear_map), [`affine_map`](ConstrainedZonotope::affine_map), [`translated`](ConstrainedZonotope::translated) | exact |
//! | Minkowski sum with a constrained zonotope, zonotope, box | [`minkowski_sum`](ConstrainedZonotope::minkowski_sum), [`minkowski_sum_zonotope`](ConstrainedZonotope::minkowski_sum_zonotope), [`minkowski_sum_box`](ConstrainedZonotope::minkowski_sum_box) | exact |
//! | intersection with a constrained zonotope / H-polytope, generalised (`{z : Rz ∈ Y}`) | [`intersection`](ConstrainedZonotope::intersection), [`intersection_hpolytope`](ConstrainedZonotope::intersection_hpolytope), [`generalized_intersection`](ConstrainedZonotope::generalized_intersection), [`generalized_intersection_hpolytope`](ConstrainedZonotope::generalized_intersection_hpolytope) | exact |
//! | Cartesian product | [`cartesian_product`](ConstrainedZonotope::cartesian_product) | exact |
//! | support function ([`crate::Support`]) | [`support_with`](ConstrainedZonotope::support_with) | exact (one LP) |
//! | emptiness, point inside | [`is_empty`](ConstrainedZonotope::is_empty), [`interior_point`](ConstrainedZonotope::interior_point) | exact (one LP) |
//! | membership | [`contains`](ConstrainedZonotope::contains), [`membership_norm`](ConstrainedZonotope::membership_norm) | decided within the tolerance (one LP) |
//! | interval hull | [`interval_hull`](ConstrainedZonotope::interval_hull) | exact (`2n` LPs, parallel) |
//! | exact simplification (zero and parallel factors, dependent constraints) | [`simplified`](ConstrainedZonotope::simplified) | exact |
//! | complexity reduction, outer | [`reduced_outer`](ConstrainedZonotope::reduced_outer) | outer (proved: a superset) |
//! | complexity reduction, inner | [`reduced_inner`](ConstrainedZonotope::reduced_inner) | inner (proved: a subset) |
//! | inner zonotope (all constraints removed) | [`inner_zonotope`](ConstrainedZonotope::inner_zonotope) | inner (proved: a subset) |
//! | Pontryagin difference `Z ⊖ D`, `D` a zonotope or box | [`pontryagin_difference_inner`](ConstrainedZonotope::pontryagin_difference_inner) | inner (proved: a subset) |
//!
//! "Exact" means up to floating-point rounding of the matrix products; LP-based
//! answers are exact up to the LP tolerance of [`crate::Numerics`].
//!
//! ## LPs
//!
//! The support function (and with it the interval hull) solves its LP over the factors
//! directly, `max (Gᵀd)ᵀξ s.t. Aξ = b, −1 ≤ ξ ≤ 1`, with the bounded-variable simplex
//! [`crate::lp::maximize_bounded`]. The other LPs (emptiness, membership) and the
//! reference path [`ConstrainedZonotope::support_null_space_with`] run over the factors
//! in null-space form, `ξ = ξ₀ + Nη` with `Aξ₀ = b` and
//! `AN = 0` from one SVD of `A` (cached in the set, per tolerance), so that the LP has
//! only the inequality rows `‖ξ₀ + Nη‖∞ ≤ 1` in `n_g − rank A` variables and any backend
//! of [`crate::lp`] solves it.

pub(crate) mod blocks;
pub mod intersection;
pub mod interval_hull;
pub(crate) mod lifted;
pub mod linear_map;
pub mod membership;
pub mod minkowski_sum;
pub mod pontryagin;
pub mod product;
pub mod reduce;
pub mod reduce_inner;
pub mod set;
pub mod support;

pub use membership::FactorCentre;
pub use reduce::Complexity;
pub use set::ConstrainedZonotope;
