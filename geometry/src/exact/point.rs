//! [`ExactPoint`]: a rational point in homogeneous integer coordinates.

use super::dyadic::{round_to_f64, scaled_integers, Rounding};
use crate::error::check_finite_vec;
use crate::{GeometryError, Result};
use num_bigint::BigInt;
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};

/// A point of `ℚⁿ` in homogeneous integer coordinates `(x₁, …, xₙ ; w)` with `w > 0`:
/// the point `x / w`.
///
/// The coordinates are kept as computed (a vertex's are the minors of Cramer's rule, with
/// no gcd taken); equality is exact, by cross-multiplication (`xₖ·w' = x'ₖ·w`), so
/// `(2, 4 ; 2)` equals `(1, 2 ; 1)`. The nearest `f64` of every coordinate is computed
/// once, at construction ([`ExactPoint::to_f64`]).
///
/// ```
/// use num_bigint::BigInt;
/// use stmpc_geometry::exact::ExactPoint;
/// let p = ExactPoint::from_f64(&[0.5, -3.0]).unwrap();
/// let q = ExactPoint::from_homogeneous(vec![BigInt::from(-1), BigInt::from(6)], BigInt::from(-2)).unwrap();
/// assert_eq!(p, q);
/// assert_eq!(q.weight(), &BigInt::from(2));
/// assert_eq!(q.to_f64(), vec![0.5, -3.0]);
/// ```
#[derive(Debug, Clone)]
pub struct ExactPoint {
    x: Vec<BigInt>,
    w: BigInt,
    approx: Vec<f64>,
}

impl ExactPoint {
    /// The exact point of `f64` coordinates: the coordinates over their common power of
    /// two (`w = 2^k`, or `w = 1` for integer coordinates).
    ///
    /// # Errors
    /// [`GeometryError::NonFinite`] naming the coordinate, or
    /// [`GeometryError::ZeroDimension`] for an empty slice.
    pub fn from_f64(v: &[f64]) -> Result<Self> {
        if v.is_empty() {
            return Err(GeometryError::ZeroDimension { what: "ExactPoint" });
        }
        check_finite_vec("point", v)?;
        let (ints, e) = scaled_integers(v);
        let (x, w) = if e >= 0 {
            (
                ints.into_iter().map(|m| m << (e as usize)).collect(),
                BigInt::one(),
            )
        } else {
            (ints, BigInt::one() << ((-e) as usize))
        };
        Ok(ExactPoint {
            x,
            w,
            approx: v.iter().map(|&c| c + 0.0).collect(),
        })
    }

    /// The point `x / w`, with the signs flipped when `w < 0`.
    ///
    /// # Errors
    /// [`GeometryError::InvalidArgument`] if `w = 0`, [`GeometryError::ZeroDimension`]
    /// for empty `x`.
    pub fn from_homogeneous(x: Vec<BigInt>, w: BigInt) -> Result<Self> {
        if x.is_empty() {
            return Err(GeometryError::ZeroDimension { what: "ExactPoint" });
        }
        if w.is_zero() {
            return Err(GeometryError::InvalidArgument {
                what: "ExactPoint weight w",
                value: 0.0,
                reason: "must be non-zero (x / w is the point)",
            });
        }
        Ok(Self::new_unchecked(x, w))
    }

    /// [`ExactPoint::from_homogeneous`] for a non-zero `w` and non-empty `x`.
    pub(crate) fn new_unchecked(mut x: Vec<BigInt>, mut w: BigInt) -> Self {
        if w.is_negative() {
            w = -w;
            x.iter_mut().for_each(|c| *c = -std::mem::take(c));
        }
        let approx = x
            .iter()
            .map(|c| round_to_f64(c, &w, 0, Rounding::Nearest))
            .collect();
        ExactPoint { x, w, approx }
    }

    /// The dimension `n`.
    pub fn dim(&self) -> usize {
        self.x.len()
    }

    /// The numerators `x₁, …, xₙ`.
    pub fn numerators(&self) -> &[BigInt] {
        &self.x
    }

    /// The weight `w > 0`.
    pub fn weight(&self) -> &BigInt {
        &self.w
    }

    /// Coordinate `k`, `xₖ / w`, as a reduced rational.
    ///
    /// # Panics
    /// If `k ≥ n` (an index bug).
    pub fn coordinate(&self, k: usize) -> BigRational {
        BigRational::new(self.x[k].clone(), self.w.clone())
    }

    /// All coordinates as reduced rationals.
    pub fn coordinates(&self) -> Vec<BigRational> {
        (0..self.dim()).map(|k| self.coordinate(k)).collect()
    }

    /// The nearest `f64` of every coordinate (ties to even; `±∞` beyond `f64::MAX`).
    pub fn to_f64(&self) -> Vec<f64> {
        self.approx.clone()
    }

    /// [`ExactPoint::to_f64`], borrowed.
    pub fn approx(&self) -> &[f64] {
        &self.approx
    }

    /// The same point with the gcd of `x₁, …, xₙ, w` divided out (the canonical form:
    /// two points are equal iff their reduced forms have equal coordinates).
    pub fn reduced(&self) -> Self {
        let g = self.x.iter().fold(self.w.clone(), |g, c| g.gcd(c));
        ExactPoint {
            x: self.x.iter().map(|c| c / &g).collect(),
            w: &self.w / &g,
            approx: self.approx.clone(),
        }
    }
}

impl PartialEq for ExactPoint {
    fn eq(&self, other: &Self) -> bool {
        self.dim() == other.dim()
            && self
                .x
                .iter()
                .zip(&other.x)
                .all(|(a, b)| a * &other.w == b * &self.w)
    }
}

impl Eq for ExactPoint {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_f64_is_exact() {
        let p = ExactPoint::from_f64(&[0.1, 3.0, -0.0]).unwrap();
        assert_eq!(p.coordinate(0), super::super::dyadic::f64_to_rational(0.1));
        assert_eq!(p.coordinate(1), BigRational::from_integer(BigInt::from(3)));
        assert!(p.coordinate(2).is_zero());
        assert_eq!(p.to_f64(), vec![0.1, 3.0, 0.0]);
        let q = ExactPoint::from_f64(&[4.0, 8.0]).unwrap();
        assert_eq!(q.weight(), &BigInt::one());
        assert_eq!(q.numerators(), &[BigInt::from(4), BigInt::from(8)]);
    }

    #[test]
    fn equality_is_by_cross_multiplication() {
        let a =
            ExactPoint::from_homogeneous(vec![BigInt::from(2), BigInt::from(4)], BigInt::from(6))
                .unwrap();
        let b =
            ExactPoint::from_homogeneous(vec![BigInt::from(1), BigInt::from(2)], BigInt::from(3))
                .unwrap();
        let c =
            ExactPoint::from_homogeneous(vec![BigInt::from(1), BigInt::from(2)], BigInt::from(4))
                .unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(a.reduced().weight(), &BigInt::from(3));
        let third = ExactPoint::from_homogeneous(vec![BigInt::from(1)], BigInt::from(3)).unwrap();
        assert_eq!(third.to_f64(), vec![1.0 / 3.0]);
        assert_ne!(third, ExactPoint::from_f64(&[1.0 / 3.0]).unwrap());
    }

    #[test]
    fn bad_input_is_refused() {
        assert!(matches!(
            ExactPoint::from_f64(&[1.0, f64::NAN]),
            Err(GeometryError::NonFinite { col: 1, .. })
        ));
        assert!(ExactPoint::from_homogeneous(vec![BigInt::one()], BigInt::zero()).is_err());
        assert!(ExactPoint::from_f64(&[]).is_err());
    }
}
