//! Constrained zonotopes against the H-polytope path (n = 2…4): support functions in 50
//! random unit directions, membership of sampled points, with degenerate generators
//! (zero columns, parallel pairs) and redundant constraints; inner reductions inside,
//! outer reductions around, the inner Pontryagin difference against `x + d ∈ S`.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic, clippy::expect_used)]

use crate::common::*;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::Rng;
use stmpc_geometry::constrained::Complexity;
use stmpc_geometry::lp::LpBackend;
use stmpc_geometry::{
    AxisBox, ConstrainedZonotope, GeometryError, HPolytope, Numerics, Support, Tolerance, Zonotope,
};

const TOL: Tolerance = Tolerance::DEFAULT;

fn num() -> Numerics {
    Numerics::default()
}

/// `n = 2, 3, 4`, each with its own seeded generator (`seed + n`).
fn dims(seed: u64) -> impl Iterator<Item = (usize, StdRng)> {
    (2..=4).map(move |n| (n, rng(seed + n as u64)))
}

/// A zonotope with `k` random generators, one zero column and one generator parallel to
/// the first (degenerate input).
fn degenerate_zonotope(r: &mut StdRng, n: usize, k: usize) -> Zonotope {
    let c: Vec<f64> = (0..n).map(|_| r.random::<f64>() - 0.5).collect();
    let mut gens: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..n).map(|_| r.random::<f64>() * 2.0 - 1.0).collect())
        .collect();
    let par: Vec<f64> = gens[0].iter().map(|v| -0.5 * v).collect();
    gens.push(par);
    gens.push(vec![0.0; n]);
    Zonotope::new(&c, &gens).unwrap()
}

/// The zonotope with its zero column kept, as a constrained zonotope.
fn cz_of_zonotope_with_zero(z: &Zonotope) -> ConstrainedZonotope {
    let n = z.center().len();
    let mut g: Vec<Vec<f64>> = (0..n)
        .map(|i| z.generators().iter().map(|v| v[i]).collect())
        .collect();
    g.iter_mut().for_each(|row| row.push(0.0));
    ConstrainedZonotope::from_rows(z.center(), &g, &[], &[]).unwrap()
}

/// Random half-spaces through points near the centre of `z` (they cut it).
fn cutting_halfspaces(r: &mut StdRng, z: &Zonotope, m: usize) -> HPolytope {
    let n = z.center().len();
    let mut a = Vec::new();
    let mut b = Vec::new();
    for _ in 0..m {
        let d = gaussian_unit(r, n);
        let h = z.support_value(&d).unwrap();
        let lo = -z
            .support_value(&d.iter().map(|v| -v).collect::<Vec<_>>())
            .unwrap();
        b.push(lo + (0.5 + 0.4 * r.random::<f64>()) * (h - lo));
        a.push(d);
    }
    HPolytope::from_halfspaces(&a, &b).unwrap()
}

/// `|h_Z(d) − h_P(d)| ≤ eps` in 50 random unit directions.
fn same_support(z: &ConstrainedZonotope, p: &HPolytope, r: &mut StdRng, eps: f64) {
    for _ in 0..50 {
        let d = gaussian_unit(r, p.dim());
        let hz = z.support_value(&d).unwrap();
        let hp = h_reference(p, &d);
        assert!((hz - hp).abs() <= eps, "h_Z = {hz}, h_P = {hp} in {d:?}");
    }
}

/// Sampled points: membership agrees with the polytope's away from its boundary.
fn same_members(z: &ConstrainedZonotope, p: &HPolytope, r: &mut StdRng) {
    let bb = p.bounding_box().unwrap();
    let mut inside = 0;
    for x in samples(r, bb.lo(), bb.hi(), 0.2, 60) {
        let v = p.max_violation(&x);
        if v.abs() < 1e-6 {
            continue;
        }
        inside += usize::from(v < 0.0);
        assert_eq!(
            z.contains(&x, &num()).unwrap(),
            v < 0.0,
            "x = {x:?}, violation {v}"
        );
    }
    assert!(inside > 0, "no sampled point inside");
}

/// [`same_support`] (to 1e-7) and [`same_members`].
fn same_set_as(z: &ConstrainedZonotope, p: &HPolytope, r: &mut StdRng) {
    same_support(z, p, r, 1e-7);
    same_members(z, p, r);
}

/// Points of `z`: support maximisers in random directions and their midpoints.
fn points_of(z: &ConstrainedZonotope, r: &mut StdRng, k: usize) -> Vec<Vec<f64>> {
    let boundary: Vec<Vec<f64>> = (0..k)
        .map(|_| z.support(&gaussian_unit(r, z.dim())).unwrap().1)
        .collect();
    let mut out = boundary.clone();
    for w in boundary.windows(2) {
        let t = r.random::<f64>();
        out.push(
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| t * a + (1.0 - t) * b)
                .collect(),
        );
    }
    out
}

#[test]
fn from_hpolytope_matches_the_polytope() {
    for (n, mut r) in dims(10) {
        for m in [3usize, 8] {
            let p = random_polytope(&mut r, n, m);
            let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
            z.assert_well_formed();
            same_set_as(&z, &p, &mut r);
        }
    }
}

#[test]
fn redundant_rows_and_constraints_change_nothing() {
    for (n, mut r) in dims(20) {
        let p = random_polytope(&mut r, n, 5);
        // every row twice, and a far-away row: redundant half-spaces
        let mut a: Vec<Vec<f64>> = p.rows();
        let mut b: Vec<f64> = p.b().to_vec();
        a.extend(p.rows());
        b.extend(p.b().iter().map(|v| v + 0.0));
        a.push(vec![1.0; n]);
        b.push(1e3);
        let q = HPolytope::from_halfspaces(&a, &b).unwrap();
        let z = ConstrainedZonotope::from_hpolytope(&q, &TOL).unwrap();
        same_support(&z, &p, &mut r, 1e-7);
        // a constraint row repeated (scaled) and a sum of two rows: dependent equalities
        let ng = z.n_generators();
        let am = z.constraint_matrix();
        let mut rows: Vec<Vec<f64>> = (0..am.nrows())
            .map(|i| (0..ng).map(|j| am[(i, j)]).collect())
            .collect();
        let mut rhs = z.constraint_rhs().to_vec();
        rows.push(rows[0].iter().map(|v| 3.0 * v).collect());
        rhs.push(3.0 * rhs[0]);
        if rows.len() > 2 {
            rows.push(rows[0].iter().zip(&rows[1]).map(|(x, y)| x + y).collect());
            rhs.push(rhs[0] + rhs[1]);
        }
        let gm = z.generators();
        let g: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..ng).map(|j| gm[(i, j)]).collect())
            .collect();
        let w = ConstrainedZonotope::from_rows(z.center(), &g, &rows, &rhs).unwrap();
        same_set_as(&w, &p, &mut r);
        let s = w.simplified(&TOL).unwrap();
        assert!(
            s.n_constraints() <= z.n_constraints(),
            "{} > {}",
            s.n_constraints(),
            z.n_constraints()
        );
        same_support(&s, &p, &mut r, 1e-7);
    }
}

#[test]
fn intersection_with_a_polytope_matches() {
    for (n, mut r) in dims(30) {
        for _ in 0..3 {
            let zono = degenerate_zonotope(&mut r, n, n + 2);
            let h = cutting_halfspaces(&mut r, &zono, 3);
            let z = cz_of_zonotope_with_zero(&zono)
                .intersection_hpolytope(&h)
                .unwrap();
            let p = zono.to_hpolytope(&TOL).unwrap().intersection(&h).unwrap();
            same_set_as(&z, &p, &mut r);
        }
    }
}

#[test]
fn intersection_of_two_matches() {
    for (n, mut r) in dims(40) {
        let p = random_polytope(&mut r, n, 6);
        let mut q = random_polytope(&mut r, n, 6);
        // move q to overlap p
        let cp = p.chebyshev_ball().unwrap().center;
        let cq = q.chebyshev_ball().unwrap().center;
        q = q
            .translated(
                &cp.iter()
                    .zip(&cq)
                    .map(|(a, b)| 0.5 * (a - b))
                    .collect::<Vec<_>>(),
            )
            .unwrap();
        let zp = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
        let zq = ConstrainedZonotope::from_hpolytope(&q, &TOL).unwrap();
        let both = p.intersection(&q).unwrap();
        let z = zp.intersection(&zq).unwrap();
        same_set_as(&z, &both, &mut r);
        // the generalised intersection with R = I is the same set
        let id = faer::Mat::<f64>::identity(n, n);
        same_support(
            &zp.generalized_intersection(id.as_ref(), &zq).unwrap(),
            &both,
            &mut r,
            1e-7,
        );
        same_support(
            &zp.generalized_intersection_hpolytope(id.as_ref(), &q)
                .unwrap(),
            &both,
            &mut r,
            1e-7,
        );
    }
}

#[test]
fn disjoint_sets_are_empty() {
    for n in 2..=4 {
        let a = ConstrainedZonotope::from_box(&AxisBox::new(&vec![0.0; n], &vec![1.0; n]).unwrap());
        let b = ConstrainedZonotope::from_box(&AxisBox::new(&vec![1.5; n], &vec![2.0; n]).unwrap());
        let e = a.intersection(&b).unwrap();
        assert!(e.is_empty(&num()).unwrap());
        assert!(matches!(
            e.support_value(&vec![1.0; n]),
            Err(GeometryError::EmptySet { .. })
        ));
        assert!(matches!(
            e.interval_hull(&num()),
            Err(GeometryError::EmptySet { .. })
        ));
        assert!(!e.contains(&vec![0.5; n], &num()).unwrap());
        // touching at one corner: not empty, the corner is the set
        let t = ConstrainedZonotope::from_box(&AxisBox::new(&vec![1.0; n], &vec![2.0; n]).unwrap());
        let corner = a.intersection(&t).unwrap();
        assert!(!corner.is_empty(&num()).unwrap());
        let hull = corner.interval_hull(&num()).unwrap();
        assert!(
            hull.lo()
                .iter()
                .chain(hull.hi())
                .all(|v| (v - 1.0).abs() < 1e-7),
            "{hull:?}"
        );
        // a half-space that misses the set entirely
        let miss = HPolytope::from_halfspaces(&[vec![1.0; n]], &[-1.0]).unwrap();
        assert!(a
            .intersection_hpolytope(&miss)
            .unwrap()
            .is_empty(&num())
            .unwrap());
        assert!(!a.is_empty(&num()).unwrap());
    }
}

#[test]
fn linear_maps_match_the_support_identity() {
    for (n, mut r) in dims(50) {
        let p = random_polytope(&mut r, n, 6);
        let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
        for k in [1usize, n - 1, n, n + 1] {
            let m = faer::Mat::<f64>::from_fn(k, n, |_, _| r.random::<f64>() * 2.0 - 1.0);
            let y = z.linear_map(m.as_ref()).unwrap();
            for _ in 0..50 {
                let d = gaussian_unit(&mut r, k);
                let back: Vec<f64> = (0..n)
                    .map(|j| (0..k).map(|i| m[(i, j)] * d[i]).sum())
                    .collect();
                let want = h_reference(&p, &back);
                let got = y.support_value(&d).unwrap();
                assert!((got - want).abs() < 1e-7, "k = {k}: {got} vs {want}");
            }
        }
        // invertible: against the H-polytope image
        let m = faer::Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                2.0
            } else {
                0.3 * (i + 2 * j) as f64 / n as f64
            }
        });
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        let img = p.affine_image(&m, Some(&t)).unwrap();
        same_support(&z.affine_map(m.as_ref(), &t).unwrap(), &img, &mut r, 1e-7);
        // singular map: flat image, membership off the image is refused
        let mut sing = m.clone();
        for j in 0..n {
            sing[(n - 1, j)] = sing[(0, j)];
        }
        let flat = z.linear_map(sing.as_ref()).unwrap();
        let x = flat.interior_point(&num()).unwrap().point;
        assert!(flat.contains(&x, &num()).unwrap());
        let mut off = x.clone();
        off[n - 1] += 0.1;
        assert!(!flat.contains(&off, &num()).unwrap());
    }
}

#[test]
fn sums_and_products_match() {
    for (n, mut r) in dims(60) {
        let p = random_polytope(&mut r, n, 5);
        let zono = degenerate_zonotope(&mut r, n, 2);
        let zp = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
        let sum = p.minkowski_sum_zonotope(&zono).unwrap();
        same_support(
            &zp.minkowski_sum_zonotope(&zono).unwrap(),
            &sum,
            &mut r,
            1e-7,
        );
        same_members(&zp.minkowski_sum_zonotope(&zono).unwrap(), &sum, &mut r);
        let q = random_polytope(&mut r, n, 4);
        let zq = ConstrainedZonotope::from_hpolytope(&q, &TOL).unwrap();
        same_support(
            &zp.minkowski_sum(&zq).unwrap(),
            &p.minkowski_sum(&q).unwrap(),
            &mut r,
            1e-7,
        );
        let bx = AxisBox::new(&vec![-0.1; n], &vec![0.3; n]).unwrap();
        let pb = p.minkowski_sum(&bx.to_hpolytope()).unwrap();
        same_support(&zp.minkowski_sum_box(&bx).unwrap(), &pb, &mut r, 1e-7);
        if n <= 3 {
            let small = random_polytope(&mut r, 1, 2);
            let prod = p.cartesian_product(&small);
            let zs = ConstrainedZonotope::from_hpolytope(&small, &TOL).unwrap();
            same_support(&zp.cartesian_product(&zs), &prod, &mut r, 1e-7);
        }
    }
}

#[test]
fn interval_hull_and_interior_point_match() {
    for (n, mut r) in dims(70) {
        let p = random_polytope(&mut r, n, 7);
        let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
        let (hz, hp) = (z.interval_hull(&num()).unwrap(), p.bounding_box().unwrap());
        for j in 0..n {
            assert!(
                (hz.lo()[j] - hp.lo()[j]).abs() < 1e-7 && (hz.hi()[j] - hp.hi()[j]).abs() < 1e-7
            );
        }
        let c = z.interior_point(&num()).unwrap();
        assert!(c.norm < 1.0 && p.max_violation(&c.point) <= 1e-9, "{c:?}");
        assert!(z.contains(&c.point, &num()).unwrap());
    }
}

#[test]
fn every_backend_gives_the_same_support() {
    let mut r = rng(80);
    let p = random_polytope(&mut r, 3, 6);
    let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
    for _ in 0..20 {
        let d = gaussian_unit(&mut r, 3);
        let want = h_reference(&p, &d);
        for lp in LpBackend::ALL {
            let (h, x) = z.support_with(&d, &num().with_lp(lp)).unwrap();
            assert!((h - want).abs() < 1e-6, "{lp:?}: {h} vs {want}");
            assert!(p.max_violation(&x) < 1e-6, "{lp:?}: maximiser outside");
        }
    }
}

/// Inner reductions: sampled points inside the original, supports below it.
fn check_inner(
    inner: &ConstrainedZonotope,
    z: &ConstrainedZonotope,
    p: &HPolytope,
    r: &mut StdRng,
) {
    for x in points_of(inner, r, 20) {
        assert!(
            p.max_violation(&x) < 1e-7,
            "inner point outside by {}",
            p.max_violation(&x)
        );
        assert!(z.contains(&x, &num()).unwrap());
    }
    for _ in 0..50 {
        let d = gaussian_unit(r, p.dim());
        let (hi, hz) = (inner.support_value(&d).unwrap(), h_reference(p, &d));
        assert!(hi <= hz + 1e-7, "inner support {hi} above {hz}");
    }
}

#[test]
fn inner_reductions_are_inside() {
    for (n, mut r) in dims(90) {
        for m in [4usize, 9] {
            let p = random_polytope(&mut r, n, m);
            let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
            let nc = z.n_constraints();
            for max_constraints in [nc / 2, 0] {
                let limit = Complexity {
                    max_generators: z.n_generators(),
                    max_constraints,
                };
                let inner = z.reduced_inner(limit, &num()).unwrap();
                assert!(inner.n_constraints() <= max_constraints);
                check_inner(&inner, &z, &p, &mut r);
            }
            let few = Complexity {
                max_generators: n + 1,
                max_constraints: nc,
            };
            let inner = z.reduced_inner(few, &num()).unwrap();
            assert!(inner.n_generators() <= n + 1);
            check_inner(&inner, &z, &p, &mut r);
            let zono = z.inner_zonotope(&num()).unwrap();
            assert_eq!(zono.n_constraints(), 0);
            check_inner(&zono, &z, &p, &mut r);
            // not a point: the inner zonotope keeps some width
            let w = zono.interval_hull(&num()).unwrap();
            assert!(w.radii().iter().any(|v| *v > 1e-3), "{w:?}");
        }
    }
}

#[test]
fn outer_reductions_are_around() {
    for (n, mut r) in dims(100) {
        for m in [4usize, 9] {
            let p = random_polytope(&mut r, n, m);
            let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
            let nc = z.n_constraints();
            for limit in [
                Complexity {
                    max_generators: z.n_generators(),
                    max_constraints: nc / 2,
                },
                Complexity {
                    max_generators: z.n_generators(),
                    max_constraints: 0,
                },
                Complexity {
                    max_generators: n + nc,
                    max_constraints: nc,
                },
                Complexity {
                    max_generators: n,
                    max_constraints: 0,
                },
            ] {
                let outer = z.reduced_outer(limit, &num()).unwrap();
                assert!(outer.n_constraints() <= limit.max_constraints);
                assert!(outer.n_generators() <= limit.max_generators);
                for _ in 0..50 {
                    let d = gaussian_unit(&mut r, n);
                    let (ho, hz) = (outer.support_value(&d).unwrap(), h_reference(&p, &d));
                    assert!(ho >= hz - 1e-7, "{limit:?}: outer support {ho} below {hz}");
                }
                for x in points_of(&z, &mut r, 10) {
                    assert!(
                        outer.contains(&x, &num()).unwrap(),
                        "{limit:?}: point of Z outside"
                    );
                }
            }
            let bad = Complexity {
                max_generators: n - 1,
                max_constraints: 0,
            };
            assert!(matches!(
                z.reduced_outer(bad, &num()),
                Err(GeometryError::InvalidArgument {
                    what: "Complexity.max_generators",
                    ..
                })
            ));
        }
    }
}

#[test]
fn inner_pontryagin_difference_is_certified() {
    for (n, mut r) in dims(110) {
        let p = random_polytope(&mut r, n, 6);
        let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
        let d = AxisBox::symmetric(&vec![0.05; n]).unwrap();
        let inner = z
            .pontryagin_difference_box_inner(&d, &num())
            .unwrap()
            .expect("non-empty");
        let exact = p.pontryagin_difference(&d).unwrap();
        for x in points_of(&inner, &mut r, 20) {
            for v in d.corners() {
                let y: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + b).collect();
                assert!(
                    p.max_violation(&y) < 1e-7,
                    "x + d outside by {}",
                    p.max_violation(&y)
                );
                assert!(z.contains(&y, &num()).unwrap());
            }
        }
        for _ in 0..50 {
            let dir = gaussian_unit(&mut r, n);
            assert!(inner.support_value(&dir).unwrap() <= h_reference(&exact, &dir) + 1e-7);
        }
        // a zonotope D with a generator out of the axes
        let zd = Zonotope::new(
            &vec![0.01; n],
            &[vec![0.03; n], (0..n).map(|i| 0.02 * i as f64).collect()],
        )
        .unwrap();
        if let Some(inner) = z.pontryagin_difference_inner(&zd, &num()).unwrap() {
            let corners = AxisBox::symmetric(&[1.0, 1.0]).unwrap().corners();
            for x in points_of(&inner, &mut r, 10) {
                for t in &corners {
                    let y: Vec<f64> = (0..n)
                        .map(|i| {
                            x[i] + zd.center()[i]
                                + t[0] * zd.generators()[0][i]
                                + t[1] * zd.generators()[1][i]
                        })
                        .collect();
                    assert!(p.max_violation(&y) < 1e-7);
                }
            }
        }
    }
}

#[test]
fn a_subtrahend_too_large_certifies_nothing() {
    let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap());
    let d = AxisBox::symmetric(&[1.5, 0.1]).unwrap();
    assert_eq!(z.pontryagin_difference_box_inner(&d, &num()).unwrap(), None);
    // D out of the span of a flat Z
    let flat =
        ConstrainedZonotope::from_rows(&[0.0, 0.0], &[vec![1.0], vec![0.0]], &[], &[]).unwrap();
    let up = AxisBox::symmetric(&[0.1, 0.1]).unwrap();
    assert_eq!(
        flat.pontryagin_difference_box_inner(&up, &num()).unwrap(),
        None
    );
    // a box minus a smaller box is exact
    let d = AxisBox::symmetric(&[0.25, 0.5]).unwrap();
    let inner = z
        .pontryagin_difference_box_inner(&d, &num())
        .unwrap()
        .unwrap();
    let h = inner.interval_hull(&num()).unwrap();
    assert!(
        (h.hi()[0] - 0.75).abs() < 1e-9 && (h.hi()[1] - 0.5).abs() < 1e-9,
        "{h:?}"
    );
}

#[test]
fn serde_round_trip_and_validation() {
    let mut r = rng(120);
    let p = random_polytope(&mut r, 3, 5);
    let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
    let json = serde_json::to_string(&z).unwrap();
    let back: ConstrainedZonotope = serde_json::from_str(&json).unwrap();
    assert_eq!(back, z);
    for (bad, needle) in [
        (r#"{"c": [0.0], "G": [[1.0], [2.0]]}"#, "rows of G"),
        (
            r#"{"c": [0.0, 0.0], "G": [[1.0], [2.0, 3.0]]}"#,
            "row length of G",
        ),
        (
            r#"{"c": [0.0], "G": [[1.0]], "A": [[1.0, 2.0]], "b": [0.0]}"#,
            "row length of A",
        ),
        (
            r#"{"c": [0.0], "G": [[1.0]], "A": [[1.0]], "b": []}"#,
            "length of b",
        ),
        (r#"{"c": [], "G": []}"#, "centre"),
    ] {
        let e = serde_json::from_str::<ConstrainedZonotope>(bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{bad}: {e}");
    }
}

#[test]
fn bad_input_is_refused_by_name() {
    let z = ConstrainedZonotope::from_box(&AxisBox::symmetric(&[1.0, 1.0]).unwrap());
    let e = ConstrainedZonotope::from_rows(&[0.0], &[vec![f64::NAN]], &[], &[]).unwrap_err();
    assert!(
        matches!(
            e,
            GeometryError::NonFinite {
                what: "constrained zonotope G",
                ..
            }
        ),
        "{e}"
    );
    assert!(matches!(
        z.support_value(&[1.0]),
        Err(GeometryError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        z.support_value(&[1.0, f64::INFINITY]),
        Err(GeometryError::NonFinite { .. })
    ));
    let m = faer::Mat::<f64>::zeros(2, 3);
    assert!(matches!(
        z.linear_map(m.as_ref()),
        Err(GeometryError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        z.minkowski_sum(&ConstrainedZonotope::from_point(&[0.0]).unwrap()),
        Err(GeometryError::DimensionMismatch { .. })
    ));
    assert!(!z.contains(&[0.0], &num()).unwrap());
    assert!(!z.contains(&[0.0, f64::NAN], &num()).unwrap());
    let unbounded = HPolytope::from_halfspaces(&[vec![1.0, 0.0]], &[1.0]).unwrap();
    assert!(matches!(
        ConstrainedZonotope::from_hpolytope(&unbounded, &TOL),
        Err(GeometryError::Unbounded { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// h_{Z⊕W} = h_Z + h_W and h_{MZ}(d) = h_Z(Mᵀd) for constrained zonotopes cut from
    /// random zonotopes.
    #[test]
    fn support_identities(seed in any::<u64>(), n in 2usize..5) {
        let mut r = rng(seed);
        let za = degenerate_zonotope(&mut r, n, n + 1);
        let zb = degenerate_zonotope(&mut r, n, 2);
        let a = cz_of_zonotope_with_zero(&za).intersection_hpolytope(&cutting_halfspaces(&mut r, &za, 2)).unwrap();
        let b = cz_of_zonotope_with_zero(&zb).intersection_hpolytope(&cutting_halfspaces(&mut r, &zb, 1)).unwrap();
        let s = a.minkowski_sum(&b).unwrap();
        let m = faer::Mat::<f64>::from_fn(n, n, |_, _| r.random::<f64>() - 0.5);
        let ma = a.linear_map(m.as_ref()).unwrap();
        for _ in 0..10 {
            let d = gaussian_unit(&mut r, n);
            let (hs, ha, hb) = (s.support_value(&d).unwrap(), a.support_value(&d).unwrap(), b.support_value(&d).unwrap());
            prop_assert!((hs - ha - hb).abs() < 1e-7, "{hs} vs {ha} + {hb}");
            let back: Vec<f64> = (0..n).map(|j| (0..n).map(|i| m[(i, j)] * d[i]).sum()).collect();
            prop_assert!((ma.support_value(&d).unwrap() - a.support_value(&back).unwrap()).abs() < 1e-7);
        }
    }
}

/// The checks above can fail: one generator scaled up by 1 % moves the support in some
/// tested direction by far more than their tolerance.
#[test]
fn a_generator_scaled_by_one_percent_is_detected() {
    let mut r = rng(130);
    let p = random_polytope(&mut r, 3, 6);
    let z = ConstrainedZonotope::from_hpolytope(&p, &TOL).unwrap();
    let (n, ng) = (z.dim(), z.n_generators());
    let gm = z.generators();
    let g: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..ng)
                .map(|j| gm[(i, j)] * if j == 0 { 1.01 } else { 1.0 })
                .collect()
        })
        .collect();
    let am = z.constraint_matrix();
    let a: Vec<Vec<f64>> = (0..am.nrows())
        .map(|i| (0..ng).map(|j| am[(i, j)]).collect())
        .collect();
    let bad = ConstrainedZonotope::from_rows(z.center(), &g, &a, z.constraint_rhs()).unwrap();
    let worst = (0..50)
        .map(|_| {
            let d = gaussian_unit(&mut r, 3);
            (bad.support_value(&d).unwrap() - h_reference(&p, &d)).abs()
        })
        .fold(0.0f64, f64::max);
    assert!(worst > 1e-4, "worst support error {worst}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, failure_persistence: None, ..ProptestConfig::default() })]

    /// On zonotopes cut by half-spaces (degenerate generators included): the inner
    /// reductions to 0 and 1 constraints have support values below the set's, the outer
    /// ones above, in 20 random directions.
    #[test]
    fn reductions_bracket_the_set(seed in any::<u64>(), n in 2usize..5) {
        let mut r = rng(seed);
        let zono = degenerate_zonotope(&mut r, n, n + 2);
        let z = cz_of_zonotope_with_zero(&zono).intersection_hpolytope(&cutting_halfspaces(&mut r, &zono, 3)).unwrap();
        prop_assume!(!z.is_empty(&num()).unwrap());
        for max_constraints in [0usize, 1] {
            let limit = Complexity { max_generators: z.n_generators(), max_constraints };
            let inner = z.reduced_inner(limit, &num()).unwrap();
            let outer = z.reduced_outer(limit, &num()).unwrap();
            let zon = z.inner_zonotope(&num()).unwrap();
            for _ in 0..20 {
                let d = gaussian_unit(&mut r, n);
                let h = z.support_value(&d).unwrap();
                prop_assert!(inner.support_value(&d).unwrap() <= h + 1e-7);
                prop_assert!(zon.support_value(&d).unwrap() <= h + 1e-7);
                prop_assert!(outer.support_value(&d).unwrap() >= h - 1e-7);
            }
        }
    }
}
