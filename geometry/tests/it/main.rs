//! The integration tests of `stmpc-geometry`, one binary (`cargo test --test it`) so
//! that the workspace links one executable per crate instead of one per file: each module
//! is a former `tests/*.rs` file (filter by its name, e.g. `cargo test --test it
//! separation::`); `common` holds the random polytopes and references they share.
//! Proptest keeps the regressions of these modules in `tests/proptest-regressions/`.

mod common;

mod bad_input;
mod bounded_lp;
mod constrained;
mod double_description;
mod identities;
mod lp_backends;
mod planar_fused;
mod planar_vs_general;
mod separation;
