//! A first vertex from scratch, exactly: the rows added one at a time, each by an exact
//! simplex walk with Bland's rule.
//!
//! 1. Choose `n` independent rows `B` greedily in row order (exact ranks). If there are
//!    none, `A` has rank `< n`: `P` is empty or contains a line. Which one is decided on
//!    `P ∩ {x_F = 0}` (`F` the free columns of `A`'s echelon form, which meets every
//!    coset of `ker A`, so it is empty iff `P` is): empty gives
//!    [`GeometryError::EmptySet`], otherwise [`GeometryError::Unbounded`] along
//!    `ker A`.
//! 2. `v`, the point where the rows of `B` are tight, is a vertex of
//!    `P_B = {x : aⱼ·x ≤ bⱼ, j ∈ B}`. Add the other rows `r` in order: if `v` satisfies
//!    `r`, `v` stays a vertex of the larger set. If not, minimise `a_r·x` over the rows
//!    added so far from `v` by the primal simplex method in inequality form: the edges
//!    at `v` drop one basis row (`d_k` with `a_k·d_k < 0`, `aⱼ·d_k = 0` for the
//!    others), the entering row is the smallest-index one with `a_r·d_k < 0`, the ratio
//!    test ([`super::ratio`]) gives the leaving row (the smallest index among ties). As
//!    soon as an edge crosses `a_r·x = b_r` no later than it is blocked, the crossing
//!    point (tight on the `n − 1` kept rows and on `r`) is a vertex of the larger set.
//!    If no edge improves, `v` minimises `a_r·x` over the rows so far, and
//!    `a_r·v > b_r` proves `P` empty. This is the simplex method on the standard form in
//!    the slacks `s = b − A x ≥ 0` with `x` free and always basic, where Bland's rule
//!    cannot cycle; each row is passed once.

use super::echelon::Echelon;
use super::point::ExactPoint;
use super::polytope::{dot, sign_of, ExactPolytope, Location};
use super::ratio::{ratio_test, Direction, Step};
use crate::{Deadline, GeometryError, Result};
use num_bigint::BigInt;
use num_traits::Signed;
use std::cmp::Ordering;

const WHAT: &str = "exact vertex enumeration (first vertex)";

/// A vertex of `p` and its tight rows (sorted), found without a seed.
///
/// # Errors
/// [`GeometryError::EmptySet`], [`GeometryError::Unbounded`] (for a polyhedron with a
/// line), [`GeometryError::Interrupted`].
pub(crate) fn first_vertex(
    p: &ExactPolytope,
    deadline: &Deadline,
) -> Result<(ExactPoint, Vec<usize>)> {
    let n = p.dim();
    let mut e = Echelon::new(n, n);
    let mut basis: Vec<usize> = Vec::with_capacity(n);
    for j in 0..p.n_rows() {
        if basis.len() == n {
            break;
        }
        if e.try_add(p.row(j).a().to_vec()) {
            basis.push(j);
        }
    }
    if basis.len() < n {
        return Err(rank_deficient(p, &e, deadline));
    }
    let mut v = solve(p, &basis)?;
    let mut active = vec![false; p.n_rows()];
    basis.iter().for_each(|&j| active[j] = true);
    for r in 0..p.n_rows() {
        if active[r] {
            continue;
        }
        deadline.check(WHAT)?;
        if p.row(r).sign_at(&v) == Ordering::Greater {
            v = cross(p, r, v, &mut basis, &active, deadline)?;
        }
        active[r] = true;
    }
    match p.locate(&v, &[]) {
        Location::Inside(tight) => Ok((v, tight)),
        Location::Outside(row) => Err(GeometryError::Singular {
            what: "exact first vertex (internal: the walk left the polytope)",
            column: row,
            pivot: 0.0,
        }),
    }
}

/// The simplex walk minimising `a_r·x` from `v` over the active rows, to the first point
/// where it reaches `a_r·x = b_r` (see the module docs); updates `basis`.
fn cross(
    p: &ExactPolytope,
    r: usize,
    mut v: ExactPoint,
    basis: &mut Vec<usize>,
    active: &[bool],
    deadline: &Deadline,
) -> Result<ExactPoint> {
    let row_r = p.row(r);
    loop {
        deadline.check(WHAT)?;
        basis.sort_unstable();
        let Some((k, d)) = basis.iter().find_map(|&k| {
            let d = edge(p, basis, k)?;
            dot(row_r.a(), &d).is_negative().then_some((k, d))
        }) else {
            return Err(GeometryError::EmptySet {
                what: "exact polytope (a row cannot be met by the others)",
            });
        };
        let dir = Direction::new(d);
        let considered = |j: usize| active[j] && !basis.contains(&j);
        let step = ratio_test(p, &v, &dir, considered, p.slacks(v.approx()).as_ref());
        // the crossing of row r: slack < 0 and rate < 0
        let (slack_r, rate_r) = (-row_r.eval(&v), dot(row_r.a(), &dir.d));
        let crosses = match &step {
            Step::Unbounded => true,
            // t_r = s_r / g_r ≤ s / g, with g_r < 0 < g
            Step::Blocked { slack, rate, .. } => (&slack_r * rate) >= (slack * &rate_r),
        };
        let entering = match step {
            Step::Blocked { rows, .. } if !crosses => rows[0],
            _ => r,
        };
        basis.retain(|&j| j != k);
        basis.push(entering);
        v = solve(p, basis)?;
        if entering == r {
            return Ok(v);
        }
    }
}

/// The edge direction dropping row `k` of a basis: `a_k·d < 0`, `aⱼ·d = 0` for the
/// other basis rows.
fn edge(p: &ExactPolytope, basis: &[usize], k: usize) -> Option<Vec<BigInt>> {
    let n = p.dim();
    let mut e = Echelon::new(n, n);
    for &j in basis.iter().filter(|&&j| j != k) {
        if !e.try_add(p.row(j).a().to_vec()) {
            return None;
        }
    }
    let mut d = e.kernel()?;
    match sign_of(&dot(p.row(k).a(), &d)) {
        Ordering::Greater => d.iter_mut().for_each(|c| *c = -std::mem::take(c)),
        Ordering::Less => {}
        Ordering::Equal => return None,
    }
    Some(d)
}

/// The point where the `n` independent rows `basis` are tight.
pub(crate) fn solve(p: &ExactPolytope, basis: &[usize]) -> Result<ExactPoint> {
    let n = p.dim();
    let mut e = Echelon::new(n + 1, n);
    for &j in basis {
        let row = p.row(j);
        let mut aug = row.a().to_vec();
        aug.push(-row.b());
        e.try_add(aug);
    }
    match e.kernel() {
        Some(mut x) if e.rank() == n => {
            let w = x.pop().unwrap_or_default();
            Ok(ExactPoint::new_unchecked(x, w))
        }
        _ => Err(GeometryError::Singular {
            what: "exact vertex enumeration: a basis of tight rows",
            column: e.rank(),
            pivot: 0.0,
        }),
    }
}

/// The error for a polyhedron whose rows have rank `< n` (see the module docs).
fn rank_deficient(p: &ExactPolytope, e: &Echelon, deadline: &Deadline) -> GeometryError {
    let n = p.dim();
    let free = e.free_columns();
    // ker A: the rows of A's echelon form and unit rows for all free columns but one
    let mut k = e.clone();
    for &f in &free[1..] {
        let mut unit = vec![BigInt::from(0u8); n];
        unit[f] = BigInt::from(1u8);
        k.try_add(unit);
    }
    let direction = k
        .kernel()
        .map(|d| Direction::new(d).unit_f64())
        .unwrap_or_default();
    let (mut rows, mut b): (Vec<Vec<f64>>, Vec<f64>) = (0..p.n_rows())
        .map(|i| {
            let (a, bi) = p.row_f64(i);
            (a.to_vec(), bi)
        })
        .unzip();
    for &f in &free {
        for s in [1.0, -1.0] {
            let mut unit = vec![0.0; n];
            unit[f] = s;
            rows.push(unit);
            b.push(0.0);
        }
    }
    let pinned = match ExactPolytope::from_halfspaces(&rows, &b) {
        Ok(q) => first_vertex(&q, deadline),
        Err(err) => return err,
    };
    match pinned {
        Ok(_) => GeometryError::Unbounded {
            what: "exact polytope (its rows have rank below the dimension: it contains a line)",
            direction,
        },
        Err(err) => err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(rows: &[Vec<f64>], b: &[f64]) -> ExactPolytope {
        ExactPolytope::from_halfspaces(rows, b).unwrap()
    }

    #[test]
    fn finds_a_vertex_of_a_shifted_box() {
        let p = poly(
            &[
                vec![1.0, 0.0],
                vec![0.0, 1.0],
                vec![-1.0, 0.0],
                vec![0.0, -1.0],
                vec![1.0, 1.0],
            ],
            &[5.0, 7.0, -3.0, -4.0, 10.0],
        );
        let (v, tight) = first_vertex(&p, &Deadline::NONE).unwrap();
        assert!(p.contains(&v));
        assert!(tight.len() >= 2);
        assert_eq!(p.tight_rows(&v).unwrap(), tight);
    }

    #[test]
    fn empty_and_lines_are_told_apart() {
        let empty = poly(
            &[
                vec![1.0, 0.0],
                vec![-1.0, 0.0],
                vec![0.0, 1.0],
                vec![0.0, -1.0],
            ],
            &[0.0, -1.0, 1.0, 1.0],
        );
        assert!(matches!(
            first_vertex(&empty, &Deadline::NONE),
            Err(GeometryError::EmptySet { .. })
        ));
        let slab = poly(&[vec![1.0, 0.0], vec![-1.0, 0.0]], &[1.0, 1.0]);
        match first_vertex(&slab, &Deadline::NONE) {
            Err(GeometryError::Unbounded { direction, .. }) => {
                assert_eq!(direction[0], 0.0);
                assert_eq!(direction[1].abs(), 1.0);
            }
            r => panic!("{r:?}"),
        }
        let empty_slab = poly(&[vec![1.0, 0.0], vec![-1.0, 0.0]], &[0.0, -1.0]);
        assert!(matches!(
            first_vertex(&empty_slab, &Deadline::NONE),
            Err(GeometryError::EmptySet { .. })
        ));
        let nothing = ExactPolytope::new(&crate::HPolytope::universe(3).unwrap()).unwrap();
        assert!(matches!(
            first_vertex(&nothing, &Deadline::NONE),
            Err(GeometryError::Unbounded { .. })
        ));
    }
}
