//! The traffic manager's step (section 4.3.2, steps 1–9 of the TM algorithm), with the
//! final decision always verified.
//!
//! Input: one [`Report`] per vehicle — its current region (`T^{max(l−1,0)}(r)`) and,
//! for a requester (a vehicle in its terminal region asking to switch), its requested
//! region `T^{max(l'−1,0)}(r̄)` with `l'` its index in the family at the next waypoint.
//! A lost or late report is passed as `requested = None`: the vehicle keeps its current
//! region and gets no Go (fail-safe).
//!
//! 1. The graph of eq. (62): an edge `(i, j)` when `i` requests and the regions at the
//!    requested waypoints `r̄` conflict.
//! 2. Stop selection ([`crate::selection`]): the thesis's P1–P3 or the exact minimum.
//! 3. **Verification** (closing the thesis's hole): the actual next regions — requested
//!    for vehicles that go, current for the rest — must be pairwise farther apart than
//!    `d_min`. While a conflict remains, the go-vehicle involved in most conflicts is
//!    stopped. Stopping every requester is always safe (the regions of a step without
//!    switches are nested in the previous step's verified regions), so this terminates
//!    with a safe decision; the result lists what verification had to add.

use crate::collision::{conflicting_pairs, to_graph, PhaseCounts};
use crate::region::Region;
use crate::selection::{exact_minimum, greedy_highest_degree, StopMethod, StopProblem};
use crate::{GraphError, Result};
use petgraph::graph::UnGraph;
use serde::Serialize;

/// What one vehicle tells the traffic manager.
#[derive(Debug, Clone)]
pub struct Report {
    /// Vehicle id.
    pub id: usize,
    /// Its region if it keeps its waypoint.
    pub current: Region,
    /// Its region if it switches (requesters only).
    pub requested: Option<Region>,
    /// Consecutive steps it has been stopped (aging).
    pub waited: u64,
}

/// Traffic-manager settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct TmSettings {
    /// Safety distance `d_min ≥ 0` (0 reproduces the thesis's `‖pᵢ − pⱼ‖ > 0`).
    pub d_min: f64,
    /// Selection rule.
    pub method: StopMethod,
}

impl Default for TmSettings {
    fn default() -> Self {
        TmSettings {
            d_min: 0.0,
            method: StopMethod::default(),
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
    /// Requesters stopped by the selection rule (report indices).
    pub stopped_by_selection: Vec<usize>,
    /// Requesters verification had to stop in addition (report indices).
    pub stopped_by_verification: Vec<usize>,
    /// The graph of eq. (62) (node `k` = report `k`).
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

/// One traffic-manager step (module docs).
///
/// # Errors
/// [`GraphError::UnresolvableConflict`] if two vehicles that cannot be stopped conflict
/// (only possible if the previous configuration was not verified).
pub fn decide(reports: &[Report], settings: &TmSettings) -> Result<TmDecision> {
    settings.validate()?;
    let n = reports.len();
    let d_min = settings.d_min;
    let requester: Vec<bool> = reports.iter().map(|r| r.requested.is_some()).collect();
    let waited: Vec<u64> = reports.iter().map(|r| r.waited).collect();
    let n_sw = requester.iter().filter(|r| **r).count();
    // eq. (62): regions at r̄
    let intent: Vec<&Region> = reports
        .iter()
        .map(|r| r.requested.as_ref().unwrap_or(&r.current))
        .collect();
    let (edges, counts) = conflicting_pairs(&intent, d_min, &|a, b| !requester[a] && !requester[b]);
    let graph = to_graph(n, &edges);
    let mut go = requester.clone();
    let mut greedy_components = 0;
    let stopped_by_selection: Vec<usize> = match settings.method {
        StopMethod::Greedy => greedy_highest_degree(n, &edges, &requester, &waited),
        StopMethod::Exact { cap } => {
            let (problem, index) = exact_problem(reports, &requester, d_min);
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
    for &k in &stopped_by_selection {
        go[k] = false;
    }
    let (stopped_by_verification, verification_counts) = verify(reports, &mut go, d_min)?;
    Ok(TmDecision {
        go,
        stopped_by_selection,
        stopped_by_verification,
        graph,
        counts,
        seed_lp_count: n_sw * n.saturating_sub(1),
        verification_counts,
        greedy_components,
    })
}

/// The constraints of the exact rule, with the report index of each requester.
fn exact_problem(reports: &[Report], requester: &[bool], d_min: f64) -> (StopProblem, Vec<usize>) {
    let n = reports.len();
    let index: Vec<usize> = (0..n).filter(|&k| requester[k]).collect();
    let mut slot = vec![usize::MAX; n];
    for (i, &k) in index.iter().enumerate() {
        slot[k] = i;
    }
    // regions: current of everyone (0..n), requested of requesters (n..)
    let mut regions: Vec<&Region> = reports.iter().map(|r| &r.current).collect();
    regions.extend(index.iter().filter_map(|&k| reports[k].requested.as_ref()));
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
        wait: index.iter().map(|&k| reports[k].waited).collect(),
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

/// Stops go-vehicles until the actual next regions are pairwise conflict-free. The
/// conflicting pairs are computed once; stopping a vehicle replaces its region by its
/// current one, which is tested against every other final region (bounding boxes first).
fn verify(reports: &[Report], go: &mut [bool], d_min: f64) -> Result<(Vec<usize>, PhaseCounts)> {
    let final_region = |k: usize, go: &[bool]| {
        if go[k] {
            reports[k].requested.as_ref().unwrap_or(&reports[k].current)
        } else {
            &reports[k].current
        }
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
            .max_by(|&a, &b| score[a].cmp(&score[b]).then(b.cmp(&a)));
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
