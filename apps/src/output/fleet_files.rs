//! Writes the fleet study: `fleet_timeseries.csv`, `fleet_summary.json` and the figures
//! of section 4.4 (trajectories, conflict snapshot, membership indices).

use crate::output::plot::{self, Series};
use crate::studies::traffic::FleetRun;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;

/// The largest fleet whose figures are drawn (a larger one gets the CSV and the JSON only).
pub const FIGURE_MAX_VEHICLES: usize = 50;

/// Writes everything into `out`; `ts` is the sampling time.
pub fn write(run: &FleetRun, out: &Path, ts: f64) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let ids: Vec<String> = run
        .summary
        .vehicles
        .iter()
        .map(|v| format!("UV{}", v.id))
        .collect();
    let path = out.join("fleet_timeseries.csv");
    write_csv(run, &path, &ids, ts).with_context(|| format!("writing {}", path.display()))?;
    let path = out.join("fleet_summary.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&serde_json::json!({
            "summary": run.summary, "snapshot": run.snapshot,
        }))?,
    )
    .with_context(|| format!("writing {}", path.display()))?;
    if ids.len() > FIGURE_MAX_VEHICLES {
        return Ok(());
    }
    figures(run, out, &ids, ts)
}

/// ` (Fig. n)` for the thesis scenario, else nothing.
fn fig(run: &FleetRun, n: &str) -> String {
    if run.summary.thesis_scenario {
        format!(" (Fig. {n})")
    } else {
        String::new()
    }
}

/// Each vehicle's class `(index, name)`, classes numbered in order of first appearance.
fn classes(run: &FleetRun) -> Vec<(usize, String)> {
    let mut names: Vec<String> = Vec::new();
    run.summary
        .vehicles
        .iter()
        .map(|v| {
            let c = names.iter().position(|n| *n == v.class).unwrap_or_else(|| {
                names.push(v.class.clone());
                names.len() - 1
            });
            (c, v.class.clone())
        })
        .collect()
}

/// A vehicle's series: its own colour and legend entry in a small fleet, its class's in
/// a large one ([`plot::MAX_LEGEND`]).
fn vehicle_series(
    id: &str,
    class: &(usize, String),
    large: bool,
    points: Vec<(f64, f64)>,
) -> Series {
    let s = Series::new(id, points);
    if large {
        s.in_class(class.0, format!("class {}", class.1))
    } else {
        s
    }
}

fn write_csv(run: &FleetRun, path: &Path, ids: &[String], ts: f64) -> Result<()> {
    let mut csv = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(csv, "t")?;
    for id in ids {
        write!(csv, ",{id}_x,{id}_y,{id}_l,{id}_stopped")?;
    }
    writeln!(csv)?;
    for (t, p) in run.positions.iter().enumerate() {
        write!(csv, "{}", t as f64 * ts)?;
        for (k, q) in p.iter().enumerate() {
            write!(
                csv,
                ",{},{},{},{}",
                q[0],
                q[1],
                run.index[t][k],
                u8::from(run.stopped[t][k])
            )?;
        }
        writeln!(csv)?;
    }
    csv.flush()?;
    Ok(())
}

/// Figs. 4.4.1–4.4.3.
fn figures(run: &FleetRun, out: &Path, ids: &[String], ts: f64) -> Result<()> {
    // Fig. 4.4.1: trajectories and the waypoints they reached
    let class = classes(run);
    let large = ids.len() > plot::MAX_LEGEND;
    let mut paths: Vec<Series> = Vec::new();
    for (k, id) in ids.iter().enumerate() {
        paths.push(vehicle_series(
            id,
            &class[k],
            large,
            run.positions.iter().map(|p| (p[k][0], p[k][1])).collect(),
        ));
    }
    let marks: Vec<(String, [f64; 2])> = ids
        .iter()
        .zip(run.positions[0].iter())
        .map(|(id, p)| (id.clone(), *p))
        .collect();
    plot::sets_and_paths(
        &out.join("fleet_trajectories.svg"),
        &format!(
            "vehicle trajectories, t ∈ [0, {:.0}] s{}",
            (run.positions.len() - 1) as f64 * ts,
            fig(run, "4.4.1")
        ),
        ("x [m]", "y [m]"),
        &[],
        &paths,
        &marks,
    )?;
    // Fig. 4.4.3: l_i(t), first 25 s
    let horizon = ((25.0 / ts) as usize).min(run.index.len());
    let series: Vec<Series> = ids
        .iter()
        .enumerate()
        .map(|(k, id)| {
            vehicle_series(
                id,
                &class[k],
                large,
                (0..horizon)
                    .flat_map(|t| {
                        let l = run.index[t][k] as f64;
                        [(t as f64 * ts, l), ((t + 1) as f64 * ts, l)]
                    })
                    .collect(),
            )
        })
        .collect();
    plot::lines(
        &out.join("fleet_index.svg"),
        &format!(
            "set-membership indices l_i(t){}; flat at 0 = stopped",
            fig(run, "4.4.3")
        ),
        "t [s]",
        "set index l_i(t)",
        &series,
    )?;
    // Fig. 4.4.2: the first conflict
    if let Some(s) = &run.snapshot {
        let colors: Vec<usize> = (0..ids.len().max(s.regions.len()))
            .map(|k| match class.get(k) {
                Some(c) if large => c.0,
                _ => k,
            })
            .collect();
        plot::conflict(
            &out.join("fleet_conflict.svg"),
            &format!(
                "potential collisions at t = {:.1} s{}: requested regions of the \
                 requesters, current regions of the others",
                s.step as f64 * ts,
                fig(run, "4.4.2")
            ),
            &s.regions,
            &s.positions,
            ids,
            &colors,
            &s.edges,
            &s.stopped,
        )?;
    }
    Ok(())
}
