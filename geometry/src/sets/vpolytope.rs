//! [`VPolytope`]: the V-representation `conv{v₁, …, v_k}`.

use crate::error::{check_dim, check_finite_vec};
use crate::support::check_direction;
use crate::{GeometryError, Result, Support};
use faer::Mat;

/// The convex hull of finitely many points, stored as the columns of an `n × k` faer
/// matrix. `h(d) = maxⱼ d·vⱼ` (exact).
///
/// ```
/// use stmpc_geometry::{VPolytope, Support};
/// let v = VPolytope::from_points(&[vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]]).unwrap();
/// assert_eq!(v.support_value(&[1.0, 1.0]).unwrap(), 1.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct VPolytope {
    pts: Mat<f64>,
}

impl VPolytope {
    /// `conv(points)`; at least one point, all of the same finite length ≥ 1.
    pub fn from_points(points: &[Vec<f64>]) -> Result<Self> {
        let first = points
            .first()
            .ok_or(GeometryError::EmptySet { what: "point list" })?;
        let n = first.len();
        if n == 0 {
            return Err(GeometryError::ZeroDimension { what: "points" });
        }
        for p in points {
            check_dim("point length", n, p.len())?;
            check_finite_vec("point", p)?;
        }
        Ok(VPolytope {
            pts: Mat::from_fn(n, points.len(), |i, j| points[j][i]),
        })
    }

    /// Number of points `k`.
    pub fn n_points(&self) -> usize {
        self.pts.ncols()
    }

    /// Point `j`.
    pub fn point(&self, j: usize) -> &[f64] {
        self.pts.col_as_slice(j)
    }

    /// All points as vectors.
    pub fn points(&self) -> Vec<Vec<f64>> {
        (0..self.n_points())
            .map(|j| self.point(j).to_vec())
            .collect()
    }

    /// The points as an `n × k` faer matrix.
    pub fn as_mat(&self) -> &Mat<f64> {
        &self.pts
    }
}

impl Support for VPolytope {
    fn is_closed_form(&self) -> bool {
        true
    }
    fn dim(&self) -> usize {
        self.pts.nrows()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        check_direction(self.dim(), d)?;
        let (mut best, mut arg) = (f64::NEG_INFINITY, 0);
        for j in 0..self.n_points() {
            let v: f64 = self.point(j).iter().zip(d).map(|(a, b)| a * b).sum();
            if v > best {
                best = v;
                arg = j;
            }
        }
        Ok((best, self.point(arg).to_vec()))
    }
}

impl serde::Serialize for VPolytope {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(serde::Serialize)]
        struct V {
            vertices: Vec<Vec<f64>>,
        }
        V {
            vertices: self.points(),
        }
        .serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for VPolytope {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        struct V {
            vertices: Vec<Vec<f64>>,
        }
        let v = V::deserialize(d)?;
        VPolytope::from_points(&v.vertices).map_err(serde::de::Error::custom)
    }
}
