//! The fast path of the certificate ([`super::Method::Fast`]).
//!
//! The reference path solves one LP per support value and a general LP (Clarabel) per
//! vertex. Here:
//!
//! * every set's vertices are enumerated once ([`enumerate_fine`], in parallel over the
//!   sets), and the support of a set along a row is the largest value over its
//!   vertices: `Tˡ ⊆ X`, the nesting `Tˡ⁻¹ ⊆ Tˡ`, the fixed point and the terminal
//!   checks read the same vertices the `Pre` check needs anyway. By convexity this is
//!   the LP's value whenever the enumeration is complete, which the `Pre` check already
//!   relies on;
//! * `T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹` is bounded from above row by row: a row `aᵢ` of `Tˡ⁻¹` that is
//!   also a row `aᵢ·x ≤ b̃ᵢ` of `T̃ˡ⁻¹` (the row-wise Pontryagin difference keeps every
//!   row) has `h_{T̃}(aᵢ) ≤ b̃ᵢ` (the dual certificate `λ = eᵢ`), so the margin
//!   `b̃ᵢ + h_D(aᵢ) − bᵢ` bounds the true one from above; other rows take an LP;
//! * the `Pre` check at a vertex `v` finds an input with a small solver — Seidel's
//!   incremental algorithm on the 2-variable LP in `(u, s)` for `m = 1`, the crate's
//!   dense simplex for `m ≥ 2` — and then **evaluates** the slack of `A v + B u` in
//!   `T̃ˡ⁻¹` at that input directly. A witness proves a lower bound on the slack
//!   whatever solver found it, so a pass never rests on the solver's optimality; a
//!   vertex whose witness does not pass (or whose input is outside `U`) is decided by
//!   the reference LP.
//!
//! The passes over every vertex and every row (`Tˡ ⊆ X`, the nesting, the vertex
//! residual, the fixed point, and the `Pre` witness's slack) are the hand-written scans
//! of module `kernel` in 2, 3 and 4 dimensions: the same terms and results as the
//! library loops, which the other dimensions use.
//!
//! Every set is checked in parallel, and the vertices of a set in parallel within it.

use super::{kernel, SetChecks};
use crate::family::Family;
use crate::system::LtiSystem;
use crate::Result;
use rayon::prelude::*;
use stmpc_geometry::lp::{maximize, DenseRows, LpBackend, LpStatus};
use stmpc_geometry::ops::vertices::vertices_fine_as_given;
use stmpc_geometry::{HPolytope, Support, Tolerance};

/// `max_v a·v` over `vertices` (`−∞` for none).
pub(super) fn vertex_support(vertices: &[Vec<f64>], a: &[f64]) -> f64 {
    vertices
        .iter()
        .map(|v| dot(a, v))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// `maxᵢ (h(aᵢ) − bᵢ)` over the rows of `outer`, with `h` the support of the set whose
/// vertices are given: the containment margin of that set in `outer`.
pub(super) fn vertex_margin(vertices: &[Vec<f64>], outer: &HPolytope) -> f64 {
    vertices
        .iter()
        .map(|v| outer.max_violation(v))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// `max_v aᵢ·v` over `vertices` for every row `aᵢ` of `rows`. In 2-D, with the vertices
/// counter-clockwise (as [`vertices_fine_as_given`] gives them), by one walk around the
/// polygon with the rows taken by angle (`O(V + F log F)` instead of `O(V·F)` when the
/// rows' directions are dense, as a family's are): as the direction turns
/// counter-clockwise, so does the vertex that maximises it.
pub(super) fn supports(vertices: &[Vec<f64>], rows: &HPolytope) -> Vec<f64> {
    let k = vertices.len();
    if rows.dim() != 2 || k < 3 {
        return rows
            .halfspaces()
            .map(|(a, _)| vertex_support(vertices, a))
            .collect();
    }
    let mut order: Vec<(f64, usize)> = rows
        .halfspaces()
        .enumerate()
        .map(|(i, (a, _))| (a[1].atan2(a[0]), i))
        .collect();
    order.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out = vec![f64::NEG_INFINITY; rows.n_rows()];
    let mut last: Option<(f64, usize)> = None;
    for (angle, i) in order {
        let a = rows.row(i);
        let value = |j: usize| dot(a, &vertices[j % k]);
        let mut at = match last {
            // from the previous direction's vertex, a turn of less than a half-turn
            // (a quarter here, against rounding) makes `a·v` rise monotonically up to
            // the maximum along the way counter-clockwise
            Some((before, j)) if angle - before <= std::f64::consts::FRAC_PI_2 => j,
            // the first direction, or after a wide turn: a full scan
            _ => (0..k)
                .max_by(|&p, &q| value(p).total_cmp(&value(q)))
                .unwrap_or(0),
        };
        // forwards while the next vertex is higher (at most one lap)
        for _ in 0..k {
            if value(at + 1) > value(at) {
                at = (at + 1) % k;
            } else {
                break;
            }
        }
        out[i] = value(at);
        last = Some((angle, at));
    }
    out
}

use stmpc_geometry::dot_product as dot;

/// The containment margin of `conv(points) ⊕ D` in `outer` (`D` omitted: of the points
/// alone).
pub(super) fn image_margin<D: Support + ?Sized>(
    points: &[Vec<f64>],
    d: Option<&D>,
    outer: &HPolytope,
) -> Result<f64> {
    let mut worst = f64::NEG_INFINITY;
    for (a, b) in outer.halfspaces() {
        let h = vertex_support(points, a) + d.map_or(Ok(0.0), |d| d.support_value(a))?;
        worst = worst.max(h - b);
    }
    Ok(worst)
}

/// The margin of `T̃ ⊕ D ⊆ T` by the upper bound of the module docs; the rows of `T`
/// that are not rows of `T̃`, or whose bound exceeds `tolerance`, take the support of
/// `T̃` from its vertices (enumerated once, when the first such row is met).
pub(super) fn robust_margin<D: Support + ?Sized>(
    targets: &HPolytope,
    d: &D,
    t: &HPolytope,
    tolerance: f64,
    tol: &Tolerance,
) -> Result<f64> {
    // the rows of T̃ sorted by a digest of their bits, equal digests by offset: of the
    // rows equal to a row of T, the first found has the smallest offset
    let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    let mut order: Vec<(u64, usize)> = (0..targets.n_rows())
        .map(|i| (bits_digest(targets.row(i)), i))
        .collect();
    order.sort_unstable_by(|x, y| {
        x.0.cmp(&y.0)
            .then(targets.b()[x.1].total_cmp(&targets.b()[y.1]))
    });
    let tightest = |a: &[f64]| -> Option<f64> {
        let key = bits_digest(a);
        let at = order.partition_point(|x| x.0 < key);
        order[at..]
            .iter()
            .take_while(|x| x.0 == key)
            .find(|x| same(targets.row(x.1), a))
            .map(|x| targets.b()[x.1])
    };
    let mut vertex_supports: Option<Vec<f64>> = None;
    let mut worst = f64::NEG_INFINITY;
    for (i, (a, b)) in t.halfspaces().enumerate() {
        let hd = d.support_value(a)?;
        let bound = tightest(a).map(|bt| bt + hd - b);
        let margin = match bound {
            // the bound decides a pass; a row beyond the tolerance (a row of T̃ that
            // other rows make redundant) takes the support itself, so that the verdict
            // is the reference's
            Some(m) if m <= tolerance => m,
            _ => {
                if vertex_supports.is_none() {
                    vertex_supports = Some(supports(&vertices_fine_as_given(targets, tol)?, t));
                }
                vertex_supports.as_ref().map_or(f64::INFINITY, |h| h[i]) + hd - b
            }
        };
        worst = worst.max(margin);
    }
    Ok(worst)
}

/// A digest of the bits of `a` (FNV-1a over the words): equal rows have equal digests.
fn bits_digest(a: &[f64]) -> u64 {
    a.iter().fold(0xcbf2_9ce4_8422_2325, |h, x| {
        (h ^ x.to_bits()).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The `Pre` problem of one set: `max_{u ∈ U} min(cap, minᵢ (gᵢ − hᵢ·(A v + B u)))` over
/// the rows `hᵢ·x ≤ gᵢ` of the target, with `hᵢA` and `hᵢB` computed once per set.
pub(super) struct PreProblem<'a> {
    sys: &'a LtiSystem,
    target: &'a HPolytope,
    /// `hᵢ A`, row-major `rows × n`.
    ha: Vec<f64>,
    /// `hᵢ B`, row-major `rows × m`.
    hb: Vec<f64>,
    /// `U` as an interval, for `m = 1`.
    interval: Option<(f64, f64)>,
    cap: f64,
    input_tolerance: f64,
    tol: Tolerance,
}

impl<'a> PreProblem<'a> {
    pub(super) fn new(
        sys: &'a LtiSystem,
        target: &'a HPolytope,
        cap: f64,
        input_tolerance: f64,
        tol: &Tolerance,
    ) -> Self {
        let (n, m) = (sys.n(), sys.m());
        let (a, b) = (sys.a(), sys.b());
        let mut ha = Vec::with_capacity(target.n_rows() * n);
        let mut hb = Vec::with_capacity(target.n_rows() * m);
        for (h, _) in target.halfspaces() {
            for j in 0..n {
                ha.push((0..n).map(|i| h[i] * a[(i, j)]).sum());
            }
            for j in 0..m {
                hb.push((0..n).map(|i| h[i] * b[(i, j)]).sum());
            }
        }
        let interval = (m == 1).then(|| u_interval(sys.u_set())).flatten();
        PreProblem {
            sys,
            target,
            ha,
            hb,
            interval,
            cap,
            input_tolerance,
            tol: *tol,
        }
    }

    /// `gᵢ − hᵢ A v` for every row, into `out`.
    fn offsets_into(&self, v: &[f64], out: &mut Vec<f64>) {
        let n = self.sys.n();
        out.clear();
        out.extend(
            self.target
                .b()
                .iter()
                .zip(self.ha.chunks_exact(n))
                .map(|(g, ha)| g - dot(ha, v)),
        );
    }

    /// The slack of `A v + B u` in the target (capped), evaluated directly: the witness.
    fn slack_at(&self, g: &[f64], u: &[f64]) -> f64 {
        let m = self.sys.m();
        g.iter()
            .enumerate()
            .map(|(i, gi)| gi - dot(&self.hb[i * m..(i + 1) * m], u))
            .fold(self.cap, f64::min)
    }

    /// An input for vertex `v`: the small solver's, or the reference LP's when the small
    /// solver's misses `state_tolerance` or leaves `U` (`None`: neither found one).
    pub(super) fn witness(
        &self,
        g: &mut Vec<f64>,
        v: &[f64],
        state_tolerance: f64,
    ) -> Option<Vec<f64>> {
        self.offsets_into(v, g);
        let g = g.as_slice();
        let found = match self.interval {
            Some((lo, hi)) => Some(vec![seidel_2d(g, &self.hb, lo, hi, self.cap)]),
            None => self.simplex_input(g),
        };
        if let Some(u) = found {
            let inside_u = self.sys.u_set().max_violation(&u) <= self.input_tolerance;
            if inside_u && -self.slack_at(g, &u) <= state_tolerance {
                return Some(u);
            }
        }
        super::best_input(self.sys, self.target, v, self.cap, &self.tol)
            .ok()
            .flatten()
    }

    /// The `Pre` margin `−s` of vertex `v`: from a witness input when it passes, else
    /// from the reference LP.
    /// `warm` carries rows from one vertex to the next (m = 1, [`Warm`]).
    pub(super) fn margin(
        &self,
        g: &mut Vec<f64>,
        warm: &mut Warm,
        v: &[f64],
        state_tolerance: f64,
    ) -> Result<f64> {
        if let Some((lo, hi)) = self.interval {
            if let Some(m) = self.warm_margin(v, warm, (lo, hi), state_tolerance) {
                return Ok(m);
            }
        }
        self.offsets_into(v, g);
        let g = g.as_slice();
        let passes = |u: &[f64]| {
            let inside_u = self.sys.u_set().max_violation(u) <= self.input_tolerance;
            let m = -self.slack_at(g, u);
            (inside_u && m <= state_tolerance).then_some(m)
        };
        let witnessed = match self.interval {
            Some((lo, hi)) => passes(&[seidel_2d_warm(
                g,
                &self.hb,
                lo,
                hi,
                self.cap,
                &mut warm.active,
            )]),
            None => self.simplex_input(g).and_then(|u| passes(&u)),
        };
        if let Some(m) = witnessed {
            return Ok(m);
        }
        Ok(-super::best_slack(
            self.sys,
            self.target,
            v,
            self.cap,
            &self.tol,
        )?)
    }

    /// The `Pre` margin of vertex `v` (`m = 1`, `U = [lo, hi]`) by a few passes over the
    /// rows, from the rows of `warm` (the previous vertex's active rows): `u` is the
    /// optimum of the LP restricted to a few rows ([`seidel_2d_warm`] on them), with value
    /// `s*`. A row of `warm`'s candidates ([`Warm::candidates`]) with a slack below `s*`
    /// at `u` joins the relaxation at once; otherwise one pass evaluates the slack `s` of
    /// `A v + B u` in every row. A relaxation's optimum is at least the LP's, so `s ≥ s*`
    /// makes `u` optimal, and `s` is the witness's slack as the full solve evaluates it
    /// (same products, same order); otherwise the row of the smallest slack joins the
    /// relaxation and the pass is repeated, [`WARM_ROUNDS`] rows at most. `warm` is left
    /// with the active rows, and remembers them and the rows that joined. `None` (the
    /// full solve decides) when the rounds run out, or `u` leaves `U` or misses
    /// `state_tolerance`.
    fn warm_margin(
        &self,
        v: &[f64],
        warm: &mut Warm,
        (lo, hi): (f64, f64),
        state_tolerance: f64,
    ) -> Option<f64> {
        let (n, b) = (self.sys.n(), self.target.b());
        let offset = |i: usize| b[i] - dot(&self.ha[i * n..(i + 1) * n], v);
        let mut rows = [usize::MAX; WARM_ROUNDS + 2];
        let (mut g, mut c) = ([0.0; WARM_ROUNDS + 2], [0.0; WARM_ROUNDS + 2]);
        let mut k = 0;
        for &i in warm.active.iter().filter(|&&i| i < b.len()) {
            if !rows[..k].contains(&i) {
                (rows[k], g[k], c[k]) = (i, offset(i), self.hb[i]);
                k += 1;
            }
        }
        for _ in 0..=WARM_ROUNDS {
            let mut active = [usize::MAX; 2];
            let u = seidel_2d_warm(&g[..k], &c[..k], lo, hi, self.cap, &mut active);
            let relaxed = g[..k]
                .iter()
                .zip(&c[..k])
                .map(|(g, c)| g - c * u)
                .fold(self.cap, f64::min);
            // the candidate most violated at u, if any, joins without a pass
            let recent = warm
                .candidates()
                .iter()
                .filter(|&&i| i < b.len() && !rows[..k].contains(&i))
                .map(|&i| (offset(i) - self.hb[i] * u, i))
                .filter(|&(t, _)| t < relaxed)
                .min_by(|x, y| x.0.total_cmp(&y.0));
            let joining = match recent {
                Some((_, i)) => i,
                None => {
                    let slack = self.pass(v, u);
                    if slack >= relaxed {
                        warm.active = active.map(|j| rows.get(j).copied().unwrap_or(usize::MAX));
                        warm.active.into_iter().for_each(|i| warm.remember(i));
                        let inside_u = self.sys.u_set().max_violation(&[u]) <= self.input_tolerance;
                        return (inside_u && -slack <= state_tolerance).then_some(-slack);
                    }
                    let lowest = self.first_row(v, u, slack);
                    warm.remember(lowest);
                    lowest
                }
            };
            if k == rows.len() || rows[..k].contains(&joining) {
                return None;
            }
            (rows[k], g[k], c[k]) = (joining, offset(joining), self.hb[joining]);
            k += 1;
        }
        None
    }

    /// `min(cap, minᵢ ((gᵢ − hᵢA·v) − hᵢB·u))` over the target's rows (`m = 1`): the
    /// hand-written [`kernel`] scan in 2, 3 and 4 dimensions, the library loop
    /// ([`PreProblem::library_pass`]) in others (the same terms, the same result).
    fn pass(&self, v: &[f64], u: f64) -> f64 {
        kernel::slack_pass(&self.ha, &self.hb, self.target.b(), (v, u), self.cap)
            .unwrap_or_else(|| self.library_pass(v, u).0)
    }

    /// The first row whose term of [`PreProblem::pass`] is `slack` when `slack` is below
    /// the cap (`usize::MAX` otherwise): the library loop's row of the smallest slack.
    fn first_row(&self, v: &[f64], u: f64, slack: f64) -> usize {
        if slack >= self.cap || slack.is_nan() {
            return usize::MAX;
        }
        kernel::slack_first(&self.ha, &self.hb, self.target.b(), (v, u), slack)
            .map_or_else(|| self.library_pass(v, u).1, |i| i.unwrap_or(usize::MAX))
    }

    /// The smallest slack of [`PreProblem::pass`] and the first row attaining it
    /// (`usize::MAX` when no row is below the cap), by every row in order.
    fn library_pass(&self, v: &[f64], u: f64) -> (f64, usize) {
        let (n, b) = (self.sys.n(), self.target.b());
        let (mut slack, mut lowest) = (self.cap, usize::MAX);
        for (i, ((gi, ha), hb)) in b
            .iter()
            .zip(self.ha.chunks_exact(n))
            .zip(&self.hb)
            .enumerate()
        {
            let t = (gi - dot(ha, v)) - hb * u;
            if t < slack {
                (slack, lowest) = (t, i);
            }
        }
        (slack, lowest)
    }

    /// An input by the crate's dense simplex on the LP in `(u, s)`.
    fn simplex_input(&self, g: &[f64]) -> Option<Vec<f64>> {
        let m = self.sys.m();
        let mut rows = DenseRows::new(m + 1);
        let mut r = vec![0.0; m + 1];
        for (i, gi) in g.iter().enumerate() {
            r[..m].copy_from_slice(&self.hb[i * m..(i + 1) * m]);
            r[m] = 1.0;
            rows.push(&r, *gi);
        }
        for (f, gu) in self.sys.u_set().halfspaces() {
            r[..m].copy_from_slice(f);
            r[m] = 0.0;
            rows.push(&r, gu);
        }
        r.iter_mut().for_each(|x| *x = 0.0);
        r[m] = 1.0;
        rows.push(&r, self.cap);
        let mut c = vec![0.0; m + 1];
        c[m] = 1.0;
        let s = maximize(&rows, &c, LpBackend::Simplex, &self.tol).ok()?;
        (s.status == LpStatus::Optimal).then(|| s.x[..m].to_vec())
    }
}

/// The rows [`PreProblem::warm_margin`] adds to its relaxation before it hands a vertex
/// to the full solve.
const WARM_ROUNDS: usize = 4;

/// The rows a [`Warm`] remembers.
const RECENT: usize = 8;

/// What [`PreProblem::margin`] carries from one vertex to the next (`m = 1`): Seidel's
/// active rows at the last optimum, and the last [`RECENT`] distinct rows that were
/// active or joined a relaxation, which [`PreProblem::warm_margin`] tries (with the
/// active rows' neighbours, [`Warm::candidates`]) before a pass over every row:
/// neighbouring vertices reach their targets at neighbouring rows.
#[derive(Debug, Clone)]
pub(super) struct Warm {
    active: [usize; 2],
    recent: [usize; RECENT],
    next: usize,
}

impl Default for Warm {
    fn default() -> Self {
        Warm {
            active: [usize::MAX; 2],
            recent: [usize::MAX; RECENT],
            next: 0,
        }
    }
}

impl Warm {
    /// The rows tried before a pass: the recent ones, and the neighbours (by index) of
    /// the active ones, since a target's rows come in the geometric order of its
    /// construction (by angle in 2-D); indices past the rows are skipped by the caller.
    fn candidates(&self) -> [usize; RECENT + 4] {
        let mut out = [usize::MAX; RECENT + 4];
        out[..RECENT].copy_from_slice(&self.recent);
        for (k, &a) in self
            .active
            .iter()
            .enumerate()
            .filter(|(_, &a)| a != usize::MAX)
        {
            out[RECENT + 2 * k] = a.wrapping_sub(1);
            out[RECENT + 2 * k + 1] = a + 1;
        }
        out
    }

    /// Remembers row `i` (`usize::MAX`: none) in place of the oldest.
    fn remember(&mut self, i: usize) {
        if i != usize::MAX && !self.recent.contains(&i) {
            self.recent[self.next] = i;
            self.next = (self.next + 1) % RECENT;
        }
    }
}

/// `U ⊂ ℝ` as `[lo, hi]` from its rows `f·u ≤ g` (`None` when empty or unbounded).
fn u_interval(u: &HPolytope) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (f, g) in u.halfspaces() {
        let f = f[0];
        if f > 0.0 {
            hi = hi.min(g / f);
        } else if f < 0.0 {
            lo = lo.max(g / f);
        } else if g < 0.0 {
            return None;
        }
    }
    (lo.is_finite() && hi.is_finite() && lo <= hi).then_some((lo, hi))
}

/// `argmax_{u ∈ [lo, hi]} min(cap, minᵢ (gᵢ − cᵢ u))`: Seidel's incremental algorithm on
/// the LP `max s s.t. s + cᵢ u ≤ gᵢ, s ≤ cap, lo ≤ u ≤ hi` (two variables; `s` needs no
/// lower bound, so every restriction to a constraint's line is feasible), ties broken
/// towards the largest `u`. The rows are
/// taken in a fixed scrambled order (expected linear time for inputs without an
/// adversarial order; quadratic at worst, which bounds it). Only the input is
/// returned: the caller evaluates the slack at it.
fn seidel_2d(g: &[f64], c: &[f64], lo: f64, hi: f64, cap: f64) -> f64 {
    seidel_2d_warm(g, c, lo, hi, cap, &mut [usize::MAX; 2])
}

/// [`seidel_2d`] taking the rows `warm` first (indices past the rows are skipped) and
/// leaving in it the two rows that define the optimum (`usize::MAX` for a bound of `u`
/// or the cap). Started from the rows active at a neighbouring problem's optimum (the
/// previous vertex of a polygon), the optimum is usually found at once and every other
/// row is one comparison. Any `warm` gives the same optimum.
fn seidel_2d_warm(g: &[f64], c: &[f64], lo: f64, hi: f64, cap: f64, warm: &mut [usize; 2]) -> f64 {
    let k = g.len();
    // the lexicographic optimum (largest s, then largest u: unique, as Seidel's lemma
    // needs) of the rows added so far; with only s ≤ cap that is (hi, cap)
    let (mut u, mut s) = (hi, cap);
    let stride = scramble_stride(k);
    let first = *warm;
    // the visiting order: the warm rows, then `0, stride, 2·stride, …` modulo `k`
    let order = Order { first, stride, k };
    let mut active = [usize::MAX; 2];
    for (t, i) in order.iter().enumerate() {
        if i >= k || s + c[i] * u <= g[i] {
            continue;
        }
        // the new optimum lies on s = gᵢ − cᵢ u: maximise gᵢ − cᵢ u over u in
        // [lo, hi] and the earlier rows j: (cⱼ − cᵢ) u ≤ gⱼ − gᵢ, and s ≤ cap
        let (mut a, mut b) = (lo, hi);
        let (mut ja, mut jb) = (usize::MAX, usize::MAX);
        let mut narrow = |coef: f64, rhs: f64, j: usize| {
            if coef > 0.0 {
                if rhs / coef < b {
                    (b, jb) = (rhs / coef, j);
                }
            } else if coef < 0.0 && rhs / coef > a {
                (a, ja) = (rhs / coef, j);
            }
        };
        narrow(-c[i], cap - g[i], usize::MAX);
        for j in order.iter().take(t) {
            if j < k {
                narrow(c[j] - c[i], g[j] - g[i], j);
            }
        }
        if a > b {
            // empty only by rounding: the rows meet at one point
            let mid = 0.5 * (a + b);
            (a, b) = (mid, mid);
        }
        (u, active) = if c[i] > 0.0 {
            (a, [i, ja])
        } else {
            (b, [i, jb])
        };
        s = g[i] - c[i] * u;
    }
    *warm = active;
    u.clamp(lo, hi)
}

/// Seidel's visiting order of `k` rows: the two rows `first` (indices past the rows are
/// skipped by the caller), then `0, stride, 2·stride, …` modulo `k`, each row once
/// (`stride` coprime with `k`), `k + 2` entries in all.
#[derive(Clone, Copy)]
struct Order {
    first: [usize; 2],
    stride: usize,
    k: usize,
}

impl Order {
    fn iter(self) -> impl Iterator<Item = usize> {
        let (stride, k) = (self.stride, self.k);
        let scrambled = std::iter::successors((k > 0).then_some(0usize), move |&j| {
            let next = j + stride;
            Some(if next >= k { next - k } else { next })
        })
        .take(k);
        self.first.into_iter().chain(scrambled)
    }
}

/// A stride coprime with `k` near `k·0.618`, for a scrambled visiting order.
fn scramble_stride(k: usize) -> usize {
    if k <= 2 {
        return 1;
    }
    let mut s = ((k as f64) * 0.618_033_988_75) as usize | 1;
    while gcd(s, k) != 1 {
        s += 1;
    }
    s
}

fn gcd(mut a: usize, mut b: usize) -> usize {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// What the checks of one set compare with: `ε_X`, `ε_U`, and the cap `σ_X` on the
/// slack of the `Pre` problem.
#[derive(Debug, Clone, Copy)]
pub(super) struct Bounds {
    pub(super) state_tolerance: f64,
    pub(super) input_tolerance: f64,
    pub(super) cap: f64,
}

/// The checks of `Tˡ` (`l ≥ 1`) of `family` on the fast path, from the vertices of `Tˡ`
/// and `Tˡ⁻¹`.
pub(super) fn check_set(
    sys: &LtiSystem,
    family: &Family,
    l: usize,
    (vertices, prev_vertices): (&[Vec<f64>], &[Vec<f64>]),
    bounds: Bounds,
    tol: &Tolerance,
) -> Result<SetChecks> {
    let Bounds {
        state_tolerance,
        input_tolerance,
        cap,
    } = bounds;
    let (t, prev, targets) = (&family.sets[l], &family.sets[l - 1], &family.targets[l - 1]);
    let state = kernel::margin(vertices, sys.x_set());
    let nesting = kernel::margin(prev_vertices, t);
    let robust = robust_margin(targets, sys.disturbance(), prev, state_tolerance, tol)?;
    let problem = PreProblem::new(sys, targets, cap, input_tolerance, tol);
    let margins: Vec<Result<f64>> = vertices
        .par_iter()
        .map_init(
            || (Vec::new(), Warm::default()),
            |(g, warm), v| problem.margin(g, warm, v, state_tolerance),
        )
        .collect();
    let mut pre = (f64::NEG_INFINITY, 0usize);
    for (i, m) in margins.into_iter().enumerate() {
        let m = m?;
        if m > pre.0 || m.is_nan() {
            pre = (m, i);
        }
    }
    Ok(SetChecks {
        state,
        nesting: Some(nesting),
        robust: Some(robust),
        pre: Some((pre.0, vertices.get(pre.1).cloned().unwrap_or_default())),
        residual: kernel::margin(vertices, t),
        vertices: vertices.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// `min(cap, minᵢ (gᵢ − cᵢ u))`.
    fn value(g: &[f64], c: &[f64], cap: f64, u: f64) -> f64 {
        g.iter().zip(c).map(|(g, c)| g - c * u).fold(cap, f64::min)
    }

    /// Seidel's input, cold and warm-started, reaches the optimum of the 2-variable LP
    /// solved by the crate's simplex, on random instances with slopes of both signs, zero slopes, parallel
    /// rows and a binding cap.
    #[test]
    fn seidel_reaches_the_lp_optimum() {
        let mut rng = StdRng::seed_from_u64(7);
        for case in 0..2000 {
            let k = 1 + case % 40;
            let mut g: Vec<f64> = (0..k).map(|_| 4.0 * rng.random::<f64>() - 1.0).collect();
            let mut c: Vec<f64> = (0..k)
                .map(|i| match i % 7 {
                    0 => 0.0,
                    _ => 6.0 * rng.random::<f64>() - 3.0,
                })
                .collect();
            if case % 5 == 0 && k > 1 {
                // a parallel pair
                c[1] = c[0];
                g[1] = g[0] + 0.5;
            }
            let (lo, hi) = (-1.0 - rng.random::<f64>(), 1.0 + rng.random::<f64>());
            let cap = if case % 3 == 0 { 0.5 } else { 100.0 };
            let u = seidel_2d(&g, &c, lo, hi, cap);
            assert!((lo..=hi).contains(&u));
            let mut rows = DenseRows::new(2);
            for (gi, ci) in g.iter().zip(&c) {
                rows.push(&[*ci, 1.0], *gi);
            }
            rows.push(&[1.0, 0.0], hi);
            rows.push(&[-1.0, 0.0], -lo);
            rows.push(&[0.0, 1.0], cap);
            let s = maximize(&rows, &[0.0, 1.0], LpBackend::Simplex, &Tolerance::DEFAULT).unwrap();
            assert_eq!(s.status, LpStatus::Optimal);
            let got = value(&g, &c, cap, u);
            assert!(
                (got - s.value).abs() <= 1e-9 * (1.0 + s.value.abs()),
                "case {case}: Seidel {got}, LP {}",
                s.value
            );
            // started from any rows (in range or not), the same optimum
            let mut warm = [rng.random_range(0..k + 2), rng.random_range(0..k + 2)];
            let warm_u = seidel_2d_warm(&g, &c, lo, hi, cap, &mut warm);
            let warm_got = value(&g, &c, cap, warm_u);
            assert!(
                (warm_got - s.value).abs() <= 1e-9 * (1.0 + s.value.abs()),
                "case {case}: warm Seidel {warm_got}, LP {}",
                s.value
            );
            // and from the rows it leaves, at once
            let again = seidel_2d_warm(&g, &c, lo, hi, cap, &mut warm);
            assert!((value(&g, &c, cap, again) - s.value).abs() <= 1e-9 * (1.0 + s.value.abs()));
        }
    }

    /// The walk around a polygon gives every row's support as the scan over all
    /// vertices does, on random polygons (hulls of random points) and random rows.
    #[test]
    fn the_polygon_walk_gives_the_vertex_supports() {
        let mut rng = StdRng::seed_from_u64(11);
        let tol = Tolerance::DEFAULT;
        for case in 0..300 {
            let k = 3 + case % 60;
            // a random polygon: k random half-planes around the origin
            let rows: Vec<Vec<f64>> = (0..k)
                .map(|_| {
                    let t = std::f64::consts::TAU * rng.random::<f64>();
                    vec![t.cos(), t.sin()]
                })
                .chain([
                    vec![1.0, 0.0],
                    vec![-1.0, 0.0],
                    vec![0.0, 1.0],
                    vec![0.0, -1.0],
                ])
                .collect();
            let b: Vec<f64> = rows.iter().map(|_| 0.5 + rng.random::<f64>()).collect();
            let p = HPolytope::from_halfspaces(&rows, &b).unwrap();
            let vertices = vertices_fine_as_given(&p, &tol).unwrap();
            let q: Vec<Vec<f64>> = (0..1 + case % 40)
                .map(|_| {
                    let t = std::f64::consts::TAU * rng.random::<f64>();
                    vec![t.cos(), t.sin()]
                })
                .collect();
            let q = HPolytope::from_halfspaces(&q, &vec![1.0; q.len()]).unwrap();
            let walked = supports(&vertices, &q);
            for (i, (a, _)) in q.halfspaces().enumerate() {
                let scan = vertex_support(&vertices, a);
                assert!(
                    (walked[i] - scan).abs() <= 1e-12,
                    "case {case} row {i}: {} vs {scan}; {vertices:?} {:?} {walked:?}",
                    walked[i],
                    q.rows()
                );
            }
        }
    }

    /// The warm relaxation's margin is the full solve's (Seidel on every row, slack
    /// evaluated at its input) on random 2-D and 3-D systems, targets and points visited
    /// in a random order, and it takes most points.
    #[test]
    fn the_warm_relaxation_reaches_the_full_solve() {
        use crate::disturbance::Disturbance;
        use faer::Mat;
        let mut rng = StdRng::seed_from_u64(17);
        let tol = Tolerance::DEFAULT;
        let (mut taken, mut points) = (0, 0);
        for case in 0..60 {
            let n = 2 + case % 2;
            let a = Mat::from_fn(n, n, |i, j| {
                if i == j {
                    1.0
                } else {
                    0.1 * (i + 2 * j) as f64
                }
            });
            let bv: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let b = Mat::from_fn(n, 1, |i, _| bv[i]);
            let big = HPolytope::from_box(&vec![-100.0; n], &vec![100.0; n]).unwrap();
            let u = HPolytope::from_box(&[-1.0], &[1.0]).unwrap();
            let d = Disturbance::Box(
                stmpc_geometry::AxisBox::new(&vec![0.0; n], &vec![0.0; n]).unwrap(),
            );
            let sys = LtiSystem::new(a, b, big, u, d).unwrap();
            let k = 3 + case % 50;
            let rows: Vec<Vec<f64>> = (0..k)
                .map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect())
                .collect();
            let offsets: Vec<f64> = (0..k).map(|_| rng.random_range(0.2..2.0)).collect();
            let Ok(target) = HPolytope::from_halfspaces(&rows, &offsets) else {
                continue;
            };
            let problem = PreProblem::new(&sys, &target, 100.0, 1e-9, &tol);
            let (lo, hi) = problem.interval.unwrap();
            let mut warm = Warm::default();
            let mut g = Vec::new();
            for _ in 0..40 {
                let v: Vec<f64> = (0..n).map(|_| rng.random_range(-1.5..1.5)).collect();
                problem.offsets_into(&v, &mut g);
                let full = -problem.slack_at(&g, &[seidel_2d(&g, &problem.hb, lo, hi, 100.0)]);
                points += 1;
                if let Some(m) = problem.warm_margin(&v, &mut warm, (lo, hi), f64::INFINITY) {
                    taken += 1;
                    assert!(
                        (m - full).abs() <= 1e-9 * (1.0 + full.abs()),
                        "case {case}: warm {m}, full {full}"
                    );
                }
            }
        }
        assert!(
            2 * taken > points,
            "the warm relaxation took {taken} of {points}"
        );
    }

    #[test]
    fn an_interval_of_inputs_from_its_rows() {
        let u = HPolytope::from_halfspaces(&[vec![2.0], vec![-1.0]], &[4.0, 1.0]).unwrap();
        assert_eq!(u_interval(&u), Some((-1.0, 2.0)));
        let empty = HPolytope::from_halfspaces(&[vec![1.0], vec![-1.0]], &[-1.0, -1.0]);
        if let Ok(e) = empty {
            assert_eq!(u_interval(&e), None);
        }
    }
}
