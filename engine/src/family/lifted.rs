//! The lifted path (any `n`): `Pre(S) ∩ X` as the projection onto `x` of
//! `{(x, u) : H(Ax + Bu) ≤ g, u ∈ U, x ∈ X}`, by Fourier–Motzkin elimination of the
//! inputs with redundancy removal after each one.

use super::{PreStep, StepHooks};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use stmpc_geometry::{HPolytope, Tolerance};

/// The general lifted-projection path.
pub(super) struct LiftedStep {
    pub(super) sys: LtiSystem,
    pub(super) tol: Tolerance,
    /// Progress reports (the projection itself cannot be interrupted).
    pub(super) hooks: StepHooks,
}

impl PreStep for LiftedStep {
    fn step(&mut self, prev: &HPolytope, l: usize) -> Result<(HPolytope, HPolytope)> {
        self.hooks.tick(l, "Tˡ⁻¹ ⊖ D", 0, 2);
        let targets = shrink(prev, &self.sys)?;
        self.hooks
            .tick(l, "lifted projection (Fourier–Motzkin)", 1, 2);
        Ok((targets.clone(), pre_lifted(&self.sys, &targets, &self.tol)?))
    }

    fn set_hooks(&mut self, hooks: StepHooks) {
        self.hooks = hooks;
    }
}

/// `T ⊖ D`, minimised; an empty result is an error naming the set.
fn shrink(prev: &HPolytope, sys: &LtiSystem) -> Result<HPolytope> {
    let t = prev.pontryagin_difference(sys.disturbance())?;
    match t.minimized() {
        Ok(m) => Ok(m),
        Err(stmpc_geometry::GeometryError::EmptySet { .. })
        | Err(stmpc_geometry::GeometryError::Flat { .. }) => Err(EngineError::NoInvariantSet {
            region: "Tˡ⁻¹ ⊖ D",
            explanation: "the disturbance set does not fit inside the previous set".into(),
        }),
        Err(e) => Err(e.into()),
    }
}

/// `{x ∈ X : ∃u ∈ U, Ax + Bu ∈ S}` by lifted Fourier–Motzkin projection.
///
/// # Errors
/// A geometry error of the lifted set or of the projection.
pub fn pre_lifted(sys: &LtiSystem, s: &HPolytope, tol: &Tolerance) -> Result<HPolytope> {
    let (n, m) = (sys.n(), sys.m());
    let (a, b) = (sys.a(), sys.b());
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut rhs = Vec::new();
    for (h, g) in s.halfspaces() {
        let mut r: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| h[i] * a[(i, j)]).sum())
            .collect();
        r.extend((0..m).map(|j| (0..n).map(|i| h[i] * b[(i, j)]).sum::<f64>()));
        rows.push(r);
        rhs.push(g);
    }
    for (f, g) in sys.u_set().halfspaces() {
        let mut r = vec![0.0; n];
        r.extend_from_slice(f);
        rows.push(r);
        rhs.push(g);
    }
    for (f, g) in sys.x_set().halfspaces() {
        let mut r = f.to_vec();
        r.extend(std::iter::repeat_n(0.0, m));
        rows.push(r);
        rhs.push(g);
    }
    let lifted = HPolytope::from_halfspaces(&rows, &rhs)?;
    let keep: Vec<usize> = (0..n).collect();
    Ok(stmpc_geometry::ops::projection::project_fourier_motzkin(
        &lifted, &keep, tol,
    )?)
}
