//! Scenario files: what a user writes (TOML), validated with errors that name the field.
//!
//! * [`dynamics`]: the dynamics and state constraints, shared by [`single`]'s
//!   `[system]` and the fleet models, with one validation.
//! * [`single`]: one system (the grid generator, `stmpc family`).
//! * [`vehicles`]: the fleet scenario: vehicle classes, vehicles, waypoints and the
//!   traffic manager.
//! * [`network`]: the 10-generator network's settings and perturbation cases.
//! * [`random_fleet`]: the seeded random fleets of `stmpc fleet --random` and the
//!   scaling studies.
//! * [`parse`]: TOML to the typed schemas, errors with the field path, line and column.
//! * [`template`]: the annotated templates of `stmpc scenario template`, and
//!   [`schema_keys`]: the keys each schema accepts, read from the types (the templates'
//!   and `docs/scenarios.md`'s test).
//! * [`limits`]: the resource budget every scenario is checked against before anything
//!   large is allocated.

/// The built-in single-generator scenario (`apps/scenarios/grid.toml`, the seed's).
pub const GRID_DEFAULT: &str = include_str!("../../scenarios/grid.toml");
/// The built-in 10-generator scenario (`apps/scenarios/ieee39.toml`).
pub const IEEE39_DEFAULT: &str = include_str!("../../scenarios/ieee39.toml");
/// The built-in fleet scenario (`apps/scenarios/fleet.toml`, the seed's five vehicles).
pub const FLEET_DEFAULT: &str = include_str!("../../scenarios/fleet.toml");

pub mod dynamics;
pub mod limits;
pub mod network;
pub mod parse;
pub mod random_fleet;
pub mod schema_keys;
pub mod single;
pub mod template;
pub mod vehicles;
