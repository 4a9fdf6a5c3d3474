//! The traffic manager's step (`stmpc.tm.decide`), regions as `Polytope`s.

use crate::errors::{graph, value};
use crate::polytope::Polytope;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use stmpc_geometry::Tolerance;
use stmpc_graph::region::{Region, Shape};
use stmpc_graph::selection::StopMethod;
use stmpc_graph::tm::{decide, Report, TmRule, TmSettings};

fn region(p: &Polytope, pos: [usize; 2], what: &str) -> PyResult<Region> {
    let n = p.inner.dim();
    if pos.iter().any(|&i| i >= n) {
        return Err(value(
            what,
            format!("position coordinates {pos:?} out of range for dimension {n}"),
        ));
    }
    let shape = Shape::from_set(&p.inner, pos, &Tolerance::default(), what).map_err(graph)?;
    Ok(Region::new(Arc::new(shape), [0.0, 0.0]))
}

/// One traffic-manager step (`stmpc.tm.decide` wraps it): `current[k]` is vehicle k's
/// region if it keeps its waypoint, `requested[k]` its region if it switches (`None`
/// for a vehicle that does not request); both placed in the plane (coordinates `pos`
/// of each set). Returns a dict: `go` (one bool per report), `stopped_by_selection`,
/// `stopped_by_verification` (report indices), `edges` (the conflict graph) and
/// `greedy_components`. `rule` is `"fair"` (urgent vehicles, stopped `urgent_after` = 2
/// steps, decided first, longest waiting first) or `"seed"` (the thesis's: the selection
/// alone). The decision is verified: the next regions of all vehicles are pairwise
/// farther apart than `d_min`.
#[pyfunction]
#[pyo3(signature = (ids, current, requested, waited, d_min=0.0, method="exact", cap=16, pos=(0, 1), rule="fair"))]
#[allow(clippy::too_many_arguments)]
pub fn tm_decide(
    py: Python<'_>,
    ids: Vec<usize>,
    current: Vec<PyRef<'_, Polytope>>,
    requested: Vec<Option<PyRef<'_, Polytope>>>,
    waited: Vec<u64>,
    d_min: f64,
    method: &str,
    cap: usize,
    pos: (usize, usize),
    rule: &str,
) -> PyResult<Py<PyDict>> {
    let k = ids.len();
    if current.len() != k || requested.len() != k || waited.len() != k {
        return Err(value(
            "reports",
            format!(
                "{k} ids but {} current, {} requested and {} waited",
                current.len(),
                requested.len(),
                waited.len()
            ),
        ));
    }
    let rule = match rule {
        "fair" => TmRule::Fair,
        "seed" => TmRule::Seed,
        other => {
            return Err(value(
                "rule",
                format!("unknown rule {other:?} (expected \"fair\" or \"seed\")"),
            ))
        }
    };
    let method = match method {
        "exact" => StopMethod::Exact { cap },
        "greedy" => StopMethod::Greedy,
        other => {
            return Err(value(
                "method",
                format!("unknown rule {other:?} (expected \"exact\" or \"greedy\")"),
            ))
        }
    };
    let pos = [pos.0, pos.1];
    let mut reports = Vec::with_capacity(k);
    for i in 0..k {
        reports.push(Report {
            id: ids[i],
            current: region(&current[i], pos, &format!("reports[{i}].current"))?,
            requested: requested[i]
                .as_ref()
                .map(|p| region(p, pos, &format!("reports[{i}].requested")))
                .transpose()?,
            alternatives: Vec::new(),
            waited: waited[i],
        });
    }
    let settings = TmSettings {
        d_min,
        method,
        rule,
        ..Default::default()
    };
    let d = crate::errors::detach(py, || decide(&reports, &settings))?.map_err(graph)?;
    let out = PyDict::new(py);
    out.set_item("go", d.go)?;
    out.set_item("stopped_by_selection", d.stopped_by_selection)?;
    out.set_item("stopped_by_verification", d.stopped_by_verification)?;
    let edges: Vec<(usize, usize)> = d
        .graph
        .edge_indices()
        .filter_map(|e| d.graph.edge_endpoints(e))
        .map(|(a, b)| (a.index(), b.index()))
        .collect();
    out.set_item("edges", edges)?;
    out.set_item("greedy_components", d.greedy_components)?;
    Ok(out.unbind())
}
