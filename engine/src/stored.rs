//! JSON files of a designed controller: the system, `K`, the equilibrium, `T⁰`'s
//! parameters, the family and its stopping status, and the engine version. Loading a
//! file gives an identical controller.
//!
//! Each set is `{"A": [[...]], "b": [...]}` with unit-norm rows, so a family loads in
//! Python with `json.load` and NumPy, or in MATLAB/MPT3 with
//! `Polyhedron('A', A, 'b', b)` per set.

use crate::controller::{Controller, Cost};
use crate::family::Family;
use crate::linalg::{mat_from_rows, mat_to_rows};
use crate::system::{LtiSystem, LtiSystemJson};
use crate::terminal::TerminalMethod;
use crate::{EngineError, Result};
use serde::{Deserialize, Serialize};

/// Format version of [`StoredController`].
pub const FORMAT_VERSION: u32 = 1;

/// A designed controller, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredController {
    /// `stmpc-engine` version that wrote the file.
    pub engine_version: String,
    /// File format version.
    pub format_version: u32,
    /// The system.
    pub system: LtiSystemJson,
    /// Terminal gain `K` rows.
    #[serde(rename = "K")]
    pub k: Vec<Vec<f64>>,
    /// `x_eq`.
    pub x_eq: Vec<f64>,
    /// `u_eq`.
    pub u_eq: Vec<f64>,
    /// On-line cost.
    pub cost: Cost,
    /// How `T⁰` was built.
    pub terminal: TerminalMethod,
    /// The family.
    pub family: Family,
}

impl StoredController {
    /// Captures a controller.
    pub fn from_controller(c: &Controller, terminal: TerminalMethod, cost: Cost) -> Self {
        let (x_eq, u_eq) = c.equilibrium();
        StoredController {
            engine_version: env!("CARGO_PKG_VERSION").to_string(),
            format_version: FORMAT_VERSION,
            system: c.system().to_json(),
            k: mat_to_rows(c.gain()),
            x_eq: x_eq.to_vec(),
            u_eq: u_eq.to_vec(),
            cost,
            terminal,
            family: c.family().clone(),
        }
    }

    /// Rebuilds the controller (validated).
    pub fn to_controller(&self) -> Result<Controller> {
        if self.format_version != FORMAT_VERSION {
            return Err(EngineError::Format(format!(
                "format_version {} is not supported (expected {FORMAT_VERSION})",
                self.format_version
            )));
        }
        let sys = LtiSystem::from_json(&self.system)?;
        let k = mat_from_rows("K", &self.k, Some((sys.m(), sys.n())))?;
        if self.family.sets.is_empty() || self.family.tilde.len() + 1 != self.family.sets.len() {
            return Err(EngineError::Format(format!(
                "family: {} sets but {} target sets (need one fewer)",
                self.family.sets.len(),
                self.family.tilde.len()
            )));
        }
        for (l, s) in self.family.sets.iter().enumerate() {
            if s.dim() != sys.n() {
                return Err(EngineError::Format(format!(
                    "family.sets[{l}]: dimension {} ≠ n = {}",
                    s.dim(),
                    sys.n()
                )));
            }
        }
        Controller::new(
            sys,
            self.family.clone(),
            k,
            self.x_eq.clone(),
            self.u_eq.clone(),
            self.cost,
        )
    }

    /// Writes JSON.
    pub fn to_json_string(&self) -> Result<String> {
        serde_json::to_string(self).map_err(|e| EngineError::Format(e.to_string()))
    }

    /// Reads JSON.
    pub fn from_json_str(s: &str) -> Result<Self> {
        serde_json::from_str(s).map_err(|e| EngineError::Format(e.to_string()))
    }
}
