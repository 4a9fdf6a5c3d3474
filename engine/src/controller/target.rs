//! Step 3 of the on-line phase, `l > 0`: the QP of eq. (11)–(13),
//! `min J(x, u) s.t. Ax + Bu ∈ T̃ˡ⁻¹, u ∈ U`, on rows `G u ≤ d − E x` precomputed per
//! target set ([`TargetQp`]); `m = 1` is an allocation-free clamp.

use super::{Controller, Decision, FallbackReason, Mode};
use crate::linalg::mat_vec;
use crate::qp::{self, Columns, Qp, QpBackend};
use crate::system::LtiSystem;
use crate::Result;
use stmpc_geometry::HPolytope;

/// Precomputed constraint data of the QP for target `T̃ˡ⁻¹`: rows `G u ≤ d − E x`.
/// The passes over all rows (`d − E x`, the dense QP's residuals, the check of its
/// input) run on column-major copies, so that targets of thousands of rows stay cheap.
#[derive(Debug, Clone)]
pub(super) struct TargetQp {
    /// `G`, row-major (the fallback LP and clarabel).
    pub(super) g: Vec<f64>,
    /// `G` by column.
    g_cols: Columns,
    d: Vec<f64>,
    /// `E` by column.
    e: Columns,
    /// `G L⁻ᵀ` by column, for the dense path.
    gv: Columns,
    /// `m = 1`: the rows split by the sign of `g`, for the allocation-free scalar path.
    scalar: Option<ScalarRows>,
}

impl TargetQp {
    /// The rows of `Ax + Bu ∈ t` and `u ∈ U`, with `chol` the Cholesky factor of the
    /// cost Hessian.
    pub(super) fn new(sys: &LtiSystem, t: &HPolytope, chol: &[f64]) -> Self {
        let (n, m) = (sys.n(), sys.m());
        let (a, b) = (sys.a(), sys.b());
        let rows = t.n_rows() + sys.u_set().n_rows();
        let (mut g, mut d, mut e) = (
            Vec::with_capacity(rows * m),
            Vec::with_capacity(rows),
            Vec::with_capacity(rows * n),
        );
        // the columns of B and A, contiguous for the row products
        let bc: Vec<f64> = (0..m)
            .flat_map(|j| (0..n).map(move |i| b[(i, j)]))
            .collect();
        let ac: Vec<f64> = (0..n)
            .flat_map(|j| (0..n).map(move |i| a[(i, j)]))
            .collect();
        let dot = |h: &[f64], c: &[f64]| h.iter().zip(c).map(|(x, y)| x * y).sum::<f64>();
        for (h, gi) in t.halfspaces() {
            g.extend(bc.chunks_exact(n).map(|c| dot(h, c)));
            e.extend(ac.chunks_exact(n).map(|c| dot(h, c)));
            d.push(gi);
        }
        for (f, fi) in sys.u_set().halfspaces() {
            g.extend_from_slice(f);
            e.extend(std::iter::repeat_n(0.0, n));
            d.push(fi);
        }
        let mut gv = Vec::with_capacity(g.len());
        for gi in g.chunks_exact(m) {
            gv.extend(qp::forward(chol, gi, m));
        }
        let scalar = (m == 1).then(|| ScalarRows::new(&g, &d, &e, n));
        TargetQp {
            g_cols: Columns::from_rows(&g, m),
            g,
            d,
            e: Columns::from_rows(&e, n),
            gv: Columns::from_rows(&gv, m),
            scalar,
        }
    }

    /// `h = d − E x`.
    fn rhs(&self, x: &[f64]) -> Vec<f64> {
        let mut h = Vec::with_capacity(self.d.len());
        self.e.residuals_into(x, &self.d, &mut h);
        h.iter_mut().for_each(|v| *v = -*v);
        h
    }

    /// `maxᵢ (gᵢ·u − hᵢ)` (`−∞` without rows, NaN if a residual is).
    pub(super) fn max_violation(&self, h: &[f64], u: &[f64]) -> f64 {
        self.g_cols
            .most_violated(u, h, f64::NEG_INFINITY)
            .map_or(f64::NEG_INFINITY, |(_, v)| v)
    }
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

impl Controller {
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
        let tol = self.tol();
        let (lo, hi, scale) = rows.interval(x, tol.distance(1.0))?;
        let eps = tol.distance(scale);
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

    /// The QP step for `l > 0`, or the LP fallback when the QP fails or returns an
    /// infeasible input.
    pub(super) fn qp_step(&self, x: &[f64], l: usize) -> Result<Decision> {
        let m = self.sys.m();
        let t = &self.targets[l - 1];
        if self.backend == QpBackend::Dense {
            if let Some(d) = self.scalar_step(t, x, l) {
                return Ok(d);
            }
        }
        let h = t.rhs(x);
        let q = self.linear_term(x);
        let eps = self
            .tol()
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
                .ok_or_else(|| qp::QpFailure::new("dense QP", "no KKT point found"))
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
                let violation = t.max_violation(&h, &u);
                if violation <= eps {
                    return Ok(Decision {
                        index: l,
                        u,
                        mode: Mode::Qp,
                        u_projection: 0.0,
                    });
                }
                FallbackReason::InfeasibleInput { violation }
            }
            Err(e) => FallbackReason::SolverFailed {
                backend: e.backend.to_string(),
                reason: e.reason,
            },
        };
        // a state admitted by the index search's padding alone: the fallback's input may
        // miss the target by a multiple of its violation (`fallback`)
        let padded = self.family.sets[l].max_violation(x) > 0.0;
        let u = self.fallback(t, &h, l, eps, padded)?;
        Ok(Decision {
            index: l,
            u,
            mode: Mode::Fallback { reason },
            u_projection: 0.0,
        })
    }
}
