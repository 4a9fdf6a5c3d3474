//! [`LtiSystem`]: `x⁺ = A x + B u + d`, `x ∈ X`, `u ∈ U`, `d ∈ D` (eqs. (1)–(3)), with
//! its sampling time `T_s` when it has one.
//!
//! ## Entry points
//! * [`LtiSystem::new`] (a discrete-time model, no `T_s` unless stated with
//!   [`LtiSystem::with_sampling_time`]); [`LtiSystem::from_continuous`] (ZOH, eq. (28),
//!   which records `T_s`); [`LtiSystem::discretize`] for the matrices alone.
//! * [`LtiSystem::equilibrium`], [`LtiSystem::check_equilibrium`].
//! * [`LtiSystem::to_json`] / [`LtiSystem::from_json`] ([`LtiSystemJson`]).

use crate::disturbance::Disturbance;
use crate::linalg::{check_finite, expm, mat_from_rows, mat_to_rows, mat_vec};
use crate::{EngineError, Result};
use faer::linalg::solvers::Solve;
use faer::Mat;
use serde::{Deserialize, Serialize};
use stmpc_geometry::HPolytope;

/// A constrained discrete-time LTI system with additive disturbance, and the sampling
/// time `T_s` of its steps when it is known (a system discretised from a continuous
/// model knows it; one given in discrete form knows it only when the user states it).
#[derive(Debug, Clone, PartialEq)]
pub struct LtiSystem {
    a: Mat<f64>,
    b: Mat<f64>,
    x: HPolytope,
    u: HPolytope,
    d: Disturbance,
    ts: Option<f64>,
}

/// Serialised form of [`LtiSystem`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LtiSystemJson {
    /// `A` rows.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// `B` rows.
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// State constraint set `X`.
    #[serde(rename = "X")]
    pub x: HPolytope,
    /// Input constraint set `U`.
    #[serde(rename = "U")]
    pub u: HPolytope,
    /// Disturbance set `D`.
    #[serde(rename = "D")]
    pub d: Disturbance,
    /// Sampling time `T_s` in seconds, when known (absent in files written before it
    /// was stored, and for systems given in discrete form without one).
    #[serde(rename = "T_s", default, skip_serializing_if = "Option::is_none")]
    pub ts: Option<f64>,
}

impl LtiSystem {
    /// Validated constructor.
    ///
    /// # Errors
    /// Shape errors (`A` not `n × n`, `B` not `n × m`, sets of the wrong dimension),
    /// non-finite entries, empty or unbounded `X` or `U` (both must be compact and
    /// non-empty, eq. (2)), `0 ∉ D`.
    #[allow(non_snake_case)]
    pub fn new(
        A: Mat<f64>,
        B: Mat<f64>,
        X: HPolytope,
        U: HPolytope,
        D: Disturbance,
    ) -> Result<Self> {
        let n = A.nrows();
        if n == 0 || A.ncols() != n {
            return Err(EngineError::Shape {
                what: "A",
                expected_rows: n.max(1),
                expected_cols: n.max(1),
                rows: A.nrows(),
                cols: A.ncols(),
            });
        }
        if B.nrows() != n || B.ncols() == 0 {
            return Err(EngineError::Shape {
                what: "B",
                expected_rows: n,
                expected_cols: B.ncols().max(1),
                rows: B.nrows(),
                cols: B.ncols(),
            });
        }
        check_finite("A", &A)?;
        check_finite("B", &B)?;
        let m = B.ncols();
        check_set("X", &X, n)?;
        check_set("U", &U, m)?;
        if D.dim() != n {
            return Err(EngineError::Shape {
                what: "D (dimension)",
                expected_rows: n,
                expected_cols: 1,
                rows: D.dim(),
                cols: 1,
            });
        }
        D.validate()?;
        Ok(LtiSystem {
            a: A,
            b: B,
            x: X,
            u: U,
            d: D,
            ts: None,
        })
    }

    /// From a continuous-time model `ẋ = A_c x + B_c u` by zero-order hold with sampling
    /// time `T_s` ([`LtiSystem::discretize`], eq. (28)); the system records `T_s`.
    ///
    /// ```
    /// use stmpc_engine::{disturbance::Disturbance, LtiSystem};
    /// use stmpc_geometry::{AxisBox, HPolytope};
    /// // ẋ = u sampled at T_s = 0.1 s: x⁺ = x + 0.1·u
    /// let sys = LtiSystem::from_continuous(&faer::mat![[0.0]], &faer::mat![[1.0]], 0.1,
    ///     HPolytope::from_box(&[-1.0], &[1.0]).unwrap(), HPolytope::from_box(&[-1.0], &[1.0]).unwrap(),
    ///     Disturbance::Box(AxisBox::symmetric(&[0.01]).unwrap())).unwrap();
    /// assert_eq!(sys.sampling_time(), Some(0.1));
    /// assert!((sys.b()[(0, 0)] - 0.1).abs() < 1e-15);
    /// ```
    ///
    /// # Errors
    /// As [`LtiSystem::discretize`] and [`LtiSystem::new`].
    #[allow(non_snake_case)]
    pub fn from_continuous(
        A_c: &Mat<f64>,
        B_c: &Mat<f64>,
        ts: f64,
        X: HPolytope,
        U: HPolytope,
        D: Disturbance,
    ) -> Result<Self> {
        let (a, b) = Self::discretize(A_c, B_c, ts)?;
        Self::new(a, b, X, U, D)?.with_sampling_time(ts)
    }

    /// The same system with a stated sampling time `T_s` (seconds), e.g. for a model
    /// given in discrete form.
    ///
    /// ```
    /// use stmpc_engine::{disturbance::Disturbance, LtiSystem};
    /// use stmpc_geometry::{AxisBox, HPolytope};
    /// let sys = LtiSystem::new(faer::mat![[1.0]], faer::mat![[0.1]],
    ///     HPolytope::from_box(&[-1.0], &[1.0]).unwrap(), HPolytope::from_box(&[-1.0], &[1.0]).unwrap(),
    ///     Disturbance::Box(AxisBox::symmetric(&[0.01]).unwrap())).unwrap();
    /// assert_eq!(sys.sampling_time(), None);
    /// assert_eq!(sys.clone().with_sampling_time(0.1).unwrap().sampling_time(), Some(0.1));
    /// assert!(sys.with_sampling_time(0.0).is_err());
    /// ```
    ///
    /// # Errors
    /// [`EngineError::InvalidSetting`] naming `T_s` unless it is finite and positive.
    pub fn with_sampling_time(mut self, ts: f64) -> Result<Self> {
        check_sampling_time(ts)?;
        self.ts = Some(ts);
        Ok(self)
    }

    /// The sampling time `T_s` in seconds, when known.
    pub fn sampling_time(&self) -> Option<f64> {
        self.ts
    }

    /// From a continuous-time model `ẋ = A_c x + B_c u` by zero-order hold with sampling
    /// time `T_s` (eq. (28)): `[A B; 0 I] = exp([A_c B_c; 0 0]·T_s)`.
    ///
    /// ```
    /// use stmpc_engine::LtiSystem;
    /// // ẋ = u, T_s = 0.1  →  A = 1, B = 0.1
    /// let (a, b) = LtiSystem::discretize(&faer::mat![[0.0]], &faer::mat![[1.0]], 0.1).unwrap();
    /// assert!((a[(0, 0)] - 1.0).abs() < 1e-15 && (b[(0, 0)] - 0.1).abs() < 1e-15);
    /// ```
    ///
    /// `‖[A_c B_c]‖₁·T_s` must be a finite double (`T_s = 1e308` on the grid generator
    /// overflows it and is refused at once), and so must the exponential: the scaling
    /// and squaring then takes at most `log₂(2·f64::MAX)` squarings, whatever `T_s`.
    ///
    /// # Errors
    /// Shape or finiteness errors, `T_s ≤ 0`, or [`EngineError::SamplingTimeTooLong`].
    pub fn discretize(ac: &Mat<f64>, bc: &Mat<f64>, ts: f64) -> Result<(Mat<f64>, Mat<f64>)> {
        let n = ac.nrows();
        if ac.ncols() != n || n == 0 {
            return Err(EngineError::Shape {
                what: "A_c",
                expected_rows: n.max(1),
                expected_cols: n.max(1),
                rows: ac.nrows(),
                cols: ac.ncols(),
            });
        }
        if bc.nrows() != n {
            return Err(EngineError::Shape {
                what: "B_c",
                expected_rows: n,
                expected_cols: bc.ncols(),
                rows: bc.nrows(),
                cols: bc.ncols(),
            });
        }
        check_finite("A_c", ac)?;
        check_finite("B_c", bc)?;
        check_sampling_time(ts)?;
        let m = bc.ncols();
        // ‖[A_c B_c; 0 0]·T_s‖₁ without forming the product (whose entries may overflow)
        let stacked = Mat::from_fn(
            n,
            n + m,
            |i, j| {
                if j < n {
                    ac[(i, j)]
                } else {
                    bc[(i, j - n)]
                }
            },
        );
        let norm = crate::linalg::norm1(&stacked) * ts;
        if !norm.is_finite() {
            return Err(EngineError::SamplingTimeTooLong { ts, norm });
        }
        let aug = Mat::from_fn(n + m, n + m, |i, j| {
            if i < n && j < n {
                ac[(i, j)] * ts
            } else if i < n {
                bc[(i, j - n)] * ts
            } else {
                0.0
            }
        });
        let e = expm(&aug).map_err(|_| EngineError::SamplingTimeTooLong { ts, norm })?;
        Ok((
            Mat::from_fn(n, n, |i, j| e[(i, j)]),
            Mat::from_fn(n, m, |i, j| e[(i, n + j)]),
        ))
    }

    /// `A`.
    pub fn a(&self) -> &Mat<f64> {
        &self.a
    }
    /// `B`.
    pub fn b(&self) -> &Mat<f64> {
        &self.b
    }
    /// State constraints `X`.
    pub fn x_set(&self) -> &HPolytope {
        &self.x
    }
    /// Input constraints `U`.
    pub fn u_set(&self) -> &HPolytope {
        &self.u
    }
    /// Disturbance `D`.
    pub fn disturbance(&self) -> &Disturbance {
        &self.d
    }
    /// State dimension `n`.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }
    /// Input dimension `m`.
    pub fn m(&self) -> usize {
        self.b.ncols()
    }

    /// `A x + B u` (no disturbance).
    ///
    /// # Errors
    /// [`EngineError::Dimension`] when `x` does not have `n` entries or `u` not `m`.
    pub fn step(&self, x: &[f64], u: &[f64]) -> Result<Vec<f64>> {
        crate::error::check_dimension("state x", self.n(), x.len())?;
        crate::error::check_dimension("input u", self.m(), u.len())?;
        let ax = mat_vec(&self.a, x);
        let bu = mat_vec(&self.b, u);
        Ok(ax.iter().zip(&bu).map(|(p, q)| p + q).collect())
    }

    /// The same system (and `T_s`) with another disturbance set.
    ///
    /// # Errors
    /// As [`LtiSystem::new`].
    pub fn with_disturbance(&self, d: Disturbance) -> Result<Self> {
        let s = Self::new(
            self.a.clone(),
            self.b.clone(),
            self.x.clone(),
            self.u.clone(),
            d,
        )?;
        Ok(LtiSystem { ts: self.ts, ..s })
    }

    /// The same system (and `T_s`) with other state constraints.
    ///
    /// # Errors
    /// As [`LtiSystem::new`].
    pub fn with_state_constraints(&self, x: HPolytope) -> Result<Self> {
        let s = Self::new(
            self.a.clone(),
            self.b.clone(),
            x,
            self.u.clone(),
            self.d.clone(),
        )?;
        Ok(LtiSystem { ts: self.ts, ..s })
    }

    /// An equilibrium `(x_eq, u_eq)` with `C x_eq = r` for a selector/output matrix `C`
    /// (`p × n`): the least-squares solution of `[A − I, B; C, 0][x; u] = [0; r]`,
    /// accepted when its residual is below `1e-9·(1 + ‖r‖)`.
    ///
    /// # Errors
    /// [`EngineError::NoEquilibrium`] when no equilibrium reaches `r`.
    pub fn equilibrium(&self, c: &Mat<f64>, r: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let (n, m, p) = (self.n(), self.m(), c.nrows());
        if c.ncols() != n || r.len() != p {
            return Err(EngineError::Shape {
                what: "equilibrium selector C",
                expected_rows: r.len(),
                expected_cols: n,
                rows: p,
                cols: c.ncols(),
            });
        }
        let big = Mat::from_fn(n + p, n + m, |i, j| match (i < n, j < n) {
            (true, true) => self.a[(i, j)] - if i == j { 1.0 } else { 0.0 },
            (true, false) => self.b[(i, j - n)],
            (false, true) => c[(i - n, j)],
            (false, false) => 0.0,
        });
        let rhs = Mat::from_fn(n + p, 1, |i, _| if i < n { 0.0 } else { r[i - n] });
        // normal equations with a tiny ridge (the systems here are ≤ 10 × 10)
        let ata = big.transpose() * &big + Mat::<f64>::identity(n + m, n + m) * faer::Scale(1e-14);
        let atb = big.transpose() * &rhs;
        let sol = ata.partial_piv_lu().solve(&atb);
        let res = &big * &sol - &rhs;
        let residual = (0..n + p).map(|i| res[(i, 0)].powi(2)).sum::<f64>().sqrt();
        let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if residual > 1e-9 * (1.0 + rn) {
            return Err(EngineError::NoEquilibrium {
                target: r.to_vec(),
                residual,
            });
        }
        Ok((
            (0..n).map(|i| sol[(i, 0)]).collect(),
            (n..n + m).map(|i| sol[(i, 0)]).collect(),
        ))
    }

    /// Checks that `(x_eq, u_eq)` is an admissible equilibrium before anything is built
    /// around it: `‖A x_eq + B u_eq − x_eq‖∞`, the distance of `x_eq` outside `X` and of
    /// `u_eq` outside `U`, each at most `tol.distance(σ)` with `σ` the largest coordinate
    /// magnitude of `X`'s (resp. `U`'s) bounding box — the scale of
    /// [`crate::certify::certify`], which checks the same.
    ///
    /// ```
    /// use stmpc_engine::{disturbance::Disturbance, LtiSystem};
    /// use stmpc_geometry::{AxisBox, HPolytope, Tolerance};
    /// let sys = LtiSystem::new(faer::mat![[0.5]], faer::mat![[1.0]],
    ///     HPolytope::from_box(&[1.0], &[2.0]).unwrap(), HPolytope::from_box(&[-1.0], &[1.0]).unwrap(),
    ///     Disturbance::Box(AxisBox::symmetric(&[0.1]).unwrap())).unwrap();
    /// // 0 ∉ X = [1, 2]
    /// assert!(sys.check_equilibrium(&[0.0], &[0.0], &Tolerance::DEFAULT).is_err());
    /// // 1.5 = 0.5·1.5 + 0.75 is an equilibrium inside X and U
    /// assert!(sys.check_equilibrium(&[1.5], &[0.75], &Tolerance::DEFAULT).is_ok());
    /// ```
    ///
    /// # Errors
    /// [`EngineError::EquilibriumNotAdmissible`] naming the set and the margin, or a
    /// shape error.
    pub fn check_equilibrium(
        &self,
        x_eq: &[f64],
        u_eq: &[f64],
        tol: &stmpc_geometry::Tolerance,
    ) -> Result<()> {
        if x_eq.len() != self.n() || u_eq.len() != self.m() {
            return Err(EngineError::Shape {
                what: "equilibrium (x_eq, u_eq)",
                expected_rows: self.n(),
                expected_cols: self.m(),
                rows: x_eq.len(),
                cols: u_eq.len(),
            });
        }
        let (sx, su) = crate::certify::system_scales(self)?;
        let (tx, tu) = (tol.distance(sx), tol.distance(su));
        let fail = |check, set, margin: f64, tolerance, hint: String| {
            Err(EngineError::EquilibriumNotAdmissible {
                check,
                set,
                margin,
                tolerance,
                hint,
            })
        };
        let mx = self.x.max_violation(x_eq);
        if !crate::certify::holds(mx, tx) {
            let bb = self.x.bounding_box()?;
            return fail(
                "x_eq ∈ X",
                "X",
                mx,
                tx,
                format!(
                    "; x_eq = {x_eq:?} lies outside X (bounding box lo = {:?}, hi = {:?}): X must contain the equilibrium the terminal set is built around",
                    bb.lo(),
                    bb.hi()
                ),
            );
        }
        let mu = self.u.max_violation(u_eq);
        if !crate::certify::holds(mu, tu) {
            return fail(
                "u_eq ∈ U",
                "U",
                mu,
                tu,
                format!("; u_eq = {u_eq:?} lies outside U"),
            );
        }
        let r = self
            .step(x_eq, u_eq)?
            .iter()
            .zip(x_eq)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if !crate::certify::holds(r, tx) {
            return fail(
                "A·x_eq + B·u_eq = x_eq",
                "the dynamics",
                r,
                tx,
                format!("; (x_eq, u_eq) = ({x_eq:?}, {u_eq:?}) is not a steady state"),
            );
        }
        Ok(())
    }

    /// Serialisable form.
    pub fn to_json(&self) -> LtiSystemJson {
        LtiSystemJson {
            a: mat_to_rows(&self.a),
            b: mat_to_rows(&self.b),
            x: self.x.clone(),
            u: self.u.clone(),
            d: self.d.clone(),
            ts: self.ts,
        }
    }

    /// From the serialised form (validated, `T_s` included when present).
    ///
    /// # Errors
    /// As [`LtiSystem::new`] and [`LtiSystem::with_sampling_time`].
    pub fn from_json(j: &LtiSystemJson) -> Result<Self> {
        let a = mat_from_rows("A", &j.a, None)?;
        let n = a.nrows();
        let b = mat_from_rows("B", &j.b, None)?;
        if b.nrows() != n {
            return Err(EngineError::Shape {
                what: "B",
                expected_rows: n,
                expected_cols: b.ncols(),
                rows: b.nrows(),
                cols: b.ncols(),
            });
        }
        let sys = Self::new(a, b, j.x.clone(), j.u.clone(), j.d.clone())?;
        match j.ts {
            Some(ts) => sys.with_sampling_time(ts),
            None => Ok(sys),
        }
    }
}

/// `T_s` is finite and positive.
fn check_sampling_time(ts: f64) -> Result<()> {
    if ts.is_finite() && ts > 0.0 {
        return Ok(());
    }
    Err(EngineError::InvalidSetting {
        what: "T_s",
        value: ts,
        reason: "sampling time must be positive",
    })
}

fn check_set(what: &'static str, s: &HPolytope, dim: usize) -> Result<()> {
    if s.dim() != dim {
        return Err(EngineError::Shape {
            what,
            expected_rows: dim,
            expected_cols: 1,
            rows: s.dim(),
            cols: 1,
        });
    }
    let c = s.chebyshev_ball()?;
    if c.is_empty(s.scale(), &stmpc_geometry::Tolerance::DEFAULT) {
        return Err(stmpc_geometry::GeometryError::EmptySet { what }.into());
    }
    if !s.is_bounded()? {
        return Err(stmpc_geometry::GeometryError::Unbounded {
            what,
            direction: Vec::new(),
        }
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use stmpc_geometry::AxisBox;

    fn plant() -> Result<LtiSystem> {
        LtiSystem::from_continuous(
            &faer::mat![[0.0, 1.0], [0.0, 0.0]],
            &faer::mat![[0.0], [1.0]],
            0.2,
            HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0])?,
            HPolytope::from_box(&[-1.0], &[1.0])?,
            Disturbance::Box(AxisBox::symmetric(&[0.01, 0.01])?),
        )
    }

    /// The grid generator's model at `T_s = 1e308` (its norm overflows: this hung in
    /// `expm` for `i32::MAX` squarings once), at a `T_s` just beyond the bound, and at
    /// one within it.
    #[test]
    fn a_sampling_time_beyond_double_precision_is_refused_naming_t_s() {
        let ac = faer::mat![[0.0, 1.0], [0.0, -0.015022556399609]];
        let bc = faer::mat![[0.0], [0.376991118430775]];
        // the norm overflows
        for ts in [1e308, f64::MAX] {
            let e = LtiSystem::discretize(&ac, &bc, ts).unwrap_err();
            assert!(matches!(e, EngineError::SamplingTimeTooLong { .. }), "{e}");
            assert!(e.to_string().starts_with(&format!("T_s = {ts:?}: ")), "{e}");
        }
        // the exponential overflows: e^(1·1000)
        let e = LtiSystem::discretize(&faer::mat![[1.0]], &faer::mat![[1.0]], 1000.0);
        assert!(
            matches!(e, Err(EngineError::SamplingTimeTooLong { .. })),
            "{e:?}"
        );
        // a long but representable hold of a stable model: computed
        let (a, b) = LtiSystem::discretize(&ac, &bc, 1e10).unwrap();
        assert!(a[(0, 1)].is_finite() && b[(0, 0)].is_finite());
    }

    #[test]
    fn sampling_time_travels_through_copies_and_json() -> Result<()> {
        let sys = plant()?;
        assert_eq!(sys.sampling_time(), Some(0.2));
        let d = Disturbance::Box(AxisBox::symmetric(&[0.02, 0.02])?);
        assert_eq!(sys.with_disturbance(d)?.sampling_time(), Some(0.2));
        let x = HPolytope::from_box(&[-2.0, -2.0], &[2.0, 2.0])?;
        assert_eq!(sys.with_state_constraints(x)?.sampling_time(), Some(0.2));
        let text = serde_json::to_string(&sys.to_json())
            .map_err(|e| EngineError::Format(e.to_string()))?;
        assert!(text.contains("\"T_s\":0.2"), "{text}");
        let j: LtiSystemJson =
            serde_json::from_str(&text).map_err(|e| EngineError::Format(e.to_string()))?;
        assert_eq!(LtiSystem::from_json(&j)?.sampling_time(), Some(0.2));
        Ok(())
    }

    #[test]
    fn a_system_without_sampling_time_writes_and_reads_none() -> Result<()> {
        let sys = plant()?;
        let discrete = LtiSystem::new(
            sys.a().clone(),
            sys.b().clone(),
            sys.x_set().clone(),
            sys.u_set().clone(),
            sys.disturbance().clone(),
        )?;
        assert_eq!(discrete.sampling_time(), None);
        let text = serde_json::to_string(&discrete.to_json())
            .map_err(|e| EngineError::Format(e.to_string()))?;
        assert!(!text.contains("T_s"), "{text}");
        let j: LtiSystemJson =
            serde_json::from_str(&text).map_err(|e| EngineError::Format(e.to_string()))?;
        assert_eq!(LtiSystem::from_json(&j)?.sampling_time(), None);
        Ok(())
    }

    #[test]
    fn a_bad_sampling_time_is_refused_naming_the_field() -> Result<()> {
        for ts in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let r = plant()?.with_sampling_time(ts);
            assert!(
                matches!(r, Err(EngineError::InvalidSetting { what: "T_s", .. })),
                "{ts}: {r:?}"
            );
        }
        let mut j = plant()?.to_json();
        j.ts = Some(-1.0);
        assert!(matches!(
            LtiSystem::from_json(&j),
            Err(EngineError::InvalidSetting { what: "T_s", .. })
        ));
        Ok(())
    }
}
