//! Exact integer arithmetic on `f64` inputs, for predicates that decide safety.
//!
//! Every finite `f64` is a dyadic rational `m·2^e` with an integer `m`. A set of them,
//! scaled by `2^−e_min` (the smallest exponent among them), becomes a set of integers,
//! and any homogeneous polynomial predicate (an orientation, a comparison of squared
//! distances) keeps its sign under that common scaling. [`to_integers`] does the
//! conversion with [`num_bigint::BigInt`]; the predicates built on it
//! ([`orient`], and the separation test of [`super::separation`]) are exact for all
//! finite inputs, at the cost of big-integer work, so they run behind a floating-point
//! filter.

use num_bigint::BigInt;

/// `x = sign · m · 2^e` with `m < 2^53`: `(signed m, e)`; `(0, 0)` for zero.
fn decompose(x: f64) -> (i64, i32) {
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

/// The values scaled by one common power of two so that all are integers (exactly).
///
/// The caller must pass finite values; a non-finite value is mapped to zero, so callers
/// check finiteness first (the predicates of this module do).
pub fn to_integers(values: &[f64]) -> Vec<BigInt> {
    let parts: Vec<(i64, i32)> = values.iter().map(|&x| decompose(x)).collect();
    let e_min = parts
        .iter()
        .filter(|(m, _)| *m != 0)
        .map(|(_, e)| *e)
        .min()
        .unwrap_or(0);
    parts
        .iter()
        .map(|&(m, e)| BigInt::from(m) << ((e - e_min) as usize))
        .collect()
}

/// An exact point with integer coordinates (in a common scale).
pub type IntPoint = [BigInt; 2];

/// `(b − a) × (c − a)`: positive when `a, b, c` turn counter-clockwise.
pub fn cross_int(a: &IntPoint, b: &IntPoint, c: &IntPoint) -> BigInt {
    (&b[0] - &a[0]) * (&c[1] - &a[1]) - (&b[1] - &a[1]) * (&c[0] - &a[0])
}

/// Exact orientation of three `f64` points, in big integers: the sign of
/// `(b − a) × (c − a)` (`Greater`: counter-clockwise).
pub fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> std::cmp::Ordering {
    let v = to_integers(&[a[0], a[1], b[0], b[1], c[0], c[1]]);
    let [ax, ay, bx, by, cx, cy] = <[BigInt; 6]>::try_from(v).unwrap_or_default();
    cross_int(&[ax, ay], &[bx, by], &[cx, cy]).cmp(&BigInt::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let v = to_integers(&[0.75, -3.0, 0.0, 2f64.powi(-40)]);
        // 2^-40 = 2^52 · 2^-92 has the smallest exponent: everything is scaled by 2^92
        assert_eq!(v[3], BigInt::from(1u8) << 52usize);
        assert_eq!(v[0], BigInt::from(3u8) << 90usize);
        assert_eq!(v[1], -(BigInt::from(3u8) << 92usize));
        assert_eq!(v[2], BigInt::ZERO);
    }

    #[test]
    fn orient_decides_what_floating_point_cannot() {
        // c lies 1 ulp above the line through a and b
        let a = [0.5, 0.5];
        let b = [12.0, 12.0];
        let c = [24.0, 24.000000000000004];
        assert_eq!(orient(a, b, c), std::cmp::Ordering::Greater);
        assert_eq!(orient(a, b, [24.0, 24.0]), std::cmp::Ordering::Equal);
        assert_eq!(orient(a, c, b), std::cmp::Ordering::Less);
    }
}
