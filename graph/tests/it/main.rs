//! The integration tests of `stmpc-graph`, one binary (`cargo test --test it`) so that
//! the workspace links one executable per crate instead of one per file: each module is
//! a former `tests/*.rs` file (filter by its name, e.g. `cargo test --test it fleet::`).

mod conflict;
mod fair;
mod fleet;
mod tm;
