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
