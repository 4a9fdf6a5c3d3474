//! One builder from a system to a certified controller: the whole off-line phase.
//!
//! [`Design`] runs, in this order, and stops at the first check that fails:
//!
//! 1. **Equilibrium** `(x_eq, u_eq)` ([`Design::equilibrium`], default `(0, 0)`):
//!    finite, `x_eq ∈ X`, `u_eq ∈ U` and `A x_eq + B u_eq = x_eq`
//!    ([`LtiSystem::check_equilibrium`]). `K` and `T⁰` are computed in deviation
//!    coordinates `x − x_eq`, `u − u_eq`; `T⁰` is then shifted to `x_eq`, and the family
//!    and the controller work in the system's own coordinates (terminal law
//!    `u = K(x − x_eq) + u_eq`).
//! 2. **RCI necessary condition** on the required region `Ξ` (default `X`)
//!    ([`check_rci_necessary`]): for every row `c·x ≤ r` of `Ξ` along a decoupled mode
//!    `cᵀA = λcᵀ`, `h_{BU}(−c) ≥ h_D(c) − (1 − λ)r`; otherwise no robust control
//!    invariant set exists in `Ξ` whatever the controller.
//! 3. **Terminal gain** `K`: LQR for `(Q, R)` ([`lqr`]) or given.
//! 4. **Terminal set** `T⁰`, RPI for `A_K = A + BK` under `D` ([`TerminalSpec`]).
//! 5. **Requirements**, eq. (9)/(36): `T⁰ ⊆ Ξ`, `K·(T⁰ − x_eq) + u_eq ⊆ U`, and `T⁰ ⊆ X`
//!    when `Ξ ≠ X`
//!    ([`check_requirements`]); the margins `maxᵢ h_{T⁰}(aᵢ) − bᵢ` (≤ 0 when the check
//!    holds) are kept in the [`DesignReport`].
//! 6. **Family** `Tˡ = Pre(Tˡ⁻¹ ⊖ D) ∩ X` ([`crate::family::controllable_family`]), optionally grown
//!    until it contains `S ⊕ T⁰` for given sets `S` (eq. (60): `S = B_δ`).
//! 7. **Controller** ([`Controller::new`]).
//!
//! A failed step is [`EngineError::Design`], which names the [`DesignStage`] and carries
//! the underlying error with its numbers (the violated row and by how much, the mode and
//! the input authority it lacks, …). A family that stops without reaching its targets is
//! not an error: its [`FamilyStatus`] is in [`Designed::summary`].
//!
//! [`Designed::settings`] records what the design was built from ([`DesignSettings`]:
//! the weights or the gain, the terminal spec, `Ξ`, the family settings, the equilibrium,
//! the cost), so that a stored controller can be designed again
//! ([`Design::from_settings`], [`crate::stored::StoredController::rebuild`]).
//!
//! ## Entry points
//! * [`Design::new`] → [`Design::lqr`] or [`Design::gain`], [`Design::terminal`],
//!   [`Design::require`], [`Design::family`], [`Design::contains_plus_terminal`],
//!   [`Design::equilibrium`], [`Design::cost`] → [`Design::build`] (or
//!   [`Design::build_with`] a progress) → [`Designed`]; or [`Design::prepare`] →
//!   [`Prepared`] (checks, `K`, `T⁰`) → [`Prepared::build`], and, to time or vary the
//!   family from one `T⁰`, [`Prepared::with_family`] → [`Prepared::compute_family`].
//! * [`Design::from_settings`]: the builder again from a system and [`DesignSettings`].
//! * [`Progress`] (per-stage hooks; [`NoProgress`] for none).
//!
//! ## Example (the README's "Using the engine", from `engine/examples/design.rs`)
//!
#![doc = concat!("```\n", include_str!("../examples/design.rs"), "\n```")]

mod settings;

pub use settings::{DesignSettings, GainSettings};

use crate::controller::{Controller, Cost};
use crate::family::{
    controllable_family_resumed, Family, FamilyPrefix, FamilySettings, FamilyStatus,
};
use crate::lqr::{lqr, Lqr};
use crate::terminal::{
    check_rci_necessary, check_requirements, max_rpi, mrpi_outer, MrpiSettings, TerminalMethod,
    TerminalSet,
};
use crate::{EngineError, LtiSystem, Result};
use faer::Mat;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use stmpc_geometry::ops::containment::containment_margin;
use stmpc_geometry::{Context, Deadline};
use stmpc_geometry::{HPolytope, LinearMap, MinkowskiSum, Support, Tolerance};

/// How the terminal set `T⁰` is obtained (in deviation coordinates `x − x_eq`; stored as
/// `{"kind": "mrpi", …}`, `{"kind": "max_rpi", "max_iter": …}` or
/// `{"kind": "given", "A": …, "b": …}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TerminalSpec {
    /// The RKKM outer approximation of the mRPI set ([`mrpi_outer`]); the default.
    Mrpi(MrpiSettings),
    /// The maximal RPI set inside `Ξ ∩ {x : Kx ∈ U}` ([`max_rpi`]), with an iteration cap.
    MaxRpi {
        /// Iterations allowed before finite determination.
        max_iter: usize,
    },
    /// Chosen by the system's structure and a facet budget ([`TerminalSpec::auto_choice`]):
    /// the mRPI outer approximation when every independent block of the system has at
    /// most two states (where it stays small), else the maximal RPI set, refused when it
    /// has more than `max_facets` facets.
    Auto {
        /// The largest facet count accepted for `T⁰` in the max-RPI case (a larger one is
        /// refused; stored as `facet_budget`, the name the design hash covers).
        #[serde(rename = "facet_budget", alias = "max_facets")]
        max_facets: usize,
        /// Iterations allowed to the max-RPI finite determination.
        max_iter: usize,
        /// The mRPI settings, in the mRPI case.
        mrpi: MrpiSettings,
    },
    /// A set supplied by the user, around the origin of the deviation coordinates
    /// (checked like any other: the requirements, and the family's certificate for
    /// invariance).
    Given(HPolytope),
}

impl TerminalSpec {
    /// The default automatic choice: a budget of 2,000 facets, 200 iterations, the
    /// default mRPI settings.
    pub fn auto() -> Self {
        TerminalSpec::Auto {
            max_facets: 2000,
            max_iter: 200,
            mrpi: MrpiSettings::default(),
        }
    }

    /// What [`TerminalSpec::Auto`] picks for `sys` (the spec itself otherwise), with the
    /// reason in words.
    pub fn auto_choice(&self, sys: &LtiSystem) -> (TerminalSpec, String) {
        let TerminalSpec::Auto { max_iter, mrpi, .. } = self else {
            return (self.clone(), "as requested".into());
        };
        let largest = crate::blocks::split_blocks(sys, None)
            .map(|b| b.groups.iter().map(|g| g.0.len()).max().unwrap_or(sys.n()))
            .unwrap_or(sys.n());
        if largest <= 2 {
            (
                TerminalSpec::Mrpi(*mrpi),
                format!(
                    "mRPI outer approximation: the largest independent block has {largest} states"
                ),
            )
        } else {
            (
                TerminalSpec::MaxRpi { max_iter: *max_iter },
                format!(
                    "maximal RPI set: a coupled block of {largest} states (the mRPI outer approximation's facet count grows too fast there)"
                ),
            )
        }
    }
}

impl Default for TerminalSpec {
    fn default() -> Self {
        TerminalSpec::Mrpi(MrpiSettings::default())
    }
}

/// The stage of [`Design::build`] that failed (module docs, steps 1–7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignStage {
    /// `(x_eq, u_eq)` is an admissible equilibrium.
    Equilibrium,
    /// The RCI necessary condition on `Ξ`.
    RciNecessary,
    /// The LQR gain (or the shape of a given gain).
    Gain,
    /// The terminal set.
    Terminal,
    /// `T⁰ ⊆ Ξ` and `K·T⁰ ⊆ U`.
    Requirements,
    /// `T⁰ ⊆ X` (checked separately when `Ξ` is not `X`).
    RequirementsX,
    /// The family.
    Family,
    /// The controller.
    Controller,
}

impl DesignStage {
    /// A short name for messages.
    pub fn name(self) -> &'static str {
        match self {
            DesignStage::Equilibrium => "equilibrium (x_eq, u_eq)",
            DesignStage::RciNecessary => "RCI necessary condition on Ξ",
            DesignStage::Gain => "terminal gain",
            DesignStage::Terminal => "terminal set",
            DesignStage::Requirements => "requirement T⁰ ⊆ Ξ, K·T⁰ ⊆ U",
            DesignStage::RequirementsX => "requirement T⁰ ⊆ X",
            DesignStage::Family => "family",
            DesignStage::Controller => "controller",
        }
    }
}

impl std::fmt::Display for DesignStage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

pub use crate::progress::{NoProgress, Progress};

/// One requirement that held, with its margin `maxᵢ h_inner(aᵢ) − bᵢ` over the rows of
/// the outer set (≤ 0 up to the tolerance; the more negative, the more room).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckMargin {
    /// `"T⁰ ⊆ Ξ"`, `"K·T⁰ ⊆ U"`, `"T⁰ ⊆ X"`.
    pub check: &'static str,
    /// The margin.
    pub margin: f64,
}

/// What [`Design::build`] checked and how long the family took.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignReport {
    /// The requirement checks that held, with their margins.
    pub checks: Vec<CheckMargin>,
    /// Wall-clock seconds of the family recursion.
    pub family_seconds: f64,
}

/// The family's outcome (the sets themselves are in [`Controller::family`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FamilySummary {
    /// Why the recursion stopped.
    pub status: FamilyStatus,
    /// `N`, the index of the last set (the family holds `N + 1` sets).
    pub last_index: usize,
    /// Facet counts of `T⁰` and `Tᴺ`.
    pub facets: [usize; 2],
}

/// A designed controller and what it took.
#[derive(Debug, Clone)]
pub struct Designed {
    /// The controller (the family inside).
    pub controller: Controller,
    /// `T⁰` (around `x_eq`, the family's first set) and how it was obtained.
    pub terminal: TerminalSet,
    /// The terminal gain `K` (`m × n`).
    pub gain: Mat<f64>,
    /// The LQR solution, when `K` came from [`Design::lqr`].
    pub lqr: Option<Lqr>,
    /// The family in numbers: status, N, facets, timings (the family itself is
    /// [`Controller::family`]).
    pub summary: FamilySummary,
    /// Margins and timings.
    pub report: DesignReport,
    /// What the design was built from (stored with the controller by
    /// [`crate::stored::StoredController::from_designed`]).
    pub settings: DesignSettings,
}

/// A design whose family exists but whose controller is not built yet
/// ([`Design::build_family_with`], [`Prepared::build_family_resumed`]): what a tool needs
/// to store the family ([`crate::stored::StoredController::from_designed_family`])
/// without the controller's QP data and sector index. The parts were checked as
/// [`Controller::new`] checks them, so [`DesignedFamily::into_designed`] does not fail on
/// them.
pub struct DesignedFamily {
    /// The system.
    pub sys: LtiSystem,
    /// The family.
    pub family: Family,
    /// `T⁰` (around `x_eq`, the family's first set) and how it was obtained.
    pub terminal: TerminalSet,
    /// The terminal gain `K` (`m × n`).
    pub gain: Mat<f64>,
    /// The LQR solution, when `K` came from [`Design::lqr`].
    pub lqr: Option<Lqr>,
    /// The family in numbers: status, N, facets.
    pub summary: FamilySummary,
    /// Margins and timings.
    pub report: DesignReport,
    /// What the design was built from.
    pub settings: DesignSettings,
}

impl DesignedFamily {
    /// The controller on this family ([`Designed`]).
    ///
    /// # Errors
    /// [`EngineError::Design`] at [`DesignStage::Controller`].
    pub fn into_designed(self) -> Result<Designed> {
        let controller = Controller::new(
            self.sys,
            self.family,
            self.gain.clone(),
            self.settings.x_eq.clone(),
            self.settings.u_eq.clone(),
            self.settings.cost,
        )
        .map_err(at(DesignStage::Controller))?;
        Ok(Designed {
            controller,
            terminal: self.terminal,
            gain: self.gain,
            lqr: self.lqr,
            summary: self.summary,
            report: self.report,
            settings: self.settings,
        })
    }
}

enum GainSpec {
    Lqr { q: Mat<f64>, r: Mat<f64> },
    Given(Mat<f64>),
}

/// The builder (module docs).
pub struct Design {
    sys: LtiSystem,
    gain: GainSpec,
    terminal: TerminalSpec,
    xi: Option<HPolytope>,
    family: FamilySettings,
    around_terminal: Vec<Box<dyn Support + Send + Sync>>,
    equilibrium: Option<(Vec<f64>, Vec<f64>)>,
    cost: Cost,
}

impl Design {
    /// Starts a design for `sys` with the defaults: LQR with `Q = I`, `R = I`, the mRPI
    /// outer approximation with `α = 0.1`, `Ξ = X`, [`FamilySettings::default`] and
    /// [`Cost::FASTEST`].
    pub fn new(sys: LtiSystem) -> Self {
        let (n, m) = (sys.n(), sys.m());
        Design {
            sys,
            gain: GainSpec::Lqr {
                q: Mat::identity(n, n),
                r: Mat::identity(m, m),
            },
            terminal: TerminalSpec::default(),
            xi: None,
            family: FamilySettings::default(),
            around_terminal: Vec::new(),
            equilibrium: None,
            cost: Cost::FASTEST,
        }
    }

    /// The terminal law `u = Kx` from the LQR weights `Q ⪰ 0`, `R ≻ 0`.
    pub fn lqr(mut self, q: Mat<f64>, r: Mat<f64>) -> Self {
        self.gain = GainSpec::Lqr { q, r };
        self
    }

    /// A given terminal gain `K` (`m × n`); `A + BK` must be Schur stable.
    pub fn gain(mut self, k: Mat<f64>) -> Self {
        self.gain = GainSpec::Given(k);
        self
    }

    /// How `T⁰` is obtained.
    pub fn terminal(mut self, spec: TerminalSpec) -> Self {
        self.terminal = spec;
        self
    }

    /// The required region `Ξ` (eq. (9)): `T⁰ ⊆ Ξ` is checked, and `T⁰ ⊆ X` as well.
    pub fn require(mut self, xi: HPolytope) -> Self {
        self.xi = Some(xi);
        self
    }

    /// The family's stopping criteria and `Pre` path.
    pub fn family(mut self, settings: FamilySettings) -> Self {
        self.family = settings;
        self
    }

    /// A wall-time budget for the design ([`FamilySettings::time_budget_s`]; `None`:
    /// none), counted from the start of [`Design::prepare`]: the terminal set and the
    /// family share it. It bounds a run, it is not a design choice: it is not part of
    /// [`Design::settings`] (nor of the design hash). A family it stopped says so in its
    /// status ([`crate::family::FamilyStatus::Budget`]); a terminal set it stopped is
    /// [`EngineError::Stopped`].
    pub fn time_budget(mut self, seconds: Option<f64>) -> Self {
        self.family.time_budget_s = seconds;
        self
    }

    /// A stop request polled by every long stage ([`FamilySettings::stop`]: the terminal
    /// set's computation and the family's steps check it, with the time budget, between
    /// their parts): when it returns `true`, a terminal set under way stops with
    /// [`EngineError::Stopped`] and a family with
    /// [`crate::family::FamilyStatus::Interrupted`], keeping its sets.
    ///
    /// ```
    /// use stmpc_engine::design::{Design, NoProgress, StopReason};
    /// use stmpc_engine::family::{FamilySettings, FamilyStatus};
    /// use stmpc_engine::{thesis::grid_generator, EngineError};
    /// use std::sync::Arc;
    /// let sys = grid_generator(0.1)?;
    /// // a stop requested from the start: the terminal set does not get computed
    /// let r = Design::new(sys.clone()).stop_when(Arc::new(|| true)).build();
    /// assert!(matches!(r, Err(EngineError::Stopped { reason: StopReason::Requested, .. })));
    /// // requested after T⁰: the family stops and keeps T⁰
    /// let p = Design::new(sys).family(FamilySettings::fixed(50)).prepare()?;
    /// let mut p = p;
    /// p.family.stop = Some(Arc::new(|| true));
    /// let d = p.build()?;
    /// assert_eq!((d.summary.status, d.summary.last_index), (FamilyStatus::Interrupted, 0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn stop_when(mut self, stop: stmpc_geometry::StopCheck) -> Self {
        self.family.stop = Some(stop);
        self
    }

    /// Grows the family until `Tᴺ ⊇ S ⊕ T⁰` (eq. (60) with `S = B_δ`), added to the
    /// family's required points and sets once `T⁰` is known.
    pub fn contains_plus_terminal(mut self, s: Box<dyn Support + Send + Sync>) -> Self {
        self.around_terminal.push(s);
        self
    }

    /// The equilibrium `(x_eq, u_eq)` the controller regulates to (default `(0, 0)`),
    /// checked first by [`Design::build`] ([`LtiSystem::check_equilibrium`]: finite,
    /// inside `X` and `U`, and `A x_eq + B u_eq = x_eq` up to the tolerance).
    ///
    /// ```
    /// use stmpc_engine::design::{Design, NoProgress};
    /// use stmpc_engine::family::FamilySettings;
    /// use stmpc_engine::{disturbance::Disturbance, LtiSystem};
    /// use stmpc_geometry::{AxisBox, HPolytope};
    /// let sys = LtiSystem::new(faer::mat![[1.0, 0.2], [0.0, 1.0]], faer::mat![[0.02], [0.2]],
    ///     HPolytope::from_box(&[-10.0, -5.0], &[10.0, 5.0])?, HPolytope::from_box(&[-2.0], &[2.0])?,
    ///     Disturbance::Box(AxisBox::symmetric(&[0.01, 0.01])?))?;
    /// // any position at rest is an equilibrium of the double integrator
    /// let d = Design::new(sys.clone()).equilibrium(vec![3.0, 0.0], vec![0.0])
    ///     .family(FamilySettings::fixed(3)).build()?;
    /// assert_eq!(d.controller.step(&[3.0, 0.0])?.index, 0);
    /// // moving is not
    /// assert!(Design::new(sys).equilibrium(vec![0.0, 1.0], vec![0.0]).build().is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn equilibrium(mut self, x_eq: Vec<f64>, u_eq: Vec<f64>) -> Self {
        self.equilibrium = Some((x_eq, u_eq));
        self
    }

    /// The online cost.
    pub fn cost(mut self, cost: Cost) -> Self {
        self.cost = cost;
        self
    }

    /// Runs the whole design (module docs): [`Design::prepare`], then
    /// [`Prepared::build`]; [`Design::build_with`] reports progress.
    ///
    /// # Errors
    /// [`EngineError::Design`] naming the stage that failed, with its error inside.
    pub fn build(self) -> Result<Designed> {
        self.build_with(&mut NoProgress)
    }

    /// [`Design::build`] reporting to `progress`: `T⁰` once it passed the requirements,
    /// then every set (a closure `|p: &FamilyProgress| -> bool` is a progress too).
    ///
    /// # Errors
    /// As [`Design::build`]; [`EngineError::DesignStopped`] if `progress.terminal`
    /// returned `false`.
    pub fn build_with(self, progress: &mut dyn Progress) -> Result<Designed> {
        self.build_family_with(progress)?.into_designed()
    }

    /// [`Design::build_with`] without the controller: the family and what storing it
    /// needs ([`DesignedFamily::into_designed`] builds the controller).
    ///
    /// # Errors
    /// As [`Design::build_with`].
    pub fn build_family_with(self, progress: &mut dyn Progress) -> Result<DesignedFamily> {
        let prepared = self.prepare()?;
        if !progress.terminal(&prepared.terminal) {
            return Err(EngineError::DesignStopped);
        }
        prepared.build_family_resumed(None, progress)
    }

    /// Steps 1–5 of the module docs: the checks, `K` and `T⁰`, without the family (for
    /// benches and studies that time or vary the family: [`Prepared::with_family`],
    /// [`Prepared::compute_family`]).
    ///
    /// # Errors
    /// [`EngineError::Design`] naming the stage that failed, with its error inside.
    pub fn prepare(mut self) -> Result<Prepared> {
        self.check_dimensions()?;
        self.terminal
            .check(self.sys.n())
            .map_err(at(DesignStage::Terminal))?;
        // the time budget counts from here: T⁰ and the family share it
        let start = std::time::Instant::now();
        self.family.budget_from.get_or_insert(start);
        let deadline = self.family.deadline(start);
        let mut settings = self.settings();
        let sys = self.sys;
        let (x_eq, u_eq) = (settings.x_eq.clone(), settings.u_eq.clone());
        check_equilibrium(&sys, &x_eq, &u_eq, &self.family)
            .map_err(at(DesignStage::Equilibrium))?;
        let tol = self.family.numerics.tol;
        let region = self.xi.as_ref().unwrap_or(sys.x_set());
        // T⁰ and the family against D ⊕ [−δ, δ]ⁿ; the controller keeps the true D
        let design_sys = design_system(&sys, &self.family).map_err(at(DesignStage::Terminal))?;
        check_rci_necessary(
            sys.a(),
            sys.b(),
            sys.u_set(),
            design_sys.disturbance(),
            region,
            &tol,
        )
        .map_err(at(DesignStage::RciNecessary))?;
        let (k, lqr_sol) = terminal_gain(self.gain, &sys)?;
        let ak = sys.a() + sys.b() * &k;
        let deviation =
            Deviation::new(&design_sys, region, &x_eq, &u_eq).map_err(at(DesignStage::Terminal))?;
        let t0 = terminal_set(
            &self.terminal,
            &design_sys,
            &ak,
            &k,
            &deviation,
            &tol,
            &deadline,
        )
        .map_err(stopped_or_at(
            DesignStage::Terminal,
            &self.family,
            &deadline,
        ))?;
        let checks = requirement_checks(&t0.set, &sys, self.xi.as_ref(), &k, &deviation, &tol)?;
        // from here on T⁰ is around x_eq, in the system's coordinates
        let t0 = TerminalSet {
            set: shifted(&t0.set, &x_eq).map_err(at(DesignStage::Terminal))?,
            ..t0
        };
        let mut family = self.family;
        for s in self.around_terminal {
            let w = MinkowskiSum::new(s, t0.set.clone())
                .map_err(|e| at(DesignStage::Family)(e.into()))?;
            family.contains_sets.push(Arc::new(w));
        }
        settings.family = family.record();
        settings.support_targets = family.contains_sets.len();
        Ok(Prepared {
            sys,
            gain: k,
            lqr: lqr_sol,
            terminal: t0,
            checks,
            family,
            cost: self.cost,
            settings,
        })
    }
}

impl Design {
    /// Every argument of the builder has the system's dimensions (`n` states, `m`
    /// inputs): the equilibrium, `Ξ`, the weights or the gain, a given `T⁰`, the
    /// required points and sets. Run first by [`Design::prepare`] and by
    /// [`Design::from_settings`], so that no later stage indexes past a vector.
    ///
    /// # Errors
    /// [`EngineError::Design`] at the stage that uses the argument, holding
    /// [`EngineError::Dimension`] or [`EngineError::Shape`] naming it.
    fn check_dimensions(&self) -> Result<()> {
        use crate::error::check_dimension as dim;
        let (n, m) = (self.sys.n(), self.sys.m());
        if let Some((x_eq, u_eq)) = &self.equilibrium {
            dim("x_eq (Design::equilibrium)", n, x_eq.len())
                .and_then(|_| dim("u_eq (Design::equilibrium)", m, u_eq.len()))
                .map_err(at(DesignStage::Equilibrium))?;
        }
        if let Some(xi) = &self.xi {
            dim("Ξ (Design::require)", n, xi.dim()).map_err(at(DesignStage::RciNecessary))?;
        }
        let shape = |what, (rows, cols): (usize, usize), k: &Mat<f64>| {
            if (k.nrows(), k.ncols()) == (rows, cols) {
                Ok(())
            } else {
                Err(at(DesignStage::Gain)(EngineError::Shape {
                    what,
                    expected_rows: rows,
                    expected_cols: cols,
                    rows: k.nrows(),
                    cols: k.ncols(),
                }))
            }
        };
        match &self.gain {
            GainSpec::Lqr { q, r } => {
                shape("Q (Design::lqr)", (n, n), q)?;
                shape("R (Design::lqr)", (m, m), r)?;
            }
            GainSpec::Given(k) => shape("K (Design::gain)", (m, n), k)?,
        }
        if let TerminalSpec::Given(t0) = &self.terminal {
            dim("T⁰ (TerminalSpec::Given)", n, t0.dim()).map_err(at(DesignStage::Terminal))?;
        }
        let family = |e| at(DesignStage::Family)(e);
        self.family.check_dimensions(n).map_err(family)?;
        for s in &self.around_terminal {
            dim("S (Design::contains_plus_terminal)", n, s.dim()).map_err(family)?;
        }
        Ok(())
    }
}

/// Step 5 for `T⁰` in deviation coordinates: `T⁰ + x_eq ⊆ Ξ`, `K·T⁰ + u_eq ⊆ U`, and
/// `T⁰ + x_eq ⊆ X` when `Ξ` is given, with their margins.
fn requirement_checks(
    t0: &HPolytope,
    sys: &LtiSystem,
    xi: Option<&HPolytope>,
    k: &Mat<f64>,
    dev: &Deviation<'_>,
    tol: &Tolerance,
) -> Result<Vec<CheckMargin>> {
    let (x_eq, u_eq) = (dev.x_eq, dev.u_eq);
    let (region, xi_name, check) = match xi {
        Some(xi) => (xi, "Ξ", "T⁰ ⊆ Ξ"),
        None => (sys.x_set(), "X", "T⁰ ⊆ X"),
    };
    let u = sys.u_set();
    check_requirements(t0, x_eq, region, xi_name, k, u_eq, u, tol)
        .map_err(at(DesignStage::Requirements))?;
    let (mx, mu) = margins(t0, dev, region, k).map_err(at(DesignStage::Requirements))?;
    let mut checks = vec![
        CheckMargin { check, margin: mx },
        CheckMargin {
            check: "K·T⁰ ⊆ U",
            margin: mu,
        },
    ];
    if xi.is_some() {
        // Ξ may reach beyond X: T⁰ must also lie in X (certify checks Tˡ ⊆ X)
        check_requirements(t0, x_eq, sys.x_set(), "X", k, u_eq, u, tol)
            .map_err(at(DesignStage::RequirementsX))?;
        let (mx, _) = margins(t0, dev, sys.x_set(), k).map_err(at(DesignStage::RequirementsX))?;
        checks.push(CheckMargin {
            check: "T⁰ ⊆ X",
            margin: mx,
        });
    }
    Ok(checks)
}

/// `(x_eq, u_eq)` finite, then [`LtiSystem::check_equilibrium`].
fn check_equilibrium(
    sys: &LtiSystem,
    x_eq: &[f64],
    u_eq: &[f64],
    family: &FamilySettings,
) -> Result<()> {
    for (what, v) in [("x_eq", x_eq), ("u_eq", u_eq)] {
        if let Some((row, value)) = v.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EngineError::NonFinite {
                what,
                row,
                col: 0,
                value: *value,
            });
        }
    }
    sys.check_equilibrium(x_eq, u_eq, &family.numerics.tol)
}

/// `K` from the LQR weights or as given (shape-checked), with the LQR solution.
fn terminal_gain(gain: GainSpec, sys: &LtiSystem) -> Result<(Mat<f64>, Option<Lqr>)> {
    let (n, m) = (sys.n(), sys.m());
    match gain {
        GainSpec::Lqr { q, r } => {
            let l = lqr(sys.a(), sys.b(), &q, &r).map_err(at(DesignStage::Gain))?;
            Ok((l.k.clone(), Some(l)))
        }
        GainSpec::Given(k) => {
            if k.nrows() != m || k.ncols() != n {
                return Err(at(DesignStage::Gain)(EngineError::Shape {
                    what: "K",
                    expected_rows: m,
                    expected_cols: n,
                    rows: k.nrows(),
                    cols: k.ncols(),
                }));
            }
            Ok((k, None))
        }
    }
}

/// Why a stage stopped before it had a result ([`EngineError::Stopped`]).
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// [`FamilySettings::time_budget_s`] ran out.
    TimeBudget {
        /// The budget (s).
        limit_s: f64,
        /// Seconds spent when the stage stopped.
        elapsed_s: f64,
    },
    /// [`FamilySettings::stop`] asked to stop (a cancel, a Ctrl-C).
    Requested,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::TimeBudget { limit_s, elapsed_s } => write!(
                f,
                "stopped: the time budget family.time_budget_s = {limit_s:?} s ran out ({elapsed_s:.1} s spent)"
            ),
            StopReason::Requested => f.write_str("stopped on request (a cancel or Ctrl-C)"),
        }
    }
}

/// [`at`], but [`EngineError::Stopped`] for a computation that `deadline` interrupted.
fn stopped_or_at<'a>(
    stage: DesignStage,
    family: &'a FamilySettings,
    deadline: &'a stmpc_geometry::Deadline,
) -> impl Fn(EngineError) -> EngineError + 'a {
    move |e| match e {
        EngineError::Geometry(stmpc_geometry::GeometryError::Interrupted { .. }) => {
            let reason = if deadline.time_passed() || !deadline.stop_requested() {
                StopReason::TimeBudget {
                    limit_s: family.time_budget_s.unwrap_or(f64::INFINITY),
                    elapsed_s: family
                        .budget_from
                        .map_or(0.0, |t| t.elapsed().as_secs_f64()),
                }
            } else {
                StopReason::Requested
            };
            EngineError::Stopped { stage, reason }
        }
        e => at(stage)(e),
    }
}

fn at(stage: DesignStage) -> impl Fn(EngineError) -> EngineError {
    move |e| EngineError::Design {
        stage,
        error: Box::new(e),
    }
}

/// A design whose checks held and whose `K` and `T⁰` exist ([`Design::prepare`]); the
/// family settings include the `S ⊕ T⁰` targets. Nothing here consumes it: one `T⁰`
/// serves any number of families and controllers.
#[derive(Clone)]
pub struct Prepared {
    /// The system.
    pub sys: LtiSystem,
    /// `K`.
    pub gain: Mat<f64>,
    /// The LQR solution, when `K` came from [`Design::lqr`].
    pub lqr: Option<Lqr>,
    /// `T⁰`.
    pub terminal: TerminalSet,
    /// The requirement checks with their margins.
    pub checks: Vec<CheckMargin>,
    /// The family settings (with the `S ⊕ T⁰` targets added).
    pub family: FamilySettings,
    /// The online cost.
    pub cost: Cost,
    /// What the design was started with ([`Prepared::build`] records the family
    /// settings and the cost it is given in [`Designed::settings`]).
    pub settings: DesignSettings,
}

impl Prepared {
    /// The same design with other family settings (they replace the prepared ones, the
    /// `S ⊕ T⁰` targets included; a time budget in them counts from the start of each
    /// computation).
    pub fn with_family(&self, settings: FamilySettings) -> Prepared {
        Prepared {
            family: settings,
            ..self.clone()
        }
    }

    /// Step 6 of the module docs alone: the family from `T⁰` ([`Prepared::build`] makes
    /// the controller too).
    ///
    /// # Errors
    /// [`EngineError::Design`] at [`DesignStage::Family`].
    pub fn compute_family(&self) -> Result<Family> {
        self.compute_family_with(&mut NoProgress)
    }

    /// [`Prepared::compute_family`] reporting every set to `progress`.
    ///
    /// # Errors
    /// As [`Prepared::compute_family`].
    pub fn compute_family_with(&self, progress: &mut dyn Progress) -> Result<Family> {
        self.family_from(None, progress)
    }

    fn family_from(
        &self,
        prefix: Option<FamilyPrefix>,
        progress: &mut dyn Progress,
    ) -> Result<Family> {
        let design_sys = design_system(&self.sys, &self.family).map_err(at(DesignStage::Family))?;
        controllable_family_resumed(
            &design_sys,
            &self.terminal.set,
            &self.family,
            prefix,
            progress,
        )
        .map_err(at(DesignStage::Family))
    }

    /// Steps 6–7 of the module docs: the family and the controller.
    ///
    /// # Errors
    /// [`EngineError::Design`] at [`DesignStage::Family`] or [`DesignStage::Controller`].
    pub fn build(&self) -> Result<Designed> {
        self.build_resumed(None, &mut NoProgress)
    }

    /// [`Prepared::build`] reporting every set to `progress`.
    ///
    /// # Errors
    /// As [`Prepared::build`].
    pub fn build_with(&self, progress: &mut dyn Progress) -> Result<Designed> {
        self.build_resumed(None, progress)
    }

    /// [`Prepared::build_with`] continuing from the sets of an interrupted run
    /// ([`crate::family::controllable_family_resumed`]: a prefix that does not fit is
    /// ignored).
    ///
    /// # Errors
    /// As [`Prepared::build`].
    pub fn build_resumed(
        &self,
        prefix: Option<FamilyPrefix>,
        progress: &mut dyn Progress,
    ) -> Result<Designed> {
        self.build_family_resumed(prefix, progress)?.into_designed()
    }

    /// [`Prepared::build_resumed`] without the controller ([`DesignedFamily`]); its parts
    /// are checked as [`Controller::new`] checks them.
    ///
    /// # Errors
    /// As [`Prepared::build`].
    pub fn build_family_resumed(
        &self,
        prefix: Option<FamilyPrefix>,
        progress: &mut dyn Progress,
    ) -> Result<DesignedFamily> {
        let mut settings = self.settings.clone();
        settings.family = self.family.record();
        settings.support_targets = self.family.contains_sets.len();
        settings.cost = self.cost;
        let clock = std::time::Instant::now();
        let family = self.family_from(prefix, progress)?;
        let family_seconds = clock.elapsed().as_secs_f64();
        let summary = FamilySummary {
            status: family.status.clone(),
            last_index: family.last_index(),
            facets: [
                family.sets[0].n_rows(),
                family.sets[family.last_index()].n_rows(),
            ],
        };
        Controller::check_parts(
            &self.sys,
            &family,
            &self.gain,
            &settings.x_eq,
            &settings.u_eq,
            self.cost,
        )
        .map_err(at(DesignStage::Controller))?;
        Ok(DesignedFamily {
            sys: self.sys.clone(),
            family,
            terminal: self.terminal.clone(),
            gain: self.gain.clone(),
            lqr: self.lqr.clone(),
            summary,
            report: DesignReport {
                checks: self.checks.clone(),
                family_seconds,
            },
            settings,
        })
    }
}

/// The system the sets are computed for: `sys` with `D ⊕ [−δ, δ]ⁿ` and every row of `U`
/// moved in by `δ·‖fᵢ‖₁` (`U ⊖ [−δ, δ]ᵐ`) for the family's
/// [`FamilySettings::disturbance_margin`] `δ` (`sys` itself for `δ = 0`), so that every
/// state target and every input bound keeps room `δ·‖aᵢ‖₁`.
///
/// # Errors
/// A margin that leaves `U` or `X` empty, naming `family.disturbance_margin`.
pub fn design_system(sys: &LtiSystem, family: &FamilySettings) -> Result<LtiSystem> {
    let delta = family.disturbance_margin;
    if delta == 0.0 {
        return Ok(sys.clone());
    }
    let tol = &family.numerics.tol;
    let narrowest = |p: &HPolytope| -> Result<f64> {
        let bbox = stmpc_geometry::ops::bounding_box::bounding_box(p, tol)?;
        Ok(bbox
            .lo()
            .iter()
            .zip(bbox.hi())
            .map(|(lo, hi)| hi - lo)
            .fold(f64::INFINITY, f64::min))
    };
    if !(2.0 * delta < narrowest(sys.x_set())? && 2.0 * delta < narrowest(sys.u_set())?) {
        return Err(EngineError::InvalidSetting {
            what: "family.disturbance_margin",
            value: delta,
            reason: "must be below half of the smallest width of X and of U (a larger margin leaves no state that rejects the grown disturbance, or no input)",
        });
    }
    let d = sys.disturbance().enlarged(delta, tol)?;
    let u = sys.u_set();
    let shrunk: Vec<f64> = u
        .halfspaces()
        .map(|(f, g)| g - delta * f.iter().map(|x| x.abs()).sum::<f64>())
        .collect();
    let u = HPolytope::from_halfspaces(&u.rows(), &shrunk)?;
    let designed = LtiSystem::new(sys.a().clone(), sys.b().clone(), sys.x_set().clone(), u, d)?;
    match sys.sampling_time() {
        Some(ts) => designed.with_sampling_time(ts),
        None => Ok(designed),
    }
}

/// The deviation coordinates `x − x_eq`, `u − u_eq`: the equilibrium and the constraints
/// `Ξ − x_eq`, `U − u_eq` (borrowed as they are for the equilibrium at the origin).
struct Deviation<'a> {
    x_eq: &'a [f64],
    u_eq: &'a [f64],
    region: std::borrow::Cow<'a, HPolytope>,
    u: std::borrow::Cow<'a, HPolytope>,
}

impl<'a> Deviation<'a> {
    fn new(
        sys: &'a LtiSystem,
        region: &'a HPolytope,
        x_eq: &'a [f64],
        u_eq: &'a [f64],
    ) -> Result<Self> {
        let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<_>>();
        Ok(Deviation {
            x_eq,
            u_eq,
            region: shifted_cow(region, &neg(x_eq))?,
            u: shifted_cow(sys.u_set(), &neg(u_eq))?,
        })
    }
}

/// `P + t`, borrowed when `t = 0` (so that a design around the origin computes exactly
/// what it computed before equilibria were an option).
fn shifted_cow<'a>(p: &'a HPolytope, t: &[f64]) -> Result<std::borrow::Cow<'a, HPolytope>> {
    use std::borrow::Cow;
    if t.iter().all(|v| *v == 0.0) {
        Ok(Cow::Borrowed(p))
    } else {
        Ok(Cow::Owned(p.translated(t)?))
    }
}

/// `P + t` (a copy when `t = 0`).
fn shifted(p: &HPolytope, t: &[f64]) -> Result<HPolytope> {
    Ok(shifted_cow(p, t)?.into_owned())
}

/// `T⁰` in deviation coordinates, stopping at `deadline`.
fn terminal_set(
    spec: &TerminalSpec,
    sys: &LtiSystem,
    ak: &Mat<f64>,
    k: &Mat<f64>,
    dev: &Deviation<'_>,
    tol: &Tolerance,
    deadline: &stmpc_geometry::Deadline,
) -> Result<TerminalSet> {
    match spec {
        TerminalSpec::Mrpi(s) => mrpi_outer(ak, sys.disturbance(), s, deadline),
        TerminalSpec::MaxRpi { max_iter } => max_rpi(
            ak,
            k,
            &dev.u,
            &dev.region,
            sys.disturbance(),
            *max_iter,
            tol,
            deadline,
        ),
        TerminalSpec::Auto { max_facets, .. } => {
            // max_facets ≥ 2n: checked by TerminalSpec::check in Design::prepare
            let (chosen, _) = spec.auto_choice(sys);
            let t = terminal_set(&chosen, sys, ak, k, dev, tol, deadline)?;
            if matches!(chosen, TerminalSpec::MaxRpi { .. }) && t.facets > *max_facets {
                return Err(EngineError::InvalidCount {
                    what: "terminal.max_facets (the maximal RPI set's facets)",
                    value: t.facets,
                    reason: "over the limit: raise terminal.max_facets or shrink Ξ",
                });
            }
            Ok(t)
        }
        TerminalSpec::Given(set) => {
            let set = stmpc_geometry::ops::minimize::minimized(
                set,
                Context::new(&Tolerance::DEFAULT).until(deadline),
            )?;
            Ok(TerminalSet {
                facets: set.n_rows(),
                set,
                method: TerminalMethod::Given,
            })
        }
    }
}

/// `(max h_{T⁰ + x_eq}(aᵢ) − bᵢ over the rows of `outer`, max h_{K·T⁰}(cⱼ) − dⱼ over
/// U − u_eq)` for `T⁰` in deviation coordinates.
fn margins(
    t0: &HPolytope,
    dev: &Deviation<'_>,
    outer: &HPolytope,
    k: &Mat<f64>,
) -> Result<(f64, f64)> {
    let mx = containment_margin(shifted_cow(t0, dev.x_eq)?.as_ref(), outer, &Deadline::NONE)?;
    let mu = containment_margin(
        &LinearMap::new(k.clone(), t0)?,
        dev.u.as_ref(),
        &Deadline::NONE,
    )?;
    Ok((mx, mu))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::Disturbance;
    use crate::family::FamilyProgress;
    use crate::terminal::MrpiSettings;
    use stmpc_geometry::AxisBox;

    fn double_integrator(u: f64) -> Result<LtiSystem> {
        LtiSystem::new(
            faer::mat![[1.0, 0.2], [0.0, 1.0]],
            faer::mat![[0.02], [0.2]],
            HPolytope::from_box(&[-10.0, -5.0], &[10.0, 5.0])?,
            HPolytope::from_box(&[-u], &[u])?,
            Disturbance::Box(AxisBox::symmetric(&[0.01, 0.01])?),
        )
    }

    fn stage(r: Result<Designed>) -> Option<DesignStage> {
        match r {
            Err(EngineError::Design { stage, .. }) => Some(stage),
            _ => None,
        }
    }

    #[test]
    fn builds_a_controller_with_margins() -> Result<()> {
        let d = Design::new(double_integrator(2.0)?)
            .family(FamilySettings::fixed(5))
            .build()?;
        assert_eq!(d.summary.last_index, 5);
        assert_eq!(d.summary.status, FamilyStatus::ReachedN);
        assert!(d.lqr.is_some());
        assert_eq!(d.report.checks.len(), 2);
        assert!(d.report.checks.iter().all(|c| c.margin < 0.0));
        assert_eq!(d.controller.family().last_index(), 5);
        Ok(())
    }

    #[test]
    fn xi_too_small_is_refused_with_the_row_and_margin() -> Result<()> {
        let xi = HPolytope::from_box(&[-1e-4, -1e-4], &[1e-4, 1e-4])?;
        let r = Design::new(double_integrator(2.0)?).require(xi).build();
        let msg = r.as_ref().err().map(|e| e.to_string()).unwrap_or_default();
        assert_eq!(stage(r), Some(DesignStage::Requirements), "{msg}");
        assert!(msg.contains("T⁰ ⊄ Ξ: violated by"), "{msg}");
        Ok(())
    }

    #[test]
    fn gain_leaving_u_is_refused() -> Result<()> {
        let r = Design::new(double_integrator(1e-3)?).build();
        let msg = r.as_ref().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(
            msg.contains("K·T⁰ ⊄ U") || msg.contains("no robust control invariant"),
            "{msg}"
        );
        Ok(())
    }

    #[test]
    fn given_gain_must_have_the_right_shape_and_stabilise() -> Result<()> {
        let sys = double_integrator(2.0)?;
        let r = Design::new(sys.clone()).gain(Mat::zeros(2, 2)).build();
        assert_eq!(stage(r), Some(DesignStage::Gain));
        let r = Design::new(sys).gain(Mat::zeros(1, 2)).build();
        assert_eq!(stage(r), Some(DesignStage::Terminal));
        Ok(())
    }

    #[test]
    fn equilibrium_outside_x_is_refused_first() -> Result<()> {
        let sys = LtiSystem::new(
            faer::mat![[0.5]],
            faer::mat![[1.0]],
            HPolytope::from_box(&[1.0], &[2.0])?,
            HPolytope::from_box(&[-1.0], &[1.0])?,
            Disturbance::Box(AxisBox::symmetric(&[0.01])?),
        )?;
        assert_eq!(
            stage(Design::new(sys).build()),
            Some(DesignStage::Equilibrium)
        );
        Ok(())
    }

    /// The 4-D coupled vehicle (apps/scenarios/vehicle4_coupled.toml) with the mRPI
    /// terminal set at `α = 0.5`: cheap to start, more than a minute to finish (the
    /// zonotope's 10⁵ candidate facets are minimised by LPs).
    fn vehicle4_mrpi() -> Result<Design> {
        let sys = LtiSystem::from_continuous(
            &faer::mat![
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, -0.1, 0.2],
                [0.0, 0.0, -0.2, -0.1]
            ],
            &faer::mat![[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            0.1,
            HPolytope::from_box(&[-20.0, -20.0, -5.0, -5.0], &[20.0, 20.0, 5.0, 5.0])?,
            HPolytope::from_box(&[-2.0, -2.0], &[2.0, 2.0])?,
            Disturbance::Box(AxisBox::new(
                &[-0.005, -0.005, -0.01, -0.01],
                &[0.005, 0.005, 0.01, 0.01],
            )?),
        )?;
        Ok(Design::new(sys).terminal(TerminalSpec::Mrpi(MrpiSettings {
            alpha_target: 0.5,
            ..Default::default()
        })))
    }

    /// Runs `f` on a thread of its own and waits for it for at most 120 s (a stage that
    /// ignores the deadline would run for minutes: the test fails instead of hanging).
    fn bounded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        rx.recv_timeout(std::time::Duration::from_secs(120))
            .expect("the terminal set ignored its deadline")
    }

    /// The time budget and a stop request reach the terminal set's computation inside
    /// its LPs: both stop it with a typed outcome naming the stage.
    #[test]
    fn the_time_budget_and_a_stop_request_stop_the_terminal_set() -> Result<()> {
        let d = vehicle4_mrpi()?.time_budget(Some(0.3));
        let r = bounded(move || d.build().map(|_| ()));
        match r {
            Err(EngineError::Stopped {
                stage: DesignStage::Terminal,
                reason: StopReason::TimeBudget { limit_s, .. },
            }) => assert_eq!(limit_s, 0.3),
            other => panic!("{other:?}"),
        }
        // a cancel flag set by another thread, while the terminal set is under way
        let flag = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let f = Arc::clone(&flag);
        let d = vehicle4_mrpi()?.stop_when(Arc::new(move || {
            f.load(std::sync::atomic::Ordering::Relaxed)
        }));
        let setter = std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(300));
            flag.store(true, std::sync::atomic::Ordering::Relaxed);
        });
        let r = bounded(move || d.build().map(|_| ()));
        let _ = setter.join();
        match r {
            Err(
                e @ EngineError::Stopped {
                    stage: DesignStage::Terminal,
                    reason: StopReason::Requested,
                },
            ) => assert_eq!(
                e.to_string(),
                "terminal set: stopped on request (a cancel or Ctrl-C)"
            ),
            other => panic!("{other:?}"),
        }
        Ok(())
    }

    #[test]
    fn progress_hook_can_stop_after_the_terminal_set() -> Result<()> {
        struct Stop;
        impl Progress for Stop {
            fn terminal(&mut self, _t0: &TerminalSet) -> bool {
                false
            }
        }
        let r = Design::new(double_integrator(2.0)?).build_with(&mut Stop);
        assert!(matches!(r, Err(EngineError::DesignStopped)));
        let mut seen = 0;
        Design::new(double_integrator(2.0)?)
            .family(FamilySettings::fixed(3))
            .build_with(&mut |_: &FamilyProgress<'_>| {
                seen += 1;
                true
            })?;
        assert_eq!(seen, 3);
        Ok(())
    }
}
