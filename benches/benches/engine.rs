//! Engine hot paths. Run: `cargo bench -p stmpc-benches --bench engine`.

#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stmpc_benches::thesis::*;
use stmpc_engine::design::{Design, TerminalSpec};
use stmpc_engine::family::{FamilySettings, PreMethod};
use stmpc_engine::lqr::lqr;
use stmpc_engine::qp::QpBackend;
use stmpc_engine::terminal::{mrpi_outer, MrpiSettings};
use stmpc_plants::benchmarks;

fn families(c: &mut Criterion) {
    let mut g = c.benchmark_group("family");
    g.sample_size(20);
    let grid = grid_system(0.1);
    let p = prepared(&grid, &faer::Mat::identity(2, 2));
    g.bench_function("grid_N219_planar", |b| {
        b.iter(|| family(black_box(&p), &FamilySettings::fixed(219)))
    });
    // the same family by the planar path's reference kernel (the general polygon
    // operations), the baseline of the fused kernels
    let reference = FamilySettings {
        planar_reference: true,
        ..FamilySettings::fixed(219)
    };
    g.bench_function("grid_N219_planar_reference", |b| {
        b.iter(|| family(black_box(&p), &reference))
    });
    let lifted = FamilySettings {
        method: PreMethod::Lifted,
        ..FamilySettings::fixed(219)
    };
    g.bench_function("grid_N219_lifted_baseline", |b| {
        b.iter(|| family(black_box(&p), &lifted))
    });
    let veh = vehicle_system();
    let vp = prepared(&veh, &vehicle_q());
    let s = waypoint_step_settings(&vp.terminal.set, 2.56);
    g.bench_function("vehicle1_eq60_product", |b| {
        b.iter(|| family(black_box(&vp), &s))
    });
    let sl = FamilySettings {
        method: PreMethod::Lifted,
        ..s.clone()
    };
    g.bench_function("vehicle1_eq60_general_4d", |b| {
        b.iter(|| family(black_box(&vp), &sl))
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
    let mut stepper = stmpc_engine::family::PlanarPre::new(&grid, &tol).unwrap();
    g.bench_function("planar_prepared_reference", |b| {
        b.iter(|| stepper.step_polygon_reference(black_box(&t)).unwrap())
    });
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
                mrpi_outer(
                    black_box(&ak),
                    sys.disturbance(),
                    &MrpiSettings::default(),
                    &stmpc_geometry::Deadline::NONE,
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

fn online(c: &mut Criterion) {
    let mut g = c.benchmark_group("online_step");
    let grid = grid_system(0.1);
    let ctrl = controller(
        &prepared(&grid, &faer::Mat::identity(2, 2)),
        &FamilySettings::fixed(219),
    );
    let vp = prepared(&vehicle_system(), &vehicle_q());
    let vctrl = controller(&vp, &waypoint_step_settings(&vp.terminal.set, 2.56));
    for (name, designed) in [("grid_m1", ctrl), ("vehicle1_m2", vctrl)] {
        let states =
            stmpc_engine::simulate::sample_states(designed.family().sets.last().unwrap(), 1024, 1)
                .unwrap();
        for backend in [QpBackend::Dense, QpBackend::Clarabel] {
            let ctrl = designed.clone().with_backend(backend);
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

/// A benchmark system's design up to `T⁰` (LQR `Q = I`, `R = I`, `TerminalSpec::auto()`),
/// as `stmpc scale dimension` prepares it.
fn nd_prepared(sys: &stmpc_engine::LtiSystem) -> stmpc_engine::design::Prepared {
    let (n, m) = (sys.n(), sys.m());
    Design::new(sys.clone())
        .lqr(faer::Mat::identity(n, n), faer::Mat::identity(m, m))
        .terminal(TerminalSpec::auto())
        .prepare()
        .unwrap()
}

/// Issue 13's family targets: `chain3`, 50 exact steps (≤ 1 s); `generator4`, 30 steps
/// or until it converges (≤ 2 s), both on the Minkowski path from the automatic `T⁰`.
fn nd_families(c: &mut Criterion) {
    let mut g = c.benchmark_group("nd_family");
    g.sample_size(10);
    for (b, steps) in [
        (benchmarks::chain3().unwrap(), 50),
        (benchmarks::generator4().unwrap(), 30),
    ] {
        let p = nd_prepared(&b.sys);
        let s = FamilySettings {
            method: PreMethod::Minkowski,
            facet_cap: b.facet_cap,
            ..FamilySettings::fixed(steps)
        };
        let p = p.with_family(s);
        let once = p.compute_family().unwrap();
        eprintln!("{}: N = {} ({:?})", b.name, once.last_index(), once.status);
        g.bench_function(format!("{}_N{steps}_minkowski", b.name), |bch| {
            bch.iter(|| black_box(&p).compute_family().unwrap())
        });
    }
    g.finish();
}

/// Issue 13's online target: `Controller::step` with ~2,000-facet sets at `n = 6`,
/// `m = 3` (`quad6`'s exact `T¹`, built once in setup), at fixed pseudo-random states of
/// `T¹ \ T⁰` (a QP) and of `T⁰` (the terminal law); and the index search alone. The
/// same for quad6's 15-set family under a 2,000-facet budget (not nested: a scan).
fn online_nd(c: &mut Criterion) {
    let b = benchmarks::quad6().unwrap();
    let (n, m) = (b.sys.n(), b.sys.m());
    let design = |family: FamilySettings| {
        Design::new(b.sys.clone())
            .lqr(faer::Mat::identity(n, n), faer::Mat::identity(m, m))
            .terminal(TerminalSpec::auto())
            .family(family)
            .build()
            .unwrap()
            .controller
    };
    let ctrl = design(FamilySettings {
        method: PreMethod::Minkowski,
        ..FamilySettings::fixed(1)
    });
    let fam = ctrl.family();
    eprintln!(
        "quad6: T⁰ {} facets, T¹ {} facets ({:?})",
        fam.sets[0].n_rows(),
        fam.sets[fam.last_index()].n_rows(),
        fam.status
    );
    let drawn =
        stmpc_engine::simulate::sample_states(&fam.sets[fam.last_index()], 4096, 7).unwrap();
    let (outer, inner): (Vec<_>, Vec<_>) = drawn
        .into_iter()
        .partition(|x| ctrl.membership_index(x) == Some(1));
    let inner = if inner.is_empty() {
        stmpc_engine::simulate::sample_states(&fam.sets[0], 256, 8).unwrap()
    } else {
        inner
    };
    eprintln!(
        "quad6: {} states in T¹ \\ T⁰, {} in T⁰",
        outer.len(),
        inner.len()
    );
    let mut g = c.benchmark_group("online_nd");
    for (name, states) in [("quad6_T1_minus_T0", &outer), ("quad6_in_T0", &inner)] {
        let mut i = 0;
        g.bench_function(format!("{name}_step"), |bch| {
            bch.iter(|| {
                i = (i + 1) % states.len();
                ctrl.step(black_box(&states[i])).unwrap()
            })
        });
        let mut i = 0;
        g.bench_function(format!("{name}_index"), |bch| {
            bch.iter(|| {
                i = (i + 1) % states.len();
                ctrl.membership_index(black_box(&states[i]))
            })
        });
    }
    // quad6's family under a 2,000-facet budget (free inner sets, not nested: the index
    // scans the 16 sets in order), at uniform states of each set in turn
    let free = design(FamilySettings {
        facet_budget: Some(2000),
        ..FamilySettings::fixed(15)
    });
    let fam = free.family();
    eprintln!(
        "quad6 under 2,000 facets: N = {} ({:?}), nested {}, facets {:?}",
        fam.last_index(),
        fam.status,
        fam.nested,
        fam.sets.iter().map(|s| s.n_rows()).collect::<Vec<_>>()
    );
    let states: Vec<Vec<f64>> = (1..=fam.last_index())
        .flat_map(|l| stmpc_engine::simulate::sample_states(&fam.sets[l], 64, l as u64).unwrap())
        .collect();
    let mut i = 0;
    g.bench_function("quad6_budget2000_family_step", |bch| {
        bch.iter(|| {
            i = (i + 1) % states.len();
            free.step(black_box(&states[i])).unwrap()
        })
    });
    let mut i = 0;
    g.bench_function("quad6_budget2000_family_index", |bch| {
        bch.iter(|| {
            i = (i + 1) % states.len();
            free.membership_index(black_box(&states[i]))
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    families,
    one_step_200,
    terminal_sets,
    online,
    nd_families,
    online_nd
);
criterion_main!(benches);
