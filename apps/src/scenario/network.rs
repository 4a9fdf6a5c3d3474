//! The 10-generator network scenario file (TOML), `stmpc grid --network ieee39`: the
//! model and controller settings of every unit (`[network]`), the perturbation cases
//! (`[[cases]]`) and the resource budget; the study is [`crate::studies::ieee39`].
//!
//! Schema (every field is shown in `apps/scenarios/ieee39.toml`; defaults in
//! [`NetworkSpec`]):
//!
//! ```toml
//! name = "…"
//! [network]   # damping, T_s, dt, horizon, U_c, P_s, omega_ts, X, e_pa, d_p, d_m, alpha,
//!             # max_sets, facet_cap = 1000, competitor, seed
//! [[cases]]   # name, impulse = [{ bus, delta, omega }, …], fault_bus, t_clear
//! [limits]    # optional (crate::scenario::limits): max_memory_mb = 2048, max_steps = 1000000,
//!             # max_sets = 10000, max_buses = 2000
//! ```
//!
//! `[limits]` is the resource budget ([`crate::scenario::limits`]): `network.horizon / T_s` steps,
//! `network.max_sets` and the buses of the network data are capped, and before the
//! network is built the run's memory (the dense admittance matrices, one family per
//! generator of up to `max_sets + 1` sets of `facet_cap` facets, the three controllers'
//! traces of a case) is estimated and refused above `max_memory_mb`
//! ([`Ieee39Scenario::check_budget`]). Case names become file names through
//! [`crate::output::names::file_component`] and must stay distinct there.

use crate::output::names;
use crate::scenario::limits::{family_bytes, Budget, Cap, Limits};
use crate::scenario::single::BoxSpec;
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
use stmpc_plants::Case;

/// An impulsive perturbation of one unit's state at `t = 0`.
///
/// Written `{ bus = 39, delta = -0.4363, omega = 1.5 }`; the array
/// `[39, -0.4363, 1.5]` (bus, Δδ, Δω) is accepted as an alias on input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Impulse {
    /// The unit's bus.
    pub bus: usize,
    /// Δδ, rad.
    pub delta: f64,
    /// Δω, rad/s.
    pub omega: f64,
}

/// Reads an impulse as a table (`{ bus, delta, omega }`) or as the array
/// `[bus, Δδ, Δω]`.
fn impulse_any<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Impulse>, D::Error> {
    struct One(Impulse);
    impl<'de> Deserialize<'de> for One {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            d.deserialize_any(OneVisitor)
        }
    }
    struct OneVisitor;
    impl<'de> serde::de::Visitor<'de> for OneVisitor {
        type Value = One;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a table { bus, delta, omega } or an array [bus, Δδ, Δω]")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut a: A) -> Result<One, A::Error> {
            use serde::de::Error;
            let bus = a
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(0, &self))?;
            let delta = a
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(1, &self))?;
            let omega = a
                .next_element()?
                .ok_or_else(|| A::Error::invalid_length(2, &self))?;
            if a.next_element::<serde::de::IgnoredAny>()?.is_some() {
                return Err(A::Error::invalid_length(4, &self));
            }
            Ok(One(Impulse { bus, delta, omega }))
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, a: A) -> Result<One, A::Error> {
            Impulse::deserialize(serde::de::value::MapAccessDeserializer::new(a)).map(One)
        }
    }
    Ok(Vec::<One>::deserialize(d)?
        .into_iter()
        .map(|o| o.0)
        .collect())
}

/// A perturbation case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// Name (file names).
    pub name: String,
    /// Impulsive state perturbations, `{ bus, delta, omega }` each (the older
    /// `[bus, Δδ, Δω]` form is read too).
    #[serde(default, deserialize_with = "impulse_any")]
    pub impulse: Vec<Impulse>,
    /// A bolted three-phase fault at this bus from t = 0 …
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_bus: Option<usize>,
    /// … cleared after this many seconds (no line is tripped).
    #[serde(default)]
    pub t_clear: f64,
}

/// `[network]` of an ieee39 scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct NetworkSpec {
    /// Damping `D_i` (p.u./(rad/s)); one value for all units or one per unit. Default:
    /// the value giving `e^{−(D/M)T_s} = 0.997` for the bus-39 unit (H = 500 s).
    #[serde(default = "default_damping")]
    pub damping: Vec<f64>,
    /// Sampling time.
    #[serde(default = "default_ts")]
    pub T_s: f64,
    /// RK4 step.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Simulated time, seconds.
    #[serde(default = "default_horizon")]
    pub horizon: f64,
    /// `|u_c| ≤ U_c`.
    #[serde(default = "default_uc")]
    pub U_c: f64,
    /// `P̄_s`: the total `|u| = |u_f + u_c|` the source can deliver (reported).
    #[serde(default = "default_uc")]
    pub P_s: f64,
    /// Ξ^{ts}: `|ω| ≤ omega_ts`.
    #[serde(default = "default_omega_ts")]
    pub omega_ts: f64,
    /// State constraints of each ST-MPC, around the equilibrium.
    #[serde(default = "default_x")]
    pub X: BoxSpec,
    /// `|e_Pa| ≤ e_pa` (design and simulation).
    #[serde(default = "default_epa")]
    pub e_pa: f64,
    /// Model error box `D^p` (with `G_p = T_s I`).
    #[serde(default = "default_dp")]
    pub d_p: [f64; 2],
    /// Measurement error box `D^m` (δ, ω).
    #[serde(default)]
    pub d_m: [f64; 2],
    /// mRPI α target.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Largest family.
    #[serde(default = "default_max_sets")]
    pub max_sets: usize,
    /// A family stops when a set has more facets than this (it bounds the family's
    /// memory; the case39 families stay below 100).
    #[serde(default = "default_facet_cap")]
    pub facet_cap: usize,
    /// Competitor gains `(α, β)`.
    #[serde(default = "default_competitor")]
    pub competitor: [f64; 2],
    /// Seed of the error draws.
    #[serde(default)]
    pub seed: u64,
}

fn default_damping() -> Vec<f64> {
    // D = M₃₉·(−ln 0.997)/T_s with M₃₉ = 2·500/(2π·60)
    vec![2.0 * 500.0 / (2.0 * std::f64::consts::PI * 60.0) * -(0.997f64).ln() / 0.2]
}
fn default_ts() -> f64 {
    0.2
}
fn default_dt() -> f64 {
    1e-3
}
fn default_horizon() -> f64 {
    60.0
}
fn default_uc() -> f64 {
    6.0
}
fn default_omega_ts() -> f64 {
    0.8
}
fn default_x() -> BoxSpec {
    BoxSpec {
        lo: vec![-std::f64::consts::PI, -15.0],
        hi: vec![std::f64::consts::PI, 15.0],
    }
}
fn default_epa() -> f64 {
    0.05
}
fn default_dp() -> [f64; 2] {
    [0.01, 0.01]
}
fn default_alpha() -> f64 {
    0.1
}
fn default_max_sets() -> usize {
    219
}
fn default_facet_cap() -> usize {
    1000
}
fn default_competitor() -> [f64; 2] {
    [2.5, 0.8]
}

/// An ieee39 scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ieee39Scenario {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Model and controller settings.
    pub network: NetworkSpec,
    /// Perturbation cases.
    pub cases: Vec<CaseSpec>,
    /// The resource budget.
    #[serde(default)]
    pub limits: Limits,
}

impl Ieee39Scenario {
    /// Parses TOML text, applies the `--limit KEY=VALUE` overrides, validates.
    pub fn from_toml_with(text: &str, overrides: &[String]) -> Result<Self> {
        let mut s: Ieee39Scenario = crate::scenario::parse::from_toml(text)?;
        s.limits.apply_all(overrides)?;
        s.validate()?;
        Ok(s)
    }

    /// Validates every field; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let s = self;
        let n = &s.network;
        let positive = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bail!("network.{name}: {v} must be positive")
            }
        };
        let nonneg = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bail!("network.{name}: {v} must be finite and ≥ 0")
            }
        };
        positive("T_s", n.T_s)?;
        positive("dt", n.dt)?;
        if n.dt > n.T_s {
            bail!("network.dt: {} must not exceed T_s = {}", n.dt, n.T_s);
        }
        positive("horizon", n.horizon)?;
        if n.dt < 1e-7 {
            bail!("network.dt: {} must be at least 1e-7 s", n.dt);
        }
        if n.T_s / n.dt > 1e6 {
            bail!(
                "network.dt: T_s/dt = {:.0} substeps must stay below 10⁶",
                n.T_s / n.dt
            );
        }
        s.limits.cap(
            "network.horizon",
            (n.horizon / n.T_s).round() as u128,
            "steps (horizon / T_s)",
            Cap::Steps,
        )?;
        positive("U_c", n.U_c)?;
        positive("P_s", n.P_s)?;
        positive("omega_ts", n.omega_ts)?;
        if !(n.alpha > 0.0 && n.alpha < 1.0) {
            bail!("network.alpha: {} must lie in (0, 1)", n.alpha);
        }
        crate::scenario::single::check_family_counts("network", n.max_sets, n.facet_cap)?;
        s.limits
            .cap("network.max_sets", n.max_sets as u128, "sets", Cap::Sets)?;
        nonneg("e_pa", n.e_pa)?;
        for (k, v) in n.d_p.iter().enumerate() {
            nonneg(&format!("d_p[{k}]"), *v)?;
        }
        for (k, v) in n.d_m.iter().enumerate() {
            nonneg(&format!("d_m[{k}]"), *v)?;
        }
        if let Some(k) = n.damping.iter().position(|d| !(d.is_finite() && *d >= 0.0)) {
            bail!(
                "network.damping[{k}]: {} must be finite and ≥ 0",
                n.damping[k]
            );
        }
        if n.competitor.iter().any(|v| !v.is_finite()) {
            bail!("network.competitor: gains must be finite");
        }
        n.X.validate("network.X", 2)?;
        let mut files = std::collections::HashMap::new();
        names::check_name("name", &s.name)?;
        for (k, c) in s.cases.iter().enumerate() {
            names::check_name(&format!("cases[{k}].name"), &c.name)?;
            let file = names::file_component(&c.name);
            if let Some(first) = files.insert(file.clone(), k) {
                bail!(
                    "cases[{k}].name: {:?} gives the same file names as cases[{first}] (ieee39_{file}_*)",
                    c.name
                );
            }
            if !(c.t_clear.is_finite() && c.t_clear >= 0.0) {
                bail!("cases[{k}].t_clear: {} must be finite and ≥ 0", c.t_clear);
            }
            if let Some(j) = c
                .impulse
                .iter()
                .position(|i| !(i.delta.is_finite() && i.omega.is_finite()))
            {
                bail!("cases[{k}].impulse[{j}]: perturbations must be finite");
            }
        }
        Ok(())
    }

    /// Refuses network data over `limits.max_buses`, or a run whose estimated memory
    /// (the dense network model, one family per generator, a case's three traces) is
    /// over `limits.max_memory_mb`; nothing has been allocated yet.
    ///
    /// # Errors
    /// The cap or the budget, naming the field.
    pub fn check_budget(&self, case: &Case) -> Result<()> {
        let (n, l) = (&self.network, &self.limits);
        let (nb, ng) = (case.buses(), case.generators());
        l.cap("network data: bus", nb as u128, "buses", Cap::Buses)?;
        let steps = (n.horizon / n.T_s).round() + 1.0;
        let sets = n.max_sets.saturating_add(1);
        let mut b = Budget::new(l);
        b.add(
            "network data: bus",
            format!("{nb} buses (dense admittance matrices and their LU factors)"),
            case.model_bytes(),
        )
        .add(
            "network.max_sets",
            format!(
                "{ng} generator families of up to {sets} sets of {} facets (network.facet_cap)",
                n.facet_cap
            ),
            ng as f64 * family_bytes(sets, n.facet_cap, 2, false),
        )
        .add(
            "network.horizon",
            format!("{steps} steps (horizon / T_s) × {ng} generators × 3 controllers"),
            3.0 * steps * ng as f64 * (2.0 * (40.0 + 8.0) + 16.0),
        );
        Ok(b.check()?)
    }
}
