//! [`vertices_exact_planar`]: the exact vertices of a polygon by one walk around its
//! boundary.
//!
//! In the plane a vertex has exactly two edges, so the walk of [`vertices_exact`] needs
//! no tangent-cone rays and no second visit of an edge: from a vertex `v`, the edge
//! leaving it counter-clockwise lies on the tight row `f` whose normal is the most
//! counter-clockwise of the tight normals (every other tight `aₖ` has `a_f × aₖ ≤ 0`,
//! exactly), along `d = (−a_f,y, a_f,x)`; `aₖ·d = a_f × aₖ ≤ 0` for every tight row, so
//! `d` points into the polygon, and the exact ratio test ([`ratio_test`], behind its
//! floating-point filter) gives the rows that stop it first. The next vertex is where
//! `f` meets such a row `r`, by Cramer's rule (`w = a_f × a_r`, the rate of `r` along
//! `d`, positive); its tight rows are those of `v` with `aₖ·d = 0` and the stopping
//! rows. The boundary of a bounded full-dimensional polygon is one closed cycle, so
//! the walk meets every vertex before it returns to the first.
//!
//! A polygon the walk does not apply to (a vertex whose tight normals do not lie in an
//! open half-plane: a segment or a point; an unbounded edge; no seed that is a vertex;
//! a cycle longer than the rows allow) is handed to [`vertices_exact`], which decides it
//! and reports its errors.

use super::polytope::{sign_of, ExactPolytope};
use super::ratio::{ratio_test, Direction, Step};
use super::walk::{vertex_from_seed, vertices_exact, ExactLimits, ExactStats, ExactVertices};
use super::ExactPoint;
use crate::error::{check_dim, check_finite_vec};
use crate::Result;
use num_bigint::BigInt;
use num_traits::{Signed, Zero};
use std::cmp::Ordering;

/// Every vertex of the polytope `p`, exactly, as [`vertices_exact`] finds them; for
/// `n = 2`, by one counter-clockwise walk around the boundary (module docs), starting
/// from the first seed that is a vertex. The vertex set and the tight rows of each are
/// those of [`vertices_exact`]; the order (counter-clockwise from the first seed's
/// vertex) and the [`ExactStats`] are the walk's.
///
/// ```
/// use stmpc_geometry::exact::{vertices_exact_planar, ExactLimits, ExactPolytope};
/// use stmpc_geometry::HPolytope;
/// // the unit square with a redundant row x + y ≤ 2 through the corner (1, 1)
/// let p = ExactPolytope::from_halfspaces(
///     &[vec![1.0, 0.0], vec![0.0, 1.0], vec![-1.0, 0.0], vec![0.0, -1.0], vec![1.0, 1.0]],
///     &[1.0, 1.0, 0.0, 0.0, 2.0],
/// ).unwrap();
/// let v = vertices_exact_planar(&p, &[vec![0.1, -0.1]], &ExactLimits::default()).unwrap();
/// assert_eq!(v.len(), 4);
/// let corner = v.to_f64().iter().position(|x| x == &vec![1.0, 1.0]).unwrap();
/// assert_eq!(v.tight[corner], vec![0, 1, 4]);
/// ```
///
/// # Errors
/// As [`vertices_exact`].
pub fn vertices_exact_planar(
    p: &ExactPolytope,
    seeds: &[Vec<f64>],
    limits: &ExactLimits,
) -> Result<ExactVertices> {
    limits.validate()?;
    if p.dim() != 2 {
        return vertices_exact(p, seeds, limits);
    }
    for s in seeds {
        check_dim("seed length vs polytope dimension", p.dim(), s.len())?;
        check_finite_vec("seed", s)?;
    }
    match boundary_walk(p, seeds, limits)? {
        Some(v) => Ok(v),
        None => vertices_exact(p, seeds, limits),
    }
}

/// The walk of the module docs; `None` where it does not apply.
fn boundary_walk(
    p: &ExactPolytope,
    seeds: &[Vec<f64>],
    limits: &ExactLimits,
) -> Result<Option<ExactVertices>> {
    let mut stats = ExactStats {
        seeds: seeds.len(),
        ..ExactStats::default()
    };
    let mut start = None;
    for s in seeds {
        limits.deadline.check("exact vertex enumeration")?;
        match vertex_from_seed(p, s) {
            Some(v) => {
                start = Some(v);
                break;
            }
            None => stats.seeds_rejected += 1,
        }
    }
    let Some(start) = start else {
        return Ok(None);
    };
    stats.seed_vertices = 1;
    let first = start.tight.clone();
    let (mut vertices, mut tight) = (vec![start.point], vec![start.tight]);
    // a bounded polygon has at most as many vertices as rows
    let cap = p.n_rows().min(limits.max_vertices);
    loop {
        let k = vertices.len() - 1;
        if tight[k].len() > 2 {
            stats.degenerate += 1;
        }
        if tight[k].len() > limits.max_tight_rows {
            return Ok(None);
        }
        let Some((point, next)) = next_vertex(p, &vertices[k], &tight[k]) else {
            return Ok(None);
        };
        stats.edges += 1;
        if next == first {
            break;
        }
        if vertices.len() >= cap {
            return Ok(None);
        }
        limits.deadline.check("exact vertex enumeration")?;
        vertices.push(point);
        tight.push(next);
        stats.walked += 1;
    }
    Ok(Some(ExactVertices {
        vertices,
        tight,
        stats,
    }))
}

/// `a × c` of two integer normals.
fn cross(a: &[BigInt], c: &[BigInt]) -> BigInt {
    &a[0] * &c[1] - &a[1] * &c[0]
}

/// The counter-clockwise neighbour of the vertex `v` with tight rows `tight`: its point
/// and tight rows (sorted); `None` where the walk does not apply.
fn next_vertex(
    p: &ExactPolytope,
    v: &ExactPoint,
    tight: &[usize],
) -> Option<(ExactPoint, Vec<usize>)> {
    let f = outgoing_row(p, tight)?;
    let af = p.row(f).a();
    let d = Direction::new(vec![-af[1].clone(), af[0].clone()]);
    let slacks = p.slacks(v.approx());
    let Step::Blocked { rows, .. } = ratio_test(
        p,
        v,
        &d,
        |j| tight.binary_search(&j).is_err(),
        slacks.as_ref(),
    ) else {
        return None;
    };
    let r = p.row(rows[0]);
    let (bf, ar, br) = (p.row(f).b(), r.a(), r.b());
    let w = cross(af, ar);
    let x = vec![bf * &ar[1] - br * &af[1], br * &af[0] - bf * &ar[0]];
    let mut next: Vec<usize> = tight
        .iter()
        .copied()
        .filter(|&k| cross(af, p.row(k).a()).is_zero())
        .chain(rows)
        .collect();
    next.sort_unstable();
    Some((ExactPoint::new_unchecked(x, w), next))
}

/// The tight row whose normal is the most counter-clockwise (`a_f × aₖ ≤ 0` for every
/// tight `k`, and no tight normal opposite to `a_f`); `None` when the tight normals do
/// not lie in an open half-plane.
fn outgoing_row(p: &ExactPolytope, tight: &[usize]) -> Option<usize> {
    let mut f = *tight.first()?;
    for &k in &tight[1..] {
        if sign_of(&cross(p.row(f).a(), p.row(k).a())) == Ordering::Greater {
            f = k;
        }
    }
    let af = p.row(f).a();
    let fits = tight.iter().all(|&k| {
        let ak = p.row(k).a();
        match sign_of(&cross(af, ak)) {
            Ordering::Greater => false,
            Ordering::Less => true,
            // parallel: the same direction, not the opposite
            Ordering::Equal => super::polytope::dot(af, ak).is_positive(),
        }
    });
    fits.then_some(f)
}
