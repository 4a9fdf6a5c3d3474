//! The fair rule: precedence by waiting time, detours, and the bound on waiting of
//! `stmpc_graph::fair`, checked against independent computations (brute-force conflict
//! tests, the ranking recomputed from the vehicles' waits, distances between waypoints).
#![allow(missing_docs, clippy::unwrap_used)]

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::sync::{Arc, OnceLock};
use stmpc_graph::fair::Refusal;
use stmpc_graph::fleet::{Fleet, FleetSettings, Vehicle, VehicleClass};
use stmpc_graph::region::{conflict, Region, Shape};
use stmpc_graph::selection::StopMethod;
use stmpc_graph::tm::{decide, Report, TmDecision, TmRule, TmSettings};
use stmpc_graph::waitfor::wait_cycles;
use stmpc_graph::waiting::WaitLedger;

fn square(c: [f64; 2], h: f64) -> Region {
    Region::new(Arc::new(Shape::rectangle([-h, -h], [h, h]).unwrap()), c)
}

fn report(id: usize, current: Region, requested: Option<Region>, waited: u64) -> Report {
    Report {
        id,
        current,
        requested,
        alternatives: vec![],
        waited,
    }
}

fn rule(rule: TmRule, method: StopMethod, urgent_after: u64) -> TmSettings {
    TmSettings {
        d_min: 0.0,
        method,
        rule,
        urgent_after,
    }
}

#[test]
fn the_longest_waiting_vehicle_goes_first_even_against_the_fewest_stops() {
    // o (waited 9) wants the spot both a and b want a part of; a and b can go together
    let reports = vec![
        report(
            0,
            square([0.0, 10.0], 0.5),
            Some(square([0.0, 0.0], 1.5)),
            9,
        ),
        report(
            1,
            square([-5.0, -10.0], 0.5),
            Some(square([-1.2, 0.0], 0.5)),
            0,
        ),
        report(
            2,
            square([5.0, -10.0], 0.5),
            Some(square([1.2, 0.0], 0.5)),
            0,
        ),
    ];
    let exact = StopMethod::Exact { cap: 16 };
    let seed = decide(&reports, &rule(TmRule::Seed, exact, 2)).unwrap();
    assert_eq!(seed.go, vec![false, true, true]);
    for method in [exact, StopMethod::Greedy] {
        let fair = decide(&reports, &rule(TmRule::Fair, method, 2)).unwrap();
        assert_eq!(fair.go, vec![true, false, false], "{method:?}");
        assert_eq!(fair.granted_by_precedence, vec![0]);
    }
    // below the urgency threshold the selection alone decides, as under the thesis's rule
    let fair = decide(&reports, &rule(TmRule::Fair, exact, 10)).unwrap();
    assert_eq!(fair.go, seed.go);
}

#[test]
fn a_detour_breaks_a_wait_for_cycle_the_thesis_rule_keeps() {
    // i's request covers j's current region and j's covers i's: neither can take its step
    // (nor can they swap, their requests overlap); i may side-step instead
    let mut reports = vec![
        report(0, square([0.0, 0.0], 0.5), Some(square([1.0, 0.0], 0.6)), 0),
        report(1, square([1.2, 0.0], 0.5), Some(square([0.2, 0.0], 0.6)), 0),
    ];
    reports[0].alternatives = vec![square([1.0, 0.0], 0.3), square([0.0, 2.0], 0.5)];
    let exact = StopMethod::Exact { cap: 16 };
    let seed = decide(&reports, &rule(TmRule::Seed, exact, 2)).unwrap();
    assert_eq!(seed.go, vec![false, false]);
    assert_eq!(wait_cycles(&reports, &seed.go, 0.0), vec![0, 1]);
    let fair = decide(&reports, &rule(TmRule::Fair, exact, 2)).unwrap();
    assert_eq!(fair.go, vec![true, false]);
    assert_eq!(
        fair.alternative,
        vec![Some(1), None],
        "the first clear detour"
    );
    assert!(wait_cycles(&reports, &fair.go, 0.0).is_empty());
}

/// The region vehicle `k` ends the step in.
fn final_region<'a>(r: &'a Report, d: &TmDecision, k: usize) -> &'a Region {
    match (d.go[k], d.alternative[k]) {
        (true, Some(m)) => &r.alternatives[m],
        (true, None) => r.requested.as_ref().unwrap(),
        (false, _) => &r.current,
    }
}

/// A move of `k` that conflicts with no other vehicle's current region.
fn clear_moves(reports: &[Report], k: usize, d_min: f64) -> Vec<&Region> {
    let r = &reports[k];
    r.requested
        .iter()
        .chain(&r.alternatives)
        .filter(|c| (0..reports.len()).all(|j| j == k || !conflict(c, &reports[j].current, d_min)))
        .collect()
}

/// Whether `a` ranks above `b` (waited longer, then the smaller id).
fn ranks_above(reports: &[Report], a: usize, b: usize) -> bool {
    (reports[b].waited, reports[a].id) < (reports[a].waited, reports[b].id)
}

/// Everything the fair rule promises about one decision, checked by brute force.
fn check_fair_decision(reports: &[Report], s: &TmSettings) -> Result<(), TestCaseError> {
    let d = decide(reports, s).unwrap();
    let n = reports.len();
    let urgent = |k: usize| reports[k].requested.is_some() && reports[k].waited >= s.urgent_after;
    for k in 0..n {
        prop_assert!(!d.go[k] || reports[k].requested.is_some());
        prop_assert!(d.go[k] || d.alternative[k].is_none());
        if let Some(m) = d.alternative[k] {
            prop_assert!(m < reports[k].alternatives.len());
        }
        for j in k + 1..n {
            prop_assert!(
                !conflict(
                    final_region(&reports[k], &d, k),
                    final_region(&reports[j], &d, j),
                    s.d_min
                ),
                "vehicles {} and {} end in conflicting regions",
                k,
                j
            );
        }
    }
    for &k in &d.granted_by_precedence {
        prop_assert!(d.go[k] && urgent(k));
    }
    for k in (0..n).filter(|&k| urgent(k) && !d.go[k]) {
        let mine: Vec<_> = d.refusals.iter().filter(|r| r.vehicle == k).collect();
        prop_assert_eq!(mine.len(), 1, "one reason per refused urgent vehicle");
        match mine[0].refusal {
            Refusal::NoClearMove { blocker } => {
                prop_assert!(clear_moves(reports, k, s.d_min).is_empty());
                prop_assert!(blocker != k);
            }
            Refusal::Yielded { to } => {
                prop_assert!(d.go[to] && ranks_above(reports, to, k));
                let blocked = clear_moves(reports, k, s.d_min)
                    .iter()
                    .any(|c| conflict(c, final_region(&reports[to], &d, to), s.d_min));
                prop_assert!(blocked, "{} yielded to {} without a conflict", k, to);
            }
        }
    }
    prop_assert!(d
        .refusals
        .iter()
        .all(|r| urgent(r.vehicle) && !d.go[r.vehicle]));
    // the top-ranked urgent requester yields to nobody
    let top = (0..n).filter(|&k| urgent(k)).max_by(|&a, &b| {
        (reports[a].waited, reports[b].id).cmp(&(reports[b].waited, reports[a].id))
    });
    if let Some(t) = top {
        if !clear_moves(reports, t, s.d_min).is_empty() {
            prop_assert!(
                d.go[t],
                "the longest-waiting vehicle has a clear move but stays"
            );
        }
    }
    Ok(())
}

/// A square of half-width in `h` centred within `reach` of `c` (each coordinate).
fn near(r: &mut StdRng, c: [f64; 2], reach: f64, h: (f64, f64)) -> Region {
    let at = [
        c[0] + reach * (2.0 * r.random::<f64>() - 1.0),
        c[1] + reach * (2.0 * r.random::<f64>() - 1.0),
    ];
    square(at, h.0 + (h.1 - h.0) * r.random::<f64>())
}

/// A random scene: current regions on a lattice (pairwise apart, as after a verified
/// step), requests and detours nearby, random waits.
fn scene(seed: u64, n: usize) -> Vec<Report> {
    let mut r = StdRng::seed_from_u64(seed);
    let side = (n as f64).sqrt().ceil() as usize;
    (0..n)
        .map(|k| {
            let c = [
                3.0 * (k % side) as f64 + 0.3 * r.random::<f64>(),
                3.0 * (k / side) as f64 + 0.3 * r.random::<f64>(),
            ];
            let requested = (r.random::<f64>() < 0.7).then(|| near(&mut r, c, 2.5, (0.3, 1.0)));
            let alternatives = if requested.is_some() {
                let m = r.random_range(0..4);
                (0..m).map(|_| near(&mut r, c, 2.0, (0.3, 0.8))).collect()
            } else {
                vec![]
            };
            Report {
                id: 100 + (n - 1 - k),
                current: square(c, 0.3 + 0.3 * r.random::<f64>()),
                requested,
                alternatives,
                waited: r.random_range(0..6),
            }
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn fair_decisions_are_safe_and_give_every_refusal_its_reason(
        seed in any::<u64>(),
        n in 2usize..12,
        urgent_after in 0u64..4,
        greedy in any::<bool>(),
        d_min in prop_oneof![Just(0.0), Just(0.3)],
    ) {
        let reports = scene(seed, n);
        let method = if greedy { StopMethod::Greedy } else { StopMethod::Exact { cap: 16 } };
        let s = TmSettings { d_min, method, rule: TmRule::Fair, urgent_after };
        check_fair_decision(&reports, &s)?;
    }
}

/// Two classes designed once for every fleet of this module.
fn classes() -> Vec<VehicleClass> {
    static CLASSES: OnceLock<Vec<VehicleClass>> = OnceLock::new();
    CLASSES
        .get_or_init(|| {
            vec![
                crate::fleet::class([20.0, 15.0], 0.07, 1.5, 0),
                crate::fleet::class([10.0, 12.0], 0.08, 1.0, 1),
            ]
        })
        .clone()
}

/// How far the moves of a vehicle of class `c` reach from its waypoint: `δ` plus the
/// largest region's radius.
fn reach(c: &VehicleClass) -> f64 {
    let big = c.region(c.n_sets(), [0.0, 0.0]);
    let radius = big
        .vertices()
        .iter()
        .map(|v| v[0].hypot(v[1]))
        .fold(0.0, f64::max);
    c.delta + radius + 1e-6
}

/// A crowded crossing: `s` vehicles start on a circle of radius `radius` (angles
/// jittered by the seed) and drive across its centre to the opposite side, in steps of
/// 0.5–1 δ, so that all of them meet near the centre.
fn crossing_fleet(s: usize, radius: f64, seed: u64) -> Vec<Vehicle> {
    let cls = classes();
    let mut r = StdRng::seed_from_u64(seed);
    (0..s)
        .map(|k| {
            let class = k % cls.len();
            let delta = cls[class].delta;
            let theta = std::f64::consts::TAU * (k as f64 + 0.3 * r.random::<f64>()) / s as f64;
            let start = [radius * theta.cos(), radius * theta.sin()];
            let mut waypoints = vec![start];
            let mut p = start;
            let (mut travelled, length) = (0.0, 2.0 * radius + 10.0);
            while travelled < length {
                let step = delta * (0.5 + 0.5 * r.random::<f64>());
                travelled += step;
                p = [p[0] - step * theta.cos(), p[1] - step * theta.sin()];
                waypoints.push(p);
            }
            Vehicle {
                id: 10 + k,
                class,
                x: vec![start[0], start[1], 0.0, 0.0],
                waypoints,
                k: 0,
                stopped_for: 0,
                stops: 0,
                inserted: 0,
            }
        })
        .collect()
}

/// Runs `fleet` for `steps` steps and checks, against independent computations, that
/// every wait stays within `urgent_after + mᵢ + fᵢ` (`mᵢ`: vehicles ranked above `i`
/// within reach when `i` became urgent; `fᵢ`: steps at which `i` had no clear move, each
/// confirmed by brute force). Returns the vehicles and steps at which A2 failed.
fn run_and_check_the_bound(
    fleet: &mut Fleet,
    steps: usize,
    seed: u64,
) -> Result<Vec<(usize, usize)>, TestCaseError> {
    let a = fleet.settings.tm.urgent_after;
    let d_min = fleet.settings.tm.d_min;
    let n = fleet.vehicles.len();
    let reaches: Vec<f64> = fleet.classes.iter().map(reach).collect();
    let mut ledger = WaitLedger::new(fleet);
    let mut budget: Vec<Option<u64>> = vec![None; n];
    let mut breaks = Vec::new();
    let mut r = StdRng::seed_from_u64(seed);
    for t in 0..steps {
        let reports: Vec<Report> = fleet
            .reports(&|_| false)
            .unwrap()
            .into_iter()
            .map(|v| v.report)
            .collect();
        let before: Vec<Vehicle> = fleet.vehicles.clone();
        for i in 0..n {
            if reports[i].requested.is_some() && before[i].stopped_for == a {
                // i becomes urgent: count the vehicles ranked above it within reach
                let ri = before[i].waypoints[before[i].k];
                let m = (0..n)
                    .filter(|&j| j != i && reports[j].requested.is_some())
                    .filter(|&j| ranks_above(&reports, j, i))
                    .filter(|&j| {
                        let rj = before[j].waypoints[before[j].k];
                        let far = reaches[before[i].class] + reaches[before[j].class] + d_min;
                        (ri[0] - rj[0]).hypot(ri[1] - rj[1]) <= far
                    })
                    .count() as u64;
                budget[i] = Some(a + m);
            }
        }
        let d: Vec<Vec<f64>> = (0..n)
            .map(|_| {
                (0..4)
                    .map(|_| if r.random::<bool>() { 0.07 } else { -0.07 })
                    .collect()
            })
            .collect();
        let rep = fleet.step(&|k| d[k].clone(), &|_| false).unwrap();
        ledger.record(t, &rep, fleet);
        for x in &rep.refusals {
            if let Refusal::NoClearMove { blocker } = x.refusal {
                let k = x.vehicle;
                prop_assert!(
                    clear_moves(&reports, k, d_min).is_empty(),
                    "step {}: vehicle {}",
                    t,
                    k
                );
                let req = reports[k].requested.as_ref().unwrap();
                prop_assert!(conflict(req, &reports[blocker].current, d_min));
                breaks.push((t, k));
                if let Some(b) = budget[k].as_mut() {
                    *b += 1;
                }
            }
        }
        for (i, v) in fleet.vehicles.iter().enumerate() {
            if v.stopped_for == 0 {
                budget[i] = None;
            }
            let bound = budget[i].unwrap_or(a);
            prop_assert!(
                v.stopped_for <= bound,
                "step {}: vehicle {} waited {} > {}",
                t,
                i,
                v.stopped_for,
                bound
            );
        }
        prop_assert!(fleet.min_pairwise_distance() > d_min);
    }
    prop_assert!(ledger.violations.is_empty(), "{:?}", ledger.violations);
    prop_assert_eq!(
        ledger
            .assumption_breaks
            .iter()
            .map(|b| (b.step, b.vehicle))
            .collect::<Vec<_>>(),
        breaks.clone()
    );
    Ok(breaks)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn every_wait_stays_within_the_bound_on_random_crossings(
        s in 3usize..13,
        radius in 6.0f64..12.0,
        urgent_after in 0u64..4,
        greedy in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let method = if greedy { StopMethod::Greedy } else { StopMethod::Exact { cap: 16 } };
        let settings = FleetSettings {
            tm: TmSettings { d_min: 0.0, method, rule: TmRule::Fair, urgent_after },
            ..Default::default()
        };
        let mut fleet = Fleet::new(classes(), crossing_fleet(s, radius, seed), settings).unwrap();
        run_and_check_the_bound(&mut fleet, 200, seed)?;
    }
}

/// A vehicle boxed in by eight parked ones (no waypoint left): every move of it meets a
/// neighbour, so assumption A2 fails; each urgent step is reported with the vehicle and
/// the step, and the wait stays within the bound that counts those steps.
#[test]
fn a_boxed_in_vehicle_is_reported_by_vehicle_and_step() {
    let cls = classes();
    let t0 = cls[0].region(0, [0.0, 0.0]).shape.bbox();
    let pitch = 2.0 * t0[1][0].max(-t0[0][0]).max(t0[1][1]).max(-t0[0][1]) + 0.02;
    let parked = |id: usize, at: [f64; 2]| Vehicle {
        id,
        class: 0,
        x: vec![at[0], at[1], 0.0, 0.0],
        waypoints: vec![at],
        k: 0,
        stopped_for: 0,
        stops: 0,
        inserted: 0,
    };
    let mut vehicles = vec![Vehicle {
        waypoints: (0..10).map(|k| [1.0 * k as f64, 0.0]).collect(),
        ..parked(1, [0.0, 0.0])
    }];
    for (k, (dx, dy)) in [
        (1, 0),
        (1, 1),
        (0, 1),
        (-1, 1),
        (-1, 0),
        (-1, -1),
        (0, -1),
        (1, -1),
    ]
    .iter()
    .enumerate()
    {
        vehicles.push(parked(2 + k, [pitch * *dx as f64, pitch * *dy as f64]));
    }
    let settings = FleetSettings {
        tm: TmSettings {
            urgent_after: 2,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut fleet = Fleet::new(cls, vehicles, settings).unwrap();
    let breaks = run_and_check_the_bound(&mut fleet, 20, 3).unwrap();
    // urgent from its third request on: every step from then on is a reported break
    assert_eq!(breaks, (2..20).map(|t| (t, 0)).collect::<Vec<_>>());
    assert_eq!(fleet.vehicles[0].k, 0, "it never moved");
    assert_eq!(fleet.vehicles[0].stopped_for, 20);
}
