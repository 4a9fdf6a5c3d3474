//! `stmpc scale online`: latency histograms, p50 / p99 / max, of the on-line step over
//! 10⁶ decisions (grid `m = 1`, vehicle `m = 2`).

use super::{csv, grid_system, quantile};
use crate::output::plot::{self, Series};
use anyhow::Result;
use faer::Mat;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use stmpc_engine::controller::{Controller, Cost};
use stmpc_engine::design::Design;
use stmpc_engine::family::FamilySettings;
use stmpc_engine::LtiSystem;

/// Quantiles of the on-line step's latency, µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Latency {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

/// Latency quantiles of one controller.
#[derive(Debug, Clone, Serialize)]
pub struct OnlinePoint {
    /// System.
    pub system: String,
    /// Inputs.
    pub m: usize,
    /// Steps timed.
    pub steps: usize,
    /// p50, p99, max, µs.
    pub micros: Latency,
}

/// A controller of `sys` with the LQR terminal law for `q` (R = I) and `max_sets` sets.
fn controller_for(sys: LtiSystem, q: &Mat<f64>, max_sets: usize) -> Result<Controller> {
    let m = sys.m();
    let d = Design::new(sys)
        .lqr(q.clone(), Mat::identity(m, m))
        .family(FamilySettings {
            max_sets,
            ..Default::default()
        })
        .cost(Cost::FASTEST)
        .build()
        .map_err(crate::studies::design::design_error)?;
    Ok(d.controller)
}

fn vehicle_controller() -> Result<Controller> {
    let m = crate::scenario::random_fleet::seed_model();
    let q = Mat::from_fn(4, 4, |i, j| m.Q[i][j]);
    controller_for(
        stmpc_engine::seed::double_integrator([20.0, 15.0], 0.07)?,
        &q,
        20,
    )
}

fn grid_controller() -> Result<Controller> {
    controller_for(grid_system(1.0)?, &Mat::identity(2, 2), 219)
}

/// `online`: `steps` timed decisions per controller over states drawn from its DoA.
pub fn online(out: &Path, steps: usize) -> Result<Vec<OnlinePoint>> {
    let mut points = Vec::new();
    let mut hist_series = Vec::new();
    let mut rows = Vec::new();
    for (name, ctrl) in [
        ("grid", grid_controller()?),
        ("vehicle", vehicle_controller()?),
    ] {
        let fam = ctrl.family();
        let states = stmpc_engine::simulate::sample_states(&fam.sets[fam.n()], 4096, 1)?;
        let mut lat = Vec::with_capacity(steps);
        for k in 0..steps {
            let x = &states[k % states.len()];
            let start = Instant::now();
            let d = ctrl.step(x)?;
            lat.push(start.elapsed().as_secs_f64() * 1e6);
            std::hint::black_box(d);
        }
        lat.sort_by(f64::total_cmp);
        let m = ctrl.system().m();
        points.push(OnlinePoint {
            system: name.into(),
            m,
            steps,
            micros: Latency {
                p50: quantile(&lat, 0.5),
                p99: quantile(&lat, 0.99),
                max: lat.last().copied().unwrap_or(0.0),
            },
        });
        // log-spaced histogram, 10 bins per decade from 0.1 µs
        let mut counts = vec![0usize; 60];
        for v in &lat {
            let b = ((v.max(0.1) / 0.1).log10() * 10.0).floor() as usize;
            counts[b.min(59)] += 1;
        }
        let mut pts = Vec::new();
        for (b, c) in counts.iter().enumerate() {
            let lo = 0.1 * 10f64.powf(b as f64 / 10.0);
            let hi = 0.1 * 10f64.powf((b + 1) as f64 / 10.0);
            rows.push(vec![
                name.to_string(),
                format!("{lo:.4}"),
                format!("{hi:.4}"),
                c.to_string(),
            ]);
            if *c > 0 {
                pts.push(((lo * hi).sqrt().log10(), *c as f64));
            }
        }
        hist_series.push(Series::new(format!("{name} (m = {m})"), pts));
    }
    csv(
        &out.join("online_histogram.csv"),
        "system,lo_us,hi_us,count",
        &rows,
    )?;
    plot::lines_log(
        &out.join("online.svg"),
        &format!("online step latency over {steps} decisions"),
        "log₁₀(latency / µs)",
        "decisions per bin [count]",
        &hist_series,
    )?;
    Ok(points)
}
