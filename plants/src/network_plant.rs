//! [`NetworkPlant`]: the power network of [`crate::network`] as a
//! [`Plant`] for the closed loop of `stmpc-engine`.
//!
//! * **State** `x = [δ₁…δ_n, ω₁…ω_n]`, from the equilibrium `[δ*, 0]` plus impulsive
//!   perturbations ([`NetworkPlant::perturb`]).
//! * **Step**: the swing equations integrated by RK4 with `round(T_s/dt)` substeps of
//!   `h = T_s / round(T_s/dt)` over one sampling period, the inputs (one per generator)
//!   held; the reduced network in force is the fault-on one while `t < t_clear`
//!   ([`NetworkPlant::with_fault`]), the pre-fault one after.
//! * **Measurement** (PMUs): `y = [δ̂, ω̂, P̂_a]` with `δ̂ = δ + e_δ`, `ω̂ = ω + e_ω` and
//!   `P̂_a = P_a(δ̂) + e_P` on the network in force, each error uniform in its bound
//!   ([`PmuErrors`], seeded; a zero bound draws nothing).
//! * **Held measurement error**: the largest `|P̂_a(kT_s) − P_a(t)|` seen at the
//!   substeps while the measurement is held ([`NetworkPlant::held_measurement_error`]),
//!   the compensation error `ε` of a controller that cancels `P̂_a`.

use crate::network::Network;
use crate::{PlantError, Result};
use faer::{c64, Mat};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::plant::Plant;

/// A fault is on while `t < t_clear − CLEARING_SLACK` (seconds): the time accumulated
/// over the substeps reaches the clearing instant only up to rounding.
const CLEARING_SLACK: f64 = 1e-12;

/// Bounds of the PMU errors: `|e_δ| ≤ delta` (rad), `|e_ω| ≤ omega` (rad/s),
/// `|e_P| ≤ accelerating_power` (p.u.). Default: exact measurements.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PmuErrors {
    /// Angle error bound.
    pub delta: f64,
    /// Speed error bound.
    pub omega: f64,
    /// Accelerating-power error bound.
    pub accelerating_power: f64,
}

/// The classical model of a network as a plant (see the module docs).
///
/// ```
/// use stmpc_engine::plant::Plant;
/// # fn main() -> Result<(), stmpc_plants::PlantError> {
/// let net = stmpc_plants::Network::from_json(include_str!("../../apps/data/ieee39.json"), &[0.0])?;
/// let mut plant = stmpc_plants::NetworkPlant::new(&net, 0.2, 1e-3)?;
/// plant.perturb(39, 0.0, 0.5)?; // ω of the unit at bus 39 kicked by 0.5 rad/s
/// plant.step(&vec![0.0; net.n()])?;
/// assert!((plant.time() - 0.2).abs() < 1e-12);
/// assert!(plant.state()[net.n() + 9] < 0.5); // damped by the network
/// # Ok(()) }
/// ```
pub struct NetworkPlant<'a> {
    net: &'a Network,
    x: Vec<f64>,
    t: f64,
    ts: f64,
    substeps: usize,
    h: f64,
    /// The fault-on reduced network and the clearing time.
    fault: Option<(Mat<c64>, f64)>,
    pmu: PmuErrors,
    rng: StdRng,
    /// `P̂_a` of the last measurement.
    held: Option<Vec<f64>>,
    held_error: Vec<f64>,
}

impl<'a> NetworkPlant<'a> {
    /// The network at its equilibrium `[δ*, 0]`, `t = 0`, sampled every `ts` seconds and
    /// integrated with RK4 steps of about `dt`, no fault, exact measurements.
    ///
    /// # Errors
    /// [`PlantError::InvalidSetting`] unless `ts` and `dt` are finite and positive.
    pub fn new(net: &'a Network, ts: f64, dt: f64) -> Result<Self> {
        for (what, v) in [("T_s", ts), ("dt", dt)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlantError::InvalidSetting {
                    what,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        let substeps = (ts / dt).round().max(1.0) as usize;
        Ok(NetworkPlant {
            net,
            x: net.equilibrium(),
            t: 0.0,
            ts,
            substeps,
            h: ts / substeps as f64,
            fault: None,
            pmu: PmuErrors::default(),
            rng: StdRng::seed_from_u64(0),
            held: None,
            held_error: vec![0.0; net.n()],
        })
    }

    /// Adds `(Δδ, Δω)` to the state of the generator at bus `bus`.
    ///
    /// # Errors
    /// [`PlantError::NoGeneratorAt`] if no generator is at that bus.
    pub fn perturb(&mut self, bus: usize, d_delta: f64, d_omega: f64) -> Result<()> {
        let i = self
            .net
            .generator_at(bus)
            .ok_or(PlantError::NoGeneratorAt { bus })?;
        let n = self.net.n();
        self.x[i] += d_delta;
        self.x[n + i] += d_omega;
        Ok(())
    }

    /// A bolted three-phase fault at bus `bus` from `t = 0`, cleared at `t_clear`
    /// seconds (no line is tripped).
    ///
    /// # Errors
    /// An unknown bus or a singular fault-on network ([`Network::faulted`]).
    pub fn with_fault(mut self, bus: usize, t_clear: f64) -> Result<Self> {
        self.fault = Some((self.net.faulted(bus)?, t_clear));
        Ok(self)
    }

    /// PMU errors within `errors`, drawn from `seed`.
    ///
    /// # Errors
    /// [`PlantError::InvalidSetting`] for a bound that is negative or not finite.
    pub fn with_pmu(mut self, errors: PmuErrors, seed: u64) -> Result<Self> {
        for (what, v) in [
            ("PMU angle error", errors.delta),
            ("PMU speed error", errors.omega),
            ("PMU accelerating-power error", errors.accelerating_power),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PlantError::InvalidSetting {
                    what,
                    value: v,
                    reason: "must be finite and ≥ 0",
                });
            }
        }
        self.pmu = errors;
        self.rng = StdRng::seed_from_u64(seed);
        Ok(self)
    }

    /// The simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The reduced network in force at the current time.
    pub fn admittance(&self) -> &Mat<c64> {
        in_force(self.net, &self.fault, self.t)
    }

    /// Per generator, the largest `|P̂_a − P_a(t)|` seen so far between a measurement
    /// and the substeps of the period it was held over.
    pub fn held_measurement_error(&self) -> &[f64] {
        &self.held_error
    }
}

/// The fault-on network while the fault is on, the pre-fault one otherwise.
fn in_force<'n>(net: &'n Network, fault: &'n Option<(Mat<c64>, f64)>, t: f64) -> &'n Mat<c64> {
    match fault {
        Some((yf, t_clear)) if t < t_clear - CLEARING_SLACK => yf,
        _ => &net.y,
    }
}

/// Uniform in `[−b, b]`; no draw for `b = 0`.
fn uniform(rng: &mut StdRng, b: f64) -> f64 {
    if b > 0.0 {
        b * (2.0 * rng.random::<f64>() - 1.0)
    } else {
        0.0
    }
}

impl Plant for NetworkPlant<'_> {
    type Error = PlantError;

    fn state(&self) -> &[f64] {
        &self.x
    }

    /// One sampling period with the inputs `u` (one per generator, p.u.) held.
    ///
    /// # Errors
    /// [`PlantError::Length`] unless there is one input per generator.
    fn step(&mut self, u: &[f64]) -> Result<()> {
        let n = self.net.n();
        if u.len() != n {
            return Err(PlantError::Length {
                what: "network input",
                expected: n,
                found: u.len(),
            });
        }
        for _ in 0..self.substeps {
            let y = in_force(self.net, &self.fault, self.t);
            let pa = self.net.rk4(&mut self.x, u, y, self.h);
            if let Some(held) = &self.held {
                for i in 0..n {
                    self.held_error[i] = self.held_error[i].max((held[i] - pa[i]).abs());
                }
            }
            self.t += self.h;
        }
        Ok(())
    }

    /// `[δ̂, ω̂, P̂_a]` (see the module docs); the angle errors of all generators are
    /// drawn first, then the speed errors, then the power errors.
    fn measure(&mut self) -> Result<Vec<f64>> {
        let n = self.net.n();
        let dm: Vec<f64> = (0..n)
            .map(|_| uniform(&mut self.rng, self.pmu.delta))
            .collect();
        let wm: Vec<f64> = (0..n)
            .map(|_| uniform(&mut self.rng, self.pmu.omega))
            .collect();
        let delta_hat: Vec<f64> = (0..n).map(|i| self.x[i] + dm[i]).collect();
        let y = in_force(self.net, &self.fault, self.t);
        let pa_hat: Vec<f64> = self
            .net
            .pa(&delta_hat, y)
            .iter()
            .map(|p| p + uniform(&mut self.rng, self.pmu.accelerating_power))
            .collect();
        let mut out = delta_hat;
        out.extend((0..n).map(|i| self.x[n + i] + wm[i]));
        out.extend_from_slice(&pa_hat);
        self.held = Some(pa_hat);
        Ok(out)
    }

    fn sampling_time(&self) -> Option<f64> {
        Some(self.ts)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use stmpc_engine::plant::{ClosedLoop, FnPolicy, RunStatus};

    const CASE: &str = include_str!("../../apps/data/ieee39.json");

    fn net() -> Network {
        Network::from_json(CASE, &[0.05]).unwrap()
    }

    fn zero_input(n: usize) -> FnPolicy<impl FnMut(&[f64]) -> Result<Vec<f64>>> {
        FnPolicy(move |_: &[f64]| Ok(vec![0.0; n]))
    }

    #[test]
    fn the_network_plant_conserves_its_equilibrium_with_zero_input() {
        let net = net();
        let mut plant = NetworkPlant::new(&net, 0.2, 1e-3).unwrap();
        let run = ClosedLoop::new(25)
            .run(&mut plant, &mut zero_input(net.n()))
            .unwrap();
        assert_eq!(run.status, RunStatus::Completed);
        let x0 = net.equilibrium();
        for x in &run.x {
            assert!(x.iter().zip(&x0).all(|(a, b)| (a - b).abs() < 1e-9));
        }
        // exact PMUs at the equilibrium: δ*, ω = 0 and P_a ≈ 0
        let n = net.n();
        let y = &run.y[24];
        assert!(y[..n]
            .iter()
            .zip(&net.delta_eq)
            .all(|(a, b)| (a - b).abs() < 1e-9));
        assert!(y[n..].iter().all(|v| v.abs() < 1e-6));
        assert_eq!(plant.sampling_time(), Some(0.2));
        assert!((plant.time() - 5.0).abs() < 1e-9);
    }

    /// A period of the plant is `round(T_s/dt)` RK4 steps of `Network::integrate`.
    #[test]
    fn a_period_is_the_substeps_of_rk4_with_the_input_held() {
        let net = net();
        let n = net.n();
        let mut plant = NetworkPlant::new(&net, 0.2, 0.03).unwrap();
        plant.perturb(30, 0.1, -0.2).unwrap();
        let mut x = plant.state().to_vec();
        let u: Vec<f64> = (0..n).map(|i| 0.01 * i as f64).collect();
        plant.step(&u).unwrap();
        // round(0.2 / 0.03) = 7 substeps of 0.2/7
        net.integrate(&mut x, &u, &net.y, 0.2 / 7.0, 7);
        assert_eq!(plant.state(), &x[..]);
        assert!(plant.step(&u[1..]).is_err());
        assert!(plant.perturb(5, 0.0, 0.0).is_err());
        assert!(NetworkPlant::new(&net, 0.0, 1e-3).is_err());
    }

    #[test]
    fn a_fault_is_on_until_it_is_cleared() {
        let net = net();
        let n = net.n();
        let plant = NetworkPlant::new(&net, 0.2, 1e-3).unwrap();
        assert!(plant.with_fault(999, 0.1).is_err());
        let mut plant = NetworkPlant::new(&net, 0.1, 1e-3)
            .unwrap()
            .with_fault(16, 0.1)
            .unwrap();
        let faulted = plant.admittance().clone();
        assert_ne!(faulted, net.y);
        plant.step(&vec![0.0; n]).unwrap();
        // cleared at t = 0.1 s: the pre-fault network is back, the units have moved
        assert_eq!(plant.admittance(), &net.y);
        assert!(plant.state()[n..].iter().any(|w| w.abs() > 1e-3));
    }

    #[test]
    fn pmu_errors_stay_within_their_bounds_and_the_held_error_is_tracked() {
        let net = net();
        let n = net.n();
        let exact = NetworkPlant::new(&net, 0.2, 1e-3)
            .unwrap()
            .measure()
            .unwrap();
        let errors = PmuErrors {
            delta: 0.01,
            omega: 0.02,
            accelerating_power: 0.05,
        };
        let mut plant = NetworkPlant::new(&net, 0.2, 1e-3)
            .unwrap()
            .with_pmu(errors, 7)
            .unwrap();
        let y = plant.measure().unwrap();
        assert_eq!(y.len(), 3 * n);
        assert!((0..n).all(|i| (y[i] - exact[i]).abs() <= 0.01));
        assert!((n..2 * n).all(|i| (y[i] - exact[i]).abs() <= 0.02));
        assert!(y != exact);
        assert!(plant.held_measurement_error().iter().all(|e| *e == 0.0));
        plant.step(&vec![0.0; n]).unwrap();
        // at the equilibrium P_a(t) = 0, so the held error is the measurement's error
        let held = plant.held_measurement_error();
        assert!((0..n).all(|i| (held[i] - y[2 * n + i].abs()).abs() < 1e-6));
        let bad = PmuErrors {
            delta: -1.0,
            ..errors
        };
        assert!(NetworkPlant::new(&net, 0.2, 1e-3)
            .unwrap()
            .with_pmu(bad, 7)
            .is_err());
    }
}
