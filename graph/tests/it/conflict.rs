//! The conflict test and the traffic manager against an exact integer reference.
//!
//! Polygons have vertices on a binary grid (multiples of `h = 2^p`), placed at offsets
//! that are multiples of `h` too, so that every coordinate is exact in `f64` and the
//! reference decides intersection and distances in `i128` with no rounding at all —
//! by a different algorithm from the one under test (vertex containment plus edge
//! crossings instead of separating axes). Sizes run from ~1e-3 to ~1e6, offsets up to
//! 1e9, and `d_min` is 0 or a multiple of `h`.
#![allow(missing_docs, clippy::unwrap_used)]

use proptest::prelude::*;
use std::sync::Arc;
use stmpc_graph::region::{conflict, parry_distance, Region, Shape};
use stmpc_graph::selection::StopMethod;
use stmpc_graph::tm::{decide, Report, TmRule, TmSettings};

type P = [i128; 2];

fn cross(o: P, a: P, b: P) -> i128 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Integer convex hull, counter-clockwise, collinear points dropped.
fn hull(mut p: Vec<P>) -> Vec<P> {
    p.sort();
    p.dedup();
    let mut h: Vec<P> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let pts: Vec<P> = if pass == 0 {
            p.clone()
        } else {
            p.iter().rev().copied().collect()
        };
        for q in pts {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// `p` in the closed convex polygon `poly`.
fn inside(p: P, poly: &[P]) -> bool {
    let k = poly.len();
    (0..k).all(|i| cross(poly[i], poly[(i + 1) % k], p) >= 0)
}

fn on_segment(p: P, s: P, t: P) -> bool {
    cross(s, t, p) == 0
        && p[0] >= s[0].min(t[0])
        && p[0] <= s[0].max(t[0])
        && p[1] >= s[1].min(t[1])
        && p[1] <= s[1].max(t[1])
}

/// Closed segments `[a, b]` and `[c, d]` share a point.
fn segments_meet(a: P, b: P, c: P, d: P) -> bool {
    let (d1, d2) = (cross(c, d, a).signum(), cross(c, d, b).signum());
    let (d3, d4) = (cross(a, b, c).signum(), cross(a, b, d).signum());
    (d1 * d2 < 0 && d3 * d4 < 0)
        || on_segment(a, c, d)
        || on_segment(b, c, d)
        || on_segment(c, a, b)
        || on_segment(d, a, b)
}

/// The closed polygons share a point.
fn intersect(a: &[P], b: &[P]) -> bool {
    let (ka, kb) = (a.len(), b.len());
    a.iter().any(|&p| inside(p, b))
        || b.iter().any(|&p| inside(p, a))
        || (0..ka)
            .any(|i| (0..kb).any(|j| segments_meet(a[i], a[(i + 1) % ka], b[j], b[(j + 1) % kb])))
}

/// `dist(p, [s, t])² ≤ d2`, exactly.
fn point_segment_within(p: P, s: P, t: P, d2: i128) -> bool {
    let (e, w) = ([t[0] - s[0], t[1] - s[1]], [p[0] - s[0], p[1] - s[1]]);
    let along = e[0] * w[0] + e[1] * w[1];
    let len2 = e[0] * e[0] + e[1] * e[1];
    if along <= 0 {
        w[0] * w[0] + w[1] * w[1] <= d2
    } else if along >= len2 {
        let v = [p[0] - t[0], p[1] - t[1]];
        v[0] * v[0] + v[1] * v[1] <= d2
    } else {
        let c = e[0] * w[1] - e[1] * w[0];
        c * c <= d2 * len2
    }
}

/// The reference: the closed polygons are within distance `d` (integer, in units of h).
fn within(a: &[P], b: &[P], d: i128) -> bool {
    if intersect(a, b) {
        return true;
    }
    let near = |p: &[P], q: &[P]| {
        let k = q.len();
        p.iter()
            .any(|&v| (0..k).any(|i| point_segment_within(v, q[i], q[(i + 1) % k], d * d)))
    };
    d > 0 && (near(a, b) || near(b, a))
}

/// A test case: two integer polygons (in units of `h`) in their own frames, their
/// integer offsets, the grid step and `d_min` in units of `h`.
#[derive(Debug, Clone)]
struct Case {
    a: Vec<P>,
    b: Vec<P>,
    oa: P,
    ob: P,
    h: f64,
    d: i128,
}

impl Case {
    fn region(poly: &[P], o: P, h: f64) -> Region {
        let pts: Vec<[f64; 2]> = poly
            .iter()
            .map(|p| [p[0] as f64 * h, p[1] as f64 * h])
            .collect();
        let shape = Shape::from_vertices(&pts, "case").unwrap();
        Region::new(Arc::new(shape), [o[0] as f64 * h, o[1] as f64 * h])
    }
    fn regions(&self) -> (Region, Region) {
        (
            Self::region(&self.a, self.oa, self.h),
            Self::region(&self.b, self.ob, self.h),
        )
    }
    /// The reference, in `a`'s frame (small integers).
    fn expected(&self) -> bool {
        let shift = [self.ob[0] - self.oa[0], self.ob[1] - self.oa[1]];
        let b: Vec<P> = self
            .b
            .iter()
            .map(|p| [p[0] + shift[0], p[1] + shift[1]])
            .collect();
        within(&self.a, &b, self.d)
    }
    fn d_min(&self) -> f64 {
        self.d as f64 * self.h
    }
}

/// A convex polygon with integer vertices in `[−r, r]²` (3–8 points hulled), or a thin
/// rotated rectangle (an integer direction `(u, v)`, `l` times as long as wide).
fn polygon() -> impl Strategy<Value = Vec<P>> {
    let blob = (3i128..=64).prop_flat_map(|r| {
        prop::collection::vec(prop::array::uniform2(-r..=r), 3..=8).prop_map(hull)
    });
    let thin = (1i128..=4, -4i128..=4, 4i128..=40).prop_map(|(u, v, l)| {
        // corners 0, l·(u, v), l·(u, v) + (−v, u), (−v, u): l times longer than wide
        hull(vec![
            [0, 0],
            [l * u, l * v],
            [l * u - v, l * v + u],
            [-v, u],
        ])
    });
    prop_oneof![blob, thin].prop_filter("needs an area", |p| p.len() >= 3)
}

fn case(d_max: i128) -> impl Strategy<Value = Case> {
    (
        polygon(),
        polygon(),
        -10i32..=20,
        prop::array::uniform2(-1.0e9f64..1.0e9),
        prop::array::uniform2(-0.7f64..0.7),
        0..=d_max,
        0..3u8,
    )
        .prop_map(move |(a, b, e, far, near, d, critical)| {
            // sizes 2^e (≈ 1e-3 … 1e6); the grid step keeps |offset / h| < 2^52
            let size = 2f64.powi(e);
            let h = size / 64.0;
            let oa = [
                (far[0] / h).clamp(-4e15, 4e15).round() as i128,
                (far[1] / h).clamp(-4e15, 4e15).round() as i128,
            ];
            // b placed near a: a fraction of the sum of their extents
            let extent = |p: &[P]| p.iter().flatten().map(|x| x.abs()).max().unwrap_or(0);
            let reach = (extent(&a) + extent(&b)) as f64;
            let ob = [
                oa[0] + (near[0] * reach).round() as i128,
                oa[1] + (near[1] * reach).round() as i128,
            ];
            let mut c = Case { a, b, oa, ob, h, d };
            if d_max > 0 && critical > 0 {
                // d at the pair's distance: the smallest integer d with dist ≤ d, or one
                // less (dist ∈ (d − 1, d], often exactly d on this lattice)
                let at = (1..=4 * d_max)
                    .find(|&k| Case { d: k, ..c.clone() }.expected())
                    .unwrap_or(4 * d_max);
                c.d = if critical == 1 { at } else { at - 1 };
            }
            c
        })
}

/// Vehicle 0 stays in `stay`; vehicle 1, now in `from`, asks to move to `to`.
fn stay_and_move(stay: Region, from: Region, to: Region) -> Vec<Report> {
    vec![
        Report {
            id: 0,
            current: stay,
            requested: None,
            alternatives: vec![],
            waited: 0,
        },
        Report {
            id: 1,
            current: from,
            requested: Some(to),
            alternatives: vec![],
            waited: 0,
        },
    ]
}

/// Checks the conflict test and the TM on one case: a vehicle that stays in `a` and one
/// that asks to move from far away into `b`.
fn check(c: &Case) -> Result<(), TestCaseError> {
    let (ra, rb) = c.regions();
    let expected = c.expected();
    prop_assert_eq!(conflict(&ra, &rb, c.d_min()), expected, "conflict {:?}", c);
    prop_assert_eq!(conflict(&rb, &ra, c.d_min()), expected, "symmetry {:?}", c);
    let away = Region::new(
        rb.shape.clone(),
        [rb.offset[0] + 1e12 * c.h, rb.offset[1] - 1e12 * c.h],
    );
    let mut reports = stay_and_move(ra, away, rb);
    // the fair rule decides an urgent requester first: the same answer
    for (rule, waited) in [(TmRule::Seed, 0), (TmRule::Fair, 0), (TmRule::Fair, 5)] {
        reports[1].waited = waited;
        for method in [StopMethod::Greedy, StopMethod::Exact { cap: 16 }] {
            let settings = TmSettings {
                d_min: c.d_min(),
                method,
                rule,
                ..Default::default()
            };
            let go = decide(&reports, &settings).unwrap().go;
            prop_assert_eq!(
                go,
                vec![false, !expected],
                "{:?} {:?} {:?}",
                rule,
                method,
                c
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn every_intersecting_pair_conflicts_and_no_other(c in case(0)) {
        check(&c)?;
    }

    #[test]
    fn pairs_within_d_min_conflict_and_no_others(c in case(40)) {
        check(&c)?;
    }
}

/// The reproducer: interiors overlap by ~6.9e-3, parry2d's `f32` query reports
/// a positive distance, and the old test cleared the pair.
#[test]
fn the_reported_overlapping_pair_conflicts_and_the_tm_refuses_the_move() {
    let a = [[-0.98, 0.48], [-0.6, 0.31], [0.48, -0.14], [0.43, 0.67]];
    let b = [[-0.96, 0.43], [-0.64, -0.99], [0.22, -0.43], [-0.51, 0.28]];
    let sa = Arc::new(Shape::from_vertices(&a, "A").unwrap());
    let sb = Arc::new(Shape::from_vertices(&b, "B").unwrap());
    let ra = Region::new(sa, [0.0, 0.0]);
    let rb = Region::new(sb.clone(), [0.0, 0.0]);
    // (the overlap itself is proved by a witness point in the next test)
    assert!(conflict(&ra, &rb, 0.0));
    if let Some(d) = parry_distance(&ra, &rb) {
        // what the library baseline says; reported, not asserted
        eprintln!("parry2d distance of the overlapping pair: {d:e}");
    }
    let reports = stay_and_move(ra, Region::new(sb, [100.0, 100.0]), rb);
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
            assert_eq!(d.go, vec![false, false], "{rule:?} {method:?}");
        }
    }
}

/// The overlap of the reproducer is real: a point strictly inside both polygons.
#[test]
fn the_reproducer_overlaps_by_a_witness_point() {
    let a = [[-0.98, 0.48], [-0.6, 0.31], [0.48, -0.14], [0.43, 0.67]];
    let b = [[-0.96, 0.43], [-0.64, -0.99], [0.22, -0.43], [-0.51, 0.28]];
    // scale by 100: integer vertices, exact
    let to_int = |p: &[[f64; 2]]| -> Vec<P> {
        hull(
            p.iter()
                .map(|v| {
                    [
                        (v[0] * 100.0).round() as i128,
                        (v[1] * 100.0).round() as i128,
                    ]
                })
                .collect(),
        )
    };
    let (ia, ib) = (to_int(&a), to_int(&b));
    assert!(intersect(&ia, &ib));
    // a point strictly inside both (in hundredths, ×10 for resolution)
    let scale = |p: &[P]| -> Vec<P> { p.iter().map(|v| [v[0] * 10, v[1] * 10]).collect() };
    let (sa, sb) = (scale(&ia), scale(&ib));
    let strictly = |p: P, poly: &[P]| {
        let k = poly.len();
        (0..k).all(|i| cross(poly[i], poly[(i + 1) % k], p) > 0)
    };
    let witness = (-1000..1000)
        .flat_map(|x| (-1000..1000).map(move |y| [x, y]))
        .find(|&p| strictly(p, &sa) && strictly(p, &sb));
    assert!(witness.is_some(), "no common interior point");
}

/// Regions exactly `d_min` apart conflict (strict separation everywhere), one grid step
/// farther apart do not, at `d_min = 0` and `d_min > 0` alike.
#[test]
fn the_rule_is_strict_separation_for_every_d_min() {
    let s = Arc::new(Shape::rectangle([0.0, 0.0], [1.0, 1.0]).unwrap());
    // 1 + d is exact in f64 for these d, so the gaps below are exactly d
    for d in [0.0, 0.25, 1.828125] {
        let a = Region::new(s.clone(), [0.0, 0.0]);
        let touching = Region::new(s.clone(), [1.0 + d, 0.0]);
        assert!(conflict(&a, &touching, d), "gap exactly {d}");
        let apart = Region::new(s.clone(), [1.0 + d + 1e-9, 0.0]);
        assert!(!conflict(&a, &apart, d), "gap {d} + 1e-9");
        // corner to corner: b's lower-left corner at distance exactly d from a's
        let corner = Region::new(s.clone(), [1.0 + d, 1.0]);
        assert!(conflict(&a, &corner, d), "corner gap {d}");
    }
}

/// The generators are not vacuous: they produce conflicting and free pairs in similar
/// numbers, and many pairs on the boundary (within `d_min` but not within one grid
/// step less, or touching with no vertex strictly inside the other polygon).
#[test]
fn the_cases_cover_both_answers_and_the_boundary() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    for d_max in [0, 40] {
        let (mut hit, mut boundary, total) = (0, 0, 3000);
        let strategy = case(d_max);
        for _ in 0..total {
            let c = strategy.new_tree(&mut runner).unwrap().current();
            let shift = [c.ob[0] - c.oa[0], c.ob[1] - c.oa[1]];
            let b: Vec<P> =
                c.b.iter()
                    .map(|p| [p[0] + shift[0], p[1] + shift[1]])
                    .collect();
            let now = within(&c.a, &b, c.d);
            hit += usize::from(now);
            let less = if c.d > 0 {
                within(&c.a, &b, c.d - 1)
            } else {
                // touching: shrink both by scaling ×2 about the first vertex… use a strict test
                let strictly = |p: P, poly: &[P]| {
                    let k = poly.len();
                    (0..k).all(|i| cross(poly[i], poly[(i + 1) % k], p) > 0)
                };
                c.a.iter().any(|&p| strictly(p, &b)) || b.iter().any(|&p| strictly(p, &c.a))
            };
            boundary += usize::from(now && !less);
        }
        assert!(
            hit > total / 5 && hit < total * 4 / 5,
            "{hit} of {total} conflict"
        );
        assert!(
            boundary > total / 50,
            "{boundary} of {total} on the boundary"
        );
        eprintln!("d ≤ {d_max}: {hit} of {total} conflict, {boundary} on the boundary");
    }
}

/// A region built from a state-space set contains the exact projection: here a 2-D
/// box whose corners are not representable after the row normalisation, and a 4-D set
/// whose shadow is a box; every corner of the exact projection lies in the region.
#[test]
fn regions_from_sets_contain_the_exact_projection() {
    use stmpc_geometry::{HPolytope, Tolerance};
    let tol = Tolerance::DEFAULT;
    let lo = [0.1, -0.3];
    let hi = [0.7, 1.9];
    let b2 = HPolytope::from_box(&lo, &hi).unwrap();
    let b4 = HPolytope::from_box(&[lo[0], lo[1], -5.0, -5.0], &[hi[0], hi[1], 5.0, 5.0]).unwrap();
    let shapes = [
        Shape::from_set(&b2, [0, 1], &tol, "2-D").unwrap(),
        Shape::from_set(&b4, [0, 1], &tol, "4-D").unwrap(),
    ];
    for shape in shapes {
        let region = Arc::new(shape);
        for corner in [lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]] {
            // a tiny square at the exact corner must touch the region
            let dot = Arc::new(
                Shape::rectangle(
                    [corner[0], corner[1]],
                    [corner[0] + 1e-12, corner[1] + 1e-12],
                )
                .unwrap(),
            );
            assert!(conflict(
                &Region::new(region.clone(), [0.0, 0.0]),
                &Region::new(dot, [0.0, 0.0]),
                0.0
            ));
        }
        // and it is not much larger: 1e-6 outside a corner is free
        let outside = Arc::new(
            Shape::rectangle([hi[0] + 1e-6, hi[1] + 1e-6], [hi[0] + 1.0, hi[1] + 1.0]).unwrap(),
        );
        assert!(!conflict(
            &Region::new(region.clone(), [0.0, 0.0]),
            &Region::new(outside, [0.0, 0.0]),
            0.0
        ));
    }
}

/// A region at a non-finite offset conflicts with everything near or far: neither the
/// broad phase nor the narrow phase clears it.
#[test]
fn non_finite_offsets_always_conflict() {
    let s = Arc::new(Shape::rectangle([0.0, 0.0], [1.0, 1.0]).unwrap());
    let a = Region::new(s.clone(), [0.0, 0.0]);
    for bad in [
        [f64::NAN, 0.0],
        [0.0, f64::INFINITY],
        [f64::NEG_INFINITY, f64::NAN],
    ] {
        let b = Region::new(s.clone(), bad);
        assert!(conflict(&a, &b, 0.0));
        let (edges, _) = stmpc_graph::collision::conflicting_pairs(&[&a, &b], 0.0, &|_, _| false);
        assert_eq!(edges, vec![(0, 1)], "{bad:?}");
    }
}
