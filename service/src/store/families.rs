//! The sets of running jobs (`checkpoints`, one transaction per set with the job's
//! progress) and the finished families (`families`).

use super::{job_rows, now, CheckpointRow, Store};
use crate::error::ServiceError;
use rusqlite::{params, OptionalExtension};
use stmpc_geometry::HPolytope;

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

/// A checkpoint row as read: index, the four blobs, seconds.
type RawCheckpoint = (i64, Vec<u8>, Vec<u8>, Vec<u8>, Vec<u8>, f64);

impl Store {
    /// Checkpoints `Tˡ` of the design `hash` (replacing an earlier copy) and records
    /// `l` as the progress of the running job `job`, in one transaction. `false` (and
    /// nothing written) if there is no job `job`.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn checkpoint_set(
        &self,
        job: &str,
        hash: &str,
        c: &CheckpointRow,
    ) -> Result<bool, ServiceError> {
        self.write(|tx| {
            if job_rows::update(tx, job, "running", "family", c.index, None)? == 0 {
                return Ok(false);
            }
            tx.prepare_cached(
                "INSERT OR REPLACE INTO checkpoints (hash, idx, set_rows, set_b, tilde_rows, tilde_b, seconds) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            )?
            .execute(params![
                hash,
                c.index as i64,
                f64_blob(c.set.rows_flat()),
                f64_blob(c.set.b()),
                f64_blob(c.target.rows_flat()),
                f64_blob(c.target.b()),
                c.seconds
            ])?;
            Ok(true)
        })
    }

    /// The checkpointed sets `T¹ … Tˡ` of `hash` in `n` states: the longest run of
    /// consecutive indices from 1 (a row that does not decode ends the run).
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn checkpoints(&self, hash: &str, n: usize) -> Result<Vec<CheckpointRow>, ServiceError> {
        let rows: Vec<RawCheckpoint> = self.read(|c| {
            c.prepare_cached(
                "SELECT idx, set_rows, set_b, tilde_rows, tilde_b, seconds FROM checkpoints WHERE hash = ?1 ORDER BY idx",
            )?
            .query_map(params![hash], |r| {
                Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?, r.get(5)?))
            })?
            .collect()
        })?;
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

    /// Stores a finished family, marks its job done and drops the checkpoints of
    /// `hash`, in one transaction.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn finish(
        &self,
        job: &str,
        hash: &str,
        json: &[u8],
        npz: &[u8],
        sets_done: usize,
    ) -> Result<(), ServiceError> {
        self.write(|tx| {
            tx.prepare_cached(
                "INSERT OR REPLACE INTO families (hash, json, npz, created) VALUES (?1, ?2, ?3, ?4)",
            )?
            .execute(params![hash, json, npz, now()])?;
            job_rows::update(tx, job, "done", "done", sets_done, None)?;
            tx.prepare_cached("DELETE FROM checkpoints WHERE hash = ?1")?
                .execute(params![hash])?;
            Ok(())
        })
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
        self.read(|c| {
            c.prepare_cached(sql)?
                .query_row(params![hash], |r| r.get(0))
                .optional()
        })
    }

    /// Whether a family is stored.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn has_family(&self, hash: &str) -> Result<bool, ServiceError> {
        self.read(|c| {
            c.prepare_cached("SELECT 1 FROM families WHERE hash = ?1")?
                .query_row(params![hash], |_| Ok(()))
                .optional()
                .map(|r| r.is_some())
        })
    }

    /// Families stored.
    ///
    /// # Errors
    /// [`ServiceError::Database`].
    pub fn family_count(&self) -> Result<u64, ServiceError> {
        self.read(|c| {
            c.prepare_cached("SELECT COUNT(*) FROM families")?
                .query_row([], |r| r.get::<_, i64>(0))
                .map(|n| n.max(0) as u64)
        })
    }
}
