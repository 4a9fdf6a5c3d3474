//! The traffic manager: verification closes the thesis's hole, the exact rule is never
//! worse than greedy, and the broad phase stays linear at fixed density (the conflict
//! test itself is checked against an exact reference in `conflict.rs`).
#![allow(missing_docs, clippy::unwrap_used)]

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::sync::Arc;
use stmpc_graph::region::{conflict, Region, Shape};
use stmpc_graph::selection::{exact_minimum, greedy_highest_degree, StopMethod, StopProblem};
use stmpc_graph::tm::{decide, Report, TmRule, TmSettings};

fn square(c: [f64; 2], h: f64) -> Region {
    Region::new(Arc::new(Shape::rectangle([-h, -h], [h, h]).unwrap()), c)
}

#[test]
fn p1_p3_alone_grants_a_switch_into_a_stopped_vehicles_region_and_verification_refuses_it() {
    // j (id 1) sits at 0 and wants to go to 10, where the non-requester k (id 2) is: j
    // must stop. i (id 0) wants to move to 1.5, into j's current region, but its new
    // region does not touch j's *requested* region, so eq. (62) has no edge i–j.
    let reports = vec![
        Report {
            id: 0,
            current: square([-3.0, 0.0], 0.5),
            requested: Some(square([1.5, 0.0], 1.0)),
            alternatives: vec![],
            waited: 0,
        },
        Report {
            id: 1,
            current: square([0.0, 0.0], 1.0),
            requested: Some(square([10.0, 0.0], 1.0)),
            alternatives: vec![],
            waited: 0,
        },
        Report {
            id: 2,
            current: square([10.5, 0.0], 1.0),
            requested: None,
            alternatives: vec![],
            waited: 0,
        },
    ];
    // what P1–P3 alone decides: stop j, let i go
    let intent: Vec<&Region> = reports
        .iter()
        .map(|r| r.requested.as_ref().unwrap_or(&r.current))
        .collect();
    let req = [true, true, false];
    let (edges, _) =
        stmpc_graph::collision::conflicting_pairs(&intent, 0.0, &|a, b| !req[a] && !req[b]);
    assert_eq!(edges, vec![(1, 2)]);
    assert_eq!(greedy_highest_degree(3, &edges, &req, &[0; 3]), vec![1]);
    // ... which puts i's new region on top of stopped j's current region
    assert!(conflict(
        reports[0].requested.as_ref().unwrap(),
        &reports[1].current,
        0.0
    ));
    // the verified TM refuses i, with either selection, under either rule
    for rule in [TmRule::Seed, TmRule::Fair] {
        for method in [StopMethod::Greedy, StopMethod::Exact { cap: 16 }] {
            let d = decide(
                &reports,
                &TmSettings {
                    d_min: 0.0,
                    method,
                    rule,
                    ..Default::default()
                },
            )
            .unwrap();
            assert_eq!(d.go, vec![false, false, false], "{rule:?} {method:?}");
            if method == StopMethod::Greedy {
                assert_eq!(d.stopped_by_verification, vec![0]);
            } else {
                assert!(
                    d.stopped_by_verification.is_empty(),
                    "the exact rule sees the implication itself"
                );
            }
            assert_eq!(d.seed_lp_count, 2 * 2);
        }
    }
}

#[test]
fn lost_reports_are_fail_safe() {
    // vehicle 1's report is lost: it keeps its current region and gets no Go; vehicle
    // 0 may not move onto it
    let reports = vec![
        Report {
            id: 0,
            current: square([-3.0, 0.0], 0.5),
            requested: Some(square([0.2, 0.0], 0.5)),
            alternatives: vec![],
            waited: 0,
        },
        Report {
            id: 1,
            current: square([0.0, 0.0], 0.5),
            requested: None,
            alternatives: vec![],
            waited: 0,
        },
    ];
    for rule in [TmRule::Seed, TmRule::Fair] {
        let settings = TmSettings {
            rule,
            ..Default::default()
        };
        assert_eq!(decide(&reports, &settings).unwrap().go, vec![false, false]);
    }
}

fn random_problem(r: &mut StdRng, n: usize) -> StopProblem {
    let mut p = StopProblem {
        r: n,
        forced: (0..n).map(|_| r.random::<f64>() < 0.1).collect(),
        wait: (0..n).map(|_| r.random_range(0..5)).collect(),
        ..Default::default()
    };
    for a in 0..n {
        for b in a + 1..n {
            if r.random::<f64>() < 0.2 {
                p.exclusive.push((a, b));
            }
            if r.random::<f64>() < 0.1 {
                p.implies
                    .push(if r.random::<bool>() { (a, b) } else { (b, a) });
            }
        }
    }
    p
}

fn feasible(p: &StopProblem, go: &[bool]) -> bool {
    p.exclusive.iter().all(|&(a, b)| !(go[a] && go[b]))
        && p.implies.iter().all(|&(a, b)| !go[a] || go[b])
        && (0..p.r).all(|i| !(p.forced[i] && go[i]))
}

#[test]
fn exact_is_optimal_by_brute_force_and_never_worse_than_greedy() {
    let mut r = StdRng::seed_from_u64(4);
    for case in 0..300 {
        let n = 2 + case % 10;
        let p = random_problem(&mut r, n);
        let e = exact_minimum(&p, 16);
        assert!(feasible(&p, &e.go), "case {case}");
        let best = (0..1usize << n)
            .filter(|m| feasible(&p, &(0..n).map(|i| m >> i & 1 == 1).collect::<Vec<_>>()))
            .map(|m| m.count_ones())
            .max()
            .unwrap();
        assert_eq!(
            e.go.iter().filter(|g| **g).count() as u32,
            best,
            "case {case}"
        );
        // greedy on the exclusive graph, then forced/implied stops: never more goers
        let req = vec![true; n];
        let stopped = greedy_highest_degree(n, &p.exclusive, &req, &p.wait);
        let mut go: Vec<bool> = (0..n)
            .map(|i| !stopped.contains(&i) && !p.forced[i])
            .collect();
        loop {
            let bad = p.implies.iter().find(|&&(a, b)| go[a] && !go[b]);
            match bad {
                Some(&(a, _)) => go[a] = false,
                None => break,
            }
        }
        assert!(
            go.iter().filter(|g| **g).count() as u32 <= best,
            "case {case}"
        );
    }
}

#[test]
fn narrow_phase_pairs_grow_linearly_at_fixed_density() {
    let mut counts = Vec::new();
    for s in [1000usize, 4000] {
        let mut r = StdRng::seed_from_u64(8);
        let side = (s as f64).sqrt().ceil() as usize;
        let reports: Vec<Report> = (0..s)
            .map(|k| {
                let c = [
                    6.0 * (k % side) as f64 + r.random::<f64>(),
                    6.0 * (k / side) as f64 + r.random::<f64>(),
                ];
                Report {
                    id: k,
                    current: square(c, 1.0),
                    requested: Some(square([c[0] + 2.0, c[1]], 3.0)),
                    alternatives: vec![],
                    waited: 0,
                }
            })
            .collect();
        let d = decide(&reports, &TmSettings::default()).unwrap();
        counts.push((s, d.counts.narrow_tests, d.seed_lp_count));
    }
    let ratio = counts[1].1 as f64 / counts[0].1 as f64;
    assert!(
        ratio < 5.0,
        "narrow tests {counts:?}: ratio {ratio} for 4× the vehicles"
    );
    assert!(
        counts[1].1 * 100 < counts[1].2,
        "far fewer tests than the thesis's LP count"
    );
}
