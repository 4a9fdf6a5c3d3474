//! `stmpc scale fleet-precompute`: the design of every class of a random fleet (1,000
//! vehicles of 50 classes) on 1 and on 2 threads (rayon pools): wall time, speedup, cache
//! hit rate (vehicles sharing a class share one family).

use super::{csv, median, MinMax};
use crate::output::plot::{self, Series};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The fleet-precompute study's result.
#[derive(Debug, Clone, Serialize)]
pub struct PrecomputePoint {
    /// Vehicles.
    pub vehicles: usize,
    /// Classes (distinct families).
    pub classes: usize,
    /// Cache hit rate `1 − classes/vehicles`.
    pub cache_hit_rate: f64,
    /// Wall times on 1 and on 2 threads.
    pub threads: Vec<ThreadTimes>,
    /// The median on 1 thread over the median on 2.
    pub speedup: f64,
}

/// The wall times of the design of every class on one pool size, s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThreadTimes {
    /// Threads of the rayon pool.
    pub threads: usize,
    /// Median over the repetitions, s.
    pub median_s: f64,
    /// Min and max over the repetitions, s.
    pub range_s: MinMax,
}

/// `fleet-precompute`: the design of every class of a random fleet (families, T⁰, the
/// projected regions) on 1 and 2 threads.
pub fn fleet_precompute(
    out: &Path,
    vehicles: usize,
    classes: usize,
    reps: usize,
) -> Result<PrecomputePoint> {
    let s = crate::scenario::random_fleet::random_fleet(vehicles, classes, 20, 1, 7, 25.0);
    let mut timed = Vec::new();
    let mut rows = Vec::new();
    for threads in [1usize, 2].iter() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(*threads)
            .build()
            .context("thread pool")?;
        let mut times = Vec::new();
        for _ in 0..reps.max(1) {
            let start = Instant::now();
            let designed = pool.install(|| crate::studies::fleet::design_classes(&s))?;
            let t = start.elapsed().as_secs_f64();
            anyhow::ensure!(
                designed.len() == classes,
                "designed {} classes",
                designed.len()
            );
            times.push(t);
            rows.push(vec![threads.to_string(), format!("{t:.4}")]);
        }
        timed.push(ThreadTimes {
            threads: *threads,
            range_s: MinMax::of(&times),
            median_s: median(&mut times),
        });
    }
    let seconds = [timed[0].median_s, timed[1].median_s];
    csv(&out.join("fleet_precompute.csv"), "threads,seconds", &rows)?;
    let p = PrecomputePoint {
        vehicles,
        classes,
        cache_hit_rate: 1.0 - classes as f64 / vehicles.max(1) as f64,
        threads: timed,
        speedup: seconds[0] / seconds[1],
    };
    plot::lines(
        &out.join("fleet_precompute.svg"),
        &format!(
            "{vehicles} vehicles, {classes} classes: wall time (speedup {:.2}×)",
            p.speedup
        ),
        "threads",
        "wall time [s]",
        &[Series::new(
            "median",
            vec![(1.0, seconds[0]), (2.0, seconds[1])],
        )],
    )?;
    Ok(p)
}
