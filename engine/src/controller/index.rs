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
    /// `l(x) = min{l : x ∈ Tˡ}`, or `None` outside `Tᴺ`.
    pub fn membership_index(&self, x: &[f64]) -> Option<usize> {
        let sets = &self.family.sets;
        let n = x.len();
        let inside = |l: usize| {
            let (rows, b) = &self.set_rows[l];
            if n == 2 {
                // the planar case, unrolled: two products per row
                let (x0, x1) = (x[0], x[1]);
                rows.chunks_exact(2)
                    .zip(b)
                    .all(|(a, bi)| a[0] * x0 + a[1] * x1 <= *bi)
            } else {
                rows.chunks_exact(n)
                    .zip(b)
                    .all(|(a, bi)| a.iter().zip(x).map(|(p, q)| p * q).sum::<f64>() <= *bi)
            }
        };
        if !self.family.nested {
            return sets.iter().position(|s| s.contains_tol(x, self.tol()));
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
