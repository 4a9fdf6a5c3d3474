//! The client against peers that lie or never answer: a tiny HTTP server on an
//! ephemeral loopback port (a bounded accept loop, stopped and joined when its guard
//! drops, also when a test fails) that answers garbage, another design's family, a
//! family whose `U` or `x_eq` was changed and resealed, or a wrong hash; and one that
//! accepts connections and never answers. The client refuses each, naming what differs,
//! and its timeout bounds the wait.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use stmpc_engine::design::Design;
use stmpc_engine::family::FamilySettings;
use stmpc_engine::stored::StoredController;
use stmpc_geometry::HPolytope;
use stmpc_service::client::{check_family, Client};
use stmpc_service::spec::{content_hash, BodyFormat, DesignSpec};
use stmpc_service::ServiceError;

/// What the peer answers to a request line (`POST /v1/designs HTTP/1.1`): a whole HTTP
/// response, or `None` to keep the connection open without a word.
type Answer = dyn Fn(&str) -> Option<Vec<u8>> + Send + Sync;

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
            // held open until the peer stops (the silent answers)
            let mut silent = Vec::new();
            for _ in 0..200 {
                let Ok((mut s, _)) = listener.accept() else {
                    return;
                };
                if flag.load(Ordering::SeqCst) {
                    return;
                }
                let line = read_request(&mut s);
                match answer(&line) {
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
        // wakes the accept
        let _ = TcpStream::connect(self.addr);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The request line, after reading the headers and the body (bounded: 5 s, 8 MiB).
fn read_request(s: &mut TcpStream) -> String {
    let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    let head_end = loop {
        if let Some(p) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break p + 4;
        }
        match s.read(&mut chunk) {
            Ok(0) | Err(_) => return String::new(),
            Ok(k) => buf.extend_from_slice(&chunk[..k]),
        }
        if buf.len() > 8 << 20 {
            return String::new();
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
        .unwrap_or(0);
    while buf.len() < head_end + length.min(8 << 20) {
        match s.read(&mut chunk) {
            Ok(0) | Err(_) => break,
            Ok(k) => buf.extend_from_slice(&chunk[..k]),
        }
    }
    head.lines().next().unwrap_or("").to_string()
}

fn http(status: u16, content_type: &str, body: &[u8]) -> Vec<u8> {
    let mut r = format!(
        "HTTP/1.1 {status} X\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    )
    .into_bytes();
    r.extend_from_slice(body);
    r
}

/// The grid generator with `N` sets and LQR weight `r`.
fn grid_spec(n: usize, r: f64) -> DesignSpec {
    let sys = stmpc_engine::seed::grid_generator(0.1).unwrap();
    let settings = Design::new(sys.clone())
        .lqr(
            faer::Mat::identity(2, 2),
            faer::Mat::<f64>::identity(1, 1) * faer::Scale(r),
        )
        .require(HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap())
        .family(FamilySettings::fixed(n))
        .settings();
    DesignSpec {
        system: sys.to_json(),
        settings,
        contains_plus_terminal: Vec::new(),
        time_budget_s: None,
    }
}

fn stored(spec: &DesignSpec) -> StoredController {
    let sys = stmpc_engine::LtiSystem::from_json(&spec.system).unwrap();
    let d = Design::from_settings(sys, &spec.settings)
        .unwrap()
        .build()
        .unwrap();
    StoredController::from_designed(&d)
}

/// A peer that says the design is done under `hash` and serves `family` for it.
fn liar(hash: String, family: Vec<u8>) -> Peer {
    Peer::start(Arc::new(move |line: &str| {
        if line.starts_with("POST /v1/designs") {
            let v = serde_json::json!({ "state": "done", "hash": hash });
            return Some(http(200, "application/json", v.to_string().as_bytes()));
        }
        if line.starts_with("GET /v1/families/") {
            return Some(http(200, "application/json", &family));
        }
        Some(http(404, "application/json", b"{}"))
    }))
}

fn untrusted_part(r: Result<(String, Vec<u8>, StoredController), ServiceError>) -> String {
    match r {
        Err(ServiceError::Untrusted { part, .. }) => part,
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("accepted"),
    }
}

/// Garbage, another design, a changed `U` or `x_eq` (resealed, so that the design hash
/// matches), a wrong hash: each refused before use, naming what differs; the true
/// family accepted.
#[test]
fn the_client_refuses_what_is_not_the_design_it_asked_for() {
    let spec = grid_spec(3, 1.0);
    let hash = content_hash(&spec);
    let truth = stored(&spec);
    let body = serde_json::to_vec(&spec).unwrap();
    let ask = |peer: &Peer| {
        let c = Client::with_timeout(&peer.url(), None, 20.0).unwrap();
        c.checked_design(
            &spec,
            &body,
            BodyFormat::Json,
            false,
            Duration::from_secs(20),
            &mut |_| {},
        )
    };
    // the truth
    let peer = liar(hash.clone(), truth.to_json_string().unwrap().into_bytes());
    let (_, _, got) = ask(&peer).unwrap();
    assert_eq!(got.family.sets, truth.family.sets);
    drop(peer);
    // garbage bytes
    let peer = liar(hash.clone(), b"\x00\x01garbage".to_vec());
    assert_eq!(untrusted_part(ask(&peer)), "file");
    drop(peer);
    // another design (another LQR weight), under the hash asked for
    let other = stored(&grid_spec(3, 0.5));
    let peer = liar(hash.clone(), other.to_json_string().unwrap().into_bytes());
    assert!(untrusted_part(ask(&peer)).starts_with("design_settings"));
    drop(peer);
    // U changed and the file resealed
    let mut u = truth.clone();
    u.system.u = HPolytope::from_box(&[-60.0], &[60.0]).unwrap();
    let u = u.resealed();
    assert!(u.design_hash_mismatches().is_empty());
    let peer = liar(hash.clone(), u.to_json_string().unwrap().into_bytes());
    assert!(untrusted_part(ask(&peer)).starts_with("system.U"));
    drop(peer);
    // x_eq changed and resealed (what the controller runs with; its settings unchanged)
    let mut x = truth.clone();
    x.x_eq = vec![1.0, 0.0];
    let x = x.resealed();
    let peer = liar(hash.clone(), x.to_json_string().unwrap().into_bytes());
    assert_eq!(untrusted_part(ask(&peer)), "x_eq[0]");
    drop(peer);
    // the true family under another hash
    let peer = liar("b".repeat(64), truth.to_json_string().unwrap().into_bytes());
    assert_eq!(untrusted_part(ask(&peer)), "hash");
    drop(peer);
    // and the npz form is checked the same way
    let npz = truth.to_npz().unwrap();
    let (back, controller) = check_family(&spec, &hash, &npz, true).unwrap();
    assert_eq!(back.family.sets, truth.family.sets);
    assert_eq!(controller.family().n(), 3);
    let mut cut = npz.clone();
    cut.truncate(npz.len() / 2);
    let Err(ServiceError::Untrusted { part, .. }) = check_family(&spec, &hash, &cut, true) else {
        panic!("a truncated npz accepted")
    };
    assert_eq!(part, "file");
}

/// A peer that accepts connections and never answers: the client's timeout ends every
/// request and the whole conversation (60 s per request before), with a timeout error.
#[test]
fn a_silent_server_ends_at_the_clients_timeout() {
    let peer = Peer::start(Arc::new(|_: &str| None));
    let url = peer.url();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let c = Client::with_timeout(&url, None, 0.5).unwrap();
        let t = Instant::now();
        let r = c.submit(
            "/v1/designs",
            b"{}",
            BodyFormat::Json,
            Duration::from_secs(3600),
        );
        let _ = tx.send((r.map(|_| ()), t.elapsed()));
    });
    // generous: the test fails rather than hang if the timeout is ignored
    let (r, _elapsed) = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("no timeout");
    match r {
        Err(ServiceError::Timeout { seconds, .. }) => assert_eq!(seconds, 0.5),
        other => panic!("{other:?}"),
    }
    drop(peer);
    // the timeout itself is validated
    for bad in [
        0.0,
        -1.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        2f64.powi(63),
    ] {
        match Client::with_timeout("http://127.0.0.1:1", None, bad) {
            Err(ServiceError::Config { field, .. }) => assert_eq!(field, "--timeout"),
            other => panic!("{bad}: {:?}", other.map(|_| ())),
        }
    }
}
