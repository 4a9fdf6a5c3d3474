//! Exact integer arithmetic on `f64` inputs, for predicates that decide safety.
//!
//! Every finite `f64` is a dyadic rational `m·2^e` with an integer `m`. A set of them,
//! scaled by `2^−e_min` (the smallest exponent among them), becomes a set of integers,
//! and any homogeneous polynomial predicate (an orientation, a comparison of squared
//! distances) keeps its sign under that common scaling. [`to_integers`] (from
//! [`crate::exact`], where the decomposition lives) does the conversion with
//! [`num_bigint::BigInt`]; the predicates built on it
//! ([`orient`], and the separation test of [`super::separation`]) are exact for all
//! finite inputs, at the cost of big-integer work, so they run behind a floating-point
//! filter.

use num_bigint::BigInt;

pub use crate::exact::to_integers;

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
