//! Step 1 of the on-line phase: `l(x) = min{l : x ∈ Tˡ}`, by binary search over the
//! nested family (the `O(log k)` sector test per set in 2-D, the padded rows otherwise;
//! a linear scan if nesting was not verified).

use super::Controller;
use crate::family::Family;
use stmpc_geometry::planar::{PlanarCut, SectorPolygon};
use stmpc_geometry::Tolerance;

/// Each set's rows (row-major) and `b + tol.distance(scale)`, contiguous for the
/// membership tests of the index search.
pub(super) type SetRows = Vec<(Vec<f64>, Vec<f64>)>;

/// The padded rows of every set of the family.
pub(super) fn set_rows(family: &Family, tol: &Tolerance) -> SetRows {
    family
        .sets
        .iter()
        .map(|s| {
            let eps = tol.distance(s.scale());
            (
                s.halfspaces().flat_map(|(a, _)| a.to_vec()).collect(),
                s.b().iter().map(|b| b + eps).collect(),
            )
        })
        .collect()
}

/// The sector index of a nested 2-D family whose sets all hold `x_eq` strictly inside;
/// `None` otherwise (the row path is used).
pub(super) fn sectors(
    set_rows: &[(Vec<f64>, Vec<f64>)],
    x_eq: &[f64],
    nested: bool,
    tol: &Tolerance,
) -> Option<Vec<SectorPolygon>> {
    if x_eq.len() != 2 || !nested {
        return None;
    }
    let c = [x_eq[0], x_eq[1]];
    set_rows
        .iter()
        .map(
            |(rows, b)| match stmpc_geometry::planar::intersect_halfplanes(rows, b, tol) {
                Ok(PlanarCut::Polygon { polygon, .. }) => SectorPolygon::new(&polygon, c).ok(),
                _ => None,
            },
        )
        .collect()
}

impl Controller {
    /// `l(x) = min{l : x ∈ Tˡ}`, or `None` outside `Tᴺ`. A point of the wrong length
    /// is in no set (as for [`stmpc_geometry::HPolytope::contains`]): `None`
    /// ([`Controller::step`] refuses it with [`crate::EngineError::Shape`]).
    pub fn membership_index(&self, x: &[f64]) -> Option<usize> {
        if x.len() != self.sys.n() {
            return None;
        }
        let sets = &self.family.sets;
        let inside = |l: usize| {
            let (rows, b) = &self.set_rows[l];
            holds(rows, b, x)
        };
        if !self.family.nested {
            // the first set holding x: every set is robustly one-step controllable into
            // the previous one, so the index still drops by one per step
            return (0..sets.len()).find(|&l| inside(l));
        }
        if let Some(sec) = &self.sectors {
            let p = [x[0], x[1]];
            let theta = SectorPolygon::angle(sec[0].center(), p);
            return search(sets.len() - 1, |l| sec[l].contains_at(p, theta));
        }
        search(sets.len() - 1, inside)
    }

    /// Whether the index search uses the `O(log k)` 2-D sector path (nested 2-D
    /// families whose sets hold `x_eq` strictly inside) instead of the row path.
    pub fn uses_sector_index(&self) -> bool {
        self.sectors.is_some()
    }
}

/// Whether `aᵢ·x ≤ bᵢ` for every row `aᵢ` of `rows` (row-major, `x.len()` columns; a
/// NaN product counts as outside). Rows go in blocks of four with independent sums, so
/// the products pipeline, and the scan stops at the first block with a row violated;
/// each sum is taken in the order of a plain dot product, so the verdicts are the
/// plain loop's. Dimensions 1 to 8 are unrolled at compile time.
pub(super) fn holds(rows: &[f64], b: &[f64], x: &[f64]) -> bool {
    macro_rules! unrolled {
        ($($n:literal)*) => {
            match x.len() {
                $($n => holds_n::<$n>(rows, b, x.try_into().expect("the length was matched")),)*
                n => rows
                    .chunks_exact(n)
                    .zip(b)
                    .all(|(a, bi)| a.iter().zip(x).map(|(p, q)| p * q).sum::<f64>() <= *bi),
            }
        };
    }
    unrolled!(1 2 3 4 5 6 7 8)
}

#[inline]
fn holds_n<const N: usize>(rows: &[f64], b: &[f64], x: &[f64; N]) -> bool {
    let dot = |a: &[f64]| {
        let mut s = 0.0;
        for j in 0..N {
            s += a[j] * x[j];
        }
        s
    };
    let mut blocks = rows.chunks_exact(4 * N);
    let mut bounds = b.chunks_exact(4);
    for (r, bi) in (&mut blocks).zip(&mut bounds) {
        let s = [
            dot(&r[..N]),
            dot(&r[N..2 * N]),
            dot(&r[2 * N..3 * N]),
            dot(&r[3 * N..]),
        ];
        // `!(s ≤ b)` so that a NaN is outside
        if !((s[0] <= bi[0]) & (s[1] <= bi[1]) & (s[2] <= bi[2]) & (s[3] <= bi[3])) {
            return false;
        }
    }
    blocks
        .remainder()
        .chunks_exact(N)
        .zip(bounds.remainder())
        .all(|(a, bi)| dot(a) <= *bi)
}

/// The smallest `l ≤ n` with `inside(l)` for a monotone `inside`, or `None`.
#[inline]
fn search(n: usize, inside: impl Fn(usize) -> bool) -> Option<usize> {
    if !inside(n) {
        return None;
    }
    let (mut lo, mut hi) = (0usize, n);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if inside(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    Some(lo)
}

#[cfg(test)]
mod tests {
    use super::holds;
    use proptest::prelude::*;

    proptest! {
        /// The blocked, unrolled scan gives the plain loop's verdict, for every dimension
        /// it unrolls and one past, at row counts around the block size, for points on,
        /// inside and outside the rows.
        #[test]
        fn blocked_scan_is_the_plain_loop(
            n in 1usize..10,
            k in 0usize..11,
            seed in proptest::collection::vec(-1.0f64..1.0, 200),
            pick in 0usize..11,
            shift in prop_oneof![Just(0.0), -1e-3f64..1e-3],
        ) {
            let rows: Vec<f64> = (0..k * n).map(|i| seed[i % 200] + 0.01 * (i / 200) as f64).collect();
            let x: Vec<f64> = (0..n).map(|j| seed[(7 * j + 3) % 200]).collect();
            let dot = |a: &[f64]| a.iter().zip(&x).map(|(p, q)| p * q).sum::<f64>();
            let mut b: Vec<f64> = rows.chunks_exact(n).map(|a| dot(a) + 0.5).collect();
            if pick < k {
                // one row exactly tight, then moved by `shift`
                b[pick] = dot(&rows[pick * n..(pick + 1) * n]) + shift;
            }
            let plain = rows.chunks_exact(n).zip(&b).all(|(a, bi)| dot(a) <= *bi);
            prop_assert_eq!(holds(&rows, &b, &x), plain);
        }
    }

    #[test]
    fn a_nan_state_is_outside() {
        let rows = [1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, -1.0];
        let b = [1.0; 4];
        assert!(holds(&rows, &b, &[0.5, 0.5]));
        assert!(!holds(&rows, &b, &[f64::NAN, 0.5]));
        assert!(!holds(&rows[..6], &b[..3], &[0.5, f64::NAN]));
    }
}
