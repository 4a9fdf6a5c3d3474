//! The one tolerance policy of the crate, used by every operation.
//!
//! # Policy
//!
//! Every H-representation is stored with **unit-norm rows**: `‖aᵢ‖₂ = 1`, so `bᵢ` is the
//! signed distance from the origin to the i-th hyperplane and every slack `bᵢ − aᵢ·x` is a
//! Euclidean distance. All tolerances are therefore *lengths*, and they scale with the
//! size of the set: the working tolerance for a set of scale `σ = max(1, maxᵢ|bᵢ|)` is
//!
//! ```text
//! tol(σ) = eps · σ          (eps = 1e-9 by default)
//! ```
//!
//! Decisions use it as follows.
//!
//! | decision                         | rule                                         |
//! |----------------------------------|----------------------------------------------|
//! | `x ∈ P`                          | `maxᵢ (aᵢ·x − bᵢ) ≤ tol`                     |
//! | `Q ⊆ P`                          | `h_Q(aᵢ) ≤ bᵢ + tol` for every row of `P`    |
//! | row `i` redundant                | `max{aᵢ·x : other rows} ≤ bᵢ + tol`, with `σ` the extent of the set's bounding box (far-away rows must not loosen it) |
//! | row `i` redundant, Clarkson's stage | the same rule with the LP over the rows certified so far plus a box around the set: an upper bound of the LP above, so `≤ bᵢ + tol` still proves redundancy |
//! | two rows duplicate               | `‖aᵢ − aⱼ‖∞ ≤ angle` (then keep `min b`)     |
//! | set empty / flat                 | Chebyshev radius `< tol`                     |
//!
//! # Soundness direction
//!
//! Where an operation's result is used as a *guarantee* (a Pontryagin difference, a
//! one-step controllable set, an invariant set), the last rounding goes the safe way:
//! right-hand sides computed from an LP value are lowered by `tol`, so that the computed
//! set is an **inner** approximation of the exact one by at most `tol` in every facet
//! direction. Every operation documents whether it is *exact* (up to floating point),
//! *inner* or *outer*.
//!
//! The simplex backend uses [`Tolerance::pivot`] for its pivots and
//! [`Tolerance::optimality`] for reduced costs; both are relative to unit-norm rows. Its
//! optimality certificate (`lp::simplex`) has fixed breakdown detectors, which decide
//! nothing about a set: a dual value below `−1e-9·‖c‖∞`, a dual residual
//! `‖Aᵀy − c‖∞` or a basic row's slack above `1e-7` (times `‖c‖∞`, resp.
//! `max(1, |b_B|)`), or a duality gap above `1e-7·‖c‖∞·max(1, |b_B|)` only send the LP
//! to microlp. In `stmpc scale dimension` that happened to 174 of 936,825 LPs.
//!
//! [`Numerics`] carries the policy through a computation together with the LP backend
//! and the thread count; [`Context`] is what the long operations take: the policy and
//! the [`Deadline`] at which they stop.

use crate::lp::{LpBackend, LpSolution, RowSource};
use crate::Deadline;
use serde::{Deserialize, Serialize};

/// Tolerance policy (see the module docs for how it is applied).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tolerance {
    /// Relative distance tolerance `eps`; the working tolerance is `eps · max(1, scale)`.
    pub eps: f64,
    /// Smallest admissible pivot in dense elimination and in the simplex ratio test.
    pub pivot: f64,
    /// Reduced-cost tolerance of the simplex method.
    pub optimality: f64,
    /// Two unit normals closer than this (in ∞-norm) are treated as the same direction.
    pub angle: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Tolerance {
    /// The default policy: `eps = 1e-9`, `pivot = 1e-11`, `optimality = 1e-10`,
    /// `angle = 1e-10`.
    pub const DEFAULT: Tolerance = Tolerance {
        eps: 1e-9,
        pivot: 1e-11,
        optimality: 1e-10,
        angle: 1e-10,
    };

    /// The working distance tolerance for a set of the given scale.
    ///
    /// ```
    /// use stmpc_geometry::Tolerance;
    /// let t = Tolerance::DEFAULT;
    /// assert_eq!(t.distance(0.5), 1e-9);
    /// assert!((t.distance(200.0) - 2e-7).abs() < 1e-20);
    /// ```
    pub fn distance(&self, scale: f64) -> f64 {
        self.eps * scale.abs().max(1.0)
    }

    /// The same policy with `eps` multiplied by `factor` (used to probe how much slack a
    /// certification has).
    pub fn scaled(&self, factor: f64) -> Tolerance {
        Tolerance {
            eps: self.eps * factor,
            ..*self
        }
    }

    /// Checks that all fields are positive and finite.
    pub fn validate(&self) -> crate::Result<()> {
        for (what, v) in [
            ("Tolerance.eps", self.eps),
            ("Tolerance.pivot", self.pivot),
            ("Tolerance.optimality", self.optimality),
            ("Tolerance.angle", self.angle),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(crate::GeometryError::InvalidArgument {
                    what,
                    value: v,
                    reason: "must lie in (0, 1)",
                });
            }
        }
        Ok(())
    }
}

/// The numerical context of a computation: the tolerance policy, the LP backend and
/// the parallelism, which travel together through a computation (a family of sets, a
/// controller built from it).
///
/// The default is the crate's behaviour without a context: [`Tolerance::DEFAULT`], the
/// certified simplex with its microlp fallback ([`LpBackend::Simplex`]) and rayon's
/// global thread pool (`threads: None`). Fields can be read and assigned; new ones may be
/// added, so build it from the default with the `with_*` methods.
///
/// ```
/// use stmpc_geometry::lp::LpBackend;
/// use stmpc_geometry::{Numerics, Tolerance};
/// let n = Numerics::default().with_tol(Tolerance::DEFAULT.scaled(10.0)).with_threads(Some(1));
/// assert_eq!(n.lp, LpBackend::Simplex);
/// assert!(n.validate().is_ok());
/// assert!(Numerics::default().with_threads(Some(0)).validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct Numerics {
    /// The tolerance policy.
    pub tol: Tolerance,
    /// The LP backend of the computation's own LPs.
    pub lp: LpBackend,
    /// Worker threads for the parallel parts (`None`: rayon's global pool, sized to the
    /// machine); results do not depend on it.
    pub threads: Option<usize>,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            tol: Tolerance::DEFAULT,
            lp: LpBackend::Simplex,
            threads: None,
        }
    }
}

impl Numerics {
    /// The same context with another tolerance policy.
    pub fn with_tol(self, tol: Tolerance) -> Self {
        Numerics { tol, ..self }
    }

    /// The same context with another LP backend.
    pub fn with_lp(self, lp: LpBackend) -> Self {
        Numerics { lp, ..self }
    }

    /// The same context with another thread count (`None`: rayon's global pool).
    pub fn with_threads(self, threads: Option<usize>) -> Self {
        Numerics { threads, ..self }
    }

    /// The largest thread count accepted (a pool is started with that many threads).
    pub const MAX_THREADS: usize = 1024;

    /// Checks the tolerance ([`Tolerance::validate`]) and that a thread count lies in
    /// `1 ..= MAX_THREADS`.
    pub fn validate(&self) -> crate::Result<()> {
        self.tol.validate()?;
        if let Some(t) = self
            .threads
            .filter(|t| !(1..=Self::MAX_THREADS).contains(t))
        {
            return Err(crate::GeometryError::InvalidArgument {
                what: "Numerics.threads",
                value: t as f64,
                reason: "must lie in 1 ..= 1024 (a pool starts that many threads)",
            });
        }
        Ok(())
    }

    /// `maximize cᵀx s.t. aᵢ·x ≤ bᵢ` with this context's backend and tolerance
    /// ([`crate::lp::maximize`]).
    ///
    /// # Errors
    /// As [`crate::lp::maximize`].
    pub fn maximize<S: RowSource + ?Sized>(
        &self,
        rows: &S,
        c: &[f64],
    ) -> crate::Result<LpSolution> {
        crate::lp::maximize(rows, c, self.lp, &self.tol)
    }
}

/// What a long operation runs with: the tolerance policy and the [`Deadline`] at which it
/// stops with [`crate::GeometryError::Interrupted`] (checked between its rounds of LPs or
/// cuts; its input is left as it was). Every operation that can take long
/// ([`crate::ops::minimize::minimized`], [`crate::ops::vertices::enumerate`],
/// [`crate::DdPolytope::from_hpolytope`], [`crate::Zonotope::to_hpolytope`],
/// [`crate::ops::containment::containment_margin`], …) takes `impl Into<Context>`, so a
/// tolerance alone (`&tol`, no deadline) or a numerical context (`&numerics`) is a
/// context too, and [`Context::until`] adds the deadline.
///
/// ```
/// use stmpc_geometry::{ops::minimize::minimized, Context, Deadline, HPolytope, Tolerance};
/// let p = HPolytope::from_box(&[-1.0, -1.0, -1.0], &[1.0, 1.0, 1.0]).unwrap();
/// let tol = Tolerance::DEFAULT;
/// assert_eq!(minimized(&p, &tol).unwrap().n_rows(), 6);
/// // a deadline that has passed stops it before the first round
/// let passed = Deadline::at(std::time::Instant::now());
/// assert!(minimized(&p, Context::new(&tol).until(&passed)).is_err());
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// The tolerance policy.
    pub tol: &'a Tolerance,
    /// When to stop ([`Deadline::NONE`]: never).
    pub deadline: &'a Deadline,
}

/// The deadline of a context built without one.
static NO_DEADLINE: Deadline = Deadline::NONE;

impl<'a> Context<'a> {
    /// `tol` without a deadline.
    pub fn new(tol: &'a Tolerance) -> Self {
        Context {
            tol,
            deadline: &NO_DEADLINE,
        }
    }

    /// The same context stopping at `deadline`.
    pub fn until(self, deadline: &'a Deadline) -> Self {
        Context { deadline, ..self }
    }

    /// [`GeometryError::Interrupted`](crate::GeometryError::Interrupted) naming `what` once
    /// the deadline has passed ([`Deadline::check`]).
    ///
    /// # Errors
    /// [`crate::GeometryError::Interrupted`].
    pub fn check(&self, what: &'static str) -> crate::Result<()> {
        self.deadline.check(what)
    }
}

impl Default for Context<'static> {
    /// [`Tolerance::DEFAULT`] without a deadline.
    fn default() -> Self {
        Context::new(&Tolerance::DEFAULT)
    }
}

impl<'a> From<&'a Tolerance> for Context<'a> {
    fn from(tol: &'a Tolerance) -> Self {
        Context::new(tol)
    }
}

impl<'a> From<&'a Numerics> for Context<'a> {
    /// The context's tolerance policy, without a deadline.
    fn from(n: &'a Numerics) -> Self {
        Context::new(&n.tol)
    }
}

impl Numerics {
    /// This context's tolerance policy stopping at `deadline`.
    pub fn until<'a>(&'a self, deadline: &'a Deadline) -> Context<'a> {
        Context::new(&self.tol).until(deadline)
    }
}
