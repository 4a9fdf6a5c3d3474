#![allow(missing_docs, clippy::unwrap_used)]
//! Seed systems shared by the engine tests.
#![allow(dead_code)]

use faer::Mat;
use stmpc_engine::controller::{Controller, Cost};
use stmpc_engine::design::Design as Builder;
use stmpc_engine::family::{Family, FamilySettings};
use stmpc_engine::terminal::TerminalSet;
use stmpc_engine::LtiSystem;
use stmpc_geometry::HPolytope;

#[allow(unused_imports)]
pub use stmpc_engine::seed::{grid_continuous, vehicle_q};

pub fn grid_system(scale_d: f64) -> LtiSystem {
    stmpc_engine::seed::grid_generator(scale_d).unwrap()
}

pub struct Design {
    pub sys: LtiSystem,
    pub k: Mat<f64>,
    pub t0: TerminalSet,
    pub family: Family,
}

/// LQR, `T⁰` (checked inside `region` and X, `K·T⁰ ⊆ U`) and the family, through
/// [`stmpc_engine::design::Design`].
pub fn design(
    sys: LtiSystem,
    q: Mat<f64>,
    r: Mat<f64>,
    region: &HPolytope,
    settings: &FamilySettings,
) -> Design {
    let d = Builder::new(sys.clone())
        .lqr(q, r)
        .require(region.clone())
        .family(settings.clone())
        .build()
        .unwrap();
    Design {
        sys,
        k: d.gain,
        t0: d.terminal,
        family: d.controller.family().clone(),
    }
}

pub fn grid_design() -> Design {
    let sys = grid_system(0.1);
    let xi = HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap();
    design(
        sys,
        Mat::identity(2, 2),
        Mat::identity(1, 1),
        &xi,
        &FamilySettings::fixed(219),
    )
}

pub fn controller(d: &Design, cost: Cost) -> Controller {
    Controller::new(
        d.sys.clone(),
        d.family.clone(),
        d.k.clone(),
        vec![0.0; d.sys.n()],
        vec![0.0; d.sys.m()],
        cost,
    )
    .unwrap()
}

pub fn vehicle_system(u_max: [f64; 2], d_max: f64) -> LtiSystem {
    stmpc_engine::seed::double_integrator(u_max, d_max).unwrap()
}

/// Vehicle 1 of section 4.4 with 20 sets.
pub fn vehicle_design() -> Design {
    design(
        vehicle_system([20.0, 15.0], 0.07),
        vehicle_q(),
        Mat::identity(2, 2),
        &HPolytope::universe(4).unwrap(),
        &FamilySettings::fixed(20),
    )
}

/// Added to every seed of the closed-loop suites: `STMPC_TEST_SEED=n cargo test` reruns
/// them on other initial states and disturbance realisations (default 0).
pub fn salt() -> u64 {
    std::env::var("STMPC_TEST_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}
