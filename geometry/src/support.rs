//! The [`Support`] trait and lazy set expressions built on it.
//!
//! The support function of a convex set `S` is `h_S(d) = max{ dᵀx : x ∈ S }`. It is
//! all that Pontryagin differences (`P ⊖ Q = {x : aᵢ·x ≤ bᵢ − h_Q(aᵢ)}`) and containment
//! tests (`Q ⊆ P ⇔ h_Q(aᵢ) ≤ bᵢ ∀i`) need, so disturbance sets may be any `Support`:
//! H-polytopes (one LP), V-polytopes, boxes, zonotopes and balls (closed form), and the
//! lazy expressions [`MinkowskiSum`] (`h_{P⊕Q} = h_P + h_Q`) and [`LinearMap`]
//! (`h_{MS}(d) = h_S(Mᵀd)`), which are never expanded into an H-representation.

use crate::error::check_dim;
use crate::{GeometryError, Result};
use faer::Mat;

/// A convex set described by its support function.
///
/// ```
/// use stmpc_geometry::{AxisBox, Ball, MinkowskiSum, Support};
/// let b = AxisBox::new(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let r = Ball::new(&[0.0, 0.0], 0.5).unwrap();
/// let s = MinkowskiSum::new(&b, &r).unwrap();
/// let (h, x) = s.support(&[1.0, 0.0]).unwrap();
/// assert!((h - 1.5).abs() < 1e-12);
/// assert!((x[0] - 1.5).abs() < 1e-12);
/// ```
pub trait Support: Sync {
    /// Ambient dimension.
    fn dim(&self) -> usize;

    /// `(h_S(d), x*)` with `x* ∈ S` and `dᵀx* = h_S(d)`.
    ///
    /// # Errors
    /// [`GeometryError::DimensionMismatch`] for a direction of the wrong length,
    /// [`GeometryError::Unbounded`] / [`GeometryError::EmptySet`] for sets without a
    /// finite support value.
    fn support(&self, direction: &[f64]) -> Result<(f64, Vec<f64>)>;

    /// `h_S(d)` alone; closed-form sets override it to avoid building the maximiser.
    fn support_value(&self, direction: &[f64]) -> Result<f64> {
        self.support(direction).map(|(v, _)| v)
    }

    /// `true` when a support query is a closed-form evaluation (no LP). Operations that
    /// issue one query per row use it to decide whether parallelism pays.
    fn is_closed_form(&self) -> bool {
        false
    }
}

impl<T: Support + ?Sized> Support for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        (**self).support(d)
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        (**self).support_value(d)
    }
    fn is_closed_form(&self) -> bool {
        (**self).is_closed_form()
    }
}

impl<T: Support + ?Sized + Send> Support for Box<T> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        (**self).support(d)
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        (**self).support_value(d)
    }
    fn is_closed_form(&self) -> bool {
        (**self).is_closed_form()
    }
}

/// Checks a direction's length against a set's dimension.
pub(crate) fn check_direction(dim: usize, d: &[f64]) -> Result<()> {
    check_dim("support direction length vs set dimension", dim, d.len())
}

/// The lazy Minkowski sum `P ⊕ Q` of two supported sets: `h = h_P + h_Q`.
#[derive(Debug, Clone)]
pub struct MinkowskiSum<P, Q> {
    p: P,
    q: Q,
}

impl<P: Support, Q: Support> MinkowskiSum<P, Q> {
    /// `P ⊕ Q`; both must have the same dimension.
    pub fn new(p: P, q: Q) -> Result<Self> {
        check_dim("Minkowski sum operand dimensions", p.dim(), q.dim())?;
        Ok(MinkowskiSum { p, q })
    }
}

impl<P: Support, Q: Support> Support for MinkowskiSum<P, Q> {
    fn dim(&self) -> usize {
        self.p.dim()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        let (a, x) = self.p.support(d)?;
        let (b, y) = self.q.support(d)?;
        Ok((a + b, x.iter().zip(&y).map(|(u, v)| u + v).collect()))
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        Ok(self.p.support_value(d)? + self.q.support_value(d)?)
    }
    fn is_closed_form(&self) -> bool {
        self.p.is_closed_form() && self.q.is_closed_form()
    }
}

/// A sum of any number of supported sets (e.g. eq. (40)'s `G_p D^p ⊕ B D^Pa ⊕ A D^m`).
pub struct SumOf {
    dim: usize,
    terms: Vec<Box<dyn Support + Send>>,
}

impl SumOf {
    /// `⊕ terms`; at least one term, all of the same dimension.
    pub fn new(terms: Vec<Box<dyn Support + Send>>) -> Result<Self> {
        let dim = terms
            .first()
            .map(|t| t.dim())
            .ok_or(GeometryError::EmptySet {
                what: "list of Minkowski sum terms",
            })?;
        for t in &terms {
            check_dim("Minkowski sum term dimension", dim, t.dim())?;
        }
        Ok(SumOf { dim, terms })
    }
}

impl Support for SumOf {
    fn dim(&self) -> usize {
        self.dim
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        let mut x = vec![0.0; self.dim];
        let mut h = 0.0;
        for t in &self.terms {
            let (v, y) = t.support(d)?;
            h += v;
            x.iter_mut().zip(&y).for_each(|(a, b)| *a += b);
        }
        Ok((h, x))
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        self.terms.iter().map(|t| t.support_value(d)).sum()
    }
    fn is_closed_form(&self) -> bool {
        self.terms.iter().all(|t| t.is_closed_form())
    }
}

/// The lazy image `M S = {Mx : x ∈ S}` of a supported set: `h(d) = h_S(Mᵀd)`.
#[derive(Debug, Clone)]
pub struct LinearMap<S> {
    m: Mat<f64>,
    set: S,
}

impl<S: Support> LinearMap<S> {
    /// `M S` for a `k × n` matrix `M` and a set in `ℝⁿ`.
    pub fn new(m: Mat<f64>, set: S) -> Result<Self> {
        check_dim("linear map columns vs set dimension", set.dim(), m.ncols())?;
        crate::error::check_finite("linear map", m.nrows(), |i, j| m[(i, j)], m.ncols())?;
        Ok(LinearMap { m, set })
    }

    fn pull_back(&self, d: &[f64]) -> Vec<f64> {
        (0..self.m.ncols())
            .map(|j| (0..self.m.nrows()).map(|i| self.m[(i, j)] * d[i]).sum())
            .collect()
    }
}

impl<S: Support> Support for LinearMap<S> {
    fn dim(&self) -> usize {
        self.m.nrows()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        check_direction(self.dim(), d)?;
        let (v, x) = self.set.support(&self.pull_back(d))?;
        let y = (0..self.m.nrows())
            .map(|i| (0..self.m.ncols()).map(|j| self.m[(i, j)] * x[j]).sum())
            .collect();
        Ok((v, y))
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        check_direction(self.dim(), d)?;
        self.set.support_value(&self.pull_back(d))
    }
    fn is_closed_form(&self) -> bool {
        self.set.is_closed_form()
    }
}
