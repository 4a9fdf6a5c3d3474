//! Why the recursion stopped ([`FamilyStatus`]) and, when a step failed, why
//! ([`FamilyFailure`]).

use crate::EngineError;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Why the recursion stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum FamilyStatus {
    /// `N = max_sets` sets were computed and no point or set was required.
    ReachedN,
    /// `Tᴺ` contains every requested point and set.
    ContainsTarget,
    /// `max_sets` reached without containing the required points and sets.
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
        /// What failed (stored in a family file as its message).
        error: FamilyFailure,
    },
    /// The progress callback or the stop request
    /// ([`FamilySettings::stop`](super::FamilySettings::stop)) asked to stop.
    Interrupted,
    /// A budget of the settings stopped the recursion before `T^index`; every set before
    /// it is kept (the family is a valid, shorter family).
    Budget {
        /// Which budget, with its numbers.
        which: Budget,
        /// The index `l` that was not computed (`N + 1`).
        index: usize,
    },
}

/// The budget that stopped a recursion ([`FamilyStatus::Budget`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Budget {
    /// [`FamilySettings::time_budget_s`](super::FamilySettings::time_budget_s) ran out.
    Time {
        /// The budget (s).
        limit_s: f64,
        /// Seconds spent when the recursion stopped.
        elapsed_s: f64,
    },
    /// [`FamilySettings::facet_budget`](super::FamilySettings::facet_budget): the inner
    /// approximation of the next set could not grow beyond the last set within the
    /// budget (or the product path, whose sets are products, cannot be approximated).
    Facets {
        /// The budget.
        budget: usize,
        /// Facets of the exact next set.
        exact_facets: usize,
        /// Vertices of the exact next set, where they were counted (0 when not: the
        /// lifted and product paths, and family files written before the field).
        #[serde(default)]
        exact_vertices: usize,
        /// The vertex bound in force
        /// ([`FamilySettings::vertex_bound`](super::FamilySettings::vertex_bound)): a
        /// set with more vertices is over the budget whatever its facets (0 in family
        /// files written before the field).
        #[serde(default)]
        vertex_budget: usize,
    },
}

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Budget::Time { limit_s, elapsed_s } => {
                write!(
                    f,
                    "time budget of {limit_s} s ran out ({elapsed_s:.1} s spent)"
                )
            }
            Budget::Facets {
                budget,
                exact_facets,
                exact_vertices,
                vertex_budget,
            } => {
                write!(
                    f,
                    "facet budget {budget}: the exact set has {exact_facets} facets"
                )?;
                if *exact_vertices > 0 {
                    write!(f, " and {exact_vertices} vertices")?;
                }
                if exact_facets <= budget && *vertex_budget > 0 && exact_vertices > vertex_budget {
                    write!(f, " (over the vertex budget {vertex_budget})")?;
                }
                f.write_str(
                    ", and no inner approximation within the budget grows beyond the previous set",
                )
            }
        }
    }
}

/// The status in words, as the command line prints it:
///
/// ```
/// use stmpc_engine::family::{Budget, FamilyStatus};
/// let s = FamilyStatus::Budget {
///     which: Budget::Facets { budget: 50, exact_facets: 16, exact_vertices: 256, vertex_budget: 250 },
///     index: 1,
/// };
/// assert_eq!(
///     s.to_string(),
///     "stopped before T^1: facet budget 50: the exact set has 16 facets and 256 vertices \
///      (over the vertex budget 250), and no inner approximation within the budget grows \
///      beyond the previous set"
/// );
/// assert_eq!(FamilyStatus::ReachedN.to_string(), "reached N");
/// ```
impl std::fmt::Display for FamilyStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FamilyStatus::ReachedN => f.write_str("reached N"),
            FamilyStatus::ContainsTarget => f.write_str("contains the required points"),
            FamilyStatus::TargetNotReached => {
                f.write_str("max_sets reached without containing the required points")
            }
            FamilyStatus::Converged => {
                f.write_str("converged (the maximal robust controllable set)")
            }
            FamilyStatus::FacetCap { facets } => {
                write!(f, "facet cap: the last set has {facets} facets")
            }
            FamilyStatus::NotNested { index, margin } => write!(
                f,
                "not nested: T^{} is not inside T^{index} (margin {margin:.2e})",
                index.saturating_sub(1)
            ),
            FamilyStatus::Failed { index, error } => write!(f, "failed at T^{index}: {error}"),
            FamilyStatus::Interrupted => f.write_str("interrupted"),
            FamilyStatus::Budget { which, index } => write!(f, "stopped before T^{index}: {which}"),
        }
    }
}

/// What failed at step `l` of the recursion ([`FamilyStatus::Failed`]).
///
/// A family file keeps the failure as its message (the `error` string of the status), so
/// a failure read back from a file is [`FamilyFailure::Stored`]; two failures are equal
/// when their messages are, which makes a written and re-read family equal to the
/// original.
///
/// ```
/// use stmpc_engine::family::{FamilyFailure, FamilyStatus};
/// // the form family files have always had
/// let old = r#"{"status":"failed","index":3,"error":"the disturbance does not fit"}"#;
/// let s: FamilyStatus = serde_json::from_str(old).unwrap();
/// assert_eq!(
///     s,
///     FamilyStatus::Failed { index: 3, error: FamilyFailure::Stored("the disturbance does not fit".into()) }
/// );
/// assert_eq!(serde_json::to_string(&s).unwrap(), old);
/// ```
#[derive(Debug, Clone)]
pub enum FamilyFailure {
    /// Computing `T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D` or `Tˡ = Pre(T̃ˡ⁻¹) ∩ X` failed; an empty `Tˡ⁻¹ ⊖ D`
    /// (the disturbance does not fit) is [`EngineError::NoInvariantSet`].
    Step(EngineError),
    /// Deciding whether `Tˡ` contains the stopping targets failed.
    TargetCheck(EngineError),
    /// A failure read from a family file: its message.
    Stored(String),
}

impl std::fmt::Display for FamilyFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FamilyFailure::Step(e) | FamilyFailure::TargetCheck(e) => e.fmt(f),
            FamilyFailure::Stored(message) => f.write_str(message),
        }
    }
}

impl PartialEq for FamilyFailure {
    fn eq(&self, other: &Self) -> bool {
        self.to_string() == other.to_string()
    }
}

impl Serialize for FamilyFailure {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for FamilyFailure {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        String::deserialize(deserializer).map(FamilyFailure::Stored)
    }
}
