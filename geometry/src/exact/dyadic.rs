//! `f64` values as dyadic rationals, and rationals rounded back to `f64` in a stated
//! direction.
//!
//! Every finite `f64` is `m·2^e` with an integer `m` (`|m| < 2^53`). [`scaled_integers`]
//! writes a set of them over one common power of two, `xₖ = Xₖ·2^e` with integers `Xₖ`;
//! [`rational_upper_f64`] and [`rational_lower_f64`] go back, rounding up (down) to the
//! nearest `f64` at or above (below) a rational, through subnormals and past `f64::MAX`.

use num_bigint::{BigInt, BigUint};
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{Signed, Zero};

/// `x = sign · m · 2^e` with `m < 2^53`: `(signed m, e)`; `(0, 0)` for zero.
pub(crate) fn decompose(x: f64) -> (i64, i32) {
    let bits = x.to_bits();
    let exp_bits = ((bits >> 52) & 0x7ff) as i32;
    let frac = (bits & ((1u64 << 52) - 1)) as i64;
    let (m, e) = if exp_bits == 0 {
        (frac, -1074)
    } else {
        (frac | (1i64 << 52), exp_bits - 1075)
    };
    if m == 0 {
        return (0, 0);
    }
    (if x.is_sign_negative() { -m } else { m }, e)
}

/// [`decompose`] with an odd mantissa (`(0, 0)` for zero): the exponent is as large as
/// it can be.
fn decompose_odd(x: f64) -> (i64, i32) {
    let (m, e) = decompose(x);
    if m == 0 {
        return (0, 0);
    }
    let tz = m.trailing_zeros();
    (m >> tz, e + tz as i32)
}

/// The values as integers over one common power of two: `(X, e)` with `valuesₖ = Xₖ·2^e`
/// exactly, and `e` as large as it can be (the `Xₖ` share no factor 2; `e = 0` when all
/// values are zero).
///
/// The caller must pass finite values; a non-finite value is mapped to zero, so callers
/// check finiteness first.
pub fn scaled_integers(values: &[f64]) -> (Vec<BigInt>, i32) {
    let parts: Vec<(i64, i32)> = values.iter().map(|&x| decompose_odd(x)).collect();
    let e_min = parts
        .iter()
        .filter(|(m, _)| *m != 0)
        .map(|(_, e)| *e)
        .min()
        .unwrap_or(0);
    let ints = parts
        .iter()
        .map(|&(m, e)| BigInt::from(m) << ((e - e_min) as usize))
        .collect();
    (ints, e_min)
}

/// The values scaled by one common power of two so that all are integers (exactly):
/// [`scaled_integers`] without the exponent.
///
/// The caller must pass finite values; a non-finite value is mapped to zero, so callers
/// check finiteness first (the predicates of [`crate::planar::exact`] do).
pub fn to_integers(values: &[f64]) -> Vec<BigInt> {
    scaled_integers(values).0
}

/// The exact value of a finite `f64` as a rational (`0` for non-finite input, which
/// callers exclude).
#[cfg(test)]
pub(crate) fn f64_to_rational(x: f64) -> BigRational {
    let (m, e) = decompose(x);
    dyadic_rational(BigInt::from(m), e as i64)
}

/// `m · 2^e` as a reduced rational.
pub(crate) fn dyadic_rational(m: BigInt, e: i64) -> BigRational {
    if e >= 0 {
        BigRational::from_integer(m << (e as usize))
    } else {
        BigRational::new(m, BigInt::from(1u8) << ((-e) as usize))
    }
}

/// A dyadic rational `m·2^e` held as such: exact sums, differences and products of
/// `f64` values with no gcd (every finite `f64` is dyadic, and so are their sums and
/// products).
///
/// ```
/// use num_rational::BigRational;
/// use stmpc_geometry::exact::Dyadic;
/// // 0.1·0.2 + 0.3·0.3 exactly, not the rounded 0.11
/// let d = Dyadic::dot(&[0.1, 0.3], &[0.2, 0.3]);
/// let want = BigRational::from_float(0.1).unwrap() * BigRational::from_float(0.2).unwrap()
///     + BigRational::from_float(0.3).unwrap() * BigRational::from_float(0.3).unwrap();
/// assert_eq!(d.to_rational(), want);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dyadic {
    m: BigInt,
    e: i64,
}

impl Dyadic {
    /// Zero.
    pub fn zero() -> Self {
        Dyadic {
            m: BigInt::zero(),
            e: 0,
        }
    }

    /// The exact value of a finite `f64` (zero for a non-finite one, which callers
    /// exclude).
    pub fn from_f64(x: f64) -> Self {
        let (m, e) = decompose(x);
        Dyadic {
            m: BigInt::from(m),
            e: e as i64,
        }
    }

    /// `x·y` exactly, for finite `x, y`.
    pub fn product(x: f64, y: f64) -> Self {
        let ((p, ep), (q, eq)) = (decompose(x), decompose(y));
        Dyadic {
            m: BigInt::from(i128::from(p) * i128::from(q)),
            e: ep as i64 + eq as i64,
        }
    }

    /// `Σₖ aₖ·bₖ` exactly, for finite entries.
    pub fn dot(a: &[f64], b: &[f64]) -> Self {
        a.iter()
            .zip(b)
            .fold(Dyadic::zero(), |s, (x, y)| s + Dyadic::product(*x, *y))
    }

    /// `|self|`.
    pub fn abs(self) -> Self {
        Dyadic {
            m: self.m.abs(),
            e: self.e,
        }
    }

    /// The value as a reduced rational: the odd part of `m` over a power of two, with no
    /// gcd taken.
    pub fn to_rational(&self) -> BigRational {
        if self.m.is_zero() {
            return BigRational::zero();
        }
        let tz = self.m.trailing_zeros().unwrap_or(0) as i64;
        let (m, e) = (&self.m >> (tz as usize), self.e + tz);
        if e >= 0 {
            BigRational::from_integer(m << (e as usize))
        } else {
            BigRational::new_raw(m, BigInt::from(1u8) << ((-e) as usize))
        }
    }
}

impl std::ops::Add for Dyadic {
    type Output = Dyadic;
    fn add(self, other: Dyadic) -> Dyadic {
        if self.m.is_zero() {
            return other;
        }
        if other.m.is_zero() {
            return self;
        }
        let e = self.e.min(other.e);
        Dyadic {
            m: (self.m << ((self.e - e) as usize)) + (other.m << ((other.e - e) as usize)),
            e,
        }
    }
}

impl std::ops::Neg for Dyadic {
    type Output = Dyadic;
    fn neg(self) -> Dyadic {
        Dyadic {
            m: -self.m,
            e: self.e,
        }
    }
}

impl std::ops::Sub for Dyadic {
    type Output = Dyadic;
    fn sub(self, other: Dyadic) -> Dyadic {
        self + (-other)
    }
}

/// The direction in which [`round_to_f64`] rounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Rounding {
    /// To the nearest `f64`, ties to even (infinite past `f64::MAX` as IEEE 754 does).
    Nearest,
    /// To the smallest `f64` at or above the value (`+∞` above `f64::MAX`).
    Up,
    /// To the largest `f64` at or below the value (`−∞` below `−f64::MAX`).
    Down,
}

/// The smallest `f64` at or above `q`: `+∞` when `q > f64::MAX`, and `0.0` for
/// `−2^−1074 < q ≤ 0`.
///
/// ```
/// use num_bigint::BigInt;
/// use num_rational::BigRational;
/// use stmpc_geometry::exact::{rational_lower_f64, rational_upper_f64};
/// let third = BigRational::new(BigInt::from(1), BigInt::from(3));
/// let (lo, hi) = (rational_lower_f64(&third), rational_upper_f64(&third));
/// assert!(lo < hi && (lo == 1.0 / 3.0 || hi == 1.0 / 3.0));
/// let quarter = BigRational::new(BigInt::from(1), BigInt::from(4));
/// assert_eq!(rational_upper_f64(&quarter), 0.25);
/// assert_eq!(rational_lower_f64(&quarter), 0.25);
/// ```
pub fn rational_upper_f64(q: &BigRational) -> f64 {
    round_to_f64(q.numer(), q.denom(), 0, Rounding::Up)
}

/// The largest `f64` at or below `q`: `−∞` when `q < −f64::MAX`, and `0.0` for
/// `0 ≤ q < 2^−1074`. See [`rational_upper_f64`].
pub fn rational_lower_f64(q: &BigRational) -> f64 {
    round_to_f64(q.numer(), q.denom(), 0, Rounding::Down)
}

/// The `f64` nearest to `q` (ties to even).
pub fn rational_nearest_f64(q: &BigRational) -> f64 {
    round_to_f64(q.numer(), q.denom(), 0, Rounding::Nearest)
}

/// How the magnitude is rounded.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Magnitude {
    Nearest,
    Away,
    Toward,
}

/// `num / den · 2^exp2` rounded to an `f64` in direction `mode`; `den` must be non-zero
/// (its sign is taken into account). Zero results are `+0.0`.
///
/// The quotient is computed to 55–56 bits with a sticky remainder, then cut at the
/// `f64` grid of its binade (at `2^−1074` for subnormals), so that every mode rounds
/// once, from the exact value.
pub(crate) fn round_to_f64(num: &BigInt, den: &BigInt, exp2: i64, mode: Rounding) -> f64 {
    if num.is_zero() || den.is_zero() {
        return 0.0;
    }
    let negative = num.is_negative() != den.is_negative();
    let magnitude = match (mode, negative) {
        (Rounding::Nearest, _) => Magnitude::Nearest,
        (Rounding::Up, false) | (Rounding::Down, true) => Magnitude::Away,
        _ => Magnitude::Toward,
    };
    let r = round_magnitude(num.magnitude(), den.magnitude(), exp2, magnitude);
    if r == 0.0 {
        0.0
    } else if negative {
        -r
    } else {
        r
    }
}

/// [`round_to_f64`] of `a / b · 2^exp2` for positive `a, b`.
fn round_magnitude(a: &BigUint, b: &BigUint, exp2: i64, mode: Magnitude) -> f64 {
    // a / b ∈ [2^(e−1), 2^(e+1)); q = ⌊a·2^k / b⌋ ∈ [2^54, 2^56)
    let e = a.bits() as i64 - b.bits() as i64;
    let k = 55 - e;
    let (q, sticky) = if b.bits() == b.trailing_zeros().map_or(0, |t| t + 1) {
        // b = 2^t: shifts only
        let shift = k - (b.bits() as i64 - 1);
        if shift >= 0 {
            (a << (shift as usize), false)
        } else {
            let sticky = a.trailing_zeros().is_some_and(|t| t < (-shift) as u64);
            (a >> ((-shift) as usize), sticky)
        }
    } else if k >= 0 {
        let (q, rem) = (a << (k as usize)).div_rem(b);
        (q, !rem.is_zero())
    } else {
        let (q, rem) = a.div_rem(&(b << ((-k) as usize)));
        (q, !rem.is_zero())
    };
    let len = q.bits() as i64;
    // the value is (q + f)·2^(exp2 − k) with f ∈ [0, 1); its ulp is 2^ulp
    let ulp = (len - 53 + exp2 - k).max(-1074);
    let drop = ulp - (exp2 - k);
    let (mantissa, above) = if drop > len + 1 {
        // every bit goes, and what goes is less than half an ulp (but not zero)
        (0u64, Remainder::BelowHalf)
    } else {
        let drop = drop as usize;
        let kept: BigUint = &q >> drop;
        let low = &q - (&kept << drop);
        let half = BigUint::from(1u8) << (drop - 1);
        let above = match low.cmp(&half) {
            std::cmp::Ordering::Less if low.is_zero() && !sticky => Remainder::Zero,
            std::cmp::Ordering::Less => Remainder::BelowHalf,
            std::cmp::Ordering::Equal if !sticky => Remainder::Half,
            _ => Remainder::AboveHalf,
        };
        (u64::try_from(&kept).unwrap_or(u64::MAX), above)
    };
    let up = match (mode, above) {
        (_, Remainder::Zero) | (Magnitude::Toward, _) => false,
        (Magnitude::Away, _) => true,
        (Magnitude::Nearest, Remainder::AboveHalf) => true,
        (Magnitude::Nearest, Remainder::Half) => mantissa & 1 == 1,
        (Magnitude::Nearest, Remainder::BelowHalf) => false,
    };
    let r = ldexp((mantissa + u64::from(up)) as f64, ulp);
    if r.is_infinite() && mode == Magnitude::Toward {
        f64::MAX
    } else {
        r
    }
}

/// What is cut off below the kept bits, in units of the kept ulp.
#[derive(Clone, Copy)]
enum Remainder {
    Zero,
    BelowHalf,
    Half,
    AboveHalf,
}

/// `m · 2^e` for an integer `m < 2^54`, exact whenever the result is representable
/// (`+∞` past `f64::MAX`).
fn ldexp(m: f64, e: i64) -> f64 {
    if m == 0.0 {
        return 0.0;
    }
    if e > 2200 {
        return f64::INFINITY;
    }
    let (mut x, mut e) = (m, e.max(-2200));
    while e > 1023 {
        x *= f64::from_bits(0x7fe << 52); // 2^1023
        e -= 1023;
    }
    while e < -1022 {
        x *= f64::MIN_POSITIVE; // 2^−1022
        e += 1022;
    }
    x * f64::from_bits(((e + 1023) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ratio(p: i64, q: i64) -> BigRational {
        BigRational::new(BigInt::from(p), BigInt::from(q))
    }

    fn pow2(e: i64) -> BigRational {
        dyadic_rational(BigInt::from(1u8), e)
    }

    /// The next `f64` above a finite `x`.
    fn next_up(x: f64) -> f64 {
        if x == 0.0 {
            f64::from_bits(1)
        } else if x > 0.0 {
            f64::from_bits(x.to_bits() + 1)
        } else {
            f64::from_bits(x.to_bits() - 1)
        }
    }

    /// `lo ≤ q ≤ hi` with `hi` the next `f64` above `lo` (or both equal to `q`).
    fn assert_brackets(q: &BigRational) {
        let (lo, hi) = (rational_lower_f64(q), rational_upper_f64(q));
        if lo.is_finite() {
            assert!(f64_to_rational(lo) <= *q, "{lo} above {q}");
        }
        if hi.is_finite() {
            assert!(f64_to_rational(hi) >= *q, "{hi} below {q}");
        }
        if lo.is_finite() && hi.is_finite() {
            if f64_to_rational(lo) == *q {
                assert_eq!(lo, hi);
            } else {
                assert_eq!(next_up(lo), hi, "{q}: {lo} and {hi} are not neighbours");
            }
        }
    }

    #[test]
    fn decompose_reconstructs_the_value() {
        for x in [
            1.0,
            -0.1,
            3.5e-310,
            f64::MIN_POSITIVE,
            -1e300,
            f64::MAX,
            0.0,
            -0.0,
        ] {
            let (m, e) = decompose(x);
            assert_eq!(m as f64 * 2f64.powi(e), x, "{x}");
            assert!(m.unsigned_abs() < 1 << 53);
        }
    }

    #[test]
    fn common_scaling_keeps_ratios() {
        let (v, e) = scaled_integers(&[0.75, -3.0, 0.0, 2f64.powi(-40)]);
        // 2^-40 has the smallest exponent: everything is scaled by 2^40
        assert_eq!(e, -40);
        assert_eq!(v[3], BigInt::from(1u8));
        assert_eq!(v[0], BigInt::from(3u8) << 38usize);
        assert_eq!(v[1], -(BigInt::from(3u8) << 40usize));
        assert_eq!(v[2], BigInt::ZERO);
        assert_eq!(scaled_integers(&[0.0, -0.0]), (vec![BigInt::ZERO; 2], 0));
        assert_eq!(scaled_integers(&[6.0, 4.0]).1, 1);
    }

    #[test]
    fn thirds_round_both_ways() {
        for q in [ratio(1, 3), ratio(-1, 3), ratio(2, 3), ratio(-7, 3)] {
            assert_brackets(&q);
            assert!(rational_lower_f64(&q) < rational_upper_f64(&q));
        }
        assert_eq!(rational_nearest_f64(&ratio(1, 3)), 1.0 / 3.0);
        assert_eq!(rational_nearest_f64(&ratio(-1, 3)), -1.0 / 3.0);
        assert_eq!(rational_upper_f64(&ratio(-1, 3)), -(1.0f64 / 3.0));
        assert_eq!(rational_lower_f64(&ratio(1, 3)), 1.0 / 3.0);
    }

    #[test]
    fn below_the_subnormals_and_above_the_largest() {
        let tiny = pow2(-1100);
        assert_eq!(rational_upper_f64(&tiny), f64::from_bits(1));
        assert_eq!(rational_lower_f64(&tiny), 0.0);
        assert_eq!(rational_nearest_f64(&tiny), 0.0);
        let neg_tiny = -tiny.clone();
        assert_eq!(rational_upper_f64(&neg_tiny), 0.0);
        assert_eq!(rational_lower_f64(&neg_tiny), -f64::from_bits(1));
        // half the smallest subnormal: a tie, to even (zero); just above it: up
        assert_eq!(rational_nearest_f64(&pow2(-1075)), 0.0);
        let above_half = pow2(-1075) + pow2(-1200);
        assert_eq!(rational_nearest_f64(&above_half), f64::from_bits(1));
        // subnormals in between are exact
        let sub = BigRational::from_integer(BigInt::from(12345)) * pow2(-1074);
        assert_eq!(rational_upper_f64(&sub), f64::from_bits(12345));
        assert_eq!(rational_lower_f64(&sub), f64::from_bits(12345));
        let huge = pow2(1100);
        assert_eq!(rational_upper_f64(&huge), f64::INFINITY);
        assert_eq!(rational_lower_f64(&huge), f64::MAX);
        assert_eq!(rational_nearest_f64(&huge), f64::INFINITY);
        assert_eq!(rational_lower_f64(&-huge.clone()), f64::NEG_INFINITY);
        assert_eq!(rational_upper_f64(&-huge), -f64::MAX);
        let max = f64_to_rational(f64::MAX);
        assert_eq!(rational_upper_f64(&max), f64::MAX);
        let just_above = max + pow2(900);
        assert_eq!(rational_upper_f64(&just_above), f64::INFINITY);
        assert_eq!(rational_lower_f64(&just_above), f64::MAX);
        assert_eq!(rational_nearest_f64(&just_above), f64::MAX);
        for q in [
            pow2(-1100) * ratio(1, 3),
            pow2(-1030) * ratio(5, 7),
            pow2(1000) * ratio(10, 3),
        ] {
            assert_brackets(&q);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Nearest rounding agrees with IEEE division of exact `f64` operands, and the
        /// directed roundings bracket the quotient with neighbouring `f64`s.
        #[test]
        fn rounding_brackets_quotients(p in -(1i64 << 53)..(1i64 << 53), q in 1i64..(1i64 << 53), e in -1100i64..1100) {
            let r = ratio(p, q);
            prop_assert_eq!(rational_nearest_f64(&r), p as f64 / q as f64);
            assert_brackets(&(r.clone() * pow2(e)));
            let x = f64_to_rational(p as f64 / q as f64);
            prop_assert_eq!(rational_upper_f64(&x), p as f64 / q as f64);
            prop_assert_eq!(rational_lower_f64(&x), p as f64 / q as f64);
        }

        /// Every finite `f64` is its own rounding, and `scaled_integers` reconstructs it.
        #[test]
        fn f64_round_trips(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            prop_assume!(x.is_finite());
            let q = f64_to_rational(x);
            prop_assert_eq!(rational_nearest_f64(&q), x);
            prop_assert_eq!(rational_upper_f64(&q), x);
            prop_assert_eq!(rational_lower_f64(&q), x);
            let (ints, e) = scaled_integers(&[x, 1.5]);
            prop_assert_eq!(dyadic_rational(ints[0].clone(), e as i64), q);
        }
    }
}
