//! The fair rule ([`crate::tm::TmRule::Fair`]): precedence by waiting time, and detours,
//! so that no vehicle waits without bound.
//!
//! A requester's *moves* are its request and, when the fleet offers them, its detours
//! ([`crate::tm::Report::alternatives`]: shorter steps, side-steps, a step back; see
//! [`crate::detour`]). A move is *clear* when its region conflicts with no region that
//! may still be occupied after the step: the current region of every vehicle not yet
//! granted precedence, and the chosen region of every vehicle that goes. A requester is
//! *urgent* once it has waited `urgent_after` steps; urgent requesters are *ranked* by
//! waiting time, longest first, then by id.
//!
//! 1. **Precedence.** In rank order, each urgent requester takes its first clear move
//!    and is committed to it. Committed vehicles are never stopped later: the selection
//!    sees them as keepers of their chosen regions, and the verification stops any other
//!    vehicle first (it never has to stop one: a committed region is clear of every
//!    region the others can end in).
//! 2. **Selection** ([`crate::selection`], the scenario's P1–P3 or exact minimum) among
//!    the other requesters, as under the thesis's rule.
//! 3. **Detours.** Every requester still stopped takes, in rank order, its first clear
//!    move, if it has one (clear here also of the current regions of the vehicles the
//!    selection let go, so the result does not depend on what verification does).
//! 4. **Verification** of the whole decision, as under the thesis's rule.
//!
//! # The bound
//!
//! Assume (A1) every report arrives while a vehicle waits, and (A2) at every step at
//! which a vehicle `i` is urgent, one of its moves conflicts with no other vehicle's
//! current region. Then `i` waits at most `urgent_after + mᵢ` consecutive steps, where
//! `mᵢ` is the number of vehicles that were already waiting, ranked above `i`, when `i`
//! became urgent, and whose moves can reach `i`'s (they are stationary while they wait,
//! so `mᵢ` is at most the number of disjoint terminal regions that fit around `i`'s
//! waypoint).
//!
//! *Proof.* While `waited < urgent_after`, `i` waits at most `urgent_after` steps. At an
//! urgent step at which `i` is refused, (A2) gives a move `c` clear of all current
//! regions; `c` was not clear in step 1, so a vehicle `j` committed before `i` in that
//! step — ranked above `i` — chose a region conflicting with `c`. `j` goes, its waiting
//! time restarts at 0, and from then on it stays below `i`'s, which grows by one per step
//! (A1): `j` is never ranked above `i` again during this wait. So each urgent refusal
//! names a different vehicle, one that was ranked above `i` — hence waiting already —
//! when `i` became urgent: at most `mᵢ` refusals. ∎
//!
//! When (A2) fails, the decision reports the vehicle ([`Refusal::NoClearMove`], with a
//! vehicle whose current region its request meets), and the bound grows by one step per
//! such report; a refusal under (A2) is reported as [`Refusal::Yielded`], naming the
//! vehicle ranked above. Stopping stays safe in every case: verification is unchanged.

use crate::region::{conflict, Region};
use crate::spatial::{cell_size, RegionGrid};
use crate::tm::Report;
use serde::Serialize;

/// Why an urgent requester was refused (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Refusal {
    /// A move clear of every other vehicle's current region exists, but `to` (report
    /// index), ranked above, took a region conflicting with it.
    Yielded {
        /// The vehicle that went first.
        to: usize,
    },
    /// None of its moves is clear of the other vehicles' current regions (assumption A2
    /// fails); `blocker` (report index) is a vehicle whose current region its request
    /// meets.
    NoClearMove {
        /// A vehicle in the way.
        blocker: usize,
    },
}

/// An urgent requester that was refused, and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct UrgentRefusal {
    /// Report index.
    pub vehicle: usize,
    /// Why.
    pub refusal: Refusal,
}

/// What the fair rule decided before the selection: who goes by precedence, by which
/// move.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    /// Granted by precedence (step 1), never stopped afterwards.
    pub committed: Vec<bool>,
    /// The move of each vehicle that goes: `None` for its request, `Some(m)` for
    /// `alternatives[m]`.
    pub choice: Vec<Option<usize>>,
    /// Urgent requesters refused in step 1.
    pub refusals: Vec<UrgentRefusal>,
}

/// A requester's moves in preference order: `(None, request)`, then `(Some(m),
/// alternatives[m])`.
fn moves(r: &Report) -> impl Iterator<Item = (Option<usize>, &Region)> {
    r.requested
        .iter()
        .map(|q| (None, q))
        .chain(r.alternatives.iter().enumerate().map(|(m, a)| (Some(m), a)))
}

/// The region of move `choice` of `r`.
pub(crate) fn chosen(r: &Report, choice: Option<usize>) -> Option<&Region> {
    match choice {
        None => r.requested.as_ref(),
        Some(m) => r.alternatives.get(m),
    }
}

/// Requesters ranked for precedence: waiting time, longest first, then id.
pub(crate) fn ranked(reports: &[Report], keep: impl Fn(usize) -> bool) -> Vec<usize> {
    let mut order: Vec<usize> = (0..reports.len())
        .filter(|&k| reports[k].requested.is_some() && keep(k))
        .collect();
    order.sort_by(|&a, &b| {
        reports[b]
            .waited
            .cmp(&reports[a].waited)
            .then(reports[a].id.cmp(&reports[b].id))
    });
    order
}

/// The regions that may still be occupied after the step, for clearance tests.
pub(crate) struct Occupancy<'a> {
    /// Every vehicle's current region.
    pub current: RegionGrid<'a>,
    /// The chosen region of every vehicle that goes.
    pub targets: RegionGrid<'a>,
    /// Vehicles whose current region no longer counts (committed: they certainly move).
    pub vacated: Vec<bool>,
    /// The safety distance.
    pub d_min: f64,
}

impl<'a> Occupancy<'a> {
    pub fn new(reports: &'a [Report], d_min: f64) -> Self {
        let all: Vec<&Region> = reports.iter().map(|r| &r.current).collect();
        let cell = cell_size(&all, d_min);
        let mut current = RegionGrid::new(cell, d_min, all.len());
        for (k, r) in all.iter().enumerate() {
            current.insert(k, r);
        }
        let goers = reports.iter().filter(|r| r.requested.is_some()).count();
        Occupancy {
            targets: RegionGrid::new(cell, d_min, goers),
            current,
            vacated: vec![false; reports.len()],
            d_min,
        }
    }

    /// A vehicle other than `me` whose current region (vacated ones skipped unless
    /// `all_current`) conflicts with `c`.
    fn current_conflict(&self, me: usize, c: &Region, all_current: bool) -> Option<usize> {
        let mut found = None;
        self.current.any_near(c, &mut |j, r| {
            let hit = j != me && (all_current || !self.vacated[j]) && conflict(c, r, self.d_min);
            if hit {
                found = Some(j);
            }
            hit
        });
        found
    }

    /// A vehicle other than `me` that goes into a region conflicting with `c`.
    fn target_conflict(&self, me: usize, c: &Region) -> Option<usize> {
        let mut found = None;
        self.targets.any_near(c, &mut |j, r| {
            let hit = j != me && conflict(c, r, self.d_min);
            if hit {
                found = Some(j);
            }
            hit
        });
        found
    }

    /// Whether `c`, a move of `me`, is clear (module docs).
    pub fn clear(&self, me: usize, c: &Region) -> bool {
        self.current_conflict(me, c, false).is_none() && self.target_conflict(me, c).is_none()
    }

    /// Records that `k` goes into `region`.
    pub fn goes(&mut self, k: usize, region: &'a Region) {
        self.targets.insert(k, region);
    }
}

/// Step 1 (module docs): the urgent requesters in rank order, each committed to its
/// first clear move, or refused with its reason.
pub(crate) fn precedence<'a>(
    reports: &'a [Report],
    urgent_after: u64,
    occ: &mut Occupancy<'a>,
) -> Plan {
    let n = reports.len();
    let mut plan = Plan {
        committed: vec![false; n],
        choice: vec![None; n],
        refusals: Vec::new(),
    };
    for i in ranked(reports, |k| reports[k].waited >= urgent_after) {
        let pick = moves(&reports[i]).find(|(_, c)| occ.clear(i, c));
        if let Some((m, c)) = pick {
            plan.committed[i] = true;
            plan.choice[i] = m;
            occ.vacated[i] = true;
            occ.goes(i, c);
            continue;
        }
        let refusal = refusal_of(reports, i, occ);
        plan.refusals.push(UrgentRefusal {
            vehicle: i,
            refusal,
        });
    }
    plan
}

/// Why no move of `i` was clear: a move clear of every current region that a committed
/// vehicle's region meets ([`Refusal::Yielded`]), else the vehicle whose current region
/// the request meets ([`Refusal::NoClearMove`]).
fn refusal_of(reports: &[Report], i: usize, occ: &Occupancy<'_>) -> Refusal {
    for (_, c) in moves(&reports[i]) {
        if occ.current_conflict(i, c, true).is_none() {
            if let Some(to) = occ.target_conflict(i, c) {
                return Refusal::Yielded { to };
            }
        }
    }
    let blocker = moves(&reports[i])
        .find_map(|(_, c)| occ.current_conflict(i, c, true))
        .unwrap_or(i);
    Refusal::NoClearMove { blocker }
}

/// Step 3 (module docs): every requester still stopped (and not refused in step 1), in
/// rank order, takes its first clear move. `go` and `choice` are updated.
pub(crate) fn detours<'a>(
    reports: &'a [Report],
    go: &mut [bool],
    choice: &mut [Option<usize>],
    refused: &[bool],
    occ: &mut Occupancy<'a>,
) {
    for (k, r) in reports.iter().enumerate() {
        if go[k] && !occ.vacated[k] {
            if let Some(c) = chosen(r, choice[k]) {
                occ.goes(k, c);
            }
        }
    }
    for i in ranked(reports, |k| !go[k] && !refused[k]) {
        if let Some((m, c)) = moves(&reports[i]).find(|(_, c)| occ.clear(i, c)) {
            go[i] = true;
            choice[i] = m;
            occ.goes(i, c);
        }
    }
}
