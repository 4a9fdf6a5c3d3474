//! Stop selection: which requesters may switch waypoint.
//!
//! * [`greedy_highest_degree`]: the thesis's procedure P1–P3, faithful to the text: on the
//!   graph of eq. (62), repeatedly stop the requester of highest degree (ties: the one
//!   that waited least, then the lowest index) and delete its edges, until no edge is
//!   left.
//! * [`exact_minimum`]: each requester goes or stops; two requesters that both go must
//!   not conflict (a vertex-cover edge); a requester may go only if its new region
//!   does not conflict with any vehicle that keeps its current region — a non-requester
//!   (so it must stop) or a requester that stops (an implication `go_i ⇒ go_j`).
//!   Minimise the stops by branch and bound per connected component; components with
//!   more than `cap` requesters fall back to the greedy rule (the final verification in
//!   [`crate::tm`] makes either choice safe). Among minimum stop sets, the one whose
//!   goers waited longest is preferred (aging).

use serde::{Deserialize, Serialize};

/// Which selection rule to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopMethod {
    /// The thesis's P1–P3.
    Greedy,
    /// Branch and bound per component, greedy above `cap` requesters.
    Exact {
        /// Largest component solved exactly.
        cap: usize,
    },
}

impl Default for StopMethod {
    fn default() -> Self {
        StopMethod::Exact { cap: 16 }
    }
}

/// The thesis's procedure P1–P3 on a graph with `n` nodes and `edges`: repeatedly stop the
/// requester of highest degree and delete its edges, until no edge is left. Only
/// `requester[k]` nodes can be stopped; `wait[k]` breaks degree ties (least waited
/// first), then the lower index. Returns the stopped nodes in the order chosen.
pub fn greedy_highest_degree(
    n: usize,
    edges: &[(usize, usize)],
    requester: &[bool],
    wait: &[u64],
) -> Vec<usize> {
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (e, &(a, b)) in edges.iter().enumerate() {
        adj[a].push(e);
        adj[b].push(e);
    }
    let mut alive = vec![true; edges.len()];
    let mut deg: Vec<usize> = adj.iter().map(|v| v.len()).collect();
    let mut candidates: Vec<usize> = (0..n).filter(|&k| requester[k] && deg[k] > 0).collect();
    let mut left = edges.len();
    let mut stopped = Vec::new();
    while left > 0 {
        candidates.retain(|&k| deg[k] > 0);
        let pick = candidates.iter().copied().min_by(|&a, &b| {
            deg[b]
                .cmp(&deg[a])
                .then(wait[a].cmp(&wait[b]))
                .then(a.cmp(&b))
        });
        let Some(p) = pick else { break };
        stopped.push(p);
        for &e in &adj[p] {
            if alive[e] {
                alive[e] = false;
                left -= 1;
                let (a, b) = edges[e];
                deg[a] -= 1;
                deg[b] -= 1;
            }
        }
    }
    stopped
}

/// Constraints of the exact problem, over requesters `0..r`.
#[derive(Debug, Clone, Default)]
pub struct StopProblem {
    /// Number of requesters.
    pub r: usize,
    /// Requesters whose new region conflicts with a vehicle that cannot move away.
    pub forced: Vec<bool>,
    /// Pairs whose new regions conflict: not both go.
    pub exclusive: Vec<(usize, usize)>,
    /// `(i, j)`: `i`'s new region conflicts with `j`'s current region, so `go_i ⇒ go_j`.
    pub implies: Vec<(usize, usize)>,
    /// Waiting times (aging tie-break).
    pub wait: Vec<u64>,
}

/// The result of [`exact_minimum`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StopChoice {
    /// `go[i]` for each requester.
    pub go: Vec<bool>,
    /// Components solved by greedy because they exceeded the cap.
    pub greedy_components: usize,
    /// Branch-and-bound nodes explored.
    pub nodes: usize,
}

/// Minimum number of stops (module docs).
pub fn exact_minimum(p: &StopProblem, cap: usize) -> StopChoice {
    let r = p.r;
    // components over exclusive ∪ implies
    let mut comp = vec![usize::MAX; r];
    let mut adj = vec![Vec::new(); r];
    for &(a, b) in p.exclusive.iter().chain(&p.implies) {
        adj[a].push(b);
        adj[b].push(a);
    }
    let mut comps: Vec<Vec<usize>> = Vec::new();
    for s in 0..r {
        if comp[s] != usize::MAX {
            continue;
        }
        let id = comps.len();
        let mut stack = vec![s];
        comp[s] = id;
        let mut members = Vec::new();
        while let Some(v) = stack.pop() {
            members.push(v);
            for &w in &adj[v] {
                if comp[w] == usize::MAX {
                    comp[w] = id;
                    stack.push(w);
                }
            }
        }
        members.sort_unstable();
        comps.push(members);
    }
    let mut go = vec![false; r];
    let mut greedy_components = 0;
    let mut nodes = 0;
    // constraints split per component, in local indices: each search only scans its own
    let mut local_of = vec![0usize; r];
    for members in &comps {
        for (k, &v) in members.iter().enumerate() {
            local_of[v] = k;
        }
    }
    let mut subs: Vec<StopProblem> = comps
        .iter()
        .map(|members| StopProblem {
            r: members.len(),
            forced: members.iter().map(|&v| p.forced[v]).collect(),
            wait: members.iter().map(|&v| p.wait[v]).collect(),
            ..Default::default()
        })
        .collect();
    for &(a, b) in &p.exclusive {
        subs[comp[a]].exclusive.push((local_of[a], local_of[b]));
    }
    for &(a, b) in &p.implies {
        subs[comp[a]].implies.push((local_of[a], local_of[b]));
    }
    for (members, sub) in comps.iter().zip(&subs) {
        let all: Vec<usize> = (0..members.len()).collect();
        let local = if members.len() > cap {
            greedy_components += 1;
            greedy_component(sub, &all)
        } else {
            let (g, n) = branch_and_bound(sub, &all);
            nodes += n;
            g
        };
        for (k, &v) in members.iter().enumerate() {
            go[v] = local[k];
        }
    }
    StopChoice {
        go,
        greedy_components,
        nodes,
    }
}

fn feasible(p: &StopProblem, go: &dyn Fn(usize) -> Option<bool>) -> bool {
    p.exclusive
        .iter()
        .all(|&(a, b)| !(go(a) == Some(true) && go(b) == Some(true)))
        && p.implies
            .iter()
            .all(|&(a, b)| !(go(a) == Some(true) && go(b) == Some(false)))
        && (0..p.r).all(|i| !(p.forced[i] && go(i) == Some(true)))
}

/// Greedy for large components: let requesters go in order of most waited, keeping
/// the assignment feasible (everything not yet decided counts as stopping). Each
/// candidate is checked against its own constraints only; passes repeat while an
/// implication target that went lets another requester go.
fn greedy_component(p: &StopProblem, members: &[usize]) -> Vec<bool> {
    let m = members.len();
    let mut excl: Vec<Vec<usize>> = vec![Vec::new(); m];
    for &(a, b) in &p.exclusive {
        excl[a].push(b);
        excl[b].push(a);
    }
    let mut needs: Vec<Vec<usize>> = vec![Vec::new(); m];
    for &(a, b) in &p.implies {
        needs[a].push(b);
    }
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p.wait[b].cmp(&p.wait[a]).then(a.cmp(&b)));
    let mut go = vec![false; m];
    loop {
        let mut changed = false;
        for &k in &order {
            if go[k]
                || p.forced[k]
                || excl[k].iter().any(|&j| go[j])
                || needs[k].iter().any(|&j| !go[j])
            {
                continue;
            }
            go[k] = true;
            changed = true;
        }
        if !changed {
            return go;
        }
    }
}

/// Exhaustive search with bound for one component: maximise the number of goers, then
/// their total waiting time.
fn branch_and_bound(p: &StopProblem, members: &[usize]) -> (Vec<bool>, usize) {
    let m = members.len();
    let pos = |v: usize| members.iter().position(|&x| x == v);
    let mut best: (usize, u64, Vec<bool>) = (0, 0, vec![false; m]);
    let mut assign: Vec<Option<bool>> = vec![None; m];
    let mut nodes = 0usize;
    #[allow(clippy::too_many_arguments)]
    fn rec(
        k: usize,
        m: usize,
        goers: usize,
        waited: u64,
        assign: &mut Vec<Option<bool>>,
        best: &mut (usize, u64, Vec<bool>),
        nodes: &mut usize,
        p: &StopProblem,
        members: &[usize],
        pos: &dyn Fn(usize) -> Option<usize>,
    ) {
        *nodes += 1;
        if !feasible(p, &|v| pos(v).and_then(|i| assign[i])) {
            return;
        }
        if goers + (m - k) < best.0 {
            return;
        }
        if k == m {
            if goers > best.0 || (goers == best.0 && waited > best.1) {
                *best = (
                    goers,
                    waited,
                    assign.iter().map(|a| a == &Some(true)).collect(),
                );
            }
            return;
        }
        for choice in [true, false] {
            assign[k] = Some(choice);
            let w = if choice { p.wait[members[k]] } else { 0 };
            rec(
                k + 1,
                m,
                goers + usize::from(choice),
                waited + w,
                assign,
                best,
                nodes,
                p,
                members,
                pos,
            );
        }
        assign[k] = None;
    }
    rec(
        0,
        m,
        0,
        0,
        &mut assign,
        &mut best,
        &mut nodes,
        p,
        members,
        &pos,
    );
    (best.2, nodes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_figure_4_3_4_stops_1_and_3() {
        // nodes 1..5 as 0..4; I_sw = {1, 2, 3}; edges e12, e14, e15, e32, e34
        let edges = [(0, 1), (0, 3), (0, 4), (2, 1), (2, 3)];
        let req = [true, true, true, false, false];
        let stopped = greedy_highest_degree(5, &edges, &req, &[0; 5]);
        assert_eq!(stopped, vec![0, 2]);
    }

    #[test]
    fn exact_beats_greedy_on_a_constructed_case() {
        // requesters c=0, x1=1, x2=2, y1=3, y2=4; new regions conflict on c–x1, c–x2,
        // x1–y1, x2–y2: greedy stops c then x1, x2 (3); the minimum stops x1, x2 (2)
        let edges = [(0, 1), (0, 2), (1, 3), (2, 4)];
        let req = [true; 5];
        let g = greedy_highest_degree(5, &edges, &req, &[0; 5]);
        assert_eq!(g.len(), 3);
        let p = StopProblem {
            r: 5,
            forced: vec![false; 5],
            exclusive: edges.to_vec(),
            implies: vec![],
            wait: vec![0; 5],
        };
        let e = exact_minimum(&p, 24);
        assert_eq!(e.go.iter().filter(|g| !**g).count(), 2);
        assert_eq!(e.go, vec![true, false, false, true, true]);
    }

    #[test]
    fn implications_and_forced_stops_propagate() {
        // 0 is forced; 1 ⇒ 0 (1's new region hits 0's current region): both stop; 2 free
        let p = StopProblem {
            r: 3,
            forced: vec![true, false, false],
            exclusive: vec![],
            implies: vec![(1, 0)],
            wait: vec![0; 3],
        };
        let e = exact_minimum(&p, 24);
        assert_eq!(e.go, vec![false, false, true]);
    }

    #[test]
    fn aging_prefers_the_longest_waiting() {
        let p = StopProblem {
            r: 2,
            forced: vec![false; 2],
            exclusive: vec![(0, 1)],
            implies: vec![],
            wait: vec![1, 9],
        };
        assert_eq!(exact_minimum(&p, 24).go, vec![false, true]);
        let g = greedy_highest_degree(2, &[(0, 1)], &[true, true], &[1, 9]);
        assert_eq!(g, vec![0]);
    }
}
