//! The inverse LQR (`stmpc_engine::inverse_lqr`): weights recovered from gains, checked
//! through the forward LQR, and gains that are no LQR gain refused.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::inverse_lqr::{
    fit_weights, inverse_lqr, inverse_lqr_free_r, printed_tolerance, reproducing_weights,
    WeightStructure,
};
use stmpc_engine::lqr::lqr;
use stmpc_engine::EngineError;

fn max_abs(m: &Mat<f64>) -> f64 {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .fold(0.0f64, |a, (i, j)| a.max(m[(i, j)].abs()))
}

fn axis() -> (Mat<f64>, Mat<f64>) {
    (
        faer::mat![[1.0, 0.1], [0.0, 1.0]],
        faer::mat![[0.005], [0.1]],
    )
}

#[test]
fn diag_2000_10_gives_the_seeds_k0_to_its_printed_digits() {
    // the claim the inverse LQR replaces ("no diagonal Q reproduces K⁰") is false
    let (a, b) = axis();
    let l = lqr(
        &a,
        &b,
        &faer::mat![[2000.0, 0.0], [0.0, 10.0]],
        &faer::mat![[1.0]],
    )
    .unwrap();
    assert_eq!(format!("{:.5}", l.k[(0, 0)]), "-27.30370");
    assert_eq!(format!("{:.5}", l.k[(0, 1)]), "-7.63773");
}

#[test]
fn the_seeds_k0_is_recovered_exactly_by_a_diagonal_q() {
    let (a, b) = axis();
    let k0 = faer::mat![[-27.3037, -7.6377]];
    let w = inverse_lqr(&a, &b, &k0, &faer::mat![[1.0]], WeightStructure::Diagonal).unwrap();
    eprintln!("K⁰ ← Q = {:?}, gain error {:e}", w.q, w.gain_error);
    assert!(w.gain_error < 1e-6, "gain error {}", w.gain_error);
    assert!(w.residual < 1e-6, "residual {}", w.residual);
    assert_eq!(w.q[(0, 1)], 0.0);
    // an independent check: the forward LQR of the recovered weights
    let l = lqr(&a, &b, &w.q, &w.r).unwrap();
    assert!(max_abs(&(&l.k - &k0)) < 1e-6);
}

#[test]
fn the_simplest_weights_of_k0_are_diag_2000_10_per_axis() {
    let (a, b) = axis();
    let k0 = faer::mat![[-27.3037, -7.6377]];
    assert_eq!(printed_tolerance(&k0), 5e-5);
    let (q, err) = fit_weights(&a, &b, &k0, 1.0).unwrap();
    assert_eq!(q, faer::mat![[2000.0, 0.0], [0.0, 10.0]]);
    assert!(err <= 5e-5, "{err}");
    // the 4-state vehicle: per axis the same weights
    let sys = stmpc_engine::thesis::double_integrator([20.0, 15.0], 0.07).unwrap();
    let k4 = faer::mat![[-27.3037, 0.0, -7.6377, 0.0], [0.0, -27.3037, 0.0, -7.6377]];
    let (q4, err4) = fit_weights(sys.a(), sys.b(), &k4, 1.0).unwrap();
    let expect = Mat::from_fn(4, 4, |i, j| match (i == j, i < 2) {
        (true, true) => 2000.0,
        (true, false) => 10.0,
        _ => 0.0,
    });
    assert_eq!(q4, expect);
    assert_eq!(q4, stmpc_engine::thesis::vehicle_q());
    // no "-0.0" in a printed Q
    assert!(!format!("{q4:?}").contains("-0.0"), "{q4:?}");
    assert!(err4 <= 5e-5, "{err4}");
}

fn random_system(rng: &mut StdRng, n: usize, m: usize) -> (Mat<f64>, Mat<f64>) {
    let a = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let b = Mat::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
    (a, b)
}

#[test]
fn random_diagonal_lqr_gains_are_recovered() {
    let mut rng = StdRng::seed_from_u64(16);
    let mut checked = 0;
    while checked < 20 {
        let n = rng.random_range(1..=4);
        let m = rng.random_range(1..=2);
        let (a, b) = random_system(&mut rng, n, m);
        let q = Mat::from_fn(n, n, |i, j| {
            if i == j {
                10f64.powf(rng.random_range(-1.0..2.0))
            } else {
                0.0
            }
        });
        let r = Mat::<f64>::identity(m, m);
        let Ok(l) = lqr(&a, &b, &q, &r) else {
            continue; // not stabilisable
        };
        let w = inverse_lqr(&a, &b, &l.k, &r, WeightStructure::Diagonal).unwrap();
        assert!(
            w.gain_error < 1e-6 * max_abs(&l.k).max(1.0),
            "n = {n}, m = {m}: gain error {} for K = {:?}",
            w.gain_error,
            l.k
        );
        checked += 1;
    }
}

#[test]
fn random_full_lqr_gains_are_recovered() {
    let mut rng = StdRng::seed_from_u64(17);
    let mut checked = 0;
    while checked < 20 {
        let n = rng.random_range(2..=3);
        let (a, b) = random_system(&mut rng, n, 1);
        // Q = LLᵀ + I, diagonally dominant for n = 3 (inside the cone searched there)
        let lower = Mat::from_fn(n, n, |i, j| {
            if j <= i {
                rng.random_range(-1.0..1.0)
            } else {
                0.0
            }
        });
        let mut q = &lower * lower.transpose();
        for i in 0..n {
            q[(i, i)] += n as f64;
        }
        let r = faer::mat![[1.0]];
        let Ok(l) = lqr(&a, &b, &q, &r) else {
            continue;
        };
        let w = inverse_lqr(&a, &b, &l.k, &r, WeightStructure::Full).unwrap();
        assert!(
            w.gain_error < 1e-6 * max_abs(&l.k).max(1.0),
            "n = {n}: gain error {}",
            w.gain_error
        );
        let simple = reproducing_weights(&a, &b, &l.k, &r, 1e-6).unwrap();
        assert!(simple.gain_error <= 1e-6);
        checked += 1;
    }
}

#[test]
fn gains_of_a_non_identity_r_are_recovered_with_r_free() {
    let mut rng = StdRng::seed_from_u64(18);
    let mut checked = 0;
    let mut missed_with_identity = 0;
    while checked < 10 {
        let n = rng.random_range(2..=4);
        let (a, b) = random_system(&mut rng, n, 2);
        let q = Mat::from_fn(n, n, |i, j| {
            if i == j {
                rng.random_range(0.5..5.0)
            } else {
                0.0
            }
        });
        let r = faer::mat![[1.0, 0.0], [0.0, 10f64.powf(rng.random_range(1.0..2.0))]];
        let Ok(l) = lqr(&a, &b, &q, &r) else {
            continue;
        };
        let w = inverse_lqr_free_r(&a, &b, &l.k, WeightStructure::Diagonal).unwrap();
        assert!(
            w.gain_error < 1e-6 * max_abs(&l.k).max(1.0),
            "n = {n}: gain error {} (R found {:?})",
            w.gain_error,
            w.r
        );
        assert!(w.r[(0, 0)] >= 1.0 - 1e-9 && w.r[(1, 1)] >= 1.0 - 1e-9);
        let fixed = inverse_lqr(
            &a,
            &b,
            &l.k,
            &Mat::identity(2, 2),
            WeightStructure::Diagonal,
        )
        .unwrap();
        if fixed.gain_error > 1e-4 {
            missed_with_identity += 1;
        }
        checked += 1;
    }
    // R = I cannot stand in for R = diag(1, 10…100) in general
    assert!(missed_with_identity > 0);
}

#[test]
fn a_destabilising_gain_is_refused() {
    let (a, b) = axis();
    for k in [faer::mat![[0.0, 0.0]], faer::mat![[10.0, 5.0]]] {
        let e = inverse_lqr(&a, &b, &k, &faer::mat![[1.0]], WeightStructure::Full).unwrap_err();
        assert!(
            matches!(e, EngineError::GainNotStabilising { spectral_radius } if spectral_radius >= 1.0),
            "{e}"
        );
        assert!(e.to_string().contains("no LQR gain"), "{e}");
    }
}

#[test]
fn a_stabilising_gain_that_no_weights_produce_is_refused() {
    // x⁺ = 0.5x + u: LQR gains are −0.5p/(1 + p) ∈ (−0.5, 0]; k = 0.3 stabilises
    // (|0.5 + 0.3| < 1) but is no LQR gain
    let (a, b) = (faer::mat![[0.5]], faer::mat![[1.0]]);
    let e = reproducing_weights(&a, &b, &faer::mat![[0.3]], &faer::mat![[1.0]], 1e-6).unwrap_err();
    assert!(
        matches!(e, EngineError::NotInverseOptimal { gain_error, .. } if gain_error > 0.1),
        "{e}"
    );
    // a gain inside the range is reproduced
    let w = reproducing_weights(&a, &b, &faer::mat![[-0.25]], &faer::mat![[1.0]], 1e-9).unwrap();
    assert!(w.gain_error <= 1e-9, "{}", w.gain_error);
}

#[test]
fn bad_shapes_and_values_are_errors() {
    let (a, b) = axis();
    let r = faer::mat![[1.0]];
    let e = inverse_lqr(&a, &b, &faer::mat![[1.0]], &r, WeightStructure::Diagonal).unwrap_err();
    assert!(matches!(e, EngineError::Shape { what: "K", .. }), "{e}");
    let e = inverse_lqr(
        &a,
        &b,
        &faer::mat![[f64::NAN, 1.0]],
        &r,
        WeightStructure::Diagonal,
    )
    .unwrap_err();
    assert!(matches!(e, EngineError::NonFinite { what: "K", .. }), "{e}");
    let k = faer::mat![[-27.3037, -7.6377]];
    let e = reproducing_weights(&a, &b, &k, &r, 0.0).unwrap_err();
    assert!(matches!(e, EngineError::InvalidSetting { .. }), "{e}");
}
