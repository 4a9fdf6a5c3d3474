//! The inverse-map path (any `n`, `A` invertible, `U` a box), on polytopes kept in both
//! representations ([`DdPolytope`]):
//!
//! ```text
//! Pre(S) ∩ X = A⁻¹(S ⊕ (−B U)) ∩ X,     −B U = −B c + Σⱼ [−rⱼ bⱼ, rⱼ bⱼ]
//! ```
//!
//! for `U = c + Πⱼ[−rⱼ, rⱼ]`. Each step is `m` segment sums by the ridge formula
//! ([`stmpc_geometry::dd::segment`]), a translation, the preimage under `A` (rows
//! `a ↦ aA`, vertices `v ↦ A⁻¹v`), one double-description cut per row of `X`, and the
//! Pontryagin difference `Tˡ ⊖ D` at the lowered offsets `bᵢ − h_D(aᵢ) − ε` of
//! [`pontryagin_rhs`]: every facet moved at once when the combinatorial type stays
//! ([`DdPolytope::with_offsets`]), else one cut per row, each lowered row kept in the
//! H-representation whatever the vertices say ([`DdPolytope::cut_keep`]). Redundant rows
//! are dropped from the incidence ([`DdPolytope::prune`], with an LP only for the rows the
//! incidence alone cannot decide); no step needs a projection, and the double description
//! of `Tˡ` is carried to the next step. When the incidence loses track of a facet
//! (features below the tolerance: generator4 from `T⁹` on), both representations are
//! rebuilt from the rows, which are exact whatever the vertices
//! ([`DdPolytope::prune_or_rebuild`]: LP minimisation and a fresh enumeration), and the
//! path goes on. Should a step still report lost incidence, the lifted path takes over
//! from it ([`Family::lifted_from`]).
//!
//! [`Family::lifted_from`]: super::Family::lifted_from

use super::lifted::LiftedStep;
use super::{PreStep, Shape, StepHooks};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use faer::linalg::solvers::DenseSolveCore;
use stmpc_geometry::lp::{maximize, DenseRows, LpBackend, LpStatus};
use stmpc_geometry::ops::pontryagin::pontryagin_rhs;
use stmpc_geometry::Context;
use stmpc_geometry::{DdPolytope, Deadline, GeometryError, HPolytope, Tolerance};

/// The stage reported when a double description is rebuilt from its rows.
const REBUILT: &str = "double description rebuilt from the rows (incidence lost)";

/// The inverse-map path, reusable across steps.
pub(super) struct MinkowskiStep {
    sys: LtiSystem,
    a: Vec<Vec<f64>>,
    a_inv: Vec<Vec<f64>>,
    /// `−B c`.
    center: Vec<f64>,
    /// `rⱼ bⱼ`.
    gens: Vec<Vec<f64>>,
    tol: Tolerance,
    /// The last `Tˡ`, in both representations.
    last: Option<(HPolytope, DdPolytope)>,
    /// Vertices of the last `Tˡ`, handed to the driver once.
    shape: Option<Shape>,
    /// The lifted path, and the index from which it took over.
    lifted: LiftedStep,
    lifted_from: Option<usize>,
    /// Progress reports and the deadline; the index of the step under way.
    hooks: StepHooks,
    index: usize,
    /// The last step stopped at the deadline.
    timed_out: bool,
    /// [`PreStep::set_candidates_only`]: the final redundancy removal is skipped.
    candidates_only: bool,
}

/// `A⁻¹` when `A` is invertible and well conditioned (`‖A‖∞ ‖A⁻¹‖∞ < 10¹²`, residual
/// `‖AA⁻¹ − I‖∞ ≤ 10⁻⁹`), else `None`.
pub(super) fn inverse(sys: &LtiSystem) -> Option<Vec<Vec<f64>>> {
    let a = sys.a();
    let n = sys.n();
    let inv = a.partial_piv_lu().inverse();
    let norm = |f: &dyn Fn(usize, usize) -> f64| {
        (0..n)
            .map(|i| (0..n).map(|j| f(i, j).abs()).sum::<f64>())
            .fold(0.0f64, f64::max)
    };
    if (0..n).any(|i| (0..n).any(|j| !inv[(i, j)].is_finite())) {
        return None;
    }
    let prod = a * &inv;
    let residual = norm(&|i, j| prod[(i, j)] - f64::from(u8::from(i == j)));
    let cond = norm(&|i, j| a[(i, j)]) * norm(&|i, j| inv[(i, j)]);
    (cond.is_finite() && cond < 1e12 && residual <= 1e-9).then(|| {
        (0..n)
            .map(|i| (0..n).map(|j| inv[(i, j)]).collect())
            .collect()
    })
}

impl MinkowskiStep {
    /// `A` invertible ([`inverse`]) and `U` a box.
    pub(super) fn applicable(sys: &LtiSystem) -> bool {
        inverse(sys).is_some() && super::planar::u_is_box(sys)
    }

    /// Precomputes `A⁻¹` and `−BU`.
    ///
    /// # Errors
    /// [`EngineError::InvalidCount`] when the path does not apply; a geometry error when
    /// `U` has no bounding box.
    pub(super) fn new(sys: &LtiSystem, tol: &Tolerance) -> Result<Self> {
        let a_inv = inverse(sys)
            .filter(|_| super::planar::u_is_box(sys))
            .ok_or(EngineError::InvalidCount {
                what: "family.method = minkowski needs an invertible A and a box U; n",
                value: sys.n(),
                reason: "not applicable",
            })?;
        let (n, a) = (sys.n(), sys.a());
        let (center, gens) = super::planar::minus_bu(sys)?;
        Ok(MinkowskiStep {
            sys: sys.clone(),
            a: (0..n)
                .map(|i| (0..n).map(|j| a[(i, j)]).collect())
                .collect(),
            a_inv,
            center,
            gens,
            tol: *tol,
            last: None,
            shape: None,
            lifted: LiftedStep {
                sys: sys.clone(),
                tol: *tol,
                hooks: Default::default(),
            },
            lifted_from: None,
            hooks: StepHooks::default(),
            index: 0,
            timed_out: false,
            candidates_only: false,
        })
    }

    /// Reports `stage` and fails (with [`MinkowskiStep::timed_out`] set) once the
    /// deadline has passed.
    fn checkpoint(&mut self, stage: &'static str, done: usize, total: usize) -> Result<()> {
        self.hooks.tick(self.index, stage, done, total);
        if self.hooks.expired() {
            self.timed_out = true;
            return Err(EngineError::DesignStopped);
        }
        Ok(())
    }

    /// Runs a geometry computation that checks the step's deadline itself; its
    /// [`GeometryError::Interrupted`] stops the step as [`MinkowskiStep::checkpoint`] does.
    fn until_deadline<T>(
        &mut self,
        f: impl FnOnce(&Deadline) -> std::result::Result<T, GeometryError>,
    ) -> Result<T> {
        match f(&self.hooks.deadline) {
            Err(GeometryError::Interrupted { .. }) => {
                self.timed_out = true;
                Err(EngineError::DesignStopped)
            }
            other => other.map_err(Into::into),
        }
    }

    /// `T ⊖ D` from `T`'s double description (in candidates-only mode, the largest
    /// homothet of `T` inside it, [`MinkowskiStep::homothet_inside`]).
    fn shrink(&mut self, t: &DdPolytope) -> Result<DdPolytope> {
        self.checkpoint("Tˡ⁻¹ ⊖ D", 0, 1)?;
        let h = t.to_hpolytope();
        let rhs = pontryagin_rhs(&h, self.sys.disturbance(), &self.tol)?;
        if self.candidates_only {
            return self.homothet_inside(t, &h, &rhs);
        }
        if let Some(same_type) = t.with_offsets(&rhs) {
            return Ok(same_type);
        }
        let mut out = t.clone();
        let mut cuts = out.cuts();
        for (i, beta) in rhs.iter().enumerate() {
            self.checkpoint("Tˡ⁻¹ ⊖ D (cuts)", i, rhs.len())?;
            cuts.cut_keep(h.row(i), *beta).map_err(|e| match e {
                GeometryError::EmptySet { .. } | GeometryError::Flat { .. } => {
                    EngineError::NoInvariantSet {
                        region: "Tˡ⁻¹ ⊖ D",
                        explanation: "the disturbance set does not fit inside the previous set"
                            .into(),
                    }
                }
                e => e.into(),
            })?;
        }
        drop(cuts);
        self.checkpoint("Tˡ⁻¹ ⊖ D (redundancy)", 0, 1)?;
        if self.until_deadline(|d| out.prune_or_rebuild(d))? {
            self.hooks.tick(self.index, REBUILT, 1, 1);
        }
        Ok(out)
    }

    /// The largest homothet `t + s·(T − c)` (`c` the centroid of `T`'s vertices, `s ≤ 1`)
    /// inside `T ⊖ D = {aᵢ·x ≤ rhsᵢ}`, by one LP in `(t, s)`:
    /// `aᵢ·t + s·(bᵢ − aᵢ·c) ≤ rhsᵢ`, which holds iff the homothet's support in `aᵢ` is
    /// within `rhsᵢ` (`h_T(aᵢ) ≤ bᵢ`). It keeps `T`'s combinatorics: after a hull `T` is
    /// highly degenerate (hundreds of facets through each vertex in 6-D), and the exact
    /// difference splits each such vertex into many (quad6: a 1,992-facet hull gave a
    /// `Pre` of 66,205 facets). A `Pre` of a subset of `T ⊖ D` is a subset of the exact
    /// one, so its vertices remain candidates for the inner approximation, which is
    /// proved against the exact `T ⊖ D` afterwards.
    fn homothet_inside(
        &mut self,
        t: &DdPolytope,
        h: &HPolytope,
        rhs: &[f64],
    ) -> Result<DdPolytope> {
        let n = t.dim();
        let c = super::inner::centroid((0..t.n_vertices()).map(|v| t.vertex(v)), n);
        let mut rows = DenseRows::new(n + 1);
        let mut r = vec![0.0; n + 1];
        for ((a, b), g) in h.halfspaces().zip(rhs) {
            r[..n].copy_from_slice(a);
            r[n] = b - a.iter().zip(&c).map(|(p, q)| p * q).sum::<f64>();
            rows.push(&r, *g);
        }
        r.iter_mut().for_each(|x| *x = 0.0);
        r[n] = 1.0;
        rows.push(&r, 1.0);
        let mut obj = vec![0.0; n + 1];
        obj[n] = 1.0;
        let sol = maximize(&rows, &obj, LpBackend::Simplex, &self.tol)?;
        let s = match sol.status {
            LpStatus::Optimal => sol.x[n],
            _ => f64::NEG_INFINITY,
        };
        if s.is_nan() || s <= 0.0 {
            return Err(EngineError::NoInvariantSet {
                region: "Tˡ⁻¹ ⊖ D",
                explanation: format!(
                    "no homothet of the previous set fits inside it (largest factor {s:e}): the disturbance set does not fit"
                ),
            });
        }
        Ok(t.homothety(&c, s, &sol.x[..n])?)
    }

    /// `A⁻¹(S ⊕ (−BU)) ∩ X`.
    fn pre(&mut self, s: &DdPolytope) -> Result<DdPolytope> {
        let mut q = s.clone();
        let gens = self.gens.clone();
        for (j, g) in gens.iter().enumerate() {
            self.checkpoint("⊕ (−BU): segment sums", j, gens.len())?;
            q = q.minkowski_segment(g)?;
        }
        let mut q = q.translated(&self.center)?.preimage(&self.a, &self.a_inv)?;
        q.refine();
        let x = self.sys.x_set().clone();
        let mut cuts = q.cuts();
        for (i, (a, b)) in x.halfspaces().enumerate() {
            self.checkpoint("∩ X (cuts)", i, x.n_rows())?;
            cuts.cut(a, b)?;
        }
        drop(cuts);
        q.refine();
        if self.candidates_only {
            return Ok(q);
        }
        self.checkpoint("redundancy (from the incidence)", 0, 1)?;
        if self.until_deadline(|d| q.prune_or_rebuild(d))? {
            self.hooks.tick(self.index, REBUILT, 1, 1);
        }
        Ok(q)
    }
}

impl PreStep for MinkowskiStep {
    /// One step on the double descriptions; when they lose track of a facet
    /// ([`GeometryError::IncidenceLost`]), this and every later step is computed by the
    /// lifted path instead (exact, by LPs), and [`PreStep::lifted_from`] says from where.
    fn step(&mut self, prev: &HPolytope, l: usize) -> Result<(HPolytope, HPolytope)> {
        self.index = l;
        self.timed_out = false;
        if self.lifted_from.is_none() {
            match self.step_dd(prev) {
                Err(e) if self.timed_out => return Err(e),
                Err(EngineError::Geometry(GeometryError::IncidenceLost { .. })) => {
                    self.lifted_from = Some(l);
                    self.last = None;
                }
                other => return other,
            }
        }
        self.lifted.step(prev, l)
    }

    fn last_shape(&mut self) -> Option<Shape> {
        self.shape.take()
    }

    fn lifted_from(&self) -> Option<usize> {
        self.lifted_from
    }

    fn set_hooks(&mut self, hooks: StepHooks) {
        self.lifted.hooks = hooks.clone();
        self.hooks = hooks;
    }

    fn out_of_time(&self) -> bool {
        self.timed_out
    }

    fn set_candidates_only(&mut self) {
        self.candidates_only = true;
    }

    fn candidates_only(&self) -> bool {
        self.candidates_only
    }

    fn reuse(&mut self, set: &HPolytope, dd: DdPolytope) {
        self.last = Some((set.clone(), dd));
    }
}

impl MinkowskiStep {
    fn step_dd(&mut self, prev: &HPolytope) -> Result<(HPolytope, HPolytope)> {
        let prev_dd = match self.last.take() {
            Some((h, dd)) if &h == prev => dd,
            _ => {
                self.checkpoint("vertices of Tˡ⁻¹", 0, 1)?;
                let tol = self.tol;
                self.until_deadline(|d| {
                    DdPolytope::from_hpolytope(prev, Context::new(&tol).until(d))
                })?
            }
        };
        let targets = self.shrink(&prev_dd)?;
        let next = self.pre(&targets)?;
        let h = next.to_hpolytope();
        self.shape = Some(Shape::Vertices(next.vertices()));
        self.last = Some((h.clone(), next));
        Ok((targets.to_hpolytope(), h))
    }
}
