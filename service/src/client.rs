//! A small blocking client of the service (ureq, plain HTTP on loopback), for
//! `stmpc family --server URL` and `stmpc fleet --server URL`: submit, poll the job
//! until it finishes, fetch the family.

use crate::error::ServiceError;
use crate::spec::{validate_hash, validate_job_id, BodyFormat};
use serde_json::Value;
use std::time::Duration;

/// The largest answer read (a family file).
pub const MAX_RESPONSE_BYTES: u64 = 1 << 30;

/// A client of one server.
pub struct Client {
    base: String,
    token: Option<String>,
    agent: ureq::Agent,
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
    /// A client of `base` (`http://127.0.0.1:7878`), with an optional bearer token.
    pub fn new(base: &str, token: Option<String>) -> Client {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(60)))
            .build()
            .into();
        Client {
            base: base.trim_end_matches('/').to_string(),
            token,
            agent,
        }
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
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
        let mut req = self.agent.get(&self.url(path));
        if let Some(t) = &self.token {
            req = req.header("Authorization", &format!("Bearer {t}"));
        }
        let r = req.call().map_err(|e| self.fail(path, e))?;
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
        let auth = self.token.as_ref().map(|t| format!("Bearer {t}"));
        let r = match method {
            "DELETE" => {
                let mut req = self.agent.delete(&url);
                if let Some(a) = &auth {
                    req = req.header("Authorization", a);
                }
                req.call()
            }
            _ => {
                let mut req = self.agent.post(&url).header("Content-Type", content_type);
                if let Some(a) = &auth {
                    req = req.header("Authorization", a);
                }
                req.send(body)
            }
        }
        .map_err(|e| self.fail(path, e))?;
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
        // grown capacity (perf on examples/loadgen, README "stmpc serve")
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
        .map_err(|e| self.fail(path, e))?;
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
    /// (200 or 202), retrying a full queue (429) for up to `wait`.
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
        let start = std::time::Instant::now();
        loop {
            let a = self.send("POST", path, ct, body)?;
            match a.status {
                200 | 202 => return Ok(a.json()),
                429 | 503 if start.elapsed() < wait => {
                    std::thread::sleep(Duration::from_millis(200))
                }
                _ => return Err(self.refused(path, &a)),
            }
        }
    }

    /// Polls a job until it is done (`Ok`) or failed or cancelled (`Err`), for up to
    /// `wait`; `on_progress(sets_done)` after each poll.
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
        let start = std::time::Instant::now();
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

    /// Submits a design and waits for its family: `(hash, bytes)`.
    ///
    /// # Errors
    /// [`ServiceError::Client`].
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
}
