//! The traffic manager's step (section 4.3.2, steps 1–9 of the TM algorithm), with the
//! final decision always verified.
//!
//! Input: one [`Report`] per vehicle — its current region (`T^{max(l−1,0)}(r)`) and,
//! for a requester (a vehicle in its terminal region asking to switch), its requested
//! region `T^{max(l'−1,0)}(r̄)` with `l'` its index in the family at the next waypoint,
//! and the regions of the detours it may take instead ([`Report::alternatives`]).
//! A lost or late report is passed as `requested = None`: the vehicle keeps its current
//! region and gets no Go (fail-safe).
//!
//! 1. The graph of eq. (62): an edge `(i, j)` when `i` requests and the regions at the
//!    requested waypoints `r̄` conflict.
//! 2. Stop selection ([`crate::selection`]): the thesis's P1–P3 or the exact minimum.
//!    Under [`TmRule::Fair`] (the default) the urgent requesters are granted first and
//!    stopped requesters may take a detour ([`crate::fair`], which states the bound on
//!    waiting and its assumptions); under [`TmRule::Seed`] the selection alone decides.
//! 3. **Verification** (closing the thesis's hole): the actual next regions — the chosen
//!    ones for vehicles that go, current for the rest — must be pairwise farther apart
//!    than `d_min`. While a conflict remains, the go-vehicle involved in most conflicts
//!    is stopped (vehicles granted by precedence last). Stopping every requester is
//!    always safe (the regions of a step without switches are nested in the previous
//!    step's verified regions), so this terminates with a safe decision; the result
//!    lists what verification had to add.

use crate::collision::{conflicting_pairs, to_graph, PhaseCounts};
use crate::fair::{self, Occupancy, UrgentRefusal};
use crate::region::Region;
use crate::selection::{exact_minimum, greedy_highest_degree, StopMethod, StopProblem};
use crate::{GraphError, Result};
use petgraph::graph::UnGraph;
use serde::{Deserialize, Serialize};

/// What one vehicle tells the traffic manager.
#[derive(Debug, Clone)]
pub struct Report {
    /// Vehicle id.
    pub id: usize,
    /// Its region if it keeps its waypoint.
    pub current: Region,
    /// Its region if it switches (requesters only).
    pub requested: Option<Region>,
    /// The regions of the detours it may take instead of its request, in preference
    /// order (requesters only; used by [`TmRule::Fair`], see [`crate::detour`]).
    pub alternatives: Vec<Region>,
    /// Consecutive steps it has been stopped (aging).
    pub waited: u64,
}

/// Which rule decides who goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TmRule {
    /// The thesis's: the selection ([`StopMethod`]) alone, then verification.
    Seed,
    /// Precedence for the vehicles that waited longest, the selection, detours, then
    /// verification: bounded waiting ([`crate::fair`]).
    #[default]
    Fair,
}

impl TmRule {
    /// The rule's name in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TmRule::Seed => "seed",
            TmRule::Fair => "fair",
        }
    }
}

/// Traffic-manager settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TmSettings {
    /// Safety distance `d_min ≥ 0` (0 reproduces the thesis's `‖pᵢ − pⱼ‖ > 0`).
    pub d_min: f64,
    /// Selection rule.
    pub method: StopMethod,
    /// Who decides (default: [`TmRule::Fair`]).
    pub rule: TmRule,
    /// Under [`TmRule::Fair`], a requester that has waited this many steps is urgent and
    /// decided first (default 2; 0 ranks every requester, leaving nothing to the
    /// selection).
    pub urgent_after: u64,
}

impl Default for TmSettings {
    fn default() -> Self {
        TmSettings {
            d_min: 0.0,
            method: StopMethod::default(),
            rule: TmRule::default(),
            urgent_after: 2,
        }
    }
}

impl TmSettings {
    /// Validates the settings.
    pub fn validate(&self) -> Result<()> {
        if !(self.d_min.is_finite() && self.d_min >= 0.0) {
            return Err(GraphError::InvalidSetting {
                what: "tm.d_min",
                value: self.d_min,
                reason: "must be finite and ≥ 0",
            });
        }
        Ok(())
    }
}

/// The traffic manager's decision for one step.
#[derive(Debug, Clone)]
pub struct TmDecision {
    /// `go[k]` for report `k` (always `false` for non-requesters).
    pub go: Vec<bool>,
    /// For a vehicle that goes: `None` when it takes its request, `Some(m)` when it takes
    /// `alternatives[m]`.
    pub alternative: Vec<Option<usize>>,
    /// Urgent requesters granted by precedence (report indices, rank order).
    pub granted_by_precedence: Vec<usize>,
    /// Urgent requesters that stay, and why ([`TmRule::Fair`]).
    pub refusals: Vec<UrgentRefusal>,
    /// Requesters stopped by the selection rule (report indices).
    pub stopped_by_selection: Vec<usize>,
    /// Requesters verification had to stop in addition (report indices).
    pub stopped_by_verification: Vec<usize>,
    /// The graph of eq. (62) (node `k` = report `k`; vehicles granted by precedence enter
    /// it as keepers of their chosen regions).
    pub graph: UnGraph<usize, ()>,
    /// Work of the eq. (62) graph build.
    pub counts: PhaseCounts,
    /// The thesis's count of LPs for the same graph, `|I_sw|·(S − 1)` (Remark 8).
    pub seed_lp_count: usize,
    /// Work of the verification.
    pub verification_counts: PhaseCounts,
    /// Components the exact rule handed to greedy (above the cap).
    pub greedy_components: usize,
}

/// The regions the selection sees: per vehicle its current region and its request.
struct View<'a> {
    current: Vec<&'a Region>,
    requested: Vec<Option<&'a Region>>,
    waited: Vec<u64>,
}

impl<'a> View<'a> {
    fn of(reports: &'a [Report]) -> Self {
        View {
            current: reports.iter().map(|r| &r.current).collect(),
            requested: reports.iter().map(|r| r.requested.as_ref()).collect(),
            waited: reports.iter().map(|r| r.waited).collect(),
        }
    }

    /// Vehicle `k` keeps `region` (it goes there by precedence).
    fn keeps(&mut self, k: usize, region: &'a Region) {
        self.current[k] = region;
        self.requested[k] = None;
    }
}

/// One traffic-manager step (module docs).
///
/// # Errors
/// [`GraphError::UnresolvableConflict`] if two vehicles that cannot be stopped conflict
/// (only possible if the previous configuration was not verified).
pub fn decide(reports: &[Report], settings: &TmSettings) -> Result<TmDecision> {
    settings.validate()?;
    let n = reports.len();
    let d_min = settings.d_min;
    let n_sw = reports.iter().filter(|r| r.requested.is_some()).count();
    let mut view = View::of(reports);
    let mut occupancy = None;
    let mut plan = fair::Plan {
        committed: vec![false; n],
        choice: vec![None; n],
        refusals: Vec::new(),
    };
    if settings.rule == TmRule::Fair {
        let mut occ = Occupancy::new(reports, d_min);
        plan = fair::precedence(reports, settings.urgent_after, &mut occ);
        for k in (0..n).filter(|&k| plan.committed[k]) {
            if let Some(c) = fair::chosen(&reports[k], plan.choice[k]) {
                view.keeps(k, c);
            }
        }
        occupancy = Some(occ);
    }
    let sel = select(&view, settings);
    let mut go: Vec<bool> = view.requested.iter().map(Option::is_some).collect();
    for &k in &sel.stopped {
        go[k] = false;
    }
    for k in (0..n).filter(|&k| plan.committed[k]) {
        go[k] = true;
    }
    let mut choice = plan.choice;
    if let Some(mut occ) = occupancy {
        let mut refused = vec![false; n];
        for r in &plan.refusals {
            refused[r.vehicle] = true;
        }
        fair::detours(reports, &mut go, &mut choice, &refused, &mut occ);
    }
    let targets: Vec<Option<&Region>> = (0..n)
        .map(|k| fair::chosen(&reports[k], choice[k]))
        .collect();
    let (stopped_by_verification, verification_counts) =
        verify(reports, &targets, &plan.committed, &mut go, d_min)?;
    let alternative = (0..n).map(|k| choice[k].filter(|_| go[k])).collect();
    let granted_by_precedence = fair::ranked(reports, |k| plan.committed[k] && go[k]);
    let refusals = plan
        .refusals
        .into_iter()
        .filter(|r| !go[r.vehicle])
        .collect();
    let stopped_by_selection = sel.stopped.into_iter().filter(|&k| !go[k]).collect();
    Ok(TmDecision {
        go,
        alternative,
        granted_by_precedence,
        refusals,
        stopped_by_selection,
        stopped_by_verification,
        graph: sel.graph,
        counts: sel.counts,
        seed_lp_count: n_sw * n.saturating_sub(1),
        verification_counts,
        greedy_components: sel.greedy_components,
    })
}

/// What the selection rule decided on a view.
struct Selection {
    stopped: Vec<usize>,
    graph: UnGraph<usize, ()>,
    counts: PhaseCounts,
    greedy_components: usize,
}

/// The graph of eq. (62) and the stop selection on `view`.
fn select(view: &View<'_>, settings: &TmSettings) -> Selection {
    let n = view.current.len();
    let d_min = settings.d_min;
    let requester: Vec<bool> = view.requested.iter().map(Option::is_some).collect();
    // eq. (62): regions at r̄
    let intent: Vec<&Region> = (0..n)
        .map(|k| view.requested[k].unwrap_or(view.current[k]))
        .collect();
    let (edges, counts) = conflicting_pairs(&intent, d_min, &|a, b| !requester[a] && !requester[b]);
    let graph = to_graph(n, &edges);
    let mut greedy_components = 0;
    let stopped = match settings.method {
        StopMethod::Greedy => greedy_highest_degree(n, &edges, &requester, &view.waited),
        StopMethod::Exact { cap } => {
            let (problem, index) = exact_problem(view, &requester, d_min);
            let choice = exact_minimum(&problem, cap);
            greedy_components = choice.greedy_components;
            index
                .iter()
                .enumerate()
                .filter(|(i, _)| !choice.go[*i])
                .map(|(_, &k)| k)
                .collect()
        }
    };
    Selection {
        stopped,
        graph,
        counts,
        greedy_components,
    }
}

/// The constraints of the exact rule, with the report index of each requester.
fn exact_problem(view: &View<'_>, requester: &[bool], d_min: f64) -> (StopProblem, Vec<usize>) {
    let n = view.current.len();
    let index: Vec<usize> = (0..n).filter(|&k| requester[k]).collect();
    let mut slot = vec![usize::MAX; n];
    for (i, &k) in index.iter().enumerate() {
        slot[k] = i;
    }
    // regions: current of everyone (0..n), requested of requesters (n..)
    let mut regions: Vec<&Region> = view.current.clone();
    regions.extend(index.iter().filter_map(|&k| view.requested[k]));
    let owner = |x: usize| {
        if x < n {
            (x, false)
        } else {
            (index[x - n], true)
        }
    };
    let (pairs, _) = conflicting_pairs(&regions, d_min, &|a, b| {
        let ((va, ra), (vb, rb)) = (owner(a), owner(b));
        va == vb || (!ra && !rb)
    });
    let r = index.len();
    let mut p = StopProblem {
        r,
        forced: vec![false; r],
        exclusive: Vec::new(),
        implies: Vec::new(),
        wait: index.iter().map(|&k| view.waited[k]).collect(),
    };
    for (a, b) in pairs {
        let ((va, ra), (vb, rb)) = (owner(a), owner(b));
        match (ra, rb) {
            (true, true) => p.exclusive.push((slot[va], slot[vb])),
            (true, false) | (false, true) => {
                let (mover, keeper) = if ra { (va, vb) } else { (vb, va) };
                if requester[keeper] {
                    p.implies.push((slot[mover], slot[keeper]));
                } else {
                    p.forced[slot[mover]] = true;
                }
            }
            (false, false) => {}
        }
    }
    (p, index)
}

/// Stops go-vehicles until the actual next regions (`targets[k]` for a vehicle that goes,
/// its current region otherwise) are pairwise conflict-free, `protected` vehicles last.
/// The conflicting pairs are computed once; stopping a vehicle replaces its region by its
/// current one, which is tested against every other final region (bounding boxes first).
fn verify(
    reports: &[Report],
    targets: &[Option<&Region>],
    protected: &[bool],
    go: &mut [bool],
    d_min: f64,
) -> Result<(Vec<usize>, PhaseCounts)> {
    let final_region = |k: usize, go: &[bool]| match (go[k], targets[k]) {
        (true, Some(t)) => t,
        _ => &reports[k].current,
    };
    let fin: Vec<&Region> = (0..reports.len()).map(|k| final_region(k, go)).collect();
    let (mut pairs, mut total) = conflicting_pairs(&fin, d_min, &|_, _| false);
    let mut added = Vec::new();
    loop {
        if pairs.is_empty() {
            return Ok((added, total));
        }
        let mut score = vec![0usize; reports.len()];
        for &(a, b) in &pairs {
            if !go[a] && !go[b] {
                return Err(GraphError::UnresolvableConflict {
                    a: reports[a].id,
                    b: reports[b].id,
                });
            }
            score[a] += usize::from(go[a]);
            score[b] += usize::from(go[b]);
        }
        let worst = (0..reports.len())
            .filter(|&k| go[k] && score[k] > 0)
            .max_by(|&a, &b| {
                (!protected[a], score[a])
                    .cmp(&(!protected[b], score[b]))
                    .then(b.cmp(&a))
            });
        let Some(k) = worst else {
            return Ok((added, total));
        };
        go[k] = false;
        added.push(k);
        pairs.retain(|&(a, b)| a != k && b != k);
        let mine = &reports[k].current;
        let bb = mine.aabb();
        for j in 0..reports.len() {
            if j == k {
                continue;
            }
            let other = final_region(j, go);
            let ob = other.aabb();
            let overlap = crate::region::boxes_within(&bb, &ob, d_min);
            if overlap {
                total.narrow_tests += 1;
                if crate::region::conflict(mine, other, d_min) {
                    pairs.push((k.min(j), k.max(j)));
                    total.edges += 1;
                }
            }
        }
    }
}
