//! Traffic-manager step on random fleets with every vehicle requesting (the thesis's rule
//! with the exact and the greedy selection, and the fair rule with the exact one), and the
//! narrow phase alone: the exact conflict test against parry2d's `f32` distance query
//! (the library baseline, not a safety test) on the same pairs.
//! Run: `cargo bench -p stmpc-benches --bench graph`.

#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::sync::Arc;
use stmpc_graph::region::{conflict, parry_distance, Region, Shape};
use stmpc_graph::selection::StopMethod;
use stmpc_graph::tm::{decide, Report, TmRule, TmSettings};

/// `s` vehicles on a jittered grid (pitch 6 m, fixed density), each requesting a move of
/// up to 2.5 m; regions are octagons of radius 1–2 m.
pub fn reports(s: usize, rng_seed: u64) -> Vec<Report> {
    let mut r = StdRng::seed_from_u64(rng_seed);
    let shapes: Vec<Arc<Shape>> = (0..4)
        .map(|k| {
            let rad = 1.0 + 0.33 * k as f64;
            let pts: Vec<[f64; 2]> = (0..8)
                .map(|j| {
                    let t = j as f64 * std::f64::consts::TAU / 8.0;
                    [rad * t.cos(), rad * t.sin()]
                })
                .collect();
            Arc::new(Shape::from_vertices(&pts, "oct").unwrap())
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
                alternatives: vec![],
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
        for (name, method, rule) in [
            ("exact", StopMethod::Exact { cap: 16 }, TmRule::Seed),
            ("greedy", StopMethod::Greedy, TmRule::Seed),
            ("fair", StopMethod::Exact { cap: 16 }, TmRule::Fair),
        ] {
            let settings = TmSettings {
                d_min: 0.0,
                method,
                rule,
                ..Default::default()
            };
            g.bench_with_input(BenchmarkId::new(name, s), &reps, |b, reps| {
                b.iter(|| decide(black_box(reps), &settings).unwrap())
            });
        }
    }
    g.finish();
}

/// A regular `k`-gon of radius `rad`, rotated by `phase`.
fn regular(k: usize, rad: f64, phase: f64) -> Arc<Shape> {
    let pts: Vec<[f64; 2]> = (0..k)
        .map(|j| {
            let t = phase + j as f64 * std::f64::consts::TAU / k as f64;
            [rad * t.cos(), rad * t.sin()]
        })
        .collect();
    Arc::new(Shape::from_vertices(&pts, "k-gon").unwrap())
}

/// 1,000 pairs of `k`-gons of radius 1–2 m whose centres are at most 5 m apart (about
/// half of them overlap), at world offsets near 10⁴ m.
fn pairs(k: usize, rng_seed: u64) -> Vec<(Region, Region)> {
    let mut r = StdRng::seed_from_u64(rng_seed);
    (0..1000)
        .map(|_| {
            let base = [
                1e4 + 100.0 * r.random::<f64>(),
                -1e4 + 100.0 * r.random::<f64>(),
            ];
            let a = regular(k, 1.0 + r.random::<f64>(), r.random::<f64>());
            let b = regular(k, 1.0 + r.random::<f64>(), r.random::<f64>());
            let t = r.random::<f64>() * std::f64::consts::TAU;
            let dist = 5.0 * r.random::<f64>();
            let ob = [base[0] + dist * t.cos(), base[1] + dist * t.sin()];
            (Region::new(a, base), Region::new(b, ob))
        })
        .collect()
}

fn narrow_phase(c: &mut Criterion) {
    let mut g = c.benchmark_group("narrow_phase_1000_pairs");
    for k in [8usize, 32, 128] {
        let ps = pairs(k, 3);
        for d_min in [0.0, 0.5] {
            g.bench_with_input(
                BenchmarkId::new(format!("exact_conflict/d_min={d_min}"), k),
                &ps,
                |b, ps| {
                    b.iter(|| {
                        ps.iter()
                            .filter(|(a, b)| conflict(black_box(a), black_box(b), d_min))
                            .count()
                    })
                },
            );
        }
        g.bench_with_input(BenchmarkId::new("parry2d_distance", k), &ps, |b, ps| {
            b.iter(|| {
                ps.iter()
                    .filter_map(|(a, b)| parry_distance(black_box(a), black_box(b)))
                    .filter(|d| *d <= 0.0)
                    .count()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, tm_step, narrow_phase);
criterion_main!(benches);
