//! [`Zonotope`]: `{c + G ξ : ‖ξ‖∞ ≤ 1}`.

use crate::error::{check_dim, check_finite_vec};
use crate::support::check_direction;
use crate::{Context, GeometryError, HPolytope, Result, Support, Tolerance};

/// A zonotope `Z = {c + Σⱼ ξⱼ gⱼ : |ξⱼ| ≤ 1}`.
///
/// `h_Z(d) = c·d + Σⱼ |gⱼ·d|` in closed form. Linear images of boxes (`B·D^Pa`,
/// `A·D^m`, `G_p·D^p` in eq. (40)) and their sums are zonotopes, so the composed
/// disturbance set of the grid study is one exactly.
///
/// ```
/// use stmpc_geometry::{Zonotope, Support};
/// let z = Zonotope::new(&[0.0, 0.0], &[vec![1.0, 0.0], vec![1.0, 1.0]]).unwrap();
/// assert_eq!(z.support_value(&[1.0, 0.0]).unwrap(), 2.0);
/// assert_eq!(z.to_hpolytope(&stmpc_geometry::Tolerance::DEFAULT).unwrap().n_rows(), 4);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Zonotope {
    center: Vec<f64>,
    generators: Vec<Vec<f64>>,
}

impl Zonotope {
    /// Validated constructor; generators must have the centre's length.
    pub fn new(center: &[f64], generators: &[Vec<f64>]) -> Result<Self> {
        if center.is_empty() {
            return Err(GeometryError::ZeroDimension {
                what: "zonotope centre",
            });
        }
        check_finite_vec("zonotope centre", center)?;
        for g in generators {
            check_dim("zonotope generator length", center.len(), g.len())?;
            check_finite_vec("zonotope generator", g)?;
        }
        Ok(Self::from_parts(center.to_vec(), generators.to_vec()))
    }

    pub(crate) fn from_parts(center: Vec<f64>, generators: Vec<Vec<f64>>) -> Self {
        let generators = generators
            .into_iter()
            .filter(|g| g.iter().any(|v| *v != 0.0))
            .collect();
        Zonotope { center, generators }
    }

    /// Centre `c`.
    pub fn center(&self) -> &[f64] {
        &self.center
    }

    /// Generators `gⱼ`.
    pub fn generators(&self) -> &[Vec<f64>] {
        &self.generators
    }

    /// The image `M Z + t` (exact) for a row-major `k × n` matrix `m`.
    pub fn mapped(&self, m: &[Vec<f64>], t: Option<&[f64]>) -> Result<Zonotope> {
        let n = self.center.len();
        for row in m {
            check_dim("zonotope map row length", n, row.len())?;
            check_finite_vec("zonotope map", row)?;
        }
        let apply = |v: &[f64]| -> Vec<f64> {
            m.iter()
                .map(|r| r.iter().zip(v).map(|(a, b)| a * b).sum())
                .collect()
        };
        let mut c = apply(&self.center);
        if let Some(t) = t {
            check_dim("zonotope translation length", c.len(), t.len())?;
            c.iter_mut().zip(t).for_each(|(a, b)| *a += b);
        }
        Ok(Self::from_parts(
            c,
            self.generators.iter().map(|g| apply(g)).collect(),
        ))
    }

    /// `Z ⊕ Z'` (exact: concatenated generators).
    pub fn sum(&self, other: &Zonotope) -> Result<Zonotope> {
        check_dim(
            "zonotope sum dimensions",
            self.center.len(),
            other.center.len(),
        )?;
        let c = self
            .center
            .iter()
            .zip(&other.center)
            .map(|(a, b)| a + b)
            .collect();
        Ok(Self::from_parts(
            c,
            [self.generators.clone(), other.generators.clone()].concat(),
        ))
    }

    /// The exact minimal H-representation.
    ///
    /// Each facet normal is orthogonal to `n − 1` generators: the normal of every
    /// rank-`(n−1)` subset is its generalised cross product `h`, giving the two facets
    /// `±h·x ≤ ±h·c + Σⱼ|gⱼ·h|`. The result is minimised. A zonotope with fewer than `n`
    /// independent generators is flat and refused.
    ///
    /// # Errors
    /// [`GeometryError::Flat`] when the generators do not span `ℝⁿ`;
    /// [`GeometryError::TooLarge`] when `C(k, n−1)` exceeds 10⁶ subsets;
    /// [`GeometryError::Interrupted`] once the context's deadline has passed (checked every
    /// [`SUBSETS_PER_CHECK`] generator subsets and between the rounds of the
    /// minimisation's LPs; the context's tolerance is the minimisation's).
    pub fn to_hpolytope<'a>(&self, ctx: impl Into<Context<'a>>) -> Result<HPolytope> {
        let ctx = ctx.into();
        let n = self.center.len();
        if n == 1 {
            let r: f64 = self.generators.iter().map(|g| g[0].abs()).sum();
            let c = self.center[0];
            if r == 0.0 {
                return Err(GeometryError::Flat {
                    what: "zonotope",
                    radius: 0.0,
                });
            }
            return HPolytope::from_box(&[c - r], &[c + r]);
        }
        if n == 2 {
            return self.polygon_2d();
        }
        if let Some(parts) = self.coordinate_blocks() {
            return self.product_hrep(&parts, ctx);
        }
        let k = self.generators.len();
        let scale = self
            .generators
            .iter()
            .flatten()
            .fold(1.0f64, |a, v| a.max(v.abs()));
        if crate::ops::facets::orthonormal_basis(self.generators.iter().cloned(), 1e-12 * scale)
            .len()
            < n
        {
            return Err(GeometryError::Flat {
                what: "zonotope (generators do not span the space)",
                radius: 0.0,
            });
        }
        let subsets = binomial(k, n - 1);
        if subsets > 1_000_000 {
            return Err(GeometryError::TooLarge {
                what: "zonotope facet enumeration subsets",
                size: subsets,
                cap: 1_000_000,
            });
        }
        let mut rows = Vec::new();
        let mut b = Vec::new();
        let mut visited = 0usize;
        let mut stopped = false;
        for_each_subset(k, n - 1, |idx| {
            visited += 1;
            if stopped || (visited % SUBSETS_PER_CHECK == 0 && ctx.deadline.passed()) {
                stopped = true;
                return;
            }
            let h = cross(
                idx.iter()
                    .map(|&j| self.generators[j].as_slice())
                    .collect::<Vec<_>>()
                    .as_slice(),
                n,
            );
            let norm = h.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm < 1e-12 {
                return;
            }
            let h: Vec<f64> = h.iter().map(|v| v / norm).collect();
            let hv = self.support_value(&h).unwrap_or(f64::NAN);
            let neg: Vec<f64> = h.iter().map(|v| -v).collect();
            let hn = self.support_value(&neg).unwrap_or(f64::NAN);
            rows.extend_from_slice(&h);
            b.push(hv);
            rows.extend_from_slice(&neg);
            b.push(hn);
        });
        if stopped {
            return Err(GeometryError::Interrupted {
                what: "zonotope facets (generator subsets)",
            });
        }
        if b.is_empty() {
            return Err(GeometryError::Flat {
                what: "zonotope",
                radius: 0.0,
            });
        }
        let p = HPolytope::from_rows_unchecked(n, &rows, &b);
        crate::ops::minimize::minimized(&p, ctx)
    }
}

impl Zonotope {
    /// The coordinate blocks of the generators (each generator supported in one block),
    /// if there are at least two.
    fn coordinate_blocks(&self) -> Option<Vec<Vec<usize>>> {
        let n = self.center.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], i: usize) -> usize {
            let mut r = i;
            while p[r] != r {
                r = p[r];
            }
            p[i] = r;
            r
        }
        for g in &self.generators {
            let nz: Vec<usize> = (0..n).filter(|&j| g[j] != 0.0).collect();
            for w in nz.windows(2) {
                let (a, b) = (find(&mut parent, w[0]), find(&mut parent, w[1]));
                parent[a] = b;
            }
        }
        let mut blocks: Vec<(usize, Vec<usize>)> = Vec::new();
        for j in 0..n {
            let r = find(&mut parent, j);
            match blocks.iter_mut().find(|(root, _)| *root == r) {
                Some((_, v)) => v.push(j),
                None => blocks.push((r, vec![j])),
            }
        }
        (blocks.len() > 1).then(|| blocks.into_iter().map(|(_, v)| v).collect())
    }

    /// A zonotope whose generators split into coordinate blocks is the Cartesian product
    /// of the blocks' zonotopes: facets are enumerated per block (exact, and far cheaper
    /// than `C(k, n−1)` subsets).
    fn product_hrep(&self, parts: &[Vec<usize>], ctx: Context<'_>) -> Result<HPolytope> {
        let n = self.center.len();
        let mut rows = Vec::new();
        let mut b = Vec::new();
        for idx in parts {
            let sub = Zonotope::from_parts(
                idx.iter().map(|&j| self.center[j]).collect(),
                self.generators
                    .iter()
                    .filter(|g| idx.iter().any(|&j| g[j] != 0.0))
                    .map(|g| idx.iter().map(|&j| g[j]).collect())
                    .collect(),
            );
            let h = sub.to_hpolytope(ctx)?;
            for (a, bi) in h.halfspaces() {
                let mut r = vec![0.0; n];
                for (k, &j) in idx.iter().enumerate() {
                    r[j] = a[k];
                }
                rows.extend(r);
                b.push(bi);
            }
        }
        Ok(HPolytope::from_normalized(n, rows, b))
    }

    /// 2-D: the polygon from the generators sorted by angle, `O(k log k)` (exact).
    fn polygon_2d(&self) -> Result<HPolytope> {
        let mut g: Vec<[f64; 2]> = self
            .generators
            .iter()
            .map(|v| {
                if v[1] < 0.0 || (v[1] == 0.0 && v[0] < 0.0) {
                    [-v[0], -v[1]]
                } else {
                    [v[0], v[1]]
                }
            })
            .collect();
        g.sort_by(|a, b| f64::atan2(a[1], a[0]).total_cmp(&f64::atan2(b[1], b[0])));
        let mut p = [self.center[0], self.center[1]];
        for v in &g {
            p[0] -= v[0];
            p[1] -= v[1];
        }
        let mut verts = Vec::with_capacity(2 * g.len());
        for pass in [1.0, -1.0] {
            for v in &g {
                verts.push(p);
                p[0] += 2.0 * pass * v[0];
                p[1] += 2.0 * pass * v[1];
            }
        }
        let poly = crate::planar::ConvexPolygon::hull(&verts, &Tolerance::DEFAULT).ok_or(
            GeometryError::Flat {
                what: "zonotope (generators do not span the plane)",
                radius: 0.0,
            },
        )?;
        Ok(crate::planar::hpolytope_of(&poly))
    }
}

/// `C(k, r)` saturating.
fn binomial(k: usize, r: usize) -> usize {
    if r > k {
        return 0;
    }
    (0..r).fold(1usize, |acc, i| acc.saturating_mul(k - i) / (i + 1))
}

/// Calls `f` on every increasing `r`-subset of `0..k`.
/// Generator subsets of [`Zonotope::to_hpolytope`] between two deadline checks
/// (each costs a cross product and two support values: 10⁴ of them take well under
/// 100 ms with a few hundred generators in 4-D).
pub const SUBSETS_PER_CHECK: usize = 4096;

fn for_each_subset(k: usize, r: usize, mut f: impl FnMut(&[usize])) {
    if r > k {
        return;
    }
    let mut idx: Vec<usize> = (0..r).collect();
    loop {
        f(&idx);
        let mut i = r;
        while i > 0 && idx[i - 1] == k - r + i - 1 {
            i -= 1;
        }
        if i == 0 {
            return;
        }
        idx[i - 1] += 1;
        for j in i..r {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// Generalised cross product of `n − 1` vectors in `ℝⁿ`: `hᵢ = (−1)ⁱ det(M without col i)`.
pub(crate) fn cross(vs: &[&[f64]], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let minor: Vec<f64> = vs
                .iter()
                .flat_map(|v| (0..n).filter(move |&j| j != i).map(move |j| v[j]))
                .collect();
            let s = if i % 2 == 0 { 1.0 } else { -1.0 };
            s * det(&minor, n - 1)
        })
        .collect()
}

/// Determinant of a row-major `n × n` matrix (partial pivoting).
pub(crate) fn det(a: &[f64], n: usize) -> f64 {
    if n == 0 {
        return 1.0;
    }
    let mut m = a.to_vec();
    let mut d = 1.0;
    for c in 0..n {
        let Some(p) = (c..n).max_by(|&x, &y| m[x * n + c].abs().total_cmp(&m[y * n + c].abs()))
        else {
            return 0.0;
        };
        if m[p * n + c] == 0.0 {
            return 0.0;
        }
        if p != c {
            for k in 0..n {
                m.swap(p * n + k, c * n + k);
            }
            d = -d;
        }
        let piv = m[c * n + c];
        d *= piv;
        for r in c + 1..n {
            let f = m[r * n + c] / piv;
            for k in c..n {
                m[r * n + k] -= f * m[c * n + k];
            }
        }
    }
    d
}

impl Support for Zonotope {
    fn is_closed_form(&self) -> bool {
        true
    }
    fn dim(&self) -> usize {
        self.center.len()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        check_direction(self.dim(), d)?;
        let mut x = self.center.clone();
        for g in &self.generators {
            let s = if g.iter().zip(d).map(|(a, b)| a * b).sum::<f64>() >= 0.0 {
                1.0
            } else {
                -1.0
            };
            x.iter_mut().zip(g).for_each(|(a, b)| *a += s * b);
        }
        Ok((x.iter().zip(d).map(|(a, b)| a * b).sum(), x))
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        check_direction(self.dim(), d)?;
        let c: f64 = self.center.iter().zip(d).map(|(a, b)| a * b).sum();
        Ok(c + self
            .generators
            .iter()
            .map(|g| g.iter().zip(d).map(|(a, b)| a * b).sum::<f64>().abs())
            .sum::<f64>())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_enumerate_all() {
        let mut count = 0;
        for_each_subset(5, 2, |_| count += 1);
        assert_eq!(count, 10);
        let mut count = 0;
        for_each_subset(3, 3, |_| count += 1);
        assert_eq!(count, 1);
        assert_eq!(binomial(5, 2), 10);
    }

    #[test]
    fn hrep_matches_support_in_3d() {
        let z = Zonotope::new(
            &[0.5, 0.0, -1.0],
            &[
                vec![1.0, 0.0, 0.0],
                vec![0.0, 1.0, 0.5],
                vec![0.3, 0.2, 1.0],
                vec![1.0, 1.0, 1.0],
            ],
        )
        .unwrap();
        let p = z.to_hpolytope(&Tolerance::DEFAULT).unwrap();
        // every facet is supporting: h_Z(aᵢ) = bᵢ
        for (a, b) in p.halfspaces() {
            assert!((z.support_value(a).unwrap() - b).abs() < 1e-9);
        }
        // 4 generators in 3-D in general position: 2·C(4,2) = 12 facets
        assert_eq!(p.n_rows(), 12);
    }
}
