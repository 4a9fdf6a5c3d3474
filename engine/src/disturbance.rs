//! Disturbance sets `D` and the composition of eq. (40) ([`compose_error_sources`]) and
//! of measured states ([`compose_measured`]).

use crate::{EngineError, Result};
use faer::Mat;
use serde::{Deserialize, Serialize};
use stmpc_geometry::Tolerance;
use stmpc_geometry::{AxisBox, HPolytope, Support, Zonotope};

/// An additive disturbance set `D ∋ 0`, any [`Support`] set in closed form or an
/// H-polytope (the default in the thesis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Disturbance {
    /// An axis box.
    Box(AxisBox),
    /// A zonotope (e.g. the composed set of eq. (40)).
    Zonotope(Zonotope),
    /// A general H-polytope.
    Polytope(HPolytope),
}

impl Disturbance {
    /// Ambient dimension.
    pub fn dim(&self) -> usize {
        match self {
            Disturbance::Box(b) => b.dim(),
            Disturbance::Zonotope(z) => z.dim(),
            Disturbance::Polytope(p) => p.dim(),
        }
    }

    /// `D ⊕ [−δ, δ]ⁿ` (`D` itself for `δ = 0`): a box grows by `δ` on every side, a
    /// zonotope gains the generators `δ·eᵢ`, a polytope is summed with the box
    /// ([`stmpc_geometry::ops::minkowski_sum::minkowski_sum`]).
    ///
    /// ```
    /// use stmpc_engine::disturbance::Disturbance;
    /// use stmpc_geometry::{AxisBox, Support};
    /// let d = Disturbance::Box(AxisBox::symmetric(&[0.1, 0.2])?);
    /// let e = d.enlarged(0.05, &Default::default())?;
    /// assert!((e.support_value(&[1.0, 0.0])? - 0.15).abs() < 1e-15);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// A `δ` that is not finite and `≥ 0`, or a failed Minkowski sum.
    pub fn enlarged(&self, delta: f64, tol: &stmpc_geometry::Tolerance) -> Result<Disturbance> {
        if !(delta.is_finite() && delta >= 0.0) {
            return Err(crate::EngineError::InvalidSetting {
                what: "family.disturbance_margin",
                value: delta,
                reason: "must be a finite number ≥ 0 (state units)",
            });
        }
        if delta == 0.0 {
            return Ok(self.clone());
        }
        let n = self.dim();
        Ok(match self {
            Disturbance::Box(b) => {
                let lo: Vec<f64> = b.lo().iter().map(|x| x - delta).collect();
                let hi: Vec<f64> = b.hi().iter().map(|x| x + delta).collect();
                Disturbance::Box(stmpc_geometry::AxisBox::new(&lo, &hi)?)
            }
            Disturbance::Zonotope(z) => {
                let mut g = z.generators().to_vec();
                for i in 0..n {
                    let mut e = vec![0.0; n];
                    e[i] = delta;
                    g.push(e);
                }
                Disturbance::Zonotope(stmpc_geometry::Zonotope::new(z.center(), &g)?)
            }
            Disturbance::Polytope(p) => {
                let cube = stmpc_geometry::HPolytope::from_box(&vec![-delta; n], &vec![delta; n])?;
                Disturbance::Polytope(stmpc_geometry::ops::minkowski_sum::minkowski_sum(
                    p, &cube, tol,
                )?)
            }
        })
    }

    /// The H-representation `{w : fᵢ·w ≤ gᵢ}` used by the mRPI α-test.
    pub fn to_hpolytope(&self) -> Result<HPolytope> {
        Ok(match self {
            Disturbance::Box(b) => b.to_hpolytope(),
            Disturbance::Zonotope(z) => z.to_hpolytope(&Tolerance::DEFAULT)?,
            Disturbance::Polytope(p) => p.minimized()?,
        })
    }

    /// The vertices of `D` (sign vectors for zonotopes: a superset of the vertices, at
    /// most 2¹⁶ points), for adversarial simulation and vertex-wise certification.
    pub fn vertices(&self) -> Result<Vec<Vec<f64>>> {
        Ok(match self {
            Disturbance::Box(b) => b.corners(),
            Disturbance::Zonotope(z) => {
                let k = z.generators().len();
                if k > 16 {
                    z.to_hpolytope(&Tolerance::DEFAULT)?.vertices()?
                } else {
                    (0..1usize << k)
                        .map(|mask| {
                            let mut x = z.center().to_vec();
                            for (j, g) in z.generators().iter().enumerate() {
                                let s = if mask >> j & 1 == 1 { 1.0 } else { -1.0 };
                                x.iter_mut().zip(g).for_each(|(a, b)| *a += s * b);
                            }
                            x
                        })
                        .collect()
                }
            }
            Disturbance::Polytope(p) => p.vertices()?,
        })
    }

    /// Checks `0 ∈ D` (eq. (3)).
    pub fn validate(&self) -> Result<()> {
        let zero = vec![0.0; self.dim()];
        let inside = match self {
            Disturbance::Box(b) => {
                b.lo().iter().all(|v| *v <= 0.0) && b.hi().iter().all(|v| *v >= 0.0)
            }
            Disturbance::Zonotope(z) => {
                let p = z.to_hpolytope(&Tolerance::DEFAULT);
                p.map(|p| p.contains(&zero))
                    .unwrap_or_else(|_| z.center().iter().all(|c| *c == 0.0))
            }
            Disturbance::Polytope(p) => p.contains(&zero),
        };
        if inside {
            Ok(())
        } else {
            Err(EngineError::InvalidSetting {
                what: "D: the disturbance set must contain 0",
                value: 0.0,
                reason: "0 ∉ D",
            })
        }
    }
}

impl Support for Disturbance {
    fn dim(&self) -> usize {
        Disturbance::dim(self)
    }
    fn support(&self, d: &[f64]) -> stmpc_geometry::Result<(f64, Vec<f64>)> {
        match self {
            Disturbance::Box(b) => b.support(d),
            Disturbance::Zonotope(z) => z.support(d),
            Disturbance::Polytope(p) => p.support(d),
        }
    }
    fn support_value(&self, d: &[f64]) -> stmpc_geometry::Result<f64> {
        match self {
            Disturbance::Box(b) => b.support_value(d),
            Disturbance::Zonotope(z) => z.support_value(d),
            Disturbance::Polytope(p) => p.support_value(d),
        }
    }
    fn is_closed_form(&self) -> bool {
        !matches!(self, Disturbance::Polytope(_))
    }
}

/// The disturbance of three error sources, eq. (40) of the thesis:
/// `D = G_p·D^p ⊕ B·D^{Pa} ⊕ A·D^m`, exactly, as a zonotope (all three terms are boxes
/// mapped linearly).
///
/// `dp` (`|d^p| ≤ dp`, n entries) bounds the model error, `dpa` (`|e_Pa| ≤ dpa`, m
/// entries) the compensation error and `dm` (`|d^m| ≤ dm`, n entries) the measurement
/// error.
pub fn compose_error_sources(
    gp: &Mat<f64>,
    dp: &[f64],
    b: &Mat<f64>,
    dpa: &[f64],
    a: &Mat<f64>,
    dm: &[f64],
) -> Result<Zonotope> {
    let n = a.nrows();
    let mut gens: Vec<Vec<f64>> = Vec::new();
    for (m, r) in [(gp, dp), (b, dpa), (a, dm)] {
        if m.ncols() != r.len() || m.nrows() != n {
            return Err(EngineError::Shape {
                what: "eq. (40) term",
                expected_rows: n,
                expected_cols: r.len(),
                rows: m.nrows(),
                cols: m.ncols(),
            });
        }
        for (j, rj) in r.iter().enumerate() {
            if !(rj.is_finite() && *rj >= 0.0) {
                return Err(EngineError::InvalidSetting {
                    what: "eq. (40) disturbance bound",
                    value: *rj,
                    reason: "must be finite and ≥ 0",
                });
            }
            gens.push((0..n).map(|i| m[(i, j)] * rj).collect());
        }
    }
    Ok(Zonotope::new(&vec![0.0; n], &gens)?)
}

/// The disturbance a family must reject when the controller acts on measurements
/// `y = x + v`, `v ∈ V` (symmetric about 0), and its index is read from `y`:
/// `D = W ⊕ A·V ⊕ V` (as a zonotope; `W` and `V` boxes or zonotopes). The thesis's
/// eq. (40) keeps `A·D^m` only; see [`crate::simulate::simulate_with`] for why the
/// measured index also needs `V`.
pub fn compose_measured(w: &Disturbance, a: &Mat<f64>, v: &Disturbance) -> Result<Zonotope> {
    let as_z = |d: &Disturbance, what: &'static str| -> Result<Zonotope> {
        match d {
            Disturbance::Box(b) => Ok(b.to_zonotope()),
            Disturbance::Zonotope(z) => Ok(z.clone()),
            Disturbance::Polytope(_) => Err(EngineError::InvalidSetting {
                what,
                value: 0.0,
                reason: "must be a box or zonotope to compose exactly",
            }),
        }
    };
    let wz = as_z(w, "W")?;
    let vz = as_z(v, "V")?;
    let n = a.nrows();
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| a[(i, j)]).collect())
        .collect();
    let av = vz.mapped(&rows, None)?;
    Ok(wz.sum(&av)?.sum(&vz)?)
}
