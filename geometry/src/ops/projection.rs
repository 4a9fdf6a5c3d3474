//! Projection onto a coordinate subset: `π_K(P) = {x_K : ∃x_{K̄}, x ∈ P}`.
//!
//! Two methods, both exact:
//!
//! * [`project_fourier_motzkin`] (any target dimension): eliminates one variable at a
//!   time. Eliminating `x_k` keeps the rows with `a_k = 0` and combines every pair with
//!   opposite signs, `(|a_qk| aₚ + aₚₖ a_q)·x ≤ |a_qk| bₚ + aₚₖ b_q`; the result is
//!   minimised after each step ([`crate::ops::minimize`]), which keeps the growth of
//!   `m₊·m₋` in check. The variable with the smallest `m₊·m₋` goes first.
//! * [`project_shadow_2d`] (target dimension 2): the projection is a polygon whose
//!   support function is the lifted LP's, `h_{π(P)}(d) = h_P(d, 0)`. Starting from the
//!   support points in the four axis directions, each edge `(p, q)` of the current
//!   inner polygon is tested with one LP in its outward normal: if `h` equals the
//!   edge's value the edge is a facet, otherwise the LP's point is a new vertex between
//!   `p` and `q`. Every LP either proves a facet or finds a vertex, so it takes at most
//!   `2V + 4` LPs for a shadow with `V` vertices.
//!
//! [`projection`] picks the shadow method for 2-D targets and Fourier–Motzkin otherwise.

use crate::error::check_dim;
use crate::lp::{maximize, LpBackend, LpStatus};
use crate::planar::ConvexPolygon;
use crate::{GeometryError, HPolytope, Result, Tolerance};

fn check_keep(n: usize, keep: &[usize]) -> Result<()> {
    if keep.is_empty() {
        return Err(GeometryError::ZeroDimension {
            what: "projection coordinate list",
        });
    }
    for (k, &i) in keep.iter().enumerate() {
        if i >= n {
            return Err(GeometryError::InvalidCoordinate {
                index: i,
                dim: n,
                reason: "out of range",
            });
        }
        if keep[..k].contains(&i) {
            return Err(GeometryError::InvalidCoordinate {
                index: i,
                dim: n,
                reason: "repeated",
            });
        }
    }
    Ok(())
}

/// `π_keep(P)`, minimised, in the order of `keep`.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let cube = HPolytope::from_box(&[-1.0, -2.0, -3.0], &[1.0, 2.0, 3.0]).unwrap();
/// let sq = cube.projection(&[2, 0]).unwrap();
/// assert!(sq.contains(&[2.9, 0.9]) && !sq.contains(&[0.0, 1.1]));
/// ```
///
/// # Errors
/// Invalid or repeated coordinates, and the errors of minimisation (empty, flat or
/// unbounded `P`).
pub fn projection(p: &HPolytope, keep: &[usize], tol: &Tolerance) -> Result<HPolytope> {
    check_keep(p.dim(), keep)?;
    if keep.len() == 2 && p.dim() > 2 {
        project_shadow_2d(p, [keep[0], keep[1]], tol).map(|poly| crate::planar::hpolytope_of(&poly))
    } else {
        project_fourier_motzkin(p, keep, tol)
    }
}

/// Fourier–Motzkin projection with minimisation after each eliminated variable.
pub fn project_fourier_motzkin(
    p: &HPolytope,
    keep: &[usize],
    tol: &Tolerance,
) -> Result<HPolytope> {
    check_keep(p.dim(), keep)?;
    let mut cur = crate::ops::minimize::minimized(p, tol)?;
    // current column order: the original coordinates still present
    let mut cols: Vec<usize> = (0..p.dim()).collect();
    while cols.len() > keep.len() {
        let candidates: Vec<usize> = (0..cols.len())
            .filter(|&k| !keep.contains(&cols[k]))
            .collect();
        let cost = |k: usize| {
            let pos = cur.halfspaces().filter(|(a, _)| a[k] > 1e-12).count();
            let neg = cur.halfspaces().filter(|(a, _)| a[k] < -1e-12).count();
            pos * neg
        };
        let Some(&k) = candidates.iter().min_by_key(|&&k| cost(k)) else {
            break;
        };
        cur = eliminate(&cur, k);
        cols.remove(k);
        cur = crate::ops::minimize::minimized(&cur, tol)?;
    }
    // reorder columns to follow `keep`
    let perm: Vec<usize> = keep
        .iter()
        .map(|c| cols.iter().position(|x| x == c).unwrap_or(0))
        .collect();
    let rows: Vec<f64> = cur
        .halfspaces()
        .flat_map(|(a, _)| perm.iter().map(|&j| a[j]).collect::<Vec<_>>())
        .collect();
    Ok(HPolytope::from_normalized(
        keep.len(),
        rows,
        cur.b().to_vec(),
    ))
}

/// One Fourier–Motzkin step: eliminates column `k` (exact, not minimised).
pub fn eliminate(p: &HPolytope, k: usize) -> HPolytope {
    let n = p.dim();
    let thresh = 1e-12;
    let (mut pos, mut neg, mut zero) = (Vec::new(), Vec::new(), Vec::new());
    for (i, (a, _)) in p.halfspaces().enumerate() {
        if a[k] > thresh {
            pos.push(i);
        } else if a[k] < -thresh {
            neg.push(i);
        } else {
            zero.push(i);
        }
    }
    let mut rows = Vec::with_capacity((zero.len() + pos.len() * neg.len()) * (n - 1));
    let mut b = Vec::with_capacity(zero.len() + pos.len() * neg.len());
    for &i in &zero {
        rows.extend((0..n).filter(|&j| j != k).map(|j| p.row(i)[j]));
        b.push(p.b()[i]);
    }
    for &i in &pos {
        let (ai, bi) = (p.row(i), p.b()[i]);
        for &q in &neg {
            let (aq, bq) = (p.row(q), p.b()[q]);
            // scale by the other row's coefficient (not 1/a_k): both factors are ≤ 1, so
            // a near-zero combination is genuine cancellation, not round-off magnified
            let (si, sq) = (-aq[k], ai[k]);
            rows.extend((0..n).filter(|&j| j != k).map(|j| ai[j] * si + aq[j] * sq));
            b.push(bi * si + bq * sq);
        }
    }
    HPolytope::from_rows_unchecked(n - 1, &rows, &b)
}

/// The exact 2-D shadow `π_{(i,j)}(P)` as a polygon, from support LPs on the lifted set.
///
/// # Errors
/// [`GeometryError::EmptySet`], [`GeometryError::Unbounded`], [`GeometryError::Flat`]
/// (a shadow without area).
pub fn project_shadow_2d(
    p: &HPolytope,
    keep: [usize; 2],
    tol: &Tolerance,
) -> Result<ConvexPolygon> {
    check_keep(p.dim(), &keep)?;
    check_dim(
        "shadow source dimension must be at least 2",
        p.dim().max(2),
        p.dim(),
    )?;
    let n = p.dim();
    let eps = tol.distance(p.scale());
    let support = |d: [f64; 2]| -> Result<[f64; 2]> {
        let mut c = vec![0.0; n];
        c[keep[0]] = d[0];
        c[keep[1]] = d[1];
        let s = maximize(p, &c, LpBackend::Simplex, tol)?;
        match s.status {
            LpStatus::Optimal => Ok([s.x[keep[0]], s.x[keep[1]]]),
            LpStatus::Infeasible => Err(GeometryError::EmptySet {
                what: "polytope to project",
            }),
            LpStatus::Unbounded => Err(GeometryError::Unbounded {
                what: "polytope to project",
                direction: c,
            }),
        }
    };
    let mut verts: Vec<[f64; 2]> = Vec::new();
    for d in [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]] {
        let v = support(d)?;
        if verts
            .last()
            .is_none_or(|q| (q[0] - v[0]).abs() > eps || (q[1] - v[1]).abs() > eps)
        {
            verts.push(v);
        }
    }
    if verts.len() > 1
        && (verts[0][0] - verts[verts.len() - 1][0]).abs() <= eps
        && (verts[0][1] - verts[verts.len() - 1][1]).abs() <= eps
    {
        verts.pop();
    }
    // refine edges: `done[k]` marks the edge verts[k] → verts[k+1] as a proven facet
    let mut done = vec![false; verts.len()];
    let mut k = 0;
    let mut guard = 0usize;
    while k < verts.len() {
        guard += 1;
        if guard > 100_000 {
            return Err(GeometryError::Solver {
                backend: "shadow",
                reason: "edge refinement did not terminate".into(),
            });
        }
        if done[k] || verts.len() < 2 {
            k += 1;
            continue;
        }
        let (pv, qv) = (verts[k], verts[(k + 1) % verts.len()]);
        let (ex, ey) = (qv[0] - pv[0], qv[1] - pv[1]);
        let len = (ex * ex + ey * ey).sqrt();
        if len <= eps {
            done[k] = true;
            continue;
        }
        let nrm = [ey / len, -ex / len];
        let r = support(nrm)?;
        let gain = nrm[0] * (r[0] - pv[0]) + nrm[1] * (r[1] - pv[1]);
        if gain <= eps {
            done[k] = true;
        } else {
            verts.insert(k + 1, r);
            done.insert(k + 1, false);
        }
    }
    ConvexPolygon::hull(&verts, tol).ok_or(GeometryError::Flat {
        what: "2-D shadow",
        radius: 0.0,
    })
}
