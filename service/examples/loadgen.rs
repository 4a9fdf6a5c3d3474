//! Load generator (loopback only, bounded): starts a server on `127.0.0.1:0` with a
//! fresh database, stores two families (the grid generator to N = 198 sets and a small
//! one of 4 sets), then measures cached lookups by hash: `REQUESTS` requests (default
//! 10,000) from `CLIENTS` threads (default 32), each with its own keep-alive
//! connection, for each family and format; prints p50, p99, max and the throughput.
//!
//! `cargo run --release -p stmpc-service --example loadgen [REQUESTS] [CLIENTS] [FAMILY]`
//! (`FAMILY`: `grid` or `small` for one family only)
#![allow(clippy::unwrap_used, clippy::panic, missing_docs)]

use faer::Mat;
use std::time::{Duration, Instant};
use stmpc_engine::design::Design;
use stmpc_engine::family::FamilySettings;
use stmpc_geometry::HPolytope;
use stmpc_service::client::Client;
use stmpc_service::spec::{BodyFormat, DesignSpec};

fn grid_spec(n: usize, x: f64) -> DesignSpec {
    let sys = stmpc_engine::seed::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-x, -60.0], &[x, 60.0]).unwrap())
        .unwrap();
    let p = Design::new(sys.clone())
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .require(HPolytope::from_box(&[-x, -0.8], &[x, 0.8]).unwrap())
        .family(FamilySettings::fixed(n))
        .prepare()
        .unwrap();
    DesignSpec {
        system: sys.to_json(),
        settings: p.settings,
        contains_plus_terminal: Vec::new(),
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let requests = args.first().copied().unwrap_or(10_000).min(1_000_000);
    let clients = args.get(1).copied().unwrap_or(32).clamp(1, 256);
    let db = std::env::temp_dir().join(format!("stmpc-loadgen-{}.db", std::process::id()));
    let mut cfg = stmpc_service::ServerConfig::new(db.clone());
    cfg.addr = "127.0.0.1:0".parse().unwrap();
    cfg.token = Some("loadgen-token-0123456789".into());
    let server = stmpc_service::start(cfg, None).unwrap();
    let url = server.url();
    let token = Some("loadgen-token-0123456789".to_string());
    let c = Client::new(&url, token.clone());
    let wait = Duration::from_secs(120);
    let mut families = Vec::new();
    for (name, spec) in [
        ("grid N = 198", grid_spec(400, 200.0)),
        ("small N = 4", grid_spec(4, 20.0)),
    ] {
        let body = serde_json::to_vec(&spec).unwrap();
        let t = Instant::now();
        let (hash, json) = c
            .design(&body, BodyFormat::Json, false, wait, &mut |_| {})
            .unwrap();
        let npz = c.family(&hash, true).unwrap();
        println!(
            "{name}: computed and stored in {:.1} ms; JSON {} bytes, npz {} bytes",
            1e3 * t.elapsed().as_secs_f64(),
            json.len(),
            npz.len()
        );
        families.push((name, hash));
    }
    // a third argument keeps only the families whose name starts with it (`small`)
    let only = std::env::args().nth(3).unwrap_or_default();
    for (name, hash) in families
        .iter()
        .filter(|(n, _)| n.starts_with(only.as_str()))
    {
        for format in ["npz", "json"] {
            let path = format!("/v1/families/{hash}?format={format}");
            let per = requests.div_ceil(clients);
            let t = Instant::now();
            let mut lat: Vec<f64> = std::thread::scope(|s| {
                let hs: Vec<_> = (0..clients)
                    .map(|_| {
                        let (url, token, path) = (url.clone(), token.clone(), path.clone());
                        s.spawn(move || {
                            let c = Client::new(&url, token);
                            (0..per)
                                .map(|_| {
                                    let t = Instant::now();
                                    let a = c.get(&path).unwrap();
                                    assert_eq!(a.status, 200);
                                    t.elapsed().as_secs_f64()
                                })
                                .collect::<Vec<_>>()
                        })
                    })
                    .collect();
                hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
            });
            let wall = t.elapsed().as_secs_f64();
            lat.sort_by(f64::total_cmp);
            println!(
                "{name}, {format}: {} requests, {clients} clients: p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms, {:.0} requests/s",
                lat.len(),
                1e3 * quantile(&lat, 0.5),
                1e3 * quantile(&lat, 0.99),
                1e3 * lat[lat.len() - 1],
                lat.len() as f64 / wall
            );
        }
    }
    let m = String::from_utf8(c.get("/v1/metrics").unwrap().body).unwrap();
    for l in m.lines().filter(|l| {
        l.starts_with("stmpc_http_5xx_total") || l.starts_with("stmpc_computations_total")
    }) {
        println!("{l}");
    }
    drop(server);
    for ext in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{ext}", db.display()));
    }
}
