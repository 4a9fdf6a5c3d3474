//! [`LinearPlant`]: `x⁺ = A x + B u + w` as a [`Plant`], with the process disturbance
//! `w` and the measurement noise `v` (`y = x + v`) drawn from [`DisturbanceSource`]s.

use super::{adversary, sample_uniform, DisturbanceSource, MeasurementNoise};
use crate::controller::Controller;
use crate::disturbance::Disturbance;
use crate::plant::Plant;
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The linear model `x⁺ = A x + B u + w` of an [`LtiSystem`] as a plant.
///
/// `w(t)` comes from a [`DisturbanceSource`] over a set `W` (default: `w = 0` over the
/// system's `D`); [`DisturbanceSource::Adversary`] picks the vertex of `W` that
/// maximises the next index of the controller given by [`LinearPlant::against`]
/// (without one, the vertices in turn). The measurement is `y = x + v` with `v` from
/// [`LinearPlant::with_noise`] (default: `y = x`). The disturbances applied so far are
/// kept ([`LinearPlant::disturbances`]).
///
/// ```
/// use stmpc_engine::plant::Plant;
/// use stmpc_engine::simulate::{DisturbanceSource, LinearPlant};
/// let sys = stmpc_engine::thesis::grid_generator(0.1).unwrap();
/// let w = DisturbanceSource::Sequence { values: vec![vec![0.1, -0.1]] };
/// let mut plant = LinearPlant::new(&sys, &[1.0, 0.0]).unwrap().with_disturbance(&w).unwrap();
/// plant.step(&[0.0]).unwrap();
/// let nominal = sys.step(&[1.0, 0.0], &[0.0]).unwrap();
/// assert_eq!(plant.state(), &[nominal[0] + 0.1, nominal[1] - 0.1]);
/// ```
pub struct LinearPlant<'a> {
    sys: &'a LtiSystem,
    x: Vec<f64>,
    w_set: &'a Disturbance,
    process: Drawer,
    noise: Option<(Drawer, &'a Disturbance)>,
    adversary: Option<&'a Controller>,
    /// Steps taken.
    t: usize,
    applied: Vec<Vec<f64>>,
}

impl<'a> LinearPlant<'a> {
    /// The plant of `sys` at `x(0) = x0`, undisturbed (`w = 0`), measured exactly.
    ///
    /// # Errors
    /// [`EngineError::Shape`] if `x0` is not of the state's dimension.
    pub fn new(sys: &'a LtiSystem, x0: &[f64]) -> Result<Self> {
        if x0.len() != sys.n() {
            return Err(shape("initial state", sys.n(), x0.len()));
        }
        Ok(LinearPlant {
            sys,
            x: x0.to_vec(),
            w_set: sys.disturbance(),
            process: Drawer::new(sys.disturbance(), &DisturbanceSource::Zero)?,
            noise: None,
            adversary: None,
            t: 0,
            applied: Vec::new(),
        })
    }

    /// `w` drawn by `source` over the system's `D`.
    ///
    /// # Errors
    /// As [`LinearPlant::with_disturbance_in`].
    pub fn with_disturbance(self, source: &DisturbanceSource) -> Result<Self> {
        let d = self.sys.disturbance();
        self.with_disturbance_in(d, source)
    }

    /// `w` drawn by `source` over `set` (a process set `W` other than `D`).
    ///
    /// # Errors
    /// A set of the wrong dimension, or one whose vertices cannot be enumerated (for
    /// the vertex and adversary sources).
    pub fn with_disturbance_in(
        mut self,
        set: &'a Disturbance,
        source: &DisturbanceSource,
    ) -> Result<Self> {
        if set.dim() != self.sys.n() {
            return Err(shape("process disturbance set", self.sys.n(), set.dim()));
        }
        self.process = Drawer::new(set, source)?;
        self.w_set = set;
        Ok(self)
    }

    /// Measurement noise: `y = x + v`, `v` drawn by `noise.source` over `noise.set`.
    ///
    /// # Errors
    /// A noise set of the wrong dimension, or one whose vertices cannot be enumerated.
    pub fn with_noise(mut self, noise: &'a MeasurementNoise) -> Result<Self> {
        if noise.set.dim() != self.sys.n() {
            return Err(shape(
                "measurement noise set",
                self.sys.n(),
                noise.set.dim(),
            ));
        }
        self.noise = Some((Drawer::new(&noise.set, &noise.source)?, &noise.set));
        Ok(self)
    }

    /// The controller the adversary plays against.
    pub fn against(mut self, ctrl: &'a Controller) -> Self {
        self.adversary = Some(ctrl);
        self
    }

    /// `w(0), …, w(t−1)`, the disturbances applied so far.
    pub fn disturbances(&self) -> &[Vec<f64>] {
        &self.applied
    }

    /// The disturbances applied, consuming the plant.
    pub fn into_disturbances(self) -> Vec<Vec<f64>> {
        self.applied
    }
}

impl Plant for LinearPlant<'_> {
    type Error = EngineError;

    fn state(&self) -> &[f64] {
        &self.x
    }

    /// `x ← A x + B u + w(t)`.
    ///
    /// # Errors
    /// An input of the wrong length, or a sequence entry of the wrong length.
    fn step(&mut self, u: &[f64]) -> Result<()> {
        if u.len() != self.sys.m() {
            return Err(shape("input", self.sys.m(), u.len()));
        }
        let nominal = self.sys.step(&self.x, u)?;
        let w = self
            .process
            .draw(self.w_set, self.t, Some((&nominal, self.adversary)))?;
        self.x = nominal.iter().zip(&w).map(|(a, b)| a + b).collect();
        self.applied.push(w);
        self.t += 1;
        Ok(())
    }

    /// `y = x + v(t)` (`y = x` without noise).
    ///
    /// # Errors
    /// A noise sequence entry of the wrong length.
    fn measure(&mut self) -> Result<Vec<f64>> {
        match self.noise.as_mut() {
            Some((dr, set)) => {
                let v = dr.draw(set, self.t, None)?;
                Ok(self.x.iter().zip(&v).map(|(a, b)| a + b).collect())
            }
            None => Ok(self.x.clone()),
        }
    }

    fn sampling_time(&self) -> Option<f64> {
        self.sys.sampling_time()
    }
}

fn shape(what: &'static str, expected: usize, found: usize) -> EngineError {
    EngineError::Shape {
        what,
        expected_rows: expected,
        expected_cols: 1,
        rows: found,
        cols: 1,
    }
}

/// Draws disturbances from one source over one set.
struct Drawer {
    source: DisturbanceSource,
    verts: Vec<Vec<f64>>,
    rng: StdRng,
}

impl Drawer {
    fn new(set: &Disturbance, source: &DisturbanceSource) -> Result<Self> {
        let verts = match source {
            DisturbanceSource::RandomVertex { .. } | DisturbanceSource::Adversary => {
                set.vertices()?
            }
            _ => Vec::new(),
        };
        let seed = match source {
            DisturbanceSource::Uniform { rng_seed }
            | DisturbanceSource::RandomVertex { rng_seed } => *rng_seed,
            _ => 0,
        };
        Ok(Drawer {
            source: source.clone(),
            verts,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The draw of step `t`; `against`: the nominal successor and the adversary's
    /// controller (without both, the adversary takes the vertices in turn).
    fn draw(
        &mut self,
        set: &Disturbance,
        t: usize,
        against: Option<(&[f64], Option<&Controller>)>,
    ) -> Result<Vec<f64>> {
        let n = set.dim();
        Ok(match &self.source {
            DisturbanceSource::Zero => vec![0.0; n],
            DisturbanceSource::Uniform { .. } => sample_uniform(set, &mut self.rng)?,
            DisturbanceSource::RandomVertex { .. } => {
                self.verts[self.rng.random_range(0..self.verts.len())].clone()
            }
            DisturbanceSource::Sequence { values } => {
                let v = values
                    .get(t % values.len().max(1))
                    .cloned()
                    .unwrap_or_else(|| vec![0.0; n]);
                if v.len() != n {
                    return Err(shape("disturbance sequence entry", n, v.len()));
                }
                v
            }
            DisturbanceSource::Adversary => match against {
                Some((nominal, Some(ctrl))) => adversary(ctrl, nominal, &self.verts),
                _ => self.verts[t % self.verts.len().max(1)].clone(),
            },
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::plant::{ClosedLoop, FnPolicy};
    use stmpc_geometry::AxisBox;

    fn grid() -> LtiSystem {
        crate::thesis::grid_generator(0.1).unwrap()
    }

    /// Through the loop, the linear plant is `x⁺ = A x + B u + w` computed by hand.
    #[test]
    fn the_linear_plant_through_the_loop_is_a_x_plus_b_u_plus_w() {
        let sys = grid();
        let (a, b) = (sys.a(), sys.b());
        let ws = vec![vec![0.05, -0.02], vec![-0.01, 0.03], vec![0.0, 0.04]];
        let source = DisturbanceSource::Sequence { values: ws.clone() };
        let mut plant = LinearPlant::new(&sys, &[30.0, -2.0])
            .unwrap()
            .with_disturbance(&source)
            .unwrap();
        let mut law = FnPolicy(|y: &[f64]| Ok::<_, EngineError>(vec![-0.01 * y[0] - 0.5 * y[1]]));
        let run = ClosedLoop::new(6).run(&mut plant, &mut law).unwrap();
        let mut x = vec![30.0, -2.0];
        for t in 0..6 {
            let u = -0.01 * x[0] - 0.5 * x[1];
            let w = &ws[t % 3];
            x = (0..2)
                .map(|i| a[(i, 0)] * x[0] + a[(i, 1)] * x[1] + b[(i, 0)] * u + w[i])
                .collect();
            assert_eq!(run.u[t], vec![u]);
            for (got, want) in run.x[t + 1].iter().zip(&x) {
                assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0));
            }
        }
        assert_eq!(plant.disturbances().len(), 6);
        assert_eq!(plant.disturbances()[4], ws[1]);
        assert_eq!(plant.sampling_time(), sys.sampling_time());
    }

    #[test]
    fn noise_is_added_to_the_measurement_only() {
        let sys = grid();
        let noise = MeasurementNoise {
            set: Disturbance::Box(AxisBox::symmetric(&[0.5, 0.5]).unwrap()),
            source: DisturbanceSource::Sequence {
                values: vec![vec![0.5, -0.5]],
            },
        };
        let mut plant = LinearPlant::new(&sys, &[1.0, 2.0])
            .unwrap()
            .with_noise(&noise)
            .unwrap();
        assert_eq!(plant.measure().unwrap(), vec![1.5, 1.5]);
        assert_eq!(plant.state(), &[1.0, 2.0]);
    }

    #[test]
    fn shapes_are_checked() {
        let sys = grid();
        assert!(LinearPlant::new(&sys, &[1.0]).is_err());
        let mut plant = LinearPlant::new(&sys, &[1.0, 2.0]).unwrap();
        assert!(plant.step(&[0.0, 1.0]).is_err());
        let w3 = Disturbance::Box(AxisBox::symmetric(&[0.1; 3]).unwrap());
        assert!(LinearPlant::new(&sys, &[1.0, 2.0])
            .unwrap()
            .with_disturbance_in(&w3, &DisturbanceSource::Zero)
            .is_err());
        let bad = DisturbanceSource::Sequence {
            values: vec![vec![0.1]],
        };
        let mut plant = LinearPlant::new(&sys, &[1.0, 2.0])
            .unwrap()
            .with_disturbance(&bad)
            .unwrap();
        assert!(plant.step(&[0.0]).is_err());
    }

    /// Without a controller the adversary cycles through the vertices (`simulate` plays
    /// it against the simulated controller: engine/tests/it/guarantees.rs).
    #[test]
    fn the_adversary_needs_a_controller_to_play_against() {
        let sys = grid();
        let verts = sys.disturbance().vertices().unwrap();
        let mut plant = LinearPlant::new(&sys, &[0.0, 0.0])
            .unwrap()
            .with_disturbance(&DisturbanceSource::Adversary)
            .unwrap();
        for _ in 0..verts.len() {
            plant.step(&[0.0]).unwrap();
        }
        assert_eq!(plant.disturbances(), &verts[..]);
    }
}
