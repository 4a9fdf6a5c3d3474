//! Rust errors as Python exceptions, with the Rust messages (field paths included).

use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use stmpc_engine::EngineError;
use stmpc_geometry::GeometryError;
use stmpc_graph::GraphError;

pyo3::create_exception!(
    stmpc,
    StmpcError,
    PyException,
    "An error of the stmpc engine; the message is the engine's (it names the field or set)."
);
pyo3::create_exception!(
    stmpc,
    OutsideDomainError,
    StmpcError,
    "The state lies outside the family's largest set Tᴺ: no guarantee holds there."
);
pyo3::create_exception!(
    stmpc,
    Interrupted,
    PyKeyboardInterrupt,
    "Ctrl-C or the progress callback stopped a design; `.design` holds the sets computed so far."
);

/// An engine error as a Python exception.
pub fn engine(e: EngineError) -> PyErr {
    match e {
        EngineError::OutsideDomain { .. } => OutsideDomainError::new_err(e.to_string()),
        e => StmpcError::new_err(e.to_string()),
    }
}

/// A geometry error as a Python exception.
pub fn geometry(e: GeometryError) -> PyErr {
    StmpcError::new_err(e.to_string())
}

/// A traffic-manager error as a Python exception.
pub fn graph(e: GraphError) -> PyErr {
    StmpcError::new_err(e.to_string())
}

/// Bad input from Python (a shape or a value), naming the argument.
pub fn value(what: &str, msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{what}: {msg}"))
}

/// The message of a panic payload (`panic!` with a literal or a formatted message).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("(no message)")
}

/// A panic as `stmpc.StmpcError` (an `Exception`), not `pyo3_runtime.PanicException` (a
/// `BaseException` that `except Exception` misses).
fn panicked(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    StmpcError::new_err(format!(
        "internal error (a bug in stmpc; please report it with the call that raised it): {}",
        panic_message(payload.as_ref())
    ))
}

/// Runs `f` and turns a panic in it into `stmpc.StmpcError`: defence in depth around the
/// engine calls, whose arguments are checked before (a panic is a bug, not bad input).
pub fn guarded<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(panicked)
}

/// [`guarded`] without the GIL (`py.detach`): the engine's long computations.
pub fn detach<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(panicked)
}
