//! The schema and what a database file must be for the service to use it: a file (not a
//! directory, not `:memory:`), writable, in WAL mode, of [`SCHEMA_VERSION`] (kept in
//! `PRAGMA user_version`; a file of version 0 with this service's tables, or none, is
//! brought to it).

use crate::error::DatabaseProblem;
use rusqlite::{Connection, TransactionBehavior, MAIN_DB};
use std::path::Path;

/// The schema version this server reads and writes (`PRAGMA user_version`).
pub const SCHEMA_VERSION: i64 = 1;

/// The tables: name, columns, definition.
const TABLES: [(&str, &[&str], &str); 3] = [
    (
        "jobs",
        &[
            "id",
            "hash",
            "spec",
            "state",
            "sets_done",
            "stage",
            "error",
            "created",
            "updated",
        ],
        "CREATE TABLE IF NOT EXISTS jobs (
            id TEXT PRIMARY KEY, hash TEXT NOT NULL, spec TEXT NOT NULL,
            state TEXT NOT NULL, sets_done INTEGER NOT NULL DEFAULT 0,
            stage TEXT NOT NULL DEFAULT 'queued', error TEXT,
            created REAL NOT NULL, updated REAL NOT NULL);
         CREATE INDEX IF NOT EXISTS jobs_hash ON jobs(hash);
         CREATE INDEX IF NOT EXISTS jobs_state ON jobs(state);",
    ),
    (
        "checkpoints",
        &[
            "hash",
            "idx",
            "set_rows",
            "set_b",
            "tilde_rows",
            "tilde_b",
            "seconds",
        ],
        "CREATE TABLE IF NOT EXISTS checkpoints (
            hash TEXT NOT NULL, idx INTEGER NOT NULL,
            set_rows BLOB NOT NULL, set_b BLOB NOT NULL,
            tilde_rows BLOB NOT NULL, tilde_b BLOB NOT NULL, seconds REAL NOT NULL,
            PRIMARY KEY (hash, idx));",
    ),
    (
        "families",
        &["hash", "json", "npz", "created"],
        "CREATE TABLE IF NOT EXISTS families (
            hash TEXT PRIMARY KEY, json BLOB NOT NULL, npz BLOB NOT NULL,
            created REAL NOT NULL);",
    ),
];

/// The tables (for tests that build older files).
#[cfg(test)]
pub(super) fn tables() -> &'static [(&'static str, &'static [&'static str], &'static str)] {
    &TABLES
}

/// What the path itself says: a directory, or an in-memory database.
pub(super) fn check_path(path: &Path) -> Result<(), DatabaseProblem> {
    let s = path.to_string_lossy();
    if s.is_empty() || s == ":memory:" || (s.starts_with("file:") && s.contains("mode=memory")) {
        return Err(DatabaseProblem::InMemory);
    }
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(DatabaseProblem::Directory);
    }
    Ok(())
}

/// Readies the write connection: the busy timeout, the checks of [`DatabaseProblem`]
/// (before anything is written to the file), WAL mode, then the tables and the version
/// in one transaction.
pub(super) fn init(conn: &mut Connection) -> rusqlite::Result<Result<(), DatabaseProblem>> {
    conn.busy_timeout(super::BUSY_TIMEOUT)?;
    if conn.is_readonly(MAIN_DB)? {
        return Ok(Err(DatabaseProblem::ReadOnly));
    }
    let version: i64 = conn.query_row("PRAGMA user_version", [], |r| r.get(0))?;
    if version != 0 && version != SCHEMA_VERSION {
        return Ok(Err(DatabaseProblem::SchemaVersion {
            found: version,
            expected: SCHEMA_VERSION,
        }));
    }
    for (table, columns, _) in TABLES {
        let missing = missing_columns(conn, table, columns)?;
        // version 0: a table not there yet is created below
        if !missing.is_empty() && (version == SCHEMA_VERSION || missing.len() < columns.len()) {
            return Ok(Err(DatabaseProblem::MissingColumns { table, missing }));
        }
    }
    let mode: String = conn.query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))?;
    if !mode.eq_ignore_ascii_case("wal") {
        return Ok(Err(DatabaseProblem::NoWal { mode }));
    }
    conn.execute_batch("PRAGMA synchronous=NORMAL")?;
    let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
    for (_, _, create) in TABLES {
        tx.execute_batch(create)?;
    }
    tx.pragma_update(None, "user_version", SCHEMA_VERSION)?;
    tx.commit()?;
    Ok(Ok(()))
}

/// The `columns` that `table` lacks (all of them when there is no such table).
fn missing_columns(
    conn: &Connection,
    table: &str,
    columns: &[&'static str],
) -> rusqlite::Result<Vec<&'static str>> {
    let mut st = conn.prepare("SELECT name FROM pragma_table_info(?1)")?;
    let have = st
        .query_map([table], |r| r.get::<_, String>(0))?
        .collect::<rusqlite::Result<Vec<_>>>()?;
    Ok(columns
        .iter()
        .filter(|c| !have.iter().any(|h| h == *c))
        .copied()
        .collect())
}
