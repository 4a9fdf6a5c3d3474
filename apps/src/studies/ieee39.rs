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
//! The scenario is [`crate::scenario::network`]; its budget is checked before the network
//! is built, and the network data is validated and must be a solved power flow
//! ([`stmpc_plants::case`]). The files are written by [`crate::output::ieee39_files`].

use crate::output::{ieee39_files, names};
use crate::scenario::network::{CaseSpec, Ieee39Scenario, Impulse, NetworkSpec};
use anyhow::{bail, Context, Result};
use faer::Mat;
use rayon::prelude::*;
use serde::Serialize;
use stmpc_engine::controller::{Controller, Cost, Mode, OutsidePolicy};
use stmpc_engine::design::{Design, DesignStage, TerminalSpec};
use stmpc_engine::disturbance::{compose_error_sources, Disturbance};
use stmpc_engine::family::FamilySettings;
use stmpc_engine::plant::{ClosedLoop, Policy, Run, RunStatus};
use stmpc_engine::terminal::MrpiSettings;
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::HPolytope;
use stmpc_plants::{Case, Network, NetworkPlant, PmuErrors};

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
                .build()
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
        let runs: Vec<(&str, &Run<Vec<bool>>)> = laws
            .iter()
            .zip(&traces)
            .map(|(l, tr)| (l.1, &tr.run))
            .collect();
        ieee39_files::write_case(out, &net, ns.T_s, &case.name, &runs)?;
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
    ieee39_files::write_summary(out, &summary)?;
    Ok(summary)
}
