//! Fraction-free (Bareiss) row echelon forms, built one row at a time, and the
//! generator of a one-dimensional kernel.
//!
//! Bareiss' elimination updates a row against pivot row `i` by
//! `r ← (πᵢ·r − r[pᵢ]·rowᵢ) / πᵢ₋₁`, where `πᵢ` is the pivot of row `i` (and `π₋₁ = 1`).
//! By Sylvester's identity every entry is then a minor of the original rows, so the
//! division is exact and the entries grow no larger than the minors (Hadamard's bound).
//! A row arriving late goes through the same updates as it would have at the start, so
//! the form is built incrementally: [`Echelon::try_add`] keeps a row that is independent
//! of the rows kept so far. With `r` pivots in `r + 1` columns, the kernel is a line;
//! [`Echelon::kernel`] returns the integer generator whose free coordinate is the last
//! pivot (`± det` of the pivot block): by Cramer's rule, the generator of signed maximal
//! minors.

use num_bigint::BigInt;
use num_traits::{One, Zero};

/// A fraction-free row echelon form (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Echelon {
    cols: usize,
    /// Columns `0..pivotable` may hold pivots (the others are right-hand sides).
    pivotable: usize,
    rows: Vec<Vec<BigInt>>,
    pivots: Vec<usize>,
}

impl Echelon {
    /// An empty form for rows of `cols` entries, pivots in the first `pivotable` columns.
    pub(crate) fn new(cols: usize, pivotable: usize) -> Self {
        Echelon {
            cols,
            pivotable: pivotable.min(cols),
            rows: Vec::with_capacity(pivotable),
            pivots: Vec::with_capacity(pivotable),
        }
    }

    /// The number of rows kept (the rank of the rows offered, on the pivotable columns).
    pub(crate) fn rank(&self) -> usize {
        self.rows.len()
    }

    /// The pivotable columns without a pivot.
    pub(crate) fn free_columns(&self) -> Vec<usize> {
        (0..self.pivotable)
            .filter(|c| !self.pivots.contains(c))
            .collect()
    }

    /// Reduces `row` against the kept rows and keeps it if it has a non-zero entry left
    /// in a pivotable column; returns whether it was kept.
    pub(crate) fn try_add(&mut self, mut row: Vec<BigInt>) -> bool {
        debug_assert_eq!(row.len(), self.cols);
        let one = BigInt::one();
        for (i, (prow, &p)) in self.rows.iter().zip(&self.pivots).enumerate() {
            let prev = if i == 0 {
                &one
            } else {
                &self.rows[i - 1][self.pivots[i - 1]]
            };
            let pivot = &prow[p];
            let factor = std::mem::take(&mut row[p]);
            for (c, entry) in row.iter_mut().enumerate() {
                if c == p {
                    continue;
                }
                let mut v = pivot * &*entry;
                if !factor.is_zero() && !prow[c].is_zero() {
                    v -= &factor * &prow[c];
                }
                *entry = if prev.is_one() { v } else { v / prev };
            }
        }
        match row[..self.pivotable].iter().position(|v| !v.is_zero()) {
            Some(p) => {
                self.rows.push(row);
                self.pivots.push(p);
                true
            }
            None => false,
        }
    }

    /// The integer generator of the kernel when it is a line (`rank = cols − 1`), with
    /// the free coordinate equal to the last pivot; `None` otherwise.
    pub(crate) fn kernel(&self) -> Option<Vec<BigInt>> {
        if self.rank() + 1 != self.cols {
            return None;
        }
        let free = (0..self.cols).find(|c| !self.pivots.contains(c))?;
        let mut x = vec![BigInt::zero(); self.cols];
        x[free] = match self.rows.last() {
            Some(r) => r[self.pivots[self.rank() - 1]].clone(),
            None => BigInt::one(),
        };
        for i in (0..self.rank()).rev() {
            let (row, p) = (&self.rows[i], self.pivots[i]);
            let acc: BigInt = (0..self.cols)
                .filter(|&c| c != p && !row[c].is_zero() && !x[c].is_zero())
                .map(|c| &row[c] * &x[c])
                .sum();
            x[p] = -(acc / &row[p]);
        }
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ints(v: &[i64]) -> Vec<BigInt> {
        v.iter().map(|&x| BigInt::from(x)).collect()
    }

    fn dot(a: &[BigInt], b: &[BigInt]) -> BigInt {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    #[test]
    fn kernel_of_a_full_rank_system_is_cramers() {
        // 2x + y = 5, x − 3y = −1  →  (x, y) = (2, 1); as [A | −b]
        let mut e = Echelon::new(3, 2);
        assert!(e.try_add(ints(&[2, 1, -5])));
        assert!(e.try_add(ints(&[1, -3, 1])));
        let k = e.kernel().unwrap();
        // w = det A = −7 up to sign; x / w = (2, 1)
        assert_eq!(&k[0] * 1, &k[2] * 2);
        assert_eq!(&k[1], &k[2]);
        assert_eq!(k[2].magnitude(), &7u8.into());
    }

    #[test]
    fn dependent_rows_are_refused() {
        let mut e = Echelon::new(4, 3);
        assert!(e.try_add(ints(&[1, 2, 3, 1])));
        assert!(!e.try_add(ints(&[2, 4, 6, 5])));
        assert!(e.try_add(ints(&[0, 1, 1, 0])));
        assert!(!e.try_add(ints(&[1, 3, 4, 9])));
        assert_eq!(e.rank(), 2);
        assert!(e.kernel().is_none());
        // a zero first column: the pivot moves on
        let mut f = Echelon::new(3, 3);
        assert!(f.try_add(ints(&[0, 0, 3])));
        assert!(f.try_add(ints(&[0, 2, 1])));
        assert_eq!(f.kernel().unwrap(), ints(&[6, 0, 0]));
    }

    #[test]
    fn random_kernels_annihilate_their_rows() {
        use rand::{Rng, SeedableRng};
        let mut r = rand::rngs::StdRng::seed_from_u64(5);
        for _ in 0..300 {
            let n = r.random_range(1..6usize);
            let rows: Vec<Vec<BigInt>> = (0..n - 1)
                .map(|_| {
                    (0..n)
                        .map(|_| BigInt::from(r.random_range(-3i64..4) << r.random_range(0..70)))
                        .collect()
                })
                .collect();
            let mut e = Echelon::new(n, n);
            let independent = rows.iter().all(|row| e.try_add(row.clone()));
            match e.kernel() {
                Some(k) => {
                    assert!(independent);
                    assert!(k.iter().any(|v| !v.is_zero()));
                    for row in &rows {
                        assert!(dot(row, &k).is_zero());
                    }
                }
                None => assert!(!independent),
            }
        }
    }
}
