//! The read-only connections of a [`super::Store`]: a fixed number opened at start, held
//! in a mutex-protected `Vec`; a reader takes one, reads, and puts it back (a caller
//! waits while all are in use). In WAL mode a read-only connection reads the last
//! committed state without waiting for the writer.

use rusqlite::{Connection, OpenFlags};
use std::path::Path;
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

/// The pool.
pub(super) struct Readers {
    idle: Mutex<Vec<Connection>>,
    returned: Condvar,
}

/// A connection taken from the pool; dropping it puts it back (also when the read
/// panicked, so the pool never shrinks).
struct Taken<'a> {
    conn: Option<Connection>,
    pool: &'a Readers,
}

impl Drop for Taken<'_> {
    fn drop(&mut self) {
        if let Some(c) = self.conn.take() {
            self.pool.idle().push(c);
            self.pool.returned.notify_one();
        }
    }
}

impl Readers {
    /// `n` read-only connections to the database file at `path` (which must exist, in
    /// WAL mode).
    pub(super) fn open(path: &Path, n: usize) -> rusqlite::Result<Readers> {
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY
            | OpenFlags::SQLITE_OPEN_URI
            | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conns = (0..n)
            .map(|_| {
                let c = Connection::open_with_flags(path, flags)?;
                c.busy_timeout(super::BUSY_TIMEOUT)?;
                Ok(c)
            })
            .collect::<rusqlite::Result<Vec<_>>>()?;
        Ok(Readers {
            idle: Mutex::new(conns),
            returned: Condvar::new(),
        })
    }

    fn idle(&self) -> MutexGuard<'_, Vec<Connection>> {
        self.idle.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Runs `f` on an idle connection, waiting for one if all are in use.
    pub(super) fn with<T>(
        &self,
        f: impl FnOnce(&Connection) -> rusqlite::Result<T>,
    ) -> rusqlite::Result<T> {
        let mut idle = self.idle();
        let conn = loop {
            if let Some(c) = idle.pop() {
                break c;
            }
            idle = self
                .returned
                .wait(idle)
                .unwrap_or_else(PoisonError::into_inner);
        };
        drop(idle);
        let taken = Taken {
            conn: Some(conn),
            pool: self,
        };
        // `conn` is `Some` until the drop
        taken
            .conn
            .as_ref()
            .map_or(Err(rusqlite::Error::InvalidQuery), f)
    }
}
