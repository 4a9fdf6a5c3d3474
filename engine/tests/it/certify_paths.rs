//! The fast certificate ([`Method::Fast`]) against the reference LP path
//! ([`Method::Lp`]): the same verdicts and margins within the tolerance on random
//! families in n = 2…6, m = 1…3 (sets, targets and systems drawn at random, so that
//! every check has margins of both signs), harmless edits pass on both paths, and a
//! grown set, a grown target and a shifted set fail on both.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common;

use faer::Mat;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::certify::{certify_with, Certificate, Method};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::{Family, FamilySettings, FamilyStatus, PreMethod};
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope, Support, Tolerance};

const TOL: Tolerance = Tolerance::DEFAULT;

fn boxed(n: usize, r: f64) -> HPolytope {
    HPolytope::from_box(&vec![-r; n], &vec![r; n]).unwrap()
}

/// A random polytope of `2n + 2` rows with offsets near `r`, intersected with a box.
fn random_set(n: usize, r: f64, rng: &mut StdRng) -> HPolytope {
    let mut rows = Vec::new();
    let mut b = Vec::new();
    for _ in 0..(2 * n + 2) {
        rows.push(
            (0..n)
                .map(|_| 2.0 * rng.random::<f64>() - 1.0)
                .collect::<Vec<f64>>(),
        );
        b.push(r * (0.7 + 0.6 * rng.random::<f64>()));
    }
    HPolytope::from_halfspaces(&rows, &b)
        .unwrap()
        .intersection(&boxed(n, 1.5 * r))
        .unwrap()
        .minimized()
        .unwrap()
}

/// `T ⊖ D` row by row (the rows of `T`, offsets lowered by `h_D`).
fn row_wise_tilde(t: &HPolytope, d: &Disturbance) -> HPolytope {
    let b: Vec<f64> = t
        .halfspaces()
        .map(|(a, b)| b - d.support_value(a).unwrap())
        .collect();
    HPolytope::from_halfspaces(&t.rows(), &b).unwrap()
}

struct Case {
    sys: LtiSystem,
    family: Family,
    k: Mat<f64>,
}

/// A random system and a family of growing random sets with row-wise targets (some
/// sets nested, some not; most vertices reach their target, some do not).
fn random_case(n: usize, m: usize, seed: u64) -> Case {
    let mut rng = StdRng::seed_from_u64(seed);
    let a = Mat::from_fn(n, n, |i, j| {
        f64::from(u8::from(i == j)) * 0.9 + 0.2 * (2.0 * rng.random::<f64>() - 1.0)
    });
    let b = Mat::from_fn(n, m, |_, _| 2.0 * rng.random::<f64>() - 1.0);
    let d = Disturbance::Box(AxisBox::symmetric(&vec![0.01; n]).unwrap());
    let sys = LtiSystem::new(a, b, boxed(n, 3.0), boxed(m, 1.0), d).unwrap();
    let mut sets = vec![random_set(n, 0.3, &mut rng)];
    let mut targets = Vec::new();
    for l in 1..4 {
        targets.push(row_wise_tilde(&sets[l - 1], sys.disturbance()));
        sets.push(random_set(n, 0.3 + 0.35 * l as f64, &mut rng));
    }
    let family = Family {
        sets,
        targets,
        status: FamilyStatus::ReachedN,
        nested: true,
        method: PreMethod::Lifted,
        seconds: vec![0.0; 4],
        numerics: Default::default(),
        lifted_from: None,
        inner: Vec::new(),
    };
    let k = Mat::from_fn(m, n, |_, _| 0.1 * (2.0 * rng.random::<f64>() - 1.0));
    Case { sys, family, k }
}

fn both(c: &Case) -> (Certificate, Certificate) {
    let (n, m) = (c.sys.n(), c.sys.m());
    let run = |method| {
        certify_with(
            &c.sys,
            &c.family,
            &c.k,
            &vec![0.0; n],
            &vec![0.0; m],
            &TOL,
            method,
        )
        .unwrap()
    };
    (run(Method::Fast), run(Method::Lp))
}

/// Margins of both signs agree within the certificate's tolerance, and so do the
/// verdicts and the failing checks.
fn assert_agree(fast: &Certificate, lp: &Certificate) {
    let tol = fast.tolerance;
    for (what, f, r) in [
        ("state", fast.state_margin, lp.state_margin),
        ("nesting", fast.nesting_margin, lp.nesting_margin),
        ("robust", fast.robust_margin, lp.robust_margin),
        ("pre", fast.pre_margin, lp.pre_margin),
        ("invariance", fast.invariance_margin, lp.invariance_margin),
        ("input", fast.input_margin, lp.input_margin),
    ] {
        assert!(
            (f - r).abs() <= tol || (f == r),
            "{what}: fast {f:e}, reference {r:e} (tolerance {tol:e})"
        );
    }
    assert_eq!(fast.certified, lp.certified, "{fast:#?}\n{lp:#?}");
    let checks = |c: &Certificate| {
        let mut v: Vec<_> = c.failures.iter().map(|f| (f.check, f.set)).collect();
        v.sort_by_key(|(c, s)| (format!("{c:?}"), *s));
        v
    };
    assert_eq!(checks(fast), checks(lp));
    assert_eq!(fast.vertices_checked, lp.vertices_checked);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn fast_and_reference_paths_agree_on_random_families(
        n in 2usize..=6,
        m in 1usize..=3,
        seed in 0u64..1_000_000,
    ) {
        let m = m.min(n);
        let c = random_case(n, m, seed);
        let (fast, lp) = both(&c);
        assert_agree(&fast, &lp);
    }
}

/// The grid family (2-D, m = 1, 40 sets) and the vehicle family (4-D, m = 2, 6 sets):
/// both
/// paths certify, harmless edits (rows permuted, a duplicated row, a redundant row)
/// keep them certified, and a grown set, a grown target and a shifted set fail on both.
#[test]
fn edits_are_judged_alike_by_both_paths() {
    let grid = common::design(
        common::grid_system(0.1),
        Mat::identity(2, 2),
        Mat::identity(1, 1),
        &HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap(),
        &FamilySettings::fixed(40),
    );
    let vehicle = common::design(
        common::vehicle_system([20.0, 15.0], 0.07),
        common::vehicle_q(),
        Mat::identity(2, 2),
        &HPolytope::universe(4).unwrap(),
        &FamilySettings::fixed(6),
    );
    for d in [grid, vehicle] {
        let case = Case {
            sys: d.sys.clone(),
            family: d.family.clone(),
            k: d.k.clone(),
        };
        let (fast, lp) = both(&case);
        assert!(fast.certified && lp.certified, "{:?}", fast.failures);
        assert_agree(&fast, &lp);
        let l = case.family.sets.len() / 2;
        let edit = |f: &dyn Fn(&mut Family)| {
            let mut c = Case {
                sys: case.sys.clone(),
                family: case.family.clone(),
                k: case.k.clone(),
            };
            f(&mut c.family);
            both(&c)
        };
        let set = |family: &mut Family, l: usize, rows: Vec<Vec<f64>>, b: Vec<f64>| {
            family.sets[l] = HPolytope::from_halfspaces(&rows, &b).unwrap();
        };
        // harmless: permuted rows, a duplicated row, a redundant row
        let harmless: [&dyn Fn(&mut Family); 3] = [
            &|f| {
                let (mut rows, mut b) = (f.sets[l].rows(), f.sets[l].b().to_vec());
                rows.reverse();
                b.reverse();
                set(f, l, rows, b);
            },
            &|f| {
                let (mut rows, mut b) = (f.sets[l].rows(), f.sets[l].b().to_vec());
                rows.push(rows[0].clone());
                b.push(b[0]);
                set(f, l, rows, b);
            },
            &|f| {
                let (mut rows, mut b) = (f.sets[l].rows(), f.sets[l].b().to_vec());
                rows.push(rows[0].clone());
                b.push(b[0] + 1.0);
                set(f, l, rows, b);
            },
        ];
        for (i, h) in harmless.iter().enumerate() {
            let (fast, lp) = edit(*h);
            assert!(
                fast.certified && lp.certified,
                "harmless edit {i}: {:?}",
                fast.failures
            );
        }
        // harmful: one facet of Tˡ moved out by 5 % of the scale, one of T̃ˡ⁻¹ moved
        // out, and Tˡ shifted
        let scale = case.family.sets[l].scale();
        let harmful: [&dyn Fn(&mut Family); 3] = [
            &|f| {
                let (rows, mut b) = (f.sets[l].rows(), f.sets[l].b().to_vec());
                b[0] += 0.05 * scale;
                set(f, l, rows, b);
            },
            &|f| {
                let t = &f.targets[l - 1];
                let (rows, mut b) = (t.rows(), t.b().to_vec());
                b[0] += 0.05 * t.scale();
                f.targets[l - 1] = HPolytope::from_halfspaces(&rows, &b).unwrap();
            },
            &|f| {
                let shift: Vec<f64> = (0..f.sets[l].dim()).map(|_| 0.05 * scale).collect();
                f.sets[l] = f.sets[l].translated(&shift).unwrap();
            },
        ];
        for (i, h) in harmful.iter().enumerate() {
            let (fast, lp) = edit(*h);
            assert!(
                !fast.certified && !lp.certified,
                "harmful edit {i} certified"
            );
            assert_agree(&fast, &lp);
        }
    }
}
