//! Inverse LQR: LQR weights `(Q, R)` whose gain is a given `K` (used to report the
//! weights behind a published gain such as the thesis's vehicle gain `K⁰`).
//!
//! With the convention `u = Kx` of [`crate::lqr`], `K` is the LQR gain of `(Q, R)` with
//! Riccati solution `P` exactly when
//!
//! ```text
//! (R + BᵀPB)K + BᵀPA = 0                       (the gain condition)
//! P = Q + AᵀPA + AᵀPBK                          (the Riccati equation)
//! ```
//!
//! For a fixed `K` both are **linear** in `(P, Q, R)`. Given the gain condition, the
//! Riccati equation is the symmetric Lyapunov equation `P = A_clᵀPA_cl + Q + KᵀRK` with
//! `A_cl = A + BK`, which is the form imposed here (its upper triangle). If `A_cl` is
//! Schur, `P` is then the stabilising Riccati solution of `(Q, R)`, so the forward LQR
//! returns `K` again; `P ⪰ 0` follows from `Q ⪰ 0`, `R ≻ 0` and needs no constraint. A
//! gain that does not stabilise `(A, B)` is no LQR gain and is refused
//! ([`EngineError::GainNotStabilising`]).
//!
//! The inverse problem is a convex conic program, solved with clarabel in two phases:
//!
//! 1. minimise `t` subject to `|((R + BᵀPB)K + BᵀPA)ᵢⱼ| ≤ t`, the Lyapunov equation and
//!    `Q ⪰ 0` (`t* = 0`: `K` is reproduced exactly; otherwise the nearest gain in this
//!    residual);
//! 2. with `t ≤ t*` (plus a relative slack of 1e-9), minimise the entrywise ℓ₁ norm of
//!    `Q`, which favours sparse (diagonal) weights among the many that may fit.
//!
//! `R` is fixed by the caller ([`inverse_lqr`]; the problem is invariant under scaling
//! `(P, Q, R)`, so for one input `R = r` is only a normalisation) or a positive diagonal
//! variable normalised by `R ⪰ I` ([`inverse_lqr_free_r`]). `Q ⪰ 0` is imposed exactly as a cone that
//! clarabel's default build supports: for [`WeightStructure::Diagonal`] it is `Qᵢᵢ ≥ 0`
//! (the program is an LP); for [`WeightStructure::Full`] `Q` is a sum of non-negative
//! diagonal entries and one PSD 2 × 2 block per pair of states, each block a second-order
//! cone (`[[a, b], [b, c]] ⪰ 0 ⇔ ‖(2b, a − c)‖₂ ≤ a + c`). That is the cone of *scaled
//! diagonally dominant* matrices: all of `Q ⪰ 0` for `n ≤ 2`, an inner approximation
//! (every result is PSD) for `n ≥ 3`. clarabel's own PSD cone (`PSDTriangleConeT`) needs
//! its `sdp` feature, which links a system BLAS/LAPACK; the workspace builds without one.
//!
//! Neither phase is a local search: an interior-point method solves each convex program
//! to its optimum or reports it infeasible, so nothing can stall at a local minimum. The
//! result is checked by the forward LQR ([`crate::lqr::lqr`]) and reported as
//! [`InverseLqr::gain_error`].
//!
//! ## Entry points
//! * [`inverse_lqr`]: the weights of one structure nearest to a gain, for a given `R`;
//!   [`inverse_lqr_free_r`] with a diagonal `R` found too.
//! * [`reproducing_weights`]: the simplest weights (diagonal first, then full, with the
//!   fewest significant digits) that reproduce a gain within a tolerance.
//! * [`printed_tolerance`]: half a unit in the last printed digit of a gain.
//! * [`fit_weights`]: both, for a gain as printed with `R = r·I`.

use crate::linalg::{check_finite, spectral_radius};
use crate::lqr::lqr;
use crate::{EngineError, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use faer::Mat;

/// Which weights `Q` the inverse problem may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightStructure {
    /// `Q = diag(q)`, `q ≥ 0` (a linear program).
    Diagonal,
    /// A symmetric `Q ⪰ 0` (exact for `n ≤ 2`, scaled diagonally dominant for `n ≥ 3`;
    /// module docs).
    Full,
}

impl WeightStructure {
    /// `"diagonal"` or `"full"`.
    pub fn name(self) -> &'static str {
        match self {
            WeightStructure::Diagonal => "diagonal",
            WeightStructure::Full => "full",
        }
    }
}

/// Weights found for a gain.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseLqr {
    /// `Q` (`n × n`, symmetric PSD).
    pub q: Mat<f64>,
    /// `R` (`m × m`), as given or as found.
    pub r: Mat<f64>,
    /// The forward LQR of `(Q, R)`: its gain and Riccati solution `P`.
    pub forward: crate::lqr::Lqr,
    /// The structure searched.
    pub structure: WeightStructure,
    /// `t*`: `max |((R + BᵀPB)K + BᵀPA)ᵢⱼ|` at the conic optimum (0: exact).
    pub residual: f64,
    /// `max |K(Q, R) − K|` through the forward LQR.
    pub gain_error: f64,
}

/// The weights `Q` of the given structure, with `R` fixed, whose LQR gain is nearest to
/// `k` (module docs: phase 1 minimises the gain-condition residual, phase 2 the ℓ₁ norm
/// of `Q`).
///
/// ```
/// use stmpc_engine::inverse_lqr::{inverse_lqr, WeightStructure};
/// let a = faer::mat![[1.0, 0.1], [0.0, 1.0]];
/// let b = faer::mat![[0.005], [0.1]];
/// let k = faer::mat![[-27.3037, -7.6377]]; // the thesis's K⁰ per axis
/// let w = inverse_lqr(&a, &b, &k, &faer::mat![[1.0]], WeightStructure::Diagonal).unwrap();
/// assert!(w.gain_error < 1e-6);
/// assert!((w.q[(0, 0)] - 2000.0).abs() < 0.1 && (w.q[(1, 1)] - 10.0).abs() < 0.01);
/// ```
///
/// # Errors
/// [`EngineError::Shape`], [`EngineError::NonFinite`], [`EngineError::RNotPd`],
/// [`EngineError::GainNotStabilising`] (`ρ(A + BK) ≥ 1`), [`EngineError::Solver`] when
/// clarabel fails, and the errors of the forward [`lqr`].
#[allow(non_snake_case)]
pub fn inverse_lqr(
    A: &Mat<f64>,
    B: &Mat<f64>,
    K: &Mat<f64>,
    R: &Mat<f64>,
    structure: WeightStructure,
) -> Result<InverseLqr> {
    shape("R", R, B.ncols(), B.ncols())?;
    solve(A, B, K, Some(R), structure)
}

/// [`inverse_lqr`] with `R` a variable too: `R = diag(r)`, normalised by `r ≥ 1` (the
/// problem is invariant under scaling `(P, Q, R)`, so any positive diagonal `R` has a
/// multiple in that set); phase 2 minimises `‖Q‖₁ + Σ rᵢ`. For a system with several
/// inputs, gains that no `R = r·I` produces.
///
/// ```
/// use stmpc_engine::inverse_lqr::{inverse_lqr_free_r, WeightStructure};
/// use stmpc_engine::lqr::lqr;
/// let (a, b) = (faer::mat![[0.9, 0.2], [0.0, 1.1]], faer::mat![[1.0, 0.0], [0.0, 1.0]]);
/// // a gain of R = diag(1, 10)
/// let k = lqr(&a, &b, &faer::mat![[1.0, 0.0], [0.0, 1.0]], &faer::mat![[1.0, 0.0], [0.0, 10.0]])
///     .unwrap()
///     .k;
/// let w = inverse_lqr_free_r(&a, &b, &k, WeightStructure::Diagonal).unwrap();
/// assert!(w.gain_error < 1e-6);
/// ```
///
/// # Errors
/// Those of [`inverse_lqr`].
#[allow(non_snake_case)]
pub fn inverse_lqr_free_r(
    A: &Mat<f64>,
    B: &Mat<f64>,
    K: &Mat<f64>,
    structure: WeightStructure,
) -> Result<InverseLqr> {
    solve(A, B, K, None, structure)
}

#[allow(non_snake_case)]
fn solve(
    A: &Mat<f64>,
    B: &Mat<f64>,
    K: &Mat<f64>,
    R: Option<&Mat<f64>>,
    structure: WeightStructure,
) -> Result<InverseLqr> {
    let (n, m) = (A.nrows(), B.ncols());
    shape("A", A, n, n)?;
    shape("B", B, n, m)?;
    shape("K", K, m, n)?;
    let a_cl = A + B * K;
    let rho = spectral_radius(&a_cl)?;
    if rho.is_nan() || rho >= 1.0 {
        return Err(EngineError::GainNotStabilising {
            spectral_radius: rho,
        });
    }
    let program = Program::new(A, B, K, R, &a_cl, structure);
    let phase1 = program.solve(None)?;
    let t_star = phase1[program.t].max(0.0);
    let slack = 1e-9 * program.scale;
    let phase2 = program.solve(Some(t_star * (1.0 + 1e-9) + slack))?;
    let q = psd_repaired(program.q_of(&phase2))?;
    let r = program.r_of(&phase2, R);
    let forward = lqr(A, B, &q, &r)?;
    let gain_error = max_abs(&(&forward.k - K));
    Ok(InverseLqr {
        q,
        r,
        forward,
        structure,
        residual: t_star,
        gain_error,
    })
}

/// The simplest weights reproducing `k` within `tolerance` (`max |K(Q, R) − K| ≤
/// tolerance`): [`inverse_lqr`] with a diagonal `Q` first and a full one if that misses,
/// then every entry of `Q` rounded to the fewest significant digits (1, 2, … 15, the
/// same count for all entries) that still reproduce `k`.
///
/// ```
/// use stmpc_engine::inverse_lqr::reproducing_weights;
/// let a = faer::mat![[1.0, 0.1], [0.0, 1.0]];
/// let b = faer::mat![[0.005], [0.1]];
/// let k = faer::mat![[-27.3037, -7.6377]];
/// let w = reproducing_weights(&a, &b, &k, &faer::mat![[1.0]], 5e-5).unwrap();
/// assert_eq!((w.q[(0, 0)], w.q[(0, 1)], w.q[(1, 1)]), (2000.0, 0.0, 10.0));
/// ```
///
/// # Errors
/// Those of [`inverse_lqr`], and [`EngineError::NotInverseOptimal`] when neither
/// structure reproduces `k` within `tolerance`.
#[allow(non_snake_case)]
pub fn reproducing_weights(
    A: &Mat<f64>,
    B: &Mat<f64>,
    K: &Mat<f64>,
    R: &Mat<f64>,
    tolerance: f64,
) -> Result<InverseLqr> {
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(EngineError::InvalidSetting {
            what: "inverse LQR tolerance",
            value: tolerance,
            reason: "must be positive and finite",
        });
    }
    let mut best = inverse_lqr(A, B, K, R, WeightStructure::Diagonal)?;
    if best.gain_error > tolerance {
        let full = inverse_lqr(A, B, K, R, WeightStructure::Full)?;
        if full.gain_error < best.gain_error {
            best = full;
        }
    }
    if best.gain_error > tolerance {
        return Err(EngineError::NotInverseOptimal {
            gain_error: best.gain_error,
            tolerance,
            residual: best.residual,
        });
    }
    for digits in 1..=15 {
        let n = best.q.nrows();
        let q = Mat::from_fn(n, n, |i, j| round_significant(best.q[(i, j)], digits));
        if let Ok(forward) = lqr(A, B, &q, R) {
            let gain_error = max_abs(&(&forward.k - K));
            if gain_error <= tolerance {
                return Ok(InverseLqr {
                    q,
                    forward,
                    gain_error,
                    ..best
                });
            }
        }
    }
    Ok(best)
}

/// Half a unit in the last decimal place of the entries of `k` as printed (Rust's
/// shortest round-trip representation): `5e-5` for `[−27.3037, −7.6377]`. Entries printed
/// in exponent form count their digits after the point and the exponent.
pub fn printed_tolerance(k: &Mat<f64>) -> f64 {
    let decimals = (0..k.nrows())
        .flat_map(|i| (0..k.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| decimals_of(k[(i, j)]))
        .max()
        .unwrap_or(0);
    0.5 * 10f64.powi(-decimals)
}

fn decimals_of(v: f64) -> i32 {
    let s = format!("{v:e}");
    let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
    let frac = mantissa.split_once('.').map_or(0, |(_, f)| f.len() as i32);
    frac - exponent.parse::<i32>().unwrap_or(0)
}

/// The simplest weights `Q` with `R = r·I` that reproduce `k_target` to its printed
/// digits ([`reproducing_weights`] with [`printed_tolerance`]). Returns `(Q, max |K(Q) −
/// K_target|)`.
///
/// # Errors
/// Those of [`reproducing_weights`].
#[allow(non_snake_case)]
pub fn fit_weights(
    A: &Mat<f64>,
    B: &Mat<f64>,
    k_target: &Mat<f64>,
    r: f64,
) -> Result<(Mat<f64>, f64)> {
    let R = Mat::<f64>::identity(B.ncols(), B.ncols()) * faer::Scale(r);
    let w = reproducing_weights(A, B, k_target, &R, printed_tolerance(k_target))?;
    Ok((w.q, w.gain_error))
}

fn round_significant(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let e = v.abs().log10().floor() as i32 - (digits - 1);
    let q = 10f64.powi(e.abs());
    if e >= 0 {
        (v / q).round() * q
    } else {
        (v * q).round() / q
    }
}

/// A tiny negative eigenvalue left by the interior-point solution on the boundary of the
/// cone is lifted: `Q + |λ_min|·I` (relative size of the rounding of the solver).
fn psd_repaired(q: Mat<f64>) -> Result<Mat<f64>> {
    let n = q.nrows();
    let sym = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let ev = sym
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .map_err(|e| EngineError::Solver {
            backend: "faer eigenvalues",
            reason: format!("{e:?}"),
        })?;
    let lmin = ev.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(if lmin < 0.0 {
        Mat::from_fn(n, n, |i, j| sym[(i, j)] - if i == j { lmin } else { 0.0 })
    } else {
        sym
    })
}

fn shape(what: &'static str, m: &Mat<f64>, r: usize, c: usize) -> Result<()> {
    if m.nrows() != r || m.ncols() != c {
        return Err(EngineError::Shape {
            what,
            expected_rows: r,
            expected_cols: c,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    check_finite(what, m)
}

fn max_abs(m: &Mat<f64>) -> f64 {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .fold(0.0f64, |a, (i, j)| a.max(m[(i, j)].abs()))
}

/// A sparse linear form `Σ cᵢ xᵢ`.
type Form = Vec<(usize, f64)>;

/// The conic program of the module docs, in clarabel's form `min ½xᵀPx + cᵀx`,
/// `Gx + s = h`, `s ∈ cones`.
struct Program {
    n: usize,
    /// Variable offsets: `P` (upper triangle), `d` (diagonal of `Q`), the 2 × 2 blocks
    /// `(a, b, c)` per pair `i < j` (full only), their `|b|` bounds, `t`.
    d: usize,
    blocks: usize,
    abs_b: usize,
    t: usize,
    vars: usize,
    pairs: Vec<(usize, usize)>,
    /// Rows: the Lyapunov equalities, then the gain-condition inequalities, then the
    /// cone memberships.
    equalities: Vec<(Form, f64)>,
    inequalities: Vec<(Form, f64)>,
    socs: Vec<[Form; 3]>,
    /// `max |RK|` (`max |K|` for a free `R`), the size of the gain-condition residual.
    scale: f64,
    /// The offset of the diagonal of `R` when it is a variable (`R = diag(r)`, `r ≥ 1`).
    r_free: Option<usize>,
    m: usize,
}

impl Program {
    #[allow(non_snake_case)]
    fn new(
        A: &Mat<f64>,
        B: &Mat<f64>,
        K: &Mat<f64>,
        R: Option<&Mat<f64>>,
        a_cl: &Mat<f64>,
        structure: WeightStructure,
    ) -> Program {
        let (n, m) = (A.nrows(), B.ncols());
        let n_p = n * (n + 1) / 2;
        let pairs: Vec<(usize, usize)> = match structure {
            WeightStructure::Diagonal => Vec::new(),
            WeightStructure::Full => (0..n)
                .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
                .collect(),
        };
        let (d, blocks) = (n_p, n_p + n);
        let abs_b = blocks + 3 * pairs.len();
        let t = abs_b + pairs.len();
        let mut prog = Program {
            n,
            d,
            blocks,
            abs_b,
            t,
            vars: t + 1 + if R.is_none() { m } else { 0 },
            pairs,
            equalities: Vec::new(),
            inequalities: Vec::new(),
            socs: Vec::new(),
            scale: max_abs(&R.map_or_else(|| K.clone(), |R| R * K)).max(f64::MIN_POSITIVE),
            r_free: R.is_none().then_some(t + 1),
            m,
        };
        // a fixed R enters as constants RK and KᵀRK, a free one as its variables
        let zero_r = Mat::<f64>::zeros(m, m);
        let r_fixed = R.unwrap_or(&zero_r);
        let rk = r_fixed * K;
        let krk = K.transpose() * r_fixed * K;
        // Lyapunov: P − A_clᵀ P A_cl − Q = KᵀRK, upper triangle
        for i in 0..n {
            for j in i..n {
                let mut form: Form = vec![(prog.p(i, j), 1.0)];
                for k in 0..n {
                    for l in 0..n {
                        form.push((prog.p(k, l), -a_cl[(k, i)] * a_cl[(l, j)]));
                    }
                }
                form.extend(prog.q_form(i, j).into_iter().map(|(v, c)| (v, -c)));
                if let Some(r0) = prog.r_free {
                    form.extend((0..m).map(|a| (r0 + a, -K[(a, i)] * K[(a, j)])));
                }
                prog.equalities.push((form, krk[(i, j)]));
            }
        }
        // gain condition: |RK + Bᵀ P A_cl| ≤ t entrywise
        for r in 0..m {
            for c in 0..n {
                let mut form: Form = Vec::new();
                for k in 0..n {
                    for l in 0..n {
                        form.push((prog.p(k, l), B[(k, r)] * a_cl[(l, c)]));
                    }
                }
                if let Some(r0) = prog.r_free {
                    form.push((r0 + r, K[(r, c)]));
                }
                let neg: Form = form.iter().map(|&(v, x)| (v, -x)).collect();
                // form·x + rk ≤ t  ⇔  form·x − t + s = −rk
                let mut up = form;
                up.push((prog.t, -1.0));
                prog.inequalities.push((up, -rk[(r, c)]));
                let mut down = neg;
                down.push((prog.t, -1.0));
                prog.inequalities.push((down, rk[(r, c)]));
            }
        }
        // R ⪰ I for a free R (the problem is invariant under scaling (P, Q, R))
        if let Some(r0) = prog.r_free {
            for a in 0..m {
                prog.inequalities.push((vec![(r0 + a, -1.0)], -1.0));
            }
        }
        // Q ⪰ 0: d ≥ 0, blocks in the second-order cone, |b| ≤ abs_b
        for i in 0..n {
            prog.inequalities.push((vec![(prog.d + i, -1.0)], 0.0));
        }
        for p in 0..prog.pairs.len() {
            let (a, b, c) = (
                prog.blocks + 3 * p,
                prog.blocks + 3 * p + 1,
                prog.blocks + 3 * p + 2,
            );
            prog.socs.push([
                vec![(a, 1.0), (c, 1.0)],
                vec![(b, 2.0)],
                vec![(a, 1.0), (c, -1.0)],
            ]);
            prog.inequalities
                .push((vec![(b, 1.0), (prog.abs_b + p, -1.0)], 0.0));
            prog.inequalities
                .push((vec![(b, -1.0), (prog.abs_b + p, -1.0)], 0.0));
        }
        prog
    }

    /// The variable of `P_{ij}` (upper triangle, symmetric).
    fn p(&self, i: usize, j: usize) -> usize {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        i * self.n - i * (i + 1) / 2 + j
    }

    /// `Q_{ij}` as a linear form.
    fn q_form(&self, i: usize, j: usize) -> Form {
        let mut form = Vec::new();
        if i == j {
            form.push((self.d + i, 1.0));
        }
        for (p, &(pi, pj)) in self.pairs.iter().enumerate() {
            let base = self.blocks + 3 * p;
            match (i == j, (pi, pj) == (i.min(j), i.max(j))) {
                (true, _) if pi == i => form.push((base, 1.0)),
                (true, _) if pj == i => form.push((base + 2, 1.0)),
                (false, true) => form.push((base + 1, 1.0)),
                _ => {}
            }
        }
        form
    }

    /// `R` at the point `x`: `fixed`, or the variables of a free `R`.
    fn r_of(&self, x: &[f64], fixed: Option<&Mat<f64>>) -> Mat<f64> {
        match (self.r_free, fixed) {
            (None, Some(r)) => r.clone(),
            (r0, _) => Mat::from_fn(self.m, self.m, |i, j| {
                if i == j {
                    r0.and_then(|r0| x.get(r0 + i).copied())
                        .unwrap_or(1.0)
                        .max(1.0)
                } else {
                    0.0
                }
            }),
        }
    }

    fn q_of(&self, x: &[f64]) -> Mat<f64> {
        Mat::from_fn(self.n, self.n, |i, j| {
            // + 0.0: an empty sum is −0.0
            self.q_form(i, j)
                .iter()
                .map(|&(v, c)| c * x[v])
                .sum::<f64>()
                + 0.0
        })
    }

    /// Phase 1 (`t_max = None`: minimise `t`) or phase 2 (`t ≤ t_max`: minimise the ℓ₁
    /// norm of `Q`). Returns the primal point.
    fn solve(&self, t_max: Option<f64>) -> Result<Vec<f64>> {
        let mut objective = vec![0.0; self.vars];
        let mut inequalities = self.inequalities.clone();
        match t_max {
            None => objective[self.t] = 1.0,
            Some(t_max) => {
                inequalities.push((vec![(self.t, 1.0)], t_max));
                for i in 0..self.n {
                    for (v, c) in self.q_form(i, i) {
                        objective[v] += c;
                    }
                }
                for p in 0..self.pairs.len() {
                    objective[self.abs_b + p] = 2.0;
                }
                if let Some(r0) = self.r_free {
                    for a in 0..self.m {
                        objective[r0 + a] = 1.0;
                    }
                }
            }
        }
        let mut rows: Vec<(Form, f64)> = self.equalities.clone();
        rows.extend(inequalities.iter().cloned());
        for soc in &self.socs {
            rows.extend(
                soc.iter()
                    .map(|f| (f.iter().map(|&(v, c)| (v, -c)).collect(), 0.0)),
            );
        }
        let mut dense = vec![vec![0.0; self.vars]; rows.len()];
        for (row, (form, _)) in dense.iter_mut().zip(&rows) {
            for &(v, c) in form {
                row[v] += c;
            }
        }
        let h: Vec<f64> = rows.iter().map(|(_, b)| *b).collect();
        let mut cones: Vec<SupportedConeT<f64>> = vec![
            ZeroConeT(self.equalities.len()),
            NonnegativeConeT(inequalities.len()),
        ];
        cones.extend(self.socs.iter().map(|_| SecondOrderConeT(3)));
        let g = CscMatrix::from(&dense);
        let p = CscMatrix::zeros((self.vars, self.vars));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-12)
            .tol_gap_rel(1e-12)
            .tol_feas(1e-12)
            .max_iter(500)
            .build()
            .map_err(|e| solver_error(format!("{e:?}")))?;
        let mut solver = DefaultSolver::new(&p, &objective, &g, &h, &cones, settings)
            .map_err(|e| solver_error(format!("{e:?}")))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
            s => Err(solver_error(format!("inverse LQR program: {s:?}"))),
        }
    }
}

fn solver_error(reason: String) -> EngineError {
    EngineError::Solver {
        backend: "clarabel",
        reason,
    }
}
