//! Closed-loop simulation of `x⁺ = Ax + Bu + d` under the ST-MPC controller.
//!
//! Disturbance sources ([`DisturbanceSource`]): zero, seeded uniform over `D`, seeded
//! random vertex of `D`, a user-supplied sequence, and an adversary that picks, at every
//! step, the vertex of `D` that maximises the next membership index (ties: the vertex
//! that leaves the state closest to the boundary of its set).
//!
//! Metrics ([`Metrics`]) follow the seed (section 3.3): the transient-stability time
//! `t_s` (the first step after which `x` stays in a given region; the seed's formula
//! has `∀t ≥ t_s^worst`, a typo for `∀t' ≥ t`), the average error
//! `e_s = Σ_{k=0}^{N_p} ‖x(k) − x_eq‖₂ / N_p` (the seed writes `|·|` for a vector; the
//! Euclidean norm is used), constraint violations and the largest index increase.

use crate::controller::{Controller, Mode};
use crate::disturbance::Disturbance;
use crate::{EngineError, Result};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use stmpc_geometry::{HPolytope, Support};

/// Where the disturbance comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DisturbanceSource {
    /// `d = 0`.
    Zero,
    /// Uniform over `D` (per-coordinate for boxes, per-generator for zonotopes,
    /// rejection sampling for polytopes), seeded.
    Uniform {
        /// Seed.
        seed: u64,
    },
    /// A uniformly chosen vertex of `D`, seeded.
    RandomVertex {
        /// Seed.
        seed: u64,
    },
    /// A given sequence (repeated cyclically).
    Sequence {
        /// The disturbances.
        values: Vec<Vec<f64>>,
    },
    /// The vertex of `D` maximising the next index.
    Adversary,
}

/// The recorded closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// `x(0), …, x(T)`.
    pub x: Vec<Vec<f64>>,
    /// `u(0), …, u(T−1)`.
    pub u: Vec<Vec<f64>>,
    /// `d(0), …, d(T−1)`.
    pub d: Vec<Vec<f64>>,
    /// `l(0), …, l(T−1)`.
    pub index: Vec<usize>,
    /// Mode of each decision.
    pub mode: Vec<Mode>,
}

/// Metrics of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// First step after which `x` stays in the region (None if it never settles).
    pub t_s: Option<usize>,
    /// `Σ ‖x(k) − x_eq‖ / N_p`.
    pub e_s: f64,
    /// Steps with `x ∉ X`.
    pub state_violations: usize,
    /// Steps with `u ∉ U`.
    pub input_violations: usize,
    /// `max_t (l(t+1) − l(t))` (negative when the index always decreases).
    pub max_index_increase: i64,
    /// First step with `l = 0`.
    pub reached_terminal_at: Option<usize>,
    /// Steps in which a fallback input was used.
    pub fallbacks: usize,
}

/// Simulates `steps` steps from `x0`.
///
/// # Errors
/// The controller's errors (e.g. a state that leaves the domain of attraction, which the
/// guarantees exclude for disturbances in `D`).
pub fn simulate(
    ctrl: &Controller,
    x0: &[f64],
    steps: usize,
    source: &DisturbanceSource,
) -> Result<Trajectory> {
    let sys = ctrl.system();
    let d_set = sys.disturbance();
    let verts = match source {
        DisturbanceSource::RandomVertex { .. } | DisturbanceSource::Adversary => {
            d_set.vertices()?
        }
        _ => Vec::new(),
    };
    let mut rng = StdRng::seed_from_u64(match source {
        DisturbanceSource::Uniform { seed } | DisturbanceSource::RandomVertex { seed } => *seed,
        _ => 0,
    });
    let mut tr = Trajectory {
        x: vec![x0.to_vec()],
        u: Vec::new(),
        d: Vec::new(),
        index: Vec::new(),
        mode: Vec::new(),
    };
    let mut x = x0.to_vec();
    for t in 0..steps {
        let dec = ctrl.step(&x)?;
        let nominal = sys.step(&x, &dec.u);
        let d = match source {
            DisturbanceSource::Zero => vec![0.0; x.len()],
            DisturbanceSource::Uniform { .. } => sample_uniform(d_set, &mut rng)?,
            DisturbanceSource::RandomVertex { .. } => {
                verts[rng.random_range(0..verts.len())].clone()
            }
            DisturbanceSource::Sequence { values } => {
                let v = values
                    .get(t % values.len().max(1))
                    .cloned()
                    .unwrap_or_else(|| vec![0.0; x.len()]);
                if v.len() != x.len() {
                    return Err(EngineError::Shape {
                        what: "disturbance sequence entry",
                        expected_rows: x.len(),
                        expected_cols: 1,
                        rows: v.len(),
                        cols: 1,
                    });
                }
                v
            }
            DisturbanceSource::Adversary => adversary(ctrl, &nominal, &verts),
        };
        x = nominal.iter().zip(&d).map(|(a, b)| a + b).collect();
        tr.index.push(dec.index);
        tr.u.push(dec.u);
        tr.mode.push(dec.mode);
        tr.d.push(d);
        tr.x.push(x.clone());
    }
    Ok(tr)
}

/// The vertex of `D` maximising the next index, then the boundary proximity.
pub fn adversary(ctrl: &Controller, nominal: &[f64], verts: &[Vec<f64>]) -> Vec<f64> {
    let fam = ctrl.family();
    let key = |v: &Vec<f64>| {
        let y: Vec<f64> = nominal.iter().zip(v).map(|(a, b)| a + b).collect();
        let l = ctrl.membership_index(&y).unwrap_or(fam.n() + 1);
        let prox = fam
            .sets
            .get(l)
            .map_or(f64::INFINITY, |s| s.max_violation(&y));
        (l, prox)
    };
    verts
        .iter()
        .max_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
        })
        .cloned()
        .unwrap_or_else(|| vec![0.0; nominal.len()])
}

fn sample_uniform(d: &Disturbance, rng: &mut StdRng) -> Result<Vec<f64>> {
    Ok(match d {
        Disturbance::Box(b) => b
            .lo()
            .iter()
            .zip(b.hi())
            .map(|(l, h)| l + rng.random::<f64>() * (h - l))
            .collect(),
        Disturbance::Zonotope(z) => {
            let mut x = z.center().to_vec();
            for g in z.generators() {
                let s = 2.0 * rng.random::<f64>() - 1.0;
                x.iter_mut().zip(g).for_each(|(a, b)| *a += s * b);
            }
            x
        }
        Disturbance::Polytope(p) => {
            let bb = p.bounding_box()?;
            for _ in 0..10_000 {
                let y: Vec<f64> = bb
                    .lo()
                    .iter()
                    .zip(bb.hi())
                    .map(|(l, h)| l + rng.random::<f64>() * (h - l))
                    .collect();
                if p.contains(&y) {
                    return Ok(y);
                }
            }
            p.support(&vec![0.0; p.dim()])?.1
        }
    })
}

/// Metrics of a trajectory (`region`: where `x` must settle for `t_s`).
pub fn metrics(ctrl: &Controller, tr: &Trajectory, region: Option<&HPolytope>) -> Metrics {
    let sys = ctrl.system();
    let (x_eq, _) = ctrl.equilibrium();
    let tol = ctrl.tolerance();
    let np = tr.x.len().saturating_sub(1).max(1);
    let e_s =
        tr.x.iter()
            .map(|x| {
                x.iter()
                    .zip(x_eq)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>()
            / np as f64;
    let t_s = region.and_then(|r| {
        let last_out = tr.x.iter().rposition(|x| !r.contains_tol(x, tol));
        match last_out {
            None => Some(0),
            Some(k) if k + 1 < tr.x.len() => Some(k + 1),
            Some(_) => None,
        }
    });
    let max_index_increase = tr
        .index
        .windows(2)
        .map(|w| w[1] as i64 - w[0] as i64)
        .max()
        .unwrap_or(0);
    Metrics {
        t_s,
        e_s,
        state_violations: tr
            .x
            .iter()
            .filter(|x| !sys.x_set().contains_tol(x, tol))
            .count(),
        input_violations: tr
            .u
            .iter()
            .filter(|u| !sys.u_set().contains_tol(u, tol))
            .count(),
        max_index_increase,
        reached_terminal_at: tr.index.iter().position(|l| *l == 0),
        fallbacks: tr
            .mode
            .iter()
            .filter(|m| matches!(m, Mode::Fallback { .. }))
            .count(),
    }
}
