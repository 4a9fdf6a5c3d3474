//! Small dense linear-algebra helpers over faer: validated construction, products,
//! spectral radius, and the matrix exponential used by ZOH discretisation.

use crate::{EngineError, Result};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// A faer matrix from rows, validated for shape and finiteness.
///
/// # Errors
/// [`EngineError::Shape`] for ragged rows or the wrong size (when `expect` is given),
/// [`EngineError::NonFinite`] for NaN/inf entries.
pub fn mat_from_rows(
    what: &'static str,
    rows: &[Vec<f64>],
    expect: Option<(usize, usize)>,
) -> Result<Mat<f64>> {
    let r = rows.len();
    let c = rows.first().map_or(0, |x| x.len());
    let (er, ec) = expect.unwrap_or((r, c));
    if r != er || rows.iter().any(|x| x.len() != ec) {
        let bad = rows.iter().map(|x| x.len()).find(|&l| l != ec).unwrap_or(c);
        return Err(EngineError::Shape {
            what,
            expected_rows: er,
            expected_cols: ec,
            rows: r,
            cols: bad,
        });
    }
    for (i, row) in rows.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(EngineError::NonFinite {
                    what,
                    row: i,
                    col: j,
                    value: *v,
                });
            }
        }
    }
    Ok(Mat::from_fn(r, c, |i, j| rows[i][j]))
}

/// Checks that every entry of `m` is finite, naming the first offending entry.
pub(crate) fn check_finite(what: &'static str, m: &Mat<f64>) -> Result<()> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            if !m[(i, j)].is_finite() {
                return Err(EngineError::NonFinite {
                    what,
                    row: i,
                    col: j,
                    value: m[(i, j)],
                });
            }
        }
    }
    Ok(())
}

/// Rows of a faer matrix (for serialisation).
pub fn mat_to_rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// `M v`.
pub fn mat_vec(m: &Mat<f64>, v: &[f64]) -> Vec<f64> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)] * v[j]).sum())
        .collect()
}

/// `Mᵀ v`.
pub fn mat_t_vec(m: &Mat<f64>, v: &[f64]) -> Vec<f64> {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)] * v[i]).sum())
        .collect()
}

/// Spectral radius `max |λᵢ|`.
pub fn spectral_radius(m: &Mat<f64>) -> Result<f64> {
    let ev = m.eigenvalues().map_err(|e| EngineError::Solver {
        backend: "faer eigenvalues",
        reason: format!("{e:?}"),
    })?;
    Ok(ev.iter().map(|z| z.re.hypot(z.im)).fold(0.0, f64::max))
}

/// `‖M‖₁` (max column sum; infinite when a sum overflows, NaN when an entry is).
pub fn norm1(m: &Mat<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, |a: f64, v| {
            if a.is_nan() || v.is_nan() {
                f64::NAN
            } else {
                a.max(v)
            }
        })
}

/// The matrix exponential `e^M` by scaling and squaring with the diagonal `[6/6]` Padé
/// approximant: `M` is scaled by `2⁻ˢ` until `‖M/2ˢ‖₁ ≤ 1/2`, the approximant
/// `D⁻¹N` is formed with one LU solve, and the result is squared `s` times. The
/// truncation error is below `10⁻¹⁵` relative for `‖M/2ˢ‖₁ ≤ 1/2`. A finite norm
/// needs at most [`EXPM_MAX_SQUARINGS`] squarings, so the cost is bounded whatever `M`.
///
/// # Errors
/// [`EngineError::ExponentTooLarge`] when `‖M‖₁` is not finite (a NaN or infinite
/// entry, or a column sum that overflows), or when `e^M` is not (its entries overflow:
/// `e^{1000}`).
pub fn expm(m: &Mat<f64>) -> Result<Mat<f64>> {
    let n = m.nrows();
    let norm = norm1(m);
    if !norm.is_finite() {
        return Err(EngineError::ExponentTooLarge { norm });
    }
    // norm / 0.5 < 2^1025 for any finite norm
    let s = if norm > 0.5 {
        ((norm / 0.5).log2().ceil() as i32).min(EXPM_MAX_SQUARINGS)
    } else {
        0
    };
    let x = m * faer::Scale(0.5f64.powi(s));
    // Padé [6/6] coefficients c_k = (12−k)! 6! / (12! k! (6−k)!)
    let c = [
        1.0,
        0.5,
        5.0 / 44.0,
        1.0 / 66.0,
        1.0 / 792.0,
        1.0 / 15840.0,
        1.0 / 665280.0,
    ];
    let id = Mat::<f64>::identity(n, n);
    let mut num = &id * faer::Scale(c[0]);
    let mut den = &id * faer::Scale(c[0]);
    let mut pow = id.clone();
    for (k, ck) in c.iter().enumerate().skip(1) {
        pow = &pow * &x;
        num += &pow * faer::Scale(*ck);
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        den += &pow * faer::Scale(sign * ck);
    }
    let mut e = den.partial_piv_lu().solve(&num);
    for _ in 0..s {
        e = &e * &e;
    }
    if !norm1(&e).is_finite() {
        return Err(EngineError::ExponentTooLarge { norm });
    }
    Ok(e)
}

/// The most squarings [`expm`] performs: `log₂(2·f64::MAX)` rounded up, what a finite
/// `‖M‖₁` can need.
pub const EXPM_MAX_SQUARINGS: i32 = 1025;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_rotation_generator() {
        let t = 2.5f64;
        let m = faer::mat![[0.0, -t], [t, 0.0]];
        let e = expm(&m).unwrap();
        assert!((e[(0, 0)] - t.cos()).abs() < 1e-14);
        assert!((e[(1, 0)] - t.sin()).abs() < 1e-14);
    }

    #[test]
    fn expm_of_nilpotent_and_diagonal() {
        let m = faer::mat![[0.0, 1.0], [0.0, 0.0]];
        let e = expm(&m).unwrap();
        assert!((e[(0, 1)] - 1.0).abs() < 1e-15 && (e[(0, 0)] - 1.0).abs() < 1e-15);
        let d = faer::mat![[-3.0, 0.0], [0.0, 40.0]];
        let e = expm(&d).unwrap();
        // squaring 2⁷ times amplifies round-off: relative 1e-13
        assert!((e[(0, 0)] / (-3.0f64).exp() - 1.0).abs() < 1e-13);
        assert!((e[(1, 1)] / 40.0f64.exp() - 1.0).abs() < 1e-13);
    }

    /// A norm that overflows (the grid generator's `A_c` at `T_s = 1e308`: this hung
    /// for `i32::MAX` squarings once), an infinite or NaN entry, or an exponential that
    /// overflows: refused at once; large finite norms are computed with a bounded number
    /// of squarings.
    #[test]
    fn expm_refuses_what_double_precision_cannot_exponentiate() {
        let grid = faer::mat![[0.0, 1e308, 0.0], [0.0, -1.5e306, 3.8e307], [0.0, 0.0, 0.0]];
        for m in [
            grid,
            faer::mat![[f64::INFINITY]],
            faer::mat![[f64::NAN]],
            faer::mat![[f64::NAN, 1e300], [0.0, 0.0]],
            faer::mat![[1000.0]],
        ] {
            assert!(
                matches!(expm(&m), Err(EngineError::ExponentTooLarge { .. })),
                "{m:?}"
            );
        }
        let e = expm(&faer::mat![[-1e300]]).unwrap();
        assert_eq!(e[(0, 0)], 0.0);
        let e = expm(&faer::mat![[700.0]]).unwrap();
        assert!((e[(0, 0)] / 700.0f64.exp() - 1.0).abs() < 1e-12);
    }
}
