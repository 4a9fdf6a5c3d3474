//! The on-line phase: `step(x) → Decision`.
//!
//! 1. `l(t) = min{l : x ∈ Tˡ}` by binary search over the nested family (`O(log N)`
//!    membership tests; a linear scan if nesting was not verified).
//! 2. `l = 0`: the terminal law `u = K(x − x_eq) + u_eq`.
//! 3. `l > 0`: the QP of eq. (11)–(13), `min J(x, u) s.t. Ax + Bu ∈ T̃ˡ⁻¹, u ∈ U`, with
//!    `J = w_conv‖Ax + Bu − x_eq‖² + w_eff‖u − u_eq‖²` (Remark 5: fastest convergence,
//!    least effort, or a convex combination).
//!
//! Every input is verified against `U` and `T̃ˡ⁻¹` before it is returned, and then
//! projected onto `U` (a clamp when `U` is a box, otherwise a pull towards `U`'s
//! Chebyshev centre), so that it lies in `U` exactly and not only within the QP's
//! feasibility tolerance; [`Decision::u_projection`] reports how far it moved (at most
//! that tolerance, `eps·max(1, max|h|)` for the QP rows `G u ≤ h`). If the QP
//! fails or returns an infeasible point, the controller falls back to the most interior
//! feasible input, `max s` s.t. `gᵢ·u + s‖gᵢ‖ ≤ hᵢ` (an LP on the same constraints), and
//! reports it in [`Mode::Fallback`]. A state outside `Tᴺ` is an
//! [`EngineError::OutsideDomain`] error unless [`OutsidePolicy::SaturatedTerminal`] is
//! chosen, in which case the decision says the guarantee has been left.

use crate::family::Family;
use crate::linalg::mat_vec;
use crate::qp::{self, Qp, QpBackend};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use faer::Mat;
use serde::{Deserialize, Serialize};
use stmpc_geometry::lp::{maximize, DenseRows, LpBackend, LpStatus};
use stmpc_geometry::planar::{PlanarCut, SectorPolygon};
use stmpc_geometry::{HPolytope, Tolerance};

/// The on-line cost (Remark 5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    /// Weight of `‖Ax + Bu − x_eq‖²` (fastest convergence).
    pub convergence: f64,
    /// Weight of `‖u − u_eq‖²` (least effort).
    pub effort: f64,
}

impl Cost {
    /// The seed's fastest-convergence cost, `J = ‖Ax + Bu − x_eq‖²`.
    pub const FASTEST: Cost = Cost {
        convergence: 1.0,
        effort: 0.0,
    };
    /// The least-effort cost, `J = ‖u − u_eq‖²`.
    pub const LEAST_EFFORT: Cost = Cost {
        convergence: 0.0,
        effort: 1.0,
    };

    /// `α J_conv + (1 − α) J_eff`.
    pub fn blend(alpha: f64) -> Cost {
        Cost {
            convergence: alpha,
            effort: 1.0 - alpha,
        }
    }

    fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("cost.convergence", self.convergence),
            ("cost.effort", self.effort),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EngineError::InvalidSetting {
                    what,
                    value: v,
                    reason: "weights must be finite and ≥ 0",
                });
            }
        }
        if self.convergence + self.effort <= 0.0 {
            return Err(EngineError::InvalidSetting {
                what: "cost",
                value: 0.0,
                reason: "at least one weight must be positive",
            });
        }
        Ok(())
    }
}

/// What to do with a state outside `Tᴺ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutsidePolicy {
    /// Return [`EngineError::OutsideDomain`] (default).
    #[default]
    Error,
    /// Apply the terminal law saturated to the box hull of `U`, flagged as
    /// [`Mode::OutsideGuarantee`].
    SaturatedTerminal,
}

/// How the input was obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// `l = 0`: terminal law.
    Terminal,
    /// `l > 0`: the QP.
    Qp,
    /// The QP failed or was infeasible; the LP fallback input was used.
    Fallback {
        /// What went wrong with the QP.
        reason: String,
    },
    /// The state is outside the domain of attraction; no guarantee holds.
    OutsideGuarantee,
}

/// One on-line decision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// `l(t)` (`N + 1` when outside the domain under the saturating policy).
    pub index: usize,
    /// The input.
    pub u: Vec<f64>,
    /// How it was obtained.
    pub mode: Mode,
    /// `‖u_returned − u_solver‖∞`: how far the projection onto `U` moved the input (0
    /// when the solver's input already lay in `U`).
    #[serde(default)]
    pub u_projection: f64,
}

/// Precomputed constraint data of the QP for target `T̃ˡ⁻¹`: rows `G u ≤ d − E x`.
#[derive(Debug, Clone)]
struct TargetQp {
    g: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
    /// `G L⁻ᵀ` for the dense path.
    gv: Vec<f64>,
    /// `m = 1`: the rows split by the sign of `g`, for the allocation-free scalar path.
    scalar: Option<ScalarRows>,
}

/// `m = 1`: `g u ≤ d − e·x` is `u ≤ (d − e·x)/g` for `g > 0` and `u ≥ (d − e·x)/g` for
/// `g < 0`; rows stored as `[e₀ … e_{n−1}, d, 1/g]` (stride `n + 2`), rows with `g = 0` as
/// `[e, d]` (stride `n + 1`).
#[derive(Debug, Clone)]
struct ScalarRows {
    upper: Vec<f64>,
    lower: Vec<f64>,
    fixed: Vec<f64>,
}

impl ScalarRows {
    fn new(g: &[f64], d: &[f64], e: &[f64], n: usize) -> Self {
        let (mut upper, mut lower, mut fixed) = (Vec::new(), Vec::new(), Vec::new());
        for (i, (&gi, &di)) in g.iter().zip(d).enumerate() {
            let row = &e[i * n..(i + 1) * n];
            let dst = if gi > 0.0 {
                &mut upper
            } else if gi < 0.0 {
                &mut lower
            } else {
                &mut fixed
            };
            dst.extend_from_slice(row);
            dst.push(di);
            if gi != 0.0 {
                dst.push(1.0 / gi);
            }
        }
        ScalarRows {
            upper,
            lower,
            fixed,
        }
    }

    /// `[lo, hi]` of the admissible `u` at `x`, and `max |d − e·x|` (the scale of the
    /// feasibility tolerance); `None` if a `g = 0` row is violated beyond `slack`.
    #[inline]
    fn interval(&self, x: &[f64], slack: f64) -> Option<(f64, f64, f64)> {
        let n = x.len();
        let h = |r: &[f64]| r[n] - r[..n].iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        let (mut lo, mut hi, mut scale) = (f64::NEG_INFINITY, f64::INFINITY, 1.0f64);
        for r in self.upper.chunks_exact(n + 2) {
            let hr = h(r);
            scale = scale.max(hr.abs());
            hi = hi.min(hr * r[n + 1]);
        }
        for r in self.lower.chunks_exact(n + 2) {
            let hr = h(r);
            scale = scale.max(hr.abs());
            lo = lo.max(hr * r[n + 1]);
        }
        for r in self.fixed.chunks_exact(n + 1) {
            if h(r) < -slack {
                return None;
            }
        }
        Some((lo, hi, scale))
    }
}

/// The ST-MPC controller.
#[derive(Debug, Clone)]
pub struct Controller {
    sys: LtiSystem,
    family: Family,
    k: Mat<f64>,
    x_eq: Vec<f64>,
    u_eq: Vec<f64>,
    cost: Cost,
    backend: QpBackend,
    outside: OutsidePolicy,
    paranoid: bool,
    tol: Tolerance,
    targets: Vec<TargetQp>,
    /// Each set's rows (row-major) and `b + tol.distance(scale)`, contiguous for the
    /// membership tests of the index search.
    set_rows: Vec<(Vec<f64>, Vec<f64>)>,
    /// `n = 2`, nested: the same padded sets as [`SectorPolygon`]s around `x_eq`, for
    /// `O(log k)` membership (the row path above is the reference, tested against it).
    sectors: Option<Vec<SectorPolygon>>,
    hess: Vec<f64>,
    chol: Vec<f64>,
    u_box: (Vec<f64>, Vec<f64>),
    /// `U` is its bounding box (the projection onto `U` is a clamp).
    u_is_box: bool,
    /// `U`'s Chebyshev centre (the projection's anchor for a general `U`).
    u_center: Vec<f64>,
}

impl Controller {
    /// Builds the controller; precomputes the QP data of every target set.
    ///
    /// # Errors
    /// Shape errors, an invalid cost, or a cost Hessian that is not positive definite
    /// (`w_conv BᵀB + w_eff I`; give a positive effort weight when `B` is rank deficient).
    pub fn new(
        sys: LtiSystem,
        family: Family,
        k: Mat<f64>,
        x_eq: Vec<f64>,
        u_eq: Vec<f64>,
        cost: Cost,
    ) -> Result<Self> {
        let (n, m) = (sys.n(), sys.m());
        if k.nrows() != m || k.ncols() != n {
            return Err(EngineError::Shape {
                what: "K",
                expected_rows: m,
                expected_cols: n,
                rows: k.nrows(),
                cols: k.ncols(),
            });
        }
        if x_eq.len() != n || u_eq.len() != m {
            return Err(EngineError::Shape {
                what: "equilibrium (x_eq, u_eq)",
                expected_rows: n,
                expected_cols: m,
                rows: x_eq.len(),
                cols: u_eq.len(),
            });
        }
        cost.validate()?;
        let b = sys.b();
        let mut hess = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..m {
                let btb: f64 = (0..n).map(|r| b[(r, i)] * b[(r, j)]).sum();
                hess[i * m + j] =
                    2.0 * (cost.convergence * btb + if i == j { cost.effort } else { 0.0 });
            }
        }
        let chol = qp::cholesky(&hess, m).ok_or(EngineError::InvalidSetting {
            what: "cost: Hessian w_conv·BᵀB + w_eff·I is singular; effort weight",
            value: cost.effort,
            reason: "must be positive when B is rank deficient",
        })?;
        let targets = family
            .tilde
            .iter()
            .map(|t| Self::target_qp(&sys, t, &chol))
            .collect();
        let set_rows: Vec<(Vec<f64>, Vec<f64>)> = family
            .sets
            .iter()
            .map(|s| {
                let eps = Tolerance::DEFAULT.distance(s.scale());
                (
                    s.halfspaces().flat_map(|(a, _)| a.to_vec()).collect(),
                    s.b().iter().map(|b| b + eps).collect(),
                )
            })
            .collect();
        let sectors = Self::sectors(&set_rows, &x_eq, family.nested);
        let ub = sys.u_set().bounding_box()?;
        let u_is_box = sys.u_set().contains_set(&ub)?;
        let u_center = sys.u_set().chebyshev_ball()?.center;
        Ok(Controller {
            sectors,
            u_is_box,
            u_center,
            u_box: (ub.lo().to_vec(), ub.hi().to_vec()),
            sys,
            family,
            k,
            x_eq,
            u_eq,
            cost,
            backend: QpBackend::Dense,
            outside: OutsidePolicy::Error,
            paranoid: false,
            tol: Tolerance::DEFAULT,
            targets,
            set_rows,
            hess,
            chol,
        })
    }

    /// The sector index of a nested 2-D family whose sets all hold `x_eq` strictly
    /// inside; `None` otherwise (the row path is used).
    fn sectors(
        set_rows: &[(Vec<f64>, Vec<f64>)],
        x_eq: &[f64],
        nested: bool,
    ) -> Option<Vec<SectorPolygon>> {
        if x_eq.len() != 2 || !nested {
            return None;
        }
        let c = [x_eq[0], x_eq[1]];
        set_rows
            .iter()
            .map(|(rows, b)| {
                match stmpc_geometry::planar::intersect_halfplanes(rows, b, &Tolerance::DEFAULT) {
                    Ok(PlanarCut::Polygon { polygon, .. }) => SectorPolygon::new(&polygon, c).ok(),
                    _ => None,
                }
            })
            .collect()
    }

    fn target_qp(sys: &LtiSystem, t: &HPolytope, chol: &[f64]) -> TargetQp {
        let (n, m) = (sys.n(), sys.m());
        let (a, b) = (sys.a(), sys.b());
        let mut g = Vec::new();
        let mut d = Vec::new();
        let mut e = Vec::new();
        for (h, gi) in t.halfspaces() {
            g.extend((0..m).map(|j| (0..n).map(|i| h[i] * b[(i, j)]).sum::<f64>()));
            e.extend((0..n).map(|j| (0..n).map(|i| h[i] * a[(i, j)]).sum::<f64>()));
            d.push(gi);
        }
        for (f, fi) in sys.u_set().halfspaces() {
            g.extend_from_slice(f);
            e.extend(std::iter::repeat_n(0.0, n));
            d.push(fi);
        }
        let gv = (0..d.len())
            .flat_map(|i| qp::forward(chol, &g[i * m..(i + 1) * m], m))
            .collect();
        let scalar = (m == 1).then(|| ScalarRows::new(&g, &d, &e, n));
        TargetQp {
            g,
            d,
            e,
            gv,
            scalar,
        }
    }

    /// Chooses the QP backend (default dense).
    pub fn with_backend(mut self, b: QpBackend) -> Self {
        self.backend = b;
        self
    }

    /// Chooses the outside-domain policy.
    pub fn with_outside_policy(mut self, p: OutsidePolicy) -> Self {
        self.outside = p;
        self
    }

    /// Paranoid mode: every decision is re-checked against the constraints with an
    /// independent LP evaluation (slower; for audits).
    pub fn with_paranoid(mut self, on: bool) -> Self {
        self.paranoid = on;
        self
    }

    /// The family.
    pub fn family(&self) -> &Family {
        &self.family
    }

    /// The system.
    pub fn system(&self) -> &LtiSystem {
        &self.sys
    }

    /// The terminal gain.
    pub fn gain(&self) -> &Mat<f64> {
        &self.k
    }

    /// The equilibrium.
    pub fn equilibrium(&self) -> (&[f64], &[f64]) {
        (&self.x_eq, &self.u_eq)
    }

    /// Whether the index search uses the `O(log k)` 2-D sector path (nested 2-D
    /// families whose sets hold `x_eq` strictly inside) instead of the row path.
    pub fn uses_sector_index(&self) -> bool {
        self.sectors.is_some()
    }

    /// The tolerance policy.
    pub fn tolerance(&self) -> &Tolerance {
        &self.tol
    }

    /// `l(x) = min{l : x ∈ Tˡ}`, or `None` outside `Tᴺ`.
    pub fn membership_index(&self, x: &[f64]) -> Option<usize> {
        let sets = &self.family.sets;
        let n = x.len();
        let inside = |l: usize| {
            let (rows, b) = &self.set_rows[l];
            if n == 2 {
                // the planar case, unrolled: two products per row
                let (x0, x1) = (x[0], x[1]);
                rows.chunks_exact(2)
                    .zip(b)
                    .all(|(a, bi)| a[0] * x0 + a[1] * x1 <= *bi)
            } else {
                rows.chunks_exact(n)
                    .zip(b)
                    .all(|(a, bi)| a.iter().zip(x).map(|(p, q)| p * q).sum::<f64>() <= *bi)
            }
        };
        if !self.family.nested {
            return sets.iter().position(|s| s.contains_tol(x, &self.tol));
        }
        if let Some(sec) = &self.sectors {
            let p = [x[0], x[1]];
            let theta = SectorPolygon::angle(sec[0].center(), p);
            return Self::search(sets.len() - 1, |l| sec[l].contains_at(p, theta));
        }
        Self::search(sets.len() - 1, inside)
    }

    /// The smallest `l ≤ n` with `inside(l)` for a monotone `inside`, or `None`.
    #[inline]
    fn search(n: usize, inside: impl Fn(usize) -> bool) -> Option<usize> {
        if !inside(n) {
            return None;
        }
        let (mut lo, mut hi) = (0usize, n);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if inside(mid) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        Some(lo)
    }

    /// One on-line step.
    ///
    /// # Errors
    /// [`EngineError::OutsideDomain`] (default policy), [`EngineError::NoFeasibleInput`]
    /// if even the LP fallback finds no admissible input (which the family's
    /// construction rules out up to the tolerance), shape or finiteness errors.
    pub fn step(&self, x: &[f64]) -> Result<Decision> {
        let n = self.sys.n();
        if x.len() != n {
            return Err(EngineError::Shape {
                what: "state",
                expected_rows: n,
                expected_cols: 1,
                rows: x.len(),
                cols: 1,
            });
        }
        if let Some(j) = x.iter().position(|v| !v.is_finite()) {
            return Err(EngineError::NonFinite {
                what: "state",
                row: j,
                col: 0,
                value: x[j],
            });
        }
        let Some(l) = self.membership_index(x) else {
            return self.outside_domain(x);
        };
        let mut d = if l == 0 {
            self.terminal(x)
        } else {
            self.qp_step(x, l)?
        };
        d.u_projection = self.project_onto_u(&mut d.u);
        if self.paranoid {
            self.audit(x, &d)?;
        }
        Ok(d)
    }

    fn terminal(&self, x: &[f64]) -> Decision {
        let dx: Vec<f64> = x.iter().zip(&self.x_eq).map(|(a, b)| a - b).collect();
        let u: Vec<f64> = mat_vec(&self.k, &dx)
            .iter()
            .zip(&self.u_eq)
            .map(|(a, b)| a + b)
            .collect();
        Decision {
            index: 0,
            u,
            mode: Mode::Terminal,
            u_projection: 0.0,
        }
    }

    fn outside_domain(&self, x: &[f64]) -> Result<Decision> {
        match self.outside {
            OutsidePolicy::Error => Err(EngineError::OutsideDomain {
                state: x.to_vec(),
                n_sets_minus_one: self.family.n(),
                violation: self.family.sets[self.family.n()].max_violation(x),
            }),
            OutsidePolicy::SaturatedTerminal => {
                let mut d = self.terminal(x);
                d.u.iter_mut()
                    .enumerate()
                    .for_each(|(j, u)| *u = u.clamp(self.u_box.0[j], self.u_box.1[j]));
                d.index = self.family.n() + 1;
                d.mode = Mode::OutsideGuarantee;
                Ok(d)
            }
        }
    }

    /// `h = d − E x` for target `l − 1`.
    fn rhs(&self, t: &TargetQp, x: &[f64]) -> Vec<f64> {
        let n = x.len();
        t.d.iter()
            .enumerate()
            .map(|(i, di)| {
                di - t.e[i * n..(i + 1) * n]
                    .iter()
                    .zip(x)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
            })
            .collect()
    }

    /// `q = −2(w_conv Bᵀ(x_eq − Ax) + w_eff u_eq)`.
    fn linear_term(&self, x: &[f64]) -> Vec<f64> {
        let (n, m) = (self.sys.n(), self.sys.m());
        let ax = mat_vec(self.sys.a(), x);
        let r: Vec<f64> = self.x_eq.iter().zip(&ax).map(|(a, b)| a - b).collect();
        let b = self.sys.b();
        (0..m)
            .map(|j| {
                -2.0 * (self.cost.convergence * (0..n).map(|i| b[(i, j)] * r[i]).sum::<f64>()
                    + self.cost.effort * self.u_eq[j])
            })
            .collect()
    }

    /// `m = 1`, dense backend: the QP is `min_u (u − u*)²` over an interval, so its
    /// solution is `clamp(u*, lo, hi)`, computed in one allocation-free pass over the
    /// rows; the general path (and its fallback) runs when the interval is empty.
    fn scalar_step(&self, t: &TargetQp, x: &[f64], l: usize) -> Option<Decision> {
        let rows = t.scalar.as_ref()?;
        let n = x.len();
        let b = self.sys.b();
        let a = self.sys.a();
        // u* = −q/H with q = −2(w_c Bᵀ(x_eq − Ax) + w_e u_eq), H = hess[0]
        let mut btr = 0.0;
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| a[(i, j)] * x[j]).sum();
            btr += b[(i, 0)] * (self.x_eq[i] - ax);
        }
        let q = -2.0 * (self.cost.convergence * btr + self.cost.effort * self.u_eq[0]);
        let u_star = -q / self.hess[0];
        let (lo, hi, scale) = rows.interval(x, self.tol.distance(1.0))?;
        let eps = self.tol.distance(scale);
        // the interval is empty beyond the tolerance: leave it to the general path
        if lo > hi + eps {
            return None;
        }
        let u = u_star.clamp(lo, hi.max(lo));
        Some(Decision {
            index: l,
            u: vec![u],
            mode: Mode::Qp,
            u_projection: 0.0,
        })
    }

    fn qp_step(&self, x: &[f64], l: usize) -> Result<Decision> {
        let m = self.sys.m();
        let t = &self.targets[l - 1];
        if self.backend == QpBackend::Dense {
            if let Some(d) = self.scalar_step(t, x, l) {
                return Ok(d);
            }
        }
        let h = self.rhs(t, x);
        let q = self.linear_term(x);
        let eps = self
            .tol
            .distance(h.iter().fold(1.0f64, |a, v| a.max(v.abs())));
        let solved = match self.backend {
            QpBackend::Dense if m <= 3 => {
                let v0: Vec<f64> = qp::forward(&self.chol, &q, m).iter().map(|v| -v).collect();
                qp::project(
                    &t.gv,
                    &h,
                    &v0,
                    1e-12 * h.iter().fold(1.0f64, |a, v| a.max(v.abs())),
                )
                .map(|v| qp::backward(&self.chol, &v, m))
                .ok_or(EngineError::Solver {
                    backend: "dense QP",
                    reason: "no KKT point found".into(),
                })
            }
            b => qp::solve(
                &Qp {
                    h: &self.hess,
                    q: &q,
                    g: &t.g,
                    rhs: &h,
                },
                b,
            ),
        };
        let reason = match solved {
            Ok(u) => {
                let worst = max_row_violation(&t.g, &h, &u);
                if worst <= eps {
                    return Ok(Decision {
                        index: l,
                        u,
                        mode: Mode::Qp,
                        u_projection: 0.0,
                    });
                }
                format!("QP returned an infeasible input (violation {worst:e})")
            }
            Err(e) => e.to_string(),
        };
        let u = self.fallback(t, &h, l)?;
        Ok(Decision {
            index: l,
            u,
            mode: Mode::Fallback { reason },
            u_projection: 0.0,
        })
    }

    /// Moves `u` into `U` and returns `‖Δu‖∞`: a clamp to the box when `U` is one (exact:
    /// the rows are `±eⱼ`), otherwise `c + t(u − c)` towards the Chebyshev centre `c` with
    /// the largest `t ≤ 1` that satisfies every row, shrunk until the rows hold exactly.
    fn project_onto_u(&self, u: &mut [f64]) -> f64 {
        let before = u.to_vec();
        if self.u_is_box {
            for (j, v) in u.iter_mut().enumerate() {
                *v = v.clamp(self.u_box.0[j], self.u_box.1[j]);
            }
        } else {
            let set = self.sys.u_set();
            let c = &self.u_center;
            for _ in 0..8 {
                if set.max_violation(u) <= 0.0 {
                    break;
                }
                let mut t = 1.0f64;
                for (a, b) in set.halfspaces() {
                    let ac: f64 = a.iter().zip(c).map(|(p, q)| p * q).sum();
                    let ad: f64 = a.iter().zip(u.iter()).map(|(p, q)| p * q).sum::<f64>() - ac;
                    if ad > 0.0 {
                        t = t.min((b - ac) / ad);
                    }
                }
                let t = t.clamp(0.0, 1.0) * (1.0 - 4.0 * f64::EPSILON);
                for (v, cj) in u.iter_mut().zip(c) {
                    *v = cj + t * (*v - cj);
                }
            }
        }
        before
            .iter()
            .zip(u.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    /// The most interior input: `max s` s.t. `gᵢ·u + s‖gᵢ‖ ≤ hᵢ`.
    fn fallback(&self, t: &TargetQp, h: &[f64], l: usize) -> Result<Vec<f64>> {
        let m = self.sys.m();
        let mut rows = DenseRows::new(m + 1);
        let mut r = vec![0.0; m + 1];
        for (i, hi) in h.iter().enumerate() {
            let g = &t.g[i * m..(i + 1) * m];
            r[..m].copy_from_slice(g);
            r[m] = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            rows.push(&r, *hi);
        }
        r.iter_mut().for_each(|v| *v = 0.0);
        r[m] = 1.0;
        rows.push(&r, 1e6);
        let mut c = vec![0.0; m + 1];
        c[m] = 1.0;
        let s = maximize(&rows, &c, LpBackend::Simplex, &self.tol).map_err(|e| {
            EngineError::NoFeasibleInput {
                index: l,
                reason: e.to_string(),
            }
        })?;
        if s.status != LpStatus::Optimal || s.x[m] < -self.tol.distance(1.0) {
            return Err(EngineError::NoFeasibleInput {
                index: l,
                reason: format!(
                    "the fallback LP ended {:?} with slack {:?}",
                    s.status,
                    s.x.get(m)
                ),
            });
        }
        Ok(s.x[..m].to_vec())
    }

    /// Re-checks a decision: `u ∈ U` exactly (inputs are projected onto `U`, so no
    /// tolerance applies) and, for `l > 0`, `Ax + Bu ∈ T̃ˡ⁻¹` with the sets' own
    /// membership test (independent of the QP data), within 10 times the tolerance.
    pub fn audit(&self, x: &[f64], d: &Decision) -> Result<()> {
        if d.u.len() != self.sys.m()
            || !crate::certify::holds(self.sys.u_set().max_violation(&d.u), 0.0)
        {
            return Err(EngineError::NoFeasibleInput {
                index: d.index,
                reason: format!("audit: u = {:?} ∉ U", d.u),
            });
        }
        if d.index >= 1 && d.index <= self.family.n() {
            let next = self.sys.step(x, &d.u);
            let t = &self.family.tilde[d.index - 1];
            if !t.contains_tol(&next, &self.tol.scaled(10.0)) {
                return Err(EngineError::NoFeasibleInput {
                    index: d.index,
                    reason: format!(
                        "audit: Ax + Bu ∉ T̃^{} (violation {:e})",
                        d.index - 1,
                        t.max_violation(&next)
                    ),
                });
            }
        }
        Ok(())
    }
}

fn max_row_violation(g: &[f64], h: &[f64], u: &[f64]) -> f64 {
    let m = u.len();
    h.iter()
        .enumerate()
        .map(|(i, hi)| {
            g[i * m..(i + 1) * m]
                .iter()
                .zip(u)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                - hi
        })
        .fold(f64::NEG_INFINITY, f64::max)
}
