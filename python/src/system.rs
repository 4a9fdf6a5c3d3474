//! `stmpc.System`: a constrained discrete-time LTI system `x⁺ = A x + B u + d`.

use crate::convert::{array1, mat, matrix, vector_of};
use crate::errors::{engine, value};
use crate::polytope::{extract, type_name, Polytope};
use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::system::LtiSystemJson;
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope};

/// A constrained LTI system `x⁺ = A x + B u + d`, `x ∈ X`, `u ∈ U`, `d ∈ D`.
///
/// `System(A, B, X, U, D, Ts=None)` takes the discrete matrices and the three sets as
/// `Polytope`s (a box `D` is recognised and kept as a box, which makes every Pontryagin
/// difference closed-form); `Ts` is the sampling time in seconds when it is known.
/// `System.from_continuous(Ac, Bc, Ts, X, U, D)` discretises `ẋ = Ac x + Bc u` with a
/// zero-order hold. `System.from_statespace(sys, X, U, D, Ts=None)` takes the `A` and
/// `B` of a python-control `StateSpace` (or any object with `A`, `B` and `dt`):
/// discrete (`dt > 0`, or `dt=True` with `Ts` optional), or continuous (`dt == 0`,
/// sampled with a zero-order hold at `Ts`).
#[pyclass(module = "stmpc._stmpc", name = "System", frozen)]
#[derive(Clone)]
pub struct System {
    /// The system.
    pub inner: LtiSystem,
}

/// `D` as the engine's disturbance: a box when its rows are the ± unit vectors of every
/// axis, the polytope otherwise.
fn disturbance(d: HPolytope) -> PyResult<Disturbance> {
    let n = d.dim();
    let (mut lo, mut hi) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
    let mut axis_rows = true;
    for (row, b) in d.halfspaces() {
        let nz: Vec<usize> = (0..n).filter(|&j| row[j] != 0.0).collect();
        match nz.as_slice() {
            [j] if row[*j] == 1.0 => hi[*j] = hi[*j].min(b),
            [j] if row[*j] == -1.0 => lo[*j] = lo[*j].max(-b),
            _ => axis_rows = false,
        }
    }
    if axis_rows && lo.iter().chain(&hi).all(|v| v.is_finite()) {
        if let Ok(b) = AxisBox::new(&lo, &hi) {
            return Ok(Disturbance::Box(b));
        }
    }
    Ok(Disturbance::Polytope(d))
}

/// A `System` argument; a python-control `StateSpace` (or another object with `A`, `B`
/// and `dt`) gets a message pointing to `System.from_statespace`, which adds the sets.
pub fn system_arg(what: &str, x: &Bound<'_, PyAny>) -> PyResult<LtiSystem> {
    if let Ok(s) = x.extract::<PyRef<'_, System>>() {
        return Ok(s.inner.clone());
    }
    let looks_like_statespace = ["A", "B", "dt"]
        .iter()
        .all(|a| x.hasattr(*a).unwrap_or(false));
    let hint = if looks_like_statespace {
        ": a state-space model has no constraint sets; give them with \
         stmpc.System.from_statespace(sys, X, U, D, Ts=None)"
    } else {
        ""
    };
    Err(value(
        what,
        format!("expected a stmpc.System, got {}{hint}", type_name(x)),
    ))
}

/// How a `StateSpace`'s `dt` (with the `Ts` argument) reads.
enum Timebase {
    /// Discrete, with the sampling time when known.
    Discrete(Option<f64>),
    /// Continuous, to be sampled at this `Ts`.
    Continuous(f64),
}

/// python-control's `dt`: `True` (discrete, unspecified), a number (0: continuous, > 0:
/// the sampling time); `None` and anything else are refused, naming `sys.dt`.
fn timebase(dt: &Bound<'_, PyAny>, ts: Option<f64>) -> PyResult<Timebase> {
    if let Some(t) = ts.filter(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(value("Ts", format!("{t}: must be finite and positive")));
    }
    if dt.is_none() {
        return Err(value(
            "sys.dt",
            "None (timebase unspecified): give a discrete system (dt > 0 or True) or a \
             continuous one (dt = 0) with Ts",
        ));
    }
    if let Ok(flag) = dt.cast::<pyo3::types::PyBool>() {
        return if flag.is_true() {
            Ok(Timebase::Discrete(ts))
        } else {
            Err(value("sys.dt", "False is not a timebase (0 is continuous)"))
        };
    }
    let number = crate::convert::real("sys.dt", dt)?;
    let numeric = number
        .cast::<numpy::PyUntypedArray>()
        .is_ok_and(|a| matches!(a.dtype().kind(), b'i' | b'u' | b'f'));
    let dt: f64 = number.extract().ok().filter(|_| numeric).ok_or_else(|| {
        value(
            "sys.dt",
            format!("expected a number, got {}", type_name(dt)),
        )
    })?;
    if dt == 0.0 {
        return ts.map(Timebase::Continuous).ok_or_else(|| {
            value(
                "Ts",
                "required for a continuous system (dt = 0): the zero-order-hold sampling time",
            )
        });
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(value(
            "sys.dt",
            format!("{dt}: must be 0, True or positive"),
        ));
    }
    match ts {
        Some(t) if t != dt => Err(value(
            "Ts",
            format!("{t} differs from the discrete system's dt = {dt}"),
        )),
        _ => Ok(Timebase::Discrete(Some(dt))),
    }
}

/// The discrete system of `A`, `B` and the sets, with its sampling time when known.
fn discrete(
    a: faer::Mat<f64>,
    b: faer::Mat<f64>,
    (x, u, d): (HPolytope, HPolytope, Disturbance),
    ts: Option<f64>,
) -> PyResult<System> {
    let sys = LtiSystem::new(a, b, x, u, d).map_err(engine)?;
    let sys = match ts {
        Some(ts) => sys.with_sampling_time(ts).map_err(engine)?,
        None => sys,
    };
    Ok(System { inner: sys })
}

fn sets(
    x: &Bound<'_, PyAny>,
    u: &Bound<'_, PyAny>,
    d: &Bound<'_, PyAny>,
) -> PyResult<(HPolytope, HPolytope, Disturbance)> {
    Ok((
        extract("X", x)?,
        extract("U", u)?,
        disturbance(extract("D", d)?)?,
    ))
}

#[pymethods]
impl System {
    /// `System(A, B, X, U, D, Ts=None)` (class docs).
    #[new]
    #[pyo3(signature = (A, B, X, U, D, Ts=None))]
    #[allow(non_snake_case)]
    fn py_new(
        A: &Bound<'_, PyAny>,
        B: &Bound<'_, PyAny>,
        X: &Bound<'_, PyAny>,
        U: &Bound<'_, PyAny>,
        D: &Bound<'_, PyAny>,
        Ts: Option<f64>,
    ) -> PyResult<Self> {
        let a = matrix("A", A, (None, None))?;
        let n = a.nrows();
        let b = matrix("B", B, (Some(n), None))?;
        let (x, u, d) = sets(X, U, D)?;
        discrete(a, b, (x, u, d), Ts)
    }

    /// `ẋ = Ac x + Bc u` sampled with a zero-order hold at `Ts` seconds.
    #[staticmethod]
    #[pyo3(signature = (Ac, Bc, Ts, X, U, D))]
    #[allow(non_snake_case)]
    fn from_continuous(
        Ac: &Bound<'_, PyAny>,
        Bc: &Bound<'_, PyAny>,
        Ts: f64,
        X: &Bound<'_, PyAny>,
        U: &Bound<'_, PyAny>,
        D: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let ac = matrix("Ac", Ac, (None, None))?;
        let n = ac.nrows();
        let bc = matrix("Bc", Bc, (Some(n), None))?;
        let (x, u, d) = sets(X, U, D)?;
        LtiSystem::from_continuous(&ac, &bc, Ts, x, u, d)
            .map(|inner| System { inner })
            .map_err(engine)
    }

    /// A python-control `StateSpace` (duck-typed: `sys.A`, `sys.B`, `sys.dt`; `C` and
    /// `D` are not used: the law is a state feedback) with the sets `X`, `U`, `D`.
    /// `dt > 0`: the discrete system, sampling time `dt` (a `Ts` given must agree);
    /// `dt is True` (discrete, timebase unspecified): the discrete system, sampling time
    /// `Ts` if given; `dt == 0` (continuous): `ẋ = A x + B u` sampled with a zero-order
    /// hold at `Ts`, which is then required. `dt=None` (timebase unspecified) is refused.
    #[staticmethod]
    #[pyo3(signature = (sys, X, U, D, Ts=None))]
    #[allow(non_snake_case)]
    fn from_statespace(
        sys: &Bound<'_, PyAny>,
        X: &Bound<'_, PyAny>,
        U: &Bound<'_, PyAny>,
        D: &Bound<'_, PyAny>,
        Ts: Option<f64>,
    ) -> PyResult<Self> {
        let attr = |name: &str| {
            sys.getattr(name).map_err(|_| {
                value(
                    "sys",
                    format!(
                        "expected a control.StateSpace (an object with A, B and dt), got {} \
                         without .{name}",
                        type_name(sys)
                    ),
                )
            })
        };
        let a = matrix("sys.A", &attr("A")?, (None, None))?;
        let n = a.nrows();
        if a.ncols() != n {
            return Err(value(
                "sys.A",
                format!("expected a square matrix, got shape ({n}, {})", a.ncols()),
            ));
        }
        let b = matrix("sys.B", &attr("B")?, (Some(n), None))?;
        let (x, u, d) = sets(X, U, D)?;
        match timebase(&attr("dt")?, Ts)? {
            Timebase::Discrete(ts) => discrete(a, b, (x, u, d), ts),
            Timebase::Continuous(ts) => LtiSystem::from_continuous(&a, &b, ts, x, u, d)
                .map(|inner| System { inner })
                .map_err(engine),
        }
    }

    /// The state dimension n.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// The input dimension m.
    #[getter]
    fn m(&self) -> usize {
        self.inner.m()
    }

    /// `A` (n × n).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat(py, self.inner.a())
    }

    /// `B` (n × m).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat(py, self.inner.b())
    }

    /// The state constraints X.
    #[getter(X)]
    fn x(&self) -> Polytope {
        Polytope::new(self.inner.x_set().clone())
    }

    /// The input constraints U.
    #[getter(U)]
    fn u(&self) -> Polytope {
        Polytope::new(self.inner.u_set().clone())
    }

    /// The disturbance set D (as a polytope, whatever its form inside).
    #[getter(D)]
    fn d(&self) -> PyResult<Polytope> {
        self.inner
            .disturbance()
            .to_hpolytope()
            .map(Polytope::new)
            .map_err(engine)
    }

    /// The sampling time in seconds, or `None`.
    #[getter(Ts)]
    fn ts(&self) -> Option<f64> {
        self.inner.sampling_time()
    }

    /// `A x + B u + d` (`d = 0` when not given).
    #[pyo3(signature = (x, u, d=None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        d: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (n, m) = (self.inner.n(), self.inner.m());
        let x = vector_of("x", x, n)?;
        let u = vector_of("u", u, m)?;
        let mut y = self.inner.step(&x, &u).map_err(engine)?;
        if let Some(d) = d {
            let d = vector_of("d", d, n)?;
            y.iter_mut().zip(&d).for_each(|(y, d)| *y += d);
        }
        Ok(array1(py, y))
    }

    /// The system as JSON (the `system` of a stored controller and of the service's
    /// designs).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.to_json()).map_err(|e| value("system", e))
    }

    /// The system from JSON (as written by `to_json`).
    #[staticmethod]
    fn from_json(s: &str) -> PyResult<Self> {
        let j: LtiSystemJson = serde_json::from_str(s).map_err(|e| value("system", e))?;
        LtiSystem::from_json(&j)
            .map(|inner| System { inner })
            .map_err(engine)
    }

    fn __repr__(&self) -> String {
        let ts = self
            .inner
            .sampling_time()
            .map_or(String::new(), |t| format!(", Ts={t}"));
        format!("System(n={}, m={}{ts})", self.inner.n(), self.inner.m())
    }

    /// Pickling, through JSON.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = slf.get_type().getattr("from_json")?;
        Ok((f, (slf.get().to_json()?,)))
    }
}
