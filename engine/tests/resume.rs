//! A family continued from the sets of an interrupted run equals the uninterrupted
//! family, and the recursion restarts at the prefix's last set; a prefix that does not
//! fit is ignored.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use stmpc_engine::family::{
    controllable_family, controllable_family_resumed, FamilyPrefix, FamilySettings,
};
use stmpc_engine::terminal::{mrpi_outer, MrpiSettings};
use stmpc_geometry::HPolytope;

fn setup() -> (stmpc_engine::LtiSystem, HPolytope, FamilySettings) {
    let sys = stmpc_engine::seed::grid_generator(0.1)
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

#[test]
fn a_resumed_family_equals_the_uninterrupted_one() {
    let (sys, t0, fs) = setup();
    let full = controllable_family(&sys, &t0, &fs, &mut |_| true).unwrap();
    assert_eq!(full.n(), 40);
    let l = 17;
    let prefix = FamilyPrefix {
        sets: full.sets[..=l].to_vec(),
        tilde: full.tilde[..l].to_vec(),
        seconds: full.seconds[..=l].to_vec(),
    };
    let mut seen = Vec::new();
    let resumed = controllable_family_resumed(&sys, &t0, &fs, Some(prefix), &mut |p| {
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
    assert_eq!(resumed.tilde, full.tilde);
    assert_eq!(resumed.status, full.status);
    assert_eq!(resumed.nested, full.nested);
}

#[test]
fn a_prefix_that_does_not_fit_is_ignored() {
    let (sys, t0, fs) = setup();
    let full = controllable_family(&sys, &t0, &fs, &mut |_| true).unwrap();
    // another T⁰
    let wrong = FamilyPrefix {
        sets: vec![full.sets[3].clone(), full.sets[4].clone()],
        tilde: vec![full.tilde[3].clone()],
        seconds: vec![0.0, 0.0],
    };
    let mut first = None;
    let again = controllable_family_resumed(&sys, &t0, &fs, Some(wrong), &mut |p| {
        first.get_or_insert(p.index);
        true
    })
    .unwrap();
    assert_eq!(first, Some(1));
    assert_eq!(again.sets, full.sets);
}
