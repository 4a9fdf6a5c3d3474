//! The single-generator study (section 3.3): ST-MPC against the competitor of the seed's
//! reference [34], `u = sat(−α(δ − δ*) − βω, ±6)` with α = 2.5, β = 0.8, on the same
//! model, sampling and disturbance realisation.

use crate::design::{design, Designed};
use crate::scenario::Scenario;
use anyhow::{Context, Result};
use serde::Serialize;
use std::io::Write;
use stmpc_engine::simulate::{simulate, DisturbanceSource};
use stmpc_engine::terminal::TerminalMethod;

/// What the study reports.
#[derive(Debug, Serialize)]
pub struct GridSummary {
    /// Scenario name.
    pub scenario: String,
    /// mRPI α, s, ε and T⁰'s facets.
    pub alpha: f64,
    /// Terms `s`.
    pub s: usize,
    /// Accuracy ε of the mRPI approximation.
    pub epsilon: f64,
    /// Facets of T⁰.
    pub terminal_facets: usize,
    /// `N` computed and why the recursion stopped.
    pub n_sets: usize,
    /// Stopping status.
    pub status: String,
    /// Family time, seconds.
    pub family_seconds: f64,
    /// `l` with `x₀ ∈ Tˡ` (seed: 92).
    pub x0_index: Option<usize>,
    /// Time to transient stability (|ω| ≤ ε_ω from then on), seconds: ST-MPC.
    pub t_s_stmpc: Option<f64>,
    /// Same for the competitor.
    pub t_s_competitor: Option<f64>,
    /// The bound `N·T_s`.
    pub t_s_bound: f64,
}

/// Runs the study, writing `grid_timeseries.csv` and `grid_summary.json` into `out`.
pub fn run(
    s: &Scenario,
    out: &std::path::Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<GridSummary> {
    let d: Designed = design(s, progress)?;
    let study = s
        .study
        .as_ref()
        .context("study: the grid study needs [study] x0 and steps")?;
    let ts = s.system.T_s.unwrap_or(0.2);
    let fam = d.ctrl.family();
    let (alpha, sv, eps) = match d.t0.method {
        TerminalMethod::MrpiOuter {
            alpha, s, epsilon, ..
        } => (alpha, s, epsilon),
        _ => (f64::NAN, 0, f64::NAN),
    };
    let x0_index = d.ctrl.membership_index(&study.x0);
    if x0_index.is_none() {
        let err = d.ctrl.step(&study.x0).err().map_or_else(
            || "outside the domain of attraction".to_string(),
            |e| e.to_string(),
        );
        anyhow::bail!("study.x0: {err}");
    }
    // one disturbance realisation for both controllers
    let probe = simulate(
        &d.ctrl,
        &[0.0, 0.0],
        study.steps,
        &DisturbanceSource::Uniform { seed: study.seed },
    )?;
    let seq = DisturbanceSource::Sequence {
        values: probe.d.clone(),
    };
    let xi_w = s
        .terminal
        .region
        .as_ref()
        .map_or(f64::INFINITY, |r| r.hi[1]);
    let settle = |xs: &[Vec<f64>]| {
        xs.iter()
            .rposition(|x| x[1].abs() > xi_w)
            .map_or(Some(0.0), |k| {
                if k + 1 < xs.len() {
                    Some((k + 1) as f64 * ts)
                } else {
                    None
                }
            })
    };
    let (t_s_stmpc, stmpc_x, stmpc_u) = match x0_index {
        Some(_) => {
            let tr = simulate(&d.ctrl, &study.x0, study.steps, &seq)?;
            (settle(&tr.x), tr.x, tr.u)
        }
        None => (None, Vec::new(), Vec::new()),
    };
    // competitor on the same model
    let (mut x, mut cx, mut cu) = (study.x0.clone(), vec![study.x0.clone()], Vec::new());
    for dk in &probe.d {
        let u = (-2.5 * x[0] - 0.8 * x[1]).clamp(s.system.U.lo[0], s.system.U.hi[0]);
        let nx = d.sys.step(&x, &[u]);
        x = nx.iter().zip(dk).map(|(a, b)| a + b).collect();
        cx.push(x.clone());
        cu.push(u);
    }
    let t_s_competitor = settle(&cx);
    std::fs::create_dir_all(out)?;
    let mut csv = std::fs::File::create(out.join("grid_timeseries.csv"))?;
    writeln!(
        csv,
        "t,delta_stmpc,omega_stmpc,u_stmpc,delta_competitor,omega_competitor,u_competitor"
    )?;
    for k in 0..cx.len() {
        let st = stmpc_x
            .get(k)
            .map_or(",".to_string(), |x| format!("{},{}", x[0], x[1]));
        let su = stmpc_u
            .get(k)
            .map_or(String::new(), |u| format!("{}", u[0]));
        let cu_k = cu.get(k).map_or(String::new(), |u| format!("{u}"));
        writeln!(
            csv,
            "{},{st},{su},{},{},{cu_k}",
            k as f64 * ts,
            cx[k][0],
            cx[k][1]
        )?;
    }
    let summary = GridSummary {
        scenario: s.name.clone(),
        alpha,
        s: sv,
        epsilon: eps,
        terminal_facets: d.t0.facets,
        n_sets: fam.n(),
        status: format!("{:?}", fam.status),
        family_seconds: d.family_seconds,
        x0_index,
        t_s_stmpc,
        t_s_competitor,
        t_s_bound: fam.n() as f64 * ts,
    };
    std::fs::write(
        out.join("grid_summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    Ok(summary)
}
