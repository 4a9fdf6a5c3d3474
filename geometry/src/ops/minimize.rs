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
//!    irredundant. Run for every row, in parallel (rayon), `O(m²n)`. A double
//!    description being rebuilt knows a point on nearly every facet (the centroid of
//!    its tight vertices) and shoots the rays towards those instead, whatever the
//!    number of rows (`minimal_rows_towards`, crate-internal).
//! 4. **Clarkson's stage** (output-sensitive): each undecided row is tested by an LP
//!    over the rows certified so far plus a box around `P`, not over all `m` rows; a row
//!    implied by those is redundant, and otherwise the ray towards the LP's optimum
//!    certifies a new facet. Rounds of 128 rows run in parallel (rayon). It runs from
//!    1,000 rows up (below, an LP over every row is cheap); above 4,000 rows stage 3 is
//!    skipped and this stage finds the facets itself (one `O(m n)` ray per LP instead of
//!    `O(m² n)` for all). See `clarkson` below for the argument.
//! 5. **Full LPs** for the rows still undecided (a ray through a lower-dimensional face),
//!    in parallel: `max aᵢ·x` over the other rows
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
//! On tangent-plane inputs the ray-shooting certificate decides nearly every row before
//! any LP runs; on Fourier–Motzkin output (the n-D `Pre` step), where most rows are
//! redundant, Clarkson's small LPs replace LPs over every row. The result is exact: the
//! same set, with no redundant row (checked in the tests by an independent LP backend,
//! and [`minimal_rows_clarkson`] against the default order of the stages).

use crate::lp::{maximize, DenseRows, LpBackend, LpStatus, Relaxed, RowSource};
use crate::sets::hpolytope::dot;
use crate::{Context, Deadline, GeometryError, HPolytope, Result, Tolerance};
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
    /// Rows removed by Clarkson's stage (an LP over the certified rows only).
    pub clarkson_redundant: usize,
    /// Rows certified irredundant by Clarkson's stage (a ray towards an LP optimum).
    pub clarkson_certified: usize,
    /// LPs solved (Clarkson's small ones and the full ones).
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
/// sets are refused), [`GeometryError::Unbounded`]; [`GeometryError::Interrupted`] once
/// the context's deadline has passed (checked between the rounds of LPs).
pub fn minimized<'a>(p: &HPolytope, ctx: impl Into<Context<'a>>) -> Result<HPolytope> {
    let (kept, _) = minimal_rows(p, ctx)?;
    Ok(select(p, &kept))
}

/// Indices (into `p`'s rows) of a minimal subset of rows, with the stage report.
///
/// # Errors
/// Those of [`minimized`].
pub fn minimal_rows<'a>(
    p: &HPolytope,
    ctx: impl Into<Context<'a>>,
) -> Result<(Vec<usize>, MinimizeReport)> {
    let ctx = ctx.into();
    if p.dim() == 2 {
        let (_, edges) = crate::planar::polygon_of(p, ctx.tol)?;
        let report = MinimizeReport {
            input_rows: p.n_rows(),
            kept: edges.len(),
            ..Default::default()
        };
        return Ok((edges, report));
    }
    general_rows(p, ctx.tol, RAY_ALL_MAX, CLARKSON_MIN, None, ctx.deadline)
}

/// [`minimal_rows`] with the certificate rays of stage 3 shot from the interior
/// point towards `targets[i]` instead of along row `i`'s normal, for every row
/// whatever their number (a row without a target: along its normal). For rows that are
/// nearly all facets with a point on each known: the rows of a double description being
/// rebuilt, with the centroids of their tight vertices. Along the normals, rays from the
/// Chebyshev centre of an elongated polytope mostly leave through other rows, and above
/// 4,000 rows they are not shot at all, so Clarkson's stage solves an LP over thousands of
/// rows for every row (vehicle4_coupled's exact `T⁴`: over 80 % of its 51 s). The
/// certificate is the same (the exit point strictly inside every other row), so the
/// result does not depend on the targets, only the time does.
pub(crate) fn minimal_rows_towards(
    p: &HPolytope,
    targets: &[Option<Vec<f64>>],
    ctx: Context<'_>,
) -> Result<(Vec<usize>, MinimizeReport)> {
    if p.dim() <= 2 {
        return minimal_rows(p, ctx);
    }
    general_rows(
        p,
        ctx.tol,
        RAY_ALL_MAX,
        CLARKSON_MIN,
        Some(targets),
        ctx.deadline,
    )
}

/// The n-D path with Clarkson's stage alone deciding every row (no ray shooting along
/// every normal first, as for inputs of more than 4,000 rows); for cross-checking the
/// two stages on small inputs.
pub fn minimal_rows_clarkson(
    p: &HPolytope,
    tol: &Tolerance,
) -> Result<(Vec<usize>, MinimizeReport)> {
    general_rows(p, tol, 0, 0, None, &Deadline::NONE)
}

/// The general (ray shooting + LP) path, also in 2-D; for cross-checking the exact
/// planar path.
pub fn minimal_rows_general(
    p: &HPolytope,
    tol: &Tolerance,
) -> Result<(Vec<usize>, MinimizeReport)> {
    general_rows(p, tol, RAY_ALL_MAX, CLARKSON_MIN, None, &Deadline::NONE)
}

/// The 1-D rule or the n-D stages (with the given stage thresholds), and the report.
fn general_rows(
    p: &HPolytope,
    tol: &Tolerance,
    ray_all_max: usize,
    clarkson_min: usize,
    targets: Option<&[Option<Vec<f64>>]>,
    deadline: &Deadline,
) -> Result<(Vec<usize>, MinimizeReport)> {
    let mut report = MinimizeReport {
        input_rows: p.n_rows(),
        ..Default::default()
    };
    let kept = if p.dim() == 1 {
        minimal_rows_1d(p, tol)?
    } else {
        let stages = Stages {
            ray_all_max,
            clarkson_min,
            targets,
        };
        minimal_rows_nd(p, tol, &mut report, &stages, deadline)?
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
    stages: &Stages<'_>,
    deadline: &Deadline,
) -> Result<Vec<usize>> {
    let n = p.dim();
    // single LPs over every row: the deadline is polled inside them
    let cheb = deadline.within(|| crate::ops::chebyshev::interior_point(p, tol))?;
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
    let bbox = crate::ops::bounding_box::bounding_box(&sub, Context::new(tol).until(deadline))?;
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
    let mut certified = vec![false; active.len()];
    if let Some(targets) = stages.targets {
        let hits: Vec<Option<usize>> = (0..active.len())
            .into_par_iter()
            .map(|k| {
                let normal = &act_rows[k * n..(k + 1) * n];
                let towards = targets.get(active[k]).and_then(|t| t.as_deref());
                match towards.and_then(|t| unit_direction(c, t)) {
                    Some(d) => ray_hit(&act_rows, n, &slack, &d, eps),
                    None => ray_hit(&act_rows, n, &slack, normal, eps),
                }
            })
            .collect();
        for k in hits.into_iter().flatten() {
            certified[k] = true;
        }
    } else if active.len() <= stages.ray_all_max {
        let hits: Vec<Option<usize>> = act_rows
            .par_chunks_exact(n)
            .map(|d| ray_hit(&act_rows, n, &slack, d, eps))
            .collect();
        for k in hits.into_iter().flatten() {
            certified[k] = true;
        }
    }
    report.ray_certified = certified.iter().filter(|c| **c).count();
    // Clarkson: LPs over the certified rows only
    let mut drop = vec![false; active.len()];
    let undecided = if active.len() < stages.clarkson_min {
        (0..active.len()).filter(|&k| !certified[k]).collect()
    } else {
        clarkson(
            &Rays {
                rows: &act_rows,
                n,
                slack: &slack,
                center: c,
                eps,
            },
            p,
            &active,
            &bbox,
            &mut certified,
            &mut drop,
            tol,
            report,
            deadline,
        )?
    };
    // full LPs for the rest (rows whose ray left through a lower-dimensional face),
    // against the rows not dropped (the same set: dropped rows are implied by kept ones),
    // in rounds with the deadline checked before each (and once before them all)
    deadline.check("redundancy removal (full LPs)")?;
    report.lp_tests += undecided.len();
    let alive: Vec<usize> = (0..active.len()).filter(|&k| !drop[k]).collect();
    let alive_idx: Vec<usize> = alive.iter().map(|&k| active[k]).collect();
    let sub = Subset { p, idx: &alive_idx };
    let scale = p.scale();
    let mut verdicts: Vec<Result<Verdict>> = Vec::with_capacity(undecided.len());
    for round in undecided.chunks(FULL_LP_ROUND) {
        deadline.check("redundancy removal (full LPs)")?;
        verdicts.par_extend(round.par_iter().map(|&k| {
            deadline.check("redundancy removal (full LPs)")?;
            match alive.binary_search(&k) {
                Ok(pos) => deadline.within(|| classify(&sub, pos, scale, eps, tol)),
                // not reachable (undecided rows are never dropped); keeping a row is safe
                Err(_) => Ok(Verdict::Irredundant),
            }
        }));
    }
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
        if !matches!(classify(&sub, pos, scale, eps, tol)?, Verdict::Irredundant) {
            kept.remove(pos);
        }
    }
    report.lp_redundant = active.len() - kept.len() - report.clarkson_redundant;
    Ok(kept.into_iter().map(|k| active[k]).collect())
}

/// The stage thresholds of [`minimal_rows_nd`] (below) and the targets of its rays
/// ([`minimal_rows_towards`]; `None`: along the normals).
struct Stages<'a> {
    ray_all_max: usize,
    clarkson_min: usize,
    targets: Option<&'a [Option<Vec<f64>>]>,
}

/// `(t − c) / ‖t − c‖`, or `None` when `t` is (numerically) `c` or not finite.
fn unit_direction(c: &[f64], t: &[f64]) -> Option<Vec<f64>> {
    let d: Vec<f64> = t.iter().zip(c).map(|(a, b)| a - b).collect();
    let norm = dot(&d, &d).sqrt();
    let scale = c.iter().chain(t).fold(1.0f64, |a, v| a.max(v.abs()));
    (norm.is_finite() && norm > 1e-9 * scale).then(|| d.iter().map(|x| x / norm).collect())
}

/// Above this many rows the ray-shooting stage along every normal (`O(m²n)`) is skipped
/// and Clarkson's stage finds the facets with one ray per LP instead (`O(m n)` each).
const RAY_ALL_MAX: usize = 4000;

/// Below this many rows the undecided rows go straight to the full LPs: an LP over every
/// row is then cheap, and Clarkson's rounds re-test a row each time its ray finds
/// another facet (on the 92-row 6-D vehicle projection: 348 small LPs against 73 full
/// ones, 2× slower).
const CLARKSON_MIN: usize = 1000;

/// Rows certified per round of Clarkson's stage run in parallel; a round's new facets
/// join the LPs of the next round.
const CLARKSON_ROUND: usize = 128;
/// The full LPs of [`minimal_rows_nd`] per round between two deadline checks (an LP over
/// thousands of rows in 6-D is slow: quad6's T² under a facet budget spent minutes in
/// this stage).
const FULL_LP_ROUND: usize = 16;

/// The active rows, contiguous, with their slacks at the interior point `center`.
struct Rays<'a> {
    rows: &'a [f64],
    n: usize,
    slack: &'a [f64],
    center: &'a [f64],
    eps: f64,
}

/// The rows of `base` (the certified facets and a bounding box) followed by one more row.
struct WithRow<'a> {
    base: &'a DenseRows,
    row: &'a [f64],
    rhs: f64,
}

impl RowSource for WithRow<'_> {
    fn dim(&self) -> usize {
        self.base.dim()
    }
    fn n_rows(&self) -> usize {
        self.base.n_rows() + 1
    }
    fn row(&self, i: usize) -> &[f64] {
        if i < self.base.n_rows() {
            self.base.row(i)
        } else {
            self.row
        }
    }
    fn rhs(&self, i: usize) -> f64 {
        if i < self.base.n_rows() {
            self.base.rhs(i)
        } else {
            self.rhs
        }
    }
}

/// What one LP of Clarkson's stage found for row `k`.
enum Found {
    /// Implied by the certified rows.
    Redundant,
    /// The ray towards the LP's optimum leaves `P` through row `j` alone: `j` is a facet.
    Facet(usize),
    /// No conclusion (degenerate exit, or no progress): decide with a full LP.
    Undecided,
}

/// Clarkson's output-sensitive stage. Row `k` is tested by one LP over the rows
/// certified so far (`R`) plus a box around `P` (twice its bounding box, so that the LP
/// is bounded; it contains `P` with a margin, so it cuts nothing near any facet):
/// `max aₖ·x` over `R`, the box and `aₖ·x ≤ bₖ + σ`. Since `R` is a subset of the rows,
/// that maximum bounds the true one from above, so `≤ bₖ + ε` proves `k` redundant (and
/// safe to drop, the rows of `R` being kept). Otherwise the optimum `x*` lies outside
/// `P`, and the ray from the interior point towards `x*` leaves `P` through a row not in
/// `R`; if it leaves through that row alone, the row is a facet and joins `R`, and row `k`
/// is tested again (unless it was the facet). Each LP has `|R| + 2n + 1` rows instead of
/// `m`: on Fourier–Motzkin output, where most rows are redundant, that is the saving.
///
/// Returns the rows left undecided (positions in `active`), for the full LP test.
#[allow(clippy::too_many_arguments)]
fn clarkson(
    rays: &Rays<'_>,
    p: &HPolytope,
    active: &[usize],
    bbox: &crate::AxisBox,
    certified: &mut [bool],
    drop: &mut [bool],
    tol: &Tolerance,
    report: &mut MinimizeReport,
    deadline: &Deadline,
) -> Result<Vec<usize>> {
    let n = rays.n;
    let scale = p.scale();
    let mut container = DenseRows::new(n);
    for j in 0..n {
        let (lo, hi) = (bbox.lo()[j], bbox.hi()[j]);
        let half = 0.5 * (hi - lo) + tol.distance(scale);
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        container.push(&e, hi + half);
        e[j] = -1.0;
        container.push(&e, -(lo - half));
    }
    let mut queue: std::collections::VecDeque<usize> =
        (0..active.len()).filter(|&k| !certified[k]).collect();
    let mut left = Vec::new();
    while !queue.is_empty() {
        deadline.check("redundancy removal (Clarkson's LPs)")?;
        let round: Vec<usize> = (0..CLARKSON_ROUND.min(queue.len()))
            .filter_map(|_| queue.pop_front())
            .filter(|&k| !certified[k] && !drop[k])
            .collect();
        let mut base = container.clone();
        for (k, _) in certified.iter().enumerate().filter(|(_, c)| **c) {
            base.push(&rays.rows[k * n..(k + 1) * n], p.b()[active[k]]);
        }
        report.lp_tests += round.len();
        // the deadline is checked before each LP too (a round over 10⁵ rows takes
        // half a second): the round's work is dropped when it passes
        let found: Vec<Result<Found>> = round
            .par_iter()
            .map(|&k| {
                deadline.check("redundancy removal (Clarkson's LPs)")?;
                clarkson_test(rays, &base, p.b()[active[k]], k, scale, tol)
            })
            .collect();
        // rows of R in this round's LPs (a facet found twice in one round is progress
        // for both rows; a facet that was already in R is not)
        let in_base = certified.to_vec();
        for (&k, f) in round.iter().zip(found) {
            match f? {
                Found::Redundant => drop[k] = true,
                Found::Facet(j) if j == k => certified[k] = true,
                Found::Facet(j) if !in_base[j] => {
                    certified[j] = true;
                    queue.push_back(k);
                }
                // a facet already in R cannot be the exit in exact arithmetic
                Found::Facet(_) | Found::Undecided => left.push(k),
            }
        }
    }
    report.clarkson_redundant = drop.iter().filter(|d| **d).count();
    report.clarkson_certified = certified.iter().filter(|c| **c).count() - report.ray_certified;
    left.retain(|&k| !certified[k] && !drop[k]);
    Ok(left)
}

/// One LP of [`clarkson`] for row `k` (position in the active rows).
fn clarkson_test(
    rays: &Rays<'_>,
    base: &DenseRows,
    bk: f64,
    k: usize,
    scale: f64,
    tol: &Tolerance,
) -> Result<Found> {
    let n = rays.n;
    let a = &rays.rows[k * n..(k + 1) * n];
    let lp = WithRow {
        base,
        row: a,
        rhs: bk + scale,
    };
    let s = maximize(&lp, a, LpBackend::Simplex, tol)?;
    match s.status {
        LpStatus::Optimal if s.value <= bk + rays.eps => Ok(Found::Redundant),
        LpStatus::Optimal => {
            let d: Vec<f64> = s.x.iter().zip(rays.center).map(|(x, c)| x - c).collect();
            let len = dot(&d, &d).sqrt();
            if !(len > 0.0 && len.is_finite()) {
                return Ok(Found::Undecided);
            }
            let d: Vec<f64> = d.iter().map(|v| v / len).collect();
            Ok(ray_hit(rays.rows, n, rays.slack, &d, rays.eps)
                .map_or(Found::Undecided, Found::Facet))
        }
        LpStatus::Unbounded => Ok(Found::Undecided),
        LpStatus::Infeasible => Err(GeometryError::EmptySet {
            what: "polytope to minimise",
        }),
    }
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
