//! The collision graph: an edge for every pair of regions closer than `d_min`.
//!
//! * Broad phase: sort-and-sweep on the regions' bounding boxes (rounded outward),
//!   inflated by `d_min` (rounded up), along `x`; a pair is a candidate when the boxes
//!   overlap in `x` and `y`. At fixed density the candidate count grows linearly with
//!   the fleet, not as `S²`.
//! * Narrow phase: the exact convex-polygon test [`crate::region::conflict`], on
//!   candidates only. Both phases are conservative: no pair within `d_min` in exact
//!   arithmetic is dropped.
//!
//! The thesis's Remark 8 counts `|I_sw|·(S − 1)` LPs for the same graph; the statistics
//! report both.

use crate::region::{boxes_within, conflict, Region};
use petgraph::graph::UnGraph;
use rayon::prelude::*;
use serde::Serialize;
use stmpc_geometry::planar::separation::sum_up;

/// How much work a graph build did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct PhaseCounts {
    /// Pairs whose bounding boxes overlap (narrow-phase tests run).
    pub narrow_tests: usize,
    /// Pairs the sweep compared along `x`.
    pub sweep_comparisons: usize,
    /// Edges found.
    pub edges: usize,
}

/// Pairs `(i, j)`, `i < j`, of indices into `regions` that conflict, with counts.
/// `skip(i, j)` excludes pairs before any geometric test (e.g. pairs that cannot
/// conflict by construction).
pub fn conflicting_pairs(
    regions: &[&Region],
    d_min: f64,
    skip: &(dyn Fn(usize, usize) -> bool + Sync),
) -> (Vec<(usize, usize)>, PhaseCounts) {
    let boxes: Vec<[[f64; 2]; 2]> = regions.iter().map(|r| r.aabb()).collect();
    let mut order: Vec<usize> = (0..regions.len()).collect();
    order.sort_by(|&a, &b| boxes[a][0][0].total_cmp(&boxes[b][0][0]));
    let mut candidates = Vec::new();
    let mut sweep = 0usize;
    for (k, &i) in order.iter().enumerate() {
        // rounded up, so that the sweep never stops before a box within d_min
        let reach = sum_up(boxes[i][1][0], d_min);
        for &j in &order[k + 1..] {
            if boxes[j][0][0] > reach {
                break;
            }
            sweep += 1;
            if boxes_within(&boxes[i], &boxes[j], d_min) {
                let (a, b) = if i < j { (i, j) } else { (j, i) };
                if !skip(a, b) {
                    candidates.push((a, b));
                }
            }
        }
    }
    let narrow = candidates.len();
    let edges: Vec<(usize, usize)> = if narrow > 256 {
        candidates
            .into_par_iter()
            .filter(|&(a, b)| conflict(regions[a], regions[b], d_min))
            .collect()
    } else {
        candidates
            .into_iter()
            .filter(|&(a, b)| conflict(regions[a], regions[b], d_min))
            .collect()
    };
    let counts = PhaseCounts {
        narrow_tests: narrow,
        sweep_comparisons: sweep,
        edges: edges.len(),
    };
    (edges, counts)
}

/// A petgraph graph on `n` nodes (node `k` is vehicle position `k`) with the given edges.
pub fn to_graph(n: usize, edges: &[(usize, usize)]) -> UnGraph<usize, ()> {
    let mut g = UnGraph::with_capacity(n, edges.len());
    let nodes: Vec<_> = (0..n).map(|k| g.add_node(k)).collect();
    for &(a, b) in edges {
        g.add_edge(nodes[a], nodes[b], ());
    }
    g
}
