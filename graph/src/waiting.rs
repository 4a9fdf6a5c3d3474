//! [`WaitLedger`]: how long each vehicle waits, and the bound of [`crate::fair`] checked
//! step by step.
//!
//! A vehicle's *wait* is its count of consecutive stopped steps as a requester
//! ([`crate::fleet::Vehicle::stopped_for`]). Under the fair rule the ledger keeps, per
//! vehicle and current wait, the vehicles it yielded to and the steps at which assumption
//! A2 failed ([`Refusal::NoClearMove`]), and checks the two facts the bound rests on:
//! the vehicles yielded to in one wait are distinct, and the wait never exceeds
//! `urgent_after + (vehicles yielded to) + (steps at which A2 failed)`. Either failing is
//! recorded as a [`BoundViolation`] (none is expected: it would be a bug in the rule).

use crate::fair::Refusal;
use crate::fleet::{Fleet, StepReport};
use crate::tm::TmRule;
use serde::Serialize;

/// A step at which assumption A2 failed for a vehicle: none of its moves was clear of
/// the other vehicles' current regions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct AssumptionBreak {
    /// The step.
    pub step: usize,
    /// The vehicle (position in the fleet).
    pub vehicle: usize,
    /// A vehicle whose current region its request meets (position in the fleet).
    pub blocker: usize,
}

/// A step at which the bound's bookkeeping failed (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct BoundViolation {
    /// The step.
    pub step: usize,
    /// The vehicle (position in the fleet).
    pub vehicle: usize,
    /// Its wait after the step.
    pub waited: u64,
    /// `urgent_after + yielded + breaks` at that step.
    pub bound: u64,
}

/// Per-vehicle waits over a run (module docs).
#[derive(Debug, Clone)]
pub struct WaitLedger {
    rule: TmRule,
    urgent_after: u64,
    /// Longest wait per vehicle.
    pub longest: Vec<u64>,
    yielded_to: Vec<Vec<usize>>,
    breaks_in_wait: Vec<u64>,
    /// Every step at which A2 failed, in order.
    pub assumption_breaks: Vec<AssumptionBreak>,
    /// Violations of the bound (expected empty).
    pub violations: Vec<BoundViolation>,
}

impl WaitLedger {
    /// An empty ledger for `fleet` (its rule and `urgent_after`).
    pub fn new(fleet: &Fleet) -> Self {
        let n = fleet.vehicles.len();
        WaitLedger {
            rule: fleet.settings.tm.rule,
            urgent_after: fleet.settings.tm.urgent_after,
            longest: fleet.vehicles.iter().map(|v| v.stopped_for).collect(),
            yielded_to: vec![Vec::new(); n],
            breaks_in_wait: vec![0; n],
            assumption_breaks: Vec::new(),
            violations: Vec::new(),
        }
    }

    /// Records step `step` of `fleet` (called after [`Fleet::step`] returned `rep`).
    pub fn record(&mut self, step: usize, rep: &StepReport, fleet: &Fleet) {
        for (k, v) in fleet.vehicles.iter().enumerate() {
            if v.stopped_for == 0 {
                self.yielded_to[k].clear();
                self.breaks_in_wait[k] = 0;
            }
            self.longest[k] = self.longest[k].max(v.stopped_for);
        }
        for r in &rep.refusals {
            let k = r.vehicle;
            let waited = fleet.vehicles[k].stopped_for;
            match r.refusal {
                Refusal::Yielded { to } => {
                    if self.yielded_to[k].contains(&to) {
                        self.violations.push(BoundViolation {
                            step,
                            vehicle: k,
                            waited,
                            bound: self.bound(k),
                        });
                    }
                    self.yielded_to[k].push(to);
                }
                Refusal::NoClearMove { blocker } => {
                    self.breaks_in_wait[k] += 1;
                    self.assumption_breaks.push(AssumptionBreak {
                        step,
                        vehicle: k,
                        blocker,
                    });
                }
            }
        }
        if self.rule != TmRule::Fair {
            return;
        }
        for (k, v) in fleet.vehicles.iter().enumerate() {
            if v.stopped_for > self.bound(k) {
                self.violations.push(BoundViolation {
                    step,
                    vehicle: k,
                    waited: v.stopped_for,
                    bound: self.bound(k),
                });
            }
        }
    }

    /// `urgent_after + yielded + breaks` for vehicle `k`'s current wait.
    pub fn bound(&self, k: usize) -> u64 {
        self.urgent_after + self.yielded_to[k].len() as u64 + self.breaks_in_wait[k]
    }

    /// The vehicles `k` yielded to in its current wait (positions in the fleet).
    pub fn yielded_to(&self, k: usize) -> &[usize] {
        &self.yielded_to[k]
    }
}
