//! `stmpc.Controller`: the on-line ST-MPC step.

use crate::convert::{array2, vector, vector_of};
use crate::errors::{engine, value};
use crate::polytope::{wrap_all, Polytope};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike2};
use pyo3::prelude::*;
use pyo3::types::PyString;
use rayon::prelude::*;
use std::sync::Arc;
use stmpc_engine::controller::{Controller as RustController, Decision, Mode, OutsidePolicy};
use stmpc_engine::stored::StoredController;
use stmpc_engine::terminal::TerminalMethod;

/// The on-line ST-MPC law of a design: the smallest `l` with `x ∈ Tˡ`, then the
/// terminal law at `l = 0`, else a tiny QP steering `A x + B u` into `Tˡ⁻¹ ⊖ D`.
///
/// `step(x)` returns `(index, u, mode)`; `step_many(X)` does a batch `(k, n)` in
/// parallel without the GIL and returns `(index, U, mode_code)` arrays, with
/// `stmpc.MODES[code]` the mode's name. A state outside `Tᴺ` raises
/// `stmpc.OutsideDomainError` unless the controller was made with
/// `with_outside("saturate")`.
#[pyclass(module = "stmpc._stmpc", name = "Controller", frozen)]
pub struct Controller {
    inner: Arc<RustController>,
}

/// `step_many`'s result: indices, inputs, mode codes.
type Batch<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<u8>>,
);

/// One decision of a batch: index, mode code, input.
type Step = (i64, u8, Vec<f64>);

/// The names of the modes, by code.
pub const MODES: [&str; 4] = ["terminal", "qp", "fallback", "outside"];

fn code(m: &Mode) -> u8 {
    match m {
        Mode::Terminal => 0,
        Mode::Qp => 1,
        Mode::Fallback { .. } => 2,
        Mode::OutsideGuarantee => 3,
    }
}

/// The mode's name as an interned Python string.
fn mode_name<'py>(py: Python<'py>, c: u8) -> Bound<'py, PyString> {
    match c {
        0 => pyo3::intern!(py, "terminal"),
        1 => pyo3::intern!(py, "qp"),
        2 => pyo3::intern!(py, "fallback"),
        _ => pyo3::intern!(py, "outside"),
    }
    .clone()
}

impl Controller {
    /// Wraps a controller.
    pub fn new(c: RustController) -> Self {
        Controller { inner: Arc::new(c) }
    }

    /// Wraps a shared controller.
    pub fn from_arc(inner: Arc<RustController>) -> Self {
        Controller { inner }
    }

    fn decide(&self, x: &[f64]) -> PyResult<Decision> {
        crate::errors::guarded(|| self.inner.step(x))?.map_err(engine)
    }
}

#[pymethods]
impl Controller {
    /// One step: `(index, u, mode)` with `index` the smallest `l` with `x ∈ Tˡ`, `u` the
    /// input (a float64 array of length m) and `mode` one of `stmpc.MODES`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<(usize, Bound<'py, PyArray1<f64>>, Bound<'py, PyString>)> {
        // the length is the engine's check (`stmpc.StmpcError` naming the state)
        let x = vector("x", x)?;
        let d = self.decide(&x)?;
        let mode = mode_name(py, code(&d.mode));
        Ok((d.index, PyArray1::from_vec(py, d.u), mode))
    }

    /// A batch: `X` of shape `(k, n)` → `(index, U, mode_code)`: an int64 array of
    /// length k, a float64 array `(k, m)` and a uint8 array of mode codes
    /// (`stmpc.MODES`). Runs in parallel without the GIL; an error names the row.
    #[allow(non_snake_case)]
    fn step_many<'py>(&self, py: Python<'py>, X: &Bound<'py, PyAny>) -> PyResult<Batch<'py>> {
        let (n, m) = (self.inner.system().n(), self.inner.system().m());
        let X = crate::convert::real("X", X)?
            .extract::<PyArrayLike2<'py, f64, AllowTypeChange>>()
            .map_err(|_| value("X", "expected a 2-D array of numbers"))?;
        let view = X.as_array();
        if view.ncols() != n {
            return Err(value(
                "X",
                format!(
                    "expected shape (k, {n}), got ({}, {})",
                    view.nrows(),
                    view.ncols()
                ),
            ));
        }
        let k = view.nrows();
        let flat: Vec<f64> = view.iter().copied().collect();
        let inner = self.inner.clone();
        let out: Result<Vec<Step>, (usize, String)> = crate::errors::detach(py, || {
            flat.par_chunks(n)
                .enumerate()
                .map(|(i, x)| {
                    inner
                        .step(x)
                        .map(|d| (d.index as i64, code(&d.mode), d.u))
                        .map_err(|e| (i, e.to_string()))
                })
                .collect()
        })?;
        let out = out.map_err(|(i, e)| value(&format!("X[{i}]"), e))?;
        let idx: Vec<i64> = out.iter().map(|o| o.0).collect();
        let modes: Vec<u8> = out.iter().map(|o| o.1).collect();
        let u: Vec<f64> = out.into_iter().flat_map(|o| o.2).collect();
        Ok((
            PyArray1::from_vec(py, idx),
            array2(py, k, m, u)?,
            PyArray1::from_vec(py, modes),
        ))
    }

    /// The smallest `l` with `x ∈ Tˡ`, or `None` outside `Tᴺ`.
    fn index(&self, x: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
        let x = vector_of("x", x, self.inner.system().n())?;
        crate::errors::guarded(|| self.inner.membership_index(&x))
    }

    /// The same controller with another policy outside `Tᴺ`: `"error"` (raise
    /// `OutsideDomainError`, the default) or `"saturate"` (the terminal law clipped to
    /// U's box, mode `"outside"`, no guarantee).
    fn with_outside(&self, policy: &str) -> PyResult<Self> {
        let p = match policy {
            "error" => OutsidePolicy::Error,
            "saturate" => OutsidePolicy::SaturatedTerminal,
            other => {
                return Err(value(
                    "policy",
                    format!("unknown policy {other:?} (expected \"error\" or \"saturate\")"),
                ))
            }
        };
        Ok(Controller::new(
            (*self.inner).clone().with_outside_policy(p),
        ))
    }

    /// The family `T⁰, …, Tᴺ`.
    #[getter]
    fn family(&self) -> Vec<Polytope> {
        wrap_all(&self.inner.family().sets)
    }

    /// The terminal gain `K` in stmpc's sign, `u = K (x − x_eq) + u_eq` in `T⁰`.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::convert::mat(py, self.inner.gain())
    }

    /// `−K`, the gain in the sign of python-control's `dlqr` (`u = −K_lqr x`).
    #[getter(K_lqr)]
    fn k_lqr<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::convert::mat(py, &(-self.inner.gain()))
    }

    /// `N`.
    #[getter(N)]
    fn n_sets(&self) -> usize {
        self.inner.family().last_index()
    }

    /// The outside-domain policy: `"error"` or `"saturate"`.
    #[getter]
    fn outside(&self) -> &'static str {
        match self.inner.outside_policy() {
            OutsidePolicy::Error => "error",
            OutsidePolicy::SaturatedTerminal => "saturate",
        }
    }

    /// The controller from its pickled state: stored-controller JSON and the outside
    /// policy (`__reduce__`).
    #[staticmethod]
    fn _from_state(s: &str, outside: &str) -> PyResult<Self> {
        let stored = StoredController::from_json_str(s).map_err(engine)?;
        let c = crate::errors::guarded(|| stored.to_controller_with(&stored.family.numerics.tol))?
            .map_err(engine)?;
        Controller::new(c).with_outside(outside)
    }

    /// Pickling: the law as stored-controller JSON (system, gain, equilibrium, family,
    /// cost, tolerance) and the outside policy.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, &'static str))> {
        let me = slf.get();
        let c = &me.inner;
        let stored = StoredController::from_controller(c, TerminalMethod::Given, c.cost());
        let json = stored.to_json_string().map_err(engine)?;
        let f = slf.get_type().getattr("_from_state")?;
        Ok((f, (json, me.outside())))
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(n={}, m={}, N={})",
            self.inner.system().n(),
            self.inner.system().m(),
            self.inner.family().last_index()
        )
    }
}
