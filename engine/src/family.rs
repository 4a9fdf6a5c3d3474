//! The family of robust one-step controllable sets (Step 3 of the off-line phase).
//!
//! Recursion (10)/(55):
//!
//! ```text
//! Tˡ = {x ∈ X : ∃u ∈ U, A x + B u ∈ T̃ˡ⁻¹},     T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D
//! ```
//!
//! Each step is one Pontryagin difference (exact, inner by the tolerance) and one
//! `Pre`, computed by one of three exact paths ([`PreMethod`]):
//!
//! * **Planar** (`n = 2`, `A` invertible, `U` a box): `Pre(S) ∩ X = A⁻¹(S ⊕ (−B U)) ∩ X`,
//!   with `−BU` a 2-D zonotope; one half-plane intersection, one `O(V)` edge merge, one
//!   linear map and one clip per row of `X`.
//! * **Lifted** (any `n`): the projection onto `x` of
//!   `{(x, u) : H(Ax + Bu) ≤ g̃, u ∈ U, x ∈ X}` by Fourier–Motzkin with redundancy
//!   removal after each eliminated input.
//! * **Product**: when `A`, `B`, `X`, `U`, `D` and `T⁰` split into independent
//!   coordinate blocks (see [`crate::blocks`]), the family is the Cartesian product of
//!   the blocks' families, each computed by the planar or lifted path.
//!
//! The recursion stops ([`FamilyStatus`], never an error) at a fixed `N`, when `Tᴺ`
//! contains given points or a given [`Support`] set (e.g. `B_δ ⊕ T⁰`, eq. (60)), at
//! convergence (`Tˡ = Tˡ⁻¹`: the maximal robust controllable set), at a facet cap, or
//! when a step fails — in which case every set computed so far is kept. A set that does
//! not contain its predecessor stops the recursion with [`FamilyStatus::NotNested`],
//! which is an error status: such a family is never reported as converged.

use crate::blocks::{split_blocks, Blocks};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;
use stmpc_geometry::ops::containment::{containment_margin, polygon_margin};
use stmpc_geometry::planar::{self, ConvexPolygon};
use stmpc_geometry::{HPolytope, Support, Tolerance};

/// Which exact `Pre` path to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PreMethod {
    /// Product if the system splits, else planar if possible, else lifted.
    #[default]
    Auto,
    /// The 2-D path (refused if not applicable).
    Planar,
    /// The lifted projection (always applicable).
    Lifted,
    /// The product of block families (refused if the system does not split).
    Product,
}

/// Stopping criteria and options for [`controllable_family`].
#[derive(Clone)]
pub struct FamilySettings {
    /// Largest index `N` computed (the fixed-`N` criterion when nothing else is given).
    pub max_sets: usize,
    /// Stop as soon as `Tᴺ` contains all these points.
    pub contains_points: Vec<Vec<f64>>,
    /// Stop as soon as `Tᴺ` contains all these sets (support-function containment).
    pub contains_sets: Vec<Arc<dyn Support + Send + Sync>>,
    /// Stop when a set has more facets than this.
    pub facet_cap: usize,
    /// Which `Pre` path.
    pub method: PreMethod,
    /// The tolerance policy.
    pub tol: Tolerance,
}

impl Default for FamilySettings {
    fn default() -> Self {
        FamilySettings {
            max_sets: 1000,
            contains_points: Vec::new(),
            contains_sets: Vec::new(),
            facet_cap: 10_000,
            method: PreMethod::Auto,
            tol: Tolerance::DEFAULT,
        }
    }
}

impl std::fmt::Debug for FamilySettings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FamilySettings")
            .field("max_sets", &self.max_sets)
            .field("contains_points", &self.contains_points)
            .field("contains_sets", &self.contains_sets.len())
            .field("facet_cap", &self.facet_cap)
            .field("method", &self.method)
            .finish()
    }
}

impl FamilySettings {
    /// A fixed number of sets `N`.
    pub fn fixed(n: usize) -> Self {
        FamilySettings {
            max_sets: n,
            ..Default::default()
        }
    }

    /// Validates the settings.
    pub fn validate(&self) -> Result<()> {
        if self.max_sets == 0 {
            return Err(EngineError::InvalidSetting {
                what: "family.max_sets",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        if self.facet_cap < 3 {
            return Err(EngineError::InvalidSetting {
                what: "family.facet_cap",
                value: self.facet_cap as f64,
                reason: "must be ≥ 3",
            });
        }
        self.tol.validate()?;
        for p in &self.contains_points {
            if p.iter().any(|v| !v.is_finite()) {
                return Err(EngineError::InvalidSetting {
                    what: "family.contains_points entry",
                    value: f64::NAN,
                    reason: "must be finite",
                });
            }
        }
        Ok(())
    }
}

/// Why the recursion stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum FamilyStatus {
    /// `N = max_sets` sets were computed and no containment target was given.
    ReachedN,
    /// `Tᴺ` contains every requested point and set.
    ContainsTarget,
    /// `max_sets` reached without containing the targets.
    TargetNotReached,
    /// `Tᴺ = Tᴺ⁻¹` within tolerance: the maximal robust controllable set.
    Converged,
    /// The last set exceeded the facet cap.
    FacetCap {
        /// Its facet count.
        facets: usize,
    },
    /// `Tˡ⁻¹ ⊄ Tˡ` beyond the tolerance at `l = index`: an error, never a result (the
    /// recursion stops; the sets up to `Tᴺ = T^index` are kept for inspection, and
    /// [`crate::certify::certify`] rejects the family).
    NotNested {
        /// The index `l` of the first set that does not contain its predecessor.
        index: usize,
        /// `max_i (h_{Tˡ⁻¹}(aᵢ) − bᵢ)` over the rows of `Tˡ` (`f64::MAX` if not
        /// computable).
        margin: f64,
    },
    /// Step `index` failed; the sets before it are kept.
    Failed {
        /// The index that could not be computed.
        index: usize,
        /// The error.
        error: String,
    },
    /// The progress callback asked to stop.
    Interrupted,
}

/// Progress report passed to the callback after each set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FamilyProgress<'a> {
    /// Index `l` just computed.
    pub index: usize,
    /// `Tˡ` itself (for checkpointing: write it out as soon as it exists).
    pub set: &'a HPolytope,
    /// `T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D`.
    pub tilde: &'a HPolytope,
    /// Its facet count.
    pub facets: usize,
    /// Seconds since the start.
    pub elapsed: f64,
    /// `max_sets`.
    pub max_sets: usize,
}

/// The computed family `{Tˡ}` and the targets `T̃ˡ = Tˡ ⊖ D` of the online QP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Family {
    /// `T⁰, …, Tᴺ` (minimal H-representations).
    pub sets: Vec<HPolytope>,
    /// `T̃⁰, …, T̃ᴺ⁻¹`.
    pub tilde: Vec<HPolytope>,
    /// Why the recursion stopped.
    pub status: FamilyStatus,
    /// `Tˡ⁻¹ ⊆ Tˡ` verified for every `l`.
    pub nested: bool,
    /// The `Pre` path used.
    pub method: PreMethod,
    /// Seconds spent on each set (`seconds[0]` is 0 for `T⁰`).
    pub seconds: Vec<f64>,
}

impl Family {
    /// `N` (the largest index).
    pub fn n(&self) -> usize {
        self.sets.len() - 1
    }

    /// The family shifted by `t` (translation invariance: the family around
    /// equilibrium `x_eq(r)` is the family around 0 shifted by `x_eq(r)`, valid when the
    /// state constraints are not active, e.g. unbounded positions).
    pub fn translated(&self, t: &[f64]) -> Result<Family> {
        Ok(Family {
            sets: self
                .sets
                .iter()
                .map(|s| s.translated(t))
                .collect::<std::result::Result<_, _>>()?,
            tilde: self
                .tilde
                .iter()
                .map(|s| s.translated(t))
                .collect::<std::result::Result<_, _>>()?,
            ..self.clone()
        })
    }

    /// The smallest `l` with `x ∈ Tˡ`, by a linear scan (reference for the controller's
    /// binary search).
    pub fn membership_index_linear(&self, x: &[f64], tol: &Tolerance) -> Option<usize> {
        self.sets.iter().position(|s| s.contains_tol(x, tol))
    }
}

/// Computes the family from `T⁰` (in the same coordinates as `X`).
///
/// # Errors
/// Setup errors only: invalid settings, `T⁰` of the wrong dimension or empty, or a
/// method that does not apply. Failures during the recursion are reported as
/// [`FamilyStatus::Failed`] with the sets computed so far.
pub fn controllable_family(
    sys: &LtiSystem,
    t0: &HPolytope,
    settings: &FamilySettings,
    progress: &mut dyn FnMut(FamilyProgress<'_>) -> bool,
) -> Result<Family> {
    settings.validate()?;
    if t0.dim() != sys.n() {
        return Err(EngineError::Shape {
            what: "T⁰ (dimension)",
            expected_rows: sys.n(),
            expected_cols: 1,
            rows: t0.dim(),
            cols: 1,
        });
    }
    let t0 = t0.minimized()?;
    let method = resolve_method(sys, &t0, settings.method)?;
    let mut stepper: Box<dyn PreStep> = match method {
        PreMethod::Planar => Box::new(PlanarPre::new(sys, &settings.tol)?),
        PreMethod::Lifted => Box::new(LiftedStep {
            sys: sys.clone(),
            tol: settings.tol,
        }),
        PreMethod::Product | PreMethod::Auto => Box::new(ProductStep::new(sys, &t0, settings)?),
    };
    let start = Instant::now();
    let mut fam = Family {
        sets: vec![t0],
        tilde: Vec::new(),
        status: FamilyStatus::ReachedN,
        nested: true,
        method,
        seconds: vec![0.0],
    };
    if targets_met(&fam.sets[0], settings)? {
        fam.status = FamilyStatus::ContainsTarget;
        return Ok(fam);
    }
    let mut prev_poly = if sys.n() == 2 {
        planar::polygon_of(&fam.sets[0], &settings.tol)
            .ok()
            .map(|(p, _)| p)
    } else {
        None
    };
    for l in 1..=settings.max_sets {
        let t_step = Instant::now();
        let prev = &fam.sets[l - 1];
        let step = stepper.step(prev, l);
        let (tilde, next) = match step {
            Ok(v) => v,
            Err(e) => {
                fam.status = FamilyStatus::Failed {
                    index: l,
                    error: e.to_string(),
                };
                return Ok(fam);
            }
        };
        let tol = &settings.tol;
        // 2-D: containment from the exact polygons (each computed once per set)
        let next_poly = match stepper.last_polygon() {
            Some(p) => Some(p),
            None if sys.n() == 2 => planar::polygon_of(&next, tol).ok().map(|(p, _)| p),
            None => None,
        };
        let margin = |inner: &HPolytope, inner_poly: &Option<ConvexPolygon>, outer: &HPolytope| {
            match inner_poly {
                Some(p) => Ok(polygon_margin(p, outer)),
                None => containment_margin(inner, outer),
            }
        };
        let nesting_margin = margin(prev, &prev_poly, &next).unwrap_or(f64::MAX);
        let nested = nesting_margin <= 10.0 * tol.distance(next.scale());
        let converged = nested
            && margin(&next, &next_poly, prev)
                .map(|m| m <= tol.distance(prev.scale()))
                .unwrap_or(false);
        prev_poly = next_poly;
        fam.nested &= nested;
        let facets = next.n_rows();
        fam.tilde.push(tilde);
        fam.sets.push(next);
        fam.seconds.push(t_step.elapsed().as_secs_f64());
        let keep_going = progress(FamilyProgress {
            index: l,
            set: &fam.sets[l],
            tilde: &fam.tilde[l - 1],
            facets,
            elapsed: start.elapsed().as_secs_f64(),
            max_sets: settings.max_sets,
        });
        if !nested {
            fam.status = FamilyStatus::NotNested {
                index: l,
                margin: nesting_margin,
            };
            return Ok(fam);
        }
        match targets_met(&fam.sets[l], settings) {
            Ok(true) if has_targets(settings) => {
                fam.status = FamilyStatus::ContainsTarget;
                return Ok(fam);
            }
            Ok(_) => {}
            Err(e) => {
                fam.status = FamilyStatus::Failed {
                    index: l,
                    error: e.to_string(),
                };
                return Ok(fam);
            }
        }
        if converged {
            fam.status = FamilyStatus::Converged;
            return Ok(fam);
        }
        if facets > settings.facet_cap {
            fam.status = FamilyStatus::FacetCap { facets };
            return Ok(fam);
        }
        if !keep_going {
            fam.status = FamilyStatus::Interrupted;
            return Ok(fam);
        }
    }
    fam.status = if has_targets(settings) {
        FamilyStatus::TargetNotReached
    } else {
        FamilyStatus::ReachedN
    };
    Ok(fam)
}

/// One step of the recursion on its own: `(T̃ = T ⊖ D, Pre(T̃) ∩ X)` for a given `T`,
/// with the chosen path (`Auto` picks planar when it applies, else lifted; the product
/// path needs a whole family and is not offered here).
///
/// # Errors
/// As [`controllable_family`]'s steps: an empty `T ⊖ D`, or a method that does not
/// apply.
pub fn one_step(
    sys: &LtiSystem,
    t: &HPolytope,
    method: PreMethod,
    tol: &Tolerance,
) -> Result<(HPolytope, HPolytope)> {
    let planar = match method {
        PreMethod::Planar if !PlanarPre::applicable(sys) => {
            return Err(EngineError::InvalidSetting {
                what: "one_step: planar path needs n = 2, invertible A and a box U; n",
                value: sys.n() as f64,
                reason: "not applicable",
            })
        }
        PreMethod::Planar => true,
        PreMethod::Auto => PlanarPre::applicable(sys),
        PreMethod::Lifted => false,
        PreMethod::Product => {
            return Err(EngineError::InvalidSetting {
                what: "one_step: the product path runs per family; n",
                value: sys.n() as f64,
                reason: "not applicable",
            })
        }
    };
    if planar {
        PlanarPre::new(sys, tol)?.step(t, 1)
    } else {
        LiftedStep {
            sys: sys.clone(),
            tol: *tol,
        }
        .step(t, 1)
    }
}

fn has_targets(s: &FamilySettings) -> bool {
    !s.contains_points.is_empty() || !s.contains_sets.is_empty()
}

fn targets_met(t: &HPolytope, s: &FamilySettings) -> Result<bool> {
    if !has_targets(s) {
        return Ok(false);
    }
    for p in &s.contains_points {
        if !t.contains_tol(p, &s.tol) {
            return Ok(false);
        }
    }
    for w in &s.contains_sets {
        if containment_margin(w.as_ref(), t)? > s.tol.distance(t.scale()) {
            return Ok(false);
        }
    }
    Ok(true)
}

fn resolve_method(sys: &LtiSystem, t0: &HPolytope, m: PreMethod) -> Result<PreMethod> {
    let planar_ok = PlanarPre::applicable(sys);
    let blocks = split_blocks(sys, Some(t0));
    match m {
        PreMethod::Auto if blocks.as_ref().is_some_and(|b| b.len() > 1) => Ok(PreMethod::Product),
        PreMethod::Auto if planar_ok => Ok(PreMethod::Planar),
        PreMethod::Auto => Ok(PreMethod::Lifted),
        PreMethod::Planar if !planar_ok => Err(EngineError::InvalidSetting {
            what: "family.method = planar needs n = 2, invertible A and a box U; n",
            value: sys.n() as f64,
            reason: "not applicable",
        }),
        PreMethod::Product if !blocks.as_ref().is_some_and(|b| b.len() > 1) => {
            Err(EngineError::InvalidSetting {
                what: "family.method = product: the system does not split into blocks; n",
                value: sys.n() as f64,
                reason: "not applicable",
            })
        }
        other => Ok(other),
    }
}

/// One step `Tˡ⁻¹ ↦ (T̃ˡ⁻¹, Tˡ)`.
trait PreStep {
    fn step(&mut self, prev: &HPolytope, l: usize) -> Result<(HPolytope, HPolytope)>;
    /// The exact polygon of the last `Tˡ`, when the step computed one (2-D).
    fn last_polygon(&mut self) -> Option<ConvexPolygon> {
        None
    }
}

/// The general lifted-projection path.
struct LiftedStep {
    sys: LtiSystem,
    tol: Tolerance,
}

impl PreStep for LiftedStep {
    fn step(&mut self, prev: &HPolytope, _l: usize) -> Result<(HPolytope, HPolytope)> {
        let tilde = shrink(prev, &self.sys)?;
        Ok((tilde.clone(), pre_lifted(&self.sys, &tilde, &self.tol)?))
    }
}

/// `T ⊖ D`, minimised; an empty result is an error naming the set.
fn shrink(prev: &HPolytope, sys: &LtiSystem) -> Result<HPolytope> {
    let t = prev.pontryagin_difference(sys.disturbance())?;
    match t.minimized() {
        Ok(m) => Ok(m),
        Err(stmpc_geometry::GeometryError::EmptySet { .. })
        | Err(stmpc_geometry::GeometryError::Flat { .. }) => Err(EngineError::NoInvariantSet {
            region: "Tˡ⁻¹ ⊖ D",
            explanation: "the disturbance set does not fit inside the previous set".into(),
        }),
        Err(e) => Err(e.into()),
    }
}

/// `{x ∈ X : ∃u ∈ U, Ax + Bu ∈ S}` by lifted Fourier–Motzkin projection.
pub fn pre_lifted(sys: &LtiSystem, s: &HPolytope, tol: &Tolerance) -> Result<HPolytope> {
    let (n, m) = (sys.n(), sys.m());
    let (a, b) = (sys.a(), sys.b());
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut rhs = Vec::new();
    for (h, g) in s.halfspaces() {
        let mut r: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| h[i] * a[(i, j)]).sum())
            .collect();
        r.extend((0..m).map(|j| (0..n).map(|i| h[i] * b[(i, j)]).sum::<f64>()));
        rows.push(r);
        rhs.push(g);
    }
    for (f, g) in sys.u_set().halfspaces() {
        let mut r = vec![0.0; n];
        r.extend_from_slice(f);
        rows.push(r);
        rhs.push(g);
    }
    for (f, g) in sys.x_set().halfspaces() {
        let mut r = f.to_vec();
        r.extend(std::iter::repeat_n(0.0, m));
        rows.push(r);
        rhs.push(g);
    }
    let lifted = HPolytope::from_halfspaces(&rows, &rhs)?;
    let keep: Vec<usize> = (0..n).collect();
    Ok(stmpc_geometry::ops::projection::project_fourier_motzkin(
        &lifted, &keep, tol,
    )?)
}

/// The exact 2-D path, reusable across steps: build once with [`PlanarPre::new`], then
/// call [`PlanarPre::step_polygon`] (or [`one_step`]) for each target.
pub struct PlanarPre {
    sys: LtiSystem,
    a_inv: [[f64; 2]; 2],
    bu_center: [f64; 2],
    bu_gens: Vec<[f64; 2]>,
    x_rows: Vec<([f64; 2], f64)>,
    tol: Tolerance,
    last: Option<ConvexPolygon>,
}

impl PlanarPre {
    /// `n = 2`, `A` invertible and `U` a box.
    pub fn applicable(sys: &LtiSystem) -> bool {
        let a = sys.a();
        sys.n() == 2
            && (a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]).abs() > 1e-12
            && sys
                .u_set()
                .bounding_box()
                .is_ok_and(|bb| sys.u_set().contains_set(&bb).unwrap_or(false))
    }

    /// Precomputes `A⁻¹`, `−BU` and the rows of `X`.
    ///
    /// # Errors
    /// When `U` has no bounding box (empty or unbounded).
    pub fn new(sys: &LtiSystem, tol: &Tolerance) -> Result<Self> {
        let a = sys.a();
        let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
        let a_inv = [
            [a[(1, 1)] / det, -a[(0, 1)] / det],
            [-a[(1, 0)] / det, a[(0, 0)] / det],
        ];
        let ub = sys.u_set().bounding_box()?;
        let (c, r) = (ub.center(), ub.radii());
        let b = sys.b();
        // −B U = −B c + Σ [−rⱼ bⱼ, rⱼ bⱼ]
        let bu_center = [
            -(0..sys.m()).map(|j| b[(0, j)] * c[j]).sum::<f64>(),
            -(0..sys.m()).map(|j| b[(1, j)] * c[j]).sum::<f64>(),
        ];
        let bu_gens = (0..sys.m())
            .map(|j| [b[(0, j)] * r[j], b[(1, j)] * r[j]])
            .collect();
        let x_rows = sys
            .x_set()
            .halfspaces()
            .map(|(a, b)| ([a[0], a[1]], b))
            .collect();
        Ok(PlanarPre {
            sys: sys.clone(),
            a_inv,
            bu_center,
            bu_gens,
            x_rows,
            tol: *tol,
            last: None,
        })
    }

    /// `A⁻¹(S ⊕ (−BU)) ∩ X` for a polygon `S`.
    fn pre(&self, s: &ConvexPolygon) -> Result<ConvexPolygon> {
        let flat = || {
            EngineError::Geometry(stmpc_geometry::GeometryError::Flat {
                what: "one-step set",
                radius: 0.0,
            })
        };
        let sum = s
            .minkowski_sum_zonotope(self.bu_center, &self.bu_gens, &self.tol)
            .ok_or_else(flat)?;
        let mut p = sum.mapped(self.a_inv, [0.0, 0.0]).ok_or_else(flat)?;
        for (a, b) in &self.x_rows {
            p = p.into_clipped(*a, *b, &self.tol).ok_or_else(flat)?;
        }
        Ok(p)
    }
}

impl PlanarPre {
    /// `(T ⊖ D, Pre(T ⊖ D) ∩ X)` for a 2-D `T`, the second as its exact polygon.
    ///
    /// # Errors
    /// An empty or flat `T ⊖ D` or result.
    pub fn step_polygon(&self, prev: &HPolytope) -> Result<(HPolytope, ConvexPolygon)> {
        let poly = match planar::pontryagin_polygon(prev, self.sys.disturbance(), &self.tol) {
            Ok((poly, _)) => poly,
            Err(stmpc_geometry::GeometryError::EmptySet { .. })
            | Err(stmpc_geometry::GeometryError::Flat { .. }) => {
                return Err(EngineError::NoInvariantSet {
                    region: "Tˡ⁻¹ ⊖ D",
                    explanation: "the disturbance set does not fit inside the previous set".into(),
                })
            }
            Err(e) => return Err(e.into()),
        };
        let tilde = planar::hpolytope_of(&poly);
        Ok((tilde, self.pre(&poly)?))
    }
}

impl PreStep for PlanarPre {
    fn step(&mut self, prev: &HPolytope, _l: usize) -> Result<(HPolytope, HPolytope)> {
        let (tilde, next) = self.step_polygon(prev)?;
        let h = planar::hpolytope_of(&next);
        self.last = Some(next);
        Ok((tilde, h))
    }
    fn last_polygon(&mut self) -> Option<ConvexPolygon> {
        self.last.take()
    }
}

/// The product path: one stepper per block, sets recombined in the original order.
struct ProductStep {
    blocks: Blocks,
    steppers: Vec<Box<dyn PreStep>>,
    current: Vec<HPolytope>,
}

impl ProductStep {
    fn new(sys: &LtiSystem, t0: &HPolytope, settings: &FamilySettings) -> Result<Self> {
        let blocks = split_blocks(sys, Some(t0)).ok_or(EngineError::InvalidSetting {
            what: "product path: system does not split; n",
            value: sys.n() as f64,
            reason: "not applicable",
        })?;
        let mut steppers: Vec<Box<dyn PreStep>> = Vec::new();
        let mut current = Vec::new();
        for k in 0..blocks.len() {
            let sub = blocks.subsystem(sys, k)?;
            current.push(blocks.restrict(t0, k)?);
            steppers.push(if PlanarPre::applicable(&sub) {
                Box::new(PlanarPre::new(&sub, &settings.tol)?)
            } else {
                Box::new(LiftedStep {
                    sys: sub,
                    tol: settings.tol,
                })
            });
        }
        Ok(ProductStep {
            blocks,
            steppers,
            current,
        })
    }
}

impl PreStep for ProductStep {
    fn step(&mut self, _prev: &HPolytope, l: usize) -> Result<(HPolytope, HPolytope)> {
        let mut tildes = Vec::with_capacity(self.steppers.len());
        let mut nexts = Vec::with_capacity(self.steppers.len());
        for (st, cur) in self.steppers.iter_mut().zip(&self.current) {
            let (t, n) = st.step(cur, l)?;
            tildes.push(t);
            nexts.push(n);
        }
        let tilde = self.blocks.combine(&tildes)?;
        let next = self.blocks.combine(&nexts)?;
        self.current = nexts;
        Ok((tilde, next))
    }
}
