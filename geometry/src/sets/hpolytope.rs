//! [`HPolytope`]: the H-representation `{x ∈ ℝⁿ : A x ≤ b}`.

use crate::error::{check_dim, check_finite, check_finite_vec};
use crate::lp::RowSource;
use crate::{GeometryError, Result, Tolerance};
use faer::{Mat, MatRef};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A polyhedron `{x ∈ ℝⁿ : A x ≤ b}` with unit-norm rows.
///
/// Rows are normalised at construction (`‖aᵢ‖₂ = 1`, see [`crate::tolerance`]), zero rows
/// with `bᵢ ≥ 0` are dropped, and non-finite input is refused. `A` is stored row-major
/// in one contiguous buffer of exactly `m·n` values (a faer `Mat` pads every column to a
/// multiple of 8 values, which made a 2-D set four times larger than its data); faer
/// views of `A` and `Aᵀ` borrow that buffer without copying.
///
/// Boundedness and non-emptiness are *not* enforced here, since intermediate results
/// may be empty; operations that need a polytope check and return
/// [`GeometryError::EmptySet`] or [`GeometryError::Unbounded`].
///
/// Serialised as `{"A": [[...], ...], "b": [...]}` (the normalised rows), loadable in
/// NumPy or as MPT3's `Polyhedron('A', A, 'b', b)`.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let p = HPolytope::from_box(&[-1.0, -2.0], &[1.0, 2.0]).unwrap();
/// assert_eq!(p.dim(), 2);
/// assert_eq!(p.n_rows(), 4);
/// assert!(p.contains(&[0.5, -1.5]));
/// assert!(!p.contains(&[1.5, 0.0]));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HPolytope {
    /// The ambient dimension `n` (kept apart: `rows` is empty when `m = 0`).
    n: usize,
    /// `A`, row-major (`m · n` values): row `i` is `rows[i n .. (i + 1) n]`.
    rows: Vec<f64>,
    b: Vec<f64>,
}

impl HPolytope {
    /// Builds `{x : aᵢ·x ≤ bᵢ}` from rows `a` (each of length `n`) and `b`.
    ///
    /// # Errors
    /// [`GeometryError::ZeroDimension`], [`GeometryError::DimensionMismatch`] (a row of the
    /// wrong length, or `b` of the wrong length), [`GeometryError::NonFinite`],
    /// [`GeometryError::InfeasibleZeroRow`].
    pub fn from_halfspaces(a: &[Vec<f64>], b: &[f64]) -> Result<Self> {
        check_dim("b length vs number of rows of A", a.len(), b.len())?;
        let n = a.first().map_or(0, |r| r.len());
        if n == 0 {
            return Err(GeometryError::ZeroDimension {
                what: "A (no rows or empty rows; use from_rows_dim)",
            });
        }
        for row in a {
            check_dim("row length of A", n, row.len())?;
        }
        Self::from_fn(n, a.len(), |i, j| a[i][j], b)
    }

    /// Builds a polyhedron in `n` variables from a row accessor; the general constructor.
    ///
    /// Zero rows with `bᵢ ≥ 0` are dropped; `m = 0` gives all of `ℝⁿ`.
    pub fn from_fn(n: usize, m: usize, a: impl Fn(usize, usize) -> f64, b: &[f64]) -> Result<Self> {
        if n == 0 {
            return Err(GeometryError::ZeroDimension { what: "A" });
        }
        check_dim("b length vs number of rows of A", m, b.len())?;
        check_finite("A", m, &a, n)?;
        check_finite_vec("b", b)?;
        let mut cols: Vec<f64> = Vec::with_capacity(n * m);
        let mut rhs = Vec::with_capacity(m);
        for (i, &bi) in b.iter().enumerate() {
            let norm = (0..n).map(|j| a(i, j).powi(2)).sum::<f64>().sqrt();
            if norm <= f64::MIN_POSITIVE.sqrt() {
                if bi < 0.0 {
                    return Err(GeometryError::InfeasibleZeroRow { row: i, b: bi });
                }
                continue;
            }
            // rows that are already unit (e.g. read back from JSON) are kept bit-exact
            let norm = if (norm - 1.0).abs() <= 4.0 * f64::EPSILON {
                1.0
            } else {
                norm
            };
            cols.extend((0..n).map(|j| a(i, j) / norm));
            rhs.push(bi / norm);
        }
        Ok(Self::from_normalized(n, cols, rhs))
    }

    /// Internal constructor from already normalised, finite, row-major data.
    pub(crate) fn from_normalized(n: usize, rows: Vec<f64>, b: Vec<f64>) -> Self {
        debug_assert!(rows
            .chunks(n.max(1))
            .all(|r| (r.iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs() < 1e-9));
        let m = b.len();
        debug_assert_eq!(rows.len(), m * n);
        let mut rows = rows;
        rows.truncate(m * n);
        HPolytope { n, rows, b }
    }

    /// The same rows with new right-hand sides (no copy through row-major data).
    pub(crate) fn with_rhs(&self, b: Vec<f64>) -> Self {
        debug_assert_eq!(b.len(), self.b.len());
        HPolytope {
            n: self.n,
            rows: self.rows.clone(),
            b,
        }
    }

    /// Internal constructor from unnormalised but finite rows (normalises, drops zero
    /// rows). Used by operations whose rows come from arithmetic on valid sets.
    pub(crate) fn from_rows_unchecked(n: usize, rows: &[f64], b: &[f64]) -> Self {
        let mut out = Vec::with_capacity(rows.len());
        let mut rhs = Vec::with_capacity(b.len());
        for (i, bi) in b.iter().enumerate() {
            let r = &rows[i * n..(i + 1) * n];
            let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            // A (numerically) zero row reads 0 ≤ b: drop it when b ≥ 0, and keep the
            // canonical empty pair when b < 0 so that emptiness is preserved.
            if norm <= ZERO_ROW || !norm.is_finite() || !bi.is_finite() {
                if *bi < -ZERO_ROW && norm.is_finite() {
                    out.extend((0..n).map(|j| if j == 0 { 1.0 } else { 0.0 }));
                    rhs.push(-1.0);
                    out.extend((0..n).map(|j| if j == 0 { -1.0 } else { 0.0 }));
                    rhs.push(-1.0);
                }
                continue;
            }
            out.extend(r.iter().map(|v| v / norm));
            rhs.push(bi / norm);
        }
        Self::from_normalized(n, out, rhs)
    }

    /// The axis-aligned box `{x : lo ≤ x ≤ hi}`.
    ///
    /// # Errors
    /// Dimension mismatch, non-finite bounds, or [`GeometryError::InvertedBounds`].
    pub fn from_box(lo: &[f64], hi: &[f64]) -> Result<Self> {
        crate::AxisBox::new(lo, hi).map(|b| b.to_hpolytope())
    }

    /// The polyhedron `ℝⁿ` (no constraints).
    pub fn universe(n: usize) -> Result<Self> {
        Self::from_fn(n, 0, |_, _| 0.0, &[])
    }

    /// Ambient dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of rows `m`.
    pub fn n_rows(&self) -> usize {
        self.b.len()
    }

    /// Row `i` of `A` (unit norm).
    ///
    /// # Panics
    /// If `i ≥ m` (an index bug, not user input).
    pub fn row(&self, i: usize) -> &[f64] {
        &self.rows[i * self.n..(i + 1) * self.n]
    }

    /// All rows of `A`, row-major (`m · n` values).
    pub fn rows_flat(&self) -> &[f64] {
        &self.rows
    }

    /// The right-hand side `b`.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// `Aᵀ` (`n × m`) as a faer view of the stored rows, without copying.
    pub fn a_transposed(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.rows, self.n, self.b.len())
    }

    /// `A` as a new `m × n` faer matrix.
    pub fn a(&self) -> Mat<f64> {
        self.a_transposed().transpose().to_owned()
    }

    /// Rows of `A` as vectors (for serialisation and display).
    pub fn rows(&self) -> Vec<Vec<f64>> {
        (0..self.n_rows()).map(|i| self.row(i).to_vec()).collect()
    }

    /// Iterator over `(aᵢ, bᵢ)`.
    pub fn halfspaces(&self) -> impl Iterator<Item = (&[f64], f64)> + '_ {
        (0..self.n_rows()).map(move |i| (self.row(i), self.b[i]))
    }

    /// The scale `σ = max(1, maxᵢ |bᵢ|)` used by the tolerance policy.
    pub fn scale(&self) -> f64 {
        self.b.iter().fold(1.0f64, |a, v| a.max(v.abs()))
    }

    /// `maxᵢ (aᵢ·x − bᵢ)`: negative inside, zero on the boundary, the distance to the
    /// violated hyperplane outside (rows have unit norm). `−∞` for `ℝⁿ`.
    pub fn max_violation(&self, x: &[f64]) -> f64 {
        self.halfspaces()
            .map(|(a, b)| dot(a, x) - b)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// `x ∈ P` under the default tolerance. A point of the wrong length is not a member.
    pub fn contains(&self, x: &[f64]) -> bool {
        self.contains_tol(x, &Tolerance::DEFAULT)
    }

    /// `x ∈ P` with `maxᵢ(aᵢ·x − bᵢ) ≤ tol.distance(σ)`.
    pub fn contains_tol(&self, x: &[f64], tol: &Tolerance) -> bool {
        x.len() == self.dim() && self.max_violation(x) <= tol.distance(self.scale())
    }

    /// `x ∈ P` with an explicit distance tolerance `eps`, stopping at the first violated
    /// row (the fast path of on-line membership tests, where `eps` is precomputed).
    pub fn contains_eps(&self, x: &[f64], eps: f64) -> bool {
        x.len() == self.dim() && (0..self.n_rows()).all(|i| dot(self.row(i), x) <= self.b[i] + eps)
    }

    /// Checks the structural invariants (unit rows, finite data); for tests.
    ///
    /// # Panics
    /// If an invariant is broken.
    pub fn assert_well_formed(&self) {
        assert_eq!(self.rows.len(), self.n * self.b.len());
        for (a, b) in self.halfspaces() {
            let norm = dot(a, a).sqrt();
            assert!((norm - 1.0).abs() < 1e-12, "row norm {norm}");
            assert!(b.is_finite() && a.iter().all(|v| v.is_finite()));
        }
    }
}

impl RowSource for HPolytope {
    fn dim(&self) -> usize {
        self.dim()
    }
    fn n_rows(&self) -> usize {
        self.n_rows()
    }
    fn row(&self, i: usize) -> &[f64] {
        self.row(i)
    }
    fn rhs(&self, i: usize) -> f64 {
        self.b[i]
    }
}

/// Rows produced by arithmetic (Fourier–Motzkin combinations, preimages) whose norm is
/// below this are numerically zero: `0·x ≤ b`.
const ZERO_ROW: f64 = 1e-9;

/// `Σ aᵢ bᵢ` over the common length, summed left to right ([`dot_product`]).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    dot_product(a, b)
}

/// `Σ aᵢ bᵢ` over the common length, summed left to right from `−0`, as
/// `a.iter().zip(b).map(|(x, y)| x * y).sum()` sums it (bit for bit), with the lengths
/// 2, 3 and 4 of the benchmark systems written out: the inner loop of vertex
/// enumeration and of every vertex check.
///
/// ```
/// use stmpc_geometry::dot_product;
/// assert_eq!(dot_product(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]), 32.0);
/// assert_eq!(dot_product(&[1.0, 2.0], &[3.0]), 3.0);
/// ```
#[inline]
pub fn dot_product(a: &[f64], b: &[f64]) -> f64 {
    match (a, b) {
        ([a0, a1], [b0, b1]) => a0 * b0 + a1 * b1,
        ([a0, a1, a2], [b0, b1, b2]) => a0 * b0 + a1 * b1 + a2 * b2,
        ([a0, a1, a2, a3], [b0, b1, b2, b3]) => a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3,
        _ => a.iter().zip(b).map(|(x, y)| x * y).sum(),
    }
}

#[derive(Serialize)]
struct HRepJson {
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    /// Needed when there are no rows (`ℝⁿ`).
    #[serde(skip_serializing_if = "Option::is_none")]
    dim: Option<usize>,
}

/// What [`HPolytope`] reads: the fields of [`HRepJson`], the rows of `A` read into one
/// row-major buffer.
#[derive(Deserialize)]
struct HRepJsonIn {
    #[serde(rename = "A")]
    a: FlatRows,
    b: Vec<f64>,
    #[serde(default)]
    dim: Option<usize>,
}

/// The rows of a matrix read into one buffer (no allocation per row), with the length of
/// the first row and the first row of another length, for the checks of
/// [`HPolytope::from_halfspaces`].
#[derive(Default)]
struct FlatRows {
    values: Vec<f64>,
    rows: usize,
    width: usize,
    /// The length of the first row whose length is not `width`.
    ragged: Option<usize>,
}

impl FlatRows {
    /// [`HPolytope::from_halfspaces`] of these rows and `b`: the same checks in the same
    /// order, the same polytope.
    fn polytope(&self, b: &[f64]) -> Result<HPolytope> {
        check_dim("b length vs number of rows of A", self.rows, b.len())?;
        if self.width == 0 {
            return Err(GeometryError::ZeroDimension {
                what: "A (no rows or empty rows; use from_rows_dim)",
            });
        }
        if let Some(len) = self.ragged {
            check_dim("row length of A", self.width, len)?;
        }
        let n = self.width;
        HPolytope::from_fn(n, self.rows, |i, j| self.values[i * n + j], b)
    }
}

impl<'de> Deserialize<'de> for FlatRows {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Rows;
        impl<'de> serde::de::Visitor<'de> for Rows {
            type Value = FlatRows;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a list of rows (lists of numbers)")
            }
            fn visit_seq<S: serde::de::SeqAccess<'de>>(
                self,
                mut seq: S,
            ) -> std::result::Result<FlatRows, S::Error> {
                let mut out = FlatRows::default();
                while let Some(len) = seq.next_element_seed(Row(&mut out.values))? {
                    if out.rows == 0 {
                        out.width = len;
                    } else if len != out.width && out.ragged.is_none() {
                        out.ragged = Some(len);
                    }
                    out.rows += 1;
                }
                Ok(out)
            }
        }
        d.deserialize_seq(Rows)
    }
}

/// One row, appended to the buffer; its value is the row's length.
struct Row<'a>(&'a mut Vec<f64>);

impl<'de> serde::de::DeserializeSeed<'de> for Row<'_> {
    type Value = usize;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> std::result::Result<usize, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Row<'_> {
    type Value = usize;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a row (a list of numbers)")
    }
    fn visit_seq<S: serde::de::SeqAccess<'de>>(
        self,
        mut seq: S,
    ) -> std::result::Result<usize, S::Error> {
        let mut len = 0;
        while let Some(x) = seq.next_element::<f64>()? {
            self.0.push(x);
            len += 1;
        }
        Ok(len)
    }
}

impl Serialize for HPolytope {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let dim = (self.n_rows() == 0).then_some(self.dim());
        HRepJson {
            a: self.rows(),
            b: self.b.clone(),
            dim,
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for HPolytope {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let j = HRepJsonIn::deserialize(d)?;
        let res = match (j.a.rows == 0, j.dim) {
            (true, Some(n)) => HPolytope::universe(n),
            _ => j.a.polytope(&j.b),
        };
        res.map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reading JSON gives what `from_halfspaces` gives on the same rows: the same
    /// polytope, bit for bit, or the same error (rows of unequal length, no columns, a
    /// `b` of another length), and `ℝⁿ` from no rows with `dim`.
    #[test]
    fn json_reads_like_from_halfspaces() {
        let cases: Vec<(Vec<Vec<f64>>, Vec<f64>)> = vec![
            (
                vec![vec![2.0, 0.0], vec![0.6, 0.8], vec![-1.0, -1.0]],
                vec![4.0, 1.0, 3.0],
            ),
            (
                vec![vec![1.0, 0.0, 0.0], vec![0.0, 0.0, 0.0]],
                vec![1.0, 2.0],
            ),
            (vec![vec![1.0, 0.0], vec![1.0]], vec![1.0, 1.0]),
            (
                vec![vec![1.0, 0.0], vec![1.0, 0.0, 2.0], vec![1.0]],
                vec![1.0, 1.0, 1.0],
            ),
            (vec![vec![], vec![]], vec![1.0, 1.0]),
            (vec![vec![1.0, 0.0]], vec![1.0, 1.0]),
            (vec![], vec![]),
            (vec![vec![0.0, 0.0]], vec![-1.0]),
        ];
        for (a, b) in cases {
            let text = serde_json::json!({ "A": a, "b": b }).to_string();
            let read: std::result::Result<HPolytope, _> = serde_json::from_str(&text);
            match (read, HPolytope::from_halfspaces(&a, &b)) {
                (Ok(r), Ok(p)) => {
                    assert_eq!(r.rows_flat(), p.rows_flat(), "{text}");
                    assert_eq!(r.b(), p.b(), "{text}");
                    assert_eq!(r.dim(), p.dim(), "{text}");
                }
                (Err(r), Err(p)) => {
                    // serde_json adds the position
                    assert!(
                        r.to_string().starts_with(&p.to_string()),
                        "{text}: {r} vs {p}"
                    );
                }
                (r, p) => panic!("{text}: read {r:?}, from_halfspaces {p:?}"),
            }
        }
        let universe: HPolytope = serde_json::from_str(r#"{"A": [], "b": [], "dim": 3}"#).unwrap();
        assert_eq!((universe.dim(), universe.n_rows()), (3, 0));
    }

    #[test]
    fn rows_are_normalised_and_zero_rows_handled() {
        let p = HPolytope::from_halfspaces(
            &[vec![2.0, 0.0], vec![0.0, 0.0], vec![0.0, -3.0]],
            &[4.0, 1.0, 3.0],
        )
        .unwrap();
        assert_eq!(p.n_rows(), 2);
        assert_eq!(p.b(), &[2.0, 1.0]);
        p.assert_well_formed();
        let e = HPolytope::from_halfspaces(&[vec![0.0, 0.0]], &[-1.0]).unwrap_err();
        assert_eq!(e, GeometryError::InfeasibleZeroRow { row: 0, b: -1.0 });
    }

    #[test]
    fn bad_input_is_typed() {
        let e = HPolytope::from_halfspaces(&[vec![1.0, f64::NAN]], &[1.0]).unwrap_err();
        assert!(matches!(
            e,
            GeometryError::NonFinite {
                what: "A",
                row: 0,
                col: 1,
                ..
            }
        ));
        let e = HPolytope::from_halfspaces(&[vec![1.0, 0.0], vec![1.0]], &[1.0, 1.0]).unwrap_err();
        assert!(matches!(e, GeometryError::DimensionMismatch { .. }));
        let e = HPolytope::from_halfspaces(&[vec![1.0]], &[1.0, 2.0]).unwrap_err();
        assert!(matches!(e, GeometryError::DimensionMismatch { .. }));
        let e = HPolytope::from_halfspaces(&[vec![1.0]], &[f64::INFINITY]).unwrap_err();
        assert!(matches!(e, GeometryError::NonFinite { what: "b", .. }));
        assert!(HPolytope::from_halfspaces(&[], &[]).is_err());
    }

    #[test]
    fn json_round_trip() {
        let p = HPolytope::from_box(&[-1.0, 0.0], &[1.0, 3.0]).unwrap();
        let s = serde_json::to_string(&p).unwrap();
        assert!(s.starts_with("{\"A\":[["));
        let q: HPolytope = serde_json::from_str(&s).unwrap();
        assert_eq!(p, q);
        let bad: std::result::Result<HPolytope, _> =
            serde_json::from_str("{\"A\":[[1.0,0.0]],\"b\":[1.0,2.0]}");
        assert!(bad.unwrap_err().to_string().contains("dimension mismatch"));
    }
}
