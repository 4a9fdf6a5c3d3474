//! The real server on an ephemeral loopback port: submit, poll, fetch; the cache;
//! tokens, limits and malformed input; settings refused before queueing; a full queue;
//! identical concurrent submissions; a job interrupted mid-family and resumed by a new
//! server on the same database; reads answered while another connection holds the
//! write lock; database files the service cannot use; cancel, the wall-time limit and
//! the time budget stopping a long terminal set; slow submissions that leave the async
//! threads free; the event stream; every route of the OpenAPI document answering. Every
//! request loop is bounded, and every server stops when its guard drops (also when a
//! test fails).
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use serde_json::Value;
use std::path::PathBuf;
use std::time::Duration;
use stmpc_engine::design::Design;
use stmpc_engine::family::FamilySettings;
use stmpc_engine::stored::StoredController;
use stmpc_geometry::HPolytope;
use stmpc_service::client::Client;
use stmpc_service::server::{ServerConfig, ROUTES};
use stmpc_service::spec::{content_hash, BodyFormat, DesignSpec, FleetSpec, Translator};
use stmpc_service::ApiError;

const TOKEN: &str = "test-token-0123456789";
const WAIT: Duration = Duration::from_secs(60);

/// A database file removed when the test ends.
struct TempDb(PathBuf);

impl TempDb {
    fn new(name: &str) -> TempDb {
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos();
        let p = std::env::temp_dir().join(format!(
            "stmpc-service-{name}-{}-{t}.db",
            std::process::id()
        ));
        TempDb(p)
    }
}

impl Drop for TempDb {
    fn drop(&mut self) {
        for ext in ["", "-wal", "-shm"] {
            let _ = std::fs::remove_file(format!("{}{ext}", self.0.display()));
        }
    }
}

fn config(db: &TempDb) -> ServerConfig {
    let mut c = ServerConfig::new(db.0.clone());
    c.addr = "127.0.0.1:0".parse().unwrap();
    c.token = Some(TOKEN.into());
    c
}

/// The grid generator (X = [−200, 200] × [−60, 60], Ξ = [−200, 200] × [−0.8, 0.8]) with
/// `N` sets and LQR weight `r` (distinct `r`, distinct designs).
fn grid_spec(n: usize, r: f64) -> DesignSpec {
    let sys = stmpc_engine::thesis::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0]).unwrap())
        .unwrap();
    let p = Design::new(sys.clone())
        .lqr(
            Mat::identity(2, 2),
            Mat::<f64>::identity(1, 1) * faer::Scale(r),
        )
        .require(HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap())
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

fn body(spec: &DesignSpec) -> Vec<u8> {
    serde_json::to_vec(spec).unwrap()
}

/// The design computed in this process, without the service.
fn in_process(spec: &DesignSpec) -> StoredController {
    let sys = stmpc_engine::LtiSystem::from_json(&spec.system).unwrap();
    let d = Design::from_settings(sys, &spec.settings)
        .unwrap()
        .build()
        .unwrap();
    StoredController::from_designed(&d)
}

fn same_sets(a: &StoredController, b: &StoredController) {
    assert_eq!(a.family.sets, b.family.sets);
    assert_eq!(a.family.targets, b.family.targets);
    assert_eq!(a.family.status, b.family.status);
    assert_eq!(a.k, b.k);
    assert_eq!(a.design_hash, b.design_hash);
}

fn metric(c: &Client, name: &str) -> f64 {
    let text = String::from_utf8(c.get("/v1/metrics").unwrap().body).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .unwrap_or_else(|| panic!("{name} not in {text}"))
        .parse()
        .unwrap()
}

fn post(c: &Client, path: &str, ct: &str, b: &[u8]) -> (u16, Value) {
    let a = c.send("POST", path, ct, b).unwrap();
    (a.status, a.json())
}

#[test]
fn submit_poll_fetch_then_cached() {
    let db = TempDb::new("submit");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let spec = grid_spec(60, 1.0);
    let (status, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!(status, 202, "{v}");
    assert_eq!(v["hash"], content_hash(&spec));
    let job = v["job"].as_str().unwrap().to_string();
    let mut seen = Vec::new();
    c.wait_job(&job, WAIT, &mut |k| seen.push(k)).unwrap();
    assert!(seen.iter().all(|k| *k <= 60));
    let hash = v["hash"].as_str().unwrap();
    let json = c.family(hash, false).unwrap();
    let served = StoredController::from_json_str(std::str::from_utf8(&json).unwrap()).unwrap();
    let local = in_process(&spec);
    same_sets(&served, &local);
    assert_eq!(served.family.last_index(), 60);
    // what is served was certified first, by the verifier's policy, and says so
    let cert = served
        .certificate
        .clone()
        .expect("a served family records its certificate");
    assert!(cert.certified, "{:?}", cert.failures);
    assert_eq!(cert.method, stmpc_engine::certify::Method::Fast);
    assert_eq!(cert.eps, stmpc_geometry::Tolerance::DEFAULT.eps);
    assert!(
        served
            .certify(&stmpc_geometry::Tolerance::DEFAULT)
            .unwrap()
            .certified
    );
    // the .npz is the same controller, bit for bit, its certificate included
    let npz = c.family(hash, true).unwrap();
    assert_eq!(StoredController::from_npz(&npz).unwrap(), served);
    let controller = c.get(&format!("/v1/controllers/{hash}")).unwrap();
    assert_eq!(controller.body, json);
    // the same design again: answered from the cache, no new computation
    let (status, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["state"], "done");
    assert_eq!(metric(&c, "stmpc_computations_total"), 1.0);
    assert!(metric(&c, "stmpc_cache_hits_total") >= 1.0);
    // the job's status after the fact, from the database
    let st = c.get(&format!("/v1/jobs/{job}")).unwrap().json();
    assert_eq!(st["state"], "done");
    assert_eq!(st["sets_done"], 60);
    // the N asked for, read back from the database (it said 0 once)
    assert_eq!(st["max_sets"], 60);
    // the event stream of a finished job: its state, then the end of the stream
    let ev = String::from_utf8(c.get(&format!("/v1/jobs/{job}/events")).unwrap().body).unwrap();
    assert!(ev.contains("event: progress"), "{ev}");
    assert!(ev.contains("\"state\":\"done\""), "{ev}");
}

#[test]
fn tokens_limits_and_bad_input() {
    let db = TempDb::new("security");
    let mut cfg = config(&db);
    cfg.body_limit = 64 * 1024;
    let server = stmpc_service::start(cfg, None).unwrap();
    let url = server.url();
    let anon = Client::new(&url, None);
    let wrong = Client::new(&url, Some("wrong-token-0123456789".into()));
    let c = Client::new(&url, Some(TOKEN.into()));
    assert_eq!(anon.get("/v1/health").unwrap().status, 200);
    for path in [
        "/v1/metrics",
        "/v1/openapi.json",
        &format!("/v1/families/{}", "a".repeat(64)),
    ] {
        assert_eq!(anon.get(path).unwrap().status, 401, "{path}");
        let a = wrong.get(path).unwrap();
        assert_eq!(a.status, 401, "{path}");
        assert_eq!(a.json()["error"]["field"], "Authorization");
    }
    let spec = grid_spec(4, 1.0);
    assert_eq!(
        post(&anon, "/v1/designs", "application/json", &body(&spec)).0,
        401
    );
    // oversize body
    let big = vec![b' '; 100 * 1024];
    let (s, v) = post(&c, "/v1/designs", "application/json", &big);
    assert_eq!(s, 413, "{v}");
    assert_eq!(v["error"]["field"], "body");
    // malformed: the field path
    let mut v = serde_json::to_value(&spec).unwrap();
    v["settings"]["family"]["max_sets"] = "many".into();
    let (s, e) = post(
        &c,
        "/v1/designs",
        "application/json",
        &serde_json::to_vec(&v).unwrap(),
    );
    assert_eq!(s, 400, "{e}");
    assert_eq!(e["error"]["field"], "settings.family.max_sets");
    let mut v = serde_json::to_value(&spec).unwrap();
    v["system"]["A"][1] = serde_json::json!([1.0]);
    let (s, e) = post(
        &c,
        "/v1/designs",
        "application/json",
        &serde_json::to_vec(&v).unwrap(),
    );
    assert_eq!(s, 400, "{e}");
    assert_eq!(e["error"]["field"], "system");
    let (s, e) = post(&c, "/v1/designs", "application/json", b"{\"settings\": ");
    assert_eq!(s, 400, "{e}");
    let (s, _) = post(&c, "/v1/designs", "text/plain", &body(&spec));
    assert_eq!(s, 415);
    // no translator: a scenario file is refused, naming what is missing
    let (s, e) = post(&c, "/v1/designs", "application/toml", b"[system]\nA = 1");
    assert_eq!(s, 400, "{e}");
    // over a per-job limit
    let (s, e) = post(
        &c,
        "/v1/designs",
        "application/json",
        &body(&grid_spec(5_000, 1.0)),
    );
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["error"]["field"], "settings.family.max_sets");
    // ids and hashes: validated before the database, unknown ones 404
    let unknown = c.get(&format!("/v1/families/{}", "a".repeat(64))).unwrap();
    assert_eq!(unknown.status, 404);
    assert_eq!(unknown.json()["error"]["field"], "hash");
    for bad in [
        "..%2F..%2Fetc%2Fpasswd",
        "1%27%20OR%20%271%27%3D%271",
        "ABC",
    ] {
        let a = c.get(&format!("/v1/families/{bad}")).unwrap();
        assert_eq!(a.status, 400, "{bad}");
        let a = c.get(&format!("/v1/jobs/{bad}")).unwrap();
        assert_eq!(a.status, 400, "{bad}");
    }
    let a = c.get(&format!("/v1/jobs/j{}", "0".repeat(32))).unwrap();
    assert_eq!(a.status, 404);
    let a = c
        .get(&format!("/v1/families/{}?format=xml", "a".repeat(64)))
        .unwrap();
    assert_eq!(a.status, 400);
    assert_eq!(metric(&c, "stmpc_http_5xx_total"), 0.0);
}

#[test]
fn a_full_queue_answers_429_and_a_queued_job_cancels() {
    let db = TempDb::new("queue");
    let mut cfg = config(&db);
    cfg.workers = 1;
    cfg.queue_capacity = 1;
    // the one worker stops for good after one set of the first job: nothing else runs
    cfg.crash_after = Some(1);
    let server = stmpc_service::start(cfg, None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let (s, first) = post(
        &c,
        "/v1/designs",
        "application/json",
        &body(&grid_spec(20, 1.0)),
    );
    assert_eq!(s, 202);
    // wait (bounded) until the worker has taken it off the queue
    let job1 = first["job"].as_str().unwrap().to_string();
    for _ in 0..2000 {
        if c.get(&format!("/v1/jobs/{job1}")).unwrap().json()["sets_done"] == 1 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let (s, second) = post(
        &c,
        "/v1/designs",
        "application/json",
        &body(&grid_spec(20, 0.5)),
    );
    assert_eq!(s, 202, "{second}");
    let (s, third) = post(
        &c,
        "/v1/designs",
        "application/json",
        &body(&grid_spec(20, 0.25)),
    );
    assert_eq!(s, 429, "{third}");
    assert_eq!(metric(&c, "stmpc_queue_length"), 1.0);
    assert_eq!(metric(&c, "stmpc_queue_full_total"), 1.0);
    let job2 = second["job"].as_str().unwrap();
    let a = c
        .send("DELETE", &format!("/v1/jobs/{job2}"), "", b"")
        .unwrap();
    assert_eq!(a.status, 200);
    assert_eq!(a.json()["state"], "cancelled");
    assert_eq!(metric(&c, "stmpc_queue_length"), 0.0);
    // room again
    let (s, _) = post(
        &c,
        "/v1/designs",
        "application/json",
        &body(&grid_spec(20, 0.25)),
    );
    assert_eq!(s, 202);
}

#[test]
fn identical_concurrent_submissions_compute_once() {
    let db = TempDb::new("dedup");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let url = server.url();
    let spec = grid_spec(150, 0.75);
    let b = body(&spec);
    let answers: Vec<Value> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..8)
            .map(|_| {
                let (url, b) = (url.clone(), b.clone());
                s.spawn(move || {
                    let c = Client::new(&url, Some(TOKEN.into()));
                    c.submit("/v1/designs", &b, BodyFormat::Json, WAIT).unwrap()
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let c = Client::new(&url, Some(TOKEN.into()));
    let jobs: std::collections::BTreeSet<&str> =
        answers.iter().filter_map(|a| a["job"].as_str()).collect();
    assert!(jobs.len() <= 1, "{answers:?}");
    assert!(answers.iter().all(|a| a["hash"] == content_hash(&spec)));
    for j in &jobs {
        c.wait_job(j, WAIT, &mut |_| {}).unwrap();
    }
    assert_eq!(metric(&c, "stmpc_computations_total"), 1.0);
    let dedup = metric(&c, "stmpc_deduplicated_total");
    let cached = answers.iter().filter(|a| a["state"] == "done").count();
    assert_eq!(dedup as usize + cached + 1, 8, "{answers:?}");
}

#[test]
fn an_interrupted_job_resumes_from_its_checkpoints() {
    let db = TempDb::new("resume");
    let spec = grid_spec(80, 1.0);
    let job = {
        let mut cfg = config(&db);
        cfg.workers = 1;
        cfg.crash_after = Some(30);
        let server = stmpc_service::start(cfg, None).unwrap();
        let c = Client::new(&server.url(), Some(TOKEN.into()));
        let (s, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
        assert_eq!(s, 202);
        let job = v["job"].as_str().unwrap().to_string();
        let mut st = Value::Null;
        for _ in 0..4000 {
            st = c.get(&format!("/v1/jobs/{job}")).unwrap().json();
            if st["sets_done"] == 30 {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        assert_eq!(st["sets_done"], 30, "{st}");
        assert_eq!(st["state"], "running");
        // never a half-written family
        let a = c
            .get(&format!("/v1/families/{}", v["hash"].as_str().unwrap()))
            .unwrap();
        assert_eq!(a.status, 404);
        job
        // the server is dropped here, its job left `running` with 30 sets checkpointed
    };
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    c.wait_job(&job, WAIT, &mut |_| {}).unwrap();
    assert_eq!(metric(&c, "stmpc_resumed_sets_total"), 30.0);
    // T³⁰ is recomputed (its stopping rules run again), T³¹ … T⁸⁰ are new
    assert_eq!(metric(&c, "stmpc_sets_computed_total"), 51.0);
    let json = c.family(&content_hash(&spec), false).unwrap();
    let served = StoredController::from_json_str(std::str::from_utf8(&json).unwrap()).unwrap();
    same_sets(&served, &in_process(&spec));
    assert_eq!(served.family.last_index(), 80);
    // and after one more restart it is served from the database, no computation
    drop(server);
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let (s, _) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!(s, 200);
    assert_eq!(metric(&c, "stmpc_computations_total"), 0.0);
}

#[test]
fn an_interrupted_budgeted_job_equals_the_uninterrupted_one() {
    // under a facet budget the engine does not resume from the checkpoints (the inner
    // approximations carry state the sets do not determine): it computes the family
    // again from T⁰, and the result is the uninterrupted family, inner records and all
    let db = TempDb::new("resume-budget");
    let mut spec = grid_spec(40, 1.0);
    spec.settings.family.facet_budget = Some(12);
    let local = in_process(&spec);
    assert!(!local.family.inner.is_empty(), "{:?}", local.family.status);
    let crash = local.family.last_index() / 2;
    let job = {
        let mut cfg = config(&db);
        cfg.workers = 1;
        cfg.crash_after = Some(crash);
        let server = stmpc_service::start(cfg, None).unwrap();
        let c = Client::new(&server.url(), Some(TOKEN.into()));
        let (s, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
        assert_eq!(s, 202, "{v}");
        let job = v["job"].as_str().unwrap().to_string();
        let mut st = Value::Null;
        for _ in 0..4000 {
            st = c.get(&format!("/v1/jobs/{job}")).unwrap().json();
            if st["sets_done"] == crash {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        assert_eq!(st["sets_done"], crash, "{st}");
        job
    };
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    c.wait_job(&job, WAIT, &mut |_| {}).unwrap();
    assert_eq!(metric(&c, "stmpc_resumed_sets_total"), 0.0);
    let json = c.family(&content_hash(&spec), false).unwrap();
    let served = StoredController::from_json_str(std::str::from_utf8(&json).unwrap()).unwrap();
    same_sets(&served, &local);
    assert_eq!(served.family.inner, local.family.inner);
    assert_eq!(served.family.nested, local.family.nested);
}

/// Another connection holds the database's write lock with a transaction open (and
/// spilled into the WAL): the routes that read (a finished job's status, a family not
/// fetched before, a stored design submitted again, the metrics) answer from the last
/// committed state without waiting for it.
#[test]
fn reads_answer_while_another_connection_holds_the_write_lock() {
    let db = TempDb::new("reads");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let spec = grid_spec(4, 1.0);
    let (s, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!(s, 202, "{v}");
    let (job, hash) = (v["job"].as_str().unwrap(), v["hash"].as_str().unwrap());
    c.wait_job(job, WAIT, &mut |_| {}).unwrap();
    let mut other = rusqlite::Connection::open(&db.0).unwrap();
    other.pragma_update(None, "cache_size", 8).unwrap();
    let tx = other
        .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
        .unwrap();
    tx.execute(
        "INSERT INTO families (hash, json, npz, created) VALUES ('uncommitted', ?1, x'', 0)",
        [vec![7u8; 1 << 20]],
    )
    .unwrap();
    let st = c.get(&format!("/v1/jobs/{job}")).unwrap();
    assert_eq!(
        (st.status, st.json()["state"].clone()),
        (200, "done".into())
    );
    let npz = c.get(&format!("/v1/families/{hash}?format=npz")).unwrap();
    assert_eq!(npz.status, 200);
    assert!(StoredController::from_npz(&npz.body).is_ok());
    let (s, again) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!((s, again["state"].clone()), (200, "done".into()), "{again}");
    assert_eq!(metric(&c, "stmpc_families"), 1.0);
    tx.rollback().unwrap();
    assert_eq!(metric(&c, "stmpc_http_5xx_total"), 0.0);
}

/// A database the service cannot use stops the start with its problem named (and
/// nothing served): a directory, a file of another schema version, a file of another
/// program, a read-only file, a file that is not a database.
#[test]
fn a_database_the_service_cannot_use_stops_the_start() {
    use stmpc_service::error::DatabaseProblem;
    let dir = TempDb::new("a-directory");
    std::fs::create_dir(&dir.0).unwrap();
    let version = TempDb::new("version");
    rusqlite::Connection::open(&version.0)
        .unwrap()
        .pragma_update(None, "user_version", 99)
        .unwrap();
    let foreign = TempDb::new("foreign");
    rusqlite::Connection::open(&foreign.0)
        .unwrap()
        .execute_batch("CREATE TABLE families (hash TEXT, pixels BLOB)")
        .unwrap();
    let made = TempDb::new("read-only");
    drop(stmpc_service::start(config(&made), None).unwrap());
    let read_only = TempDb(PathBuf::from(format!("file:{}?mode=ro", made.0.display())));
    let junk = TempDb::new("junk");
    std::fs::write(
        &junk.0,
        b"SQLite format 2\0 and then some bytes that are not a page",
    )
    .unwrap();
    for (db, want) in [
        (&dir, Some(DatabaseProblem::Directory)),
        (
            &version,
            Some(DatabaseProblem::SchemaVersion {
                found: 99,
                expected: stmpc_service::store::SCHEMA_VERSION,
            }),
        ),
        (&read_only, Some(DatabaseProblem::ReadOnly)),
        (&junk, None),
    ] {
        let e = stmpc_service::start(config(db), None).err().unwrap();
        assert!(e.to_string().starts_with("database "), "{e}");
        match (&e, &want) {
            (stmpc_service::ServiceError::DatabaseUnusable { problem, .. }, Some(w)) => {
                assert_eq!(problem, w, "{e}")
            }
            (stmpc_service::ServiceError::Database { .. }, None) => {}
            _ => panic!("{}: {e}", db.0.display()),
        }
    }
    let e = stmpc_service::start(config(&foreign), None).err().unwrap();
    assert!(
        e.to_string().contains("table families lacks the columns"),
        "{e}"
    );
}

#[test]
fn every_route_answers_and_a_fleet_maps_vehicles_to_classes() {
    let db = TempDb::new("routes");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let fleet = serde_json::json!({
        "classes": { "slow": grid_spec(10, 1.0), "fast": grid_spec(10, 0.5) },
        "vehicles": { "v1": "slow", "v2": "fast", "v3": "slow" },
    });
    let (s, v) = post(
        &c,
        "/v1/fleets",
        "application/json",
        &serde_json::to_vec(&fleet).unwrap(),
    );
    assert!(s == 200 || s == 202, "{v}");
    assert_eq!(v["vehicles"]["v1"], v["vehicles"]["v3"]);
    assert_ne!(v["vehicles"]["v1"], v["vehicles"]["v2"]);
    let job = v["classes"]["slow"]["job"]
        .as_str()
        .unwrap_or("")
        .to_string();
    for class in ["slow", "fast"] {
        if let Some(j) = v["classes"][class]["job"].as_str() {
            c.wait_job(j, WAIT, &mut |_| {}).unwrap();
        }
    }
    let (s, again) = post(
        &c,
        "/v1/fleets",
        "application/json",
        &serde_json::to_vec(&fleet).unwrap(),
    );
    assert_eq!(s, 200, "{again}");
    assert_eq!(again["pending"], 0);
    let bad = serde_json::json!({ "classes": {}, "vehicles": { "v1": "none" } });
    let (s, e) = post(
        &c,
        "/v1/fleets",
        "application/json",
        &serde_json::to_vec(&bad).unwrap(),
    );
    assert_eq!(s, 400);
    assert_eq!(e["error"]["field"], "vehicles.v1");
    // every route of the OpenAPI document is in the router (none hits the fallback)
    let hash = v["vehicles"]["v1"].as_str().unwrap();
    for (method, path) in ROUTES {
        let p = path.replace("{id}", &job).replace("{hash}", hash);
        let a = match *method {
            "get" => c.get(&p).unwrap(),
            "post" => c.send("POST", &p, "application/json", b"{}").unwrap(),
            _ => c.send("DELETE", &p, "", b"").unwrap(),
        };
        let text = String::from_utf8_lossy(&a.body);
        assert!(!text.contains("no such route"), "{method} {p}: {text}");
        assert!(a.status < 500, "{method} {p}: {}", a.status);
    }
    assert_eq!(c.get("/v1/nope").unwrap().status, 404);
}

/// Canonical JSON with one field replaced (`path` of object keys).
fn with(spec: &DesignSpec, path: &[&str], value: Value) -> Vec<u8> {
    let mut v = serde_json::to_value(spec).unwrap();
    let mut at = &mut v;
    for k in &path[..path.len() - 1] {
        at = &mut at[*k];
    }
    at[path[path.len() - 1]] = value;
    serde_json::to_vec(&v).unwrap()
}

/// Settings the engine refuses are refused before anything is queued (they were
/// accepted with 202 and failed in the worker, `cost.convergence = -1` after every set),
/// 422 naming the field; wrong types and absurd sizes are 400 naming it; nothing panics
/// and nothing is computed.
#[test]
fn invalid_settings_are_refused_before_queueing() {
    let db = TempDb::new("validate");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let spec = grid_spec(10, 1.0);
    let family = |k: &'static str| vec!["settings", "family", k];
    let cases: Vec<(Vec<&str>, Value, u16, &str)> = vec![
        (
            family("max_sets"),
            0.into(),
            422,
            "settings.family.max_sets",
        ),
        (
            family("facet_cap"),
            0.into(),
            422,
            "settings.family.facet_cap",
        ),
        (
            vec!["settings", "family", "numerics", "threads"],
            0.into(),
            422,
            "settings.family.numerics.threads",
        ),
        (
            vec!["settings", "family", "numerics", "tol", "eps"],
            0.0.into(),
            422,
            "settings.family.numerics.tol.eps",
        ),
        (
            vec!["settings", "cost", "convergence"],
            (-1.0).into(),
            422,
            "settings.cost.convergence",
        ),
        (
            family("facet_budget"),
            1.into(),
            422,
            "settings.family.facet_budget",
        ),
        (
            family("vertex_budget"),
            1.into(),
            422,
            "settings.family.vertex_budget",
        ),
        (
            vec!["settings", "terminal", "alpha_target"],
            1.5.into(),
            422,
            "settings.terminal.alpha_target",
        ),
        (
            vec!["settings", "x_eq"],
            serde_json::json!([0.0]),
            422,
            "settings.x_eq",
        ),
        (vec!["time_budget_s"], 0.0.into(), 422, "time_budget_s"),
        (vec!["time_budget_s"], (-1.0).into(), 422, "time_budget_s"),
        // 2^63 sets: over the server's limit, not an overflow
        (
            family("max_sets"),
            serde_json::json!(9_223_372_036_854_775_808u64),
            422,
            "settings.family.max_sets",
        ),
        (
            family("max_sets"),
            (-1).into(),
            400,
            "settings.family.max_sets",
        ),
        (
            family("max_sets"),
            1e308.into(),
            400,
            "settings.family.max_sets",
        ),
        (vec!["time_budget_s"], "NaN".into(), 400, "time_budget_s"),
        (
            vec!["time_budget_s"],
            "x".repeat(1_000_000).into(),
            400,
            "time_budget_s",
        ),
        (
            family("inner"),
            "x".repeat(1_000_000).into(),
            400,
            "settings.family.inner",
        ),
    ];
    for (path, value, status, field) in cases {
        let (s, e) = post(
            &c,
            "/v1/designs",
            "application/json",
            &with(&spec, &path, value),
        );
        assert_eq!(s, status, "{path:?}: {e}");
        assert_eq!(e["error"]["field"], field, "{path:?}: {e}");
        assert_eq!(e["error"]["status"], status);
    }
    // a budget of 1e308 s is a valid (never running out) budget
    let (s, v) = post(
        &c,
        "/v1/designs",
        "application/json",
        &with(&spec, &["time_budget_s"], 1e308.into()),
    );
    assert_eq!(s, 202, "{v}");
    let job = v["job"].as_str().unwrap().to_string();
    c.wait_job(&job, WAIT, &mut |_| {}).unwrap();
    assert_eq!(metric(&c, "stmpc_computations_total"), 1.0);
    assert_eq!(metric(&c, "stmpc_http_5xx_total"), 0.0);
}

/// A fleet whose canonical JSON names a vehicle (or a class) twice: refused with 422
/// naming it, as the TOML route does (a JSON object into a map kept the last).
#[test]
fn a_fleet_with_a_vehicle_id_twice_is_refused() {
    let db = TempDb::new("dup");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let class = serde_json::to_string(&grid_spec(5, 1.0)).unwrap();
    let body = format!(
        r#"{{"classes": {{"a": {class}}}, "vehicles": {{"v1": "a", "v2": "a", "v1": "a"}}}}"#
    );
    let (s, e) = post(&c, "/v1/fleets", "application/json", body.as_bytes());
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["error"]["field"], "vehicles.v1");
    let body =
        format!(r#"{{"classes": {{"a": {class}, "a": {class}}}, "vehicles": {{"v1": "a"}}}}"#);
    let (s, e) = post(&c, "/v1/fleets", "application/json", body.as_bytes());
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["error"]["field"], "classes.a");
    assert_eq!(metric(&c, "stmpc_computations_total"), 0.0);
}

/// The 4-D coupled vehicle (apps/scenarios/vehicle4_coupled.toml) with the mRPI terminal
/// set at `α = 0.5`: cheap to submit, more than a minute of `T⁰` on a worker (the spec is
/// the builder's settings, no `T⁰` computed here).
fn vehicle4_mrpi_spec(time_budget_s: Option<f64>) -> DesignSpec {
    use stmpc_engine::design::TerminalSpec;
    use stmpc_engine::terminal::MrpiSettings;
    let sys = stmpc_engine::LtiSystem::from_continuous(
        &faer::mat![
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, -0.1, 0.2],
            [0.0, 0.0, -0.2, -0.1]
        ],
        &faer::mat![[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        0.1,
        HPolytope::from_box(&[-20.0, -20.0, -5.0, -5.0], &[20.0, 20.0, 5.0, 5.0]).unwrap(),
        HPolytope::from_box(&[-2.0, -2.0], &[2.0, 2.0]).unwrap(),
        stmpc_engine::disturbance::Disturbance::Box(
            stmpc_geometry::AxisBox::new(
                &[-0.005, -0.005, -0.01, -0.01],
                &[0.005, 0.005, 0.01, 0.01],
            )
            .unwrap(),
        ),
    )
    .unwrap();
    let settings = Design::new(sys.clone())
        .terminal(TerminalSpec::Mrpi(MrpiSettings {
            alpha_target: 0.5,
            ..Default::default()
        }))
        .family(FamilySettings::fixed(30))
        .settings();
    DesignSpec {
        system: sys.to_json(),
        settings,
        contains_plus_terminal: Vec::new(),
        time_budget_s,
    }
}

/// Polls a job until it has finished, for at most 60 s.
fn finished(c: &Client, job: &str) -> Value {
    let mut st = Value::Null;
    for _ in 0..3000 {
        st = c.get(&format!("/v1/jobs/{job}")).unwrap().json();
        if matches!(st["state"].as_str(), Some("done" | "failed" | "cancelled")) {
            return st;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("still running after 60 s: {st}")
}

/// Cancel, the server's wall time and the design's own time budget reach a terminal
/// set under way (a DELETE answered 200 and the job stayed in stage "design" for
/// minutes): each stops it with its state and reason.
#[test]
fn cancel_the_wall_time_and_the_time_budget_stop_a_long_terminal_set() {
    // cancel (the server's wall time is 600 s, the job has no budget)
    let db = TempDb::new("terminal-stop");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let spec = vehicle4_mrpi_spec(None);
    let (s, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!(s, 202, "{v}");
    let job = v["job"].as_str().unwrap().to_string();
    for _ in 0..2000 {
        if c.get(&format!("/v1/jobs/{job}")).unwrap().json()["stage"] == "design" {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let a = c
        .send("DELETE", &format!("/v1/jobs/{job}"), "", b"")
        .unwrap();
    assert_eq!(a.status, 200, "{:?}", a.json());
    let st = finished(&c, &job);
    assert_eq!(st["state"], "cancelled", "{st}");
    drop(server);
    // the wall time of a server (1 s here)
    let db = TempDb::new("terminal-wall");
    let mut cfg = config(&db);
    cfg.limits.max_seconds = 1.0;
    let server = stmpc_service::start(cfg, None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let (s, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!(s, 202, "{v}");
    let st = finished(&c, v["job"].as_str().unwrap());
    assert_eq!(st["state"], "failed", "{st}");
    assert!(st["error"].as_str().unwrap().contains("wall time"), "{st}");
    // the design's own time budget (another design: another hash)
    let budgeted = vehicle4_mrpi_spec(Some(0.2));
    assert_ne!(content_hash(&budgeted), content_hash(&spec));
    let (s, v) = post(&c, "/v1/designs", "application/json", &body(&budgeted));
    assert_eq!(s, 202, "{v}");
    let st = finished(&c, v["job"].as_str().unwrap());
    assert_eq!(st["state"], "failed", "{st}");
    let why = st["error"].as_str().unwrap();
    assert!(
        why.starts_with(
            "terminal set: stopped: the time budget family.time_budget_s = 0.2 s ran out"
        ),
        "{st}"
    );
}

/// A translator whose every call blocks until released (a slow scenario translation:
/// before the fix two of them held both async threads and `/v1/health` timed out).
struct Blocking {
    entered: std::sync::atomic::AtomicUsize,
    released: std::sync::atomic::AtomicBool,
}

impl Translator for Blocking {
    fn design(&self, _body: &str, _f: BodyFormat) -> Result<DesignSpec, ApiError> {
        use std::sync::atomic::Ordering;
        self.entered.fetch_add(1, Ordering::SeqCst);
        // bounded: 30 s at most, whatever the test does
        for _ in 0..3000 {
            if self.released.load(Ordering::SeqCst) {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Err(ApiError::unprocessable("system.T_s", "refused"))
    }
    fn fleet(&self, body: &str, f: BodyFormat) -> Result<FleetSpec, ApiError> {
        self.design(body, f)?;
        Err(ApiError::unprocessable("fleet", "refused"))
    }
}

/// Four slow submissions at once (more than the two async threads): the server still
/// answers `/v1/health` while they are being translated, then refuses each.
#[test]
fn slow_submissions_leave_the_server_answering() {
    use std::sync::atomic::Ordering;
    let db = TempDb::new("hostile");
    let t = std::sync::Arc::new(Blocking {
        entered: 0.into(),
        released: false.into(),
    });
    // released when the test ends, also when it fails
    struct Release(std::sync::Arc<Blocking>);
    impl Drop for Release {
        fn drop(&mut self) {
            self.0.released.store(true, Ordering::SeqCst);
        }
    }
    let _release = Release(std::sync::Arc::clone(&t));
    let server = stmpc_service::start(config(&db), Some(t.clone())).unwrap();
    let url = server.url();
    let answers = std::thread::scope(|s| {
        let posts: Vec<_> = (0..4)
            .map(|_| {
                let url = url.clone();
                s.spawn(move || {
                    let c = Client::new(&url, Some(TOKEN.into()));
                    c.send("POST", "/v1/designs", "application/toml", b"[system]")
                        .map(|a| a.status)
                })
            })
            .collect();
        // every submission is in the translator (bounded wait: 10 s)
        for _ in 0..1000 {
            if t.entered.load(Ordering::SeqCst) >= 4 {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let health = Client::with_timeout(&url, None, 5.0)
            .unwrap()
            .get("/v1/health")
            .map(|a| a.status);
        t.released.store(true, Ordering::SeqCst);
        let statuses: Vec<_> = posts.into_iter().map(|h| h.join().unwrap()).collect();
        (health, statuses)
    });
    let (health, statuses) = answers;
    assert_eq!(health.unwrap(), 200);
    assert_eq!(t.entered.load(Ordering::SeqCst), 4);
    for st in statuses {
        assert_eq!(st.unwrap(), 422);
    }
}

/// The time budget reaches the family on the server (it ran to `max_sets` there): the
/// grid generator with `X` × 10⁴ (its family never stops growing) and 2,000 sets asked
/// for stops at its budget, stored with status `budget` and fewer sets.
#[test]
fn a_time_budget_stops_the_family_on_the_server() {
    let db = TempDb::new("budget");
    let server = stmpc_service::start(config(&db), None).unwrap();
    let c = Client::new(&server.url(), Some(TOKEN.into()));
    let sys = stmpc_engine::thesis::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-2e6, -6e5], &[2e6, 6e5]).unwrap())
        .unwrap();
    let settings = Design::new(sys.clone())
        .require(HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap())
        .family(FamilySettings::fixed(2000))
        .settings();
    let spec = DesignSpec {
        system: sys.to_json(),
        settings,
        contains_plus_terminal: Vec::new(),
        time_budget_s: Some(0.3),
    };
    let (s, v) = post(&c, "/v1/designs", "application/json", &body(&spec));
    assert_eq!(s, 202, "{v}");
    let st = finished(&c, v["job"].as_str().unwrap());
    assert_eq!(st["state"], "done", "{st}");
    assert_eq!(st["max_sets"], 2000, "{st}");
    let json = c.family(&content_hash(&spec), false).unwrap();
    let served = StoredController::from_json_str(std::str::from_utf8(&json).unwrap()).unwrap();
    assert!(
        matches!(
            served.family.status,
            stmpc_engine::family::FamilyStatus::Budget { .. }
        ),
        "{:?}",
        served.family.status
    );
    assert!(served.family.last_index() < 2000);
}
