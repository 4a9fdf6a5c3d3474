//! The 10-generator New England study (section 3.1 applied to every unit).
//!
//! The nonlinear classical model ([`stmpc_plants::network`]) is the plant
//! ([`stmpc_plants::NetworkPlant`]: RK4 at `dt`, 1 ms, inside each `T_s` with the inputs
//! held, PMU measurements), run by the engine's closed loop
//! ([`stmpc_engine::plant::ClosedLoop`]) under one policy per law. Each generator uses
//! `u_i = u_f + u_c`:
//!
//! * `u_f = −P̂_a,i`, the partial feedback-linearisation compensation, from the PMU
//!   angles (error `|e_δ| ≤ e_m[0]`) and a measured accelerating power with error
//!   `|e| ≤ e_pa`, held over `T_s`;
//! * `u_c`: its own ST-MPC on `x = [δ − δ*, ω]` with `A_i, B_i` from its own `M_i, D_i`
//!   (ZOH at `T_s`) and `D_i = G_p D^p ⊕ B_i D^{Pa} ⊕ A_i D^m` (eq. (40)); the ten
//!   families are computed in parallel. The competitor \[34\] uses the same `u_f` and
//!   `u_c = sat(−α(δ − δ*) − βω, ±U_c)`; "none" applies `u = 0`.
//!
//! What the guarantee covers: the compensated model is `M ω̇ = −Dω + u_c − ε` with
//! `ε(t) = P̂_a(kT_s) − P_a(t)`. The families are robust to `|ε| ≤ e_pa`; the study
//! reports the largest `|ε|` actually seen (the intra-sample change of `P_a` during a
//! fast transient can exceed the bound, and then no guarantee holds for those steps).
//!
//! Scenario schema (every field is shown in `apps/scenarios/ieee39.toml`; defaults in
//! [`NetworkSpec`]):
//!
//! ```toml
//! name = "…"
//! [network]   # damping, T_s, dt, horizon, U_c, P_s, omega_ts, X, e_pa, d_p, d_m, alpha,
//!             # max_sets, facet_cap = 1000, competitor, seed
//! [[cases]]   # name, impulse = [{ bus, delta, omega }, …], fault_bus, t_clear
//! [limits]    # optional (crate::scenario::limits): max_memory_mb = 2048, max_steps = 1000000,
//!             # max_sets = 10000, max_buses = 2000
//! ```
//!
//! `[limits]` is the resource budget ([`crate::scenario::limits`]): `network.horizon / T_s` steps,
//! `network.max_sets` and the buses of the network data are capped, and before the
//! network is built the run's memory (the dense admittance matrices, one family per
//! generator of up to `max_sets + 1` sets of `facet_cap` facets, the three controllers'
//! traces of a case) is estimated and refused above `max_memory_mb`. The network data
//! is validated and must be a solved power flow ([`stmpc_plants::case`]). Case names become
//! file names through [`crate::output::names::file_component`] and must stay distinct there.

use crate::output::names;
use crate::output::plot::{self, Series};
use crate::scenario::limits::{family_bytes, Budget, Cap, Limits};
use crate::scenario::single::BoxSpec;
use anyhow::{bail, Context, Result};
use faer::Mat;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::Write;
use stmpc_engine::controller::{Controller, Cost, Mode, OutsidePolicy};
use stmpc_engine::design::{Design, DesignStage, NoProgress, TerminalSpec};
use stmpc_engine::disturbance::{compose_error_sources, Disturbance};
use stmpc_engine::family::FamilySettings;
use stmpc_engine::plant::{ClosedLoop, Policy, Run, RunStatus};
use stmpc_engine::terminal::MrpiSettings;
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::HPolytope;
use stmpc_plants::{Case, Network, NetworkPlant, PmuErrors};

/// An impulsive perturbation of one unit's state at `t = 0`.
///
/// Written `{ bus = 39, delta = -0.4363, omega = 1.5 }`; the array
/// `[39, -0.4363, 1.5]` (bus, Δδ, Δω) is accepted as an alias on input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Impulse {
    /// The unit's bus.
    pub bus: usize,
    /// Δδ, rad.
    pub delta: f64,
    /// Δω, rad/s.
    pub omega: f64,
}

/// Reads an impulse as a table (`{ bus, delta, omega }`) or as the array
/// `[bus, Δδ, Δω]`.
fn impulse_any<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Impulse>, D::Error> {
    struct One(Impulse);
    impl<'de> Deserialize<'de> for One {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            d.deserialize_any(OneVisitor)
        }
    }
    struct OneVisitor;
    impl<'de> serde::de::Visitor<'de> for OneVisitor {
        type Value = One;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a table { bus, delta, omega } or an array [bus, Δδ, Δω]")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut a: A) -> Result<One, A::Error> {
            use serde::de::Error;
            let bus = a
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(0, &self))?;
            let delta = a
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(1, &self))?;
            let omega = a
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(2, &self))?;
            if a.next_element::<serde::de::IgnoredAny>()?.is_some() {
                return Err(A::Error::invalid_length(4, &self));
            }
            Ok(One(Impulse { bus, delta, omega }))
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, a: A) -> Result<One, A::Error> {
            Impulse::deserialize(serde::de::value::MapAccessDeserializer::new(a)).map(One)
        }
    }
    Ok(Vec::<One>::deserialize(d)?
        .into_iter()
        .map(|o| o.0)
        .collect())
}

/// A perturbation case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// Name (file names).
    pub name: String,
    /// Impulsive state perturbations, `{ bus, delta, omega }` each (the older
    /// `[bus, Δδ, Δω]` form is read too).
    #[serde(default, deserialize_with = "impulse_any")]
    pub impulse: Vec<Impulse>,
    /// A bolted three-phase fault at this bus from t = 0 …
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_bus: Option<usize>,
    /// … cleared after this many seconds (no line is tripped).
    #[serde(default)]
    pub t_clear: f64,
}

/// `[network]` of an ieee39 scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct NetworkSpec {
    /// Damping `D_i` (p.u./(rad/s)); one value for all units or one per unit. Default:
    /// the value giving `e^{−(D/M)T_s} = 0.997` for the bus-39 unit (H = 500 s).
    #[serde(default = "default_damping")]
    pub damping: Vec<f64>,
    /// Sampling time.
    #[serde(default = "default_ts")]
    pub T_s: f64,
    /// RK4 step.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Simulated time, seconds.
    #[serde(default = "default_horizon")]
    pub horizon: f64,
    /// `|u_c| ≤ U_c`.
    #[serde(default = "default_uc")]
    pub U_c: f64,
    /// `P̄_s`: the total `|u| = |u_f + u_c|` the source can deliver (reported).
    #[serde(default = "default_uc")]
    pub P_s: f64,
    /// Ξ^{ts}: `|ω| ≤ omega_ts`.
    #[serde(default = "default_omega_ts")]
    pub omega_ts: f64,
    /// State constraints of each ST-MPC, around the equilibrium.
    #[serde(default = "default_x")]
    pub X: BoxSpec,
    /// `|e_Pa| ≤ e_pa` (design and simulation).
    #[serde(default = "default_epa")]
    pub e_pa: f64,
    /// Model error box `D^p` (with `G_p = T_s I`).
    #[serde(default = "default_dp")]
    pub d_p: [f64; 2],
    /// Measurement error box `D^m` (δ, ω).
    #[serde(default)]
    pub d_m: [f64; 2],
    /// mRPI α target.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Largest family.
    #[serde(default = "default_max_sets")]
    pub max_sets: usize,
    /// A family stops when a set has more facets than this (it bounds the family's
    /// memory; the case39 families stay below 100).
    #[serde(default = "default_facet_cap")]
    pub facet_cap: usize,
    /// Competitor gains `(α, β)`.
    #[serde(default = "default_competitor")]
    pub competitor: [f64; 2],
    /// Seed of the error draws.
    #[serde(default)]
    pub seed: u64,
}

fn default_damping() -> Vec<f64> {
    // D = M₃₉·(−ln 0.997)/T_s with M₃₉ = 2·500/(2π·60)
    vec![2.0 * 500.0 / (2.0 * std::f64::consts::PI * 60.0) * -(0.997f64).ln() / 0.2]
}
fn default_ts() -> f64 {
    0.2
}
fn default_dt() -> f64 {
    1e-3
}
fn default_horizon() -> f64 {
    60.0
}
fn default_uc() -> f64 {
    6.0
}
fn default_omega_ts() -> f64 {
    0.8
}
fn default_x() -> BoxSpec {
    BoxSpec {
        lo: vec![-std::f64::consts::PI, -15.0],
        hi: vec![std::f64::consts::PI, 15.0],
    }
}
fn default_epa() -> f64 {
    0.05
}
fn default_dp() -> [f64; 2] {
    [0.01, 0.01]
}
fn default_alpha() -> f64 {
    0.1
}
fn default_max_sets() -> usize {
    219
}
fn default_facet_cap() -> usize {
    1000
}
fn default_competitor() -> [f64; 2] {
    [2.5, 0.8]
}

/// An ieee39 scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ieee39Scenario {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Model and controller settings.
    pub network: NetworkSpec,
    /// Perturbation cases.
    pub cases: Vec<CaseSpec>,
    /// The resource budget.
    #[serde(default)]
    pub limits: Limits,
}

impl Ieee39Scenario {
    /// Parses TOML text, applies the `--limit KEY=VALUE` overrides, validates.
    pub fn from_toml_with(text: &str, overrides: &[String]) -> Result<Self> {
        let mut s: Ieee39Scenario = crate::scenario::parse::from_toml(text)?;
        s.limits.apply_all(overrides)?;
        s.validate()?;
        Ok(s)
    }

    /// Validates every field; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let s = self;
        let n = &s.network;
        let positive = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bail!("network.{name}: {v} must be positive")
            }
        };
        let nonneg = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bail!("network.{name}: {v} must be finite and ≥ 0")
            }
        };
        positive("T_s", n.T_s)?;
        positive("dt", n.dt)?;
        if n.dt > n.T_s {
            bail!("network.dt: {} must not exceed T_s = {}", n.dt, n.T_s);
        }
        positive("horizon", n.horizon)?;
        if n.dt < 1e-7 {
            bail!("network.dt: {} must be at least 1e-7 s", n.dt);
        }
        if n.T_s / n.dt > 1e6 {
            bail!(
                "network.dt: T_s/dt = {:.0} substeps must stay below 10⁶",
                n.T_s / n.dt
            );
        }
        s.limits.cap(
            "network.horizon",
            (n.horizon / n.T_s).round() as u128,
            "steps (horizon / T_s)",
            Cap::Steps,
        )?;
        positive("U_c", n.U_c)?;
        positive("P_s", n.P_s)?;
        positive("omega_ts", n.omega_ts)?;
        if !(n.alpha > 0.0 && n.alpha < 1.0) {
            bail!("network.alpha: {} must lie in (0, 1)", n.alpha);
        }
        if n.max_sets == 0 {
            bail!("network.max_sets: must be at least 1");
        }
        s.limits
            .cap("network.max_sets", n.max_sets as u128, "sets", Cap::Sets)?;
        if n.facet_cap == 0 {
            bail!("network.facet_cap: must be at least 1");
        }
        nonneg("e_pa", n.e_pa)?;
        for (k, v) in n.d_p.iter().enumerate() {
            nonneg(&format!("d_p[{k}]"), *v)?;
        }
        for (k, v) in n.d_m.iter().enumerate() {
            nonneg(&format!("d_m[{k}]"), *v)?;
        }
        if let Some(k) = n.damping.iter().position(|d| !(d.is_finite() && *d >= 0.0)) {
            bail!(
                "network.damping[{k}]: {} must be finite and ≥ 0",
                n.damping[k]
            );
        }
        if n.competitor.iter().any(|v| !v.is_finite()) {
            bail!("network.competitor: gains must be finite");
        }
        n.X.validate("network.X", 2)?;
        let mut files = std::collections::HashMap::new();
        names::check_name("name", &s.name)?;
        for (k, c) in s.cases.iter().enumerate() {
            names::check_name(&format!("cases[{k}].name"), &c.name)?;
            let file = names::file_component(&c.name);
            if let Some(first) = files.insert(file.clone(), k) {
                bail!(
                    "cases[{k}].name: {:?} gives the same file names as cases[{first}] (ieee39_{file}_*)",
                    c.name
                );
            }
            if !(c.t_clear.is_finite() && c.t_clear >= 0.0) {
                bail!("cases[{k}].t_clear: {} must be finite and ≥ 0", c.t_clear);
            }
            if let Some(j) = c
                .impulse
                .iter()
                .position(|i| !(i.delta.is_finite() && i.omega.is_finite()))
            {
                bail!("cases[{k}].impulse[{j}]: perturbations must be finite");
            }
        }
        Ok(())
    }

    /// Refuses network data over `limits.max_buses`, or a run whose estimated memory
    /// (the dense network model, one family per generator, a case's three traces) is
    /// over `limits.max_memory_mb`; nothing has been allocated yet.
    ///
    /// # Errors
    /// The cap or the budget, naming the field.
    pub fn check_budget(&self, case: &Case) -> Result<()> {
        let (n, l) = (&self.network, &self.limits);
        let (nb, ng) = (case.buses(), case.generators());
        l.cap("network data: bus", nb as u128, "buses", Cap::Buses)?;
        let steps = (n.horizon / n.T_s).round() + 1.0;
        let sets = n.max_sets.saturating_add(1);
        let mut b = Budget::new(l);
        b.add(
            "network data: bus",
            format!("{nb} buses (dense admittance matrices and their LU factors)"),
            case.model_bytes(),
        )
        .add(
            "network.max_sets",
            format!(
                "{ng} generator families of up to {sets} sets of {} facets (network.facet_cap)",
                n.facet_cap
            ),
            ng as f64 * family_bytes(sets, n.facet_cap, 2, false),
        )
        .add(
            "network.horizon",
            format!("{steps} steps (horizon / T_s) × {ng} generators × 3 controllers"),
            3.0 * steps * ng as f64 * (2.0 * (40.0 + 8.0) + 16.0),
        );
        Ok(b.check()?)
    }
}

/// Per generator, per controller.
#[derive(Debug, Clone, Serialize)]
pub struct GenResult {
    /// Bus.
    pub bus: usize,
    /// `t_s` (s), None if never within the horizon.
    pub t_s: Option<f64>,
    /// `max |ω|`.
    pub max_omega: f64,
    /// `Σ u² T_s`.
    pub energy: f64,
    /// `max |u|`.
    pub max_u: f64,
    /// `max |u| ≤ P̄_s`.
    pub within_ps: bool,
    /// Largest compensation error `|ε|` seen (ST-MPC and competitor).
    pub max_comp_error: f64,
    /// Steps outside the domain of attraction (ST-MPC only).
    pub outside_doa: usize,
}

/// One case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// The case's impulsive perturbations (`{bus, delta, omega}`).
    pub impulse: Vec<Impulse>,
    /// The faulted bus, if any.
    pub fault_bus: Option<usize>,
    /// `[ST-MPC, competitor, none]`, each per generator.
    pub controllers: Vec<ControllerResult>,
}

/// One controller's results in one case.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerResult {
    /// `ST-MPC`, `[34]` (the seed's reference competitor) or `none`.
    pub controller: String,
    /// Per generator.
    pub generators: Vec<GenResult>,
}

/// One generator's model and family.
#[derive(Debug, Clone, Serialize)]
pub struct GeneratorSummary {
    /// Bus.
    pub bus: usize,
    /// Inertia constant `H`, s.
    pub h: f64,
    /// `M = 2H/ω_s`.
    pub m: f64,
    /// Damping `D`.
    pub d: f64,
    /// `e^{−(D/M)T_s}`: the sampled ω-decay per period.
    pub omega_decay: f64,
    /// `N`: sets of the unit's family.
    pub n_sets: usize,
    /// Time of the unit's family, ms.
    pub family_ms: f64,
}

/// The study's summary.
#[derive(Debug, Clone, Serialize)]
pub struct Ieee39Summary {
    /// Scenario name.
    pub scenario: String,
    /// Per generator: bus, H, M, D, `e^{−(D/M)T_s}`, `N`, family ms.
    pub generators: Vec<GeneratorSummary>,
    /// `max |P_m − P_g|` (p.u.): the reduced network against the power flow.
    pub power_flow_mismatch: f64,
    /// `max |ω̇|` at the equilibrium after 1 s unperturbed.
    pub equilibrium_residual: f64,
    /// Wall time of the ten families (parallel), s.
    pub families_seconds: f64,
    /// Cases.
    pub cases: Vec<CaseResult>,
}

#[derive(Clone, Copy, PartialEq)]
enum Law {
    StMpc,
    Competitor,
    None,
}

/// A unit's design error, prefixed with the generator and the stage (`Ξ` for the RCI
/// condition and the requirements on Ξ, `T⁰`, `family`, or the stage's name).
fn unit_design_error(what: &str, e: EngineError) -> anyhow::Error {
    match e {
        EngineError::Design { stage, error } => {
            let at = match stage {
                DesignStage::RciNecessary | DesignStage::Requirements => "Ξ",
                DesignStage::Terminal => "T⁰",
                DesignStage::Family => "family",
                other => other.name(),
            };
            anyhow::Error::new(*error).context(format!("{what}: {at}"))
        }
        e => anyhow::Error::new(e).context(what.to_string()),
    }
}

/// Designs the ten ST-MPCs.
fn design(net: &Network, s: &NetworkSpec) -> Result<Vec<(Controller, f64)>> {
    (0..net.n())
        .into_par_iter()
        .map(|i| -> Result<(Controller, f64)> {
            let start = std::time::Instant::now();
            let what = format!("generator at bus {}", net.gen_bus[i]);
            let (ac, bc) = net.compensated_unit(i);
            let (a, b) = LtiSystem::discretize(&ac, &bc, s.T_s)?;
            let gp = Mat::<f64>::identity(2, 2) * faer::Scale(s.T_s);
            let z = compose_error_sources(&gp, &s.d_p, &b, &[s.e_pa], &a, &s.d_m)?;
            let x = HPolytope::from_box(&s.X.lo, &s.X.hi)?;
            let u = HPolytope::from_box(&[-s.U_c], &[s.U_c])?;
            let sys =
                LtiSystem::new(a, b, x, u, Disturbance::Zonotope(z))?.with_sampling_time(s.T_s)?;
            let xi = HPolytope::from_box(&[s.X.lo[0], -s.omega_ts], &[s.X.hi[0], s.omega_ts])?;
            let designed = Design::new(sys)
                .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
                .terminal(TerminalSpec::Mrpi(MrpiSettings {
                    alpha_target: s.alpha,
                    ..Default::default()
                }))
                .require(xi)
                .family(FamilySettings {
                    max_sets: s.max_sets,
                    facet_cap: s.facet_cap,
                    ..Default::default()
                })
                .cost(Cost::FASTEST)
                .build(&mut NoProgress)
                .map_err(|e| unit_design_error(&what, e))?;
            let c = designed
                .controller
                .with_outside_policy(OutsidePolicy::SaturatedTerminal);
            Ok((c, 1e3 * start.elapsed().as_secs_f64()))
        })
        .collect()
}

/// The unit controllers of one law on the PMU measurement `y = [δ̂, ω̂, P̂_a]`: each
/// generator applies `u_i = −P̂_a,i + u_c,i` (no input under [`Law::None`]); the record
/// says which units were outside their domain of attraction.
struct Units<'a> {
    law: Law,
    ctrls: &'a [Controller],
    delta_eq: &'a [f64],
    s: &'a NetworkSpec,
}

impl Policy for Units<'_> {
    type Record = Vec<bool>;
    type Error = anyhow::Error;

    fn decide(&mut self, y: &[f64]) -> Result<(Vec<f64>, Vec<bool>)> {
        let n = self.delta_eq.len();
        let (s, mut outside) = (self.s, vec![false; n]);
        let mut u = vec![0.0; n];
        for i in 0..n {
            let dev = [y[i] - self.delta_eq[i], y[n + i]];
            let uc = match self.law {
                Law::StMpc => {
                    let dec = self.ctrls[i].step(&dev)?;
                    outside[i] = matches!(dec.mode, Mode::OutsideGuarantee);
                    dec.u[0]
                }
                Law::Competitor => {
                    (-s.competitor[0] * dev[0] - s.competitor[1] * dev[1]).clamp(-s.U_c, s.U_c)
                }
                Law::None => 0.0,
            };
            u[i] = if self.law == Law::None {
                0.0
            } else {
                -y[2 * n + i] + uc
            };
        }
        Ok((u, outside))
    }
}

/// One law's run of a case and the largest compensation error per generator.
struct Trace {
    run: Run<Vec<bool>>,
    comp_error: Vec<f64>,
}

fn simulate(
    net: &Network,
    s: &NetworkSpec,
    ctrls: &[Controller],
    case: &CaseSpec,
    law: Law,
) -> Result<Trace> {
    let name = names::terminal(&case.name);
    let mut plant = NetworkPlant::new(net, s.T_s, s.dt)?;
    for i in &case.impulse {
        plant
            .perturb(i.bus, i.delta, i.omega)
            .with_context(|| format!("case {name}"))?;
    }
    if let Some(b) = case.fault_bus {
        plant = plant.with_fault(b, case.t_clear)?;
    }
    let errors = PmuErrors {
        delta: s.d_m[0],
        omega: s.d_m[1],
        accelerating_power: s.e_pa,
    };
    let mut plant = plant.with_pmu(errors, s.seed)?;
    let mut units = Units {
        law,
        ctrls,
        delta_eq: &net.delta_eq,
        s,
    };
    let steps = (s.horizon / s.T_s).round() as usize;
    let run = ClosedLoop::new(steps).run(&mut plant, &mut units)?;
    if let RunStatus::Diverged { .. } = run.status {
        bail!(
            "case {name}: the simulation diverged at t = {:.2} s",
            plant.time()
        );
    }
    // ε = P̂_a − P_a(t) is a compensation error only where P̂_a is compensated
    let comp_error = match law {
        Law::None => vec![0.0; net.n()],
        _ => plant.held_measurement_error().to_vec(),
    };
    Ok(Trace { run, comp_error })
}

fn results(net: &Network, s: &NetworkSpec, tr: &Trace) -> Vec<GenResult> {
    let n = net.n();
    let (x, u) = (&tr.run.x, &tr.run.u);
    (0..n)
        .map(|i| {
            let last_out = x.iter().rposition(|x| x[n + i].abs() > s.omega_ts);
            let t_s = match last_out {
                None => Some(0.0),
                Some(k) if k + 1 < x.len() => Some((k + 1) as f64 * s.T_s),
                Some(_) => None,
            };
            let max_u = u.iter().map(|u| u[i].abs()).fold(0.0, f64::max);
            GenResult {
                bus: net.gen_bus[i],
                t_s,
                max_omega: x.iter().map(|x| x[n + i].abs()).fold(0.0, f64::max),
                energy: u.iter().map(|u| u[i] * u[i] * s.T_s).sum(),
                max_u,
                within_ps: max_u <= s.P_s,
                max_comp_error: tr.comp_error[i],
                outside_doa: tr.run.records.iter().filter(|r| r[i]).count(),
            }
        })
        .collect()
}

/// Runs the study on the network data `case` (families in parallel, then every case with
/// the three controllers), writing CSV, JSON and SVG into `out`; the budget is checked
/// before the network is built.
pub fn run(
    s: &Ieee39Scenario,
    case: Case,
    out: &std::path::Path,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<Ieee39Summary> {
    let ns = &s.network;
    s.check_budget(&case)?;
    let net = Network::from_case(&case, &ns.damping)?;
    drop(case);
    let n = net.n();
    let mismatch = net.power_flow_mismatch();
    let mut xe = net.equilibrium();
    net.integrate(
        &mut xe,
        &vec![0.0; n],
        &net.y,
        ns.dt,
        (1.0 / ns.dt) as usize,
    );
    let residual = net.rhs(&xe, &vec![0.0; n], &net.y)[n..]
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    progress("families", 0, 1);
    let start = std::time::Instant::now();
    let (ctrls, ms): (Vec<Controller>, Vec<f64>) = design(&net, ns)?.into_iter().unzip();
    let families_seconds = start.elapsed().as_secs_f64();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut cases = Vec::new();
    for (c, case) in s.cases.iter().enumerate() {
        progress("cases", c, s.cases.len());
        let laws = [
            (Law::StMpc, "ST-MPC"),
            (Law::Competitor, "[34]"),
            (Law::None, "none"),
        ];
        let traces: Vec<Trace> = laws
            .par_iter()
            .map(|(law, _)| simulate(&net, ns, &ctrls, case, *law))
            .collect::<Result<_>>()?;
        write_case(out, &net, ns, case, &traces, &laws.map(|l| l.1))?;
        cases.push(CaseResult {
            name: case.name.clone(),
            impulse: case.impulse.clone(),
            fault_bus: case.fault_bus,
            controllers: laws
                .iter()
                .zip(&traces)
                .map(|((_, name), tr)| ControllerResult {
                    controller: name.to_string(),
                    generators: results(&net, ns, tr),
                })
                .collect(),
        });
    }
    progress("cases", s.cases.len(), s.cases.len());
    let summary = Ieee39Summary {
        scenario: s.name.clone(),
        generators: (0..n)
            .map(|i| GeneratorSummary {
                bus: net.gen_bus[i],
                h: net.h[i],
                m: net.m[i],
                d: net.d[i],
                omega_decay: (-(net.d[i] / net.m[i]) * ns.T_s).exp(),
                n_sets: ctrls[i].family().n(),
                family_ms: ms[i],
            })
            .collect(),
        power_flow_mismatch: mismatch,
        equilibrium_residual: residual,
        families_seconds,
        cases,
    };
    let path = out.join("ieee39_summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(summary)
}

fn write_case(
    out: &std::path::Path,
    net: &Network,
    s: &NetworkSpec,
    case: &CaseSpec,
    traces: &[Trace],
    labels: &[&str; 3],
) -> Result<()> {
    let n = net.n();
    let file = names::file_component(&case.name);
    let path = out.join(format!("ieee39_{file}_timeseries.csv"));
    write_csv(&path, net, s, traces).with_context(|| format!("writing {}", path.display()))?;
    let shown = names::terminal(&case.name);
    let panels: Vec<(String, String, Vec<Series>)> = traces
        .iter()
        .zip(labels)
        .map(|(tr, name)| {
            (
                format!("ω_i(t), {name} — case {shown}"),
                "ω [rad/s]".to_string(),
                (0..n)
                    .map(|i| {
                        Series::new(
                            format!("bus {}", net.gen_bus[i]),
                            tr.run
                                .x
                                .iter()
                                .enumerate()
                                .map(|(k, x)| (k as f64 * s.T_s, x[n + i]))
                                .collect(),
                        )
                    })
                    .collect(),
            )
        })
        .collect();
    plot::panels_zoomed(
        &out.join(format!("ieee39_{file}_omega.svg")),
        "t [s]",
        &panels,
        3.0,
    )
}

fn write_csv(
    path: &std::path::Path,
    net: &Network,
    s: &NetworkSpec,
    traces: &[Trace],
) -> Result<()> {
    let n = net.n();
    let mut csv = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(csv, "t")?;
    for name in ["stmpc", "competitor", "none"] {
        for b in &net.gen_bus {
            write!(csv, ",omega_{b}_{name}")?;
        }
        for b in &net.gen_bus {
            write!(csv, ",u_{b}_{name}")?;
        }
    }
    writeln!(csv)?;
    for k in 0..traces[0].run.x.len() {
        write!(csv, "{}", k as f64 * s.T_s)?;
        for tr in traces {
            for i in 0..n {
                write!(csv, ",{}", tr.run.x[k][n + i])?;
            }
            for i in 0..n {
                match tr.run.u.get(k) {
                    Some(u) => write!(csv, ",{}", u[i])?,
                    None => write!(csv, ",")?,
                }
            }
        }
        writeln!(csv)?;
    }
    csv.flush()?;
    Ok(())
}
