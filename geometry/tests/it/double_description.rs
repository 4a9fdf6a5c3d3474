//! The double description ([`DdPolytope`]) against references that share no code with
//! it: microlp support values, the LP redundancy removal of `ops::minimize`, and the
//! one-variable Fourier–Motzkin Minkowski sum with a zonotope.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use proptest::prelude::*;
use stmpc_geometry::ops::minimize;
use stmpc_geometry::{Context, Deadline};
use stmpc_geometry::{DdPolytope, HPolytope, Tolerance, Zonotope};

const TOL: Tolerance = Tolerance::DEFAULT;

fn config() -> ProptestConfig {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    ProptestConfig {
        cases: env("PROPTEST_CASES").map_or(64, |c| c as u32),
        rng_seed: proptest::test_runner::RngSeed::Fixed(env("STMPC_PROPTEST_SEED").unwrap_or(0xdd)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// `h(d)` over the vertices.
fn h_vertices(p: &DdPolytope, d: &[f64]) -> f64 {
    p.vertices()
        .iter()
        .map(|v| v.iter().zip(d).map(|(a, b)| a * b).sum::<f64>())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Both representations describe the same set, every row is a facet and every listed
/// incidence is a tight row: the H-rep's support (microlp) equals the vertices' support,
/// the row count equals the LP-minimised count, and each vertex is tight where it says.
fn assert_consistent(p: &DdPolytope, rng_seed: u64) {
    let h = p.to_hpolytope();
    let mut r = rng(rng_seed);
    let scale = 1.0 + p.b().iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for _ in 0..40 {
        let d = gaussian_unit(&mut r, p.dim());
        let (hv, hh) = (h_vertices(p, &d), h_reference(&h, &d));
        assert!(
            (hv - hh).abs() <= 1e-7 * scale,
            "support {hv} vs {hh} in {d:?}"
        );
    }
    let minimal = minimize::minimized(&h, &TOL).unwrap();
    assert_eq!(
        p.n_rows(),
        minimal.n_rows(),
        "rows that are not facets remain"
    );
    for k in 0..p.n_vertices() {
        let v = p.vertex(k);
        assert!(h.max_violation(v) <= 1e-7 * scale, "vertex {k} outside");
        for i in p.incidence(k) {
            let s: f64 = p.row(i).iter().zip(v).map(|(a, b)| a * b).sum::<f64>() - p.b()[i];
            assert!(s.abs() <= 1e-7 * scale, "vertex {k} not on row {i}: {s}");
        }
        assert!(
            p.incidence(k).len() >= p.dim(),
            "vertex {k} with too few rows"
        );
    }
}

#[test]
fn cube_has_8_vertices_12_ridges_and_3_rows_per_vertex() {
    let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
    let p = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    assert_eq!((p.n_rows(), p.n_vertices()), (6, 8));
    assert_eq!(p.ridges(|_, _| true).len(), 12);
    assert_consistent(&p, 1);
}

#[test]
fn cut_through_vertices_gives_the_prism() {
    // x + y ≤ 1 passes through four vertices of the unit cube (a degenerate cut)
    let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
    let mut p = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    p.cut(&[1.0, 1.0, 0.0], 1.0).unwrap();
    assert_eq!(
        p.prune(&Deadline::NONE).unwrap(),
        2,
        "x ≤ 1 and y ≤ 1 become redundant"
    );
    assert_eq!((p.n_rows(), p.n_vertices()), (5, 6));
    assert_eq!(p.ridges(|_, _| true).len(), 9);
    assert_consistent(&p, 2);
}

#[test]
fn cuts_that_miss_or_empty_are_handled() {
    let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
    let mut p = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    let before = p.clone();
    p.cut(&[1.0, 1.0, 1.0], 5.0).unwrap();
    assert_eq!(p, before, "a cut that touches nothing adds nothing");
    assert!(
        p.cut(&[1.0, 0.0, 0.0], -1.0).is_err(),
        "a cut that leaves nothing"
    );
    assert!(p.cut(&[0.0, 0.0, 0.0], 1.0).is_err(), "a zero normal");
    assert!(p.cut(&[1.0, 0.0], 1.0).is_err(), "a wrong dimension");
}

#[test]
fn random_cuts_match_lp_minimisation_in_3_to_5_d() {
    for n in 3..=5 {
        for seed in 0..6 {
            let mut r = rng(100 * n as u64 + seed);
            let start = HPolytope::from_box(&vec![-2.0; n], &vec![2.0; n]).unwrap();
            let mut p = DdPolytope::from_hpolytope(&start, &TOL).unwrap();
            for _ in 0..(3 * n) {
                let a = gaussian_unit(&mut r, n);
                p.cut(&a, 0.5 + rand::Rng::random::<f64>(&mut r)).unwrap();
            }
            p.prune(&Deadline::NONE).unwrap();
            assert_consistent(&p, seed);
        }
    }
}

#[test]
fn segment_sums_equal_the_lifted_sum_on_degenerate_inputs() {
    let cube = HPolytope::from_box(&[-1.0; 3], &[1.0; 3]).unwrap();
    let simplex = HPolytope::from_halfspaces(
        &[
            vec![-1.0, 0.0, 0.0],
            vec![0.0, -1.0, 0.0],
            vec![0.0, 0.0, -1.0],
            vec![1.0, 1.0, 1.0],
        ],
        &[0.0, 0.0, 0.0, 1.0],
    )
    .unwrap();
    let prism = HPolytope::from_halfspaces(
        &[
            vec![-1.0, 0.0, 0.0],
            vec![0.0, -1.0, 0.0],
            vec![1.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0],
            vec![0.0, 0.0, -1.0],
        ],
        &[0.0, 0.0, 1.0, 1.0, 1.0],
    )
    .unwrap();
    let gens = [
        vec![0.0, 0.0, 0.5],  // along an axis: four facets parallel
        vec![0.3, 0.3, 0.3],  // a diagonal: through vertices of the cube
        vec![0.2, -0.1, 0.4], // generic
    ];
    for (name, p) in [("cube", &cube), ("simplex", &simplex), ("prism", &prism)] {
        for g in &gens {
            let dd = DdPolytope::from_hpolytope(p, &TOL)
                .unwrap()
                .minkowski_segment(g)
                .unwrap();
            assert_consistent(&dd, 7);
            let z = Zonotope::new(&[0.0; 3], std::slice::from_ref(g)).unwrap();
            let lifted = p.minkowski_sum_zonotope(&z).unwrap();
            let mut r = rng(9);
            for _ in 0..30 {
                let d = gaussian_unit(&mut r, 3);
                let (a, b) = (h_vertices(&dd, &d), h_reference(&lifted, &d));
                assert!((a - b).abs() < 1e-9, "{name} ⊕ {g:?}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn repeated_segments_keep_both_representations_consistent() {
    // the same generator twice, then its negative: a zonotope-like prism stack
    let cube = HPolytope::from_box(&[-1.0; 4], &[1.0; 4]).unwrap();
    let mut p = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    for g in [
        [0.1, 0.2, 0.0, -0.3],
        [0.1, 0.2, 0.0, -0.3],
        [-0.3, 0.0, 0.5, 0.1],
    ] {
        p = p.minkowski_segment(&g).unwrap();
    }
    assert_consistent(&p, 11);
}

#[test]
fn preimage_and_translation_match_the_h_polytope_operations() {
    let mut r = rng(5);
    let p = random_polytope(&mut r, 4, 12);
    let dd = DdPolytope::from_hpolytope(&p, &TOL).unwrap();
    let m = vec![
        vec![1.0, 0.1, 0.0, 0.0],
        vec![0.0, 1.0, 0.1, 0.0],
        vec![0.0, 0.0, 1.0, 0.1],
        vec![0.2, 0.0, 0.0, 1.0],
    ];
    let inv = invert(&m);
    let t = [0.3, -0.2, 0.1, 0.5];
    let mapped = dd.preimage(&m, &inv).unwrap().translated(&t).unwrap();
    assert_consistent(&mapped, 13);
    let mat = faer::Mat::from_fn(4, 4, |i, j| m[i][j]);
    let reference = p
        .affine_preimage(&mat, None)
        .unwrap()
        .translated(&t)
        .unwrap();
    let mut r = rng(6);
    for _ in 0..30 {
        let d = gaussian_unit(&mut r, 4);
        let (a, b) = (h_vertices(&mapped, &d), h_reference(&reference, &d));
        assert!((a - b).abs() < 1e-8, "{a} vs {b}");
    }
}

/// Gauss–Jordan inverse (test reference).
fn invert(m: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m
        .iter()
        .enumerate()
        .map(|(i, r)| {
            r.iter()
                .copied()
                .chain((0..n).map(|j| f64::from(u8::from(i == j))))
                .collect()
        })
        .collect();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .unwrap();
        a.swap(c, p);
        let d = a[c][c];
        a[c].iter_mut().for_each(|x| *x /= d);
        for r in 0..n {
            if r != c {
                let f = a[r][c];
                let row_c = a[c].clone();
                a[r].iter_mut().zip(&row_c).for_each(|(x, y)| *x -= f * y);
            }
        }
    }
    a.into_iter().map(|r| r[n..].to_vec()).collect()
}

proptest! {
    #![proptest_config(config())]

    /// `h_{P ⊕ [−g, g]}(c) = h_P(c) + |c·g|`, with `P` random in 3–5-D and `h` read from
    /// the sum's H-representation by microlp.
    #[test]
    fn segment_sum_support_identity(n in 3usize..=5, m in 4usize..14, seed in 0u64..1000) {
        let mut r = rng(seed);
        let p = random_polytope(&mut r, n, m);
        let g: Vec<f64> = gaussian_unit(&mut r, n).iter().map(|x| 0.4 * x).collect();
        let dd = DdPolytope::from_hpolytope(&p, &TOL).unwrap();
        let sum = dd.minkowski_segment(&g).unwrap();
        let h = sum.to_hpolytope();
        for _ in 0..12 {
            let c = gaussian_unit(&mut r, n);
            let cg: f64 = c.iter().zip(&g).map(|(a, b)| a * b).sum();
            let lhs = h_reference(&h, &c);
            let rhs = h_vertices(&dd, &c) + cg.abs();
            prop_assert!((lhs - rhs).abs() < 1e-8, "{} vs {}", lhs, rhs);
        }
        prop_assert_eq!(sum.n_rows(), minimize::minimized(&h, &TOL).unwrap().n_rows());
    }
}

#[test]
fn moved_facets_keep_the_type_or_say_so() {
    let mut r = rng(21);
    for n in 3..=5 {
        let p = random_polytope(&mut r, n, 3 * n);
        let dd = DdPolytope::from_hpolytope(&p, &TOL).unwrap();
        let inner: Vec<f64> = dd.b().iter().map(|b| b - 1e-3).collect();
        let moved = dd
            .with_offsets(&inner)
            .expect("a small move keeps the type");
        assert_consistent(&moved, 22);
        let reference = HPolytope::from_halfspaces(&dd.to_hpolytope().rows(), &inner).unwrap();
        let mut r2 = rng(23);
        for _ in 0..20 {
            let d = gaussian_unit(&mut r2, n);
            assert!((h_vertices(&moved, &d) - h_reference(&reference, &d)).abs() < 1e-9);
        }
    }
    // a prism whose slanted facet is pushed past a vertex changes type
    let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
    let mut dd = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    dd.cut(&[1.0, 1.0, 1.0], 2.5).unwrap();
    dd.prune(&Deadline::NONE).unwrap();
    let mut b = dd.b().to_vec();
    let last = b.len() - 1;
    b[last] = 2.0 / 3f64.sqrt(); // through the vertices (1,1,0), (1,0,1), (0,1,1)
    assert!(dd.with_offsets(&b).is_none());
    assert!(dd.with_offsets(&b[1..]).is_none(), "wrong length");
}

/// Random polytopes with corners cut off by slivers 10⁻⁹–10⁻⁸ deep (below the
/// enumeration threshold of `enumerate`): `enumerate_fine`'s vertices lie inside `P`
/// within 10⁻¹¹, every vertex the coarse enumeration finds has a fine vertex nearby, and the support of the fine vertices equals the LP support (microlp)
/// in random directions.
#[test]
fn fine_enumeration_keeps_slivers_and_stays_inside() {
    use stmpc_geometry::ops::vertices::{enumerate, enumerate_fine};
    let mut worse = 0;
    for n in 3..=5 {
        for seed in 0..4 {
            let mut r = rng(700 + 10 * n as u64 + seed);
            let p0 = random_polytope(&mut r, n, 3 * n);
            let e0 = enumerate(&p0, &TOL).unwrap();
            let (mut rows, mut b): (Vec<Vec<f64>>, Vec<f64>) = e0
                .facets
                .halfspaces()
                .map(|(a, bi)| (a.to_vec(), bi))
                .unzip();
            for (v, z) in e0.vertices.iter().zip(&e0.incidence).take(4) {
                // a direction inside v's normal cone (a positive mix of its tight rows)
                let mut a = vec![0.0; n];
                for &i in z {
                    let w = 0.5 + rand::Rng::random::<f64>(&mut r);
                    a.iter_mut()
                        .zip(e0.facets.row(i))
                        .for_each(|(x, y)| *x += w * y);
                }
                let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
                a.iter_mut().for_each(|x| *x /= norm);
                let depth = 5e-9 + 1e-8 * rand::Rng::random::<f64>(&mut r);
                b.push(a.iter().zip(v).map(|(x, y)| x * y).sum::<f64>() - depth);
                rows.push(a);
            }
            let p = HPolytope::from_halfspaces(&rows, &b).unwrap();
            let coarse = enumerate(&p, &TOL).unwrap();
            let e = enumerate_fine(&p, &TOL).unwrap();
            let outside = |q: &HPolytope, vs: &[Vec<f64>]| {
                vs.iter()
                    .map(|v| q.max_violation(v))
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            // against the minimised rows the fine vertices are accurate; the minimisation
            // itself may drop a row needed by at most `tol.distance`
            let fine = &e.vertices;
            assert!(
                outside(&e.facets, fine) <= 1e-11,
                "n = {n}: {:e}",
                outside(&e.facets, fine)
            );
            assert!(outside(&p, fine) <= TOL.distance(p.scale()));
            worse += usize::from(outside(&coarse.facets, &coarse.vertices) > 1e-10);
            let coarse = coarse.vertices;
            for v in &coarse {
                let near = fine
                    .iter()
                    .map(|w| dist(v, w))
                    .fold(f64::INFINITY, f64::min);
                // slivers at acute corners put the cut vertices up to ~10⁻⁷ from the corner
                assert!(
                    near <= 1e-6,
                    "n = {n}: a coarse vertex {near:e} from the fine ones"
                );
            }
            for _ in 0..30 {
                let d = gaussian_unit(&mut r, n);
                let hv = fine
                    .iter()
                    .map(|v| v.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>())
                    .fold(f64::NEG_INFINITY, f64::max);
                let hl = h_reference(&p, &d);
                assert!(
                    (hv - hl).abs() <= 1e-9 * (1.0 + hl.abs()),
                    "n = {n}: {hv} vs {hl}"
                );
            }
        }
    }
    // the test's slivers are below the coarse threshold: it must see them
    assert!(
        worse > 0,
        "no sliver was below the coarse enumeration's threshold"
    );
}

/// A row that touches fewer than `n` vertices within the tolerance (the corner of a cube
/// shaved by 10⁻¹⁰): `cut` leaves it out, `cut_keep` adds it to the H-representation, and
/// `prune` then drops it only after its LP check (it is needed by less than the
/// tolerance). `prune_or_rebuild` on a consistent polytope prunes without rebuilding.
#[test]
fn cut_keep_adds_a_row_the_vertices_do_not_show() {
    let cube = HPolytope::from_box(&[-1.0; 3], &[1.0; 3]).unwrap();
    let s = 3f64.sqrt();
    let a = [1.0 / s; 3];
    let beta = s - 1e-10;
    let mut plain = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    plain.cut(&a, beta).unwrap();
    assert_eq!(plain.n_rows(), 6);
    let mut kept = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    kept.cut_keep(&a, beta).unwrap();
    assert_eq!(kept.n_rows(), 7);
    assert!((kept.b()[6] - beta).abs() < 1e-15);
    assert_eq!(kept.clone().prune(&Deadline::NONE).unwrap(), 1);
    assert!(!kept.prune_or_rebuild(&Deadline::NONE).unwrap());
    assert_eq!(kept.n_rows(), 6);
    assert_consistent(&kept, 3);
}

/// The vertices with their incidence, sorted: the vertex order is the only freedom.
fn sorted_vertices(p: &DdPolytope) -> Vec<(Vec<f64>, Vec<usize>)> {
    let mut v: Vec<_> = (0..p.n_vertices())
        .map(|k| (p.vertex(k).to_vec(), p.incidence(k)))
        .collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

#[test]
fn a_batch_of_cuts_equals_the_cuts_one_by_one() {
    // random cuts, cuts through vertices of the cube (degenerate) and lowered rows
    // (`cut_keep`, as the Pontryagin difference does), long enough to compact the batch
    for n in 3..=5 {
        for seed in 0..4 {
            let mut r = rng(700 + 10 * n as u64 + seed);
            let cube = HPolytope::from_box(&vec![-1.0; n], &vec![1.0; n]).unwrap();
            let mut cuts: Vec<(Vec<f64>, f64, bool)> = Vec::new();
            for k in 0..(6 * n) {
                let a = gaussian_unit(&mut r, n);
                cuts.push((a, 0.6 + 0.5 * rand::Rng::random::<f64>(&mut r), false));
                let mut e = vec![0.0; n];
                e[k % n] = 1.0;
                e[(k + 1) % n] = if k % 2 == 0 { 1.0 } else { -1.0 };
                cuts.push((e, 1.0, false));
            }
            let mut one_by_one = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
            for (a, b, _) in &cuts {
                one_by_one.cut(a, *b).unwrap();
            }
            let h = one_by_one.to_hpolytope();
            for i in 0..h.n_rows() {
                cuts.push((
                    h.row(i).to_vec(),
                    h.b()[i] - 1e-9 * (1 + i % 3) as f64,
                    true,
                ));
            }
            let mut one_by_one = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
            let mut batched = one_by_one.clone();
            let mut batch = batched.cuts();
            for (a, b, keep) in &cuts {
                if *keep {
                    one_by_one.cut_keep(a, *b).unwrap();
                    batch.cut_keep(a, *b).unwrap();
                } else {
                    one_by_one.cut(a, *b).unwrap();
                    batch.cut(a, *b).unwrap();
                }
                assert_eq!(batch.n_rows(), one_by_one.n_rows());
                assert_eq!(batch.n_vertices(), one_by_one.n_vertices());
            }
            drop(batch);
            assert_eq!(batched.to_hpolytope(), one_by_one.to_hpolytope(), "n = {n}");
            assert_eq!(sorted_vertices(&batched), sorted_vertices(&one_by_one));
            batched.prune(&Deadline::NONE).unwrap();
            assert_consistent(&batched, seed);
        }
    }
}

#[test]
fn a_batch_stopped_by_an_error_leaves_a_valid_polytope() {
    let cube = HPolytope::from_box(&[-1.0; 4], &[1.0; 4]).unwrap();
    let mut p = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    let mut batch = p.cuts();
    batch.cut(&[1.0, 1.0, 0.0, 0.0], 0.5).unwrap();
    batch.cut(&[1.0, -1.0, 0.0, 0.0], 0.5).unwrap();
    assert!(
        batch.cut(&[1.0, 0.0, 0.0, 0.0], -5.0).is_err(),
        "leaves nothing"
    );
    drop(batch);
    let mut reference = DdPolytope::from_hpolytope(&cube, &TOL).unwrap();
    reference.cut(&[1.0, 1.0, 0.0, 0.0], 0.5).unwrap();
    reference.cut(&[1.0, -1.0, 0.0, 0.0], 0.5).unwrap();
    assert_eq!(sorted_vertices(&p), sorted_vertices(&reference));
    p.prune(&Deadline::NONE).unwrap();
    assert_consistent(&p, 5);
}

#[test]
fn a_passed_deadline_interrupts_and_a_later_one_changes_nothing() {
    use std::time::{Duration, Instant};
    use stmpc_geometry::{ops::vertices, Deadline, GeometryError};
    let mut r = rng(31);
    let p = random_polytope(&mut r, 4, 40);
    let passed = Deadline::at(Instant::now());
    let later = Deadline::at(Instant::now() + Duration::from_secs(3600));
    let interrupted = |e: GeometryError| matches!(e, GeometryError::Interrupted { .. });
    assert!(interrupted(
        minimize::minimized(&p, Context::new(&TOL).until(&passed)).unwrap_err()
    ));
    assert!(interrupted(
        vertices::enumerate(&p, Context::new(&TOL).until(&passed)).unwrap_err()
    ));
    assert!(interrupted(
        DdPolytope::from_hpolytope(&p, Context::new(&TOL).until(&passed)).unwrap_err()
    ));
    let e = GeometryError::Interrupted {
        what: "redundancy removal",
    };
    assert_eq!(
        e.to_string(),
        "redundancy removal: stopped at the deadline or on request"
    );
    assert_eq!(
        minimize::minimized(&p, Context::new(&TOL).until(&later)).unwrap(),
        minimize::minimized(&p, &TOL).unwrap()
    );
    let dd = DdPolytope::from_hpolytope(&p, Context::new(&TOL).until(&later)).unwrap();
    assert_eq!(dd, DdPolytope::from_hpolytope(&p, &TOL).unwrap());
    // no LP left to run: a pruning that needs none finishes whatever the deadline
    let mut q = dd.clone();
    assert!(!q.prune_or_rebuild(&passed).unwrap());
    assert_eq!(q, dd);
}
