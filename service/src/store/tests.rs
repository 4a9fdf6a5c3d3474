//! The store on real files: reads during an open write, the per-set transaction, the
//! files it refuses (each with its typed problem), a file of schema version 0 adopted,
//! and WAL recovery after a process killed in the middle of a transaction.
#![allow(clippy::unwrap_used, clippy::panic)]

use super::*;
use crate::error::DatabaseProblem;
use std::path::PathBuf;

/// A database path removed (with its WAL files) when the test ends.
struct TempDb(PathBuf);

impl TempDb {
    fn new(name: &str) -> TempDb {
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos();
        let p =
            std::env::temp_dir().join(format!("stmpc-store-{name}-{}-{t}.db", std::process::id()));
        TempDb(p)
    }
}

impl Drop for TempDb {
    fn drop(&mut self) {
        for ext in ["", "-wal", "-shm"] {
            let _ = std::fs::remove_file(format!("{}{ext}", self.0.display()));
        }
        let _ = std::fs::remove_dir(&self.0);
    }
}

fn square(r: f64) -> HPolytope {
    HPolytope::from_box(&[-r, -r], &[r, r]).unwrap()
}

fn row(index: usize) -> CheckpointRow {
    CheckpointRow {
        index,
        set: square(index as f64),
        target: square(index as f64 + 0.5),
        seconds: 0.25,
    }
}

fn problem(path: &Path) -> DatabaseProblem {
    match Store::open(path, 1) {
        Err(ServiceError::DatabaseUnusable { problem, .. }) => problem,
        Err(e) => panic!("{}: another error: {e}", path.display()),
        Ok(_) => panic!("{}: opened", path.display()),
    }
}

/// A write transaction of another connection, open and large enough to spill its pages
/// (into the WAL; a rollback journal would lock readers out): the pool still reads the
/// committed rows, and not the uncommitted ones.
#[test]
fn reads_proceed_while_a_write_transaction_is_open() {
    let db = TempDb::new("reads");
    let store = Store::open(&db.0, 2).unwrap();
    store.insert_job("j1", "h1", "{}").unwrap();
    let mut other = Connection::open(&db.0).unwrap();
    other.pragma_update(None, "cache_size", 8).unwrap();
    let tx = other
        .transaction_with_behavior(TransactionBehavior::Immediate)
        .unwrap();
    tx.execute(
        "INSERT INTO jobs (id, hash, spec, state, created, updated) VALUES ('j2', 'h2', '{}', 'queued', 0, 0)",
        [],
    )
    .unwrap();
    tx.execute(
        "INSERT INTO families (hash, json, npz, created) VALUES ('h2', ?1, x'', 0)",
        [vec![7u8; 1 << 20]],
    )
    .unwrap();
    // a reader that waited for the writer would fail with SQLITE_BUSY after BUSY_TIMEOUT
    assert_eq!(store.job("j1").unwrap().unwrap().state, "queued");
    assert_eq!(store.job("j2").unwrap(), None);
    assert!(!store.has_family("h2").unwrap());
    assert_eq!(store.family_count().unwrap(), 0);
    assert_eq!(store.job_counts().unwrap()[0], ("queued".into(), 1));
    tx.commit().unwrap();
    assert_eq!(store.job("j2").unwrap().unwrap().hash, "h2");
    assert!(store.has_family("h2").unwrap());
}

/// A set's checkpoint and its job's progress are one transaction: both or neither.
#[test]
fn a_checkpoint_writes_the_set_and_the_progress_together() {
    let db = TempDb::new("checkpoint");
    let store = Store::open(&db.0, 1).unwrap();
    store.insert_job("j1", "h1", "{}").unwrap();
    for l in 1..=3 {
        assert!(store.checkpoint_set("j1", "h1", &row(l)).unwrap());
    }
    let job = store.job("j1").unwrap().unwrap();
    assert_eq!(
        (job.state.as_str(), job.stage.as_str()),
        ("running", "family")
    );
    assert_eq!(job.sets_done, 3);
    assert_eq!(
        store.checkpoints("h1", 2).unwrap(),
        vec![row(1), row(2), row(3)]
    );
    // no job row: nothing is written
    assert!(!store.checkpoint_set("j9", "h9", &row(1)).unwrap());
    assert!(store.checkpoints("h9", 2).unwrap().is_empty());
    // the family replaces the checkpoints and marks the job done, at once
    store.finish("j1", "h1", b"{}", b"npz", 3).unwrap();
    assert!(store.checkpoints("h1", 2).unwrap().is_empty());
    assert_eq!(store.family("h1", true).unwrap().unwrap(), b"npz");
    assert_eq!(store.job("j1").unwrap().unwrap().state, "done");
    let counts = store.job_counts().unwrap();
    let names: Vec<&str> = counts.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(names, STATES);
    assert_eq!(counts[2], ("done".into(), 1));
}

#[test]
fn files_the_service_cannot_use_are_refused_with_their_problem() {
    let dir = TempDb::new("dir");
    std::fs::create_dir(&dir.0).unwrap();
    assert_eq!(problem(&dir.0), DatabaseProblem::Directory);
    assert_eq!(problem(Path::new(":memory:")), DatabaseProblem::InMemory);
    // read-only: through a URI (also for root), then through the file's permissions
    let ro = TempDb::new("readonly");
    drop(Store::open(&ro.0, 1).unwrap());
    let uri = PathBuf::from(format!("file:{}?mode=ro", ro.0.display()));
    assert_eq!(problem(&uri), DatabaseProblem::ReadOnly);
    read_only_by_permissions(&ro.0);
    // another schema version, and a version-0 file with a foreign `jobs` table
    let other = TempDb::new("version");
    Connection::open(&other.0)
        .unwrap()
        .pragma_update(None, "user_version", 7)
        .unwrap();
    assert_eq!(
        problem(&other.0),
        DatabaseProblem::SchemaVersion {
            found: 7,
            expected: SCHEMA_VERSION
        }
    );
    let foreign = TempDb::new("foreign");
    Connection::open(&foreign.0)
        .unwrap()
        .execute_batch("CREATE TABLE jobs (id TEXT PRIMARY KEY, owner TEXT)")
        .unwrap();
    let DatabaseProblem::MissingColumns { table, missing } = problem(&foreign.0) else {
        panic!("not MissingColumns");
    };
    assert_eq!(table, "jobs");
    assert!(
        missing.contains(&"spec") && !missing.contains(&"id"),
        "{missing:?}"
    );
    // SQLite's own refusals name the file
    let junk = TempDb::new("junk");
    std::fs::write(&junk.0, vec![b'x'; 4096]).unwrap();
    let e = Store::open(&junk.0, 1).err().unwrap();
    assert!(matches!(e, ServiceError::Database { .. }), "{e}");
    assert!(e.to_string().contains(&junk.0.display().to_string()), "{e}");
    assert!(Store::open(&junk.0, 0).is_err());
}

/// A file written before the schema had a version (`user_version` 0, these tables): its
/// rows are kept, and it is brought to [`SCHEMA_VERSION`].
#[test]
fn a_database_of_version_0_with_these_tables_is_adopted() {
    let db = TempDb::new("version0");
    let old = Connection::open(&db.0).unwrap();
    for (_, _, create) in schema::tables() {
        old.execute_batch(create).unwrap();
    }
    old.execute(
        "INSERT INTO jobs (id, hash, spec, state, created, updated) VALUES ('j1', 'h1', '{}', 'done', 0, 0)",
        [],
    )
    .unwrap();
    old.pragma_update(None, "user_version", 0).unwrap();
    drop(old);
    let store = Store::open(&db.0, 1).unwrap();
    assert_eq!(store.job("j1").unwrap().unwrap().state, "done");
    let version: i64 = Connection::open(&db.0)
        .unwrap()
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    assert_eq!(version, SCHEMA_VERSION);
}

/// `chmod 0444`: refused as read-only, unless this user writes it anyway (root).
#[cfg(unix)]
fn read_only_by_permissions(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o444)).unwrap();
    let writable = std::fs::OpenOptions::new().write(true).open(path).is_ok();
    if !writable {
        assert_eq!(problem(path), DatabaseProblem::ReadOnly);
    }
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o644)).unwrap();
}

#[cfg(not(unix))]
fn read_only_by_permissions(_: &Path) {}

/// The environment variable naming the database of [`crash_helper_aborts_mid_transaction`].
const CRASH_DB: &str = "STMPC_STORE_CRASH_DB";

/// Run in a child process by the test below: commits a job, then aborts the process
/// inside a transaction whose pages have spilled into the WAL.
#[test]
#[ignore = "a child process of a_process_killed_mid_transaction_leaves_the_committed_state"]
fn crash_helper_aborts_mid_transaction() {
    let Some(path) = std::env::var_os(CRASH_DB) else {
        return;
    };
    let store = Store::open(Path::new(&path), 1).unwrap();
    store.insert_job("jcommitted", "h1", "{}").unwrap();
    store
        .writer
        .lock()
        .unwrap()
        .pragma_update(None, "cache_size", 8)
        .unwrap();
    let _: Result<(), _> = store.write(|tx| {
        tx.execute(
            "INSERT INTO jobs (id, hash, spec, state, created, updated) VALUES ('jlost', 'h2', '{}', 'queued', 0, 0)",
            [],
        )?;
        tx.execute(
            "INSERT INTO families (hash, json, npz, created) VALUES ('h2', ?1, x'', 0)",
            [vec![7u8; 1 << 20]],
        )?;
        std::process::abort()
    });
}

#[test]
fn a_process_killed_mid_transaction_leaves_the_committed_state() {
    let db = TempDb::new("crash");
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "store::tests::crash_helper_aborts_mid_transaction",
            "--ignored",
            "--test-threads=1",
        ])
        .env(CRASH_DB, &db.0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(!status.success(), "the helper did not abort: {status}");
    let wal = std::fs::metadata(format!("{}-wal", db.0.display())).unwrap();
    assert!(wal.len() > 1 << 20, "the transaction did not reach the WAL");
    let store = Store::open(&db.0, 1).unwrap();
    assert_eq!(store.job("jcommitted").unwrap().unwrap().hash, "h1");
    assert_eq!(store.job("jlost").unwrap(), None);
    assert!(!store.has_family("h2").unwrap());
    store.insert_job("jafter", "h3", "{}").unwrap();
    assert_eq!(store.job_counts().unwrap()[0], ("queued".into(), 2));
}
