//! The power network's model lives in the `stmpc-plants` crate ([`stmpc_plants::case`]
//! for the data and what is refused, [`stmpc_plants::network`] for the classical model,
//! [`stmpc_plants::network_plant`] for the plant the 39-bus study simulates); the names
//! the commands use are re-exported here.

pub use stmpc_plants::{Case, Network, POWER_FLOW_TOLERANCE};
