//! Closed-loop simulation of `x⁺ = Ax + Bu + d` under the ST-MPC controller: the
//! [`LinearPlant`] driven by the [`crate::plant`] loop.
//!
//! Disturbance sources ([`DisturbanceSource`]): zero, seeded uniform over `D`, seeded
//! random vertex of `D`, a user-supplied sequence, and an adversary that picks, at every
//! step, the vertex of `D` that maximises the next membership index (ties: the vertex
//! that leaves the state closest to the boundary of its set).
//!
//! Metrics ([`Metrics`]) follow the thesis (section 3.3): the transient-stability time
//! `t_s` (the first step after which `x` stays in a given region; the thesis's formula
//! has `∀t ≥ t_s^worst`, a typo for `∀t' ≥ t`), the average error
//! `e_s = Σ_{k=0}^{N_p} ‖x(k) − x_eq‖₂ / N_p` (the thesis writes `|·|` for a vector; the
//! Euclidean norm is used), constraint violations and the largest index increase.
//!
//! ## Entry points
//! * [`simulate`], [`simulate_with`] ([`SimConfig`]: process set, noise, dropouts) →
//!   [`Trajectory`]; [`metrics`] → [`Metrics`].
//! * [`LinearPlant`], the linear model as a [`crate::plant::Plant`] for other loops.
//! * [`sample_states`] (initial states of Monte Carlo studies), [`adversary`].

use crate::controller::{Controller, Mode};
use crate::disturbance::Disturbance;
use crate::plant::{ClosedLoop, Plant, RunStatus};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use stmpc_geometry::{HPolytope, Support};

mod linear;
pub use linear::LinearPlant;

/// Where the disturbance comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DisturbanceSource {
    /// `d = 0`.
    Zero,
    /// Uniform over `D` (per-coordinate for boxes, per-generator for zonotopes,
    /// rejection sampling for polytopes), seeded.
    Uniform {
        /// Seed of the random number generator (`seed` is read as an alias).
        #[serde(alias = "seed")]
        rng_seed: u64,
    },
    /// A uniformly chosen vertex of `D`, seeded.
    RandomVertex {
        /// Seed of the random number generator (`seed` is read as an alias).
        #[serde(alias = "seed")]
        rng_seed: u64,
    },
    /// A given sequence (repeated cyclically).
    Sequence {
        /// The disturbances.
        values: Vec<Vec<f64>>,
    },
    /// The vertex of `D` maximising the next index.
    Adversary,
}

/// Measurement noise `y = x + v`, `v ∈ V`: the controller acts on `y`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasurementNoise {
    /// The noise set `V`.
    pub set: Disturbance,
    /// How `v` is drawn (`Adversary` is not meaningful for noise and cycles vertices).
    pub source: DisturbanceSource,
}

/// Options of [`simulate_with`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// Process disturbance source.
    pub process: DisturbanceSource,
    /// The process disturbance set `W` the source draws from (default: the system's `D`).
    pub process_set: Option<Disturbance>,
    /// Measurement noise, if any.
    pub noise: Option<MeasurementNoise>,
    /// Measurement dropouts `(start, steps)`: during `start ≤ t < start + steps` no
    /// measurement arrives and the controller acts on the model prediction
    /// `ŷ(t) = A ŷ(t−1) + B u(t−1)` (disturbance-free).
    ///
    /// What the guarantee still covers: the prediction error after `j` dropped steps lies
    /// in `E_j = D ⊕ A D ⊕ … ⊕ A^{j−1} D`, and the decisions steer the *prediction* into
    /// `T̃ˡ⁻¹`, so during a dropout neither the index decrease nor `x ∈ Tˡ⁻¹` is
    /// guaranteed (inputs stay in `U`, always). Once measurements return, if the true
    /// state is still in `Tᴺ`, every guarantee resumes from there: the index decreases
    /// strictly and `T⁰` is reached within `N` steps. A dropout that starts in `T⁰` keeps
    /// the state in `T⁰ ⊕ E_j` (the terminal law is linear).
    #[serde(default)]
    pub dropouts: Vec<(usize, usize)>,
}

/// The recorded closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Measurements `y(0), …, y(T−1)` the controller acted on (`= x` without noise).
    pub y: Vec<Vec<f64>>,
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

/// Simulates `steps` steps from `x0` of the controller's own system
/// ([`LinearPlant`] through [`ClosedLoop::run`]).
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
    simulate_with(
        ctrl,
        x0,
        steps,
        &SimConfig {
            process: source.clone(),
            process_set: None,
            noise: None,
            dropouts: Vec::new(),
        },
    )
}

/// Simulates with a separate process set `W` and measurement noise `y = x + v`.
///
/// With noise, the family must be built for `D ⊇ W ⊕ (−A)V ⊕ V`
/// ([`crate::disturbance::compose_measured`]) for the *measured* index to decrease: the
/// controller steers `Ay + Bu` into `T̃`, the true successor is `Ay + Bu + w − Av`, and
/// the next measurement adds `v⁺`. The thesis's eq. (40) omits the `v⁺` term, which
/// guarantees the true state's membership but not the measured index's.
///
/// The run is [`ClosedLoop::run`] of a [`LinearPlant`] of the controller's system (the
/// adversary plays against `ctrl`) under `ctrl`.
///
/// # Errors
/// As [`simulate`], and shape errors of the sets or sequences. A state that stops being
/// finite ends the run with [`EngineError::NonFinite`], the error the controller gives
/// for it.
pub fn simulate_with(
    ctrl: &Controller,
    x0: &[f64],
    steps: usize,
    cfg: &SimConfig,
) -> Result<Trajectory> {
    let sys = ctrl.system();
    let w_set = cfg.process_set.as_ref().unwrap_or(sys.disturbance());
    let mut plant = LinearPlant::new(sys, x0)?
        .with_disturbance_in(w_set, &cfg.process)?
        .against(ctrl);
    if let Some(nz) = &cfg.noise {
        plant = plant.with_noise(nz)?;
    }
    let mut link = Dropouts {
        plant,
        model: sys,
        windows: &cfg.dropouts,
        t: 0,
        last: None,
    };
    let run = ClosedLoop::new(steps).run(&mut link, &mut &*ctrl)?;
    if let RunStatus::Diverged { step } = run.status {
        let x = &run.x[step];
        let row = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(EngineError::NonFinite {
            what: "state",
            row,
            col: 0,
            value: x[row],
        });
    }
    let (index, mode) = run.records.into_iter().unzip();
    Ok(Trajectory {
        y: run.y,
        x: run.x,
        u: run.u,
        d: link.plant.into_disturbances(),
        index,
        mode,
    })
}

/// Measurement dropouts ([`SimConfig::dropouts`]): inside a window (once an input has
/// been applied) no measurement is taken and the receiver substitutes the model
/// prediction `ŷ(t) = A ŷ(t−1) + B u(t−1)`.
struct Dropouts<'a, P> {
    plant: P,
    model: &'a LtiSystem,
    windows: &'a [(usize, usize)],
    t: usize,
    /// `(ŷ(t−1), u(t−1))`.
    last: Option<(Vec<f64>, Vec<f64>)>,
}

impl<P: Plant<Error = EngineError>> Plant for Dropouts<'_, P> {
    type Error = EngineError;

    fn state(&self) -> &[f64] {
        self.plant.state()
    }

    fn measure(&mut self) -> Result<Vec<f64>> {
        let t = self.t;
        let dropped = self.windows.iter().any(|&(s, k)| t >= s && t < s + k);
        let y = match &self.last {
            Some((y, u)) if dropped => self.model.step(y, u)?,
            _ => self.plant.measure()?,
        };
        self.last = Some((y.clone(), Vec::new()));
        Ok(y)
    }

    fn step(&mut self, u: &[f64]) -> Result<()> {
        if let Some(last) = self.last.as_mut() {
            last.1 = u.to_vec();
        }
        self.t += 1;
        self.plant.step(u)
    }

    fn sampling_time(&self) -> Option<f64> {
        self.plant.sampling_time()
    }
}

/// The vertex of `D` maximising the next index, then the boundary proximity.
pub fn adversary(ctrl: &Controller, nominal: &[f64], verts: &[Vec<f64>]) -> Vec<f64> {
    let fam = ctrl.family();
    let key = |v: &Vec<f64>| {
        let y: Vec<f64> = nominal.iter().zip(v).map(|(a, b)| a + b).collect();
        let l = ctrl.membership_index(&y).unwrap_or(fam.last_index() + 1);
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

/// One point uniform in `set` by rejection from its bounding box, within `tries` draws.
fn rejection(set: &HPolytope, rng: &mut StdRng, tries: usize) -> Result<Option<Vec<f64>>> {
    let bb = set.bounding_box()?;
    for _ in 0..tries {
        let y: Vec<f64> = bb
            .lo()
            .iter()
            .zip(bb.hi())
            .map(|(l, h)| l + rng.random::<f64>() * (h - l))
            .collect();
        if set.contains(&y) {
            return Ok(Some(y));
        }
    }
    Ok(None)
}

/// `k` states drawn uniformly from `set` (rejection from its bounding box), from `rng_seed`:
/// the initial states of Monte Carlo studies and the sample sets of tests and benches.
///
/// # Errors
/// An empty or unbounded `set`, or one that fills less than 1/100,000 of its bounding
/// box (`EngineError::InvalidCount`).
pub fn sample_states(set: &HPolytope, k: usize, rng_seed: u64) -> Result<Vec<Vec<f64>>> {
    let mut rng = StdRng::seed_from_u64(rng_seed);
    (0..k)
        .map(|_| {
            rejection(set, &mut rng, 100_000)?.ok_or(EngineError::InvalidCount {
                what: "sample_states: rows of the set",
                value: set.n_rows(),
                reason: "fewer than 1 in 100,000 bounding-box draws land in the set",
            })
        })
        .collect()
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
        Disturbance::Polytope(p) => match rejection(p, rng, 10_000)? {
            Some(y) => y,
            None => p.support(&vec![0.0; p.dim()])?.1,
        },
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
