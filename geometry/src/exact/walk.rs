//! [`vertices_exact`]: every vertex of an [`ExactPolytope`], from seeds and a walk along
//! its edges (the argument for completeness is in the [module docs](super)).

use super::echelon::Echelon;
use super::edges::{rays, Ray};
use super::phase_one::{first_vertex, solve};
use super::point::ExactPoint;
use super::polytope::{ExactPolytope, Location, Slacks};
use super::ratio::{ratio_test, Direction, Step};
use crate::error::{check_dim, check_finite_vec};
use crate::{Deadline, GeometryError, Result};
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::Zero;
use rayon::prelude::*;
use std::collections::HashMap;

const WHAT: &str = "exact vertex enumeration";

/// Limits of [`vertices_exact`], so that it ends with an error rather than run on.
#[derive(Debug, Clone)]
pub struct ExactLimits {
    /// More vertices than this is [`GeometryError::TooLarge`] (default `1_000_000`).
    pub max_vertices: usize,
    /// More rows tight at one vertex than this is [`GeometryError::TooLarge`] (default
    /// 32): a degenerate vertex with `k` tight rows costs up to `C(k, n − 1)` kernels.
    pub max_tight_rows: usize,
    /// Checked before every vertex's walk and between seeds (default: none);
    /// [`GeometryError::Interrupted`] once passed.
    pub deadline: Deadline,
}

impl Default for ExactLimits {
    fn default() -> Self {
        ExactLimits {
            max_vertices: 1_000_000,
            max_tight_rows: 32,
            deadline: Deadline::NONE,
        }
    }
}

impl ExactLimits {
    /// Checks that both caps are at least 1.
    ///
    /// # Errors
    /// [`GeometryError::InvalidArgument`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("ExactLimits.max_vertices", self.max_vertices),
            ("ExactLimits.max_tight_rows", self.max_tight_rows),
        ] {
            if v == 0 {
                return Err(GeometryError::InvalidArgument {
                    what,
                    value: 0.0,
                    reason: "must be at least 1",
                });
            }
        }
        Ok(())
    }
}

/// How [`vertices_exact`] found its vertices.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExactStats {
    /// Seeds given.
    pub seeds: usize,
    /// Distinct vertices obtained from seeds.
    pub seed_vertices: usize,
    /// Seeds whose nearest independent rows met outside the polytope (or had rank
    /// `< n`).
    pub seeds_rejected: usize,
    /// Whether no seed gave a vertex and the first one was found from scratch.
    pub from_scratch: bool,
    /// Vertices first found by walking an edge.
    pub walked: usize,
    /// Edges walked (ratio tests): each edge once, or twice when both ends were explored
    /// in one parallel batch (so this count, alone in the result, depends on the thread
    /// count).
    pub edges: usize,
    /// Vertices with more than `n` tight rows.
    pub degenerate: usize,
}

/// The complete vertex set of an [`ExactPolytope`], exactly ([`vertices_exact`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ExactVertices {
    /// The vertices: seeds' first, then in the order the walk reached them.
    pub vertices: Vec<ExactPoint>,
    /// `tight[k]`: the rows (with `aᵢ ≠ 0`) tight at vertex `k`, exactly, sorted.
    pub tight: Vec<Vec<usize>>,
    /// How they were found.
    pub stats: ExactStats,
}

impl ExactVertices {
    /// The number of vertices.
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// Whether there are none (never, for a result of [`vertices_exact`]).
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// The nearest `f64` coordinates of every vertex.
    pub fn to_f64(&self) -> Vec<Vec<f64>> {
        self.vertices.iter().map(ExactPoint::to_f64).collect()
    }
}

/// A vertex found, with its tight rows.
pub(crate) struct Vertex {
    pub(crate) point: ExactPoint,
    pub(crate) tight: Vec<usize>,
}

/// A neighbour met on an edge: its tight rows (its key), the edge's zero set, and its
/// coordinates when it was not known when the edge was walked.
struct Discovery {
    tight: Vec<usize>,
    edge: Vec<usize>,
    point: Option<ExactPoint>,
}

/// Every vertex of the polytope `p`, exactly, proved complete by a walk along its edges.
///
/// Each seed (an approximate vertex, e.g. from [`crate::ops::vertices::enumerate`])
/// gives a candidate: the `n` rows nearest to it (by `|aᵢ·s − bᵢ| / ‖aᵢ‖`) that are
/// linearly independent, solved exactly; it is kept if it satisfies every row exactly.
/// If no seed gives a vertex, one is found from scratch by an exact simplex walk with
/// Bland's rule. From every vertex found, every edge is walked (its directions: the
/// extreme rays of the tangent cone; the next vertex: an exact ratio test behind a float
/// filter), until no edge leads to a new vertex; see the [module docs](super) for the
/// method and why it is complete. Vertices are told apart by their exact tight-row
/// sets. The vertices are explored in the order found, in batches of twice the rayon
/// thread count in parallel; the vertices, their order and their tight rows do not
/// depend on the thread count.
///
/// ```
/// use stmpc_geometry::exact::{vertices_exact, ExactLimits, ExactPolytope};
/// use stmpc_geometry::HPolytope;
/// let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
/// let p = ExactPolytope::new(&cube).unwrap();
/// // one rough seed is enough: the walk finds the rest
/// let v = vertices_exact(&p, &[vec![0.9, 1.1, -0.05]], &ExactLimits::default()).unwrap();
/// assert_eq!(v.len(), 8);
/// assert_eq!((v.stats.seed_vertices, v.stats.walked), (1, 7));
/// assert!(v.tight.iter().all(|t| t.len() == 3));
/// ```
///
/// # Errors
/// [`GeometryError::DimensionMismatch`] / [`GeometryError::NonFinite`] for a bad seed;
/// [`GeometryError::EmptySet`]; [`GeometryError::Unbounded`] with the direction of an
/// unbounded edge (or of a line); [`GeometryError::TooLarge`] for more than
/// `limits.max_vertices` vertices or more than `limits.max_tight_rows` rows tight at a
/// vertex; [`GeometryError::Interrupted`] at `limits.deadline`;
/// [`GeometryError::InvalidArgument`] for invalid limits.
pub fn vertices_exact(
    p: &ExactPolytope,
    seeds: &[Vec<f64>],
    limits: &ExactLimits,
) -> Result<ExactVertices> {
    limits.validate()?;
    for s in seeds {
        check_dim("seed length vs polytope dimension", p.dim(), s.len())?;
        check_finite_vec("seed", s)?;
    }
    let mut walk = Walk {
        p,
        limits,
        vertices: Vec::new(),
        index: HashMap::new(),
        known_edges: Vec::new(),
        stats: ExactStats {
            seeds: seeds.len(),
            ..ExactStats::default()
        },
    };
    let from_seeds: Vec<Option<Vertex>> = seeds
        .par_iter()
        .map(|s| {
            limits.deadline.check(WHAT)?;
            Ok(vertex_from_seed(p, s))
        })
        .collect::<Result<_>>()?;
    for v in from_seeds {
        match v {
            Some(v) => {
                if walk.insert(v)?.is_some() {
                    walk.stats.seed_vertices += 1;
                }
            }
            None => walk.stats.seeds_rejected += 1,
        }
    }
    if walk.vertices.is_empty() {
        let (point, tight) = first_vertex(p, &limits.deadline)?;
        walk.insert(Vertex { point, tight })?;
        walk.stats.from_scratch = true;
    }
    walk.run()?;
    let (vertices, tight) = walk
        .vertices
        .into_iter()
        .map(|v| (v.point, v.tight))
        .unzip();
    Ok(ExactVertices {
        vertices,
        tight,
        stats: walk.stats,
    })
}

/// The state of the walk.
struct Walk<'a> {
    p: &'a ExactPolytope,
    limits: &'a ExactLimits,
    vertices: Vec<Vertex>,
    /// Tight-row set → vertex index.
    index: HashMap<Vec<usize>, usize>,
    /// `known_edges[k]`: zero sets of the edges at vertex `k` walked from their other end.
    known_edges: Vec<Vec<Vec<usize>>>,
    stats: ExactStats,
}

impl Walk<'_> {
    /// Adds a vertex unless its tight set is known; returns its index if new.
    fn insert(&mut self, v: Vertex) -> Result<Option<usize>> {
        if self.index.contains_key(&v.tight) {
            return Ok(None);
        }
        if self.vertices.len() >= self.limits.max_vertices {
            return Err(GeometryError::TooLarge {
                what: "exact vertex enumeration: more vertices than ExactLimits.max_vertices",
                size: self.vertices.len() + 1,
                cap: self.limits.max_vertices,
            });
        }
        let k = self.vertices.len();
        if v.tight.len() > self.p.dim() {
            self.stats.degenerate += 1;
        }
        self.index.insert(v.tight.clone(), k);
        self.vertices.push(v);
        self.known_edges.push(Vec::new());
        Ok(Some(k))
    }

    /// The walk: explore the vertices in the order found, a batch at a time in
    /// parallel, and add what each batch found before the next one starts (so that an
    /// edge walked from one end is known at the other, unless both are in one batch).
    fn run(&mut self) -> Result<()> {
        let batch = match rayon::current_num_threads() {
            0 | 1 => 1,
            t => 2 * t,
        };
        let mut next = 0;
        while next < self.vertices.len() {
            self.limits.deadline.check(WHAT)?;
            let end = self.vertices.len().min(next + batch);
            let found: Vec<(Vec<Discovery>, usize)> = (next..end)
                .into_par_iter()
                .map(|k| self.explore(k))
                .collect::<Result<_>>()?;
            next = end;
            for (discoveries, edges) in found {
                self.stats.edges += edges;
                for d in discoveries {
                    self.merge(d, next)?;
                }
            }
        }
        Ok(())
    }

    /// Records a discovery: a new vertex, or one more known edge of a vertex not yet
    /// explored (those from `unexplored` on).
    fn merge(&mut self, d: Discovery, unexplored: usize) -> Result<()> {
        if let Some(&k) = self.index.get(&d.tight) {
            if k >= unexplored {
                self.known_edges[k].push(d.edge);
            }
            return Ok(());
        }
        let point = match d.point {
            Some(pt) => pt,
            None => solve_tight(self.p, &d.tight)?,
        };
        if let Some(k) = self.insert(Vertex {
            point,
            tight: d.tight,
        })? {
            self.known_edges[k].push(d.edge);
            self.stats.walked += 1;
        }
        Ok(())
    }

    /// Walks every edge at vertex `k` not known from its other end.
    fn explore(&self, k: usize) -> Result<(Vec<Discovery>, usize)> {
        self.limits.deadline.check(WHAT)?;
        let v = &self.vertices[k];
        let rays = rays(
            self.p,
            &v.tight,
            self.limits.max_tight_rows,
            &self.limits.deadline,
        )?;
        let rays: Vec<Ray> = rays
            .into_iter()
            .filter(|r| !self.known_edges[k].contains(&r.zero))
            .collect();
        if rays.is_empty() {
            return Ok((Vec::new(), 0));
        }
        let slacks = self.p.slacks(v.point.approx());
        let mut loose = vec![true; self.p.n_rows()];
        v.tight.iter().for_each(|&j| loose[j] = false);
        let edges = rays.len();
        let out = rays
            .into_iter()
            .map(|ray| self.walk_edge(v, ray, &loose, slacks.as_ref()))
            .collect::<Result<_>>()?;
        Ok((out, edges))
    }

    /// The vertex at the other end of the edge `ray` from `v` (`loose[j]`: row `j` is not
    /// tight at `v`).
    fn walk_edge(
        &self,
        v: &Vertex,
        ray: Ray,
        loose: &[bool],
        slacks: Option<&Slacks>,
    ) -> Result<Discovery> {
        let dir = Direction::new(ray.d);
        let Step::Blocked { rows, slack, rate } =
            ratio_test(self.p, &v.point, &dir, |j| loose[j], slacks)
        else {
            return Err(GeometryError::Unbounded {
                what: "exact polytope (an edge from a vertex is a ray)",
                direction: dir.unit_f64(),
            });
        };
        let mut tight = ray.zero.clone();
        tight.extend_from_slice(&rows);
        tight.sort_unstable();
        let point = if self.index.contains_key(&tight) {
            None
        } else if let Some(u) = step_along(&v.point, &dir.d, &slack, &rate) {
            Some(u)
        } else {
            let mut basis = ray.basis;
            basis.push(rows[0]);
            Some(solve(self.p, &basis)?)
        };
        Ok(Discovery {
            tight,
            edge: ray.zero,
            point,
        })
    }
}

/// `v + t·d` with `t = slack / (w·rate)`, as `((rate·x + slack·d) / w ; rate)` when
/// the division by `w` is exact (`None` otherwise).
///
/// At a simple vertex with Cramer coordinates (`w = ±det A_T`), the edge direction `d` is
/// a column of `± adj A_T` and `rate = aⱼ·d = ± det` of the new basis, so the division
/// is exact and the result is again the new basis' Cramer coordinates: the coordinates
/// stay as small as Cramer's rule makes them, at the cost of `2n` products instead of an
/// elimination. Elsewhere (a degenerate vertex) the caller solves the new basis.
fn step_along(v: &ExactPoint, d: &[BigInt], slack: &BigInt, rate: &BigInt) -> Option<ExactPoint> {
    let w = v.weight();
    let mut x = Vec::with_capacity(d.len());
    for (xk, dk) in v.numerators().iter().zip(d) {
        let (q, r) = (rate * xk + slack * dk).div_rem(w);
        if !r.is_zero() {
            return None;
        }
        x.push(q);
    }
    Some(ExactPoint::new_unchecked(x, rate.clone()))
}

/// The point of a tight-row set of rank `n`.
fn solve_tight(p: &ExactPolytope, tight: &[usize]) -> Result<ExactPoint> {
    let n = p.dim();
    let mut e = Echelon::new(n, n);
    let basis: Vec<usize> = tight
        .iter()
        .copied()
        .filter(|&j| e.rank() < n && e.try_add(p.row(j).a().to_vec()))
        .collect();
    solve(p, &basis)
}

/// The vertex a seed points to, if any: its nearest `n` independent rows (see
/// [`vertices_exact`]), solved exactly and checked against every row.
pub(crate) fn vertex_from_seed(p: &ExactPolytope, seed: &[f64]) -> Option<Vertex> {
    let n = p.dim();
    let mut products = Vec::new();
    p.products(seed, &mut products);
    let mut order: Vec<(f64, usize)> = (0..p.n_rows())
        .filter(|&i| !p.row(i).is_zero())
        .map(|i| {
            let r = products[i] - p.row_f64(i).1;
            (r.abs() / p.norm2(i).max(f64::MIN_POSITIVE), i)
        })
        .collect();
    // the nearest 2n rows sorted first; the rest only if those have rank < n
    let by_distance = |x: &(f64, usize), y: &(f64, usize)| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1));
    let head = order.len().min(2 * n);
    if head < order.len() {
        order.select_nth_unstable_by(head, by_distance);
    }
    order[..head].sort_unstable_by(by_distance);
    let mut e = Echelon::new(n, n);
    let mut basis: Vec<usize> = Vec::with_capacity(n);
    for pass in 0..2 {
        if pass == 1 {
            order[head..].sort_unstable_by(by_distance);
        }
        let part = if pass == 0 {
            &order[..head]
        } else {
            &order[head..]
        };
        for &(_, i) in part {
            if basis.len() < n && e.try_add(p.row(i).a().to_vec()) {
                basis.push(i);
            }
        }
        if basis.len() == n {
            break;
        }
    }
    if basis.len() < n {
        return None;
    }
    let point = solve(p, &basis).ok()?;
    basis.sort_unstable();
    match p.locate(&point, &basis) {
        Location::Inside(tight) => Some(Vertex { point, tight }),
        Location::Outside(_) => None,
    }
}
