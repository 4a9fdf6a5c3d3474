//! `stmpc serve`: a precomputation service for many vehicles.
//!
//! A client submits a design (the canonical [`spec::DesignSpec`], or a front end's
//! scenario through a [`spec::Translator`]) or a fleet of them; the service answers at
//! once from its SQLite database when the design's content hash is known, and otherwise
//! queues one job per distinct design ([`jobs::Jobs`]). Workers compute the family with
//! the engine's design pipeline, checkpoint every set, and store the finished family as
//! JSON and `.npz` ([`stmpc_engine::stored::npz`]) in one transaction; a server killed
//! mid-job resumes it from its last set when it starts again.
//!
//! ## Entry points
//! * [`server::start`] with a [`server::ServerConfig`] → [`server::Running`] (stops when
//!   dropped); the routes are [`server::ROUTES`], documented in [`server::OPENAPI`].
//! * [`client::Client`]: the blocking client the `stmpc` binary uses for `--server`.
//! * [`store::Store`]: the database; [`spec::content_hash`]: the key.
//!
//! What this crate does not know: scenario files (the `stmpc` binary translates them),
//! plotting, the fleet's traffic manager.

pub mod client;
pub mod error;
pub mod jobs;
pub mod metrics;
pub mod server;
pub mod spec;
pub mod store;

pub use error::{ApiError, DatabaseProblem, ServiceError};
pub use server::{start, Running, ServerConfig};
