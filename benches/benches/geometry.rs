//! Geometry hot paths. Run: `cargo bench -p stmpc-benches --bench geometry`.

#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use stmpc_benches::*;
use stmpc_geometry::lp::{maximize, LpBackend};
use stmpc_geometry::ops::{minimize, projection, vertices};
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

const TOL: Tolerance = Tolerance::DEFAULT;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn lp(c: &mut Criterion) {
    let mut g = c.benchmark_group("lp");
    for (n, m) in [(2usize, 50usize), (4, 200), (6, 60)] {
        let p = tangent_halfspaces(n, m, 1);
        let dir: Vec<f64> = (0..n).map(|j| 1.0 + j as f64).collect();
        for backend in LpBackend::ALL {
            g.bench_with_input(
                BenchmarkId::new(backend.name(), format!("n{n}_m{m}")),
                &p,
                |bch, p| bch.iter(|| maximize(p, black_box(&dir), backend, &TOL).unwrap()),
            );
        }
    }
    g.finish();
}

fn minimal_hrep(c: &mut Criterion) {
    let mut g = c.benchmark_group("minimal_hrep_2000_tangent");
    g.sample_size(10);
    for n in [2usize, 4] {
        let p = tangent_halfspaces(n, 2000, 7);
        for threads in [1usize, 2] {
            let pl = pool(threads);
            g.bench_with_input(
                BenchmarkId::new(format!("{n}d"), format!("{threads}thr")),
                &p,
                |b, p| b.iter(|| pl.install(|| minimize::minimized(p, &TOL).unwrap())),
            );
        }
    }
    g.finish();
}

fn pontryagin(c: &mut Criterion) {
    let mut g = c.benchmark_group("pontryagin");
    let p2 = polygon(200, 3);
    let d2 = AxisBox::symmetric(&[0.05, 0.06]).unwrap();
    g.bench_function("2d_200facets_box", |b| {
        b.iter(|| p2.pontryagin_difference(black_box(&d2)).unwrap())
    });
    let p4 = vehicle1_terminal_zonotope(10)
        .to_hpolytope(&Tolerance::DEFAULT)
        .unwrap();
    let d4 = AxisBox::symmetric(&[0.07; 4]).unwrap();
    g.bench_function(format!("4d_{}facets_box", p4.n_rows()), |b| {
        b.iter(|| p4.pontryagin_difference(black_box(&d4)).unwrap())
    });
    let d4h = d4.to_hpolytope();
    g.bench_function(format!("4d_{}facets_hpolytope_lp", p4.n_rows()), |b| {
        b.iter(|| p4.pontryagin_difference(black_box(&d4h)).unwrap())
    });
    g.finish();
}

fn projection_vehicle1(c: &mut Criterion) {
    let mut g = c.benchmark_group("projection");
    g.sample_size(20);
    let lifted = vehicle1_lifted(10);
    g.bench_function(format!("vehicle1_6d_to_4d_{}rows", lifted.n_rows()), |b| {
        b.iter(|| projection::projection(black_box(&lifted), &[0, 1, 2, 3], &TOL).unwrap())
    });
    let shadow_src = vehicle1_lifted(10);
    g.bench_function("vehicle1_6d_shadow_to_2d", |b| {
        b.iter(|| projection::project_shadow_2d(&shadow_src, [0, 2], &TOL).unwrap())
    });
    g.bench_function("vehicle1_6d_fm_to_2d", |b| {
        b.iter(|| projection::project_fourier_motzkin(&shadow_src, &[0, 2], &TOL).unwrap())
    });
    g.finish();
}

fn planar_vs_lp(c: &mut Criterion) {
    let mut g = c.benchmark_group("planar_vs_general");
    let p = polygon(200, 5);
    g.bench_function("minimize_200_planar", |b| {
        b.iter(|| minimize::minimal_rows(black_box(&p), &TOL).unwrap())
    });
    g.bench_function("minimize_200_general", |b| {
        b.iter(|| minimize::minimal_rows_general(black_box(&p), &TOL).unwrap())
    });
    g.bench_function("vertices_200_planar", |b| {
        b.iter(|| vertices::enumerate(black_box(&p), &TOL).unwrap())
    });
    g.bench_function("vertices_200_double_description", |b| {
        b.iter(|| vertices::enumerate_general(black_box(&p), &TOL).unwrap())
    });
    let q = HPolytope::from_box(&[-0.5, -0.2], &[0.5, 0.2]).unwrap();
    g.bench_function("minkowski_200_planar", |b| {
        b.iter(|| stmpc_geometry::ops::minkowski_sum::minkowski_sum(&p, &q, &TOL).unwrap())
    });
    g.bench_function("minkowski_200_lifted", |b| {
        b.iter(|| stmpc_geometry::ops::minkowski_sum::minkowski_sum_lifted(&p, &q, &TOL).unwrap())
    });
    g.finish();
}

/// Constrained zonotopes at n = 20 (200 generators, 50 constraints) and n = 100 (300
/// generators, 100 constraints): one support LP with the factorisation cached ("warm";
/// the default dense simplex and clarabel)
/// and from a fresh set (its SVD included, "cold"); the intersection of two such sets
/// (matrix assembly) and, at n = 20, its first support value (SVD + LP of the stacked
/// set).
fn constrained_zonotope(c: &mut Criterion) {
    use stmpc_geometry::ConstrainedZonotope;
    let mut g = c.benchmark_group("constrained_zonotope");
    g.sample_size(10);
    for (n, ng, nc) in [(20usize, 200usize, 50usize), (100, 300, 100)] {
        let z = random_constrained_zonotope(n, ng, nc, 11);
        let w = random_constrained_zonotope(n, ng, nc, 12);
        let d: Vec<f64> = (0..n).map(|j| 1.0 + (j % 3) as f64).collect();
        let num = stmpc_geometry::Numerics::default();
        let id = format!("n{n}_ng{ng}_nc{nc}");
        z.support_with(&d, &num).unwrap();
        g.bench_with_input(BenchmarkId::new("support_warm", &id), &z, |b, z| {
            b.iter(|| z.support_with(black_box(&d), &num).unwrap())
        });
        g.bench_with_input(
            BenchmarkId::new("support_warm_null_space", &id),
            &z,
            |b, z| b.iter(|| z.support_null_space_with(black_box(&d), &num).unwrap()),
        );
        let ipm = num.with_lp(LpBackend::Clarabel);
        g.bench_with_input(
            BenchmarkId::new("support_warm_clarabel", &id),
            &z,
            |b, z| b.iter(|| z.support_null_space_with(black_box(&d), &ipm).unwrap()),
        );
        let fresh = || {
            ConstrainedZonotope::new(
                z.center(),
                z.generators(),
                z.constraint_matrix(),
                z.constraint_rhs(),
            )
            .unwrap()
        };
        g.bench_function(BenchmarkId::new("support_cold", &id), |b| {
            b.iter_batched(
                fresh,
                |z| z.support_with(black_box(&d), &num).unwrap(),
                criterion::BatchSize::SmallInput,
            )
        });
        g.bench_function(BenchmarkId::new("intersection", &id), |b| {
            b.iter(|| black_box(&z).intersection(black_box(&w)).unwrap())
        });
        if n > 20 {
            // 400 factors and 220 constraints: one LP takes about 50 s with the dense
            // simplex, too long for a bench sample
            continue;
        }
        g.bench_function(BenchmarkId::new("intersection_then_support", &id), |b| {
            b.iter(|| {
                z.intersection(&w)
                    .unwrap()
                    .support_with(black_box(&d), &num)
                    .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    constrained_zonotope,
    lp,
    minimal_hrep,
    pontryagin,
    projection_vehicle1,
    planar_vs_lp
);
criterion_main!(benches);
