//! The wait-for graph of one decision: which stopped vehicles wait on each other.
//!
//! Nodes are the requesters the traffic manager stopped; an arc `i → j` means that `i`'s
//! requested region conflicts with `j`'s current region, so `i` cannot move while `j`
//! stays. A strongly connected component with more than one vehicle is a *wait-for
//! cycle*: none of its vehicles can take its requested step before another of them
//! moves. The arcs come from the sort-and-sweep of [`crate::collision`] and the exact
//! test, the components from petgraph's Tarjan.

use crate::collision::conflicting_pairs;
use crate::region::Region;
use crate::tm::Report;
use petgraph::graph::DiGraph;

/// The arcs `(i, j)` of the wait-for graph (report indices; module docs).
pub fn wait_for_arcs(reports: &[Report], go: &[bool], d_min: f64) -> Vec<(usize, usize)> {
    let stopped: Vec<usize> = (0..reports.len())
        .filter(|&k| reports[k].requested.is_some() && !go[k])
        .collect();
    // regions 0..s: the requests of the stopped vehicles; s..2s: their current regions
    let s = stopped.len();
    let mut regions: Vec<&Region> = stopped
        .iter()
        .filter_map(|&k| reports[k].requested.as_ref())
        .collect();
    regions.extend(stopped.iter().map(|&k| &reports[k].current));
    let owner = |x: usize| stopped[x % s.max(1)];
    let (pairs, _) = conflicting_pairs(&regions, d_min, &|a, b| {
        (a < s) == (b < s) || owner(a) == owner(b)
    });
    pairs
        .into_iter()
        .map(|(a, b)| {
            if a < s {
                (owner(a), owner(b))
            } else {
                (owner(b), owner(a))
            }
        })
        .collect()
}

/// The vehicles (report indices, ascending) in a wait-for cycle (module docs).
pub fn wait_cycles(reports: &[Report], go: &[bool], d_min: f64) -> Vec<usize> {
    let arcs = wait_for_arcs(reports, go, d_min);
    if arcs.is_empty() {
        return Vec::new();
    }
    let mut g = DiGraph::<usize, ()>::new();
    let mut node = std::collections::HashMap::new();
    for &(i, j) in &arcs {
        let a = *node.entry(i).or_insert_with(|| g.add_node(i));
        let b = *node.entry(j).or_insert_with(|| g.add_node(j));
        g.add_edge(a, b, ());
    }
    let mut out: Vec<usize> = petgraph::algo::tarjan_scc(&g)
        .into_iter()
        .filter(|c| c.len() > 1)
        .flatten()
        .map(|n| g[n])
        .collect();
    out.sort_unstable();
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::region::{conflict, Shape};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};
    use std::sync::Arc;

    fn square(c: [f64; 2], h: f64) -> Region {
        Region::new(Arc::new(Shape::rectangle([-h, -h], [h, h]).unwrap()), c)
    }

    /// The arcs are those of the brute-force definition, and a 2-cycle is found.
    #[test]
    fn arcs_match_the_definition_and_cycles_are_found() {
        let mut r = StdRng::seed_from_u64(3);
        for _ in 0..50 {
            let reports: Vec<Report> = (0..30)
                .map(|k| {
                    let c = [3.0 * (k % 6) as f64, 3.0 * (k / 6) as f64];
                    let t = [
                        c[0] + 4.0 * r.random::<f64>() - 2.0,
                        c[1] + 4.0 * r.random::<f64>() - 2.0,
                    ];
                    Report {
                        id: k,
                        current: square(c, 0.5),
                        requested: (r.random::<f64>() < 0.8).then(|| square(t, 0.8)),
                        alternatives: vec![],
                        waited: 0,
                    }
                })
                .collect();
            let go: Vec<bool> = (0..30).map(|_| r.random::<f64>() < 0.3).collect();
            let mut arcs = wait_for_arcs(&reports, &go, 0.0);
            arcs.sort_unstable();
            let stopped = |k: usize| reports[k].requested.is_some() && !go[k];
            let mut expected = Vec::new();
            for i in (0..30).filter(|&i| stopped(i)) {
                for j in (0..30).filter(|&j| j != i && stopped(j)) {
                    if conflict(
                        reports[i].requested.as_ref().unwrap(),
                        &reports[j].current,
                        0.0,
                    ) {
                        expected.push((i, j));
                    }
                }
            }
            assert_eq!(arcs, expected);
        }
        let swap = vec![
            Report {
                id: 0,
                current: square([0.0, 0.0], 0.5),
                requested: Some(square([1.0, 0.0], 0.5)),
                alternatives: vec![],
                waited: 0,
            },
            Report {
                id: 1,
                current: square([1.2, 0.0], 0.5),
                requested: Some(square([0.1, 0.0], 0.5)),
                alternatives: vec![],
                waited: 0,
            },
        ];
        assert_eq!(wait_cycles(&swap, &[false, false], 0.0), vec![0, 1]);
        assert!(wait_cycles(&swap, &[true, false], 0.0).is_empty());
    }
}
