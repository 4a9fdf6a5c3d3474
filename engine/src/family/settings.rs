//! The family's settings: the stopping criteria, the `Pre` path and the numerical
//! context.

use crate::{EngineError, Result};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use stmpc_geometry::{Numerics, Support};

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
    /// Which `Pre` path.
    pub method: PreMethod,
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
            method: PreMethod::Auto,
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
            .field("method", &self.method)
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

    /// Validates the settings.
    ///
    /// # Errors
    /// [`EngineError::InvalidCount`] for `max_sets = 0` or `facet_cap < 3`, a geometry
    /// error for an invalid [`Numerics`], [`EngineError::InvalidSetting`] for a
    /// non-finite target point.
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
