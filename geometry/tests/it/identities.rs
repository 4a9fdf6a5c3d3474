//! Set identities, checked with references that share no code with the operations:
//! microlp support values, sampled membership and brute-force vertices.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use proptest::prelude::*;
use rand::Rng;
use stmpc_geometry::lp::{maximize, LpBackend, LpStatus, RowSource};
use stmpc_geometry::ops::{containment, minimize, projection};
use stmpc_geometry::{AxisBox, HPolytope, Support, Tolerance, Zonotope};

const TOL: Tolerance = Tolerance::DEFAULT;

/// 256 cases from a fixed seed, so that CI is reproducible; `STMPC_PROPTEST_SEED=n`
/// reruns them on other inputs and `PROPTEST_CASES=n` changes the count.
fn config() -> ProptestConfig {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    ProptestConfig {
        cases: env("PROPTEST_CASES").map_or(256, |c| c as u32),
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            env("STMPC_PROPTEST_SEED").unwrap_or(0x5e7_1de),
        ),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn random_zonotope(r: &mut rand::rngs::StdRng, n: usize, k: usize) -> Zonotope {
    let c: Vec<f64> = (0..n).map(|_| 0.2 * (r.random::<f64>() - 0.5)).collect();
    let g: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..n).map(|_| 0.3 * (r.random::<f64>() - 0.5)).collect())
        .collect();
    Zonotope::new(&c, &g).unwrap()
}

/// Vertices of a zonotope by brute force over sign vectors (superset of the vertices).
fn zonotope_points(z: &Zonotope) -> Vec<Vec<f64>> {
    let k = z.generators().len();
    (0..1usize << k)
        .map(|mask| {
            let mut x = z.center().to_vec();
            for (j, g) in z.generators().iter().enumerate() {
                let s = if mask >> j & 1 == 1 { 1.0 } else { -1.0 };
                x.iter_mut().zip(g).for_each(|(a, b)| *a += s * b);
            }
            x
        })
        .collect()
}

proptest! {
    #![proptest_config(config())]

    /// (P ⊕ Q) ⊖ Q = P, for polygons (exact 2-D path) and for 3-D polytopes plus a
    /// zonotope (segment Fourier–Motzkin path).
    #[test]
    fn minkowski_then_pontryagin_is_identity(seed in any::<u64>(), n in 2usize..4) {
        let mut r = rng(seed);
        let p = random_polytope(&mut r, n, 4 + (seed % 6) as usize).minimized().unwrap();
        let z = random_zonotope(&mut r, n, 2 + (seed % 2) as usize);
        let sum = p.minkowski_sum_zonotope(&z).unwrap();
        let back = sum.pontryagin_difference(&z).unwrap().minimized().unwrap();
        prop_assert!(same_set(&back, &p, 1e-6).is_ok(), "{:?}", same_set(&back, &p, 1e-6));
    }

    /// h_{P⊕Q} = h_P + h_Q for two H-polytopes (2-D edge merge; 3-D lifted projection).
    #[test]
    fn support_of_sum_is_sum_of_supports(seed in any::<u64>(), n in 2usize..4) {
        prop_assert_eq!(support_of_sum_error(seed, n), None);
    }

    /// x ∈ P ⊖ Q ⇔ x + vert(Q) ⊆ P, on sampled points away from the boundary.
    #[test]
    fn pontryagin_membership_matches_vertices(seed in any::<u64>(), n in 2usize..5) {
        let mut r = rng(seed);
        let p = random_polytope(&mut r, n, 6);
        let z = random_zonotope(&mut r, n, 3);
        let diff = p.pontryagin_difference(&z).unwrap();
        let verts = zonotope_points(&z);
        let bb = p.bounding_box().unwrap();
        for x in samples(&mut r, bb.lo(), bb.hi(), 0.2, 300) {
            let worst = verts.iter().map(|v| {
                let y: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + b).collect();
                p.max_violation(&y)
            }).fold(f64::NEG_INFINITY, f64::max);
            if worst.abs() < 1e-6 { continue; }
            prop_assert_eq!(diff.contains(&x), worst <= 0.0);
        }
    }

    /// Minimisation keeps the set (10⁴ sampled points and containment both ways) and
    /// leaves no redundant row (each kept row tested with microlp).
    #[test]
    fn minimization_keeps_set_and_leaves_no_redundant_row(seed in any::<u64>(), n in 2usize..6) {
        let mut r = rng(seed);
        let mut p = random_polytope(&mut r, n, 10 + (seed % 20) as usize);
        // add duplicates, scaled copies and strictly redundant rows
        let mut a = p.rows();
        let mut b = p.b().to_vec();
        a.push(a[0].iter().map(|v| 3.0 * v).collect()); b.push(3.0 * b[0]);
        a.push(a[1].clone()); b.push(b[1] + 0.5);
        a.push(gaussian_unit(&mut r, n)); b.push(50.0);
        // a near-duplicate that sorts before its original but is looser
        let mut near = a[2].clone();
        near[0] -= 1e-14;
        a.push(near); b.push(b[2] + 0.3);
        p = HPolytope::from_halfspaces(&a, &b).unwrap();
        let m = p.minimized().unwrap();
        prop_assert!(m.n_rows() < p.n_rows());
        prop_assert!(same_set(&m, &p, 1e-7).is_ok());
        let bb = p.bounding_box().unwrap();
        for x in samples(&mut r, bb.lo(), bb.hi(), 0.1, 10_000) {
            let v = p.max_violation(&x);
            if v.abs() < 1e-7 { continue; }
            prop_assert_eq!(m.max_violation(&x) <= 0.0, v <= 0.0);
        }
        // Clarkson's stage alone keeps the same rows as the default order of the stages
        if n > 2 {
            let (mut a1, _) = minimize::minimal_rows(&p, &TOL).unwrap();
            let (mut a2, _) = minimize::minimal_rows_clarkson(&p, &TOL).unwrap();
            a1.sort_unstable();
            a2.sort_unstable();
            prop_assert_eq!(a1, a2);
        }
        for i in 0..m.n_rows() {
            // maximise aᵢ·x over the other rows (row i relaxed by 1): must exceed bᵢ
            let rows = RelaxOne { p: &m, i };
            let s = maximize(&rows, m.row(i), LpBackend::Microlp, &TOL).unwrap();
            prop_assert_eq!(s.status, LpStatus::Optimal);
            prop_assert!(s.value > m.b()[i] + 1e-9, "row {} redundant: {} ≤ {}", i, s.value, m.b()[i]);
        }
    }

    /// A projection contains the projections of sampled lifted points, and its support
    /// values equal the lifted LP's (2-D shadow and 3-D Fourier–Motzkin).
    #[test]
    fn projection_contains_samples_and_matches_lifted_support(seed in any::<u64>(), target in 2usize..4) {
        let mut r = rng(seed);
        let n = 4;
        let p = random_polytope(&mut r, n, 8);
        let keep: Vec<usize> = if target == 2 { vec![0, 2] } else { vec![0, 1, 3] };
        let proj = projection::projection(&p, &keep, &TOL).unwrap();
        let bb = p.bounding_box().unwrap();
        for x in samples(&mut r, bb.lo(), bb.hi(), 0.0, 2000) {
            if p.max_violation(&x) <= 0.0 {
                let y: Vec<f64> = keep.iter().map(|&k| x[k]).collect();
                prop_assert!(proj.max_violation(&y) <= 1e-9);
            }
        }
        for _ in 0..10 {
            let d = gaussian_unit(&mut r, keep.len());
            let mut lifted = vec![0.0; n];
            for (j, &k) in keep.iter().enumerate() { lifted[k] = d[j]; }
            let h_lift = h_reference(&p, &lifted);
            let h_proj = h_reference(&proj, &d);
            prop_assert!((h_lift - h_proj).abs() <= 1e-7, "{h_lift} vs {h_proj}");
        }
    }

    /// Vertex enumeration finds exactly the brute-force vertices, and the hull of the
    /// vertices gives the set back.
    #[test]
    fn vertices_match_brute_force_and_hull_round_trips(seed in any::<u64>(), n in 3usize..5) {
        let mut r = rng(seed);
        let p = random_polytope(&mut r, n, 6);
        let v = p.vertices().unwrap();
        let reference = brute_force_vertices(&p, 1e-9);
        prop_assert_eq!(v.len(), reference.len());
        for x in &reference {
            prop_assert!(v.iter().any(|y| dist(x, y) < 1e-6));
        }
        let hull = HPolytope::from_vertices(&v).unwrap();
        prop_assert!(same_set(&hull, &p, 1e-6).is_ok());
    }

    /// Containment by support function agrees with containment of brute-force vertices.
    #[test]
    fn containment_matches_vertex_test(seed in any::<u64>(), n in 2usize..4) {
        let mut r = rng(seed);
        let p = random_polytope(&mut r, n, 6);
        let q = random_polytope(&mut r, n, 5).scaled(0.3 + r.random::<f64>()).unwrap();
        let worst = brute_force_vertices(&q, 1e-9).iter().map(|v| p.max_violation(v)).fold(f64::NEG_INFINITY, f64::max);
        if worst.abs() > 1e-6 {
            prop_assert_eq!(p.contains_set(&q).unwrap(), worst <= 0.0);
        }
    }

    /// The blocked matrix-product scan of points against rows visits exactly the pairs
    /// above the floor and finds the same largest violation as one dot product per pair
    /// (more points than one block, rows not a multiple of the lane width).
    #[test]
    fn scan_violations_equals_row_by_row(seed in any::<u64>(), n in 2usize..7, m in 8usize..40, k in 0usize..300) {
        let mut r = rng(seed);
        let p = random_polytope(&mut r, n, m);
        let pts: Vec<f64> = (0..k * n).map(|_| 3.0 * r.random::<f64>() - 1.5).collect();
        let floor = 0.25 * r.random::<f64>() - 0.1;
        let mut seen = Vec::new();
        let worst = containment::scan_violations(&pts, &p, floor, |k, i, v| { seen.push((k, i, v)); true });
        let mut expected = Vec::new();
        let mut brute = f64::NEG_INFINITY;
        for (kk, x) in pts.chunks(n).enumerate() {
            for (i, (a, b)) in p.halfspaces().enumerate() {
                let v: f64 = a.iter().zip(x).map(|(a, x)| a * x).sum::<f64>() - b;
                brute = brute.max(v);
                if v > floor + 1e-12 {
                    expected.push((kk, i));
                }
            }
        }
        prop_assert!((worst - brute).abs() <= 1e-12 * (1.0 + brute.abs()) || (k == 0 && worst == f64::NEG_INFINITY));
        prop_assert!((containment::points_margin(&pts, &p) - worst).abs() <= 1e-12 * (1.0 + worst.abs()) || k == 0);
        let got: Vec<(usize, usize)> = seen.iter().map(|&(k, i, _)| (k, i)).collect();
        for e in &expected {
            prop_assert!(got.contains(e), "pair {:?} above the floor not visited", e);
        }
        prop_assert!(seen.iter().all(|&(_, _, v)| v > floor));
        prop_assert_eq!(containment::points_exceed(&pts, &p, floor), k > 0 && brute > floor);
    }
}

/// Row `i` relaxed by 1: the redundancy LP, built independently of the crate's.
struct RelaxOne<'a> {
    p: &'a HPolytope,
    i: usize,
}

impl RowSource for RelaxOne<'_> {
    fn dim(&self) -> usize {
        self.p.dim()
    }
    fn n_rows(&self) -> usize {
        self.p.n_rows()
    }
    fn row(&self, k: usize) -> &[f64] {
        self.p.row(k)
    }
    fn rhs(&self, k: usize) -> f64 {
        self.p.b()[k] + if k == self.i { 1.0 } else { 0.0 }
    }
}

#[test]
fn volume_of_known_polytopes() {
    for n in 1..=6usize {
        let fact: f64 = (1..=n).map(|k| k as f64).product();
        // unit simplex conv{0, e₁, …, eₙ}: 1/n!
        let mut pts = vec![vec![0.0; n]];
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            pts.push(e);
        }
        let s = HPolytope::from_vertices(&pts).unwrap();
        assert!(
            (s.volume().unwrap() - 1.0 / fact).abs() < 1e-9,
            "simplex n={n}"
        );
        // cross-polytope: 2ⁿ/n!
        let cross: Vec<Vec<f64>> = (0..2 * n)
            .map(|k| {
                (0..n)
                    .map(|j| {
                        if j == k / 2 {
                            if k % 2 == 0 {
                                1.0
                            } else {
                                -1.0
                            }
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        let c = HPolytope::from_vertices(&cross).unwrap();
        assert_eq!(c.n_rows(), 1 << n);
        assert!(
            (c.volume().unwrap() - (1u64 << n) as f64 / fact).abs() < 1e-9,
            "cross n={n}"
        );
    }
}

#[test]
fn volume_agrees_with_monte_carlo() {
    let mut r = rng(11);
    for n in 3..=4 {
        let p = random_polytope(&mut r, n, 8);
        let bb = p.bounding_box().unwrap();
        let box_vol: f64 = bb.lo().iter().zip(bb.hi()).map(|(l, h)| h - l).product();
        let k = 200_000;
        let inside = samples(&mut r, bb.lo(), bb.hi(), 0.0, k)
            .iter()
            .filter(|x| p.max_violation(x) <= 0.0)
            .count();
        let mc = box_vol * inside as f64 / k as f64;
        let exact = p.volume().unwrap();
        assert!(
            (mc - exact).abs() / exact < 0.03,
            "n={n}: MC {mc} vs {exact}"
        );
    }
}

#[test]
fn minimal_hrep_of_tangent_halfspaces_keeps_all() {
    // every half-space tangent to the unit sphere is a facet
    let mut r = rng(5);
    for n in [2usize, 4] {
        let a: Vec<Vec<f64>> = (0..300).map(|_| gaussian_unit(&mut r, n)).collect();
        let p = HPolytope::from_halfspaces(&a, &vec![1.0; 300]).unwrap();
        let (kept, report) = minimize::minimal_rows(&p, &TOL).unwrap();
        assert_eq!(kept.len(), 300, "n = {n}: {report:?}");
    }
}

#[test]
fn zonotope_and_box_support_match_their_hreps() {
    let mut r = rng(9);
    for n in 2..=4 {
        let z = random_zonotope(&mut r, n, n + 1);
        let h = z.to_hpolytope(&Tolerance::DEFAULT).unwrap();
        // a zonotope whose generators split into coordinate blocks (product path)
        let mut gens: Vec<Vec<f64>> = Vec::new();
        for j in 0..n {
            for _ in 0..3 {
                let mut g = vec![0.0; n];
                g[j] = r.random::<f64>() - 0.5;
                if j + 1 < n && j % 2 == 0 {
                    g[j + 1] = r.random::<f64>() - 0.5;
                }
                gens.push(g);
            }
        }
        let zb = Zonotope::new(&vec![0.1; n], &gens).unwrap();
        let hb = zb.to_hpolytope(&Tolerance::DEFAULT).unwrap();
        for _ in 0..20 {
            let d = gaussian_unit(&mut r, n);
            assert!(
                (zb.support_value(&d).unwrap() - h_reference(&hb, &d)).abs() < 1e-7,
                "block zonotope n = {n}"
            );
        }
        let b = AxisBox::symmetric(&vec![0.7; n]).unwrap();
        for _ in 0..20 {
            let d = gaussian_unit(&mut r, n);
            assert!((z.support_value(&d).unwrap() - h_reference(&h, &d)).abs() < 1e-7);
            assert!(
                (b.support_value(&d).unwrap() - h_reference(&b.to_hpolytope(), &d)).abs() < 1e-9
            );
        }
    }
}

/// Regression, found by a random proptest seed (`seed = 10607210369948980106, n = 3` of
/// `support_of_sum_is_sum_of_supports`): in the last Fourier–Motzkin step of this 3-D
/// Minkowski sum (215 rows) a nearly cancelling combination, normalised, had
/// `|b| ≈ 1.7·10⁴`; `minimize` scaled its tolerance by `max |bᵢ|` (eps = 1.7e-5), called
/// five genuine facets weakly redundant and dropped them, and the sum came out larger than
/// `P ⊕ Q` by 2.1e-6. The tolerance now follows the set's bounding box. The second seed
/// (`6730618222535841934`, error 7.7e-6) needed the simplex's end-of-solve refactorisation
/// and dual certificate (`lp::simplex`).
#[test]
fn minimize_tolerance_follows_the_set_not_far_away_rows() {
    for seed in [10607210369948980106u64, 6730618222535841934] {
        assert_eq!(support_of_sum_error(seed, 3), None, "seed {seed}");
    }
}

/// `h_{P⊕Q}(d) − h_P(d) − h_Q(d)` over 8 random directions for random `P`, `Q` drawn from
/// `seed`: the first mismatch above 1e-6, if any.
fn support_of_sum_error(seed: u64, n: usize) -> Option<String> {
    let mut r = rng(seed);
    let p = random_polytope(&mut r, n, 3 + (seed % 4) as usize);
    let q = random_polytope(&mut r, n, 3).scaled(0.3).unwrap();
    let s = p.minkowski_sum(&q).unwrap();
    (0..8).find_map(|_| {
        let d = gaussian_unit(&mut r, n);
        let lhs = h_reference(&s, &d);
        let rhs = h_reference(&p, &d) + h_reference(&q, &d);
        ((lhs - rhs).abs() > 1e-6).then(|| format!("{lhs} vs {rhs}"))
    })
}

/// More than 4,000 rows (the ray-shooting stage is skipped; Clarkson's stage decides):
/// a polytope's facets hidden among 6,000 redundant rows, a third of them touching it at
/// a vertex (weakly redundant, the hard case) and the rest strictly outside. The kept rows
/// must be exactly the facets, a ground truth known by construction.
#[test]
fn clarkson_finds_the_facets_among_many_redundant_rows() {
    let mut r = rng(31);
    for n in [3usize, 4] {
        let p0 = random_polytope(&mut r, n, 14).minimized().unwrap();
        let verts = stmpc_geometry::ops::vertices::enumerate(&p0, &TOL)
            .unwrap()
            .vertices;
        let mut a = p0.rows();
        let mut b = p0.b().to_vec();
        for k in 0..6000 {
            let d = gaussian_unit(&mut r, n);
            let h = verts
                .iter()
                .map(|v| v.iter().zip(&d).map(|(x, y)| x * y).sum::<f64>())
                .fold(f64::NEG_INFINITY, f64::max);
            a.push(d);
            b.push(if k % 3 == 0 {
                h
            } else {
                h + 0.01 + r.random::<f64>()
            });
        }
        let p = HPolytope::from_halfspaces(&a, &b).unwrap();
        let (mut kept, report) = minimize::minimal_rows(&p, &TOL).unwrap();
        kept.sort_unstable();
        assert_eq!(
            kept,
            (0..p0.n_rows()).collect::<Vec<_>>(),
            "n = {n}: {report:?}"
        );
        assert_eq!(report.ray_certified, 0, "{report:?}");
        assert!(
            report.clarkson_redundant + report.bbox_redundant > 5900,
            "{report:?}"
        );
    }
}
