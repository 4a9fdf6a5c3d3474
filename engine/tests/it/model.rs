//! System model, ZOH discretisation, LQR and terminal sets, checked independently.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use faer::Mat;
use stmpc_engine::disturbance::{compose_error_sources, Disturbance};
use stmpc_engine::lqr::{check_stabilizable, lqr};
use stmpc_engine::terminal::{
    check_requirements, max_rpi, mrpi_outer, MrpiSettings, TerminalMethod,
};
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::{AxisBox, HPolytope, Support, Tolerance};

const TOL: Tolerance = Tolerance::DEFAULT;

#[test]
fn bus39_unit_discretises_to_the_seed_matrices() {
    let (ac, bc) = grid_continuous();
    let (a, b) = LtiSystem::discretize(&ac, &bc, 0.2).unwrap();
    // A = [[1, 0.200], [0, 0.997]] to the printed digits
    assert_eq!(format!("{:.3}", a[(0, 1)]), "0.200");
    assert_eq!(format!("{:.3}", a[(1, 1)]), "0.997");
    assert_eq!((a[(0, 0)], a[(1, 0)]), (1.0, 0.0));
    // B = [0.00753, 0.0753] (the thesis prints [0.0075, 0.0755])
    assert_eq!(format!("{:.5}", b[(0, 0)]), "0.00753");
    assert_eq!(format!("{:.4}", b[(1, 0)]), "0.0753");
    // closed form of the ZOH integral for ẋ = [[0, 1], [0, −a]] x + [0, 1/M] u
    let alpha = -ac[(1, 1)];
    let inv_m = bc[(1, 0)];
    let b2 = inv_m * (1.0 - (-alpha * 0.2f64).exp()) / alpha;
    let b1 = inv_m * (0.2 - (1.0 - (-alpha * 0.2f64).exp()) / alpha) / alpha;
    assert!((b[(1, 0)] - b2).abs() < 1e-15 && (b[(0, 0)] - b1).abs() < 1e-15);
}

#[test]
fn lqr_satisfies_the_riccati_equation_and_rejects_bad_weights() {
    let sys = grid_system(0.1);
    let (a, b) = (sys.a(), sys.b());
    let l = lqr(a, b, &Mat::identity(2, 2), &Mat::identity(1, 1)).unwrap();
    // K = −(R + BᵀPB)⁻¹BᵀPA, checked by brute force: the Riccati map fixes P
    let p = &l.p;
    let s = (b.transpose() * p * b)[(0, 0)] + 1.0;
    let pa = b.transpose() * p * a;
    for j in 0..2 {
        assert!((l.k[(0, j)] + pa[(0, j)] / s).abs() < 1e-9);
    }
    let q_bad = faer::mat![[1.0, 0.0], [0.0, -1.0]];
    assert!(matches!(
        lqr(a, b, &q_bad, &Mat::identity(1, 1)),
        Err(EngineError::QNotPsd { .. })
    ));
    let q_asym = faer::mat![[1.0, 0.5], [0.0, 1.0]];
    assert!(matches!(
        lqr(a, b, &q_asym, &Mat::identity(1, 1)),
        Err(EngineError::QNotPsd { .. })
    ));
    assert!(matches!(
        lqr(a, b, &Mat::identity(2, 2), &faer::mat![[0.0]]),
        Err(EngineError::RNotPd { .. })
    ));
    assert!(matches!(
        lqr(a, b, &Mat::identity(2, 2), &faer::mat![[-1.0]]),
        Err(EngineError::RNotPd { .. })
    ));
    // an unstable mode that B cannot reach
    let a_un = faer::mat![[1.2, 0.0], [0.0, 0.5]];
    let b_un = faer::mat![[0.0], [1.0]];
    let e = check_stabilizable(&a_un, &b_un).unwrap_err();
    assert!(matches!(e, EngineError::NotStabilizable { .. }), "{e}");
    assert!(e.to_string().contains("1.2"));
    assert!(matches!(
        lqr(&a_un, &b_un, &Mat::identity(2, 2), &Mat::identity(1, 1)),
        Err(EngineError::NotStabilizable { .. })
    ));
    // stabilisable although not controllable (the uncontrollable mode is stable)
    assert!(check_stabilizable(&faer::mat![[0.5, 0.0], [0.0, 1.2]], &b_un).is_ok());
}

#[test]
fn mrpi_is_robust_positively_invariant_by_vertices() {
    for (sys, q) in [
        (grid_system(0.1), Mat::<f64>::identity(2, 2)),
        (vehicle_system([20.0, 15.0], 0.07), vehicle_q()),
    ] {
        let n = sys.n();
        let l = lqr(sys.a(), sys.b(), &q, &Mat::identity(sys.m(), sys.m())).unwrap();
        let ak = sys.a() + sys.b() * &l.k;
        let t = mrpi_outer(
            &ak,
            sys.disturbance(),
            &MrpiSettings::default(),
            &stmpc_geometry::Deadline::NONE,
        )
        .unwrap();
        let TerminalMethod::MrpiOuter { alpha, .. } = t.method else {
            panic!()
        };
        assert!(alpha <= 0.1);
        // independent check: every vertex v of T⁰ and corner w of D has A_K v + w ∈ T⁰
        let corners = sys.disturbance().vertices().unwrap();
        for v in t.set.vertices().unwrap() {
            let y: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| ak[(i, j)] * v[j]).sum())
                .collect();
            for w in &corners {
                let z: Vec<f64> = y.iter().zip(w).map(|(a, b)| a + b).collect();
                assert!(t.set.max_violation(&z) <= 1e-9, "n = {n}");
            }
        }
    }
}

#[test]
fn mrpi_epsilon_criterion_sums_powers_zero_to_s_minus_one() {
    // scalar x⁺ = a x + d, |d| ≤ 1: F_s = [−Σ_{i<s} aⁱ, Σ_{i<s} aⁱ], α°(s) = aˢ, M(s) = Σ_{i<s} aⁱ
    let a = 0.5;
    let ak = faer::mat![[a]];
    let d = Disturbance::Box(AxisBox::symmetric(&[1.0]).unwrap());
    let eps = 0.01;
    let t = mrpi_outer(
        &ak,
        &d,
        &MrpiSettings {
            epsilon: Some(eps),
            ..Default::default()
        },
        &stmpc_geometry::Deadline::NONE,
    )
    .unwrap();
    let TerminalMethod::MrpiOuter { alpha, s, m_s, .. } = t.method else {
        panic!()
    };
    // first s with aˢ ≤ ε/(ε + Σ_{i<s} aⁱ)
    let expected = (1..60)
        .find(|&s| a.powi(s as i32) <= eps / (eps + (0..s).map(|i| a.powi(i as i32)).sum::<f64>()))
        .unwrap();
    assert_eq!(s, expected);
    assert!((m_s - (0..s).map(|i| a.powi(i as i32)).sum::<f64>()).abs() < 1e-12);
    assert!((alpha - a.powi(s as i32)).abs() < 1e-12);
    // the approximation is within ε of the true mRPI [−2, 2]
    let hi = t.set.support_value(&[1.0]).unwrap();
    assert!(hi >= 2.0 - 1e-12 && hi <= 2.0 + eps + 1e-12, "{hi}");
}

#[test]
fn requirement_violations_are_measured() {
    let sys = grid_system(0.1);
    let l = lqr(sys.a(), sys.b(), &Mat::identity(2, 2), &Mat::identity(1, 1)).unwrap();
    let ak = sys.a() + sys.b() * &l.k;
    let t = mrpi_outer(
        &ak,
        sys.disturbance(),
        &MrpiSettings::default(),
        &stmpc_geometry::Deadline::NONE,
    )
    .unwrap();
    let tight = HPolytope::from_box(&[-200.0, -0.01], &[200.0, 0.01]).unwrap();
    match check_requirements(
        &t.set,
        &[0.0, 0.0],
        &tight,
        "Ξ",
        &l.k,
        &[0.0],
        sys.u_set(),
        &TOL,
    ) {
        Err(EngineError::RequirementViolated {
            inner: "T⁰",
            outer: "Ξ",
            violation,
            ..
        }) => assert!(violation > 0.1),
        other => panic!("{other:?}"),
    }
    let tiny_u = HPolytope::from_box(&[-1e-3], &[1e-3]).unwrap();
    assert!(matches!(
        check_requirements(
            &t.set,
            &[0.0, 0.0],
            sys.x_set(),
            "X",
            &l.k,
            &[0.0],
            &tiny_u,
            &TOL
        ),
        Err(EngineError::RequirementViolated {
            inner: "K·T⁰",
            outer: "U",
            ..
        })
    ));
}

#[test]
fn max_rpi_is_invariant_and_detects_infeasibility() {
    let sys = grid_system(0.1);
    let l = lqr(sys.a(), sys.b(), &Mat::identity(2, 2), &Mat::identity(1, 1)).unwrap();
    let ak = sys.a() + sys.b() * &l.k;
    let xi = HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap();
    let t = max_rpi(
        &ak,
        &l.k,
        sys.u_set(),
        &xi,
        sys.disturbance(),
        500,
        &TOL,
        &stmpc_geometry::Deadline::NONE,
    )
    .unwrap();
    let corners = sys.disturbance().vertices().unwrap();
    for v in t.set.vertices().unwrap() {
        let y = [
            ak[(0, 0)] * v[0] + ak[(0, 1)] * v[1],
            ak[(1, 0)] * v[0] + ak[(1, 1)] * v[1],
        ];
        for w in &corners {
            assert!(t.set.max_violation(&[y[0] + w[0], y[1] + w[1]]) <= 1e-8);
        }
    }
    // the thesis's printed bounds (ten times larger) admit no invariant set in Ξ
    let seed = grid_system(1.0);
    assert!(matches!(
        max_rpi(
            &ak,
            &l.k,
            seed.u_set(),
            &xi,
            seed.disturbance(),
            500,
            &TOL,
            &stmpc_geometry::Deadline::NONE
        ),
        Err(EngineError::NoInvariantSet { .. })
    ));
}

#[test]
fn error_source_composition_is_the_exact_minkowski_sum() {
    let sys = grid_system(0.1);
    let gp = Mat::<f64>::identity(2, 2) * faer::Scale(0.2);
    let z =
        compose_error_sources(&gp, &[0.1, 0.2], sys.b(), &[0.3], sys.a(), &[0.05, 0.01]).unwrap();
    // h_D(d) = h_{GpDp}(d) + h_{BDpa}(d) + h_{ADm}(d)
    for d in [[1.0f64, 0.0], [0.3, -0.7], [-1.0, 2.0]] {
        let h1 = 0.2 * (0.1 * d[0].abs() + 0.2 * d[1].abs());
        let bd = sys.b()[(0, 0)] * d[0] + sys.b()[(1, 0)] * d[1];
        let h2 = 0.3 * bd.abs();
        let atd = [
            sys.a()[(0, 0)] * d[0] + sys.a()[(1, 0)] * d[1],
            sys.a()[(0, 1)] * d[0] + sys.a()[(1, 1)] * d[1],
        ];
        let h3 = 0.05 * atd[0].abs() + 0.01 * atd[1].abs();
        assert!((z.support_value(&d).unwrap() - (h1 + h2 + h3)).abs() < 1e-14);
    }
}

#[test]
fn bad_systems_are_refused_with_typed_errors() {
    let x = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
    let u = HPolytope::from_box(&[-1.0], &[1.0]).unwrap();
    let d = Disturbance::Box(AxisBox::symmetric(&[0.1, 0.1]).unwrap());
    let a = faer::mat![[1.0, 0.1], [0.0, 1.0]];
    let b = faer::mat![[0.0], [0.1]];
    assert!(matches!(
        LtiSystem::new(
            faer::mat![[1.0, 0.0]],
            b.clone(),
            x.clone(),
            u.clone(),
            d.clone()
        ),
        Err(EngineError::Shape { what: "A", .. })
    ));
    assert!(matches!(
        LtiSystem::new(
            a.clone(),
            faer::mat![[1.0]],
            x.clone(),
            u.clone(),
            d.clone()
        ),
        Err(EngineError::Shape { what: "B", .. })
    ));
    assert!(matches!(
        LtiSystem::new(
            faer::mat![[f64::NAN, 0.0], [0.0, 1.0]],
            b.clone(),
            x.clone(),
            u.clone(),
            d.clone()
        ),
        Err(EngineError::NonFinite { what: "A", .. })
    ));
    let empty_u = HPolytope::from_halfspaces(&[vec![1.0], vec![-1.0]], &[-1.0, 0.0]).unwrap();
    let e = LtiSystem::new(a.clone(), b.clone(), x.clone(), empty_u, d.clone()).unwrap_err();
    assert_eq!(e.to_string(), "U is empty");
    let half = HPolytope::from_halfspaces(&[vec![1.0, 0.0]], &[1.0]).unwrap();
    assert!(
        LtiSystem::new(a.clone(), b.clone(), half, u.clone(), d.clone())
            .unwrap_err()
            .to_string()
            .contains("X is unbounded")
    );
    let off = Disturbance::Box(AxisBox::new(&[0.1, 0.1], &[0.2, 0.2]).unwrap());
    assert!(matches!(
        LtiSystem::new(a.clone(), b.clone(), x.clone(), u.clone(), off),
        Err(EngineError::InvalidSetting { .. })
    ));
    assert!(matches!(
        LtiSystem::discretize(&a, &b, 0.0),
        Err(EngineError::InvalidSetting { what: "T_s", .. })
    ));
    assert!(matches!(
        LtiSystem::discretize(&a, &b, f64::NAN),
        Err(EngineError::InvalidSetting { .. })
    ));
}

#[test]
fn equilibria_of_the_double_integrator() {
    let sys = vehicle_system([20.0, 15.0], 0.07);
    let c = faer::mat![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
    let (x, u) = sys.equilibrium(&c, &[3.0, -4.0]).unwrap();
    for (a, b) in x.iter().zip([3.0, -4.0, 0.0, 0.0]) {
        assert!((a - b).abs() < 1e-9);
    }
    assert!(u.iter().all(|v| v.abs() < 1e-9));
    // a velocity target cannot be an equilibrium of the double integrator
    let cv = faer::mat![[0.0, 0.0, 1.0, 0.0]];
    assert!(matches!(
        sys.equilibrium(&cv, &[1.0]),
        Err(EngineError::NoEquilibrium { .. })
    ));
}

#[test]
fn the_seed_literal_grid_disturbance_is_refused_up_front_in_words() {
    use stmpc_engine::terminal::check_rci_necessary;
    let xi = HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap();
    let seed = grid_system(1.0);
    let e = check_rci_necessary(
        seed.a(),
        seed.b(),
        seed.u_set(),
        seed.disturbance(),
        &xi,
        &TOL,
    )
    .unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, EngineError::NoInvariantSet { .. }));
    // the numbers: worst ω disturbance 0.6, pull-down available 6·0.0753 ≈ 0.452
    assert!(
        text.contains("0.600000") && text.contains("0.4517"),
        "{text}"
    );
    // the default scenario (bounds × 0.1) passes, and so does the bound the message names
    let ok = grid_system(0.1);
    check_rci_necessary(ok.a(), ok.b(), ok.u_set(), ok.disturbance(), &xi, &TOL).unwrap();
    let edge = grid_system(0.454 / 0.6);
    assert!(check_rci_necessary(
        edge.a(),
        edge.b(),
        edge.u_set(),
        edge.disturbance(),
        &xi,
        &TOL
    )
    .is_ok());
}

// the weights behind the thesis's K⁰: tests/it/inverse_lqr.rs
