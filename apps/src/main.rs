//! `stmpc`: the command line of the stmpc engine.

mod design;
mod grid;
mod scenario;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use stmpc_engine::certify::certify;
use stmpc_engine::stored::StoredController;
use stmpc_geometry::Tolerance;

/// Set-theoretic robust MPC: families of robust one-step controllable sets, certified.
#[derive(Parser)]
#[command(name = "stmpc", version, about)]
struct Cli {
    /// No progress bars.
    #[arg(long, global = true)]
    quiet: bool,
    /// Print a machine-readable JSON summary instead of text.
    #[arg(long, global = true)]
    json: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// The seed's single-generator study (section 3.3).
    ///
    /// Example: `stmpc grid --out out/grid` (default scenario: the seed's bounds × 0.1),
    /// `stmpc grid --scenario apps/scenarios/grid_seed_literal.toml` (refused: no
    /// invariant set exists).
    Grid {
        /// Scenario file (default: apps/scenarios/grid.toml, built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "out/grid")]
        out: PathBuf,
    },
    /// Compute a family for a scenario file, optionally certify it, export JSON.
    ///
    /// Example: `stmpc family --system apps/scenarios/grid.toml --certify --out out/fam`.
    Family {
        /// Scenario file.
        #[arg(long)]
        system: PathBuf,
        /// Re-verify the family independently (nesting, Pre vertex by vertex, T⁰).
        #[arg(long)]
        certify: bool,
        /// Output directory (family.json).
        #[arg(long, default_value = "out/family")]
        out: PathBuf,
    },
}

const GRID_DEFAULT: &str = include_str!("../scenarios/grid.toml");

fn bar(quiet: bool, len: usize) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len as u64);
    b.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} sets")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.set_message("family");
    b
}

fn load(path: Option<&PathBuf>) -> Result<scenario::Scenario> {
    let text = match path {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?
        }
        None => GRID_DEFAULT.to_string(),
    };
    Ok(scenario::Scenario::from_toml(&text)?)
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match &cli.cmd {
        Cmd::Grid { scenario, out } => {
            let s = load(scenario.as_ref())?;
            let pb = bar(cli.quiet || cli.json, s.family.max_sets);
            let summary = grid::run(&s, out, &mut |l, _| pb.set_position(l as u64))?;
            pb.finish_and_clear();
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                let f = |t: Option<f64>| t.map_or("never".to_string(), |v| format!("{v:.1} s"));
                println!("scenario {}", summary.scenario);
                println!(
                    "T⁰: α = {:.4}, s = {}, ε = {:.4}, {} facets",
                    summary.alpha, summary.s, summary.epsilon, summary.terminal_facets
                );
                println!(
                    "family: N = {} ({}) in {:.2} ms",
                    summary.n_sets,
                    summary.status,
                    1e3 * summary.family_seconds
                );
                println!(
                    "x₀ ∈ T^{}   (seed: T⁹²)",
                    summary
                        .x0_index
                        .map_or("— (outside the DoA)".into(), |l| l.to_string())
                );
                println!("time to transient stability: ST-MPC {}, competitor {}   (seed: 6.3 s vs 12.8 s)", f(summary.t_s_stmpc), f(summary.t_s_competitor));
                println!("bound N·T_s = {:.1} s   (seed: 43.8 s)", summary.t_s_bound);
                println!(
                    "wrote {}/grid_timeseries.csv and grid_summary.json",
                    out.display()
                );
            }
        }
        Cmd::Family {
            system,
            certify: cert,
            out,
        } => {
            let s = load(Some(system))?;
            let pb = bar(cli.quiet || cli.json, s.family.max_sets);
            let d = design::design(&s, &mut |l, _| pb.set_position(l as u64))?;
            pb.finish_and_clear();
            let fam = d.ctrl.family();
            std::fs::create_dir_all(out)?;
            let stored = StoredController::from_controller(
                &d.ctrl,
                d.t0.method.clone(),
                stmpc_engine::controller::Cost {
                    convergence: s.cost.convergence,
                    effort: s.cost.effort,
                },
            );
            std::fs::write(out.join("family.json"), stored.to_json_string()?)?;
            let certificate = if *cert {
                let (x_eq, u_eq) = d.ctrl.equilibrium();
                Some(certify(
                    &d.sys,
                    fam,
                    d.ctrl.gain(),
                    x_eq,
                    u_eq,
                    &Tolerance::DEFAULT,
                )?)
            } else {
                None
            };
            let summary = serde_json::json!({
                "scenario": s.name, "n_sets": fam.n(), "status": fam.status, "nested": fam.nested,
                "terminal": d.t0.method, "family_seconds": d.family_seconds, "certificate": certificate,
                "file": out.join("family.json"),
            });
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                println!(
                    "{}: N = {} ({:?}), nested: {}, {:.2} ms",
                    s.name,
                    fam.n(),
                    fam.status,
                    fam.nested,
                    1e3 * d.family_seconds
                );
                if let Some(c) = &certificate {
                    println!("certified: {} (nesting margin {:.2e}, Pre margin {:.2e}, invariance margin {:.2e}, {} vertices)", c.certified, c.nesting_margin, c.pre_margin, c.invariance_margin, c.vertices_checked);
                }
                println!("wrote {}", out.join("family.json").display());
            }
            if certificate.as_ref().is_some_and(|c| !c.certified) {
                anyhow::bail!(
                    "certification failed at set {:?}",
                    certificate.and_then(|c| c.first_failure)
                );
            }
        }
    }
    Ok(())
}
