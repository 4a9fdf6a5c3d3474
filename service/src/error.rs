//! Errors of the service: [`ServiceError`] for setup (database, address, token file) and
//! [`ApiError`] for a request, answered as JSON `{"error": {"status", "field", "message"}}`
//! with the field path of the request that was wrong (never a panic or a stack trace).

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// A setup error of the service or its client.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// The SQLite database.
    #[error("database {path}: {source}")]
    Database {
        /// The database file.
        path: String,
        /// What SQLite said.
        source: rusqlite::Error,
    },
    /// The database file is one the service cannot use.
    #[error("database {path}: {problem}")]
    DatabaseUnusable {
        /// The database file.
        path: String,
        /// What is wrong with it.
        problem: DatabaseProblem,
    },
    /// A file the service reads (the token file).
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A configuration value out of range.
    #[error("{field}: {message}")]
    Config {
        /// The option (`--workers`, `--addr`, …).
        field: &'static str,
        /// Why.
        message: String,
    },
    /// Binding or serving the address.
    #[error("serving {addr}: {source}")]
    Serve {
        /// The address.
        addr: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A request of the client failed.
    #[error("{url}: {message}")]
    Client {
        /// The request's URL.
        url: String,
        /// The server's error (its JSON `message`) or the transport error.
        message: String,
    },
    /// What the server returned is not the design that was asked for (or not a family
    /// at all): it is not written or used ([`crate::client::check_family`]).
    #[error("the server's answer is not the design asked for: {part}: {message}")]
    Untrusted {
        /// What differs: `hash`, `file`, `design_hash`, `system.U`, `x_eq`,
        /// `design_settings.family`, `controller`, ….
        part: String,
        /// How.
        message: String,
    },
    /// The client's `--timeout` passed.
    #[error("{url}: no answer within the timeout of {seconds} s (--timeout)")]
    Timeout {
        /// The request under way.
        url: String,
        /// The timeout.
        seconds: f64,
    },
}

/// Why a database file cannot serve ([`ServiceError::DatabaseUnusable`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DatabaseProblem {
    /// The path names a directory.
    #[error("a directory, not a database file")]
    Directory,
    /// The path is `:memory:` (or empty): the readers could not see the writer's data.
    #[error(
        "an in-memory database: the readers open the file on connections of their own, give a file"
    )]
    InMemory,
    /// SQLite opened the file read-only (its permissions, its file system, or a
    /// `mode=ro` URI).
    #[error("read-only: the service writes its jobs, checkpoints and families there")]
    ReadOnly,
    /// The file refused write-ahead logging (the journal mode it kept instead).
    #[error("journal mode {mode:?} instead of \"wal\": readers would wait for the writer")]
    NoWal {
        /// The journal mode SQLite answered.
        mode: String,
    },
    /// `PRAGMA user_version` names a schema this server does not read.
    #[error("schema version {found}; this server reads version {expected}")]
    SchemaVersion {
        /// The file's version.
        found: i64,
        /// [`crate::store::SCHEMA_VERSION`].
        expected: i64,
    },
    /// A table of the schema lacks columns (a database of another program).
    #[error("table {table} lacks the columns {missing:?}: not a database of this service")]
    MissingColumns {
        /// The table.
        table: &'static str,
        /// The columns it lacks.
        missing: Vec<&'static str>,
    },
}

/// An error answer to a request.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApiError {
    /// The HTTP status.
    #[serde(serialize_with = "status_code")]
    pub status: StatusCode,
    /// The field path of the request that was wrong (`settings.family.max_sets`,
    /// `hash`, `body`), or `null`.
    pub field: Option<String>,
    /// What was wrong.
    pub message: String,
}

fn status_code<S: serde::Serializer>(s: &StatusCode, ser: S) -> Result<S::Ok, S::Error> {
    ser.serialize_u16(s.as_u16())
}

/// The longest message an error answer keeps whole, in characters: a message that quotes
/// a long value of the request (serde's `invalid type: string "xxx…"` echoes all of a
/// 10⁶-character string) keeps its start and says how long it was.
pub const MAX_MESSAGE_CHARS: usize = 300;

impl ApiError {
    /// An error with a status, a field and a message (cut to [`MAX_MESSAGE_CHARS`]).
    pub fn new(status: StatusCode, field: Option<&str>, message: impl Into<String>) -> Self {
        let message = message.into();
        let total = message.chars().count();
        let message = if total <= MAX_MESSAGE_CHARS {
            message
        } else {
            let head: String = message.chars().take(MAX_MESSAGE_CHARS).collect();
            format!("{head}… (a message of {total} characters, cut)")
        };
        ApiError {
            status,
            field: field.map(str::to_string),
            message,
        }
    }
    /// 400 naming `field`.
    pub fn bad_request(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, Some(field), message)
    }
    /// 422 naming `field`: a request that parses, with a value out of range.
    pub fn unprocessable(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, Some(field), message)
    }
    /// 404 naming `field`.
    pub fn not_found(field: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, Some(field), message)
    }
    /// 500: the store failed (the message names the operation, no internals).
    pub fn internal(what: &str, e: impl std::fmt::Display) -> Self {
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            None,
            format!("{what}: {e}"),
        )
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::json!({ "error": &self });
        (self.status, axum::Json(body)).into_response()
    }
}
