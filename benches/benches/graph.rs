//! Traffic-manager step on random fleets with every vehicle requesting.
//! Run: `cargo bench -p stmpc-benches --bench graph`.

#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::sync::Arc;
use stmpc_graph::region::{Region, Shape};
use stmpc_graph::selection::StopMethod;
use stmpc_graph::tm::{decide, Report, TmSettings};

/// `s` vehicles on a jittered grid (pitch 6 m, fixed density), each requesting a move of
/// up to 2.5 m; regions are octagons of radius 1–2 m.
pub fn reports(s: usize, seed: u64) -> Vec<Report> {
    let mut r = StdRng::seed_from_u64(seed);
    let shapes: Vec<Arc<Shape>> = (0..4)
        .map(|k| {
            let rad = 1.0 + 0.33 * k as f64;
            let pts: Vec<[f64; 2]> = (0..8)
                .map(|j| {
                    let t = j as f64 * std::f64::consts::TAU / 8.0;
                    [rad * t.cos(), rad * t.sin()]
                })
                .collect();
            Arc::new(
                Shape::from_polygon(
                    &stmpc_geometry::planar::ConvexPolygon::hull(
                        &pts,
                        &stmpc_geometry::Tolerance::DEFAULT,
                    )
                    .unwrap(),
                    "oct",
                )
                .unwrap(),
            )
        })
        .collect();
    let side = (s as f64).sqrt().ceil() as usize;
    (0..s)
        .map(|k| {
            let c = [
                6.0 * (k % side) as f64 + r.random::<f64>(),
                6.0 * (k / side) as f64 + r.random::<f64>(),
            ];
            let t = r.random::<f64>() * std::f64::consts::TAU;
            let n = [c[0] + 2.5 * t.cos(), c[1] + 2.5 * t.sin()];
            Report {
                id: k,
                current: Region::new(shapes[0].clone(), c),
                requested: Some(Region::new(shapes[1 + k % 3].clone(), n)),
                waited: 0,
            }
        })
        .collect()
}

fn tm_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("tm_step");
    g.sample_size(10);
    for s in [5usize, 100, 1000, 10_000] {
        let reps = reports(s, 1);
        for (name, method) in [
            ("exact", StopMethod::Exact { cap: 16 }),
            ("greedy", StopMethod::Greedy),
        ] {
            let settings = TmSettings { d_min: 0.0, method };
            g.bench_with_input(BenchmarkId::new(name, s), &reps, |b, reps| {
                b.iter(|| decide(black_box(reps), &settings).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, tm_step);
criterion_main!(benches);
