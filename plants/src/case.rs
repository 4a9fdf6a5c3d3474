//! Network data: a MATPOWER-style case with machine data (`apps/data/ieee39.json`, see
//! its SOURCES.md), parsed and validated but not yet a model ([`Case`]).
//!
//! What is refused ([`Case::from_json`]), each error naming the JSON path (`bus[3].Vm`,
//! `gen[10].bus`, …):
//!
//! * duplicate bus ids, a second generator in service at one bus (the classical model
//!   has one machine per bus), duplicate or missing machine data, unknown buses;
//! * values outside physical ranges: `Vm ∈ [0.5, 1.5]` p.u., `|Va| ≤ 360°`, powers and
//!   shunts up to `10⁴` p.u. (`10⁴·baseMVA` MW), `r ≥ 0`, `|r|, |x|, |b| ≤ 10³` p.u.,
//!   taps `0` (none) or in `(0, 10]`, `|shift| ≤ 360°`, `0 < H ≤ 10⁵` s,
//!   `0 < x'_d ≤ 10³` p.u.
//!
//! Whether the data is a solved power flow is checked when the model is built
//! ([`crate::Network::from_case`]). The model is dense: [`Case::model_bytes`] is its
//! memory, for the caller to check against a budget before anything is allocated.

use crate::{PlantError, Result};
use serde::Deserialize;
use std::collections::HashMap;

/// The largest power-flow mismatch accepted, p.u. on `baseMVA`: at every bus of the data
/// and between `P_m` and `P_g` at every generator of the reduced network.
pub const POWER_FLOW_TOLERANCE: f64 = 1e-3;

#[derive(Debug, Deserialize)]
#[allow(non_snake_case)]
pub(crate) struct BusJson {
    pub(crate) id: usize,
    pub(crate) Pd: f64,
    pub(crate) Qd: f64,
    pub(crate) Gs: f64,
    pub(crate) Bs: f64,
    pub(crate) Vm: f64,
    pub(crate) Va: f64,
}

#[derive(Debug, Deserialize)]
#[allow(non_snake_case)]
pub(crate) struct GenJson {
    pub(crate) bus: usize,
    pub(crate) Pg: f64,
    pub(crate) Qg: f64,
    status: i64,
}

#[derive(Debug, Deserialize)]
pub(crate) struct BranchJson {
    from: usize,
    to: usize,
    pub(crate) r: f64,
    pub(crate) x: f64,
    pub(crate) b: f64,
    pub(crate) ratio: f64,
    pub(crate) shift: f64,
    status: i64,
}

#[derive(Debug, Deserialize)]
pub(crate) struct MachineJson {
    bus: usize,
    #[serde(rename = "H")]
    pub(crate) h: f64,
    pub(crate) xd_prime: f64,
}

#[derive(Debug, Deserialize)]
pub(crate) struct MachinesJson {
    pub(crate) machines: Vec<MachineJson>,
}

#[derive(Debug, Deserialize)]
#[allow(non_snake_case)]
pub(crate) struct CaseJson {
    pub(crate) baseMVA: f64,
    pub(crate) f_nominal_Hz: f64,
    pub(crate) bus: Vec<BusJson>,
    pub(crate) gen: Vec<GenJson>,
    branch: Vec<BranchJson>,
    pub(crate) gen_dynamic_system_base: MachinesJson,
}

/// Network data that passed validation (ids resolved, ranges checked), not yet a model.
#[derive(Debug)]
pub struct Case {
    pub(crate) data: CaseJson,
    /// Bus id → row.
    pub(crate) row: HashMap<usize, usize>,
    /// The in-service generators, in the case's order.
    pub(crate) gens: Vec<usize>,
    /// The machine of each in-service generator.
    pub(crate) machine_of: Vec<usize>,
}

/// A branch in service: its end rows and its data.
pub(crate) struct Branch<'a> {
    pub(crate) from: usize,
    pub(crate) to: usize,
    pub(crate) data: &'a BranchJson,
}

/// Refuses `v` outside `[lo, hi]` (`lo = f64::MIN_POSITIVE`: outside `(0, hi]`).
fn within(
    path: impl FnOnce() -> String,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &'static str,
) -> Result<()> {
    if v.is_finite() && lo <= v && v <= hi {
        return Ok(());
    }
    Err(PlantError::OutOfRange {
        path: path(),
        value: v,
        lo,
        hi,
        unit,
    })
}

impl Case {
    /// Parses and validates the JSON case text (see the module docs for what is refused).
    ///
    /// # Errors
    /// Malformed JSON ([`PlantError::Json`]), or data refused with its JSON path.
    pub fn from_json(text: &str) -> Result<Self> {
        let c: CaseJson = serde_json::from_str(text).map_err(PlantError::Json)?;
        within(
            || "baseMVA".into(),
            c.baseMVA,
            f64::MIN_POSITIVE,
            1e6,
            "MVA",
        )?;
        within(
            || "f_nominal_Hz".into(),
            c.f_nominal_Hz,
            f64::MIN_POSITIVE,
            1e3,
            "Hz",
        )?;
        let row = bus_rows(&c)?;
        let known = |path: &dyn Fn() -> String, id: usize| -> Result<usize> {
            row.get(&id)
                .copied()
                .ok_or_else(|| PlantError::UnknownBus { path: path(), id })
        };
        for (k, br) in c.branch.iter().enumerate() {
            let (f, t) = (
                known(&|| format!("branch[{k}].from"), br.from)?,
                known(&|| format!("branch[{k}].to"), br.to)?,
            );
            if br.status == 0 {
                continue;
            }
            if f == t {
                return Err(PlantError::SelfLoop {
                    branch: k,
                    bus: br.from,
                });
            }
            check_branch(k, br)?;
        }
        let machine_at = machines(&c)?;
        let (mut gens, mut machine_of, mut gen_at) = (vec![], vec![], HashMap::new());
        for (k, g) in c.gen.iter().enumerate() {
            known(&|| format!("gen[{k}].bus"), g.bus)?;
            if g.status == 0 {
                continue;
            }
            if let Some(first) = gen_at.insert(g.bus, k) {
                return Err(PlantError::SecondGenerator {
                    index: k,
                    bus: g.bus,
                    first,
                });
            }
            let pmax = 1e4 * c.baseMVA;
            within(|| format!("gen[{k}].Pg"), g.Pg, -pmax, pmax, "MW")?;
            within(|| format!("gen[{k}].Qg"), g.Qg, -pmax, pmax, "MVAr")?;
            let m = machine_at
                .get(&g.bus)
                .copied()
                .ok_or(PlantError::MissingMachine {
                    index: k,
                    bus: g.bus,
                })?;
            gens.push(k);
            machine_of.push(m);
        }
        if gens.is_empty() {
            return Err(PlantError::NoGenerator);
        }
        Ok(Case {
            data: c,
            row,
            gens,
            machine_of,
        })
    }

    /// Buses.
    pub fn buses(&self) -> usize {
        self.data.bus.len()
    }

    /// Generators in service.
    pub fn generators(&self) -> usize {
        self.gens.len()
    }

    /// Upper bound of the dense model's memory, bytes: during the Kron reduction the
    /// bus admittance matrix, its reduced copy and the LU factors (`nb × nb` complex
    /// each), and the `nb × ng` right-hand sides and solutions.
    pub fn model_bytes(&self) -> f64 {
        let (nb, ng) = (self.buses() as f64, self.generators() as f64);
        3.0 * 16.0 * nb * nb + 2.0 * 16.0 * nb * ng
    }

    /// The branches in service, with their end rows.
    pub(crate) fn branches(&self) -> impl Iterator<Item = Branch<'_>> {
        self.data
            .branch
            .iter()
            .filter(|br| br.status != 0)
            .map(|br| Branch {
                from: self.row[&br.from],
                to: self.row[&br.to],
                data: br,
            })
    }
}

/// Bus id → row, refusing duplicate ids and values outside their ranges.
fn bus_rows(c: &CaseJson) -> Result<HashMap<usize, usize>> {
    let pmax = 1e4 * c.baseMVA;
    let mut row = HashMap::with_capacity(c.bus.len());
    for (i, b) in c.bus.iter().enumerate() {
        if let Some(first) = row.insert(b.id, i) {
            return Err(PlantError::DuplicateBus {
                index: i,
                id: b.id,
                first,
            });
        }
        within(|| format!("bus[{i}].Vm"), b.Vm, 0.5, 1.5, "p.u.")?;
        within(|| format!("bus[{i}].Va"), b.Va, -360.0, 360.0, "deg")?;
        for (name, v) in [("Pd", b.Pd), ("Qd", b.Qd), ("Gs", b.Gs), ("Bs", b.Bs)] {
            within(|| format!("bus[{i}].{name}"), v, -pmax, pmax, "MW/MVAr")?;
        }
    }
    Ok(row)
}

/// The ranges of a branch in service.
fn check_branch(k: usize, br: &BranchJson) -> Result<()> {
    within(|| format!("branch[{k}].r"), br.r, 0.0, 1e3, "p.u.")?;
    within(|| format!("branch[{k}].x"), br.x, -1e3, 1e3, "p.u.")?;
    within(|| format!("branch[{k}].b"), br.b, -1e3, 1e3, "p.u.")?;
    within(|| format!("branch[{k}].ratio"), br.ratio, 0.0, 10.0, "")?;
    within(
        || format!("branch[{k}].shift"),
        br.shift,
        -360.0,
        360.0,
        "deg",
    )?;
    if br.r == 0.0 && br.x == 0.0 {
        return Err(PlantError::ZeroImpedance { branch: k });
    }
    Ok(())
}

/// Bus id → machine record, refusing duplicates and values outside their ranges.
fn machines(c: &CaseJson) -> Result<HashMap<usize, usize>> {
    let mut machine_at = HashMap::new();
    for (k, m) in c.gen_dynamic_system_base.machines.iter().enumerate() {
        let p = || format!("gen_dynamic_system_base.machines[{k}]");
        if let Some(first) = machine_at.insert(m.bus, k) {
            return Err(PlantError::DuplicateMachine {
                index: k,
                bus: m.bus,
                first,
            });
        }
        within(|| format!("{}.H", p()), m.h, f64::MIN_POSITIVE, 1e5, "s")?;
        within(
            || format!("{}.xd_prime", p()),
            m.xd_prime,
            f64::MIN_POSITIVE,
            1e3,
            "p.u.",
        )?;
    }
    Ok(machine_at)
}
