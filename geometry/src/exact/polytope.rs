//! [`ExactPolytope`]: the exact half-spaces of an H-polytope given in `f64`, and the
//! exact evaluation of a row at an [`ExactPoint`] behind a floating-point filter.

use super::dyadic::{dyadic_rational, scaled_integers};
use super::point::ExactPoint;
use crate::error::check_dim;
use crate::{GeometryError, HPolytope, Result};
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{Signed, Zero};
use std::cmp::Ordering;

/// One half-space `aᵢ·x ≤ bᵢ` in integers: the `f64` row `(aᵢ, bᵢ)` is exactly
/// `2^e · (a, b)` for the integers `(a, b)` of this row and its exponent `e`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExactRow {
    a: Vec<BigInt>,
    b: BigInt,
    exponent: i32,
}

impl ExactRow {
    /// The row of `f64` values `(a, b)`, finite (checked by the caller), over their own
    /// largest common power of two.
    fn from_f64(a: &[f64], b: f64) -> Self {
        let mut values = a.to_vec();
        values.push(b);
        let (mut ints, exponent) = scaled_integers(&values);
        let b = ints.pop().unwrap_or_default();
        ExactRow {
            a: ints,
            b,
            exponent,
        }
    }

    /// The integer normal `a`.
    pub fn a(&self) -> &[BigInt] {
        &self.a
    }

    /// The integer right-hand side `b`.
    pub fn b(&self) -> &BigInt {
        &self.b
    }

    /// The exponent `e`: the `f64` row is `2^e` times the integer row.
    pub fn exponent(&self) -> i32 {
        self.exponent
    }

    /// `a · x − b · w` at the homogeneous point `(x ; w)`: its sign is the side of the
    /// point (negative inside, zero on the hyperplane).
    pub fn eval(&self, p: &ExactPoint) -> BigInt {
        dot(&self.a, p.numerators()) - &self.b * p.weight()
    }

    /// The sign of [`ExactRow::eval`]: `Less` strictly inside, `Equal` on the hyperplane,
    /// `Greater` outside.
    pub fn sign_at(&self, p: &ExactPoint) -> Ordering {
        self.eval(p).sign().cmp(&num_bigint::Sign::NoSign)
    }

    /// `(a · x − b · w) / w`, the excess of the point in the integer row's units.
    pub fn value_at(&self, p: &ExactPoint) -> BigRational {
        BigRational::new(self.eval(p), p.weight().clone())
    }

    /// `aᵢ·v − bᵢ` with the `f64` row `(aᵢ, bᵢ)`, exactly: [`ExactRow::value_at`] times
    /// `2^e`.
    pub fn excess_at(&self, p: &ExactPoint) -> BigRational {
        self.value_at(p) * dyadic_rational(BigInt::from(1u8), self.exponent as i64)
    }

    /// Whether `a = 0` (such a row is never counted as tight).
    pub fn is_zero(&self) -> bool {
        self.a.iter().all(Zero::is_zero)
    }
}

/// `Σ aₖ xₖ` in big integers.
pub(crate) fn dot(a: &[BigInt], x: &[BigInt]) -> BigInt {
    a.iter()
        .zip(x)
        .filter(|(a, x)| !a.is_zero() && !x.is_zero())
        .map(|(a, x)| a * x)
        .sum()
}

/// The polyhedron `{x : aᵢ·x ≤ bᵢ}` of `f64` rows, held exactly: each row scaled by its own
/// power of two to integers ([`ExactRow`]), the same half-space.
///
/// The `f64` rows are kept beside the integer ones, for the floating-point filters that
/// run before every exact decision.
///
/// ```
/// use stmpc_geometry::exact::{ExactPoint, ExactPolytope};
/// use stmpc_geometry::HPolytope;
/// let p = ExactPolytope::new(&HPolytope::from_box(&[0.0, 0.0], &[1.0, 0.1]).unwrap()).unwrap();
/// assert_eq!(p.n_rows(), 4);
/// let corner = ExactPoint::from_f64(&[1.0, 0.1]).unwrap();
/// assert!(p.contains(&corner));
/// assert_eq!(p.tight_rows(&corner).unwrap().len(), 2);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ExactPolytope {
    n: usize,
    rows: Vec<ExactRow>,
    /// The `f64` rows, row-major (`m · n`), and column-major (`n · m`: column `k` is
    /// `a_cols[k m .. (k + 1) m]`) for the filters' passes over all rows.
    a_f64: Vec<f64>,
    a_cols: Vec<f64>,
    b_f64: Vec<f64>,
    /// `Σₖ |aᵢₖ|` and `‖aᵢ‖₂` of the `f64` rows.
    norm1: Vec<f64>,
    norm2: Vec<f64>,
}

impl ExactPolytope {
    /// The exact half-spaces of `p`'s (unit-norm, `f64`) rows, row for row.
    ///
    /// # Errors
    /// [`GeometryError::NonFinite`] naming the row of a non-finite entry (which an
    /// [`HPolytope`] does not hold; the check is kept for the rows' own sake).
    pub fn new(p: &HPolytope) -> Result<Self> {
        Self::from_flat(p.dim(), p.rows_flat(), p.b())
    }

    /// The exact half-spaces `aᵢ·x ≤ bᵢ` of rows as given (not normalised).
    ///
    /// A zero row with `bᵢ ≥ 0` is kept (row indices stay those of the input) and never
    /// counted as tight.
    ///
    /// # Errors
    /// [`GeometryError::ZeroDimension`], [`GeometryError::DimensionMismatch`],
    /// [`GeometryError::NonFinite`] naming the row and column, and
    /// [`GeometryError::InfeasibleZeroRow`] for `0 ≤ bᵢ < 0`.
    pub fn from_halfspaces(a: &[Vec<f64>], b: &[f64]) -> Result<Self> {
        check_dim("b length vs number of rows of A", a.len(), b.len())?;
        let n = a.first().map_or(0, Vec::len);
        for row in a {
            check_dim("row length of A", n, row.len())?;
        }
        let flat: Vec<f64> = a.iter().flatten().copied().collect();
        Self::from_flat(n, &flat, b)
    }

    fn from_flat(n: usize, a: &[f64], b: &[f64]) -> Result<Self> {
        if n == 0 {
            return Err(GeometryError::ZeroDimension {
                what: "ExactPolytope",
            });
        }
        check_dim("A entries vs rows · dimension", b.len() * n, a.len())?;
        let mut rows = Vec::with_capacity(b.len());
        for (i, (r, &bi)) in a.chunks_exact(n).zip(b).enumerate() {
            if let Some(col) = r.iter().position(|v| !v.is_finite()) {
                return Err(GeometryError::NonFinite {
                    what: "ExactPolytope row a",
                    row: i,
                    col,
                    value: r[col],
                });
            }
            if !bi.is_finite() {
                return Err(GeometryError::NonFinite {
                    what: "ExactPolytope right-hand side b",
                    row: i,
                    col: 0,
                    value: bi,
                });
            }
            if r.iter().all(|&v| v == 0.0) && bi < 0.0 {
                return Err(GeometryError::InfeasibleZeroRow { row: i, b: bi });
            }
            rows.push(ExactRow::from_f64(r, bi));
        }
        Ok(ExactPolytope {
            n,
            rows,
            a_f64: a.iter().map(|&v| v + 0.0).collect(),
            a_cols: (0..n)
                .flat_map(|k| a.chunks_exact(n).map(move |r| r[k] + 0.0))
                .collect(),
            b_f64: b.iter().map(|&v| v + 0.0).collect(),
            norm1: a
                .chunks_exact(n)
                .map(|r| r.iter().map(|v| v.abs()).sum())
                .collect(),
            norm2: a
                .chunks_exact(n)
                .map(|r| r.iter().map(|v| v * v).sum::<f64>().sqrt())
                .collect(),
        })
    }

    /// The ambient dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The number of rows `m`.
    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }

    /// Row `i`.
    ///
    /// # Panics
    /// If `i ≥ m` (an index bug).
    pub fn row(&self, i: usize) -> &ExactRow {
        &self.rows[i]
    }

    /// All rows.
    pub fn rows(&self) -> &[ExactRow] {
        &self.rows
    }

    /// The `f64` row `i`, `(aᵢ, bᵢ)`.
    pub fn row_f64(&self, i: usize) -> (&[f64], f64) {
        (&self.a_f64[i * self.n..(i + 1) * self.n], self.b_f64[i])
    }

    /// `‖aᵢ‖₁` of every `f64` row.
    pub(crate) fn norm1s(&self) -> &[f64] {
        &self.norm1
    }

    /// `‖aᵢ‖₂` of the `f64` row `i`.
    pub(crate) fn norm2(&self, i: usize) -> f64 {
        self.norm2[i]
    }

    /// Whether `p` satisfies every row exactly. A point of another dimension is not
    /// contained.
    pub fn contains(&self, p: &ExactPoint) -> bool {
        p.dim() == self.n && matches!(self.locate(p, &[]), Location::Inside(_))
    }

    /// The rows (with `aᵢ ≠ 0`) on whose hyperplane `p` lies, exactly, if `p` lies in the
    /// polyhedron (`None` otherwise, or for a point of another dimension).
    pub fn tight_rows(&self, p: &ExactPoint) -> Option<Vec<usize>> {
        if p.dim() != self.n {
            return None;
        }
        match self.locate(p, &[]) {
            Location::Inside(t) => Some(t),
            Location::Outside(_) => None,
        }
    }

    /// Where `p` lies: outside (a violated row), or inside with its tight rows (sorted).
    /// Rows in `known_tight` (sorted) are taken as tight without evaluation.
    ///
    /// Each row is decided by the filter of [`ExactPolytope::slacks`] where that is
    /// conclusive, else by [`ExactRow::sign_at`].
    pub(crate) fn locate(&self, p: &ExactPoint, known_tight: &[usize]) -> Location {
        let slacks = self.slacks(p.approx());
        let mut tight = Vec::with_capacity(self.n);
        for (i, row) in self.rows.iter().enumerate() {
            if known_tight.binary_search(&i).is_ok() {
                tight.push(i);
                continue;
            }
            let sign = match slacks.as_ref().and_then(|s| s.get(i)) {
                Some((s, err)) if s > err => Ordering::Less,
                Some((s, err)) if s < -err => Ordering::Greater,
                _ => row.sign_at(p),
            };
            match sign {
                Ordering::Greater => return Location::Outside(i),
                Ordering::Equal if !row.is_zero() => tight.push(i),
                _ => {}
            }
        }
        Location::Inside(tight)
    }

    /// `out[j] = aⱼ·x` for every `f64` row, summed in the order of the coordinates (one
    /// pass over each column).
    pub(crate) fn products(&self, x: &[f64], out: &mut Vec<f64>) {
        let m = self.n_rows();
        out.clear();
        out.resize(m, 0.0);
        for (col, &xk) in self.a_cols.chunks_exact(m.max(1)).zip(x) {
            if xk != 0.0 {
                out.iter_mut().zip(col).for_each(|(o, a)| *o += a * xk);
            }
        }
    }

    /// The slacks `bⱼ − aⱼ·v̂` of every `f64` row at a point whose nearest `f64`
    /// coordinates are `v̂`, with error bounds: [`ExactPolytope::slack_f64`]'s, with
    /// `Σₖ|aⱼₖ v̂ₖ|` bounded by `‖aⱼ‖₁ · maxₖ|v̂ₖ|`. `None` when `v̂` is not finite.
    pub(crate) fn slacks(&self, v: &[f64]) -> Option<Slacks> {
        if !v.iter().all(|c| c.is_finite()) {
            return None;
        }
        let mut s = Vec::new();
        self.products(v, &mut s);
        let v_max = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        let n = self.n as f64;
        let err = s
            .iter_mut()
            .zip(&self.b_f64)
            .zip(&self.norm1)
            .map(|((sj, &bj), &norm1)| {
                *sj = bj - *sj;
                (n + 4.0) * f64::EPSILON * (bj.abs() + norm1 * v_max) + (norm1 + n + 2.0) * TINY
            })
            .collect();
        Some(Slacks { s, err })
    }

    /// The slack `bᵢ − aᵢ·v` of the `f64` row `i` at a point whose nearest `f64`
    /// coordinates are `v`, and a bound on its error: the exact slack lies within `err`
    /// of `s`. `None` when the evaluation overflows.
    ///
    /// With `v` correctly rounded (`|vₖ − v̂ₖ| ≤ 2⁻⁵³|v̂ₖ|`, or `2⁻¹⁰⁷⁵` below the normal
    /// range) and `n + 1` rounded operations, `(n + 4)·ε·(|bᵢ| + Σ|aᵢₖ v̂ₖ|)` covers the
    /// rounding with a factor of about two to spare, and `(‖aᵢ‖₁ + n + 2)·2⁻¹⁰⁷²` the
    /// underflows.
    pub(crate) fn slack_f64(&self, i: usize, v: &[f64]) -> Option<(f64, f64)> {
        let (a, b) = self.row_f64(i);
        let (mut s, mut mag) = (b, b.abs());
        for (ak, vk) in a.iter().zip(v) {
            let t = ak * vk;
            s -= t;
            mag += t.abs();
        }
        let err = self.bound(i, mag);
        (s.is_finite() && err.is_finite()).then_some((s, err))
    }

    /// The error bound of [`ExactPolytope::slack_f64`] for a sum of magnitude `mag`.
    fn bound(&self, i: usize, mag: f64) -> f64 {
        let n = self.n as f64;
        (n + 4.0) * f64::EPSILON * mag + (self.norm1[i] + n + 2.0) * TINY
    }
}

/// `2⁻¹⁰⁷²`: four times the smallest subnormal, the unit of the filters' underflow terms.
pub(crate) const TINY: f64 = f64::from_bits(4);

/// `c·v̂` in `f64` for an exact `f64` vector `c` and the nearest `f64` coordinates `v̂` of
/// an exact point `v`, with a bound `err` such that the exact `c·v` lies within `err` of
/// the value; `None` when the evaluation overflows.
///
/// The bound is [`ExactPolytope::slack_f64`]'s with `b = 0`: `|vₖ − v̂ₖ| ≤ 2⁻⁵³|v̂ₖ|` (or
/// `2⁻¹⁰⁷⁵` below the normal range) and `n` rounded products and sums cost at most
/// `(n + 2)·2⁻⁵³·Σ|cₖ v̂ₖ|` plus `n + 1` underflows; `(n + 4)·ε·Σ|cₖ v̂ₖ|` (with `ε = 2⁻⁵²`)
/// and `(‖c‖₁ + n + 2)·2⁻¹⁰⁷²` cover them twice over, including the rounding of the
/// magnitude itself.
pub(crate) fn dot_bracket(c: &[f64], v: &[f64]) -> Option<(f64, f64)> {
    let (mut s, mut mag, mut norm1) = (0.0f64, 0.0f64, 0.0f64);
    for (ck, vk) in c.iter().zip(v) {
        let t = ck * vk;
        s += t;
        mag += t.abs();
        norm1 += ck.abs();
    }
    let n = c.len() as f64;
    let err = (n + 4.0) * f64::EPSILON * mag + (norm1 + n + 2.0) * TINY;
    (s.is_finite() && err.is_finite()).then_some((s, err))
}

/// A lower bound on every real in `[x − e, x + e]` that survives the rounding of the
/// subtraction (`−|·|·4ε` for a normal result, `−2⁻¹⁰⁷²` for a subnormal one).
pub(crate) fn lower_end(x: f64, e: f64) -> f64 {
    let l = x - e;
    l - l.abs() * (4.0 * f64::EPSILON) - TINY
}

/// An upper bound on every real in `[x − e, x + e]`, as [`lower_end`].
pub(crate) fn upper_end(x: f64, e: f64) -> f64 {
    let u = x + e;
    u + u.abs() * (4.0 * f64::EPSILON) + TINY
}

/// The `f64` slacks of all rows at a point with their error bounds
/// ([`ExactPolytope::slacks`]).
#[derive(Debug, Clone)]
pub(crate) struct Slacks {
    s: Vec<f64>,
    err: Vec<f64>,
}

impl Slacks {
    /// `(sⱼ, errⱼ)`: the exact slack lies within `errⱼ` of `sⱼ`; `None` where the
    /// evaluation overflowed.
    pub(crate) fn get(&self, j: usize) -> Option<(f64, f64)> {
        let (s, e) = (self.s[j], self.err[j]);
        (s.is_finite() && e.is_finite()).then_some((s, e))
    }
}

/// Where a point lies with respect to a polyhedron.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Location {
    /// The point violates this row (the first one found).
    Outside(usize),
    /// The point satisfies every row; these are tight (sorted).
    Inside(Vec<usize>),
}

/// The sign of an integer as an ordering against zero.
pub(crate) fn sign_of(x: &BigInt) -> Ordering {
    if x.is_positive() {
        Ordering::Greater
    } else if x.is_negative() {
        Ordering::Less
    } else {
        Ordering::Equal
    }
}

#[cfg(test)]
mod tests {
    use super::super::dyadic::f64_to_rational;
    use super::*;

    #[test]
    fn rows_are_the_same_halfspaces() {
        let p = ExactPolytope::from_halfspaces(&[vec![0.1, 3.0], vec![-2.0, 0.0]], &[0.3, 1e-300])
            .unwrap();
        for i in 0..2 {
            let row = p.row(i);
            let (a, b) = p.row_f64(i);
            let scale = dyadic_rational(BigInt::from(1u8), row.exponent() as i64);
            for (k, ak) in a.iter().enumerate() {
                assert_eq!(
                    BigRational::from_integer(row.a()[k].clone()) * &scale,
                    f64_to_rational(*ak)
                );
            }
            assert_eq!(
                BigRational::from_integer(row.b().clone()) * &scale,
                f64_to_rational(b)
            );
        }
        // (−2, 0, 1e−300): the integers share no factor 2
        assert!(p.row(1).a()[0].bits() > 900);
    }

    #[test]
    fn evaluation_is_exact_where_floats_are_not() {
        // 0.1·x ≤ 0.30000000000000004 at x = 3: in f64, 0.1·3 rounds to the right-hand
        // side (slack 0), but exactly 3 · 0.1000000000000000055… = 0.3000000000000000166…
        // lies below 0.3000000000000000444…: the point is strictly inside.
        let b = 0.30000000000000004;
        assert_eq!(0.1 * 3.0, b);
        let p = ExactPolytope::from_halfspaces(&[vec![0.1]], &[b]).unwrap();
        let x = ExactPoint::from_f64(&[3.0]).unwrap();
        assert_eq!(p.row(0).sign_at(&x), Ordering::Less);
        let excess = p.row(0).excess_at(&x);
        let expected =
            f64_to_rational(0.1) * BigRational::from_integer(3.into()) - f64_to_rational(b);
        assert_eq!(excess, expected);
        assert!(excess.is_negative());
        assert_eq!(p.tight_rows(&x), Some(vec![]));
        // and 0.1·x ≤ 0.3 is violated at 3 (3 · 0.1 > 0.29999999999999998889…)
        let q = ExactPolytope::from_halfspaces(&[vec![0.1]], &[0.3]).unwrap();
        assert!(!q.contains(&x));
        // 0.5·x ≤ 1.5 is tight at 3 exactly
        let r = ExactPolytope::from_halfspaces(&[vec![0.5], vec![-1.0]], &[1.5, 0.0]).unwrap();
        assert_eq!(r.tight_rows(&x), Some(vec![0]));
    }

    #[test]
    fn bad_rows_are_named() {
        let e = ExactPolytope::from_halfspaces(
            &[vec![1.0, 0.0], vec![0.0, f64::INFINITY]],
            &[1.0, 1.0],
        );
        assert!(matches!(
            e,
            Err(GeometryError::NonFinite { row: 1, col: 1, .. })
        ));
        let e = ExactPolytope::from_halfspaces(&[vec![1.0, 0.0], vec![0.0, 1.0]], &[1.0, f64::NAN]);
        assert!(matches!(e, Err(GeometryError::NonFinite { row: 1, .. })));
        let e = ExactPolytope::from_halfspaces(&[vec![0.0, 0.0]], &[-1.0]);
        assert!(matches!(
            e,
            Err(GeometryError::InfeasibleZeroRow { row: 0, .. })
        ));
        assert!(ExactPolytope::from_halfspaces(&[vec![1.0], vec![1.0, 2.0]], &[1.0, 1.0]).is_err());
        assert!(ExactPolytope::from_halfspaces(&[], &[]).is_err());
    }
}
