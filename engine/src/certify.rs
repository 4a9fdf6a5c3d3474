//! Independent certification of a family.
//!
//! [`certify`] re-checks, without using any of the family construction code:
//! * nesting `Tˡ⁻¹ ⊆ Tˡ` (support-function containment);
//! * the `Pre` property vertex by vertex: for every vertex `v` of `Tˡ` (`l ≥ 1`), an LP
//!   finds `u ∈ U` with `A v + B u ∈ T̃ˡ⁻¹`, and the robustness `T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹`
//!   is checked by support functions; by convexity the vertices suffice;
//! * `Tˡ ⊆ X`;
//! * invariance of `T⁰` under the terminal law: `A_K T⁰ ⊕ D ⊆ T⁰` and `K T⁰ ⊆ U`.
//!
//! The report gives the worst margin of each check, so a user can see how much the
//! tolerance policy could change before certification fails.

use crate::family::Family;
use crate::system::LtiSystem;
use crate::Result;
use faer::Mat;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use stmpc_geometry::lp::{maximize, DenseRows, LpBackend, LpStatus};
use stmpc_geometry::ops::containment::containment_margin;
use stmpc_geometry::{HPolytope, LinearMap, MinkowskiSum, Tolerance};

/// The outcome of [`certify`]; every margin is `≤ 0` (up to the tolerance) when the
/// family is certified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// All checks passed within `tolerance`.
    pub certified: bool,
    /// The tolerance used.
    pub tolerance: f64,
    /// `max_l max_i (h_{Tˡ⁻¹}(aᵢ) − bᵢ)` over rows of `Tˡ`.
    pub nesting_margin: f64,
    /// Worst `−s` of the vertex LPs (`s`: the largest slack of `Av + Bu` in `T̃ˡ⁻¹`).
    pub pre_margin: f64,
    /// Worst margin of `T̃ˡ⁻¹ ⊕ D ⊆ Tˡ⁻¹`.
    pub robust_margin: f64,
    /// Worst margin of `Tˡ ⊆ X`.
    pub state_margin: f64,
    /// Margin of `A_K T⁰ ⊕ D ⊆ T⁰`.
    pub invariance_margin: f64,
    /// Margin of `K T⁰ ⊆ U` (around `u_eq`).
    pub input_margin: f64,
    /// Vertices checked.
    pub vertices_checked: usize,
    /// Index of the first failing set, if any.
    pub first_failure: Option<usize>,
}

/// Certifies `family` for `sys` with terminal law `u = K(x − x_eq) + u_eq`.
pub fn certify(
    sys: &LtiSystem,
    family: &Family,
    k: &Mat<f64>,
    x_eq: &[f64],
    u_eq: &[f64],
    tol: &Tolerance,
) -> Result<Certificate> {
    let eps = tol.distance(family.sets.iter().map(|s| s.scale()).fold(1.0, f64::max)) * 10.0;
    let mut c = Certificate {
        certified: true,
        tolerance: eps,
        nesting_margin: f64::NEG_INFINITY,
        pre_margin: f64::NEG_INFINITY,
        robust_margin: f64::NEG_INFINITY,
        state_margin: f64::NEG_INFINITY,
        invariance_margin: f64::NEG_INFINITY,
        input_margin: f64::NEG_INFINITY,
        vertices_checked: 0,
        first_failure: None,
    };
    let d = sys.disturbance();
    for l in 0..family.sets.len() {
        let t = &family.sets[l];
        let mut fail = false;
        let sm = containment_margin(t, sys.x_set())?;
        c.state_margin = c.state_margin.max(sm);
        fail |= sm > eps;
        if l >= 1 {
            let nm = containment_margin(&family.sets[l - 1], t)?;
            c.nesting_margin = c.nesting_margin.max(nm);
            fail |= nm > eps;
            let tilde = &family.tilde[l - 1];
            let rm = containment_margin(&MinkowskiSum::new(tilde, d)?, &family.sets[l - 1])?;
            c.robust_margin = c.robust_margin.max(rm);
            fail |= rm > eps;
            let verts = t.vertices()?;
            let margins: Vec<Result<f64>> = verts
                .par_iter()
                .map(|v| best_slack(sys, tilde, v, tol).map(|s| -s))
                .collect();
            for pm in margins {
                let pm = pm?;
                c.pre_margin = c.pre_margin.max(pm);
                c.vertices_checked += 1;
                fail |= pm > eps;
            }
        }
        if fail && c.first_failure.is_none() {
            c.first_failure = Some(l);
        }
    }
    // terminal invariance, in deviation coordinates
    let t0 = family.sets[0].translated(&x_eq.iter().map(|v| -v).collect::<Vec<_>>())?;
    let ak = sys.a() + sys.b() * k;
    let im = MinkowskiSum::new(LinearMap::new(ak, &t0)?, d)?;
    c.invariance_margin = containment_margin(&im, &t0)?;
    let u_dev = sys
        .u_set()
        .translated(&u_eq.iter().map(|v| -v).collect::<Vec<_>>())?;
    c.input_margin = containment_margin(&LinearMap::new(k.clone(), &t0)?, &u_dev)?;
    if (c.invariance_margin > eps || c.input_margin > eps) && c.first_failure.is_none() {
        c.first_failure = Some(0);
    }
    c.certified = c.first_failure.is_none();
    Ok(c)
}

/// `max_{u ∈ U} min_i (gᵢ − hᵢ·(Av + Bu))`: the largest slack of `Av + Bu` in `target`
/// (rows unit-norm, so this is a distance), by an LP in `(u, s)`.
fn best_slack(sys: &LtiSystem, target: &HPolytope, v: &[f64], tol: &Tolerance) -> Result<f64> {
    let (n, m) = (sys.n(), sys.m());
    let av = crate::linalg::mat_vec(sys.a(), v);
    let b = sys.b();
    let mut rows = DenseRows::new(m + 1);
    let mut r = vec![0.0; m + 1];
    for (h, g) in target.halfspaces() {
        for j in 0..m {
            r[j] = (0..n).map(|i| h[i] * b[(i, j)]).sum();
        }
        r[m] = 1.0;
        rows.push(&r, g - h.iter().zip(&av).map(|(a, x)| a * x).sum::<f64>());
    }
    for (f, g) in sys.u_set().halfspaces() {
        r[..m].copy_from_slice(f);
        r[m] = 0.0;
        rows.push(&r, g);
    }
    r.iter_mut().for_each(|x| *x = 0.0);
    r[m] = 1.0;
    rows.push(&r, target.scale());
    let mut c = vec![0.0; m + 1];
    c[m] = 1.0;
    // clarabel, not the crate's simplex: the certificate uses an independent solver
    let s = maximize(&rows, &c, LpBackend::Clarabel, tol)?;
    Ok(match s.status {
        LpStatus::Optimal => s.x[m],
        _ => f64::NEG_INFINITY,
    })
}
