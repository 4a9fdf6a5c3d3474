//! The n-D inverse-map path ([`PreMethod::Minkowski`]) against the lifted
//! Fourier–Motzkin path, which shares no code with it: one step on random systems and
//! degenerate targets in 3–5-D, and whole families on coupled benchmark systems, which
//! are then certified.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::certify::certify;
use stmpc_engine::design::{Design, TerminalSpec};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::FamilyProgress;
use stmpc_engine::family::{
    controllable_family, one_step, Budget, FamilySettings, FamilyStatus, InnerMode, PreMethod,
    VERTICES_PER_BUDGET_FACET,
};
use stmpc_engine::progress::{NoProgress, Progress, StageProgress};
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
    let fam = controllable_family(&chain3(), &t0, &settings, &mut NoProgress).unwrap();
    assert_eq!(fam.method, PreMethod::Minkowski);
    // a pure delay: A singular
    let a = Mat::from_fn(3, 3, |i, j| f64::from(u8::from(i == j + 1)));
    let b = Mat::from_fn(3, 1, |i, _| f64::from(u8::from(i == 0)));
    let delay = system(a, b, 5.0, 1.0, 0.01);
    let fam = controllable_family(&delay, &boxed(3, 0.5), &settings, &mut NoProgress).unwrap();
    assert_eq!(fam.method, PreMethod::Lifted);
    let forced = FamilySettings {
        method: PreMethod::Minkowski,
        ..settings
    };
    let err = controllable_family(&delay, &boxed(3, 0.5), &forced, &mut NoProgress).unwrap_err();
    assert!(err.to_string().contains("invertible A"), "{err}");
}

/// Every report of a [`Progress`] arrives on the thread that started the family, the
/// stage reports of the workers inside each step included (the Minkowski and the lifted
/// path), in order with the sets; a progress that does not want the stages gets none,
/// and the family is the same either way.
#[test]
fn stage_reports_of_every_step_reach_the_calling_thread() {
    struct Seen {
        caller: std::thread::ThreadId,
        elsewhere: usize,
        stage_steps: Vec<usize>,
        sets: Vec<usize>,
        wants: bool,
    }
    impl Progress for Seen {
        fn set(&mut self, p: &FamilyProgress<'_>) -> bool {
            self.elsewhere += usize::from(std::thread::current().id() != self.caller);
            self.sets.push(p.index);
            true
        }
        fn stage(&mut self, p: &StageProgress) {
            self.elsewhere += usize::from(std::thread::current().id() != self.caller);
            // a stage of step l comes after T^{l-1} and before T^l
            assert_eq!(
                self.sets.len() + 1,
                p.index.max(1),
                "{p:?} after {:?}",
                self.sets
            );
            self.stage_steps.push(p.index);
        }
        fn wants_stages(&self) -> bool {
            self.wants
        }
    }
    let sys = chain3();
    let t0 = Design::new(sys.clone())
        .lqr(Mat::identity(3, 3), Mat::identity(1, 1))
        .terminal(TerminalSpec::MaxRpi { max_iter: 200 })
        .require(boxed(3, 5.0))
        .prepare()
        .unwrap()
        .terminal
        .set;
    for method in [PreMethod::Minkowski, PreMethod::Lifted] {
        let settings = FamilySettings {
            method,
            numerics: stmpc_geometry::Numerics::default().with_threads(Some(2)),
            ..FamilySettings::fixed(3)
        };
        let run = |wants: bool| {
            let mut seen = Seen {
                caller: std::thread::current().id(),
                elsewhere: 0,
                stage_steps: Vec::new(),
                sets: Vec::new(),
                wants,
            };
            let fam = controllable_family(&sys, &t0, &settings, &mut seen).unwrap();
            (fam, seen)
        };
        let (with, seen) = run(true);
        assert_eq!(with.method, method);
        assert_eq!(seen.elsewhere, 0, "{method:?}");
        assert_eq!(seen.sets, [1, 2, 3], "{method:?}");
        for l in 1..=3 {
            assert!(
                seen.stage_steps.contains(&l),
                "{method:?}: no stage of step {l}"
            );
        }
        let (without, quiet) = run(false);
        assert!(quiet.stage_steps.is_empty());
        assert_eq!(without.sets, with.sets, "{method:?}");
    }
}

#[test]
fn chain3_family_equals_the_lifted_family_and_is_certified() {
    let sys = chain3();
    let designed = Design::new(sys.clone())
        .lqr(Mat::identity(3, 3), Mat::identity(1, 1))
        .terminal(TerminalSpec::MaxRpi { max_iter: 200 })
        .require(boxed(3, 5.0))
        .family(FamilySettings::fixed(12))
        .build()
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
        &mut NoProgress,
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

/// `vehicle4_coupled` (the scenario's system): drag and a yaw-rate coupling between
/// the velocity axes, T_s = 0.1 s.
fn vehicle4() -> LtiSystem {
    let ac = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 2) | (1, 3) => 1.0,
        (2, 2) | (3, 3) => -0.1,
        (2, 3) => 0.2,
        (3, 2) => -0.2,
        _ => 0.0,
    });
    let bc = Mat::from_fn(4, 2, |i, j| f64::from(u8::from(i == j + 2)));
    let (a, b) = LtiSystem::discretize(&ac, &bc, 0.1).unwrap();
    LtiSystem::new(
        a,
        b,
        HPolytope::from_box(&[-20.0, -20.0, -5.0, -5.0], &[20.0, 20.0, 5.0, 5.0]).unwrap(),
        boxed(2, 2.0),
        Disturbance::Box(AxisBox::symmetric(&[0.005, 0.005, 0.01, 0.01]).unwrap()),
    )
    .unwrap()
}

fn vehicle4_design(settings: FamilySettings) -> stmpc_engine::design::Designed {
    Design::new(vehicle4())
        .lqr(Mat::identity(4, 4), Mat::identity(2, 2))
        .terminal(TerminalSpec::auto())
        .family(settings)
        .build()
        .unwrap()
}

#[test]
#[ignore = "measurement: cargo test --release -p stmpc-engine --test it nd_families:: -- --ignored --nocapture"]
fn measure_vehicle4_under_budgets() {
    let budgets: Vec<Option<usize>> = std::env::var("BUDGETS")
        .unwrap_or_else(|_| "200".into())
        .split(',')
        .map(|b| b.parse().ok())
        .collect();
    for budget in budgets {
        let t = std::time::Instant::now();
        /// Prints each stage of each step once, with the seconds since the start.
        struct Stages(std::time::Instant, String);
        impl Progress for Stages {
            fn stage(&mut self, p: &StageProgress) {
                if self.1 != p.stage {
                    eprintln!(
                        "{:8.2} s T^{} {} {}/{}",
                        self.0.elapsed().as_secs_f64(),
                        p.index,
                        p.stage,
                        p.done,
                        p.total
                    );
                    self.1 = p.stage.to_string();
                }
            }
            fn wants_stages(&self) -> bool {
                true
            }
        }
        let d = Design::new(vehicle4())
            .lqr(Mat::identity(4, 4), Mat::identity(2, 2))
            .terminal(TerminalSpec::auto())
            .family(FamilySettings {
                facet_budget: budget,
                time_budget_s: Some(60.0),
                ..FamilySettings::fixed(30)
            })
            .build_with(&mut Stages(t, String::new()))
            .unwrap();
        let fam = d.controller.family();
        let facets: Vec<usize> = fam.sets.iter().map(|s| s.n_rows()).collect();
        println!(
            "budget {budget:?}: N = {} in {:.2} s, {:?}, facets {facets:?}",
            fam.last_index(),
            t.elapsed().as_secs_f64(),
            fam.status
        );
        for r in &fam.inner {
            println!(
                "  T^{}: {} {} facets / {} vertices -> {} facets / {} vertices, ratio {:.3} ({:?}), shrink {}",
                r.index, r.reference, r.exact_facets, r.exact_vertices, r.facets, r.vertices, r.volume_ratio, r.volume, r.shrink
            );
        }
        let t = std::time::Instant::now();
        let cert = certify(&vehicle4(), fam, &d.gain, &[0.0; 4], &[0.0; 2], &TOL).unwrap();
        println!(
            "  certified {} in {:.2} s",
            cert.certified,
            t.elapsed().as_secs_f64()
        );
        for f in cert.failures.iter().take(5) {
            println!("  failure: {}", f.message);
        }
    }
}

/// Under a facet budget the sets that exceed it are inner approximations: each inside
/// the exact `Pre(T̃ˡ⁻¹) ∩ X` computed here again (vertex containment), within the
/// budget, with a volume ratio in (0, 1]; the family certifies, survives a JSON round
/// trip, and an approximated set grown beyond its exact set (scaled by 1.02) is caught.
#[test]
fn approximated_sets_are_inner_certified_and_a_tampered_one_is_caught() {
    for mode in [InnerMode::Free, InnerMode::Nested] {
        approximated_sets_are_inner_certified(mode);
    }
}

fn approximated_sets_are_inner_certified(mode: InnerMode) {
    let sys = vehicle4();
    let budget = 200;
    let d = vehicle4_design(FamilySettings {
        facet_budget: Some(budget),
        inner: mode,
        ..FamilySettings::fixed(if mode == InnerMode::Free { 3 } else { 1 })
    });
    let fam = d.controller.family();
    if mode == InnerMode::Nested {
        assert!(fam.nested);
    }
    assert!(!fam.inner.is_empty(), "{:?}", fam.status);
    for r in &fam.inner {
        let l = r.index;
        let q = &fam.sets[l];
        assert!(q.n_rows() <= budget && r.facets == q.n_rows(), "T^{l}");
        // after the first free inner set every set is approximated (and proved by LPs)
        let first = fam.inner[0].index;
        assert!(
            r.exact_facets > budget
                || r.exact_vertices > VERTICES_PER_BUDGET_FACET * budget
                || (mode == InnerMode::Free && l > first),
            "T^{l}"
        );
        assert!(
            r.volume_ratio > 0.0 && r.volume_ratio <= 1.0,
            "T^{l}: {r:?}"
        );
        assert!(r.shrink > 0.5 && r.shrink <= 1.0, "T^{l}: {r:?}");
        let (_, exact) = one_step(&sys, &fam.sets[l - 1], PreMethod::Lifted, &TOL).unwrap();
        let worst = q
            .vertices()
            .unwrap()
            .iter()
            .map(|v| exact.max_violation(v))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst <= 1e-7,
            "T^{l}: a vertex is outside the exact set by {worst:e}"
        );
    }
    let cert = certify(&sys, fam, &d.gain, &[0.0; 4], &[0.0; 2], &TOL).unwrap();
    assert!(cert.certified, "{:?}", cert.failures);
    if !fam.nested {
        // a family that is not nested, stored as nested, claims a binary-search index
        let mut claimed = fam.clone();
        claimed.nested = true;
        let cert = certify(&sys, &claimed, &d.gain, &[0.0; 4], &[0.0; 2], &TOL).unwrap();
        assert!(!cert.certified);
        assert!(cert
            .failures
            .iter()
            .any(|f| f.check == stmpc_engine::certify::Check::Nesting));
    }
    let text = serde_json::to_string(fam).unwrap();
    let back: stmpc_engine::family::Family = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, fam);
    // the approximated set scaled by 1.02 about the equilibrium: its vertices on the
    // boundary of the exact set (they are vertices of it) leave it
    let l = fam.inner[0].index;
    let q = &fam.sets[l];
    let mut bad = fam.clone();
    let b: Vec<f64> = q.b().iter().map(|b| 1.02 * b).collect();
    bad.sets[l] = HPolytope::from_halfspaces(&q.rows(), &b).unwrap();
    let cert = certify(&sys, &bad, &d.gain, &[0.0; 4], &[0.0; 2], &TOL).unwrap();
    assert!(!cert.certified);
    assert!(
        cert.failures
            .iter()
            .any(|f| f.set == Some(l) && f.check == stmpc_engine::certify::Check::Pre),
        "{:?}",
        cert.failures
    );
}

/// `inner = "nested"` keeps the family nested under a budget near the exact sets' size
/// (`vehicle4_coupled`'s 500 facets; the exact `T²` has 1,512): every vertex of `Tˡ⁻¹`
/// lies in `Tˡ` (checked here from the stored rows, by vertex enumeration), the family
/// says it is nested and certifies (every vertex reaches the stored target, checked by
/// the verifier), and the growth ends when no set gets beyond its predecessor instead
/// of failing the nesting test (it failed `T² ⊄ T³` by 2.5e-7 when the nested hull's
/// rows were taken as fitted).
#[test]
fn a_nested_inner_family_is_nested() {
    let sys = vehicle4();
    let d = vehicle4_design(FamilySettings {
        facet_budget: Some(500),
        inner: InnerMode::Nested,
        ..FamilySettings::fixed(6)
    });
    let fam = d.controller.family();
    assert!(fam.nested, "{:?}", fam.status);
    assert!(!fam.inner.is_empty(), "{:?}", fam.status);
    assert!(
        matches!(
            fam.status,
            FamilyStatus::ReachedN | FamilyStatus::Budget { .. }
        ),
        "{:?}",
        fam.status
    );
    for l in 1..fam.sets.len() {
        let (prev, next) = (&fam.sets[l - 1], &fam.sets[l]);
        let worst = prev
            .vertices()
            .unwrap()
            .iter()
            .map(|v| next.max_violation(v))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst <= 10.0 * TOL.distance(next.scale()),
            "T^{} sticks out of T^{l} by {worst:e}",
            l - 1
        );
    }
    let cert = certify(&sys, fam, &d.gain, &[0.0; 4], &[0.0; 2], &TOL).unwrap();
    assert!(cert.certified, "{:?}", cert.failures);
}

/// A set within the facet budget but with more than `VERTICES_PER_BUDGET_FACET` times as
/// many vertices is not kept exact (its next exact step would carry them all): on
/// `x⁺ = 1.2x + u` in 8-D every exact set is a box, 16 facets and 256 vertices; under a
/// budget of 50 facets (250 vertices) `T¹` is approximated, and as no hull of at most 50
/// facets on the box's corners grows beyond `T⁰`, the family stops there with the
/// budget's status; without a budget the same family reaches `N` with exact boxes.
#[test]
fn a_set_over_the_vertex_bound_is_not_kept_exact() {
    let n = 8;
    let sys = system(
        Mat::<f64>::identity(n, n) * faer::Scale(1.2),
        Mat::identity(n, n),
        4.0,
        1.0,
        0.02,
    );
    let budget = 50;
    assert!(1 << n > VERTICES_PER_BUDGET_FACET * budget && 2 * n <= budget);
    let build = |facet_budget, vertex_budget| {
        Design::new(sys.clone())
            .lqr(Mat::identity(n, n), Mat::identity(n, n))
            .terminal(TerminalSpec::auto())
            .family(FamilySettings {
                // the system splits by axis; the product path would never see an 8-D set
                method: PreMethod::Minkowski,
                facet_budget,
                vertex_budget,
                ..FamilySettings::fixed(3)
            })
            .build()
            .unwrap()
    };
    let exact = build(None, None);
    let fam = exact.controller.family();
    assert_eq!(fam.status, FamilyStatus::ReachedN);
    assert!(fam.sets.iter().all(|s| s.n_rows() == 2 * n));
    // the default bound (5 · 50 = 250 < 256 vertices) and a tighter one stop at T¹
    for (vertex_budget, bound) in [(None, 5 * budget), (Some(100), 100)] {
        let budgeted = build(Some(budget), vertex_budget);
        let fam = budgeted.controller.family();
        assert_eq!(
            fam.status,
            FamilyStatus::Budget {
                which: Budget::Facets {
                    budget,
                    exact_facets: 2 * n,
                    exact_vertices: 1 << n,
                    vertex_budget: bound,
                },
                index: 1
            }
        );
        assert_eq!(fam.sets.len(), 1);
        assert!(fam
            .status
            .to_string()
            .contains(&format!("over the vertex budget {bound}")));
    }
    // a vertex budget above the boxes' 256 vertices keeps every set exact
    let roomy = build(Some(budget), Some(300));
    let fam = roomy.controller.family();
    assert_eq!(fam.status, FamilyStatus::ReachedN);
    assert!(fam.inner.is_empty() && fam.sets.iter().all(|s| s.n_rows() == 2 * n));
}

/// A vertex budget without a facet budget, or below `n + 1`, is refused, naming the
/// field and the reason.
#[test]
fn a_vertex_budget_needs_a_facet_budget_and_n_plus_one_vertices() {
    let family = |facet_budget, vertex_budget| {
        controllable_family(
            &vehicle4(),
            &boxed(4, 0.1),
            &FamilySettings {
                facet_budget,
                vertex_budget,
                ..FamilySettings::fixed(3)
            },
            &mut NoProgress,
        )
        .unwrap_err()
        .to_string()
    };
    let e = family(None, Some(100));
    assert!(
        e.starts_with("family.vertex_budget = 100: needs family.facet_budget"),
        "{e}"
    );
    let e = family(Some(100), Some(4));
    assert!(
        e.starts_with("family.vertex_budget = 4 is below n + 1 = 5"),
        "{e}"
    );
}

/// A facet budget below 2n is refused, naming the field and the reason.
#[test]
fn a_facet_budget_below_2n_is_refused() {
    let e = controllable_family(
        &vehicle4(),
        &boxed(4, 0.1),
        &FamilySettings {
            facet_budget: Some(7),
            ..FamilySettings::fixed(3)
        },
        &mut NoProgress,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("family.facet_budget = 7 is below 2n = 8"),
        "{e}"
    );
}

/// A terminal facet limit below 2n is refused by the design before any set is computed,
/// naming the field and the rule (the one check, `TerminalSpec::check`).
#[test]
fn a_terminal_facet_limit_below_2n_is_refused_up_front() {
    let limit = |max_facets| {
        Design::new(vehicle4())
            .lqr(Mat::identity(4, 4), Mat::identity(2, 2))
            .terminal(TerminalSpec::Auto {
                max_facets,
                max_iter: 100,
                mrpi: Default::default(),
            })
            .prepare()
            .map(|_| ())
    };
    let e = limit(7).unwrap_err();
    assert!(
        matches!(
            &e,
            stmpc_engine::EngineError::Design {
                stage: stmpc_engine::design::DesignStage::Terminal,
                ..
            }
        ),
        "{e:?}"
    );
    let text = format!("{e}");
    assert!(
        text.contains("terminal.max_facets = 7 is below 2n = 8"),
        "{text}"
    );
    // at 2n the rule holds (vehicle4's T⁰ may still be refused for its own facet count)
    if let Err(e) = limit(8) {
        assert!(!format!("{e}").contains("below 2n"), "{e}");
    }
}

/// A wall-time budget far below what the exact family takes stops it with the budget
/// status, keeping every set computed so far (the sets of an unbudgeted run).
#[test]
fn a_tiny_time_budget_stops_vehicle4_with_its_sets() {
    let sys = vehicle4();
    let d = vehicle4_design(FamilySettings {
        time_budget_s: Some(0.3),
        ..FamilySettings::fixed(30)
    });
    let fam = d.controller.family();
    match &fam.status {
        stmpc_engine::family::FamilyStatus::Budget {
            which: stmpc_engine::family::Budget::Time { limit_s, .. },
            index,
        } => {
            assert_eq!(*limit_s, 0.3);
            assert_eq!(*index, fam.last_index() + 1);
        }
        other => panic!("status {other:?}"),
    }
    assert!(fam.last_index() < 30 && fam.sets.len() == fam.targets.len() + 1);
    assert!(fam.nested && fam.seconds.len() == fam.sets.len());
    // the sets kept are the exact ones of an unbudgeted run
    let exact = controllable_family(
        &sys,
        &fam.sets[0],
        &FamilySettings::fixed(1),
        &mut NoProgress,
    )
    .unwrap();
    if fam.last_index() >= 1 {
        assert!(support_gap(&fam.sets[1], &exact.sets[1], 1) < 1e-9);
    }
}
