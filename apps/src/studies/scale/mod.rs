//! `stmpc scale`: the scaling studies (CSV plus an SVG per study).
//!
//! * [`families`]: the grid generator's family for `N ∈ {50, 100, 219, 500, 1000, 2000}`
//!   (or until it stops growing): time per set, cumulative time, facets, bytes per set.
//!   With the thesis's `X` the family converges at `N = 198`; `--x-scale k` widens `X` by
//!   `k` so that it keeps growing.
//! * [`dimension`]: the coupled benchmark systems and random systems `n = 3…6`: each
//!   family on the Minkowski path under a time budget, beside the lifted path at
//!   `n ≤ 4`; seconds, facets and vertices per set, and the speed-up.
//! * [`fleet_precompute`]: 1,000 vehicles of 50 classes; wall time on 1 and on 2 threads
//!   (rayon pools), speedup, cache hit rate (vehicles sharing a class share one family).
//! * [`tm`]: traffic-manager decision time (fair rule and the thesis's, same reports) and
//!   narrow-phase pair count for `S ∈ {10, 100, 1000, 10000}`; [`waiting`]: the longest
//!   wait per vehicle, wait-for cycles and throughput of random fleets of 60, 200 and
//!   1,000 vehicles under both rules (both run by `stmpc scale tm`).
//! * [`online`]: latency histograms, p50 / p99 / max, over 10⁶ steps (grid `m = 1`,
//!   vehicle `m = 2`).
//!
//! One file per study; this module holds what they share (CSV writing, medians and
//! quantiles, the grid generator with a widened `X`).

use anyhow::{Context, Result};
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use stmpc_engine::LtiSystem;
use stmpc_geometry::HPolytope;

mod dimension;
mod families;
mod fleet_precompute;
mod online;
mod tm;
mod waiting;

pub use dimension::{
    dimension, DimensionComparison, DimensionEvent, DimensionRun, DimensionSet, DimensionSettings,
    DimensionStudy,
};
pub use families::{families, FamilyPoint};
pub use fleet_precompute::{fleet_precompute, PrecomputePoint, Served, ThreadTimes};
pub use online::{online, Latency, OnlinePoint};
pub use tm::{tm, StepMs, TmPoint};
pub use waiting::{waiting, FleetCase, RuleWaiting, WaitingPoint, CASES};

/// The least and the greatest of a set of timings (the unit is the field's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MinMax {
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

impl MinMax {
    /// The min and max of `v` (`min = ∞`, `max = 0` when empty).
    fn of(v: &[f64]) -> Self {
        MinMax {
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(0.0, f64::max),
        }
    }
}

/// Writes `header` and one comma-separated line per row to `path`.
fn csv(path: &Path, header: &str, rows: &[Vec<String>]) -> Result<()> {
    let write = || -> Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "{header}")?;
        for r in rows {
            writeln!(f, "{}", r.join(","))?;
        }
        f.flush()?;
        Ok(())
    };
    write().with_context(|| format!("writing {}", path.display()))
}

/// The median of `v` (the upper one of an even count; NaN when empty), sorting `v`.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[v.len() / 2]
}

/// The `q`-quantile of a sorted slice (nearest rank; NaN when empty).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// The grid generator with `X` widened by `x_scale`.
fn grid_system(x_scale: f64) -> Result<LtiSystem> {
    let base = stmpc_engine::thesis::grid_generator(0.1)?;
    let x = HPolytope::from_box(
        &[-200.0 * x_scale, -60.0 * x_scale],
        &[200.0 * x_scale, 60.0 * x_scale],
    )?;
    Ok(base.with_state_constraints(x)?)
}
