//! The closed-loop guarantees on the coupled benchmark systems of `stmpc_plants::benchmarks`
//! (`chain3`, `vehicle4_coupled`, `generator4`), with families built by the default
//! path (the inverse-map Minkowski path, `A` being invertible) from `Design`'s automatic
//! terminal set: from states near the vertices of `Tᴺ` and uniform samples of it, under
//! vertex, adversarial and uniform disturbances, for `N + 5` steps,
//! * `x ∈ X` and `u ∈ U` at every step, and no decision leaves the guarantee or falls
//!   back to the LP;
//! * the index strictly decreases outside `T⁰` and stays `0` in it, and `T⁰` is reached
//!   within `N` steps;
//! * after every decision, `Ax + Bu + d ∈ T^{max(l−1, 0)}` for **every** vertex `d` of
//!   `D` (not only the one drawn).
//!
//! generator4's `N = 10` crosses `T⁹`, where the double description loses track of a
//! facet and is rebuilt from its rows (`DdPolytope::prune_or_rebuild`); the family must
//! stay on the Minkowski path.
#![allow(missing_docs, clippy::unwrap_used)]

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::controller::{Controller, Mode};
use stmpc_engine::design::{Design, TerminalSpec};
use stmpc_engine::family::{FamilySettings, PreMethod};
use stmpc_engine::simulate::{sample_states, simulate, DisturbanceSource};
use stmpc_engine::LtiSystem;
use stmpc_geometry::Tolerance;

fn design(sys: &LtiSystem, sets: usize) -> Controller {
    design_with(sys, FamilySettings::fixed(sets))
}

fn design_with(sys: &LtiSystem, settings: FamilySettings) -> Controller {
    let (n, m) = (sys.n(), sys.m());
    let sets = settings.max_sets;
    let d = Design::new(sys.clone())
        .lqr(faer::Mat::identity(n, n), faer::Mat::identity(m, m))
        .terminal(TerminalSpec::auto())
        .family(settings)
        .build()
        .unwrap();
    let fam = d.controller.family();
    assert_eq!(fam.method, PreMethod::Minkowski);
    assert_eq!(fam.lifted_from, None, "the Minkowski path handed over");
    assert_eq!(fam.n(), sets, "{:?}", fam.status);
    d.controller
}

/// Starts: every third state 99.9 % of the way from `Tᴺ`'s Chebyshev centre to one of
/// its vertices, the others uniform in `Tᴺ` (`simulate::sample_states`); for a family
/// that is not nested, from `T^{N−k mod N}` in turn, so that the sets below the top
/// are tried too.
fn starts(ctrl: &Controller, k: usize, seed: u64) -> Vec<Vec<f64>> {
    let fam = ctrl.family();
    if !fam.nested {
        let n = fam.n();
        return (0..k)
            .flat_map(|i| {
                let l = n - i % n;
                let set = &fam.sets[l];
                let c = set.chebyshev_ball().unwrap().center;
                let v = set.vertices().unwrap();
                let mut x = sample_states(set, 1, seed + i as u64).unwrap();
                x.push(
                    c.iter()
                        .zip(&v[i % v.len()])
                        .map(|(a, b)| a + 0.999 * (b - a))
                        .collect(),
                );
                x.into_iter().nth(i % 2)
            })
            .collect();
    }
    let top = fam.sets.last().unwrap();
    let verts = top.vertices().unwrap();
    let c = top.chebyshev_ball().unwrap().center;
    let mut r = StdRng::seed_from_u64(seed);
    let mut uniform = sample_states(top, k, seed).unwrap().into_iter();
    (0..k)
        .map(|i| {
            if i % 3 == 0 {
                let v = &verts[r.random_range(0..verts.len())];
                c.iter().zip(v).map(|(a, b)| a + 0.999 * (b - a)).collect()
            } else {
                uniform.next().unwrap()
            }
        })
        .collect()
}

fn check_suite(name: &str, ctrl: &Controller, runs: usize, seed: u64) {
    let sys = ctrl.system();
    let fam = ctrl.family();
    let n_sets = fam.n();
    let steps = n_sets + 5;
    let tol = Tolerance::DEFAULT;
    let corners = sys.disturbance().vertices().unwrap();
    for (i, x0) in starts(ctrl, runs, seed).iter().enumerate() {
        let source = match i % 3 {
            0 => DisturbanceSource::RandomVertex {
                rng_seed: seed + i as u64,
            },
            1 => DisturbanceSource::Adversary,
            _ => DisturbanceSource::Uniform {
                rng_seed: seed + i as u64,
            },
        };
        let tr = simulate(ctrl, x0, steps, &source).unwrap();
        let at = |t: usize| format!("{name}, run {i} ({source:?}), t = {t}");
        let mut entered = None;
        for t in 0..steps {
            let (l, x, u) = (tr.index[t], &tr.x[t], &tr.u[t]);
            assert!(sys.x_set().contains_tol(x, &tol), "x ∉ X: {}", at(t));
            assert!(sys.u_set().contains_tol(u, &tol), "u ∉ U: {}", at(t));
            assert!(
                matches!(tr.mode[t], Mode::Terminal | Mode::Qp),
                "{:?}: {}",
                tr.mode[t],
                at(t)
            );
            if t + 1 < steps {
                let next = tr.index[t + 1];
                if l > 0 {
                    assert!(next < l, "index {l} → {next}: {}", at(t));
                } else {
                    assert_eq!(next, 0, "left T⁰: {}", at(t));
                }
            }
            let nominal = sys.step(x, u).unwrap();
            let target = &fam.sets[l.saturating_sub(1)];
            for w in &corners {
                let y: Vec<f64> = nominal.iter().zip(w).map(|(a, b)| a + b).collect();
                assert!(
                    target.contains_tol(&y, &tol.scaled(10.0)),
                    "a vertex of D escapes T^{}: {}",
                    l.saturating_sub(1),
                    at(t)
                );
            }
            if l == 0 && entered.is_none() {
                entered = Some(t);
            }
        }
        assert!(
            entered.is_some_and(|t| t <= n_sets),
            "T⁰ not reached within N = {n_sets}: {}",
            at(0)
        );
        assert!(tr.index[0] <= n_sets, "start outside Tᴺ: {}", at(0));
    }
}

#[test]
fn chain3_guarantees_hold_in_closed_loop() {
    let b = stmpc_plants::benchmarks::chain3().unwrap();
    check_suite("chain3", &design(&b.sys, 30), 12, 31);
}

#[test]
fn vehicle4_coupled_guarantees_hold_in_closed_loop() {
    let b = stmpc_plants::benchmarks::vehicle4_coupled().unwrap();
    check_suite("vehicle4_coupled", &design(&b.sys, 2), 12, 41);
}

/// Under a facet budget with free inner approximations (the default) the family need
/// not be nested; every set is still robustly one-step controllable into the previous
/// one, so the first set holding the state (the on-line index, a scan) drops at every
/// step. Starts from every set, not only the top one.
#[test]
fn vehicle4_coupled_guarantees_hold_under_a_facet_budget() {
    let b = stmpc_plants::benchmarks::vehicle4_coupled().unwrap();
    let ctrl = design_with(
        &b.sys,
        FamilySettings {
            facet_budget: Some(300),
            ..FamilySettings::fixed(8)
        },
    );
    let fam = ctrl.family();
    assert!(fam.inner.len() >= 5, "{:?}", fam.inner);
    assert!(fam.inner.iter().all(|r| r.facets <= 300));
    // the free sets are not nested here, so the scan path of the index is the one tried
    assert!(!fam.nested);
    check_suite("vehicle4_coupled (facet budget 300)", &ctrl, 16, 43);
}

#[test]
fn generator4_guarantees_hold_in_closed_loop() {
    let b = stmpc_plants::benchmarks::generator4().unwrap();
    check_suite("generator4", &design(&b.sys, 10), 12, 51);
}
