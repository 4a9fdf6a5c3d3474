//! The exact path of the certificate ([`super::Method::Exact`]): every check decided in
//! rational arithmetic on the file's `f64` numbers as stored, with zero tolerance.
//!
//! The statement proved, for the stored system and sets taken as exact rationals:
//!
//! * `Tˡ ⊆ X` for every `l`;
//! * `Tˡ⁻¹ ⊆ Tˡ` for every `l ≥ 1` when the family is stored as nested, with its exact
//!   margin held to `ε_X`, not zero: nesting orders the on-line index and is not part of
//!   the safety statement, and the sets of a family near its fixed point touch, so that
//!   rounding decides the sign of their exact margin (`10⁻¹⁴` in the grid family);
//! * **robust one-step reachability**: for every vertex `v` of `Tˡ` (`l ≥ 1`) an input
//!   `u ∈ U` with `A v + B u ⊕ D ⊆ Tˡ⁻¹` — row by row, `aᵢ·(A v + B u) + h_D(aᵢ) ≤ bᵢ`;
//!   by convexity every `x ∈ Tˡ` then has such an input, so the index drops by one per
//!   step under every disturbance;
//! * the on-line targets are safe: `T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹`;
//! * `T⁰` is robustly invariant under `u = K (x − x_eq) + u_eq`, and those inputs lie in
//!   `U`: `A x + B u ⊕ D ⊆ T⁰` and `u ∈ U` at every vertex of `T⁰` (in the system's own
//!   coordinates, so no equilibrium residual enters).
//!
//! The vertices are exact ([`stmpc_geometry::exact::vertices_exact`]: seeded by the
//! floating-point vertices, proved complete by walking every edge); the inputs are found
//! in floating point (the fast path's solvers) and verified exactly; supports of boxes
//! and zonotopes are exact closed forms, of a polytope `D` its exact vertices. Each
//! margin is an exact rational, reported as the bracket of `f64` values around it
//! ([`ExactMargin`]). The equilibrium and the stored status are checked as on the fast
//! path (they are not part of the statement).
//!
//! A family computed exactly touches its targets, so its exact margins are zero up to
//! rounding, of either sign; a design with
//! [`FamilySettings::disturbance_margin`](crate::family::FamilySettings::disturbance_margin)
//! `δ > 0` leaves room `δ·‖aᵢ‖₁` in every row, which rounding cannot take away.

use super::fast::PreProblem;
use super::{Certificate, Check};
use crate::disturbance::Disturbance;
use crate::family::Family;
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use faer::Mat;
use num_bigint::BigInt;
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use stmpc_geometry::exact::{
    max_violation_offset_exact, rational_lower_f64, rational_upper_f64, scaled_integers,
    vertices_exact_planar, Dyadic, ExactLimits, ExactPoint, ExactPolytope,
};
use stmpc_geometry::ops::vertices::vertices_fine_as_given;
use stmpc_geometry::{HPolytope, Tolerance};

/// The largest estimated work (vertices × rows × n², the big-integer products of the
/// exact checks) that `--method exact` takes on; above it the certificate refuses up
/// front with the estimate.
pub const MAX_EXACT_WORK: f64 = 2e10;

/// An exact margin: the rational itself is known exactly; it is reported as the
/// bracket of the nearest `f64` values below and above it (equal when it is an `f64`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactMargin {
    /// Which check.
    pub check: Check,
    /// The largest `f64` not above the margin.
    pub lower: f64,
    /// The smallest `f64` not below the margin: a rigorous upper bound.
    pub upper: f64,
    /// The margin is exactly zero (the check holds with no room).
    pub zero: bool,
}

fn rational(x: f64) -> BigRational {
    // every finite f64 is a rational; the callers pass finite numbers only
    BigRational::from_float(x).unwrap_or_else(BigRational::zero)
}

fn exact_point(coords: &[BigRational]) -> Result<ExactPoint> {
    let w = coords
        .iter()
        .fold(BigInt::one(), |acc, c| acc.lcm(c.denom()));
    let x: Vec<BigInt> = coords
        .iter()
        .map(|c| c.numer() * (&w / c.denom()))
        .collect();
    Ok(ExactPoint::from_homogeneous(x, w)?)
}

fn mat_rational(m: &Mat<f64>) -> Vec<Vec<BigRational>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| rational(m[(i, j)])).collect())
        .collect()
}

fn mat_vec(m: &[Vec<BigRational>], v: &[BigRational]) -> Vec<BigRational> {
    m.iter()
        .map(|row| row.iter().zip(v).map(|(a, x)| a * x).sum())
        .collect()
}

/// `h_D(a)` exactly.
struct ExactSupport<'a> {
    d: &'a Disturbance,
    vertices: Option<Vec<ExactPoint>>,
}

impl<'a> ExactSupport<'a> {
    fn new(d: &'a Disturbance, tol: &Tolerance) -> Result<Self> {
        let vertices = match d {
            Disturbance::Polytope(p) => {
                let seeds = vertices_fine_as_given(p, tol)?;
                let e = ExactPolytope::new(p)?;
                Some(vertices_exact_planar(&e, &seeds, &ExactLimits::default())?.vertices)
            }
            _ => None,
        };
        Ok(ExactSupport { d, vertices })
    }

    /// `h_D(a)`: for a box and a zonotope a sum of products of `f64` values, exact as a
    /// [`Dyadic`] (no gcd); for a polytope the exact support over its exact vertices.
    fn at(&self, a: &[f64]) -> Result<BigRational> {
        Ok(match self.d {
            // h(a) = Σ aᵢ·(hiᵢ if aᵢ ≥ 0 else loᵢ), the larger of the two products
            Disturbance::Box(b) => a
                .iter()
                .zip(b.lo().iter().zip(b.hi()))
                .map(|(&ai, (&lo, &hi))| {
                    let end = if ai >= 0.0 { lo.max(hi) } else { lo.min(hi) };
                    Dyadic::product(ai, end)
                })
                .fold(Dyadic::zero(), |s, t| s + t)
                .to_rational(),
            Disturbance::Zonotope(z) => z
                .generators()
                .iter()
                .fold(Dyadic::dot(a, z.center()), |s, g| {
                    s + Dyadic::dot(a, g).abs()
                })
                .to_rational(),
            Disturbance::Polytope(_) => {
                let v = self.vertices.as_deref().unwrap_or_default();
                stmpc_geometry::exact::support_exact(v, a)?.0
            }
        })
    }
}

/// `maxₚ maxᵢ (aᵢ·p − bᵢ + cᵢ)` over the points and the rows of `q`, exactly
/// ([`max_violation_offset_exact`]); a very negative number for no points.
fn max_excess(
    q: &ExactPolytope,
    points: &[ExactPoint],
    offsets: &[BigRational],
) -> Result<BigRational> {
    if points.is_empty() {
        return Ok(rational(-f64::MAX));
    }
    Ok(max_violation_offset_exact(q, points, offsets)?)
}

/// The exact vertices of one set.
struct SetVertices {
    exact: ExactPolytope,
    vertices: Vec<ExactPoint>,
}

fn set_vertices(t: &HPolytope, tol: &Tolerance, limits: &ExactLimits) -> Result<SetVertices> {
    let seeds = vertices_fine_as_given(t, tol)?;
    let exact = ExactPolytope::new(t)?;
    let vertices = vertices_exact_planar(&exact, &seeds, limits)?.vertices;
    Ok(SetVertices { exact, vertices })
}

/// The most rows tight at one vertex that the exact enumeration takes on in `n`
/// dimensions: a degenerate vertex with `k` tight rows costs up to `C(k, n − 1)` exact
/// kernels, kept below `2·10⁵` (the budgeted 4-D families have vertices with 43 tight
/// rows: 12,341 kernels).
fn tight_row_cap(n: usize) -> usize {
    let choose =
        |k: usize, r: usize| -> f64 { (0..r).map(|i| (k - i) as f64 / (i + 1) as f64).product() };
    let r = n.saturating_sub(1).max(1);
    let mut k = r.max(32);
    while k < 100_000 && choose(k + 1, r) <= 2e5 {
        k += 1;
    }
    k
}

/// The estimate of [`MAX_EXACT_WORK`] for `family`: `Σ_l V_l · F_l · n²` with the
/// floating-point vertex counts `V_l`.
pub(super) fn work_estimate(family: &Family, vertex_counts: &[usize]) -> f64 {
    let n = family.sets.first().map_or(0, |s| s.dim()) as f64;
    family
        .sets
        .iter()
        .zip(vertex_counts)
        .map(|(s, &v)| v as f64 * s.n_rows() as f64 * n * n)
        .sum()
}

/// The margins of one set's exact checks.
struct Margins {
    state: BigRational,
    nesting: Option<BigRational>,
    robust: Option<BigRational>,
    pre: Option<BigRational>,
}

fn check_set(
    sys: &LtiSystem,
    family: &Family,
    l: usize,
    sets: &[Result<SetVertices>],
    support_d: &ExactSupport<'_>,
    problem_tol: (f64, f64, &Tolerance),
) -> Result<Margins> {
    let own = sets[l].as_ref().map_err(Clone::clone)?;
    let x = ExactPolytope::new(sys.x_set())?;
    let zeros = vec![BigRational::zero(); x.n_rows()];
    let state = max_excess(&x, &own.vertices, &zeros)?;
    if l == 0 {
        return Ok(Margins {
            state,
            nesting: None,
            robust: None,
            pre: None,
        });
    }
    let prev = sets[l - 1].as_ref().map_err(Clone::clone)?;
    let zeros = vec![BigRational::zero(); own.exact.n_rows()];
    let nesting = max_excess(&own.exact, &prev.vertices, &zeros)?;
    // h_D along every row of Tˡ⁻¹
    let t_prev = &family.sets[l - 1];
    let hd: Vec<BigRational> = t_prev
        .halfspaces()
        .map(|(a, _)| support_d.at(a))
        .collect::<Result<_>>()?;
    let robust = robust_margin(&family.targets[l - 1], t_prev, &hd, problem_tol.2)?;
    let pre = pre_margin(sys, family, l, own, prev, &hd, problem_tol)?;
    Ok(Margins {
        state,
        nesting: Some(nesting),
        robust: Some(robust),
        pre: Some(pre),
    })
}

/// `maxᵢ (h_T̃(aᵢ) + h_D(aᵢ) − bᵢ)` over the rows of `t`: `h_T̃(aᵢ) ≤ b̃ᵢ` for a row of `t`
/// that is also a row of `targets` (exact dual certificate); where that bound is positive,
/// the exact support over the exact vertices of `targets`. Over those rows the maximum is
/// `maxᵥ maxᵢ (aᵢ·v − bᵢ + h_D(aᵢ))` over the vertices `v` of `targets`, one filtered pass
/// ([`max_violation_offset_exact`]).
fn robust_margin(
    targets: &HPolytope,
    t: &HPolytope,
    hd: &[BigRational],
    tol: &Tolerance,
) -> Result<BigRational> {
    let mut rows: HashMap<Vec<u64>, f64> = HashMap::new();
    for (a, b) in targets.halfspaces() {
        let e = rows
            .entry(a.iter().map(|x| x.to_bits()).collect())
            .or_insert(f64::INFINITY);
        *e = e.min(b);
    }
    let mut worst: Option<BigRational> = None;
    let (mut open_a, mut open_b, mut open_hd) = (Vec::new(), Vec::new(), Vec::new());
    for ((a, b), hd) in t.halfspaces().zip(hd) {
        let key: Vec<u64> = a.iter().map(|x| x.to_bits()).collect();
        let bound = rows.get(&key).map(|&bt| rational(bt) + hd - rational(b));
        match bound {
            Some(m) if !m.is_positive() => {
                if worst.as_ref().is_none_or(|w| &m > w) {
                    worst = Some(m);
                }
            }
            _ => {
                open_a.push(a.to_vec());
                open_b.push(b);
                open_hd.push(hd.clone());
            }
        }
    }
    if !open_b.is_empty() {
        let vertices = set_vertices(targets, tol, &ExactLimits::default())?.vertices;
        let open = ExactPolytope::from_halfspaces(&open_a, &open_b)?;
        let m = max_violation_offset_exact(&open, &vertices, &open_hd)?;
        if worst.as_ref().is_none_or(|w| &m > w) {
            worst = Some(m);
        }
    }
    Ok(worst.unwrap_or_else(BigRational::zero))
}

/// `u` inside `U` exactly: as found, or clamped into the box rows `±uⱼ ≤ g` of `U`.
fn input_in_u(
    u_set: &ExactPolytope,
    u_rows: &HPolytope,
    mut u: Vec<f64>,
) -> Result<Option<ExactPoint>> {
    let p = ExactPoint::from_f64(&u)?;
    if u_set.contains(&p) {
        return Ok(Some(p));
    }
    for (a, g) in u_rows.halfspaces() {
        let nonzero: Vec<usize> = (0..a.len()).filter(|&j| a[j] != 0.0).collect();
        if let [j] = nonzero[..] {
            if a[j] == 1.0 {
                u[j] = u[j].min(g);
            } else if a[j] == -1.0 {
                u[j] = u[j].max(-g);
            }
        }
    }
    let p = ExactPoint::from_f64(&u)?;
    Ok(u_set.contains(&p).then_some(p))
}

/// A matrix of `f64` entries as integers over one power of two: `M = 2^e · ints`
/// ([`scaled_integers`]), exactly.
struct IntMatrix {
    rows: Vec<Vec<BigInt>>,
    e: i64,
}

impl IntMatrix {
    fn new(m: &Mat<f64>) -> Self {
        let flat: Vec<f64> = (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
            .collect();
        let (ints, e) = scaled_integers(&flat);
        IntMatrix {
            rows: ints
                .chunks(m.ncols().max(1))
                .map(<[BigInt]>::to_vec)
                .collect(),
            e: i64::from(e),
        }
    }
}

/// `A·(x / w) + B·(y / z)` exactly, as the homogeneous point
/// `(2^(e_A − E)·(α x)·z + 2^(e_B − E)·(β y)·w ; w z·2^(−E))` with `A = 2^e_A α`,
/// `B = 2^e_B β` and `E = min(e_A, e_B)` (the power of two moved to the numerators when
/// `E > 0`): integer products only, no gcd.
fn affine_image(
    a: &IntMatrix,
    x: &ExactPoint,
    b: &IntMatrix,
    y: &ExactPoint,
) -> Result<ExactPoint> {
    let e = a.e.min(b.e);
    let (sa, sb) = ((a.e - e) as usize, (b.e - e) as usize);
    let mut num: Vec<BigInt> = a
        .rows
        .iter()
        .zip(&b.rows)
        .map(|(ra, rb)| {
            ((int_dot(ra, x.numerators()) * y.weight()) << sa)
                + ((int_dot(rb, y.numerators()) * x.weight()) << sb)
        })
        .collect();
    let mut weight = x.weight() * y.weight();
    if e >= 0 {
        num.iter_mut().for_each(|c| *c <<= e as usize);
    } else {
        weight <<= (-e) as usize;
    }
    Ok(ExactPoint::from_homogeneous(num, weight)?)
}

fn int_dot(a: &[BigInt], x: &[BigInt]) -> BigInt {
    a.iter()
        .zip(x)
        .filter(|(p, q)| !p.is_zero() && !q.is_zero())
        .map(|(p, q)| p * q)
        .sum()
}

/// The worst exact margin of robust one-step reachability over the vertices of `Tˡ`.
fn pre_margin(
    sys: &LtiSystem,
    family: &Family,
    l: usize,
    own: &SetVertices,
    prev: &SetVertices,
    hd: &[BigRational],
    (state_tolerance, input_tolerance, tol): (f64, f64, &Tolerance),
) -> Result<BigRational> {
    let a = IntMatrix::new(sys.a());
    let b = IntMatrix::new(sys.b());
    let u_set = ExactPolytope::new(sys.u_set())?;
    let problem = PreProblem::new(
        sys,
        &family.targets[l - 1],
        super::system_scales(sys)?.0,
        input_tolerance,
        tol,
    );
    let results: Vec<Result<Option<ExactPoint>>> = own
        .vertices
        .par_iter()
        .map_init(Vec::new, |g, v| {
            let Some(u) = problem.witness(g, &v.to_f64(), state_tolerance) else {
                return Ok(None);
            };
            let Some(u) = input_in_u(&u_set, sys.u_set(), u)? else {
                return Ok(None);
            };
            affine_image(&a, v, &b, &u).map(Some)
        })
        .collect();
    let mut next = Vec::with_capacity(results.len());
    for r in results {
        match r? {
            Some(p) => next.push(p),
            // no input in U was found for a vertex: the check fails
            None => return Ok(rational(f64::MAX)),
        }
    }
    max_excess(&prev.exact, &next, hd)
}

/// Runs the exact checks into `c` (whose tolerances are then zero).
#[allow(clippy::too_many_arguments)]
pub(super) fn run(
    c: &mut Certificate,
    sys: &LtiSystem,
    family: &Family,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
    tol: &Tolerance,
) -> Result<()> {
    let limits = ExactLimits {
        max_tight_rows: tight_row_cap(sys.n()),
        ..ExactLimits::default()
    };
    let seeds: Vec<Result<Vec<Vec<f64>>>> = family
        .sets
        .par_iter()
        .map(|t| Ok(vertices_fine_as_given(t, tol)?))
        .collect();
    let counts: Vec<usize> = seeds
        .iter()
        .map(|s| s.as_ref().map_or(0, Vec::len))
        .collect();
    check_budget(work_estimate(family, &counts))?;
    let sets: Vec<Result<SetVertices>> = family
        .sets
        .par_iter()
        .zip(seeds)
        .map(|(t, seeds)| {
            let exact = ExactPolytope::new(t)?;
            let vertices = vertices_exact_planar(&exact, &seeds?, &limits)?.vertices;
            Ok(SetVertices { exact, vertices })
        })
        .collect();
    let support_d = ExactSupport::new(sys.disturbance(), tol)?;
    let bounds = (c.tolerance, c.input_tolerance, tol);
    let margins: Vec<Result<Margins>> = (0..family.sets.len())
        .into_par_iter()
        .map(|l| check_set(sys, family, l, &sets, &support_d, bounds))
        .collect();
    let mut worst: HashMap<Check, BigRational> = HashMap::new();
    let nesting_tolerance = c.tolerance;
    let mut record = |c: &mut Certificate, check: Check, l: usize, m: BigRational, what: &str| {
        // nesting only orders the on-line index and is not part of the safety statement:
        // its exact margin is held to ε_X (sets near the fixed point touch, and rounding
        // decides the sign of their exact margin); every other check to zero
        let tolerance = if check == Check::Nesting {
            nesting_tolerance
        } else {
            0.0
        };
        let upper = rational_upper_f64(&m);
        if m.is_positive() && !super::holds(upper, tolerance) {
            c.fail(
                check,
                Some(l),
                upper,
                tolerance,
                format!("T^{l}: {check} fails exactly: {what} violated by {upper:.6e} (exact rational, rounded up; tolerance {tolerance:.1e})"),
            );
        }
        let e = worst.entry(check).or_insert_with(|| m.clone());
        if &m > e {
            *e = m;
        }
    };
    for (l, m) in margins.into_iter().enumerate() {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                c.fail(
                    Check::Geometry,
                    Some(l),
                    f64::INFINITY,
                    0.0,
                    format!("T^{l}: cannot be checked exactly: {e}"),
                );
                continue;
            }
        };
        record(c, Check::StateConstraint, l, m.state, &format!("T^{l} ⊆ X"));
        if let Some(nm) = m.nesting {
            if family.nested {
                record(c, Check::Nesting, l, nm, &format!("T^{} ⊆ T^{l}", l - 1));
            }
        }
        if let Some(rm) = m.robust {
            record(
                c,
                Check::Robust,
                l - 1,
                rm,
                &format!("T̃^{} ⊕ D ⊆ T^{}", l - 1, l - 1),
            );
        }
        if let Some(pm) = m.pre {
            let what = format!(
                "every vertex v of T^{l} has u ∈ U with A·v + B·u ⊕ D ⊆ T^{}",
                l - 1
            );
            record(c, Check::Pre, l, pm, &what);
        }
    }
    match &sets[0] {
        Ok(t0) => {
            let (inv, input) =
                terminal_margins(sys, &t0.vertices, &t0.exact, k, x_eq, u_eq, &support_d)?;
            record(
                c,
                Check::Invariance,
                0,
                inv,
                "A·x + B·(K·(x − x_eq) + u_eq) ⊕ D ⊆ T^0 for x ∈ T^0",
            );
            record(
                c,
                Check::TerminalInput,
                0,
                input,
                "K·(x − x_eq) + u_eq ∈ U for x ∈ T^0",
            );
        }
        Err(e) => c.fail(
            Check::Geometry,
            Some(0),
            f64::INFINITY,
            0.0,
            format!("T^0: cannot be checked exactly: {e}"),
        ),
    }
    let upper = |w: &HashMap<Check, BigRational>, check| w.get(&check).map(rational_upper_f64);
    c.state_margin = upper(&worst, Check::StateConstraint).unwrap_or(f64::NEG_INFINITY);
    c.nesting_margin = upper(&worst, Check::Nesting).unwrap_or(f64::NEG_INFINITY);
    c.robust_margin = upper(&worst, Check::Robust).unwrap_or(f64::NEG_INFINITY);
    c.pre_margin = upper(&worst, Check::Pre).unwrap_or(f64::NEG_INFINITY);
    c.invariance_margin = upper(&worst, Check::Invariance).unwrap_or(f64::NEG_INFINITY);
    c.input_margin = upper(&worst, Check::TerminalInput).unwrap_or(f64::NEG_INFINITY);
    c.vertices_checked = sets
        .iter()
        .skip(1)
        .map(|s| s.as_ref().map_or(0, |s| s.vertices.len()))
        .sum();
    c.vertex_residual = 0.0;
    let mut exact: Vec<ExactMargin> = worst
        .iter()
        .map(|(check, m)| ExactMargin {
            check: *check,
            lower: rational_lower_f64(m),
            upper: rational_upper_f64(m),
            zero: m.is_zero(),
        })
        .collect();
    exact.sort_by_key(|m| format!("{:?}", m.check));
    c.exact_margins = exact;
    Ok(())
}

/// The exact margins of `T⁰`'s invariance and of its inputs in `U`.
fn terminal_margins(
    sys: &LtiSystem,
    vertices: &[ExactPoint],
    t0: &ExactPolytope,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
    support_d: &ExactSupport<'_>,
) -> Result<(BigRational, BigRational)> {
    let (a, b, kk) = (
        mat_rational(sys.a()),
        mat_rational(sys.b()),
        mat_rational(k),
    );
    let xq: Vec<BigRational> = x_eq.iter().map(|x| rational(*x)).collect();
    let uq: Vec<BigRational> = u_eq.iter().map(|x| rational(*x)).collect();
    let mut next = Vec::with_capacity(vertices.len());
    let mut inputs = Vec::with_capacity(vertices.len());
    for v in vertices {
        let dev: Vec<BigRational> = v
            .coordinates()
            .iter()
            .zip(&xq)
            .map(|(p, q)| p - q)
            .collect();
        let u: Vec<BigRational> = mat_vec(&kk, &dev)
            .into_iter()
            .zip(&uq)
            .map(|(p, q)| p + q)
            .collect();
        let y: Vec<BigRational> = mat_vec(&a, &v.coordinates())
            .into_iter()
            .zip(mat_vec(&b, &u))
            .map(|(p, q)| p + q)
            .collect();
        next.push(exact_point(&y)?);
        inputs.push(exact_point(&u)?);
    }
    let hd: Vec<BigRational> = (0..t0.n_rows())
        .map(|i| support_d.at(t0.row_f64(i).0))
        .collect::<Result<_>>()?;
    let u_set = ExactPolytope::new(sys.u_set())?;
    let zeros = vec![BigRational::zero(); u_set.n_rows()];
    Ok((
        max_excess(t0, &next, &hd)?,
        max_excess(&u_set, &inputs, &zeros)?,
    ))
}

/// Refuses an exact certificate whose estimated work is above [`MAX_EXACT_WORK`].
///
/// # Errors
/// [`EngineError::InvalidSetting`] with the estimate.
pub(super) fn check_budget(estimate: f64) -> Result<()> {
    if estimate > MAX_EXACT_WORK {
        return Err(EngineError::InvalidSetting {
            what: "certify --method exact (estimated big-integer products: vertices × rows × n² over the sets)",
            value: estimate,
            reason: "above the exact certificate's limit of 2e10; certify with --method fast, or reduce the family (a facet budget)",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_family_beyond_the_exact_budget_is_refused_with_the_estimate() {
        assert!(check_budget(1e9).is_ok());
        let e = check_budget(3.5e10).unwrap_err().to_string();
        assert!(
            e.contains("35000000000") && e.contains("--method exact"),
            "{e}"
        );
    }

    /// A random `f64` of any sign over sixty binades, zero one time in eight.
    fn value(r: &mut rand::rngs::StdRng) -> f64 {
        use rand::Rng;
        if r.random_range(0..8) == 0 {
            return 0.0;
        }
        r.random_range(-1.0..1.0) * 2f64.powi(r.random_range(-40..20))
    }

    /// The integer-only `A·x + B·u` equals the same sum in `BigRational`, on random
    /// matrices and homogeneous points (weights not powers of two).
    #[test]
    fn affine_images_are_the_rational_ones() {
        use rand::{Rng, SeedableRng};
        let mut r = rand::rngs::StdRng::seed_from_u64(5);
        for case in 0..300 {
            let (n, m) = (1 + case % 5, 1 + case % 3);
            let av: Vec<f64> = (0..n * n).map(|_| value(&mut r)).collect();
            let bv: Vec<f64> = (0..n * m).map(|_| value(&mut r)).collect();
            let a = Mat::from_fn(n, n, |i, j| av[i * n + j]);
            let b = Mat::from_fn(n, m, |i, j| bv[i * m + j]);
            let mut point = |k: usize| {
                let w = BigInt::from(r.random_range(1i64..1_000_000));
                let x = (0..k)
                    .map(|_| BigInt::from(r.random_range(-1i64 << 40..1i64 << 40)))
                    .collect();
                ExactPoint::from_homogeneous(x, w).unwrap()
            };
            let (x, u) = (point(n), point(m));
            let got = affine_image(&IntMatrix::new(&a), &x, &IntMatrix::new(&b), &u).unwrap();
            let want: Vec<BigRational> = mat_vec(&mat_rational(&a), &x.coordinates())
                .into_iter()
                .zip(mat_vec(&mat_rational(&b), &u.coordinates()))
                .map(|(p, q)| p + q)
                .collect();
            assert_eq!(got.coordinates(), want, "case {case}");
        }
    }

    /// Exact supports of random boxes and zonotopes equal the rational sums
    /// `Σ aᵢ·(hiᵢ or loᵢ)` and `a·c + Σ |a·gⱼ|`.
    #[test]
    fn exact_supports_of_random_boxes_and_zonotopes_are_the_rational_sums() {
        use rand::SeedableRng;
        let mut r = rand::rngs::StdRng::seed_from_u64(9);
        for case in 0..300 {
            let n = 1 + case % 4;
            let a: Vec<f64> = (0..n).map(|_| value(&mut r)).collect();
            let (p, q): (Vec<f64>, Vec<f64>) =
                (0..n).map(|_| (value(&mut r), value(&mut r))).unzip();
            let lo: Vec<f64> = p.iter().zip(&q).map(|(x, y)| x.min(*y)).collect();
            let hi: Vec<f64> = p.iter().zip(&q).map(|(x, y)| x.max(*y)).collect();
            let Ok(bx) = stmpc_geometry::AxisBox::new(&lo, &hi) else {
                continue;
            };
            let d = Disturbance::Box(bx);
            let want: BigRational = a
                .iter()
                .zip(lo.iter().zip(&hi))
                .map(|(ai, (l, h))| {
                    (rational(*ai) * rational(*l)).max(rational(*ai) * rational(*h))
                })
                .sum();
            let s = ExactSupport::new(&d, &Tolerance::DEFAULT).unwrap();
            assert_eq!(s.at(&a).unwrap(), want, "box, case {case}");
            let gens: Vec<Vec<f64>> = (0..1 + case % 3)
                .map(|_| (0..n).map(|_| value(&mut r)).collect())
                .collect();
            let Ok(z) = stmpc_geometry::Zonotope::new(&p, &gens) else {
                continue;
            };
            let dotq = |x: &[f64]| -> BigRational {
                a.iter()
                    .zip(x)
                    .map(|(ai, xi)| rational(*ai) * rational(*xi))
                    .sum()
            };
            let want = gens.iter().fold(dotq(&p), |acc, g| acc + dotq(g).abs());
            let d = Disturbance::Zonotope(z);
            let s = ExactSupport::new(&d, &Tolerance::DEFAULT).unwrap();
            assert_eq!(s.at(&a).unwrap(), want, "zonotope, case {case}");
        }
    }

    #[test]
    fn exact_supports_of_a_box_and_a_zonotope() {
        let b = Disturbance::Box(stmpc_geometry::AxisBox::new(&[-0.1, -0.3], &[0.2, 0.3]).unwrap());
        let s = ExactSupport::new(&b, &Tolerance::DEFAULT).unwrap();
        // 0.1·0.2 + 0.3·0.3 in rationals of the f64 values, not 0.11 rounded
        let want = rational(0.1) * rational(0.2) + rational(0.3) * rational(0.3);
        assert_eq!(s.at(&[0.1, -0.3]).unwrap(), want);
        let z = Disturbance::Zonotope(
            stmpc_geometry::Zonotope::new(&[1.0, 0.0], &[vec![0.5, 0.5], vec![0.0, 0.25]]).unwrap(),
        );
        let s = ExactSupport::new(&z, &Tolerance::DEFAULT).unwrap();
        assert_eq!(s.at(&[1.0, -1.0]).unwrap(), rational(1.0) + rational(0.25));
    }
}
