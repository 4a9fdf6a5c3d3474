//! Complexity control that keeps the guarantee: a set `Tˡ` with more facets than the
//! budget ([`FamilySettings::facet_budget`](super::FamilySettings::facet_budget)) is
//! replaced by an inner approximation `Qˡ`,
//!
//! ```text
//! Tˡ⁻¹ ⊆ Qˡ = conv(Tˡ⁻¹ ∪ S) ⊆ Tˡ,     S ⊆ vert(Tˡ),
//! ```
//!
//! grown from `Tˡ⁻¹` (which `Tˡ` contains) by adding the vertex of `Tˡ` farthest outside,
//! one at a time, as long as the hull keeps at most the budget of facets
//! ([`DdPolytope::grown_hull`], cuts of the polar). Since `Qˡ ⊆ Tˡ = Pre(T̃ˡ⁻¹) ∩ X`, every
//! point of `Qˡ` still reaches `T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D` with some `u ∈ U`, and the next step
//! starts from `Qˡ`: the family stays nested, each set robustly one-step controllable
//! into the previous one, and `T⁰` is reached within `N` steps. Inner-ness is verified,
//! not assumed: the vertices of `Qˡ`, enumerated again from its minimal H-representation,
//! must lie in `Tˡ` (within `10·tol.distance`), else the step fails naming the set.
//!
//! The volume ratio `vol Qˡ / vol Tˡ` is exact in 2-D (polygon areas) and otherwise a
//! Monte-Carlo estimate: uniform samples in the bounding box of `Tˡ` from a generator
//! seeded by `l`, `ratio = #(in Qˡ) / #(in Tˡ)` ([`VolumeEstimate`]).

use crate::{EngineError, Result};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use stmpc_geometry::dd::HullGrowth;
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
}

/// The inner set of one step and what it took.
pub(super) struct Approximated {
    pub(super) set: HPolytope,
    pub(super) vertices: Vec<Vec<f64>>,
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
    budget: usize,
    samples: usize,
    tol: &Tolerance,
    stop: &mut dyn FnMut(usize) -> bool,
) -> Result<Approximated> {
    let n = exact.dim();
    let start = DdPolytope::from_hpolytope(prev, tol)?;
    let k = start.n_vertices().max(1) as f64;
    let center: Vec<f64> = (0..n)
        .map(|j| {
            (0..start.n_vertices())
                .map(|v| start.vertex(v)[j])
                .sum::<f64>()
                / k
        })
        .collect();
    let scale = exact.scale();
    // gains below this are not worth a facet (and would leave features below the
    // tolerance, which the next step's double description cannot resolve)
    let min_gain = 1e-6 * scale;
    let mut added = 0;
    let (hull, growth) =
        start.grown_hull(&center, exact_vertices, budget, min_gain, 8, &mut |a| {
            added = a;
            stop(a)
        })?;
    let stopped = growth == HullGrowth::Stopped;
    let e = stmpc_geometry::ops::vertices::enumerate(&hull.to_hpolytope(), tol)?;
    let (set, vertices) = (e.facets, e.vertices);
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
    let grew = vertices.iter().any(|v| prev.max_violation(v) > min_gain);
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
    };
    Ok(Approximated {
        set,
        vertices,
        record,
        added: if grew { added.max(1) } else { 0 },
        stopped,
    })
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
    p.row(i).iter().zip(x).map(|(a, v)| a * v).sum::<f64>() - p.b()[i]
}
