//! The fused 2-D kernels (`planar::fused`) against the general polygon operations they
//! replace in a set recursion, and against brute-force references, on random polygons.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::Rng;
use stmpc_geometry::ops::containment::{
    polygon_margin, polygon_margin_exceeds, polygon_margin_sorted,
};
use stmpc_geometry::planar::fused::{
    intersect_sorted_halfplanes, margin_sorted, margin_sorted_exceeds, rows_of_edges,
    sum_mapped_clipped, HalfplaneScratch, PlanarScratch, PlanarZonotope,
};
use stmpc_geometry::planar::{self, ConvexPolygon, PlanarCut};
use stmpc_geometry::{HPolytope, Tolerance};

const TOL: Tolerance = Tolerance::DEFAULT;

/// 256 cases from a fixed seed (`STMPC_PROPTEST_SEED=n` for others).
fn config() -> ProptestConfig {
    ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            std::env::var("STMPC_PROPTEST_SEED")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(0xf05e),
        ),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A random polygon of up to `3 + m` edges, scaled by `scale`.
fn polygon(r: &mut StdRng, m: usize, scale: f64) -> ConvexPolygon {
    let p = random_polytope(r, 2, m).scaled(scale).unwrap();
    planar::polygon_of(&p, &TOL).unwrap().0
}

/// The largest distance of a vertex of `p` outside `q` and of `q` outside `p`.
fn distance(p: &ConvexPolygon, q: &ConvexPolygon) -> f64 {
    let (hp, hq) = (planar::hpolytope_of(p), planar::hpolytope_of(q));
    polygon_margin(p, &hq).max(polygon_margin(q, &hp))
}

/// `h_P(d)` over the vertices.
fn h(p: &ConvexPolygon, d: [f64; 2]) -> f64 {
    p.vertices()
        .iter()
        .map(|v| d[0] * v[0] + d[1] * v[1])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The same outcome, and polygons within `1e-9·scale` of each other.
fn same_cut(
    a: &stmpc_geometry::Result<PlanarCut>,
    b: &stmpc_geometry::Result<PlanarCut>,
    scale: f64,
) -> Result<(), TestCaseError> {
    match (a, b) {
        (Ok(PlanarCut::Polygon { polygon: p, .. }), Ok(PlanarCut::Polygon { polygon: q, .. })) => {
            prop_assert!(distance(p, q) <= 1e-9 * scale, "{p:?} vs {q:?}");
        }
        (Ok(x), Ok(y)) => prop_assert_eq!(x, y),
        (Err(_), Err(_)) => {}
        _ => prop_assert!(false, "{a:?} vs {b:?}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// A polygon's rows, offset inwards and in edge order from any starting edge, give
    /// the same intersection as the sorting sweep (to the tolerance: the sweep's test
    /// rounds differently), rows in random order too; the edges' angles it leaves give the
    /// same sum as angles computed from the vertices.
    #[test]
    fn sorted_intersection_equals_the_sorting_one(seed in any::<u64>(), shift in 0usize..64) {
        let mut r = rng(seed);
        let scale = 1.0 + 100.0 * r.random::<f64>();
        let p = polygon(&mut r, 3 + (seed % 120) as usize, scale);
        let h = planar::hpolytope_of(&p);
        let m = h.n_rows();
        let (rows, b): (Vec<f64>, Vec<f64>) = {
            let s = shift % m;
            let idx: Vec<usize> = (0..m).map(|i| (i + s) % m).collect();
            let off = 0.05 * r.random::<f64>() * h.scale();
            (
                idx.iter().flat_map(|&i| h.rows_flat()[2 * i..2 * i + 2].to_vec()).collect(),
                idx.iter().map(|&i| h.b()[i] - off * r.random::<f64>()).collect(),
            )
        };
        let mut s = HalfplaneScratch::default();
        let fused = intersect_sorted_halfplanes(&rows, &b, &TOL, &mut s);
        let general = planar::intersect_halfplanes(&rows, &b, &TOL);
        same_cut(&fused, &general, h.scale())?;
        if let Ok(PlanarCut::Polygon { polygon, edges }) = &fused {
            prop_assert_eq!(s.edge_angles().len(), polygon.vertices().len());
            let z = PlanarZonotope::from_generators([0.1, -0.2], &[[0.3, 0.05], [-0.01, 0.2]]);
            let m = [[1.0, 0.1], [0.0, 1.0]];
            let mut ps = PlanarScratch::default();
            let with = sum_mapped_clipped(polygon, s.edge_angles(), &z, m, &[], &TOL, &mut ps);
            let without = sum_mapped_clipped(polygon, &[], &z, m, &[], &TOL, &mut ps);
            prop_assert!(distance(&with.unwrap(), &without.unwrap()) <= 1e-9 * h.scale());
            let a: Vec<Vec<f64>> = rows.chunks_exact(2).map(|c| c.to_vec()).collect();
            let hp = HPolytope::from_halfspaces(&a, &b).unwrap();
            let t = rows_of_edges(&hp, edges, &b).unwrap();
            // the rows of the edges describe the same polygon
            prop_assert!(polygon_margin(polygon, &t) <= 1e-9 * t.scale());
            let back = planar::polygon_of(&t, &TOL).unwrap().0;
            prop_assert!(distance(&back, polygon) <= 1e-9 * t.scale());
        }
        // shuffled rows: the sort runs, as in the general path
        let mut order: Vec<usize> = (0..m).collect();
        for i in (1..m).rev() {
            order.swap(i, r.random_range(0..=i));
        }
        let rows2: Vec<f64> = order.iter().flat_map(|&i| rows[2 * i..2 * i + 2].to_vec()).collect();
        let b2: Vec<f64> = order.iter().map(|&i| b[i]).collect();
        same_cut(
            &intersect_sorted_halfplanes(&rows2, &b2, &TOL, &mut s),
            &planar::intersect_halfplanes(&rows2, &b2, &TOL),
            h.scale(),
        )?;
    }

    /// `M(P ⊕ Z) ∩ rows` equals the general composition (sum, map, clips) to the
    /// tolerance, and without clipping its support function is
    /// `h_P(Mᵀd) + c·Mᵀd + Σ|gⱼ·Mᵀd|` (the definition).
    #[test]
    fn fused_pre_equals_the_general_composition(seed in any::<u64>()) {
        let mut r = rng(seed);
        let scale = 1.0 + 50.0 * r.random::<f64>();
        let p = polygon(&mut r, 3 + (seed % 100) as usize, scale);
        let center = [r.random::<f64>() - 0.5, r.random::<f64>() - 0.5];
        let gens: Vec<[f64; 2]> = (0..1 + seed as usize % 3)
            .map(|_| [scale * (r.random::<f64>() - 0.5), scale * (r.random::<f64>() - 0.5)])
            .collect();
        let m = [
            [1.0 + r.random::<f64>(), r.random::<f64>() - 0.5],
            [r.random::<f64>() - 0.5, if seed % 2 == 0 { 1.0 } else { -1.0 } + 0.3 * r.random::<f64>()],
        ];
        let z = PlanarZonotope::from_generators(center, &gens);
        let mut s = PlanarScratch::default();
        let free = sum_mapped_clipped(&p, &[], &z, m, &[], &TOL, &mut s).unwrap();
        let general = p
            .minkowski_sum_zonotope(center, &gens, &TOL)
            .unwrap()
            .mapped(m, [0.0, 0.0])
            .unwrap();
        let size = h(&general, [1.0, 0.0]).abs().max(h(&general, [0.0, 1.0]).abs()).max(1.0);
        prop_assert!(distance(&free, &general) <= 1e-9 * size);
        for _ in 0..32 {
            let d = gaussian_unit(&mut r, 2);
            let mt = [m[0][0] * d[0] + m[1][0] * d[1], m[0][1] * d[0] + m[1][1] * d[1]];
            let expect = h(&p, mt)
                + center[0] * mt[0] + center[1] * mt[1]
                + gens.iter().map(|g| (g[0] * mt[0] + g[1] * mt[1]).abs()).sum::<f64>();
            prop_assert!((h(&free, [d[0], d[1]]) - expect).abs() <= 1e-9 * size);
        }
        // clipped by rows through the polygon: the same as `into_clipped`, row by row
        let clip: Vec<([f64; 2], f64)> = (0..4)
            .map(|_| {
                let a = gaussian_unit(&mut r, 2);
                let a = [a[0], a[1]];
                (a, h(&general, a) - 0.3 * r.random::<f64>() * size)
            })
            .collect();
        let fused = sum_mapped_clipped(&p, &[], &z, m, &clip, &TOL, &mut s);
        let reference = clip
            .iter()
            .try_fold(general, |q, &(a, b)| q.into_clipped(a, b, &TOL));
        match (&fused, &reference) {
            (Some(a), Some(b)) => prop_assert!(distance(a, b) <= 1e-9 * size),
            (None, None) => {}
            // only a sliver at the tolerance can be kept by one and dropped by the other
            (Some(a), None) | (None, Some(a)) => prop_assert!(a.area() <= 1e-6 * size * size),
        }
    }

    /// The walk's margin equals the brute-force `maxᵢ (maxᵥ aᵢ·v − bᵢ)` and
    /// `polygon_margin`; rows out of order are refused (and the wrapper falls back).
    #[test]
    fn walk_margin_equals_brute_force(seed in any::<u64>(), shift in 0usize..64) {
        let mut r = rng(seed);
        let (sp, sq) = (1.0 + 10.0 * r.random::<f64>(), 1.0 + 10.0 * r.random::<f64>());
        let p = polygon(&mut r, 3 + (seed % 80) as usize, sp);
        let q = polygon(&mut r, 3 + (seed % 90) as usize, sq);
        let hq = planar::hpolytope_of(&q);
        let m = hq.n_rows();
        let s = shift % m;
        let rows: Vec<f64> = (0..m).flat_map(|i| hq.rows_flat()[2 * ((i + s) % m)..2 * ((i + s) % m) + 2].to_vec()).collect();
        let b: Vec<f64> = (0..m).map(|i| hq.b()[(i + s) % m]).collect();
        let brute = (0..m)
            .map(|j| h(&p, [rows[2 * j], rows[2 * j + 1]]) - b[j])
            .fold(f64::NEG_INFINITY, f64::max);
        let walk = margin_sorted(p.vertices(), &rows, &b).unwrap();
        prop_assert!((walk - brute).abs() <= 1e-12 * (1.0 + brute.abs()));
        prop_assert!((polygon_margin_sorted(&p, &hq) - polygon_margin(&p, &hq)).abs() <= 1e-12 * (1.0 + brute.abs()));
        for t in [brute - 1e-6, brute + 1e-6] {
            prop_assert_eq!(margin_sorted_exceeds(p.vertices(), &rows, &b, t), Some(brute > t));
            prop_assert_eq!(polygon_margin_exceeds(&p, &hq, t), brute > t);
        }
        // reversed rows turn clockwise: refused
        let rev: Vec<f64> = (0..m).rev().flat_map(|j| rows[2 * j..2 * j + 2].to_vec()).collect();
        let brev: Vec<f64> = (0..m).rev().map(|j| b[j]).collect();
        prop_assert!(margin_sorted(p.vertices(), &rev, &brev).is_none());
    }
}
