//! The integration tests of `stmpc-service`, one binary (`cargo test --test it`) so that
//! the workspace links one executable per crate instead of one per file: each module is
//! a former `tests/*.rs` file (filter by its name, e.g. `cargo test --test it server::`).

mod client;
mod fuzz_bodies;
mod server;
