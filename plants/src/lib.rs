//! # stmpc-plants
//!
//! Physical models for closed-loop studies, each a [`stmpc_engine::plant::Plant`]: a
//! state, a step over the sampling time `T_s` with the input held, and a measurement.
//!
//! * [`case`]: network data (a MATPOWER-style case with machine data), parsed and
//!   validated, not yet a model.
//! * [`network`]: the classical multi-machine model of section 3.1 — bus admittance
//!   matrix, constant-admittance loads, internal voltages, Kron reduction, swing
//!   equations, RK4 — and each unit's compensated linear model.
//! * [`benchmarks`]: the coupled n-D benchmark systems (`chain3`, `vehicle4_coupled`,
//!   `generator4`, `quad6`, random stabilisable systems).
//! * [`network_plant`]: [`NetworkPlant`], the network as a plant (RK4 at `dt` inside each
//!   `T_s`, a fault cleared at a given time, PMU measurements with bounded errors).
//!
//! The linear plant `x⁺ = Ax + Bu + w` lives with the engine
//! ([`stmpc_engine::simulate::LinearPlant`]) and the fleet's vehicles with the traffic
//! manager (`stmpc-graph`).
//!
//! This crate knows physical models, not controllers: a compensation law or an ST-MPC
//! is the caller's policy.

#![warn(missing_docs)]

pub mod benchmarks;
pub mod case;
pub mod error;
pub mod network;
pub mod network_plant;

pub use case::{Case, POWER_FLOW_TOLERANCE};
pub use error::{PlantError, Result};
pub use network::Network;
pub use network_plant::{NetworkPlant, PmuErrors};
