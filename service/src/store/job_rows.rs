//! The rows of `jobs`: insert, update, read by id, the unfinished ones, counts by state.

use super::{now, JobRow, Store};
use crate::error::ServiceError;
use rusqlite::{params, OptionalExtension};

/// The states of a job.
pub const STATES: [&str; 5] = ["queued", "running", "done", "failed", "cancelled"];

/// The columns [`job_of`] reads.
const JOB_COLUMNS: &str = "id, hash, state, sets_done, stage, error, \
    CAST(json_extract(spec, '$.settings.family.max_sets') AS INTEGER)";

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

impl Store {
    /// Inserts a queued job.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn insert_job(&self, id: &str, hash: &str, spec: &str) -> Result<(), ServiceError> {
        self.write(|tx| {
            tx.prepare_cached(
                "INSERT INTO jobs (id, hash, spec, state, created, updated) VALUES (?1, ?2, ?3, 'queued', ?4, ?4)",
            )?
            .execute(params![id, hash, spec, now()])
            .map(|_| ())
        })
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
        self.write(|tx| update(tx, id, state, stage, sets_done, error).map(|_| ()))
    }

    /// A job by id.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn job(&self, id: &str) -> Result<Option<JobRow>, ServiceError> {
        self.read(|c| {
            c.prepare_cached(&format!("SELECT {JOB_COLUMNS} FROM jobs WHERE id = ?1"))?
                .query_row(params![id], job_of)
                .optional()
        })
    }

    /// The spec (JSON) of a job.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn job_spec(&self, id: &str) -> Result<Option<String>, ServiceError> {
        self.read(|c| {
            c.prepare_cached("SELECT spec FROM jobs WHERE id = ?1")?
                .query_row(params![id], |r| r.get(0))
                .optional()
        })
    }

    /// The jobs in `queued` or `running` state (to resume after a restart), oldest
    /// first.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn unfinished_jobs(&self) -> Result<Vec<JobRow>, ServiceError> {
        self.read(|c| {
            c.prepare(&format!(
                "SELECT {JOB_COLUMNS} FROM jobs WHERE state IN ('queued', 'running') ORDER BY created, id"
            ))?
            .query_map([], job_of)?
            .collect()
        })
    }

    /// Jobs by state, in the order of [`STATES`] (0 for a state no job is in).
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn job_counts(&self) -> Result<Vec<(String, u64)>, ServiceError> {
        let counted: Vec<(String, i64)> = self.read(|c| {
            c.prepare_cached("SELECT state, COUNT(*) FROM jobs GROUP BY state")?
                .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?
                .collect()
        })?;
        Ok(STATES
            .iter()
            .map(|s| {
                let n = counted.iter().find(|(k, _)| k == s).map_or(0, |(_, n)| *n);
                (s.to_string(), n.max(0) as u64)
            })
            .collect())
    }
}

/// `UPDATE jobs …` in the transaction `tx`: the rows changed (0 for an unknown id).
pub(super) fn update(
    tx: &rusqlite::Transaction<'_>,
    id: &str,
    state: &str,
    stage: &str,
    sets_done: usize,
    error: Option<&str>,
) -> rusqlite::Result<usize> {
    tx.prepare_cached(
        "UPDATE jobs SET state = ?2, stage = ?3, sets_done = ?4, error = ?5, updated = ?6 WHERE id = ?1",
    )?
    .execute(params![id, state, stage, sets_done as i64, error, now()])
}
