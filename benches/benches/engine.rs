//! Engine hot paths. Run: `cargo bench -p stmpc-benches --bench engine`.

#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stmpc_benches::seed::*;
use stmpc_engine::family::{FamilySettings, PreMethod};
use stmpc_engine::lqr::lqr;
use stmpc_engine::qp::QpBackend;
use stmpc_engine::terminal::{mrpi_outer, MrpiSettings};

fn families(c: &mut Criterion) {
    let mut g = c.benchmark_group("family");
    g.sample_size(20);
    let grid = grid_system(0.1);
    let (_, t0) = terminal(&grid, &faer::Mat::identity(2, 2));
    g.bench_function("grid_N219_planar", |b| {
        b.iter(|| family(&grid, black_box(&t0), &FamilySettings::fixed(219)))
    });
    let lifted = FamilySettings {
        method: PreMethod::Lifted,
        ..FamilySettings::fixed(219)
    };
    g.bench_function("grid_N219_lifted_baseline", |b| {
        b.iter(|| family(&grid, black_box(&t0), &lifted))
    });
    let veh = vehicle_system();
    let (_, vt0) = terminal(&veh, &vehicle_q());
    let s = waypoint_step_settings(&vt0, 2.56);
    g.bench_function("vehicle1_eq60_product", |b| {
        b.iter(|| family(&veh, black_box(&vt0), &s))
    });
    let sl = FamilySettings {
        method: PreMethod::Lifted,
        ..s.clone()
    };
    g.bench_function("vehicle1_eq60_general_4d", |b| {
        b.iter(|| family(&veh, black_box(&vt0), &sl))
    });
    g.finish();
}

fn one_step_200(c: &mut Criterion) {
    // one 2-D one-step controllable-set step on a 200-facet input (the geometry target)
    let mut g = c.benchmark_group("pre_step_2d_200facets");
    let grid = grid_system(0.1);
    let t = stmpc_benches::polygon(200, 9).scaled(0.5).unwrap();
    let tol = stmpc_geometry::Tolerance::DEFAULT;
    for (name, m) in [
        ("planar", PreMethod::Planar),
        ("lifted_baseline", PreMethod::Lifted),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| stmpc_engine::family::one_step(&grid, black_box(&t), m, &tol).unwrap())
        });
    }
    // the step alone, as inside a family: the stepper's set-up (A⁻¹, −BU, the rows of X)
    // is done once, outside the loop
    let stepper = stmpc_engine::family::PlanarPre::new(&grid, &tol).unwrap();
    g.bench_function("planar_prepared", |b| {
        b.iter(|| stepper.step_polygon(black_box(&t)).unwrap())
    });
    g.finish();
}

fn terminal_sets(c: &mut Criterion) {
    let mut g = c.benchmark_group("mrpi");
    for (name, sys, q) in [
        ("grid", grid_system(0.1), faer::Mat::identity(2, 2)),
        ("vehicle1", vehicle_system(), vehicle_q()),
    ] {
        let l = lqr(sys.a(), sys.b(), &q, &faer::Mat::identity(sys.m(), sys.m())).unwrap();
        let ak = sys.a() + sys.b() * &l.k;
        g.bench_function(name, |b| {
            b.iter(|| {
                mrpi_outer(black_box(&ak), sys.disturbance(), &MrpiSettings::default()).unwrap()
            })
        });
    }
    g.finish();
}

fn online(c: &mut Criterion) {
    let mut g = c.benchmark_group("online_step");
    let grid = grid_system(0.1);
    let (k, t0) = terminal(&grid, &faer::Mat::identity(2, 2));
    let fam = family(&grid, &t0, &FamilySettings::fixed(219));
    let veh = vehicle_system();
    let (vk, vt0) = terminal(&veh, &vehicle_q());
    let vfam = family(&veh, &vt0, &waypoint_step_settings(&vt0, 2.56));
    for (name, sys, k, fam) in [
        ("grid_m1", &grid, &k, fam),
        ("vehicle1_m2", &veh, &vk, vfam),
    ] {
        let states =
            stmpc_engine::simulate::sample_states(fam.sets.last().unwrap(), 1024, 1).unwrap();
        for backend in [QpBackend::Dense, QpBackend::Clarabel] {
            let ctrl = controller(sys, k, fam.clone()).with_backend(backend);
            let mut i = 0;
            g.bench_function(format!("{name}_{backend:?}"), |b| {
                b.iter(|| {
                    i = (i + 1) % states.len();
                    ctrl.step(black_box(&states[i])).unwrap()
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, families, one_step_200, terminal_sets, online);
criterion_main!(benches);
