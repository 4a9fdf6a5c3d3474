//! `stmpc family --server` and `stmpc fleet --server` against peers that lie or never
//! answer: a tiny HTTP server on an ephemeral loopback port (a bounded accept loop,
//! stopped and joined when its guard drops, also when a test fails). Garbage, another
//! class's hash, a family whose `U` was changed: refused, naming the class, and nothing
//! written; a peer that never answers: the `--timeout` ends the run.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use stmpc_engine::stored::StoredController;
use stmpc_service::spec::{content_hash, FleetSpec};

/// What the peer answers to a request (its line and body): a whole HTTP response, or
/// `None` to keep the connection open without a word.
type Answer = dyn Fn(&str, &[u8]) -> Option<Vec<u8>> + Send + Sync;

/// A lying HTTP peer; stopped and joined when dropped.
struct Peer {
    addr: std::net::SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Peer {
    fn start(answer: Arc<Answer>) -> Peer {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let mut silent = Vec::new();
            for _ in 0..200 {
                let Ok((mut s, _)) = listener.accept() else {
                    return;
                };
                if flag.load(Ordering::SeqCst) {
                    return;
                }
                let (line, body) = read_request(&mut s);
                match answer(&line, &body) {
                    Some(bytes) => {
                        let _ = s.write_all(&bytes);
                    }
                    None => silent.push(s),
                }
            }
        });
        Peer {
            addr,
            stop,
            thread: Some(thread),
        }
    }

    fn url(&self) -> String {
        format!("http://{}", self.addr)
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        let _ = TcpStream::connect(self.addr);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The request line and body (bounded: 5 s, 8 MiB).
fn read_request(s: &mut TcpStream) -> (String, Vec<u8>) {
    let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
    let (mut buf, mut chunk) = (Vec::new(), [0u8; 4096]);
    let head_end = loop {
        if let Some(p) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break p + 4;
        }
        match s.read(&mut chunk) {
            Ok(0) | Err(_) => return (String::new(), Vec::new()),
            Ok(k) => buf.extend_from_slice(&chunk[..k]),
        }
        if buf.len() > 8 << 20 {
            return (String::new(), Vec::new());
        }
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).to_string();
    let length: usize = head
        .lines()
        .find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.eq_ignore_ascii_case("content-length")
                .then(|| v.trim().parse().ok())?
        })
        .unwrap_or(0)
        .min(8 << 20);
    while buf.len() < head_end + length {
        match s.read(&mut chunk) {
            Ok(0) | Err(_) => break,
            Ok(k) => buf.extend_from_slice(&chunk[..k]),
        }
    }
    let line = head.lines().next().unwrap_or("").to_string();
    (line, buf[head_end..].to_vec())
}

fn http(status: u16, body: &[u8]) -> Vec<u8> {
    let mut r = format!(
        "HTTP/1.1 {status} X\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    )
    .into_bytes();
    r.extend_from_slice(body);
    r
}

/// `stmpc ARGS`, killed if it runs for more than 60 s: `(success, stderr, elapsed)`.
fn stmpc(args: &[&str]) -> (bool, String, Duration) {
    let t = Instant::now();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_stmpc"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.success(), err, t.elapsed());
        }
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("stmpc {args:?} still running after 60 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn grid_toml() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml")
}

/// A fresh output directory, removed when dropped.
struct Out(std::path::PathBuf);

impl Out {
    fn new(name: &str) -> Out {
        let t = std::time::UNIX_EPOCH.elapsed().unwrap().as_nanos();
        Out(std::env::temp_dir().join(format!("stmpc-remote-{name}-{}-{t}", std::process::id())))
    }
    fn s(&self) -> &str {
        self.0.to_str().unwrap()
    }
}

impl Drop for Out {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `stmpc family --server` given garbage (under the right hash) or another design's
/// hash: refused, exit 1, no `family.json` or `family.npz` written (it wrote the
/// garbage and exited 0).
#[test]
fn family_server_refuses_garbage_and_writes_nothing() {
    let text = std::fs::read_to_string(grid_toml()).unwrap();
    let s = stmpc_apps::scenario::single::Scenario::from_toml(&text).unwrap();
    let hash = content_hash(&stmpc_apps::serve::submitted_spec(&s).unwrap());
    for (answer_hash, part) in [(hash.clone(), "file"), ("c".repeat(64), "hash")] {
        let h = answer_hash.clone();
        let peer = Peer::start(Arc::new(move |line: &str, _: &[u8]| {
            Some(if line.starts_with("POST /v1/designs") {
                let v = serde_json::json!({ "state": "done", "hash": h });
                http(200, v.to_string().as_bytes())
            } else {
                http(200, b"\x89PNG not a family at all")
            })
        }));
        for format in ["json", "npz"] {
            let out = Out::new("garbage");
            let (ok, err, _) = stmpc(&[
                "family",
                "--quiet",
                "--scenario",
                grid_toml().to_str().unwrap(),
                "--out",
                out.s(),
                "--format",
                format,
                "--server",
                &peer.url(),
            ]);
            assert!(!ok, "{format}: accepted");
            assert!(
                err.contains(&format!(
                    "the server's answer is not the design asked for: {part}"
                )),
                "{format}: {err}"
            );
            for f in ["family.json", "family.npz"] {
                assert!(!out.0.join(f).exists(), "{format}: {f} written");
            }
        }
    }
}

/// `--timeout` of both clients against a peer that accepts and never answers: a clear
/// error within the timeout (the fleet client waited 60 s per request; the family
/// client had no timeout and polled forever); the values are validated.
#[test]
fn the_timeout_ends_both_clients_against_a_silent_server() {
    let peer = Peer::start(Arc::new(|_: &str, _: &[u8]| None));
    let url = peer.url();
    let out = Out::new("silent");
    let grid = grid_toml();
    let family = [
        "family",
        "--quiet",
        "--scenario",
        grid.to_str().unwrap(),
        "--out",
        out.s(),
        "--server",
        &url,
        "--timeout",
        "1",
    ];
    let fleet = [
        "fleet",
        "--quiet",
        "--random",
        "4",
        "--classes",
        "1",
        "--steps",
        "10",
        "--out",
        out.s(),
        "--server",
        &url,
        "--timeout",
        "1",
    ];
    for args in [&family[..], &fleet[..]] {
        let (ok, err, took) = stmpc(args);
        assert!(!ok, "{args:?}");
        assert!(
            err.contains("no answer within the timeout of 1 s (--timeout)"),
            "{err}"
        );
        // far below the 60 s of one request before (not a timing assertion of the fix's
        // speed: the run must end at all)
        assert!(took < Duration::from_secs(30), "{took:?}");
    }
    for bad in [
        "0",
        "-1",
        "NaN",
        "inf",
        "-inf",
        "1e308",
        "9223372036854775808",
        "x",
        "",
    ] {
        let timeout = format!("--timeout={bad}");
        let (ok, err, _) = stmpc(&[
            "family",
            "--scenario",
            grid.to_str().unwrap(),
            "--out",
            out.s(),
            "--server",
            &url,
            &timeout,
        ]);
        assert!(!ok && err.contains("--timeout"), "{bad}: {err}");
        assert!(!err.contains("panicked"), "{bad}: {err}");
    }
}

/// The canonical fleet a client submitted, from its request body.
fn fleet_of(body: &[u8]) -> FleetSpec {
    serde_json::from_slice(body).unwrap()
}

/// `stmpc fleet --server` handed the other class's hash, or a family whose `U` was
/// changed (resealed, so that its design hash matches): refused, naming the class (it
/// ran the class with the other class's family, or with the changed `U`).
#[test]
fn fleet_server_refuses_another_classs_family_naming_the_class() {
    let out = Out::new("fleet");
    let args = |url: &str| {
        [
            "fleet",
            "--quiet",
            "--random",
            "4",
            "--classes",
            "2",
            "--steps",
            "10",
            "--out",
            out.s(),
            "--server",
            url,
            "--timeout",
            "60",
        ]
        .map(str::to_string)
    };
    // the classes' hashes swapped
    let peer = Peer::start(Arc::new(|line: &str, body: &[u8]| {
        if !line.starts_with("POST /v1/fleets") {
            return Some(http(404, b"{}"));
        }
        let f = fleet_of(body);
        let hashes: Vec<String> = f.classes.values().map(content_hash).collect();
        let classes: serde_json::Map<String, serde_json::Value> = f
            .classes
            .keys()
            .enumerate()
            .map(|(k, name)| {
                let h = &hashes[(k + 1) % hashes.len()];
                (
                    name.clone(),
                    serde_json::json!({ "state": "done", "hash": h }),
                )
            })
            .collect();
        let v = serde_json::json!({ "pending": 0, "classes": classes, "vehicles": {} });
        Some(http(200, v.to_string().as_bytes()))
    }));
    let a = args(&peer.url());
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (ok, err, _) = stmpc(&a);
    assert!(!ok);
    assert!(
        err.contains("class \"") && err.contains("answered with the hash"),
        "{err}"
    );
    drop(peer);
    // the right hashes, each family with U doubled and resealed
    let families = Arc::new(std::sync::Mutex::new(std::collections::BTreeMap::new()));
    let store = Arc::clone(&families);
    let peer = Peer::start(Arc::new(move |line: &str, body: &[u8]| {
        if line.starts_with("POST /v1/fleets") {
            let f = fleet_of(body);
            let mut classes = serde_json::Map::new();
            for (name, spec) in &f.classes {
                let d = spec.design().unwrap().build().unwrap();
                let mut s = StoredController::from_designed(&d);
                s.system.u = s.system.u.scaled(2.0).unwrap();
                let h = content_hash(spec);
                store
                    .lock()
                    .unwrap()
                    .insert(h.clone(), s.resealed().to_npz().unwrap());
                classes.insert(
                    name.clone(),
                    serde_json::json!({ "state": "done", "hash": h }),
                );
            }
            let v = serde_json::json!({ "pending": 0, "classes": classes, "vehicles": {} });
            return Some(http(200, v.to_string().as_bytes()));
        }
        let hash = line
            .split("/v1/families/")
            .nth(1)?
            .split('?')
            .next()?
            .to_string();
        let bytes = store.lock().unwrap().get(&hash).cloned()?;
        Some(http(200, &bytes))
    }));
    let a = args(&peer.url());
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (ok, err, _) = stmpc(&a);
    assert!(!ok);
    assert!(
        err.contains("class \"") && err.contains("system.U"),
        "{err}"
    );
    assert!(!families.lock().unwrap().is_empty());
}
