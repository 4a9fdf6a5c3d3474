//! [`RegionGrid`]: a uniform grid over regions' bounding boxes, for "which regions can be
//! within `d_min` of this one" queries while regions are added.
//!
//! Each region is filed under every cell its outward-rounded box ([`Region::aabb`])
//! overlaps. A query visits the cells of its own box grown by `d_min` (rounded up) and
//! reports each filed region once, in the first cell the two boxes share, when the boxes
//! are within `d_min` ([`boxes_within`]). Boxes with a non-finite coordinate, or spanning
//! more than [`MAX_CELLS_PER_AXIS`] cells along an axis, are kept in a list every query
//! reports, so that no pair within `d_min` is ever missed: the grid is as conservative as
//! the sort-and-sweep of [`crate::collision`]. The caller decides each reported pair with
//! the exact test [`crate::region::conflict`].

use crate::region::{boxes_within, Region};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use stmpc_geometry::planar::separation::{sum_down, sum_up};

/// A box spanning more cells than this along an axis is reported by every query instead.
pub const MAX_CELLS_PER_AXIS: f64 = 16.0;

type Aabb = [[f64; 2]; 2];

/// A multiplicative hash of cell coordinates (cells are not attacker-chosen keys).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn write_i64(&mut self, i: i64) {
        self.write_u64(i as u64);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// No entry: the end of a cell's list.
const NONE: u32 = u32::MAX;

/// A uniform grid of regions keyed by the caller's index (module docs).
#[derive(Debug, Clone)]
pub struct RegionGrid<'a> {
    cell: f64,
    d_min: f64,
    /// The first entry of each cell's list.
    cells: HashMap<(i64, i64), u32, BuildHasherDefault<CellHasher>>,
    /// `(slot, next entry of the same cell)`.
    entries: Vec<(u32, u32)>,
    everywhere: Vec<usize>,
    filed: Vec<(usize, &'a Region, Aabb)>,
}

/// A cell side for `sample`, the current regions: six times their median box extent
/// (requested regions are a few times larger, and fewer cells per region keep inserts
/// cheap), at least `d_min` (3 when `sample` is empty).
pub fn cell_size(sample: &[&Region], d_min: f64) -> f64 {
    let mut extent: Vec<f64> = sample
        .iter()
        .map(|r| {
            let b = r.aabb();
            (b[1][0] - b[0][0]).max(b[1][1] - b[0][1])
        })
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    let mid = extent.len() / 2;
    let median = if extent.is_empty() {
        0.5
    } else {
        *extent.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    (6.0 * median).max(d_min).max(f64::MIN_POSITIVE)
}

impl<'a> RegionGrid<'a> {
    /// An empty grid of cells of side `cell` ([`cell_size`]) for queries at distance
    /// `d_min`, with room for about `capacity` regions.
    pub fn new(cell: f64, d_min: f64, capacity: usize) -> Self {
        RegionGrid {
            cell,
            d_min,
            cells: HashMap::with_capacity_and_hasher(4 * capacity, Default::default()),
            entries: Vec::with_capacity(4 * capacity),
            everywhere: Vec::new(),
            filed: Vec::with_capacity(capacity),
        }
    }

    /// The cell range `[lo, hi]` per axis covered by `b`, or `None` when it is not finite
    /// or too large for the grid.
    fn span(&self, b: &Aabb) -> Option<[[i64; 2]; 2]> {
        let mut out = [[0i64; 2]; 2];
        for k in 0..2 {
            let (lo, hi) = ((b[0][k] / self.cell).floor(), (b[1][k] / self.cell).floor());
            if !(lo.is_finite() && hi.is_finite()) || hi - lo > MAX_CELLS_PER_AXIS {
                return None;
            }
            out[k] = [lo as i64, hi as i64];
        }
        Some(out)
    }

    /// Files `region` under the caller's index `key`.
    pub fn insert(&mut self, key: usize, region: &'a Region) {
        let b = region.aabb();
        let slot = self.filed.len();
        self.filed.push((key, region, b));
        match self.span(&b) {
            None => self.everywhere.push(slot),
            Some(s) => {
                for i in s[0][0]..=s[0][1] {
                    for j in s[1][0]..=s[1][1] {
                        let at = self.entries.len() as u32;
                        let head = self.cells.entry((i, j)).or_insert(NONE);
                        self.entries.push((slot as u32, *head));
                        *head = at;
                    }
                }
            }
        }
    }

    /// Calls `visit(key, region)` once for every filed region whose box is within `d_min`
    /// of `query`'s box, until `visit` returns `true` (found); returns whether it did.
    pub fn any_near(&self, query: &Region, visit: &mut dyn FnMut(usize, &Region) -> bool) -> bool {
        let q = query.aabb();
        let grown = [
            [
                sum_down(q[0][0], -self.d_min),
                sum_down(q[0][1], -self.d_min),
            ],
            [sum_up(q[1][0], self.d_min), sum_up(q[1][1], self.d_min)],
        ];
        let mut check = |slot: usize| {
            let (key, region, b) = &self.filed[slot];
            boxes_within(&q, b, self.d_min) && visit(*key, region)
        };
        if self.everywhere.iter().any(|&s| check(s)) {
            return true;
        }
        let Some(s) = self.span(&grown) else {
            // a query too large for the grid: every filed region
            return (0..self.filed.len())
                .any(|slot| !self.everywhere.contains(&slot) && check(slot));
        };
        for i in s[0][0]..=s[0][1] {
            for j in s[1][0]..=s[1][1] {
                let mut at = self.cells.get(&(i, j)).copied().unwrap_or(NONE);
                while at != NONE {
                    let (slot, next) = self.entries[at as usize];
                    let slot = slot as usize;
                    at = next;
                    // report a region in the first cell it shares with the query only
                    let first = self
                        .span(&self.filed[slot].2)
                        .is_none_or(|f| i == f[0][0].max(s[0][0]) && j == f[1][0].max(s[1][0]));
                    if first && check(slot) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::region::Shape;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};
    use std::sync::Arc;

    fn square(c: [f64; 2], h: f64) -> Region {
        Region::new(Arc::new(Shape::rectangle([-h, -h], [h, h]).unwrap()), c)
    }

    /// Every filed region within `d_min` of a query (by boxes) is reported exactly once,
    /// and no other: small, large (past the per-axis cell limit) and non-finite boxes.
    #[test]
    fn queries_report_every_near_region_once_as_brute_force_does() {
        let mut r = StdRng::seed_from_u64(7);
        for case in 0..40 {
            let d_min = [0.0, 0.4][case % 2];
            let mut regions: Vec<Region> = (0..200)
                .map(|_| {
                    let c = [40.0 * r.random::<f64>(), 40.0 * r.random::<f64>()];
                    let h = if r.random::<f64>() < 0.05 {
                        30.0
                    } else {
                        0.2 + r.random::<f64>()
                    };
                    square(c, h)
                })
                .collect();
            regions.push(square([f64::NAN, 3.0], 1.0));
            let refs: Vec<&Region> = regions.iter().collect();
            let mut grid = RegionGrid::new(cell_size(&refs, d_min), d_min, refs.len());
            for (k, g) in refs.iter().enumerate() {
                grid.insert(k, g);
            }
            for _ in 0..50 {
                let q = square(
                    [40.0 * r.random::<f64>(), 40.0 * r.random::<f64>()],
                    0.1 + 3.0 * r.random::<f64>(),
                );
                let mut seen = Vec::new();
                let found = grid.any_near(&q, &mut |k, _| {
                    seen.push(k);
                    false
                });
                assert!(!found);
                let mut sorted = seen.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), seen.len(), "a region reported twice");
                let expected: Vec<usize> = (0..refs.len())
                    .filter(|&k| boxes_within(&q.aabb(), &refs[k].aabb(), d_min))
                    .collect();
                assert_eq!(sorted, expected, "case {case}");
            }
        }
    }
}
