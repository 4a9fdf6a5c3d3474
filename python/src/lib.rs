//! # stmpc-python
//!
//! The extension module `stmpc._stmpc` of the Python package `stmpc` (built by maturin;
//! the pure-Python part, with the plotting helpers, the traffic-manager front and the
//! Dask precomputation, is in `python/stmpc/`). It wraps the engine and does not
//! re-implement it: every class holds the Rust value and every method calls the Rust
//! one, with NumPy `float64` arrays in and out, the GIL released around computations,
//! and Rust errors raised as `stmpc.StmpcError` with the same messages.

mod controller;
mod convert;
mod design;
mod errors;
mod polytope;
mod sets;
mod system;
mod tm;

use pyo3::prelude::*;

/// The Rust half of the `stmpc` package.
#[pymodule]
fn _stmpc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<polytope::Polytope>()?;
    m.add_class::<system::System>()?;
    m.add_class::<design::DesignSpec>()?;
    m.add_class::<design::Design>()?;
    m.add_class::<design::Certificate>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(design::design, m)?)?;
    m.add_function(wrap_pyfunction!(design::certify, m)?)?;
    m.add_function(wrap_pyfunction!(design::load, m)?)?;
    m.add_function(wrap_pyfunction!(tm::tm_decide, m)?)?;
    m.add_function(wrap_pyfunction!(sets::pre, m)?)?;
    m.add_function(wrap_pyfunction!(sets::robust_pre, m)?)?;
    m.add_function(wrap_pyfunction!(sets::reach, m)?)?;
    m.add_function(wrap_pyfunction!(sets::mrpi, m)?)?;
    m.add_function(wrap_pyfunction!(sets::max_rpi, m)?)?;
    m.add_function(wrap_pyfunction!(sets::controllable_family, m)?)?;
    m.add_class::<sets::Family>()?;
    m.add("StmpcError", py.get_type::<errors::StmpcError>())?;
    m.add(
        "OutsideDomainError",
        py.get_type::<errors::OutsideDomainError>(),
    )?;
    m.add("Interrupted", py.get_type::<errors::Interrupted>())?;
    m.add("MODES", controller::MODES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
