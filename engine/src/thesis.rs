//! The thesis's two systems, as the tests, benches and studies use them.
//!
//! * [`grid_generator`]: the bus-39 unit of section 3.3 (H = 500 s on 100 MVA,
//!   M = 2H/ω_s, ω_s = 2π·60, damping with e^{−(D/M)T_s} = 0.997), ZOH at T_s = 0.2 s,
//!   X = {|δ| ≤ 200, |ω| ≤ 60}, |u| ≤ 6, |d| ≤ scale·(0.5, 0.6).
//! * [`double_integrator`]: the vehicles of section 4.4 (T_s = 0.1 s), with |p| ≤ 100 and
//!   |v| ≤ 30 around the waypoint (the thesis gives no state constraints).
//!
//! Both systems carry their sampling time ([`LtiSystem::sampling_time`]).

use crate::disturbance::Disturbance;
use crate::{LtiSystem, Result};
use faer::Mat;
use stmpc_geometry::{AxisBox, HPolytope};

/// The grid generator's sampling time `T_s = 0.2 s` (section 3.3).
pub const GRID_SAMPLING_TIME: f64 = 0.2;

/// The vehicles' sampling time `T_s = 0.1 s` (section 4.4).
pub const VEHICLE_SAMPLING_TIME: f64 = 0.1;

/// `(A_c, B_c)` of the grid generator.
pub fn grid_continuous() -> (Mat<f64>, Mat<f64>) {
    let ws = 2.0 * std::f64::consts::PI * 60.0;
    let m = 2.0 * 500.0 / ws;
    let d_over_m = -(0.997f64).ln() / GRID_SAMPLING_TIME;
    (
        faer::mat![[0.0, 1.0], [0.0, -d_over_m]],
        faer::mat![[0.0], [1.0 / m]],
    )
}

/// The grid generator with disturbance bounds `scale·(0.5, 0.6)` (the default scenario
/// uses `scale = 0.1`; `scale = 1` is the thesis-literal, infeasible one).
///
/// # Errors
/// Only for a non-finite or negative `scale`.
pub fn grid_generator(scale: f64) -> Result<LtiSystem> {
    let (ac, bc) = grid_continuous();
    LtiSystem::from_continuous(
        &ac,
        &bc,
        GRID_SAMPLING_TIME,
        HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0])?,
        HPolytope::from_box(&[-6.0], &[6.0])?,
        Disturbance::Box(AxisBox::symmetric(&[0.5 * scale, 0.6 * scale])?),
    )
}

/// A vehicle of section 4.4 with input bounds `|u| ≤ u_max` and `|dᵢ| ≤ d_max`.
///
/// # Errors
/// For invalid bounds.
pub fn double_integrator(u_max: [f64; 2], d_max: f64) -> Result<LtiSystem> {
    let a = faer::mat![
        [1.0, 0.0, 0.1, 0.0],
        [0.0, 1.0, 0.0, 0.1],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0]
    ];
    let b = faer::mat![[0.005, 0.0], [0.0, 0.005], [0.1, 0.0], [0.0, 0.1]];
    LtiSystem::new(
        a,
        b,
        HPolytope::from_box(&[-100.0, -100.0, -30.0, -30.0], &[100.0, 100.0, 30.0, 30.0])?,
        HPolytope::from_box(&[-u_max[0], -u_max[1]], &u_max)?,
        Disturbance::Box(AxisBox::symmetric(&[d_max; 4])?),
    )?
    .with_sampling_time(VEHICLE_SAMPLING_TIME)
}

/// The LQR weights of the thesis's vehicle gain `K⁰ = [−27.3037, −7.6377]` per axis with
/// `R = I`: `Q = diag(2000, 2000, 10, 10)`, which gives `K⁰ = [−27.30370, −7.63773]`
/// (the simplest weights reproducing the printed digits,
/// [`crate::inverse_lqr::reproducing_weights`]).
pub fn vehicle_q() -> Mat<f64> {
    Mat::from_fn(4, 4, |i, j| match (i == j, i < 2) {
        (true, true) => 2000.0,
        (true, false) => 10.0,
        _ => 0.0,
    })
}
