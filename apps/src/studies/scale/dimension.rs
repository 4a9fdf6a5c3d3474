//! `stmpc scale dimension`: random stabilisable systems and chains of integrators,
//! `n ∈ 2..=6`, `m ∈ {1, 2}`: time per Pre step and facets, each point stopped when a step
//! goes over the budget.

use super::{csv, median};
use crate::output::plot::{self, Series};
use anyhow::Result;
use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{one_step, PreMethod};
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

/// One row of the dimension study.
#[derive(Debug, Clone, Serialize)]
pub struct DimensionPoint {
    /// `"chain"` or `"random"`.
    pub kind: String,
    /// State dimension.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// Median time per Pre step, ms (over the steps done).
    pub median_step_ms: f64,
    /// Steps done.
    pub steps: usize,
    /// Facets after the last step.
    pub facets: usize,
    /// Why the point stopped (`"done"`, `"budget"`, or an error).
    pub stopped: String,
}

fn chain(n: usize, m: usize, ts: f64) -> Result<(Mat<f64>, Mat<f64>)> {
    let ac = Mat::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
    let bc = Mat::from_fn(
        n,
        m,
        |i, j| if i == n - 1 - j.min(n - 1) { 1.0 } else { 0.0 },
    );
    Ok(LtiSystem::discretize(&ac, &bc, ts)?)
}

fn random_pair(n: usize, m: usize, r: &mut StdRng) -> Result<(Mat<f64>, Mat<f64>)> {
    for _ in 0..100 {
        let a = Mat::from_fn(n, n, |i, j| {
            f64::from(u8::from(i == j)) + 0.3 * (2.0 * r.random::<f64>() - 1.0) / (n as f64).sqrt()
        });
        let b = Mat::from_fn(n, m, |_, _| 2.0 * r.random::<f64>() - 1.0);
        if stmpc_engine::lqr::check_stabilizable(&a, &b).is_ok() {
            return Ok((a, b));
        }
    }
    anyhow::bail!("no stabilisable random pair found")
}

/// `dimension`: up to `steps` Pre steps per system, a point stopped when one step takes
/// longer than `budget_s` seconds; the random systems are drawn from the RNG seed
/// `rng_seed`.
pub fn dimension(
    out: &Path,
    budget_s: f64,
    steps: usize,
    rng_seed: u64,
) -> Result<Vec<DimensionPoint>> {
    let mut r = StdRng::seed_from_u64(rng_seed);
    let mut points = Vec::new();
    let tol = Tolerance::DEFAULT;
    for kind in ["chain", "random"] {
        for m in [1usize, 2] {
            for n in 2..=6usize {
                if m > n {
                    continue;
                }
                let (a, b) = if kind == "chain" {
                    chain(n, m, 0.1)?
                } else {
                    random_pair(n, m, &mut r)?
                };
                let sys = LtiSystem::new(
                    a,
                    b,
                    HPolytope::from_box(&vec![-10.0; n], &vec![10.0; n])?,
                    HPolytope::from_box(&vec![-1.0; m], &vec![1.0; m])?,
                    Disturbance::Box(AxisBox::symmetric(&vec![0.005; n])?),
                )?;
                let mut t = HPolytope::from_box(&vec![-0.5; n], &vec![0.5; n])?;
                let mut times = Vec::new();
                let mut stopped = "done".to_string();
                for _ in 0..steps {
                    let start = Instant::now();
                    match one_step(&sys, &t, PreMethod::Auto, &tol) {
                        Ok((_, next)) => {
                            t = next;
                            let dt = start.elapsed().as_secs_f64();
                            times.push(1e3 * dt);
                            if dt > budget_s {
                                stopped = format!("budget ({:.2} s > {budget_s} s)", dt);
                                break;
                            }
                        }
                        Err(e) => {
                            stopped = format!("error: {e}");
                            break;
                        }
                    }
                }
                points.push(DimensionPoint {
                    kind: kind.into(),
                    n,
                    m,
                    steps: times.len(),
                    median_step_ms: median(&mut times),
                    facets: t.n_rows(),
                    stopped: stopped.clone(),
                });
                if stopped.starts_with("budget") {
                    break; // larger n only gets slower
                }
            }
        }
    }
    csv(
        &out.join("dimension.csv"),
        "kind,n,m,median_step_ms,steps,facets,stopped",
        &points
            .iter()
            .map(|p| {
                vec![
                    p.kind.clone(),
                    p.n.to_string(),
                    p.m.to_string(),
                    format!("{:.4}", p.median_step_ms),
                    p.steps.to_string(),
                    p.facets.to_string(),
                    format!("\"{}\"", p.stopped),
                ]
            })
            .collect::<Vec<_>>(),
    )?;
    let series: Vec<Series> = ["chain", "random"]
        .iter()
        .flat_map(|k| [1usize, 2].map(|m| (k, m)))
        .map(|(k, m)| {
            Series::new(
                format!("{k}, m = {m}"),
                points
                    .iter()
                    .filter(|p| p.kind == *k && p.m == m && p.steps > 0)
                    .map(|p| (p.n as f64, p.median_step_ms))
                    .collect(),
            )
        })
        .collect();
    plot::lines_log(
        &out.join("dimension.svg"),
        "median time per Pre step",
        "state dimension n",
        "time per Pre step [ms]",
        &series,
    )?;
    Ok(points)
}
