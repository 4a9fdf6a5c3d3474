//! [`Ball`]: the Euclidean ball `B_r(c) = {x : ‖x − c‖₂ ≤ r}`.

use crate::error::check_finite_vec;
use crate::support::check_direction;
use crate::{GeometryError, Result, Support};

/// The Euclidean ball `{x : ‖x − c‖₂ ≤ r}`, `h(d) = c·d + r‖d‖₂` (exact).
///
/// Needed for `B_δ` in the thesis's eq. (60): `W = B_δ ⊕ T⁰` is tested through its
/// support function, with no polygonal approximation.
///
/// ```
/// use stmpc_geometry::{Ball, Support};
/// let b = Ball::new(&[1.0, 0.0], 2.0).unwrap();
/// assert!((b.support_value(&[3.0, 4.0]).unwrap() - 13.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ball {
    center: Vec<f64>,
    radius: f64,
}

impl Ball {
    /// `B_r(c)`; `r ≥ 0` and finite.
    pub fn new(center: &[f64], radius: f64) -> Result<Self> {
        if center.is_empty() {
            return Err(GeometryError::ZeroDimension {
                what: "ball centre",
            });
        }
        check_finite_vec("ball centre", center)?;
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(GeometryError::InvalidArgument {
                what: "ball radius",
                value: radius,
                reason: "must be finite and ≥ 0",
            });
        }
        Ok(Ball {
            center: center.to_vec(),
            radius,
        })
    }

    /// Centre.
    pub fn center(&self) -> &[f64] {
        &self.center
    }

    /// Radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl Support for Ball {
    fn is_closed_form(&self) -> bool {
        true
    }
    fn dim(&self) -> usize {
        self.center.len()
    }
    fn support(&self, d: &[f64]) -> Result<(f64, Vec<f64>)> {
        check_direction(self.dim(), d)?;
        let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let s = if norm > 0.0 { self.radius / norm } else { 0.0 };
        let x: Vec<f64> = self.center.iter().zip(d).map(|(c, v)| c + s * v).collect();
        Ok((self.support_value(d)?, x))
    }
    fn support_value(&self, d: &[f64]) -> Result<f64> {
        check_direction(self.dim(), d)?;
        let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        Ok(self.center.iter().zip(d).map(|(c, v)| c * v).sum::<f64>() + self.radius * norm)
    }
}
