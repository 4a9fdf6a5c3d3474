//! A family continued from the sets of an interrupted run equals the uninterrupted
//! family, and the recursion restarts at the prefix's last set; a prefix that does not
//! fit is ignored.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use stmpc_engine::family::FamilyProgress;
use stmpc_engine::family::{
    controllable_family, controllable_family_resumed, FamilyPrefix, FamilySettings,
};
use stmpc_engine::progress::NoProgress;
use stmpc_engine::terminal::{mrpi_outer, MrpiSettings};
use stmpc_geometry::HPolytope;

fn setup() -> (stmpc_engine::LtiSystem, HPolytope, FamilySettings) {
    let sys = stmpc_engine::thesis::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0]).unwrap())
        .unwrap();
    let k = stmpc_engine::lqr::lqr(
        sys.a(),
        sys.b(),
        &faer::Mat::identity(2, 2),
        &faer::Mat::identity(1, 1),
    )
    .unwrap()
    .k;
    let ak = sys.a() + sys.b() * &k;
    let t0 = mrpi_outer(
        &ak,
        sys.disturbance(),
        &MrpiSettings::default(),
        &stmpc_geometry::Deadline::NONE,
    )
    .unwrap()
    .set;
    (sys, t0, FamilySettings::fixed(40))
}

/// The prefix `T⁰ … Tˡ` of `full`.
fn prefix_of(full: &stmpc_engine::family::Family, l: usize) -> FamilyPrefix {
    FamilyPrefix {
        sets: full.sets[..=l].to_vec(),
        targets: full.targets[..l].to_vec(),
        seconds: full.seconds[..=l].to_vec(),
    }
}

/// The family resumed from `prefix` and the index of its first progress report.
fn resumed(
    sys: &stmpc_engine::LtiSystem,
    t0: &HPolytope,
    fs: &FamilySettings,
    prefix: FamilyPrefix,
) -> (stmpc_engine::family::Family, Option<usize>) {
    let mut first = None;
    let f =
        controllable_family_resumed(sys, t0, fs, Some(prefix), &mut |p: &FamilyProgress<'_>| {
            first.get_or_insert(p.index);
            true
        })
        .unwrap();
    (f, first)
}

/// Every field but the timings, bit for bit.
fn assert_same(a: &stmpc_engine::family::Family, b: &stmpc_engine::family::Family, what: &str) {
    assert_eq!(a.sets, b.sets, "{what}: sets");
    assert_eq!(a.targets, b.targets, "{what}: targets");
    assert_eq!(a.status, b.status, "{what}: status");
    assert_eq!(a.nested, b.nested, "{what}: nested");
    assert_eq!(a.inner, b.inner, "{what}: inner records");
    assert_eq!(a.lifted_from, b.lifted_from, "{what}: lifted_from");
    assert_eq!(a.seconds.len(), b.seconds.len(), "{what}: timings");
}

#[test]
fn a_family_resumed_at_every_index_equals_the_uninterrupted_one() {
    // converging: the stopping rule at the end sees the carried exact polygon
    let (sys, t0, _) = setup();
    let fs = FamilySettings::fixed(400);
    let full = controllable_family(&sys, &t0, &fs, &mut NoProgress).unwrap();
    assert!(
        full.last_index() > 30,
        "{:?} at N = {}",
        full.status,
        full.last_index()
    );
    for l in 1..=full.last_index() {
        let (again, first) = resumed(&sys, &t0, &fs, prefix_of(&full, l));
        assert_same(&again, &full, &format!("resumed at {l}"));
        assert_eq!(first, Some(l.max(1)), "restarts at T^{l}");
    }
}

#[test]
fn a_budgeted_prefix_is_not_resumed_and_the_family_is_the_uninterrupted_one() {
    // under a facet budget the recursion carries the inner approximations' records
    // and hulls, which the sets do not determine: the prefix is not used
    let (sys, t0, _) = setup();
    let fs = FamilySettings {
        facet_budget: Some(12),
        ..FamilySettings::fixed(40)
    };
    let full = controllable_family(&sys, &t0, &fs, &mut NoProgress).unwrap();
    assert!(
        !full.inner.is_empty() && full.last_index() > 4,
        "{:?}",
        full.status
    );
    let l = full.last_index() / 2 + 1;
    let (again, first) = resumed(&sys, &t0, &fs, prefix_of(&full, l));
    assert_eq!(first, Some(1), "computed from T⁰");
    assert_same(&again, &full, "budgeted");
}

#[test]
fn a_prefix_of_another_computation_is_not_resumed() {
    // the right T⁰ but a last set that the step does not give bit for bit
    let (sys, t0, fs) = setup();
    let full = controllable_family(&sys, &t0, &fs, &mut NoProgress).unwrap();
    let mut p = prefix_of(&full, 12);
    p.sets[12] = p.sets[12].translated(&[1e-12, 0.0]).unwrap();
    p.sets[11] = p.sets[11].translated(&[1e-12, 0.0]).unwrap();
    let (again, first) = resumed(&sys, &t0, &fs, p);
    assert_eq!(first, Some(1));
    assert_same(&again, &full, "another computation's prefix");
}

#[test]
fn a_resumed_family_equals_the_uninterrupted_one() {
    let (sys, t0, fs) = setup();
    let full = controllable_family(&sys, &t0, &fs, &mut NoProgress).unwrap();
    assert_eq!(full.last_index(), 40);
    let l = 17;
    let prefix = FamilyPrefix {
        sets: full.sets[..=l].to_vec(),
        targets: full.targets[..l].to_vec(),
        seconds: full.seconds[..=l].to_vec(),
    };
    let mut seen = Vec::new();
    let resumed =
        controllable_family_resumed(&sys, &t0, &fs, Some(prefix), &mut |p: &FamilyProgress<
            '_,
        >| {
            seen.push(p.index);
            true
        })
        .unwrap();
    assert_eq!(
        seen.first(),
        Some(&l),
        "restarts at the last set of the prefix"
    );
    assert_eq!(seen.len(), 40 - l + 1);
    assert_eq!(resumed.sets, full.sets);
    assert_eq!(resumed.targets, full.targets);
    assert_eq!(resumed.status, full.status);
    assert_eq!(resumed.nested, full.nested);
}

#[test]
fn a_prefix_that_does_not_fit_is_ignored() {
    let (sys, t0, fs) = setup();
    let full = controllable_family(&sys, &t0, &fs, &mut NoProgress).unwrap();
    // another T⁰
    let wrong = FamilyPrefix {
        sets: vec![full.sets[3].clone(), full.sets[4].clone()],
        targets: vec![full.targets[3].clone()],
        seconds: vec![0.0, 0.0],
    };
    let mut first = None;
    let again =
        controllable_family_resumed(&sys, &t0, &fs, Some(wrong), &mut |p: &FamilyProgress<
            '_,
        >| {
            first.get_or_insert(p.index);
            true
        })
        .unwrap();
    assert_eq!(first, Some(1));
    assert_eq!(again.sets, full.sets);
}
