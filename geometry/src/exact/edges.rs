//! The edge directions at a vertex: the extreme rays of its tangent cone
//! `C = {d : aⱼ·d ≤ 0 for every row j tight at v}`, exactly.
//!
//! The tight rows have rank `n`, so `C` is pointed and each extreme ray lies on `n − 1`
//! linearly independent tight hyperplanes: it is the line `null(S)` of some
//! `(n − 1)`-subset `S` of rank `n − 1`, oriented into `C`. Conversely, if one
//! orientation `d` of such a line lies in `C`, it is an extreme ray: the tight rows with
//! `aⱼ·d = 0` contain `S`, so they have rank `n − 1`.
//!
//! * Simple vertex (`k = n` tight rows, a basis): the `n` rays drop one row each, and
//!   the dropped row orients them.
//! * Degenerate vertex (`k > n`): the subsets `S` are enumerated depth-first in the
//!   order of the rows, pruned when a row adds no rank; a subset inside the zero set
//!   `{j : aⱼ·d = 0}` of a line already met gives that line again and is skipped. Up to
//!   `C(k, n − 1)` subsets: `k` is capped ([`super::ExactLimits::max_tight_rows`]).

use super::echelon::Echelon;
use super::polytope::{dot, sign_of, ExactPolytope};
use crate::{Deadline, GeometryError, Result};
use num_bigint::BigInt;
use std::cmp::Ordering;

/// An extreme ray of a tangent cone.
#[derive(Debug, Clone)]
pub(crate) struct Ray {
    /// `n − 1` independent tight rows spanning the ray's orthogonal complement.
    pub(crate) basis: Vec<usize>,
    /// The tight rows with `aⱼ·d = 0` (sorted): tight along the whole edge.
    pub(crate) zero: Vec<usize>,
    /// The direction.
    pub(crate) d: Vec<BigInt>,
}

/// The extreme rays of the tangent cone of the tight rows `tight` (sorted, of rank `n`).
///
/// # Errors
/// [`GeometryError::TooLarge`] when more than `max_tight` rows are tight;
/// [`GeometryError::Interrupted`] at the deadline.
pub(crate) fn rays(
    p: &ExactPolytope,
    tight: &[usize],
    max_tight: usize,
    deadline: &Deadline,
) -> Result<Vec<Ray>> {
    if tight.len() == p.dim() {
        return Ok(simple_rays(p, tight));
    }
    if tight.len() > max_tight {
        return Err(GeometryError::TooLarge {
            what: "exact vertex enumeration: rows tight at a degenerate vertex (ExactLimits.max_tight_rows)",
            size: tight.len(),
            cap: max_tight,
        });
    }
    let mut search = Search {
        p,
        tight,
        lines: Vec::new(),
        rays: Vec::new(),
        chosen: Vec::with_capacity(p.dim()),
        leaves: 0,
        deadline,
    };
    search.descend(0, &Echelon::new(p.dim(), p.dim()))?;
    Ok(search.rays)
}

/// The rays of a basis: drop one row, orient away from it.
fn simple_rays(p: &ExactPolytope, tight: &[usize]) -> Vec<Ray> {
    let n = p.dim();
    let mut out = Vec::with_capacity(n);
    for (k, &dropped) in tight.iter().enumerate() {
        let basis: Vec<usize> = tight.iter().copied().filter(|&j| j != dropped).collect();
        let mut e = Echelon::new(n, n);
        let independent = basis.iter().all(|&j| e.try_add(p.row(j).a().to_vec()));
        let Some(mut d) = e.kernel().filter(|_| independent) else {
            continue;
        };
        match sign_of(&dot(p.row(tight[k]).a(), &d)) {
            Ordering::Greater => d.iter_mut().for_each(|c| *c = -std::mem::take(c)),
            Ordering::Less => {}
            Ordering::Equal => continue,
        }
        out.push(Ray {
            zero: basis.clone(),
            basis,
            d,
        });
    }
    out
}

/// The depth-first search of a degenerate vertex's rays.
struct Search<'a> {
    p: &'a ExactPolytope,
    tight: &'a [usize],
    /// Zero sets of the lines met (rays or not).
    lines: Vec<Vec<usize>>,
    rays: Vec<Ray>,
    chosen: Vec<usize>,
    leaves: usize,
    deadline: &'a Deadline,
}

impl Search<'_> {
    fn descend(&mut self, start: usize, e: &Echelon) -> Result<()> {
        let need = self.p.dim() - 1;
        if e.rank() == need {
            return self.leaf(e);
        }
        for idx in start..self.tight.len() {
            if self.tight.len() - idx < need - e.rank() {
                break;
            }
            let j = self.tight[idx];
            let mut next = e.clone();
            if next.try_add(self.p.row(j).a().to_vec()) {
                self.chosen.push(j);
                let r = self.descend(idx + 1, &next);
                self.chosen.pop();
                r?;
            }
        }
        Ok(())
    }

    fn leaf(&mut self, e: &Echelon) -> Result<()> {
        self.leaves += 1;
        if self.leaves % 256 == 0 {
            self.deadline
                .check("exact vertex enumeration (rays of a degenerate vertex)")?;
        }
        if self.lines.iter().any(|z| is_subset(&self.chosen, z)) {
            return Ok(());
        }
        let Some(mut d) = e.kernel() else {
            return Ok(());
        };
        let rates: Vec<Ordering> = self
            .tight
            .iter()
            .map(|&j| sign_of(&dot(self.p.row(j).a(), &d)))
            .collect();
        let zero: Vec<usize> = self
            .tight
            .iter()
            .zip(&rates)
            .filter(|(_, r)| **r == Ordering::Equal)
            .map(|(&j, _)| j)
            .collect();
        self.lines.push(zero.clone());
        let (up, down) = (
            rates.contains(&Ordering::Greater),
            rates.contains(&Ordering::Less),
        );
        match (up, down) {
            (true, true) | (false, false) => return Ok(()),
            (true, false) => d.iter_mut().for_each(|c| *c = -std::mem::take(c)),
            (false, true) => {}
        }
        self.rays.push(Ray {
            basis: self.chosen.clone(),
            zero,
            d,
        });
        Ok(())
    }
}

/// `a ⊆ b` for sorted slices.
fn is_subset(a: &[usize], b: &[usize]) -> bool {
    let mut it = b.iter();
    a.iter().all(|x| it.any(|y| y == x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_apex_of_a_square_pyramid_has_four_rays() {
        // apex (0, 0, 1) of {z ≥ 0, ±x + z ≤ 1, ±y + z ≤ 1}: four lateral facets tight
        let p = ExactPolytope::from_halfspaces(
            &[
                vec![0.0, 0.0, -1.0],
                vec![1.0, 0.0, 1.0],
                vec![-1.0, 0.0, 1.0],
                vec![0.0, 1.0, 1.0],
                vec![0.0, -1.0, 1.0],
            ],
            &[0.0, 1.0, 1.0, 1.0, 1.0],
        )
        .unwrap();
        let r = rays(&p, &[1, 2, 3, 4], 10, &Deadline::NONE).unwrap();
        assert_eq!(r.len(), 4);
        for ray in &r {
            // towards a base corner: (±1, ±1, −1)
            assert!(ray.d.iter().all(|c| c.magnitude() == ray.d[2].magnitude()));
            assert_eq!(ray.zero.len(), 2);
        }
        assert!(matches!(
            rays(&p, &[1, 2, 3, 4], 3, &Deadline::NONE),
            Err(GeometryError::TooLarge {
                size: 4,
                cap: 3,
                ..
            })
        ));
    }

    #[test]
    fn subsets() {
        assert!(is_subset(&[1, 3], &[0, 1, 2, 3]));
        assert!(!is_subset(&[1, 4], &[0, 1, 2, 3]));
        assert!(is_subset(&[], &[0]));
    }
}
