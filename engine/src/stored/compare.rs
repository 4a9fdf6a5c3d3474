//! [`StoredController::compare`]: a stored design against a [`Designed`] (typically its
//! own [`StoredController::rebuild`]), part by part and set by set.
//!
//! Numbers are compared relative to their scale and sets by mutual support-function
//! containment, so that the same design read back from JSON (where a number may move by
//! one unit in the last place and rows are normalised again) compares equal:
//!
//! * the system: [`compare_systems`] (`A`, `B` entry by entry, `X`, `U`, `D` as sets),
//!   and `T_s` exactly;
//! * `K`, `x_eq`, `u_eq`: `max |Δ| ≤ eps·max(1, max|·|)`;
//! * the design settings, field by field (numbers as above, everything else exactly);
//! * the cost exactly, `T⁰`'s construction (its kind and term or iteration count), the
//!   kind of the family's stopping status, its number of sets;
//! * each set `Tˡ`: `max(max_i h_{Tˡ}(a'ᵢ) − b'ᵢ, max_j h_{T'ˡ}(aⱼ) − bⱼ) ≤ 10·eps·σ_X`,
//!   the certificate's scale ([`system_scales`]) and its factor 10 for independent LPs.
//!   Facet counts are reported, not compared: two H-representations of one set may keep
//!   a different number of nearly redundant rows.

use super::StoredController;
use crate::certify::{compare_systems, holds, system_scales};
use crate::controller::Cost;
use crate::design::Designed;
use crate::family::FamilyStatus;
use crate::linalg::mat_to_rows;
use crate::terminal::TerminalMethod;
use crate::{LtiSystem, Result};
use serde_json::Value;
use stmpc_geometry::ops::containment::containment_margin;
use stmpc_geometry::Deadline;
use stmpc_geometry::{HPolytope, Tolerance};

/// One set `Tˡ` of the stored family against the same index of the other.
#[derive(Debug, Clone, PartialEq)]
pub struct SetComparison {
    /// `l`.
    pub index: usize,
    /// Facet counts `[stored, other]`.
    pub facets: [usize; 2],
    /// The larger of the two containment margins (≤ 0 up to the tolerance when the
    /// sets are equal).
    pub margin: f64,
    /// The tolerance it is compared with.
    pub tolerance: f64,
    /// `margin ≤ tolerance`.
    pub equal: bool,
}

/// One way in which a stored design and a [`Designed`] differ.
#[derive(Debug, Clone, PartialEq)]
pub enum Difference {
    /// A part of the system ([`compare_systems`]: `"A"`, `"B"`, `"X"`, `"U"`, `"D"`,
    /// `"dimensions"`).
    System {
        /// The part.
        part: &'static str,
        /// By how much.
        detail: String,
    },
    /// The sampling times differ.
    SamplingTime {
        /// Stored `T_s`.
        stored: Option<f64>,
        /// The other's `T_s`.
        other: Option<f64>,
    },
    /// `K`, `x_eq` or `u_eq` differ (or have different shapes: `difference = ∞`).
    Vector {
        /// `"K"`, `"x_eq"`, `"u_eq"`.
        what: &'static str,
        /// `max |Δ|` over the entries.
        difference: f64,
        /// The tolerance it exceeds.
        tolerance: f64,
    },
    /// A field of the design settings differs, or one side has no settings.
    Settings {
        /// `"gain"`, `"terminal"`, `"Xi"`, `"family"`, `"x_eq"`, `"u_eq"`, `"cost"`, or
        /// `"design_settings"` when the stored file has none.
        field: String,
    },
    /// The on-line costs differ.
    Cost {
        /// Stored.
        stored: Cost,
        /// The other's.
        other: Cost,
    },
    /// `T⁰` was obtained differently (another construction, or another number of
    /// terms or iterations).
    Terminal {
        /// Stored.
        stored: TerminalMethod,
        /// The other's.
        other: TerminalMethod,
    },
    /// The families stopped for different reasons.
    Status {
        /// Stored.
        stored: FamilyStatus,
        /// The other's.
        other: FamilyStatus,
    },
    /// The families have different numbers of sets (the common ones are compared).
    SetCount {
        /// Stored `N + 1`.
        stored: usize,
        /// The other's `N + 1`.
        other: usize,
    },
    /// A set differs ([`SetComparison`]).
    Set {
        /// `l`.
        index: usize,
        /// The containment margin.
        margin: f64,
        /// The tolerance it exceeds.
        tolerance: f64,
    },
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Difference::System { part, detail } => write!(f, "system.{part}: {detail}"),
            Difference::SamplingTime { stored, other } => {
                write!(f, "system.T_s: {stored:?} stored, {other:?} now")
            }
            Difference::Vector {
                what,
                difference,
                tolerance,
            } => write!(
                f,
                "{what}: max entry difference {difference:e} (tolerance {tolerance:e})"
            ),
            Difference::Settings { field } => write!(f, "design_settings.{field} differs"),
            Difference::Cost { stored, other } => {
                write!(f, "cost: {stored:?} stored, {other:?} now")
            }
            Difference::Terminal { stored, other } => {
                write!(f, "terminal: {stored:?} stored, {other:?} now")
            }
            Difference::Status { stored, other } => {
                write!(f, "family.status: {stored:?} stored, {other:?} now")
            }
            Difference::SetCount { stored, other } => {
                write!(f, "family: {stored} sets stored, {other} now")
            }
            Difference::Set {
                index,
                margin,
                tolerance,
            } => write!(
                f,
                "T^{index}: the sets differ by {margin:e} (support functions; tolerance {tolerance:e})"
            ),
        }
    }
}

/// The outcome of [`StoredController::compare`].
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Every set index both families have, in order.
    pub sets: Vec<SetComparison>,
    /// Everything that differs (empty when the designs agree).
    pub differences: Vec<Difference>,
}

impl Comparison {
    /// No differences.
    pub fn is_equal(&self) -> bool {
        self.differences.is_empty()
    }
}

impl StoredController {
    /// Compares this stored design with `other` (module docs of [`super`] and of this
    /// comparison): the system, `K`, the equilibrium, the settings, the cost, `T⁰`'s
    /// construction, the family's status and set count, and every set.
    ///
    /// # Errors
    /// When the stored system is invalid or a containment LP breaks down.
    pub fn compare(&self, other: &Designed, tol: &Tolerance) -> Result<Comparison> {
        let sys = LtiSystem::from_json(&self.system)?;
        let ctrl = &other.controller;
        let mut differences: Vec<Difference> = compare_systems(&sys, ctrl.system(), tol)?
            .into_iter()
            .map(|(part, detail)| Difference::System { part, detail })
            .collect();
        if sys.sampling_time() != ctrl.system().sampling_time() {
            differences.push(Difference::SamplingTime {
                stored: sys.sampling_time(),
                other: ctrl.system().sampling_time(),
            });
        }
        let (x_eq, u_eq) = ctrl.equilibrium();
        let vectors = [
            ("K", self.k.clone(), mat_to_rows(ctrl.gain())),
            ("x_eq", vec![self.x_eq.clone()], vec![x_eq.to_vec()]),
            ("u_eq", vec![self.u_eq.clone()], vec![u_eq.to_vec()]),
        ];
        for (what, a, b) in vectors {
            let tolerance = tol.eps * scale_of(&a).max(scale_of(&b));
            let difference = max_difference(&a, &b);
            if !holds(difference, tolerance) {
                differences.push(Difference::Vector {
                    what,
                    difference,
                    tolerance,
                });
            }
        }
        differences.extend(self.settings_differences(other, tol));
        self.outcome_differences(other, &mut differences);
        let sets = self.compare_sets(other, &sys, tol)?;
        differences.extend(sets.iter().filter(|s| !s.equal).map(|s| Difference::Set {
            index: s.index,
            margin: s.margin,
            tolerance: s.tolerance,
        }));
        Ok(Comparison { sets, differences })
    }

    /// The fields of the design settings that differ (numbers relative to their scale).
    fn settings_differences(&self, other: &Designed, tol: &Tolerance) -> Vec<Difference> {
        let Some(stored) = &self.design_settings else {
            return vec![Difference::Settings {
                field: "design_settings".into(),
            }];
        };
        let (a, b) = (json(stored), json(&other.settings));
        let keys = a
            .as_object()
            .into_iter()
            .chain(b.as_object())
            .flat_map(|o| o.keys().cloned())
            .collect::<std::collections::BTreeSet<_>>();
        keys.into_iter()
            .filter(|k| !values_close(&a[k.as_str()], &b[k.as_str()], tol.eps))
            .map(|field| Difference::Settings { field })
            .collect()
    }

    /// The cost, `T⁰`'s construction, the status and the number of sets.
    fn outcome_differences(&self, other: &Designed, out: &mut Vec<Difference>) {
        let fam = other.controller.family();
        if self.cost != other.settings.cost {
            out.push(Difference::Cost {
                stored: self.cost,
                other: other.settings.cost,
            });
        }
        if !same_construction(&self.terminal, &other.terminal.method) {
            out.push(Difference::Terminal {
                stored: self.terminal.clone(),
                other: other.terminal.method.clone(),
            });
        }
        if std::mem::discriminant(&self.family.status) != std::mem::discriminant(&fam.status) {
            out.push(Difference::Status {
                stored: self.family.status.clone(),
                other: fam.status.clone(),
            });
        }
        if self.family.sets.len() != fam.sets.len() {
            out.push(Difference::SetCount {
                stored: self.family.sets.len(),
                other: fam.sets.len(),
            });
        }
    }

    /// Each common index by mutual containment.
    fn compare_sets(
        &self,
        other: &Designed,
        sys: &LtiSystem,
        tol: &Tolerance,
    ) -> Result<Vec<SetComparison>> {
        let tolerance = 10.0 * tol.distance(system_scales(sys)?.0);
        let pairs = self.family.sets.iter().zip(&other.controller.family().sets);
        pairs
            .enumerate()
            .map(|(index, (p, q))| {
                let margin = set_difference(p, q)?;
                Ok(SetComparison {
                    index,
                    facets: [p.n_rows(), q.n_rows()],
                    margin,
                    tolerance,
                    equal: holds(margin, tolerance),
                })
            })
            .collect()
    }
}

/// `max(h_P ⊆ Q margin, h_Q ⊆ P margin)`; infinite for different dimensions.
fn set_difference(p: &HPolytope, q: &HPolytope) -> Result<f64> {
    if p.dim() != q.dim() {
        return Ok(f64::INFINITY);
    }
    Ok(containment_margin(p, q, &Deadline::NONE)?.max(containment_margin(q, p, &Deadline::NONE)?))
}

/// The same construction of `T⁰` (kind, and number of terms or iterations).
fn same_construction(a: &TerminalMethod, b: &TerminalMethod) -> bool {
    match (a, b) {
        (TerminalMethod::MrpiOuter { s: sa, .. }, TerminalMethod::MrpiOuter { s: sb, .. }) => {
            sa == sb
        }
        (TerminalMethod::MaxRpi { iterations: ia }, TerminalMethod::MaxRpi { iterations: ib }) => {
            ia == ib
        }
        (TerminalMethod::Given, TerminalMethod::Given) => true,
        _ => false,
    }
}

/// `max(1, max |entry|)`.
fn scale_of(rows: &[Vec<f64>]) -> f64 {
    rows.iter().flatten().fold(1.0f64, |a, v| a.max(v.abs()))
}

/// `max |a − b|` over the entries, `∞` for different shapes.
fn max_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    if a.len() != b.len() || a.iter().zip(b).any(|(p, q)| p.len() != q.len()) {
        return f64::INFINITY;
    }
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
}

fn json<T: serde::Serialize>(v: &T) -> Value {
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// The same JSON tree, numbers within `eps·max(1, |a|, |b|)`.
fn values_close(a: &Value, b: &Value, eps: f64) -> bool {
    match (a, b) {
        (Value::Number(p), Value::Number(q)) => match (p.as_f64(), q.as_f64()) {
            (Some(p), Some(q)) => holds((p - q).abs(), eps * p.abs().max(q.abs()).max(1.0)),
            _ => p == q,
        },
        (Value::Array(p), Value::Array(q)) => {
            p.len() == q.len() && p.iter().zip(q).all(|(x, y)| values_close(x, y, eps))
        }
        (Value::Object(p), Value::Object(q)) => {
            p.len() == q.len()
                && p.iter()
                    .all(|(k, x)| q.get(k).is_some_and(|y| values_close(x, y, eps)))
        }
        _ => a == b,
    }
}
