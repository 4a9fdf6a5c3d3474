//! The terminal controller: discrete-time LQR (Step 1 of the off-line phase, eq. (8)).
//!
//! `K = −(R + BᵀPB)⁻¹BᵀPA` with `P` the stabilising solution of the discrete algebraic
//! Riccati equation `P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q`, computed by the
//! structure-preserving doubling algorithm (SDA): with `A₀ = A`, `G₀ = BR⁻¹Bᵀ`,
//! `H₀ = Q` and `Wₖ = (I + GₖHₖ)⁻¹`,
//!
//! ```text
//! Aₖ₊₁ = Aₖ Wₖ Aₖ,   Gₖ₊₁ = Gₖ + Aₖ Wₖ Gₖ Aₖᵀ,   Hₖ₊₁ = Hₖ + Aₖᵀ Hₖ Wₖ Aₖ
//! ```
//!
//! `Hₖ → P` quadratically. Inputs are validated first: `Q` symmetric PSD, `R` symmetric
//! PD, and `(A, B)` stabilisable by the PBH test (`rank [A − λI, B] = n` for every
//! eigenvalue `|λ| ≥ 1`, decided numerically: `σ_min([A − λI, B]) ≥ 1e-10·max(1, max|A|,
//! max|B|)`, a rank test relative to the size of the data). The result is checked: `ρ(A + BK) < 1` and the DARE residual.

use crate::linalg::spectral_radius;
use crate::{EngineError, Result};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{c64, Mat};

/// The LQR solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Lqr {
    /// Gain `K` (`m × n`), `u = K x`.
    pub k: Mat<f64>,
    /// Riccati solution `P`.
    pub p: Mat<f64>,
    /// `ρ(A + BK)`.
    pub spectral_radius: f64,
    /// Doubling steps used.
    pub iterations: usize,
}

/// Solves the LQR problem for weights `Q` (`n × n`) and `R` (`m × m`).
///
/// ```
/// use stmpc_engine::lqr::lqr;
/// let a = faer::mat![[1.0, 0.1], [0.0, 1.0]];
/// let b = faer::mat![[0.005], [0.1]];
/// let l = lqr(&a, &b, &faer::mat![[1.0, 0.0], [0.0, 1.0]], &faer::mat![[1.0]]).unwrap();
/// assert!(l.spectral_radius < 1.0);
/// ```
///
/// # Errors
/// [`EngineError::QNotPsd`], [`EngineError::RNotPd`], [`EngineError::NotStabilizable`],
/// [`EngineError::RiccatiDiverged`], [`EngineError::Shape`].
#[allow(non_snake_case)]
pub fn lqr(A: &Mat<f64>, B: &Mat<f64>, Q: &Mat<f64>, R: &Mat<f64>) -> Result<Lqr> {
    let (n, m) = (A.nrows(), B.ncols());
    shape("Q", Q, n, n)?;
    shape("R", R, m, m)?;
    shape("B", B, n, m)?;
    check_weights(Q, R)?;
    check_stabilizable(A, B)?;
    let rinv = R.partial_piv_lu().inverse();
    let mut ak = A.clone();
    let mut gk = B * &rinv * B.transpose();
    let mut hk = Q.clone();
    let id = Mat::<f64>::identity(n, n);
    let mut iterations = 0;
    let mut residual = f64::INFINITY;
    for it in 0..100 {
        iterations = it + 1;
        let w = (&id + &gk * &hk).partial_piv_lu().inverse();
        let a_next = &ak * &w * &ak;
        let g_next = &gk + &ak * &w * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w * &ak;
        let delta = max_abs(&(&h_next - &hk));
        let scale = max_abs(&h_next).max(1.0);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !delta.is_finite() {
            break;
        }
        residual = delta / scale;
        if residual < 1e-14 {
            break;
        }
    }
    let p = hk;
    let btpb = B.transpose() * &p * B + R;
    let k = -(btpb.partial_piv_lu().solve(&(B.transpose() * &p * A)));
    // DARE residual as the final check
    let res = A.transpose() * &p * A - &p + Q + A.transpose() * &p * B * &k;
    let rel = max_abs(&res) / max_abs(&p).max(1.0);
    if !rel.is_finite() || rel > 1e-8 {
        return Err(EngineError::RiccatiDiverged {
            iterations,
            residual: if rel.is_finite() { rel } else { residual },
        });
    }
    let rho = spectral_radius(&(A + B * &k))?;
    if rho >= 1.0 {
        return Err(EngineError::UnstableClosedLoop {
            spectral_radius: rho,
        });
    }
    Ok(Lqr {
        k,
        p,
        spectral_radius: rho,
        iterations,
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
    crate::linalg::check_finite(what, m)
}

fn max_abs(m: &Mat<f64>) -> f64 {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .fold(0.0f64, |a, (i, j)| a.max(m[(i, j)].abs()))
}

fn min_sym_eigenvalue(m: &Mat<f64>) -> Result<(f64, f64)> {
    let asym = max_abs(&(m - m.transpose()));
    let sym = (m + m.transpose()) * faer::Scale(0.5);
    let ev = sym
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .map_err(|e| EngineError::Solver {
            backend: "faer eigenvalues",
            reason: format!("{e:?}"),
        })?;
    Ok((ev.iter().copied().fold(f64::INFINITY, f64::min), asym))
}

/// `Q = Qᵀ ⪰ 0` and `R = Rᵀ ≻ 0` (relative tolerance `1e-12`).
#[allow(non_snake_case)]
fn check_weights(Q: &Mat<f64>, R: &Mat<f64>) -> Result<()> {
    let (qmin, qasym) = min_sym_eigenvalue(Q)?;
    let qscale = max_abs(Q).max(1e-300);
    if qasym > 1e-12 * qscale || qmin < -1e-12 * qscale {
        return Err(EngineError::QNotPsd {
            min_eigenvalue: qmin,
            asymmetry: qasym,
        });
    }
    let (rmin, rasym) = min_sym_eigenvalue(R)?;
    let rscale = max_abs(R).max(1e-300);
    if rasym > 1e-12 * rscale || rmin <= 1e-12 * rscale {
        return Err(EngineError::RNotPd {
            min_eigenvalue: rmin,
        });
    }
    Ok(())
}

/// PBH test for every eigenvalue on or outside the unit circle: `σ_min([A − λI, B])`
/// must be at least `1e-10·max(1, max|A|, max|B|)` (relative numerical rank).
#[allow(non_snake_case)]
pub fn check_stabilizable(A: &Mat<f64>, B: &Mat<f64>) -> Result<()> {
    let (n, m) = (A.nrows(), B.ncols());
    let ev = A.eigenvalues().map_err(|e| EngineError::Solver {
        backend: "faer eigenvalues",
        reason: format!("{e:?}"),
    })?;
    let scale = max_abs(A).max(max_abs(B)).max(1.0);
    for lam in ev {
        let modulus = lam.re.hypot(lam.im);
        if modulus < 1.0 - 1e-12 {
            continue;
        }
        let pbh = Mat::<c64>::from_fn(n, n + m, |i, j| {
            if j < n {
                c64::new(
                    A[(i, j)] - if i == j { lam.re } else { 0.0 },
                    if i == j { -lam.im } else { 0.0 },
                )
            } else {
                c64::new(B[(i, j - n)], 0.0)
            }
        });
        let sv = pbh.singular_values().map_err(|e| EngineError::Solver {
            backend: "faer SVD",
            reason: format!("{e:?}"),
        })?;
        let sigma_min = sv.iter().copied().fold(f64::INFINITY, f64::min);
        let threshold = 1e-10 * scale;
        if sigma_min < threshold {
            return Err(EngineError::NotStabilizable {
                re: lam.re,
                im: lam.im,
                modulus,
                sigma_min,
                threshold,
                scale,
            });
        }
    }
    Ok(())
}

/// Finds diagonal weights `Q = diag(q)`, `R = r I` reproducing a target gain, by a
/// coarse-to-fine search over `log q` (used to report the weights behind the seed's
/// `K⁰`). Returns `(q, r, ‖K(q) − K_target‖∞)`.
#[allow(non_snake_case)]
pub fn fit_diagonal_weights(
    A: &Mat<f64>,
    B: &Mat<f64>,
    k_target: &Mat<f64>,
    r: f64,
) -> Result<(Vec<f64>, f64, f64)> {
    let n = A.nrows();
    let R = Mat::<f64>::identity(B.ncols(), B.ncols()) * faer::Scale(r);
    let err_of = |q: &[f64]| -> f64 {
        let Q = Mat::from_fn(n, n, |i, j| if i == j { q[i] } else { 0.0 });
        lqr(A, B, &Q, &R)
            .map(|l| (&l.k - k_target).norm_l2())
            .unwrap_or(f64::INFINITY)
    };
    let to_q = |logq: &[f64]| logq.iter().map(|v| 10f64.powf(*v)).collect::<Vec<_>>();
    // the Frobenius norm is searched (a max-norm stalls when axes are symmetric), the
    // max-abs error reported
    let (logq, _) = pattern_search(vec![0.0; n], 2.0, 1e-7, 0.0, &|p| err_of(&to_q(p)));
    let q = to_q(&logq);
    let Q = Mat::from_fn(n, n, |i, j| if i == j { q[i] } else { 0.0 });
    let best = lqr(A, B, &Q, &R).map_or(f64::INFINITY, |l| max_abs(&(&l.k - k_target)));
    Ok((q, r, best))
}

/// Finds a positive semidefinite `Q = LLᵀ` (any `L` lower triangular) with `R = r I`
/// whose LQR gain reproduces `k_target`, by pattern search on the entries of `L` starting
/// from the best diagonal fit. Returns `(Q, ‖K(Q) − K_target‖∞)`. Used to report weights
/// behind a published gain such as the seed's `K⁰`, which no diagonal `Q` reproduces.
#[allow(non_snake_case)]
pub fn fit_weights(
    A: &Mat<f64>,
    B: &Mat<f64>,
    k_target: &Mat<f64>,
    r: f64,
) -> Result<(Mat<f64>, f64)> {
    let n = A.nrows();
    let R = Mat::<f64>::identity(B.ncols(), B.ncols()) * faer::Scale(r);
    let (qd, _, _) = fit_diagonal_weights(A, B, k_target, r)?;
    let idx: Vec<(usize, usize)> = (0..n).flat_map(|i| (0..=i).map(move |j| (i, j))).collect();
    let q_of = |p: &[f64]| {
        let l = Mat::from_fn(n, n, |i, j| {
            idx.iter().position(|&x| x == (i, j)).map_or(0.0, |k| p[k])
        });
        &l * l.transpose()
    };
    let err_of = |p: &[f64]| {
        lqr(A, B, &q_of(p), &R)
            .map(|l| (&l.k - k_target).norm_l2())
            .unwrap_or(f64::INFINITY)
    };
    let p0: Vec<f64> = idx
        .iter()
        .map(|&(i, j)| if i == j { qd[i].max(1e-6).sqrt() } else { 0.0 })
        .collect();
    let step = p0.iter().fold(1.0f64, |a, v| a.max(v.abs())) * 0.25;
    let (p, _) = pattern_search(p0, step, 1e-9, 1e-10, &err_of);
    let best = lqr(A, B, &q_of(&p), &R).map_or(f64::INFINITY, |l| max_abs(&(&l.k - k_target)));
    Ok((q_of(&p), best))
}

/// Coordinate pattern search: try `±step` on each coordinate, keep improvements, halve the
/// step when none helps; stop below `min_step` or once the error is at most `good_enough`.
fn pattern_search(
    mut p: Vec<f64>,
    mut step: f64,
    min_step: f64,
    good_enough: f64,
    err_of: &dyn Fn(&[f64]) -> f64,
) -> (Vec<f64>, f64) {
    let mut best = err_of(&p);
    while step > min_step && best > good_enough {
        let mut improved = false;
        for k in 0..p.len() {
            for s in [step, -step] {
                let mut c = p.clone();
                c[k] += s;
                let e = err_of(&c);
                if e < best {
                    best = e;
                    p = c;
                    improved = true;
                }
            }
        }
        if !improved {
            step /= 2.0;
        }
    }
    (p, best)
}
