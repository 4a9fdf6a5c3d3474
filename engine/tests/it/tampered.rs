//! Issue 11, defect 2: `certify` must reject tampered families whatever the data under
//! test does to the tolerance, with a failure naming the set and the check. Every
//! tampering starts from an untampered family built here (the grid generator with a
//! smaller X, so that the family converges quickly), stored and reloaded through JSON
//! as `stmpc certify` does.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use stmpc_engine::certify::{certify, compare_systems, Certificate, Check};
use stmpc_engine::controller::Cost;
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{FamilySettings, FamilyStatus};
use stmpc_engine::stored::StoredController;
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

/// The grid generator on `X = [−20, 20] × [−6, 6]`: a converged family of a few dozen
/// sets.
fn small_design() -> Design {
    let sys = grid_system(0.1)
        .with_state_constraints(HPolytope::from_box(&[-20.0, -6.0], &[20.0, 6.0]).unwrap())
        .unwrap();
    let xi = HPolytope::from_box(&[-20.0, -0.8], &[20.0, 0.8]).unwrap();
    design(
        sys,
        faer::Mat::identity(2, 2),
        faer::Mat::identity(1, 1),
        &xi,
        &FamilySettings::fixed(300),
    )
}

/// The design as a file's content (after a JSON round trip, as `stmpc certify` reads it).
fn stored(d: &Design) -> StoredController {
    let c = controller(d, Cost::FASTEST);
    let s = StoredController::from_controller(&c, d.t0.method.clone(), Cost::FASTEST);
    StoredController::from_json_str(&s.to_json_string().unwrap()).unwrap()
}

/// The geometric certificate of a stored file (no hash), as `certify` sees its content.
fn geometric(s: &StoredController) -> Certificate {
    let c = s.to_controller().unwrap();
    let (x, u) = c.equilibrium();
    certify(c.system(), c.family(), c.gain(), x, u, &Tolerance::DEFAULT).unwrap()
}

/// `c` fails `check` at set `set` with a message naming the set.
fn fails_with(c: &Certificate, check: Check, set: Option<usize>) {
    assert!(!c.certified, "{c:#?}");
    let f = c
        .failures
        .iter()
        .find(|f| f.check == check && (set.is_none() || f.set == set))
        .unwrap_or_else(|| panic!("no {check:?} failure at {set:?}: {:#?}", c.failures));
    if let Some(l) = set {
        assert!(f.message.contains(&format!("T^{l}")), "{}", f.message);
    }
    assert!(f.margin > f.tolerance, "{f:?}");
}

fn shifted(p: &HPolytope, dx: f64) -> HPolytope {
    p.translated(&[dx, 0.0]).unwrap()
}

/// `T⁰` with the redundant row `[1, 0]·x ≤ 1e15`, which inflated the old tolerance to
/// `1e7`.
fn with_far_row(p: &HPolytope) -> HPolytope {
    let mut rows = p.rows();
    let mut b = p.b().to_vec();
    rows.push(vec![1.0, 0.0]);
    b.push(1e15);
    HPolytope::from_halfspaces(&rows, &b).unwrap()
}

#[test]
fn untampered_and_harmlessly_edited_families_certify() {
    let d = small_design();
    assert_eq!(
        d.family.status,
        FamilyStatus::Converged,
        "{:?}",
        d.family.status
    );
    let n = d.family.last_index();
    assert!((5..=120).contains(&n), "N = {n}");
    let s = stored(&d);
    let c = s.certify(&Tolerance::DEFAULT).unwrap();
    assert!(c.certified, "{:#?}", c.failures);
    assert!(c.failures.is_empty());
    // the scale is X's extent: σ_X = 20, ε_X = 10·1e-9·20
    assert_eq!(c.scale, 20.0);
    assert_eq!(c.input_scale, 6.0);
    assert!((c.tolerance - 2e-7).abs() < 1e-20, "{}", c.tolerance);
    assert!(c.equilibrium_residual <= 1e-15);
    assert!(c.fixed_point_margin.is_some_and(|m| m <= c.tolerance));
    // a duplicated row changes no set: the geometric certificate still holds …
    let mut dup = s.clone();
    let t3 = &dup.family.sets[3];
    let mut rows = t3.rows();
    let mut b = t3.b().to_vec();
    rows.push(rows[0].clone());
    b.push(b[0]);
    dup.family.sets[3] = HPolytope::from_halfspaces(&rows, &b).unwrap();
    let g = geometric(&dup);
    assert!(g.certified, "{:#?}", g.failures);
    assert_eq!(g.tolerance, c.tolerance);
    // … and the sets are not part of the design hash: the stored file certifies too
    let h = dup.certify(&Tolerance::DEFAULT).unwrap();
    assert!(h.certified, "{:#?}", h.failures);
}

#[test]
fn far_row_in_t0_does_not_inflate_the_tolerance_shifted_t5_fails() {
    let d = small_design();
    let mut s = stored(&d);
    s.family.sets[0] = with_far_row(&s.family.sets[0]);
    // the far row alone is harmless
    let g = geometric(&s);
    assert!(g.certified, "{:#?}", g.failures);
    assert!(
        (g.tolerance - 2e-7).abs() < 1e-20,
        "tolerance {}",
        g.tolerance
    );
    s.family.sets[5] = shifted(&s.family.sets[5], 10.0);
    let g = geometric(&s);
    assert!(
        (g.tolerance - 2e-7).abs() < 1e-20,
        "tolerance {}",
        g.tolerance
    );
    fails_with(&g, Check::Nesting, Some(5));
    assert_eq!(g.first_failure, Some(5));
    // the sets are not hashed: the stored file fails on the geometry alone
    let h = s.certify(&Tolerance::DEFAULT).unwrap();
    fails_with(&h, Check::Nesting, Some(5));
    assert!(h.failures.iter().all(|f| f.check != Check::DesignHash));
}

#[test]
fn far_row_plus_last_set_shifted_outside_x_fails() {
    let d = small_design();
    let mut s = stored(&d);
    let n = s.family.last_index();
    s.family.sets[0] = with_far_row(&s.family.sets[0]);
    s.family.sets[n] = shifted(&s.family.sets[n], 150.0);
    let g = geometric(&s);
    fails_with(&g, Check::StateConstraint, Some(n));
    let f = g
        .failures
        .iter()
        .find(|f| f.check == Check::StateConstraint)
        .unwrap();
    assert!(f.margin > 100.0 && f.message.contains("⊆ X"), "{f:?}");
}

#[test]
fn far_row_plus_huge_boxes_fail() {
    let d = small_design();
    let mut s = stored(&d);
    s.family.sets[0] = with_far_row(&s.family.sets[0]);
    let huge = HPolytope::from_box(&[-2500.0, -2500.0], &[2500.0, 2500.0]).unwrap();
    for l in 1..s.family.sets.len() {
        s.family.sets[l] = huge.clone();
    }
    let g = geometric(&s);
    for l in 1..s.family.sets.len() {
        fails_with(&g, Check::StateConstraint, Some(l));
    }
    assert_eq!(g.first_failure, Some(1));
    assert!(!s.certify(&Tolerance::DEFAULT).unwrap().certified);
}

#[test]
fn wrong_equilibrium_input_fails() {
    let d = small_design();
    let mut s = stored(&d);
    s.u_eq = vec![0.5];
    let g = geometric(&s);
    fails_with(&g, Check::Equilibrium, Some(0));
    // |B·0.5|∞ = 0.5·0.0753…
    assert!((g.equilibrium_residual - 0.5 * d.sys.b()[(1, 0)]).abs() < 1e-12);
    let h = s.certify(&Tolerance::DEFAULT).unwrap();
    let f = h
        .failures
        .iter()
        .find(|f| f.check == Check::DesignHash)
        .unwrap();
    assert!(f.message.contains("u_eq"), "{}", f.message);
}

#[test]
fn truncated_family_still_saying_converged_fails() {
    let d = small_design();
    let mut s = stored(&d);
    let keep = s.family.sets.len() / 2;
    s.family.sets.truncate(keep);
    s.family.targets.truncate(keep - 1);
    s.family.seconds.truncate(keep);
    assert_eq!(s.family.status, FamilyStatus::Converged);
    let g = geometric(&s);
    fails_with(&g, Check::Status, Some(keep - 1));
    assert!(g.fixed_point_margin.is_some_and(|m| m > g.tolerance));
    let msg = &g
        .failures
        .iter()
        .find(|f| f.check == Check::Status)
        .unwrap()
        .message;
    assert!(msg.contains("converged"), "{msg}");
    // everything else about the truncated family holds
    assert_eq!(g.failures.len(), 1, "{:#?}", g.failures);
    // the stored file fails on the status check, not on the hash (sets are not hashed)
    let h = s.certify(&Tolerance::DEFAULT).unwrap();
    fails_with(&h, Check::Status, Some(keep - 1));
    assert!(h.failures.iter().all(|f| f.check != Check::DesignHash));
    // a single set cannot be "converged"
    let mut one = s.clone();
    one.family.sets.truncate(1);
    one.family.targets.clear();
    one.family.seconds.truncate(1);
    fails_with(&geometric(&one), Check::Status, Some(0));
}

#[test]
fn changed_input_set_is_reported_by_the_hash_and_the_scenario_comparison() {
    let d = small_design();
    let mut s = stored(&d);
    // a wider U only makes the geometric checks easier: the hash must catch it
    s.system.u = HPolytope::from_box(&[-12.0], &[12.0]).unwrap();
    let h = s.certify(&Tolerance::DEFAULT).unwrap();
    fails_with(&h, Check::DesignHash, None);
    let f = h
        .failures
        .iter()
        .find(|f| f.check == Check::DesignHash)
        .unwrap();
    assert!(f.message.contains("system.U"), "{}", f.message);
    assert!(!f.message.contains("system.D"), "{}", f.message);
    let sys = s.to_controller().unwrap().system().clone();
    let diff = compare_systems(&sys, &d.sys, &Tolerance::DEFAULT).unwrap();
    assert_eq!(diff.len(), 1, "{diff:?}");
    assert_eq!(diff[0].0, "U");
    assert!(compare_systems(&d.sys, &d.sys, &Tolerance::DEFAULT)
        .unwrap()
        .is_empty());
}

#[test]
fn changed_disturbance_is_reported() {
    let d = small_design();
    let mut s = stored(&d);
    // a smaller D passes every geometric check; the hash names it
    s.system.d = Disturbance::Box(AxisBox::symmetric(&[0.01, 0.01]).unwrap());
    let h = s.certify(&Tolerance::DEFAULT).unwrap();
    let f = h
        .failures
        .iter()
        .find(|f| f.check == Check::DesignHash)
        .unwrap();
    assert!(f.message.contains("system.D"), "{}", f.message);
    // a larger D also fails the robustness and invariance checks
    s.system.d = Disturbance::Box(AxisBox::symmetric(&[0.5, 0.6]).unwrap());
    let g = geometric(&s);
    assert!(!g.certified);
    assert!(g.failures.iter().any(|f| f.check == Check::Robust));
    assert!(g.failures.iter().any(|f| f.check == Check::Invariance));
}

#[test]
fn old_format_and_missing_hash_are_refused_in_words() {
    let d = small_design();
    let s = stored(&d);
    let mut v1 = s.clone();
    v1.format_version = 1;
    let e = v1.to_controller().unwrap_err().to_string();
    assert!(
        e.contains("format_version 1") && e.contains("re-run"),
        "{e}"
    );
    let mut none = s.clone();
    none.design_hash = None;
    let e = none.to_controller().unwrap_err().to_string();
    assert!(e.contains("design_hash"), "{e}");
}
