//! `P ⊕ [−g, g]` from the double description, with no LP and no projection.
//!
//! For `P = {x : aᵢ·x ≤ bᵢ}` (every row a facet) and `σᵢ = aᵢ·g`:
//!
//! * each facet moves out: `aᵢ·x ≤ bᵢ + |σᵢ|` (it is `Fᵢ + sign(σᵢ) g`, or
//!   `Fᵢ ⊕ [−g, g]` when `σᵢ = 0`);
//! * each ridge `Fᵢ ∩ Fⱼ` on the shadow boundary (`σᵢ σⱼ < 0`) sweeps a new facet
//!   parallel to `g`: normal `|σⱼ| aᵢ + |σᵢ| aⱼ`, offset `|σⱼ| bᵢ + |σᵢ| bⱼ`;
//! * vertex `v` gives the vertex `v + g` iff some row tight at `v` has `σᵢ > 0` (then a
//!   direction in the interior of `v`'s normal cone has positive product with `g`), and
//!   `v − g` iff some has `σᵢ < 0`.
//!
//! These are all the facets and vertices of the sum (so the result is minimal), and the
//! incidence follows: `v + g` is tight at the moved facets `i ∈ Z(v)` with `σᵢ ≥ 0` and at
//! the swept facets of the ridges `(i, j) ⊆ Z(v)`. Products `|σᵢ| ≤ 10⁻¹⁴ |g|` are taken
//! as zero, so that rounding in `σᵢ` does not sweep slivers of width `~10⁻¹⁴` (the set
//! grows by at most that much times its diameter, far inside the tolerance policy).

use super::{Bits, DdPolytope};
use crate::sets::hpolytope::dot;
use crate::Result;

/// Relative size below which `aᵢ·g` is taken as zero.
const PARALLEL: f64 = 1e-14;

impl DdPolytope {
    /// `P ⊕ [−g, g]`.
    ///
    /// # Errors
    /// A dimension mismatch or a non-finite `g`.
    pub fn minkowski_segment(&self, g: &[f64]) -> Result<DdPolytope> {
        let n = self.n;
        crate::error::check_dim("segment generator", n, g.len())?;
        crate::error::check_finite_vec("segment generator", g)?;
        let glen = dot(g, g).sqrt();
        if glen == 0.0 {
            return Ok(self.clone());
        }
        let sigma: Vec<f64> = (0..self.n_rows())
            .map(|i| dot(self.row(i), g))
            .map(|s| if s.abs() <= PARALLEL * glen { 0.0 } else { s })
            .collect();
        let ridges = self.ridges(|i, j| sigma[i] * sigma[j] < 0.0);
        let (rows, b) = self.swept_rows(&sigma, &ridges);
        let m = b.len();
        // ridge ids by facet pair, for the incidence of the new vertices
        let mut ridge_of = std::collections::HashMap::with_capacity(ridges.len());
        for (r, &(i, j)) in ridges.iter().enumerate() {
            ridge_of.insert((i, j), self.n_rows() + r);
        }
        let (mut verts, mut inc) = (Vec::new(), Vec::new());
        for k in 0..self.n_vertices() {
            let z: Vec<usize> = self.inc[k].ones().collect();
            for sign in [1.0, -1.0] {
                if !z.iter().any(|&i| sign * sigma[i] > 0.0) {
                    continue;
                }
                let mut bits = Bits::new(m);
                for &i in &z {
                    if sign * sigma[i] >= 0.0 {
                        bits.set(i);
                    }
                }
                for (x, &i) in z.iter().enumerate() {
                    for &j in &z[x + 1..] {
                        if let Some(&r) = ridge_of.get(&(i, j)) {
                            bits.set(r);
                        }
                    }
                }
                verts.extend(self.vertex(k).iter().zip(g).map(|(v, gi)| v + sign * gi));
                inc.push(bits);
            }
        }
        Ok(DdPolytope::from_parts(n, rows, b, verts, inc, self.tol))
    }

    /// The moved facets, then one swept facet per shadow-boundary ridge (unit rows).
    fn swept_rows(&self, sigma: &[f64], ridges: &[(usize, usize)]) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let mut rows = self.rows.clone();
        let mut b: Vec<f64> = self
            .b
            .iter()
            .zip(sigma)
            .map(|(bi, s)| bi + s.abs())
            .collect();
        for &(i, j) in ridges {
            let (wi, wj) = (sigma[j].abs(), sigma[i].abs());
            let r: Vec<f64> = (0..n)
                .map(|c| wi * self.row(i)[c] + wj * self.row(j)[c])
                .collect();
            let norm = dot(&r, &r).sqrt();
            rows.extend(r.iter().map(|x| x / norm));
            b.push((wi * self.b[i] + wj * self.b[j]) / norm);
        }
        (rows, b)
    }
}
