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

/// The simplest weights whose LQR gain is a given, printed gain: see
/// [`crate::inverse_lqr`], where the inverse problem is solved as a convex program.
pub use crate::inverse_lqr::fit_weights;
