//! The SQLite database (WAL mode): jobs, the checkpointed sets of running jobs, and the
//! finished families, all keyed by the content hash of their design.
//!
//! ```text
//! jobs(id PRIMARY KEY, hash, spec, state, sets_done, stage, error, created, updated)
//! checkpoints(hash, idx, set_rows, set_b, tilde_rows, tilde_b, seconds, PRIMARY KEY(hash, idx))
//! families(hash PRIMARY KEY, json, npz, created)
//! ```
//!
//! One [`Store`] serves a process: one write connection behind a mutex (every write is
//! one `IMMEDIATE` transaction on it, so writers of this process never meet SQLite's
//! lock) and a few read-only connections (`readers.rs`) that read the last committed
//! state while a write is under way. Every call blocks: callers run it off the async
//! threads (`spawn_blocking`, or a worker thread).
//!
//! A job checkpoints every set `Tˡ` (with `T̃ˡ⁻¹` and its seconds) as raw little-endian
//! `f64`s, in one transaction with the job's progress, so a resumed job continues from
//! bit-identical sets. A family enters `families` in the same transaction that marks its
//! job done and drops its checkpoints: a reader sees either no family or a whole one.
//!
//! Entry points: [`Store::open`]; the jobs' rows ([`Store::insert_job`],
//! [`Store::update_job`], [`Store::job`], …, in `job_rows.rs`); the sets and families
//! ([`Store::checkpoint_set`], [`Store::checkpoints`], [`Store::finish`],
//! [`Store::family`], …, in `families.rs`); the schema ([`SCHEMA_VERSION`], `schema.rs`).

mod families;
mod job_rows;
mod readers;
mod schema;

use crate::error::ServiceError;
use readers::Readers;
use rusqlite::{Connection, Transaction, TransactionBehavior};
use std::path::Path;
use std::sync::{Mutex, PoisonError};
use stmpc_geometry::HPolytope;

pub use job_rows::STATES;
pub use schema::SCHEMA_VERSION;

/// The read-only connections a server opens by default.
pub const DEFAULT_READERS: usize = 4;

/// How long a connection waits for a lock another process holds before it answers
/// `SQLITE_BUSY`.
pub const BUSY_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// One row of `jobs`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JobRow {
    /// The job id.
    pub id: String,
    /// The content hash of its design.
    pub hash: String,
    /// `queued`, `running`, `done`, `failed` or `cancelled`.
    pub state: String,
    /// Sets `T¹ … Tˡ` computed (checkpointed) so far.
    pub sets_done: usize,
    /// The current stage (`queued`, `design`, `family`, `store`, `done`, …).
    pub stage: String,
    /// Why it failed or was cancelled.
    pub error: Option<String>,
    /// `N` asked for (`settings.family.max_sets` of its spec; 0 if the spec has none).
    pub max_sets: usize,
}

/// A checkpointed set.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckpointRow {
    /// `l`.
    pub index: usize,
    /// `Tˡ`.
    pub set: HPolytope,
    /// `T̃ˡ⁻¹`.
    pub target: HPolytope,
    /// Seconds spent on `Tˡ`.
    pub seconds: f64,
}

/// The database of a process: its write connection and its readers (module docs).
pub struct Store {
    writer: Mutex<Connection>,
    readers: Readers,
    path: String,
}

impl Store {
    /// Opens (creating) the database file at `path` in WAL mode, with the tables of
    /// [`SCHEMA_VERSION`], and `readers` read-only connections to it.
    ///
    /// # Errors
    /// [`ServiceError::DatabaseUnusable`] for a directory, `:memory:`, a read-only file,
    /// a file that refuses WAL, or another schema; [`ServiceError::Database`] for what
    /// SQLite refuses (a file that is not a database, one it cannot create);
    /// [`ServiceError::Config`] for `readers` = 0.
    pub fn open(path: &Path, readers: usize) -> Result<Store, ServiceError> {
        let name = path.display().to_string();
        if readers == 0 {
            return Err(ServiceError::Config {
                field: "readers",
                message: "a store needs at least one read connection".into(),
            });
        }
        let unusable = |problem| ServiceError::DatabaseUnusable {
            path: name.clone(),
            problem,
        };
        schema::check_path(path).map_err(unusable)?;
        let database = |source| ServiceError::Database {
            path: name.clone(),
            source,
        };
        let mut conn = Connection::open(path).map_err(database)?;
        match schema::init(&mut conn) {
            Ok(Ok(())) => {}
            Ok(Err(problem)) => return Err(unusable(problem)),
            Err(e) => return Err(database(e)),
        }
        let readers = Readers::open(path, readers).map_err(database)?;
        Ok(Store {
            writer: Mutex::new(conn),
            readers,
            path: name,
        })
    }

    fn err(&self, source: rusqlite::Error) -> ServiceError {
        ServiceError::Database {
            path: self.path.clone(),
            source,
        }
    }

    /// Runs `f` on a read-only connection (waiting for one if all are in use): it sees
    /// the last committed state, whatever write is under way.
    fn read<T>(
        &self,
        f: impl FnOnce(&Connection) -> rusqlite::Result<T>,
    ) -> Result<T, ServiceError> {
        self.readers.with(f).map_err(|e| self.err(e))
    }

    /// Runs `f` in one `IMMEDIATE` transaction on the write connection and commits it
    /// (an error of `f` rolls it back).
    fn write<T>(
        &self,
        f: impl FnOnce(&Transaction<'_>) -> rusqlite::Result<T>,
    ) -> Result<T, ServiceError> {
        let mut conn = self.writer.lock().unwrap_or_else(PoisonError::into_inner);
        let tx = conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| self.err(e))?;
        let out = f(&tx).map_err(|e| self.err(e))?;
        tx.commit().map_err(|e| self.err(e))?;
        Ok(out)
    }
}

fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

#[cfg(test)]
mod tests;
