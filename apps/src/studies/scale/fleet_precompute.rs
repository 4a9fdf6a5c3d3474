//! `stmpc scale fleet-precompute`: the design of every class of a random fleet (1,000
//! vehicles of 50 classes) on 1 and on 2 threads (rayon pools): wall time, speedup, cache
//! hit rate (vehicles sharing a class share one family). With `--served`, the same fleet
//! also through a `stmpc serve` server on loopback in the same run (cold: a fresh
//! database; warm: submitted again), end to end as `stmpc fleet --server` sees it.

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
    /// The same fleet through a server (`--served`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub served: Option<Served>,
}

/// The fleet's classes designed by a `stmpc serve` server on `127.0.0.1:0` (a fresh
/// database) as [`crate::serve::fleet_client::design_classes_remote`] does it: the canonical
/// designs prepared here (LQR, `T⁰`), one `POST /v1/fleets`, every job followed, every
/// family fetched as JSON and loaded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Served {
    /// The server's worker threads.
    pub workers: usize,
    /// Cold (nothing cached), s.
    pub cold_s: f64,
    /// Warm (the same fleet submitted again: every class cached), s.
    pub warm_s: f64,
    /// Of the warm time, preparing the canonical designs here (LQR, `T⁰`, checks), s.
    pub warm_prepare_s: f64,
    /// The service's part of a warm submission: the prepared fleet posted (every class
    /// answered from the cache) and every family's `.npz` fetched, without loading them, s.
    pub warm_service_s: f64,
    /// `cold_s` over the in-process median on as many threads as the server has workers.
    pub cold_over_in_process: f64,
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
    served: bool,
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
            let designed = pool.install(|| crate::studies::traffic::design_classes(&s))?;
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
    let served = if served {
        Some(through_server(&s, 2, seconds[1])?)
    } else {
        None
    };
    let p = PrecomputePoint {
        vehicles,
        classes,
        cache_hit_rate: 1.0 - classes as f64 / vehicles.max(1) as f64,
        threads: timed,
        speedup: seconds[0] / seconds[1],
        served,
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

/// [`Served`]: a server with `workers` workers on a fresh database in a temporary
/// directory (removed after), stopped before returning.
fn through_server(
    s: &crate::scenario::vehicles::FleetScenario,
    workers: usize,
    in_process_s: f64,
) -> Result<Served> {
    let dir = std::env::temp_dir().join(format!("stmpc-scale-served-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut cfg = stmpc_service::ServerConfig::new(dir.join("served.db"));
    cfg.addr = std::net::SocketAddr::from(([127, 0, 0, 1], 0));
    cfg.workers = workers;
    cfg.queue_capacity = cfg.queue_capacity.max(s.fleet.classes.len());
    let server = stmpc_service::start(cfg, None)?;
    let remote = crate::serve::fleet_client::Remote {
        url: server.url(),
        token: None,
        timeout: std::time::Duration::from_secs(3600),
    };
    let timed = |what: &str| -> Result<f64> {
        let start = Instant::now();
        let designed =
            crate::serve::fleet_client::design_classes_remote(s, &remote, &mut |_, _| {})
                .with_context(|| format!("{what} submission"))?;
        anyhow::ensure!(
            designed.len() == s.fleet.classes.len(),
            "{what}: {} classes",
            designed.len()
        );
        Ok(start.elapsed().as_secs_f64())
    };
    let cold_s = timed("cold")?;
    let warm_s = timed("warm")?;
    let start = Instant::now();
    let spec = crate::serve::fleet_client::fleet_spec(s)?;
    let warm_prepare_s = start.elapsed().as_secs_f64();
    let body = serde_json::to_vec(&spec)?;
    let client = stmpc_service::client::Client::new(&remote.url, None);
    let start = Instant::now();
    let answer = client.submit(
        "/v1/fleets",
        &body,
        stmpc_service::spec::BodyFormat::Json,
        remote.timeout,
    )?;
    anyhow::ensure!(answer["pending"] == 0, "warm: {answer}");
    for class in answer["classes"]
        .as_object()
        .into_iter()
        .flat_map(|m| m.values())
    {
        let hash = class["hash"].as_str().unwrap_or_default();
        client.family(hash, true)?;
    }
    let warm_service_s = start.elapsed().as_secs_f64();
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(Served {
        workers,
        cold_s,
        warm_s,
        warm_prepare_s,
        warm_service_s,
        cold_over_in_process: cold_s / in_process_s,
    })
}
