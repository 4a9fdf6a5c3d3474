//! The cross-crate tests, one binary (`cargo test --test it`): each module is a former
//! `tests/*.rs` file (filter by its name, e.g. `cargo test --test it nd_guarantees::`).

mod export;
mod nd_guarantees;
