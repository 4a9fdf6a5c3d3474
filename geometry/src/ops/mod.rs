//! Set operations, one per file. Each is also available as a method of
//! [`HPolytope`](crate::HPolytope) using the default [`Tolerance`](crate::Tolerance).
//!
//! | operation | file | accuracy |
//! |---|---|---|
//! | intersection `P ∩ Q` | [`intersection`] | exact |
//! | affine image / preimage | [`affine_map`] | exact (image: invertible maps) |
//! | image under any `k × n` map | [`image`] | exact (flat when rank < k) |
//! | convex hull of points, of a union | [`hull`] | exact (flat: outer by ≤ `tol`) |
//! | slice at fixed coordinates | [`mod@slice`] | exact |
//! | uniform sampling, seeded | [`sample`] | exact law (rejection), asymptotic (hit-and-run) |
//! | Minkowski sum `P ⊕ Q` | [`minkowski_sum`] | exact |
//! | Pontryagin difference `P ⊖ Q` | [`pontryagin`] | inner by `tol` |
//! | projection | [`projection`] | exact |
//! | minimal H-representation | [`minimize`] | exact (rows moving the set by ≤ `tol` may go) |
//! | containment `S ⊆ P` | [`containment`] | decided within `tol` |
//! | Chebyshev ball, emptiness | [`chebyshev`] | exact (LP) |
//! | bounding box | [`bounding_box`] | exact (LP) |
//! | membership, batched | [`membership`] | decided within `tol` |
//! | vertex enumeration | [`vertices`] | exact |
//! | facet enumeration | [`facets`] | exact |
//! | volume | [`volume`] | exact |
//! | Cartesian product | [`product`] | exact |
//! | translation, scaling | [`transform`] | exact |
//! | support function of an H-polytope | [`support_lp`] | exact (LP) |

pub mod affine_map;
pub mod bounding_box;
pub mod chebyshev;
pub mod containment;
pub mod facets;
pub mod hull;
pub mod image;
pub mod intersection;
pub mod membership;
pub mod minimize;
pub mod minkowski_sum;
pub mod pontryagin;
pub mod product;
pub mod projection;
pub mod sample;
pub mod slice;
pub mod support_lp;
pub mod transform;
pub mod vertices;
pub mod volume;
