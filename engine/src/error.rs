//! The crate's one error type.

use stmpc_geometry::GeometryError;
use thiserror::Error;

/// Everything that can go wrong in `stmpc-engine` (setup errors; outcomes of iterative
/// algorithms are statuses, e.g. [`crate::family::FamilyStatus`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EngineError {
    /// A geometric operation failed.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A matrix has the wrong shape.
    #[error("{what}: expected {expected_rows}×{expected_cols}, found {rows}×{cols}")]
    Shape {
        /// The matrix concerned (`"A"`, `"B"`, `"Q"`, …).
        what: &'static str,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// A vector or set given to a public entry point does not have the dimension of the
    /// system (the state's `n` or the input's `m`).
    #[error("{what}: expected dimension {expected}, found {found}")]
    Dimension {
        /// The argument (`"Ξ (Design::require)"`, `"state x"`, …).
        what: &'static str,
        /// The dimension it must have.
        expected: usize,
        /// The dimension it has.
        found: usize,
    },
    /// A matrix or vector entry is NaN or infinite.
    #[error("{what}: entry ({row}, {col}) is not finite ({value})")]
    NonFinite {
        /// The matrix concerned.
        what: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// Value.
        value: f64,
    },
    /// A real-valued setting is out of range.
    #[error("{what} = {value}: {reason}")]
    InvalidSetting {
        /// The setting.
        what: &'static str,
        /// Its value.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A count setting (a number of sets, facets or terms, a row index, a dimension) is
    /// out of range, or does not suit the method asked for.
    #[error("{what} = {value}: {reason}")]
    InvalidCount {
        /// The setting.
        what: &'static str,
        /// Its value.
        value: usize,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A count setting is below the least value its rule allows for the system
    /// (`family.facet_budget = 3 is below 2n = 4: …`).
    #[error("{what} = {value} is below {rule} = {least}: {reason}")]
    BelowBound {
        /// The setting.
        what: &'static str,
        /// Its value.
        value: usize,
        /// The least value allowed.
        least: usize,
        /// The rule, in words (`"2n"`, `"n + 1"`).
        rule: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The thread pool asked for by [`stmpc_geometry::Numerics::threads`] could not be
    /// started.
    #[error("could not start a pool of {threads} threads: {reason}")]
    ThreadPool {
        /// The thread count asked for.
        threads: usize,
        /// What rayon reported.
        reason: String,
    },
    /// `Q` is not symmetric positive semidefinite.
    #[error("LQR weight Q is not symmetric positive semidefinite (smallest eigenvalue {min_eigenvalue:e}, asymmetry {asymmetry:e})")]
    QNotPsd {
        /// Smallest eigenvalue of the symmetric part.
        min_eigenvalue: f64,
        /// `max |Q − Qᵀ|`.
        asymmetry: f64,
    },
    /// `R` is not symmetric positive definite.
    #[error(
        "LQR weight R is not symmetric positive definite (smallest eigenvalue {min_eigenvalue:e})"
    )]
    RNotPd {
        /// Smallest eigenvalue of the symmetric part.
        min_eigenvalue: f64,
    },
    /// `(A, B)` is not stabilisable to working precision: for an eigenvalue on or outside
    /// the unit circle, the PBH matrix `[A − λI, B]` has a smallest singular value below
    /// the relative rank threshold `1e-10·max(1, max|A|, max|B|)` (PBH test).
    #[error("(A, B) is not stabilisable: the mode λ = {re} + {im}i (|λ| = {modulus}) fails the PBH rank test to working precision: σ_min([A − λI, B]) = {sigma_min:e} is below the threshold 1e-10·max(1, max|A|, max|B|) = {threshold:e} (max(1, max|A|, max|B|) = {scale:e}); the mode is uncontrollable, or too weakly controllable relative to the size of A and B (rescale the model, e.g. a smaller sampling time T_s or other units)")]
    NotStabilizable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// `|λ|`.
        modulus: f64,
        /// Smallest singular value of `[A − λI, B]`.
        sigma_min: f64,
        /// The threshold `σ_min` was compared with.
        threshold: f64,
        /// `max(1, max|A|, max|B|)`.
        scale: f64,
    },
    /// The Riccati iteration failed to converge.
    #[error("the discrete algebraic Riccati equation did not converge after {iterations} doubling steps (residual {residual:e})")]
    RiccatiDiverged {
        /// Iterations run.
        iterations: usize,
        /// Last residual.
        residual: f64,
    },
    /// The closed loop `A + BK` is not Schur stable.
    #[error("the terminal gain does not stabilise the system: spectral radius of A + BK is {spectral_radius}")]
    UnstableClosedLoop {
        /// `ρ(A + BK)`.
        spectral_radius: f64,
    },
    /// A gain given to the inverse LQR does not stabilise `(A, B)`, so it is no LQR gain.
    #[error("the gain K is no LQR gain: it does not stabilise (A, B), the spectral radius of A + BK is {spectral_radius}")]
    GainNotStabilising {
        /// `ρ(A + BK)`.
        spectral_radius: f64,
    },
    /// No weights of the structures tried reproduce a gain within the tolerance.
    #[error("no LQR weights (diagonal or full Q, the given R) reproduce the gain K: the nearest gives max |K(Q, R) − K| = {gain_error:e} > {tolerance:e} (gain-condition residual {residual:e})")]
    NotInverseOptimal {
        /// `max |K(Q, R) − K|` of the nearest weights found.
        gain_error: f64,
        /// The tolerance asked for.
        tolerance: f64,
        /// The residual of the gain condition `(R + BᵀPB)K + BᵀPA = 0` at the optimum.
        residual: f64,
    },
    /// `(x_eq, u_eq)` is not an equilibrium or lies outside its constraint set.
    #[error("the equilibrium is not admissible: {check} fails for {set} by {margin:e} (tolerance {tolerance:e}){hint}")]
    EquilibriumNotAdmissible {
        /// What is checked (`"x_eq ∈ X"`, `"u_eq ∈ U"`, `"A·x_eq + B·u_eq = x_eq"`).
        check: &'static str,
        /// The set or equation concerned (`"X"`, `"U"`, `"the dynamics"`).
        set: &'static str,
        /// The violation (distance outside the set, or `‖A x_eq + B u_eq − x_eq‖∞`).
        margin: f64,
        /// The tolerance it exceeds.
        tolerance: f64,
        /// What to change, if known (starts with `"; "`).
        hint: String,
    },
    /// A set required to contain another does not.
    #[error("{inner} ⊄ {outer}: violated by {violation:.6} along row {row} of {outer} (normal {normal:?})")]
    RequirementViolated {
        /// The contained set (e.g. `"T⁰"`, `"K·T⁰"`).
        inner: &'static str,
        /// The containing set (e.g. `"Ξ"`, `"U"`).
        outer: &'static str,
        /// Row of the containing set most violated.
        row: usize,
        /// Its normal.
        normal: Vec<f64>,
        /// `h_inner(aᵢ) − bᵢ`.
        violation: f64,
    },
    /// A computed set could not be proved inside the region it must lie in.
    #[error("{set} is not proved inside {region}: {reason}")]
    NotProved {
        /// The set that was to be proved.
        set: &'static str,
        /// Where it was to lie.
        region: &'static str,
        /// What the proof found.
        reason: String,
    },
    /// No robust control invariant set exists in the required region.
    #[error("no robust control invariant set exists inside {region}: {explanation}")]
    NoInvariantSet {
        /// The region.
        region: &'static str,
        /// What fails, with numbers, and what would make it feasible.
        explanation: String,
    },
    /// The mRPI iteration hit its cap on `s`.
    #[error(
        "the mRPI outer approximation needs more than s = {s_max} terms (α°({s_max}) = {alpha})"
    )]
    MrpiNotConverged {
        /// The cap.
        s_max: usize,
        /// The α reached.
        alpha: f64,
    },
    /// The state is outside the domain of attraction `⋃ Tˡ`.
    #[error("state {state:?} is outside the domain of attraction (outside T^{n_sets_minus_one}, violation {violation:e})")]
    OutsideDomain {
        /// The state.
        state: Vec<f64>,
        /// `N`.
        n_sets_minus_one: usize,
        /// Distance outside the largest set.
        violation: f64,
    },
    /// The online optimisation failed and no fallback input could be found.
    #[error("no feasible input at set index {index}: {reason}")]
    NoFeasibleInput {
        /// The index `l`.
        index: usize,
        /// Why.
        reason: String,
    },
    /// A QP/LP solver broke down.
    #[error("QP solver {backend} failed: {reason}")]
    Solver {
        /// Backend name.
        backend: &'static str,
        /// Reason.
        reason: String,
    },
    /// A serialised family could not be read.
    #[error("family file: {0}")]
    Format(String),
    /// A stage of [`crate::design::Design::build`] failed: the stage and its error.
    #[error("{stage}: {error}")]
    Design {
        /// The stage (which check or construction).
        stage: crate::design::DesignStage,
        /// What failed there, with its numbers.
        error: Box<EngineError>,
    },
    /// The zero-order hold of a continuous-time model at a sampling time too long for
    /// double precision ([`crate::LtiSystem::discretize`]).
    #[error("T_s = {ts:?}: the zero-order hold e^([A_c B_c; 0 0]·T_s) is beyond double precision (‖[A_c B_c]‖₁·T_s = {norm:e}; the norm or the exponential is not a finite double): choose a smaller T_s")]
    SamplingTimeTooLong {
        /// `T_s`.
        ts: f64,
        /// `‖[A_c B_c]‖₁·T_s` (infinite when it overflows).
        norm: f64,
    },
    /// A matrix exponential `e^M` beyond double precision: `‖M‖₁` or `e^M` is not
    /// finite.
    #[error("matrix exponential e^M with ‖M‖₁ = {norm:e}: the norm or the exponential is not a finite double")]
    ExponentTooLarge {
        /// `‖M‖₁`.
        norm: f64,
    },
    /// A stage of the design stopped before it had a result: the time budget
    /// ([`crate::family::FamilySettings::time_budget_s`]) ran out or a stop was requested
    /// ([`crate::family::FamilySettings::stop`]). (A family that stops so is no error: it
    /// keeps its sets and says so in its status.)
    #[error("{stage}: {reason}")]
    Stopped {
        /// The stage that stopped (the terminal set, the requirement checks).
        stage: crate::design::DesignStage,
        /// Why.
        reason: crate::design::StopReason,
    },
    /// A field of [`crate::design::DesignSettings`] is out of range
    /// ([`crate::design::DesignSettings::validate_for`]): its path and the error.
    #[error("{error}")]
    Setting {
        /// The field path in the settings (`family.max_sets`, `terminal.alpha_target`,
        /// `cost.convergence`, `x_eq`, …).
        field: String,
        /// What is wrong with it.
        error: Box<EngineError>,
    },
    /// A progress hook of [`crate::design::Design::build`] stopped the design.
    #[error("the design was stopped by its progress hook after T⁰")]
    DesignStopped,
    /// The system has no equilibrium for the requested target.
    #[error("no equilibrium reaches target {target:?}: residual {residual:e}")]
    NoEquilibrium {
        /// The target.
        target: Vec<f64>,
        /// Least-squares residual.
        residual: f64,
    },
}

/// `Ok` when `found == expected`, else [`EngineError::Dimension`] naming `what`.
pub(crate) fn check_dimension(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(EngineError::Dimension {
            what,
            expected,
            found,
        })
    }
}

impl EngineError {
    /// The setting or matrix an error names (`what` of [`EngineError::InvalidSetting`],
    /// [`EngineError::InvalidCount`], [`EngineError::Shape`],
    /// [`EngineError::NonFinite`]; the field of [`EngineError::Setting`]), if any.
    pub fn field_name(&self) -> Option<&str> {
        match self {
            EngineError::InvalidSetting { what, .. }
            | EngineError::InvalidCount { what, .. }
            | EngineError::BelowBound { what, .. }
            | EngineError::Shape { what, .. }
            | EngineError::NonFinite { what, .. } => Some(what),
            EngineError::Setting { field, .. } => Some(field),
            _ => None,
        }
    }

    /// The message without the name of the setting it is about, for a front end that
    /// names the setting in its own words (a scenario key, a Python keyword): `1.5 must
    /// lie in (0, 1)`, `7 is below 2n = 8: …`, `expected 2 coordinates, found 1`; the
    /// whole message for the other errors. [`EngineError::Setting`] gives its error's.
    ///
    /// ```
    /// use stmpc_engine::EngineError;
    /// let e = EngineError::InvalidCount { what: "family.max_sets", value: 0, reason: "must be ≥ 1" };
    /// assert_eq!(e.to_string(), "family.max_sets = 0: must be ≥ 1");
    /// assert_eq!(e.reason(), "0 must be ≥ 1");
    /// ```
    pub fn reason(&self) -> String {
        match self {
            EngineError::Setting { error, .. } => error.reason(),
            EngineError::InvalidSetting { value, reason, .. } if reason.starts_with("must") => {
                format!("{value} {reason}")
            }
            EngineError::InvalidSetting { reason, .. } => reason.to_string(),
            EngineError::InvalidCount { value, reason, .. } => format!("{value} {reason}"),
            EngineError::BelowBound {
                value,
                least,
                rule,
                reason,
                ..
            } => format!("{value} is below {rule} = {least}: {reason}"),
            EngineError::Dimension {
                expected, found, ..
            } => format!("expected {expected} coordinates, found {found}"),
            e => e.to_string(),
        }
    }
}

/// Shorthand for results in this crate.
pub type Result<T, E = EngineError> = std::result::Result<T, E>;
