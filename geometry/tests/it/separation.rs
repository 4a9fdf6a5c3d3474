//! The floating-point filter of the separation test never contradicts the big-integer
//! path, at placements within a few ulps of touching (where its error bounds matter),
//! and `robust::orient2d` agrees with the big-integer orientation.
#![allow(missing_docs, clippy::unwrap_used)]

use proptest::prelude::*;
use stmpc_geometry::planar::exact::orient;
use stmpc_geometry::planar::separation::{
    farther_than, farther_than_exact, farther_than_filtered, ExactPolygon,
};

/// A random convex polygon (hull of 3–9 points) of radius `r` around the origin.
fn polygon() -> impl Strategy<Value = ExactPolygon> {
    (
        prop::collection::vec(prop::array::uniform2(-1.0f64..1.0), 3..=9),
        -12i32..=12,
    )
        .prop_filter_map("flat", |(p, e)| {
            let r = 10f64.powi(e / 2);
            let pts: Vec<[f64; 2]> = p.iter().map(|q| [q[0] * r, q[1] * r]).collect();
            ExactPolygon::hull(&pts)
        })
}

/// The offset along `dir` from `oa` at which `b` stops being farther than `d` from `a`,
/// found by bisection with the exact test (to the last bit).
fn critical_offset(
    a: &ExactPolygon,
    oa: [f64; 2],
    b: &ExactPolygon,
    dir: [f64; 2],
    d: f64,
) -> [f64; 2] {
    let at = |t: f64| [oa[0] + t * dir[0], oa[1] + t * dir[1]];
    let far = 4.0 * (a.radius() + b.radius()) + 2.0 * d + 1.0;
    let (mut lo, mut hi) = (0.0, far);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if farther_than_exact(a, oa, b, at(mid), d) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    at(hi)
}

fn ulps(x: f64, k: i64) -> f64 {
    if x == 0.0 {
        return k as f64 * f64::MIN_POSITIVE;
    }
    f64::from_bits((x.to_bits() as i64 + k.signum() * k.abs() * x.signum() as i64) as u64)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn the_filter_agrees_with_the_exact_path_near_contact(
        a in polygon(),
        b in polygon(),
        angle in 0.0f64..std::f64::consts::TAU,
        at in prop::array::uniform2(-1.0f64..1.0),
        lift in prop_oneof![Just(0i32), 0i32..=30],
        d_frac in prop_oneof![Just(0.0), 0.0f64..2.0],
    ) {
        // offsets from the polygons' own size up to 2^30 times it: the smaller, the
        // closer the placement's ulps come to the rounding of the filter itself
        let size = a.radius() + b.radius();
        let far = [at[0] * size * 2f64.powi(lift), at[1] * size * 2f64.powi(lift)];
        let d = d_frac * a.radius().min(b.radius());
        let dir = [angle.cos(), angle.sin()];
        let ob = critical_offset(&a, far, &b, dir, d);
        for kx in -3i64..=3 {
            for ky in -3i64..=3 {
                let o = [ulps(ob[0], kx), ulps(ob[1], ky)];
                let exact = farther_than_exact(&a, far, &b, o, d);
                if let Some(f) = farther_than_filtered(&a, far, &b, o, d) {
                    prop_assert_eq!(f, exact, "offset {:?}, d {}", o, d);
                }
                prop_assert_eq!(farther_than(&a, far, &b, o, d), exact);
                prop_assert_eq!(farther_than(&b, o, &a, far, d), exact, "symmetry");
            }
        }
        // the filter may abstain at contact, but not on a clear miss or a clear hit
        let clear = [ob[0] + 2.0 * dir[0] * (a.radius() + b.radius()), ob[1] + 2.0 * dir[1] * (a.radius() + b.radius())];
        prop_assert_eq!(farther_than_filtered(&a, far, &b, clear, d), Some(true));
        // centroids on top of each other: a clear overlap
        let centroid = |p: &ExactPolygon| {
            let k = p.vertices().len() as f64;
            let s = p.vertices().iter().fold([0.0, 0.0], |s, v| [s[0] + v[0], s[1] + v[1]]);
            [s[0] / k, s[1] / k]
        };
        let (ca, cb) = (centroid(&a), centroid(&b));
        let on_top = [far[0] + ca[0] - cb[0], far[1] + ca[1] - cb[1]];
        prop_assert_eq!(farther_than_filtered(&a, far, &b, on_top, d), Some(false));
    }

    #[test]
    fn robust_orient2d_agrees_with_big_integers(
        a in prop::array::uniform2(-1.0e3f64..1.0e3),
        t in 0.0f64..1.0,
        b in prop::array::uniform2(-1.0e3f64..1.0e3),
        nudge in -4i64..=4,
    ) {
        // c on (or a few ulps off) the line through a and b: the hard cases
        let c = [a[0] + t * (b[0] - a[0]), ulps(a[1] + t * (b[1] - a[1]), nudge)];
        let p = |q: [f64; 2]| robust::Coord { x: q[0], y: q[1] };
        let fast = robust::orient2d(p(a), p(b), p(c)).total_cmp(&0.0);
        prop_assert_eq!(fast, orient(a, b, c));
    }
}

#[test]
fn tiny_and_huge_coordinates_take_the_big_integer_orientation() {
    // outside robust's range assumptions: the hull must still be exact
    for s in [1e-310, 1e-200, 1e200] {
        let p = ExactPolygon::hull(&[[0.0, 0.0], [s, 0.0], [s, s], [0.0, s], [0.5 * s, 0.5 * s]])
            .unwrap();
        p.assert_well_formed();
        assert_eq!(p.vertices().len(), 4, "scale {s}");
        // two such squares one unit of the scale apart touch; a little farther, apart
        assert!(!farther_than(&p, [0.0, 0.0], &p, [s, 0.0], 0.0));
        assert!(farther_than(&p, [0.0, 0.0], &p, [2.5 * s, 0.0], 0.0));
    }
}
