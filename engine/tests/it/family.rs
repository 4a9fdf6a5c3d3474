//! Controllable families: the exact paths agree with each other, the families are
//! nested and certified, and stopping criteria behave as documented.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use std::sync::Arc;
use stmpc_engine::certify::certify;
use stmpc_engine::controller::{Controller, Cost};
use stmpc_engine::family::FamilyProgress;
use stmpc_engine::family::{
    controllable_family, Family, FamilyFailure, FamilySettings, FamilyStatus, PreMethod,
};
use stmpc_engine::progress::NoProgress;
use stmpc_engine::stored::StoredController;
use stmpc_engine::terminal::TerminalMethod;
use stmpc_engine::EngineError;
use stmpc_geometry::Deadline;
use stmpc_geometry::{Ball, HPolytope, LinearMap, MinkowskiSum, Numerics, Tolerance};

fn same(p: &HPolytope, q: &HPolytope, eps: f64) -> bool {
    let m1 = stmpc_geometry::ops::containment::containment_margin(p, q, &Deadline::NONE).unwrap();
    let m2 = stmpc_geometry::ops::containment::containment_margin(q, p, &Deadline::NONE).unwrap();
    m1 <= eps && m2 <= eps
}

#[test]
fn grid_family_planar_equals_lifted_and_is_certified() {
    let d = grid_design();
    assert_eq!(d.family.method, PreMethod::Planar);
    assert!(d.family.nested);
    let settings = FamilySettings {
        max_sets: 30,
        method: PreMethod::Lifted,
        ..Default::default()
    };
    let lifted =
        controllable_family(&d.sys, &d.family.sets[0], &settings, &mut NoProgress).unwrap();
    for l in 0..=30 {
        assert!(same(&d.family.sets[l], &lifted.sets[l], 1e-6), "set {l}");
    }
    // the first 40 sets (the whole family is certified by `stmpc family --certify`)
    let mut head = d.family.clone();
    head.sets.truncate(41);
    head.targets.truncate(40);
    head.seconds.truncate(41);
    // a truncated family is no longer at its fixed point: it says so
    head.status = FamilyStatus::ReachedN;
    let cert = certify(
        &d.sys,
        &head,
        &d.k,
        &[0.0, 0.0],
        &[0.0],
        &Tolerance::DEFAULT,
    )
    .unwrap();
    assert!(cert.certified, "{cert:?}");
    assert!(cert.vertices_checked > 1000);
    // a family with one set grown by 5% fails at that set
    let mut bad = head.clone();
    bad.sets[20] = bad.sets[20].scaled(1.05).unwrap();
    let cert = certify(&d.sys, &bad, &d.k, &[0.0, 0.0], &[0.0], &Tolerance::DEFAULT).unwrap();
    assert!(!cert.certified);
    assert_eq!(cert.first_failure, Some(20));
}

#[test]
fn vehicle_product_family_equals_general_4d_family() {
    let sys = vehicle_system([20.0, 15.0], 0.07);
    let d = design(
        sys,
        vehicle_q(),
        faer::Mat::identity(2, 2),
        &HPolytope::universe(4).unwrap(),
        &FamilySettings::fixed(6),
    );
    assert_eq!(d.family.method, PreMethod::Product);
    let settings = FamilySettings {
        max_sets: 6,
        method: PreMethod::Lifted,
        ..Default::default()
    };
    let general =
        controllable_family(&d.sys, &d.family.sets[0], &settings, &mut NoProgress).unwrap();
    assert_eq!(general.method, PreMethod::Lifted);
    for l in 0..=6 {
        assert!(same(&d.family.sets[l], &general.sets[l], 1e-6), "set {l}");
        assert!(
            same(
                &d.family.targets[l.min(5)],
                &general.targets[l.min(5)],
                1e-6
            ),
            "targets {l}"
        );
    }
}

#[test]
fn vehicle_family_grows_until_it_contains_the_ball_around_t0() {
    // eq. (60): W = B_δ ⊕ T⁰ with B_δ the ball of radius δ in the position plane
    let sys = vehicle_system([20.0, 15.0], 0.07);
    let base = design(
        sys.clone(),
        vehicle_q(),
        faer::Mat::identity(2, 2),
        &HPolytope::universe(4).unwrap(),
        &FamilySettings::fixed(1),
    );
    let embed = faer::mat![[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]];
    let ball = LinearMap::new(embed, Ball::new(&[0.0, 0.0], 2.56).unwrap()).unwrap();
    let w = MinkowskiSum::new(ball, base.t0.set.clone()).unwrap();
    let settings = FamilySettings {
        max_sets: 200,
        contains_sets: vec![Arc::new(w)],
        ..Default::default()
    };
    let f = controllable_family(&sys, &base.t0.set, &settings, &mut NoProgress).unwrap();
    assert_eq!(f.status, FamilyStatus::ContainsTarget);
    // N is the first index that contains W: the previous set does not
    let n = f.last_index();
    let ball2 = LinearMap::new(
        faer::mat![[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]],
        Ball::new(&[0.0, 0.0], 2.56).unwrap(),
    )
    .unwrap();
    let w2 = MinkowskiSum::new(ball2, base.t0.set.clone()).unwrap();
    assert!(!f.sets[n - 1].contains_set(&w2).unwrap());
    assert!(f.sets[n].contains_set(&w2).unwrap());
}

#[test]
fn stopping_criteria_are_statuses() {
    let d = grid_design();
    // the grid family converges to the maximal robust controllable set inside X
    assert_eq!(d.family.status, FamilyStatus::Converged);
    // points: stop at the first set containing x₀
    let x0 = vec![-50.0, 15.0];
    let settings = FamilySettings {
        max_sets: 500,
        contains_points: vec![x0.clone()],
        ..Default::default()
    };
    let f = controllable_family(&d.sys, &d.family.sets[0], &settings, &mut NoProgress).unwrap();
    assert_eq!(f.status, FamilyStatus::ContainsTarget);
    assert_eq!(
        Some(f.last_index()),
        d.family.membership_index_linear(&x0, &Tolerance::DEFAULT)
    );
    // facet cap
    let settings = FamilySettings {
        max_sets: 500,
        facet_cap: 130,
        ..Default::default()
    };
    let f = controllable_family(&d.sys, &d.family.sets[0], &settings, &mut NoProgress).unwrap();
    assert!(matches!(f.status, FamilyStatus::FacetCap { facets } if facets > 130));
    // interruption keeps what was computed
    let settings = FamilySettings::fixed(100);
    let f = controllable_family(
        &d.sys,
        &d.family.sets[0],
        &settings,
        &mut |p: &FamilyProgress<'_>| p.index < 7,
    )
    .unwrap();
    assert_eq!(f.status, FamilyStatus::Interrupted);
    assert_eq!(f.sets.len(), 8);
    assert_eq!(f.targets.len(), 7);
    // a target beyond reach
    let settings = FamilySettings {
        max_sets: 5,
        contains_points: vec![vec![150.0, 50.0]],
        ..Default::default()
    };
    let f = controllable_family(&d.sys, &d.family.sets[0], &settings, &mut NoProgress).unwrap();
    assert_eq!(f.status, FamilyStatus::TargetNotReached);
}

#[test]
fn failure_mid_recursion_keeps_the_sets_computed() {
    // a terminal set that is not invariant for a larger disturbance: T ⊖ D empties
    let d = grid_design();
    let big = grid_system(3.0);
    let f = controllable_family(
        &big,
        &d.family.sets[0],
        &FamilySettings::fixed(50),
        &mut NoProgress,
    )
    .unwrap();
    match &f.status {
        FamilyStatus::Failed { index, error } => {
            assert_eq!(f.sets.len(), *index);
            assert!(
                matches!(
                    error,
                    FamilyFailure::Step(EngineError::NoInvariantSet {
                        region: "Tˡ⁻¹ ⊖ D",
                        ..
                    })
                ),
                "{error:?}"
            );
            assert!(error.to_string().contains("disturbance"), "{error}");
        }
        other => panic!("{other:?}"),
    }
    // a family file keeps the failure as its message, in the form it always had
    let json = serde_json::to_value(&f.status).unwrap();
    assert_eq!(json["status"], "failed");
    assert_eq!(
        json["error"],
        "no robust control invariant set exists inside Tˡ⁻¹ ⊖ D: the disturbance set does not fit inside the previous set"
    );
    let back: FamilyStatus = serde_json::from_value(json).unwrap();
    assert_eq!(back, f.status);
}

/// Family files written before the family recorded its numerical context, or with a
/// failure stored as a string, still load: the context is the default (what they were
/// computed with) and the failure its message.
#[test]
fn old_family_files_load() {
    let d = grid_design();
    let mut head = d.family.clone();
    head.sets.truncate(3);
    head.targets.truncate(2);
    head.seconds.truncate(3);
    head.status = FamilyStatus::Failed {
        index: 3,
        error: FamilyFailure::Stored("LP solver simplex failed: singular".into()),
    };
    let mut json = serde_json::to_value(&head).unwrap();
    json.as_object_mut().unwrap().remove("numerics");
    assert_eq!(
        json["status"],
        serde_json::json!({"status": "failed", "index": 3, "error": "LP solver simplex failed: singular"})
    );
    let old: Family = serde_json::from_str(&json.to_string()).unwrap();
    assert_eq!(old.numerics, Numerics::default());
    assert_eq!(old, head);
}

/// The family keeps the numerical context it was computed with, and the controller
/// built from it uses that tolerance; the thread count changes no number.
#[test]
fn the_family_remembers_its_numerics_and_the_controller_uses_them() {
    let d = grid_design();
    let tol = Tolerance::DEFAULT.scaled(4.0);
    let settings = FamilySettings {
        numerics: Numerics::default().with_tol(tol),
        ..FamilySettings::fixed(12)
    };
    let f = controllable_family(&d.sys, &d.family.sets[0], &settings, &mut NoProgress).unwrap();
    assert_eq!(f.numerics.tol, tol);
    assert_eq!(f.tolerance(), &tol);
    let c = Controller::new(
        d.sys.clone(),
        f.clone(),
        d.k.clone(),
        vec![0.0; 2],
        vec![0.0],
        Cost::FASTEST,
    )
    .unwrap();
    assert_eq!(c.tolerance(), &tol);
    assert_eq!(c.numerics(), &f.numerics);
    // one worker thread: the same sets, bit for bit
    let one = FamilySettings {
        numerics: Numerics::default().with_threads(Some(1)),
        ..FamilySettings::fixed(12)
    };
    let default = controllable_family(
        &d.sys,
        &d.family.sets[0],
        &FamilySettings::fixed(12),
        &mut NoProgress,
    )
    .unwrap();
    let single = controllable_family(&d.sys, &d.family.sets[0], &one, &mut NoProgress).unwrap();
    assert_eq!(single.sets, default.sets);
    assert_eq!(single.targets, default.targets);
    assert_eq!(single.status, default.status);
    assert_eq!(single.numerics.threads, Some(1));
    assert_eq!(default.sets[..], d.family.sets[..13]);
}

/// Counts in the settings are refused as counts, with today's message.
#[test]
fn invalid_counts_are_typed() {
    let d = grid_design();
    let run =
        |s: &FamilySettings| controllable_family(&d.sys, &d.family.sets[0], s, &mut NoProgress);
    let e = run(&FamilySettings::fixed(0)).unwrap_err();
    assert!(matches!(
        e,
        EngineError::InvalidCount {
            what: "family.max_sets",
            value: 0,
            ..
        }
    ));
    assert_eq!(e.to_string(), "family.max_sets = 0: must be ≥ 1");
    let e = run(&FamilySettings {
        facet_cap: 2,
        ..FamilySettings::fixed(3)
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "family.facet_cap = 2: must be ≥ 3 (a bounded polygon has at least 3 facets)"
    );
    let e = run(&FamilySettings {
        method: PreMethod::Product,
        ..FamilySettings::fixed(3)
    })
    .unwrap_err();
    assert!(
        matches!(e, EngineError::InvalidCount { value: 2, .. }),
        "{e:?}"
    );
    let e = run(&FamilySettings {
        numerics: Numerics::default().with_threads(Some(0)),
        ..FamilySettings::fixed(3)
    })
    .unwrap_err();
    assert!(e.to_string().contains("Numerics.threads"), "{e}");
}

#[test]
fn stored_controller_round_trips() {
    let d = grid_design();
    let c = controller(&d, stmpc_engine::controller::Cost::FASTEST);
    let stored = StoredController::from_controller(
        &c,
        d.t0.method.clone(),
        stmpc_engine::controller::Cost::FASTEST,
    );
    let text = stored.to_json_string().unwrap();
    let back = StoredController::from_json_str(&text).unwrap();
    assert_eq!(back, stored);
    let c2 = back.to_controller().unwrap();
    for x in [[-50.0, 15.0], [10.0, -3.0], [0.1, 0.0]] {
        assert_eq!(c.step(&x).unwrap(), c2.step(&x).unwrap());
    }
    assert!(matches!(stored.terminal, TerminalMethod::MrpiOuter { .. }));
    // NumPy-loadable: every set is {"A": [[...]], "b": [...]}
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["family"]["sets"][3]["A"].is_array() && v["family"]["sets"][3]["b"].is_array());
    // a corrupted file is an error, not a panic
    let mut bad = stored.clone();
    bad.family.targets.pop();
    assert!(bad.to_controller().is_err());
    assert!(StoredController::from_json_str("{\"engine_version\": 3}").is_err());
}

/// The largest violation of `p ⊆ q` and of `q ⊆ p`, exact in 2-D (polygons).
fn planar_distance(p: &HPolytope, q: &HPolytope) -> f64 {
    let tol = Tolerance::DEFAULT;
    let m = |a: &HPolytope, b: &HPolytope| {
        stmpc_geometry::ops::containment::hpolytope_margin(a, b, &tol).unwrap()
    };
    m(p, q).max(m(q, p))
}

#[test]
fn fused_planar_kernel_gives_the_reference_family_and_it_certifies() {
    let d = grid_design();
    let settings = |planar_reference| FamilySettings {
        planar_reference,
        ..FamilySettings::fixed(219)
    };
    let fused =
        controllable_family(&d.sys, &d.family.sets[0], &settings(false), &mut NoProgress).unwrap();
    let reference =
        controllable_family(&d.sys, &d.family.sets[0], &settings(true), &mut NoProgress).unwrap();
    assert_eq!(fused.status, reference.status);
    assert_eq!(fused.sets.len(), reference.sets.len());
    assert!(fused.nested && reference.nested);
    for (l, (a, b)) in fused.sets.iter().zip(&reference.sets).enumerate() {
        let scale = a.scale().max(b.scale());
        assert!(planar_distance(a, b) <= 1e-9 * scale, "set {l}");
        assert!(a.n_rows().abs_diff(b.n_rows()) <= 2, "set {l}: facets");
    }
    for (l, (a, b)) in fused.targets.iter().zip(&reference.targets).enumerate() {
        let scale = a.scale().max(b.scale());
        assert!(planar_distance(a, b) <= 1e-9 * scale, "target {l}");
    }
    // the whole fused family is certified (sampled vertices, the exact 2-D checks)
    let cert = certify(
        &d.sys,
        &fused,
        &d.k,
        &[0.0, 0.0],
        &[0.0],
        &Tolerance::DEFAULT,
    )
    .unwrap();
    assert!(cert.certified, "{:#?}", cert.failures);
}

#[test]
fn fused_planar_kernel_gives_the_reference_vehicle_blocks() {
    let d = vehicle_design();
    assert_eq!(d.family.method, PreMethod::Product);
    let reference = controllable_family(
        &d.sys,
        &d.family.sets[0],
        &FamilySettings {
            planar_reference: true,
            ..FamilySettings::fixed(20)
        },
        &mut NoProgress,
    )
    .unwrap();
    assert_eq!(d.family.sets.len(), reference.sets.len());
    for (l, (a, b)) in d.family.sets.iter().zip(&reference.sets).enumerate() {
        assert!(same(a, b, 1e-9 * a.scale()), "set {l}");
    }
}
