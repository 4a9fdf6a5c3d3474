//! Designs each coupled benchmark system (LQR with `Q = I`, `R = I`, the automatic
//! terminal set) and times its family on the Minkowski path and, where it finishes
//! within the same number of steps, on the lifted path:
//! `cargo run --release -p stmpc-plants --example nd_families [NAME] [--no-lifted]`.

use std::time::Instant;
use stmpc_engine::design::{Design, TerminalSpec};
use stmpc_engine::family::{FamilyProgress, FamilySettings, PreMethod};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let only: Option<String> = std::env::args().nth(1);
    let methods: &[PreMethod] = if std::env::args().any(|a| a == "--no-lifted") {
        &[PreMethod::Minkowski]
    } else {
        &[PreMethod::Minkowski, PreMethod::Lifted]
    };
    for b in stmpc_plants::benchmarks::named()? {
        if only.as_deref().is_some_and(|o| o != b.name) {
            continue;
        }
        let (n, m) = (b.sys.n(), b.sys.m());
        let t = Instant::now();
        let d = Design::new(b.sys.clone())
            .lqr(faer::Mat::identity(n, n), faer::Mat::identity(m, m))
            .terminal(TerminalSpec::auto())
            .prepare()?;
        println!(
            "{}: n = {n}, m = {m}, T⁰ {:?} with {} facets in {:.2} s",
            b.name,
            d.terminal.method,
            d.terminal.facets,
            t.elapsed().as_secs_f64()
        );
        for &method in methods {
            let settings = FamilySettings {
                method,
                facet_cap: b.facet_cap,
                ..FamilySettings::fixed(b.sets)
            };
            let t = Instant::now();
            let mut last = Instant::now();
            let fam = d
                .with_family(settings)
                .compute_family_with(&mut |_: &FamilyProgress<'_>| {
                    let slow = last.elapsed().as_secs_f64() > 20.0;
                    last = Instant::now();
                    !slow
                })?;
            let facets: Vec<usize> = fam.sets.iter().map(|s| s.n_rows()).collect();
            println!(
                "  {method:?}: N = {} in {:.3} s, status {:?}, facets {:?}",
                fam.n(),
                t.elapsed().as_secs_f64(),
                fam.status,
                facets
            );
        }
    }
    Ok(())
}
