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
//! * [`tm`]: one traffic-manager step whose final decision is always verified, under the
//!   thesis's rule or the fair rule.
//! * [`fair`]: the fair rule — precedence by waiting time and detours — and its bound on
//!   how long a vehicle waits; [`detour`]: the detour waypoints a waiting vehicle offers;
//!   [`spatial`]: the grid behind the fair rule's clearance tests.
//! * [`waitfor`]: the wait-for graph of a decision and its cycles; [`waiting`]: each
//!   vehicle's waits over a run, with the fair rule's bound checked step by step.
//! * [`fleet`]: the coordinator of section 4.3.3, shared families per class, parallel
//!   controllers, waiting and wait-for-cycle reports.
//!
//! This crate knows the fleet, not the CLI.

#![warn(missing_docs)]

pub mod collision;
pub mod detour;
pub mod error;
pub mod fair;
pub mod fleet;
pub mod region;
pub mod selection;
pub mod spatial;
pub mod tm;
pub mod waitfor;
pub mod waiting;

pub use error::{GraphError, Result};
