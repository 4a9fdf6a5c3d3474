#![allow(missing_docs, clippy::unwrap_used)]
//! Seed systems shared by the engine tests.
#![allow(dead_code)]

use faer::Mat;
use stmpc_engine::controller::{Controller, Cost};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{controllable_family, Family, FamilySettings};
use stmpc_engine::lqr::lqr;
use stmpc_engine::terminal::{check_requirements, mrpi_outer, MrpiSettings, TerminalSet};
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope};

/// The seed's single generator (bus 39: H = 500 s on 100 MVA, e^{−(D/M)T_s} = 0.997).
pub fn grid_continuous() -> (Mat<f64>, Mat<f64>) {
    let ws = 2.0 * std::f64::consts::PI * 60.0;
    let m = 2.0 * 500.0 / ws;
    let ts = 0.2;
    let d_over_m = -(0.997f64).ln() / ts;
    (
        faer::mat![[0.0, 1.0], [0.0, -d_over_m]],
        faer::mat![[0.0], [1.0 / m]],
    )
}

pub fn grid_system(scale_d: f64) -> LtiSystem {
    let (ac, bc) = grid_continuous();
    let (a, b) = LtiSystem::discretize(&ac, &bc, 0.2).unwrap();
    LtiSystem::new(
        a,
        b,
        HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0]).unwrap(),
        HPolytope::from_box(&[-6.0], &[6.0]).unwrap(),
        Disturbance::Box(AxisBox::symmetric(&[0.5 * scale_d, 0.6 * scale_d]).unwrap()),
    )
    .unwrap()
}

pub struct Design {
    pub sys: LtiSystem,
    pub k: Mat<f64>,
    pub t0: TerminalSet,
    pub family: Family,
}

pub fn design(
    sys: LtiSystem,
    q: Mat<f64>,
    r: Mat<f64>,
    region: &HPolytope,
    settings: &FamilySettings,
) -> Design {
    let l = lqr(sys.a(), sys.b(), &q, &r).unwrap();
    let ak = sys.a() + sys.b() * &l.k;
    let t0 = mrpi_outer(&ak, sys.disturbance(), &MrpiSettings::default()).unwrap();
    let n = sys.n();
    let m = sys.m();
    check_requirements(
        &t0.set,
        &vec![0.0; n],
        region,
        "Ξ",
        &l.k,
        &vec![0.0; m],
        sys.u_set(),
    )
    .unwrap();
    let family = controllable_family(&sys, &t0.set, settings, &mut |_| true).unwrap();
    Design {
        sys,
        k: l.k,
        t0,
        family,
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

/// The seed's vehicle 1: double integrator, T_s = 0.1, |u| ≤ (20, 15), |dᵢ| ≤ 0.07.
/// The seed gives no state constraints; positions |p| ≤ 100 and velocities |v| ≤ 30.
pub fn vehicle_system(u_max: [f64; 2], d_max: f64) -> LtiSystem {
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
        HPolytope::from_box(&[-100.0, -100.0, -30.0, -30.0], &[100.0, 100.0, 30.0, 30.0]).unwrap(),
        HPolytope::from_box(&[-u_max[0], -u_max[1]], &u_max).unwrap(),
        Disturbance::Box(AxisBox::symmetric(&[d_max; 4]).unwrap()),
    )
    .unwrap()
}

/// Weights reproducing the seed's K⁰ per axis as closely as diagonal weights allow
/// (`lqr::fit_diagonal_weights`): Q = diag(1914.3, 1914.3, 0, 0), R = I.
pub fn vehicle_q() -> Mat<f64> {
    Mat::from_fn(4, 4, |i, j| if i == j && i < 2 { 1914.2977 } else { 0.0 })
}
