//! Slices: `{z : x ∈ P, x_F = v, x_R = z}`, the set of the remaining coordinates `R`
//! when the coordinates `F` are fixed at the values `v`. Exact: row `aᵢ` becomes its
//! restriction to `R` with right-hand side `bᵢ − Σ_{j∈F} aᵢⱼ vⱼ`.

use crate::error::check_finite_vec;
use crate::sets::hpolytope::dot;
use crate::{GeometryError, HPolytope, Result, Tolerance};

/// The slice of `p` at `x[dims[i]] = values[i]`, in the remaining coordinates (in
/// increasing order). A row whose restriction vanishes is dropped when the fixed values
/// satisfy it, and makes the slice empty otherwise: the result is then the empty set
/// `{z : z₀ ≤ −1, −z₀ ≤ −1}`, which [`HPolytope::is_empty`] reports.
///
/// ```
/// use stmpc_geometry::ops::slice::slice;
/// use stmpc_geometry::{HPolytope, Tolerance};
/// let cube = HPolytope::from_box(&[-1.0; 3], &[1.0; 3]).unwrap();
/// let square = slice(&cube, &[1], &[0.5], &Tolerance::DEFAULT).unwrap();
/// assert_eq!(square.dim(), 2);
/// assert!(square.contains(&[1.0, -1.0]));
/// assert!(slice(&cube, &[1], &[2.0], &Tolerance::DEFAULT).unwrap().is_empty().unwrap());
/// ```
///
/// # Errors
/// [`GeometryError::DimensionMismatch`] when `dims` and `values` differ in length,
/// [`GeometryError::InvalidCoordinate`] for a coordinate out of range or repeated,
/// [`GeometryError::ZeroDimension`] when every coordinate is fixed (use membership),
/// [`GeometryError::NonFinite`] for a non-finite value.
pub fn slice(p: &HPolytope, dims: &[usize], values: &[f64], tol: &Tolerance) -> Result<HPolytope> {
    let n = p.dim();
    crate::error::check_dim("slice values vs coordinates", dims.len(), values.len())?;
    check_finite_vec("slice values", values)?;
    let mut fixed = vec![None; n];
    for (&d, &v) in dims.iter().zip(values) {
        let slot = fixed.get_mut(d).ok_or(GeometryError::InvalidCoordinate {
            index: d,
            dim: n,
            reason: "out of range",
        })?;
        if slot.replace(v).is_some() {
            return Err(GeometryError::InvalidCoordinate {
                index: d,
                dim: n,
                reason: "repeated",
            });
        }
    }
    let free: Vec<usize> = (0..n).filter(|&j| fixed[j].is_none()).collect();
    if free.is_empty() {
        return Err(GeometryError::ZeroDimension {
            what: "slice (every coordinate is fixed)",
        });
    }
    let eps = tol.distance(p.scale());
    let mut rows = Vec::with_capacity(p.n_rows());
    let mut b = Vec::with_capacity(p.n_rows());
    for (a, bi) in p.halfspaces() {
        let shift: f64 = (0..n).filter_map(|j| fixed[j].map(|v| a[j] * v)).sum();
        let row: Vec<f64> = free.iter().map(|&j| a[j]).collect();
        let rhs = bi - shift;
        if dot(&row, &row).sqrt() <= tol.pivot {
            if rhs < -eps {
                return empty(free.len());
            }
            continue;
        }
        rows.push(row);
        b.push(rhs);
    }
    if rows.is_empty() {
        return HPolytope::universe(free.len());
    }
    HPolytope::from_halfspaces(&rows, &b)
}

/// The empty set of `ℝᵐ` as two opposite rows.
fn empty(m: usize) -> Result<HPolytope> {
    let mut e0 = vec![0.0; m];
    e0[0] = 1.0;
    let minus: Vec<f64> = e0.iter().map(|x| -x).collect();
    HPolytope::from_halfspaces(&[e0, minus], &[-1.0, -1.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance::DEFAULT;

    #[test]
    fn a_slice_of_a_simplex_is_a_smaller_simplex() {
        let s = HPolytope::from_vertices(&[
            vec![0.0, 0.0, 0.0],
            vec![1.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0],
        ])
        .unwrap();
        let t = slice(&s, &[2], &[0.5], &TOL).unwrap();
        assert!((t.volume().unwrap() - 0.125).abs() < 1e-12);
    }

    #[test]
    fn bad_coordinates_are_errors() {
        let sq = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
        assert!(slice(&sq, &[2], &[0.0], &TOL).is_err());
        assert!(slice(&sq, &[0, 0], &[0.0, 0.0], &TOL).is_err());
        assert!(slice(&sq, &[0, 1], &[0.0, 0.0], &TOL).is_err());
        assert!(slice(&sq, &[0], &[f64::INFINITY], &TOL).is_err());
        assert!(slice(&sq, &[0], &[], &TOL).is_err());
    }
}
