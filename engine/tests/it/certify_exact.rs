//! The exact certificate ([`Method::Exact`]): a family designed with a safety margin
//! (`disturbance_margin`) certifies with zero tolerance against the true `D`; the same
//! family with one facet moved out by 10⁻¹² of its scale fails exactly, where the
//! floating-point paths (tolerance `ε_X`) still pass it; exact and fast agree on the
//! sign of every margin that is not within the tolerance of zero.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common;

use faer::Mat;
use stmpc_engine::certify::{certify_with, Certificate, Check, Method};
use stmpc_engine::family::{Family, FamilySettings};
use stmpc_geometry::{HPolytope, Tolerance};

const TOL: Tolerance = Tolerance::DEFAULT;

fn grid(margin: f64, sets: usize) -> common::Design {
    common::design(
        common::grid_system(0.1),
        Mat::identity(2, 2),
        Mat::identity(1, 1),
        &HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap(),
        &FamilySettings {
            disturbance_margin: margin,
            ..FamilySettings::fixed(sets)
        },
    )
}

fn run(d: &common::Design, family: &Family, method: Method) -> Certificate {
    certify_with(&d.sys, family, &d.k, &[0.0, 0.0], &[0.0], &TOL, method).unwrap()
}

#[test]
fn a_margin_built_family_certifies_exactly_and_a_facet_moved_out_by_1e_12_fails() {
    // 120 sets: from T^~100 on the sets reach X's position bounds ±200
    let d = grid(1e-6, 120);
    let exact = run(&d, &d.family, Method::Exact);
    assert!(exact.certified, "{:#?}", exact.failures);
    assert_eq!(exact.method, Method::Exact);
    // every safety check has an exact margin ≤ 0 (nesting, which orders the index only,
    // within ε_X), and the robust ones have room
    let nesting = exact
        .exact_margins
        .iter()
        .find(|m| m.check == Check::Nesting)
        .unwrap();
    assert!(nesting.upper <= exact.tolerance, "{nesting:?}");
    for check in [
        Check::StateConstraint,
        Check::Robust,
        Check::Pre,
        Check::Invariance,
        Check::TerminalInput,
    ] {
        let m = exact
            .exact_margins
            .iter()
            .find(|m| m.check == check)
            .unwrap_or_else(|| panic!("no exact margin for {check:?}"));
        assert!(m.lower <= m.upper && m.upper <= 0.0, "{m:?}");
    }
    for check in [Check::Robust, Check::Pre] {
        let m = exact
            .exact_margins
            .iter()
            .find(|m| m.check == check)
            .unwrap();
        assert!(m.upper < -1e-8, "{check:?} has no room: {m:?}");
    }
    // the vertices are exact: the fast path checks at least as many
    let fast = run(&d, &d.family, Method::Fast);
    assert!(fast.certified);
    assert!(exact.vertices_checked >= fast.vertices_checked);
    // a facet of some Tˡ on X's boundary (a row equal to one of X's: [−1, −0]·x ≤ 200
    // equals [−1, 0]·x ≤ 200), moved out by 1e-12 of its scale
    let x = d.sys.x_set();
    let (l, i) = (1..d.family.sets.len())
        .rev()
        .find_map(|l| {
            let t = &d.family.sets[l];
            t.halfspaces()
                .position(|(a, b)| x.halfspaces().any(|(xa, xb)| xa == a && xb == b))
                .map(|i| (l, i))
        })
        .expect("a set with a facet on X's boundary");
    let mut moved = d.family.clone();
    let t = &moved.sets[l];
    let mut b = t.b().to_vec();
    b[i] += 1e-12 * t.scale();
    moved.sets[l] = HPolytope::from_halfspaces(&t.rows(), &b).unwrap();
    let exact = run(&d, &moved, Method::Exact);
    assert!(!exact.certified);
    assert!(
        exact
            .failures
            .iter()
            .any(|f| f.check == Check::StateConstraint && f.set == Some(l) && f.tolerance == 0.0),
        "{:#?}",
        exact.failures
    );
    // within ε_X, which the floating-point path allows
    assert!(run(&d, &moved, Method::Fast).certified);
}

/// A family computed without a margin touches its targets: its exact margins are zero
/// up to rounding, and they agree with the fast path's within its tolerance; a facet
/// moved out by far more than the tolerance fails on both.
#[test]
fn exact_and_fast_margins_agree_without_a_margin() {
    let d = grid(0.0, 30);
    let exact = run(&d, &d.family, Method::Exact);
    let fast = run(&d, &d.family, Method::Fast);
    for (check, f) in [
        (Check::StateConstraint, fast.state_margin),
        (Check::Nesting, fast.nesting_margin),
        (Check::Robust, fast.robust_margin),
        (Check::Invariance, fast.invariance_margin),
    ] {
        let m = exact
            .exact_margins
            .iter()
            .find(|m| m.check == check)
            .unwrap();
        assert!(
            (m.upper - f).abs() <= fast.tolerance,
            "{check:?}: exact {m:?}, fast {f:e}"
        );
    }
    let mut bad = d.family.clone();
    let t = &bad.sets[10];
    let mut b = t.b().to_vec();
    b[0] += 0.05 * t.scale();
    bad.sets[10] = HPolytope::from_halfspaces(&t.rows(), &b).unwrap();
    assert!(!run(&d, &bad, Method::Exact).certified);
    assert!(!run(&d, &bad, Method::Fast).certified);
}
