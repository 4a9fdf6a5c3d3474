//! A family file cannot loosen its own certificate: the verifier and the loader use
//! their own tolerance policy, never the file's `family.numerics`, and the stored status
//! must agree with the stored design settings (a truncated family fails).
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use stmpc_engine::certify::{certify, Check};
use stmpc_engine::design::Design;
use stmpc_engine::family::{FamilySettings, FamilyStatus};
use stmpc_engine::stored::StoredController;
use stmpc_geometry::{HPolytope, Tolerance};

/// The grid generator on `X = [−20, 20] × [−6, 6]`, `N = 12` (reached).
fn stored(n: usize) -> StoredController {
    let sys = stmpc_engine::seed::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-20.0, -6.0], &[20.0, 6.0]).unwrap())
        .unwrap();
    let d = Design::new(sys)
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .require(HPolytope::from_box(&[-20.0, -0.8], &[20.0, 0.8]).unwrap())
        .family(FamilySettings::fixed(n))
        .build()
        .unwrap();
    let s = StoredController::from_designed(&d);
    StoredController::from_json_str(&s.to_json_string().unwrap()).unwrap()
}

/// `p` with its row `i` moved outwards by `by`.
fn loosened(p: &HPolytope, i: usize, by: f64) -> HPolytope {
    let mut b = p.b().to_vec();
    b[i] += by;
    HPolytope::from_halfspaces(&p.rows(), &b).unwrap()
}

#[test]
fn a_file_that_loosens_its_own_tolerance_does_not_certify() {
    let mut s = stored(12);
    assert_eq!(s.family.status, FamilyStatus::ReachedN);
    assert!(s.certify(&Tolerance::DEFAULT).unwrap().certified);
    // the attack: a wide tolerance in the file (and in its settings, resealed so that
    // the hash matches), and one facet of T⁶ moved out by 0.5
    let loose = Tolerance::DEFAULT.scaled(1e6);
    s.family.numerics.tol = loose;
    let mut settings = s.design_settings.clone().unwrap();
    settings.family.numerics.tol = loose;
    let mut s = s.with_design_settings(settings);
    s.family.sets[6] = loosened(&s.family.sets[6], 0, 0.5);
    assert!(s.design_hash_mismatches().is_empty());
    // under the file's own tolerance (what the verifier used to take) it would pass
    let c = s.to_controller_with(&loose).unwrap();
    let (x, u) = c.equilibrium();
    let lax = certify(c.system(), &s.family, c.gain(), x, u, &loose).unwrap();
    assert!(lax.certified, "{:?}", lax.failures);
    // the verifier's own policy rejects it, and reports the file's eps beside its own
    let cert = s.certify(&Tolerance::DEFAULT).unwrap();
    assert!(!cert.certified);
    assert!(
        cert.failures
            .iter()
            .any(|f| f.check == Check::Pre && f.set == Some(7)
                || f.check == Check::Nesting && f.set == Some(6)
                || f.check == Check::Pre && f.set == Some(6)),
        "{:#?}",
        cert.failures
    );
    assert_eq!((cert.eps, cert.family_eps), (1e-9, loose.eps));
    // the loader pads membership by its own policy, not the file's
    let ctrl = s.to_controller().unwrap();
    assert_eq!(*ctrl.tolerance(), Tolerance::DEFAULT);
}

#[test]
fn numerics_edited_after_the_design_are_a_hash_failure() {
    let mut s = stored(4);
    s.family.numerics.tol = Tolerance::DEFAULT.scaled(1e6);
    let cert = s.certify(&Tolerance::DEFAULT).unwrap();
    let f = cert
        .failures
        .iter()
        .find(|f| f.check == Check::DesignHash)
        .unwrap_or_else(|| panic!("{:#?}", cert.failures));
    assert!(f.message.contains("family.numerics"), "{}", f.message);
}

#[test]
fn a_truncated_family_does_not_certify_and_says_what_it_covers() {
    let full = stored(30);
    let c = full.certify(&Tolerance::DEFAULT).unwrap();
    assert!(c.certified, "{:?}", c.failures);
    assert_eq!((c.coverage.n, c.coverage.max_sets), (30, Some(30)));
    assert!(
        c.coverage.to_string().contains("max_sets = 30"),
        "{}",
        c.coverage
    );
    // cut to T⁰ … T⁹: every remaining set is right, but "reached N" is not
    let mut cut = full.clone();
    cut.family.sets.truncate(10);
    cut.family.tilde.truncate(9);
    cut.family.seconds.truncate(10);
    let c = cut.certify(&Tolerance::DEFAULT).unwrap();
    assert!(!c.certified);
    let f = c
        .failures
        .iter()
        .find(|f| f.check == Check::Status)
        .unwrap_or_else(|| panic!("{:#?}", c.failures));
    assert!(f.message.contains("truncated"), "{}", f.message);
    assert_eq!((c.coverage.n, c.coverage.max_sets), (9, Some(30)));
    // a status that claims more than the settings asked for fails as well
    let mut capped = full.clone();
    capped.family.status = FamilyStatus::FacetCap {
        facets: capped.family.sets[30].n_rows(),
    };
    let capped = capped.resealed();
    let c = capped.certify(&Tolerance::DEFAULT).unwrap();
    assert!(
        c.failures
            .iter()
            .any(|f| f.check == Check::Status && f.message.contains("facet_cap")),
        "{:#?}",
        c.failures
    );
}

/// `certified` records the verifier's certificate in the file, outside the design hash;
/// the record survives a JSON round trip, and a recorded `certified: true` on a family
/// whose set was moved out does not make `certify` pass (it never reads the record).
#[test]
fn the_recorded_certificate_is_kept_but_never_trusted() {
    let s = stored(12);
    let hash = s.design_hash.clone();
    let (with, c) = s
        .certified(None, stmpc_engine::certify::Method::Fast)
        .unwrap();
    assert!(c.certified);
    assert_eq!(c.eps, Tolerance::DEFAULT.eps);
    assert_eq!(with.certificate.as_ref(), Some(&c));
    assert_eq!(with.design_hash, hash, "the record is outside the hash");
    let back = StoredController::from_json_str(&with.to_json_string().unwrap()).unwrap();
    assert_eq!(back.certificate.as_ref(), Some(&c));
    assert!(back.design_hash_mismatches().is_empty());
    // a set moved out by 0.5, the recorded certificate left saying "certified"
    let mut bad = back.clone();
    bad.family.sets[6] = loosened(&bad.family.sets[6], 0, 0.5);
    assert!(bad.certificate.as_ref().is_some_and(|c| c.certified));
    assert!(!bad.certify(&Tolerance::DEFAULT).unwrap().certified);
    // and the verifier's policy refuses an eps that is not a positive finite number
    for eps in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = stmpc_engine::certify::verifier_tolerance(Some(eps)).unwrap_err();
        assert!(e.to_string().contains("eps"), "{e}");
    }
}
