//! The crate's one error type.

use crate::case::POWER_FLOW_TOLERANCE;
use stmpc_engine::EngineError;
use thiserror::Error;

/// Everything that can go wrong in `stmpc-plants`: network data that is malformed, out
/// of physical range or not a solved power flow (each naming its JSON path), a model
/// that cannot be built, and inputs or settings a plant cannot take.
#[derive(Debug, Error)]
pub enum PlantError {
    /// An engine operation failed (a closed loop's own checks).
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The network data is not valid JSON of the expected shape.
    #[error("network data: {0}")]
    Json(serde_json::Error),
    /// A value outside its physical range.
    #[error("network data: {path}: {}{} outside {}", num(*.value), unit_suffix(.unit), range(*.lo, *.hi))]
    OutOfRange {
        /// JSON path (`bus[3].Vm`).
        path: String,
        /// The value.
        value: f64,
        /// Lower end of the range (`f64::MIN_POSITIVE`: the range is open at 0).
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Unit (`"p.u."`, or empty).
        unit: &'static str,
    },
    /// Two buses share an id.
    #[error("network data: bus[{index}].id: duplicate bus {id} (also bus[{first}])")]
    DuplicateBus {
        /// The second bus's position.
        index: usize,
        /// The id.
        id: usize,
        /// The first bus's position.
        first: usize,
    },
    /// A reference to a bus id that does not exist.
    #[error("network data: {path}: unknown bus {id}")]
    UnknownBus {
        /// JSON path (`branch[0].from`).
        path: String,
        /// The id.
        id: usize,
    },
    /// A branch from a bus to itself.
    #[error("network data: branch[{branch}]: from and to are the same bus {bus}")]
    SelfLoop {
        /// The branch's position.
        branch: usize,
        /// The bus id.
        bus: usize,
    },
    /// A branch with `r = x = 0`.
    #[error("network data: branch[{branch}]: zero impedance (r = x = 0)")]
    ZeroImpedance {
        /// The branch's position.
        branch: usize,
    },
    /// Two machine records for one bus.
    #[error(
        "network data: gen_dynamic_system_base.machines[{index}].bus: duplicate machine data \
         for bus {bus} (also machines[{first}])"
    )]
    DuplicateMachine {
        /// The second record's position.
        index: usize,
        /// The bus id.
        bus: usize,
        /// The first record's position.
        first: usize,
    },
    /// A second generator in service at one bus.
    #[error(
        "network data: gen[{index}].bus: a second generator in service at bus {bus} (also \
         gen[{first}]); the classical model has one machine per bus"
    )]
    SecondGenerator {
        /// The second generator's position.
        index: usize,
        /// The bus id.
        bus: usize,
        /// The first generator's position.
        first: usize,
    },
    /// A generator in service without machine data.
    #[error("network data: gen[{index}]: no machine data for the generator at bus {bus}")]
    MissingMachine {
        /// The generator's position.
        index: usize,
        /// The bus id.
        bus: usize,
    },
    /// No generator is in service.
    #[error("network data: gen: no generator in service")]
    NoGenerator,
    /// The data is not a solved power flow at a bus.
    #[error(
        "network data: bus[{index}] (bus {bus}): the power flow does not hold: |ΔS| = \
         {mismatch:.3e} p.u. (ΔP = {dp:.3e}, ΔQ = {dq:.3e}) above the tolerance {tol:e} p.u.; \
         Vm, Va, Pg and Qg must be a solved power flow of the network",
        tol = POWER_FLOW_TOLERANCE
    )]
    NotAPowerFlow {
        /// The bus's position.
        index: usize,
        /// The bus id.
        bus: usize,
        /// `|ΔS|`, p.u.
        mismatch: f64,
        /// `ΔP`, p.u.
        dp: f64,
        /// `ΔQ`, p.u.
        dq: f64,
    },
    /// Damping values of the wrong count.
    #[error(
        "network.damping: {given} values for {generators} generators (give 1 or {generators})"
    )]
    DampingCount {
        /// Values given.
        given: usize,
        /// Generators in service.
        generators: usize,
    },
    /// A damping value that is negative or not finite.
    #[error("network.damping: values must be finite and ≥ 0")]
    DampingValue,
    /// The reduced network does not reproduce the power flow at a generator.
    #[error(
        "network: the reduced network does not reproduce the power flow at the generator at \
         bus {bus} (gen[{index}]): |P_m − P_g| = {mismatch:.3e} p.u. above the tolerance \
         {tol:e} p.u.",
        tol = POWER_FLOW_TOLERANCE
    )]
    ReducedMismatch {
        /// The generator's bus id.
        bus: usize,
        /// The generator's position in the data.
        index: usize,
        /// `|P_m − P_g|`, p.u.
        mismatch: f64,
    },
    /// The Kron reduction is not finite.
    #[error("network: the reduced admittance matrix is not finite (singular network)")]
    SingularNetwork,
    /// A fault at a bus that is not in the network.
    #[error("fault bus {bus} is not in the network")]
    UnknownFaultBus {
        /// The bus id.
        bus: usize,
    },
    /// A perturbation of a bus without a generator.
    #[error("no generator at bus {bus}")]
    NoGeneratorAt {
        /// The bus id.
        bus: usize,
    },
    /// An input vector of the wrong length.
    #[error("{what}: expected {expected} values, found {found}")]
    Length {
        /// What was given (`"network input"`).
        what: &'static str,
        /// Values expected.
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// A scalar setting out of range.
    #[error("{what} = {value}: {reason}")]
    InvalidSetting {
        /// The setting.
        what: &'static str,
        /// Its value.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
}

/// `Result` with [`PlantError`].
pub type Result<T> = std::result::Result<T, PlantError>;

/// `x` as `0.5`, `1000000` or `1e-300`.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `" p.u."`, or nothing for a unitless value.
fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// `[lo, hi]`, or `(0, hi]` when `lo` is `f64::MIN_POSITIVE`.
fn range(lo: f64, hi: f64) -> String {
    if lo == f64::MIN_POSITIVE {
        format!("(0, {}]", num(hi))
    } else {
        format!("[{}, {}]", num(lo), num(hi))
    }
}
