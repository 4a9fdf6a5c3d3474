//! Complexity control that keeps the guarantee: a set `Tˡ` with more facets than the
//! budget ([`FamilySettings::facet_budget`](super::FamilySettings::facet_budget)) is
//! replaced by an inner approximation `Qˡ ⊆ Tˡ = Pre(T̃ˡ⁻¹) ∩ X`, the hull of some of its
//! vertices grown farthest vertex first while it keeps at most the budget of facets
//! ([`DdPolytope::grown_hull`], cuts of the polar). Two kinds
//! ([`InnerMode`]):
//!
//! * **free** (the default): `Qˡ = conv(S)`, `S ⊆ vert(Tˡ)`, grown from a small box at
//!   the centroid `c` of `Tˡ`'s vertices. The whole budget goes to `Tˡ`'s own shape, and
//!   `Qˡ` need not contain `Qˡ⁻¹`. The hull is then shrunk about `c` by the largest
//!   factor `s ≤ 1` that puts every vertex `100·tol.distance` inside the rows of `Tˡ` and
//!   — by one LP in `(s, u)` per vertex ([`Reach`]) — inside `Pre(T̃ˡ⁻¹) ∩ X` for the
//!   row-wise `T̃ˡ⁻¹ = Qˡ⁻¹ ⊖ D` (exact in H-representation, and stored as the step's
//!   target). So the guarantee of each set is proved from the stored rows, not taken
//!   from the double description that supplied the candidates (after a hull, whose
//!   facets come from nearly coplanar vertices, that description is accurate only to
//!   `~10⁻⁷` of the scale). From the first free set on, every set is approximated so,
//!   and the `Pre` step skips its redundancy removal (its vertices are only
//!   candidates).
//! * **nested**: `Qˡ ⊇ Qˡ⁻¹`, the hull grown from `Qˡ⁻¹` (which `Tˡ` contains) by those
//!   vertices of `Tˡ` that reach `T̃ˡ⁻¹` as they are (one LP each). The grown rows are
//!   those of their points only to `~10⁻⁷` of the scale, so each is raised to the
//!   support of `Qˡ⁻¹`, and the rows of `Tˡ` that a vertex of the raised rows violates
//!   cut off what a raised row leaves outside (vertices enumerated from the rows after
//!   each cut; the hull is grown again under a lower budget while the cuts put it over
//!   the budget). The result is not shrunk: LPs at its vertices must prove it inside
//!   `Pre(T̃ˡ⁻¹) ∩ X` as it is, else the step fails ([`EngineError::NotProved`]). The
//!   family stays nested, but each set keeps its predecessor's facets within the
//!   budget, so growth stops early: when no vertex gets beyond `Qˡ⁻¹`, the family ends
//!   there.
//!
//! Since `Qˡ ⊆ Pre(T̃ˡ⁻¹) ∩ X`, every point of `Qˡ` reaches `T̃ˡ⁻¹` with some `u ∈ U`: each
//! set is robustly one-step controllable into the previous one, the index
//! `min{l : x ∈ Qˡ}` drops by one per step, and `T⁰` is reached within `N` steps.
//! Inner-ness is verified, not assumed: the vertices of `Qˡ`, enumerated again from its
//! minimal H-representation, must lie in `Tˡ` (within `10·tol.distance`), else the step
//! fails naming the set; `certify` then checks every set like any other.
//!
//! The volume ratio `vol Qˡ / vol Tˡ` is exact in 2-D (polygon areas) and otherwise a
//! Monte-Carlo estimate: uniform samples in the bounding box of `Tˡ` from a generator
//! seeded by `l`, `ratio = #(in Qˡ) / #(in Tˡ)` ([`VolumeEstimate`]).

use super::InnerMode;
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use stmpc_geometry::dd::HullGrowth;
use stmpc_geometry::lp::{maximize, DenseRows, LpBackend, LpStatus};
use stmpc_geometry::{DdPolytope, HPolytope, Tolerance};

/// How the volume ratio of an inner approximation was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum VolumeEstimate {
    /// Exact (polygon areas, `n = 2`).
    Exact,
    /// Uniform samples in the exact set's bounding box.
    MonteCarlo {
        /// Samples drawn.
        samples: usize,
        /// Samples inside the exact set.
        in_exact: usize,
        /// Samples inside the inner set.
        in_inner: usize,
        /// The generator's seed.
        seed: u64,
    },
}

/// A set of the family that was replaced by an inner approximation
/// ([`Family::inner`](super::Family::inner); module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InnerApproximation {
    /// The index `l` of the set.
    pub index: usize,
    /// Facets of the exact `Tˡ`.
    pub exact_facets: usize,
    /// Vertices of the exact `Tˡ`.
    pub exact_vertices: usize,
    /// Facets of the stored inner set.
    pub facets: usize,
    /// Vertices of the stored inner set.
    pub vertices: usize,
    /// `vol(inner) / vol(exact)` (exact or estimated, see `volume`).
    pub volume_ratio: f64,
    /// How `volume_ratio` was obtained.
    pub volume: VolumeEstimate,
    /// The largest row violation of the inner set's vertices in the exact set (`≤ 0` up
    /// to the tolerance: the inner-ness check).
    pub inner_margin: f64,
    /// The factor by which the hull was shrunk about its centre to lie inside the exact
    /// set and `Pre(T̃ˡ⁻¹) ∩ X` with room ([`InnerMode::Free`]; 1: not shrunk).
    #[serde(default = "one")]
    pub shrink: f64,
    /// What the `exact_*` fields and `volume_ratio` refer to.
    #[serde(default, skip_serializing_if = "Reference::is_exact")]
    pub reference: Reference,
}

/// The set an [`InnerApproximation`] is measured against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// The exact `Tˡ = Pre(T̃ˡ⁻¹) ∩ X`.
    #[default]
    Exact,
    /// `Pre(H) ∩ X` for the largest homothet `H` of `Tˡ⁻¹` inside `T̃ˡ⁻¹`, which is
    /// inside the exact `Tˡ`: the volume ratio is then an upper bound of the ratio to
    /// the exact set (from the second free set on, where the exact set is not
    /// computed; [`InnerMode::Free`]).
    HomothetPre,
}

impl Reference {
    fn is_exact(&self) -> bool {
        *self == Reference::Exact
    }
}

impl std::fmt::Display for Reference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Reference::Exact => "exact",
            Reference::HomothetPre => "inner Pre",
        })
    }
}

fn one() -> f64 {
    1.0
}

/// `Pre(target) ∩ X` of a system, for the LP check of a free inner approximation:
/// each vertex `v` of the hull is moved towards the centre `c` until
/// `A(c + s(v − c)) + Bu ∈ target` for some `u ∈ U` and `c + s(v − c) ∈ X`, with `margin`
/// to spare (one LP in `(s, u)` per vertex, in parallel); by convexity the hull scaled
/// by the smallest `s` lies in `Pre(target) ∩ X`. This proves the step's guarantee from
/// the stored rows alone, whatever the accuracy of the double description that gave
/// the candidate vertices.
pub(super) struct Reach<'a> {
    pub(super) sys: &'a LtiSystem,
    /// `T̃ˡ⁻¹`.
    pub(super) target: &'a HPolytope,
    pub(super) lp: LpBackend,
    pub(super) tol: Tolerance,
}

impl Reach<'_> {
    /// The smallest `s ∈ [0, 1]` over `vertices` (type docs).
    ///
    /// # Errors
    /// [`EngineError::NoInvariantSet`] when `c` itself does not reach the target; an LP
    /// that breaks down.
    fn factor(&self, vertices: &[Vec<f64>], c: &[f64], margin: f64) -> Result<f64> {
        use rayon::prelude::*;
        let (n, m) = (self.sys.n(), self.sys.m());
        let (a, b) = (self.sys.a(), self.sys.b());
        let ac = crate::linalg::mat_vec(a, c);
        // rows over (s, u): h·A·d·s + h·B·u ≤ g − margin − h·A·c
        let hb: Vec<Vec<f64>> = self
            .target
            .halfspaces()
            .map(|(h, _)| {
                (0..m)
                    .map(|j| (0..n).map(|i| h[i] * b[(i, j)]).sum())
                    .collect()
            })
            .collect();
        let factors: Vec<Result<f64>> = vertices
            .par_iter()
            .map(|v| {
                let d: Vec<f64> = v.iter().zip(c).map(|(x, ci)| x - ci).collect();
                let ad = crate::linalg::mat_vec(a, &d);
                let mut rows = DenseRows::new(m + 1);
                let mut r = vec![0.0; m + 1];
                for ((h, g), hb) in self.target.halfspaces().zip(&hb) {
                    r[0] = dot(h, &ad);
                    r[1..].copy_from_slice(hb);
                    rows.push(&r, g - margin - dot(h, &ac));
                }
                for (f, e) in self.sys.u_set().halfspaces() {
                    r[0] = 0.0;
                    r[1..].copy_from_slice(f);
                    rows.push(&r, e);
                }
                r[1..].iter_mut().for_each(|x| *x = 0.0);
                for (x, e) in self.sys.x_set().halfspaces() {
                    r[0] = dot(x, &d);
                    rows.push(&r, e - margin - dot(x, c));
                }
                r[0] = 1.0;
                rows.push(&r, 1.0);
                r[0] = -1.0;
                rows.push(&r, 0.0);
                let mut obj = vec![0.0; m + 1];
                obj[0] = 1.0;
                let sol = maximize(&rows, &obj, self.lp, &self.tol)?;
                Ok(match sol.status {
                    LpStatus::Optimal => sol.x[0],
                    _ => f64::NEG_INFINITY,
                })
            })
            .collect();
        let mut s = 1.0f64;
        for f in factors {
            s = s.min(f?);
        }
        if s == f64::NEG_INFINITY {
            return Err(EngineError::NoInvariantSet {
                region: "Tˡ (inner approximation)",
                explanation: "the centre of the exact set's vertices does not reach T̃ˡ⁻¹ with the inputs in U (the exact set as computed is not inside Pre(T̃ˡ⁻¹) ∩ X)".into(),
            });
        }
        Ok(s)
    }
}

fn dot(a: &[f64], x: &[f64]) -> f64 {
    a.iter().zip(x).map(|(p, q)| p * q).sum()
}

/// The inner set of one step and what it took.
pub(super) struct Approximated {
    pub(super) set: HPolytope,
    pub(super) vertices: Vec<Vec<f64>>,
    /// Both representations of `set` (for the next step).
    pub(super) dd: DdPolytope,
    pub(super) record: InnerApproximation,
    /// Vertices of `Tˡ` added to `Tˡ⁻¹` (0: the budget lets the set grow no further).
    pub(super) added: usize,
    /// Growth was cut short by the `stop` callback.
    pub(super) stopped: bool,
}

/// The inner approximation of `exact = Tˡ` (with its vertices) that contains `prev = Tˡ⁻¹`
/// and has at most `max(budget, facets of prev)` facets (module docs). `stop(k)` is asked
/// after each of the `k` added vertices.
///
/// # Errors
/// Vertex enumeration of `prev` or of the result, and
/// [`EngineError::RequirementViolated`] when a vertex of the result is outside `exact`
/// (the inner-ness check).
#[allow(clippy::too_many_arguments)]
pub(super) fn inner_approximation(
    l: usize,
    exact: &HPolytope,
    exact_vertices: &[Vec<f64>],
    prev: &HPolytope,
    mode: InnerMode,
    reference: Reference,
    reach: &Reach<'_>,
    budget: usize,
    samples: usize,
    tol: &Tolerance,
    stop: &mut dyn FnMut(usize) -> bool,
) -> Result<Approximated> {
    let scale = exact.scale();
    // gains below this are not worth a facet (and would leave features below the
    // tolerance, which the next step's double description cannot resolve)
    let min_gain = 1e-6 * scale;
    let (start, center) = match mode {
        InnerMode::Nested => {
            let start = DdPolytope::from_hpolytope(prev, tol)?;
            let center = centroid(
                (0..start.n_vertices()).map(|v| start.vertex(v)),
                exact.dim(),
            );
            (start, center)
        }
        InnerMode::Free => seed_box(exact, exact_vertices, tol)?,
    };
    // a nested hull is not shrunk afterwards, so its candidates are the exact set's
    // vertices that reach T̃ˡ⁻¹ as they are (to the tolerance)
    let reaching: Vec<Vec<f64>>;
    let candidates = match mode {
        InnerMode::Nested => {
            let slack = -10.0 * tol.distance(scale);
            reaching = exact_vertices
                .iter()
                .filter(|v| {
                    reach
                        .factor(std::slice::from_ref(*v), &center, slack)
                        .is_ok_and(|s| s >= 1.0)
                })
                .cloned()
                .collect();
            &reaching[..]
        }
        InnerMode::Free => exact_vertices,
    };
    // a nested hull's cuts add facets: it is grown again under a budget lowered by the
    // excess until the cut set fits (or nothing is left to grow)
    let cap = budget.max(start.n_rows());
    let mut grow_budget = budget;
    let mut added = 0;
    let (mut dd, stopped, fits) = loop {
        let (hull, growth) =
            start.grown_hull(&center, candidates, grow_budget, min_gain, 8, &mut |a| {
                added = a;
                stop(a)
            })?;
        let stopped = growth == HullGrowth::Stopped;
        let dd = match mode {
            InnerMode::Free => break (fresh_hull(&hull, &center, tol)?, stopped, true),
            InnerMode::Nested => cut_to(hull, &start, exact, tol)?,
        };
        let excess = dd.n_rows().saturating_sub(cap);
        if excess == 0 || stopped || grow_budget <= start.n_rows() {
            break (dd, stopped, excess == 0);
        }
        grow_budget = grow_budget.saturating_sub(excess).max(start.n_rows());
    };
    let mut shrink = 1.0;
    if mode == InnerMode::Free {
        // the candidates are the exact set's vertices as computed, outside its rows by
        // up to their rounding; a hull of them is pulled inside by a margin far above it
        let margin = 100.0 * tol.distance(scale);
        let vertices = dd.vertices();
        shrink = room_factor(&vertices, &center, exact, margin);
        // and into Pre(T̃ˡ⁻¹) ∩ X itself, proved by LPs at its vertices
        shrink = shrink.min(reach.factor(&vertices, &center, margin)?);
        if !(shrink.is_finite() && shrink > 0.5) {
            return Err(EngineError::NoInvariantSet {
                region: "Tˡ (inner approximation)",
                explanation: format!(
                    "the hull of the exact set's vertices would have to shrink by the factor {shrink:e} about its centre to lie {margin:e} inside Pre(T̃ˡ⁻¹) ∩ X"
                ),
            });
        }
        if shrink < 1.0 {
            dd = dd.homothety(&center, shrink, &center)?;
        }
    }
    if mode == InnerMode::Nested {
        // a nested hull is not shrunk: its vertices must reach T̃ˡ⁻¹ as they are (to the
        // tolerance), which proves it inside Pre(T̃ˡ⁻¹) ∩ X whatever the exact set's
        // rows (the hull's raised rows and cuts leave features near the tolerance, on
        // which the next exact step may be off)
        let s = reach.factor(&dd.vertices(), &center, -10.0 * tol.distance(scale))?;
        if s < 1.0 {
            return Err(EngineError::NotProved {
                set: "Tˡ (nested inner approximation)",
                region: "Pre(T̃ˡ⁻¹) ∩ X",
                reason: format!(
                    "a vertex of the hull reaches T̃ˡ⁻¹ with an input in U only when moved towards the centre by the factor {s:e}"
                ),
            });
        }
    }
    let (set, vertices) = (dd.to_hpolytope(), dd.vertices());
    let mut inner_margin = f64::NEG_INFINITY;
    for v in &vertices {
        inner_margin = inner_margin.max(exact.max_violation(v));
    }
    if inner_margin.is_nan() || inner_margin > 10.0 * tol.distance(scale) {
        let row = (0..exact.n_rows())
            .max_by(|&i, &j| {
                let w = |r: usize| {
                    vertices
                        .iter()
                        .map(|v| row_violation(exact, r, v))
                        .fold(f64::NEG_INFINITY, f64::max)
                };
                w(i).total_cmp(&w(j))
            })
            .unwrap_or(0);
        return Err(EngineError::RequirementViolated {
            inner: "Tˡ (inner approximation)",
            outer: "Tˡ (exact)",
            row,
            normal: exact.row(row).to_vec(),
            violation: inner_margin,
        });
    }
    // growth beyond Qˡ⁻¹, within the budget
    let grew = fits && vertices.iter().any(|v| prev.max_violation(v) > min_gain);
    let (volume_ratio, volume) = volume_ratio(l, exact, exact_vertices, &set, samples, tol);
    let record = InnerApproximation {
        index: l,
        exact_facets: exact.n_rows(),
        exact_vertices: exact_vertices.len(),
        facets: set.n_rows(),
        vertices: vertices.len(),
        volume_ratio,
        volume,
        inner_margin,
        shrink,
        reference,
    };
    Ok(Approximated {
        set,
        vertices,
        dd,
        record,
        added: if grew { added.max(1) } else { 0 },
        stopped,
    })
}

/// Both representations of `conv(vert(hull))` computed afresh from its vertices, not
/// from the cuts that grew it: the polar `W = {y : (v − c)·y ≤ 1}` of the vertices is
/// enumerated from its rows ([`DdPolytope::from_hpolytope`], which drops the points
/// that are not vertices), and its polar is the hull, with its facets from `W`'s
/// vertices. `W` has one row per point (hundreds), where the hull has up to the budget
/// of facets through few, highly degenerate vertices (in 6-D, enumerating those rows
/// took three quarters of quad6's time). The stored rows are then those of an
/// enumeration as trustworthy as any other, and the vertices are the points themselves.
fn fresh_hull(hull: &DdPolytope, c: &[f64], tol: &Tolerance) -> Result<DdPolytope> {
    let n = hull.dim();
    let (mut rows, mut b) = (Vec::with_capacity(hull.n_vertices()), Vec::new());
    for k in 0..hull.n_vertices() {
        let d: Vec<f64> = hull.vertex(k).iter().zip(c).map(|(x, ci)| x - ci).collect();
        let norm = dot(&d, &d).sqrt();
        rows.push(d.iter().map(|x| x / norm).collect::<Vec<f64>>());
        b.push(1.0 / norm);
    }
    let w = HPolytope::from_halfspaces(&rows, &b)?;
    Ok(DdPolytope::from_hpolytope(&w, tol)?
        .polar(&vec![0.0; n])?
        .translated(c)?)
}

/// A nested hull made exact about its start: each of `hull`'s rows raised to the
/// support of `start`'s vertices (the grown rows are those of their points only to
/// `~10⁻⁷` of the scale, and may cut `start` by that much), then cut by the rows of
/// `exact` that a vertex of the raised rows violates by more than `tol.distance`, until
/// none does (a raised row can leave a spike where its neighbour is nearly parallel;
/// the vertices are those of the rows, enumerated again after each cut). The result
/// contains `start` (which `exact` contains) and lies inside `exact`, both to
/// `tol.distance`.
fn cut_to(
    hull: DdPolytope,
    start: &DdPolytope,
    exact: &HPolytope,
    tol: &Tolerance,
) -> Result<DdPolytope> {
    let slack = tol.distance(exact.scale());
    let start_vertices = start.vertices();
    let h = hull.to_hpolytope();
    let (mut rows, mut b): (Vec<Vec<f64>>, Vec<f64>) = h
        .halfspaces()
        .map(|(a, bi)| {
            let support = start_vertices.iter().map(|v| dot(a, v)).fold(bi, f64::max);
            (a.to_vec(), support)
        })
        .unzip();
    let h = HPolytope::from_halfspaces(&rows, &b)?;
    let mut added = vec![false; exact.n_rows()];
    let mut dd = DdPolytope::from_hpolytope(&h, tol)?;
    loop {
        let vertices = dd.vertices();
        let cuts: Vec<usize> = (0..exact.n_rows())
            .filter(|&r| !added[r] && vertices.iter().any(|v| row_violation(exact, r, v) > slack))
            .collect();
        if cuts.is_empty() {
            return Ok(dd);
        }
        for r in cuts {
            added[r] = true;
            rows.push(exact.row(r).to_vec());
            b.push(exact.b()[r]);
        }
        dd = DdPolytope::from_hpolytope(&HPolytope::from_halfspaces(&rows, &b)?, tol)?;
    }
}

/// The largest `s ≤ 1` that keeps every point `c + s·(v − c)` at least `margin` inside
/// every row of `exact`.
fn room_factor(vertices: &[Vec<f64>], c: &[f64], exact: &HPolytope, margin: f64) -> f64 {
    let mut s = 1.0f64;
    for v in vertices {
        let d: Vec<f64> = v.iter().zip(c).map(|(x, ci)| x - ci).collect();
        for (a, b) in exact.halfspaces() {
            let ad = dot(a, &d);
            if ad > 0.0 {
                s = s.min((b - margin - dot(a, c)) / ad);
            }
        }
    }
    s
}

/// The mean of `points` (`n` coordinates each).
pub(super) fn centroid<'a>(points: impl Iterator<Item = &'a [f64]>, n: usize) -> Vec<f64> {
    let mut c = vec![0.0; n];
    let mut k = 0usize;
    for p in points {
        for (cj, pj) in c.iter_mut().zip(p) {
            *cj += pj;
        }
        k += 1;
    }
    let k = k.max(1) as f64;
    c.iter_mut().for_each(|cj| *cj /= k);
    c
}

/// The start of a free hull: a small box about the centroid `c` of `exact`'s vertices,
/// of half-width a hundredth of `minᵢ (bᵢ − aᵢ·c)/‖aᵢ‖₁` (so it lies strictly inside
/// `exact`); the first vertices added swallow it.
fn seed_box(
    exact: &HPolytope,
    exact_vertices: &[Vec<f64>],
    tol: &Tolerance,
) -> Result<(DdPolytope, Vec<f64>)> {
    let n = exact.dim();
    let c = centroid(exact_vertices.iter().map(Vec::as_slice), n);
    let depth = exact
        .halfspaces()
        .map(|(a, b)| (b - dot(a, &c)) / a.iter().map(|x| x.abs()).sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    if !(depth.is_finite() && depth > 0.0) {
        return Err(EngineError::NoInvariantSet {
            region: "Tˡ (inner approximation)",
            explanation: format!(
                "the centroid of the exact set's vertices is not inside it (depth {depth:e})"
            ),
        });
    }
    let r = 0.01 * depth;
    let lo: Vec<f64> = c.iter().map(|x| x - r).collect();
    let hi: Vec<f64> = c.iter().map(|x| x + r).collect();
    let start = DdPolytope::from_hpolytope(&HPolytope::from_box(&lo, &hi)?, tol)?;
    Ok((start, c))
}

/// `vol(inner) / vol(exact)` for `inner ⊆ exact`: polygon areas in 2-D, else a seeded
/// Monte-Carlo estimate over the bounding box of `exact`'s vertices.
fn volume_ratio(
    l: usize,
    exact: &HPolytope,
    exact_vertices: &[Vec<f64>],
    inner: &HPolytope,
    samples: usize,
    tol: &Tolerance,
) -> (f64, VolumeEstimate) {
    let n = exact.dim();
    if n == 2 {
        let area = |p: &HPolytope| {
            stmpc_geometry::planar::polygon_of(p, tol)
                .map(|(poly, _)| poly.area())
                .ok()
        };
        if let (Some(a_in), Some(a_ex)) = (area(inner), area(exact)) {
            if a_ex > 0.0 {
                return (a_in / a_ex, VolumeEstimate::Exact);
            }
        }
    }
    let mut lo = vec![f64::INFINITY; n];
    let mut hi = vec![f64::NEG_INFINITY; n];
    for v in exact_vertices {
        for j in 0..n {
            lo[j] = lo[j].min(v[j]);
            hi[j] = hi[j].max(v[j]);
        }
    }
    let seed = 0x5EED_0000 + l as u64;
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut in_exact, mut in_inner) = (0usize, 0usize);
    let mut x = vec![0.0; n];
    for _ in 0..samples {
        for j in 0..n {
            x[j] = lo[j] + (hi[j] - lo[j]) * rng.random::<f64>();
        }
        if inside(inner, &x) {
            in_inner += 1;
            in_exact += 1;
        } else if inside(exact, &x) {
            in_exact += 1;
        }
    }
    let ratio = if in_exact == 0 {
        f64::NAN
    } else {
        in_inner as f64 / in_exact as f64
    };
    (
        ratio,
        VolumeEstimate::MonteCarlo {
            samples,
            in_exact,
            in_inner,
            seed,
        },
    )
}

/// `x ∈ P`, stopping at the first violated row.
fn inside(p: &HPolytope, x: &[f64]) -> bool {
    p.contains_eps(x, 0.0)
}

/// `aᵢ·x − bᵢ` for row `i` of `P`.
fn row_violation(p: &HPolytope, i: usize, x: &[f64]) -> f64 {
    dot(p.row(i), x) - p.b()[i]
}
