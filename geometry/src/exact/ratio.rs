//! The exact ratio test: how far a point of the polyhedron can move along a direction,
//! and which rows stop it.
//!
//! From `v = x / w` along `d`, row `j` (integers `(a, b)`) stops the move at
//! `t = sⱼ / (w·gⱼ)`, with the slack `sⱼ = b·w − a·x ≥ 0` and the rate `gⱼ = a·d > 0`;
//! rows with `gⱼ ≤ 0` never do. The rows reaching the least `t` are found exactly by
//! comparing `sᵢ gⱼ` with `sⱼ gᵢ`, but only among the candidates a floating-point filter
//! leaves: each `tⱼ` is bracketed from the `f64` row, the rounded point and the rounded
//! direction with the error bounds of [`ExactPolytope::slacks`], and a row whose
//! lower bracket lies above the least upper bracket cannot reach the minimum.

use super::dyadic::{round_to_f64, Rounding};
use super::point::ExactPoint;
use super::polytope::{dot, ExactPolytope, Slacks};
use num_bigint::BigInt;
use num_traits::{Signed, Zero};

/// An exact direction with its rounded copy for the filters.
#[derive(Debug, Clone)]
pub(crate) struct Direction {
    pub(crate) d: Vec<BigInt>,
    /// `d · 2^−s` rounded to nearest, `s` the bit length of the largest entry.
    approx: Vec<f64>,
    nonzero: Vec<bool>,
}

impl Direction {
    pub(crate) fn new(d: Vec<BigInt>) -> Self {
        let shift = d.iter().map(BigInt::bits).max().unwrap_or(0) as i64;
        let one = BigInt::from(1u8);
        let approx = d
            .iter()
            .map(|c| round_to_f64(c, &one, -shift, Rounding::Nearest))
            .collect();
        let nonzero = d.iter().map(|c| !c.is_zero()).collect();
        Direction { d, approx, nonzero }
    }

    /// The direction as a unit `f64` vector (for reporting).
    pub(crate) fn unit_f64(&self) -> Vec<f64> {
        let norm = self.approx.iter().map(|v| v * v).sum::<f64>().sqrt();
        self.approx.iter().map(|v| v / norm).collect()
    }
}

/// The outcome of a ratio test.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Step {
    /// The rows (sorted) reaching the least step `t = slack / (w·rate)`.
    Blocked {
        rows: Vec<usize>,
        slack: BigInt,
        rate: BigInt,
    },
    /// No row stops the move: the ray stays in the polyhedron.
    Unbounded,
}

/// The ratio test from `v` along `d` over the rows `j` with `consider(j)`, each of which
/// `v` must satisfy (see the module docs); `slacks` are those at `v` of (at least) the
/// rows considered (`None`: none, every considered row is evaluated exactly).
pub(crate) fn ratio_test(
    p: &ExactPolytope,
    v: &ExactPoint,
    d: &Direction,
    consider: impl Fn(usize) -> bool,
    slacks: Option<&Slacks>,
) -> Step {
    let candidates = filter(p, d, &consider, slacks);
    let mut best: Option<(BigInt, BigInt)> = None;
    let mut rows = Vec::new();
    for j in candidates {
        let row = p.row(j);
        let rate = dot(row.a(), &d.d);
        if !rate.is_positive() {
            continue;
        }
        let slack = -row.eval(v);
        let order = match &best {
            None => std::cmp::Ordering::Less,
            Some((s, g)) => (&slack * g).cmp(&(s * &rate)),
        };
        match order {
            std::cmp::Ordering::Less => {
                best = Some((slack, rate));
                rows.clear();
                rows.push(j);
            }
            std::cmp::Ordering::Equal => rows.push(j),
            std::cmp::Ordering::Greater => {}
        }
    }
    match best {
        Some((slack, rate)) => Step::Blocked { rows, slack, rate },
        None => Step::Unbounded,
    }
}

/// The rows (sorted) that may stop the move, by the floating-point brackets of their
/// steps; all considered rows when there are no slacks.
fn filter(
    p: &ExactPolytope,
    d: &Direction,
    consider: &impl Fn(usize) -> bool,
    slacks: Option<&Slacks>,
) -> Vec<usize> {
    let Some(slacks) = slacks else {
        return (0..p.n_rows()).filter(|&j| consider(j)).collect();
    };
    const LOWER: f64 = 1.0 - 4.0 * f64::EPSILON;
    const UPPER: f64 = 1.0 + 4.0 * f64::EPSILON;
    const TINY: f64 = f64::from_bits(1 << 52); // 2^−1022
    let n = p.dim();
    // |aⱼ·d − ĝⱼ| ≤ (n + 4)·ε·‖aⱼ‖₁·max|d̂ₖ| plus underflows, as for the slacks
    let d_max = d.approx.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let per_norm = (n as f64 + 4.0) * f64::EPSILON * d_max + TINY;
    let fixed = (n as f64 + 2.0) * TINY;
    let mut rates = Vec::new();
    p.products(&d.approx, &mut rates);
    let mut least_upper = f64::INFINITY;
    let mut bracketed: Vec<(usize, f64)> = Vec::new();
    let mut unsure: Vec<usize> = Vec::new();
    for (j, (&g, &norm1)) in rates.iter().zip(p.norm1s()).enumerate() {
        let eg = norm1 * per_norm + fixed;
        if !(g.is_finite() && eg.is_finite()) {
            if consider(j) {
                unsure.push(j);
            }
            continue;
        }
        if g + eg <= 0.0 || !consider(j) {
            continue;
        }
        if g == 0.0 && exactly_orthogonal(p.row_f64(j).0, &d.nonzero) {
            continue;
        }
        match slacks.get(j) {
            Some((s, es)) if g - eg > 0.0 => {
                let lower = ((s - es).max(0.0) / (g + eg) * LOWER - TINY).max(0.0);
                if lower <= least_upper {
                    let upper = (s + es) / (g - eg) * UPPER + TINY;
                    least_upper = least_upper.min(upper);
                    bracketed.push((j, lower));
                }
            }
            _ => unsure.push(j),
        }
    }
    unsure.extend(
        bracketed
            .into_iter()
            .filter(|&(_, lower)| lower <= least_upper)
            .map(|(j, _)| j),
    );
    unsure.sort_unstable();
    unsure
}

/// Whether `a·d = 0` exactly because every term has a zero factor.
fn exactly_orthogonal(a: &[f64], nonzero: &[bool]) -> bool {
    a.iter().zip(nonzero).all(|(a, nz)| *a == 0.0 || !nz)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_are_found_exactly() {
        // from the origin along (1, 1): x ≤ 1 and y ≤ 1 stop it together, x + y ≤ 2.0000000000000004 just after
        let p = ExactPolytope::from_halfspaces(
            &[
                vec![1.0, 0.0],
                vec![0.0, 1.0],
                vec![1.0, 1.0],
                vec![-1.0, 0.0],
            ],
            &[1.0, 1.0, 2.0000000000000004, 0.0],
        )
        .unwrap();
        let v = ExactPoint::from_f64(&[0.0, 0.0]).unwrap();
        let d = Direction::new(vec![BigInt::from(1), BigInt::from(1)]);
        match ratio_test(&p, &v, &d, |_| true, p.slacks(v.approx()).as_ref()) {
            Step::Blocked { rows, .. } => assert_eq!(rows, vec![0, 1]),
            s => panic!("{s:?}"),
        }
        // along (−1, 0), only row 3 stops it (at t = 0)
        let d = Direction::new(vec![BigInt::from(-1), BigInt::from(0)]);
        match ratio_test(&p, &v, &d, |_| true, p.slacks(v.approx()).as_ref()) {
            Step::Blocked { rows, slack, .. } => {
                assert_eq!(rows, vec![3]);
                assert!(slack.is_zero());
            }
            s => panic!("{s:?}"),
        }
        // along (−1, 0) without row 3: nothing
        assert_eq!(
            ratio_test(&p, &v, &d, |j| j != 3, p.slacks(v.approx()).as_ref()),
            Step::Unbounded
        );
    }

    #[test]
    fn near_ties_are_told_apart() {
        // two rows stopping the move 2⁻⁶⁰ apart, and a huge direction
        let eps = 2f64.powi(-52);
        let p =
            ExactPolytope::from_halfspaces(&[vec![1.0, 0.0], vec![1.0, eps]], &[1.0, 1.0]).unwrap();
        let v = ExactPoint::from_f64(&[0.0, 0.0]).unwrap();
        let d = Direction::new(vec![
            BigInt::from(1) << 3000usize,
            BigInt::from(1) << 2992usize,
        ]);
        match ratio_test(&p, &v, &d, |_| true, p.slacks(v.approx()).as_ref()) {
            Step::Blocked { rows, .. } => assert_eq!(rows, vec![1]),
            s => panic!("{s:?}"),
        }
    }
}
