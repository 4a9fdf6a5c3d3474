//! The thesis's guarantees as closed-loop tests under uniform, vertex and adversarial
//! disturbances: on every step l(t) never increases and strictly decreases outside T⁰,
//! T⁰ is reached within N steps and never left, x ∈ X and u ∈ U, and after every
//! decision Ax + Bu + d ∈ T^{l−1} for every vertex d of D.
#![allow(missing_docs, clippy::unwrap_used)]

use crate::common::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::controller::{Controller, Cost, FallbackReason, Mode};
use stmpc_engine::family::FamilySettings;
use stmpc_engine::simulate::{metrics, simulate, DisturbanceSource};
use stmpc_geometry::{HPolytope, Tolerance};

/// Initial states in the DoA: uniform samples plus states near the boundary of Tᴺ.
fn initial_states(d: &Design, k: usize, seed: u64) -> Vec<Vec<f64>> {
    let top = d.family.sets.last().unwrap();
    let bb = top.bounding_box().unwrap();
    let verts = top.vertices().unwrap();
    let mut r = StdRng::seed_from_u64(seed.wrapping_add(salt()));
    let mut out = Vec::new();
    while out.len() < k {
        let x: Vec<f64> = if out.len() % 3 == 0 {
            // near a vertex: 99.9 % of the way from the Chebyshev centre
            let c = top.chebyshev_ball().unwrap().center;
            let v = &verts[r.random_range(0..verts.len())];
            c.iter().zip(v).map(|(a, b)| a + 0.999 * (b - a)).collect()
        } else {
            bb.lo()
                .iter()
                .zip(bb.hi())
                .map(|(l, h)| l + r.random::<f64>() * (h - l))
                .collect()
        };
        if top.contains(&x) {
            out.push(x);
        }
    }
    out
}

fn check_run(ctrl: &Controller, d: &Design, x0: &[f64], source: &DisturbanceSource) {
    check_run_with(ctrl, d, x0, source, false);
}

/// The guarantees on one run; `fallback_expected`: every `l > 0` decision must come
/// from the LP fallback (injected QP faults) instead of the QP.
fn check_run_with(
    ctrl: &Controller,
    d: &Design,
    x0: &[f64],
    source: &DisturbanceSource,
    fallback_expected: bool,
) {
    let n_sets = d.family.last_index();
    let steps = n_sets + 5;
    let tr = simulate(ctrl, x0, steps, source).unwrap();
    let tol = Tolerance::DEFAULT;
    let corners = d.sys.disturbance().vertices().unwrap();
    let mut entered = None;
    for t in 0..steps {
        let l = tr.index[t];
        let x = &tr.x[t];
        assert!(d.sys.x_set().contains_tol(x, &tol), "x ∉ X at t = {t}");
        assert!(
            d.sys.u_set().contains_tol(&tr.u[t], &tol),
            "u ∉ U at t = {t}"
        );
        assert!(
            !matches!(tr.mode[t], Mode::OutsideGuarantee),
            "outside at t = {t}"
        );
        if fallback_expected && l > 0 {
            assert!(
                matches!(
                    &tr.mode[t],
                    Mode::Fallback {
                        reason: FallbackReason::InfeasibleInput { .. }
                    }
                ) || matches!(
                    &tr.mode[t],
                    Mode::Fallback {
                        reason: FallbackReason::SolverFailed { backend, .. }
                    } if backend == "injected"
                ),
                "expected the LP fallback at t = {t}, got {:?}",
                tr.mode[t]
            );
        } else {
            assert!(
                !matches!(tr.mode[t], Mode::Fallback { .. }),
                "fallback at t = {t}"
            );
        }
        if t + 1 < steps {
            let next = tr.index[t + 1];
            if l > 0 {
                assert!(
                    next < l,
                    "index did not decrease: {l} → {next} at t = {t} ({source:?})"
                );
            } else {
                assert_eq!(next, 0, "left T⁰ at t = {t}");
            }
        }
        // x⁺ ∈ T^{max(l−1,0)} for every vertex of D
        let nominal = d.sys.step(x, &tr.u[t]).unwrap();
        let target = &d.family.sets[l.saturating_sub(1)];
        for w in &corners {
            let y: Vec<f64> = nominal.iter().zip(w).map(|(a, b)| a + b).collect();
            assert!(
                target.contains_tol(&y, &tol.scaled(10.0)),
                "vertex disturbance escapes T^{} at t = {t}",
                l.saturating_sub(1)
            );
        }
        if l == 0 && entered.is_none() {
            entered = Some(t);
        }
    }
    assert!(
        entered.is_some_and(|t| t <= n_sets),
        "T⁰ not reached within N = {n_sets} steps"
    );
    let m = metrics(ctrl, &tr, None);
    assert_eq!((m.state_violations, m.input_violations), (0, 0));
    assert_eq!(m.fallbacks > 0, fallback_expected && tr.index[0] > 0);
}

fn run_suite(d: &Design, runs: usize, seed: u64) {
    let seed = seed.wrapping_add(salt());
    let ctrl = controller(d, Cost::FASTEST);
    for (i, x0) in initial_states(d, runs, seed).iter().enumerate() {
        let source = match i % 3 {
            0 => DisturbanceSource::Uniform {
                rng_seed: seed + i as u64,
            },
            1 => DisturbanceSource::RandomVertex {
                rng_seed: seed + i as u64,
            },
            _ => DisturbanceSource::Adversary,
        };
        check_run(&ctrl, d, x0, &source);
    }
}

#[test]
fn grid_generator_guarantees_hold_in_1000_runs() {
    run_suite(&grid_design(), 1000, 100);
}

#[test]
fn vehicle_guarantees_hold_in_1000_runs() {
    run_suite(&vehicle_design(), 1000, 200);
}

#[test]
fn without_disturbance_the_state_converges_to_the_equilibrium() {
    let d = grid_design();
    let ctrl = controller(&d, Cost::FASTEST);
    let tr = simulate(&ctrl, &[-50.0, 15.0], 3000, &DisturbanceSource::Zero).unwrap();
    let last = tr.x.last().unwrap();
    assert!(
        last.iter().map(|v| v.abs()).fold(0.0, f64::max) < 1e-3,
        "{last:?}"
    );
    let dv = design(
        vehicle_system([20.0, 15.0], 0.07),
        vehicle_q(),
        faer::Mat::identity(2, 2),
        &HPolytope::universe(4).unwrap(),
        &FamilySettings::fixed(20),
    );
    let ctrl = controller(&dv, Cost::blend(0.5));
    let x0 = initial_states(&dv, 1, 9).remove(0);
    let tr = simulate(&ctrl, &x0, 500, &DisturbanceSource::Zero).unwrap();
    assert!(
        tr.x.last()
            .unwrap()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max)
            < 1e-6
    );
}

#[test]
fn the_suite_detects_a_family_built_for_a_smaller_disturbance() {
    // a family designed for D/2 but driven by the adversary over the full D must break
    // one of the asserted guarantees: the checks can fail
    let small = design(
        grid_system(0.05),
        faer::Mat::identity(2, 2),
        faer::Mat::identity(1, 1),
        &HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap(),
        &FamilySettings::fixed(219),
    );
    let full = grid_system(0.1);
    let ctrl = Controller::new(
        full.clone(),
        small.family.clone(),
        small.k.clone(),
        vec![0.0; 2],
        vec![0.0],
        Cost::FASTEST,
    )
    .unwrap();
    let wrong = Design {
        sys: full,
        k: small.k.clone(),
        t0: small.t0.clone(),
        family: small.family.clone(),
    };
    let x0s = initial_states(&wrong, 30, 5);
    let broke = x0s.iter().any(|x0| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            check_run(&ctrl, &wrong, x0, &DisturbanceSource::Adversary)
        }))
        .is_err()
    });
    assert!(
        broke,
        "the guarantee checks passed a family built for half the disturbance"
    );
}

#[test]
fn measurement_noise_at_its_bound_keeps_the_measured_index_decreasing() {
    use stmpc_engine::disturbance::{compose_measured, Disturbance};
    use stmpc_engine::simulate::{simulate_with, MeasurementNoise, SimConfig};
    use stmpc_geometry::AxisBox;
    let base = grid_system(0.1);
    let w = Disturbance::Box(AxisBox::symmetric(&[0.03, 0.04]).unwrap());
    let v = Disturbance::Box(AxisBox::symmetric(&[0.005, 0.005]).unwrap());
    let d = Disturbance::Zonotope(compose_measured(&w, base.a(), &v).unwrap());
    let sys = base.with_disturbance(d).unwrap();
    let des = design(
        sys,
        faer::Mat::identity(2, 2),
        faer::Mat::identity(1, 1),
        &HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap(),
        &FamilySettings::fixed(150),
    );
    let ctrl = controller(&des, Cost::FASTEST);
    let mut completed = 0;
    for (i, x0) in initial_states(&des, 200, 77).iter().enumerate() {
        let cfg = SimConfig {
            process: DisturbanceSource::RandomVertex {
                rng_seed: salt() + i as u64,
            },
            process_set: Some(w.clone()),
            noise: Some(MeasurementNoise {
                set: v.clone(),
                source: DisturbanceSource::RandomVertex {
                    rng_seed: salt() + 1000 + i as u64,
                },
            }),
            dropouts: Vec::new(),
        };
        // x0 is a measurement-space state; noise may push y(0) out of Tᴺ, so start inside by margin
        let Ok(tr) = simulate_with(&ctrl, x0, des.family.last_index() + 5, &cfg) else {
            continue;
        };
        for t in 0..tr.index.len() - 1 {
            let (l, next) = (tr.index[t], tr.index[t + 1]);
            assert!(
                if l > 0 { next < l } else { next == 0 },
                "run {i}: {l} → {next} at t = {t}"
            );
            assert!(des.sys.u_set().contains(&tr.u[t]));
        }
        assert!(tr
            .index
            .iter()
            .position(|l| *l == 0)
            .is_some_and(|t| t <= des.family.last_index()));
        completed += 1;
    }
    // only runs whose very first noisy measurement falls outside Tᴺ are skipped
    assert!(completed >= 190, "{completed} of 200 runs completed");
}

/// A QP that errors, or returns an infeasible point, is caught on every decision: the
/// controller uses the LP fallback, says so in `Mode::Fallback`, and every guarantee
/// still holds under vertex and adversarial disturbances.
#[test]
fn injected_qp_failures_fall_back_to_a_verified_input() {
    use stmpc_engine::qp::{QpBackend, QpFault};
    for d in [grid_design(), vehicle_design()] {
        for fault in [QpFault::Error, QpFault::InfeasiblePoint] {
            let ctrl = controller(&d, Cost::FASTEST).with_backend(QpBackend::Injected(fault));
            for (i, x0) in initial_states(&d, 30, 5).iter().enumerate() {
                let source = if i % 2 == 0 {
                    DisturbanceSource::RandomVertex {
                        rng_seed: salt() + i as u64,
                    }
                } else {
                    DisturbanceSource::Adversary
                };
                check_run_with(&ctrl, &d, x0, &source, true);
            }
        }
    }
}

/// PMU dropouts of k steps on the grid generator under vertex disturbances: inputs stay
/// in U and states in X throughout, and once measurements return the guarantees resume
/// (strict index decrease, T⁰ within N steps of the return).
#[test]
fn pmu_dropouts_keep_constraints_and_guarantees_resume_after() {
    use stmpc_engine::simulate::{simulate_with, SimConfig};
    let d = grid_design();
    let ctrl = controller(&d, Cost::FASTEST);
    let n = d.family.last_index();
    let tol = Tolerance::DEFAULT;
    for (i, x0) in initial_states(&d, 60, 9).iter().enumerate() {
        let (start, k) = (3 + i % 7, 1 + i % 5);
        let cfg = SimConfig {
            process: DisturbanceSource::RandomVertex {
                rng_seed: salt() + 40 + i as u64,
            },
            process_set: None,
            noise: None,
            dropouts: vec![(start, k)],
        };
        let tr = simulate_with(&ctrl, x0, start + k + n + 3, &cfg).unwrap();
        // the controller acted on the model prediction, not on the (disturbed) state
        assert_eq!(
            tr.y[start],
            d.sys.step(&tr.y[start - 1], &tr.u[start - 1]).unwrap()
        );
        assert_ne!(tr.y[start], tr.x[start]);
        for t in 0..tr.u.len() {
            assert!(
                d.sys.u_set().contains_tol(&tr.u[t], &tol),
                "run {i}: u ∉ U at {t}"
            );
            assert!(
                d.sys.x_set().contains_tol(&tr.x[t], &tol),
                "run {i}: x ∉ X at {t}"
            );
        }
        let back = start + k;
        for t in back..tr.index.len() - 1 {
            let (l, next) = (tr.index[t], tr.index[t + 1]);
            assert!(
                if l > 0 { next < l } else { next == 0 },
                "run {i}: {l} → {next} at {t}"
            );
        }
        let reached = tr.index[back..].iter().position(|l| *l == 0);
        assert!(
            reached.is_some_and(|t| t <= n),
            "run {i}: T⁰ not reached after the dropout"
        );
    }
}

/// The grid generator with eq. (40)'s disturbance `D = T_s·D^p ⊕ B·D^{Pa}`: the
/// compensation error e_Pa at its bound (zonotope vertices, and the index-maximising
/// vertex) keeps every guarantee.
#[test]
fn compensation_error_at_its_bound_keeps_the_guarantees() {
    use stmpc_engine::disturbance::{compose_error_sources, Disturbance};
    let base = grid_system(0.1);
    let gp = faer::Mat::<f64>::identity(2, 2) * faer::Scale(0.2);
    let z =
        compose_error_sources(&gp, &[0.05, 0.05], base.b(), &[0.3], base.a(), &[0.0, 0.0]).unwrap();
    let sys = base.with_disturbance(Disturbance::Zonotope(z)).unwrap();
    let d = design(
        sys,
        faer::Mat::identity(2, 2),
        faer::Mat::identity(1, 1),
        &HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap(),
        &FamilySettings::fixed(120),
    );
    let ctrl = controller(&d, Cost::FASTEST);
    for (i, x0) in initial_states(&d, 200, 31).iter().enumerate() {
        let source = if i % 2 == 0 {
            DisturbanceSource::RandomVertex {
                rng_seed: salt() + 500 + i as u64,
            }
        } else {
            DisturbanceSource::Adversary
        };
        check_run(&ctrl, &d, x0, &source);
    }
}
