//! `stmpc scale tm`: traffic-manager step time and narrow-phase pair count for random
//! fleets of `S ∈ {10, 100, 1000, 10000}` vehicles.

use super::{csv, median};
use crate::output::plot::{self, Series};
use anyhow::Result;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The traffic manager's step time over the simulated steps, ms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMs {
    /// Median.
    pub median: f64,
    /// Largest.
    pub max: f64,
}

/// One row of the tm study.
#[derive(Debug, Clone, Serialize)]
pub struct TmPoint {
    /// Vehicles.
    pub vehicles: usize,
    /// Median and max TM step (the decision only), ms.
    pub step_ms: StepMs,
    /// Median narrow-phase tests per step.
    pub narrow_tests: f64,
    /// Median requesters per step.
    pub requesters: f64,
    /// The seed's LP count `|I_sw|·(S − 1)`, median.
    pub seed_lp_count: f64,
}

/// `tm`: random fleets of `sizes` vehicles for `steps` steps within `limits`.
pub fn tm(
    out: &Path,
    sizes: &[usize],
    steps: usize,
    limits: &crate::scenario::limits::Limits,
) -> Result<Vec<TmPoint>> {
    let mut points = Vec::new();
    for &s in sizes {
        let mut sc = crate::scenario::random_fleet::random_fleet(s, 5, 200, steps, 11, 10.0);
        sc.limits = *limits;
        let mut fleet = crate::studies::traffic::build_fleet(&sc)?;
        let settings = fleet.settings.tm;
        let (mut t, mut narrow, mut req, mut lp) = (vec![], vec![], vec![], vec![]);
        let mut r = StdRng::seed_from_u64(3);
        for _ in 0..steps {
            let vr = fleet.reports(&|_| false)?;
            let reports: Vec<_> = vr.into_iter().map(|v| v.report).collect();
            let start = Instant::now();
            let dec = stmpc_graph::tm::decide(&reports, &settings)?;
            t.push(1e3 * start.elapsed().as_secs_f64());
            narrow.push(dec.counts.narrow_tests as f64);
            req.push(reports.iter().filter(|x| x.requested.is_some()).count() as f64);
            lp.push(dec.seed_lp_count as f64);
            let d: Vec<Vec<f64>> = (0..s)
                .map(|_| {
                    (0..4)
                        .map(|_| if r.random::<bool>() { 0.03 } else { -0.03 })
                        .collect()
                })
                .collect();
            fleet.step(&|k| d[k].clone(), &|_| false)?;
        }
        let max = t.iter().copied().fold(0.0, f64::max);
        points.push(TmPoint {
            vehicles: s,
            step_ms: StepMs {
                median: median(&mut t),
                max,
            },
            narrow_tests: median(&mut narrow),
            requesters: median(&mut req),
            seed_lp_count: median(&mut lp),
        });
    }
    csv(
        &out.join("tm.csv"),
        "vehicles,median_ms,max_ms,narrow_tests,requesters,seed_lp_count",
        &points
            .iter()
            .map(|p| {
                vec![
                    p.vehicles.to_string(),
                    format!("{:.4}", p.step_ms.median),
                    format!("{:.4}", p.step_ms.max),
                    p.narrow_tests.to_string(),
                    p.requesters.to_string(),
                    p.seed_lp_count.to_string(),
                ]
            })
            .collect::<Vec<_>>(),
    )?;
    plot::lines_log(
        &out.join("tm.svg"),
        "traffic-manager step (median) and narrow-phase tests",
        "vehicles S",
        "step [ms] / narrow-phase tests [count]",
        &[
            Series::new(
                "median step [ms]",
                points
                    .iter()
                    .map(|p| (p.vehicles as f64, p.step_ms.median))
                    .collect(),
            ),
            Series::new(
                "narrow tests",
                points
                    .iter()
                    .map(|p| (p.vehicles as f64, p.narrow_tests))
                    .collect(),
            ),
        ],
    )?;
    Ok(points)
}
