//! [`ConstrainedZonotope`]: `Z = {c + Gξ : A ξ = b, ‖ξ‖∞ ≤ 1}`, its constructors, its
//! serialised form and its cached null-space parametrisations.

use super::lifted::{AffineSolution, Factors};
use crate::error::{check_dim, check_finite, check_finite_vec};
use crate::{AxisBox, GeometryError, Result, Tolerance, Zonotope};
use faer::{Mat, MatRef};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::sync::{Arc, OnceLock};

/// A constrained zonotope `Z = {c + Gξ : A ξ = b, ‖ξ‖∞ ≤ 1}` in `ℝⁿ` (Scott, Raimondo,
/// Marseglia, Braatz, Automatica 2016): `c ∈ ℝⁿ`, `n_g` generators (the columns of the
/// `n × n_g` matrix `G`) and `n_c` equality constraints on the factors `ξ ∈ ℝ^{n_g}`.
///
/// Every bounded polytope is one, and the linear maps, Minkowski sums, intersections
/// and Cartesian products of constrained zonotopes are constrained zonotopes again,
/// computed exactly by stacking matrices (module [`crate::constrained`]).
///
/// Rows of `A` are scaled to unit Euclidean norm at construction (with `b`; the set is
/// unchanged), so that residuals of `Aξ = b` are distances; an all-zero row with
/// `bᵢ = 0` is dropped, one with `bᵢ ≠ 0` is kept (the set is then empty). The set may
/// be empty: operations that need a point return [`GeometryError::EmptySet`].
///
/// Serialised as `{"c": [...], "G": [[...]; n], "A": [[...]; n_c], "b": [...]}` (the
/// rows of `G` and `A`, as NumPy reads them), and validated when read.
///
/// ```
/// use stmpc_geometry::{ConstrainedZonotope, Support};
/// // the triangle {ξ₁ + ξ₂ = 0.5} of the unit square's image
/// let z = ConstrainedZonotope::from_rows(
///     &[0.0, 0.0],
///     &[vec![1.0, 0.0], vec![0.0, 1.0]],
///     &[vec![1.0, 1.0]],
///     &[0.5],
/// )
/// .unwrap();
/// assert_eq!((z.dim(), z.n_generators(), z.n_constraints()), (2, 2, 1));
/// assert!((z.support_value(&[1.0, 0.0]).unwrap() - 1.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct ConstrainedZonotope {
    pub(crate) c: Vec<f64>,
    /// `G`, `n × n_g`.
    pub(crate) g: Mat<f64>,
    /// `A`, `n_c × n_g`, unit rows.
    pub(crate) a: Mat<f64>,
    pub(crate) b: Vec<f64>,
    /// The solutions of `Aξ = b` (null-space form), computed once per tolerance.
    pub(crate) constraints_cache: OnceLock<(Tolerance, Arc<Factors>)>,
    /// The pseudo-inverse and null space of `[G; A]`, for membership.
    pub(crate) stacked_cache: OnceLock<(Tolerance, Arc<AffineSolution>)>,
}

impl PartialEq for ConstrainedZonotope {
    /// The same data (the caches are ignored).
    fn eq(&self, other: &Self) -> bool {
        self.c == other.c && self.g == other.g && self.a == other.a && self.b == other.b
    }
}

impl ConstrainedZonotope {
    /// `{c + Gξ : Aξ = b, ‖ξ‖∞ ≤ 1}` from the rows of `G` (`n` rows of length `n_g`) and
    /// of `A` (`n_c` rows of length `n_g`).
    ///
    /// # Errors
    /// [`GeometryError::ZeroDimension`] for an empty `c`;
    /// [`GeometryError::DimensionMismatch`] naming `G` or `A` (row count or length) or
    /// `b`; [`GeometryError::NonFinite`] naming `c`, `G`, `A` or `b`.
    pub fn from_rows(c: &[f64], g: &[Vec<f64>], a: &[Vec<f64>], b: &[f64]) -> Result<Self> {
        check_dim(
            "constrained zonotope: rows of G vs length of c",
            c.len(),
            g.len(),
        )?;
        let ng = g.first().map_or(0, Vec::len);
        for row in g {
            check_dim("constrained zonotope: row length of G", ng, row.len())?;
        }
        for row in a {
            check_dim(
                "constrained zonotope: row length of A vs columns of G",
                ng,
                row.len(),
            )?;
        }
        let gm = Mat::from_fn(g.len(), ng, |i, j| g[i][j]);
        let am = Mat::from_fn(a.len(), ng, |i, j| a[i][j]);
        Self::new(c, gm.as_ref(), am.as_ref(), b)
    }

    /// `{c + Gξ : Aξ = b, ‖ξ‖∞ ≤ 1}` from faer matrices (`G`: `n × n_g`, `A`: `n_c × n_g`).
    ///
    /// # Errors
    /// As [`ConstrainedZonotope::from_rows`].
    pub fn new(c: &[f64], g: MatRef<'_, f64>, a: MatRef<'_, f64>, b: &[f64]) -> Result<Self> {
        if c.is_empty() {
            return Err(GeometryError::ZeroDimension {
                what: "constrained zonotope centre c",
            });
        }
        check_dim(
            "constrained zonotope: rows of G vs length of c",
            c.len(),
            g.nrows(),
        )?;
        check_dim(
            "constrained zonotope: columns of A vs columns of G",
            g.ncols(),
            a.ncols(),
        )?;
        check_dim(
            "constrained zonotope: length of b vs rows of A",
            a.nrows(),
            b.len(),
        )?;
        check_finite_vec("constrained zonotope centre c", c)?;
        check_finite(
            "constrained zonotope G",
            g.nrows(),
            |i, j| g[(i, j)],
            g.ncols(),
        )?;
        check_finite(
            "constrained zonotope A",
            a.nrows(),
            |i, j| a[(i, j)],
            a.ncols(),
        )?;
        check_finite_vec("constrained zonotope b", b)?;
        Ok(Self::from_parts(
            c.to_vec(),
            g.to_owned(),
            a.to_owned(),
            b.to_vec(),
        ))
    }

    /// Internal constructor from finite data of consistent shapes: scales the rows of
    /// `A` to unit norm and drops the rows `0 = 0`.
    pub(crate) fn from_parts(c: Vec<f64>, g: Mat<f64>, a: Mat<f64>, b: Vec<f64>) -> Self {
        debug_assert_eq!(c.len(), g.nrows());
        debug_assert_eq!(g.ncols(), a.ncols());
        debug_assert_eq!(a.nrows(), b.len());
        let ng = a.ncols();
        let mut keep = Vec::with_capacity(b.len());
        for (i, &bi) in b.iter().enumerate() {
            let norm = (0..ng).map(|j| a[(i, j)] * a[(i, j)]).sum::<f64>().sqrt();
            if (norm - 1.0).abs() <= 4.0 * f64::EPSILON {
                // rows that are already unit (e.g. read back from JSON) stay bit-exact
                keep.push((i, 1.0));
            } else if norm > ZERO_ROW {
                keep.push((i, 1.0 / norm));
            } else if bi != 0.0 {
                keep.push((i, 1.0));
            }
        }
        let a2 = Mat::from_fn(keep.len(), ng, |r, j| a[(keep[r].0, j)] * keep[r].1);
        let b2 = keep.iter().map(|&(i, s)| b[i] * s).collect();
        ConstrainedZonotope {
            c,
            g,
            a: a2,
            b: b2,
            constraints_cache: OnceLock::new(),
            stacked_cache: OnceLock::new(),
        }
    }

    /// The box `{lo ≤ x ≤ hi}`: centre and one generator per side of positive width,
    /// no constraints (exact).
    pub fn from_box(b: &AxisBox) -> Self {
        Self::from_zonotope(&b.to_zonotope())
    }

    /// The zonotope `{c + Gξ : ‖ξ‖∞ ≤ 1}`, no constraints (exact).
    pub fn from_zonotope(z: &Zonotope) -> Self {
        let n = z.center().len();
        let gens = z.generators();
        let g = Mat::from_fn(n, gens.len(), |i, j| gens[j][i]);
        Self::from_parts(
            z.center().to_vec(),
            g,
            Mat::zeros(0, gens.len()),
            Vec::new(),
        )
    }

    /// The single point `{x}` (no generators).
    ///
    /// # Errors
    /// [`GeometryError::ZeroDimension`] or [`GeometryError::NonFinite`] naming the point.
    pub fn from_point(x: &[f64]) -> Result<Self> {
        if x.is_empty() {
            return Err(GeometryError::ZeroDimension { what: "point" });
        }
        check_finite_vec("point", x)?;
        Ok(Self::from_parts(
            x.to_vec(),
            Mat::zeros(x.len(), 0),
            Mat::zeros(0, 0),
            Vec::new(),
        ))
    }

    /// Ambient dimension `n`.
    pub fn dim(&self) -> usize {
        self.c.len()
    }

    /// Number of generators `n_g` (columns of `G`).
    pub fn n_generators(&self) -> usize {
        self.g.ncols()
    }

    /// Number of equality constraints `n_c` (rows of `A`).
    pub fn n_constraints(&self) -> usize {
        self.a.nrows()
    }

    /// The centre `c`.
    pub fn center(&self) -> &[f64] {
        &self.c
    }

    /// The generator matrix `G` (`n × n_g`).
    pub fn generators(&self) -> MatRef<'_, f64> {
        self.g.as_ref()
    }

    /// The constraint matrix `A` (`n_c × n_g`, unit rows).
    pub fn constraint_matrix(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// The constraint right-hand side `b`.
    pub fn constraint_rhs(&self) -> &[f64] {
        &self.b
    }

    /// The scale `σ = max(1, ‖c‖∞ + maxᵢ Σⱼ |Gᵢⱼ|)` of the tolerance policy: the extent of
    /// the zonotope `{c + Gξ : ‖ξ‖∞ ≤ 1}` that contains `Z`.
    pub fn scale(&self) -> f64 {
        let c = self.c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let r = (0..self.dim())
            .map(|i| {
                (0..self.n_generators())
                    .map(|j| self.g[(i, j)].abs())
                    .sum::<f64>()
            })
            .fold(0.0f64, f64::max);
        (c + r).max(1.0)
    }

    /// Checks the structural invariants (shapes, finite data, unit rows of `A` or zero rows
    /// with `bᵢ ≠ 0`); for tests.
    ///
    /// # Panics
    /// If an invariant is broken.
    pub fn assert_well_formed(&self) {
        assert_eq!(self.g.nrows(), self.c.len());
        assert_eq!(self.a.ncols(), self.g.ncols());
        assert_eq!(self.a.nrows(), self.b.len());
        assert!(self.c.iter().chain(&self.b).all(|v| v.is_finite()));
        for i in 0..self.n_constraints() {
            let norm = (0..self.n_generators())
                .map(|j| self.a[(i, j)].powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                (norm - 1.0).abs() < 1e-12 || (norm == 0.0 && self.b[i] != 0.0),
                "row {i}: norm {norm}"
            );
        }
        for j in 0..self.n_generators() {
            for i in 0..self.dim() {
                assert!(self.g[(i, j)].is_finite());
            }
        }
    }
}

/// Rows of `A` whose norm is below this are zero.
const ZERO_ROW: f64 = 1e-300;

fn rows_of(m: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

#[derive(Serialize, Deserialize)]
struct CzJson {
    c: Vec<f64>,
    #[serde(rename = "G")]
    g: Vec<Vec<f64>>,
    #[serde(rename = "A", default)]
    a: Vec<Vec<f64>>,
    #[serde(default)]
    b: Vec<f64>,
}

impl Serialize for ConstrainedZonotope {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        CzJson {
            c: self.c.clone(),
            g: rows_of(self.g.as_ref()),
            a: rows_of(self.a.as_ref()),
            b: self.b.clone(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for ConstrainedZonotope {
    /// Reads the JSON form and validates it as [`ConstrainedZonotope::from_rows`] does.
    /// With no constraints, `G`'s rows fix `n_g`; rows of `A` must have that length.
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let j = CzJson::deserialize(d)?;
        ConstrainedZonotope::from_rows(&j.c, &j.g, &j.a, &j.b).map_err(serde::de::Error::custom)
    }
}
