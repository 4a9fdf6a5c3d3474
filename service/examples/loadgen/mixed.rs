//! `loadgen mixed`: `--clients` (64) closed-loop clients for `--seconds` (60), each on
//! its own keep-alive connection, drawing every request from a fixed mix: fetches by
//! hash (`.npz` 30 %, JSON 20 %), submissions of stored designs (10 %) and of new ones
//! (8 %, each a distinct design of 6 sets, so the two workers and the bounded queue are
//! busy: 429 answers are expected and counted), status polls (15 %) and cancels (7 %)
//! of the client's own jobs, invalid requests (9 %: unknown and malformed hashes and job
//! ids, a wrong token, malformed JSON, a design over the limits, an unknown route, an
//! unknown format) and metrics (1 %). Reports counts by kind and status, p50/p99 per
//! kind and the peak RSS; any 5xx or transport error fails the run.

use crate::http::Conn;
use crate::{grid_spec, memory, quantile, Args, Target};
use serde_json::Value;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

const KINDS: [&str; 8] = [
    "fetch npz",
    "fetch json",
    "submit stored",
    "submit new",
    "status",
    "cancel",
    "invalid",
    "metrics",
];
/// Cumulative percentages of the kinds above.
const MIX: [u64; 8] = [30, 50, 60, 68, 83, 90, 99, 100];

struct Shared {
    stored: Vec<(String, Vec<u8>)>,
    new_base: Value,
    over_limit: Vec<u8>,
}

#[derive(Default)]
struct Tally {
    counts: BTreeMap<(usize, u16), u64>,
    lat: Vec<Vec<f64>>,
    transport: Vec<String>,
}

fn rng(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

async fn client(
    k: usize,
    t: Arc<(std::net::SocketAddr, Option<String>)>,
    sh: Arc<Shared>,
    end: Instant,
) -> Tally {
    let (addr, token) = (t.0, t.1.clone());
    let mut tally = Tally {
        lat: vec![Vec::new(); KINDS.len()],
        ..Tally::default()
    };
    let mut c = Conn::open(addr, token.as_deref()).await.unwrap();
    let mut wrong = Conn::open(addr, Some("wrong-token-0123456789"))
        .await
        .unwrap();
    let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ ((k as u64 + 1) << 20);
    let mut jobs: Vec<String> = Vec::new();
    let mut made = 0u64;
    let json = "application/json";
    while Instant::now() < end {
        let r = rng(&mut state);
        let kind = MIX.iter().position(|&m| r % 100 < m).unwrap_or(0);
        let pick = |n: usize| (r >> 8) as usize % n.max(1);
        let started = Instant::now();
        let result = match kind {
            0 | 1 => {
                let (h, _) = &sh.stored[pick(sh.stored.len())];
                let f = if kind == 0 { "npz" } else { "json" };
                c.request("GET", &format!("/v1/families/{h}?format={f}"), "", b"")
                    .await
            }
            2 => {
                c.request(
                    "POST",
                    "/v1/designs",
                    json,
                    &sh.stored[pick(sh.stored.len())].1,
                )
                .await
            }
            3 => {
                made += 1;
                let mut v = sh.new_base.clone();
                v["settings"]["cost"]["effort"] = ((k as u64) * 1_000_000 + made).into();
                let body = serde_json::to_vec(&v).unwrap();
                let s = c.request("POST", "/v1/designs", json, &body).await;
                if let Ok(202) = s {
                    let v: Value = serde_json::from_slice(c.body()).unwrap_or(Value::Null);
                    if let Some(j) = v["job"].as_str() {
                        jobs.push(j.to_string());
                        if jobs.len() > 16 {
                            jobs.remove(0);
                        }
                    }
                }
                s
            }
            4 | 5 => {
                let id = jobs
                    .get(pick(jobs.len()))
                    .cloned()
                    .unwrap_or_else(|| format!("j{:032x}", r));
                let m = if kind == 4 { "GET" } else { "DELETE" };
                c.request(m, &format!("/v1/jobs/{id}"), "", b"").await
            }
            6 => match (r >> 8) % 7 {
                0 => {
                    c.request("GET", &format!("/v1/families/{:064x}", r as u128), "", b"")
                        .await
                }
                1 => {
                    c.request("GET", "/v1/families/..%2F..%2Fetc%2Fpasswd", "", b"")
                        .await
                }
                2 => wrong.request("GET", "/v1/metrics", "", b"").await,
                3 => {
                    c.request("POST", "/v1/designs", json, b"{\"settings\": ")
                        .await
                }
                4 => c.request("POST", "/v1/designs", json, &sh.over_limit).await,
                5 => c.request("GET", "/v1/nope", "", b"").await,
                _ => {
                    let h = &sh.stored[0].0;
                    c.request("GET", &format!("/v1/families/{h}?format=xml"), "", b"")
                        .await
                }
            },
            _ => c.request("GET", "/v1/metrics", "", b"").await,
        };
        let dt = started.elapsed().as_secs_f64();
        match result {
            Ok(status) => {
                *tally.counts.entry((kind, status)).or_default() += 1;
                tally.lat[kind].push(dt);
            }
            Err(e) => {
                tally.transport.push(format!("{}: {e}", KINDS[kind]));
                c = Conn::open(addr, token.as_deref()).await.unwrap();
                wrong = Conn::open(addr, Some("wrong-token-0123456789"))
                    .await
                    .unwrap();
            }
        }
    }
    tally
}

/// Runs the mix; `false` if any answer was a 5xx or any request failed in transport.
pub fn run(a: &Args) -> bool {
    let target = Target::new(a);
    let clients = a.clients_or(64);
    let setup = target.client();
    let wait = Duration::from_secs(120);
    // eight stored designs (4 … 11 sets) to fetch and resubmit
    let stored: Vec<(String, Vec<u8>)> = (4..12)
        .map(|n| {
            let body = serde_json::to_vec(&grid_spec(n, 20.0)).unwrap();
            let (hash, _) = setup
                .design(
                    &body,
                    stmpc_service::spec::BodyFormat::Json,
                    false,
                    wait,
                    &mut |_| {},
                )
                .unwrap();
            (hash, body)
        })
        .collect();
    let new_base = serde_json::to_value(grid_spec(6, 25.0)).unwrap();
    let mut over = serde_json::to_value(grid_spec(6, 25.0)).unwrap();
    over["settings"]["family"]["max_sets"] = 1_000_000.into();
    let sh = Arc::new(Shared {
        stored,
        new_base,
        over_limit: serde_json::to_vec(&over).unwrap(),
    });
    let before = memory("self");
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(usize::from(a.client_threads))
        .thread_name("loadgen-client")
        .enable_all()
        .build()
        .unwrap();
    let t0 = Instant::now();
    let end = t0 + Duration::from_secs_f64(a.seconds);
    let t = Arc::new((target.addr, target.token.clone()));
    let tallies: Vec<Tally> = rt.block_on(async {
        let hs: Vec<_> = (0..clients)
            .map(|k| tokio::spawn(client(k, Arc::clone(&t), Arc::clone(&sh), end)))
            .collect();
        let mut out = Vec::new();
        for h in hs {
            out.push(h.await.unwrap());
        }
        out
    });
    let wall = t0.elapsed().as_secs_f64();
    rt.shutdown_background();
    let mut counts: BTreeMap<(usize, u16), u64> = BTreeMap::new();
    let mut lat = vec![Vec::new(); KINDS.len()];
    let mut transport = Vec::new();
    for t in tallies {
        for (k, v) in t.counts {
            *counts.entry(k).or_default() += v;
        }
        for (k, l) in t.lat.into_iter().enumerate() {
            lat[k].extend(l);
        }
        transport.extend(t.transport);
    }
    let total: u64 = counts.values().sum();
    println!(
        "mixed: {clients} clients for {wall:.1} s: {total} requests ({:.0}/s), {} transport errors",
        total as f64 / wall,
        transport.len()
    );
    println!("| kind | requests | by status | p50 ms | p99 ms | max ms |");
    println!("|---|---|---|---|---|---|");
    for (k, name) in KINDS.iter().enumerate() {
        let l = &mut lat[k];
        l.sort_by(f64::total_cmp);
        let by: Vec<String> = counts
            .iter()
            .filter(|((kk, _), _)| *kk == k)
            .map(|((_, s), n)| format!("{s}: {n}"))
            .collect();
        println!(
            "| {name} | {} | {} | {:.2} | {:.2} | {:.1} |",
            l.len(),
            by.join(", "),
            1e3 * quantile(l, 0.5),
            1e3 * quantile(l, 0.99),
            1e3 * l.last().copied().unwrap_or(f64::NAN)
        );
    }
    let mut by_status: BTreeMap<u16, u64> = BTreeMap::new();
    for ((_, s), n) in &counts {
        *by_status.entry(*s).or_default() += n;
    }
    println!("by status: {by_status:?}");
    let five: u64 = by_status
        .iter()
        .filter(|(s, _)| **s >= 500)
        .map(|(_, n)| n)
        .sum();
    for l in target.metrics(&[
        "stmpc_http_5xx_total",
        "stmpc_computations_total",
        "stmpc_queue_full_total",
        "stmpc_families",
        "stmpc_jobs{",
    ]) {
        println!("{l}");
    }
    for e in transport.iter().take(5) {
        println!("transport error: {e}");
    }
    let (hwm, rss) = memory("self");
    let who = if a.url.is_some() {
        "the clients"
    } else {
        "the in-process server and the clients"
    };
    println!(
        "this process ({who}): peak RSS {hwm:.1} MiB, now {rss:.1} MiB (after setup {:.1} MiB)",
        before.1
    );
    if let Some(pid) = a.server_pid {
        let (hwm, rss) = memory(&pid.to_string());
        println!("the server (pid {pid}): peak RSS {hwm:.1} MiB, now {rss:.1} MiB");
    }
    five == 0 && transport.is_empty()
}
