//! `stmpc scale`: the scaling studies (CSV plus an SVG per study).
//!
//! * `families`: the grid generator's family for `N ∈ {50, 100, 219, 500, 1000, 2000}`
//!   (or until it stops growing): time per set, cumulative time, facets, bytes per set.
//!   With the seed's `X` the family converges at `N = 198`; `--x-scale k` widens `X` by
//!   `k` so that it keeps growing.
//! * `dimension`: random stabilisable systems and chains of integrators, `n ∈ 2..=6`,
//!   `m ∈ {1, 2}`: time per Pre step and facets, each point stopped when a step goes over
//!   the budget.
//! * `fleet-precompute`: 1,000 vehicles of 50 classes; wall time on 1 and on 2 threads
//!   (rayon pools), speedup, cache hit rate (vehicles sharing a class share one family).
//! * `tm`: traffic-manager step time and narrow-phase pair count for `S ∈ {10, 100, 1000,
//!   10000}`.
//! * `online`: latency histograms, p50 / p99 / max, over 10⁶ steps (grid `m = 1`,
//!   vehicle `m = 2`).

use crate::output::plot::{self, Series};
use anyhow::{Context, Result};
use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use std::time::Instant;
use stmpc_engine::controller::{Controller, Cost};
use stmpc_engine::design::{Design, NoProgress};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{controllable_family, one_step, FamilySettings, PreMethod};
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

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

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[v.len() / 2]
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// The grid generator with `X` widened by `x_scale`.
fn grid_system(x_scale: f64) -> Result<LtiSystem> {
    let base = stmpc_engine::seed::grid_generator(0.1)?;
    let x = HPolytope::from_box(
        &[-200.0 * x_scale, -60.0 * x_scale],
        &[200.0 * x_scale, 60.0 * x_scale],
    )?;
    Ok(base.with_state_constraints(x)?)
}

/// `T⁰` of the grid generator (LQR with `Q = I`, `R = I`; the design's checks hold), for
/// the family timings.
fn grid_terminal(sys: &LtiSystem) -> Result<HPolytope> {
    let p = Design::new(sys.clone())
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .prepare()
        .map_err(crate::studies::design::design_error)?;
    Ok(p.terminal.set)
}

/// One row of the families study.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyPoint {
    /// Requested `N`.
    pub n_target: usize,
    /// `N` reached.
    pub n: usize,
    /// Median time of the family over `reps` repetitions, ms.
    pub median_ms: f64,
    /// Min and max over the repetitions, ms.
    pub range_ms: [f64; 2],
    /// Total facets over the family.
    pub facets: usize,
    /// Bytes of the H-representations (8·rows·(n+1)).
    pub bytes: usize,
}

/// `families`.
pub fn families(out: &Path, x_scale: f64, reps: usize) -> Result<Vec<FamilyPoint>> {
    let sys = grid_system(x_scale)?;
    let t0 = grid_terminal(&sys)?;
    let mut points = Vec::new();
    let mut per_set: Vec<Vec<String>> = Vec::new();
    for &n_target in &[50usize, 100, 219, 500, 1000, 2000] {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..reps.max(1) {
            let mut stamps = Vec::new();
            let start = Instant::now();
            let fam = controllable_family(
                &sys,
                &t0,
                &FamilySettings {
                    max_sets: n_target,
                    ..Default::default()
                },
                &mut |p| {
                    stamps.push((p.index, p.facets, start.elapsed().as_secs_f64()));
                    true
                },
            )?;
            times.push(1e3 * start.elapsed().as_secs_f64());
            last = Some((fam, stamps));
        }
        let Some((fam, stamps)) = last else { continue };
        if n_target == 2000 || fam.n() < n_target {
            let mut prev = 0.0;
            for (l, facets, t) in &stamps {
                per_set.push(vec![
                    l.to_string(),
                    facets.to_string(),
                    format!("{:.3}", 1e6 * (t - prev)),
                    format!("{:.4}", 1e3 * t),
                    (8 * facets * 3).to_string(),
                ]);
                prev = *t;
            }
        }
        let facets: usize = fam.sets.iter().map(|s| s.n_rows()).sum();
        let range = [
            times.iter().copied().fold(f64::INFINITY, f64::min),
            times.iter().copied().fold(0.0, f64::max),
        ];
        points.push(FamilyPoint {
            n_target,
            n: fam.n(),
            median_ms: median(&mut times),
            range_ms: range,
            facets,
            bytes: 8 * facets * 3,
        });
        if fam.n() < n_target {
            break; // the family stopped growing
        }
    }
    csv(
        &out.join("families.csv"),
        "n_target,n,median_ms,min_ms,max_ms,total_facets,bytes",
        &points
            .iter()
            .map(|p| {
                vec![
                    p.n_target.to_string(),
                    p.n.to_string(),
                    format!("{:.3}", p.median_ms),
                    format!("{:.3}", p.range_ms[0]),
                    format!("{:.3}", p.range_ms[1]),
                    p.facets.to_string(),
                    p.bytes.to_string(),
                ]
            })
            .collect::<Vec<_>>(),
    )?;
    csv(
        &out.join("families_per_set.csv"),
        "l,facets,time_us,cumulative_ms,bytes",
        &per_set,
    )?;
    let cum: Vec<(f64, f64)> = per_set
        .iter()
        .filter_map(|r| Some((r[0].parse().ok()?, r[3].parse().ok()?)))
        .collect();
    let fac: Vec<(f64, f64)> = per_set
        .iter()
        .filter_map(|r| Some((r[0].parse().ok()?, r[1].parse().ok()?)))
        .collect();
    plot::panels(
        &out.join("families.svg"),
        "set index l",
        &[
            (
                format!("grid family, X × {x_scale}: cumulative time"),
                "ms".into(),
                vec![Series::new("cumulative", cum)],
            ),
            (
                "facets of Tˡ".into(),
                "facets".into(),
                vec![Series::new("facets", fac)],
            ),
        ],
    )?;
    Ok(points)
}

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

/// `dimension`.
pub fn dimension(
    out: &Path,
    budget_s: f64,
    steps: usize,
    seed: u64,
) -> Result<Vec<DimensionPoint>> {
    let mut r = StdRng::seed_from_u64(seed);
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
        "n",
        "ms",
        &series,
    )?;
    Ok(points)
}

/// The fleet-precompute study's result.
#[derive(Debug, Clone, Serialize)]
pub struct PrecomputePoint {
    /// Vehicles.
    pub vehicles: usize,
    /// Classes (distinct families).
    pub classes: usize,
    /// Cache hit rate `1 − classes/vehicles`.
    pub cache_hit_rate: f64,
    /// Median wall time on 1 and on 2 threads, s.
    pub seconds: [f64; 2],
    /// Min–max per thread count, s.
    pub ranges: [[f64; 2]; 2],
    /// `seconds[0]/seconds[1]`.
    pub speedup: f64,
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
    let mut seconds = [0.0; 2];
    let mut ranges = [[0.0; 2]; 2];
    let mut rows = Vec::new();
    for (k, threads) in [1usize, 2].iter().enumerate() {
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
        ranges[k] = [
            times.iter().copied().fold(f64::INFINITY, f64::min),
            times.iter().copied().fold(0.0, f64::max),
        ];
        seconds[k] = median(&mut times);
    }
    csv(&out.join("fleet_precompute.csv"), "threads,seconds", &rows)?;
    let p = PrecomputePoint {
        vehicles,
        classes,
        cache_hit_rate: 1.0 - classes as f64 / vehicles.max(1) as f64,
        seconds,
        ranges,
        speedup: seconds[0] / seconds[1],
    };
    plot::lines(
        &out.join("fleet_precompute.svg"),
        &format!(
            "{vehicles} vehicles, {classes} classes: wall time (speedup {:.2}×)",
            p.speedup
        ),
        "threads",
        "s",
        &[Series::new(
            "median",
            vec![(1.0, seconds[0]), (2.0, seconds[1])],
        )],
    )?;
    Ok(p)
}

/// One row of the tm study.
#[derive(Debug, Clone, Serialize)]
pub struct TmPoint {
    /// Vehicles.
    pub vehicles: usize,
    /// Median and max TM step (the decision only), ms.
    pub step_ms: [f64; 2],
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
        let mut fleet = crate::studies::fleet::build_fleet(&sc)?;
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
            step_ms: [median(&mut t), max],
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
                    format!("{:.4}", p.step_ms[0]),
                    format!("{:.4}", p.step_ms[1]),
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
        "ms / tests",
        &[
            Series::new(
                "median step [ms]",
                points
                    .iter()
                    .map(|p| (p.vehicles as f64, p.step_ms[0]))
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
    pub micros: [f64; 3],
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
        .build(&mut NoProgress)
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
            micros: [
                quantile(&lat, 0.5),
                quantile(&lat, 0.99),
                lat.last().copied().unwrap_or(0.0),
            ],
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
        "log10(latency / µs)",
        "count",
        &hist_series,
    )?;
    Ok(points)
}
