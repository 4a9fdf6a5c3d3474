//! # stmpc-engine
//!
//! Set-theoretic MPC (ST-MPC) for one constrained LTI system `x⁺ = Ax + Bu + d`
//! (chapter 2 of the thesis): the off-line phase — terminal LQR controller ([`lqr`]),
//! terminal RPI set `T⁰` ([`terminal`]), the family of robust one-step controllable
//! sets `Tˡ = Pre(Tˡ⁻¹ ⊖ D) ∩ X` ([`family`]) — and the on-line phase ([`controller`]):
//! find the smallest `l` with `x ∈ Tˡ`, apply the terminal law if `l = 0`, otherwise
//! solve a tiny QP steering `Ax + Bu` into `T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D`.
//!
//! This crate knows one system and one controller, not a fleet.
//!
//! ## Entry points
//! * [`design::Design`]: the whole off-line phase in one builder, from a system to a
//!   certified controller (the checks, LQR, `T⁰`, the family, the controller).
//! * [`LtiSystem`] ([`system`]), with ZOH discretisation and equilibria;
//!   [`disturbance::Disturbance`] and eq. (40)'s composition
//!   ([`disturbance::compose_error_sources`]).
//! * [`lqr::lqr`]; [`inverse_lqr`] (weights behind a given gain, a convex program);
//!   [`terminal::mrpi_outer`], [`terminal::max_rpi`].
//! * [`family::controllable_family`] → [`family::Family`] (which keeps the
//!   [`stmpc_geometry::Numerics`] it was computed with); [`certify::certify`].
//! * [`controller::Controller`] (`step(x) → Decision`), with the QP backends of [`qp`]
//!   (dense and clarabel).
//! * [`plant`]: the [`plant::Plant`] and [`plant::Policy`] traits and the one closed
//!   loop ([`plant::ClosedLoop`]) that every study runs (the power network and the
//!   fleet's vehicles implement `Plant` in their own crates).
//! * [`simulate`]: the linear plant ([`simulate::LinearPlant`]) and closed-loop runs with zero, uniform, vertex, user-supplied and
//!   adversarial disturbances, and the thesis's metrics.
//! * [`stored`]: JSON files of a designed controller.
//! * [`thesis`]: the systems of the source thesis, its grid generator and vehicle.

#![warn(missing_docs)]

pub mod blocks;
pub mod certify;
pub mod controller;
pub mod design;
pub mod disturbance;
pub mod error;
pub mod family;
pub mod inverse_lqr;
pub(crate) mod linalg;
pub mod lqr;
pub mod plant;
pub mod progress;
pub mod qp;
pub mod reach;
pub mod simulate;
pub mod stored;
pub mod system;
pub mod terminal;
pub mod thesis;

/// The former name of [`thesis`].
#[deprecated(
    since = "0.1.0",
    note = "renamed `thesis`: the systems of the source thesis"
)]
#[doc(hidden)]
pub mod seed {
    pub use crate::thesis::*;
}

pub use error::{EngineError, Result};
pub use system::LtiSystem;
