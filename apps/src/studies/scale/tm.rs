//! `stmpc scale tm`: traffic-manager decision time and narrow-phase pair count for random
//! fleets of `S ∈ {10, 100, 1000, 10000}` vehicles. The fleet runs under the fair rule;
//! each step's reports are decided twice, by the fair rule and by the thesis's, and both
//! decisions are timed (the waiting study of the same command is [`super::waiting`]).

use super::{csv, median};
use crate::output::plot::{self, Series};
use anyhow::Result;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use stmpc_graph::tm::{TmRule, TmSettings};

/// The traffic manager's step time over the simulated steps, ms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMs {
    /// Median.
    pub median: f64,
    /// Largest.
    pub max: f64,
    /// The step of the largest (0: the first, at which every vehicle requests).
    pub max_at_step: usize,
}

impl StepMs {
    /// Of the times `t`, one per step (sorted here).
    fn of(t: &mut [f64]) -> Self {
        let (max_at_step, max) =
            t.iter()
                .copied()
                .enumerate()
                .fold((0, 0.0), |a, (k, x)| if x > a.1 { (k, x) } else { a });
        StepMs {
            median: median(t),
            max,
            max_at_step,
        }
    }
}

/// One row of the tm study.
#[derive(Debug, Clone, Serialize)]
pub struct TmPoint {
    /// Vehicles.
    pub vehicles: usize,
    /// Median and max TM step (the decision only) under the fair rule, ms.
    pub step_ms: StepMs,
    /// The same under the thesis's rule, on the same reports, ms.
    pub thesis_rule_step_ms: StepMs,
    /// Median narrow-phase tests per step.
    pub narrow_tests: f64,
    /// Median requesters per step.
    pub requesters: f64,
    /// The thesis's LP count `|I_sw|·(S − 1)`, median.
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
        let settings = TmSettings {
            rule: TmRule::Fair,
            ..fleet.settings.tm
        };
        let thesis = TmSettings {
            rule: TmRule::Seed,
            ..settings
        };
        let (mut t, mut t_seed) = (vec![], vec![]);
        let (mut narrow, mut req, mut lp) = (vec![], vec![], vec![]);
        let mut r = StdRng::seed_from_u64(3);
        for step in 0..steps {
            let vr = fleet.reports(&|_| false)?;
            let reports: Vec<_> = vr.into_iter().map(|v| v.report).collect();
            // both rules on the same reports, in alternating order (caches)
            let timed = |st: &TmSettings| -> Result<(f64, stmpc_graph::tm::TmDecision)> {
                let start = Instant::now();
                let d = stmpc_graph::tm::decide(&reports, st)?;
                Ok((1e3 * start.elapsed().as_secs_f64(), d))
            };
            let (ms_seed, ms, dec) = if step % 2 == 0 {
                let (a, _) = timed(&thesis)?;
                let (b, d) = timed(&settings)?;
                (a, b, d)
            } else {
                let (b, d) = timed(&settings)?;
                let (a, _) = timed(&thesis)?;
                (a, b, d)
            };
            t_seed.push(ms_seed);
            t.push(ms);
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
        points.push(TmPoint {
            vehicles: s,
            step_ms: StepMs::of(&mut t),
            thesis_rule_step_ms: StepMs::of(&mut t_seed),
            narrow_tests: median(&mut narrow),
            requesters: median(&mut req),
            seed_lp_count: median(&mut lp),
        });
    }
    csv(
        &out.join("tm.csv"),
        "vehicles,median_ms,max_ms,thesis_rule_median_ms,thesis_rule_max_ms,narrow_tests,requesters,seed_lp_count",
        &points
            .iter()
            .map(|p| {
                vec![
                    p.vehicles.to_string(),
                    format!("{:.4}", p.step_ms.median),
                    format!("{:.4}", p.step_ms.max),
                    format!("{:.4}", p.thesis_rule_step_ms.median),
                    format!("{:.4}", p.thesis_rule_step_ms.max),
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
                "median decision, fair rule [ms]",
                points
                    .iter()
                    .map(|p| (p.vehicles as f64, p.step_ms.median))
                    .collect(),
            ),
            Series::new(
                "median decision, thesis's rule [ms]",
                points
                    .iter()
                    .map(|p| (p.vehicles as f64, p.thesis_rule_step_ms.median))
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
