//! The waiting figure: for each run (a rule on a fleet), the fraction of its vehicles
//! whose longest wait reached `w` steps, against `w` (a survival curve on a logarithmic
//! fraction, ending one step after its longest wait at a floor below every fleet's
//! `1/S`: no vehicle waited longer), with the 50-step line, and beside it the same for
//! `w ≤ 60`.

use crate::output::plot::{self, Series};
use crate::studies::traffic::FleetSummary;
use crate::studies::waiting::LONG_WAIT_STEPS;
use anyhow::Result;
use std::path::Path;

/// The curve of one run: `(w, fraction of the vehicles with longest wait ≥ w)` for
/// `w = 0 … max`, then `(max + 1, floor)`.
pub fn survival(longest: &[u64], floor: f64) -> Vec<(f64, f64)> {
    let n = longest.len().max(1) as f64;
    let max = longest.iter().copied().max().unwrap_or(0);
    let mut curve: Vec<(f64, f64)> = (0..=max)
        .map(|w| {
            let at_least = longest.iter().filter(|&&l| l >= w).count();
            (w as f64, at_least as f64 / n)
        })
        .collect();
    curve.push(((max + 1) as f64, floor));
    curve
}

/// The figure of named runs `(label, longest wait per vehicle)` (SVG at `path`, PNG
/// beside it).
pub fn write_series(path: &Path, title: &str, runs: &[(String, Vec<u64>)]) -> Result<()> {
    let floor = 0.5
        * runs
            .iter()
            .map(|(_, l)| 1.0 / l.len().max(1) as f64)
            .fold(1.0, f64::min);
    let mut series: Vec<Series> = runs
        .iter()
        .map(|(name, longest)| Series::new(name.clone(), survival(longest, floor)))
        .collect();
    let t = LONG_WAIT_STEPS as f64;
    series.push(Series::new(
        format!("{LONG_WAIT_STEPS} steps"),
        vec![(t, floor), (t, 1.0)],
    ));
    plot::lines_log_zoomed(
        path,
        title,
        ("longest wait w [steps]", "fraction of vehicles waiting ≥ w"),
        &series,
        60.0,
    )
}

/// The figure of fleet runs, one curve per run labelled by its rule.
pub fn write(path: &Path, title: &str, runs: &[&FleetSummary]) -> Result<()> {
    let named: Vec<(String, Vec<u64>)> = runs
        .iter()
        .map(|r| {
            (
                format!("rule {}", r.waiting.tm_rule.name()),
                r.vehicles.iter().map(|v| v.longest_wait).collect(),
            )
        })
        .collect();
    write_series(path, title, &named)
}
