//! The family of robust one-step controllable sets (Step 3 of the off-line phase).
//!
//! Recursion (10)/(55):
//!
//! ```text
//! Tˡ = {x ∈ X : ∃u ∈ U, A x + B u ∈ T̃ˡ⁻¹},     T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D
//! ```
//!
//! Each step is one Pontryagin difference (exact, inner by the tolerance) and one
//! `Pre`, computed by one of three exact paths ([`PreMethod`]), one file each:
//!
//! * **Planar** (`planar.rs`, `n = 2`, `A` invertible, `U` a box):
//!   `Pre(S) ∩ X = A⁻¹(S ⊕ (−B U)) ∩ X`, with `−BU` a 2-D zonotope; one half-plane
//!   intersection, one `O(V)` edge merge, one linear map and one clip per row of `X`
//!   ([`PlanarPre`]).
//! * **Lifted** (`lifted.rs`, any `n`): the projection onto `x` of
//!   `{(x, u) : H(Ax + Bu) ≤ g̃, u ∈ U, x ∈ X}` by Fourier–Motzkin with redundancy
//!   removal after each eliminated input ([`pre_lifted`]).
//! * **Minkowski** (`minkowski.rs`, any `n`, `A` invertible, `U` a box): the same
//!   identity on polytopes kept in both representations: segment sums by the ridge
//!   formula, the preimage under `A`, double-description cuts for `∩ X` and `⊖ D`, and
//!   redundancy removal from the incidence — no projection and no LP.
//! * **Product** (`product.rs`): when `A`, `B`, `X`, `U`, `D` and `T⁰` split into
//!   independent coordinate blocks (see [`crate::blocks`]), the family is the Cartesian
//!   product of the blocks' families, each computed by the planar or lifted path.
//!
//! The driver (`driver.rs`, [`controllable_family`], [`one_step`]) runs the recursion.
//! It stops ([`FamilyStatus`], never an error) at a fixed `N`, when `Tᴺ` contains given
//! points or a given [`Support`](stmpc_geometry::Support) set (e.g. `B_δ ⊕ T⁰`, eq.
//! (60)), at convergence (`Tˡ = Tˡ⁻¹`: the maximal robust controllable set), at a facet
//! cap, or when a step fails ([`FamilyFailure`]) — in which case every set computed so
//! far is kept. An exact set that does not contain its predecessor stops the recursion
//! with [`FamilyStatus::NotNested`], which is an error status: such a family is never
//! reported as converged. (After a free inner approximation, [`InnerMode::Free`], the
//! sets need not be nested: [`Family::nested`] says whether they are, and the on-line
//! index scans them in order.)
//!
//! Complexity control (`inner.rs`): under a facet budget
//! ([`FamilySettings::facet_budget`]) a set with too many facets is replaced by a
//! certified inner approximation ([`InnerApproximation`], recorded in [`Family::inner`]
//! with its volume ratio); a wall-time budget ([`FamilySettings::time_budget_s`]) stops
//! the recursion between or inside steps with [`FamilyStatus::Budget`], keeping every
//! set; the [`Progress`] given to [`controllable_family`] hears of every set and, if it
//! wants, of the parts of each step ([`StageProgress`]).
//!
//! The settings' [`Numerics`] (tolerance, LP backend, threads) is used throughout and
//! kept in the [`Family`].

mod driver;
mod inner;
mod lifted;
mod minkowski;
mod planar;
mod product;
mod settings;
mod status;

pub use crate::progress::{Progress, StageProgress};
pub use driver::{
    controllable_family, controllable_family_resumed, one_step, FamilyPrefix,
    VERTICES_PER_BUDGET_FACET,
};
pub use inner::{InnerApproximation, Reference, VolumeEstimate};
pub use lifted::pre_lifted;
pub use planar::PlanarPre;
pub use settings::{check_time_budget, FamilySettings, InnerMode, PreMethod, MAX_VOLUME_SAMPLES};
pub use status::{Budget, FamilyFailure, FamilyStatus};

use crate::Result;
use serde::{Deserialize, Serialize};
use stmpc_geometry::planar::ConvexPolygon;
use stmpc_geometry::{HPolytope, Numerics, Tolerance};

/// Progress report passed to the callback after each set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FamilyProgress<'a> {
    /// Index `l` just computed.
    pub index: usize,
    /// `Tˡ` itself (for checkpointing: write it out as soon as it exists).
    pub set: &'a HPolytope,
    /// `T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D`.
    pub target: &'a HPolytope,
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
    /// The targets of the online QP, `T̃⁰, …, T̃ᴺ⁻¹` (`T̃ˡ = Tˡ ⊖ D`; stored as `targets`,
    /// read also under its former name `tilde`).
    #[serde(alias = "tilde")]
    pub targets: Vec<HPolytope>,
    /// Why the recursion stopped.
    pub status: FamilyStatus,
    /// `Tˡ⁻¹ ⊆ Tˡ` verified for every `l` (always for an exact family; a family with
    /// free inner approximations, [`InnerMode::Free`], need not be nested, and its
    /// on-line index is then the first set holding the state, by a scan).
    pub nested: bool,
    /// The `Pre` path used.
    pub method: PreMethod,
    /// Seconds spent on each set (`seconds[0]` is 0 for `T⁰`).
    pub seconds: Vec<f64>,
    /// The numerical context the family was computed with (files written before it was
    /// recorded load with the default, which is what they were computed with).
    #[serde(default)]
    pub numerics: Numerics,
    /// The first index computed by the lifted path after the Minkowski path handed over
    /// to it (its double description lost track of a facet, see
    /// [`stmpc_geometry::GeometryError::IncidenceLost`]); `None` when it did not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lifted_from: Option<usize>,
    /// The sets replaced by inner approximations under a facet budget
    /// ([`FamilySettings::facet_budget`]), in increasing index; empty when every set is
    /// exact (and in files written before budgets existed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inner: Vec<InnerApproximation>,
}

impl Family {
    /// `N`, the largest index: the family holds `N + 1` sets, `T⁰ … Tᴺ`.
    pub fn last_index(&self) -> usize {
        self.sets.len() - 1
    }

    /// The former name of [`Family::last_index`] (it is not the number of sets).
    #[deprecated(
        since = "0.1.0",
        note = "use `last_index()` (N) or `sets.len()` (N + 1)"
    )]
    pub fn n(&self) -> usize {
        self.last_index()
    }

    /// The tolerance policy the family was computed with.
    pub fn tolerance(&self) -> &Tolerance {
        &self.numerics.tol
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
            targets: self
                .targets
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

/// One step `Tˡ⁻¹ ↦ (T̃ˡ⁻¹, Tˡ)` of a `Pre` path.
trait PreStep: Send {
    fn step(&mut self, prev: &HPolytope, l: usize) -> Result<(HPolytope, HPolytope)>;
    /// The exact shape of the last `Tˡ`, when the step computed one.
    fn last_shape(&mut self) -> Option<Shape> {
        None
    }
    /// The index from which the step handed over to the lifted path, if it did.
    fn lifted_from(&self) -> Option<usize> {
        None
    }
    /// Progress reports and the wall-time deadline for the parts of each step.
    fn set_hooks(&mut self, _hooks: StepHooks) {}
    /// The last step stopped at the deadline or on the stop request of [`StepHooks`] (its
    /// error is then not a failure of the step).
    fn out_of_time(&self) -> bool {
        false
    }
    /// From now on the sets are candidates for a free inner approximation, whose
    /// guarantee is proved by LPs afterwards: a step may skip what makes its result
    /// minimal (its rows stay valid rows of the exact set, some of them redundant; its
    /// vertices are candidates, as accurate as the double description keeps them).
    fn set_candidates_only(&mut self) {}
    /// Whether the steps are in candidates-only mode ([`PreStep::set_candidates_only`]
    /// honoured).
    fn candidates_only(&self) -> bool {
        false
    }
    /// Both representations of the set that the next step starts from, when the
    /// driver replaced the step's own result by it (an inner approximation).
    fn reuse(&mut self, _set: &HPolytope, _dd: stmpc_geometry::DdPolytope) {}
}

/// What a step reports to, and when it must stop ([`PreStep::set_hooks`]): the time
/// budget's instant and the stop request of the settings
/// ([`FamilySettings::deadline`]).
#[derive(Clone, Default)]
struct StepHooks {
    on_stage: Option<crate::progress::StageHook>,
    deadline: stmpc_geometry::Deadline,
}

impl StepHooks {
    fn tick(&self, index: usize, stage: &'static str, done: usize, total: usize) {
        if let Some(f) = &self.on_stage {
            f(&StageProgress {
                index,
                stage,
                done,
                total,
            });
        }
    }

    /// The time budget ran out or a stop was requested.
    fn expired(&self) -> bool {
        self.deadline.passed()
    }
}

/// The exact shape of a computed set, for containment tests without LPs.
enum Shape {
    /// The exact polygon (2-D).
    Polygon(ConvexPolygon),
    /// The vertices (any `n`).
    Vertices(Vec<Vec<f64>>),
}

impl Shape {
    /// `≤ 0` iff the shape lies in `outer` (the largest row violation over the shape); a
    /// polygon by one walk when `outer`'s rows are in angle order, or with `reference` by
    /// the general [`polygon_margin`](stmpc_geometry::ops::containment::polygon_margin).
    fn margin(&self, outer: &HPolytope, reference: bool) -> f64 {
        match self {
            Shape::Polygon(p) if reference => {
                stmpc_geometry::ops::containment::polygon_margin(p, outer)
            }
            Shape::Polygon(p) => stmpc_geometry::ops::containment::polygon_margin_sorted(p, outer),
            Shape::Vertices(v) => {
                stmpc_geometry::ops::containment::points_margin(&v.concat(), outer)
            }
        }
    }

    /// Whether [`Shape::margin`] exceeds `threshold` (the vertex scan stops at the first
    /// vertex that does).
    fn exceeds(&self, outer: &HPolytope, threshold: f64, reference: bool) -> bool {
        match self {
            Shape::Polygon(_) if reference => self.margin(outer, reference) > threshold,
            Shape::Polygon(p) => {
                stmpc_geometry::ops::containment::polygon_margin_exceeds(p, outer, threshold)
            }
            Shape::Vertices(v) => {
                stmpc_geometry::ops::containment::points_exceed(&v.concat(), outer, threshold)
            }
        }
    }
}
