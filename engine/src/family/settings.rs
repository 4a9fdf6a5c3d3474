//! The family's settings: the stopping criteria, the `Pre` path and the numerical
//! context.

use crate::{EngineError, Result};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::{Duration, Instant};
use stmpc_geometry::{Deadline, Numerics, StopCheck, Support};

/// What a long stage of the recursion is doing, for progress displays
/// ([`FamilySettings::on_stage`]): reported between the parts of a step (the Pontryagin
/// difference, the segment sums, each cut by a row of `X`, the redundancy removal, the
/// inner approximation, the volume estimate), so that no stage is silent for long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageProgress {
    /// The index `l` of the set being computed.
    pub index: usize,
    /// The stage, in words (`"Tˡ⁻¹ ⊖ D"`, `"∩ X"`, `"inner approximation"`, …).
    pub stage: &'static str,
    /// Parts of the stage done.
    pub done: usize,
    /// Parts in all (`0` when not known in advance).
    pub total: usize,
}

/// A callback receiving [`StageProgress`] reports (called from worker threads).
pub type StageHook = Arc<dyn Fn(&StageProgress) + Send + Sync>;

/// Which exact `Pre` path to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PreMethod {
    /// Product if the system splits, else planar if possible, else Minkowski if `A` is
    /// invertible and `U` a box, else lifted.
    #[default]
    Auto,
    /// The 2-D path (refused if not applicable).
    Planar,
    /// The n-D inverse-map path on double descriptions (refused unless `A` is
    /// invertible and `U` a box).
    Minkowski,
    /// The lifted projection (always applicable).
    Lifted,
    /// The product of block families (refused if the system does not split).
    Product,
}

/// How a set over the facet budget ([`FamilySettings::facet_budget`]) is replaced by an
/// inner approximation `Qˡ ⊆ Tˡ` ([`InnerApproximation`](super::InnerApproximation)).
/// Either way every point of `Qˡ` reaches `T̃ˡ⁻¹` with some `u ∈ U`, so the index
/// `min{l : x ∈ Qˡ}` drops by at least one per step and `T⁰` is reached within `N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InnerMode {
    /// `Qˡ = conv(S)`, `S ⊆ vert(Tˡ)` grown from the centre of `Tˡ`, farthest vertex
    /// first: the whole budget goes to `Tˡ`'s own shape. `Qˡ` need not contain `Qˡ⁻¹`,
    /// so the family need not be nested ([`Family::nested`](super::Family::nested) says
    /// whether it is; the on-line index then scans the sets in order). The recursion
    /// stops with [`FamilyStatus::Budget`](super::FamilyStatus::Budget) when a set no
    /// longer reaches outside its predecessor.
    #[default]
    Free,
    /// `Qˡ ⊇ Qˡ⁻¹`, the hull of `Qˡ⁻¹` and vertices of `Tˡ`, each of its vertices proved
    /// by an LP to reach `T̃ˡ⁻¹` (the `inner` module docs): the family stays nested (the
    /// on-line index is a binary search), but each set must keep its predecessor's
    /// facets within the budget, so the layers are thin and growth stops early once the
    /// predecessor fills the budget.
    Nested,
}

impl InnerMode {
    /// `Nested`: what a stored family record without the field was computed with.
    pub fn is_nested(&self) -> bool {
        *self == InnerMode::Nested
    }
}

/// Stopping criteria and options for [`controllable_family`](super::controllable_family).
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
    /// Complexity control (`None`, the default: every set exact). A set `Tˡ` with more
    /// facets than this, or more vertices than [`FamilySettings::vertex_budget`], is
    /// replaced by a certified inner approximation
    /// ([`InnerApproximation`](super::InnerApproximation)) with at most this many facets
    /// (with [`InnerMode::Nested`], or as many as `Tˡ⁻¹` if `T⁰` has more): the hull of
    /// vertices of `Tˡ` (and, nested, of `Tˡ⁻¹`), grown farthest vertex first. Each set stays
    /// robustly one-step controllable into the previous one. When the budget lets the
    /// family grow no further the recursion stops with
    /// [`FamilyStatus::Budget`](super::FamilyStatus::Budget).
    /// At least `2n` (refused otherwise).
    pub facet_budget: Option<usize>,
    /// With a facet budget: a set with more vertices than this is approximated as well,
    /// whatever its facets (the next exact step's cost grows with its vertices: in 6-D a
    /// set of exactly 2,000 facets can carry 14,000). `None`, the default:
    /// [`VERTICES_PER_BUDGET_FACET`](super::VERTICES_PER_BUDGET_FACET) times the facet
    /// budget ([`FamilySettings::vertex_bound`]). The inner approximations themselves are
    /// bounded by facets (they have far fewer vertices: 40–170 in the benchmarks). At
    /// least `n + 1`, and refused without a facet budget.
    pub vertex_budget: Option<usize>,
    /// How a set over the budget is approximated from inside ([`InnerMode`]; default
    /// [`InnerMode::Free`]).
    pub inner: InnerMode,
    /// Uniform samples of the Monte-Carlo volume ratio of an inner approximation in
    /// `n ≥ 3` (default 20,000; `n = 2` uses exact areas).
    pub volume_samples: usize,
    /// Wall-time budget in seconds (`None`: none), counted from
    /// [`FamilySettings::budget_from`]. Checked before every step, inside the n-D steps
    /// between their parts, and during inner approximations; when it runs out, the
    /// recursion stops with [`FamilyStatus::Budget`](super::FamilyStatus::Budget) and
    /// keeps every set computed so far. (A budget too large for the clock, such as
    /// `1e308`, never runs out.)
    pub time_budget_s: Option<f64>,
    /// The instant [`FamilySettings::time_budget_s`] counts from (`None`: the start of
    /// the recursion). [`crate::design::Design::prepare`] sets it to its own start, so
    /// that the terminal set and the family share one budget.
    pub budget_from: Option<Instant>,
    /// A stop request (a cancel flag, a pending Ctrl-C; `None`: none), polled with the
    /// time budget wherever it is checked, inside the terminal set's computation as well
    /// ([`crate::design::Design::prepare`]). When it returns `true` the recursion stops
    /// with [`FamilyStatus::Interrupted`](super::FamilyStatus::Interrupted) and keeps
    /// every set computed so far.
    pub stop: Option<StopCheck>,
    /// Progress within each step ([`StageProgress`]; `None`: no reports).
    pub on_stage: Option<StageHook>,
    /// Which `Pre` path.
    pub method: PreMethod,
    /// A safety margin `δ ≥ 0` (default 0): the design ([`crate::design::Design`])
    /// computes `T⁰` and the family against `D ⊕ [−δ, δ]ⁿ` and `U ⊖ [−δ, δ]ᵐ` while the
    /// controller and the stored file keep the true `D` and `U`. Every target then holds
    /// `A x + B u ⊕ D` with room `δ·‖aᵢ‖₁` in each row, and every input bound room
    /// `δ·‖fᵢ‖₁`, so that the exact
    /// certificate ([`crate::certify::Method::Exact`]) proves the family with zero
    /// tolerance against the true `D`, and the on-line QP's own tolerance is covered.
    /// Finite and `≥ 0` (refused otherwise), and below half of the smallest width of `X`
    /// and of `U` (refused by the design); a margin too large for the constraints leaves
    /// no terminal set, and the design fails there.
    pub disturbance_margin: f64,
    /// The numerical context (tolerance policy, LP backend, threads); the computed
    /// [`Family`](super::Family) keeps it, and the controller built from the family uses
    /// it.
    pub numerics: Numerics,
}

impl Default for FamilySettings {
    fn default() -> Self {
        FamilySettings {
            max_sets: 1000,
            contains_points: Vec::new(),
            contains_sets: Vec::new(),
            facet_cap: 10_000,
            facet_budget: None,
            vertex_budget: None,
            inner: InnerMode::Free,
            volume_samples: 20_000,
            time_budget_s: None,
            budget_from: None,
            stop: None,
            on_stage: None,
            method: PreMethod::Auto,
            disturbance_margin: 0.0,
            numerics: Numerics::default(),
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
            .field("facet_budget", &self.facet_budget)
            .field("vertex_budget", &self.vertex_budget)
            .field("inner", &self.inner)
            .field("volume_samples", &self.volume_samples)
            .field("time_budget_s", &self.time_budget_s)
            .field("budget_from", &self.budget_from)
            .field("stop", &self.stop.is_some())
            .field("on_stage", &self.on_stage.is_some())
            .field("method", &self.method)
            .field("disturbance_margin", &self.disturbance_margin)
            .field("numerics", &self.numerics)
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

    /// The vertex count above which a set is approximated under the facet budget:
    /// [`FamilySettings::vertex_budget`], or
    /// [`VERTICES_PER_BUDGET_FACET`](super::VERTICES_PER_BUDGET_FACET) times the facet
    /// budget; `None` without a facet budget.
    ///
    /// ```
    /// use stmpc_engine::family::FamilySettings;
    /// let mut s = FamilySettings { facet_budget: Some(500), ..FamilySettings::fixed(30) };
    /// assert_eq!(s.vertex_bound(), Some(2500));
    /// s.vertex_budget = Some(800);
    /// assert_eq!(s.vertex_bound(), Some(800));
    /// ```
    pub fn vertex_bound(&self) -> Option<usize> {
        self.facet_budget.map(|b| {
            self.vertex_budget
                .unwrap_or_else(|| super::VERTICES_PER_BUDGET_FACET.saturating_mul(b))
        })
    }

    /// When a run that started at `start` must stop: [`FamilySettings::time_budget_s`]
    /// after [`FamilySettings::budget_from`] (or `start`), and whenever
    /// [`FamilySettings::stop`] says so. A budget whose end the clock cannot represent
    /// has no instant.
    ///
    /// ```
    /// use stmpc_engine::family::FamilySettings;
    /// let now = std::time::Instant::now();
    /// let s = FamilySettings { time_budget_s: Some(1e308), ..FamilySettings::fixed(3) };
    /// assert_eq!(s.deadline(now).instant(), None);
    /// let s = FamilySettings { time_budget_s: Some(2.0), ..s };
    /// assert_eq!(s.deadline(now).instant(), Some(now + std::time::Duration::from_secs(2)));
    /// ```
    pub fn deadline(&self, start: Instant) -> Deadline {
        let from = self.budget_from.unwrap_or(start);
        let at = self
            .time_budget_s
            .and_then(|t| Duration::try_from_secs_f64(t).ok())
            .and_then(|d| from.checked_add(d));
        Deadline::from(at).with_stop(self.stop.clone())
    }

    /// Validates the settings.
    ///
    /// # Errors
    /// [`EngineError::InvalidCount`] for `max_sets = 0`, `facet_cap < 3`, a facet budget
    /// below 3 or `volume_samples = 0`, a geometry error for an invalid [`Numerics`],
    /// [`EngineError::InvalidSetting`] for a non-finite target point or a time budget that
    /// is not positive. (The budget's lower bound `2n` needs the system:
    /// [`FamilySettings::validate_for`].)
    pub fn validate(&self) -> Result<()> {
        if self.max_sets == 0 {
            return Err(EngineError::InvalidCount {
                what: "family.max_sets",
                value: 0,
                reason: "must be ≥ 1",
            });
        }
        if self.facet_cap < 3 {
            return Err(EngineError::InvalidCount {
                what: "family.facet_cap",
                value: self.facet_cap,
                reason: "must be ≥ 3",
            });
        }
        if let Some(b) = self.facet_budget.filter(|&b| b < 3) {
            return Err(EngineError::InvalidCount {
                what: "family.facet_budget",
                value: b,
                reason: "must be ≥ 2n (a polytope in n dimensions has at least n + 1 facets; the budget keeps room for a box's 2n)",
            });
        }
        if let Some(v) = self.vertex_budget {
            if self.facet_budget.is_none() {
                return Err(EngineError::InvalidCount {
                    what: "family.vertex_budget",
                    value: v,
                    reason: "needs family.facet_budget (the inner approximations that replace a set over the vertex budget are bounded by facets)",
                });
            }
            if v < 2 {
                return Err(EngineError::InvalidCount {
                    what: "family.vertex_budget",
                    value: v,
                    reason:
                        "must be ≥ n + 1 (a polytope in n dimensions has at least n + 1 vertices)",
                });
            }
        }
        if self.volume_samples == 0 {
            return Err(EngineError::InvalidCount {
                what: "family.volume_samples",
                value: 0,
                reason: "must be ≥ 1",
            });
        }
        if let Some(t) = self.time_budget_s.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(EngineError::InvalidSetting {
                what: "family.time_budget_s",
                value: t,
                reason: "must be a positive number of seconds",
            });
        }
        let delta = self.disturbance_margin;
        if !(delta.is_finite() && delta >= 0.0) {
            return Err(EngineError::InvalidSetting {
                what: "family.disturbance_margin",
                value: delta,
                reason: "must be a finite number ≥ 0 (state units)",
            });
        }
        self.numerics.validate()?;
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

impl FamilySettings {
    /// The containment targets are in `n` dimensions: every point of
    /// [`FamilySettings::contains_points`] has `n` coordinates and every set of
    /// [`FamilySettings::contains_sets`] is in `n` dimensions.
    ///
    /// # Errors
    /// [`EngineError::Dimension`] naming the target list (the first wrong entry's
    /// dimension is `found`).
    pub fn check_dimensions(&self, n: usize) -> Result<()> {
        use crate::error::check_dimension;
        for p in &self.contains_points {
            check_dimension("family.contains_points entry", n, p.len())?;
        }
        for s in &self.contains_sets {
            check_dimension("family.contains_sets entry", n, s.dim())?;
        }
        Ok(())
    }

    /// [`FamilySettings::validate`], [`FamilySettings::check_dimensions`], a facet budget of at least `2n` and a vertex budget
    /// of at least `n + 1` for a system of `n` states.
    ///
    /// # Errors
    /// As [`FamilySettings::validate`], and [`EngineError::InvalidCount`] naming
    /// `family.facet_budget` for a budget below `2n` or `family.vertex_budget` for one
    /// below `n + 1`.
    pub fn validate_for(&self, n: usize) -> Result<()> {
        self.validate()?;
        self.check_dimensions(n)?;
        if let Some(b) = self.facet_budget.filter(|&b| b < 2 * n) {
            return Err(EngineError::InvalidCount {
                what: "family.facet_budget",
                value: b,
                reason: "must be ≥ 2n (a polytope in n dimensions has at least n + 1 facets; the budget keeps room for a box's 2n)",
            });
        }
        if let Some(v) = self.vertex_budget.filter(|&v| v < n + 1) {
            return Err(EngineError::InvalidCount {
                what: "family.vertex_budget",
                value: v,
                reason: "must be ≥ n + 1 (a polytope in n dimensions has at least n + 1 vertices)",
            });
        }
        Ok(())
    }
}
