//! A small blocking client of the service (ureq, plain HTTP on loopback), for
//! `stmpc family --server URL` and `stmpc fleet --server URL`: submit, poll the job
//! until it finishes, fetch the family, and check that the family is the design that
//! was asked for before anyone uses it ([`check_family`]).
//!
//! [`Client::with_timeout`] bounds every connect and read and the whole conversation
//! (submission, polling, fetching) by one timeout; [`Client::new`] waits up to 60 s per
//! request.

use crate::error::ServiceError;
use crate::spec::{content_hash, validate_hash, validate_job_id, BodyFormat, DesignSpec};
use serde_json::Value;
use std::time::{Duration, Instant};
use stmpc_engine::controller::Controller;
use stmpc_engine::stored::StoredController;

/// The largest answer read (a family file).
pub const MAX_RESPONSE_BYTES: u64 = 1 << 30;

/// The per-request timeout of [`Client::new`].
pub const DEFAULT_REQUEST_TIMEOUT: Duration = Duration::from_secs(60);

/// A client of one server.
pub struct Client {
    base: String,
    token: Option<String>,
    agent: ureq::Agent,
    /// The longest wait of one request.
    per_request: Duration,
    /// The end of the whole conversation ([`Client::with_timeout`]), and the timeout.
    deadline: Option<(Instant, Duration)>,
}

/// An answer: the HTTP status and the body.
#[derive(Debug, Clone)]
pub struct Answer {
    /// The status code.
    pub status: u16,
    /// The body.
    pub body: Vec<u8>,
}

impl Answer {
    /// The body as JSON (`null` if it is not JSON).
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or(Value::Null)
    }
}

impl Client {
    /// A client of `base` (`http://127.0.0.1:7878`), with an optional bearer token; each
    /// request waits up to [`DEFAULT_REQUEST_TIMEOUT`].
    pub fn new(base: &str, token: Option<String>) -> Client {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(DEFAULT_REQUEST_TIMEOUT))
            .build()
            .into();
        Client {
            base: base.trim_end_matches('/').to_string(),
            token,
            agent,
            per_request: DEFAULT_REQUEST_TIMEOUT,
            deadline: None,
        }
    }

    /// A client whose connects, reads and whole conversation (every request, the
    /// polling of jobs and the retries of a full queue) end within `seconds` of now: a
    /// request that would pass that instant fails with [`ServiceError::Timeout`].
    ///
    /// ```
    /// use stmpc_service::client::Client;
    /// assert!(Client::with_timeout("http://127.0.0.1:7878", None, 5.0).is_ok());
    /// for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e308] {
    ///     assert!(Client::with_timeout("http://127.0.0.1:7878", None, bad).is_err());
    /// }
    /// ```
    ///
    /// # Errors
    /// [`ServiceError::Config`] naming `--timeout` unless `seconds` is positive, finite
    /// and representable as a deadline.
    pub fn with_timeout(
        base: &str,
        token: Option<String>,
        seconds: f64,
    ) -> Result<Client, ServiceError> {
        let bad = |why: &str| ServiceError::Config {
            field: "--timeout",
            message: format!("{seconds}: {why}"),
        };
        if !(seconds.is_finite() && seconds > 0.0) {
            return Err(bad("must be a positive, finite number of seconds"));
        }
        let timeout = Duration::try_from_secs_f64(seconds)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| bad("not a representable duration"))?;
        let end = Instant::now()
            .checked_add(timeout)
            .ok_or_else(|| bad("too far in the future for the clock"))?;
        let mut c = Client::new(base, token);
        // the user's timeout is every request's (a never-answering server: one wait of
        // `seconds`, not 60 s)
        c.per_request = timeout;
        c.deadline = Some((end, timeout));
        Ok(c)
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// How long the next request may take: the per-request timeout, cut to what is left
    /// of the conversation's timeout.
    ///
    /// # Errors
    /// [`ServiceError::Timeout`] once the conversation's timeout has passed.
    fn request_timeout(&self, path: &str) -> Result<Duration, ServiceError> {
        let Some((end, timeout)) = self.deadline else {
            return Ok(self.per_request);
        };
        let left = end.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(self.timed_out(path, timeout));
        }
        Ok(left.min(self.per_request))
    }

    fn timed_out(&self, path: &str, timeout: Duration) -> ServiceError {
        ServiceError::Timeout {
            url: self.url(path),
            seconds: timeout.as_secs_f64(),
        }
    }

    /// `wait` cut to what is left of the conversation's timeout.
    fn bounded(&self, wait: Duration) -> Duration {
        match self.deadline {
            Some((end, _)) => wait.min(end.saturating_duration_since(Instant::now())),
            None => wait,
        }
    }

    /// A transport error, as [`ServiceError::Timeout`] when the conversation's timeout
    /// cut it short.
    fn transport(&self, path: &str, e: ureq::Error) -> ServiceError {
        match (self.deadline, &e) {
            (Some((_, timeout)), ureq::Error::Timeout(_)) => self.timed_out(path, timeout),
            _ => self.fail(path, e),
        }
    }

    fn fail(&self, path: &str, message: impl std::fmt::Display) -> ServiceError {
        ServiceError::Client {
            url: self.url(path),
            message: message.to_string(),
        }
    }

    /// `GET path`.
    ///
    /// # Errors
    /// [`ServiceError::Client`] for a transport error.
    pub fn get(&self, path: &str) -> Result<Answer, ServiceError> {
        let t = self.request_timeout(path)?;
        let mut req = self
            .agent
            .get(&self.url(path))
            .config()
            .timeout_global(Some(t))
            .build();
        if let Some(t) = &self.token {
            req = req.header("Authorization", &format!("Bearer {t}"));
        }
        let r = req.call().map_err(|e| self.transport(path, e))?;
        self.answer(path, r)
    }

    /// `method path` with a body.
    ///
    /// # Errors
    /// [`ServiceError::Client`] for a transport error.
    pub fn send(
        &self,
        method: &str,
        path: &str,
        content_type: &str,
        body: &[u8],
    ) -> Result<Answer, ServiceError> {
        let url = self.url(path);
        let t = Some(self.request_timeout(path)?);
        let auth = self.token.as_ref().map(|t| format!("Bearer {t}"));
        let r = match method {
            "DELETE" => {
                let mut req = self.agent.delete(&url).config().timeout_global(t).build();
                if let Some(a) = &auth {
                    req = req.header("Authorization", a);
                }
                req.call()
            }
            _ => {
                let mut req = self
                    .agent
                    .post(&url)
                    .config()
                    .timeout_global(t)
                    .build()
                    .header("Content-Type", content_type);
                if let Some(a) = &auth {
                    req = req.header("Authorization", a);
                }
                req.send(body)
            }
        }
        .map_err(|e| self.transport(path, e))?;
        self.answer(path, r)
    }

    fn answer(
        &self,
        path: &str,
        mut r: ureq::http::Response<ureq::Body>,
    ) -> Result<Answer, ServiceError> {
        let status = r.status().as_u16();
        // one allocation of the announced length: reading into a growing Vec spent a
        // third of a loopback lookup's CPU time in realloc copies and in zeroing the
        // grown capacity (perf on examples/loadgen, docs/service.md, "Load")
        let announced = r
            .headers()
            .get(ureq::http::header::CONTENT_LENGTH)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0)
            .min(MAX_RESPONSE_BYTES);
        let mut body = Vec::with_capacity(usize::try_from(announced).unwrap_or(0));
        std::io::Read::read_to_end(
            &mut r
                .body_mut()
                .with_config()
                .limit(MAX_RESPONSE_BYTES)
                .reader(),
            &mut body,
        )
        .map_err(|e| match (self.deadline, e.kind()) {
            (Some((_, timeout)), std::io::ErrorKind::TimedOut) => self.timed_out(path, timeout),
            _ => self.fail(path, e),
        })?;
        Ok(Answer { status, body })
    }

    /// The error of a non-2xx answer, with the server's message and field.
    fn refused(&self, path: &str, a: &Answer) -> ServiceError {
        let v = a.json();
        let e = &v["error"];
        let message = match (e["field"].as_str(), e["message"].as_str()) {
            (Some(f), Some(m)) => format!("{} {f}: {m}", a.status),
            (None, Some(m)) => format!("{} {m}", a.status),
            _ => format!("{} {}", a.status, String::from_utf8_lossy(&a.body)),
        };
        self.fail(path, message)
    }

    /// Submits to `path` (`/v1/designs` or `/v1/fleets`) and returns the answer's JSON
    /// (200 or 202), retrying a full queue (429) for up to `wait` (and within the
    /// client's timeout).
    ///
    /// # Errors
    /// [`ServiceError::Client`] with the server's message and field.
    pub fn submit(
        &self,
        path: &str,
        body: &[u8],
        format: BodyFormat,
        wait: Duration,
    ) -> Result<Value, ServiceError> {
        let ct = match format {
            BodyFormat::Json => "application/json",
            BodyFormat::Toml => "application/toml",
        };
        let start = Instant::now();
        loop {
            let a = self.send("POST", path, ct, body)?;
            match a.status {
                200 | 202 => return Ok(a.json()),
                429 | 503 if start.elapsed() < self.bounded(wait) => {
                    std::thread::sleep(Duration::from_millis(200).min(self.bounded(wait)))
                }
                _ => return Err(self.refused(path, &a)),
            }
        }
    }

    /// Polls a job until it is done (`Ok`) or failed or cancelled (`Err`), for up to
    /// `wait` (and within the client's timeout); `on_progress(sets_done)` after each
    /// poll.
    ///
    /// # Errors
    /// [`ServiceError::Client`].
    pub fn wait_job(
        &self,
        id: &str,
        wait: Duration,
        on_progress: &mut dyn FnMut(usize),
    ) -> Result<(), ServiceError> {
        validate_job_id("job", id).map_err(|e| self.fail("/v1/jobs", e.message))?;
        let path = format!("/v1/jobs/{id}");
        let start = Instant::now();
        let mut pause = Duration::from_millis(5);
        loop {
            let a = self.get(&path)?;
            if a.status != 200 {
                return Err(self.refused(&path, &a));
            }
            let v = a.json();
            on_progress(v["sets_done"].as_u64().unwrap_or(0) as usize);
            match v["state"].as_str() {
                Some("done") => return Ok(()),
                Some("failed") | Some("cancelled") => {
                    return Err(self.fail(
                        &path,
                        format!(
                            "job {}: {}",
                            v["state"].as_str().unwrap_or(""),
                            v["error"].as_str().unwrap_or("")
                        ),
                    ))
                }
                _ if start.elapsed() > wait => {
                    return Err(self.fail(&path, format!("still running after {wait:?}")))
                }
                _ => {
                    if let Some((end, timeout)) = self.deadline {
                        if Instant::now() + pause >= end {
                            return Err(self.timed_out(&path, timeout));
                        }
                    }
                    std::thread::sleep(pause);
                    pause = (pause * 2).min(Duration::from_millis(25));
                }
            }
        }
    }

    /// A family by hash, as JSON or `.npz` bytes.
    ///
    /// # Errors
    /// [`ServiceError::Client`] (404 for an unknown hash).
    pub fn family(&self, hash: &str, npz: bool) -> Result<Vec<u8>, ServiceError> {
        validate_hash("hash", hash).map_err(|e| self.fail("/v1/families", e.message))?;
        let path = format!(
            "/v1/families/{hash}?format={}",
            if npz { "npz" } else { "json" }
        );
        let a = self.get(&path)?;
        if a.status != 200 {
            return Err(self.refused(&path, &a));
        }
        Ok(a.body)
    }

    /// Submits a design and waits for its family: `(hash, bytes)`, as the server sent
    /// them (check them with [`check_family`] before use: [`Client::checked_design`]).
    ///
    /// # Errors
    /// [`ServiceError::Client`], [`ServiceError::Timeout`].
    pub fn design(
        &self,
        body: &[u8],
        format: BodyFormat,
        npz: bool,
        wait: Duration,
        on_progress: &mut dyn FnMut(usize),
    ) -> Result<(String, Vec<u8>), ServiceError> {
        let v = self.submit("/v1/designs", body, format, wait)?;
        let hash = v["hash"].as_str().unwrap_or("").to_string();
        if let Some(job) = v["job"].as_str() {
            self.wait_job(job, wait, on_progress)?;
        }
        let bytes = self.family(&hash, npz)?;
        Ok((hash, bytes))
    }

    /// [`Client::design`] of `body`, the submission whose canonical design is `spec`, with
    /// the answer checked against it ([`check_family`]): `(hash, bytes, stored)`.
    ///
    /// # Errors
    /// As [`Client::design`], and [`ServiceError::Untrusted`] when the server's hash or
    /// family is not the design of `spec`.
    pub fn checked_design(
        &self,
        spec: &DesignSpec,
        body: &[u8],
        format: BodyFormat,
        npz: bool,
        wait: Duration,
        on_progress: &mut dyn FnMut(usize),
    ) -> Result<(String, Vec<u8>, StoredController), ServiceError> {
        let (hash, bytes) = self.design(body, format, npz, wait, on_progress)?;
        let (stored, _) = check_family(spec, &hash, &bytes, npz)?;
        Ok((hash, bytes, stored))
    }
}

/// Checks that what a server returned for the submission `spec` is its design before
/// it is written or used: the hash the server answered with is `spec`'s content hash
/// ([`content_hash`]); the bytes parse as a stored controller (`.npz` or JSON); its
/// design hash matches its content ([`StoredController::design_hash_mismatches`]); its
/// system (`A`, `B`, `X`, `U`, `D`, `T_s`), its design settings and the equilibrium and
/// cost it runs with are those of `spec` (up to the last bits a JSON round trip may
/// change); and it loads as a controller ([`StoredController::to_controller`]), which is
/// returned with it.
///
/// # Errors
/// [`ServiceError::Untrusted`] naming the part that differs.
pub fn check_family(
    spec: &DesignSpec,
    hash: &str,
    bytes: &[u8],
    npz: bool,
) -> Result<(StoredController, Controller), ServiceError> {
    let untrusted = |part: &str, message: String| ServiceError::Untrusted {
        part: part.to_string(),
        message,
    };
    let want = content_hash(spec);
    if hash != want {
        return Err(untrusted(
            "hash",
            format!("the server answered with {hash:?}, the submission's content hash is {want}"),
        ));
    }
    let parsed = if npz {
        StoredController::from_npz(bytes).map_err(|e| e.to_string())
    } else {
        std::str::from_utf8(bytes)
            .map_err(|e| format!("not UTF-8: {e}"))
            .and_then(|t| StoredController::from_json_str(t).map_err(|e| e.to_string()))
    };
    let stored = parsed.map_err(|e| {
        untrusted(
            "file",
            format!(
                "{} bytes that are not a stored controller: {e}",
                bytes.len()
            ),
        )
    })?;
    let bad = stored.design_hash_mismatches();
    if !bad.is_empty() {
        return Err(untrusted(
            "design_hash",
            format!("does not match the content of {}", bad.join(", ")),
        ));
    }
    let settings = &spec.settings;
    let parts = [
        ("system", to_value(&stored.system), to_value(&spec.system)),
        (
            "design_settings",
            to_value(&stored.design_settings),
            to_value(&Some(settings)),
        ),
        ("x_eq", to_value(&stored.x_eq), to_value(&settings.x_eq)),
        ("u_eq", to_value(&stored.u_eq), to_value(&settings.u_eq)),
        ("cost", to_value(&stored.cost), to_value(&settings.cost)),
    ];
    for (part, got, asked) in parts {
        if let Some(at) = first_difference(&got, &asked, part) {
            return Err(untrusted(&at, "differs from the submission".into()));
        }
    }
    let controller = stored
        .to_controller()
        .map_err(|e| untrusted("controller", e.to_string()))?;
    Ok((stored, controller))
}

fn to_value<T: serde::Serialize>(v: &T) -> Value {
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// The path of the first place where `a` and `b` differ (`None` when they agree; numbers
/// agree within a few units in the last place, what a JSON round trip and the row
/// normalisation of a polytope may change).
fn first_difference(a: &Value, b: &Value, path: &str) -> Option<String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64()?, y.as_f64()?);
            let close = x == y || (x - y).abs() <= 1e-12 * x.abs().max(y.abs());
            (!close).then(|| path.to_string())
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Some(format!("{path} (length {} for {})", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (p, q))| first_difference(p, q, &format!("{path}[{i}]")))
        }
        (Value::Object(x), Value::Object(y)) => {
            if let Some(k) = x
                .keys()
                .chain(y.keys())
                .find(|k| x.get(*k).is_none() || y.get(*k).is_none())
            {
                return Some(format!("{path}.{k}"));
            }
            x.iter()
                .find_map(|(k, p)| first_difference(p, &y[k], &format!("{path}.{k}")))
        }
        _ => (a != b).then(|| path.to_string()),
    }
}
