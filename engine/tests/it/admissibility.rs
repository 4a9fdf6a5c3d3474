//! Issue 11, the smaller items on the engine side: the stabilisability message matches
//! its test, `A = 0` has a terminal set and a family, an equilibrium outside `X` is
//! refused up front, a non-nested family is an error status, and on-line inputs lie in
//! `U` exactly.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use stmpc_engine::certify::certify;
use stmpc_engine::controller::{Cost, Mode};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{controllable_family, FamilySettings, FamilyStatus};
use stmpc_engine::lqr::{check_stabilizable, lqr};
use stmpc_engine::progress::NoProgress;
use stmpc_engine::qp::QpBackend;
use stmpc_engine::terminal::{mrpi_outer, MrpiSettings};
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::ops::containment::containment_margin;
use stmpc_geometry::Deadline;
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

#[test]
fn huge_sampling_time_reports_the_relative_rank_test_it_performs() {
    let (ac, bc) = grid_continuous();
    let (a, b) = LtiSystem::discretize(&ac, &bc, 1e10).unwrap();
    let e = check_stabilizable(&a, &b).unwrap_err();
    let EngineError::NotStabilizable {
        sigma_min,
        threshold,
        scale,
        ..
    } = &e
    else {
        panic!("{e}")
    };
    // σ_min ≈ 1 is far from zero; it fails only relative to the size of B (≈ 2.5e11)
    assert!((sigma_min - 1.0).abs() < 1e-6, "{sigma_min}");
    assert!(*threshold > *sigma_min && (*threshold - 1e-10 * scale).abs() < 1e-12 * scale);
    let msg = e.to_string();
    assert!(
        msg.contains("below the threshold 1e-10·max(1, max|A|, max|B|)") && msg.contains("T_s"),
        "{msg}"
    );
    // at the thesis's T_s the same model passes
    let (a, b) = LtiSystem::discretize(&ac, &bc, 0.2).unwrap();
    assert!(check_stabilizable(&a, &b).is_ok());
}

/// `x⁺ = u + d` in 2-D (`A = 0`): `T⁰ = D` is RPI for `u = 0`; the terminal set and the
/// family exist and certify.
#[test]
fn zero_state_matrix_has_a_terminal_set_and_a_certified_family() {
    let sys = LtiSystem::new(
        faer::Mat::zeros(2, 2),
        faer::mat![[1.0, 0.0], [0.0, 1.0]],
        HPolytope::from_box(&[-5.0, -5.0], &[5.0, 5.0]).unwrap(),
        HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap(),
        Disturbance::Box(AxisBox::symmetric(&[0.1, 0.2]).unwrap()),
    )
    .unwrap();
    let l = lqr(
        sys.a(),
        sys.b(),
        &faer::Mat::identity(2, 2),
        &faer::Mat::identity(2, 2),
    )
    .unwrap();
    let ak = sys.a() + sys.b() * &l.k;
    let t0 = mrpi_outer(
        &ak,
        sys.disturbance(),
        &MrpiSettings::default(),
        &Deadline::NONE,
    )
    .unwrap();
    // T⁰ = D / (1 − α_target) ⊇ D, and T⁰ ⊖ D has an interior
    let d = sys.disturbance().to_hpolytope().unwrap();
    assert!(containment_margin(&d, &t0.set, &Deadline::NONE).unwrap() < -1e-3);
    let eroded = t0.set.pontryagin_difference(sys.disturbance()).unwrap();
    assert!(eroded.chebyshev_ball().unwrap().radius > 1e-3);
    let fam =
        controllable_family(&sys, &t0.set, &FamilySettings::fixed(10), &mut NoProgress).unwrap();
    assert!(
        matches!(fam.status, FamilyStatus::Converged | FamilyStatus::ReachedN),
        "{:?}",
        fam.status
    );
    assert!(fam.last_index() >= 1 && fam.nested);
    // T¹ = X: every state reaches T̃⁰ in one step
    assert!(containment_margin(sys.x_set(), &fam.sets[1], &Deadline::NONE).unwrap() <= 1e-9);
    let c = certify(
        &sys,
        &fam,
        &l.k,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &Tolerance::DEFAULT,
    )
    .unwrap();
    assert!(c.certified, "{:#?}", c.failures);
}

#[test]
fn equilibrium_outside_x_or_u_is_refused_naming_the_set_and_margin() {
    let sys = grid_system(0.1)
        .with_state_constraints(HPolytope::from_box(&[10.0, -60.0], &[200.0, 60.0]).unwrap())
        .unwrap();
    let e = sys
        .check_equilibrium(&[0.0, 0.0], &[0.0], &Tolerance::DEFAULT)
        .unwrap_err();
    match &e {
        EngineError::EquilibriumNotAdmissible { set, margin, .. } => {
            assert_eq!(*set, "X");
            assert!((margin - 10.0).abs() < 1e-9, "{margin}");
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("X"), "{e}");
    let grid = grid_system(0.1);
    assert!(grid
        .check_equilibrium(&[0.0, 0.0], &[0.0], &Tolerance::DEFAULT)
        .is_ok());
    let e = grid
        .check_equilibrium(&[0.0, 0.0], &[7.0], &Tolerance::DEFAULT)
        .unwrap_err();
    assert!(
        matches!(e, EngineError::EquilibriumNotAdmissible { set: "U", .. }),
        "{e}"
    );
    // x = 0 with u = 0.5 is not a steady state of the grid model
    let e = grid
        .check_equilibrium(&[0.0, 0.0], &[0.5], &Tolerance::DEFAULT)
        .unwrap_err();
    assert!(
        matches!(
            e,
            EngineError::EquilibriumNotAdmissible {
                set: "the dynamics",
                ..
            }
        ),
        "{e}"
    );
}

/// A start set that is not control invariant (`T⁰ = X`): `T¹ ⊉ T⁰`, so the recursion stops
/// at once with the error status, never "converged".
#[test]
fn a_family_that_is_not_nested_is_an_error_status() {
    let sys = grid_system(0.1);
    let fam = controllable_family(
        &sys,
        sys.x_set(),
        &FamilySettings::fixed(50),
        &mut NoProgress,
    )
    .unwrap();
    match fam.status {
        FamilyStatus::NotNested { index, margin } => {
            assert_eq!(index, 1);
            assert!(margin > 1e-3, "{margin}");
        }
        ref other => panic!("{other:?}"),
    }
    assert_eq!(fam.last_index(), 1);
    let k = faer::Mat::zeros(1, 2);
    let c = certify(&sys, &fam, &k, &[0.0, 0.0], &[0.0], &Tolerance::DEFAULT).unwrap();
    assert!(!c.certified);
    assert!(c.failures.iter().any(
        |f| f.check == stmpc_engine::certify::Check::Status && f.message.contains("not nested")
    ));
}

/// QP decisions at the vertices of every `Tˡ` (where the constraints are tightest) give
/// inputs in `U` exactly, with both QP backends, and report the projection's size.
#[test]
fn inputs_at_set_vertices_lie_in_u_exactly() {
    let d = grid_design();
    for backend in [QpBackend::Dense, QpBackend::Clarabel] {
        let ctrl = controller(&d, Cost::FASTEST).with_backend(backend);
        let mut decisions = 0;
        for l in (1..d.family.sets.len()).step_by(7) {
            for v in d.family.sets[l].vertices().unwrap() {
                let dec = ctrl.step(&v).unwrap();
                decisions += 1;
                assert!(
                    d.sys.u_set().max_violation(&dec.u) <= 0.0,
                    "T^{l}, vertex {v:?}: u = {:?}",
                    dec.u
                );
                assert!(dec.u_projection <= 1e-7, "{}", dec.u_projection);
                if dec.index > 0 {
                    assert!(matches!(dec.mode, Mode::Qp | Mode::Fallback { .. }));
                }
                ctrl.audit(&v, &dec).unwrap();
            }
        }
        assert!(decisions > 1000, "{decisions}");
    }
}
