//! The set computations of a design as functions: `stmpc.pre`, `stmpc.robust_pre`,
//! `stmpc.reach`, `stmpc.mrpi`, `stmpc.max_rpi`, `stmpc.controllable_family` (the
//! engine's, with the design's settings types: the `Pre` path of
//! `DesignSpec(method=…)`, the mRPI settings of `terminal="mrpi"`, the iteration cap of
//! `terminal="max_rpi"`, the family settings of `DesignSpec`), and `stmpc.Family`.

use crate::convert::matrix;
use crate::design::polytope_of;
use crate::errors::{detach, engine, value};
use crate::polytope::Polytope;
use crate::system::system_arg;
use pyo3::prelude::*;
use serde::Deserialize;
use stmpc_engine::family::PreMethod;
use stmpc_engine::terminal::MrpiSettings;
use stmpc_geometry::{Deadline, Tolerance};

/// `Pre(S) ∩ X = {x ∈ X : ∃u ∈ U, A x + B u ∈ S}` (exact, by the lifted projection; no
/// disturbance). Releases the GIL.
#[pyfunction]
#[pyo3(signature = (S, system))]
#[allow(non_snake_case)]
pub fn pre(py: Python<'_>, S: &Bound<'_, PyAny>, system: &Bound<'_, PyAny>) -> PyResult<Polytope> {
    let sys = system_arg("system", system)?;
    let s = polytope_of("S", S, sys.n())?;
    detach(py, || {
        stmpc_engine::family::pre_lifted(&sys, &s, &Tolerance::DEFAULT)
    })?
    .map(Polytope::new)
    .map_err(engine)
}

/// The robust one-step controllable set of `S`, `{x ∈ X : ∃u ∈ U, A x + B u ⊕ D ⊆ S}
/// = Pre(S ⊖ D) ∩ X`: one step of the family's recursion, with the `Pre` path `method`
/// of `DesignSpec` (`"auto"`, `"planar"`, `"lifted"`, `"minkowski"`). An empty `S ⊖ D`
/// is a `StmpcError`. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (S, system, method="auto"))]
#[allow(non_snake_case)]
pub fn robust_pre(
    py: Python<'_>,
    S: &Bound<'_, PyAny>,
    system: &Bound<'_, PyAny>,
    method: &str,
) -> PyResult<Polytope> {
    let sys = system_arg("system", system)?;
    let s = polytope_of("S", S, sys.n())?;
    let method = PreMethod::deserialize(serde_json::json!(method))
        .map_err(|e| value("method", format!("unknown Pre path {method:?}: {e}")))?;
    detach(py, || {
        stmpc_engine::family::one_step(&sys, &s, method, &Tolerance::DEFAULT)
    })?
    .map(|(_, pre)| Polytope::new(pre))
    .map_err(engine)
}

/// The one-step reach set `A S ⊕ B U ⊕ D` (exact: the hull of the vertex sums, flat
/// when they do not span ℝⁿ; at most 10⁶ sums). Releases the GIL.
#[pyfunction]
#[pyo3(signature = (S, system))]
#[allow(non_snake_case)]
pub fn reach(
    py: Python<'_>,
    S: &Bound<'_, PyAny>,
    system: &Bound<'_, PyAny>,
) -> PyResult<Polytope> {
    let sys = system_arg("system", system)?;
    let s = polytope_of("S", S, sys.n())?;
    detach(py, || {
        stmpc_engine::reach::reach(&sys, &s, &Tolerance::DEFAULT)
    })?
    .map(Polytope::new)
    .map_err(engine)
}

/// `A + B K` for a gain in stmpc's sign (`u = K x`).
#[allow(non_snake_case)]
fn closed_loop(sys: &stmpc_engine::LtiSystem, K: &Bound<'_, PyAny>) -> PyResult<faer::Mat<f64>> {
    let k = matrix("K", K, (Some(sys.m()), Some(sys.n())))?;
    let bk = sys.b() * &k;
    Ok(sys.a() + &bk)
}

/// The outer approximation of the minimal robust positively invariant set of `x⁺ =
/// (A + B K) x + d`, `d ∈ D` (Raković et al.; `terminal="mrpi"` of a design), with the
/// design's mRPI settings: stop at the first `s` with `α(s) ≤ alpha_target`, or, when
/// `epsilon` is given, with the outer approximation within `epsilon` of the mRPI set;
/// at most `s_max` terms. `K` is in stmpc's sign (`u = K x`; `-d.K_lqr` for a
/// python-control gain). Releases the GIL.
#[pyfunction]
#[pyo3(signature = (system, K, alpha_target=0.1, epsilon=None, s_max=200))]
#[allow(non_snake_case)]
pub fn mrpi(
    py: Python<'_>,
    system: &Bound<'_, PyAny>,
    K: &Bound<'_, PyAny>,
    alpha_target: f64,
    epsilon: Option<f64>,
    s_max: usize,
) -> PyResult<Polytope> {
    let sys = system_arg("system", system)?;
    let ak = closed_loop(&sys, K)?;
    let settings = MrpiSettings {
        alpha_target,
        epsilon,
        s_max,
    };
    settings.validate().map_err(engine)?;
    let d = sys.disturbance().clone();
    detach(py, || {
        stmpc_engine::terminal::mrpi_outer(&ak, &d, &settings, &Deadline::NONE)
    })?
    .map(|t| Polytope::new(t.set))
    .map_err(engine)
}

/// The maximal robust positively invariant set of `x⁺ = (A + B K) x + d` inside
/// `region ∩ {x : K x ∈ U}` (`region` defaults to `X`; `terminal="max_rpi"` of a
/// design), by at most `max_iter` iterations to finite determination. No invariant set
/// is a `StmpcError`. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (system, K, region=None, max_iter=200))]
#[allow(non_snake_case)]
pub fn max_rpi(
    py: Python<'_>,
    system: &Bound<'_, PyAny>,
    K: &Bound<'_, PyAny>,
    region: Option<&Bound<'_, PyAny>>,
    max_iter: usize,
) -> PyResult<Polytope> {
    let sys = system_arg("system", system)?;
    let ak = closed_loop(&sys, K)?;
    let k = matrix("K", K, (Some(sys.m()), Some(sys.n())))?;
    let region = match region {
        Some(r) => polytope_of("region", r, sys.n())?,
        None => sys.x_set().clone(),
    };
    if max_iter == 0 {
        return Err(value("max_iter", "must be at least 1"));
    }
    let d = sys.disturbance().clone();
    let u = sys.u_set().clone();
    detach(py, || {
        stmpc_engine::terminal::max_rpi(
            &ak,
            &k,
            &u,
            &region,
            &d,
            max_iter,
            &Tolerance::DEFAULT,
            &Deadline::NONE,
        )
    })?
    .map(|t| Polytope::new(t.set))
    .map_err(engine)
}

/// A family `T⁰ ⊆ T¹ ⊆ … ⊆ Tᴺ` of robust one-step controllable sets, from
/// `stmpc.controllable_family`: `.sets`, `.targets` (`T̃ˡ = Tˡ ⊖ D`), `.N`, `.status`,
/// `.status_detail`, `.nested`, `.method`, `.seconds`; it pickles (as JSON).
#[pyclass(module = "stmpc._stmpc", name = "Family", frozen)]
pub struct Family {
    inner: stmpc_engine::family::Family,
}

#[pymethods]
impl Family {
    /// `T⁰, …, Tᴺ`.
    #[getter]
    fn sets(&self) -> Vec<Polytope> {
        crate::polytope::wrap_all(&self.inner.sets)
    }

    /// `T̃⁰, …, T̃ᴺ⁻¹` (`T̃ˡ = Tˡ ⊖ D`).
    #[getter]
    fn targets(&self) -> Vec<Polytope> {
        crate::polytope::wrap_all(&self.inner.targets)
    }

    /// `N`, the index of the last set.
    #[getter(N)]
    fn n(&self) -> usize {
        self.inner.last_index()
    }

    /// Why the recursion stopped (`"converged"`, `"reached_n"`, `"budget"`, …).
    #[getter]
    fn status(&self) -> PyResult<String> {
        let v = serde_json::to_value(&self.inner.status).map_err(|e| value("status", e))?;
        Ok(v["status"].as_str().unwrap_or("unknown").to_string())
    }

    /// The status with its details, as a dict.
    #[getter]
    fn status_detail(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let s = serde_json::to_string(&self.inner.status).map_err(|e| value("status", e))?;
        Ok(py.import("json")?.call_method1("loads", (s,))?.unbind())
    }

    /// Whether `Tˡ⁻¹ ⊆ Tˡ` for every `l`.
    #[getter]
    fn nested(&self) -> bool {
        self.inner.nested
    }

    /// The `Pre` path used.
    #[getter]
    fn method(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.inner.method).map_err(|e| value("method", e))?;
        Ok(v.as_str().unwrap_or("unknown").to_string())
    }

    /// Seconds spent on each set.
    #[getter]
    fn seconds(&self) -> Vec<f64> {
        self.inner.seconds.clone()
    }

    /// The family as JSON (the `family` of a stored controller).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner).map_err(|e| value("family", e))
    }

    /// A family from `to_json()`'s JSON.
    #[staticmethod]
    fn from_json(s: &str) -> PyResult<Self> {
        serde_json::from_str(s)
            .map(|inner| Family { inner })
            .map_err(|e| value("family", e))
    }

    fn __repr__(&self) -> String {
        format!(
            "Family(n={}, N={}, status={:?})",
            self.inner.sets.first().map_or(0, |s| s.dim()),
            self.inner.last_index(),
            self.status().unwrap_or_default()
        )
    }

    /// Pickling, through `to_json()`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = slf.get_type().getattr("from_json")?;
        Ok((f, (slf.get().to_json()?,)))
    }
}

/// The family of robust one-step controllable sets from `T0`, `Tˡ = Pre(Tˡ⁻¹ ⊖ D) ∩ X`,
/// as `stmpc.design` computes it (without the gain, the terminal set and the
/// controller), with the family keywords of `DesignSpec` and their checks (`N` or
/// `max_sets`, `contains`, `facet_cap`, `method`, `threads`, `facet_budget`, `inner`,
/// `vertex_budget`, `disturbance_margin`, and `**family` for the other keys of the
/// scenario's `[family]` table; `disturbance_margin` δ computes the sets against `D`
/// grown by δ, as the design does). `progress(index, facets, seconds)` is called after
/// every set (`False` stops it, status `"interrupted"`); `time_budget_s` bounds the wall
/// time (status `"budget"`). Releases the GIL.
#[pyfunction]
#[pyo3(signature = (system, T0, *, progress=None, time_budget_s=None, N=None, max_sets=None,
    contains=None, facet_cap=None, method=None, threads=None, facet_budget=None, inner=None,
    vertex_budget=None, disturbance_margin=None, **family))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn controllable_family(
    py: Python<'_>,
    system: &Bound<'_, PyAny>,
    T0: &Bound<'_, PyAny>,
    progress: Option<Py<PyAny>>,
    time_budget_s: Option<f64>,
    N: Option<Bound<'_, PyAny>>,
    max_sets: Option<Bound<'_, PyAny>>,
    contains: Option<Bound<'_, PyAny>>,
    facet_cap: Option<Bound<'_, PyAny>>,
    method: Option<Bound<'_, PyAny>>,
    threads: Option<Bound<'_, PyAny>>,
    facet_budget: Option<Bound<'_, PyAny>>,
    inner: Option<Bound<'_, PyAny>>,
    vertex_budget: Option<Bound<'_, PyAny>>,
    disturbance_margin: Option<Bound<'_, PyAny>>,
    family: Option<&Bound<'_, pyo3::types::PyDict>>,
) -> PyResult<Family> {
    let sys = system_arg("system", system)?;
    let t0 = polytope_of("T0", T0, sys.n())?;
    stmpc_engine::family::check_time_budget("time_budget_s", time_budget_s)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let named = [
        ("terminal", Some(T0.clone())),
        ("N", N),
        ("max_sets", max_sets),
        ("contains", contains),
        ("facet_cap", facet_cap),
        ("method", method),
        ("threads", threads),
        ("facet_budget", facet_budget),
        ("inner", inner),
        ("vertex_budget", vertex_budget),
        ("disturbance_margin", disturbance_margin),
    ];
    let spec = crate::design::spec_of(system, named, family)?;
    let spec = spec.borrow();
    let mut settings = spec.family_settings().clone();
    settings.time_budget_s = time_budget_s;
    let lti = stmpc_engine::design::design_system(spec.lti(), &settings).map_err(engine)?;
    drop(spec);
    let mut prog = crate::design::PyProgress {
        callback: progress,
        error: None,
    };
    let fam = detach(py, || {
        stmpc_engine::family::controllable_family(&lti, &t0, &settings, &mut prog)
    })?
    .map_err(engine)?;
    if let Some(e) = prog.error {
        return Err(e);
    }
    Ok(Family { inner: fam })
}
