//! [`DesignSettings`]: what a [`Design`] is built from, apart from the system, in a
//! serialisable form, so that a stored controller records its design and can be
//! designed again ([`Design::from_settings`]).

use super::{Design, GainSpec, TerminalSpec};
use crate::controller::Cost;
use crate::family::{FamilySettings, InnerMode};
use crate::linalg::{mat_from_rows, mat_to_rows};
use crate::terminal::MrpiSettings;
use crate::{EngineError, LtiSystem, Result};
use serde::de::value::MapAccessDeserializer;
use serde::de::{DeserializeSeed, Error as _, IntoDeserializer, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use stmpc_geometry::HPolytope;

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

/// Everything a [`Design`] is built from apart from the system: the weights or the gain,
/// how `T⁰` is obtained, the required region `Ξ`, the family settings, the equilibrium
/// and the on-line cost ([`super::Designed::settings`]).
///
/// Stored as `{gain, terminal, Xi?, family, x_eq, u_eq, cost}`; `family` is
/// [`FamilySettings`]'s own serde form with three differences, so that every stored
/// design keeps its hash ([`crate::stored::design_content_hash`]):
/// - `support_targets` ([`DesignSettings::support_targets`]) is written into it;
/// - `time_budget_s` is left out: it bounds a run, it does not choose the design
///   ([`Design::time_budget`]), and a record that carries one is refused;
/// - `inner` is written only for `"free"` with a facet budget; absent with a budget it
///   reads `"nested"`, what records from before the field were computed with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "Record", from = "Record")]
#[non_exhaustive]
pub struct DesignSettings {
    /// How `K` is obtained.
    pub gain: GainSettings,
    /// How `T⁰` is obtained.
    pub terminal: TerminalSpec,
    /// The required region `Ξ` ([`Design::require`]); `None` for `Ξ = X`.
    pub xi: Option<HPolytope>,
    /// The family's stopping criteria, `Pre` path and numerics (no hooks, no
    /// support-function targets, no time budget: [`FamilySettings::record`]).
    pub family: FamilySettings,
    /// How many containment targets were given as support functions
    /// ([`FamilySettings::contains_sets`], including the `S ⊕ T⁰` of
    /// [`Design::contains_plus_terminal`]). They are counted, not stored: a design with
    /// any cannot be rebuilt from its settings.
    pub support_targets: usize,
    /// `x_eq` ([`Design::equilibrium`]).
    pub x_eq: Vec<f64>,
    /// `u_eq`.
    pub u_eq: Vec<f64>,
    /// The on-line cost.
    pub cost: Cost,
}

/// The stored form of [`DesignSettings`] (its docs say how `family` differs from
/// [`FamilySettings`]'s serde form).
#[derive(Serialize, Deserialize)]
struct Record {
    gain: GainSettings,
    terminal: TerminalSpec,
    #[serde(rename = "Xi", default, skip_serializing_if = "Option::is_none")]
    xi: Option<HPolytope>,
    family: StoredFamily,
    x_eq: Vec<f64>,
    u_eq: Vec<f64>,
    cost: Cost,
}

/// `family` as stored: [`FamilySettings`]'s keys read by its own deserializer (so
/// errors carry the key's path, `family.max_sets`), with `support_targets` taken out.
struct StoredFamily {
    settings: FamilySettings,
    support_targets: usize,
}

impl Serialize for StoredFamily {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::{Error as _, SerializeMap};
        // FamilySettings' own JSON, its fields in their order (the hash part
        // `design_settings` is this text)
        let text = serde_json::to_string(&self.settings).map_err(S::Error::custom)?;
        let fields: InOrder = serde_json::from_str(&text).map_err(S::Error::custom)?;
        let inner =
            self.settings.facet_budget.is_some() && self.settings.inner != InnerMode::Nested;
        let mut map = s.serialize_map(None)?;
        for (key, value) in &fields.0 {
            if key == "time_budget_s" || (key == "inner" && !inner) {
                continue;
            }
            map.serialize_entry(key, value)?;
        }
        map.serialize_entry("support_targets", &self.support_targets)?;
        map.end()
    }
}

/// A JSON object's entries in the order they stand, each value as its text.
struct InOrder(Vec<(String, Box<serde_json::value::RawValue>)>);

impl<'de> Deserialize<'de> for InOrder {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Entries;
        impl<'de> Visitor<'de> for Entries {
            type Value = InOrder;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<InOrder, A::Error> {
                let mut entries = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    entries.push(entry);
                }
                Ok(InOrder(entries))
            }
        }
        d.deserialize_map(Entries)
    }
}

impl<'de> Deserialize<'de> for StoredFamily {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Fields;
        impl<'de> Visitor<'de> for Fields {
            type Value = StoredFamily;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("the family settings (a table)")
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<StoredFamily, A::Error> {
                let mut keys = RecordKeys {
                    map,
                    support_targets: 0,
                    inner_given: false,
                };
                let mut settings =
                    FamilySettings::deserialize(MapAccessDeserializer::new(&mut keys))?;
                if settings.facet_budget.is_some() && !keys.inner_given {
                    settings.inner = InnerMode::Nested;
                }
                Ok(StoredFamily {
                    settings,
                    support_targets: keys.support_targets,
                })
            }
        }
        d.deserialize_map(Fields)
    }
}

/// The keys of a stored `family` as [`FamilySettings`] reads them: `support_targets`
/// taken out, `time_budget_s` refused, and whether `inner` was given noted.
struct RecordKeys<A> {
    map: A,
    support_targets: usize,
    inner_given: bool,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for &mut RecordKeys<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> std::result::Result<Option<K::Value>, A::Error> {
        while let Some(key) = self.map.next_key::<String>()? {
            match key.as_str() {
                "support_targets" => self.support_targets = self.map.next_value()?,
                "time_budget_s" => {
                    return Err(A::Error::custom(
                        "time_budget_s: a time budget bounds a run and is not part of a stored design (give it beside the settings)",
                    ))
                }
                _ => {
                    self.inner_given |= key == "inner";
                    return seed.deserialize(key.into_deserializer()).map(Some);
                }
            }
        }
        Ok(None)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> std::result::Result<V::Value, A::Error> {
        self.map.next_value_seed(seed)
    }
}

impl From<DesignSettings> for Record {
    fn from(s: DesignSettings) -> Record {
        Record {
            gain: s.gain,
            terminal: s.terminal,
            xi: s.xi,
            family: StoredFamily {
                settings: s.family,
                support_targets: s.support_targets,
            },
            x_eq: s.x_eq,
            u_eq: s.u_eq,
            cost: s.cost,
        }
    }
}

impl From<Record> for DesignSettings {
    fn from(r: Record) -> DesignSettings {
        DesignSettings {
            gain: r.gain,
            terminal: r.terminal,
            xi: r.xi,
            family: r.family.settings,
            support_targets: r.family.support_targets,
            x_eq: r.x_eq,
            u_eq: r.u_eq,
            cost: r.cost,
        }
    }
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
        self.family.check(n)?;
        self.terminal.check(n)?;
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
}

impl TerminalSpec {
    /// Checks the terminal set's settings for a system of `n` states: the mRPI settings,
    /// a count of iterations `≥ 1`, a facet budget `≥ 2n`, a given set of dimension `n`
    /// (the check behind [`DesignSettings::validate_for`] and a scenario's
    /// `[terminal]`).
    ///
    /// # Errors
    /// [`EngineError::Setting`] at the field's path (`terminal.max_iter`,
    /// `terminal.mrpi.alpha_target`, …).
    pub fn check(&self, n: usize) -> Result<()> {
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
        match self {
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
                if *facet_budget < 2 * n {
                    return Err(setting(
                        "terminal.facet_budget",
                        EngineError::BelowBound {
                            what: "terminal.facet_budget",
                            value: *facet_budget,
                            least: 2 * n,
                            rule: "2n",
                            reason: "a bounded polytope in n dimensions has at least n + 1 facets, a box 2n",
                        },
                    ));
                }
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
        DesignSettings {
            gain,
            terminal: self.terminal.clone(),
            xi: self.xi.clone(),
            family: self.family.record(),
            support_targets: self.family.contains_sets.len() + self.around_terminal.len(),
            x_eq,
            u_eq,
            cost: self.cost,
        }
    }

    /// The builder for `sys` with recorded settings, e.g. to design a stored controller
    /// again ([`crate::stored::StoredController::rebuild`]).
    ///
    /// ```
    /// use stmpc_engine::design::Design;
    /// use stmpc_engine::family::FamilySettings;
    /// use stmpc_engine::seed::grid_generator;
    /// let sys = grid_generator(0.1)?;
    /// let d = Design::new(sys.clone()).family(FamilySettings::fixed(4)).build()?;
    /// let again = Design::from_settings(sys, &d.settings)?.build()?;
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
        if settings.support_targets > 0 {
            return Err(EngineError::Format(format!(
                "design_settings.family.support_targets = {}: containment targets given as support functions (FamilySettings::contains_sets, Design::contains_plus_terminal) are not stored, so this design cannot be rebuilt from its settings",
                settings.support_targets
            )));
        }
        let family = settings.family.clone();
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
                "family.contains_points[0]",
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
