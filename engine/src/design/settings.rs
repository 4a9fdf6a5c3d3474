//! [`DesignSettings`]: what a [`Design`] is built from, apart from the system, in a
//! serialisable form, so that a stored controller records its design and can be
//! designed again ([`Design::from_settings`]).

use super::{Design, GainSpec, TerminalSpec};
use crate::controller::Cost;
use crate::family::{FamilySettings, InnerMode, PreMethod};
use crate::linalg::{mat_from_rows, mat_to_rows};
use crate::terminal::MrpiSettings;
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

fn is_zero(x: &f64) -> bool {
    *x == 0.0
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
    /// [`FamilySettings::disturbance_margin`] (absent: 0, what records written before
    /// the field were computed with, so that no existing design hash changes).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub disturbance_margin: f64,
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
            disturbance_margin: settings.disturbance_margin,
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
            disturbance_margin: self.disturbance_margin,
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

impl DesignSettings {
    /// Checks every field for a system of `n` states and `m` inputs, before anything is
    /// computed: the family settings ([`FamilySettings::validate_for`], the numerics
    /// included), the terminal set's settings, the cost ([`Cost::validate`]), the shapes
    /// of `Q`, `R` or `K` and of `Ξ`, and `x_eq`, `u_eq` (length, finite). A service
    /// validates a submission with it before queueing it.
    ///
    /// ```
    /// use stmpc_engine::design::Design;
    /// use stmpc_engine::{seed::grid_generator, EngineError};
    /// let sys = grid_generator(0.1)?;
    /// let mut s = Design::new(sys).settings();
    /// assert!(s.validate_for(2, 1).is_ok());
    /// s.family.max_sets = 0;
    /// let Err(EngineError::Setting { field, .. }) = s.validate_for(2, 1) else { panic!() };
    /// assert_eq!(field, "family.max_sets");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// [`EngineError::Setting`] with the field path and the error.
    pub fn validate_for(&self, n: usize, m: usize) -> Result<()> {
        self.validate_family(n)?;
        self.validate_terminal(n)?;
        self.cost
            .validate()
            .map_err(|e| setting(e.field_name().unwrap_or("cost"), e.clone()))?;
        let (q_r, k) = match &self.gain {
            GainSettings::Lqr { q, r } => (Some((q, r)), None),
            GainSettings::Given { k } => (None, Some(k)),
        };
        if let Some((q, r)) = q_r {
            mat_from_rows("Q", q, Some((n, n))).map_err(|e| setting("gain.Q", e))?;
            mat_from_rows("R", r, Some((m, m))).map_err(|e| setting("gain.R", e))?;
        }
        if let Some(k) = k {
            mat_from_rows("K", k, Some((m, n))).map_err(|e| setting("gain.K", e))?;
        }
        if let Some(xi) = self.xi.as_ref().filter(|xi| xi.dim() != n) {
            return Err(setting("Xi", dimension("Ξ", n, xi.dim())));
        }
        for (field, v, len) in [("x_eq", &self.x_eq, n), ("u_eq", &self.u_eq, m)] {
            if v.len() != len {
                return Err(setting(field, dimension(field, len, v.len())));
            }
            if let Some((row, value)) = v.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(setting(
                    field,
                    EngineError::NonFinite {
                        what: if field == "x_eq" { "x_eq" } else { "u_eq" },
                        row,
                        col: 0,
                        value: *value,
                    },
                ));
            }
        }
        Ok(())
    }

    /// The family record as [`FamilySettings::validate_for`] checks it.
    fn validate_family(&self, n: usize) -> Result<()> {
        // the support-function targets are counted here, given elsewhere
        let record = FamilySettingsRecord {
            support_targets: 0,
            ..self.family.clone()
        };
        let f = record.to_settings()?;
        f.validate_for(n).map_err(|e| {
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
            setting(&field, e)
        })
    }

    /// The terminal set's settings: the mRPI settings, a count of iterations `≥ 1`, a
    /// facet budget `≥ 2n`, a given set of dimension `n`.
    fn validate_terminal(&self, n: usize) -> Result<()> {
        let count = |field: &str, what: &'static str, value: usize, ok: bool, reason| {
            if ok {
                Ok(())
            } else {
                Err(setting(
                    field,
                    EngineError::InvalidCount {
                        what,
                        value,
                        reason,
                    },
                ))
            }
        };
        let mrpi = |prefix: &str, s: &MrpiSettings| {
            s.validate().map_err(|e| {
                let what = e.field_name().unwrap_or("mrpi");
                let name = what.strip_prefix("mrpi.").unwrap_or(what);
                setting(&format!("{prefix}{name}"), e)
            })
        };
        match &self.terminal {
            TerminalSpec::Mrpi(s) => mrpi("terminal.", s),
            TerminalSpec::MaxRpi { max_iter } => count(
                "terminal.max_iter",
                "terminal.max_iter",
                *max_iter,
                *max_iter >= 1,
                "must be ≥ 1",
            ),
            TerminalSpec::Auto {
                facet_budget,
                max_iter,
                mrpi: s,
            } => {
                count(
                    "terminal.facet_budget",
                    "terminal.facet_budget",
                    *facet_budget,
                    *facet_budget >= 2 * n,
                    "must be at least 2n (a bounded n-D polytope has at least n + 1 facets, a box 2n)",
                )?;
                count(
                    "terminal.max_iter",
                    "terminal.max_iter",
                    *max_iter,
                    *max_iter >= 1,
                    "must be ≥ 1",
                )?;
                mrpi("terminal.mrpi.", s)
            }
            TerminalSpec::Given(set) if set.dim() != n => {
                Err(setting("terminal", dimension("terminal set", n, set.dim())))
            }
            TerminalSpec::Given(_) => Ok(()),
        }
    }
}

/// [`EngineError::Setting`] at `field`.
fn setting(field: &str, error: EngineError) -> EngineError {
    EngineError::Setting {
        field: field.to_string(),
        error: Box::new(error),
    }
}

/// A vector or set of dimension `found` where `expected` was needed.
fn dimension(what: &'static str, expected: usize, found: usize) -> EngineError {
    EngineError::Shape {
        what,
        expected_rows: expected,
        expected_cols: 1,
        rows: found,
        cols: 1,
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every out-of-range field is refused naming its path (what a service answers 422
    /// with before queueing anything).
    #[test]
    fn each_bad_field_is_refused_with_its_path() -> Result<()> {
        let sys = crate::seed::grid_generator(0.1)?;
        let good = Design::new(sys).settings();
        good.validate_for(2, 1)?;
        type Edit = fn(&mut DesignSettings);
        let cases: [(Edit, &str); 14] = [
            (|s| s.family.max_sets = 0, "family.max_sets"),
            (|s| s.family.facet_cap = 0, "family.facet_cap"),
            (|s| s.family.facet_budget = Some(3), "family.facet_budget"),
            (
                |s| s.family.vertex_budget = Some(10),
                "family.vertex_budget",
            ),
            (
                |s| s.family.numerics.threads = Some(0),
                "family.numerics.threads",
            ),
            (
                |s| s.family.numerics.tol.eps = 0.0,
                "family.numerics.tol.eps",
            ),
            (
                |s| s.family.contains_points = vec![vec![f64::NAN, 0.0]],
                "family.contains_points",
            ),
            (|s| s.cost.convergence = -1.0, "cost.convergence"),
            (|s| s.cost.effort = f64::INFINITY, "cost.effort"),
            (
                |s| {
                    s.cost = Cost {
                        convergence: 0.0,
                        effort: 0.0,
                    }
                },
                "cost",
            ),
            (
                |s| {
                    s.terminal = TerminalSpec::Mrpi(MrpiSettings {
                        alpha_target: 1.0,
                        ..Default::default()
                    })
                },
                "terminal.alpha_target",
            ),
            (
                |s| s.terminal = TerminalSpec::MaxRpi { max_iter: 0 },
                "terminal.max_iter",
            ),
            (|s| s.x_eq = vec![0.0; 3], "x_eq"),
            (|s| s.u_eq = vec![f64::NAN], "u_eq"),
        ];
        for (edit, field) in cases {
            let mut s = good.clone();
            edit(&mut s);
            match s.validate_for(2, 1) {
                Err(EngineError::Setting { field: f, error }) => {
                    assert_eq!(f, field, "{error}");
                }
                other => panic!("{field}: {other:?}"),
            }
        }
        let mut s = good.clone();
        s.gain = GainSettings::Given { k: vec![vec![1.0]] };
        assert_eq!(
            s.validate_for(2, 1).unwrap_err().field_name(),
            Some("gain.K")
        );
        Ok(())
    }
}
