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
