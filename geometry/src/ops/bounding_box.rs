//! Bounding box: `loⱼ = −h_P(−eⱼ)`, `hiⱼ = h_P(eⱼ)` (2n LPs, or the polygon in 2-D).
//!
//! Exact (the tightest axis-aligned box), up to the LP tolerance. When every row of `P`
//! is `±eⱼ` (input and control boxes, the common case) `P` is itself a box and the bounds
//! are read off the rows, `hiⱼ = min{bᵢ : aᵢ = eⱼ}`, `loⱼ = max{−bᵢ : aᵢ = −eⱼ}`, with no
//! LP; an unbounded or empty box of that kind still goes through the LPs, so that the
//! errors are the same on both paths.

use crate::{AxisBox, Context, HPolytope, Result, Support};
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
/// [`crate::GeometryError::EmptySet`] or [`crate::GeometryError::Unbounded`];
/// [`crate::GeometryError::Interrupted`] once the context's deadline has passed (polled
/// inside the LPs, [`crate::Deadline::within`]).
pub fn bounding_box<'a>(p: &HPolytope, ctx: impl Into<Context<'a>>) -> Result<AxisBox> {
    let Context { tol, deadline } = ctx.into();
    let n = p.dim();
    if let Some((lo, hi)) = axis_aligned_bounds(p) {
        return AxisBox::new(&lo, &hi);
    }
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
            deadline.within(|| p.support_value(&d))
        })
        .collect();
    box_of_supports(n, vals)
}

/// The bounds of a polytope whose rows are all `±eⱼ` (rows are unit-normalised, so such a
/// row holds exactly one `±1.0`); `None` for any other row, or when a coordinate is
/// unbounded or its bounds cross (those cases are left to the LPs).
fn axis_aligned_bounds(p: &HPolytope) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = p.dim();
    let mut lo = vec![f64::NEG_INFINITY; n];
    let mut hi = vec![f64::INFINITY; n];
    for (a, b) in p.halfspaces() {
        let mut axis = None;
        for (j, &v) in a.iter().enumerate() {
            if v != 0.0 {
                if axis.is_some() {
                    return None;
                }
                axis = Some((j, v));
            }
        }
        match axis? {
            (j, 1.0) => hi[j] = hi[j].min(b),
            (j, -1.0) => lo[j] = lo[j].max(-b),
            _ => return None,
        }
    }
    let finite = lo.iter().chain(&hi).all(|v| v.is_finite());
    (finite && lo.iter().zip(&hi).all(|(l, h)| l <= h)).then_some((lo, hi))
}

/// The box of the support values `h(e₀), h(−e₀), h(e₁), …` (in that order): `hiⱼ = h(eⱼ)`,
/// `loⱼ = −h(−eⱼ)`, with crossed bounds (LP round-off on flat sets) met in the middle.
pub(crate) fn box_of_supports(n: usize, vals: Vec<Result<f64>>) -> Result<AxisBox> {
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
    for j in 0..n {
        if lo[j] > hi[j] {
            let m = 0.5 * (lo[j] + hi[j]);
            lo[j] = m;
            hi[j] = m;
        }
    }
    AxisBox::new(&lo, &hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Support, Tolerance};

    /// The row-reading path against the LPs (`h_P(±eⱼ)` from the simplex), on boxes
    /// with redundant axis rows, in 1 to 5 dimensions.
    #[test]
    fn axis_rows_agree_with_the_support_lps() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in 1..=5 {
            for _ in 0..20 {
                let mut rows = Vec::new();
                let mut b = Vec::new();
                for j in 0..n {
                    for sign in [1.0, -1.0] {
                        for _ in 0..2 {
                            let mut r = vec![0.0; n];
                            r[j] = sign * (0.5 + 3.0 * next());
                            b.push(r[j].abs() * (0.1 + 10.0 * next()));
                            rows.push(r);
                        }
                    }
                }
                let p = HPolytope::from_halfspaces(&rows, &b).unwrap();
                let fast = bounding_box(&p, &Tolerance::DEFAULT).unwrap();
                assert!(axis_aligned_bounds(&p).is_some());
                for j in 0..n {
                    let mut e = vec![0.0; n];
                    e[j] = 1.0;
                    let hi = p.support_value(&e).unwrap();
                    e[j] = -1.0;
                    let lo = -p.support_value(&e).unwrap();
                    assert!(
                        (fast.hi()[j] - hi).abs() <= 1e-9 * (1.0 + hi.abs()),
                        "{n} {j}"
                    );
                    assert!(
                        (fast.lo()[j] - lo).abs() <= 1e-9 * (1.0 + lo.abs()),
                        "{n} {j}"
                    );
                }
            }
        }
    }

    /// A tilted row, an unbounded coordinate and crossed bounds leave the fast path.
    #[test]
    fn other_rows_go_to_the_lps() {
        let tilted = HPolytope::from_halfspaces(
            &[
                vec![1.0, 0.0],
                vec![-1.0, 0.0],
                vec![0.0, -1.0],
                vec![1.0, 1.0],
            ],
            &[1.0, 1.0, 1.0, 1.0],
        )
        .unwrap();
        assert!(axis_aligned_bounds(&tilted).is_none());
        let open =
            HPolytope::from_halfspaces(&[vec![1.0, 0.0], vec![-1.0, 0.0]], &[1.0, 1.0]).unwrap();
        assert!(axis_aligned_bounds(&open).is_none());
        assert!(matches!(
            bounding_box(&open, &Tolerance::DEFAULT),
            Err(crate::GeometryError::Unbounded { .. })
        ));
        let crossed = HPolytope::from_halfspaces(&[vec![1.0], vec![-1.0]], &[-1.0, -2.0]).unwrap();
        assert!(axis_aligned_bounds(&crossed).is_none());
        assert!(bounding_box(&crossed, &Tolerance::DEFAULT).is_err());
    }
}
