//! The integration tests of `stmpc-apps`, one binary (`cargo test --test it`) so that
//! the workspace links one executable per crate instead of one per file: each module is
//! a former `tests/*.rs` file (filter by its name, e.g. `cargo test --test it cli::`).

mod cli;
mod competitor_reading;
mod json_output;
mod remote;
mod scenario_reference;
mod settings_reach;
