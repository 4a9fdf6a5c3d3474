//! The exact vertex sets against an independent brute force: every `n`-subset of rows
//! solved by Gaussian elimination in `BigRational` (num-rational's own `f64`
//! conversion, not this module's decomposition or its Bareiss elimination), kept when it
//! satisfies every row exactly, deduplicated.

use super::*;
use crate::{Deadline, GeometryError, HPolytope, Tolerance};
use num_rational::BigRational;
use num_traits::{Signed, Zero};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;

/// Vertex coordinates → tight rows.
type VertexMap = BTreeMap<Vec<BigRational>, Vec<usize>>;

fn rational(x: f64) -> BigRational {
    BigRational::from_float(x).expect("finite")
}

/// The brute force of the module docs.
fn brute_force(a: &[Vec<f64>], b: &[f64]) -> VertexMap {
    let (m, n) = (a.len(), a[0].len());
    let ar: Vec<Vec<BigRational>> = a
        .iter()
        .map(|r| r.iter().map(|&x| rational(x)).collect())
        .collect();
    let br: Vec<BigRational> = b.iter().map(|&x| rational(x)).collect();
    let mut out = VertexMap::new();
    let mut subset: Vec<usize> = (0..n).collect();
    if n > m {
        return out;
    }
    loop {
        if let Some(x) = solve_rational(&ar, &br, &subset) {
            let excess: Vec<BigRational> = (0..m)
                .map(|i| {
                    ar[i]
                        .iter()
                        .zip(&x)
                        .map(|(a, x)| a * x)
                        .sum::<BigRational>()
                        - &br[i]
                })
                .collect();
            if excess.iter().all(|e| !e.is_positive()) {
                let tight = (0..m)
                    .filter(|&i| excess[i].is_zero() && ar[i].iter().any(|a| !a.is_zero()))
                    .collect();
                out.insert(x, tight);
            }
        }
        // next n-subset in lexicographic order
        let Some(k) = (0..n).rev().find(|&k| subset[k] < m - n + k) else {
            return out;
        };
        subset[k] += 1;
        for j in k + 1..n {
            subset[j] = subset[j - 1] + 1;
        }
    }
}

/// The solution of the rows `rows` as equations, if unique.
fn solve_rational(
    a: &[Vec<BigRational>],
    b: &[BigRational],
    rows: &[usize],
) -> Option<Vec<BigRational>> {
    let n = rows.len();
    let mut m: Vec<Vec<BigRational>> = rows
        .iter()
        .map(|&i| {
            let mut r = a[i].clone();
            r.push(b[i].clone());
            r
        })
        .collect();
    for col in 0..n {
        let piv = (col..n).find(|&r| !m[r][col].is_zero())?;
        m.swap(col, piv);
        let pivot_row = m[col].clone();
        for (r, row) in m.iter_mut().enumerate() {
            if r != col && !row[col].is_zero() {
                let f = &row[col] / &pivot_row[col];
                for (v, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                    *v -= &f * p;
                }
            }
        }
    }
    Some((0..n).map(|i| &m[i][n] / &m[i][i]).collect())
}

/// The exact result as a map like [`brute_force`]'s.
fn as_map(v: &ExactVertices) -> VertexMap {
    v.vertices
        .iter()
        .zip(&v.tight)
        .map(|(p, t)| (p.coordinates(), t.clone()))
        .collect()
}

fn unlimited() -> ExactLimits {
    ExactLimits::default()
}

/// Checks `vertices_exact` against the brute force, with the given seeds; returns it.
fn check(a: &[Vec<f64>], b: &[f64], seeds: &[Vec<f64>]) -> ExactVertices {
    let p = ExactPolytope::from_halfspaces(a, b).unwrap();
    let v = vertices_exact(&p, seeds, &unlimited()).unwrap();
    let expected = brute_force(a, b);
    assert_eq!(
        v.len(),
        expected.len(),
        "vertex count (seeds: {})",
        seeds.len()
    );
    assert_eq!(as_map(&v), expected);
    v
}

/// The box `[lo, hi]ⁿ` as rows.
fn cube(n: usize, lo: f64, hi: f64) -> (Vec<Vec<f64>>, Vec<f64>) {
    let (mut rows, mut b) = (Vec::new(), Vec::new());
    for j in 0..n {
        for (s, r) in [(1.0, hi), (-1.0, -lo)] {
            let mut e = vec![0.0; n];
            e[j] = s;
            rows.push(e);
            b.push(r);
        }
    }
    (rows, b)
}

/// Every kind of seed set: none, the vertices, perturbed, one, duplicated, garbage.
fn seed_sets(vertices: &[Vec<f64>], r: &mut StdRng) -> Vec<Vec<Vec<f64>>> {
    let n = vertices[0].len();
    let perturbed = vertices
        .iter()
        .map(|v| v.iter().map(|x| x + r.random_range(-1e-6..1e-6)).collect())
        .collect();
    let duplicated = vertices
        .iter()
        .flat_map(|v| [v.clone(), v.clone(), v.clone()])
        .collect();
    let garbage = (0..5)
        .map(|_| (0..n).map(|_| r.random_range(-5.0..5.0)).collect())
        .collect();
    vec![
        Vec::new(),
        vertices.to_vec(),
        perturbed,
        vec![vertices[vertices.len() / 2].clone()],
        duplicated,
        garbage,
    ]
}

/// A random polytope: a box, random rows (integer-ish or arbitrary `f64`), and some
/// duplicates, positive multiples and rows through a vertex.
fn random_polytope(r: &mut StdRng, n: usize, integer: bool) -> (Vec<Vec<f64>>, Vec<f64>) {
    let (mut rows, mut b) = if integer {
        cube(
            n,
            -(r.random_range(1..3) as f64),
            r.random_range(1..3) as f64,
        )
    } else {
        cube(n, -r.random_range(0.5..2.0), r.random_range(0.5..2.0))
    };
    let extra = match n {
        2 => r.random_range(1..8),
        3 => r.random_range(1..6),
        _ => r.random_range(1..5),
    };
    for _ in 0..extra {
        if integer {
            rows.push((0..n).map(|_| r.random_range(-2..3) as f64).collect());
            b.push(r.random_range(0..4) as f64);
        } else {
            rows.push((0..n).map(|_| r.random_range(-1.0..1.0)).collect());
            b.push(r.random_range(0.05..1.5));
        }
    }
    // a duplicate and a positive multiple of a random row (exact in f64 for powers of two)
    let i = r.random_range(0..rows.len());
    rows.push(rows[i].clone());
    b.push(b[i]);
    let j = r.random_range(0..rows.len());
    let c = if r.random_bool(0.5) {
        4.0
    } else {
        r.random_range(0.1..3.0)
    };
    rows.push(rows[j].iter().map(|x| x * c).collect());
    b.push(b[j] * c);
    (rows, b)
}

/// The approximate vertices of a float double description, when it has them.
/// The seed sets of a test: [`seed_sets`] of the exact vertices rounded to the nearest
/// doubles, and the float enumeration's vertices.
fn seeds_of(a: &[Vec<f64>], b: &[f64], expected: &VertexMap, r: &mut StdRng) -> Vec<Vec<Vec<f64>>> {
    let exact_f64: Vec<Vec<f64>> = expected
        .keys()
        .map(|v| v.iter().map(rational_nearest_f64).collect())
        .collect();
    let mut sets = seed_sets(&exact_f64, r);
    sets.push(float_vertices(a, b));
    sets
}

fn float_vertices(a: &[Vec<f64>], b: &[f64]) -> Vec<Vec<f64>> {
    HPolytope::from_halfspaces(a, b)
        .and_then(|h| crate::ops::vertices::enumerate(&h, &Tolerance::default()))
        .map(|e| e.vertices)
        .unwrap_or_default()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Random polytopes in 2-, 3- and 4-D, with every kind of seed set: the exact vertex
    /// set and tight rows equal the brute force's.
    #[test]
    fn random_polytopes_match_the_brute_force(seed in any::<u64>(), n in 2usize..5, integer in any::<bool>()) {
        let mut r = StdRng::seed_from_u64(seed);
        let (a, b) = random_polytope(&mut r, n, integer);
        let expected = brute_force(&a, &b);
        let sets = seeds_of(&a, &b, &expected, &mut r);
        for seeds in &sets {
            let v = check(&a, &b, seeds);
            prop_assert_eq!(v.stats.seed_vertices + v.stats.walked + usize::from(v.stats.from_scratch), v.len());
        }
    }

    /// The unit-norm rows of an `HPolytope` (as stored, rounded) are what
    /// `ExactPolytope::new` holds, exactly.
    #[test]
    fn hpolytope_rows_are_held_exactly(seed in any::<u64>(), n in 2usize..5) {
        let mut r = StdRng::seed_from_u64(seed);
        let (a, b) = random_polytope(&mut r, n, false);
        let h = HPolytope::from_halfspaces(&a, &b).unwrap();
        let p = ExactPolytope::new(&h).unwrap();
        let v = vertices_exact(&p, &float_vertices(&a, &b), &unlimited()).unwrap();
        prop_assert_eq!(as_map(&v), brute_force(&h.rows(), h.b()));
    }
}

#[test]
fn the_walk_finds_what_seeds_miss() {
    let (a, b) = cube(3, -1.0, 1.0);
    let v = check(&a, &b, &[vec![1.0, 1.0, 1.0]]);
    assert_eq!(v.len(), 8);
    assert_eq!(v.stats.seed_vertices, 1);
    assert_eq!(v.stats.walked, 7);
    // every edge once: 12
    assert_eq!(v.stats.edges, 12);
    assert!(!v.stats.from_scratch);
}

#[test]
fn without_seeds_the_first_vertex_comes_from_scratch() {
    // [−1, 1]⁴ with the corners beyond Σxᵢ = 1 cut off
    let (mut a, mut b) = cube(4, -1.0, 1.0);
    a.push(vec![1.0; 4]);
    b.push(1.0);
    let v = check(&a, &b, &[]);
    assert!(v.stats.from_scratch);
    assert_eq!(v.stats.walked + 1, v.len());
    // seeds whose nearest rows meet at a cut-off corner are rejected
    let w = check(&a, &b, &[vec![1.0; 4], vec![1.0, 1.0, 1.0, 0.9]]);
    assert_eq!(w.stats.seeds_rejected, 2);
    assert!(w.stats.from_scratch);
}

#[test]
fn a_cube_with_a_redundant_row_through_a_vertex() {
    let (mut a, mut b) = cube(3, -1.0, 1.0);
    a.push(vec![1.0, 1.0, 1.0]);
    b.push(3.0);
    // 0.1·(x + y + z) ≤ 0.1 + 0.1 + 0.1 in f64: slightly slack at (1, 1, 1), exactly
    a.push(vec![0.1; 3]);
    b.push(0.1 + 0.1 + 0.1);
    let v = check(&a, &b, &[]);
    assert_eq!(v.len(), 8);
    assert_eq!(v.stats.degenerate, 1);
    let corner = v
        .vertices
        .iter()
        .position(|p| p.to_f64() == vec![1.0; 3])
        .unwrap();
    assert_eq!(v.tight[corner], vec![0, 2, 4, 6]);
}

#[test]
fn pyramids_with_many_facets_at_the_apex() {
    // a square pyramid (4 facets at the apex) and an octagonal one (8; the base is
    // {|x|, |y| ≤ 1, |x ± y| ≤ 4/3})
    for dirs in [
        vec![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
        vec![
            [1.0, 0.0],
            [-1.0, 0.0],
            [0.0, 1.0],
            [0.0, -1.0],
            [0.75, 0.75],
            [0.75, -0.75],
            [-0.75, 0.75],
            [-0.75, -0.75],
        ],
    ] {
        let mut a = vec![vec![0.0, 0.0, -1.0]];
        let mut b = vec![0.0];
        for d in &dirs {
            a.push(vec![d[0], d[1], 1.0]);
            b.push(1.0);
        }
        let v = check(&a, &b, &float_vertices(&a, &b));
        assert_eq!(v.len(), dirs.len() + 1);
        assert!(v.tight.iter().any(|t| t.len() == dirs.len()));
        // above the cap on tight rows: a typed error
        let p = ExactPolytope::from_halfspaces(&a, &b).unwrap();
        let small = ExactLimits {
            max_tight_rows: 3,
            ..ExactLimits::default()
        };
        assert!(matches!(
            vertices_exact(&p, &[], &small),
            Err(GeometryError::TooLarge { cap: 3, .. })
        ));
    }
}

#[test]
fn duplicate_and_scaled_rows() {
    let (a0, b0) = cube(3, -1.0, 2.0);
    let (mut a, mut b) = (a0.clone(), b0.clone());
    for (r, &bi) in a0.iter().zip(&b0) {
        a.push(r.clone());
        b.push(bi);
        a.push(r.iter().map(|x| 2.0 * x).collect());
        b.push(2.0 * bi);
        a.push(r.iter().map(|x| 0.1 * x).collect());
        b.push(0.1 * bi);
    }
    let v = check(&a, &b, &[vec![2.0, 2.0, 2.0]]);
    assert_eq!(v.len(), 8);
    assert_eq!(v.stats.degenerate, 8);
}

#[test]
fn a_cross_polytope_is_degenerate_everywhere() {
    // {Σ ±xᵢ ≤ 1} in 4-D: 16 rows, 8 vertices with 8 tight rows each
    let mut a = Vec::new();
    for s in 0..16u32 {
        a.push(
            (0..4)
                .map(|k| if s >> k & 1 == 1 { -1.0 } else { 1.0 })
                .collect(),
        );
    }
    let b = vec![1.0; 16];
    let v = check(&a, &b, &[]);
    assert_eq!(v.len(), 8);
    assert!(v.tight.iter().all(|t| t.len() == 8));
}

#[test]
fn flat_and_single_point_polytopes() {
    // a square in 3-D (z = 0), and a point in 2-D
    let (a, mut b) = cube(3, -1.0, 1.0);
    b[4] = 0.0;
    b[5] = 0.0;
    let v = check(&a, &b, &[]);
    assert_eq!(v.len(), 4);
    let (a, b) = cube(2, 0.0, 0.0);
    let v = check(&a, &b, &[vec![0.0, 0.0]]);
    assert_eq!(v.len(), 1);
    let v = check(&a, &b, &[]);
    assert_eq!(v.len(), 1);
}

#[test]
fn one_dimensional_polytopes() {
    let v = check(&[vec![1.0], vec![-3.0], vec![2.0]], &[1.0, 0.5, 2.0], &[]);
    assert_eq!(v.len(), 2);
}

#[test]
fn vertices_1e13_apart_are_both_found() {
    // the corner (1, 1, 1) of [0, 1]³ cut 10⁻¹³ deep: three vertices ~10⁻¹³ apart
    let (mut a, mut b) = cube(3, 0.0, 1.0);
    a.push(vec![1.0, 1.0, 1.0]);
    b.push(3.0 - 1e-13);
    let h = HPolytope::from_halfspaces(&a, &b).unwrap();
    let float = crate::ops::vertices::enumerate(&h, &Tolerance::default()).unwrap();
    assert!(
        float.vertices.len() < 10,
        "the float double description merges them"
    );
    let p = ExactPolytope::new(&h).unwrap();
    let v = vertices_exact(&p, &float.vertices, &unlimited()).unwrap();
    assert_eq!(v.len(), 10);
    assert_eq!(as_map(&v), brute_force(&h.rows(), h.b()));
    // also on the rows as given, from the float seeds
    check(&a, &b, &float.vertices);
}

#[test]
fn unbounded_polyhedra_are_refused() {
    // the quadrant, with and without a seed; a slab (a line); all of ℝ²
    let p =
        ExactPolytope::from_halfspaces(&[vec![-1.0, 0.0], vec![0.0, -1.0]], &[0.0, 0.0]).unwrap();
    for seeds in [vec![], vec![vec![0.0, 0.0]]] {
        match vertices_exact(&p, &seeds, &unlimited()) {
            Err(GeometryError::Unbounded { direction, .. }) => {
                assert!(direction.iter().all(|&d| d >= 0.0));
            }
            r => panic!("{r:?}"),
        }
    }
    // a triangle missing its last side, seeded at the finite vertex
    let q = ExactPolytope::from_halfspaces(
        &[vec![-1.0, 0.0], vec![0.0, -1.0], vec![1.0, -1.0]],
        &[0.0, 0.0, 1.0],
    )
    .unwrap();
    assert!(matches!(
        vertices_exact(&q, &[vec![1.0, 0.0]], &unlimited()),
        Err(GeometryError::Unbounded { .. })
    ));
    let slab =
        ExactPolytope::from_halfspaces(&[vec![1.0, 0.0], vec![-1.0, 0.0]], &[1.0, 1.0]).unwrap();
    assert!(matches!(
        vertices_exact(&slab, &[vec![1.0, 0.0]], &unlimited()),
        Err(GeometryError::Unbounded { .. })
    ));
    let all = ExactPolytope::new(&HPolytope::universe(2).unwrap()).unwrap();
    assert!(matches!(
        vertices_exact(&all, &[], &unlimited()),
        Err(GeometryError::Unbounded { .. })
    ));
}

#[test]
fn empty_polytopes_are_refused() {
    // x ≤ 0, x ≥ 10⁻³⁰⁰ in a box: empty by a sliver floats cannot see
    let (mut a, mut b) = cube(3, -1.0, 1.0);
    a.push(vec![1.0, 0.0, 0.0]);
    b.push(0.0);
    a.push(vec![-1.0, 0.0, 0.0]);
    b.push(-1e-300);
    let p = ExactPolytope::from_halfspaces(&a, &b).unwrap();
    for seeds in [vec![], vec![vec![0.0; 3]]] {
        assert!(matches!(
            vertices_exact(&p, &seeds, &unlimited()),
            Err(GeometryError::EmptySet { .. })
        ));
    }
    let empty_slab =
        ExactPolytope::from_halfspaces(&[vec![1.0, 0.0], vec![-1.0, 0.0]], &[0.0, -1.0]).unwrap();
    assert!(matches!(
        vertices_exact(&empty_slab, &[], &unlimited()),
        Err(GeometryError::EmptySet { .. })
    ));
}

#[test]
fn bad_input_and_limits_give_typed_errors() {
    let (a, b) = cube(3, -1.0, 1.0);
    let mut bad = a.clone();
    bad[4][1] = f64::NAN;
    assert!(matches!(
        ExactPolytope::from_halfspaces(&bad, &b),
        Err(GeometryError::NonFinite { row: 4, col: 1, .. })
    ));
    let p = ExactPolytope::from_halfspaces(&a, &b).unwrap();
    assert!(matches!(
        vertices_exact(&p, &[vec![1.0, f64::INFINITY, 0.0]], &unlimited()),
        Err(GeometryError::NonFinite { .. })
    ));
    assert!(matches!(
        vertices_exact(&p, &[vec![1.0, 0.0]], &unlimited()),
        Err(GeometryError::DimensionMismatch { .. })
    ));
    let seven = ExactLimits {
        max_vertices: 7,
        ..ExactLimits::default()
    };
    assert!(matches!(
        vertices_exact(&p, &[], &seven),
        Err(GeometryError::TooLarge {
            size: 8,
            cap: 7,
            ..
        })
    ));
    let eight = ExactLimits {
        max_vertices: 8,
        ..ExactLimits::default()
    };
    assert_eq!(vertices_exact(&p, &[], &eight).unwrap().len(), 8);
    let late = ExactLimits {
        deadline: Deadline::at(std::time::Instant::now()),
        ..ExactLimits::default()
    };
    assert!(matches!(
        vertices_exact(&p, &[], &late),
        Err(GeometryError::Interrupted { .. })
    ));
    let zero = ExactLimits {
        max_vertices: 0,
        ..ExactLimits::default()
    };
    assert!(matches!(
        vertices_exact(&p, &[], &zero),
        Err(GeometryError::InvalidArgument { .. })
    ));
}

#[test]
fn support_and_margins_match_the_brute_force() {
    let mut r = StdRng::seed_from_u64(11);
    for n in 2..5 {
        let (a, b) = random_polytope(&mut r, n, false);
        let v = check(&a, &b, &[]);
        let expected = brute_force(&a, &b);
        for _ in 0..5 {
            let c: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
            let h = expected
                .keys()
                .map(|x| {
                    x.iter()
                        .zip(&c)
                        .map(|(x, c)| x * rational(*c))
                        .sum::<BigRational>()
                })
                .max()
                .unwrap();
            assert_eq!(v.support(&c).unwrap().0, h);
        }
        // P against its own rows: 0 (attained at every vertex)
        let p = ExactPolytope::from_halfspaces(&a, &b).unwrap();
        assert!(max_violation_exact(&p, &v.vertices).unwrap().is_zero());
        // against the box shrunk by 1/3 (not a dyadic amount): the brute-force maximum
        let (qa, qb) = cube(n, -1.0 / 3.0, 1.0 / 3.0);
        let q = ExactPolytope::from_halfspaces(&qa, &qb).unwrap();
        let m = expected
            .keys()
            .flat_map(|x| {
                qa.iter().zip(&qb).map(move |(row, &bi)| {
                    row.iter()
                        .zip(x)
                        .map(|(a, x)| rational(*a) * x)
                        .sum::<BigRational>()
                        - rational(bi)
                })
            })
            .max()
            .unwrap();
        let got = max_violation_exact(&q, &v.vertices).unwrap();
        assert_eq!(got, m);
        assert!(rational_upper_f64(&got) >= rational_lower_f64(&got));
    }
}

#[test]
fn vertices_are_exact_solutions_of_their_tight_rows() {
    let mut r = StdRng::seed_from_u64(3);
    let (a, b) = random_polytope(&mut r, 4, false);
    let p = ExactPolytope::from_halfspaces(&a, &b).unwrap();
    let v = vertices_exact(&p, &[], &unlimited()).unwrap();
    for (pt, tight) in v.vertices.iter().zip(&v.tight) {
        assert!(pt.weight().is_positive());
        assert_eq!(p.tight_rows(pt).as_ref(), Some(tight));
        for &j in tight {
            assert!(p.row(j).eval(pt).is_zero());
        }
        assert_eq!(*pt, pt.reduced());
        assert_eq!(pt.reduced().reduced().weight(), pt.reduced().weight());
    }
}

#[test]
fn rows_of_every_magnitude() {
    // random polytopes whose rows are scaled by 10^±250 (not powers of two: the rows are
    // rounded, and the brute force sees the same rounded rows), and a box of width 10⁻³⁰⁰
    let mut r = StdRng::seed_from_u64(17);
    for n in 2..5 {
        let (mut a, mut b) = random_polytope(&mut r, n, false);
        for (row, bi) in a.iter_mut().zip(b.iter_mut()) {
            let c = 10f64.powi(r.random_range(-250..250));
            row.iter_mut().for_each(|x| *x *= c);
            *bi *= c;
        }
        let v = check(&a, &b, &[]);
        let seeds = v.to_f64();
        check(&a, &b, &seeds);
    }
    let (a, b) = cube(3, 0.0, 1e-300);
    let v = check(&a, &b, &[]);
    assert_eq!(v.len(), 8);
    assert!(v
        .to_f64()
        .iter()
        .flatten()
        .all(|&x| x == 0.0 || x == 1e-300));
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let mut r = StdRng::seed_from_u64(23);
    let (mut a, mut b) = cube(4, -1.0, 1.0);
    for _ in 0..30 {
        a.push((0..4).map(|_| r.random_range(-1.0..1.0)).collect());
        b.push(r.random_range(0.5..1.0));
    }
    let p = ExactPolytope::from_halfspaces(&a, &b).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| vertices_exact(&p, &[], &unlimited()).unwrap())
    };
    let (one, three) = (run(1), run(3));
    assert_eq!(one.vertices, three.vertices);
    assert_eq!(one.tight, three.tight);
    assert!(one.len() > 16);
}

/// A random `f64` of any magnitude and sign: zero, subnormals, and normals from `2⁻¹⁰⁷⁰`
/// to `2³⁰⁰`.
fn wide_f64(r: &mut StdRng) -> f64 {
    match r.random_range(0..10) {
        0 => 0.0,
        1 => {
            f64::from_bits(r.random_range(1..1u64 << 52))
                * if r.random_bool(0.5) { -1.0 } else { 1.0 }
        }
        _ => {
            let m: f64 = r.random_range(-1.0..1.0);
            m * 2f64.powi(r.random_range(-1070..300))
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Sums, differences, absolute values and dot products of `f64` values as
    /// [`Dyadic`] are those of `BigRational`, exactly.
    #[test]
    fn dyadic_arithmetic_is_rational_arithmetic(seed in any::<u64>(), len in 0usize..6) {
        let mut r = StdRng::seed_from_u64(seed);
        let a: Vec<f64> = (0..len).map(|_| wide_f64(&mut r)).collect();
        let b: Vec<f64> = (0..len).map(|_| wide_f64(&mut r)).collect();
        let want: BigRational = a.iter().zip(&b).map(|(x, y)| rational(*x) * rational(*y)).sum();
        prop_assert_eq!(Dyadic::dot(&a, &b).to_rational(), want.clone());
        let (x, y) = (wide_f64(&mut r), wide_f64(&mut r));
        prop_assert_eq!(Dyadic::from_f64(x).to_rational(), rational(x));
        prop_assert_eq!(Dyadic::product(x, y).to_rational(), rational(x) * rational(y));
        let d = Dyadic::dot(&a, &b) - Dyadic::product(x, y);
        prop_assert_eq!(d.clone().to_rational(), &want - rational(x) * rational(y));
        prop_assert_eq!(d.abs().to_rational(), (&want - rational(x) * rational(y)).abs());
    }

    /// The walk around a polygon finds the vertex set and tight rows of the brute force
    /// (so of [`vertices_exact`]), with every kind of seed set, on random polygons with
    /// duplicate, scaled and degenerate rows.
    #[test]
    fn the_planar_walk_matches_the_brute_force(seed in any::<u64>(), integer in any::<bool>()) {
        let mut r = StdRng::seed_from_u64(seed);
        let (a, b) = random_polytope(&mut r, 2, integer);
        let expected = brute_force(&a, &b);
        let sets = seeds_of(&a, &b, &expected, &mut r);
        let p = ExactPolytope::from_halfspaces(&a, &b).unwrap();
        for seeds in &sets {
            let v = vertices_exact_planar(&p, seeds, &unlimited()).unwrap();
            prop_assert_eq!(as_map(&v), expected.clone());
            prop_assert_eq!(v.len(), expected.len());
        }
    }

    /// The filtered support (value and first maximiser) and the filtered, unreduced
    /// margins with offsets equal the plain rational maxima over random points (vertices
    /// and arbitrary rationals, some repeated so that maxima tie).
    #[test]
    fn filtered_supports_and_margins_are_the_plain_maxima(seed in any::<u64>(), n in 2usize..5) {
        let mut r = StdRng::seed_from_u64(seed);
        let integer = r.random_bool(0.5);
        let (a, b) = random_polytope(&mut r, n, integer);
        let q = ExactPolytope::from_halfspaces(&a, &b).unwrap();
        let mut points: Vec<ExactPoint> = brute_force(&a, &b)
            .keys()
            .map(|x| {
                let w = x.iter().fold(num_bigint::BigInt::from(1), |w, c| num_integer::Integer::lcm(&w, c.denom()));
                ExactPoint::from_homogeneous(x.iter().map(|c| c.numer() * (&w / c.denom())).collect(), w).unwrap()
            })
            .collect();
        for _ in 0..r.random_range(1..6) {
            let w = num_bigint::BigInt::from(r.random_range(1..1000));
            let x = (0..n).map(|_| num_bigint::BigInt::from(r.random_range(-3000..3000))).collect();
            points.push(ExactPoint::from_homogeneous(x, w).unwrap());
        }
        let k = r.random_range(0..points.len());
        points.push(points[k].clone());
        let c: Vec<f64> = (0..n).map(|_| if r.random_bool(0.2) { 0.0 } else { r.random_range(-1.0..1.0) }).collect();
        let values: Vec<BigRational> = points
            .iter()
            .map(|p| p.coordinates().iter().zip(&c).map(|(x, c)| x * rational(*c)).sum())
            .collect();
        let best = values.iter().max().unwrap().clone();
        let first = values.iter().position(|v| v == &best).unwrap();
        prop_assert_eq!(support_exact(&points, &c).unwrap(), (best, first));
        let offsets: Vec<BigRational> = (0..a.len())
            .map(|_| match r.random_range(0..3) {
                0 => BigRational::zero(),
                1 => rational(r.random_range(-0.5..0.5)),
                _ => BigRational::new(r.random_range(-100..100).into(), r.random_range(1..97).into()),
            })
            .collect();
        let want = points
            .iter()
            .flat_map(|p| {
                let x = p.coordinates();
                a.iter().zip(&b).zip(&offsets).map(move |((row, bi), o)| {
                    row.iter().zip(&x).map(|(a, x)| rational(*a) * x).sum::<BigRational>() - rational(*bi) + o
                })
            })
            .max()
            .unwrap();
        prop_assert_eq!(max_violation_offset_exact(&q, &points, &offsets).unwrap(), want);
    }
}
