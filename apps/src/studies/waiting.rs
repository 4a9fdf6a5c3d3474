//! How long the vehicles of a fleet run waited, and how far they got: the numbers by
//! which the traffic manager's rules are compared ([`WaitingSummary`]).
//!
//! A vehicle's *wait* is a run of consecutive steps at which it requested its next
//! waypoint and was stopped; its *longest wait* is the longest such run. *Waypoints
//! reached* counts the vehicle's own waypoints, not the intermediate points and detours
//! inserted on the way.

use serde::Serialize;
use stmpc_graph::fleet::Fleet;
use stmpc_graph::tm::TmRule;
use stmpc_graph::waiting::WaitLedger;

/// A vehicle waiting more than this many consecutive steps is counted in
/// [`WaitingSummary::vehicles_waiting_over_50_steps`].
pub const LONG_WAIT_STEPS: u64 = 50;

/// The fraction of steps with a wait-for cycle above which a run is reported as mostly
/// in wait-for cycles ([`WaitingSummary::mostly_in_wait_cycles`], and a warning on
/// stderr).
pub const WAIT_CYCLE_FRACTION: f64 = 0.5;

/// How many assumption breaks a summary lists (all are counted).
pub const LISTED_BREAKS: usize = 20;

/// p50, p99 and max over the vehicles (nearest rank).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantiles {
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// Largest.
    pub max: u64,
}

impl Quantiles {
    /// Of `v` (all zero when empty).
    pub fn of(v: &[u64]) -> Self {
        let mut s = v.to_vec();
        s.sort_unstable();
        let at = |q: f64| {
            s.get(((s.len().max(1) - 1) as f64 * q).round() as usize)
                .copied()
                .unwrap_or(0)
        };
        Quantiles {
            p50: at(0.5),
            p99: at(0.99),
            max: s.last().copied().unwrap_or(0),
        }
    }
}

/// Median (the upper one of an even count) and minimum over the vehicles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MedianMin {
    /// Median.
    pub median: f64,
    /// Smallest.
    pub min: f64,
}

impl MedianMin {
    /// Of `v` (zero when empty).
    pub fn of(v: &[f64]) -> Self {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        MedianMin {
            median: s.get(s.len() / 2).copied().unwrap_or(0.0),
            min: s.first().copied().unwrap_or(0.0),
        }
    }
}

/// A step at which a vehicle's bound assumption failed (no move clear of the others'
/// current regions), by vehicle id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct BreakAt {
    /// The step.
    pub step: usize,
    /// The vehicle's id.
    pub vehicle: usize,
    /// The id of a vehicle whose current region its request met.
    pub blocker: usize,
}

/// What the traffic manager's rule did to waiting and progress in one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaitingSummary {
    /// The rule.
    pub tm_rule: TmRule,
    /// The fair rule's `urgent_after`.
    pub urgent_after: u64,
    /// Longest wait per vehicle, steps: p50, p99, max over the vehicles.
    pub longest_wait_steps: Quantiles,
    /// Ids of the vehicles that waited more than [`LONG_WAIT_STEPS`] steps in a row.
    pub vehicles_waiting_over_50_steps: Vec<usize>,
    /// Steps with a wait-for cycle (stopped vehicles each waiting on the current region
    /// of the next).
    pub wait_cycle_steps: usize,
    /// `wait_cycle_steps / steps`.
    pub wait_cycle_fraction: f64,
    /// `wait_cycle_fraction` above [`WAIT_CYCLE_FRACTION`]: the fleet mostly waits.
    pub mostly_in_wait_cycles: bool,
    /// Own waypoints reached per vehicle: median and min.
    pub waypoints_reached: MedianMin,
    /// Own waypoints reached per vehicle per step (throughput): median and min.
    pub waypoints_per_step: MedianMin,
    /// Switches to a detour waypoint (fair rule).
    pub detours_taken: usize,
    /// Grants by precedence to urgent vehicles (fair rule).
    pub precedence_grants: usize,
    /// Steps at which an urgent vehicle yielded to one ranked above it (fair rule).
    pub yields: usize,
    /// Steps at which an urgent vehicle had no move clear of the others' current regions
    /// (the bound's assumption A2 failed; fair rule).
    pub assumption_breaks: usize,
    /// The first [`LISTED_BREAKS`] of them.
    pub first_assumption_breaks: Vec<BreakAt>,
    /// Steps at which the bound's bookkeeping failed (expected 0).
    pub bound_violations: usize,
}

/// The counts a run gathers step by step besides the ledger.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepCounts {
    /// Steps with a wait-for cycle.
    pub wait_cycle_steps: usize,
    /// Detours taken.
    pub detours_taken: usize,
    /// Grants by precedence.
    pub precedence_grants: usize,
    /// Yields.
    pub yields: usize,
}

/// The summary of a run of `steps` steps that ended in `fleet`.
pub fn summarize(
    fleet: &Fleet,
    ledger: &WaitLedger,
    counts: StepCounts,
    steps: usize,
) -> WaitingSummary {
    let reached: Vec<f64> = fleet
        .vehicles
        .iter()
        .map(|v| v.k.saturating_sub(v.inserted) as f64)
        .collect();
    let per_step: Vec<f64> = reached.iter().map(|r| r / steps.max(1) as f64).collect();
    let fraction = counts.wait_cycle_steps as f64 / steps.max(1) as f64;
    let id = |k: usize| fleet.vehicles[k].id;
    WaitingSummary {
        tm_rule: fleet.settings.tm.rule,
        urgent_after: fleet.settings.tm.urgent_after,
        longest_wait_steps: Quantiles::of(&ledger.longest),
        vehicles_waiting_over_50_steps: (0..fleet.vehicles.len())
            .filter(|&k| ledger.longest[k] > LONG_WAIT_STEPS)
            .map(id)
            .collect(),
        wait_cycle_steps: counts.wait_cycle_steps,
        wait_cycle_fraction: fraction,
        mostly_in_wait_cycles: fraction > WAIT_CYCLE_FRACTION,
        waypoints_reached: MedianMin::of(&reached),
        waypoints_per_step: MedianMin::of(&per_step),
        detours_taken: counts.detours_taken,
        precedence_grants: counts.precedence_grants,
        yields: counts.yields,
        assumption_breaks: ledger.assumption_breaks.len(),
        first_assumption_breaks: ledger
            .assumption_breaks
            .iter()
            .take(LISTED_BREAKS)
            .map(|b| BreakAt {
                step: b.step,
                vehicle: id(b.vehicle),
                blocker: id(b.blocker),
            })
            .collect(),
        bound_violations: ledger.violations.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_and_medians_by_nearest_rank() {
        let q = Quantiles::of(&(1..=100).collect::<Vec<u64>>());
        assert_eq!((q.p50, q.p99, q.max), (51, 99, 100));
        assert_eq!(Quantiles::of(&[]).max, 0);
        let m = MedianMin::of(&[3.0, 1.0, 2.0, 4.0]);
        assert_eq!((m.median, m.min), (3.0, 1.0));
    }
}
