//! Set types: [`HPolytope`], [`VPolytope`], [`AxisBox`], [`Zonotope`], [`Ball`].

pub mod axis_box;
pub mod ball;
pub mod hpolytope;
pub mod methods;
pub mod vpolytope;
pub mod zonotope;

pub use axis_box::AxisBox;
pub use ball::Ball;
pub use hpolytope::HPolytope;
pub use vpolytope::VPolytope;
pub use zonotope::Zonotope;
