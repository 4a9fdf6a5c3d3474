//! Bounding box: `loⱼ = −h_P(−eⱼ)`, `hiⱼ = h_P(eⱼ)` (2n LPs, or the polygon in 2-D).
//!
//! Exact (the tightest axis-aligned box), up to the LP tolerance.

use crate::{AxisBox, HPolytope, Result, Support, Tolerance};
use rayon::prelude::*;

/// The tightest axis box containing a polytope.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let tri = HPolytope::from_halfspaces(&[vec![-1.0, 0.0], vec![0.0, -1.0], vec![1.0, 1.0]], &[0.0, 0.0, 1.0]).unwrap();
/// let bb = tri.bounding_box().unwrap();
/// assert!((bb.hi()[0] - 1.0).abs() < 1e-9 && bb.lo()[1].abs() < 1e-9);
/// ```
///
/// # Errors
/// [`crate::GeometryError::EmptySet`] or [`crate::GeometryError::Unbounded`].
pub fn bounding_box(p: &HPolytope, tol: &Tolerance) -> Result<AxisBox> {
    let n = p.dim();
    if n == 2 {
        let (poly, _) = crate::planar::polygon_of(p, tol)?;
        let v = poly.vertices();
        let lo = [
            v.iter().map(|q| q[0]).fold(f64::INFINITY, f64::min),
            v.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min),
        ];
        let hi = [
            v.iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max),
            v.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max),
        ];
        return AxisBox::new(&lo, &hi);
    }
    let vals: Vec<Result<f64>> = (0..2 * n)
        .into_par_iter()
        .map(|k| {
            let mut d = vec![0.0; n];
            d[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
            p.support_value(&d)
        })
        .collect();
    let mut lo = vec![0.0; n];
    let mut hi = vec![0.0; n];
    for (k, v) in vals.into_iter().enumerate() {
        let v = v?;
        if k % 2 == 0 {
            hi[k / 2] = v;
        } else {
            lo[k / 2] = -v;
        }
    }
    // guard against LP round-off making lo exceed hi on flat sets
    for j in 0..n {
        if lo[j] > hi[j] {
            let m = 0.5 * (lo[j] + hi[j]);
            lo[j] = m;
            hi[j] = m;
        }
    }
    AxisBox::new(&lo, &hi)
}
