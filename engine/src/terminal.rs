//! The terminal set `T⁰` (Step 2 of the off-line phase).
//!
//! * [`mrpi_outer`]: the Raković–Kerrigan–Kouramas–Mayne (2005) outer approximation of
//!   the minimal RPI set of `A_K = A + BK` under `D`:
//!
//!   ```text
//!   F(α, s) = (1 − α)⁻¹ ⊕_{i=0}^{s−1} A_Kⁱ D,      α°(s) = maxᵢ h_D((A_Kˢ)ᵀ fᵢ) / gᵢ
//!   ```
//!
//!   for `D = {w : fᵢ·w ≤ gᵢ}`. `F(α°(s), s)` is RPI whenever `α°(s) < 1`. The
//!   iteration stops at the first `s` with `α°(s) ≤ α_target` (default 0.1), or — when
//!   an accuracy `ε` is requested — with `α°(s) ≤ ε / (ε + M(s))`, where
//!   `M(s) = maxⱼ Σ_{i=0}^{s−1} max(h_D((A_Kⁱ)ᵀeⱼ), h_D(−(A_Kⁱ)ᵀeⱼ))`. The sum runs over
//!   `A_K⁰ … A_Kˢ⁻¹` (not `A_K¹ … A_Kˢ`, a common off-by-one), and guarantees
//!   `F(α, s) ⊆ F_∞ ⊕ B_∞(ε)`. With a box or zonotope `D` every `A_Kⁱ D` is a zonotope
//!   and `F` is computed exactly as one. When `α°(s) = 0` (`A_K` nilpotent, e.g.
//!   `A = 0`, where the exact mRPI set `D` leaves `T⁰ ⊖ D = {0}`), the largest admissible
//!   `α` is used instead (`α_target`, or `ε / (ε + M(s))`): `F(α, s)` is RPI for every
//!   `α ∈ [α°(s), 1)`, and its erosion by `D` has an interior.
//! * [`max_rpi`]: the maximal RPI set of the closed loop inside a region, by
//!   `O₀ = Ξ ∩ {x : Kx ∈ U}`, `Oₖ₊₁ = Oₖ ∩ A_K⁻¹(Oₖ ⊖ D)`, stopped at finite
//!   determination (`Oₖ ⊆ A_K⁻¹(Oₖ ⊖ D)`).
//!
//! [`check_requirements`] verifies eq. (9)/(36): `T⁰ ⊆ Ξ` and `K T⁰ ⊆ U`.
//!
//! Both constructions take a [`Deadline`] (a wall-clock instant and a stop request:
//! [`crate::design::Design::prepare`] passes the design's time budget and
//! [`crate::family::FamilySettings::stop`]): they check it between their iterations and
//! inside every long geometric operation (the zonotope's facets, the redundancy
//! removals, the containment LPs), and stop with
//! [`stmpc_geometry::GeometryError::Interrupted`].

use crate::disturbance::Disturbance;
use crate::{EngineError, Result};
use faer::Mat;
use serde::{Deserialize, Serialize};
use stmpc_geometry::ops::containment::containment_margin;
use stmpc_geometry::ops::minimize::minimized;
use stmpc_geometry::Context;
use stmpc_geometry::{Deadline, HPolytope, LinearMap, Support, Tolerance, Zonotope};

/// How to stop the mRPI iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MrpiSettings {
    /// Stop at the first `s` with `α°(s) ≤ alpha_target` (default 0.1).
    pub alpha_target: f64,
    /// If set, stop instead when `α°(s) ≤ ε / (ε + M(s))`.
    pub epsilon: Option<f64>,
    /// Largest `s` tried (default 200).
    pub s_max: usize,
}

impl Default for MrpiSettings {
    fn default() -> Self {
        MrpiSettings {
            alpha_target: 0.1,
            epsilon: None,
            s_max: 200,
        }
    }
}

impl MrpiSettings {
    /// Validates the settings.
    pub fn validate(&self) -> Result<()> {
        if !(self.alpha_target > 0.0 && self.alpha_target < 1.0) {
            return Err(EngineError::InvalidSetting {
                what: "mrpi.alpha_target",
                value: self.alpha_target,
                reason: "must lie in (0, 1)",
            });
        }
        if let Some(e) = self.epsilon {
            if !(e.is_finite() && e > 0.0) {
                return Err(EngineError::InvalidSetting {
                    what: "mrpi.epsilon",
                    value: e,
                    reason: "must be positive",
                });
            }
        }
        if self.s_max == 0 {
            return Err(EngineError::InvalidCount {
                what: "mrpi.s_max",
                value: 0,
                reason: "must be ≥ 1",
            });
        }
        Ok(())
    }
}

/// The terminal set and how it was obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerminalSet {
    /// `T⁰` in deviation coordinates (around the equilibrium), minimal H-rep.
    pub set: HPolytope,
    /// Which construction produced it.
    pub method: TerminalMethod,
    /// Facet count of `set`.
    pub facets: usize,
}

/// The construction of `T⁰` and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum TerminalMethod {
    /// RKKM outer approximation of the mRPI set.
    MrpiOuter {
        /// `α°(s)`.
        alpha: f64,
        /// Number of terms `s`.
        s: usize,
        /// The accuracy guaranteed: `F(α, s) ⊆ F_∞ ⊕ B_∞(ε)` with `ε = α M(s)/(1 − α)`.
        epsilon: f64,
        /// `M(s)`.
        m_s: f64,
    },
    /// Maximal RPI set inside a region.
    MaxRpi {
        /// Iterations to finite determination.
        iterations: usize,
    },
    /// Supplied by the user.
    Given,
}

fn akt_times(p: &Mat<f64>, f: &[f64]) -> Vec<f64> {
    crate::linalg::mat_t_vec(p, f)
}

/// RKKM outer approximation of the mRPI set of `A_K` under `D` (module docs), stopping
/// at `deadline`.
///
/// # Errors
/// [`EngineError::UnstableClosedLoop`], [`EngineError::MrpiNotConverged`], a
/// disturbance without interior (`gᵢ ≤ 0`), or
/// [`stmpc_geometry::GeometryError::Interrupted`] once `deadline` has passed.
pub fn mrpi_outer(
    ak: &Mat<f64>,
    d: &Disturbance,
    settings: &MrpiSettings,
    deadline: &Deadline,
) -> Result<TerminalSet> {
    settings.validate()?;
    let n = ak.nrows();
    let rho = crate::linalg::spectral_radius(ak)?;
    if rho >= 1.0 {
        return Err(EngineError::UnstableClosedLoop {
            spectral_radius: rho,
        });
    }
    let dh = d.to_hpolytope()?;
    if let Some(i) = (0..dh.n_rows()).find(|&i| dh.b()[i] <= 0.0) {
        return Err(EngineError::InvalidCount {
            what: "D: the mRPI approximation needs 0 in the interior of D; row",
            value: i,
            reason: "has gᵢ ≤ 0",
        });
    }
    let mut powers: Vec<Mat<f64>> = vec![Mat::identity(n, n)];
    // running sums for M(s)
    let mut msum_pos = vec![0.0; n];
    let mut msum_neg = vec![0.0; n];
    for s in 1..=settings.s_max {
        deadline.check("mRPI outer approximation (terms)")?;
        let prev = &powers[s - 1];
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            msum_pos[j] += d.support_value(&akt_times(prev, &e))?;
            e[j] = -1.0;
            msum_neg[j] += d.support_value(&akt_times(prev, &e))?;
        }
        let ps = ak * prev;
        let mut alpha = 0.0f64;
        for (f, g) in dh.halfspaces() {
            alpha = alpha.max(d.support_value(&akt_times(&ps, f))? / g);
        }
        powers.push(ps);
        let m_s = msum_pos
            .iter()
            .chain(&msum_neg)
            .copied()
            .fold(0.0, f64::max);
        let done = match settings.epsilon {
            Some(eps) => alpha <= eps / (eps + m_s),
            None => alpha <= settings.alpha_target,
        };
        if done {
            // α°(s) = 0 (A_K nilpotent, e.g. A = 0): F(0, s) is the exact mRPI set, whose
            // erosion by D can be flat ({0} for A = 0), which leaves the family nothing to
            // grow from. Any α ∈ [α°(s), 1) gives an RPI set (A_Kˢ D ⊆ α° D ⊆ α D), so take
            // the largest α the stopping rule admits: T⁰ ⊖ D then has an interior.
            if alpha <= f64::EPSILON {
                alpha = match settings.epsilon {
                    Some(eps) => eps / (eps + m_s),
                    None => settings.alpha_target,
                };
            }
            let set = minkowski_of_powers(&powers[..s], d, 1.0 / (1.0 - alpha), deadline)?;
            let facets = set.n_rows();
            let epsilon = alpha * m_s / (1.0 - alpha);
            return Ok(TerminalSet {
                set,
                method: TerminalMethod::MrpiOuter {
                    alpha,
                    s,
                    epsilon,
                    m_s,
                },
                facets,
            });
        }
        if s == settings.s_max {
            return Err(EngineError::MrpiNotConverged { s_max: s, alpha });
        }
    }
    Err(EngineError::MrpiNotConverged {
        s_max: settings.s_max,
        alpha: f64::NAN,
    })
}

/// `scale · ⊕ᵢ Pᵢ D` as a minimal H-polytope (exact zonotope path for box/zonotope `D`).
fn minkowski_of_powers(
    powers: &[Mat<f64>],
    d: &Disturbance,
    scale: f64,
    deadline: &Deadline,
) -> Result<HPolytope> {
    let n = powers[0].nrows();
    let z = match d {
        Disturbance::Box(b) => Some(b.to_zonotope()),
        Disturbance::Zonotope(z) => Some(z.clone()),
        Disturbance::Polytope(_) => None,
    };
    if let Some(z) = z {
        let mut gens = Vec::new();
        let mut center = vec![0.0; n];
        for p in powers {
            for g in z.generators() {
                gens.push(
                    crate::linalg::mat_vec(p, g)
                        .iter()
                        .map(|v| v * scale)
                        .collect::<Vec<_>>(),
                );
            }
            let c = crate::linalg::mat_vec(p, z.center());
            center.iter_mut().zip(&c).for_each(|(a, b)| *a += scale * b);
        }
        return Ok(Zonotope::new(&center, &gens)?
            .to_hpolytope(Context::new(&Tolerance::DEFAULT).until(deadline))?);
    }
    let Disturbance::Polytope(dp) = d else {
        return Err(EngineError::Format("internal: disturbance kind".into()));
    };
    // general D: exact H-polytope Minkowski sums of the images A_Kⁱ D (A_K invertible)
    let mut acc: Option<HPolytope> = None;
    for p in powers {
        deadline.check("mRPI outer approximation (Minkowski sums)")?;
        let img = dp.affine_image(p, None)?;
        acc = Some(match acc {
            None => img,
            Some(a) => a.minkowski_sum(&img)?,
        });
    }
    let acc = acc.ok_or(EngineError::MrpiNotConverged {
        s_max: 0,
        alpha: f64::NAN,
    })?;
    Ok(minimized(
        &acc.scaled(scale)?,
        Context::new(&Tolerance::DEFAULT).until(deadline),
    )?)
}

/// Checks eq. (9)/(36): `T⁰ + x_eq ⊆ region` and `K·T⁰ + u_eq ⊆ U` (each up to
/// `tol.distance` of the outer set's scale), reporting the most violated row with its
/// violation.
#[allow(clippy::too_many_arguments)]
pub fn check_requirements(
    t0: &HPolytope,
    x_eq: &[f64],
    region: &HPolytope,
    region_name: &'static str,
    k: &Mat<f64>,
    u_eq: &[f64],
    u: &HPolytope,
    tol: &Tolerance,
) -> Result<()> {
    let shifted = t0.translated(x_eq)?;
    worst_violation(&shifted, region, "T⁰", region_name, tol)?;
    let kt = LinearMap::new(k.clone(), t0)?;
    let u_dev = u.translated(&u_eq.iter().map(|v| -v).collect::<Vec<_>>())?;
    worst_violation(&kt, &u_dev, "K·T⁰", "U", tol)
}

fn worst_violation<S: Support + ?Sized>(
    inner: &S,
    outer: &HPolytope,
    iname: &'static str,
    oname: &'static str,
    tol: &Tolerance,
) -> Result<()> {
    let tol = tol.distance(outer.scale());
    let margin = containment_margin(inner, outer, &Deadline::NONE)?;
    if margin <= tol {
        return Ok(());
    }
    let mut worst = (f64::NEG_INFINITY, 0usize);
    for (i, (a, b)) in outer.halfspaces().enumerate() {
        let v = inner.support_value(a)? - b;
        if v > worst.0 {
            worst = (v, i);
        }
    }
    Err(EngineError::RequirementViolated {
        inner: iname,
        outer: oname,
        row: worst.1,
        normal: outer.row(worst.1).to_vec(),
        violation: worst.0,
    })
}

/// The maximal RPI set of `x⁺ = A_K x + d` inside `region ∩ {x : Kx ∈ U}` (module
/// docs), or [`EngineError::NoInvariantSet`] if it is empty; finite determination is
/// decided up to `tol`. Stops at `deadline` (checked every iteration and inside its
/// redundancy removals and containment LPs).
///
/// # Errors
/// [`EngineError::NoInvariantSet`], a geometric failure, or
/// [`stmpc_geometry::GeometryError::Interrupted`] once `deadline` has passed.
#[allow(clippy::too_many_arguments)]
pub fn max_rpi(
    ak: &Mat<f64>,
    k: &Mat<f64>,
    u: &HPolytope,
    region: &HPolytope,
    d: &Disturbance,
    max_iter: usize,
    tol: &Tolerance,
    deadline: &Deadline,
) -> Result<TerminalSet> {
    let ku = u.affine_preimage(k, None)?;
    let mut o = minimized(
        &region.intersection(&ku)?,
        Context::new(&Tolerance::DEFAULT).until(deadline),
    )?;
    for it in 1..=max_iter {
        deadline.check("maximal RPI set (iterations)")?;
        let shrunk = o.pontryagin_difference(d)?;
        if shrunk.is_empty()? {
            return Err(EngineError::NoInvariantSet {
                region: "the requested region",
                explanation: format!("Oₖ ⊖ D is empty at iteration {it}"),
            });
        }
        let pre = shrunk.affine_preimage(ak, None)?;
        if containment_margin(&o, &pre, deadline)? <= tol.distance(pre.scale()) {
            let facets = o.n_rows();
            return Ok(TerminalSet {
                set: o,
                method: TerminalMethod::MaxRpi { iterations: it },
                facets,
            });
        }
        let next = o.intersection(&pre)?;
        if next.is_empty()? {
            return Err(EngineError::NoInvariantSet {
                region: "the requested region",
                explanation: format!(
                    "the closed-loop admissible set became empty at iteration {it}"
                ),
            });
        }
        o = minimized(&next, Context::new(&Tolerance::DEFAULT).until(deadline))?;
    }
    Err(EngineError::NoInvariantSet {
        region: "the requested region",
        explanation: format!("no finite determination within {max_iter} iterations"),
    })
}

/// A necessary condition for any robust control invariant set inside `region`, checked
/// before any set is computed, with the failure explained in numbers.
///
/// For every row `c·x ≤ r` of the region whose normal is a left eigenvector of `A`
/// (`cᵀA = λcᵀ`, `0 ≤ λ < 1` up to `1e-9`) — a decoupled mode such as the grid's `ω` — the
/// scalar `s = c·x` obeys `s⁺ = λs + c·Bu + c·d`. An invariant set touching `s = m ≤ r`
/// needs an input that pushes the top state back down against the worst disturbance:
/// `h_{BU}(−c) ≥ h_D(c) − (1 − λ)m ≥ h_D(c) − (1 − λ)r`. If that fails, no RCI set exists
/// in the region whatever the controller. The comparison allows `tol.distance(need)`.
///
/// # Errors
/// [`EngineError::NoInvariantSet`] naming the row, the numbers, and the disturbance
/// bound or input bound that would make the condition hold; [`EngineError::Dimension`]
/// when `B`, `U`, `D` or the region do not fit the `n × n` matrix `A`.
pub fn check_rci_necessary(
    a: &Mat<f64>,
    b: &Mat<f64>,
    u: &HPolytope,
    d: &Disturbance,
    region: &HPolytope,
    tol: &Tolerance,
) -> Result<()> {
    use crate::error::check_dimension as dim;
    let n = a.nrows();
    dim("A (columns)", n, a.ncols())?;
    dim("B (rows)", n, b.nrows())?;
    dim("U", b.ncols(), u.dim())?;
    dim("D", n, d.dim())?;
    dim("the required region Ξ", n, region.dim())?;
    for (i, (c, r)) in region.halfspaces().enumerate() {
        let ca = crate::linalg::mat_t_vec(a, c);
        let lambda: f64 = ca.iter().zip(c).map(|(x, y)| x * y).sum();
        let resid = ca
            .iter()
            .zip(c)
            .map(|(x, y)| (x - lambda * y).abs())
            .fold(0.0, f64::max);
        if resid > 1e-9 || !(0.0..1.0 - 1e-12).contains(&lambda) || c.len() != n {
            continue;
        }
        let neg_cb: Vec<f64> = crate::linalg::mat_t_vec(b, c).iter().map(|v| -v).collect();
        let push = u.support_value(&neg_cb)?;
        let hd = d.support_value(c)?;
        let need = hd - (1.0 - lambda) * r;
        if push < need - tol.distance(need.abs()) {
            return Err(EngineError::NoInvariantSet {
                region: "the required region",
                explanation: format!(
                    "along row {i} of the region (normal {c:?}, bound {r}), the mode evolves as s⁺ = {lambda:.6}·s + c·Bu + c·d; \
                     keeping s ≤ {r} against the worst disturbance h_D(c) = {hd:.6} needs the input to pull s down by at least \
                     h_D(c) − (1 − λ)·{r} = {need:.6}, but U allows only h_BU(−c) = {push:.6}. \
                     It becomes feasible if the disturbance along c is at most {:.6} (now {hd:.6}), or the input authority along −c·B grows by a factor {:.3}",
                    push + (1.0 - lambda) * r,
                    need / push.max(1e-300)
                ),
            });
        }
    }
    Ok(())
}
