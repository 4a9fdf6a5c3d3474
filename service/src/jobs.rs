//! The job queue and its workers: a bounded queue of design jobs, `--workers` threads
//! that compute them (checkpointing every set into the [`Store`]), deduplication of
//! identical designs by content hash, progress for status and event streams, cancel,
//! and resumption of unfinished jobs when the server starts again.

use crate::error::ServiceError;
use crate::metrics::Metrics;
use crate::spec::{content_hash, from_json, DesignSpec, JobLimits};
use crate::store::{CheckpointRow, Store};
use serde::Serialize;
use std::collections::{HashMap, HashSet, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use stmpc_engine::certify::Method;
use stmpc_engine::family::{FamilyPrefix, FamilyProgress, FamilyStatus};
use stmpc_engine::progress;
use stmpc_engine::stored::StoredController;
use stmpc_engine::LtiSystem;
use stmpc_geometry::ops::minimize::minimized;
use stmpc_geometry::{Context, Deadline};
use stmpc_geometry::{StopCheck, Tolerance};
use tokio::sync::watch;

/// What a job's status and event stream report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Progress {
    /// The job id.
    pub job: String,
    /// The content hash of its design.
    pub hash: String,
    /// `queued`, `running`, `done`, `failed` or `cancelled`.
    pub state: String,
    /// `queued`, `design` (checks, `K`, `T⁰`), `family`, `store`, `done`.
    pub stage: String,
    /// Sets `T¹ … Tˡ` done.
    pub sets_done: usize,
    /// `N` asked for (`settings.family.max_sets`).
    pub max_sets: usize,
    /// Why it failed or was cancelled.
    pub error: Option<String>,
}

impl Progress {
    /// Whether the job will not change any more.
    pub fn finished(&self) -> bool {
        matches!(self.state.as_str(), "done" | "failed" | "cancelled")
    }
}

/// The outcome of a submission.
#[derive(Debug, Clone, PartialEq)]
pub enum Submitted {
    /// The family is stored: fetch it by hash.
    Cached {
        /// The content hash.
        hash: String,
    },
    /// A job computes it (a new one, or the one already queued or running for the same
    /// design: `deduplicated`).
    Job {
        /// The job id.
        id: String,
        /// The content hash.
        hash: String,
        /// Whether an identical job was already under way.
        deduplicated: bool,
    },
    /// The queue is full (429).
    QueueFull {
        /// Its capacity.
        capacity: usize,
    },
}

/// Fault injection for tests: a worker that has checkpointed this many sets of a job
/// stops as if the process had been killed (the job stays `running` in the database).
pub type CrashAfter = Option<usize>;

struct Active {
    /// hash → job id of the queued or running job.
    by_hash: HashMap<String, String>,
    /// job id → its progress channel.
    progress: HashMap<String, watch::Sender<Progress>>,
    /// The cancel flag of each running job, polled by every long stage of its design
    /// (the terminal set, the family's steps: [`stmpc_engine::family::FamilySettings::stop`]).
    running: HashMap<String, Arc<AtomicBool>>,
    queue: VecDeque<String>,
    /// Jobs admitted whose row is being written: they count against the capacity and
    /// join the queue once the row is committed.
    pending: HashSet<String>,
}

/// The queue, the workers' shared state and the metrics. The lock of the in-memory
/// state is never held across a database call.
pub struct Jobs {
    active: Mutex<Active>,
    wake: Condvar,
    capacity: usize,
    store: Arc<Store>,
    limits: JobLimits,
    shutdown: AtomicBool,
    crash_after: CrashAfter,
    counter: AtomicU64,
    /// The counters of `/v1/metrics`.
    pub metrics: Metrics,
}

fn lock(m: &Mutex<Active>) -> MutexGuard<'_, Active> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Jobs {
    /// A queue of `capacity` jobs on the database `store`.
    pub fn new(
        store: Arc<Store>,
        capacity: usize,
        limits: JobLimits,
        crash_after: CrashAfter,
    ) -> Self {
        Jobs {
            active: Mutex::new(Active {
                by_hash: HashMap::new(),
                progress: HashMap::new(),
                running: HashMap::new(),
                queue: VecDeque::new(),
                pending: HashSet::new(),
            }),
            wake: Condvar::new(),
            capacity,
            store,
            limits,
            shutdown: AtomicBool::new(false),
            crash_after,
            counter: AtomicU64::new(0),
            metrics: Metrics::default(),
        }
    }

    /// Jobs waiting for a worker.
    pub fn queue_len(&self) -> usize {
        lock(&self.active).queue.len()
    }

    fn new_id(&self, hash: &str) -> String {
        let c = self.counter.fetch_add(1, Ordering::Relaxed);
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let d = <sha2::Sha256 as sha2::Digest>::digest(format!("{hash}/{c}/{t}").as_bytes());
        format!("j{}", &crate::spec::hex(&d)[..32])
    }

    /// Submits a design: the stored family if there is one, the job already computing
    /// it, or a new queued job (unless the queue is full). The admission is decided under
    /// the lock of the in-memory state, so identical concurrent submissions start one
    /// job; the job's row is written after it, and the job queued once the row is
    /// committed.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn submit(&self, spec: &DesignSpec) -> Result<Submitted, ServiceError> {
        let hash = content_hash(spec);
        if self.store.has_family(&hash)? {
            return Ok(Submitted::Cached { hash });
        }
        let text = serde_json::to_string(spec).map_err(|e| ServiceError::Config {
            field: "spec",
            message: e.to_string(),
        })?;
        let id = self.new_id(&hash);
        let max_sets = spec.settings.family.max_sets;
        if let Some(early) = self.admit(&id, &hash, max_sets) {
            return Ok(early);
        }
        // a job of this design that finished between the first look and the admission
        // has stored its family before it left `by_hash`: look again
        let written = self.store.has_family(&hash).and_then(|stored| {
            if stored {
                return Ok(false);
            }
            self.store.insert_job(&id, &hash, &text).map(|_| true)
        });
        let mut a = lock(&self.active);
        if a.pending.remove(&id) {
            if matches!(written, Ok(true)) {
                a.queue.push_back(id.clone());
                self.wake.notify_one();
            } else {
                a.by_hash.remove(&hash);
                a.progress.remove(&id);
            }
            drop(a);
        } else {
            // cancelled while its row was written ([`Jobs::cancel`]): the row says so
            // before the progress channel goes
            drop(a);
            let marked = match written {
                Ok(true) => {
                    self.store
                        .update_job(&id, "cancelled", "cancelled", 0, Some("cancelled"))
                }
                _ => Ok(()),
            };
            lock(&self.active).progress.remove(&id);
            marked?;
        }
        Ok(if written? {
            Submitted::Job {
                id,
                hash,
                deduplicated: false,
            }
        } else {
            Submitted::Cached { hash }
        })
    }

    /// Admits a new job `id` of `hash` under the lock (`None`: admitted, pending), or
    /// answers with the job already under way or a full queue.
    fn admit(&self, id: &str, hash: &str, max_sets: usize) -> Option<Submitted> {
        let mut a = lock(&self.active);
        if let Some(id) = a.by_hash.get(hash) {
            self.metrics.deduplicated.fetch_add(1, Ordering::Relaxed);
            return Some(Submitted::Job {
                id: id.clone(),
                hash: hash.to_string(),
                deduplicated: true,
            });
        }
        if a.queue.len() + a.pending.len() >= self.capacity {
            self.metrics.rejected_full.fetch_add(1, Ordering::Relaxed);
            return Some(Submitted::QueueFull {
                capacity: self.capacity,
            });
        }
        self.track(&mut a, id, hash, max_sets, 0);
        a.pending.insert(id.to_string());
        None
    }

    /// Makes job `id` of `hash` known: its hash and its progress channel.
    fn track(&self, a: &mut Active, id: &str, hash: &str, max_sets: usize, done: usize) {
        a.by_hash.insert(hash.to_string(), id.to_string());
        let (tx, _) = watch::channel(Progress {
            job: id.to_string(),
            hash: hash.to_string(),
            state: "queued".into(),
            stage: "queued".into(),
            sets_done: done,
            max_sets,
            error: None,
        });
        a.progress.insert(id.to_string(), tx);
    }

    /// Queues again every job left `queued` or `running` by an earlier process (they
    /// resume from their checkpoints).
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn resume_unfinished(&self) -> Result<usize, ServiceError> {
        let jobs = self.store.unfinished_jobs()?;
        let mut found = Vec::with_capacity(jobs.len());
        for j in &jobs {
            let max_sets = self
                .store
                .job_spec(&j.id)?
                .and_then(|t| from_json::<DesignSpec>(t.as_bytes()).ok())
                .map_or(0, |s| s.settings.family.max_sets);
            found.push((j, max_sets));
        }
        let mut duplicates = Vec::new();
        let mut a = lock(&self.active);
        for (j, max_sets) in found {
            if a.by_hash.contains_key(&j.hash) {
                // two unfinished jobs of one design (not written by this server): one runs
                duplicates.push(j);
                continue;
            }
            self.track(&mut a, &j.id, &j.hash, max_sets, j.sets_done);
            a.queue.push_back(j.id.clone());
        }
        self.wake.notify_all();
        drop(a);
        for j in duplicates {
            self.store.update_job(
                &j.id,
                "cancelled",
                "cancelled",
                j.sets_done,
                Some("duplicate"),
            )?;
        }
        Ok(jobs.len())
    }

    /// A receiver of a job's progress, while the job is known to this process.
    pub fn watch(&self, id: &str) -> Option<watch::Receiver<Progress>> {
        lock(&self.active).progress.get(id).map(|t| t.subscribe())
    }

    /// Cancels a queued or running job; `false` if it is not active here. A running job
    /// stops within its current stage's next check (the terminal set's LPs, the
    /// family's steps), not at the end of its set. A queued job reports `cancelled` at
    /// once; its row says so when this returns.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn cancel(&self, id: &str) -> Result<bool, ServiceError> {
        let mut a = lock(&self.active);
        let Some(tx) = a.progress.get(id).cloned() else {
            return Ok(false);
        };
        let pending = a.pending.remove(id);
        let queued = a.queue.iter().position(|q| q == id);
        if !pending && queued.is_none() {
            if let Some(flag) = a.running.get(id) {
                flag.store(true, Ordering::SeqCst);
            }
            return Ok(true);
        }
        if let Some(pos) = queued {
            a.queue.remove(pos);
        }
        let p = tx.borrow().clone();
        a.by_hash.remove(&p.hash);
        drop(a);
        tx.send_replace(Progress {
            state: "cancelled".into(),
            stage: "cancelled".into(),
            error: Some("cancelled".into()),
            ..p.clone()
        });
        if pending {
            // [`Jobs::submit`] marks the row once written, then drops the channel
            return Ok(true);
        }
        // the progress channel answers `cancelled` until the row does
        let written =
            self.store
                .update_job(id, "cancelled", "cancelled", p.sets_done, Some("cancelled"));
        lock(&self.active).progress.remove(id);
        written.map(|_| true)
    }

    /// Stops the workers after their current job.
    pub fn shutdown(&self) {
        self.shutdown.store(true, Ordering::SeqCst);
        let _a = lock(&self.active);
        self.wake.notify_all();
    }

    /// Starts `n` worker threads (they share the store's write connection).
    ///
    /// # Errors
    /// [`ServiceError::Config`] if a thread cannot be started.
    pub fn start_workers(
        self: &Arc<Self>,
        n: usize,
    ) -> Result<Vec<std::thread::JoinHandle<()>>, ServiceError> {
        (0..n)
            .map(|k| {
                let jobs = Arc::clone(self);
                std::thread::Builder::new()
                    .name(format!("stmpc-worker-{k}"))
                    .spawn(move || jobs.worker())
                    .map_err(|e| ServiceError::Config {
                        field: "--workers",
                        message: format!("cannot start a worker thread: {e}"),
                    })
            })
            .collect()
    }

    fn next(&self) -> Option<String> {
        let mut a = lock(&self.active);
        loop {
            if self.shutdown.load(Ordering::SeqCst) {
                return None;
            }
            if let Some(id) = a.queue.pop_front() {
                a.running
                    .insert(id.clone(), Arc::new(AtomicBool::new(false)));
                return Some(id);
            }
            a = self.wake.wait(a).unwrap_or_else(|p| p.into_inner());
        }
    }

    fn worker(&self) {
        let store = &*self.store;
        while let Some(id) = self.next() {
            self.metrics.computations.fetch_add(1, Ordering::Relaxed);
            let outcome = self.run(store, &id);
            let Some(tx) = lock(&self.active).progress.get(&id).cloned() else {
                continue;
            };
            let mut p = tx.borrow().clone();
            match outcome {
                Ok(Outcome::Crashed) => return,
                Ok(Outcome::Done(sets)) => {
                    p.state = "done".into();
                    p.stage = "done".into();
                    p.sets_done = sets;
                }
                Ok(Outcome::Stopped(state, why)) | Err((state, why)) => {
                    let _ = store.update_job(&id, state, state, p.sets_done, Some(&why));
                    p.state = state.into();
                    p.stage = state.into();
                    p.error = Some(why);
                }
            }
            let mut a = lock(&self.active);
            a.by_hash.remove(&p.hash);
            a.running.remove(&id);
            a.progress.remove(&id);
            drop(a);
            tx.send_replace(p);
        }
    }

    fn send(&self, id: &str, f: impl FnOnce(&mut Progress)) {
        if let Some(tx) = lock(&self.active).progress.get(id) {
            tx.send_modify(f);
        }
    }

    /// Why the job's stop request fired, if it did: its cancel flag, or the wall time
    /// over the server's limit.
    fn stopped_by(&self, stop: &JobStop) -> Option<Outcome> {
        if stop.cancelled.load(Ordering::SeqCst) {
            return Some(Outcome::Stopped("cancelled", "cancelled".into()));
        }
        if stop.over_time() {
            return Some(Outcome::Stopped(
                "failed",
                format!(
                    "wall time over this server's limit of {} s per job",
                    self.limits.max_seconds
                ),
            ));
        }
        None
    }

    fn run(&self, store: &Store, id: &str) -> Result<Outcome, (&'static str, String)> {
        let failed = |e: String| ("failed", e);
        let stop = JobStop {
            cancelled: lock(&self.active)
                .running
                .get(id)
                .cloned()
                .unwrap_or_default(),
            clock: std::time::Instant::now(),
            max_seconds: self.limits.max_seconds,
        };
        let text = store
            .job_spec(id)
            .map_err(|e| failed(e.to_string()))?
            .ok_or_else(|| failed("job missing from the database".into()))?;
        let spec: DesignSpec = from_json(text.as_bytes()).map_err(|e| failed(e.message))?;
        let hash = content_hash(&spec);
        let _ = store.update_job(id, "running", "design", 0, None);
        self.send(id, |p| {
            p.state = "running".into();
            p.stage = "design".into();
        });
        let sys = LtiSystem::from_json(&spec.system).map_err(|e| failed(format!("system: {e}")))?;
        let n = sys.n();
        // the cancel flag and the wall time reach every long stage (T⁰ included)
        let check = stop.check();
        let prepared = spec.design().map_err(|e| failed(e.message))?;
        let prepared = match prepared.stop_when(Arc::clone(&check)).prepare() {
            Ok(p) => p,
            Err(e) => return self.stopped_by(&stop).ok_or_else(|| failed(e.to_string())),
        };
        let deadline = Deadline::NONE.with_stop(Some(check));
        let t0 = match minimized(
            &prepared.terminal.set,
            Context::new(&Tolerance::DEFAULT).until(&deadline),
        ) {
            Ok(t0) => t0,
            Err(e) => {
                return self
                    .stopped_by(&stop)
                    .ok_or_else(|| failed(format!("T⁰: {e}")))
            }
        };
        let cps = store
            .checkpoints(&hash, n)
            .map_err(|e| failed(e.to_string()))?;
        let resumed = cps.len();
        let prefix = FamilyPrefix {
            sets: std::iter::once(t0)
                .chain(cps.iter().map(|c| c.set.clone()))
                .collect(),
            targets: cps.iter().map(|c| c.target.clone()).collect(),
            seconds: std::iter::once(0.0)
                .chain(cps.iter().map(|c| c.seconds))
                .collect(),
        };
        self.send(id, |p| {
            p.stage = "family".into();
            p.sets_done = resumed;
        });
        let mut hook = Hook {
            jobs: self,
            store,
            id,
            hash: &hash,
            stop: &stop,
            last: 0.0,
            crashed: false,
            error: None,
            started: false,
        };
        let built = prepared.build_resumed(Some(prefix), &mut hook);
        let (crashed, error) = (hook.crashed, hook.error);
        if let Some(e) = error {
            return Err(failed(format!("checkpoint: {e}")));
        }
        if crashed {
            return Ok(Outcome::Crashed);
        }
        // a family the cancel flag or the wall time stopped is not stored
        if let Some(outcome) = self.stopped_by(&stop) {
            return Ok(outcome);
        }
        let designed = built.map_err(|e| failed(e.to_string()))?;
        if let FamilyStatus::NotNested { index, margin } = &designed.controller.family().status {
            return Err(failed(format!(
                "the family is not nested at T^{index} (margin {margin:e})"
            )));
        }
        // what the service serves is certified first, by the verifier and policy of
        // `stmpc certify` (the fast path), and the certificate is stored with it
        self.send(id, |p| p.stage = "certify".into());
        let (stored, certificate) = StoredController::from_designed(&designed)
            .certified(None, Method::Fast)
            .map_err(|e| failed(format!("certify: {e}")))?;
        if !certificate.certified {
            let first = certificate
                .failures
                .first()
                .map_or("", |f| f.message.as_str());
            return Err(failed(format!(
                "the computed family does not certify ({} failed checks; the first: {first}); it is not stored",
                certificate.failures.len()
            )));
        }
        self.send(id, |p| p.stage = "store".into());
        let json = stored.to_json_string().map_err(|e| failed(e.to_string()))?;
        let npz = stored.to_npz().map_err(|e| failed(e.to_string()))?;
        let sets = stored.family.last_index();
        store
            .finish(id, &hash, json.as_bytes(), &npz, sets)
            .map_err(|e| failed(e.to_string()))?;
        Ok(Outcome::Done(sets))
    }
}

enum Outcome {
    Done(usize),
    Stopped(&'static str, String),
    Crashed,
}

/// What stops a running job: its cancel flag ([`Jobs::cancel`]) and the server's wall
/// time per job, polled through [`JobStop::check`] by every long stage of the design.
struct JobStop {
    cancelled: Arc<AtomicBool>,
    clock: std::time::Instant,
    max_seconds: f64,
}

impl JobStop {
    fn over_time(&self) -> bool {
        self.clock.elapsed().as_secs_f64() > self.max_seconds
    }

    /// The design's stop request ([`stmpc_engine::design::Design::stop_when`]).
    fn check(&self) -> StopCheck {
        let (flag, clock, max) = (Arc::clone(&self.cancelled), self.clock, self.max_seconds);
        Arc::new(move || flag.load(Ordering::Relaxed) || clock.elapsed().as_secs_f64() > max)
    }
}

/// Checkpoints every set, reports progress, stops on cancel, wall time or injected
/// crash.
struct Hook<'a> {
    jobs: &'a Jobs,
    store: &'a Store,
    id: &'a str,
    hash: &'a str,
    stop: &'a JobStop,
    last: f64,
    crashed: bool,
    error: Option<String>,
    /// A set was reported: the first report tells whether the engine used the
    /// checkpoints (it restarts at the last one) or ignored them (it restarts at `T¹`).
    started: bool,
}

impl progress::Progress for Hook<'_> {
    fn set(&mut self, p: &FamilyProgress<'_>) -> bool {
        if !std::mem::replace(&mut self.started, true) && p.index > 1 {
            // the engine resumed: T¹ … T^{index−1} are the checkpoints, T^index again
            self.jobs
                .metrics
                .resumed_sets
                .fetch_add(p.index as u64, Ordering::Relaxed);
        }
        let row = CheckpointRow {
            index: p.index,
            set: p.set.clone(),
            target: p.target.clone(),
            seconds: p.elapsed - self.last,
        };
        self.last = p.elapsed;
        match self.store.checkpoint_set(self.id, self.hash, &row) {
            Ok(true) => {}
            Ok(false) => {
                self.error = Some("the job is missing from the database".into());
                return false;
            }
            Err(e) => {
                self.error = Some(e.to_string());
                return false;
            }
        }
        self.jobs.send(self.id, |q| q.sets_done = p.index);
        self.jobs
            .metrics
            .sets_computed
            .fetch_add(1, Ordering::Relaxed);
        if self.jobs.crash_after.is_some_and(|k| p.index >= k) {
            self.crashed = true;
            return false;
        }
        // also polled inside the steps (FamilySettings::stop); here after every set
        !(self.stop.cancelled.load(Ordering::SeqCst) || self.stop.over_time())
    }
}
