//! The two readings of the competitor [34] on the thesis's grid generator, held against
//! the thesis's numbers (section 3.3): 12.8 s from x₀ = [−50, 15] and a worst t_s of 51.5 s
//! over the 500 runs of Table 3.3.1.
//!
//! Tolerance: the default reading (δ in radians) must land within 30 % of both (it gives
//! 9.8 s and 62.4 s; the model differs from the thesis's in the disturbance bound, × 0.1,
//! and the thesis's competitor runs on its nonlinear machine). The literal reading must
//! miss the thesis's 12.8 s by more than a factor of 5 (it gives 115.2 s), so the test
//! fails if the two readings stop being told apart.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use stmpc_apps::scenario::single::{CompetitorReading, Scenario};
use stmpc_apps::studies::grid;

fn run(reading: CompetitorReading) -> grid::GridSummary {
    let mut s = Scenario::from_toml(stmpc_apps::scenario::GRID_DEFAULT).unwrap();
    s.study.as_mut().unwrap().competitor_reading = reading;
    let out = std::env::temp_dir().join(format!("stmpc-competitor-{reading:?}"));
    std::fs::create_dir_all(&out).unwrap();
    grid::run(&s, &out, false, &|_, _, _| {}).unwrap()
}

fn within(value: f64, seed: f64, rel: f64) -> bool {
    (value - seed).abs() <= rel * seed
}

#[test]
fn the_default_reading_is_delta_in_radians() {
    let s = Scenario::from_toml(stmpc_apps::scenario::GRID_DEFAULT).unwrap();
    let study = s.study.unwrap();
    assert_eq!(study.competitor_reading, CompetitorReading::DeltaInRadians);
    let [a, b] = study.competitor_gains();
    assert!((a - 2.5 * std::f64::consts::PI / 180.0).abs() < 1e-15 && b == 0.8);
}

#[test]
fn delta_in_radians_reproduces_the_seeds_settling_times_within_30_percent() {
    let r = run(CompetitorReading::DeltaInRadians);
    let from_x0 = r.t_s_competitor.expect("the competitor settles from x₀");
    assert!(
        within(from_x0, 12.8, 0.3),
        "t_s from x₀ = {from_x0} s (seed 12.8 s)"
    );
    let worst = serde_json::to_value(r.table.expect("Table 3.3.1")).unwrap();
    let worst_ts = worst["competitor"]["t_s"]
        .as_f64()
        .or_else(|| worst["competitor"][0].as_f64())
        .unwrap();
    assert!(
        within(worst_ts, 51.5, 0.3),
        "worst t_s = {worst_ts} s (seed 51.5 s)"
    );
    let never = worst["competitor_never"].as_u64().unwrap();
    assert_eq!(never, 0, "every run settles");
}

#[test]
fn the_literal_reading_is_far_from_the_seed() {
    let r = run(CompetitorReading::Literal);
    let from_x0 = r.t_s_competitor.unwrap_or(f64::INFINITY);
    assert!(
        from_x0 > 5.0 * 12.8,
        "t_s from x₀ = {from_x0} s (seed 12.8 s)"
    );
}
