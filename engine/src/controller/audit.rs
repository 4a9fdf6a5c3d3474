//! The input's admissibility: the projection of every input onto `U`
//! (`Controller::project_onto_u`) and the paranoid re-check of a decision
//! ([`Controller::audit`]).

use super::{Controller, Decision};
use crate::{EngineError, Result};

impl Controller {
    /// Moves `u` into `U` and returns `‖Δu‖∞`: a clamp to the box when `U` is one (exact:
    /// the rows are `±eⱼ`), otherwise `c + t(u − c)` towards the Chebyshev centre `c` with
    /// the largest `t ≤ 1` that satisfies every row, shrunk until the rows hold exactly.
    pub(super) fn project_onto_u(&self, u: &mut [f64]) -> f64 {
        let before = u.to_vec();
        if self.u_is_box {
            for (j, v) in u.iter_mut().enumerate() {
                *v = v.clamp(self.u_box.0[j], self.u_box.1[j]);
            }
        } else {
            let set = self.sys.u_set();
            let c = &self.u_center;
            for _ in 0..8 {
                if set.max_violation(u) <= 0.0 {
                    break;
                }
                let mut t = 1.0f64;
                for (a, b) in set.halfspaces() {
                    let ac: f64 = a.iter().zip(c).map(|(p, q)| p * q).sum();
                    let ad: f64 = a.iter().zip(u.iter()).map(|(p, q)| p * q).sum::<f64>() - ac;
                    if ad > 0.0 {
                        t = t.min((b - ac) / ad);
                    }
                }
                let t = t.clamp(0.0, 1.0) * (1.0 - 4.0 * f64::EPSILON);
                for (v, cj) in u.iter_mut().zip(c) {
                    *v = cj + t * (*v - cj);
                }
            }
        }
        before
            .iter()
            .zip(u.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    /// Re-checks a decision: `u ∈ U` exactly (inputs are projected onto `U`, so no
    /// tolerance applies) and, for `l > 0`, `Ax + Bu ∈ T̃ˡ⁻¹` with the sets' own
    /// membership test (independent of the QP data), within 10 times the tolerance.
    ///
    /// # Errors
    /// [`EngineError::NoFeasibleInput`] saying which check failed.
    pub fn audit(&self, x: &[f64], d: &Decision) -> Result<()> {
        if d.u.len() != self.sys.m()
            || !crate::certify::holds(self.sys.u_set().max_violation(&d.u), 0.0)
        {
            return Err(EngineError::NoFeasibleInput {
                index: d.index,
                reason: format!("audit: u = {:?} ∉ U", d.u),
            });
        }
        if d.index >= 1 && d.index <= self.family.last_index() {
            let next = self.sys.step(x, &d.u)?;
            let t = &self.family.targets[d.index - 1];
            if !t.contains_tol(&next, &self.tol().scaled(10.0)) {
                return Err(EngineError::NoFeasibleInput {
                    index: d.index,
                    reason: format!(
                        "audit: Ax + Bu ∉ T̃^{} (violation {:e})",
                        d.index - 1,
                        t.max_violation(&next)
                    ),
                });
            }
        }
        Ok(())
    }
}
