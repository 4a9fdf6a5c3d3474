//! # stmpc-geometry
//!
//! Polytopes in `ℝⁿ` and the set operations of set-theoretic MPC: Pontryagin
//! differences, Minkowski sums, projections, minimal H-representations, containment,
//! Chebyshev balls, vertex and facet enumeration, volume. Exact wherever it can be had,
//! with dedicated exact paths in 2-D ([`planar`]); this crate knows no control theory.
//!
//! ## Entry points
//!
//! * Sets ([`sets`]): [`HPolytope`] `{x : Ax ≤ b}` (faer storage, unit-norm rows),
//!   [`VPolytope`], [`AxisBox`], [`Zonotope`], [`Ball`].
//! * Constrained zonotopes ([`constrained`]): [`ConstrainedZonotope`]
//!   `{c + Gξ : Aξ = b, ‖ξ‖∞ ≤ 1}` with exact linear maps, sums and intersections, LP
//!   support, membership and emptiness, and inner or outer complexity reduction.
//! * The [`Support`] trait, `support(d) -> (h(d), maximiser)`, implemented by every set
//!   and by the lazy [`MinkowskiSum`], [`SumOf`] and [`LinearMap`] expressions.
//! * Operations ([`ops`]), one per file, each also an [`HPolytope`] method.
//! * Exact vertex enumeration ([`exact`]): the rational vertices of a polytope of `f64`
//!   rows, complete by a walk along its edges, with exact support values and margins.
//! * The LP layer ([`lp`]): one solver trait, [`lp::LpSolver`], over three backends (a
//!   dense dual simplex, clarabel and microlp through good_lp) and the fallback chain
//!   [`lp::Fallback`].
//!
//! ## Tolerance policy
//!
//! One policy, [`Tolerance`], documented in [`tolerance`], is used by every operation:
//! rows are unit-norm, so all tolerances are lengths, scaled by `max(1, maxᵢ|bᵢ|)`. Each
//! operation states whether it is exact, inner or outer (table in [`ops`]). [`Numerics`]
//! carries it through a computation together with the LP backend and the thread count.
//!
//! ## Errors
//!
//! One error enum, [`GeometryError`]: bad input (NaN/inf, dimension mismatch, zero
//! rows that are infeasible, inverted bounds), empty/flat/unbounded sets where a
//! polytope is required, and solver breakdown. LP outcomes are statuses
//! ([`lp::LpStatus`]), not errors.
//!
//! ```
//! use stmpc_geometry::{AxisBox, HPolytope, Support};
//! let x = HPolytope::from_box(&[-2.0, -2.0], &[2.0, 2.0]).unwrap();
//! let d = AxisBox::symmetric(&[0.5, 0.5]).unwrap();
//! let shrunk = x.pontryagin_difference(&d).unwrap();
//! let grown = shrunk.minkowski_sum(&d.to_hpolytope()).unwrap();
//! // (P ⊖ Q) ⊕ Q ⊆ P, here with equality
//! assert!(x.contains_set(&grown).unwrap() && grown.contains_set(&x).unwrap());
//! ```

#![warn(missing_docs)]

pub mod constrained;
pub mod dd;
pub mod deadline;
pub mod error;
pub mod exact;
pub mod lp;
pub mod ops;
pub mod planar;
pub mod sets;
pub mod support;
pub mod tolerance;

pub use constrained::ConstrainedZonotope;
pub use dd::DdPolytope;
pub use deadline::{Deadline, StopCheck};
pub use error::{GeometryError, Result};
pub use sets::hpolytope::dot_product;
pub use sets::{AxisBox, Ball, HPolytope, VPolytope, Zonotope};
pub use support::{LinearMap, MinkowskiSum, SumOf, Support};
pub use tolerance::{Context, Numerics, Tolerance};
