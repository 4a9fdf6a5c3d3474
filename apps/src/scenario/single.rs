//! Scenario files (TOML) for one system, with validation that names the field.
//!
//! Schema (every field is shown in `apps/scenarios/grid.toml`):
//!
//! ```toml
//! name = "…"
//! [system]                      # either A and B, or A_c, B_c and T_s (ZOH, eq. (28))
//! A_c = [[…]]; B_c = [[…]]; T_s = 0.2
//! X = { lo = […], hi = […] }    # state constraints (box)
//! states = ["δ [deg]", "ω [rad/s]"]   # optional: state names (figure axes)
//! U = { lo = […], hi = […] }    # input constraints (box)
//! D = { lo = […], hi = […] }    # additive disturbance (box, must contain 0)
//! [lqr]  Q = [[…]]; R = [[…]]
//! [terminal] alpha = 0.1; region = { lo = […], hi = […] }   # Ξ: T⁰ must fit inside
//! [family] max_sets = 219; contains_points = [[…]]           # stopping criteria
//! [cost] convergence = 1.0; effort = 0.0                     # Remark 5
//! [study] x0 = […]; steps = 800; rng_seed = 1; runs = 500; border = 10; competitor = [2.5, 0.8]
//!         competitor_reading = "delta_in_radians"   # or "literal" (docs/thesis.md: the competitor [34])
//! [limits] max_memory_mb = 2048; max_steps = 1000000; max_sets = 10000   # optional
//! ```
//!
//! `[limits]` is the resource budget ([`crate::scenario::limits`]): `family.max_sets` and
//! `study.steps` are capped, and before anything is computed the run's memory is
//! estimated (up to `family.max_sets + 1` sets of `family.facet_cap` facets; for
//! `stmpc grid` every trajectory the study holds at once) and refused above
//! `max_memory_mb`, naming the field ([`Scenario::check_budget`]).

use crate::scenario::dynamics::DynamicsSpec;
use crate::scenario::limits::{family_bytes, Budget, Cap, Limits};
use serde::{Deserialize, Serialize};
use std::fmt;
use stmpc_engine::controller::Cost;
use stmpc_engine::family::FamilySettings;

/// A validation failure: the field path and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// Dotted path, e.g. `system.U`.
    pub path: String,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.reason)
    }
}

impl std::error::Error for ScenarioError {}

/// A [`ScenarioError`] at `path`.
pub(crate) fn err(path: &str, reason: impl Into<String>) -> ScenarioError {
    ScenarioError {
        path: path.to_string(),
        reason: reason.into(),
    }
}

/// An axis box `{lo ≤ x ≤ hi}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower bounds.
    pub lo: Vec<f64>,
    /// Upper bounds.
    pub hi: Vec<f64>,
}

impl BoxSpec {
    /// Checks `dim` finite bounds with `lo ≤ hi`; errors name `path` (and the
    /// coordinate, `path[i]`, of an inverted bound).
    ///
    /// # Errors
    /// A wrong number of bounds, a bound that is not finite, or `lo > hi`.
    pub fn validate(&self, path: &str, dim: usize) -> Result<(), ScenarioError> {
        if self.lo.len() != dim || self.hi.len() != dim {
            return Err(err(
                path,
                format!(
                    "expected {dim} bounds, found lo: {}, hi: {}",
                    self.lo.len(),
                    self.hi.len()
                ),
            ));
        }
        for (i, (l, h)) in self.lo.iter().zip(&self.hi).enumerate() {
            if !l.is_finite() || !h.is_finite() {
                return Err(err(path, format!("bound {i} is not finite")));
            }
            if l > h {
                let p = if dim > 1 {
                    format!("{path}[{i}]")
                } else {
                    path.to_string()
                };
                return Err(err(&p, format!("lower bound {l} above upper bound {h}")));
            }
        }
        Ok(())
    }
}

/// `[system]`: the dynamics and `X` ([`DynamicsSpec`], whose fields stand in this table),
/// the input bounds `U` and the disturbance box `D`.
///
/// Read and written through [`SystemTable`], the table as it stands in the file (one
/// flat struct instead of `#[serde(flatten)]`, so that an unknown key is reported with
/// the list of the keys the table accepts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "SystemTable", into = "SystemTable")]
#[allow(non_snake_case)]
pub struct SystemSpec {
    /// `A`, `B` or `A_c`, `B_c`, `T_s`, and `X`.
    pub dynamics: DynamicsSpec,
    /// Input constraints.
    pub U: BoxSpec,
    /// Disturbance.
    pub D: BoxSpec,
}

crate::scenario::dynamics::dynamics_table! {
    /// `[system]` as it stands in the file: [`DynamicsSpec`]'s keys, `U` and `D`.
    pub struct SystemTable => SystemSpec {
        /// Input constraints.
        pub U: BoxSpec,
        /// Disturbance.
        pub D: BoxSpec,
    }
}

/// `[lqr]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct LqrSpec {
    /// State weight.
    pub Q: Vec<Vec<f64>>,
    /// Input weight.
    pub R: Vec<Vec<f64>>,
}

/// `[terminal]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminalSpec {
    /// How `T⁰` is built: `"auto"` (the default: the mRPI outer approximation when every
    /// independent block has ≤ 2 states, else the maximal RPI set within
    /// `max_facets`), `"mrpi"` or `"max_rpi"`.
    #[serde(default)]
    pub kind: TerminalKind,
    /// mRPI α target.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Largest facet count of a maximal RPI `T⁰` chosen by `kind = "auto"`: a larger one
    /// is refused (read also under its former name `facet_budget`, deprecated).
    #[serde(default = "default_max_facets", alias = "facet_budget")]
    pub max_facets: usize,
    /// Iterations allowed to the maximal RPI set's finite determination.
    #[serde(default = "default_max_iter")]
    pub max_iter: usize,
    /// The region `T⁰` must fit in (default: `X`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<BoxSpec>,
}

fn default_alpha() -> f64 {
    stmpc_engine::terminal::MrpiSettings::default().alpha_target
}

/// The engine's automatic choice ([`stmpc_engine::design::TerminalSpec::auto`]).
fn default_auto() -> (usize, usize) {
    match stmpc_engine::design::TerminalSpec::auto() {
        stmpc_engine::design::TerminalSpec::Auto {
            max_facets,
            max_iter,
            ..
        } => (max_facets, max_iter),
        _ => (usize::MAX, 1),
    }
}

fn default_max_facets() -> usize {
    default_auto().0
}

fn default_max_iter() -> usize {
    default_auto().1
}

/// `terminal.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminalKind {
    /// By the system's structure and `max_facets`.
    #[default]
    Auto,
    /// The mRPI outer approximation (α target `alpha`).
    Mrpi,
    /// The maximal RPI set inside `Ξ ∩ {Kx ∈ U}` (`max_iter` iterations).
    MaxRpi,
}

/// `[study]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Initial state of the showcase run.
    pub x0: Vec<f64>,
    /// Steps simulated.
    pub steps: usize,
    /// Seed of the random number generator of the disturbance realisation (the key
    /// `seed` is read too).
    #[serde(default, alias = "seed")]
    pub rng_seed: u64,
    /// Monte Carlo runs of Table 3.3.1 (random `x₀` in the DoA, random disturbances).
    #[serde(default = "default_runs")]
    pub runs: usize,
    /// Initial states on the DoA border (Figs. 3.3.3, 3.3.4).
    #[serde(default = "default_border")]
    pub border: usize,
    /// The competitor's gains: `u = sat(−α(δ − δ*) − βω)` (the thesis's \[34\]: 2.5, 0.8).
    #[serde(default = "default_competitor")]
    pub competitor: [f64; 2],
    /// How \[34\]'s law reads the state ([`CompetitorReading`]; default
    /// `"delta_in_radians"`).
    #[serde(default)]
    pub competitor_reading: CompetitorReading,
}

/// How the competitor's law `u = sat(−α(δ − δ*) − βω)` of the thesis's reference \[34\]
/// reads the state. \[34\] states its law with δ in radians; the thesis's grid state has δ in
/// degrees (x₀ = [−50, 15]) and ω in rad/s (Ξ: |ω| ≤ 0.8 is "0.2 %" of ω_s = 377 rad/s).
/// With δ in radians the thesis's α = 2.5, β = 0.8 settle from x₀ in 9.8 s (seed: 12.8 s)
/// with a worst t_s of 62.4 s over Table 3.3.1's 500 runs (seed: 51.5 s); applied to the
/// degrees literally they take 115.2 s and 176 of the 500 runs never settle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompetitorReading {
    /// `u = sat(−α·(π/180)·δ − βω)`: δ converted from the state's degrees to \[34\]'s
    /// radians (the default).
    #[default]
    DeltaInRadians,
    /// `u = sat(−αδ − βω)` on the state as it is.
    Literal,
}

impl StudySpec {
    /// The gains `[α', β]` applied to the state: `α' = α·π/180` for
    /// [`CompetitorReading::DeltaInRadians`], `α` for [`CompetitorReading::Literal`].
    pub fn competitor_gains(&self) -> [f64; 2] {
        let [alpha, beta] = self.competitor;
        match self.competitor_reading {
            CompetitorReading::DeltaInRadians => [alpha.to_radians(), beta],
            CompetitorReading::Literal => [alpha, beta],
        }
    }
}

fn default_runs() -> usize {
    500
}

fn default_border() -> usize {
    10
}

fn default_competitor() -> [f64; 2] {
    [2.5, 0.8]
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Free text (choices and their reasons).
    #[serde(default)]
    pub description: String,
    /// The system.
    pub system: SystemSpec,
    /// LQR weights.
    pub lqr: LqrSpec,
    /// Terminal set.
    pub terminal: TerminalSpec,
    /// `[family]`: the engine's family settings themselves (every key optional, with
    /// the engine's defaults; unknown keys refused).
    pub family: FamilySettings,
    /// `[cost]`: the engine's on-line cost.
    pub cost: Cost,
    /// Showcase run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study: Option<StudySpec>,
    /// The resource budget.
    #[serde(default)]
    pub limits: Limits,
}

/// Which command a scenario's budget is checked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Run {
    /// `stmpc family`: the family, kept in memory and written as JSON.
    Family,
    /// `stmpc grid`: the family and the study's trajectories.
    Grid,
}

/// Bytes one step of a simulated trajectory holds with `n` states and `m` inputs
/// (measured state, state, disturbance and input vectors with their headers, the index
/// and the mode).
pub(crate) fn trajectory_step_bytes(n: usize, m: usize) -> f64 {
    let vec = |len: usize| 40.0 + 8.0 * len as f64;
    3.0 * vec(n) + vec(m) + 16.0
}

/// Checks a matrix's shape and finiteness; errors name `path[i][j]`.
pub(crate) fn matrix(
    path: &str,
    m: &[Vec<f64>],
    rows: Option<usize>,
    cols: Option<usize>,
) -> Result<(usize, usize), ScenarioError> {
    let r = m.len();
    let c = m.first().map_or(0, |x| x.len());
    if r == 0 || c == 0 {
        return Err(err(path, "matrix is empty"));
    }
    for (i, row) in m.iter().enumerate() {
        if row.len() != c {
            return Err(err(
                &format!("{path}[{i}]"),
                format!("row has {} entries, expected {c}", row.len()),
            ));
        }
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(err(&format!("{path}[{i}][{j}]"), "entry is not finite"));
        }
    }
    if rows.is_some_and(|x| x != r) || cols.is_some_and(|x| x != c) {
        return Err(err(
            path,
            format!(
                "expected {}×{}, found {r}×{c}",
                rows.unwrap_or(r),
                cols.unwrap_or(c)
            ),
        ));
    }
    Ok((r, c))
}

/// The `max_sets` and `facet_cap` of a fleet's or a network's table, checked by the
/// engine's rules for the family settings they become ([`FamilySettings::validate`]);
/// errors name `{table}.max_sets` and `{table}.facet_cap`.
pub(crate) fn check_family_counts(
    table: &str,
    max_sets: usize,
    facet_cap: usize,
) -> Result<(), ScenarioError> {
    FamilySettings {
        max_sets,
        facet_cap,
        ..FamilySettings::default()
    }
    .validate()
    .map_err(|e| {
        let e = setting_error(e, table);
        match e.path.strip_prefix("family.") {
            Some(key) => err(&format!("{table}.{key}"), e.reason),
            None => e,
        }
    })
}

/// An engine error about a setting as a scenario error at the key's path (the engine's
/// paths are the scenario's, except that `[terminal]` writes the mRPI's α target
/// `alpha`).
fn setting_error(e: stmpc_engine::EngineError, table: &str) -> ScenarioError {
    let path = match e.field_name().unwrap_or(table) {
        "terminal.alpha_target" | "terminal.mrpi.alpha_target" => "terminal.alpha",
        p => p,
    };
    err(path, e.reason())
}

impl Scenario {
    /// Parses and validates TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_with(text, &[])
    }

    /// Parses TOML text, applies the `--limit KEY=VALUE` overrides to its `[limits]`,
    /// validates.
    pub fn from_toml_with(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let mut s: Scenario = crate::scenario::parse::from_toml(text)?;
        s.limits.apply_all(overrides)?;
        s.validate()?;
        Ok(s)
    }

    /// The `(n, m)` of the system, validating shapes and values along the way (the
    /// `[terminal]`, `[family]` and `[cost]` tables by the engine's own checks).
    pub fn validate(&self) -> Result<(usize, usize), ScenarioError> {
        crate::output::names::check_name("name", &self.name)?;
        let sys = &self.system;
        let (n, m) = sys.dynamics.validate("system")?;
        sys.U.validate("system.U", m)?;
        sys.D.validate_disturbance("system.D", n)?;
        matrix("lqr.Q", &self.lqr.Q, Some(n), Some(n))?;
        matrix("lqr.R", &self.lqr.R, Some(m), Some(m))?;
        if let Some(r) = &self.terminal.region {
            r.validate("terminal.region", n)?;
        }
        crate::studies::design::terminal_spec(&self.terminal)
            .check(n)
            .map_err(|e| setting_error(e, "terminal"))?;
        self.family
            .check(n)
            .map_err(|e| setting_error(e, "family"))?;
        self.limits.cap(
            "family.max_sets",
            self.family.max_sets as u128,
            "sets",
            Cap::Sets,
        )?;
        self.cost.validate().map_err(|e| setting_error(e, "cost"))?;
        if let Some(st) = &self.study {
            if st.x0.len() != n || st.x0.iter().any(|v| !v.is_finite()) {
                return Err(err("study.x0", format!("expected {n} finite coordinates")));
            }
            if st.steps == 0 {
                return Err(err("study.steps", "must be at least 1"));
            }
            self.limits
                .cap("study.steps", st.steps as u128, "steps", Cap::Steps)?;
            if st.runs > 1_000_000 || st.border > 10_000 {
                return Err(err("study", "at most 10⁶ runs and 10⁴ border states"));
            }
            if st.competitor.iter().any(|v| !v.is_finite()) {
                return Err(err("study.competitor", "gains must be finite"));
            }
        }
        Ok((n, m))
    }

    /// Validates, then refuses a run whose estimated memory is over
    /// `limits.max_memory_mb`, naming the field that drives it.
    ///
    /// # Errors
    /// Validation, or the estimate over the budget, e.g. `family.max_sets: 10001 sets of
    /// up to 10000 facets (family.facet_cap) in 2-D needs ~2.2 GB, above the budget …`.
    pub fn check_budget(&self, run: Run) -> Result<(), ScenarioError> {
        let (n, m) = self.validate()?;
        let f = &self.family;
        let mut b = Budget::new(&self.limits);
        b.add(
            "family.max_sets",
            format!(
                "{} sets of up to {} facets (family.facet_cap) in {n}-D",
                f.max_sets as u128 + 1,
                f.facet_cap
            ),
            family_bytes(
                f.max_sets.saturating_add(1),
                f.facet_cap,
                n,
                run == Run::Family,
            ),
        );
        if let (Run::Grid, Some(st)) = (run, &self.study) {
            // the showcase pair, a pair per Monte Carlo thread, a border pair, the
            // figures' copy of the showcase and one stored path per border state
            let threads = rayon::current_num_threads();
            let held = 4 + 2 * threads;
            let per_step =
                held as f64 * trajectory_step_bytes(n, m) + 16.0 * (2 + st.border) as f64;
            b.add(
                "study.steps",
                format!(
                    "{} steps × {n} states ({held} trajectories at once, {} border paths)",
                    st.steps, st.border
                ),
                st.steps as f64 * per_step,
            );
        }
        b.check()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn shipped_scenarios_round_trip_through_serde() {
        for text in [
            include_str!("../../scenarios/grid.toml"),
            include_str!("../../scenarios/grid_seed_literal.toml"),
        ] {
            let s = Scenario::from_toml(text).unwrap();
            let back = Scenario::from_toml(&toml::to_string(&s).unwrap()).unwrap();
            assert_eq!(s, back);
            s.check_budget(Run::Grid).unwrap();
            s.check_budget(Run::Family).unwrap();
        }
    }

    /// The RNG seed of `[study]` was once written `seed`; that key still reads as
    /// `rng_seed`.
    #[test]
    fn the_old_seed_key_reads_as_rng_seed() {
        let old = include_str!("../../scenarios/grid.toml");
        assert!(old.contains("\nseed = 1\n"));
        let s = Scenario::from_toml(old).unwrap();
        let new = old.replace("\nseed = 1\n", "\nrng_seed = 1\n");
        assert_eq!(Scenario::from_toml(&new).unwrap(), s);
        assert_eq!(s.study.as_ref().map(|st| st.rng_seed), Some(1));
    }

    /// The reproducers of issue 11 are refused up front (nothing is allocated: only the
    /// estimate runs), and raising `[limits]` admits them.
    #[test]
    fn steps_and_sets_over_the_budget_are_refused_up_front() {
        let base = Scenario::from_toml(include_str!("../../scenarios/grid.toml")).unwrap();
        let mut s = base.clone();
        s.study.as_mut().unwrap().steps = 10_000_000;
        let e = s.check_budget(Run::Grid).unwrap_err();
        assert_eq!(e.path, "study.steps");
        assert!(
            e.reason
                .contains("10000000 steps above limits.max_steps = 1000000"),
            "{e}"
        );
        s.limits.max_steps = 10_000_000;
        let e = s.check_budget(Run::Grid).unwrap_err();
        assert_eq!(e.path, "study.steps");
        assert!(
            e.reason.starts_with("10000000 steps × 2 states (")
                && e.reason.contains(" needs ~")
                && e.reason.contains("above the budget of ~2.0 GB")
                && e.reason.contains("raise limits.max_memory_mb"),
            "{e}"
        );
        // the family command never simulates: its budget ignores [study]
        s.check_budget(Run::Family).unwrap();
        s.limits.max_memory_mb = 1 << 20;
        s.check_budget(Run::Grid).unwrap();

        let mut s = base.clone();
        s.family.max_sets = usize::MAX;
        let e = s.check_budget(Run::Family).unwrap_err();
        assert_eq!(e.path, "family.max_sets");
        assert!(e.reason.contains("above limits.max_sets = 10000"), "{e}");
        s.family.max_sets = 10_000;
        let e = s.check_budget(Run::Family).unwrap_err();
        assert!(
            e.reason
                .starts_with("10001 sets of up to 10000 facets (family.facet_cap) in 2-D needs ~"),
            "{e}"
        );
        s.family.facet_cap = 500;
        s.check_budget(Run::Family).unwrap();
        s.family.facet_cap = 0;
        assert_eq!(s.validate().unwrap_err().path, "family.facet_cap");
    }
}

/// `cases` from a fixed RNG seed; `STMPC_FUZZ_CASES` and `STMPC_PROPTEST_SEED` override
/// (long fuzzing runs: `STMPC_FUZZ_CASES=2000000 cargo test --release -p stmpc-apps fuzz`).
#[cfg(test)]
pub(crate) fn fuzz_config(cases: u32, default_rng_seed: u64) -> proptest::prelude::ProptestConfig {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    proptest::prelude::ProptestConfig {
        cases: env("STMPC_FUZZ_CASES").map_or(cases, |c| c as u32),
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            env("STMPC_PROPTEST_SEED").unwrap_or(default_rng_seed),
        ),
        failure_persistence: None,
        ..proptest::prelude::ProptestConfig::default()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod fuzz {
    use super::*;
    use proptest::prelude::*;

    fn config(cases: u32) -> ProptestConfig {
        fuzz_config(cases, 0xf022)
    }

    proptest! {
        #![proptest_config(config(512))]
        /// Arbitrary text never panics the loader.
        #[test]
        fn arbitrary_text_never_panics(text in ".{0,400}") {
            let _ = Scenario::from_toml(&text);
        }

        /// The shipped scenario with one byte replaced never panics the loader.
        #[test]
        fn mutated_scenario_text_never_panics(pos in 0usize..1500, byte in 0u8..128) {
            let mut text = include_str!("../../scenarios/grid.toml").as_bytes().to_vec();
            let p = pos % text.len();
            text[p] = byte;
            let _ = Scenario::from_toml(&String::from_utf8_lossy(&text));
        }
    }

    /// Values of every kind for a key: 0, negatives, NaN, ±∞, 1e308, 2⁶³ and beyond,
    /// integers and floats where the other is expected, strings, booleans, arrays,
    /// tables, a 10⁶-character string.
    fn hostile_values() -> Vec<String> {
        let mut v: Vec<String> = [
            "0",
            "-1",
            "-0.0",
            "1",
            "3",
            "4",
            "2.5",
            "1e-300",
            "nan",
            "-nan",
            "inf",
            "-inf",
            "1e308",
            "9.3e18",
            "9223372036854775807",
            "9223372036854775808",
            "18446744073709551616",
            "-9223372036854775808",
            "\"free\"",
            "\"nested\"",
            "\"NESTED\"",
            "\"\"",
            "\"1\"",
            "true",
            "[]",
            "[1, 2]",
            "{}",
            "{ a = 1 }",
            "1979-05-27",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.push(format!("\"{}\"", "x".repeat(1_000_000)));
        v
    }

    /// The grid scenario with `max_sets = 3`.
    fn small_grid() -> String {
        include_str!("../../scenarios/grid.toml").replace("max_sets = 219", "max_sets = 3")
    }

    /// The grid scenario, `max_sets = 3`, with `key = value` under `[family]` (`T_s`,
    /// `name`: in place of the scenario's own).
    fn with_key(key: &str, value: &str) -> String {
        let base = small_grid();
        match key {
            "T_s" => base.replace("T_s = 0.2", &format!("T_s = {value}")),
            "name" => base.replacen(
                "name = \"grid-generator (seed bounds × 0.1)\"",
                &format!("name = {value}"),
                1,
            ),
            _ => base.replace("max_sets = 3", &format!("max_sets = 3\n{key} = {value}")),
        }
    }

    /// Loads `text` and, when it validates, designs it: an error or a design, never a
    /// panic. A `T_s` past 1e30 is only loaded: the matrix exponential's cost for such a
    /// step is another check's (the model translation's bound), not this loader's.
    fn load_and_design(text: &str) -> Result<(), String> {
        let s = Scenario::from_toml(text).map_err(|e| e.to_string())?;
        let ts = s.system.dynamics.T_s.unwrap_or(0.0);
        if ts > 1e30 {
            return Ok(());
        }
        crate::studies::design::design(&s, &mut |_, _| {})
            .map(|_| ())
            .map_err(|e| format!("{e:#}"))
    }

    /// Every hostile value of every new key (`facet_budget`, `vertex_budget`, `inner`,
    /// `time_budget_s`, `disturbance_margin`, `T_s`, the scenario `name`, and the keys
    /// `[family]` takes from the engine's type: `facet_cap`, `method`, `contains_points`,
    /// `volume_samples`, `numerics.*`) loads and designs, or is refused
    /// with an error naming the key; none panics, and no error repeats a 10⁶-character
    /// value.
    #[test]
    fn every_hostile_value_of_the_new_keys_is_an_error_or_a_design() {
        let keys = [
            "facet_budget",
            "vertex_budget",
            "inner",
            "time_budget_s",
            "disturbance_margin",
            "T_s",
            "name",
            "facet_cap",
            "method",
            "contains_points",
            "volume_samples",
            "numerics.threads",
            "numerics.lp",
            "numerics.tol.eps",
            "numerics.tol.angle",
        ];
        for key in keys {
            for value in hostile_values() {
                let mut text = with_key(key, &value);
                if key == "vertex_budget" {
                    // needs a facet budget to be more than refused for lacking one
                    text = text.replace("max_sets = 3", "max_sets = 3\nfacet_budget = 8");
                }
                let shown = &value[..value.len().min(40)];
                let r = std::panic::catch_unwind(|| load_and_design(&text));
                let r = r.unwrap_or_else(|_| panic!("{key} = {shown}: panicked"));
                if let Err(e) = r {
                    assert!(
                        e.contains(key),
                        "{key} = {shown}: the error does not name it: {e}"
                    );
                    assert!(
                        e.len() < 10_000,
                        "{key} = {shown}: an error of {} bytes",
                        e.len()
                    );
                }
            }
        }
    }

    proptest! {
        #![proptest_config(config(64))]
        /// The new keys together, each absent or any hostile value: an error or a
        /// design, never a panic.
        #[test]
        fn hostile_combinations_of_the_new_keys_never_panic(
            picks in prop::collection::vec(prop::option::of(0usize..64), 5),
        ) {
            let values = hostile_values();
            let keys = ["facet_budget", "vertex_budget", "inner", "time_budget_s", "disturbance_margin", "T_s"];
            let mut text = small_grid();
            for (key, pick) in keys.iter().zip(&picks) {
                if let Some(i) = pick {
                    // the 10⁶-character string is the exhaustive test's: kept cheap here
                    let v = &values[i % (values.len() - 1)];
                    text = match *key {
                        "T_s" => text.replace("T_s = 0.2", &format!("T_s = {v}")),
                        _ => text.replace("max_sets = 3", &format!("max_sets = 3\n{key} = {v}")),
                    };
                }
            }
            let r = std::panic::catch_unwind(|| load_and_design(&text));
            prop_assert!(r.is_ok(), "panicked on {text}");
        }
    }

    proptest! {
        #![proptest_config(config(48))]
        /// Structured scenarios with arbitrary numbers never panic the whole design
        /// (loader, system, RCI check, LQR, T⁰, family): they succeed or return an error.
        #[test]
        fn arbitrary_numbers_never_panic_the_design(
            u in -0.5f64..10.0, d1 in -0.01f64..0.2, d2 in -0.01f64..0.2, q in -0.2f64..5.0,
            r in -0.2f64..5.0, ts in -0.05f64..1.0, alpha in -0.05f64..1.05, xi in 0.0f64..2.0, n in 0usize..40,
        ) {
            let mut s = Scenario::from_toml(include_str!("../../scenarios/grid.toml")).unwrap();
            s.system.U = BoxSpec { lo: vec![-u], hi: vec![u] };
            s.system.D = BoxSpec { lo: vec![-d1, -d2], hi: vec![d1, d2] };
            s.lqr.Q = vec![vec![q, 0.0], vec![0.0, 1.0]];
            s.lqr.R = vec![vec![r]];
            s.system.dynamics.T_s = Some(ts);
            s.terminal.alpha = alpha;
            s.terminal.region = Some(BoxSpec { lo: vec![-200.0, -xi], hi: vec![200.0, xi] });
            s.family.max_sets = n;
            let _ = crate::studies::design::design(&s, &mut |_, _| {});
        }
    }
}
