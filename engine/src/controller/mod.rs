//! The on-line phase: `step(x) → Decision`.
//!
//! 1. `l(t) = min{l : x ∈ Tˡ}` by binary search over the nested family (`O(log N)`
//!    membership tests; a linear scan if nesting was not verified).
//! 2. `l = 0`: the terminal law `u = K(x − x_eq) + u_eq`.
//! 3. `l > 0`: the QP of eq. (11)–(13), `min J(x, u) s.t. Ax + Bu ∈ T̃ˡ⁻¹, u ∈ U`, with
//!    `J = w_conv‖Ax + Bu − x_eq‖² + w_eff‖u − u_eq‖²` (Remark 5: fastest convergence,
//!    least effort, or a convex combination).
//!
//! Every input is verified against `U` and `T̃ˡ⁻¹` before it is returned, and then
//! projected onto `U` (a clamp when `U` is a box, otherwise a pull towards `U`'s
//! Chebyshev centre), so that it lies in `U` exactly and not only within the QP's
//! feasibility tolerance; [`Decision::u_projection`] reports how far it moved (at most
//! that tolerance, `eps·max(1, max|h|)` for the QP rows `G u ≤ h`). If the QP
//! fails or returns an infeasible point, the controller falls back to the most interior
//! feasible input, `max s` s.t. `gᵢ·u + s‖gᵢ‖ ≤ hᵢ` (an LP on the same constraints), and
//! reports why in [`Mode::Fallback`] ([`FallbackReason`]). A state outside `Tᴺ` is an
//! [`EngineError::OutsideDomain`] error unless [`OutsidePolicy::SaturatedTerminal`] is
//! chosen, in which case the decision says the guarantee has been left.
//!
//! The controller uses the numerical context its family was computed with
//! ([`Family::numerics`]): its tolerance for the index search and the feasibility
//! tests, its LP backend for the fallback.
//!
//! One file per stage: `index.rs` (step 1), `target.rs` (the QP of step 3),
//! `fallback.rs` (the LP fallback), `audit.rs` (the projection onto `U` and the paranoid
//! re-check).

mod audit;
mod fallback;
mod index;
mod target;

pub use fallback::FallbackReason;

use crate::family::Family;
use crate::linalg::mat_vec;
use crate::qp::{self, QpBackend};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use faer::Mat;
use serde::{Deserialize, Serialize};
use stmpc_geometry::planar::SectorPolygon;
use stmpc_geometry::{Numerics, Tolerance};
use target::TargetQp;

/// The on-line cost (Remark 5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cost {
    /// Weight of `‖Ax + Bu − x_eq‖²` (fastest convergence).
    pub convergence: f64,
    /// Weight of `‖u − u_eq‖²` (least effort).
    pub effort: f64,
}

impl Cost {
    /// The thesis's fastest-convergence cost, `J = ‖Ax + Bu − x_eq‖²`.
    pub const FASTEST: Cost = Cost {
        convergence: 1.0,
        effort: 0.0,
    };
    /// The least-effort cost, `J = ‖u − u_eq‖²`.
    pub const LEAST_EFFORT: Cost = Cost {
        convergence: 0.0,
        effort: 1.0,
    };

    /// `α J_conv + (1 − α) J_eff`.
    pub fn blend(alpha: f64) -> Cost {
        Cost {
            convergence: alpha,
            effort: 1.0 - alpha,
        }
    }

    /// Both weights finite and `≥ 0`, at least one positive.
    ///
    /// # Errors
    /// [`EngineError::InvalidSetting`] naming `cost.convergence`, `cost.effort` or
    /// `cost`.
    pub fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("cost.convergence", self.convergence),
            ("cost.effort", self.effort),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EngineError::InvalidSetting {
                    what,
                    value: v,
                    reason: "weights must be finite and ≥ 0",
                });
            }
        }
        if self.convergence + self.effort <= 0.0 {
            return Err(EngineError::InvalidSetting {
                what: "cost",
                value: 0.0,
                reason: "at least one weight must be positive",
            });
        }
        Ok(())
    }
}

/// What to do with a state outside `Tᴺ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutsidePolicy {
    /// Return [`EngineError::OutsideDomain`] (default).
    #[default]
    Error,
    /// Apply the terminal law saturated to the box hull of `U`, flagged as
    /// [`Mode::OutsideGuarantee`].
    SaturatedTerminal,
}

/// How the input was obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// `l = 0`: terminal law.
    Terminal,
    /// `l > 0`: the QP.
    Qp,
    /// The QP failed or was infeasible; the LP fallback input was used.
    Fallback {
        /// What went wrong with the QP.
        reason: FallbackReason,
    },
    /// The state is outside the domain of attraction; no guarantee holds.
    OutsideGuarantee,
}

/// One on-line decision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// `l(t)` (`N + 1` when outside the domain under the saturating policy).
    pub index: usize,
    /// The input.
    pub u: Vec<f64>,
    /// How it was obtained.
    pub mode: Mode,
    /// `‖u_returned − u_solver‖∞`: how far the projection onto `U` moved the input (0
    /// when the solver's input already lay in `U`).
    #[serde(default)]
    pub u_projection: f64,
}

/// The ST-MPC controller.
#[derive(Debug, Clone)]
pub struct Controller {
    sys: LtiSystem,
    family: Family,
    k: Mat<f64>,
    x_eq: Vec<f64>,
    u_eq: Vec<f64>,
    cost: Cost,
    backend: QpBackend,
    outside: OutsidePolicy,
    paranoid: bool,
    /// The family's numerical context.
    numerics: Numerics,
    targets: Vec<TargetQp>,
    /// Each set's rows (row-major) and `b + tol.distance(scale)`, contiguous for the
    /// membership tests of the index search.
    set_rows: Vec<(Vec<f64>, Vec<f64>)>,
    /// `n = 2`, nested: the same padded sets as [`SectorPolygon`]s around `x_eq`, for
    /// `O(log k)` membership (the row path above is the reference, tested against it).
    sectors: Option<Vec<SectorPolygon>>,
    hess: Vec<f64>,
    chol: Vec<f64>,
    u_box: (Vec<f64>, Vec<f64>),
    /// `U` is its bounding box (the projection onto `U` is a clamp).
    u_is_box: bool,
    /// `U`'s Chebyshev centre (the projection's anchor for a general `U`).
    u_center: Vec<f64>,
}

/// The family fits a system of `n` states: at least one set, one target set fewer than
/// sets, every set in `n` dimensions.
fn check_family(family: &Family, n: usize) -> Result<()> {
    if family.sets.is_empty() || family.targets.len() + 1 != family.sets.len() {
        return Err(EngineError::Format(format!(
            "family: {} sets but {} target sets (need at least one set, and one target set fewer)",
            family.sets.len(),
            family.targets.len()
        )));
    }
    for s in family.sets.iter().chain(&family.targets) {
        crate::error::check_dimension("family set", n, s.dim())?;
    }
    Ok(())
}

/// The on-line QP's Hessian `2(w_conv·BᵀB + w_eff·I)` (row-major `m × m`) and its
/// Cholesky factor, after the cost's own validation.
///
/// # Errors
/// An invalid cost, and a singular Hessian (a rank-deficient `B` with no effort weight),
/// naming the effort weight.
pub(crate) fn hessian_factor(sys: &LtiSystem, cost: Cost) -> Result<(Vec<f64>, Vec<f64>)> {
    cost.validate()?;
    let (n, m) = (sys.n(), sys.m());
    let b = sys.b();
    let mut hess = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            let btb: f64 = (0..n).map(|r| b[(r, i)] * b[(r, j)]).sum();
            hess[i * m + j] =
                2.0 * (cost.convergence * btb + if i == j { cost.effort } else { 0.0 });
        }
    }
    let chol = qp::cholesky(&hess, m).ok_or(EngineError::InvalidSetting {
        what: "cost: Hessian w_conv·BᵀB + w_eff·I is singular; effort weight",
        value: cost.effort,
        reason: "must be positive when B is rank deficient",
    })?;
    Ok((hess, chol))
}

impl Controller {
    /// Builds the controller; precomputes the QP data of every target set. The
    /// controller works with the family's numerical context ([`Family::numerics`]).
    ///
    /// # Errors
    /// Shape errors, an invalid cost, or a cost Hessian that is not positive definite
    /// (`w_conv BᵀB + w_eff I`; give a positive effort weight when `B` is rank deficient).
    pub fn new(
        sys: LtiSystem,
        family: Family,
        k: Mat<f64>,
        x_eq: Vec<f64>,
        u_eq: Vec<f64>,
        cost: Cost,
    ) -> Result<Self> {
        let (hess, chol) = Self::check_parts(&sys, &family, &k, &x_eq, &u_eq, cost)?;
        let targets = family
            .targets
            .iter()
            .map(|t| TargetQp::new(&sys, t, &chol))
            .collect();
        let numerics = family.numerics;
        let set_rows = index::set_rows(&family, &numerics.tol);
        let sectors = index::sectors(&set_rows, &x_eq, family.nested, &numerics.tol);
        let ub = sys.u_set().bounding_box()?;
        let u_is_box = sys.u_set().contains_set(&ub)?;
        let u_center = sys.u_set().chebyshev_ball()?.center;
        Ok(Controller {
            sectors,
            u_is_box,
            u_center,
            u_box: (ub.lo().to_vec(), ub.hi().to_vec()),
            sys,
            family,
            k,
            x_eq,
            u_eq,
            cost,
            backend: QpBackend::Dense,
            outside: OutsidePolicy::Error,
            paranoid: false,
            numerics,
            targets,
            set_rows,
            hess,
            chol,
        })
    }

    /// What [`Controller::new`] refuses, without building the controller: the shapes of
    /// `K` and the equilibrium, the family's form, and the cost's Hessian (which must
    /// factor). Returns the Hessian and its factor.
    ///
    /// # Errors
    /// As [`Controller::new`].
    pub(crate) fn check_parts(
        sys: &LtiSystem,
        family: &Family,
        k: &Mat<f64>,
        x_eq: &[f64],
        u_eq: &[f64],
        cost: Cost,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let (n, m) = (sys.n(), sys.m());
        if k.nrows() != m || k.ncols() != n {
            return Err(EngineError::Shape {
                what: "K",
                expected_rows: m,
                expected_cols: n,
                rows: k.nrows(),
                cols: k.ncols(),
            });
        }
        if x_eq.len() != n || u_eq.len() != m {
            return Err(EngineError::Shape {
                what: "equilibrium (x_eq, u_eq)",
                expected_rows: n,
                expected_cols: m,
                rows: x_eq.len(),
                cols: u_eq.len(),
            });
        }
        check_family(family, n)?;
        hessian_factor(sys, cost)
    }

    /// Chooses the QP backend (default dense).
    pub fn with_backend(mut self, b: QpBackend) -> Self {
        self.backend = b;
        self
    }

    /// Chooses the outside-domain policy.
    pub fn with_outside_policy(mut self, p: OutsidePolicy) -> Self {
        self.outside = p;
        self
    }

    /// Paranoid mode: every decision is re-checked against the constraints with an
    /// independent LP evaluation (slower; for audits).
    pub fn with_paranoid(mut self, on: bool) -> Self {
        self.paranoid = on;
        self
    }

    /// The family.
    pub fn family(&self) -> &Family {
        &self.family
    }

    /// The system.
    pub fn system(&self) -> &LtiSystem {
        &self.sys
    }

    /// The terminal gain.
    pub fn gain(&self) -> &Mat<f64> {
        &self.k
    }

    /// The equilibrium.
    pub fn equilibrium(&self) -> (&[f64], &[f64]) {
        (&self.x_eq, &self.u_eq)
    }

    /// The on-line QP's cost weights.
    pub fn cost(&self) -> Cost {
        self.cost
    }

    /// The policy for a state outside `Tᴺ`.
    pub fn outside_policy(&self) -> OutsidePolicy {
        self.outside
    }

    /// Whether every decision is re-checked ([`Controller::with_paranoid`]).
    pub fn paranoid(&self) -> bool {
        self.paranoid
    }

    /// The tolerance policy (the family's).
    pub fn tolerance(&self) -> &Tolerance {
        &self.numerics.tol
    }

    /// The numerical context (the family's): tolerance and the fallback's LP backend.
    pub fn numerics(&self) -> &Numerics {
        &self.numerics
    }

    fn tol(&self) -> &Tolerance {
        &self.numerics.tol
    }

    /// One on-line step.
    ///
    /// # Errors
    /// [`EngineError::OutsideDomain`] (default policy), [`EngineError::NoFeasibleInput`]
    /// if even the LP fallback finds no admissible input (which the family's
    /// construction rules out up to the tolerance), shape or finiteness errors.
    pub fn step(&self, x: &[f64]) -> Result<Decision> {
        let n = self.sys.n();
        if x.len() != n {
            return Err(EngineError::Shape {
                what: "state",
                expected_rows: n,
                expected_cols: 1,
                rows: x.len(),
                cols: 1,
            });
        }
        if let Some(j) = x.iter().position(|v| !v.is_finite()) {
            return Err(EngineError::NonFinite {
                what: "state",
                row: j,
                col: 0,
                value: x[j],
            });
        }
        let Some(l) = self.membership_index(x) else {
            return self.outside_domain(x);
        };
        let mut d = if l == 0 {
            self.terminal(x)
        } else {
            self.qp_step(x, l)?
        };
        d.u_projection = self.project_onto_u(&mut d.u);
        if self.paranoid {
            self.audit(x, &d)?;
        }
        Ok(d)
    }

    fn terminal(&self, x: &[f64]) -> Decision {
        let dx: Vec<f64> = x.iter().zip(&self.x_eq).map(|(a, b)| a - b).collect();
        let u: Vec<f64> = mat_vec(&self.k, &dx)
            .iter()
            .zip(&self.u_eq)
            .map(|(a, b)| a + b)
            .collect();
        Decision {
            index: 0,
            u,
            mode: Mode::Terminal,
            u_projection: 0.0,
        }
    }

    fn outside_domain(&self, x: &[f64]) -> Result<Decision> {
        match self.outside {
            OutsidePolicy::Error => Err(EngineError::OutsideDomain {
                state: x.to_vec(),
                n_sets_minus_one: self.family.last_index(),
                violation: self.family.sets[self.family.last_index()].max_violation(x),
            }),
            OutsidePolicy::SaturatedTerminal => {
                let mut d = self.terminal(x);
                d.u.iter_mut()
                    .enumerate()
                    .for_each(|(j, u)| *u = u.clamp(self.u_box.0[j], self.u_box.1[j]));
                d.index = self.family.last_index() + 1;
                d.mode = Mode::OutsideGuarantee;
                Ok(d)
            }
        }
    }
}
