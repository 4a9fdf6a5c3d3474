//! Scenario files: what a user writes (TOML), validated with errors that name the field.
//!
//! * [`dynamics`]: the dynamics and state constraints, shared by [`single`]'s
//!   `[system]` and the fleet models, with one validation.
//! * [`single`]: one system (the grid generator, `stmpc family`).
//! * [`fleet`]: vehicle classes, vehicles, waypoints and the traffic manager.
//! * [`random_fleet`]: the seeded random fleets of `stmpc fleet --random` and the
//!   scaling studies.
//! * [`limits`]: the resource budget every scenario is checked against before anything
//!   large is allocated.
//!
//! The 10-generator study's scenario lives with its study,
//! [`crate::studies::ieee39::Ieee39Scenario`].

pub mod dynamics;
pub mod fleet;
pub mod limits;
pub mod random_fleet;
pub mod single;
