//! The README's "Using the engine": the seed's grid generator, from the system to a
//! certified controller in one builder (`cargo run --release -p stmpc-engine --example design`).

use faer::Mat;
use stmpc_engine::design::Design;
use stmpc_engine::family::FamilySettings;
use stmpc_engine::{disturbance::Disturbance, seed::grid_continuous, LtiSystem};
use stmpc_geometry::{AxisBox, HPolytope};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // README: begin
    // the seed's grid generator (section 3.3), ZOH at T_s = 0.2 s (eq. (28))
    let (a_c, b_c) = grid_continuous();
    let x = HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0])?;
    let u = HPolytope::from_box(&[-6.0], &[6.0])?;
    let d = Disturbance::Box(AxisBox::symmetric(&[0.05, 0.06])?);
    // the system knows its sampling time, T_s = 0.2 s
    let sys = LtiSystem::from_continuous(&a_c, &b_c, 0.2, x, u, d)?;
    // checks (equilibrium, RCI on Ξ, T⁰ ⊆ Ξ, T⁰ ⊆ X, K·T⁰ ⊆ U), LQR, T⁰, family, controller
    let designed = Design::new(sys)
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .require(HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8])?)
        .family(FamilySettings::fixed(219))
        .build()?;
    // the online step: the set index l(t), the input, how it was obtained
    let decision = designed.controller.step(&[150.0, 0.0])?;
    // README: end
    println!(
        "N = {}, T⁰ with {} facets, margins {:?}; x = (150, 0) → l = {}, u = {:?}",
        designed.family.n,
        designed.terminal.facets,
        designed.report.checks,
        decision.index,
        decision.u
    );
    // `--repeat K`: the median time of K more builds of the same design (the Python
    // package's benchmark, benches/python/bench_stmpc.py, compares against it)
    let args: Vec<String> = std::env::args().collect();
    if let Some(k) = args
        .iter()
        .position(|a| a == "--repeat")
        .and_then(|i| args.get(i + 1))
        .and_then(|k| k.parse::<usize>().ok())
    {
        let mut times: Vec<f64> = (0..k.max(1))
            .map(|_| {
                let t = std::time::Instant::now();
                Design::new(designed.controller.system().clone())
                    .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
                    .require(HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8])?)
                    .family(FamilySettings::fixed(219))
                    .build()?;
                Ok(t.elapsed().as_secs_f64())
            })
            .collect::<Result<_, Box<dyn std::error::Error>>>()?;
        times.sort_by(f64::total_cmp);
        println!(
            "design median over {k} builds: {:.3} ms",
            1e3 * times[times.len() / 2]
        );
    }
    Ok(())
}
