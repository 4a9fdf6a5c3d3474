//! The waiting study of `stmpc scale tm`: random fleets (as `stmpc fleet --random S
//! --classes K --rng-seed N` builds them) run under the fair rule and under the thesis's,
//! with the same classes, waypoints and disturbances; per rule the longest wait per
//! vehicle (p50, p99, max), the vehicles that waited more than 50 steps in a row, the
//! steps with a wait-for cycle, and the throughput (own waypoints per vehicle per step).

use super::csv;
use crate::output::waiting_figure;
use crate::studies::waiting::{MedianMin, Quantiles};
use anyhow::Result;
use serde::Serialize;
use std::path::Path;
use stmpc_graph::tm::TmRule;

/// A random fleet of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct FleetCase {
    /// Vehicles.
    pub vehicles: usize,
    /// Classes.
    pub classes: usize,
    /// RNG seed of the fleet.
    pub rng_seed: u64,
}

/// The fleets of the study: the 60 and 200 vehicles, and 1,000.
pub const CASES: [FleetCase; 3] = [
    FleetCase {
        vehicles: 60,
        classes: 6,
        rng_seed: 77,
    },
    FleetCase {
        vehicles: 200,
        classes: 10,
        rng_seed: 78,
    },
    FleetCase {
        vehicles: 1000,
        classes: 20,
        rng_seed: 79,
    },
];

/// One rule on one fleet.
#[derive(Debug, Clone, Serialize)]
pub struct RuleWaiting {
    /// The rule.
    pub rule: TmRule,
    /// Longest wait per vehicle, steps.
    pub longest_wait_steps: Quantiles,
    /// Vehicles that waited more than 50 steps in a row.
    pub vehicles_waiting_over_50_steps: usize,
    /// Steps with a wait-for cycle.
    pub wait_cycle_steps: usize,
    /// `wait_cycle_steps / steps`.
    pub wait_cycle_fraction: f64,
    /// Own waypoints reached per vehicle per step: median and min.
    pub waypoints_per_step: MedianMin,
    /// Detours taken.
    pub detours_taken: usize,
    /// Steps at which the bound's assumption failed for a vehicle.
    pub assumption_breaks: usize,
    /// Steps at which the bound's bookkeeping failed (expected 0).
    pub bound_violations: usize,
    /// Smallest distance between two vehicles over the run, m (not computed above 500
    /// vehicles: `null`).
    pub min_distance: Option<f64>,
    /// Median wall time of a fleet step (TM and every local controller), µs.
    pub fleet_step_us: f64,
}

/// One fleet under both rules.
#[derive(Debug, Clone, Serialize)]
pub struct WaitingPoint {
    /// The fleet.
    pub fleet: FleetCase,
    /// Steps simulated.
    pub steps: usize,
    /// The fair rule, then the thesis's.
    pub rules: Vec<RuleWaiting>,
}

/// Runs `cases` for `steps` steps under both rules within `limits`; writes
/// `tm_waiting.csv` and `tm_waiting.svg` (+ PNG) into `out`.
pub fn waiting(
    out: &Path,
    cases: &[FleetCase],
    steps: usize,
    limits: &crate::scenario::limits::Limits,
) -> Result<Vec<WaitingPoint>> {
    let mut points = Vec::new();
    let mut curves = Vec::new();
    for &case in cases {
        let mut sc = crate::scenario::random_fleet::random_fleet(
            case.vehicles,
            case.classes,
            400,
            steps,
            case.rng_seed,
            25.0,
        );
        sc.limits = *limits;
        let mut rules = Vec::new();
        for rule in [TmRule::Fair, TmRule::Seed] {
            sc.fleet.tm_rule = rule;
            let run = crate::studies::traffic::run(&sc, &|_| {})?;
            let (w, r) = (&run.summary.waiting, &run.summary);
            curves.push((
                format!("S = {}, rule {}", case.vehicles, rule.name()),
                r.vehicles
                    .iter()
                    .map(|v| v.longest_wait)
                    .collect::<Vec<_>>(),
            ));
            rules.push(RuleWaiting {
                rule,
                longest_wait_steps: w.longest_wait_steps,
                vehicles_waiting_over_50_steps: w.vehicles_waiting_over_50_steps.len(),
                wait_cycle_steps: w.wait_cycle_steps,
                wait_cycle_fraction: w.wait_cycle_fraction,
                waypoints_per_step: w.waypoints_per_step,
                detours_taken: w.detours_taken,
                assumption_breaks: w.assumption_breaks,
                bound_violations: w.bound_violations,
                min_distance: Some(r.min_distance.value).filter(|d| d.is_finite()),
                fleet_step_us: r.step_us.median,
            });
        }
        points.push(WaitingPoint {
            fleet: case,
            steps,
            rules,
        });
    }
    write_csv(out, &points)?;
    waiting_figure::write_series(
        &out.join("tm_waiting.svg"),
        &format!("longest wait per vehicle, random fleets, {steps} steps"),
        &curves,
    )?;
    Ok(points)
}

fn write_csv(out: &Path, points: &[WaitingPoint]) -> Result<()> {
    let rows: Vec<Vec<String>> = points
        .iter()
        .flat_map(|p| {
            p.rules.iter().map(|r| {
                vec![
                    p.fleet.vehicles.to_string(),
                    p.fleet.classes.to_string(),
                    p.fleet.rng_seed.to_string(),
                    r.rule.name().to_string(),
                    r.longest_wait_steps.p50.to_string(),
                    r.longest_wait_steps.p99.to_string(),
                    r.longest_wait_steps.max.to_string(),
                    r.vehicles_waiting_over_50_steps.to_string(),
                    r.wait_cycle_steps.to_string(),
                    format!("{:.4}", r.waypoints_per_step.median),
                    format!("{:.4}", r.waypoints_per_step.min),
                    r.detours_taken.to_string(),
                    r.assumption_breaks.to_string(),
                ]
            })
        })
        .collect();
    csv(
        &out.join("tm_waiting.csv"),
        "vehicles,classes,rng_seed,rule,wait_p50,wait_p99,wait_max,over_50_steps,wait_cycle_steps,throughput_median,throughput_min,detours,assumption_breaks",
        &rows,
    )
}
