//! Fleets under vertex disturbances: no collision, no constraint violation, ever.
#![allow(missing_docs, clippy::unwrap_used)]

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::controller::Cost;
use stmpc_engine::design::Design;
use stmpc_engine::family::{FamilySettings, FamilyStatus};
use stmpc_geometry::{Ball, LinearMap};
use stmpc_graph::fleet::{Fleet, FleetSettings, Vehicle, VehicleClass};
use stmpc_graph::selection::StopMethod;
use stmpc_graph::tm::{TmRule, TmSettings};
use stmpc_graph::GraphError;

/// A double-integrator class (T_s = 0.1) grown until Tᴺ ⊇ B_δ ⊕ T⁰ (eq. (60)), through
/// the one design pipeline (its checks included).
pub(crate) fn class(u_max: [f64; 2], d_max: f64, delta: f64, id: usize) -> VehicleClass {
    let sys = stmpc_engine::thesis::double_integrator(u_max, d_max).unwrap();
    let embed = faer::mat![[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]];
    let ball = LinearMap::new(embed, Ball::new(&[0.0, 0.0], delta).unwrap()).unwrap();
    let d = Design::new(sys)
        .lqr(stmpc_engine::thesis::vehicle_q(), faer::Mat::identity(2, 2))
        .family(FamilySettings::fixed(200))
        .contains_plus_terminal(Box::new(ball))
        .cost(Cost::FASTEST)
        .build()
        .unwrap();
    assert_eq!(d.summary.status, FamilyStatus::ContainsTarget);
    VehicleClass::new(d.controller, [0, 1], delta, id).unwrap()
}

fn classes() -> Vec<VehicleClass> {
    vec![
        class([20.0, 15.0], 0.07, 2.0, 0),
        class([10.0, 12.0], 0.08, 1.5, 1),
        class([25.0, 22.0], 0.05, 2.5, 2),
    ]
}

/// `s` vehicles on a grid of pitch `pitch`, each with a random waypoint walk.
/// Added to every RNG seed: `STMPC_TEST_SEED=n cargo test` reruns the suites on other
/// fleets and disturbance realisations (default 0).
fn salt() -> u64 {
    std::env::var("STMPC_TEST_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn random_fleet(classes: &[VehicleClass], s: usize, pitch: f64, rng_seed: u64) -> Vec<Vehicle> {
    let mut r = StdRng::seed_from_u64(rng_seed.wrapping_add(salt()));
    let side = (s as f64).sqrt().ceil() as usize;
    (0..s)
        .map(|k| {
            let class = k % classes.len();
            let delta = classes[class].delta;
            let mut p = [pitch * (k % side) as f64, pitch * (k / side) as f64];
            let mut waypoints = vec![p];
            for _ in 0..400 {
                let t = r.random::<f64>() * std::f64::consts::TAU;
                let step = delta * (0.3 + 0.7 * r.random::<f64>());
                p = [p[0] + step * t.cos(), p[1] + step * t.sin()];
                waypoints.push(p);
            }
            let x = vec![waypoints[0][0], waypoints[0][1], 0.0, 0.0];
            Vehicle {
                id: 1000 + k,
                class,
                x,
                waypoints,
                k: 0,
                stopped_for: 0,
                stops: 0,
                inserted: 0,
            }
        })
        .collect()
}

fn run(
    s: usize,
    steps: usize,
    d_min: f64,
    method: StopMethod,
    rng_seed: u64,
    lost_every: usize,
) -> (f64, usize, usize) {
    let cls = classes();
    let vehicles = random_fleet(&cls, s, 6.0 + d_min, rng_seed);
    let d_max: Vec<f64> = vehicles
        .iter()
        .map(|v| [0.07, 0.08, 0.05][v.class])
        .collect();
    let settings = FleetSettings {
        tm: TmSettings {
            d_min,
            method,
            ..Default::default()
        },
        starvation_steps: 100,
        ..Default::default()
    };
    let mut fleet = Fleet::new(cls, vehicles, settings).unwrap();
    let mut min_dist = fleet.min_pairwise_distance();
    let (mut switches, mut verification_stops) = (0, 0);
    for t in 0..steps {
        // a random vertex of each vehicle's disturbance box, seeded per step
        let dist = |k: usize| {
            let mut r = StdRng::seed_from_u64(
                rng_seed.wrapping_add(salt()) ^ ((t as u64) << 20) ^ k as u64,
            );
            (0..4)
                .map(|_| {
                    if r.random::<bool>() {
                        d_max[k]
                    } else {
                        -d_max[k]
                    }
                })
                .collect::<Vec<f64>>()
        };
        let lost = |k: usize| lost_every > 0 && (k + t) % lost_every == 0;
        let rep = fleet.step(&dist, &lost).unwrap();
        switches += rep.switched.len();
        verification_stops += rep.stopped_by_verification.len();
        for v in &fleet.vehicles {
            let c = &fleet.classes[v.class];
            assert!(
                c.controller
                    .system()
                    .x_set()
                    .translated(&[v.waypoints[v.k][0], v.waypoints[v.k][1], 0.0, 0.0])
                    .unwrap()
                    .contains(&v.x),
                "state constraint at t = {t}"
            );
        }
        let d = fleet.min_pairwise_distance();
        min_dist = min_dist.min(d);
        assert!(
            if d_min == 0.0 { d > 0.0 } else { d >= d_min },
            "collision at t = {t}: distance {d}"
        );
    }
    (min_dist, switches, verification_stops)
}

#[test]
fn random_fleets_of_20_to_200_never_collide_over_2000_steps() {
    for (s, rng_seed) in [(20usize, 1u64), (200, 2)] {
        let (min_dist, switches, _) = run(s, 2000, 0.0, StopMethod::Exact { cap: 16 }, rng_seed, 0);
        assert!(
            switches > 10 * s,
            "vehicles must actually travel: {switches} switches"
        );
        assert!(min_dist > 0.0);
    }
}

#[test]
fn greedy_rule_with_safety_distance_and_lost_reports_stays_safe() {
    let (min_dist, switches, _) = run(60, 1000, 0.5, StopMethod::Greedy, 3, 7);
    assert!(min_dist >= 0.5 && switches > 0);
}

#[test]
fn bad_fleets_are_refused_with_typed_errors() {
    let cls = classes();
    let mut v = random_fleet(&cls, 3, 8.0, 5);
    v[2].id = v[0].id;
    assert!(matches!(
        Fleet::new(classes(), v, FleetSettings::default()),
        Err(GraphError::DuplicateVehicleId {
            first: 0,
            second: 2,
            ..
        })
    ));
    let mut v = random_fleet(&cls, 2, 8.0, 5);
    v[1] = Vehicle {
        id: 77,
        ..v[0].clone()
    };
    assert!(matches!(
        Fleet::new(classes(), v, FleetSettings::default()),
        Err(GraphError::OverlappingInitialRegions { .. })
    ));
    let mut v = random_fleet(&cls, 2, 8.0, 5);
    v[1].waypoints[3] = [500.0, 500.0];
    assert!(matches!(
        Fleet::new(classes(), v, FleetSettings::default()),
        Err(GraphError::WaypointStepTooLarge {
            vehicle: 1,
            index: 3,
            ..
        })
    ));
    let mut v = random_fleet(&cls, 2, 8.0, 5);
    v[0].x[0] += 90.0;
    assert!(matches!(
        Fleet::new(classes(), v, FleetSettings::default()),
        Err(GraphError::InitialOutsideDomain { vehicle: 0 })
    ));
    let mut v = random_fleet(&cls, 2, 8.0, 5);
    v[0].class = 9;
    assert!(matches!(
        Fleet::new(classes(), v, FleetSettings::default()),
        Err(GraphError::UnknownClass {
            vehicle: 0,
            class: 9,
            ..
        })
    ));
}

/// Two vehicles driving toward each other along x, 600 steps under `rule`: whether a
/// wait-for cycle and a starving vehicle were seen, the final gap along x, and the
/// waypoints each reached.
fn head_on(rule: TmRule) -> (bool, bool, f64, [usize; 2]) {
    let cls = vec![class([20.0, 15.0], 0.07, 2.0, 0)];
    let a: Vec<[f64; 2]> = (0..30).map(|k| [1.5 * k as f64, 0.0]).collect();
    let b: Vec<[f64; 2]> = (0..30).map(|k| [30.0 - 1.5 * k as f64, 0.0]).collect();
    let vehicle = |id: usize, waypoints: Vec<[f64; 2]>| Vehicle {
        id,
        class: 0,
        x: vec![waypoints[0][0], 0.0, 0.0, 0.0],
        waypoints,
        k: 0,
        stopped_for: 0,
        stops: 0,
        inserted: 0,
    };
    let settings = FleetSettings {
        tm: TmSettings {
            rule,
            ..Default::default()
        },
        starvation_steps: 20,
        ..Default::default()
    };
    let mut fleet = Fleet::new(cls, vec![vehicle(1, a), vehicle(2, b)], settings).unwrap();
    let (mut cycle_seen, mut starving_seen) = (false, false);
    for _ in 0..600 {
        let rep = fleet
            .step(&|_| vec![0.07, -0.07, 0.07, -0.07], &|_| false)
            .unwrap();
        cycle_seen |= rep.in_wait_cycle == vec![0, 1];
        starving_seen |= !rep.starving.is_empty();
        assert!(fleet.min_pairwise_distance() > 0.0);
    }
    let gap = (fleet.vehicles[0].x[0] - fleet.vehicles[1].x[0]).abs();
    let reached = [0, 1].map(|k| fleet.vehicles[k].k - fleet.vehicles[k].inserted);
    (cycle_seen, starving_seen, gap, reached)
}

#[test]
fn head_on_vehicles_deadlock_safely_under_the_thesis_rule_and_are_reported() {
    // neither can pass: both end up stopped, each waiting on the other's region (a
    // wait-for cycle), then starving; they got close before blocking each other
    let (cycle_seen, starving_seen, gap, _) = head_on(TmRule::Seed);
    assert!(cycle_seen && starving_seen);
    assert!(gap < 10.0, "gap {gap}");
}

#[test]
fn head_on_vehicles_pass_each_other_under_the_fair_rule() {
    // a side-step lets one give way: nobody starves and both reach their last waypoint
    let (_, starving_seen, gap, reached) = head_on(TmRule::Fair);
    assert!(!starving_seen);
    assert_eq!(reached, [29, 29], "gap {gap}");
}

/// The thesis's start: four vehicles 2–5 m apart, all in T⁰, each requesting a 5 m step
/// whose region covers the others. Under the thesis's rule without refinement they wait
/// on each other for ever; with `refine_after` they request shorter steps, all progress,
/// and none collides under vertex disturbances. The fair rule needs no refinement: its
/// detours start them.
#[test]
fn waypoint_refinement_or_the_fair_rule_breaks_the_seeds_initial_wait_cycle() {
    let run = |rule: TmRule, refine_after: u64| {
        let cls = vec![class([20.0, 15.0], 0.07, 5.1, 0)];
        let starts = [[2.0, -25.0], [-2.0, -20.0], [-3.0, -23.0], [3.0, -23.0]];
        let vehicles: Vec<Vehicle> = starts
            .iter()
            .enumerate()
            .map(|(k, s)| Vehicle {
                id: k,
                class: 0,
                x: vec![s[0], s[1], 0.0, 0.0],
                waypoints: (0..60).map(|j| [s[0], s[1] + 5.0 * j as f64]).collect(),
                k: 0,
                stopped_for: 0,
                stops: 0,
                inserted: 0,
            })
            .collect();
        let settings = FleetSettings {
            tm: TmSettings {
                rule,
                ..Default::default()
            },
            refine_after,
            ..Default::default()
        };
        let mut fleet = Fleet::new(cls, vehicles, settings).unwrap();
        let mut r = StdRng::seed_from_u64(5 + salt());
        for _ in 0..300 {
            let d: Vec<Vec<f64>> = (0..4)
                .map(|_| {
                    (0..4)
                        .map(|_| if r.random::<bool>() { 0.07 } else { -0.07 })
                        .collect()
                })
                .collect();
            fleet.step(&|k| d[k].clone(), &|_| false).unwrap();
            assert!(fleet.min_pairwise_distance() > 0.0);
        }
        fleet
            .vehicles
            .iter()
            .map(|v| v.k - v.inserted)
            .collect::<Vec<_>>()
    };
    let stuck = run(TmRule::Seed, 0);
    assert!(stuck.iter().filter(|&&k| k == 0).count() >= 2, "{stuck:?}");
    let moving = run(TmRule::Seed, 3);
    assert!(moving.iter().all(|&k| k >= 5), "{moving:?}");
    let moving = run(TmRule::Fair, 0);
    assert!(moving.iter().all(|&k| k >= 5), "{moving:?}");
}
