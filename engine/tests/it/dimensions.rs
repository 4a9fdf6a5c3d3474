//! No public entry point panics on arguments of the wrong dimension or on a time budget
//! the clock cannot hold: each is driven with them here and must return an error (or,
//! for a budget too large for the clock, run as without one).
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use stmpc_engine::certify::certify;
use stmpc_engine::controller::Controller;
use stmpc_engine::design::{Design, Designed, TerminalSpec};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{controllable_family, FamilySettings, FamilyStatus};
use stmpc_engine::progress::NoProgress;
use stmpc_engine::simulate::{simulate, DisturbanceSource};
use stmpc_engine::terminal::check_rci_necessary;
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

fn double_integrator() -> LtiSystem {
    LtiSystem::new(
        faer::mat![[1.0, 0.2], [0.0, 1.0]],
        faer::mat![[0.02], [0.2]],
        HPolytope::from_box(&[-10.0, -5.0], &[10.0, 5.0]).unwrap(),
        HPolytope::from_box(&[-2.0], &[2.0]).unwrap(),
        Disturbance::Box(AxisBox::symmetric(&[0.01, 0.01]).unwrap()),
    )
    .unwrap()
}

fn small() -> Design {
    Design::new(double_integrator()).family(FamilySettings::fixed(3))
}

fn box1() -> HPolytope {
    HPolytope::from_box(&[-1.0], &[1.0]).unwrap()
}

fn box3() -> HPolytope {
    HPolytope::from_box(&[-1.0; 3], &[1.0; 3]).unwrap()
}

/// Runs `f`, failing the test with `what` if it panics; returns its result.
fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(_) => panic!("{what} panicked"),
    }
}

/// `f` returns an error whose message contains `needle`, without panicking.
fn refused<T: std::fmt::Debug>(
    what: &str,
    needle: &str,
    f: impl FnOnce() -> Result<T, EngineError>,
) {
    match no_panic(what, f) {
        Ok(v) => panic!("{what}: accepted ({v:?})"),
        Err(e) => assert!(e.to_string().contains(needle), "{what}: «{e}»"),
    }
}

fn build(d: Design) -> Result<Designed, EngineError> {
    d.build()
}

#[test]
fn design_builder_refuses_wrong_dimensions_by_name() {
    refused(
        "require(1-D Ξ)",
        "Ξ (Design::require): expected dimension 2, found 1",
        || build(small().require(box1())).map(|_| ()),
    );
    refused("require(3-D Ξ)", "expected dimension 2, found 3", || {
        build(small().require(box3())).map(|_| ())
    });
    refused(
        "equilibrium(x_eq of 3)",
        "x_eq (Design::equilibrium)",
        || build(small().equilibrium(vec![0.0; 3], vec![0.0])).map(|_| ()),
    );
    refused(
        "equilibrium(u_eq of 2)",
        "u_eq (Design::equilibrium)",
        || build(small().equilibrium(vec![0.0; 2], vec![0.0; 2])).map(|_| ()),
    );
    refused("equilibrium(empty)", "x_eq (Design::equilibrium)", || {
        build(small().equilibrium(Vec::new(), Vec::new())).map(|_| ())
    });
    refused(
        "gain(2×3)",
        "K (Design::gain): expected 1×2, found 2×3",
        || build(small().gain(Mat::zeros(2, 3))).map(|_| ()),
    );
    refused(
        "lqr(Q 3×3)",
        "Q (Design::lqr): expected 2×2, found 3×3",
        || build(small().lqr(Mat::identity(3, 3), Mat::identity(1, 1))).map(|_| ()),
    );
    refused(
        "lqr(R 2×2)",
        "R (Design::lqr): expected 1×1, found 2×2",
        || build(small().lqr(Mat::identity(2, 2), Mat::identity(2, 2))).map(|_| ()),
    );
    refused("terminal(Given 3-D)", "T⁰ (TerminalSpec::Given)", || {
        build(small().terminal(TerminalSpec::Given(box3()))).map(|_| ())
    });
    let points = FamilySettings {
        contains_points: vec![vec![0.5]],
        ..FamilySettings::fixed(3)
    };
    refused(
        "contains_points of 1",
        "family.contains_points entry",
        || build(small().family(points.clone())).map(|_| ()),
    );
    let sets = FamilySettings {
        contains_sets: vec![Arc::new(box3())],
        ..FamilySettings::fixed(3)
    };
    refused("contains_sets of 3-D", "family.contains_sets entry", || {
        build(small().family(sets)).map(|_| ())
    });
    refused(
        "contains_plus_terminal(3-D)",
        "Design::contains_plus_terminal",
        || build(small().contains_plus_terminal(Box::new(box3()))).map(|_| ()),
    );
    // the settings route checks the same
    let mut s = small().settings();
    s.xi = Some(box1());
    refused("from_settings(1-D Ξ)", "Ξ (Design::require)", || {
        Design::from_settings(double_integrator(), &s).map(|_| ())
    });
    let mut s = small().settings();
    s.x_eq = vec![0.0];
    refused(
        "from_settings(x_eq of 1)",
        "x_eq (Design::equilibrium)",
        || Design::from_settings(double_integrator(), &s).map(|_| ()),
    );
    // and the free functions behind the stages
    let sys = double_integrator();
    refused(
        "check_rci_necessary(1-D region)",
        "the required region Ξ",
        || {
            check_rci_necessary(
                sys.a(),
                sys.b(),
                sys.u_set(),
                sys.disturbance(),
                &box1(),
                &Tolerance::default(),
            )
        },
    );
    refused(
        "controllable_family(3-D target)",
        "family.contains_points",
        || controllable_family(&sys, &box1(), &points, &mut NoProgress),
    );
    refused("controllable_family(1-D T⁰)", "T⁰", || {
        controllable_family(&sys, &box1(), &FamilySettings::fixed(2), &mut NoProgress)
    });
}

#[test]
fn controller_certify_and_simulate_refuse_wrong_lengths() {
    let d = build(small()).unwrap();
    let c = &d.controller;
    for x in [vec![], vec![0.1], vec![0.1, 0.0, 0.0]] {
        let len = x.len();
        refused(&format!("step(x of {len})"), "state", || c.step(&x));
        assert_eq!(
            no_panic("membership_index", || c.membership_index(&x)),
            None
        );
        refused(&format!("simulate(x0 of {len})"), "initial state", || {
            simulate(c, &x, 3, &DisturbanceSource::Zero)
        });
    }
    let sys = c.system();
    refused("LtiSystem::step(x of 1)", "state x", || {
        sys.step(&[0.0], &[0.0])
    });
    refused("LtiSystem::step(u of 2)", "input u", || {
        sys.step(&[0.0, 0.0], &[0.0, 0.0])
    });
    let fam = c.family();
    let tol = Tolerance::default();
    let (x_eq, u_eq) = c.equilibrium();
    let k = c.gain();
    type Case<'a> = (&'a str, Mat<f64>, Vec<f64>, Vec<f64>);
    let cases: Vec<Case<'_>> = vec![
        ("K 2×2", Mat::zeros(2, 2), x_eq.to_vec(), u_eq.to_vec()),
        ("x_eq of 1", k.clone(), vec![0.0], u_eq.to_vec()),
        ("u_eq of 3", k.clone(), x_eq.to_vec(), vec![0.0; 3]),
    ];
    for (what, k, x_eq, u_eq) in cases {
        let cert = no_panic(what, || certify(sys, fam, &k, &x_eq, &u_eq, &tol)).unwrap();
        assert!(!cert.certified, "certify with {what} certified");
    }
    // a family of another dimension
    let other = build(
        Design::new(
            LtiSystem::new(
                faer::mat![[0.5]],
                faer::mat![[1.0]],
                box1(),
                box1(),
                Disturbance::Box(AxisBox::symmetric(&[0.01]).unwrap()),
            )
            .unwrap(),
        )
        .family(FamilySettings::fixed(2)),
    )
    .unwrap();
    let wrong = other.controller.family();
    let cert = no_panic("certify(1-D family)", || {
        certify(sys, wrong, k, x_eq, u_eq, &tol)
    })
    .unwrap();
    assert!(!cert.certified);
    refused("Controller::new(1-D family)", "family set", || {
        Controller::new(
            sys.clone(),
            wrong.clone(),
            k.clone(),
            x_eq.to_vec(),
            u_eq.to_vec(),
            d.settings.cost,
        )
        .map(|_| ())
    });
}

#[test]
fn a_time_budget_beyond_the_clock_is_no_deadline() {
    // 1e308 s does not fit a Duration, 9.3e18 s fits one but not an Instant
    for t in [1e308, 9.3e18, f64::MAX, 2f64.powi(63)] {
        let d = no_panic(&format!("time_budget {t:e}"), || {
            build(small().time_budget(Some(t)))
        })
        .unwrap();
        assert_eq!(d.summary.status, FamilyStatus::ReachedN, "{t:e}");
        assert_eq!(d.summary.last_index, 3);
    }
    // not a positive number: refused by name
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        refused(&format!("time_budget {t}"), "family.time_budget_s", || {
            build(small().time_budget(Some(t))).map(|_| ())
        });
    }
}
