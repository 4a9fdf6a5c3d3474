//! The integration tests of `stmpc-engine`, one binary (`cargo test --test it`) so that
//! the workspace links one executable per crate instead of one per file: each module is
//! a former `tests/*.rs` file (filter by its name, e.g. `cargo test --test it npz::`);
//! `common` holds the systems and seeds the suites share.

mod common;

mod admissibility;
mod certify_exact;
mod certify_paths;
mod dimensions;
mod family;
mod guarantees;
mod inverse_lqr;
mod model;
mod nd_families;
mod npz;
mod online;
mod readme;
mod resume;
mod stored_settings;
mod tampered;
mod trust;
