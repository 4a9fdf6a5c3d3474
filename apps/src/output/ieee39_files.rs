//! Writes the 10-generator study: per case `ieee39_<case>_timeseries.csv` (ω and u of
//! every unit under each law) and `ieee39_<case>_omega.svg` (with its PNG: ω of every
//! unit, one panel per law, each beside its first 3 s), and `ieee39_summary.json`.

use crate::output::names;
use crate::output::plot::{self, Series};
use anyhow::{Context, Result};
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use stmpc_engine::plant::Run;
use stmpc_plants::Network;

/// The laws' names in the CSV's column headers, in the order of the runs.
const COLUMNS: [&str; 3] = ["stmpc", "competitor", "none"];

/// Writes one case's CSV and figure into `out`: `runs` are `(law, run)` of the three
/// laws (ST-MPC, competitor, none), sampled every `ts` seconds.
pub fn write_case<R>(
    out: &Path,
    net: &Network,
    ts: f64,
    case: &str,
    runs: &[(&str, &Run<R>)],
) -> Result<()> {
    let n = net.n();
    let file = names::file_component(case);
    let path = out.join(format!("ieee39_{file}_timeseries.csv"));
    write_csv(&path, net, ts, runs).with_context(|| format!("writing {}", path.display()))?;
    let shown = names::terminal(case);
    let panels: Vec<(String, String, Vec<Series>)> = runs
        .iter()
        .map(|(name, run)| {
            (
                format!("ω_i(t), {name} — case {shown}"),
                "ω [rad/s]".to_string(),
                (0..n)
                    .map(|i| {
                        Series::new(
                            format!("bus {}", net.gen_bus[i]),
                            run.x
                                .iter()
                                .enumerate()
                                .map(|(k, x)| (k as f64 * ts, x[n + i]))
                                .collect(),
                        )
                    })
                    .collect(),
            )
        })
        .collect();
    plot::panels_zoomed(
        &out.join(format!("ieee39_{file}_omega.svg")),
        "t [s]",
        &panels,
        3.0,
    )
}

fn write_csv<R>(path: &Path, net: &Network, ts: f64, runs: &[(&str, &Run<R>)]) -> Result<()> {
    let n = net.n();
    let mut csv = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(csv, "t")?;
    for name in COLUMNS.iter().take(runs.len()) {
        for b in &net.gen_bus {
            write!(csv, ",omega_{b}_{name}")?;
        }
        for b in &net.gen_bus {
            write!(csv, ",u_{b}_{name}")?;
        }
    }
    writeln!(csv)?;
    let steps = runs.first().map_or(0, |(_, r)| r.x.len());
    for k in 0..steps {
        write!(csv, "{}", k as f64 * ts)?;
        for (_, run) in runs {
            for i in 0..n {
                write!(csv, ",{}", run.x[k][n + i])?;
            }
            for i in 0..n {
                match run.u.get(k) {
                    Some(u) => write!(csv, ",{}", u[i])?,
                    None => write!(csv, ",")?,
                }
            }
        }
        writeln!(csv)?;
    }
    csv.flush()?;
    Ok(())
}

/// Writes the study's summary as `out/ieee39_summary.json`.
pub fn write_summary(out: &Path, summary: &impl Serialize) -> Result<()> {
    let path = out.join("ieee39_summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(summary)?)
        .with_context(|| format!("writing {}", path.display()))
}
