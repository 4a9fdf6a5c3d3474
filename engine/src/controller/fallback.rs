//! The fallback when the QP fails or returns an infeasible input: the most interior
//! feasible input, `max s` s.t. `gᵢ·u + s‖gᵢ‖ ≤ hᵢ` (an LP on the same constraints), and
//! why it was needed ([`FallbackReason`]).

use super::target::TargetQp;
use super::Controller;
use crate::{EngineError, Result};
use serde::{Deserialize, Serialize};
use stmpc_geometry::lp::{DenseRows, LpStatus};

/// Why the controller used the LP fallback instead of the QP's input
/// ([`Mode::Fallback`](super::Mode::Fallback)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallbackReason {
    /// The QP solver returned an input that violates its rows `G u ≤ h` by more than the
    /// feasibility tolerance.
    InfeasibleInput {
        /// `maxᵢ (gᵢ·u − hᵢ)`.
        violation: f64,
    },
    /// The QP solver reported a failure.
    SolverFailed {
        /// The solver (`"dense QP"`, `"clarabel"`, `"injected"`).
        backend: String,
        /// What it reported.
        reason: String,
    },
}

impl std::fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FallbackReason::InfeasibleInput { violation } => {
                write!(
                    f,
                    "QP returned an infeasible input (violation {violation:e})"
                )
            }
            FallbackReason::SolverFailed { backend, reason } => {
                write!(f, "QP solver {backend} failed: {reason}")
            }
        }
    }
}

impl Controller {
    /// The most interior input: `max s` s.t. `gᵢ·u + s‖gᵢ‖ ≤ hᵢ`, solved with the
    /// family's LP backend.
    ///
    /// It is accepted when its violation `maxᵢ (gᵢ·u − hᵢ)` of the target's rows (a
    /// length in state space, measured like the QP's) is at most `eps`, the tolerance
    /// the QP's input is accepted with. A state admitted to `Tˡ` only by the index
    /// search's padding (`padded`: it lies outside the exact `Tˡ`, within the padding)
    /// can reach the target only up to a multiple of its own violation, the multiple set
    /// by the geometry of `A`, `B` and the sets (on the README's grid family: 6.2e-7
    /// from 9.2e-8 outside `T⁸³`, and at worst 36 paddings from half a padding outside,
    /// over the midpoints of all facets of all sets; `engine/tests/it/online.rs`). No
    /// input does better than this LP's, so for such a state its input is accepted
    /// whenever the LP is solved, and flagged [`Mode::Fallback`](super::Mode::Fallback):
    /// the loop keeps an input at the tolerance level, where the index may fail to
    /// decrease for a step.
    pub(super) fn fallback(
        &self,
        t: &TargetQp,
        h: &[f64],
        l: usize,
        eps: f64,
        padded: bool,
    ) -> Result<Vec<f64>> {
        let m = self.sys.m();
        let mut rows = DenseRows::new(m + 1);
        let mut r = vec![0.0; m + 1];
        for (i, hi) in h.iter().enumerate() {
            let g = &t.g[i * m..(i + 1) * m];
            r[..m].copy_from_slice(g);
            r[m] = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            rows.push(&r, *hi);
        }
        r.iter_mut().for_each(|v| *v = 0.0);
        r[m] = 1.0;
        rows.push(&r, 1e6);
        let mut c = vec![0.0; m + 1];
        c[m] = 1.0;
        let s = self
            .numerics
            .maximize(&rows, &c)
            .map_err(|e| EngineError::NoFeasibleInput {
                index: l,
                reason: e.to_string(),
            })?;
        let violation = if s.status == LpStatus::Optimal {
            t.max_violation(h, &s.x[..m])
        } else {
            f64::INFINITY
        };
        let allowed = if padded { f64::MAX } else { eps };
        if violation > allowed {
            return Err(EngineError::NoFeasibleInput {
                index: l,
                reason: format!(
                    "the fallback LP ended {:?} with slack {:?}, violating the target by {violation:e} (tolerance {allowed:e})",
                    s.status,
                    s.x.get(m)
                ),
            });
        }
        Ok(s.x[..m].to_vec())
    }
}
