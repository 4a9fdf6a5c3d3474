//! The n-D inverse-map path ([`PreMethod::Minkowski`]) against the lifted
//! Fourier–Motzkin path, which shares no code with it: one step on random systems and
//! degenerate targets in 3–5-D, and whole families on coupled benchmark systems, which
//! are then certified.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::certify::certify;
use stmpc_engine::design::{Design, NoProgress, TerminalSpec};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{controllable_family, one_step, FamilySettings, PreMethod};
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope, Support, Tolerance};

const TOL: Tolerance = Tolerance::DEFAULT;

fn boxed(n: usize, r: f64) -> HPolytope {
    HPolytope::from_box(&vec![-r; n], &vec![r; n]).unwrap()
}

fn system(a: Mat<f64>, b: Mat<f64>, x: f64, u: f64, d: f64) -> LtiSystem {
    let (n, m) = (a.nrows(), b.ncols());
    LtiSystem::new(
        a,
        b,
        boxed(n, x),
        boxed(m, u),
        Disturbance::Box(AxisBox::symmetric(&vec![d; n]).unwrap()),
    )
    .unwrap()
}

fn random_system(n: usize, m: usize, seed: u64) -> LtiSystem {
    let mut r = StdRng::seed_from_u64(seed);
    let a = Mat::from_fn(n, n, |i, j| {
        f64::from(u8::from(i == j)) + 0.3 * (2.0 * r.random::<f64>() - 1.0) / (n as f64).sqrt()
    });
    let b = Mat::from_fn(n, m, |_, _| 2.0 * r.random::<f64>() - 1.0);
    system(a, b, 4.0, 1.0, 0.02)
}

/// The triple integrator sampled at 0.1 s.
fn chain3() -> LtiSystem {
    let ac = Mat::from_fn(3, 3, |i, j| f64::from(u8::from(j == i + 1)));
    let bc = Mat::from_fn(3, 1, |i, _| f64::from(u8::from(i == 2)));
    let (a, b) = LtiSystem::discretize(&ac, &bc, 0.1).unwrap();
    system(a, b, 5.0, 1.0, 0.002)
}

/// The largest support-function gap over random directions, relative to the scale.
fn support_gap(p: &HPolytope, q: &HPolytope, seed: u64) -> f64 {
    let mut r = StdRng::seed_from_u64(seed);
    let n = p.dim();
    (0..60)
        .map(|_| {
            let d: Vec<f64> = (0..n).map(|_| 2.0 * r.random::<f64>() - 1.0).collect();
            let (hp, hq) = (p.support_value(&d).unwrap(), q.support_value(&d).unwrap());
            (hp - hq).abs() / (1.0 + hp.abs().max(hq.abs()))
        })
        .fold(0.0, f64::max)
}

fn targets(n: usize, seed: u64) -> Vec<(&'static str, HPolytope)> {
    let mut r = StdRng::seed_from_u64(seed);
    let mut rows = Vec::new();
    let mut b = Vec::new();
    for _ in 0..(2 * n + 2) {
        let d: Vec<f64> = (0..n).map(|_| 2.0 * r.random::<f64>() - 1.0).collect();
        rows.push(d);
        b.push(0.8 + 0.4 * r.random::<f64>());
    }
    let random = HPolytope::from_halfspaces(&rows, &b)
        .unwrap()
        .intersection(&boxed(n, 1.5))
        .unwrap();
    // a simplex around the origin: −xᵢ ≤ 1, Σxᵢ ≤ 1
    let mut srows: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| -f64::from(u8::from(i == j))).collect())
        .collect();
    srows.push(vec![1.0; n]);
    let simplex = HPolytope::from_halfspaces(&srows, &vec![1.0; n + 1]).unwrap();
    // a prism: a triangle in the first two coordinates times a box, with a repeated row
    let mut prows = vec![vec![0.0; n]; 3];
    prows[0][0] = -1.0;
    prows[1][1] = -1.0;
    prows[2][0] = 1.0;
    prows[2][1] = 1.0;
    let mut pb = vec![1.0, 1.0, 1.0];
    prows.push(prows[2].clone());
    pb.push(1.0);
    let prism = HPolytope::from_halfspaces(&prows, &pb)
        .unwrap()
        .intersection(&boxed(n, 1.0))
        .unwrap();
    vec![
        ("box", boxed(n, 1.0)),
        ("simplex", simplex),
        ("prism", prism),
        ("random", random),
    ]
}

#[test]
fn one_step_equals_the_lifted_path_in_3_to_5_d() {
    for n in 3..=5 {
        for m in 1..=2 {
            for seed in 0..2u64 {
                let sys = random_system(n, m, 10 * n as u64 + seed);
                for (name, t) in targets(n, seed) {
                    let (tm, pm) = one_step(&sys, &t, PreMethod::Minkowski, &TOL).unwrap();
                    let (tl, pl) = one_step(&sys, &t, PreMethod::Lifted, &TOL).unwrap();
                    let what = format!("n = {n}, m = {m}, seed {seed}, {name}");
                    assert!(support_gap(&tm, &tl, seed) < 1e-7, "T ⊖ D, {what}");
                    assert!(support_gap(&pm, &pl, seed) < 1e-7, "Pre, {what}");
                    let minimal = pm.minimized().unwrap();
                    assert_eq!(pm.n_rows(), minimal.n_rows(), "not minimal, {what}");
                }
            }
        }
    }
}

#[test]
fn auto_takes_minkowski_when_a_is_invertible_and_lifted_when_singular() {
    let t0 = boxed(3, 0.05);
    let settings = FamilySettings::fixed(3);
    let fam = controllable_family(&chain3(), &t0, &settings, &mut |_| true).unwrap();
    assert_eq!(fam.method, PreMethod::Minkowski);
    // a pure delay: A singular
    let a = Mat::from_fn(3, 3, |i, j| f64::from(u8::from(i == j + 1)));
    let b = Mat::from_fn(3, 1, |i, _| f64::from(u8::from(i == 0)));
    let delay = system(a, b, 5.0, 1.0, 0.01);
    let fam = controllable_family(&delay, &boxed(3, 0.5), &settings, &mut |_| true).unwrap();
    assert_eq!(fam.method, PreMethod::Lifted);
    let forced = FamilySettings {
        method: PreMethod::Minkowski,
        ..settings
    };
    let err = controllable_family(&delay, &boxed(3, 0.5), &forced, &mut |_| true).unwrap_err();
    assert!(err.to_string().contains("invertible A"), "{err}");
}

#[test]
fn chain3_family_equals_the_lifted_family_and_is_certified() {
    let sys = chain3();
    let designed = Design::new(sys.clone())
        .lqr(Mat::identity(3, 3), Mat::identity(1, 1))
        .terminal(TerminalSpec::MaxRpi { max_iter: 200 })
        .require(boxed(3, 5.0))
        .family(FamilySettings::fixed(12))
        .build(&mut NoProgress)
        .unwrap();
    let fam = designed.controller.family();
    assert_eq!(fam.method, PreMethod::Minkowski);
    assert!(fam.nested);
    let lifted = controllable_family(
        &sys,
        &fam.sets[0],
        &FamilySettings {
            max_sets: 12,
            method: PreMethod::Lifted,
            ..Default::default()
        },
        &mut |_| true,
    )
    .unwrap();
    for l in 0..=12 {
        assert!(
            support_gap(&fam.sets[l], &lifted.sets[l], l as u64) < 1e-7,
            "set {l}"
        );
    }
    let cert = certify(&sys, fam, &designed.gain, &[0.0; 3], &[0.0], &TOL).unwrap();
    assert!(cert.certified, "{cert:?}");
    // one set grown by 1 % in one facet's offset is refused
    let mut bad = fam.clone();
    let s = &bad.sets[6];
    let mut b = s.b().to_vec();
    b[0] += 0.01 * b[0].abs().max(1e-3);
    bad.sets[6] = HPolytope::from_halfspaces(&s.rows(), &b).unwrap();
    let cert = certify(&sys, &bad, &designed.gain, &[0.0; 3], &[0.0], &TOL).unwrap();
    assert!(!cert.certified);
}
