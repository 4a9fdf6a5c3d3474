//! Independent certification of a family.
//!
//! [`certify`] re-checks, without using any of the family construction code:
//! * the equilibrium: `‖A x_eq + B u_eq − x_eq‖∞ ≤ ε_X`, `u_eq ∈ U`, `x_eq ∈ T⁰`;
//! * `Tˡ ⊆ X` for every `l` (so also `T⁰ ⊆ X`);
//! * nesting `Tˡ⁻¹ ⊆ Tˡ` (support-function containment) when the family is stored as
//!   nested (`nested = true`: its on-line index is a binary search); a family stored as
//!   not nested (a free inner approximation under a facet budget,
//!   [`crate::family::InnerMode::Free`]) needs only the `Pre` property below, since the
//!   index `min{l : x ∈ Tˡ}` then drops by one per step whatever the nesting;
//! * the `Pre` property vertex by vertex: for every vertex `v` of `Tˡ` (`l ≥ 1`), some
//!   `u ∈ U` with `A v + B u ∈ T̃ˡ⁻¹` (how it is found depends on the method, below), and
//!   the robustness `T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹`
//!   is checked by support functions; by convexity the vertices suffice. The vertices
//!   are enumerated with a threshold a hundred times below `ε_X`'s
//!   ([`enumerate_fine`]): with the default enumeration, sets with features near the
//!   tolerance (generator4's families have ~40 % degenerate vertices) had vertices
//!   outside their set by up to `2·10⁻⁸`, which the LPs then reported as `Pre`
//!   failures of that size. How far the checked vertices lie outside their sets is
//!   reported ([`Certificate::vertex_residual`]);
//! * invariance of `T⁰` under the terminal law `u = K(x − x_eq) + u_eq`, in deviation
//!   coordinates and including the equilibrium residual `r = A x_eq + B u_eq − x_eq`:
//!   `A_K (T⁰ − x_eq) ⊕ D ⊕ {r} ⊆ T⁰ − x_eq` and `K (T⁰ − x_eq) + u_eq ⊆ U`;
//! * the stored status against the sets: `Converged` needs `N ≥ 1` and the fixed point
//!   `Tᴺ ⊆ Tᴺ⁻¹` (with nesting, `Tᴺ = Tᴺ⁻¹`), `NotNested` is always a failure, a
//!   stored `nested = true` must hold for the sets, `Failed { index }` and `Budget { index }`
//!   must be `N + 1` and `FacetCap { facets }` the facet count of `Tᴺ`.
//!
//! # Methods
//!
//! `Method::Fast` (the default, module `fast`) enumerates every set's vertices once and
//! reads supports from them, and proves the `Pre` property at a vertex by a witness input
//! evaluated directly; `Method::Lp` is the reference (an LP per support value, a Clarabel
//! LP per vertex); both decide the same statements with the same tolerances.
//! `Method::Exact` (module `exact`) decides the safety checks in rational arithmetic with
//! zero tolerance; its statement is stated in that module.
//!
//! Nothing here assumes that a set is the exact `Pre(T̃ˡ⁻¹) ∩ X`: a set replaced by an
//! inner approximation under a facet budget ([`crate::family::InnerApproximation`]) is
//! checked like every other (the vertex LPs prove it lies in `Pre(T̃ˡ⁻¹)`, nesting and
//! `Tˡ ⊆ X` hold or fail on the set as stored), and a `Converged` status only needs the
//! stored fixed point `Tᴺ ⊆ Tᴺ⁻¹`. The records of the approximations must name sets of the
//! file with their stored facet counts.
//!
//! # Scale and sign convention
//!
//! Every margin is a signed Euclidean distance in the coordinates of the set it is
//! measured against (rows are unit-norm): `maxᵢ (h_inner(aᵢ) − bᵢ)` over the rows
//! `aᵢ·x ≤ bᵢ` of the containing set, so a margin `≤ 0` means the check holds with that
//! much room and a positive margin is the distance by which it is violated. A check
//! passes when its margin is at most its tolerance:
//!
//! ```text
//! ε_X = 10 · eps · σ_X,   σ_X = max(1, maxⱼ max(|loⱼ|, |hiⱼ|))  over X's bounding box
//! ε_U = 10 · eps · σ_U,   σ_U  the same for U
//! ```
//!
//! with `eps` the **verifier's** relative distance tolerance: the policy the caller passes
//! (`1e-9` by default: [`Tolerance::DEFAULT`]), never the one the family records
//! (`family.numerics.tol`), which the file under test could loosen (a family file with
//! `eps = 1e-3` would otherwise excuse a facet moved out by `0.15`). The family's own
//! `eps` is reported beside it ([`Certificate::family_eps`]).
//! The scales depend on the **system only**: the bounding box of `X` is the tightest
//! one (support LPs), so redundant rows of `X` do not change it, and nothing in the
//! family under test can enlarge it. State-space checks use `ε_X`, input-space checks
//! (`u_eq ∈ U`, `K T⁰ ⊆ U`) use `ε_U`. The factor 10 allows for the independent LP
//! solver's own accuracy. [`Certificate::relative`] divides a margin by its scale.
//!
//! # On-line inputs
//!
//! The certificate proves that some `u ∈ U` exists at every vertex. The on-line
//! controller ([`crate::controller`]) projects every input it returns onto `U` (a
//! clamp for box-shaped `U`), so inputs are in `U` exactly; the projection moves an input
//! by at most the QP's feasibility tolerance, which moves `Ax + Bu` by at most
//! `‖B‖` times that — far below `ε_X` — and every decision reports the distance moved
//! ([`crate::controller::Decision::u_projection`]).
//!
//! The report gives the worst margin of each check and a [`Failure`] (naming the set
//! and the check) for every check that does not hold.

use crate::family::{Family, FamilyStatus};
use crate::system::LtiSystem;
use crate::Result;
use faer::Mat;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use stmpc_geometry::lp::{maximize, DenseRows, LpBackend, LpStatus};
use stmpc_geometry::ops::containment::containment_margin;
use stmpc_geometry::ops::vertices::{enumerate_fine, vertices_fine_as_given};
use stmpc_geometry::Deadline;
use stmpc_geometry::{HPolytope, LinearMap, MinkowskiSum, Tolerance};

mod exact;
mod fast;
mod kernel;

pub use exact::{ExactMargin, MAX_EXACT_WORK};

/// How the checks of a certificate are computed. Both decide the same statements with
/// the same tolerances; the fast path is tested against the reference on random
/// families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Every set's vertices enumerated once and read by every check; the `Pre` check by
    /// a witness input from a small solver, evaluated directly, the reference LP only
    /// where a witness does not pass (module `fast`; the default).
    #[default]
    Fast,
    /// The reference: one LP per support value (the crate's simplex) and one general LP
    /// per vertex (Clarabel, an independent solver).
    Lp,
    /// Every safety check decided in rational arithmetic on the stored numbers, with
    /// zero tolerance (module `exact`: the statement proved; exact vertices, inputs
    /// found in floating point and verified exactly).
    Exact,
}

impl Method {
    /// The name used on the command line and in reports (`fast`, `lp`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Fast => "fast",
            Method::Lp => "lp",
            Method::Exact => "exact",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "fast" => Ok(Method::Fast),
            "lp" => Ok(Method::Lp),
            "exact" => Ok(Method::Exact),
            other => {
                let shown: String = other.chars().take(40).collect();
                let cut = if shown.len() < other.len() { "…" } else { "" };
                Err(format!(
                    "certification method {shown:?}{cut}: expected \"fast\", \"lp\" or \"exact\""
                ))
            }
        }
    }
}

/// The margins of the checks of one set `Tˡ`, before they are compared with the
/// tolerances ([`Certificate::merge`]).
struct SetChecks {
    state: f64,
    nesting: Option<f64>,
    robust: Option<f64>,
    /// The worst `Pre` margin and the vertex it was found at.
    pre: Option<(f64, Vec<f64>)>,
    residual: f64,
    vertices: usize,
}

fn yes() -> bool {
    true
}

/// One check of the certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// `‖A x_eq + B u_eq − x_eq‖∞ ≤ ε_X`.
    Equilibrium,
    /// `u_eq ∈ U`.
    EquilibriumInput,
    /// `x_eq ∈ T⁰`.
    EquilibriumInTerminal,
    /// `Tˡ ⊆ X`.
    StateConstraint,
    /// `Tˡ⁻¹ ⊆ Tˡ`.
    Nesting,
    /// `T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹`.
    Robust,
    /// Every vertex of `Tˡ` reaches `T̃ˡ⁻¹` with some `u ∈ U`.
    Pre,
    /// `A_K T⁰ ⊕ D ⊕ {r} ⊆ T⁰` (deviation coordinates).
    Invariance,
    /// `K T⁰ + u_eq ⊆ U`.
    TerminalInput,
    /// The stored status, count and flags agree with the sets.
    Status,
    /// A set could not be processed (unbounded, empty, dimension).
    Geometry,
    /// The stored design hash does not match the file's content.
    DesignHash,
    /// The stored system differs from the scenario it is compared with.
    Scenario,
}

impl std::fmt::Display for Check {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Check::Equilibrium => "equilibrium (A·x_eq + B·u_eq = x_eq)",
            Check::EquilibriumInput => "equilibrium input (u_eq ∈ U)",
            Check::EquilibriumInTerminal => "equilibrium state (x_eq ∈ T⁰)",
            Check::StateConstraint => "state constraints (Tˡ ⊆ X)",
            Check::Nesting => "nesting (Tˡ⁻¹ ⊆ Tˡ)",
            Check::Robust => "robust target (T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹)",
            Check::Pre => "Pre (every vertex reaches the previous set with some u ∈ U)",
            Check::Invariance => "terminal invariance (A_K·T⁰ ⊕ D ⊆ T⁰)",
            Check::TerminalInput => "terminal input (K·T⁰ + u_eq ⊆ U)",
            Check::Status => "status",
            Check::Geometry => "geometry",
            Check::DesignHash => "design hash",
            Check::Scenario => "scenario",
        })
    }
}

/// A check that does not hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// Which check.
    pub check: Check,
    /// The set index `l` (of `Tˡ`) concerned, if the check is about one set.
    pub set: Option<usize>,
    /// The margin found (a distance, `> tolerance`; `+∞` when not computable).
    pub margin: f64,
    /// The tolerance it was compared with.
    pub tolerance: f64,
    /// What fails, in words, naming the set and the check.
    pub message: String,
}

/// The outcome of [`certify`]; every margin is `≤` its tolerance when the family is
/// certified (module docs: sign convention and scales).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// All checks passed.
    pub certified: bool,
    /// `σ_X`: the largest coordinate magnitude of X's bounding box (at least 1).
    pub scale: f64,
    /// `σ_U`: the same for U.
    pub input_scale: f64,
    /// `ε_X = 10·eps·σ_X`, the tolerance of every state-space check.
    pub tolerance: f64,
    /// `ε_U = 10·eps·σ_U`, the tolerance of the input-space checks.
    pub input_tolerance: f64,
    /// The verifier's relative tolerance `eps` (its own policy, the default or the
    /// caller's: never the family's own, which a file could loosen; module docs).
    #[serde(default)]
    pub eps: f64,
    /// The `eps` the family records it was computed with (`family.numerics.tol.eps`),
    /// reported beside the verifier's; it decides nothing.
    #[serde(default)]
    pub family_eps: f64,
    /// What the family covers: `T⁰ … Tᴺ`, the requested `N` where the file records it,
    /// and the status.
    #[serde(default)]
    pub coverage: Coverage,
    /// `‖A x_eq + B u_eq − x_eq‖∞`.
    pub equilibrium_residual: f64,
    /// `maxᵢ (fᵢ·u_eq − gᵢ)` over the rows of `U`.
    pub equilibrium_input_margin: f64,
    /// `maxᵢ (aᵢ·x_eq − bᵢ)` over the rows of `T⁰`.
    pub equilibrium_margin: f64,
    /// `max_l max_i (h_{Tˡ⁻¹}(aᵢ) − bᵢ)` over rows of `Tˡ`.
    pub nesting_margin: f64,
    /// Whether nesting was required: the family is stored as nested (a family stored as
    /// not nested needs only the `Pre` property; module docs).
    #[serde(default = "yes")]
    pub nesting_required: bool,
    /// Worst `−s` of the vertex LPs (`s`: the largest slack of `Av + Bu` in `T̃ˡ⁻¹`).
    pub pre_margin: f64,
    /// Worst margin of `T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹`.
    pub robust_margin: f64,
    /// Worst margin of `Tˡ ⊆ X`.
    pub state_margin: f64,
    /// Margin of `A_K T⁰ ⊕ D ⊕ {r} ⊆ T⁰`.
    pub invariance_margin: f64,
    /// Margin of `K T⁰ + u_eq ⊆ U`.
    pub input_margin: f64,
    /// For a `Converged` family: the margin of `Tᴺ ⊆ Tᴺ⁻¹` (the fixed point).
    pub fixed_point_margin: Option<f64>,
    /// Vertices checked.
    pub vertices_checked: usize,
    /// `max_l max_v maxᵢ (aᵢ·v − bᵢ)` over the vertices `v` checked by the `Pre` LPs and
    /// the rows of their set `Tˡ`: how far the enumerated vertices lie outside their set
    /// (the vertices come from [`enumerate_fine`], accurate to `tol.distance / 10`; a
    /// vertex outside its set only makes its `Pre` margin larger, never smaller); `0`
    /// when every checked vertex is inside.
    #[serde(default)]
    pub vertex_residual: f64,
    /// How the checks were computed.
    #[serde(default)]
    pub method: Method,
    /// Wall-clock seconds of the checks.
    #[serde(default)]
    pub seconds: f64,
    /// With [`Method::Exact`]: the exact margin of every safety check (zero tolerance:
    /// a check holds when its margin is `≤ 0`), as brackets of `f64` values; the margin
    /// fields above then hold their upper ends.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exact_margins: Vec<ExactMargin>,
    /// Index of the first failing set, if any (`Some(0)` also for the equilibrium and
    /// terminal checks).
    pub first_failure: Option<usize>,
    /// Every check that does not hold.
    pub failures: Vec<Failure>,
}

/// What a certified family covers ([`Certificate::coverage`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// `N`: the file holds `T⁰ … Tᴺ`.
    pub n: usize,
    /// The requested largest index (`design_settings.family.max_sets`), where the file
    /// records its design settings.
    pub max_sets: Option<usize>,
    /// The stored status, in words.
    pub status: String,
}

impl std::fmt::Display for Coverage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "T^0 … T^{} (N = {}", self.n, self.n)?;
        match self.max_sets {
            Some(m) => write!(f, " of the requested max_sets = {m}")?,
            None => f.write_str(", requested N not recorded")?,
        }
        write!(f, "), status: {}", self.status)
    }
}

impl Certificate {
    fn new(scale: f64, input_scale: f64, tol: &Tolerance, family: &Family) -> Self {
        Certificate {
            certified: true,
            scale,
            input_scale,
            tolerance: 10.0 * tol.eps * scale,
            input_tolerance: 10.0 * tol.eps * input_scale,
            eps: tol.eps,
            family_eps: family.numerics.tol.eps,
            coverage: Coverage {
                n: family.sets.len().saturating_sub(1),
                max_sets: None,
                status: family.status.to_string(),
            },
            equilibrium_residual: f64::NEG_INFINITY,
            equilibrium_input_margin: f64::NEG_INFINITY,
            equilibrium_margin: f64::NEG_INFINITY,
            nesting_margin: f64::NEG_INFINITY,
            nesting_required: true,
            pre_margin: f64::NEG_INFINITY,
            robust_margin: f64::NEG_INFINITY,
            state_margin: f64::NEG_INFINITY,
            invariance_margin: f64::NEG_INFINITY,
            input_margin: f64::NEG_INFINITY,
            fixed_point_margin: None,
            vertices_checked: 0,
            vertex_residual: 0.0,
            method: Method::Fast,
            seconds: 0.0,
            exact_margins: Vec::new(),
            first_failure: None,
            failures: Vec::new(),
        }
    }

    /// Records a failed check (and the first failing set).
    pub fn fail(
        &mut self,
        check: Check,
        set: Option<usize>,
        margin: f64,
        tolerance: f64,
        message: String,
    ) {
        self.certified = false;
        if let Some(l) = set {
            self.first_failure = Some(self.first_failure.map_or(l, |f| f.min(l)));
        }
        self.failures.push(Failure {
            check,
            set,
            margin,
            tolerance,
            message,
        });
    }

    /// `margin / σ` for a state-space margin (`input = false`) or an input-space one.
    pub fn relative(&self, margin: f64, input: bool) -> f64 {
        margin / if input { self.input_scale } else { self.scale }
    }

    /// The failures as one line each.
    pub fn failure_lines(&self) -> Vec<String> {
        self.failures.iter().map(|f| f.message.clone()).collect()
    }

    /// Records the margins of `Tˡ`'s checks and a failure for each that does not hold.
    fn merge(&mut self, l: usize, family: &Family, s: SetChecks) {
        self.state_margin = self.state_margin.max(s.state);
        self.check_state(Check::StateConstraint, l, s.state, &format!("T^{l} ⊆ X"));
        if let Some(nm) = s.nesting {
            self.nesting_margin = self.nesting_margin.max(nm);
            if family.nested {
                // a family stored as not nested claims only the Pre property (its
                // on-line index scans the sets in order)
                self.check_state(Check::Nesting, l, nm, &format!("T^{} ⊆ T^{l}", l - 1));
            }
        }
        if let Some(rm) = s.robust {
            self.robust_margin = self.robust_margin.max(rm);
            self.check_state(
                Check::Robust,
                l - 1,
                rm,
                &format!("T̃^{} ⊕ D ⊆ T^{}", l - 1, l - 1),
            );
        }
        if let Some((pm, v)) = s.pre {
            self.vertex_residual = self.vertex_residual.max(s.residual);
            self.vertices_checked += s.vertices;
            self.pre_margin = self.pre_margin.max(pm);
            let what = format!("vertex {v:?} of T^{l} reaching T̃^{} with u ∈ U", l - 1);
            self.check_state(Check::Pre, l, pm, &what);
        }
    }

    /// Compares `margin` with the state tolerance and records a failure naming `T^l`.
    fn check_state(&mut self, check: Check, l: usize, margin: f64, what: &str) {
        if !holds(margin, self.tolerance) {
            let tol = self.tolerance;
            self.fail(
                check,
                Some(l),
                margin,
                tol,
                format!(
                    "T^{l}: {check} fails: {what} violated by {margin:.6e} (tolerance ε_X = {tol:.1e} = 10·eps·σ_X, σ_X = {})",
                    self.scale
                ),
            );
        }
    }
}

/// `margin ≤ tolerance`, false for a NaN margin (a check that cannot be evaluated
/// does not hold).
pub fn holds(margin: f64, tolerance: f64) -> bool {
    matches!(
        margin.partial_cmp(&tolerance),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

/// `(σ_X, σ_U)`: the largest coordinate magnitude of the bounding boxes of `X` and `U`
/// (at least 1), the system-only scales of the certificate (module docs).
///
/// # Errors
/// When `X` or `U` has no bounding box (empty or unbounded; [`LtiSystem::new`] refuses
/// such systems).
pub fn system_scales(sys: &LtiSystem) -> Result<(f64, f64)> {
    let extent = |p: &HPolytope| -> Result<f64> {
        let bb = p.bounding_box()?;
        Ok(bb
            .lo()
            .iter()
            .chain(bb.hi())
            .fold(1.0f64, |a, v| a.max(v.abs())))
    };
    Ok((extent(sys.x_set())?, extent(sys.u_set())?))
}

/// The verifier's tolerance policy: [`Tolerance::DEFAULT`], with `eps` when given —
/// never the `eps` a family or file records (which it could loosen). Every certifying
/// path (the CLI, the service, Python) takes its tolerance from here.
///
/// # Errors
/// An `eps` that is not a positive finite number, naming `Tolerance.eps`.
pub fn verifier_tolerance(eps: Option<f64>) -> Result<Tolerance> {
    let tol = Tolerance {
        eps: eps.unwrap_or(Tolerance::DEFAULT.eps),
        ..Tolerance::DEFAULT
    };
    tol.validate()?;
    Ok(tol)
}

/// Certifies `family` for `sys` with terminal law `u = K(x − x_eq) + u_eq` (module
/// docs: the checks, their scales and tolerances).
///
/// # Errors
/// Only when the system's own scales cannot be computed or an LP breaks down; every
/// check that fails on the data, including a set that cannot be processed, is a
/// [`Failure`] in the certificate.
pub fn certify(
    sys: &LtiSystem,
    family: &Family,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
    tol: &Tolerance,
) -> Result<Certificate> {
    certify_with(sys, family, k, x_eq, u_eq, tol, Method::Fast)
}

/// [`certify`] with the checks computed by `method` ([`Method::Lp`]: the reference).
///
/// # Errors
/// As [`certify`].
pub fn certify_with(
    sys: &LtiSystem,
    family: &Family,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
    tol: &Tolerance,
    method: Method,
) -> Result<Certificate> {
    let started = std::time::Instant::now();
    let (sx, su) = system_scales(sys)?;
    let mut c = Certificate::new(sx, su, tol, family);
    c.method = method;
    c.nesting_required = family.nested;
    run_checks(&mut c, sys, family, k, x_eq, u_eq, tol, method);
    c.seconds = started.elapsed().as_secs_f64();
    Ok(c)
}

#[allow(clippy::too_many_arguments)]
fn run_checks(
    c: &mut Certificate,
    sys: &LtiSystem,
    family: &Family,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
    tol: &Tolerance,
    method: Method,
) {
    if family.sets.is_empty() || family.targets.len() + 1 != family.sets.len() {
        let msg = format!(
            "family: {} sets but {} target sets (need one fewer)",
            family.sets.len(),
            family.targets.len()
        );
        c.fail(Check::Status, Some(0), f64::INFINITY, 0.0, msg);
        return;
    }
    check_equilibrium(c, sys, family, k, x_eq, u_eq);
    let (n, m) = (sys.n(), sys.m());
    if x_eq.len() != n || u_eq.len() != m || (k.nrows(), k.ncols()) != (m, n) {
        // K, x_eq or u_eq do not fit the system (a failure check_equilibrium recorded):
        // the other checks would index past them
        return;
    }
    if let Some((what, l, s)) = (family.sets.iter().enumerate().map(|(l, s)| ("T", l, s)))
        .chain(family.targets.iter().enumerate().map(|(l, s)| ("T̃", l, s)))
        .find(|(_, _, s)| s.dim() != n)
    {
        let msg = format!("{what}^{l}: dimension {} ≠ n = {n}", s.dim());
        c.fail(Check::Geometry, Some(l), f64::INFINITY, 0.0, msg);
        return;
    }
    if method == Method::Exact {
        if let Err(e) = exact::run(c, sys, family, k, x_eq, u_eq, tol) {
            c.fail(
                Check::Geometry,
                None,
                f64::INFINITY,
                0.0,
                format!("the exact certificate cannot be computed: {e}"),
            );
        }
        check_status(c, family, None);
        return;
    }
    // the fast path's vertices of every set, enumerated once (None: the reference path)
    let vertices: Option<Vec<Result<Vec<Vec<f64>>>>> = (method == Method::Fast).then(|| {
        family
            .sets
            .par_iter()
            .map(|t| Ok(vertices_fine_as_given(t, tol)?))
            .collect()
    });
    let bounds = fast::Bounds {
        state_tolerance: c.tolerance,
        input_tolerance: c.input_tolerance,
        cap: c.scale,
    };
    let checks: Vec<Result<SetChecks>> = (0..family.sets.len())
        .into_par_iter()
        .map(|l| {
            let Some(all) = &vertices else {
                return check_set(sys, family, l, tol);
            };
            // a set whose vertices the fast path could not enumerate (a far redundant
            // row can make a set look flat to the enumeration) is checked as the
            // reference checks it, with the same verdicts
            let own = match (&all[l], l.checked_sub(1).map(|k| &all[k])) {
                (Ok(own), None | Some(Ok(_))) => own,
                _ => return check_set(sys, family, l, tol),
            };
            if l == 0 {
                return Ok(SetChecks::state_only(kernel::margin(own, sys.x_set())));
            }
            match &all[l - 1] {
                Ok(prev) => fast::check_set(sys, family, l, (own, prev), bounds, tol),
                Err(_) => check_set(sys, family, l, tol),
            }
        })
        .collect();
    for (l, checked) in checks.into_iter().enumerate() {
        match checked {
            Ok(s) => c.merge(l, family, s),
            Err(e) => {
                let tol = c.tolerance;
                c.fail(
                    Check::Geometry,
                    Some(l),
                    f64::INFINITY,
                    tol,
                    format!("T^{l}: cannot be checked: {e}"),
                );
            }
        }
    }
    let verts = |l: usize| -> Option<&[Vec<f64>]> {
        vertices
            .as_ref()
            .and_then(|all| all[l].as_ref().ok().map(|v| v.as_slice()))
    };
    if let Err(e) = check_terminal(c, sys, family, k, x_eq, u_eq, verts(0)) {
        let tol = c.tolerance;
        c.fail(
            Check::Geometry,
            Some(0),
            f64::INFINITY,
            tol,
            format!("T^0: terminal checks cannot be run: {e}"),
        );
    }
    let last = family.sets.len() - 1;
    check_status(c, family, verts(last));
}

/// The stored status against the stored design settings (the hash covers both, the sets
/// neither; [`crate::stored::StoredController::certify`] runs it when the file has its
/// settings): the file holds no more than `max_sets + 1` sets; `reached_n` and
/// `target_not_reached` mean exactly `N = max_sets` (a family cut short after its design
/// fails here); `reached_n` means no point or set was required and
/// `contains_target`/`target_not_reached` that some was; the stored target points lie in
/// `Tᴺ` for `contains_target`; `facet_cap` means more facets than the cap; a facet budget
/// status names the budget of the settings. Records what the family covers in [`Certificate::coverage`].
pub fn check_against_settings(
    c: &mut Certificate,
    family: &Family,
    design: &crate::design::DesignSettings,
) {
    let settings = &design.family;
    let Some(n) = family.sets.len().checked_sub(1) else {
        return;
    };
    let max = settings.max_sets;
    c.coverage.max_sets = Some(max);
    let tol = c.tolerance;
    let bad = |c: &mut Certificate, msg: String| {
        c.fail(Check::Status, Some(n), f64::INFINITY, tol, msg);
    };
    let words = family.status.to_string();
    if n > max {
        bad(
            c,
            format!("status: the file holds T^0 … T^{n}, more than the requested max_sets = {max}"),
        );
    }
    let required = !settings.contains_points.is_empty() || design.support_targets > 0;
    match &family.status {
        FamilyStatus::ReachedN | FamilyStatus::TargetNotReached if n != max => bad(
            c,
            format!("status \"{words}\" means N = max_sets = {max}, but the file holds T^0 … T^{n} (truncated?)"),
        ),
        FamilyStatus::ReachedN if required => bad(
            c,
            format!("status \"{words}\", but the settings give required points and sets (expected \"contains_target\" or \"target_not_reached\")"),
        ),
        FamilyStatus::ContainsTarget | FamilyStatus::TargetNotReached if !required => bad(
            c,
            format!("status \"{words}\", but the settings give no required point or set"),
        ),
        FamilyStatus::ContainsTarget => {
            let last = &family.sets[n];
            for (i, p) in settings.contains_points.iter().enumerate() {
                let m = if p.len() == last.dim() { last.max_violation(p) } else { f64::INFINITY };
                if !holds(m, tol) {
                    bad(
                        c,
                        format!("T^{n}: status \"{words}\", but target point {i} ({p:?}) is outside T^{n} by {m:.6e} (tolerance ε_X = {tol:.1e})"),
                    );
                }
            }
        }
        FamilyStatus::FacetCap { facets } if *facets <= settings.facet_cap => bad(
            c,
            format!("status \"{words}\", but {facets} facets are within the settings' facet_cap = {}", settings.facet_cap),
        ),
        FamilyStatus::Budget { which: crate::family::Budget::Facets { budget, .. }, .. }
            if settings.facet_budget != Some(*budget) =>
        {
            bad(
                c,
                format!("status \"{words}\", but the settings' facet_budget is {:?}", settings.facet_budget),
            )
        }
        _ => {}
    }
}

/// `A x_eq + B u_eq = x_eq`, `u_eq ∈ U`, `x_eq ∈ T⁰`.
fn check_equilibrium(
    c: &mut Certificate,
    sys: &LtiSystem,
    family: &Family,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
) {
    let (n, m) = (sys.n(), sys.m());
    if x_eq.len() != n || u_eq.len() != m || k.nrows() != m || k.ncols() != n {
        let msg = format!(
            "equilibrium: x_eq has {} entries, u_eq {}, K is {}×{} (need n = {n}, m = {m})",
            x_eq.len(),
            u_eq.len(),
            k.nrows(),
            k.ncols()
        );
        c.fail(Check::Equilibrium, Some(0), f64::INFINITY, 0.0, msg);
        return;
    }
    // the lengths were checked above: an error cannot happen
    let Ok(next) = sys.step(x_eq, u_eq) else {
        return;
    };
    let r = next
        .iter()
        .zip(x_eq)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    c.equilibrium_residual = r;
    if !holds(r, c.tolerance) {
        let tol = c.tolerance;
        c.fail(
            Check::Equilibrium,
            Some(0),
            r,
            tol,
            format!(
                "T^0: {}: ‖A·x_eq + B·u_eq − x_eq‖∞ = {r:.6e} exceeds ε_X = {tol:.1e} (x_eq = {x_eq:?}, u_eq = {u_eq:?})",
                Check::Equilibrium
            ),
        );
    }
    let um = sys.u_set().max_violation(u_eq);
    c.equilibrium_input_margin = um;
    if !holds(um, c.input_tolerance) {
        let tol = c.input_tolerance;
        c.fail(
            Check::EquilibriumInput,
            Some(0),
            um,
            tol,
            format!(
                "U: {}: u_eq = {u_eq:?} is outside U by {um:.6e} (tolerance ε_U = {tol:.1e})",
                Check::EquilibriumInput
            ),
        );
    }
    let xm = family.sets[0].max_violation(x_eq);
    c.equilibrium_margin = xm;
    if !holds(xm, c.tolerance) {
        let tol = c.tolerance;
        c.fail(
            Check::EquilibriumInTerminal,
            Some(0),
            xm,
            tol,
            format!(
                "T^0: {}: x_eq = {x_eq:?} is outside T^0 by {xm:.6e} (tolerance ε_X = {tol:.1e})",
                Check::EquilibriumInTerminal
            ),
        );
    }
}

/// `Tˡ ⊆ X`, and for `l ≥ 1` nesting, robustness and the vertex LPs, on the reference
/// path.
fn check_set(sys: &LtiSystem, family: &Family, l: usize, tol: &Tolerance) -> Result<SetChecks> {
    let t = &family.sets[l];
    if t.dim() != sys.n() {
        return Err(crate::EngineError::Shape {
            what: "family set (dimension)",
            expected_rows: sys.n(),
            expected_cols: 1,
            rows: t.dim(),
            cols: 1,
        });
    }
    let state = containment_margin(t, sys.x_set(), &Deadline::NONE)?;
    if l == 0 {
        return Ok(SetChecks::state_only(state));
    }
    let nesting = containment_margin(&family.sets[l - 1], t, &Deadline::NONE)?;
    let targets = &family.targets[l - 1];
    let d = sys.disturbance();
    let robust = containment_margin(
        &MinkowskiSum::new(targets, d)?,
        &family.sets[l - 1],
        &Deadline::NONE,
    )?;
    let verts = enumerate_fine(t, tol)?.vertices;
    let residual = verts
        .iter()
        .map(|v| t.max_violation(v))
        .fold(f64::NEG_INFINITY, f64::max);
    let cap = system_scales(sys)?.0;
    let margins: Vec<Result<f64>> = verts
        .par_iter()
        .map(|v| best_slack(sys, targets, v, cap, tol).map(|s| -s))
        .collect();
    let mut worst = (f64::NEG_INFINITY, 0usize);
    for (i, pm) in margins.into_iter().enumerate() {
        let pm = pm?;
        if pm > worst.0 || pm.is_nan() {
            worst = (pm, i);
        }
    }
    Ok(SetChecks {
        state,
        nesting: Some(nesting),
        robust: Some(robust),
        pre: Some((worst.0, verts.get(worst.1).cloned().unwrap_or_default())),
        residual,
        vertices: verts.len(),
    })
}

impl SetChecks {
    fn state_only(state: f64) -> Self {
        SetChecks {
            state,
            nesting: None,
            robust: None,
            pre: None,
            residual: f64::NEG_INFINITY,
            vertices: 0,
        }
    }
}

/// Invariance of `T⁰` and `K T⁰ + u_eq ⊆ U`.
fn check_terminal(
    c: &mut Certificate,
    sys: &LtiSystem,
    family: &Family,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
    vertices: Option<&[Vec<f64>]>,
) -> Result<()> {
    if x_eq.len() != sys.n() || u_eq.len() != sys.m() {
        return Ok(()); // reported by the equilibrium check
    }
    let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<_>>();
    let t0 = family.sets[0].translated(&neg(x_eq))?;
    let r: Vec<f64> = sys
        .step(x_eq, u_eq)?
        .iter()
        .zip(x_eq)
        .map(|(a, b)| a - b)
        .collect();
    let ak = sys.a() + sys.b() * k;
    let target = t0.translated(&neg(&r))?;
    // the vertices of T⁰ − x_eq, on the fast path
    let deviations: Option<Vec<Vec<f64>>> = vertices.map(|vs| {
        vs.iter()
            .map(|v| v.iter().zip(x_eq).map(|(a, b)| a - b).collect())
            .collect()
    });
    c.invariance_margin = match &deviations {
        Some(w) => {
            let images: Vec<Vec<f64>> = w.iter().map(|w| crate::linalg::mat_vec(&ak, w)).collect();
            fast::image_margin(&images, Some(sys.disturbance()), &target)?
        }
        None => {
            let im = MinkowskiSum::new(LinearMap::new(ak, &t0)?, sys.disturbance())?;
            containment_margin(&im, &target, &Deadline::NONE)?
        }
    };
    let m = c.invariance_margin;
    c.check_state(
        Check::Invariance,
        0,
        m,
        "A_K·(T^0 − x_eq) ⊕ D ⊕ {r} ⊆ T^0 − x_eq",
    );
    let u_dev = sys.u_set().translated(&neg(u_eq))?;
    c.input_margin = match &deviations {
        Some(w) => {
            let inputs: Vec<Vec<f64>> = w.iter().map(|w| crate::linalg::mat_vec(k, w)).collect();
            fast::vertex_margin(&inputs, &u_dev)
        }
        None => containment_margin(&LinearMap::new(k.clone(), &t0)?, &u_dev, &Deadline::NONE)?,
    };
    if !holds(c.input_margin, c.input_tolerance) {
        let (m, tol) = (c.input_margin, c.input_tolerance);
        c.fail(
            Check::TerminalInput,
            Some(0),
            m,
            tol,
            format!(
                "T^0: {}: K·(T^0 − x_eq) + u_eq ⊆ U violated by {m:.6e} (tolerance ε_U = {tol:.1e}, σ_U = {})",
                Check::TerminalInput,
                c.input_scale
            ),
        );
    }
    Ok(())
}

/// The stored status, `nested` flag and counts against the sets.
fn check_status(c: &mut Certificate, family: &Family, last_vertices: Option<&[Vec<f64>]>) {
    let n = family.sets.len() - 1;
    let tol = c.tolerance;
    let bad = |c: &mut Certificate, margin: f64, msg: String| {
        c.fail(Check::Status, Some(n), margin, tol, msg);
    };
    match &family.status {
        FamilyStatus::Converged if n == 0 => bad(
            c,
            f64::INFINITY,
            "status: \"converged\" needs at least two sets, the file has only T^0".into(),
        ),
        FamilyStatus::Converged => {
            let margin = match last_vertices {
                Some(v) => Ok(kernel::margin(v, &family.sets[n - 1])),
                None => containment_margin(&family.sets[n], &family.sets[n - 1], &Deadline::NONE),
            };
            match margin {
                Ok(m) => {
                    c.fixed_point_margin = Some(m);
                    if !holds(m, tol) {
                        bad(
                            c,
                            m,
                            format!(
                                "T^{n}: status \"converged\" but T^{n} ⊄ T^{} (by {m:.6e}, tolerance ε_X = {tol:.1e}): the last two sets differ, the family is not at its fixed point (truncated?)",
                                n - 1
                            ),
                        );
                    }
                }
                Err(e) => bad(
                    c,
                    f64::INFINITY,
                    format!("T^{n}: status \"converged\": the fixed point cannot be checked: {e}"),
                ),
            }
        }
        FamilyStatus::NotNested { index, margin } => bad(
            c,
            *margin,
            format!(
                "status: the family is not nested (T^{} ⊄ T^{index} by {margin:.6e}); a non-nested family is not a certified family",
                index.saturating_sub(1)
            ),
        ),
        FamilyStatus::Failed { index, .. } if *index != n + 1 => bad(
            c,
            f64::INFINITY,
            format!(
                "status: \"failed\" at index {index}, but the file holds T^0 … T^{n} (expected index {})",
                n + 1
            ),
        ),
        FamilyStatus::Budget { index, which } if *index != n + 1 => bad(
            c,
            f64::INFINITY,
            format!(
                "status: \"budget\" ({which:?}) before index {index}, but the file holds T^0 … T^{n} (expected index {})",
                n + 1
            ),
        ),
        FamilyStatus::FacetCap { facets } if *facets != family.sets[n].n_rows() => bad(
            c,
            f64::INFINITY,
            format!(
                "status: \"facet_cap\" with {facets} facets, but T^{n} has {}",
                family.sets[n].n_rows()
            ),
        ),
        _ => {}
    }
    // inner approximations are checked like every other set (above); their records
    // must name sets of the file, in order, with the stored facet counts
    let mut last = 0;
    for r in &family.inner {
        if r.index == 0 || r.index > n || r.index <= last {
            bad(
                c,
                f64::INFINITY,
                format!(
                    "status: an inner approximation is recorded for T^{} (the file holds T^0 … T^{n}; T^0 is never approximated, records in increasing order)",
                    r.index
                ),
            );
        } else if r.facets != family.sets[r.index].n_rows() {
            bad(
                c,
                f64::INFINITY,
                format!(
                    "T^{}: recorded as an inner approximation with {} facets, but the set has {}",
                    r.index,
                    r.facets,
                    family.sets[r.index].n_rows()
                ),
            );
        }
        last = r.index;
    }
    if family.nested && c.nesting_margin > tol {
        bad(
            c,
            c.nesting_margin,
            format!(
                "status: the stored flag nested = true but the sets are not nested (worst margin {:.6e})",
                c.nesting_margin
            ),
        );
    }
    if family.seconds.len() != family.sets.len() {
        bad(
            c,
            f64::INFINITY,
            format!(
                "status: {} timings for {} sets",
                family.seconds.len(),
                family.sets.len()
            ),
        );
    }
}

/// [`best_slack`] and its input.
fn best_slack_and_input(
    sys: &LtiSystem,
    target: &HPolytope,
    v: &[f64],
    cap: f64,
    tol: &Tolerance,
) -> Result<(f64, Option<Vec<f64>>)> {
    let (n, m) = (sys.n(), sys.m());
    let av = crate::linalg::mat_vec(sys.a(), v);
    let b = sys.b();
    let mut rows = DenseRows::new(m + 1);
    let mut r = vec![0.0; m + 1];
    for (h, g) in target.halfspaces() {
        for j in 0..m {
            r[j] = (0..n).map(|i| h[i] * b[(i, j)]).sum();
        }
        r[m] = 1.0;
        rows.push(&r, g - h.iter().zip(&av).map(|(a, x)| a * x).sum::<f64>());
    }
    for (f, g) in sys.u_set().halfspaces() {
        r[..m].copy_from_slice(f);
        r[m] = 0.0;
        rows.push(&r, g);
    }
    r.iter_mut().for_each(|x| *x = 0.0);
    r[m] = 1.0;
    rows.push(&r, cap);
    let mut c = vec![0.0; m + 1];
    c[m] = 1.0;
    // clarabel, not the crate's simplex: the certificate uses an independent solver
    let s = maximize(&rows, &c, LpBackend::Clarabel, tol)?;
    Ok(match s.status {
        LpStatus::Optimal => (s.x[m], Some(s.x[..m].to_vec())),
        _ => (f64::NEG_INFINITY, None),
    })
}

/// `max_{u ∈ U} min_i (gᵢ − hᵢ·(Av + Bu))`: the largest slack of `Av + Bu` in `target`
/// (rows unit-norm, so this is a distance), by an LP in `(u, s)` with `s ≤ cap`.
fn best_slack(
    sys: &LtiSystem,
    target: &HPolytope,
    v: &[f64],
    cap: f64,
    tol: &Tolerance,
) -> Result<f64> {
    Ok(best_slack_and_input(sys, target, v, cap, tol)?.0)
}

/// The input of [`best_slack`]'s LP (`None` when it found none).
fn best_input(
    sys: &LtiSystem,
    target: &HPolytope,
    v: &[f64],
    cap: f64,
    tol: &Tolerance,
) -> Result<Option<Vec<f64>>> {
    Ok(best_slack_and_input(sys, target, v, cap, tol)?.1)
}

/// The parts of two systems that differ, as `(part, detail)`: `A` and `B` entry by
/// entry (relative to `max(1, max|A|, max|B|)`, beyond `eps`), `X`, `U` and `D` as sets
/// (mutual support-function containment beyond `10·eps·σ` of the set concerned), so
/// that two H-representations of the same set, or the same matrix after a JSON round
/// trip, compare equal. Empty when the systems agree.
///
/// # Errors
/// Only when a containment LP breaks down.
pub fn compare_systems(
    a: &LtiSystem,
    b: &LtiSystem,
    tol: &Tolerance,
) -> Result<Vec<(&'static str, String)>> {
    let mut out = Vec::new();
    if a.n() != b.n() || a.m() != b.m() {
        out.push((
            "dimensions",
            format!("(n, m) = ({}, {}) vs ({}, {})", a.n(), a.m(), b.n(), b.m()),
        ));
        return Ok(out);
    }
    let max_abs = |m: &Mat<f64>| {
        (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
            .fold(0.0f64, |acc, (i, j)| acc.max(m[(i, j)].abs()))
    };
    let scale = [a.a(), a.b(), b.a(), b.b()]
        .iter()
        .fold(1.0f64, |acc, m| acc.max(max_abs(m)));
    for (name, p, q) in [("A", a.a(), b.a()), ("B", a.b(), b.b())] {
        let diff = max_abs(&(p - q));
        if !holds(diff, tol.eps * scale) {
            out.push((name, format!("max entry difference {diff:e}")));
        }
    }
    let (sx, su) = system_scales(a)?;
    let sets: [(&'static str, HPolytope, HPolytope, f64); 3] = [
        ("X", a.x_set().clone(), b.x_set().clone(), sx),
        ("U", a.u_set().clone(), b.u_set().clone(), su),
        (
            "D",
            a.disturbance().to_hpolytope()?,
            b.disturbance().to_hpolytope()?,
            sx,
        ),
    ];
    for (name, p, q, s) in sets {
        let m = containment_margin(&p, &q, &Deadline::NONE)?.max(containment_margin(
            &q,
            &p,
            &Deadline::NONE,
        )?);
        if !holds(m, 10.0 * tol.eps * s) {
            out.push((
                name,
                format!("the sets differ by {m:e} (support functions)"),
            ));
        }
    }
    Ok(out)
}
