//! Hand-written scans of points × rows in 2, 3 and 4 dimensions, for the fast path's
//! passes over every vertex and every row of a set.
//!
//! Each row's term is computed exactly as the library path computes it (the products of
//! [`stmpc_geometry::dot_product`] summed left to right, then the offset subtracted), so
//! every term has the same bits; the scans only keep four running extremes instead of
//! one (independent chains the processor overlaps, and that the compiler can pack into
//! vector registers) and take the extreme of those at the end. The largest (or
//! smallest) of a set of numbers does not depend on the order they are compared in, so
//! the results are the library path's, which stays for the other dimensions and is what
//! the tests compare these with.
//!
//! Entry points: [`margin`] (the containment margin of a point set,
//! [`super::fast::vertex_margin`]) and [`slack_pass`] / [`slack_first`] ([`min_slack`]
//! and [`first_at`]: the smallest slack of a `Pre` witness over the rows of the target,
//! and the first row attaining it).

use stmpc_geometry::HPolytope;

/// The largest of `x` and `y`, keeping `y` unless `x` is larger (so a `NaN` `x` never
/// wins), as one `max` instruction.
#[inline(always)]
fn larger(x: f64, y: f64) -> f64 {
    if x > y {
        x
    } else {
        y
    }
}

/// The smallest of `x` and `y`, keeping `y` unless `x` is smaller.
#[inline(always)]
fn smaller(x: f64, y: f64) -> f64 {
    if x < y {
        x
    } else {
        y
    }
}

/// `a·x` (`a` of `N` entries) with the products summed left to right, as
/// [`stmpc_geometry::dot_product`].
#[inline(always)]
fn dot<const N: usize>(a: &[f64], x: &[f64; N]) -> f64 {
    let mut s = a[0] * x[0];
    for j in 1..N {
        s += a[j] * x[j];
    }
    s
}

/// `max_p maxᵢ (aᵢ·p − bᵢ)` over `points` and the rows of `outer` (`−∞` for none, and
/// `NaN` terms ignored): [`super::fast::vertex_margin`] (the containment margin of
/// `conv(points)` in `outer`), computed by [`max_violation`] in 2, 3 and 4 dimensions.
pub(super) fn margin(points: &[Vec<f64>], outer: &HPolytope) -> f64 {
    match outer.dim() {
        2 => margin_n::<2>(points, outer),
        3 => margin_n::<3>(points, outer),
        4 => margin_n::<4>(points, outer),
        _ => super::fast::vertex_margin(points, outer),
    }
}

fn margin_n<const N: usize>(points: &[Vec<f64>], outer: &HPolytope) -> f64 {
    let rows = outer.rows_flat();
    let mut worst = f64::NEG_INFINITY;
    for p in points {
        let Ok(x) = <&[f64; N]>::try_from(p.as_slice()) else {
            return super::fast::vertex_margin(points, outer);
        };
        worst = larger(max_violation(rows, outer.b(), x), worst);
    }
    worst
}

/// `maxᵢ (aᵢ·x − bᵢ)` over the rows `aᵢ` (`rows`: `N` entries each, row-major; `−∞`
/// for none, `NaN` terms ignored): the terms of [`HPolytope::max_violation`], four at a
/// time.
#[inline]
pub(super) fn max_violation<const N: usize>(rows: &[f64], b: &[f64], x: &[f64; N]) -> f64 {
    debug_assert_eq!(rows.len(), N * b.len());
    let mut acc = [f64::NEG_INFINITY; 4];
    let blocks = rows.chunks_exact(4 * N);
    let rest = blocks.remainder();
    let done = 4 * (rows.len() / (4 * N));
    for (r, bb) in blocks.zip(b.chunks_exact(4)) {
        for k in 0..4 {
            acc[k] = larger(dot(&r[k * N..(k + 1) * N], x) - bb[k], acc[k]);
        }
    }
    for (a, bi) in rest.chunks_exact(N).zip(&b[done..]) {
        acc[0] = larger(dot(a, x) - bi, acc[0]);
    }
    larger(larger(acc[0], acc[1]), larger(acc[2], acc[3]))
}

/// `min(cap, minᵢ ((gᵢ − hᵢA·v) − hᵢB·u))` over the rows `hᵢA` (`ha`: `N` entries each,
/// row-major), `hᵢB` (`hb`, `m = 1`) and offsets `gᵢ` of a `Pre` target (`NaN` terms
/// ignored): the slack of `A v + B u` in the target, each term as
/// [`super::fast::PreProblem`] computes it.
#[inline]
pub(super) fn min_slack<const N: usize>(
    ha: &[f64],
    hb: &[f64],
    g: &[f64],
    (v, u): (&[f64; N], f64),
    cap: f64,
) -> f64 {
    debug_assert!(ha.len() == N * g.len() && hb.len() == g.len());
    let mut acc = [cap; 4];
    let blocks = ha.chunks_exact(4 * N);
    let rest = blocks.remainder();
    let done = 4 * (ha.len() / (4 * N));
    for ((a, c), gg) in blocks.zip(hb.chunks_exact(4)).zip(g.chunks_exact(4)) {
        for k in 0..4 {
            acc[k] = smaller((gg[k] - dot(&a[k * N..(k + 1) * N], v)) - c[k] * u, acc[k]);
        }
    }
    for ((a, c), gi) in rest.chunks_exact(N).zip(&hb[done..]).zip(&g[done..]) {
        acc[0] = smaller((gi - dot(a, v)) - c * u, acc[0]);
    }
    smaller(smaller(acc[0], acc[1]), smaller(acc[2], acc[3]))
}

/// `v` as an array of `N`, for `f` (`None` when `v` has not `N` entries or `ha` not `N`
/// a row).
fn with_rows<const N: usize, R>(
    ha: &[f64],
    v: &[f64],
    f: impl FnOnce(&[f64], &[f64; N]) -> R,
) -> Option<R> {
    let x = <&[f64; N]>::try_from(v).ok()?;
    (ha.len() % N == 0).then(|| f(ha, x))
}

/// [`min_slack`] on the rows `ha` given flat, in 2, 3 and 4 dimensions (`None` in
/// others, for the library path).
pub(super) fn slack_pass(
    ha: &[f64],
    hb: &[f64],
    g: &[f64],
    (v, u): (&[f64], f64),
    cap: f64,
) -> Option<f64> {
    match v.len() {
        2 => with_rows::<2, _>(ha, v, |rows, x| min_slack(rows, hb, g, (x, u), cap)),
        3 => with_rows::<3, _>(ha, v, |rows, x| min_slack(rows, hb, g, (x, u), cap)),
        4 => with_rows::<4, _>(ha, v, |rows, x| min_slack(rows, hb, g, (x, u), cap)),
        _ => None,
    }
}

/// [`first_at`] on the rows `ha` given flat, in 2, 3 and 4 dimensions (`None` in
/// others, for the library path).
pub(super) fn slack_first(
    ha: &[f64],
    hb: &[f64],
    g: &[f64],
    (v, u): (&[f64], f64),
    value: f64,
) -> Option<Option<usize>> {
    match v.len() {
        2 => with_rows::<2, _>(ha, v, |rows, x| first_at(rows, hb, g, (x, u), value)),
        3 => with_rows::<3, _>(ha, v, |rows, x| first_at(rows, hb, g, (x, u), value)),
        4 => with_rows::<4, _>(ha, v, |rows, x| first_at(rows, hb, g, (x, u), value)),
        _ => None,
    }
}

/// The first row whose term of [`min_slack`] is `value` (`None` if none is): four terms
/// at a time, the first of them equal to `value` found once a block has one.
pub(super) fn first_at<const N: usize>(
    ha: &[f64],
    hb: &[f64],
    g: &[f64],
    (v, u): (&[f64; N], f64),
    value: f64,
) -> Option<usize> {
    let term = |a: &[f64], c: f64, gi: f64| (gi - dot(a, v)) - c * u;
    let blocks = ha.chunks_exact(4 * N);
    let rest = blocks.remainder();
    let done = 4 * (ha.len() / (4 * N));
    for (blk, ((a, c), gg)) in blocks
        .zip(hb.chunks_exact(4))
        .zip(g.chunks_exact(4))
        .enumerate()
    {
        let t: [f64; 4] = std::array::from_fn(|k| term(&a[k * N..(k + 1) * N], c[k], gg[k]));
        if t.contains(&value) {
            return t.iter().position(|&x| x == value).map(|k| 4 * blk + k);
        }
    }
    rest.chunks_exact(N)
        .zip(&hb[done..])
        .zip(&g[done..])
        .position(|((a, c), gi)| term(a, *c, *gi) == value)
        .map(|k| done + k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};
    use stmpc_geometry::dot_product;

    /// A random polytope of `k` unit rows (some repeated) around the origin.
    fn random_polytope(n: usize, k: usize, rng: &mut StdRng) -> HPolytope {
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut b = Vec::new();
        for i in 0..k {
            if i > 0 && i % 7 == 0 {
                let j = rng.random_range(0..i);
                rows.push(rows[j].clone());
                b.push(b[j]);
                continue;
            }
            rows.push((0..n).map(|_| rng.random_range(-1.0..1.0)).collect());
            b.push(rng.random_range(0.5..1.5));
        }
        HPolytope::from_halfspaces(&rows, &b).unwrap()
    }

    /// The kernel's margin is the library path's ([`super::super::fast::vertex_margin`]:
    /// one `max_violation` per point), bit for bit, in 1 to 6 dimensions (1, 5 and 6 by
    /// the library path itself), for row counts around multiples of four and points
    /// inside, on and outside the set.
    #[test]
    fn the_margin_kernel_is_the_library_scan() {
        let mut rng = StdRng::seed_from_u64(29);
        for case in 0..600 {
            let n = 1 + case % 6;
            let k = 1 + rng.random_range(0..40);
            let p = random_polytope(n, k, &mut rng);
            let mut points: Vec<Vec<f64>> = (0..rng.random_range(0..30))
                .map(|_| (0..n).map(|_| rng.random_range(-2.0..2.0)).collect())
                .collect();
            // a point exactly on a row
            if let Some(x) = points.first().cloned() {
                let a = p.row(0);
                let t = (p.b()[0] - dot_product(a, &x)) / dot_product(a, a);
                points.push(x.iter().zip(a).map(|(x, a)| x + t * a).collect());
            }
            let library = super::super::fast::vertex_margin(&points, &p);
            let kernel = margin(&points, &p);
            assert_eq!(
                kernel.to_bits(),
                library.to_bits(),
                "case {case}: n = {n}, k = {k}"
            );
        }
    }

    /// The library path's pass of the `Pre` check: every row in order, the smallest
    /// slack (capped) and the first row attaining it.
    fn library_slack(
        ha: &[f64],
        hb: &[f64],
        g: &[f64],
        v: &[f64],
        u: f64,
        cap: f64,
    ) -> (f64, usize) {
        let n = v.len();
        let (mut slack, mut lowest) = (cap, usize::MAX);
        for (i, ((gi, a), c)) in g.iter().zip(ha.chunks_exact(n)).zip(hb).enumerate() {
            let t = (gi - dot_product(a, v)) - c * u;
            if t < slack {
                (slack, lowest) = (t, i);
            }
        }
        (slack, lowest)
    }

    fn check_slack<const N: usize>(rng: &mut StdRng, case: usize) {
        let k = 1 + rng.random_range(0..40);
        let mut ha: Vec<f64> = (0..k * N).map(|_| rng.random_range(-2.0..2.0)).collect();
        let mut hb: Vec<f64> = (0..k).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut g: Vec<f64> = (0..k).map(|_| rng.random_range(-1.0..3.0)).collect();
        if k > 3 {
            // ties: a row repeated, so the first of equal slacks must be found
            let j = rng.random_range(0..k - 1);
            ha.copy_within(j * N..(j + 1) * N, (k - 1) * N);
            hb[k - 1] = hb[j];
            g[k - 1] = g[j];
        }
        let v: [f64; N] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let u = rng.random_range(-1.0..1.0);
        let cap = [0.1, 1.0, 100.0][case % 3];
        let rows = ha.as_slice();
        let (slack, lowest) = library_slack(&ha, &hb, &g, &v, u, cap);
        let kernel = min_slack(rows, &hb, &g, (&v, u), cap);
        assert_eq!(kernel.to_bits(), slack.to_bits(), "case {case}");
        let first = if kernel < cap {
            first_at(rows, &hb, &g, (&v, u), kernel)
        } else {
            None
        };
        assert_eq!(first.unwrap_or(usize::MAX), lowest, "case {case}");
    }

    /// The kernel's slack and first row are the library pass's, bit for bit, in 2, 3 and
    /// 4 dimensions, with a binding cap, tied rows and row counts around multiples of
    /// four.
    #[test]
    fn the_slack_kernel_is_the_library_pass() {
        let mut rng = StdRng::seed_from_u64(30);
        for case in 0..900 {
            match case % 3 {
                0 => check_slack::<2>(&mut rng, case),
                1 => check_slack::<3>(&mut rng, case),
                _ => check_slack::<4>(&mut rng, case),
            }
        }
    }
}
