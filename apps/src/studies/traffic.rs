//! The fleet study (section 4.4): heterogeneous vehicles, local ST-MPC, and the traffic
//! manager stopping the fewest vehicles so that no collision is possible.
//!
//! Each class's family is grown until `Tᴺ ⊇ B_δ ⊕ T⁰` (eq. (60)) *and* until it holds the
//! initial state of each of its vehicles (relative to `r(0)`), with `δ` the largest step
//! of the class's actual waypoints unless the scenario fixes it. The classes are designed
//! in parallel (rayon).

use super::waiting::{summarize, StepCounts, WaitingSummary};
use crate::scenario::dynamics::mat;
use crate::scenario::vehicles::{DisturbanceKind, FleetScenario, StopRule};
use anyhow::{bail, Context, Result};
use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;
use stmpc_engine::controller::Cost;
use stmpc_engine::design::{Design, DesignStage, TerminalSpec};
use stmpc_engine::family::{FamilySettings, FamilyStatus};
use stmpc_engine::lqr::fit_weights;
use stmpc_engine::terminal::MrpiSettings;
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::{Ball, LinearMap};
use stmpc_graph::fleet::{Fleet, FleetSettings, Vehicle, VehicleClass};
use stmpc_graph::selection::StopMethod;
use stmpc_graph::tm::{decide, TmSettings};
use stmpc_graph::waiting::WaitLedger;
use stmpc_graph::GraphError;

/// One designed class, as reported.
#[derive(Debug, Clone, Serialize)]
pub struct ClassSummary {
    /// Class name.
    pub name: String,
    /// `N` (the family is `T⁰ … Tᴺ`).
    pub n: usize,
    /// δ the family was grown for.
    pub delta: f64,
    /// Whether δ was computed from the waypoints (not given).
    pub delta_computed: bool,
    /// Facets of `T⁰` and of `Tᴺ`.
    pub facets: Facets,
    /// Family time, milliseconds.
    pub family_ms: f64,
    /// The terminal gain `K⁰`.
    pub gain: Vec<Vec<f64>>,
}

/// Facet counts of a class's family.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Facets {
    /// Facets of `T⁰`.
    pub terminal: usize,
    /// Facets of `Tᴺ`.
    pub last: usize,
}

/// The smallest pairwise distance of the run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MinDistance {
    /// Distance between the two closest vehicle positions, m.
    pub value: f64,
    /// The step at which it occurred.
    pub step: usize,
}

/// A vehicle the final verification stopped.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct VerificationStop {
    /// The step.
    pub step: usize,
    /// The vehicle's position in `vehicles` (not its id).
    pub vehicle: usize,
}

/// Wall time of one fleet step, µs.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StepTimes {
    /// Median over the steps.
    pub median: f64,
    /// Largest.
    pub max: f64,
}

/// An edge `{i, j}` of the collision graph (positions in `vehicles`).
#[derive(Debug, Clone, Copy, Serialize)]
struct Edge {
    i: usize,
    j: usize,
}

/// Edges as `{"i": …, "j": …}` objects.
fn named_edges<S: serde::Serializer>(edges: &[(usize, usize)], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(edges.iter().map(|&(i, j)| Edge { i, j }))
}

/// One vehicle's run, as reported.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleSummary {
    /// Id.
    pub id: usize,
    /// Class name.
    pub class: String,
    /// Times it was stopped.
    pub stops: u64,
    /// The steps at which it was stopped.
    pub stopped_steps: Vec<usize>,
    /// Its longest run of consecutive stopped steps.
    pub longest_wait: u64,
    /// Switches made (its own waypoints, intermediate points and detours).
    pub switches: usize,
    /// Its own waypoints reached (after `r(0)`).
    pub waypoints_reached: usize,
    /// `l(0)`.
    pub initial_index: usize,
}

/// LQR weights reproducing a published gain.
#[derive(Debug, Clone, Serialize)]
pub struct WeightFit {
    /// `Q` (with the scenario's `R`).
    pub q: Vec<Vec<f64>>,
    /// `max |K(Q) − K_target|`.
    pub gain_error: f64,
}

/// The fleet study's summary.
#[derive(Debug, Clone, Serialize)]
pub struct FleetSummary {
    /// Scenario name.
    pub scenario: String,
    /// Steps simulated.
    pub steps: usize,
    /// Per class.
    pub classes: Vec<ClassSummary>,
    /// Per vehicle.
    pub vehicles: Vec<VehicleSummary>,
    /// Smallest pairwise position distance over the run, and its step (not computed
    /// above 500 vehicles: `value` is then infinite, written as `null`).
    pub min_distance: MinDistance,
    /// The safety distance.
    pub d_min: f64,
    /// Conflicts the final verification removed (vehicles it stopped in addition), with
    /// their steps.
    pub verification_stops: Vec<VerificationStop>,
    /// Waiting, wait-for cycles and progress under the traffic manager's rule.
    pub waiting: WaitingSummary,
    /// Median and max wall time of a fleet step (TM plus all local controllers), µs.
    pub step_us: StepTimes,
    /// Weights reproducing `K_target`, when the scenario gives one.
    pub weight_fit: Option<WeightFit>,
    /// The scenario is the built-in seed fleet (`apps/scenarios/fleet.toml`): only then
    /// does the report print the thesis's numbers and the figures its figure numbers.
    pub thesis_scenario: bool,
}

/// Whether `s` is the built-in seed fleet (its `[limits]` and traffic-manager rule aside).
pub fn is_thesis_scenario(s: &FleetScenario) -> bool {
    FleetScenario::from_toml_with(crate::scenario::FLEET_DEFAULT, &[]).is_ok_and(|mut seed| {
        seed.limits = s.limits;
        seed.fleet.tm_rule = s.fleet.tm_rule;
        seed.fleet.urgent_after = s.fleet.urgent_after;
        seed == *s
    })
}

/// The regions and graph at the first step where the traffic manager stopped someone.
#[derive(Debug, Clone, Serialize)]
pub struct Snapshot {
    /// The step.
    pub step: usize,
    /// Positions.
    pub positions: Vec<[f64; 2]>,
    /// The regions the graph was built from (requested for requesters, current for the
    /// others), as vertex lists.
    pub regions: Vec<Vec<[f64; 2]>>,
    /// Whether each vehicle requested a switch.
    pub requested: Vec<bool>,
    /// Edges of the collision graph (serialised as `{"i": …, "j": …}`).
    #[serde(serialize_with = "named_edges")]
    pub edges: Vec<(usize, usize)>,
    /// Vehicles stopped, in the order the selection stopped them.
    pub stopped: Vec<usize>,
}

/// Everything the run produced.
pub struct FleetRun {
    /// Summary.
    pub summary: FleetSummary,
    /// Positions per step per vehicle.
    pub positions: Vec<Vec<[f64; 2]>>,
    /// `l_i(t)` per step per vehicle.
    pub index: Vec<Vec<usize>>,
    /// Stopped flags per step per vehicle.
    pub stopped: Vec<Vec<bool>>,
    /// The first conflict.
    pub snapshot: Option<Snapshot>,
}

fn system_of(s: &FleetScenario, c: usize) -> Result<LtiSystem> {
    let (m, path) = s.model_of(c);
    let cl = &s.fleet.classes[c];
    let sys = m
        .dynamics
        .system(&path, &cl.U, &cl.D)
        .with_context(|| format!("fleet.classes[{c}] ({})", cl.name))?;
    // a model in discrete form runs at the fleet's sampling time
    Ok(match sys.sampling_time() {
        Some(_) => sys,
        None => sys.with_sampling_time(s.fleet.T_s)?,
    })
}

/// A class's design error, prefixed with the class and the stage (`lqr`, `terminal set`,
/// `family`, or the check that failed, e.g. `requirement T⁰ ⊆ Ξ, K·T⁰ ⊆ U` with Ξ = X).
pub(crate) fn class_design_error(path: &str, e: EngineError) -> anyhow::Error {
    match e {
        EngineError::Design { stage, error } => {
            let what = match stage {
                DesignStage::Gain => "lqr",
                DesignStage::Terminal => "terminal set",
                DesignStage::Family => "family",
                other => other.name(),
            };
            anyhow::Error::new(*error).context(format!("{path}: {what}"))
        }
        e => anyhow::Error::new(e).context(path.to_string()),
    }
}

/// What class `c` is designed from: the engine's builder (LQR, T⁰, the family to
/// eq. (60) and the class's initial states), the ball `B_δ` in its position plane, and
/// the path naming it in errors.
pub struct ClassDesign {
    /// The builder, with `B_δ ⊕ T⁰` added ([`Design::contains_plus_terminal`]).
    pub design: Design,
    /// The state coordinates of the vehicle's position (`B_δ` lies in their plane).
    pub pos: [usize; 2],
    /// δ, the radius of `B_δ`.
    pub delta: f64,
    /// `fleet.classes[c] (name)`, for errors.
    pub path: String,
}

/// The design of class `c` before anything is computed (the service's client submits
/// it, [`crate::serve::fleet_client`]).
///
/// # Errors
/// The class's model, or a vehicle with no equilibrium at `r(0)`.
pub fn class_design(s: &FleetScenario, c: usize) -> Result<ClassDesign> {
    let cl = &s.fleet.classes[c];
    let path = format!("fleet.classes[{c}] ({})", cl.name);
    let (model, _) = s.model_of(c);
    let sys = system_of(s, c)?;
    let n = sys.n();
    let delta = s.delta_of(c);
    let selector = Mat::from_fn(2, n, |i, j| if j == model.pos[i] { 1.0 } else { 0.0 });
    let class_of = s.class_of();
    let mut points = Vec::new();
    for (k, v) in s.fleet.vehicles.iter().enumerate() {
        if class_of[k] != c {
            continue;
        }
        let r0 = v.waypoints.points()[0];
        let (xe, _) = sys
            .equilibrium(&selector, &r0)
            .with_context(|| format!("fleet.vehicles[{k}]: no equilibrium at r(0)"))?;
        points.push(v.x0.iter().zip(&xe).map(|(a, b)| a - b).collect());
    }
    // B_δ in the position plane, embedded in the state space; the family must contain
    // B_δ ⊕ T⁰ (eq. (60)) and the initial states
    let embed = Mat::from_fn(n, 2, |i, j| if i == model.pos[j] { 1.0 } else { 0.0 });
    let ball = LinearMap::new(embed, Ball::new(&[0.0, 0.0], delta)?)?;
    let settings = FamilySettings {
        max_sets: s.fleet.max_sets,
        facet_cap: s.fleet.facet_cap,
        contains_points: points,
        ..Default::default()
    };
    let design = Design::new(sys)
        .lqr(mat(&model.Q), mat(&model.R))
        .terminal(TerminalSpec::Mrpi(MrpiSettings {
            alpha_target: s.fleet.alpha,
            ..Default::default()
        }))
        .family(settings)
        .contains_plus_terminal(Box::new(ball))
        .cost(Cost::FASTEST);
    Ok(ClassDesign {
        design,
        pos: model.pos,
        delta,
        path,
    })
}

/// Designs class `c`: [`class_design`], built here.
fn design_class(s: &FleetScenario, c: usize) -> Result<(VehicleClass, ClassSummary)> {
    let cd = class_design(s, c)?;
    let designed = cd
        .design
        .build()
        .map_err(|e| class_design_error(&cd.path, e))?;
    let family_ms = 1e3 * designed.report.family_seconds;
    class_from(s, c, designed.controller, family_ms)
}

/// Class `c` with its designed controller (computed here or by a server): the check of
/// eq. (60), the summary, the vehicle class.
///
/// # Errors
/// The family does not contain `B_δ ⊕ T⁰` and the initial states (raise
/// `fleet.max_sets` or `fleet.facet_cap`), or the class's controller does not fit its
/// model.
pub fn class_from(
    s: &FleetScenario,
    c: usize,
    ctrl: stmpc_engine::controller::Controller,
    family_ms: f64,
) -> Result<(VehicleClass, ClassSummary)> {
    let cl = &s.fleet.classes[c];
    let path = format!("fleet.classes[{c}] ({})", cl.name);
    let (model, _) = s.model_of(c);
    let delta = s.delta_of(c);
    let fam = ctrl.family();
    if fam.status != FamilyStatus::ContainsTarget {
        let raise = if matches!(fam.status, FamilyStatus::FacetCap { .. }) {
            "fleet.facet_cap"
        } else {
            "fleet.max_sets"
        };
        bail!(
            "{path}: after {} sets ({:?}) the family does not contain B_δ ⊕ T⁰ with δ = {delta:.4} \
             (eq. (60)) and the initial states of its vehicles; raise {raise}, or the \
             input bounds, or shorten the waypoint steps",
            fam.last_index(),
            fam.status
        );
    }
    let k = ctrl.gain();
    let gain = (0..k.nrows())
        .map(|i| (0..k.ncols()).map(|j| k[(i, j)]).collect())
        .collect();
    let summary = ClassSummary {
        name: cl.name.clone(),
        n: fam.last_index(),
        delta,
        delta_computed: cl.delta.is_none(),
        facets: Facets {
            terminal: fam.sets[0].n_rows(),
            last: fam.sets[fam.last_index()].n_rows(),
        },
        family_ms,
        gain,
    };
    let vc = VehicleClass::new(ctrl, model.pos, delta, c)?;
    Ok((vc, summary))
}

fn graph_error(e: GraphError) -> anyhow::Error {
    match e {
        GraphError::OverlappingInitialRegions { a, b, d_min } => anyhow::anyhow!(
            "fleet.vehicles[{a}], fleet.vehicles[{b}]: initial regions (their families up to \
             l(0), eq. (65)) are closer than d_min = {d_min}; move the vehicles apart"
        ),
        GraphError::InitialOutsideDomain { vehicle } => anyhow::anyhow!(
            "fleet.vehicles[{vehicle}].x0: outside the domain of attraction at r(0)"
        ),
        other => anyhow::Error::new(other),
    }
}

/// Designs every class of a scenario in parallel (rayon; the caller's pool).
///
/// # Errors
/// Validation, or the first class that cannot be designed.
pub fn design_classes(s: &FleetScenario) -> Result<Vec<(VehicleClass, ClassSummary)>> {
    s.validate()?;
    (0..s.fleet.classes.len())
        .into_par_iter()
        .map(|c| design_class(s, c))
        .collect()
}

/// The validated fleet of a scenario, with its classes designed.
///
/// # Errors
/// As [`design_classes`], and the fleet-level checks (eq. (65), domains).
pub fn build_fleet(s: &FleetScenario) -> Result<Fleet> {
    let (classes, _): (Vec<_>, Vec<_>) = design_classes(s)?.into_iter().unzip();
    fleet_from(s, classes)
}

fn fleet_from(s: &FleetScenario, classes: Vec<VehicleClass>) -> Result<Fleet> {
    let f = &s.fleet;
    let class_of = s.class_of();
    let vehicles: Vec<Vehicle> = f
        .vehicles
        .iter()
        .enumerate()
        .map(|(k, v)| Vehicle {
            id: v.id,
            class: class_of[k],
            x: v.x0.clone(),
            waypoints: v.waypoints.points(),
            k: 0,
            stopped_for: 0,
            stops: 0,
            inserted: 0,
        })
        .collect();
    let settings = FleetSettings {
        tm: TmSettings {
            d_min: f.d_min,
            method: match f.stop_method {
                StopRule::Greedy => StopMethod::Greedy,
                StopRule::Exact => StopMethod::Exact { cap: 16 },
            },
            rule: f.tm_rule,
            urgent_after: f.urgent_after,
        },
        refine_after: f.refine_after,
        ..Default::default()
    };
    Fleet::new(classes, vehicles, settings).map_err(graph_error)
}

/// Runs the study; `progress(step)` is called per simulated step.
pub fn run(s: &FleetScenario, progress: &(dyn Fn(usize) + Sync)) -> Result<FleetRun> {
    run_designed(s, design_classes(s)?, progress)
}

/// Runs the study with its classes designed already ([`design_classes`], or a server's
/// families through [`class_from`]), in the scenario's class order.
pub fn run_designed(
    s: &FleetScenario,
    designed: Vec<(VehicleClass, ClassSummary)>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<FleetRun> {
    let f = &s.fleet;
    let (classes, class_summaries): (Vec<_>, Vec<_>) = designed.into_iter().unzip();
    let weight_fit = match &f.model.K_target {
        Some(k) => {
            let sys = system_of(s, 0)?;
            let r = f.model.R[0][0];
            let (q, e) =
                fit_weights(sys.a(), sys.b(), &mat(k), r).context("fleet.model.K_target")?;
            Some(WeightFit {
                q: (0..q.nrows())
                    .map(|i| (0..q.ncols()).map(|j| q[(i, j)]).collect())
                    .collect(),
                gain_error: e,
            })
        }
        None => None,
    };
    let class_of = s.class_of();
    let mut fleet = fleet_from(s, classes)?;
    let settings = fleet.settings;
    let sv = fleet.vehicles.len();
    let initial_index: Vec<usize> = fleet
        .reports(&|_| false)
        .map_err(graph_error)?
        .iter()
        .map(|r| r.index)
        .collect();
    let bounds: Vec<(Vec<f64>, Vec<f64>)> = class_of
        .iter()
        .map(|&c| (f.classes[c].D.lo.clone(), f.classes[c].D.hi.clone()))
        .collect();
    let mut rng = StdRng::seed_from_u64(f.rng_seed);
    let pos_of = |fl: &Fleet| -> Vec<[f64; 2]> {
        fl.vehicles
            .iter()
            .map(|v| v.position(fl.classes[v.class].pos))
            .collect()
    };
    let mut positions = vec![pos_of(&fleet)];
    let mut index = vec![initial_index.clone()];
    let mut stopped_flags = vec![vec![false; sv]];
    let mut stopped_steps = vec![Vec::new(); sv];
    let mut verification_stops = Vec::new();
    let mut ledger = WaitLedger::new(&fleet);
    let mut counts = StepCounts::default();
    let mut min_distance = MinDistance {
        value: f64::INFINITY,
        step: 0,
    };
    let mut times = Vec::with_capacity(f.steps);
    let mut snapshot = None;
    let brute_force_distance = sv <= 500;
    for t in 0..f.steps {
        if snapshot.is_none() && sv <= 50 {
            snapshot = conflict_snapshot(&fleet, t, &settings.tm)?;
        }
        let d: Vec<Vec<f64>> = bounds
            .iter()
            .map(|(lo, hi)| {
                lo.iter()
                    .zip(hi)
                    .map(|(&l, &h)| match f.disturbance {
                        DisturbanceKind::Vertex => {
                            if rng.random::<bool>() {
                                h
                            } else {
                                l
                            }
                        }
                        DisturbanceKind::Uniform => l + (h - l) * rng.random::<f64>(),
                    })
                    .collect()
            })
            .collect();
        let start = std::time::Instant::now();
        let rep = fleet
            .step(&|k| d[k].clone(), &|_| false)
            .with_context(|| format!("fleet step {t}"))?;
        times.push(start.elapsed().as_secs_f64() * 1e6);
        let mut flags = vec![false; sv];
        for &k in rep.stopped.iter().chain(&rep.stopped_by_verification) {
            flags[k] = true;
            stopped_steps[k].push(t);
        }
        for &k in &rep.stopped_by_verification {
            verification_stops.push(VerificationStop {
                step: t,
                vehicle: k,
            });
        }
        ledger.record(t, &rep, &fleet);
        counts.wait_cycle_steps += usize::from(!rep.in_wait_cycle.is_empty());
        counts.detours_taken += rep.detoured.len();
        counts.precedence_grants += rep.granted_by_precedence.len();
        counts.yields += rep
            .refusals
            .iter()
            .filter(|r| matches!(r.refusal, stmpc_graph::fair::Refusal::Yielded { .. }))
            .count();
        if brute_force_distance {
            let dmin = fleet.min_pairwise_distance();
            if dmin < min_distance.value {
                min_distance = MinDistance {
                    value: dmin,
                    step: t + 1,
                };
            }
        }
        positions.push(pos_of(&fleet));
        index.push(rep.index.clone());
        stopped_flags.push(flags);
        progress(t + 1);
    }
    times.sort_by(f64::total_cmp);
    let step_us = StepTimes {
        median: times.get(times.len() / 2).copied().unwrap_or(0.0),
        max: times.last().copied().unwrap_or(0.0),
    };
    let vehicles = fleet
        .vehicles
        .iter()
        .enumerate()
        .map(|(k, v)| VehicleSummary {
            id: v.id,
            class: f.classes[v.class].name.clone(),
            stops: v.stops,
            stopped_steps: stopped_steps[k].clone(),
            longest_wait: ledger.longest[k],
            switches: v.k,
            waypoints_reached: v.k.saturating_sub(v.inserted),
            initial_index: initial_index[k],
        })
        .collect();
    Ok(FleetRun {
        summary: FleetSummary {
            scenario: s.name.clone(),
            steps: f.steps,
            classes: class_summaries,
            vehicles,
            min_distance,
            d_min: f.d_min,
            verification_stops,
            waiting: summarize(&fleet, &ledger, counts, f.steps),
            step_us,
            weight_fit,
            thesis_scenario: is_thesis_scenario(s),
        },
        positions,
        index,
        stopped: stopped_flags,
        snapshot,
    })
}

/// The collision graph of step `t` if the traffic manager stops someone there.
fn conflict_snapshot(fleet: &Fleet, t: usize, tm: &TmSettings) -> Result<Option<Snapshot>> {
    let vr = fleet.reports(&|_| false).map_err(graph_error)?;
    if vr.iter().all(|r| r.request.is_none()) {
        return Ok(None);
    }
    let reports: Vec<_> = vr.iter().map(|r| r.report.clone()).collect();
    let dec = decide(&reports, tm)?;
    if dec.stopped_by_selection.is_empty() {
        return Ok(None);
    }
    let edges = dec
        .graph
        .edge_indices()
        .filter_map(|e| dec.graph.edge_endpoints(e))
        .map(|(a, b)| (dec.graph[a], dec.graph[b]))
        .collect();
    Ok(Some(Snapshot {
        step: t,
        positions: fleet
            .vehicles
            .iter()
            .map(|v| v.position(fleet.classes[v.class].pos))
            .collect(),
        regions: reports
            .iter()
            .map(|r| r.requested.as_ref().unwrap_or(&r.current).vertices())
            .collect(),
        requested: reports.iter().map(|r| r.requested.is_some()).collect(),
        edges,
        stopped: dec.stopped_by_selection.clone(),
    }))
}
