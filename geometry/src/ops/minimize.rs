//! Minimal H-representation: remove every redundant row.
//!
//! Row `i` of `P = {x : Ax ≤ b}` is redundant when the other rows imply it:
//! `max{aᵢ·x : aⱼ·x ≤ bⱼ, j ≠ i} ≤ bᵢ`. The cheap tests run first and the LPs last:
//!
//! 1. **Duplicates and scaled copies.** Rows are unit-norm, so a scaled copy is a
//!    duplicate normal; sorting the normals finds them in `O(m log m)` and the tightest
//!    copy is kept.
//! 2. **Bounding box** (2n LPs). `P ⊆ [lo, hi]`, so a row with
//!    `Σⱼ max(aᵢⱼloⱼ, aᵢⱼhiⱼ) < bᵢ` is strictly redundant.
//! 3. **Ray shooting** from the Chebyshev centre `c`: the ray `c + t aᵢ` leaves `P`
//!    through the row `j*` minimising `sⱼ / (aⱼ·aᵢ)` (`sⱼ = bⱼ − aⱼ·c`); if the exit point
//!    is strictly inside every other row, `j*` supports a facet and is certified
//!    irredundant. Run for every row, in parallel (rayon), `O(m²n)`.
//! 4. **LPs** for the rows still undecided, in parallel: `max aᵢ·x` over the other rows
//!    with row `i` relaxed to `bᵢ + σ` (which keeps the LP bounded). Strictly redundant
//!    rows are removed together, which is safe: if the exit point of a segment from the
//!    interior were on one of them, that row would touch `P`. Weakly redundant rows
//!    (touching `P` in a lower face, or near-duplicates the sort missed) are then
//!    re-tested one at a time against the rows kept so far, so that two copies of a
//!    facet never remove each other.
//!
//! In 2-D the exact half-plane intersection ([`crate::planar`]) gives the minimal rows
//! directly, in `O(m log m)`.
//!
//! Clarkson's output-sensitive method (LPs over the kept rows only) was considered; on
//! the benchmark inputs the ray-shooting certificate decides nearly every row before any
//! LP runs, which leaves Clarkson nothing to save. The result is exact: the same set,
//! with no redundant row (checked in the tests by an independent LP backend).

use crate::lp::{maximize, LpBackend, LpStatus, Relaxed, RowSource};
use crate::sets::hpolytope::dot;
use crate::{GeometryError, HPolytope, Result, Tolerance};
use rayon::prelude::*;
use serde::Serialize;

/// What each stage of [`minimize_with_report`] decided.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct MinimizeReport {
    /// Rows in.
    pub input_rows: usize,
    /// Rows removed as duplicates or scaled copies.
    pub duplicates: usize,
    /// Rows removed by the bounding-box test.
    pub bbox_redundant: usize,
    /// Rows certified irredundant by ray shooting.
    pub ray_certified: usize,
    /// LPs solved.
    pub lp_tests: usize,
    /// Rows removed by an LP.
    pub lp_redundant: usize,
    /// Rows out.
    pub kept: usize,
}

/// The minimal H-representation of a full-dimensional polytope.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// // the unit square with a redundant row x + y ≤ 5 and a duplicate x ≤ 1
/// let p = HPolytope::from_halfspaces(
///     &[vec![1.0, 0.0], vec![-1.0, 0.0], vec![0.0, 1.0], vec![0.0, -1.0], vec![1.0, 1.0], vec![2.0, 0.0]],
///     &[1.0, 0.0, 1.0, 0.0, 5.0, 2.0],
/// ).unwrap();
/// assert_eq!(p.minimized().unwrap().n_rows(), 4);
/// ```
///
/// # Errors
/// [`GeometryError::EmptySet`], [`GeometryError::Flat`] (no interior: lower-dimensional
/// sets are refused), [`GeometryError::Unbounded`].
pub fn minimized(p: &HPolytope, tol: &Tolerance) -> Result<HPolytope> {
    minimize_with_report(p, tol).map(|(q, _)| q)
}

/// Indices (into `p`'s rows) of a minimal subset of rows, with the stage report.
pub fn minimal_rows(p: &HPolytope, tol: &Tolerance) -> Result<(Vec<usize>, MinimizeReport)> {
    let mut report = MinimizeReport {
        input_rows: p.n_rows(),
        ..Default::default()
    };
    let kept = match p.dim() {
        1 => minimal_rows_1d(p, tol)?,
        2 => {
            let (_, edges) = crate::planar::polygon_of(p, tol)?;
            edges
        }
        _ => minimal_rows_nd(p, tol, &mut report)?,
    };
    report.kept = kept.len();
    Ok((kept, report))
}

/// The general (ray shooting + LP) path, also in 2-D; for cross-checking the exact
/// planar path.
pub fn minimal_rows_general(
    p: &HPolytope,
    tol: &Tolerance,
) -> Result<(Vec<usize>, MinimizeReport)> {
    let mut report = MinimizeReport {
        input_rows: p.n_rows(),
        ..Default::default()
    };
    let kept = if p.dim() == 1 {
        minimal_rows_1d(p, tol)?
    } else {
        minimal_rows_nd(p, tol, &mut report)?
    };
    report.kept = kept.len();
    Ok((kept, report))
}

/// [`minimized`] with the report of what each stage decided.
pub fn minimize_with_report(p: &HPolytope, tol: &Tolerance) -> Result<(HPolytope, MinimizeReport)> {
    let (kept, report) = minimal_rows(p, tol)?;
    Ok((select(p, &kept), report))
}

/// The polytope made of rows `idx` of `p`.
pub(crate) fn select(p: &HPolytope, idx: &[usize]) -> HPolytope {
    let rows: Vec<f64> = idx.iter().flat_map(|&i| p.row(i).to_vec()).collect();
    HPolytope::from_normalized(p.dim(), rows, idx.iter().map(|&i| p.b()[i]).collect())
}

fn minimal_rows_1d(p: &HPolytope, tol: &Tolerance) -> Result<Vec<usize>> {
    let (mut up, mut lo): (Option<usize>, Option<usize>) = (None, None);
    for (i, (a, b)) in p.halfspaces().enumerate() {
        if a[0] > 0.0 {
            if up.is_none_or(|u| b < p.b()[u]) {
                up = Some(i);
            }
        } else if lo.is_none_or(|l| b < p.b()[l]) {
            lo = Some(i);
        }
    }
    let (Some(u), Some(l)) = (up, lo) else {
        return Err(GeometryError::Unbounded {
            what: "1-D polytope",
            direction: vec![if up.is_none() { 1.0 } else { -1.0 }],
        });
    };
    let width = p.b()[u] + p.b()[l];
    if width < -tol.distance(p.scale()) {
        return Err(GeometryError::EmptySet {
            what: "1-D polytope",
        });
    }
    if width <= tol.distance(p.scale()) {
        return Err(GeometryError::Flat {
            what: "1-D polytope",
            radius: width / 2.0,
        });
    }
    Ok(vec![u, l])
}

/// Rows `idx` of a polytope, as an LP row source.
struct Subset<'a> {
    p: &'a HPolytope,
    idx: &'a [usize],
}

impl RowSource for Subset<'_> {
    fn dim(&self) -> usize {
        self.p.dim()
    }
    fn n_rows(&self) -> usize {
        self.idx.len()
    }
    fn row(&self, i: usize) -> &[f64] {
        self.p.row(self.idx[i])
    }
    fn rhs(&self, i: usize) -> f64 {
        self.p.b()[self.idx[i]]
    }
}

fn dedup(p: &HPolytope, tol: &Tolerance) -> Vec<usize> {
    let mut order: Vec<usize> = (0..p.n_rows()).collect();
    order.sort_by(|&i, &j| {
        p.row(i)
            .iter()
            .zip(p.row(j))
            .fold(std::cmp::Ordering::Equal, |o, (a, b)| {
                o.then(a.total_cmp(b))
            })
            .then(p.b()[i].total_cmp(&p.b()[j]))
    });
    let mut out: Vec<usize> = Vec::with_capacity(order.len());
    for i in order {
        if let Some(&last) = out.last() {
            let same = p
                .row(i)
                .iter()
                .zip(p.row(last))
                .all(|(a, b)| (a - b).abs() <= tol.angle);
            if same {
                // near-equal normals need not sort by b: keep the tighter copy
                if p.b()[i] < p.b()[last] {
                    if let Some(l) = out.last_mut() {
                        *l = i;
                    }
                }
                continue;
            }
        }
        out.push(i);
    }
    out.sort_unstable();
    out
}

fn minimal_rows_nd(
    p: &HPolytope,
    tol: &Tolerance,
    report: &mut MinimizeReport,
) -> Result<Vec<usize>> {
    let n = p.dim();
    let cheb = crate::ops::chebyshev::interior_point(p, tol)?;
    let mut active = dedup(p, tol);
    report.duplicates = p.n_rows() - active.len();
    if active.len() <= n {
        return Err(GeometryError::Unbounded {
            what: "polytope to minimise (at most n rows)",
            direction: Vec::new(),
        });
    }
    // bounding box (also proves boundedness)
    let sub = select(p, &active);
    let bbox = crate::ops::bounding_box::bounding_box(&sub, tol)?;
    // the working tolerance follows the size of the set, not `max |bᵢ|`: far-away rows
    // (e.g. nearly cancelling Fourier–Motzkin combinations, normalised) can have huge
    // `bᵢ`, and an `eps` scaled by them would call genuine facets weakly redundant
    let extent = bbox
        .lo()
        .iter()
        .chain(bbox.hi())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let eps = tol.distance(extent);
    let before = active.len();
    active.retain(|&i| {
        let a = p.row(i);
        let hmax: f64 = (0..n)
            .map(|j| (a[j] * bbox.lo()[j]).max(a[j] * bbox.hi()[j]))
            .sum();
        hmax >= p.b()[i] - eps
    });
    report.bbox_redundant = before - active.len();
    // ray shooting
    let c = &cheb.center;
    let slack: Vec<f64> = active
        .iter()
        .map(|&j| p.b()[j] - dot(p.row(j), c))
        .collect();
    // the active rows copied once, contiguous: the O(m²n) ray loop then walks them in
    // order instead of gathering `p.row(j)` through `active`
    let act_rows: Vec<f64> = active.iter().flat_map(|&j| p.row(j)).copied().collect();
    let hits: Vec<Option<usize>> = act_rows
        .par_chunks_exact(n)
        .map(|d| ray_hit(&act_rows, n, &slack, d, eps))
        .collect();
    let mut certified = vec![false; active.len()];
    for k in hits.into_iter().flatten() {
        certified[k] = true;
    }
    report.ray_certified = certified.iter().filter(|c| **c).count();
    // LPs for the rest
    let undecided: Vec<usize> = (0..active.len()).filter(|&k| !certified[k]).collect();
    report.lp_tests = undecided.len();
    let sub = Subset { p, idx: &active };
    let verdicts: Vec<Result<Verdict>> = undecided
        .par_iter()
        .map(|&k| classify(&sub, k, p.scale(), eps, tol))
        .collect();
    let mut drop = vec![false; active.len()];
    let mut weak = Vec::new();
    for (&k, v) in undecided.iter().zip(verdicts) {
        match v? {
            Verdict::Irredundant => {}
            Verdict::Redundant => drop[k] = true,
            Verdict::Weak => weak.push(k),
        }
    }
    let mut kept: Vec<usize> = (0..active.len()).filter(|&k| !drop[k]).collect();
    for k in weak {
        let pos = kept.iter().position(|&x| x == k);
        let Some(pos) = pos else { continue };
        let idx: Vec<usize> = kept.iter().map(|&x| active[x]).collect();
        let sub = Subset { p, idx: &idx };
        if !matches!(
            classify(&sub, pos, p.scale(), eps, tol)?,
            Verdict::Irredundant
        ) {
            kept.remove(pos);
        }
    }
    report.lp_redundant = active.len() - kept.len();
    Ok(kept.into_iter().map(|k| active[k]).collect())
}

/// Row (position in `active`, whose rows `rows` holds contiguously, `n` values each)
/// through which the ray `c + t·d` leaves `P`, if the exit point is strictly inside
/// every other row.
fn ray_hit(rows: &[f64], n: usize, slack: &[f64], d: &[f64], eps: f64) -> Option<usize> {
    let mut best = (f64::INFINITY, usize::MAX);
    for (k, a) in rows.chunks_exact(n).enumerate() {
        let den = dot(a, d);
        if den > 1e-12 {
            let t = slack[k] / den;
            if t < best.0 {
                best = (t, k);
            }
        }
    }
    if best.1 == usize::MAX {
        return None;
    }
    let t = best.0;
    let clear = rows
        .chunks_exact(n)
        .enumerate()
        .all(|(k, a)| k == best.1 || slack[k] - t * dot(a, d) > 10.0 * eps);
    clear.then_some(best.1)
}

enum Verdict {
    Irredundant,
    Redundant,
    Weak,
}

fn classify<S: RowSource>(
    rows: &S,
    k: usize,
    scale: f64,
    eps: f64,
    tol: &Tolerance,
) -> Result<Verdict> {
    let relaxed = Relaxed {
        inner: rows,
        row: k,
        delta: scale,
    };
    let s = maximize(&relaxed, rows.row(k), LpBackend::Simplex, tol)?;
    let bk = rows.rhs(k);
    match s.status {
        LpStatus::Optimal if s.value > bk + eps => Ok(Verdict::Irredundant),
        LpStatus::Optimal if s.value < bk - eps => Ok(Verdict::Redundant),
        LpStatus::Optimal => Ok(Verdict::Weak),
        LpStatus::Unbounded => Ok(Verdict::Irredundant),
        LpStatus::Infeasible => Err(GeometryError::EmptySet {
            what: "polytope to minimise",
        }),
    }
}
