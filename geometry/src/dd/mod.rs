//! Polytopes kept in both representations (the *double description*): the facets
//! `{x : aᵢ·x ≤ bᵢ}`, the vertices, and which facets are tight at which vertex.
//!
//! With the incidence at hand, operations that need LPs on an H-representation alone
//! become combinatorial:
//!
//! * [`DdPolytope::cut`] intersects with a half-space by one double-description step
//!   (the vertices on the inner side stay; each edge from an outer to an inner vertex
//!   gives a new vertex; adjacency is decided from the incidence);
//! * [`DdPolytope::prune`] drops rows that are not facets (a row is a facet iff its set of
//!   tight vertices is not strictly contained in another row's and spans `n` vertices) —
//!   no redundancy LPs;
//! * [`DdPolytope::minkowski_segment`] adds a segment `[−g, g]` by the ridge formula
//!   (module [`segment`]), with no LP and no projection;
//! * [`DdPolytope::preimage`] and [`DdPolytope::translated`] map both representations;
//! * [`DdPolytope::polar`] swaps them, and [`DdPolytope::grown_hull`] grows a convex hull
//!   point by point within a facet budget (cuts of the polar).
//!
//! Adjacency is decided from incidence, not by counting tight rows, so degenerate
//! polytopes (more than `n` facets through a vertex) are handled. The H-representation
//! is what results are read from ([`DdPolytope::to_hpolytope`]); the vertices only decide
//! the combinatorics, with the tolerance of [`DdPolytope::eps`].

mod bits;
mod cut;
mod hull;
mod offsets;
mod prune;
pub mod segment;

pub(crate) use bits::Bits;
pub use cut::CutBatch;
pub use hull::HullGrowth;

use crate::error::check_dim;
use crate::sets::hpolytope::dot;
use crate::{Context, GeometryError, HPolytope, Result, Tolerance};

/// A bounded, full-dimensional polytope in H- and V-representation with incidence.
#[derive(Debug, Clone, PartialEq)]
pub struct DdPolytope {
    n: usize,
    /// Unit row normals, row-major (`m · n`).
    rows: Vec<f64>,
    b: Vec<f64>,
    /// Vertices, row-major (`k · n`).
    verts: Vec<f64>,
    /// `inc[k]`: the rows tight at vertex `k`.
    inc: Vec<Bits>,
    tol: Tolerance,
}

impl DdPolytope {
    /// Both representations of `P` (minimised, then enumerated by
    /// [`crate::ops::vertices::enumerate`]; the polytope keeps the context's tolerance).
    ///
    /// # Errors
    /// Those of minimisation and enumeration: an empty, flat or unbounded `P`;
    /// [`crate::GeometryError::Interrupted`] once the context's deadline has passed.
    pub fn from_hpolytope<'a>(p: &HPolytope, ctx: impl Into<Context<'a>>) -> Result<Self> {
        let ctx = ctx.into();
        let e = crate::ops::vertices::enumerate(p, ctx)?;
        Ok(Self::from_enumeration(e, ctx.tol))
    }

    /// [`DdPolytope::from_hpolytope`] with the minimisation's certificate rays shot
    /// towards `targets` ([`crate::ops::minimize`]'s `minimal_rows_towards`): the same
    /// polytope, sooner when the targets lie on the facets.
    pub(crate) fn from_hpolytope_towards(
        p: &HPolytope,
        targets: &[Option<Vec<f64>>],
        ctx: Context<'_>,
    ) -> Result<Self> {
        let (kept, _) = crate::ops::minimize::minimal_rows_towards(p, targets, ctx)?;
        let facets = crate::ops::minimize::select(p, &kept);
        let e = crate::ops::vertices::enumerate_minimal(facets, ctx)?;
        Ok(Self::from_enumeration(e, ctx.tol))
    }

    fn from_enumeration(e: crate::ops::vertices::VertexEnumeration, tol: &Tolerance) -> Self {
        let m = e.facets.n_rows();
        let n = e.facets.dim();
        let inc = e
            .incidence
            .iter()
            .map(|z| {
                let mut bits = Bits::new(m);
                z.iter().for_each(|&i| bits.set(i));
                bits
            })
            .collect();
        DdPolytope {
            n,
            rows: e.facets.rows_flat().to_vec(),
            b: e.facets.b().to_vec(),
            verts: e.vertices.concat(),
            inc,
            tol: *tol,
        }
    }

    /// The box `[lo, hi]` (`lo < hi` coordinate-wise; rows `+e_j ≤ hi_j` at `2j`,
    /// `−e_j ≤ −lo_j` at `2j + 1`), the start of [`crate::ops::vertices`]'s enumeration.
    pub(crate) fn from_box(lo: &[f64], hi: &[f64], tol: &Tolerance) -> Self {
        let n = lo.len();
        let mut rows = vec![0.0; 2 * n * n];
        let mut b = Vec::with_capacity(2 * n);
        for j in 0..n {
            rows[2 * j * n + j] = 1.0;
            rows[(2 * j + 1) * n + j] = -1.0;
            b.extend([hi[j], -lo[j]]);
        }
        let (mut verts, mut inc) = (Vec::with_capacity(n << n), Vec::with_capacity(1 << n));
        for mask in 0..(1usize << n) {
            let mut z = Bits::new(2 * n);
            for j in 0..n {
                let up = mask >> j & 1 == 1;
                verts.push(if up { hi[j] } else { lo[j] });
                z.set(if up { 2 * j } else { 2 * j + 1 });
            }
            inc.push(z);
        }
        DdPolytope::from_parts(n, rows, b, verts, inc, *tol)
    }

    /// The ambient dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The number of rows.
    pub fn n_rows(&self) -> usize {
        self.b.len()
    }

    /// The number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.inc.len()
    }

    /// Row `i`'s unit normal.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.rows[i * self.n..(i + 1) * self.n]
    }

    /// The right-hand sides.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// Vertex `k`.
    pub fn vertex(&self, k: usize) -> &[f64] {
        &self.verts[k * self.n..(k + 1) * self.n]
    }

    /// The vertices as vectors.
    pub fn vertices(&self) -> Vec<Vec<f64>> {
        self.verts.chunks(self.n).map(<[f64]>::to_vec).collect()
    }

    /// The rows tight at vertex `k`, in increasing order.
    pub fn incidence(&self, k: usize) -> Vec<usize> {
        self.inc[k].ones().collect()
    }

    /// The H-representation.
    pub fn to_hpolytope(&self) -> HPolytope {
        HPolytope::from_normalized(self.n, self.rows.clone(), self.b.clone())
    }

    /// The tolerance deciding whether a vertex is on a row's hyperplane:
    /// `10 · tol.distance(scale)` with `scale` the largest `|bᵢ|` or vertex coordinate.
    pub fn eps(&self) -> f64 {
        let s = self
            .b
            .iter()
            .chain(&self.verts)
            .fold(1.0f64, |a, v| a.max(v.abs()));
        10.0 * self.tol.distance(s)
    }

    /// `max_k maxᵢ (aᵢ·v_k − bᵢ)` over `self`'s vertices and `q`'s rows: `≤ 0` iff
    /// `self ⊆ q` (exact, no LP).
    pub fn containment_margin(&self, q: &HPolytope) -> f64 {
        crate::ops::containment::points_margin(&self.verts, q)
    }

    /// `{x : x − t ∈ P}`.
    ///
    /// # Errors
    /// A dimension mismatch or a non-finite `t`.
    pub fn translated(&self, t: &[f64]) -> Result<Self> {
        check_dim("translation vector", self.n, t.len())?;
        crate::error::check_finite_vec("translation vector", t)?;
        let mut out = self.clone();
        for (i, bi) in out.b.iter_mut().enumerate() {
            *bi += dot(&self.rows[i * self.n..(i + 1) * self.n], t);
        }
        for v in out.verts.chunks_mut(self.n) {
            v.iter_mut().zip(t).for_each(|(x, ti)| *x += ti);
        }
        Ok(out)
    }

    /// The homothet `t + s·(P − c)` for `s > 0`: rows unchanged at offsets
    /// `aᵢ·t + s·(bᵢ − aᵢ·c)`, vertices `t + s·(v − c)`, incidence unchanged.
    ///
    /// # Errors
    /// A dimension mismatch, non-finite `c` or `t`, and [`GeometryError::Flat`] for
    /// `s ≤ 0` (or not finite).
    pub fn homothety(&self, c: &[f64], s: f64, t: &[f64]) -> Result<Self> {
        check_dim("homothety centre", self.n, c.len())?;
        check_dim("homothety image of the centre", self.n, t.len())?;
        crate::error::check_finite_vec("homothety centre", c)?;
        crate::error::check_finite_vec("homothety image of the centre", t)?;
        if !(s.is_finite() && s > 0.0) {
            return Err(GeometryError::Flat {
                what: "homothety with a factor that is not positive",
                radius: s,
            });
        }
        let n = self.n;
        let mut out = self.clone();
        for (i, bi) in out.b.iter_mut().enumerate() {
            let a = &self.rows[i * n..(i + 1) * n];
            *bi = dot(a, t) + s * (*bi - dot(a, c));
        }
        for v in out.verts.chunks_mut(n) {
            for j in 0..n {
                v[j] = t[j] + s * (v[j] - c[j]);
            }
        }
        Ok(out)
    }

    /// `{x : M x ∈ P}` for an invertible `M` given with its inverse (`m_inv · m = I`):
    /// rows `aᵢ ↦ aᵢ M` (renormalised), vertices `v ↦ M⁻¹ v`, incidence unchanged.
    ///
    /// # Errors
    /// A dimension mismatch, or [`GeometryError::Flat`] when `M` maps a row to zero
    /// (`M` singular).
    pub fn preimage(&self, m: &[Vec<f64>], m_inv: &[Vec<f64>]) -> Result<Self> {
        let n = self.n;
        check_dim("preimage map rows", n, m.len())?;
        check_dim("preimage inverse rows", n, m_inv.len())?;
        for r in m.iter().chain(m_inv) {
            check_dim("preimage map columns", n, r.len())?;
        }
        let mut out = self.clone();
        for i in 0..self.n_rows() {
            let a = self.row(i);
            let r: Vec<f64> = (0..n)
                .map(|j| (0..n).map(|k| a[k] * m[k][j]).sum())
                .collect();
            let norm = dot(&r, &r).sqrt();
            if norm.is_nan() || norm <= f64::MIN_POSITIVE.sqrt() {
                return Err(GeometryError::Flat {
                    what: "preimage under a singular map",
                    radius: 0.0,
                });
            }
            out.rows[i * n..(i + 1) * n]
                .iter_mut()
                .zip(&r)
                .for_each(|(o, x)| *o = x / norm);
            out.b[i] = self.b[i] / norm;
        }
        for (k, v) in self.verts.chunks(n).enumerate() {
            for (j, r) in m_inv.iter().enumerate() {
                out.verts[k * n + j] = dot(r, v);
            }
        }
        Ok(out)
    }

    /// The polytope from its parts (internal: the operations keep them consistent).
    fn from_parts(
        n: usize,
        rows: Vec<f64>,
        b: Vec<f64>,
        verts: Vec<f64>,
        inc: Vec<Bits>,
        tol: Tolerance,
    ) -> Self {
        DdPolytope {
            n,
            rows,
            b,
            verts,
            inc,
            tol,
        }
    }

    /// `lists[i]`: the vertices tight at row `i`, for the rows in `which` (all when
    /// `None`), in increasing order.
    fn vertex_lists(&self, which: Option<&Bits>) -> Vec<Vec<usize>> {
        let mut lists = vec![Vec::new(); self.n_rows()];
        for (k, z) in self.inc.iter().enumerate() {
            match which {
                Some(w) => z.for_each_common(w, |i| lists[i].push(k)),
                None => z.ones().for_each(|i| lists[i].push(k)),
            }
        }
        lists
    }
}
