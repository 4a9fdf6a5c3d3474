//! Exact support values and margins over exact points (a polytope's vertices, from
//! [`super::vertices_exact`]): `h(c) = maxᵥ c·v`, and the largest excess
//! `maxᵥ maxᵢ (aᵢ·v − bᵢ)` of the points over another polytope's rows, in that
//! polytope's `f64` units. Over the vertices of `P` these are the support function of `P`
//! and the margin of `P ⊆ Q` (`≤ 0` iff contained), exactly.

use super::dyadic::{dyadic_rational, rational_lower_f64, rational_upper_f64, scaled_integers};
use super::point::ExactPoint;
use super::polytope::{dot, dot_bracket, lower_end, upper_end, ExactPolytope};
use super::walk::ExactVertices;
use crate::error::{check_dim, check_finite_vec};
use crate::{GeometryError, Result};
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::Zero;

/// `maxᵥ c·v` over the points, exactly, with the index of a maximiser (the first); `c` is
/// taken as the exact rational of its `f64` entries.
///
/// ```
/// use stmpc_geometry::exact::{support_exact, ExactPoint};
/// use num_rational::BigRational;
/// let pts = [ExactPoint::from_f64(&[1.0, 0.0]).unwrap(), ExactPoint::from_f64(&[0.0, 1.0]).unwrap()];
/// let (h, k) = support_exact(&pts, &[0.1, 0.2]).unwrap();
/// assert_eq!(k, 1);
/// assert_eq!(h, BigRational::from_float(0.2).unwrap());
/// ```
///
/// # Errors
/// [`GeometryError::EmptySet`] for no points; [`GeometryError::DimensionMismatch`],
/// [`GeometryError::NonFinite`] for a bad `c`.
pub fn support_exact(points: &[ExactPoint], c: &[f64]) -> Result<(BigRational, usize)> {
    if points.is_empty() {
        return Err(GeometryError::EmptySet {
            what: "support_exact: the point set",
        });
    }
    check_finite_vec("direction", c)?;
    for p in points {
        check_dim("direction length vs point dimension", c.len(), p.dim())?;
    }
    let (ints, e) = scaled_integers(c);
    let (value, weight, k) = support_fraction(points, c, &ints);
    let value =
        BigRational::new(value, weight.clone()) * dyadic_rational(BigInt::from(1u8), e as i64);
    Ok((value, k))
}

/// `maxᵥ c·v` over the points (non-empty, of `c`'s dimension) as the unreduced fraction
/// `(ints·x, w)` of the first maximiser `x / w` and its index; `ints` is `c` scaled to
/// integers ([`scaled_integers`]).
///
/// Filtered: a point whose bracket of `c·v` ([`dot_bracket`]) lies wholly below another
/// point's cannot be a maximiser, exactly; the rest (and every point whose bracket is not
/// finite) are compared exactly, in order, so that the first maximiser is the one the
/// unfiltered comparison finds.
fn support_fraction<'a>(
    points: &'a [ExactPoint],
    c: &[f64],
    ints: &[BigInt],
) -> (BigInt, &'a BigInt, usize) {
    let brackets: Vec<Option<(f64, f64)>> =
        points.iter().map(|p| dot_bracket(c, p.approx())).collect();
    let best_lower = brackets
        .iter()
        .flatten()
        .map(|&(v, e)| lower_end(v, e))
        .fold(f64::NEG_INFINITY, f64::max);
    let mut best: Option<(BigInt, usize)> = None;
    for (k, p) in points.iter().enumerate() {
        if brackets[k].is_some_and(|(v, e)| upper_end(v, e) < best_lower) {
            continue;
        }
        let v = dot(ints, p.numerators());
        let better = match &best {
            None => true,
            Some((bv, bk)) => &v * points[*bk].weight() > bv * p.weight(),
        };
        if better {
            best = Some((v, k));
        }
    }
    // the point reaching best_lower is never skipped, so best is set
    let (v, k) = best.unwrap_or_else(|| (BigInt::zero(), 0));
    (v, points[k].weight(), k)
}

/// `maxᵥ maxᵢ (aᵢ·v − bᵢ)` over the points `v` and the rows `i` of `q`, exactly, with
/// `(aᵢ, bᵢ)` the `f64` rows of `q` (not the integer rows of [`super::ExactRow`]):
/// `≤ 0` iff every point lies in `q`.
///
/// A floating-point bracket of every excess (with rigorous rounding-error bounds)
/// leaves the pairs that can reach the maximum; only those are evaluated exactly.
///
/// ```
/// use stmpc_geometry::exact::{max_violation_exact, rational_upper_f64, ExactPoint, ExactPolytope};
/// use stmpc_geometry::HPolytope;
/// let q = ExactPolytope::new(&HPolytope::from_box(&[0.0], &[1.0]).unwrap()).unwrap();
/// let pts = [ExactPoint::from_f64(&[0.25]).unwrap(), ExactPoint::from_f64(&[1.5]).unwrap()];
/// assert_eq!(rational_upper_f64(&max_violation_exact(&q, &pts).unwrap()), 0.5);
/// ```
///
/// # Errors
/// [`GeometryError::EmptySet`] for no points or a `q` without rows;
/// [`GeometryError::DimensionMismatch`] for a point of another dimension.
pub fn max_violation_exact(q: &ExactPolytope, points: &[ExactPoint]) -> Result<BigRational> {
    let zeros = vec![BigRational::zero(); q.n_rows()];
    max_violation_offset_exact(q, points, &zeros)
}

/// `maxᵥ maxᵢ (aᵢ·v − bᵢ + cᵢ)`: [`max_violation_exact`] with an exact offset `cᵢ` per
/// row of `q` (a support `h_D(aᵢ)`, for `v ⊕ D ⊆ q`), bracketed by the `f64` values
/// around it in the filter.
///
/// ```
/// use stmpc_geometry::exact::{max_violation_offset_exact, ExactPoint, ExactPolytope};
/// use stmpc_geometry::HPolytope;
/// use num_rational::BigRational;
/// let q = ExactPolytope::new(&HPolytope::from_box(&[0.0], &[1.0]).unwrap()).unwrap();
/// let pts = [ExactPoint::from_f64(&[0.75]).unwrap()];
/// let third = BigRational::new(1.into(), 3.into());
/// let m = max_violation_offset_exact(&q, &pts, &[third.clone(), third]).unwrap();
/// assert_eq!(m, BigRational::new(1.into(), 12.into()));
/// ```
///
/// # Errors
/// As [`max_violation_exact`], and [`GeometryError::DimensionMismatch`] for a number of
/// offsets other than the rows of `q`.
pub fn max_violation_offset_exact(
    q: &ExactPolytope,
    points: &[ExactPoint],
    offsets: &[BigRational],
) -> Result<BigRational> {
    if points.is_empty() || q.n_rows() == 0 {
        return Err(GeometryError::EmptySet {
            what: "max_violation_exact: the point set or the rows of q",
        });
    }
    check_dim("offsets vs rows of q", q.n_rows(), offsets.len())?;
    for p in points {
        check_dim("point dimension vs polytope dimension", q.dim(), p.dim())?;
    }
    // the f64 values below and above each offset
    let brackets: Vec<(f64, f64)> = offsets
        .iter()
        .map(|c| (rational_lower_f64(c), rational_upper_f64(c)))
        .collect();
    let mut best_lower = f64::NEG_INFINITY;
    let mut candidates: Vec<(usize, usize, f64)> = Vec::new();
    for (k, p) in points.iter().enumerate() {
        let finite = p.approx().iter().all(|v| v.is_finite());
        for (i, (clo, chi)) in brackets.iter().enumerate() {
            let bracket = if finite {
                q.slack_f64(i, p.approx())
            } else {
                None
            };
            let upper = match bracket {
                // −s ± err brackets aᵢ·v − bᵢ; two rounded additions more, with room
                Some((s, err)) => {
                    let lower = (-s - err) + clo;
                    best_lower = best_lower.max(lower - lower.abs() * 4.0 * f64::EPSILON);
                    let upper = (-s + err) + chi;
                    upper + upper.abs() * 4.0 * f64::EPSILON
                }
                None => f64::INFINITY,
            };
            if upper >= best_lower {
                candidates.push((k, i, upper));
            }
        }
    }
    let mut best: Option<Fraction> = None;
    for (k, i, _) in candidates
        .into_iter()
        .filter(|&(_, _, upper)| upper >= best_lower)
    {
        let f = Fraction::excess(q, i, &points[k]).plus(&offsets[i]);
        if best.as_ref().is_none_or(|b| f.greater_than(b)) {
            best = Some(f);
        }
    }
    best.map(Fraction::reduced).ok_or(GeometryError::EmptySet {
        what: "max_violation_exact: the point set or the rows of q",
    })
}

/// An exact rational `num / den` (`den > 0`) kept unreduced: the candidates of
/// [`max_violation_offset_exact`] are compared by cross-multiplication, and only the
/// largest pays for a gcd.
struct Fraction {
    num: BigInt,
    den: BigInt,
}

impl Fraction {
    /// `aᵢ·v − bᵢ` for the `f64` row `i` of `q`: the integer row's value `(a·x − b·w) / w`
    /// times its power of two `2^e`.
    fn excess(q: &ExactPolytope, i: usize, p: &ExactPoint) -> Self {
        let row = q.row(i);
        let (num, den) = (row.eval(p), p.weight().clone());
        let e = row.exponent();
        if e >= 0 {
            Fraction {
                num: num << (e as usize),
                den,
            }
        } else {
            Fraction {
                num,
                den: den << ((-e) as usize),
            }
        }
    }

    fn plus(self, c: &BigRational) -> Self {
        if c.is_zero() {
            return self;
        }
        Fraction {
            num: self.num * c.denom() + c.numer() * &self.den,
            den: self.den * c.denom(),
        }
    }

    fn greater_than(&self, other: &Fraction) -> bool {
        &self.num * &other.den > &other.num * &self.den
    }

    fn reduced(self) -> BigRational {
        BigRational::new(self.num, self.den)
    }
}

impl ExactVertices {
    /// [`support_exact`] over the vertices: the support function `h_P(c)`, exactly.
    ///
    /// # Errors
    /// As [`support_exact`].
    pub fn support(&self, c: &[f64]) -> Result<(BigRational, usize)> {
        support_exact(&self.vertices, c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_traits::{Signed, Zero};

    #[test]
    fn support_is_exact() {
        let pts = [
            ExactPoint::from_homogeneous(vec![BigInt::from(1), BigInt::from(1)], BigInt::from(3))
                .unwrap(),
            ExactPoint::from_f64(&[0.3333333333333333, 0.3333333333333333]).unwrap(),
        ];
        // (1/3, 1/3) beats its f64 rounding (which lies below 1/3) in direction (1, 1)
        let (h, k) = support_exact(&pts, &[1.0, 1.0]).unwrap();
        assert_eq!(
            (h, k),
            (BigRational::new(BigInt::from(2), BigInt::from(3)), 0)
        );
        // and loses in direction (−1, −1)
        assert_eq!(support_exact(&pts, &[-1.0, -1.0]).unwrap().1, 1);
        assert!(support_exact(&[], &[1.0]).is_err());
        assert!(support_exact(&pts, &[1.0]).is_err());
        assert!(support_exact(&pts, &[1.0, f64::NAN]).is_err());
    }

    /// The filters keep a point whose `f64` value lies below another's by less than its
    /// rounding error: with the error terms of [`dot_bracket`] and
    /// [`ExactPolytope::slack_f64`] dropped (the brackets' relative room alone), the
    /// points below would be skipped and both answers would be wrong.
    #[test]
    fn the_filters_keep_points_within_their_rounding_error() {
        let rat = |x: f64| BigRational::from_float(x).unwrap();
        let exact = |c: &[f64], p: &[f64]| -> BigRational {
            c.iter().zip(p).map(|(a, x)| rat(*a) * rat(*x)).sum()
        };
        // support: exactly c·p₁ > c·p₂, in f64 c·p₁ < c·p₂ by 5.7e−14 (the values are
        // 2.2e−11, the bracket ends' relative room 1e−26)
        let c = [0.501062013460999, -0.8138022776087832];
        let p1 = [668.5453627537998, 411.62662573973074];
        let p2 = [669.1762022177421, 412.0150366605042];
        assert!(exact(&c, &p1) > exact(&c, &p2));
        let float = |p: &[f64]| 0.0 + c[0] * p[0] + c[1] * p[1];
        assert!(float(&p2) - float(&p1) > 5e-14);
        let pts = [
            ExactPoint::from_f64(&p1).unwrap(),
            ExactPoint::from_f64(&p2).unwrap(),
        ];
        assert_eq!(support_exact(&pts, &c).unwrap(), (exact(&c, &p1), 0));
        // margin: p lies outside a·x ≤ b by 9.1e−16 exactly, while the f64 slack says
        // inside by 5.3e−15; the origin lies on −x₁ ≤ 0, in f64 and exactly
        let (a, b) = ([0.9490210452984823, 0.6840770978232318], 100.2483435044737);
        let p = [91.08104425755604, 20.188536818782993];
        let outside = exact(&a, &p) - rat(b);
        assert!(outside.is_positive());
        assert!(b - a[0] * p[0] - a[1] * p[1] > 5e-15);
        let q = ExactPolytope::from_halfspaces(&[a.to_vec(), vec![-1.0, 0.0]], &[b, 0.0]).unwrap();
        let pts = [
            ExactPoint::from_f64(&p).unwrap(),
            ExactPoint::from_f64(&[0.0, 0.0]).unwrap(),
        ];
        assert_eq!(max_violation_exact(&q, &pts).unwrap(), outside);
    }

    #[test]
    fn violation_is_in_the_f64_units() {
        // 0.1·x ≤ 0.30000000000000004 at x = 3: inside by 2.77…e−17, exactly
        let q = ExactPolytope::from_halfspaces(&[vec![0.1]], &[0.30000000000000004]).unwrap();
        let x = ExactPoint::from_f64(&[3.0]).unwrap();
        let v = max_violation_exact(&q, std::slice::from_ref(&x)).unwrap();
        let expected = BigRational::from_float(0.1).unwrap() * BigRational::from_integer(3.into())
            - BigRational::from_float(0.30000000000000004).unwrap();
        assert_eq!(v, expected);
        assert!(v < BigRational::zero());
        // a row scaled by 2^-1000 reports its value in its own (tiny) units
        let tiny = 2f64.powi(-1000);
        let q = ExactPolytope::from_halfspaces(&[vec![tiny], vec![1.0]], &[tiny, 1.0]).unwrap();
        let x = ExactPoint::from_f64(&[2.0]).unwrap();
        assert_eq!(
            max_violation_exact(&q, &[x]).unwrap(),
            BigRational::from_float(1.0).unwrap()
        );
    }
}
