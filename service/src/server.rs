//! The HTTP server: the router ([`ROUTES`], served as OpenAPI at `/v1/openapi.json`),
//! the bearer-token check, the body limit, and the handlers over the [`Jobs`] queue and
//! the [`Store`].
//!
//! [`start`] binds the address, resumes unfinished jobs, starts the workers and serves
//! on a runtime of its own; the returned [`Running`] stops everything when dropped (so a
//! failing test never leaves a server behind).

use crate::error::{ApiError, ServiceError};
use crate::jobs::{CrashAfter, Jobs, Progress, Submitted};
use crate::spec::{
    from_json, is_canonical, validate_hash, validate_job_id, BodyFormat, DesignSpec, FleetSpec,
    JobLimits, Translator,
};
use crate::store::{Store, DEFAULT_READERS};
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection, QueryRejection};
use axum::extract::{DefaultBodyLimit, Path, Query, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::{self, Next};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{delete, get, post};
use axum::serve::ListenerExt;
use axum::{Json, Router};
use serde_json::json;
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Arc, RwLock};

/// Every route of the router: method and path (the OpenAPI document lists each).
pub const ROUTES: &[(&str, &str)] = &[
    ("get", "/v1/health"),
    ("get", "/v1/openapi.json"),
    ("get", "/v1/metrics"),
    ("post", "/v1/designs"),
    ("post", "/v1/fleets"),
    ("get", "/v1/jobs/{id}"),
    ("delete", "/v1/jobs/{id}"),
    ("get", "/v1/jobs/{id}/events"),
    ("get", "/v1/families/{hash}"),
    ("get", "/v1/controllers/{hash}"),
];

/// The OpenAPI 3 document served at `/v1/openapi.json`.
pub const OPENAPI: &str = include_str!("openapi.json");

/// How the server runs.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// The address (loopback by default; port 0 picks a free port).
    pub addr: SocketAddr,
    /// The SQLite database file.
    pub db: PathBuf,
    /// Worker threads computing designs.
    pub workers: usize,
    /// The bearer token every endpoint but health requires (`None`: no token, only
    /// allowed on a loopback address).
    pub token: Option<String>,
    /// Jobs that may wait for a worker; a submission beyond it gets 429.
    pub queue_capacity: usize,
    /// The largest request body, bytes (413 beyond).
    pub body_limit: usize,
    /// Per-job limits.
    pub limits: JobLimits,
    /// Families kept in memory for fetches (each in both formats).
    pub cache_entries: usize,
    /// Read-only database connections of the request handlers and the workers.
    pub db_readers: usize,
    /// Fault injection for tests ([`CrashAfter`]); `None` in service.
    pub crash_after: CrashAfter,
}

impl ServerConfig {
    /// Loopback, port 7878, `stmpc.db`, 2 workers, no token, 64 queued jobs, 4 MiB
    /// bodies, the default [`JobLimits`], 256 cached families,
    /// [`DEFAULT_READERS`] database readers.
    pub fn new(db: PathBuf) -> Self {
        ServerConfig {
            addr: SocketAddr::from(([127, 0, 0, 1], 7878)),
            db,
            workers: 2,
            token: None,
            queue_capacity: 64,
            body_limit: 4 << 20,
            limits: JobLimits::default(),
            cache_entries: 256,
            db_readers: DEFAULT_READERS,
            crash_after: None,
        }
    }

    fn validate(&self) -> Result<(), ServiceError> {
        let bad = |field, message: &str| {
            Err(ServiceError::Config {
                field,
                message: message.to_string(),
            })
        };
        if self.workers == 0 || self.workers > 256 {
            return bad("--workers", "must be 1 … 256");
        }
        if self.db_readers == 0 || self.db_readers > 64 {
            return bad("db_readers", "must be 1 … 64");
        }
        if self.queue_capacity == 0 {
            return bad("queue_capacity", "must be ≥ 1");
        }
        if self.token.is_none() && !self.addr.ip().is_loopback() {
            return bad(
                "--addr",
                "a non-loopback address needs a token (--token-file)",
            );
        }
        if self.token.as_ref().is_some_and(|t| t.len() < 16) {
            return bad("--token-file", "the token must have at least 16 characters");
        }
        Ok(())
    }
}

/// The most bytes of a token file read ([`read_token_file`]).
pub const MAX_TOKEN_FILE_BYTES: u64 = 64 * 1024;

/// Reads a token file (its first line, trimmed). At most [`MAX_TOKEN_FILE_BYTES`] are
/// read, whatever size the file system reports (`/dev/zero` and FIFOs report 0).
///
/// # Errors
/// [`ServiceError::File`] naming the file; [`ServiceError::Config`] for an empty one, one
/// over the cap, or one that is not UTF-8 text.
pub fn read_token_file(path: &std::path::Path) -> Result<String, ServiceError> {
    use std::io::Read;
    let file_error = |source| ServiceError::File {
        path: path.display().to_string(),
        source,
    };
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_TOKEN_FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(file_error)?;
    if bytes.len() as u64 > MAX_TOKEN_FILE_BYTES {
        return Err(ServiceError::Config {
            field: "--token-file",
            message: format!(
                "{}: more than {MAX_TOKEN_FILE_BYTES} bytes (reading stopped there); a token file holds one line",
                path.display()
            ),
        });
    }
    let text = String::from_utf8(bytes).map_err(|_| ServiceError::Config {
        field: "--token-file",
        message: format!("{}: not UTF-8 text", path.display()),
    })?;
    let t = text.lines().next().unwrap_or("").trim().to_string();
    if t.is_empty() {
        return Err(ServiceError::Config {
            field: "--token-file",
            message: format!("{}: empty", path.display()),
        });
    }
    Ok(t)
}

/// Equal-length digests compared without an early exit (the comparison takes the same
/// time wherever the first difference is).
fn digest_eq(a: &[u8; 32], b: &[u8; 32]) -> bool {
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn digest(s: &str) -> [u8; 32] {
    Sha256::digest(s.as_bytes()).into()
}

type Cached = HashMap<(String, bool), Bytes>;

struct App {
    jobs: Arc<Jobs>,
    store: Arc<Store>,
    token: Option<[u8; 32]>,
    translator: Option<Arc<dyn Translator>>,
    limits: JobLimits,
    cache: RwLock<Cached>,
    cache_entries: usize,
}

impl App {
    /// Runs `f` on the store off the async threads (a read waits for a free reader,
    /// a write for the write connection).
    async fn db<T: Send + 'static>(
        self: &Arc<Self>,
        f: impl FnOnce(&Store) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let app = Arc::clone(self);
        tokio::task::spawn_blocking(move || f(&app.store))
            .await
            .map_err(|e| ApiError::internal("database task", e))?
            .map_err(|e| ApiError::internal("database", e))
    }
}

impl App {
    /// Whether the family `hash` is in the in-memory cache of fetched families.
    fn in_memory(&self, hash: &str) -> bool {
        let c = self.cache.read().unwrap_or_else(|p| p.into_inner());
        [false, true]
            .iter()
            .any(|npz| c.contains_key(&(hash.to_string(), *npz)))
    }
}

/// A running server: its address; [`Running::stop`] (or drop) shuts it down.
pub struct Running {
    addr: SocketAddr,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
    jobs: Arc<Jobs>,
    workers: Vec<std::thread::JoinHandle<()>>,
}

impl Running {
    /// The bound address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `http://ADDR`.
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// Blocks until the server stops (Ctrl-C or SIGTERM).
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// Stops serving and the workers (a running job stops after its current set and
    /// stays `running` in the database, to resume at the next start).
    pub fn stop(mut self) {
        self.stop_now();
    }

    fn stop_now(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.jobs.shutdown();
        // workers finish their current job; do not wait for them here (a crashed
        // worker in a test has returned already)
        self.workers.clear();
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop_now();
    }
}

/// Starts the server (module docs).
///
/// # Errors
/// [`ServiceError`] for a bad configuration, the database, or the address.
pub fn start(
    cfg: ServerConfig,
    translator: Option<Arc<dyn Translator>>,
) -> Result<Running, ServiceError> {
    cfg.validate()?;
    let store = Arc::new(Store::open(&cfg.db, cfg.db_readers)?);
    let jobs = Arc::new(Jobs::new(
        Arc::clone(&store),
        cfg.queue_capacity,
        cfg.limits,
        cfg.crash_after,
    ));
    jobs.resume_unfinished()?;
    let workers = jobs.start_workers(cfg.workers)?;
    let addr_s = cfg.addr.to_string();
    let serve_err = |source| ServiceError::Serve {
        addr: addr_s.clone(),
        source,
    };
    let listener = std::net::TcpListener::bind(cfg.addr).map_err(serve_err)?;
    listener.set_nonblocking(true).map_err(serve_err)?;
    let addr = listener.local_addr().map_err(serve_err)?;
    let app = Arc::new(App {
        jobs: Arc::clone(&jobs),
        store,
        token: cfg.token.as_deref().map(digest),
        translator,
        limits: cfg.limits,
        cache: RwLock::new(HashMap::new()),
        cache_entries: cfg.cache_entries,
    });
    let router = router(app, cfg.body_limit);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(serve_err)?;
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let thread = std::thread::Builder::new()
        .name("stmpc-serve".into())
        .spawn(move || {
            rt.block_on(async move {
                let Ok(listener) = tokio::net::TcpListener::from_std(listener) else {
                    return;
                };
                let stop = async move {
                    tokio::select! {
                        _ = rx => {},
                        _ = tokio::signal::ctrl_c() => {},
                    }
                };
                // answers leave at once (no Nagle wait behind an unacknowledged segment)
                let listener = listener.tap_io(|s| {
                    let _ = s.set_nodelay(true);
                });
                let _ = axum::serve(listener, router)
                    .with_graceful_shutdown(stop)
                    .await;
            });
            rt.shutdown_background();
        })
        .map_err(serve_err)?;
    Ok(Running {
        addr,
        shutdown: Some(tx),
        thread: Some(thread),
        jobs,
        workers,
    })
}

fn router(app: Arc<App>, body_limit: usize) -> Router {
    let protected = Router::new()
        .route("/v1/openapi.json", get(openapi))
        .route("/v1/metrics", get(metrics))
        .route("/v1/designs", post(submit_design))
        .route("/v1/fleets", post(submit_fleet))
        .route("/v1/jobs/{id}", get(job_status))
        .route("/v1/jobs/{id}", delete(cancel_job))
        .route("/v1/jobs/{id}/events", get(job_events))
        .route("/v1/families/{hash}", get(fetch_family))
        .route("/v1/controllers/{hash}", get(fetch_family))
        .route_layer(middleware::from_fn_with_state(Arc::clone(&app), auth));
    Router::new()
        .route("/v1/health", get(health))
        .merge(protected)
        .fallback(no_route)
        .layer(DefaultBodyLimit::max(body_limit))
        .layer(middleware::from_fn_with_state(Arc::clone(&app), observe))
        .with_state(app)
}

async fn observe(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    let t = std::time::Instant::now();
    let res = next.run(req).await;
    let m = &app.jobs.metrics;
    if res.status().is_server_error() {
        m.errors_5xx.fetch_add(1, Ordering::Relaxed);
    }
    m.observe(t.elapsed().as_secs_f64());
    res
}

async fn auth(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    let Some(want) = &app.token else {
        return next.run(req).await;
    };
    let given = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    match given {
        Some(t) if digest_eq(&digest(t.trim()), want) => next.run(req).await,
        Some(_) => unauthorized("wrong bearer token"),
        None => unauthorized("missing 'Authorization: Bearer TOKEN'"),
    }
}

fn unauthorized(msg: &str) -> Response {
    let mut r = ApiError::new(StatusCode::UNAUTHORIZED, Some("Authorization"), msg).into_response();
    r.headers_mut()
        .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    r
}

async fn no_route() -> ApiError {
    ApiError::not_found("path", "no such route (GET /v1/openapi.json lists them)")
}

async fn health() -> Json<serde_json::Value> {
    Json(json!({ "status": "ok", "engine_version": crate::spec::ENGINE_VERSION }))
}

async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI).into_response()
}

async fn metrics(State(app): State<Arc<App>>) -> Result<Response, ApiError> {
    let (jobs, families) = app.db(|s| Ok((s.job_counts()?, s.family_count()?))).await?;
    let text = app
        .jobs
        .metrics
        .render(app.jobs.queue_len(), &jobs, families);
    Ok(([(header::CONTENT_TYPE, "text/plain; version=0.0.4")], text).into_response())
}

fn body_of(body: Result<Bytes, BytesRejection>) -> Result<Bytes, ApiError> {
    body.map_err(|r| ApiError::new(r.status(), Some("body"), r.body_text()))
}

fn format_of(headers: &HeaderMap) -> Result<BodyFormat, ApiError> {
    let ct = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("application/json");
    let ct = ct.split(';').next().unwrap_or("").trim();
    match ct {
        "application/json" => Ok(BodyFormat::Json),
        "application/toml" | "text/toml" => Ok(BodyFormat::Toml),
        other => Err(ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            Some("Content-Type"),
            format!("{other:?}: send application/json or application/toml"),
        )),
    }
}

/// The body as a canonical form `T` (JSON with `key`) or through the translator.
fn parse<T: serde::de::DeserializeOwned>(
    app: &App,
    headers: &HeaderMap,
    body: &[u8],
    key: &str,
    translate: impl FnOnce(&dyn Translator, &str, BodyFormat) -> Result<T, ApiError>,
) -> Result<T, ApiError> {
    let format = format_of(headers)?;
    if format == BodyFormat::Json && is_canonical(body, key) {
        return from_json(body);
    }
    let text = std::str::from_utf8(body)
        .map_err(|e| ApiError::bad_request("body", format!("not UTF-8: {e}")))?;
    match &app.translator {
        Some(t) => translate(t.as_ref(), text, format),
        None => Err(ApiError::bad_request(
            key,
            "missing (this server takes the canonical JSON form only)",
        )),
    }
}

fn submitted_json(s: &Submitted) -> (StatusCode, serde_json::Value) {
    match s {
        Submitted::Cached { hash } => (
            StatusCode::OK,
            json!({ "state": "done", "hash": hash, "family": format!("/v1/families/{hash}") }),
        ),
        Submitted::Job {
            id,
            hash,
            deduplicated,
        } => (
            StatusCode::ACCEPTED,
            json!({ "state": "queued", "job": id, "hash": hash, "deduplicated": deduplicated,
                    "status": format!("/v1/jobs/{id}"), "family": format!("/v1/families/{hash}") }),
        ),
        Submitted::QueueFull { capacity } => (
            StatusCode::TOO_MANY_REQUESTS,
            json!({ "error": { "status": 429, "field": null,
                "message": format!("the job queue is full ({capacity} jobs waiting): retry later") } }),
        ),
    }
}

fn count(app: &App, s: &Submitted) {
    let m = &app.jobs.metrics;
    match s {
        Submitted::Cached { .. } => m.cache_hits.fetch_add(1, Ordering::Relaxed),
        _ => m.cache_misses.fetch_add(1, Ordering::Relaxed),
    };
}

async fn submit_design(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = body_of(body)?;
    // every part of the request runs off the async threads: the translation (a
    // scenario's model and T⁰), the validation, the hash and the database
    let a = Arc::clone(&app);
    let s = tokio::task::spawn_blocking(move || -> Result<Submitted, ApiError> {
        let spec: DesignSpec = parse(&a, &headers, &body, "settings", |t, s, f| t.design(s, f))?;
        a.limits.check("", &spec)?;
        // a family fetched before is stored (families are never removed): no database trip
        let hash = crate::spec::content_hash(&spec);
        if a.in_memory(&hash) {
            return Ok(Submitted::Cached { hash });
        }
        a.jobs
            .submit(&spec)
            .map_err(|e| ApiError::internal("database", e))
    })
    .await
    .map_err(|e| ApiError::internal("submitting the design", e))??;
    count(&app, &s);
    let (status, v) = submitted_json(&s);
    let mut r = (status, Json(v)).into_response();
    if status == StatusCode::TOO_MANY_REQUESTS {
        r.headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    }
    Ok(r)
}

async fn submit_fleet(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = body_of(body)?;
    // a front end's fleet scenario is translated off the async threads (its classes'
    // terminal sets are computed there), and so are the classes' checks
    let a = Arc::clone(&app);
    let fleet: FleetSpec = tokio::task::spawn_blocking(move || {
        let fleet: FleetSpec = parse(&a, &headers, &body, "classes", |t, s, f| t.fleet(s, f))?;
        check_fleet(&a.limits, &fleet)?;
        Ok::<_, ApiError>(fleet)
    })
    .await
    .map_err(|e| ApiError::internal("translating the fleet", e))??;
    let jobs = Arc::clone(&app.jobs);
    let classes = fleet.classes.clone();
    let submitted = app
        .db(move |_| {
            classes
                .iter()
                .map(|(name, spec)| Ok((name.clone(), jobs.submit(spec)?)))
                .collect::<Result<BTreeMap<_, _>, ServiceError>>()
        })
        .await?;
    let mut out = serde_json::Map::new();
    let mut hashes = BTreeMap::new();
    let mut pending = 0;
    for (name, s) in &submitted {
        count(&app, s);
        if let Submitted::QueueFull { .. } = s {
            let (status, v) = submitted_json(s);
            return Ok((status, Json(v)).into_response());
        }
        let (status, v) = submitted_json(s);
        if status != StatusCode::OK {
            pending += 1;
        }
        if let Some(h) = v.get("hash").and_then(|h| h.as_str()) {
            hashes.insert(name.clone(), h.to_string());
        }
        out.insert(name.clone(), v);
    }
    let vehicles: BTreeMap<&String, &String> = fleet
        .vehicles
        .iter()
        .filter_map(|(id, c)| hashes.get(c).map(|h| (id, h)))
        .collect();
    let status = if pending == 0 {
        StatusCode::OK
    } else {
        StatusCode::ACCEPTED
    };
    Ok((
        status,
        Json(json!({ "pending": pending, "classes": out, "vehicles": vehicles })),
    )
        .into_response())
}

/// A fleet against the limits: its vehicle count, each vehicle's class, each class's
/// design ([`JobLimits::check`]).
fn check_fleet(limits: &JobLimits, fleet: &FleetSpec) -> Result<(), ApiError> {
    if fleet.vehicles.len() > limits.max_vehicles {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            Some("vehicles"),
            format!(
                "{} vehicles is over this server's limit of {}",
                fleet.vehicles.len(),
                limits.max_vehicles
            ),
        ));
    }
    for (id, class) in &fleet.vehicles {
        if !fleet.classes.contains_key(class) {
            return Err(ApiError::bad_request(
                &format!("vehicles.{id}"),
                format!("unknown class {class:?}"),
            ));
        }
    }
    for (name, spec) in &fleet.classes {
        limits.check(&format!("classes.{name}."), spec)?;
    }
    Ok(())
}

fn path_of(p: Result<Path<String>, PathRejection>, field: &str) -> Result<String, ApiError> {
    p.map(|Path(s)| s)
        .map_err(|r| ApiError::bad_request(field, r.body_text()))
}

async fn progress_of(app: &Arc<App>, id: String) -> Result<Progress, ApiError> {
    if let Some(rx) = app.jobs.watch(&id) {
        return Ok(rx.borrow().clone());
    }
    let row = app
        .db(move |s| s.job(&id))
        .await?
        .ok_or_else(|| ApiError::not_found("id", "no such job"))?;
    Ok(Progress {
        job: row.id,
        hash: row.hash,
        state: row.state,
        stage: row.stage,
        sets_done: row.sets_done,
        max_sets: row.max_sets,
        error: row.error,
    })
}

async fn job_status(
    State(app): State<Arc<App>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Json<Progress>, ApiError> {
    let id = path_of(id, "id")?;
    validate_job_id("id", &id)?;
    Ok(Json(progress_of(&app, id).await?))
}

async fn cancel_job(
    State(app): State<Arc<App>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Json<Progress>, ApiError> {
    let id = path_of(id, "id")?;
    validate_job_id("id", &id)?;
    let jobs = Arc::clone(&app.jobs);
    let key = id.clone();
    let active = app.db(move |_| jobs.cancel(&key)).await?;
    let p = progress_of(&app, id).await?;
    if !active && !p.finished() {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            Some("id"),
            "the job is not active on this server",
        ));
    }
    Ok(Json(p))
}

async fn job_events(
    State(app): State<Arc<App>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_of(id, "id")?;
    validate_job_id("id", &id)?;
    let first = progress_of(&app, id.clone()).await?;
    let rx = app.jobs.watch(&id);
    let event = |p: &Progress| {
        Event::default()
            .event("progress")
            .json_data(p)
            .unwrap_or_else(|_| Event::default().data("{}"))
    };
    // the current state, then every change until the job finishes
    let stream = futures_util::stream::unfold(
        (Some(first), rx, false),
        move |(first, mut rx, done)| async move {
            if let Some(p) = first {
                let fin = p.finished() || rx.is_none();
                return Some((
                    Ok::<_, std::convert::Infallible>(event(&p)),
                    (None, rx, fin),
                ));
            }
            if done {
                return None;
            }
            let r = rx.as_mut()?;
            r.changed().await.ok()?;
            let p = r.borrow_and_update().clone();
            let fin = p.finished();
            Some((Ok(event(&p)), (None, rx, fin)))
        },
    );
    Ok(Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response())
}

#[derive(serde::Deserialize)]
struct FetchQuery {
    format: Option<String>,
}

async fn fetch_family(
    State(app): State<Arc<App>>,
    hash: Result<Path<String>, PathRejection>,
    q: Result<Query<FetchQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let hash = path_of(hash, "hash")?;
    validate_hash("hash", &hash)?;
    let q = q.map_err(|r| ApiError::bad_request("format", r.body_text()))?;
    let npz = match q.format.as_deref() {
        None | Some("json") => false,
        Some("npz") => true,
        Some(other) => {
            return Err(ApiError::bad_request(
                "format",
                format!("{other:?}: json or npz"),
            ))
        }
    };
    let ct = if npz {
        "application/octet-stream"
    } else {
        "application/json"
    };
    let key = (hash.clone(), npz);
    let hit = app
        .cache
        .read()
        .unwrap_or_else(|p| p.into_inner())
        .get(&key)
        .cloned();
    let bytes = match hit {
        Some(b) => b,
        None => {
            let h = hash.clone();
            let b = app
                .db(move |s| s.family(&h, npz))
                .await?
                .ok_or_else(|| ApiError::not_found("hash", "no family with this hash"))?;
            let b = Bytes::from(b);
            let mut c = app.cache.write().unwrap_or_else(|p| p.into_inner());
            if c.len() < 2 * app.cache_entries {
                c.insert(key, b.clone());
            }
            b
        }
    };
    app.jobs.metrics.cache_hits.fetch_add(1, Ordering::Relaxed);
    Ok(([(header::CONTENT_TYPE, ct)], bytes).into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digests_compare_equal_only_when_equal() {
        let a = digest("0123456789abcdef");
        assert!(digest_eq(&a, &digest("0123456789abcdef")));
        assert!(!digest_eq(&a, &digest("0123456789abcdeg")));
    }

    #[test]
    fn openapi_lists_every_route() {
        let doc: serde_json::Value = serde_json::from_str(OPENAPI).unwrap();
        let paths = doc["paths"].as_object().unwrap();
        for (method, path) in ROUTES {
            assert!(
                paths.get(*path).and_then(|p| p.get(*method)).is_some(),
                "{method} {path} missing from openapi.json"
            );
        }
        let methods = ["get", "post", "put", "delete", "patch"];
        let listed: usize = paths
            .values()
            .map(|p| methods.iter().filter(|m| p.get(**m).is_some()).count())
            .sum();
        assert_eq!(
            listed,
            ROUTES.len(),
            "openapi.json lists routes the router lacks"
        );
    }

    #[test]
    fn a_public_address_needs_a_token() {
        let mut c = ServerConfig::new(":memory:".into());
        c.addr = SocketAddr::from(([0, 0, 0, 0], 0));
        let e = start(c, None).err().unwrap();
        assert!(e.to_string().starts_with("--addr"), "{e}");
    }

    /// The token file's cap holds for the bytes read: `/dev/zero` reports a size of 0.
    #[cfg(unix)]
    #[test]
    fn an_endless_token_file_is_refused_at_the_cap() {
        let e = read_token_file(std::path::Path::new("/dev/zero")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--token-file: /dev/zero: more than 65536 bytes (reading stopped there); a token file holds one line"
        );
    }
}
