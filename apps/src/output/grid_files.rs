//! Writes the single-generator study: `grid_timeseries.csv` (the showcase run of both
//! controllers), the figures `grid_doa.svg`, `grid_response.svg` and, with border
//! states, `grid_border.svg` and `grid_border_omega.svg` (each with its PNG), and
//! `grid_summary.json`.

use crate::output::plot::{self, Series};
use crate::studies::grid::Clock;
use anyhow::{Context, Result};
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use stmpc_engine::family::Family;
use stmpc_engine::simulate::Trajectory;
use stmpc_geometry::{HPolytope, Tolerance};

/// The legend entry of the competitor: the saturated PD law of the seed's reference
/// \[34\] (`u = sat(−α(δ − δ*) − βω)`, `study.competitor` = [α, β]).
pub const COMPETITOR_LABEL: &str = "[34] competitor";

/// The figures' state axes: δ in degrees (the scenario's X bounds δ by 200, x₀ = −50),
/// ω in rad/s (the seed's Ξ, |ω| ≤ 0.8, is "0.2 %" of ω_s = 377 rad/s, and B_c = 1/M with
/// M = 2H/ω_s is per rad/s); the seed's δ̇ = ω mixes the two (docs/seed.md,
/// inconsistencies).
const DELTA: &str = "δ [deg]";
/// See [`DELTA`].
const OMEGA: &str = "ω [rad/s]";

/// The 2-D polygon of a set, for the figures.
fn polygon(p: &HPolytope) -> Vec<[f64; 2]> {
    stmpc_geometry::planar::polygon_of(p, &Tolerance::DEFAULT)
        .map(|(poly, _)| poly.vertices().to_vec())
        .unwrap_or_default()
}

/// Writes the showcase run of ST-MPC (`tr`) and the competitor (`comp`) as
/// `out/grid_timeseries.csv`.
pub fn write_timeseries(
    out: &Path,
    clock: Clock,
    tr: &Trajectory,
    comp: &Trajectory,
) -> Result<()> {
    let csv = out.join("grid_timeseries.csv");
    write_csv(&csv, clock, tr, comp).with_context(|| format!("writing {}", csv.display()))
}

fn write_csv(path: &Path, clock: Clock, tr: &Trajectory, comp: &Trajectory) -> Result<()> {
    let mut csv = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        csv,
        "{},delta_stmpc,omega_stmpc,u_stmpc,l_stmpc,delta_competitor,omega_competitor,u_competitor",
        clock.column()
    )?;
    for (k, (x, c)) in tr.x.iter().zip(&comp.x).enumerate() {
        let su = tr.u.get(k).map_or(String::new(), |u| format!("{}", u[0]));
        let sl = tr.index.get(k).map_or(String::new(), |l| format!("{l}"));
        let cu = comp.u.get(k).map_or(String::new(), |u| format!("{}", u[0]));
        writeln!(
            csv,
            "{},{},{},{su},{sl},{},{},{cu}",
            clock.at(k),
            x[0],
            x[1],
            c[0],
            c[1]
        )?;
    }
    csv.flush()?;
    Ok(())
}

/// The series of the border figures, one run from each border state.
#[derive(Default)]
pub struct BorderFigures {
    paths: Vec<Series>,
    omega: Vec<(Series, Series)>,
}

impl BorderFigures {
    /// Adds border run `j` from `x0`: ST-MPC's path (`a`) and both controllers' ω.
    pub fn push(&mut self, j: usize, x0: &[f64], a: &Trajectory, b: &Trajectory, clock: Clock) {
        self.paths.push(Series::new(
            format!("x₀ = [{:.0}, {:.1}]", x0[0], x0[1]),
            a.x.iter().map(|x| (x[0], x[1])).collect(),
        ));
        let horizon = clock.shown_border();
        self.omega.push((
            Series::new(
                format!("ST-MPC {j}"),
                a.x.iter()
                    .take(horizon)
                    .enumerate()
                    .map(|(k, x)| (clock.at(k), x[1]))
                    .collect(),
            ),
            Series::new(
                format!("{COMPETITOR_LABEL} {j}"),
                b.x.iter()
                    .take(horizon)
                    .enumerate()
                    .map(|(k, x)| (clock.at(k), x[1]))
                    .collect(),
            ),
        ));
    }
}

/// What the study's figures show.
pub struct Figures<'a> {
    /// The family.
    pub fam: &'a Family,
    /// The showcase run's initial state.
    pub x0: &'a [f64],
    /// The showcase run under ST-MPC.
    pub tr: &'a Trajectory,
    /// The showcase run under the competitor.
    pub comp: &'a Trajectory,
    /// The study's clock.
    pub clock: Clock,
    /// Whether the titles carry the seed's figure numbers.
    pub seed_scenario: bool,
    /// The runs from the border states.
    pub border: BorderFigures,
}

/// Writes the figures into `out`.
pub fn write_figures(out: &Path, f: Figures<'_>) -> Result<()> {
    let Figures {
        fam,
        x0,
        tr,
        comp,
        clock,
        seed_scenario,
        border,
    } = f;
    // the seed's figure number after a title, for the seed scenario only
    let fig = |n: &str| {
        if seed_scenario {
            format!(" (Fig. {n})")
        } else {
            String::new()
        }
    };
    let step = (fam.n() / 12).max(1);
    let mut sets: Vec<Vec<[f64; 2]>> = (0..=fam.n())
        .filter(|l| l % step == 0 || *l == fam.n())
        .map(|l| polygon(&fam.sets[l]))
        .collect();
    sets.reverse();
    let showcase = vec![
        Series::new("ST-MPC", tr.x.iter().map(|x| (x[0], x[1])).collect()),
        Series::new(
            COMPETITOR_LABEL,
            comp.x.iter().map(|x| (x[0], x[1])).collect(),
        ),
    ];
    let t0 = polygon(&fam.sets[0]);
    plot::sets_and_paths_over(
        &out.join("grid_doa.svg"),
        &format!(
            "DoA: T⁰ … T^{} (every {step}th set) and trajectories from x₀{}",
            fam.n(),
            fig("3.2.1")
        ),
        (DELTA, OMEGA),
        &sets,
        &showcase,
        &[("x₀".to_string(), [x0[0], x0[1]])],
        ("T⁰ (terminal set)", &t0),
    )?;
    let shown = clock.shown();
    let time = |tr: &Trajectory, c: usize| -> Vec<(f64, f64)> {
        tr.x.iter()
            .take(shown)
            .enumerate()
            .map(|(k, x)| (clock.at(k), x[c]))
            .collect()
    };
    let input = |tr: &Trajectory| -> Vec<(f64, f64)> {
        tr.u.iter()
            .take(shown)
            .enumerate()
            .map(|(k, u)| (clock.at(k), u[0]))
            .collect()
    };
    plot::panels(
        &out.join("grid_response.svg"),
        clock.axis(),
        &[
            (
                format!("rotor angle δ(t){}", fig("3.3.1")),
                DELTA.into(),
                vec![
                    Series::new("ST-MPC", time(tr, 0)),
                    Series::new(COMPETITOR_LABEL, time(comp, 0)),
                ],
            ),
            (
                "speed ω(t)".into(),
                OMEGA.into(),
                vec![
                    Series::new("ST-MPC", time(tr, 1)),
                    Series::new(COMPETITOR_LABEL, time(comp, 1)),
                ],
            ),
            (
                format!("control u_c(t){}", fig("3.3.2")),
                "u_c [p.u.]".into(),
                vec![
                    Series::new("ST-MPC", input(tr)),
                    Series::new(COMPETITOR_LABEL, input(comp)),
                ],
            ),
        ],
    )?;
    if !border.paths.is_empty() {
        let top = &fam.sets[fam.n()];
        plot::sets_and_paths(
            &out.join("grid_border.svg"),
            &format!(
                "{} initial states on the DoA border, ST-MPC{}",
                border.paths.len(),
                fig("3.3.3")
            ),
            (DELTA, OMEGA),
            &[polygon(top), polygon(&fam.sets[0])],
            &border.paths,
            &[],
        )?;
        let (a, b): (Vec<Series>, Vec<Series>) = border.omega.into_iter().unzip();
        plot::panels(
            &out.join("grid_border_omega.svg"),
            clock.axis(),
            &[
                (format!("ω(t), ST-MPC{}", fig("3.3.4")), OMEGA.into(), a),
                (format!("ω(t), {COMPETITOR_LABEL}"), OMEGA.into(), b),
            ],
        )?;
    }
    Ok(())
}

/// Writes the study's summary as `out/grid_summary.json`.
pub fn write_summary(out: &Path, summary: &impl Serialize) -> Result<()> {
    let path = out.join("grid_summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(summary)?)
        .with_context(|| format!("writing {}", path.display()))
}
