//! Polars and hulls grown point by point (beneath-beyond on the polar).
//!
//! For a point `c` inside `P = {x : aᵢ·x ≤ bᵢ} = conv{v_k}`, the polar about `c`,
//!
//! ```text
//! P° = {y : (v_k − c)·y ≤ 1 ∀k} = conv{aᵢ / (bᵢ − aᵢ·c)},
//! ```
//!
//! swaps the two representations: the rows of `P°` are the vertices of `P`, its vertices
//! the facets of `P`, and its incidence is `P`'s transposed ([`DdPolytope::polar`]).
//! Adding a point `p` to a hull, `conv(P ∪ {p})`, is then one double-description cut of
//! the polar by `(p − c)·y ≤ 1` — the facets of `P` that `p` sees are the vertices of `P°`
//! the cut removes. [`DdPolytope::grown_hull`] grows a hull this way from a start set
//! towards given candidate points, farthest first, within a facet budget.

use super::{Bits, DdPolytope};
use crate::sets::hpolytope::dot;
use crate::Deadline;
use crate::{GeometryError, Result};
use rayon::prelude::*;
use std::collections::BinaryHeap;

/// How [`DdPolytope::grown_hull`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HullGrowth {
    /// Every candidate lies in the hull (within the gain threshold).
    Complete,
    /// The candidates left outside would each take the hull over the facet budget.
    Budget,
    /// The `stop` callback asked to stop.
    Stopped,
}

impl DdPolytope {
    /// The polar about `c` (module docs): rows `(v_k − c)/‖v_k − c‖` with offsets
    /// `1/‖v_k − c‖`, vertices `aᵢ/(bᵢ − aᵢ·c)`, the incidence transposed. The polar of
    /// the polar about the origin, translated by `c`, is `P` again.
    ///
    /// # Errors
    /// A dimension mismatch or non-finite `c`, and [`GeometryError::Flat`] when `c` is not
    /// strictly inside (some `bᵢ − aᵢ·c ≤ eps`, or a vertex at `c`).
    pub fn polar(&self, c: &[f64]) -> Result<DdPolytope> {
        let n = self.n;
        crate::error::check_dim("polar centre", n, c.len())?;
        crate::error::check_finite_vec("polar centre", c)?;
        let eps = self.eps();
        let not_inside = GeometryError::Flat {
            what: "polar about a point that is not strictly inside",
            radius: 0.0,
        };
        let mut verts = Vec::with_capacity(self.n_rows() * n);
        for i in 0..self.n_rows() {
            let a = self.row(i);
            let slack = self.b[i] - dot(a, c);
            if slack.is_nan() || slack <= eps {
                return Err(not_inside);
            }
            verts.extend(a.iter().map(|x| x / slack));
        }
        let mut rows = Vec::with_capacity(self.n_vertices() * n);
        let mut b = Vec::with_capacity(self.n_vertices());
        for v in self.verts.chunks(n) {
            let d: Vec<f64> = v.iter().zip(c).map(|(x, ci)| x - ci).collect();
            let norm = dot(&d, &d).sqrt();
            if norm.is_nan() || norm <= eps {
                return Err(not_inside);
            }
            rows.extend(d.iter().map(|x| x / norm));
            b.push(1.0 / norm);
        }
        let mut inc = vec![Bits::new(self.n_vertices()); self.n_rows()];
        for (k, z) in self.inc.iter().enumerate() {
            for i in z.ones() {
                inc[i].set(k);
            }
        }
        Ok(DdPolytope::from_parts(n, rows, b, verts, inc, self.tol))
    }

    /// `conv(self ∪ S)` for a subset `S` of `candidates`, grown greedily: the candidate
    /// farthest outside the current hull (largest row violation) is added, unless the
    /// hull would then have more than `max(max_facets, current facets)` facets, in which
    /// case it is set aside and the next one tried; growth ends when no candidate is
    /// outside by more than `min_gain`, after `patience` refusals in a row, or when
    /// `stop(added)` returns `true` (asked before the first point and after each added
    /// one). `c` must be strictly inside `self`.
    ///
    /// The farthest candidate is found lazily: each candidate keeps the violation last
    /// computed for it, a bound on its current one up to the change of facets (the hull
    /// only grows), and only the candidate on top is measured again against the current
    /// hull — `O(facets)` per measurement instead of `O(candidates × facets)` per added
    /// point. After each added point the hull's facets are recomputed from their tight
    /// points ([`DdPolytope::refine`] on the polar), so that rounding does not
    /// accumulate over hundreds of cuts.
    ///
    /// The result contains `self` and lies in the convex hull of `self` and the
    /// candidates; its vertices are (copies of) vertices of `self` and candidates.
    ///
    /// # Errors
    /// Those of [`DdPolytope::polar`], and dimension mismatches of the candidates.
    pub fn grown_hull(
        &self,
        c: &[f64],
        candidates: &[Vec<f64>],
        max_facets: usize,
        min_gain: f64,
        patience: usize,
        stop: &mut dyn FnMut(usize) -> bool,
    ) -> Result<(DdPolytope, HullGrowth)> {
        let n = self.n;
        for p in candidates {
            crate::error::check_dim("hull candidate", n, p.len())?;
        }
        let mut polar = self.polar(c)?;
        let points: Vec<Vec<f64>> = candidates
            .iter()
            .filter(|p| p.iter().all(|x| x.is_finite()))
            .map(|p| p.iter().zip(c).map(|(x, ci)| x - ci).collect())
            .collect();
        let mut facets = hull_facets(&polar);
        let mut queue: BinaryHeap<Gain> = points
            .par_iter()
            .map(|p| violation(&facets, p))
            .collect::<Vec<f64>>()
            .into_iter()
            .enumerate()
            .filter(|&(_, g)| g > min_gain)
            .map(|(k, g)| Gain(g, k))
            .collect();
        let mut added = 0usize;
        let mut refusals = 0usize;
        if stop(added) {
            return Ok((back_to_primal(&polar, c)?, HullGrowth::Stopped));
        }
        let outcome = loop {
            let Some(Gain(_, k)) = queue.pop() else {
                break HullGrowth::Complete;
            };
            let g = violation(&facets, &points[k]);
            if g <= min_gain {
                continue; // inside, and stays inside as the hull grows
            }
            if queue.peek().is_some_and(|next| next.0 > g) {
                queue.push(Gain(g, k));
                continue;
            }
            let cap = max_facets.max(polar.n_vertices());
            let mut trial = polar.clone();
            if trial.cut(&points[k], 1.0).is_ok()
                && trial.prune(&Deadline::NONE).is_ok()
                && trial.n_vertices() <= cap
            {
                trial.refine();
                polar = trial;
                facets = hull_facets(&polar);
                added += 1;
                refusals = 0;
                if stop(added) {
                    break HullGrowth::Stopped;
                }
            } else {
                refusals += 1;
                if refusals >= patience.max(1) {
                    break HullGrowth::Budget;
                }
            }
        };
        Ok((back_to_primal(&polar, c)?, outcome))
    }
}

/// The hull (about `c`) of which `polar` is the polar, in the original coordinates.
fn back_to_primal(polar: &DdPolytope, c: &[f64]) -> Result<DdPolytope> {
    polar.polar(&vec![0.0; polar.n])?.translated(c)
}

/// A candidate's last measured violation, ordered for a max-heap.
struct Gain(f64, usize);

impl PartialEq for Gain {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}
impl Eq for Gain {}
impl PartialOrd for Gain {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Gain {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        // ties by index, the lower first, so that the order is deterministic
        self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
    }
}

/// The hull's facets `a·x ≤ b` (unit `a`, relative to the polar's centre) from the
/// polar's vertices `y`: `a = y/‖y‖`, `b = 1/‖y‖`.
fn hull_facets(polar: &DdPolytope) -> Vec<(Vec<f64>, f64)> {
    polar
        .verts
        .chunks(polar.n)
        .map(|y| {
            let norm = dot(y, y).sqrt();
            (y.iter().map(|v| v / norm).collect(), 1.0 / norm)
        })
        .collect()
}

/// The largest violation of `facets` at `p` (a distance).
fn violation(facets: &[(Vec<f64>, f64)], p: &[f64]) -> f64 {
    facets
        .iter()
        .map(|(a, b)| dot(a, p) - b)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::{HPolytope, Tolerance};

    fn cube(n: usize, r: f64) -> DdPolytope {
        let p = HPolytope::from_box(&vec![-r; n], &vec![r; n]).unwrap();
        DdPolytope::from_hpolytope(&p, &Tolerance::DEFAULT).unwrap()
    }

    #[test]
    fn the_polar_of_a_cube_is_a_cross_polytope_and_back() {
        let c = cube(3, 2.0);
        let p = c.polar(&[0.0; 3]).unwrap();
        assert_eq!((p.n_rows(), p.n_vertices()), (8, 6));
        for k in 0..6 {
            let v = p.vertex(k);
            assert!((v.iter().map(|x| x.abs()).sum::<f64>() - 0.5).abs() < 1e-12);
        }
        let back = p.polar(&[0.0; 3]).unwrap();
        assert_eq!((back.n_rows(), back.n_vertices()), (6, 8));
        assert!(back.containment_margin(&c.to_hpolytope()).abs() < 1e-12);
        assert!(c.polar(&[2.0, 0.0, 0.0]).is_err());
    }

    #[test]
    fn a_grown_hull_contains_its_start_and_respects_the_budget() {
        let start = cube(3, 0.5);
        // the vertices of a larger octahedron-ish cloud
        let mut cands = Vec::new();
        for i in 0..3 {
            for s in [-2.0, 2.0] {
                let mut v = vec![0.0; 3];
                v[i] = s;
                cands.push(v);
            }
        }
        let (full, how) = start
            .grown_hull(&[0.0; 3], &cands, 1000, 1e-9, 4, &mut |_| false)
            .unwrap();
        assert_eq!(how, HullGrowth::Complete);
        // conv(cube ∪ octahedron): every candidate is a vertex, the cube inside
        assert!(start.containment_margin(&full.to_hpolytope()) < 1e-12);
        for p in &cands {
            assert!(full.to_hpolytope().max_violation(p) < 1e-12);
        }
        let (small, how) = start
            .grown_hull(&[0.0; 3], &cands, 8, 1e-9, 4, &mut |_| false)
            .unwrap();
        assert!(small.n_rows() <= 8, "{}", small.n_rows());
        assert_eq!(how, HullGrowth::Budget);
        assert!(start.containment_margin(&small.to_hpolytope()) < 1e-12);
    }
}
