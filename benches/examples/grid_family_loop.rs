//! The grid family (`family/grid_N219_planar`'s work) in a loop, for profilers:
//! `cargo run --release -p stmpc-benches --example grid_family_loop -- 2000 [reference]`
//! (`reference`: the planar path's reference kernel).

#![allow(missing_docs, clippy::unwrap_used)]

use stmpc_benches::thesis::*;
use stmpc_engine::family::FamilySettings;

fn main() {
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let p = prepared(&grid_system(0.1), &faer::Mat::identity(2, 2));
    let s = FamilySettings {
        planar_reference: std::env::args().nth(2).as_deref() == Some("reference"),
        ..FamilySettings::fixed(219)
    };
    let t = std::time::Instant::now();
    let mut sets = 0;
    for _ in 0..reps {
        sets += family(std::hint::black_box(&p), &s).sets.len();
    }
    let per = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{} sets per family, {:.3} ms per family",
        sets / reps.max(1),
        1e3 * per
    );
}
