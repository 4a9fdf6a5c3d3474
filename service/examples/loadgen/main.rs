//! Load generator (loopback only, bounded in count and time). Starts a server on
//! `127.0.0.1:0` with a fresh database (or uses `--url` and `--token-file`), then:
//!
//! * `lookup` (the default): stores two families (the grid generator, N = 198, and a
//!   small one of 4 sets) and measures cached lookups by hash: `--requests` (10,000)
//!   from `--clients` (32) concurrent clients, each with its own keep-alive connection,
//!   for each family and format; prints p50, p99, max and requests/s. `--client async`
//!   (the default) runs the clients as tasks on a tokio runtime of `--client-threads`
//!   (1) threads with a minimal HTTP/1.1 client (`http.rs`); `--client ureq` as OS
//!   threads with the blocking [`Client`] of `stmpc fleet --server`; `both` runs both
//!   side by side. `--ceiling` also measures a bare axum handler answering the same
//!   bytes on a runtime like the server's (the most this HTTP stack gives here).
//! * `mixed`: `--clients` (64) clients for `--seconds` (60) of mixed requests (`mixed.rs`):
//!   counts by kind and status, p50/p99 per kind, peak RSS; exits nonzero on any 5xx or
//!   transport error.
//!
//! `cargo run --release -p stmpc-service --example loadgen -- [lookup|mixed] [--requests N]
//! [--clients C] [--family grid|small] [--client async|ureq|both] [--client-threads T]
//! [--ceiling] [--seconds S] [--url URL [--token-file F] [--server-pid PID]]`; `--help`
//! lists the options and their ranges.
#![allow(clippy::unwrap_used, clippy::panic, missing_docs)]

mod http;
mod mixed;

use faer::Mat;
use std::net::SocketAddr;
use std::time::{Duration, Instant};
use stmpc_engine::design::Design;
use stmpc_engine::family::FamilySettings;
use stmpc_geometry::HPolytope;
use stmpc_service::client::Client;
use stmpc_service::spec::{BodyFormat, DesignSpec};

pub const TOKEN: &str = "loadgen-token-0123456789";

/// The command line (`--help` prints it).
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "loadgen",
    about = "Load generator of stmpc serve (loopback only, bounded in count and time)"
)]
pub struct Args {
    /// `lookup`: cached lookups by hash; `mixed`: the mixed load of every route.
    #[arg(default_value = "lookup", value_parser = ["lookup", "mixed"])]
    pub mode: String,
    /// Lookups per family and format (`lookup`).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub requests: u32,
    /// Concurrent clients (default: 32 for `lookup`, 64 for `mixed`).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub clients: Option<u16>,
    /// Only the families whose name starts with this (`grid`, `small`; `lookup`).
    #[arg(long, default_value = "")]
    pub family: String,
    /// The lookup clients: async tasks, ureq threads, or both (`lookup`).
    #[arg(long, default_value = "async", value_parser = ["async", "ureq", "both"])]
    pub client: String,
    /// Threads of the async clients' runtime.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=64))]
    pub client_threads: u8,
    /// Also measure a bare axum handler answering the same bytes (`lookup`).
    #[arg(long)]
    pub ceiling: bool,
    /// Seconds of the mixed load, 0.1 … 3600 (`mixed`).
    #[arg(long, default_value_t = 60.0, value_parser = seconds)]
    pub seconds: f64,
    /// Load this server instead of an in-process one on a fresh database.
    #[arg(long)]
    pub url: Option<String>,
    /// The token of `--url` (none: a server without one).
    #[arg(long)]
    pub token_file: Option<String>,
    /// The pid of the `--url` server, to report its peak RSS.
    #[arg(long)]
    pub server_pid: Option<u32>,
}

fn seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.1..=3600.0).contains(&v) => Ok(v),
        Ok(v) => Err(format!("{v} is not in 0.1 … 3600")),
        Err(e) => Err(e.to_string()),
    }
}

impl Args {
    /// The concurrent clients, or `default`.
    pub fn clients_or(&self, default: usize) -> usize {
        self.clients.map_or(default, usize::from)
    }
}

/// The grid generator with `X = [−x, x] × [−60, 60]` and `N` sets.
pub fn grid_spec(n: usize, x: f64) -> DesignSpec {
    let sys = stmpc_engine::thesis::grid_generator(0.1)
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
        time_budget_s: None,
    }
}

pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

/// `VmHWM` and `VmRSS` of `/proc/PID/status` (`self` for this process), MiB.
pub fn memory(pid: &str) -> (f64, f64) {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let kib = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (kib("VmHWM:") / 1024.0, kib("VmRSS:") / 1024.0)
}

/// The server to load: an in-process one on a fresh database, or `--url`.
pub struct Target {
    pub url: String,
    pub addr: SocketAddr,
    pub token: Option<String>,
    _server: Option<stmpc_service::Running>,
    db: Option<std::path::PathBuf>,
}

impl Target {
    pub fn new(a: &Args) -> Target {
        if let Some(url) = &a.url {
            let token = a
                .token_file
                .as_ref()
                .map(|f| stmpc_service::server::read_token_file(std::path::Path::new(f)).unwrap());
            return Target {
                addr: addr_of(url),
                url: url.clone(),
                token,
                _server: None,
                db: None,
            };
        }
        let db = std::env::temp_dir().join(format!("stmpc-loadgen-{}.db", std::process::id()));
        let mut cfg = stmpc_service::ServerConfig::new(db.clone());
        cfg.addr = "127.0.0.1:0".parse().unwrap();
        cfg.token = Some(TOKEN.into());
        let server = stmpc_service::start(cfg, None).unwrap();
        Target {
            url: server.url(),
            addr: server.addr(),
            token: Some(TOKEN.into()),
            _server: Some(server),
            db: Some(db),
        }
    }

    pub fn client(&self) -> Client {
        Client::new(&self.url, self.token.clone())
    }

    /// The server's metrics lines starting with `prefix`.
    pub fn metrics(&self, prefixes: &[&str]) -> Vec<String> {
        let m = String::from_utf8(self.client().get("/v1/metrics").unwrap().body).unwrap();
        m.lines()
            .filter(|l| prefixes.iter().any(|p| l.starts_with(p)))
            .map(str::to_string)
            .collect()
    }
}

impl Drop for Target {
    fn drop(&mut self) {
        drop(self._server.take());
        if let Some(db) = &self.db {
            for ext in ["", "-wal", "-shm"] {
                let _ = std::fs::remove_file(format!("{}{ext}", db.display()));
            }
        }
    }
}

fn addr_of(url: &str) -> SocketAddr {
    use std::net::ToSocketAddrs;
    let hostport = url.trim_start_matches("http://").trim_end_matches('/');
    hostport.to_socket_addrs().unwrap().next().unwrap()
}

/// `per` requests of `path` from each of `clients` tasks on a runtime of `threads`
/// threads; each answer must be 200 with `len` bytes. The latencies, seconds.
pub fn lookups_async(
    addr: SocketAddr,
    token: Option<&str>,
    path: &str,
    (clients, per, threads): (usize, usize, usize),
    len: usize,
) -> Vec<f64> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(threads)
        .thread_name("loadgen-client")
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let tasks: Vec<_> = (0..clients)
            .map(|_| {
                let (token, path) = (token.map(str::to_string), path.to_string());
                tokio::spawn(async move {
                    let mut c = http::Conn::open(addr, token.as_deref()).await.unwrap();
                    let mut lat = Vec::with_capacity(per);
                    for _ in 0..per {
                        let t = Instant::now();
                        let status = c.request("GET", &path, "", b"").await.unwrap();
                        lat.push(t.elapsed().as_secs_f64());
                        assert_eq!((status, c.body().len()), (200, len));
                    }
                    lat
                })
            })
            .collect();
        let mut all = Vec::new();
        for t in tasks {
            all.extend(t.await.unwrap());
        }
        all
    })
}

/// The same with `clients` OS threads and the blocking ureq [`Client`].
fn lookups_ureq(
    url: &str,
    token: Option<&str>,
    path: &str,
    clients: usize,
    per: usize,
) -> Vec<f64> {
    std::thread::scope(|s| {
        let hs: Vec<_> = (0..clients)
            .map(|_| {
                s.spawn(move || {
                    let c = Client::new(url, token.map(str::to_string));
                    (0..per)
                        .map(|_| {
                            let t = Instant::now();
                            let a = c.get(path).unwrap();
                            assert_eq!(a.status, 200);
                            t.elapsed().as_secs_f64()
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
    })
}

fn report(label: &str, mut lat: Vec<f64>, wall: f64) {
    lat.sort_by(f64::total_cmp);
    println!(
        "{label}: {} requests: p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms, {:.0} requests/s",
        lat.len(),
        1e3 * quantile(&lat, 0.5),
        1e3 * quantile(&lat, 0.99),
        1e3 * lat.last().copied().unwrap_or(f64::NAN),
        lat.len() as f64 / wall
    );
}

/// A bare axum server answering `GET /x` with `bytes` on a 2-thread runtime (as the
/// service's): the ceiling of this HTTP stack for these bytes on this machine.
fn bare_axum(bytes: axum::body::Bytes) -> (SocketAddr, tokio::runtime::Runtime) {
    use axum::serve::ListenerExt;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let addr = listener.local_addr().unwrap();
    let app = axum::Router::new().route(
        "/x",
        axum::routing::get(move || {
            let b = bytes.clone();
            async move { b }
        }),
    );
    rt.spawn(async move {
        let l = listener.tap_io(|s| {
            let _ = s.set_nodelay(true);
        });
        let _ = axum::serve(l, app).await;
    });
    (addr, rt)
}

fn lookup(a: &Args) {
    let target = Target::new(a);
    let c = target.client();
    let wait = Duration::from_secs(120);
    let clients = a.clients_or(32);
    let per = (a.requests as usize).div_ceil(clients);
    for (name, spec) in [
        ("grid N = 198", grid_spec(400, 200.0)),
        ("small N = 4", grid_spec(4, 20.0)),
    ] {
        if !name.starts_with(a.family.as_str()) {
            continue;
        }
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
        for (format, bytes) in [("npz", &npz), ("json", &json)] {
            let path = format!("/v1/families/{hash}?format={format}");
            let tok = target.token.as_deref();
            if matches!(a.client.as_str(), "ureq" | "both") {
                let t = Instant::now();
                let lat = lookups_ureq(&target.url, tok, &path, clients, per);
                let label = format!("{name}, {format}, {clients} ureq threads");
                report(&label, lat, t.elapsed().as_secs_f64());
            }
            if matches!(a.client.as_str(), "async" | "both") {
                let t = Instant::now();
                let shape = (clients, per, usize::from(a.client_threads));
                let lat = lookups_async(target.addr, tok, &path, shape, bytes.len());
                let label = format!(
                    "{name}, {format}, {clients} async clients on {} thread(s)",
                    a.client_threads
                );
                report(&label, lat, t.elapsed().as_secs_f64());
            }
            if a.ceiling {
                let (addr, rt) = bare_axum(axum::body::Bytes::from(bytes.clone()));
                let t = Instant::now();
                let shape = (clients, per, usize::from(a.client_threads));
                let lat = lookups_async(addr, None, "/x", shape, bytes.len());
                let label = format!("{name}, {format}, bare axum handler (ceiling)");
                report(&label, lat, t.elapsed().as_secs_f64());
                rt.shutdown_background();
            }
        }
    }
    if a.ceiling {
        // the same stack with a 64-byte answer: what a request costs without the copy
        let (addr, rt) = bare_axum(axum::body::Bytes::from(vec![b'x'; 64]));
        let t = Instant::now();
        let shape = (clients, per, usize::from(a.client_threads));
        let lat = lookups_async(addr, None, "/x", shape, 64);
        report(
            "64 bytes, bare axum handler",
            lat,
            t.elapsed().as_secs_f64(),
        );
        rt.shutdown_background();
    }
    for l in target.metrics(&["stmpc_http_5xx_total", "stmpc_computations_total"]) {
        println!("{l}");
    }
    let (hwm, rss) = memory("self");
    println!("peak RSS of this process (server and clients): {hwm:.1} MiB (now {rss:.1} MiB)");
}

fn main() {
    let a = <Args as clap::Parser>::parse();
    let (l1, l5, l15) = load_average();
    println!("load average at the start: {l1} {l5} {l15}");
    match a.mode.as_str() {
        "mixed" => {
            if !mixed::run(&a) {
                std::process::exit(1);
            }
        }
        _ => lookup(&a),
    }
    let (l1, l5, l15) = load_average();
    println!("load average at the end: {l1} {l5} {l15}");
}

fn load_average() -> (String, String, String) {
    let t = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let mut w = t.split_whitespace().map(str::to_string);
    let mut next = || w.next().unwrap_or_default();
    (next(), next(), next())
}

#[cfg(test)]
mod tests {
    use super::Args;
    use clap::Parser;

    #[test]
    fn help_is_printed_with_exit_code_0() {
        let e = Args::try_parse_from(["loadgen", "--help"]).unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::DisplayHelp);
        assert_eq!(e.exit_code(), 0);
        assert!(e.to_string().contains("--seconds"), "{e}");
    }

    #[test]
    fn the_benchmark_commands_parse_and_bad_values_are_refused() {
        let a = Args::try_parse_from(["loadgen", "mixed", "--clients", "64", "--seconds", "60"])
            .unwrap();
        assert_eq!(
            (a.mode.as_str(), a.clients_or(32), a.seconds),
            ("mixed", 64, 60.0)
        );
        let a = Args::try_parse_from([
            "loadgen",
            "lookup",
            "--family",
            "small",
            "--client",
            "both",
            "--ceiling",
        ])
        .unwrap();
        assert!(a.ceiling && a.client == "both" && a.requests == 10_000);
        for bad in [
            &["loadgen", "--seconds", "0"][..],
            &["loadgen", "--clients", "1000"],
            &["loadgen", "--client", "curl"],
            &["loadgen", "--bogus"],
        ] {
            let e = Args::try_parse_from(bad).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad:?}: {e}");
        }
    }
}
