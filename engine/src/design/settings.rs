//! [`DesignSettings`]: what a [`Design`] is built from, apart from the system, in a
//! serialisable form, so that a stored controller records its design and can be
//! designed again ([`Design::from_settings`]).

use super::{Design, GainSpec, TerminalSpec};
use crate::controller::Cost;
use crate::family::{FamilySettings, InnerMode, PreMethod};
use crate::linalg::{mat_from_rows, mat_to_rows};
use crate::{EngineError, LtiSystem, Result};
use serde::{Deserialize, Serialize};
use stmpc_geometry::{HPolytope, Numerics};

/// How the terminal gain `K` is obtained, as stored (`{"kind": "lqr", "Q": …, "R": …}`
/// or `{"kind": "given", "K": …}`; matrices as rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GainSettings {
    /// LQR with the weights `Q ⪰ 0` (`n × n`) and `R ≻ 0` (`m × m`) ([`Design::lqr`]).
    Lqr {
        /// `Q` rows.
        #[serde(rename = "Q")]
        q: Vec<Vec<f64>>,
        /// `R` rows.
        #[serde(rename = "R")]
        r: Vec<Vec<f64>>,
    },
    /// A given gain ([`Design::gain`]).
    Given {
        /// `K` rows (`m × n`).
        #[serde(rename = "K")]
        k: Vec<Vec<f64>>,
    },
}

fn nested() -> InnerMode {
    InnerMode::Nested
}

/// The serialisable part of [`FamilySettings`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct FamilySettingsRecord {
    /// [`FamilySettings::max_sets`].
    pub max_sets: usize,
    /// [`FamilySettings::contains_points`].
    #[serde(default)]
    pub contains_points: Vec<Vec<f64>>,
    /// [`FamilySettings::facet_cap`].
    pub facet_cap: usize,
    /// [`FamilySettings::method`].
    #[serde(default)]
    pub method: PreMethod,
    /// [`FamilySettings::facet_budget`] (absent: every set exact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub facet_budget: Option<usize>,
    /// [`FamilySettings::vertex_budget`] (absent: the default bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertex_budget: Option<usize>,
    /// [`FamilySettings::inner`] when there is a facet budget (absent:
    /// [`InnerMode::Nested`], what records written before the field were computed with;
    /// also the value recorded without a budget, where it does not matter).
    #[serde(default = "nested", skip_serializing_if = "InnerMode::is_nested")]
    pub inner: InnerMode,
    /// [`FamilySettings::numerics`] (the tolerance, the LP backend, the threads).
    #[serde(default)]
    pub numerics: Numerics,
    /// How many containment targets were given as support functions
    /// ([`FamilySettings::contains_sets`], including the `S ⊕ T⁰` of
    /// [`Design::contains_plus_terminal`]). They are counted, not stored: a design with
    /// any cannot be rebuilt from its settings.
    #[serde(default)]
    pub support_targets: usize,
}

impl FamilySettingsRecord {
    /// The record of `settings`.
    pub fn from_settings(settings: &FamilySettings) -> Self {
        FamilySettingsRecord {
            max_sets: settings.max_sets,
            contains_points: settings.contains_points.clone(),
            facet_cap: settings.facet_cap,
            method: settings.method,
            facet_budget: settings.facet_budget,
            vertex_budget: settings.vertex_budget,
            // without a budget the kind of inner approximation is moot: recorded as a
            // record without the field reads, so that it changes no design hash
            inner: match settings.facet_budget {
                Some(_) => settings.inner,
                None => InnerMode::Nested,
            },
            numerics: settings.numerics,
            support_targets: settings.contains_sets.len(),
        }
    }

    /// The family settings again.
    ///
    /// # Errors
    /// [`EngineError::Format`] when support-function targets were given (they are not
    /// stored).
    pub fn to_settings(&self) -> Result<FamilySettings> {
        if self.support_targets > 0 {
            return Err(EngineError::Format(format!(
                "design_settings.family.support_targets = {}: containment targets given as support functions (FamilySettings::contains_sets, Design::contains_plus_terminal) are not stored, so this design cannot be rebuilt from its settings",
                self.support_targets
            )));
        }
        Ok(FamilySettings {
            max_sets: self.max_sets,
            contains_points: self.contains_points.clone(),
            facet_cap: self.facet_cap,
            method: self.method,
            facet_budget: self.facet_budget,
            vertex_budget: self.vertex_budget,
            inner: self.inner,
            numerics: self.numerics,
            ..Default::default()
        })
    }
}

/// Everything a [`Design`] is built from apart from the system: the weights or the gain,
/// how `T⁰` is obtained, the required region `Ξ`, the family settings, the equilibrium
/// and the on-line cost ([`super::Designed::settings`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct DesignSettings {
    /// How `K` is obtained.
    pub gain: GainSettings,
    /// How `T⁰` is obtained.
    pub terminal: TerminalSpec,
    /// The required region `Ξ` ([`Design::require`]); `None` for `Ξ = X`.
    #[serde(rename = "Xi", default, skip_serializing_if = "Option::is_none")]
    pub xi: Option<HPolytope>,
    /// The family's stopping criteria and `Pre` path.
    pub family: FamilySettingsRecord,
    /// `x_eq` ([`Design::equilibrium`]).
    pub x_eq: Vec<f64>,
    /// `u_eq`.
    pub u_eq: Vec<f64>,
    /// The on-line cost.
    pub cost: Cost,
}

impl Design {
    /// The settings of this builder (the family record without the `S ⊕ T⁰` targets,
    /// which [`Design::prepare`] adds).
    pub fn settings(&self) -> DesignSettings {
        let (n, m) = (self.sys.n(), self.sys.m());
        let (x_eq, u_eq) = self
            .equilibrium
            .clone()
            .unwrap_or_else(|| (vec![0.0; n], vec![0.0; m]));
        let gain = match &self.gain {
            GainSpec::Lqr { q, r } => GainSettings::Lqr {
                q: mat_to_rows(q),
                r: mat_to_rows(r),
            },
            GainSpec::Given(k) => GainSettings::Given { k: mat_to_rows(k) },
        };
        let mut family = FamilySettingsRecord::from_settings(&self.family);
        family.support_targets += self.around_terminal.len();
        DesignSettings {
            gain,
            terminal: self.terminal.clone(),
            xi: self.xi.clone(),
            family,
            x_eq,
            u_eq,
            cost: self.cost,
        }
    }

    /// The builder for `sys` with recorded settings, e.g. to design a stored controller
    /// again ([`crate::stored::StoredController::rebuild`]).
    ///
    /// ```
    /// use stmpc_engine::design::{Design, NoProgress};
    /// use stmpc_engine::family::FamilySettings;
    /// use stmpc_engine::seed::grid_generator;
    /// let sys = grid_generator(0.1)?;
    /// let d = Design::new(sys.clone()).family(FamilySettings::fixed(4)).build(&mut NoProgress)?;
    /// let again = Design::from_settings(sys, &d.settings)?.build(&mut NoProgress)?;
    /// assert_eq!(again.controller.family().sets, d.controller.family().sets);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// Shape errors for matrices that do not fit `sys`, dimension errors for vectors and
    /// sets that do not (`x_eq`, `u_eq`, `Ξ`, a given `T⁰`, target points);
    /// [`EngineError::Format`] for settings with support-function targets (not stored).
    pub fn from_settings(sys: LtiSystem, settings: &DesignSettings) -> Result<Design> {
        let (n, m) = (sys.n(), sys.m());
        let family = settings.family.to_settings()?;
        let design = Design::new(sys)
            .terminal(settings.terminal.clone())
            .family(family)
            .equilibrium(settings.x_eq.clone(), settings.u_eq.clone())
            .cost(settings.cost);
        let design = match &settings.gain {
            GainSettings::Lqr { q, r } => design.lqr(
                mat_from_rows("Q", q, Some((n, n)))?,
                mat_from_rows("R", r, Some((m, m)))?,
            ),
            GainSettings::Given { k } => design.gain(mat_from_rows("K", k, Some((m, n)))?),
        };
        let design = match &settings.xi {
            Some(xi) => design.require(xi.clone()),
            None => design,
        };
        design.check_dimensions()?;
        Ok(design)
    }
}
