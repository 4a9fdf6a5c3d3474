//! [`AxisBox`]: `{x : lo ≤ x ≤ hi}` in closed form.

use crate::error::{check_dim, check_finite_vec};
use crate::support::check_direction;
use crate::{GeometryError, HPolytope, Result, Support};

/// An axis-aligned box `{x : lo ≤ x ≤ hi}` (degenerate sides `loᵢ = hiᵢ` allowed).
///
/// ```
/// use stmpc_geometry::{AxisBox, Support};
/// let b = AxisBox::symmetric(&[0.05, 0.06]).unwrap();
/// assert!((b.support_value(&[1.0, -1.0]).unwrap() - 0.11).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AxisBox {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl AxisBox {
    /// `{lo ≤ x ≤ hi}`.
    ///
    /// # Errors
    /// Empty or mismatched bounds, non-finite entries, `loᵢ > hiᵢ`.
    pub fn new(lo: &[f64], hi: &[f64]) -> Result<Self> {
        if lo.is_empty() {
            return Err(GeometryError::ZeroDimension { what: "box bounds" });
        }
        check_dim("box: hi length vs lo length", lo.len(), hi.len())?;
        check_finite_vec("box lower bound", lo)?;
        check_finite_vec("box upper bound", hi)?;
        for (i, (l, h)) in lo.iter().zip(hi).enumerate() {
            if l > h {
                return Err(GeometryError::InvertedBounds {
                    what: "box",
                    index: i,
                    lo: *l,
                    hi: *h,
                });
            }
        }
        Ok(AxisBox {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        })
    }

    /// `{|xᵢ| ≤ rᵢ}`.
    pub fn symmetric(r: &[f64]) -> Result<Self> {
        let lo: Vec<f64> = r.iter().map(|v| -v).collect();
        Self::new(&lo, r)
    }

    /// Lower bounds.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// Upper bounds.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// Centre `(lo + hi)/2`.
    pub fn center(&self) -> Vec<f64> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| 0.5 * (l + h))
            .collect()
    }

    /// Half-widths `(hi − lo)/2`.
    pub fn radii(&self) -> Vec<f64> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| 0.5 * (h - l))
            .collect()
    }

    /// The `2n` half-spaces `±xᵢ ≤ ·` (exact).
    pub fn to_hpolytope(&self) -> HPolytope {
        let n = self.lo.len();
        let mut rows = Vec::with_capacity(2 * n * n);
        let mut b = Vec::with_capacity(2 * n);
        for i in 0..n {
            for (s, v) in [(1.0, self.hi[i]), (-1.0, -self.lo[i])] {
                rows.extend((0..n).map(|j| if i == j { s } else { 0.0 }));
                b.push(v);
            }
        }
        HPolytope::from_normalized(n, rows, b)
    }

    /// The box as a zonotope (centre, diagonal generators; zero widths dropped).
    pub fn to_zonotope(&self) -> crate::Zonotope {
        let n = self.lo.len();
        let r = self.radii();
        let gens: Vec<Vec<f64>> = (0..n)
            .filter(|&i| r[i] > 0.0)
            .map(|i| (0..n).map(|j| if i == j { r[i] } else { 0.0 }).collect())
            .collect();
        crate::Zonotope::from_parts(self.center(), gens)
    }

    /// The `2ⁿ` corners (with repeats collapsed when a side is degenerate).
    pub fn corners(&self) -> Vec<Vec<f64>> {
        let n = self.lo.len();
        let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(n)];
        for i in 0..n {
            let choices: &[f64] = if self.lo[i] == self.hi[i] {
                &self.lo[i..=i]
            } else {
                &[self.lo[i], self.hi[i]]
            };
            out = out
                .into_iter()
                .flat_map(|p| choices.iter().map(move |c| [p.clone(), vec![*c]].concat()))
                .collect();
        }
        out
    }
}

impl Support for AxisBox {
    fn is_closed_form(&self) -> bool {
        true
    }
    fn dim(&self) -> usize {
        self.lo.len()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        check_direction(self.dim(), d)?;
        let x: Vec<f64> = (0..d.len())
            .map(|i| if d[i] >= 0.0 { self.hi[i] } else { self.lo[i] })
            .collect();
        Ok((x.iter().zip(d).map(|(a, b)| a * b).sum(), x))
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        check_direction(self.dim(), d)?;
        Ok((0..d.len())
            .map(|i| (d[i] * self.hi[i]).max(d[i] * self.lo[i]))
            .sum())
    }
}
