//! The family's settings: the stopping criteria, the `Pre` path and the numerical
//! context.

use crate::{EngineError, Result};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::{Duration, Instant};
use stmpc_geometry::{Deadline, Numerics, StopCheck, Support};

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
///
/// The one type of the family's settings: a scenario's `[family]` table, the `family`
/// object of a stored design ([`crate::design::DesignSettings`]), the service's request
/// body and the Python keywords are all this type through serde (unknown keys refused,
/// every key optional with the default of [`FamilySettings::default`]). The hooks
/// ([`FamilySettings::contains_sets`], [`FamilySettings::budget_from`],
/// [`FamilySettings::stop`]) are not data and are skipped.
/// Every rule on the values is checked once, by [`FamilySettings::validate_for`].
///
/// ```
/// use stmpc_engine::family::{FamilySettings, InnerMode};
/// let s: FamilySettings = serde_json::from_str(r#"{"max_sets": 30, "facet_budget": 500}"#)?;
/// assert_eq!((s.max_sets, s.facet_budget, s.inner), (30, Some(500), InnerMode::Free));
/// assert!(serde_json::from_str::<FamilySettings>(r#"{"max_set": 30}"#).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
// The serialised fields keep this order: a stored design's hash part `design_settings`
// is its JSON text.
#[derive(Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FamilySettings {
    /// Largest index `N` computed (the fixed-`N` criterion when nothing else is given).
    pub max_sets: usize,
    /// Stop as soon as `Tᴺ` contains all these points.
    pub contains_points: Vec<Vec<f64>>,
    /// Stop as soon as `Tᴺ` contains all these sets (support-function containment; not
    /// data: skipped by serde, counted in a stored design).
    #[serde(skip)]
    pub contains_sets: Vec<Arc<dyn Support + Send + Sync>>,
    /// Stop when a set has more facets than this.
    pub facet_cap: usize,
    /// Which `Pre` path.
    pub method: PreMethod,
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
    #[serde(skip_serializing_if = "Option::is_none")]
    pub facet_budget: Option<usize>,
    /// With a facet budget: a set with more vertices than this is approximated as well,
    /// whatever its facets (the next exact step's cost grows with its vertices: in 6-D a
    /// set of exactly 2,000 facets can carry 14,000). `None`, the default:
    /// [`VERTICES_PER_BUDGET_FACET`](super::VERTICES_PER_BUDGET_FACET) times the facet
    /// budget ([`FamilySettings::vertex_bound`]). The inner approximations themselves are
    /// bounded by facets (they have far fewer vertices: 40–170 in the benchmarks). At
    /// least `n + 1`, and refused without a facet budget.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vertex_budget: Option<usize>,
    /// How a set over the budget is approximated from inside ([`InnerMode`]; default
    /// [`InnerMode::Free`]).
    pub inner: InnerMode,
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
    #[serde(skip_serializing_if = "is_zero")]
    pub disturbance_margin: f64,
    /// Uniform samples of the Monte-Carlo volume ratio of an inner approximation in
    /// `n ≥ 3` (default 20,000, at most [`MAX_VOLUME_SAMPLES`]; `n = 2` uses exact areas).
    #[serde(skip_serializing_if = "is_default_volume_samples")]
    pub volume_samples: usize,
    /// Wall-time budget in seconds (`None`: none), counted from
    /// [`FamilySettings::budget_from`]. Checked before every step, inside the n-D steps
    /// between their parts, and during inner approximations; when it runs out, the
    /// recursion stops with [`FamilyStatus::Budget`](super::FamilyStatus::Budget) and
    /// keeps every set computed so far. (A budget too large for the clock, such as
    /// `1e308`, never runs out.)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_budget_s: Option<f64>,
    /// The instant [`FamilySettings::time_budget_s`] counts from (`None`: the start of
    /// the recursion). [`crate::design::Design::prepare`] sets it to its own start, so
    /// that the terminal set and the family share one budget.
    #[serde(skip)]
    pub budget_from: Option<Instant>,
    /// A stop request (a cancel flag, a pending Ctrl-C; `None`: none), polled with the
    /// time budget wherever it is checked, inside the terminal set's computation as well
    /// ([`crate::design::Design::prepare`]). When it returns `true` the recursion stops
    /// with [`FamilyStatus::Interrupted`](super::FamilyStatus::Interrupted) and keeps
    /// every set computed so far.
    #[serde(skip)]
    pub stop: Option<StopCheck>,
    /// Run the planar path by its reference kernel, the composition of the general
    /// polygon operations (`false`, the default: the fused linear-time kernels of
    /// [`stmpc_geometry::planar::fused`], which give the same sets up to rounding). For
    /// tests and benchmarks of the fused kernels; not data (skipped by serde).
    #[serde(skip)]
    pub planar_reference: bool,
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
            volume_samples: DEFAULT_VOLUME_SAMPLES,
            time_budget_s: None,
            budget_from: None,
            stop: None,
            planar_reference: false,
            method: PreMethod::Auto,
            disturbance_margin: 0.0,
            numerics: Numerics::default(),
        }
    }
}

/// The rule on a wall-time budget ([`FamilySettings::time_budget_s`], and the run limits
/// of the service and of Python that become it): `None`, or a positive, finite number of
/// seconds.
///
/// ```
/// use stmpc_engine::family::check_time_budget;
/// assert!(check_time_budget("t", Some(2.5)).is_ok() && check_time_budget("t", None).is_ok());
/// for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
///     assert!(check_time_budget("t", Some(bad)).is_err());
/// }
/// ```
///
/// # Errors
/// [`EngineError::InvalidSetting`] naming `what`.
pub fn check_time_budget(what: &'static str, seconds: Option<f64>) -> Result<()> {
    match seconds.filter(|t| !(t.is_finite() && *t > 0.0)) {
        Some(t) => Err(EngineError::InvalidSetting {
            what,
            value: t,
            reason: "must be a positive, finite number of seconds",
        }),
        None => Ok(()),
    }
}

/// The largest [`FamilySettings::volume_samples`] accepted (bounds the time of a volume
/// estimate up front).
pub const MAX_VOLUME_SAMPLES: usize = 10_000_000;

/// The default of [`FamilySettings::volume_samples`].
const DEFAULT_VOLUME_SAMPLES: usize = 20_000;

fn is_default_volume_samples(n: &usize) -> bool {
    *n == DEFAULT_VOLUME_SAMPLES
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl FamilySettings {
    /// The data of the settings as JSON (what serde writes: the hooks left out).
    fn data(&self) -> serde_json::Value {
        // plain numbers and strings: serialising cannot fail
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// The data fields as serde writes them, the number of support-function targets, and
/// whether each hook is set.
impl std::fmt::Debug for FamilySettings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FamilySettings")
            .field("data", &self.data())
            .field("contains_sets", &self.contains_sets.len())
            .field("budget_from", &self.budget_from)
            .field("stop", &self.stop.is_some())
            .finish()
    }
}

/// Equal data (as serde writes it) and as many support-function targets; the hooks are
/// not compared.
impl PartialEq for FamilySettings {
    fn eq(&self, other: &Self) -> bool {
        self.contains_sets.len() == other.contains_sets.len() && self.data() == other.data()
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

    /// The rules that do not need the system's dimension: `max_sets ≥ 1`,
    /// `facet_cap ≥ 3`, `1 ≤ volume_samples ≤ 10⁷`, a vertex budget only with a facet budget,
    /// a positive time budget, a finite margin `≥ 0`, finite target points, valid
    /// [`Numerics`]. [`FamilySettings::validate_for`] adds the rules that do.
    ///
    /// # Errors
    /// [`EngineError::InvalidCount`] or [`EngineError::InvalidSetting`] naming the field
    /// (`family.max_sets`, …), a geometry error for an invalid [`Numerics`].
    pub fn validate(&self) -> Result<()> {
        let count = |what, value, ok: bool, reason| {
            if ok {
                Ok(())
            } else {
                Err(EngineError::InvalidCount {
                    what,
                    value,
                    reason,
                })
            }
        };
        count(
            "family.max_sets",
            self.max_sets,
            self.max_sets >= 1,
            "must be ≥ 1",
        )?;
        count(
            "family.facet_cap",
            self.facet_cap,
            self.facet_cap >= 3,
            "must be ≥ 3 (a bounded polygon has at least 3 facets)",
        )?;
        count(
            "family.volume_samples",
            self.volume_samples,
            (1..=MAX_VOLUME_SAMPLES).contains(&self.volume_samples),
            "must lie in 1 ..= 10⁷ (each inner approximation's volume estimate costs a membership test per sample)",
        )?;
        if let (Some(v), None) = (self.vertex_budget, self.facet_budget) {
            return Err(EngineError::InvalidCount {
                what: "family.vertex_budget",
                value: v,
                reason: "needs family.facet_budget (the inner approximations that replace a set over the vertex budget are bounded by facets)",
            });
        }
        check_time_budget("family.time_budget_s", self.time_budget_s)?;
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
            if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                return Err(EngineError::InvalidSetting {
                    what: "family.contains_points entry",
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        Ok(())
    }

    /// [`FamilySettings::validate_for`] with the error at the field's path in the
    /// settings ([`EngineError::Setting`]: `family.max_sets`,
    /// `family.numerics.tol.eps`, `family.contains_points`, …): the one check behind a
    /// scenario's `[family]`, a stored design, a service submission and the Python
    /// keywords.
    ///
    /// ```
    /// use stmpc_engine::family::FamilySettings;
    /// use stmpc_engine::EngineError;
    /// let s = FamilySettings { facet_budget: Some(7), ..FamilySettings::fixed(10) };
    /// let Err(EngineError::Setting { field, error }) = s.check(4) else { panic!() };
    /// assert_eq!(field, "family.facet_budget");
    /// assert!(error.to_string().contains("7 is below 2n = 8"), "{error}");
    /// ```
    ///
    /// # Errors
    /// [`EngineError::Setting`] with the field path and the error.
    pub fn check(&self, n: usize) -> Result<()> {
        // a target point's error names the point
        for (i, p) in self.contains_points.iter().enumerate() {
            let what = "family.contains_points entry";
            let e = if p.len() != n {
                EngineError::Dimension {
                    what,
                    expected: n,
                    found: p.len(),
                }
            } else if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                EngineError::InvalidSetting {
                    what,
                    value: *v,
                    reason: "must be finite",
                }
            } else {
                continue;
            };
            return Err(EngineError::Setting {
                field: format!("family.contains_points[{i}]"),
                error: Box::new(e),
            });
        }
        self.validate_for(n).map_err(|e| {
            let field = match &e {
                EngineError::Geometry(stmpc_geometry::GeometryError::InvalidArgument {
                    what,
                    ..
                }) => match what.strip_prefix("Tolerance.") {
                    Some(t) => format!("family.numerics.tol.{t}"),
                    None => format!(
                        "family.numerics.{}",
                        what.strip_prefix("Numerics.").unwrap_or(what)
                    ),
                },
                e => e
                    .field_name()
                    .map_or("family", |w| w.trim_end_matches(" entry"))
                    .to_string(),
            };
            EngineError::Setting {
                field,
                error: Box::new(e),
            }
        })
    }
}

impl FamilySettings {
    /// The required points and sets are in `n` dimensions: every point of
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
    /// As [`FamilySettings::validate`], and [`EngineError::BelowBound`] naming
    /// `family.facet_budget` for a budget below `2n` or `family.vertex_budget` for one
    /// below `n + 1`.
    pub fn validate_for(&self, n: usize) -> Result<()> {
        self.validate()?;
        self.check_dimensions(n)?;
        let bound = |what, value, least, rule, reason| {
            if value >= least {
                Ok(())
            } else {
                Err(EngineError::BelowBound {
                    what,
                    value,
                    least,
                    rule,
                    reason,
                })
            }
        };
        if let Some(b) = self.facet_budget {
            bound(
                "family.facet_budget",
                b,
                2 * n,
                "2n",
                "a polytope in n dimensions has at least n + 1 facets, and the budget keeps room for a box's 2n",
            )?;
        }
        if let Some(v) = self.vertex_budget {
            bound(
                "family.vertex_budget",
                v,
                n + 1,
                "n + 1",
                "a polytope in n dimensions has at least n + 1 vertices",
            )?;
        }
        Ok(())
    }
}

impl FamilySettings {
    /// The data of these settings, as a stored design records them
    /// ([`crate::design::DesignSettings::family`]): the hooks unset, no support-function
    /// targets (a design counts them) and no time budget (it bounds a run, it does not
    /// choose the design).
    pub fn record(&self) -> FamilySettings {
        FamilySettings {
            contains_sets: Vec::new(),
            time_budget_s: None,
            budget_from: None,
            stop: None,
            ..self.clone()
        }
    }
}
