//! Scenario → designed controller: system, up-front checks (the equilibrium
//! `x_eq = 0, u_eq = 0` in X and U, the RCI necessary condition), LQR, T⁰ (inside Ξ and
//! X, `K·T⁰ ⊆ U`), family.

use crate::scenario::{BoxSpec, Scenario};
use anyhow::{Context, Result};
use faer::Mat;
use stmpc_engine::controller::{Controller, Cost};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{controllable_family, FamilyProgress, FamilySettings};
use stmpc_engine::lqr::lqr;
use stmpc_engine::terminal::{
    check_rci_necessary, check_requirements, mrpi_outer, MrpiSettings, TerminalSet,
};
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

/// A designed controller and what it took.
pub struct Designed {
    /// The system.
    pub sys: LtiSystem,
    /// The terminal set.
    pub t0: TerminalSet,
    /// The controller (family inside).
    pub ctrl: Controller,
    /// Seconds spent on the family.
    pub family_seconds: f64,
}

fn mat(rows: &[Vec<f64>]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn hbox(b: &BoxSpec) -> Result<HPolytope> {
    Ok(HPolytope::from_box(&b.lo, &b.hi)?)
}

/// The system of a scenario.
pub fn system(s: &Scenario) -> Result<LtiSystem> {
    s.validate()?;
    let sys = &s.system;
    let (a, b) = match (&sys.A, &sys.B, &sys.A_c, &sys.B_c, sys.T_s) {
        (Some(a), Some(b), _, _, _) => (mat(a), mat(b)),
        (_, _, Some(ac), Some(bc), Some(ts)) => LtiSystem::discretize(&mat(ac), &mat(bc), ts)?,
        _ => anyhow::bail!("system: give either A and B, or A_c, B_c and T_s"),
    };
    let d = Disturbance::Box(AxisBox::new(&sys.D.lo, &sys.D.hi)?);
    Ok(LtiSystem::new(a, b, hbox(&sys.X)?, hbox(&sys.U)?, d)?)
}

/// Designs the controller of a scenario. `start(T⁰)` is called once the terminal set
/// exists and `progress(p)` after every set (each may fail, e.g. on a full disk, which
/// stops the family).
pub fn design_with(
    s: &Scenario,
    start: &mut dyn FnMut(&HPolytope) -> Result<()>,
    progress: &mut dyn FnMut(&FamilyProgress<'_>) -> Result<()>,
) -> Result<Designed> {
    let sys = system(s)?;
    let (n, m) = (sys.n(), sys.m());
    // the design is built around (x_eq, u_eq) = (0, 0): refuse up front if X or U
    // does not hold it, before any set is computed
    sys.check_equilibrium(&vec![0.0; n], &vec![0.0; m], &Tolerance::DEFAULT)
        .context("system (X, U): the equilibrium x_eq = 0, u_eq = 0")?;
    let region = match &s.terminal.region {
        Some(r) => hbox(r)?,
        None => sys.x_set().clone(),
    };
    check_rci_necessary(sys.a(), sys.b(), sys.u_set(), sys.disturbance(), &region)
        .context("terminal.region (Ξ)")?;
    let l = lqr(sys.a(), sys.b(), &mat(&s.lqr.Q), &mat(&s.lqr.R)).context("lqr")?;
    let ak = sys.a() + sys.b() * &l.k;
    let settings = MrpiSettings {
        alpha_target: s.terminal.alpha,
        ..Default::default()
    };
    let t0 = mrpi_outer(&ak, sys.disturbance(), &settings).context("terminal")?;
    check_requirements(
        &t0.set,
        &vec![0.0; n],
        &region,
        "Ξ",
        &l.k,
        &vec![0.0; m],
        sys.u_set(),
    )
    .context("terminal.region (Ξ)")?;
    // Ξ may reach beyond X: T⁰ must also lie in X (certify checks Tˡ ⊆ X for every l)
    check_requirements(
        &t0.set,
        &vec![0.0; n],
        sys.x_set(),
        "X",
        &l.k,
        &vec![0.0; m],
        sys.u_set(),
    )
    .context("system.X")?;
    let fs = FamilySettings {
        max_sets: s.family.max_sets,
        contains_points: s.family.contains_points.clone(),
        facet_cap: s.family.facet_cap,
        ..Default::default()
    };
    start(&t0.set)?;
    let clock = std::time::Instant::now();
    let mut hook_error = None;
    let family = controllable_family(&sys, &t0.set, &fs, &mut |p| match progress(&p) {
        Ok(()) => true,
        Err(e) => {
            hook_error = Some(e);
            false
        }
    })?;
    if let Some(e) = hook_error {
        return Err(e.context(format!("family stopped after T^{}", family.n())));
    }
    let family_seconds = clock.elapsed().as_secs_f64();
    let cost = Cost {
        convergence: s.cost.convergence,
        effort: s.cost.effort,
    };
    let ctrl = Controller::new(sys.clone(), family, l.k, vec![0.0; n], vec![0.0; m], cost)?;
    Ok(Designed {
        sys,
        t0,
        ctrl,
        family_seconds,
    })
}

/// [`design_with`] reporting `progress(l, facets)` per set.
pub fn design(s: &Scenario, progress: &mut dyn FnMut(usize, usize)) -> Result<Designed> {
    design_with(s, &mut |_| Ok(()), &mut |p| {
        progress(p.index, p.facets);
        Ok(())
    })
}
