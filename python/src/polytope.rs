//! `stmpc.Polytope`: an H-polytope `{x : A x ≤ b}` of the geometry crate.

use crate::convert::{array1, matrix, rows, rows_array, vector, vector_of};
use crate::errors::{geometry, value};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike2};
use pyo3::basic::CompareOp;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use stmpc_geometry::ops::containment::hpolytope_margin;
use stmpc_geometry::{HPolytope, Support, Tolerance};

/// A convex polytope `{x : A x ≤ b}` in ℝⁿ (rows are stored unit-norm, so `A` and `b`
/// read back scaled row by row).
///
/// Build it from halfspaces, `Polytope(A, b)`, from a box, `Polytope.from_box(lo, hi)`,
/// as the convex hull of points, `Polytope.from_vertices(V)` (spanning ℝⁿ) or
/// `Polytope.from_points(V)` (any), of a union, `Polytope.convex_hull([P, Q])`, or from
/// a zonotope, `Polytope.from_zonotope(c, G)`. Operators: `P + Q` (Minkowski sum),
/// `P - Q` (Pontryagin difference), `M @ P` (the image under any `M` of shape `(k, n)`,
/// `P.image(M, t)`), `P & Q` (intersection), `s * P` (scaling about the origin),
/// `P <= Q` (containment), `P == Q` (equal sets, up to the tolerance). Everything is
/// exact in the sense of the geometry crate's tolerance policy; arrays are NumPy
/// `float64`.
#[pyclass(module = "stmpc._stmpc", name = "Polytope", frozen)]
#[derive(Clone)]
pub struct Polytope {
    /// The set.
    pub inner: HPolytope,
}

impl Polytope {
    /// Wraps a set.
    pub fn new(inner: HPolytope) -> Self {
        Polytope { inner }
    }

    fn tol() -> Tolerance {
        Tolerance::default()
    }

    fn same_dim(&self, other: &Polytope, op: &str) -> PyResult<()> {
        if self.inner.dim() != other.inner.dim() {
            return Err(value(
                op,
                format!(
                    "dimensions differ ({} and {})",
                    self.inner.dim(),
                    other.inner.dim()
                ),
            ));
        }
        Ok(())
    }
}

/// Two vectors (a box's corners).
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Lists of polytopes for Python.
pub fn wrap_all(sets: &[HPolytope]) -> Vec<Polytope> {
    sets.iter().cloned().map(Polytope::new).collect()
}

#[pymethods]
impl Polytope {
    /// `Polytope(A, b)`: the set `{x : A x ≤ b}` (`A` of shape `(m, n)`, `b` of length
    /// `m`). Zero rows with `b ≥ 0` are dropped; an infeasible zero row is an error.
    #[new]
    #[pyo3(signature = (A, b))]
    #[allow(non_snake_case)]
    fn py_new(A: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<Self> {
        let a = rows("A", A)?;
        let b = vector("b", b)?;
        if a.len() != b.len() {
            return Err(value(
                "b",
                format!("length {} but A has {} rows", b.len(), a.len()),
            ));
        }
        HPolytope::from_halfspaces(&a, &b)
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The box `{x : lo ≤ x ≤ hi}`.
    #[staticmethod]
    fn from_box(lo: &Bound<'_, PyAny>, hi: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (lo, hi) = (vector("lo", lo)?, vector("hi", hi)?);
        if lo.len() != hi.len() {
            return Err(value(
                "hi",
                format!("length {} but lo has length {}", hi.len(), lo.len()),
            ));
        }
        HPolytope::from_box(&lo, &hi)
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The convex hull of the rows of `V` (shape `(k, n)`), as a minimal H-polytope.
    /// The points must span ℝⁿ.
    #[staticmethod]
    #[allow(non_snake_case)]
    fn from_vertices(py: Python<'_>, V: &Bound<'_, PyAny>) -> PyResult<Self> {
        let v = rows("V", V)?;
        crate::errors::detach(py, || HPolytope::from_vertices(&v))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The zonotope `{c + G ξ : ‖ξ‖∞ ≤ 1}` with centre `center` (length n) and the
    /// generators as the rows of `generators` (shape `(k, n)`), as its exact minimal
    /// H-polytope. The generators must span ℝⁿ (a flat zonotope is a `StmpcError`).
    #[staticmethod]
    fn from_zonotope(
        py: Python<'_>,
        center: &Bound<'_, PyAny>,
        generators: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let c = vector("center", center)?;
        let g = rows("generators", generators)?;
        if let Some(i) = g.iter().position(|r| r.len() != c.len()) {
            return Err(value(
                "generators",
                format!("row {i} has length {}, expected {}", g[i].len(), c.len()),
            ));
        }
        let z = stmpc_geometry::Zonotope::new(&c, &g).map_err(geometry)?;
        crate::errors::detach(py, || z.to_hpolytope(&Self::tol()))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The convex hull of the rows of `V` (shape `(k, n)`) of any affine dimension:
    /// points that do not span ℝⁿ give a flat polytope (the hull in its affine hull and
    /// a pair of opposite rows per normal of it; membership, support and containment
    /// work on it, `volume` and `vertices` refuse it).
    #[staticmethod]
    #[allow(non_snake_case)]
    fn from_points(py: Python<'_>, V: &Bound<'_, PyAny>) -> PyResult<Self> {
        let v = rows("V", V)?;
        crate::errors::detach(py, || HPolytope::convex_hull(&v))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// `conv(P₁ ∪ … ∪ P_r)`, the convex hull of the union of the polytopes `sets` (of
    /// one dimension, each bounded and non-empty), of any affine dimension (as
    /// `from_points`).
    #[staticmethod]
    fn convex_hull(py: Python<'_>, sets: Vec<Bound<'_, PyAny>>) -> PyResult<Self> {
        let sets: Vec<HPolytope> = sets
            .iter()
            .enumerate()
            .map(|(i, s)| extract(&format!("sets[{i}]"), s))
            .collect::<PyResult<_>>()?;
        if let Some(i) = sets.iter().position(|s| s.dim() != sets[0].dim()) {
            return Err(value(
                &format!("sets[{i}]"),
                format!("dimension {}, sets[0] has {}", sets[i].dim(), sets[0].dim()),
            ));
        }
        crate::errors::detach(py, || HPolytope::convex_hull_of_union(&sets))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The ambient dimension n.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// The number of halfspaces (rows of `A`).
    #[getter]
    fn n_rows(&self) -> usize {
        self.inner.n_rows()
    }

    /// `A`, shape `(m, n)`, rows of unit Euclidean norm.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::convert::array2(
            py,
            self.inner.n_rows(),
            self.inner.dim(),
            self.inner.rows_flat().to_vec(),
        )
    }

    /// `b`, length `m`.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.b().to_vec())
    }

    /// The vertices, shape `(k, n)` (exact 2-D path in the plane, double description
    /// above). Errors for an empty or unbounded set.
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v = crate::errors::detach(py, || self.inner.vertices())?.map_err(geometry)?;
        rows_array(py, &v, self.inner.dim())
    }

    /// Membership: `x` of length n gives a bool; an array of shape `(k, n)` gives a
    /// bool array of length k (within the tolerance).
    fn contains<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let n = self.inner.dim();
        let x = &crate::convert::real("x", x)?;
        if let Ok(a) = x.extract::<PyArrayLike2<'_, f64, AllowTypeChange>>() {
            let a = a.as_array();
            if a.ncols() != n {
                return Err(value(
                    "x",
                    format!(
                        "expected shape (k, {n}), got ({}, {})",
                        a.nrows(),
                        a.ncols()
                    ),
                ));
            }
            let tol = Self::tol();
            let out: Vec<bool> = a
                .rows()
                .into_iter()
                .map(|r| {
                    r.iter().all(|v| v.is_finite()) && self.inner.contains_tol(&r.to_vec(), &tol)
                })
                .collect();
            return Ok(numpy::PyArray1::from_vec(py, out).into_any().unbind());
        }
        let v = vector_of("x", x, n)?;
        Ok(self
            .inner
            .contains_tol(&v, &Self::tol())
            .into_pyobject(py)?
            .to_owned()
            .into_any()
            .unbind())
    }

    /// `x in P`, for one point.
    fn __contains__(&self, x: &Bound<'_, PyAny>) -> PyResult<bool> {
        let v = vector_of("x", x, self.inner.dim())?;
        Ok(self.inner.contains_tol(&v, &Self::tol()))
    }

    /// The support function `h(d) = max {d·x : x ∈ P}`.
    fn support(&self, py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<f64> {
        let d = self.direction(d)?;
        crate::errors::detach(py, || self.inner.support_value(&d))?.map_err(geometry)
    }

    /// A maximiser of `d·x` over P.
    fn support_point<'py>(
        &self,
        py: Python<'py>,
        d: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let d = self.direction(d)?;
        let (_, x) = crate::errors::detach(py, || self.inner.support(&d))?.map_err(geometry)?;
        Ok(array1(py, x))
    }

    /// The volume (exact in 2-D, by cone decomposition above; meant for n ≤ 3, where it
    /// is cheap). Errors for an empty, flat or unbounded set.
    fn volume(&self, py: Python<'_>) -> PyResult<f64> {
        crate::errors::detach(py, || self.inner.volume())?.map_err(geometry)
    }

    /// The same set without redundant rows.
    fn minimized(&self, py: Python<'_>) -> PyResult<Self> {
        crate::errors::detach(py, || self.inner.minimized())?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The projection onto the coordinates `dims` (in that order).
    fn project(&self, py: Python<'_>, dims: Vec<usize>) -> PyResult<Self> {
        let n = self.inner.dim();
        if let Some(&d) = dims.iter().find(|&&d| d >= n) {
            return Err(value(
                "dims",
                format!("coordinate {d} out of range for dimension {n}"),
            ));
        }
        crate::errors::detach(py, || self.inner.projection(&dims))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The image `{M x + t : x ∈ P}` under any `M` of shape `(k, n)`: square and
    /// invertible (exact, by halfspaces), or non-square or singular (the hull of the
    /// images of the vertices; flat when the rank of `M` is below k, as `from_points`
    /// describes). `M @ P` is `P.image(M)`.
    #[pyo3(signature = (M, t=None))]
    #[allow(non_snake_case)]
    fn image(
        &self,
        py: Python<'_>,
        M: &Bound<'_, PyAny>,
        t: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let m = matrix("M", M, (None, Some(self.inner.dim())))?;
        let t = t.map(|t| vector_of("t", t, m.nrows())).transpose()?;
        crate::errors::detach(py, || self.inner.linear_image(&m, t.as_deref()))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The preimage `{x : M x + t ∈ P}` for `M` of shape `(n, k)`, a polyhedron in ℝᵏ
    /// (exact; unbounded when `M` has a kernel, `is_bounded()` tells).
    #[pyo3(signature = (M, t=None))]
    #[allow(non_snake_case)]
    fn preimage(&self, M: &Bound<'_, PyAny>, t: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let n = self.inner.dim();
        let m = matrix("M", M, (Some(n), None))?;
        let t = t.map(|t| vector_of("t", t, n)).transpose()?;
        self.inner
            .affine_preimage(&m, t.as_deref())
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The slice `{z : x ∈ P, x[dims] = values, z = the other coordinates of x}` (the
    /// other coordinates in increasing order): exact. An empty slice is an empty
    /// polytope (`is_empty()`); fixing every coordinate is an error (use `contains`).
    fn slice(&self, dims: Vec<usize>, values: &Bound<'_, PyAny>) -> PyResult<Self> {
        let values = vector_of("values", values, dims.len())?;
        self.inner
            .slice(&dims, &values)
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// The interval hull: the smallest box `{lo ≤ x ≤ hi}` containing P, as a polytope
    /// (`bounding_box()` gives its corners).
    fn interval_hull(&self, py: Python<'_>) -> PyResult<Self> {
        crate::errors::detach(py, || self.inner.interval_hull())?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// `k` points uniform in P, shape `(k, n)`, the same for the same `seed`:
    /// `method="rejection"` (exact and independent: uniform draws in the bounding box
    /// kept when inside; at most `max_draws` draws, an error past them) or
    /// `"hit_and_run"` (a Markov chain from the Chebyshev centre, asymptotically
    /// uniform: `burn_in` steps, default `100 + 10 n²`, then one point every `thin`
    /// steps, default `2n + 1`). P must be bounded with an interior. Releases the GIL.
    #[pyo3(signature = (k, seed=0, method="rejection", burn_in=None, thin=None, max_draws=10_000_000))]
    #[allow(clippy::too_many_arguments)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        k: usize,
        seed: u64,
        method: &str,
        burn_in: Option<usize>,
        thin: Option<usize>,
        max_draws: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        use stmpc_geometry::ops::sample::{SampleMethod, SampleSettings};
        let method = match method {
            "rejection" => SampleMethod::Rejection,
            "hit_and_run" => SampleMethod::HitAndRun,
            other => {
                return Err(value(
                    "method",
                    format!(
                        "unknown sampler {other:?} (expected \"rejection\" or \"hit_and_run\")"
                    ),
                ))
            }
        };
        if thin == Some(0) {
            return Err(value("thin", "must be at least 1"));
        }
        let settings = SampleSettings {
            method,
            seed,
            burn_in,
            thin,
            max_draws,
            ..SampleSettings::default()
        };
        let pts = crate::errors::detach(py, || self.inner.sample_uniform(k, &settings))?
            .map_err(geometry)?;
        rows_array(py, &pts, self.inner.dim())
    }

    /// The translate `P + t`.
    fn translated(&self, t: &Bound<'_, PyAny>) -> PyResult<Self> {
        let t = vector("t", t)?;
        self.inner
            .translated(&t)
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// `(center, radius)` of the largest inscribed Euclidean ball (radius < 0: empty).
    fn chebyshev_ball<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
        let c = crate::errors::detach(py, || self.inner.chebyshev_ball())?.map_err(geometry)?;
        Ok((array1(py, c.center), c.radius))
    }

    /// `(lo, hi)` of the bounding box.
    fn bounding_box<'py>(&self, py: Python<'py>) -> PyResult<Pair<'py>> {
        let b = crate::errors::detach(py, || self.inner.bounding_box())?.map_err(geometry)?;
        Ok((array1(py, b.lo().to_vec()), array1(py, b.hi().to_vec())))
    }

    /// Whether the set is empty.
    fn is_empty(&self, py: Python<'_>) -> PyResult<bool> {
        crate::errors::detach(py, || self.inner.is_empty())?.map_err(geometry)
    }

    /// Whether the set is bounded.
    fn is_bounded(&self, py: Python<'_>) -> PyResult<bool> {
        crate::errors::detach(py, || self.inner.is_bounded())?.map_err(geometry)
    }

    /// `Q ⊆ P` (LP certificates, within the tolerance).
    fn contains_set(&self, py: Python<'_>, other: &Polytope) -> PyResult<bool> {
        self.same_dim(other, "contains_set")?;
        crate::errors::detach(py, || self.inner.contains_set(&other.inner))?.map_err(geometry)
    }

    /// The containment margin `maxᵢ (h_Q(aᵢ) − bᵢ)` of `Q ⊆ P` over P's rows (≤ 0 when
    /// Q lies inside P; the more negative, the more room).
    fn margin(&self, py: Python<'_>, other: &Polytope) -> PyResult<f64> {
        self.same_dim(other, "margin")?;
        crate::errors::detach(py, || {
            hpolytope_margin(&other.inner, &self.inner, &Self::tol())
        })?
        .map_err(geometry)
    }

    /// `P + Q`: the Minkowski sum.
    fn __add__(&self, py: Python<'_>, other: &Polytope) -> PyResult<Self> {
        self.same_dim(other, "P + Q")?;
        crate::errors::detach(py, || self.inner.minkowski_sum(&other.inner))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// `P - Q`: the Pontryagin difference `{x : x + Q ⊆ P}`.
    fn __sub__(&self, py: Python<'_>, other: &Polytope) -> PyResult<Self> {
        self.same_dim(other, "P - Q")?;
        crate::errors::detach(py, || self.inner.pontryagin_difference(&other.inner))?
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// `P & Q`: the intersection (rows stacked; `.minimized()` removes redundant ones).
    fn __and__(&self, other: &Polytope) -> PyResult<Self> {
        self.same_dim(other, "P & Q")?;
        self.inner
            .intersection(&other.inner)
            .map(Polytope::new)
            .map_err(geometry)
    }

    /// `M @ P`: the image `{M x : x ∈ P}` (`P.image(M)`: any `M` of shape `(k, n)`).
    fn __rmatmul__(&self, py: Python<'_>, m: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.image(py, m, None)
    }

    /// `s * P`: scaling about the origin (`s > 0`).
    fn __rmul__(&self, s: f64) -> PyResult<Self> {
        self.inner.scaled(s).map(Polytope::new).map_err(geometry)
    }

    /// `P * s`, as `s * P`.
    fn __mul__(&self, s: f64) -> PyResult<Self> {
        self.__rmul__(s)
    }

    /// `P <= Q` (P ⊆ Q), `P >= Q`, `P == Q` (both), `P != Q`; `<` and `>` are not
    /// defined.
    fn __richcmp__(&self, py: Python<'_>, other: &Polytope, op: CompareOp) -> PyResult<Py<PyAny>> {
        let sub = |p: &HPolytope, q: &HPolytope| {
            crate::errors::detach(py, || q.contains_set(p))?.map_err(geometry)
        };
        let r = match op {
            CompareOp::Le => sub(&self.inner, &other.inner)?,
            CompareOp::Ge => sub(&other.inner, &self.inner)?,
            CompareOp::Eq | CompareOp::Ne => {
                let eq = self.inner.dim() == other.inner.dim()
                    && sub(&self.inner, &other.inner)?
                    && sub(&other.inner, &self.inner)?;
                eq == matches!(op, CompareOp::Eq)
            }
            CompareOp::Lt | CompareOp::Gt => return Ok(py.NotImplemented()),
        };
        if matches!(op, CompareOp::Le | CompareOp::Ge) {
            self.same_dim(other, "comparison")?;
        }
        Ok(r.into_pyobject(py)?.to_owned().into_any().unbind())
    }

    /// Tells NumPy to leave `M @ P` to `Polytope.__rmatmul__`.
    #[classattr]
    fn __array_ufunc__(py: Python<'_>) -> Py<PyAny> {
        py.None()
    }

    fn __repr__(&self) -> String {
        format!(
            "Polytope(dim={}, rows={})",
            self.inner.dim(),
            self.inner.n_rows()
        )
    }

    /// Pickling: `(Polytope, (A, b))`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let args = PyTuple::new(py, [me.a(py)?.into_any(), me.b(py).into_any()])?;
        Ok((slf.get_type().into_any(), args))
    }
}

impl Polytope {
    fn direction(&self, d: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vector_of("d", d, self.inner.dim())
    }
}

/// Reads a `Polytope` argument.
pub fn extract(what: &str, x: &Bound<'_, PyAny>) -> PyResult<HPolytope> {
    x.extract::<PyRef<'_, Polytope>>()
        .map(|p| p.inner.clone())
        .map_err(|_| {
            value(
                what,
                format!("expected a stmpc.Polytope, got {}", type_name(x)),
            )
        })
}

/// The Python type name of `x`, for messages.
pub fn type_name(x: &Bound<'_, PyAny>) -> String {
    x.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}
