//! The SQLite database (WAL mode): jobs, the checkpointed sets of running jobs, and the
//! finished families, all keyed by the content hash of their design.
//!
//! ```text
//! jobs(id PRIMARY KEY, hash, spec, state, sets_done, stage, error, created, updated)
//! checkpoints(hash, idx, set_rows, set_b, tilde_rows, tilde_b, seconds, PRIMARY KEY(hash, idx))
//! families(hash PRIMARY KEY, json, npz, created)
//! ```
//!
//! A job checkpoints every set `Tˡ` (with `T̃ˡ⁻¹` and its seconds) as raw little-endian
//! `f64`s, so a resumed job continues from bit-identical sets. A family enters
//! `families` in the same transaction that marks its job done and drops its
//! checkpoints: a reader sees either no family or a whole one.

use crate::error::ServiceError;
use rusqlite::{params, Connection, OptionalExtension};
use std::path::Path;
use stmpc_geometry::HPolytope;

/// The states of a job.
pub const STATES: [&str; 5] = ["queued", "running", "done", "failed", "cancelled"];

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

/// A connection to the database.
pub struct Store {
    conn: Connection,
    path: String,
}

fn f64_blob(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn blob_f64(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect()
}

fn polytope(n: usize, rows: &[u8], b: &[u8]) -> Option<HPolytope> {
    let (rows, b) = (blob_f64(rows), blob_f64(b));
    if n == 0 || rows.len() != b.len() * n {
        return None;
    }
    HPolytope::from_fn(n, b.len(), |i, j| rows[i * n + j], &b).ok()
}

fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

impl Store {
    /// Opens (creating) the database at `path` (`:memory:` for a private one), in WAL
    /// mode, with the tables.
    ///
    /// # Errors
    /// [`ServiceError::Database`] naming the file.
    pub fn open(path: &Path) -> Result<Store, ServiceError> {
        let name = path.display().to_string();
        let conn = Connection::open(path).map_err(|source| ServiceError::Database {
            path: name.clone(),
            source,
        })?;
        let s = Store { conn, path: name };
        s.init().map_err(|e| s.err(e))?;
        Ok(s)
    }

    fn err(&self, source: rusqlite::Error) -> ServiceError {
        ServiceError::Database {
            path: self.path.clone(),
            source,
        }
    }

    fn init(&self) -> rusqlite::Result<()> {
        self.conn.busy_timeout(std::time::Duration::from_secs(10))?;
        let _mode: String = self
            .conn
            .query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))?;
        self.conn.execute_batch(
            "PRAGMA synchronous=NORMAL;
             CREATE TABLE IF NOT EXISTS jobs (
                id TEXT PRIMARY KEY, hash TEXT NOT NULL, spec TEXT NOT NULL,
                state TEXT NOT NULL, sets_done INTEGER NOT NULL DEFAULT 0,
                stage TEXT NOT NULL DEFAULT 'queued', error TEXT,
                created REAL NOT NULL, updated REAL NOT NULL);
             CREATE INDEX IF NOT EXISTS jobs_hash ON jobs(hash);
             CREATE TABLE IF NOT EXISTS checkpoints (
                hash TEXT NOT NULL, idx INTEGER NOT NULL,
                set_rows BLOB NOT NULL, set_b BLOB NOT NULL,
                tilde_rows BLOB NOT NULL, tilde_b BLOB NOT NULL, seconds REAL NOT NULL,
                PRIMARY KEY (hash, idx));
             CREATE TABLE IF NOT EXISTS families (
                hash TEXT PRIMARY KEY, json BLOB NOT NULL, npz BLOB NOT NULL,
                created REAL NOT NULL);",
        )
    }

    /// Inserts a queued job.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn insert_job(&self, id: &str, hash: &str, spec: &str) -> Result<(), ServiceError> {
        let t = now();
        self.conn
            .execute(
                "INSERT INTO jobs (id, hash, spec, state, created, updated) VALUES (?1, ?2, ?3, 'queued', ?4, ?4)",
                params![id, hash, spec, t],
            )
            .map(|_| ())
            .map_err(|e| self.err(e))
    }

    /// Sets a job's state, stage, progress and error.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn update_job(
        &self,
        id: &str,
        state: &str,
        stage: &str,
        sets_done: usize,
        error: Option<&str>,
    ) -> Result<(), ServiceError> {
        self.conn
            .execute(
                "UPDATE jobs SET state = ?2, stage = ?3, sets_done = ?4, error = ?5, updated = ?6 WHERE id = ?1",
                params![id, state, stage, sets_done as i64, error, now()],
            )
            .map(|_| ())
            .map_err(|e| self.err(e))
    }

    fn job_of(r: &rusqlite::Row<'_>) -> rusqlite::Result<JobRow> {
        Ok(JobRow {
            id: r.get(0)?,
            hash: r.get(1)?,
            state: r.get(2)?,
            sets_done: r.get::<_, i64>(3)?.max(0) as usize,
            stage: r.get(4)?,
            error: r.get(5)?,
            max_sets: r.get::<_, Option<i64>>(6)?.unwrap_or(0).max(0) as usize,
        })
    }

    /// The columns [`Store::job_of`] reads.
    const JOB_COLUMNS: &'static str = "id, hash, state, sets_done, stage, error, \
        CAST(json_extract(spec, '$.settings.family.max_sets') AS INTEGER)";

    /// A job by id.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn job(&self, id: &str) -> Result<Option<JobRow>, ServiceError> {
        self.conn
            .query_row(
                &format!("SELECT {} FROM jobs WHERE id = ?1", Self::JOB_COLUMNS),
                params![id],
                Self::job_of,
            )
            .optional()
            .map_err(|e| self.err(e))
    }

    /// The spec (JSON) of a job.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn job_spec(&self, id: &str) -> Result<Option<String>, ServiceError> {
        self.conn
            .query_row("SELECT spec FROM jobs WHERE id = ?1", params![id], |r| {
                r.get(0)
            })
            .optional()
            .map_err(|e| self.err(e))
    }

    /// The jobs in `queued` or `running` state (to resume after a restart), oldest
    /// first.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn unfinished_jobs(&self) -> Result<Vec<JobRow>, ServiceError> {
        let mut st = self
            .conn
            .prepare(&format!(
                "SELECT {} FROM jobs WHERE state IN ('queued', 'running') ORDER BY created, id",
                Self::JOB_COLUMNS
            ))
            .map_err(|e| self.err(e))?;
        let rows = st
            .query_map([], Self::job_of)
            .and_then(|r| r.collect::<rusqlite::Result<Vec<_>>>())
            .map_err(|e| self.err(e));
        rows
    }

    /// Jobs by state.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn job_counts(&self) -> Result<Vec<(String, u64)>, ServiceError> {
        let mut out = Vec::new();
        for s in STATES {
            let c: i64 = self
                .conn
                .query_row(
                    "SELECT COUNT(*) FROM jobs WHERE state = ?1",
                    params![s],
                    |r| r.get(0),
                )
                .map_err(|e| self.err(e))?;
            out.push((s.to_string(), c.max(0) as u64));
        }
        Ok(out)
    }

    /// Checkpoints `Tˡ` of the design `hash` (replacing an earlier copy).
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn checkpoint(&self, hash: &str, c: &CheckpointRow) -> Result<(), ServiceError> {
        self.conn
            .execute(
                "INSERT OR REPLACE INTO checkpoints (hash, idx, set_rows, set_b, tilde_rows, tilde_b, seconds) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    hash,
                    c.index as i64,
                    f64_blob(c.set.rows_flat()),
                    f64_blob(c.set.b()),
                    f64_blob(c.target.rows_flat()),
                    f64_blob(c.target.b()),
                    c.seconds
                ],
            )
            .map(|_| ())
            .map_err(|e| self.err(e))
    }

    /// The checkpointed sets `T¹ … Tˡ` of `hash` in `n` states: the longest run of
    /// consecutive indices from 1 (a row that does not decode ends the run).
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn checkpoints(&self, hash: &str, n: usize) -> Result<Vec<CheckpointRow>, ServiceError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT idx, set_rows, set_b, tilde_rows, tilde_b, seconds FROM checkpoints WHERE hash = ?1 ORDER BY idx",
            )
            .map_err(|e| self.err(e))?;
        let rows = st
            .query_map(params![hash], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, Vec<u8>>(1)?,
                    r.get::<_, Vec<u8>>(2)?,
                    r.get::<_, Vec<u8>>(3)?,
                    r.get::<_, Vec<u8>>(4)?,
                    r.get::<_, f64>(5)?,
                ))
            })
            .and_then(|r| r.collect::<rusqlite::Result<Vec<_>>>())
            .map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        for (idx, sr, sb, tr, tb, seconds) in rows {
            let (Some(set), Some(target)) = (polytope(n, &sr, &sb), polytope(n, &tr, &tb)) else {
                break;
            };
            if idx != out.len() as i64 + 1 {
                break;
            }
            out.push(CheckpointRow {
                index: idx as usize,
                set,
                target,
                seconds,
            });
        }
        Ok(out)
    }

    /// Stores a finished family and marks its job done, in one transaction (the
    /// checkpoints of `hash` go in the same transaction).
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn finish(
        &mut self,
        job: &str,
        hash: &str,
        json: &[u8],
        npz: &[u8],
        sets_done: usize,
    ) -> Result<(), ServiceError> {
        let path = self.path.clone();
        let err = |source| ServiceError::Database {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(err)?;
        tx.execute(
            "INSERT OR REPLACE INTO families (hash, json, npz, created) VALUES (?1, ?2, ?3, ?4)",
            params![hash, json, npz, now()],
        )
        .map_err(err)?;
        tx.execute(
            "UPDATE jobs SET state = 'done', stage = 'done', sets_done = ?2, error = NULL, updated = ?3 WHERE id = ?1",
            params![job, sets_done as i64, now()],
        )
        .map_err(err)?;
        tx.execute("DELETE FROM checkpoints WHERE hash = ?1", params![hash])
            .map_err(err)?;
        tx.commit().map_err(err)
    }

    /// A family's JSON or `.npz` bytes.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn family(&self, hash: &str, npz: bool) -> Result<Option<Vec<u8>>, ServiceError> {
        let sql = if npz {
            "SELECT npz FROM families WHERE hash = ?1"
        } else {
            "SELECT json FROM families WHERE hash = ?1"
        };
        self.conn
            .query_row(sql, params![hash], |r| r.get(0))
            .optional()
            .map_err(|e| self.err(e))
    }

    /// Whether a family is stored.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn has_family(&self, hash: &str) -> Result<bool, ServiceError> {
        self.conn
            .query_row(
                "SELECT 1 FROM families WHERE hash = ?1",
                params![hash],
                |_| Ok(()),
            )
            .optional()
            .map(|r| r.is_some())
            .map_err(|e| self.err(e))
    }

    /// Families stored.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn family_count(&self) -> Result<u64, ServiceError> {
        self.conn
            .query_row("SELECT COUNT(*) FROM families", [], |r| r.get::<_, i64>(0))
            .map(|c| c.max(0) as u64)
            .map_err(|e| self.err(e))
    }
}
