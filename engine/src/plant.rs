//! The closed loop: a [`Plant`] driven by a [`Policy`], one sampling period at a time.
//!
//! Every period `t` the loop measures `y(t)` ([`Plant::measure`]), asks the policy for
//! `u(t)` ([`Policy::decide`]), and advances the plant over `T_s` with `u(t)` held
//! ([`Plant::step`]). The same loop drives the linear model `x⁺ = Ax + Bu + w`
//! ([`crate::simulate::LinearPlant`]), the nonlinear power network of `stmpc-plants` and
//! the vehicles of a fleet (`stmpc-graph`); the policy is an ST-MPC [`Controller`], any
//! law written as a closure ([`FnPolicy`]), or a struct of the caller's (several unit
//! controllers with their compensation, say).
//!
//! The run ends after the requested steps ([`RunStatus::Completed`]), or earlier when
//! the state stops being finite ([`RunStatus::Diverged`]) or leaves the stop set
//! ([`ClosedLoop::stop_outside`], [`RunStatus::LeftSet`]): these are outcomes, reported
//! with the run, not errors.
//!
//! ## Entry points
//! * [`Plant`] and [`Policy`], the two capabilities; [`FnPolicy`] for closures.
//! * [`ClosedLoop::run`] → [`Run`]; [`advance`] for one period (a fleet steps every
//!   vehicle with it).

use crate::controller::{Controller, Mode};
use crate::EngineError;
use stmpc_geometry::{HPolytope, Tolerance};

/// What a closed-loop simulation needs of a physical system: its state, its response
/// to an input held over one sampling period, and what a controller can measure.
///
/// ```
/// use stmpc_engine::plant::{ClosedLoop, FnPolicy, Plant, RunStatus};
/// /// x⁺ = x/2 + u.
/// struct Halving(Vec<f64>);
/// impl Plant for Halving {
///     type Error = stmpc_engine::EngineError;
///     fn state(&self) -> &[f64] {
///         &self.0
///     }
///     fn step(&mut self, u: &[f64]) -> Result<(), Self::Error> {
///         self.0[0] = 0.5 * self.0[0] + u[0];
///         Ok(())
///     }
/// }
/// let mut law = FnPolicy(|y: &[f64]| Ok::<_, stmpc_engine::EngineError>(vec![-0.25 * y[0]]));
/// let run = ClosedLoop::new(2).run(&mut Halving(vec![8.0]), &mut law).unwrap();
/// assert_eq!(run.x, vec![vec![8.0], vec![2.0], vec![0.5]]);
/// assert_eq!(run.status, RunStatus::Completed);
/// ```
pub trait Plant {
    /// Why a measurement or a step failed (shapes, invalid inputs).
    type Error;

    /// The state `x(t)`.
    fn state(&self) -> &[f64];

    /// Advances the plant over one sampling period `T_s` with the input `u` held.
    ///
    /// # Errors
    /// An input the plant cannot take (wrong length, …), or a failure of the plant's
    /// own disturbance model.
    fn step(&mut self, u: &[f64]) -> Result<(), Self::Error>;

    /// `y(t)`, what the controller receives (default: the state itself).
    ///
    /// # Errors
    /// A failure of the plant's sensor model.
    fn measure(&mut self) -> Result<Vec<f64>, Self::Error> {
        Ok(self.state().to_vec())
    }

    /// The sampling period `T_s` in seconds, when the plant knows it.
    fn sampling_time(&self) -> Option<f64> {
        None
    }
}

/// A control law `y(t) ↦ u(t)`, with what the loop should record of each decision.
pub trait Policy {
    /// Recorded per decision besides `u` (the ST-MPC controller: `l(t)` and the mode).
    type Record;
    /// Why a decision failed.
    type Error;

    /// The input for the measurement `y`, and the record of the decision.
    ///
    /// # Errors
    /// The law's own failures (an ST-MPC controller refuses a state outside its domain
    /// of attraction unless told otherwise).
    fn decide(&mut self, y: &[f64]) -> Result<(Vec<f64>, Self::Record), Self::Error>;
}

impl Policy for &Controller {
    type Record = (usize, Mode);
    type Error = EngineError;

    /// [`Controller::step`]; records `(l(t), mode)`.
    fn decide(&mut self, y: &[f64]) -> Result<(Vec<f64>, (usize, Mode)), EngineError> {
        let d = self.step(y)?;
        Ok((d.u, (d.index, d.mode)))
    }
}

impl Policy for Controller {
    type Record = (usize, Mode);
    type Error = EngineError;

    /// As for `&Controller`.
    fn decide(&mut self, y: &[f64]) -> Result<(Vec<f64>, (usize, Mode)), EngineError> {
        (&*self).decide(y)
    }
}

/// A law written as a closure `y ↦ u` (records nothing): the competitors of the studies.
#[derive(Debug, Clone, Copy)]
pub struct FnPolicy<F>(pub F);

impl<F, E> Policy for FnPolicy<F>
where
    F: FnMut(&[f64]) -> Result<Vec<f64>, E>,
{
    type Record = ();
    type Error = E;

    fn decide(&mut self, y: &[f64]) -> Result<(Vec<f64>, ()), E> {
        Ok(((self.0)(y)?, ()))
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunStatus {
    /// Every requested step ran.
    Completed,
    /// `x(step)` has an entry that is NaN or infinite; the run stopped there.
    Diverged {
        /// The step whose state is not finite.
        step: usize,
    },
    /// `x(step)` lies outside the stop set ([`ClosedLoop::stop_outside`]).
    LeftSet {
        /// The step whose state left the set.
        step: usize,
        /// `maxᵢ (aᵢ·x − bᵢ)`, the distance outside the set.
        violation: f64,
    },
}

/// One recorded run: `x(0), …, x(T)` and, per decision `t < T`, `y(t)`, `u(t)` and the
/// policy's record; `T` is the requested number of steps unless the run stopped early
/// (then `x(T)` is the offending state).
#[derive(Debug, Clone, PartialEq)]
pub struct Run<R> {
    /// The measurements the policy acted on.
    pub y: Vec<Vec<f64>>,
    /// The states, `x(0)` first.
    pub x: Vec<Vec<f64>>,
    /// The inputs.
    pub u: Vec<Vec<f64>>,
    /// The policy's records.
    pub records: Vec<R>,
    /// How the run ended.
    pub status: RunStatus,
}

/// One period's measurement, input and record ([`advance`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Tick<R> {
    /// `y(t)`.
    pub y: Vec<f64>,
    /// `u(t)`.
    pub u: Vec<f64>,
    /// The policy's record.
    pub record: R,
}

/// One sampling period of the closed loop: `y = measure()`, `(u, r) = decide(y)`,
/// `step(u)`.
///
/// # Errors
/// The plant's or the policy's.
pub fn advance<P, C>(plant: &mut P, policy: &mut C) -> Result<Tick<C::Record>, C::Error>
where
    P: Plant + ?Sized,
    C: Policy + ?Sized,
    C::Error: From<P::Error>,
{
    let y = plant.measure()?;
    let (u, record) = policy.decide(&y)?;
    plant.step(&u)?;
    Ok(Tick { y, u, record })
}

/// Settings of a closed-loop run: how many periods, and where to stop early.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop {
    /// Sampling periods to simulate.
    pub steps: usize,
    /// Stop as soon as the state leaves this set (default: never), with the tolerance
    /// of membership.
    pub stop_outside: Option<(HPolytope, Tolerance)>,
}

impl ClosedLoop {
    /// `steps` periods, stopping early only on a state that is not finite.
    pub fn new(steps: usize) -> Self {
        ClosedLoop {
            steps,
            stop_outside: None,
        }
    }

    /// Also stop when the state leaves `set` (`maxᵢ(aᵢ·x − bᵢ) > tol.distance(σ)`):
    /// a constraint the run must not violate, reported as [`RunStatus::LeftSet`].
    pub fn stop_outside(mut self, set: HPolytope, tol: Tolerance) -> Self {
        self.stop_outside = Some((set, tol));
        self
    }

    /// Why `x` ends the run at `step`, if it does.
    fn stop_at(&self, step: usize, x: &[f64]) -> Option<RunStatus> {
        if !x.iter().all(|v| v.is_finite()) {
            return Some(RunStatus::Diverged { step });
        }
        let (set, tol) = self.stop_outside.as_ref()?;
        (!set.contains_tol(x, tol)).then(|| RunStatus::LeftSet {
            step,
            violation: set.max_violation(x),
        })
    }

    /// Runs the loop from the plant's current state ([`advance`] per period) and
    /// records it; `x(0)` is checked before the first decision.
    ///
    /// # Errors
    /// The plant's or the policy's errors, or a stop set whose dimension is not the
    /// state's ([`EngineError::Shape`]).
    pub fn run<P, C>(&self, plant: &mut P, policy: &mut C) -> Result<Run<C::Record>, C::Error>
    where
        P: Plant + ?Sized,
        C: Policy + ?Sized,
        C::Error: From<P::Error> + From<EngineError>,
    {
        let x0 = plant.state().to_vec();
        if let Some((set, _)) = &self.stop_outside {
            if set.dim() != x0.len() {
                return Err(EngineError::Shape {
                    what: "stop set of the closed loop",
                    expected_rows: x0.len(),
                    expected_cols: 1,
                    rows: set.dim(),
                    cols: 1,
                }
                .into());
            }
        }
        let mut run = Run {
            y: Vec::with_capacity(self.steps),
            x: Vec::with_capacity(self.steps + 1),
            u: Vec::with_capacity(self.steps),
            records: Vec::with_capacity(self.steps),
            status: self.stop_at(0, &x0).unwrap_or(RunStatus::Completed),
        };
        run.x.push(x0);
        if run.status != RunStatus::Completed {
            return Ok(run);
        }
        for t in 0..self.steps {
            let tick = advance(plant, policy)?;
            let x = plant.state().to_vec();
            let stop = self.stop_at(t + 1, &x);
            run.y.push(tick.y);
            run.u.push(tick.u);
            run.records.push(tick.record);
            run.x.push(x);
            if let Some(status) = stop {
                run.status = status;
                break;
            }
        }
        Ok(run)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// `x⁺ = 2x + u` (unstable), exact measurement.
    struct Doubling(Vec<f64>);

    impl Plant for Doubling {
        type Error = EngineError;
        fn state(&self) -> &[f64] {
            &self.0
        }
        fn step(&mut self, u: &[f64]) -> Result<(), EngineError> {
            self.0[0] = 2.0 * self.0[0] + u[0];
            Ok(())
        }
    }

    fn open_loop() -> FnPolicy<impl FnMut(&[f64]) -> Result<Vec<f64>, EngineError>> {
        FnPolicy(|_: &[f64]| Ok(vec![0.0]))
    }

    #[test]
    fn the_loop_records_states_inputs_and_measurements() {
        let mut calls = Vec::new();
        let mut law = FnPolicy(|y: &[f64]| {
            calls.push(y[0]);
            Ok::<_, EngineError>(vec![-y[0]])
        });
        let run = ClosedLoop::new(3)
            .run(&mut Doubling(vec![1.0]), &mut law)
            .unwrap();
        // u = −x: x⁺ = x
        assert_eq!(run.x, vec![vec![1.0]; 4]);
        assert_eq!(run.u, vec![vec![-1.0]; 3]);
        assert_eq!(run.y, vec![vec![1.0]; 3]);
        assert_eq!(run.records.len(), 3);
        assert_eq!(run.status, RunStatus::Completed);
        assert_eq!(calls, vec![1.0; 3]);
    }

    #[test]
    fn the_loop_stops_and_reports_a_violated_constraint() {
        let set = HPolytope::from_box(&[-10.0], &[10.0]).unwrap();
        let run = ClosedLoop::new(100)
            .stop_outside(set, Tolerance::DEFAULT)
            .run(&mut Doubling(vec![1.0]), &mut open_loop())
            .unwrap();
        // 1, 2, 4, 8, 16: x(4) = 16 leaves [−10, 10] by 6
        assert_eq!(
            run.status,
            RunStatus::LeftSet {
                step: 4,
                violation: 6.0
            }
        );
        assert_eq!(run.x.len(), 5);
        assert_eq!(run.u.len(), 4);
        assert_eq!(run.x[4], vec![16.0]);
    }

    #[test]
    fn a_state_that_is_not_finite_ends_the_run() {
        let run = ClosedLoop::new(5000)
            .run(&mut Doubling(vec![1.0]), &mut open_loop())
            .unwrap();
        // 2^1024 overflows
        assert_eq!(run.status, RunStatus::Diverged { step: 1024 });
        assert!(run.x[1024][0].is_infinite());
        let run = ClosedLoop::new(5)
            .run(&mut Doubling(vec![f64::NAN]), &mut open_loop())
            .unwrap();
        assert_eq!(run.status, RunStatus::Diverged { step: 0 });
        assert!(run.u.is_empty());
    }

    #[test]
    fn errors_of_the_policy_and_a_mismatched_stop_set_are_errors() {
        let mut failing = FnPolicy(|_: &[f64]| {
            Err::<Vec<f64>, _>(EngineError::Shape {
                what: "test",
                expected_rows: 1,
                expected_cols: 1,
                rows: 0,
                cols: 0,
            })
        });
        assert!(ClosedLoop::new(2)
            .run(&mut Doubling(vec![1.0]), &mut failing)
            .is_err());
        let set = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
        let e = ClosedLoop::new(2)
            .stop_outside(set, Tolerance::DEFAULT)
            .run(&mut Doubling(vec![0.0]), &mut open_loop())
            .unwrap_err();
        assert!(matches!(e, EngineError::Shape { rows: 2, .. }), "{e}");
    }
}
