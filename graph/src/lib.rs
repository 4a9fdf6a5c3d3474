//! # stmpc-graph
//!
//! The traffic manager of chapter 4: vehicles track their own waypoints with a local
//! ST-MPC, and a central manager decides, step by step, which vehicles may switch to
//! their next waypoint so that no collision is possible.
//!
//! * [`region`]: the region a vehicle can occupy over the next step (eq. (61)),
//!   projected onto its position plane, and the exact conflict test (`dist > d_min`).
//! * [`collision`]: the collision graph (eq. (62)) — sort-and-sweep broad phase, exact
//!   narrow phase, petgraph edges, and the work counted against the thesis's Remark 8.
//! * [`selection`]: the thesis's greedy P1–P3 and an exact minimum (branch and bound).
//! * [`tm`]: one traffic-manager step whose final decision is always verified.
//! * [`fleet`]: the coordinator of section 4.3.3, shared families per class, parallel
//!   controllers, starvation and deadlock reports.
//!
//! This crate knows the fleet, not the CLI.

#![warn(missing_docs)]

pub mod collision;
pub mod error;
pub mod fleet;
pub mod region;
pub mod selection;
pub mod tm;

pub use error::{GraphError, Result};
