//! `stmpc.DesignSpec`, `stmpc.design`, `stmpc.Design`, `stmpc.certify`, `stmpc.load`.

use crate::controller::Controller;
use crate::convert::{array1, matrix, rows, vector_of};
use crate::errors::{engine, value, Interrupted};
use crate::polytope::{extract, wrap_all, Polytope};
use crate::system::System;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use serde::Deserialize;
use std::sync::{Arc, OnceLock};
use stmpc_engine::certify::Certificate as RustCertificate;
use stmpc_engine::controller::Controller as RustController;
use stmpc_engine::design::{Design as RustDesign, DesignSettings, Designed, TerminalSpec};
use stmpc_engine::family::{FamilyProgress, FamilySettings, InnerMode, PreMethod};
use stmpc_engine::stored::{design_content_hash, StoredController};
use stmpc_engine::terminal::MrpiSettings;
use stmpc_engine::EngineError;
use stmpc_engine::LtiSystem;

/// Everything a design is built from: the system and the design settings (gain, `T⁰`,
/// `Ξ`, the family's stopping rule and `Pre` path, the equilibrium).
///
/// `DesignSpec(system, Q=None, R=None, K=None, terminal="auto", N=None, max_sets=1000,
/// contains=None, facet_cap=10000, method="auto", require=None, equilibrium=None,
/// threads=None, facet_budget=None, inner="free", vertex_budget=None,
/// disturbance_margin=0.0, K_lqr=None)`; `stmpc.design` takes the same arguments. `K` is
/// a gain in stmpc's sign (`u = K x`), `K_lqr` one in python-control's (`u = −K_lqr x`,
/// as `control.dlqr` returns it); without either, the LQR gain of `Q` and `R` (default
/// identities; a scalar is a 1 × 1 weight).
/// `disturbance_margin` δ ≥ 0 computes `T⁰` and the family against `D` grown by δ on
/// every side while the design keeps the true `D`, so that `certify(design,
/// method="exact")` proves it with zero tolerance. `facet_budget` replaces a set with more facets, or more
/// vertices than `vertex_budget` (default 5 × `facet_budget`, ≥ n + 1), by a certified
/// inner approximation with at most that many facets (≥ 2n); `inner` is how (`"free"`: the hull of
/// vertices of the exact set, proved by LPs, the family need not be nested; `"nested"`:
/// the hull of the previous set and vertices of the exact set). It pickles (as the JSON the
/// `stmpc serve` service accepts, `to_json()`), and `.hash` is its content hash (equal
/// designs have equal hashes; the service uses the same).
#[pyclass(module = "stmpc._stmpc", name = "DesignSpec", frozen)]
#[derive(Clone)]
pub struct DesignSpec {
    system: LtiSystem,
    settings: DesignSettings,
}

fn terminal_spec(t: Option<&Bound<'_, PyAny>>) -> PyResult<TerminalSpec> {
    let Some(t) = t else {
        return Ok(TerminalSpec::auto());
    };
    if let Ok(s) = t.extract::<String>() {
        return match s.as_str() {
            "auto" => Ok(TerminalSpec::auto()),
            "mrpi" => Ok(TerminalSpec::Mrpi(MrpiSettings::default())),
            "max_rpi" => Ok(TerminalSpec::MaxRpi { max_iter: 200 }),
            other => Err(value(
                "terminal",
                format!("unknown kind {other:?} (expected \"auto\", \"mrpi\", \"max_rpi\" or a Polytope)"),
            )),
        };
    }
    if t.is_none() {
        return Ok(TerminalSpec::auto());
    }
    extract("terminal", t).map(TerminalSpec::Given)
}

/// A `Polytope` argument in `n` dimensions (another dimension is a `ValueError` naming
/// the argument).
pub fn polytope_of(
    what: &str,
    x: &Bound<'_, PyAny>,
    n: usize,
) -> PyResult<stmpc_geometry::HPolytope> {
    let p = extract(what, x)?;
    if p.dim() != n {
        return Err(value(
            what,
            format!("expected a Polytope in n = {n} dimensions, got {}", p.dim()),
        ));
    }
    Ok(p)
}

/// The family settings of the keywords: each given keyword under its
/// [`FamilySettings`] name (`N` and `max_sets` both give `max_sets`, `contains` gives
/// `contains_points`, `threads` gives `numerics.threads`), the other keywords of
/// `family` as they are, read by serde (unknown names refused, listing the names
/// accepted; every key left out has the engine's default), then checked once
/// ([`FamilySettings::check`]). Errors name the keyword.
fn family_settings(
    py: Python<'_>,
    given: Vec<(&str, serde_json::Value)>,
    family: Option<&Bound<'_, PyDict>>,
    n: usize,
) -> PyResult<FamilySettings> {
    let mut map = serde_json::Map::new();
    if let Some(extra) = family.filter(|d| !d.is_empty()) {
        let text: String = py
            .import("json")?
            .call_method1("dumps", (extra,))
            .and_then(|t| t.extract())
            .map_err(|e| {
                value(
                    "family settings",
                    format!("{e} (plain numbers, strings, lists and dicts)"),
                )
            })?;
        let extra: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(&text).map_err(|e| value("family settings", e))?;
        map.extend(extra);
    }
    if map.contains_key("time_budget_s") {
        return Err(value(
            "time_budget_s",
            "a run limit, not part of the spec: give it to DesignSpec.build() or stmpc.design()",
        ));
    }
    for (key, v) in given {
        let (key, v) = match key {
            "threads" => ("numerics", serde_json::json!({ "threads": v })),
            k => (k, v),
        };
        if key == "numerics" && map.contains_key("numerics") {
            if let (Some(old), Some(new)) = (map["numerics"].as_object().cloned(), v.as_object()) {
                let mut merged = old;
                merged.extend(new.clone());
                map.insert("numerics".into(), merged.into());
                continue;
            }
        }
        if map.insert(key.to_string(), v).is_some() {
            return Err(value(key, "given twice"));
        }
    }
    let settings: FamilySettings = serde_path_to_error::deserialize(serde_json::Value::Object(map))
        .map_err(|e| {
            let path = e.path().to_string();
            value(
                if path == "." {
                    "family settings"
                } else {
                    &path
                },
                e.into_inner(),
            )
        })?;
    settings.check(n).map_err(|e| match e {
        EngineError::Setting { field, error } => {
            let key = match field.as_str() {
                "family.contains_points" => "contains".to_string(),
                "family.numerics.threads" => "threads".to_string(),
                f => f.strip_prefix("family.").unwrap_or(f).to_string(),
            };
            value(&key, error.reason())
        }
        e => engine(e),
    })?;
    Ok(settings)
}

impl DesignSpec {
    /// The family settings of the spec.
    pub fn family_settings(&self) -> &FamilySettings {
        &self.settings.family
    }

    /// The system of the spec.
    pub fn lti(&self) -> &LtiSystem {
        &self.system
    }
}

#[pymethods]
impl DesignSpec {
    /// Class docs.
    #[new]
    #[pyo3(signature = (system, Q=None, R=None, K=None, terminal=None, N=None, max_sets=None,
        contains=None, facet_cap=None, method=None, require=None, equilibrium=None, threads=None,
        facet_budget=None, inner=None, vertex_budget=None, disturbance_margin=None, K_lqr=None,
        **family))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn py_new(
        system: &Bound<'_, PyAny>,
        Q: Option<&Bound<'_, PyAny>>,
        R: Option<&Bound<'_, PyAny>>,
        K: Option<&Bound<'_, PyAny>>,
        terminal: Option<&Bound<'_, PyAny>>,
        N: Option<usize>,
        max_sets: Option<usize>,
        contains: Option<&Bound<'_, PyAny>>,
        facet_cap: Option<usize>,
        method: Option<&str>,
        require: Option<&Bound<'_, PyAny>>,
        equilibrium: Option<(Bound<'_, PyAny>, Bound<'_, PyAny>)>,
        threads: Option<usize>,
        facet_budget: Option<usize>,
        inner: Option<&str>,
        vertex_budget: Option<usize>,
        disturbance_margin: Option<f64>,
        K_lqr: Option<&Bound<'_, PyAny>>,
        family: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let sys = crate::system::system_arg("system", system)?;
        let (n, m) = (sys.n(), sys.m());
        if N.is_some() && max_sets.is_some() {
            return Err(value("N", "give N or max_sets, not both"));
        }
        let contains = match contains {
            Some(p) => {
                let pts = rows("contains", p)?;
                if let Some(i) = pts.iter().position(|r| r.len() != n) {
                    return Err(value(
                        "contains",
                        format!("point {i} has length {}, expected {n}", pts[i].len()),
                    ));
                }
                Some(pts)
            }
            None => None,
        };
        // the two names, read as the engine reads them (errors list the names accepted)
        let method = method
            .map(|m| {
                PreMethod::deserialize(serde_json::json!(m))
                    .map_err(|e| value("method", format!("unknown Pre path {m:?}: {e}")))
            })
            .transpose()?;
        let inner = inner
            .map(|m| {
                InnerMode::deserialize(serde_json::json!(m))
                    .map_err(|e| value("inner", format!("unknown inner approximation {m:?}: {e}")))
            })
            .transpose()?;
        if let Some(d) = disturbance_margin.filter(|d| !d.is_finite()) {
            return Err(value("disturbance_margin", format!("{d}: must be finite")));
        }
        use serde_json::json;
        let given = [
            ("max_sets", N.or(max_sets).map(|v| json!(v))),
            ("contains_points", contains.map(|v| json!(v))),
            ("facet_cap", facet_cap.map(|v| json!(v))),
            ("method", method.map(|v| json!(v))),
            ("threads", threads.map(|v| json!(v))),
            ("facet_budget", facet_budget.map(|v| json!(v))),
            ("inner", inner.map(|v| json!(v))),
            ("vertex_budget", vertex_budget.map(|v| json!(v))),
            ("disturbance_margin", disturbance_margin.map(|v| json!(v))),
        ];
        let given = given
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k, v)))
            .collect();
        let fam = family_settings(system.py(), given, family, n)?;
        let terminal = terminal_spec(terminal)?;
        if let TerminalSpec::Given(t0) = &terminal {
            if t0.dim() != n {
                return Err(value(
                    "terminal",
                    format!(
                        "expected a Polytope in n = {n} dimensions, got {}",
                        t0.dim()
                    ),
                ));
            }
        }
        let mut d = RustDesign::new(sys.clone()).terminal(terminal).family(fam);
        let K = match (K, K_lqr) {
            (Some(_), Some(_)) => return Err(value("K_lqr", "give K or K_lqr (= −K), not both")),
            (Some(k), None) => Some(matrix("K", k, (Some(m), Some(n)))?),
            (None, Some(k)) => Some(-matrix("K_lqr", k, (Some(m), Some(n)))?),
            (None, None) => None,
        };
        d = match (K, Q, R) {
            (Some(k), None, None) => d.gain(k),
            (Some(_), _, _) => {
                return Err(value(
                    "K",
                    "give either K or the weights Q and R, not both (K_lqr is −K)",
                ))
            }
            (None, q, r) => {
                let q = match q {
                    Some(q) => matrix("Q", q, (Some(n), Some(n)))?,
                    None => faer::Mat::identity(n, n),
                };
                let r = match r {
                    Some(r) => matrix("R", r, (Some(m), Some(m)))?,
                    None => faer::Mat::identity(m, m),
                };
                d.lqr(q, r)
            }
        };
        if let Some(xi) = require {
            d = d.require(polytope_of("require", xi, n)?);
        }
        if let Some((x_eq, u_eq)) = equilibrium {
            d = d.equilibrium(
                vector_of("equilibrium[0] (x_eq)", &x_eq, n)?,
                vector_of("equilibrium[1] (u_eq)", &u_eq, m)?,
            );
        }
        let settings = d.settings();
        // validate now (shapes, counts), so that a bad spec fails where it is written
        RustDesign::from_settings(sys.clone(), &settings).map_err(engine)?;
        Ok(DesignSpec {
            system: sys,
            settings,
        })
    }

    /// The content hash (SHA-256, hex) of the canonical design.
    #[getter]
    fn hash(&self) -> String {
        design_content_hash(&self.system.to_json(), &self.settings)
    }

    /// The system.
    #[getter]
    fn system(&self) -> System {
        System {
            inner: self.system.clone(),
        }
    }

    /// The design as the JSON body the `stmpc serve` service accepts
    /// (`{"system": …, "settings": …}`).
    fn to_json(&self) -> PyResult<String> {
        let j = serde_json::json!({ "system": self.system.to_json(), "settings": self.settings });
        Ok(j.to_string())
    }

    /// The design from `to_json()`'s JSON.
    #[staticmethod]
    fn from_json(s: &str) -> PyResult<Self> {
        #[derive(serde::Deserialize)]
        struct Body {
            system: stmpc_engine::system::LtiSystemJson,
            settings: DesignSettings,
        }
        let b: Body = serde_json::from_str(s).map_err(|e| value("design", e))?;
        let system = LtiSystem::from_json(&b.system).map_err(engine)?;
        Ok(DesignSpec {
            system,
            settings: b.settings,
        })
    }

    /// Builds the design (module function `design` docs): the checks, the LQR gain,
    /// `T⁰`, the family and the controller. Releases the GIL; `progress(index, facets,
    /// seconds)` is called after every set (return `False` to stop: the design is
    /// returned with status `"interrupted"`); Ctrl-C raises `stmpc.Interrupted`, whose
    /// `.design` keeps the sets computed so far (within 50 ms or so, inside a set too;
    /// during the terminal set it raises `KeyboardInterrupt`: nothing to keep yet).
    /// `time_budget_s` bounds the design's wall time, the terminal set's included: when
    /// it runs out in the family the design is returned with status `"budget"`
    /// (`status_detail["kind"] == "time"`) and every set computed so far, in the terminal
    /// set it raises; it is a limit of this run, not part of the spec (nor of its hash).
    #[pyo3(signature = (progress=None, time_budget_s=None))]
    fn build(
        &self,
        py: Python<'_>,
        progress: Option<Py<PyAny>>,
        time_budget_s: Option<f64>,
    ) -> PyResult<Design> {
        build(py, self, progress, time_budget_s)
    }

    fn __repr__(&self) -> String {
        format!(
            "DesignSpec(n={}, m={}, hash={})",
            self.system.n(),
            self.system.m(),
            &self.hash()[..12]
        )
    }

    /// Pickling, through `to_json()`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = slf.get_type().getattr("from_json")?;
        Ok((f, (slf.get().to_json()?,)))
    }
}

/// Progress from the engine to Python: checks for Ctrl-C and calls the callback.
pub struct PyProgress {
    /// `progress(index, facets, seconds)`, or `None`.
    pub callback: Option<Py<PyAny>>,
    /// The first error the callback raised (or Ctrl-C), kept for the caller.
    pub error: Option<PyErr>,
}

impl stmpc_engine::progress::Progress for PyProgress {
    fn set(&mut self, p: &FamilyProgress<'_>) -> bool {
        Python::attach(|py| {
            if let Err(e) = py.check_signals() {
                self.error = Some(e);
                return false;
            }
            let Some(cb) = &self.callback else {
                return true;
            };
            match cb.call1(py, (p.index, p.facets, p.elapsed)) {
                Ok(r) => !r.bind(py).is(&*pyo3::types::PyBool::new(py, false)),
                Err(e) => {
                    self.error = Some(e);
                    false
                }
            }
        })
    }
}

/// Ctrl-C while the engine runs: the design's stop request
/// ([`RustDesign::stop_when`]), polled by every long stage (the terminal set's LPs, the
/// family's steps). Python runs signal handlers on the main thread only, so the check
/// runs there, at most every 50 ms; once a signal has raised, the request stays on and
/// the exception is kept for the caller.
struct Signals {
    thread: std::thread::ThreadId,
    last: std::sync::Mutex<std::time::Instant>,
    raised: std::sync::Mutex<Option<PyErr>>,
    hit: std::sync::atomic::AtomicBool,
}

impl Signals {
    fn new() -> Self {
        Signals {
            thread: std::thread::current().id(),
            last: std::sync::Mutex::new(std::time::Instant::now()),
            raised: std::sync::Mutex::new(None),
            hit: std::sync::atomic::AtomicBool::new(false),
        }
    }

    fn pending(&self) -> bool {
        use std::sync::atomic::Ordering;
        if self.hit.load(Ordering::SeqCst) {
            return true;
        }
        if std::thread::current().id() != self.thread {
            return false;
        }
        {
            let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
            if last.elapsed() < std::time::Duration::from_millis(50) {
                return false;
            }
            *last = std::time::Instant::now();
        }
        Python::attach(|py| match py.check_signals() {
            Ok(()) => false,
            Err(e) => {
                *self.raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                self.hit.store(true, Ordering::SeqCst);
                true
            }
        })
    }

    fn take(&self) -> Option<PyErr> {
        self.raised.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

fn build(
    py: Python<'_>,
    spec: &DesignSpec,
    progress: Option<Py<PyAny>>,
    time_budget_s: Option<f64>,
) -> PyResult<Design> {
    stmpc_engine::family::check_time_budget("time_budget_s", time_budget_s)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let mut prog = PyProgress {
        callback: progress,
        error: None,
    };
    let (sys, settings) = (spec.system.clone(), spec.settings.clone());
    let signals = std::sync::Arc::new(Signals::new());
    let watch = std::sync::Arc::clone(&signals);
    let built = crate::errors::detach(py, || {
        RustDesign::from_settings(sys, &settings).and_then(|d| {
            d.time_budget(time_budget_s)
                .stop_when(std::sync::Arc::new(move || watch.pending()))
                .build_with(&mut prog)
        })
    })?;
    let ctrl_c = signals.take();
    let designed = match built {
        Ok(d) => d,
        // Ctrl-C before T⁰ existed: no sets to keep, the KeyboardInterrupt itself
        Err(e) => return Err(ctrl_c.unwrap_or_else(|| engine(e))),
    };
    let design = Design::from_designed(designed)?;
    if let Some(e) = prog.error.or(ctrl_c) {
        if e.is_instance_of::<PyKeyboardInterrupt>(py) {
            let err = Interrupted::new_err(
                "design interrupted (Ctrl-C); `.design` holds the sets computed so far",
            );
            err.value(py).setattr("design", Py::new(py, design)?)?;
            return Err(err);
        }
        return Err(e);
    }
    Ok(design)
}

/// `stmpc.design(system, *, progress=None, time_budget_s=None, Q=None, R=None, K=None,
/// terminal=None, N=None, …, **family)`: `DesignSpec(system, Q=Q, …,
/// **family).build(progress, time_budget_s)` (the keywords and their checks are
/// `DesignSpec`'s: `help(stmpc.DesignSpec)`). `R=1.0` is the 1 × 1 weight `[[1.0]]`.
#[pyfunction]
#[pyo3(signature = (system, *, progress=None, time_budget_s=None, Q=None, R=None, K=None,
    terminal=None, N=None, max_sets=None, contains=None, facet_cap=None, method=None,
    require=None, equilibrium=None, threads=None, facet_budget=None, inner=None,
    vertex_budget=None, disturbance_margin=None, K_lqr=None, **family))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn design(
    py: Python<'_>,
    system: &Bound<'_, PyAny>,
    progress: Option<Py<PyAny>>,
    time_budget_s: Option<f64>,
    Q: Option<Bound<'_, PyAny>>,
    R: Option<Bound<'_, PyAny>>,
    K: Option<Bound<'_, PyAny>>,
    terminal: Option<Bound<'_, PyAny>>,
    N: Option<Bound<'_, PyAny>>,
    max_sets: Option<Bound<'_, PyAny>>,
    contains: Option<Bound<'_, PyAny>>,
    facet_cap: Option<Bound<'_, PyAny>>,
    method: Option<Bound<'_, PyAny>>,
    require: Option<Bound<'_, PyAny>>,
    equilibrium: Option<Bound<'_, PyAny>>,
    threads: Option<Bound<'_, PyAny>>,
    facet_budget: Option<Bound<'_, PyAny>>,
    inner: Option<Bound<'_, PyAny>>,
    vertex_budget: Option<Bound<'_, PyAny>>,
    disturbance_margin: Option<Bound<'_, PyAny>>,
    K_lqr: Option<Bound<'_, PyAny>>,
    family: Option<&Bound<'_, PyDict>>,
) -> PyResult<Design> {
    let named = [
        ("Q", Q),
        ("R", R),
        ("K", K),
        ("terminal", terminal),
        ("N", N),
        ("max_sets", max_sets),
        ("contains", contains),
        ("facet_cap", facet_cap),
        ("method", method),
        ("require", require),
        ("equilibrium", equilibrium),
        ("threads", threads),
        ("facet_budget", facet_budget),
        ("inner", inner),
        ("vertex_budget", vertex_budget),
        ("disturbance_margin", disturbance_margin),
        ("K_lqr", K_lqr),
    ];
    let spec = spec_of(system, named, family)?;
    build(py, &spec.borrow(), progress, time_budget_s)
}

/// `DesignSpec(system, **named, **family)` for the keywords given (`None` left out): the
/// one place where a function's explicit keywords become a spec and its checks.
pub fn spec_of<'py, const K: usize>(
    system: &Bound<'py, PyAny>,
    named: [(&str, Option<Bound<'py, PyAny>>); K],
    family: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, DesignSpec>> {
    let py = system.py();
    let kw = PyDict::new(py);
    for (k, v) in named {
        if let Some(v) = v {
            kw.set_item(k, v)?;
        }
    }
    if let Some(f) = family {
        kw.update(f.as_mapping())?;
    }
    Ok(py
        .get_type::<DesignSpec>()
        .call((system,), Some(&kw))?
        .cast_into::<DesignSpec>()?)
}

/// A designed controller: the family, `T⁰`, the gain, the controller, and what the
/// design was built from. From `stmpc.design`, `DesignSpec.build` or `stmpc.load`.
#[pyclass(module = "stmpc._stmpc", name = "Design", frozen)]
pub struct Design {
    /// The stored form (with its design hash), made when first needed: hashing every
    /// set is a good part of a small design's time.
    stored: OnceLock<Arc<StoredController>>,
    /// What a design built here was built from (`None` for a loaded one, whose stored
    /// form is set from the start).
    designed: Option<Box<Designed>>,
    inner: Arc<RustController>,
    controller: Py<Controller>,
    report: Option<String>,
    /// The certificate of the last `stmpc.certify(design)`, written with the design by
    /// `save`, `to_json` and `to_npz` (else the one its file records).
    certificate: std::sync::Mutex<Option<stmpc_engine::certify::Certificate>>,
}

impl Design {
    /// The stored form as written: with the certificate of the last `certify` recorded.
    fn stored_to_write(&self) -> Arc<StoredController> {
        let stored = self.stored();
        let certificate = self.certificate.lock().map(|c| c.clone()).unwrap_or(None);
        match certificate {
            Some(c) if stored.certificate.as_ref() != Some(&c) => {
                let mut with = StoredController::clone(stored);
                with.certificate = Some(c);
                Arc::new(with)
            }
            _ => Arc::clone(stored),
        }
    }

    fn stored(&self) -> &Arc<StoredController> {
        self.stored.get_or_init(|| {
            let d = self
                .designed
                .as_ref()
                .expect("a Design has its stored form or what it was built from");
            Arc::new(StoredController::from_designed(d))
        })
    }

    fn from_designed(d: Designed) -> PyResult<Self> {
        let checks: Vec<_> = d
            .report
            .checks
            .iter()
            .map(|c| serde_json::json!({"check": c.check, "margin": c.margin}))
            .collect();
        let report = serde_json::json!({
            "checks": checks,
            "family_seconds": d.report.family_seconds,
        });
        let inner = Arc::new(d.controller.clone());
        Python::attach(|py| {
            Ok(Design {
                controller: Py::new(py, Controller::from_arc(inner.clone()))?,
                inner,
                stored: OnceLock::new(),
                designed: Some(Box::new(d)),
                report: Some(report.to_string()),
                certificate: std::sync::Mutex::new(None),
            })
        })
    }

    fn from_stored(py: Python<'_>, stored: StoredController) -> PyResult<Self> {
        let inner = Arc::new(crate::errors::guarded(|| stored.to_controller())?.map_err(engine)?);
        Ok(Design {
            controller: Py::new(py, Controller::from_arc(inner.clone()))?,
            inner,
            certificate: std::sync::Mutex::new(stored.certificate.clone()),
            stored: OnceLock::from(Arc::new(stored)),
            designed: None,
            report: None,
        })
    }

    fn family_ref(&self) -> &stmpc_engine::family::Family {
        self.inner.family()
    }
}

fn json_value(py: Python<'_>, s: &str) -> PyResult<Py<PyAny>> {
    Ok(py.import("json")?.call_method1("loads", (s,))?.unbind())
}

#[pymethods]
impl Design {
    /// `T⁰, …, Tᴺ` (minimal H-representations, around the equilibrium `x_eq`).
    #[getter]
    fn family(&self) -> Vec<Polytope> {
        wrap_all(&self.family_ref().sets)
    }

    /// The targets of the online QP, `T̃ˡ = Tˡ ⊖ D` for `l = 0, …, N − 1`.
    #[getter]
    fn targets(&self) -> Vec<Polytope> {
        wrap_all(&self.family_ref().targets)
    }

    /// `T⁰`, the robust invariant terminal set.
    #[getter]
    fn terminal(&self) -> Polytope {
        Polytope::new(self.family_ref().sets[0].clone())
    }

    /// `N`, the index of the last set.
    #[getter(N)]
    fn n(&self) -> usize {
        self.family_ref().last_index()
    }

    /// The terminal gain `K` (m × n) in stmpc's sign: `u = K (x − x_eq) + u_eq` in `T⁰`
    /// (the LQR gain is `K = −(R + BᵀPB)⁻¹BᵀPA`). `K_lqr` is the same gain in the sign
    /// of scipy and python-control's `dlqr`.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::convert::mat(py, self.inner.gain())
    }

    /// `−K`: the terminal gain in the sign of python-control's `dlqr` (and of
    /// `scipy.linalg.solve_discrete_are`'s `(R + BᵀPB)⁻¹BᵀPA`), `u = −K_lqr (x − x_eq) +
    /// u_eq` in `T⁰`.
    #[getter(K_lqr)]
    fn k_lqr<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::convert::mat(py, &(-self.inner.gain()))
    }

    /// `x_eq`.
    #[getter]
    fn x_eq<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.equilibrium().0.to_vec())
    }

    /// `u_eq`.
    #[getter]
    fn u_eq<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.equilibrium().1.to_vec())
    }

    /// Why the family stopped: `"converged"`, `"reached_n"`, `"contains_target"`,
    /// `"target_not_reached"`, `"facet_cap"`, `"interrupted"`, `"failed"`, …
    #[getter]
    fn status(&self) -> PyResult<String> {
        let v = serde_json::to_value(&self.family_ref().status).map_err(|e| value("status", e))?;
        Ok(v["status"].as_str().unwrap_or("unknown").to_string())
    }

    /// The status with its details (e.g. the failing index and message), as a dict.
    #[getter]
    fn status_detail(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let s = serde_json::to_string(&self.family_ref().status).map_err(|e| value("status", e))?;
        json_value(py, &s)
    }

    /// Whether `Tˡ⁻¹ ⊆ Tˡ` for every `l` (always for an exact family; free inner
    /// approximations under `facet_budget` need not be nested, and the controller's
    /// index is then the first set holding the state).
    #[getter]
    fn nested(&self) -> bool {
        self.family_ref().nested
    }

    /// The sets replaced by inner approximations under `facet_budget`, one dict each
    /// (`index`, `facets`, `exact_facets`, `volume_ratio`, `volume`, `shrink`, …).
    #[getter]
    fn inner(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let s = serde_json::to_string(&self.family_ref().inner).map_err(|e| value("inner", e))?;
        json_value(py, &s)
    }

    /// The `Pre` path the family was computed with (`"planar"`, `"minkowski"`, …).
    #[getter]
    fn method(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.family_ref().method).map_err(|e| value("method", e))?;
        Ok(v.as_str().unwrap_or("unknown").to_string())
    }

    /// Seconds spent on each set.
    #[getter]
    fn seconds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.family_ref().seconds.clone())
    }

    /// The on-line controller.
    #[getter]
    fn controller(&self, py: Python<'_>) -> Py<Controller> {
        self.controller.clone_ref(py)
    }

    /// The system.
    #[getter]
    fn system(&self) -> System {
        System {
            inner: self.inner.system().clone(),
        }
    }

    /// The stored design hash (SHA-256 over the system, gain, sets and settings).
    #[getter]
    fn hash(&self) -> Option<String> {
        self.stored().design_hash.as_ref().map(|h| h.total.clone())
    }

    /// The requirement checks and the family's time (`None` for a loaded design).
    #[getter]
    fn report(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        self.report
            .as_deref()
            .map(|s| json_value(py, s))
            .transpose()
    }

    /// Writes the design: `.json` (the stored-controller JSON of `stmpc family`) or
    /// `.npz` (the compact format; `numpy.load` reads it); `format` overrides the
    /// extension.
    #[pyo3(signature = (path, format=None))]
    fn save(&self, py: Python<'_>, path: std::path::PathBuf, format: Option<&str>) -> PyResult<()> {
        let fmt = match format {
            Some(f) => f.to_string(),
            None => path
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_ascii_lowercase(),
        };
        let bytes = match fmt.as_str() {
            "json" => self
                .stored_to_write()
                .to_json_string()
                .map_err(engine)?
                .into_bytes(),
            "npz" => {
                crate::errors::detach(py, || self.stored_to_write().to_npz())?.map_err(engine)?
            }
            other => {
                return Err(value(
                    "format",
                    format!("unknown format {other:?} (expected \"json\" or \"npz\")"),
                ))
            }
        };
        std::fs::write(&path, bytes)
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display())))
    }

    /// The design as stored-controller JSON (with the certificate of the last
    /// `stmpc.certify(design)`, or the one its file records).
    fn to_json(&self) -> PyResult<String> {
        self.stored_to_write().to_json_string().map_err(engine)
    }

    /// The certificate of the last `stmpc.certify(design)`, else the one the design's
    /// file records (a record of its writer's check, not a proof: `stmpc.certify`
    /// proves it again), else `None`.
    #[getter]
    fn certificate(&self) -> Option<Certificate> {
        let c = self.certificate.lock().map(|c| c.clone()).unwrap_or(None)?;
        Some(Certificate { inner: c })
    }

    /// The design as `.npz` bytes.
    fn to_npz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = crate::errors::detach(py, || self.stored_to_write().to_npz())?.map_err(engine)?;
        Ok(PyBytes::new(py, &b))
    }

    /// A design from stored-controller JSON (its design hash is checked).
    #[staticmethod]
    fn from_json(py: Python<'_>, s: &str) -> PyResult<Self> {
        let stored = StoredController::from_json_str(s).map_err(engine)?;
        Design::from_stored(py, stored)
    }

    /// A design from `.npz` bytes.
    #[staticmethod]
    fn from_npz(py: Python<'_>, b: &[u8]) -> PyResult<Self> {
        let stored =
            crate::errors::detach(py, || StoredController::from_npz(b))?.map_err(engine)?;
        Design::from_stored(py, stored)
    }

    fn __repr__(&self) -> String {
        format!(
            "Design(n={}, N={}, status={:?}, T0 rows={})",
            self.inner.system().n(),
            self.family_ref().last_index(),
            self.status().unwrap_or_default(),
            self.family_ref().sets[0].n_rows()
        )
    }

    /// Pickling, through the compact format.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let f = slf.get_type().getattr("from_npz")?;
        Ok((f, (slf.get().to_npz(slf.py())?,)))
    }
}

/// The outcome of `stmpc.certify`: every check of the family, with its margin (≤ its
/// tolerance when certified; the more negative, the more room).
#[pyclass(module = "stmpc._stmpc", name = "Certificate", frozen)]
pub struct Certificate {
    inner: RustCertificate,
}

#[pymethods]
impl Certificate {
    /// All checks passed.
    #[getter]
    fn certified(&self) -> bool {
        self.inner.certified
    }

    /// One line per failed check (empty when certified).
    #[getter]
    fn failures(&self) -> Vec<String> {
        self.inner.failure_lines()
    }

    /// The index of the first failing set, or `None`.
    #[getter]
    fn first_failure(&self) -> Option<usize> {
        self.inner.first_failure
    }

    /// The number of vertices checked.
    #[getter]
    fn vertices_checked(&self) -> usize {
        self.inner.vertices_checked
    }

    /// The verifier's relative tolerance (its own policy; `certify(design, eps=)`).
    #[getter]
    fn eps(&self) -> f64 {
        self.inner.eps
    }

    /// The relative tolerance the design records it was computed with (reported, not
    /// used).
    #[getter]
    fn family_eps(&self) -> f64 {
        self.inner.family_eps
    }

    /// How the checks were computed: `"fast"`, `"lp"` (the reference) or `"exact"`.
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method.name()
    }

    /// Wall-clock seconds of the checks.
    #[getter]
    fn seconds(&self) -> f64 {
        self.inner.seconds
    }

    /// What the family covers, in words (`T^0 … T^N`, the requested `N`, the status).
    #[getter]
    fn covers(&self) -> String {
        self.inner.coverage.to_string()
    }

    /// Every margin and tolerance, as a dict (the `stmpc certify --json` fields).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let s = serde_json::to_string(&self.inner).map_err(|e| value("certificate", e))?;
        json_value(py, &s)
    }

    /// The certificate as JSON (the fields of `to_dict()`).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner).map_err(|e| value("certificate", e))
    }

    /// A certificate from `to_json()`'s JSON (a record: `stmpc.certify` proves a design
    /// again).
    #[staticmethod]
    fn from_json(s: &str) -> PyResult<Self> {
        serde_json::from_str(s)
            .map(|inner| Certificate { inner })
            .map_err(|e| value("certificate", e))
    }

    /// Pickling, through `to_json()`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = slf.get_type().getattr("from_json")?;
        Ok((f, (slf.get().to_json()?,)))
    }

    /// Equal records (every field, the margins and the seconds included).
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, Certificate>>()
            .is_ok_and(|o| o.inner == self.inner)
    }

    fn __bool__(&self) -> bool {
        self.inner.certified
    }

    fn __repr__(&self) -> String {
        format!(
            "Certificate(certified={}, vertices_checked={}, failures={})",
            self.inner.certified,
            self.inner.vertices_checked,
            self.inner.failures.len()
        )
    }
}

/// `stmpc.certify(design, eps=None, method="fast")`: checks the stored family
/// independently (at every vertex: nesting, robust one-step controllability into the
/// previous set, `Tˡ ⊆ X`, invariance of `T⁰` under the terminal law, `K·T⁰ ⊆ U`, the
/// status against the design settings) under the verifier's tolerance `eps` (default
/// `1e-9`); the design's own recorded tolerance is reported (`family_eps`), never used.
/// `method`: `"fast"` (each set's vertices enumerated once, a witness input per vertex
/// evaluated directly), `"lp"` (the reference: an LP per support value and per vertex)
/// or `"exact"` (every safety check in rational arithmetic on the stored numbers, zero
/// tolerance; `exact=True` is the same); anything else is a `ValueError` naming
/// `method`. The certificate is kept with the design: `design.certificate`, and
/// `design.save(...)`, `to_json()` and `to_npz()` write it. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (design, eps=None, method="fast", exact=false))]
pub fn certify(
    py: Python<'_>,
    design: PyRef<'_, Design>,
    eps: Option<f64>,
    method: &str,
    exact: bool,
) -> PyResult<Certificate> {
    let stored = design.stored().clone();
    let tol = stmpc_engine::certify::verifier_tolerance(eps).map_err(|e| value("eps", e))?;
    let method: stmpc_engine::certify::Method = if exact {
        stmpc_engine::certify::Method::Exact
    } else {
        method.parse().map_err(|e: String| value("method", e))?
    };
    let c = crate::errors::detach(py, || stored.certify_with(&tol, method))?.map_err(engine)?;
    if let Ok(mut recorded) = design.certificate.lock() {
        *recorded = Some(c.clone());
    }
    Ok(Certificate { inner: c })
}

/// The default cap on the bytes `stmpc.load` reads (1 GiB).
const LOAD_MAX_BYTES: u64 = 1 << 30;

/// At most `cap` bytes of `path`, whatever size the file system reports (0 for
/// `/dev/zero`, a FIFO or a pipe): one byte past the cap is a `ValueError` naming the path
/// and the cap.
fn read_capped(path: &std::path::Path, cap: u64) -> PyResult<Vec<u8>> {
    use std::io::Read;
    let os = |e: std::io::Error| {
        pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display()))
    };
    let file = std::fs::File::open(path).map_err(os)?;
    let size = file.metadata().map_err(os)?;
    if size.is_file() && size.len() > cap {
        return Err(value(
            "path",
            format!(
                "{}: {} bytes, above max_bytes = {cap}",
                path.display(),
                size.len()
            ),
        ));
    }
    let mut bytes = Vec::new();
    file.take(cap.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(os)?;
    if bytes.len() as u64 > cap {
        return Err(value(
            "path",
            format!(
                "{}: more than max_bytes = {cap} bytes (reading stopped there)",
                path.display()
            ),
        ));
    }
    Ok(bytes)
}

/// `stmpc.load(path, max_bytes=2**30)`: a design from a `.json` or `.npz` file (told
/// apart by content); at most `max_bytes` are read.
#[pyfunction]
#[pyo3(signature = (path, max_bytes=LOAD_MAX_BYTES))]
pub fn load(py: Python<'_>, path: std::path::PathBuf, max_bytes: u64) -> PyResult<Design> {
    let bytes = read_capped(&path, max_bytes)?;
    if bytes.starts_with(b"PK") {
        Design::from_npz(py, &bytes)
    } else {
        let s = String::from_utf8(bytes)
            .map_err(|e| value("file", format!("{}: {e}", path.display())))?;
        Design::from_json(py, &s)
    }
}
