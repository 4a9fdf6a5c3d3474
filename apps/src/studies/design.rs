//! Scenario → designed controller through [`stmpc_engine::design::Design`]: system,
//! up-front checks (the equilibrium `x_eq = 0, u_eq = 0` in X and U, the RCI necessary
//! condition), LQR, T⁰ (inside Ξ and X, `K·T⁰ ⊆ U`), family; a failed stage is reported
//! against the scenario field it concerns.

use crate::scenario::dynamics::mat;
use crate::scenario::single::Scenario;
use anyhow::Result;
use stmpc_engine::controller::Controller;
use stmpc_engine::design::{Design, DesignSettings, DesignStage, DesignedFamily, TerminalSpec};
use stmpc_engine::family::FamilyProgress;
use stmpc_engine::progress::{Progress, StageProgress};
use stmpc_engine::stored::StoredController;
use stmpc_engine::terminal::{MrpiSettings, TerminalSet};
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::HPolytope;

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
    /// What the design was built from (stored with the controller).
    pub settings: DesignSettings,
}

/// The system of a scenario.
pub fn system(s: &Scenario) -> Result<LtiSystem> {
    s.validate()?;
    let sys = &s.system;
    sys.dynamics.system("system", &sys.U, &sys.D)
}

/// The scenario field a failed design stage points at.
fn stage_context(stage: DesignStage) -> Option<&'static str> {
    match stage {
        DesignStage::Equilibrium => Some("system (X, U): the equilibrium x_eq = 0, u_eq = 0"),
        DesignStage::RciNecessary | DesignStage::Requirements => Some("terminal.region (Ξ)"),
        DesignStage::Gain => Some("lqr"),
        DesignStage::Terminal => Some("terminal"),
        DesignStage::RequirementsX => Some("system.X"),
        _ => None,
    }
}

/// A design error with the scenario field of its stage in front.
pub(crate) fn design_error(e: EngineError) -> anyhow::Error {
    match e {
        EngineError::Design { stage, error } => match stage_context(stage) {
            Some(c) => anyhow::Error::new(*error).context(c),
            None => anyhow::Error::new(*error),
        },
        e => anyhow::Error::new(e),
    }
}

/// The app's hooks as a [`Progress`], keeping the first hook error.
struct Hooks<'a, 'b, 'c> {
    start: &'a mut dyn FnMut(&HPolytope) -> Result<()>,
    progress: &'b mut dyn FnMut(&FamilyProgress<'_>) -> Result<()>,
    on_stage: Option<&'c mut dyn FnMut(&StageProgress)>,
    error: Option<anyhow::Error>,
}

impl Progress for Hooks<'_, '_, '_> {
    fn terminal(&mut self, t0: &TerminalSet) -> bool {
        (self.start)(&t0.set)
            .map_err(|e| self.error = Some(e))
            .is_ok()
    }
    fn set(&mut self, p: &FamilyProgress<'_>) -> bool {
        (self.progress)(p).map_err(|e| self.error = Some(e)).is_ok()
    }
    fn stage(&mut self, p: &StageProgress) {
        if let Some(f) = self.on_stage.as_mut() {
            f(p);
        }
    }
    fn wants_stages(&self) -> bool {
        self.on_stage.is_some()
    }
}

/// Designs the controller of a scenario with [`stmpc_engine::design::Design`].
/// `start(T⁰)` is called once the terminal set exists and `progress(p)` after every set
/// (each may fail, e.g. on a full disk, which stops the family).
pub fn design_with(
    s: &Scenario,
    start: &mut dyn FnMut(&HPolytope) -> Result<()>,
    progress: &mut dyn FnMut(&FamilyProgress<'_>) -> Result<()>,
) -> Result<Designed> {
    design_with_stages(s, start, progress, None)
}

/// [`design_with`], with `on_stage` receiving the progress inside each family step
/// ([`Progress::stage`], on this thread).
pub fn design_with_stages(
    s: &Scenario,
    start: &mut dyn FnMut(&HPolytope) -> Result<()>,
    progress: &mut dyn FnMut(&FamilyProgress<'_>) -> Result<()>,
    on_stage: Option<&mut dyn FnMut(&StageProgress)>,
) -> Result<Designed> {
    let (sys, d) = run_design(s, start, progress, on_stage, |design, hooks| {
        design.build_with(hooks)
    })?;
    Ok(Designed {
        sys,
        family_seconds: d.report.family_seconds,
        t0: d.terminal,
        ctrl: d.controller,
        settings: d.settings,
    })
}

/// [`design_with_stages`] without the controller: the family and what its file needs
/// ([`StoredController::from_designed_family`]), for `stmpc family`, which stores the
/// family and does not run it.
pub fn family_with_stages(
    s: &Scenario,
    start: &mut dyn FnMut(&HPolytope) -> Result<()>,
    progress: &mut dyn FnMut(&FamilyProgress<'_>) -> Result<()>,
    on_stage: Option<&mut dyn FnMut(&StageProgress)>,
) -> Result<DesignedFamily> {
    let (_, d) = run_design(s, start, progress, on_stage, |design, hooks| {
        design.build_family_with(hooks)
    })?;
    Ok(d)
}

/// What the engine's designs report at the end, for the context of a hook's error.
trait LastIndex {
    fn last_index(&self) -> usize;
}

impl LastIndex for stmpc_engine::design::Designed {
    fn last_index(&self) -> usize {
        self.summary.last_index
    }
}

impl LastIndex for DesignedFamily {
    fn last_index(&self) -> usize {
        self.summary.last_index
    }
}

/// The scenario's design run by `build` with the app's hooks: a hook's error comes first
/// (with the last set computed), then the design's own, with the scenario field of its
/// stage and the disturbance margin when one was set.
fn run_design<T: LastIndex>(
    s: &Scenario,
    start: &mut dyn FnMut(&HPolytope) -> Result<()>,
    progress: &mut dyn FnMut(&FamilyProgress<'_>) -> Result<()>,
    on_stage: Option<&mut dyn FnMut(&StageProgress)>,
    build: impl FnOnce(Design, &mut dyn Progress) -> Result<T, EngineError>,
) -> Result<(LtiSystem, T)> {
    let (sys, design) = builder(s)?;
    let mut hooks = Hooks {
        start,
        progress,
        on_stage,
        error: None,
    };
    let built = build(design, &mut hooks);
    if let Some(e) = hooks.error {
        return Err(match &built {
            Ok(d) => e.context(format!("family stopped after T^{}", d.last_index())),
            Err(_) => e,
        });
    }
    let delta = s.family.disturbance_margin;
    let d = built.map_err(design_error).map_err(|e| {
        if delta > 0.0 {
            // the margin shrinks every set: say so where it may be the cause
            e.context(format!(
                "designed against D grown by family.disturbance_margin = {delta} on every side"
            ))
        } else {
            e
        }
    })?;
    Ok((sys, d))
}

/// The engine's builder of a scenario's design (LQR, T⁰, Ξ, family settings, cost),
/// nothing computed yet, and its system: what [`design_with`] builds and what
/// `stmpc serve` hashes and computes ([`crate::serve::design_spec`]).
///
/// # Errors
/// The scenario's validation, its system, or its `terminal.region`.
pub fn builder(s: &Scenario) -> Result<(LtiSystem, Design)> {
    let sys = system(s)?;
    // Ξ defaults to X; it is always named Ξ in the checks' messages
    let region = match &s.terminal.region {
        Some(r) => r.polytope()?,
        None => sys.x_set().clone(),
    };
    let design = Design::new(sys.clone())
        .lqr(mat(&s.lqr.Q), mat(&s.lqr.R))
        .terminal(terminal_spec(&s.terminal))
        .require(region)
        .family(s.family.clone())
        .cost(s.cost);
    Ok((sys, design))
}

impl Designed {
    /// The stored controller of this design (the file `stmpc family` writes), with its
    /// terminal method, the scenario's cost and the design settings.
    pub fn stored(&self, s: &Scenario) -> StoredController {
        StoredController::from_controller(&self.ctrl, self.t0.method.clone(), s.cost)
            .with_design_settings(self.settings.clone())
    }
}

/// The engine's terminal specification of a scenario's `[terminal]`.
pub fn terminal_spec(t: &crate::scenario::single::TerminalSpec) -> TerminalSpec {
    use crate::scenario::single::TerminalKind;
    let mrpi = MrpiSettings {
        alpha_target: t.alpha,
        ..Default::default()
    };
    match t.kind {
        TerminalKind::Auto => TerminalSpec::Auto {
            max_facets: t.max_facets,
            max_iter: t.max_iter,
            mrpi,
        },
        TerminalKind::Mrpi => TerminalSpec::Mrpi(mrpi),
        TerminalKind::MaxRpi => TerminalSpec::MaxRpi {
            max_iter: t.max_iter,
        },
    }
}

/// [`design_with`] reporting `progress(l, facets)` per set.
pub fn design(s: &Scenario, progress: &mut dyn FnMut(usize, usize)) -> Result<Designed> {
    design_with(s, &mut |_| Ok(()), &mut |p| {
        progress(p.index, p.facets);
        Ok(())
    })
}
