//! `stmpc`: the command line of the stmpc engine.

mod checkpoint;
mod design;
mod family_cmd;
mod fleet;
mod fleet_out;
mod fleet_scenario;
mod grid;
mod ieee39;
mod network;
mod plot;
mod random_fleet;
mod report;
mod scale;
mod scenario;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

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
    /// Examples: `stmpc grid --out out/grid` (default scenario: the seed's bounds × 0.1),
    /// `stmpc grid --scenario apps/scenarios/grid_seed_literal.toml` (refused: no
    /// invariant set exists), `stmpc grid --network ieee39 --out out/ieee39`.
    Grid {
        /// Scenario file (default: apps/scenarios/grid.toml, or ieee39.toml with
        /// `--network ieee39`; both built in).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// `ieee39`: the 10-generator New England study instead of the single generator.
        #[arg(long, value_parser = ["ieee39"])]
        network: Option<String>,
        /// Network data (default: apps/data/ieee39.json, built in).
        #[arg(long, requires = "network")]
        data: Option<PathBuf>,
        /// Re-check every on-line decision (x⁺ ∈ T̃ˡ⁻¹ independently, u ∈ U); a failed
        /// check stops the study with the offending state (single generator).
        #[arg(long, conflicts_with = "network")]
        paranoid: bool,
        /// Output directory.
        #[arg(long, default_value = "out/grid")]
        out: PathBuf,
    },
    /// Both seed studies with their default scenarios, figures and tables: the grid
    /// (single generator into OUT/grid, the 10-generator system into OUT/ieee39) and the
    /// fleet (OUT/fleet).
    ///
    /// Example: `stmpc seed --out out`.
    Seed {
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// The seed's fleet study (section 4.4), a fleet scenario file, or a random fleet.
    ///
    /// Examples: `stmpc fleet --out out/fleet` (the seed's five vehicles),
    /// `stmpc fleet --scenario apps/scenarios/fleet_seed_delta.toml` (refused: the
    /// waypoints step farther than the printed δ), `stmpc fleet --random 200 --classes 10`.
    Fleet {
        /// Fleet scenario file (default: apps/scenarios/fleet.toml, built in).
        #[arg(long, conflicts_with = "random")]
        scenario: Option<PathBuf>,
        /// A random fleet of this many vehicles instead (random waypoint walks).
        #[arg(long)]
        random: Option<usize>,
        /// Classes of the random fleet.
        #[arg(long, default_value_t = 5)]
        classes: usize,
        /// Seed of the random fleet.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Steps to simulate (default: the scenario's).
        #[arg(long)]
        steps: Option<usize>,
        /// Output directory.
        #[arg(long, default_value = "out/fleet")]
        out: PathBuf,
    },
    /// Scaling studies: CSV and SVG per study into `--out` (see BENCHMARKS.md).
    ///
    /// Examples: `stmpc scale families`, `stmpc scale online --steps 1000000`,
    /// `stmpc scale all --out out/scale`.
    Scale {
        /// Which study.
        #[arg(value_enum)]
        study: ScaleStudy,
        /// Output directory.
        #[arg(long, default_value = "out/scale")]
        out: PathBuf,
        /// Repetitions per timed point (families, fleet-precompute).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Widen the grid generator's X by this factor (families).
        #[arg(long, default_value_t = 1.0)]
        x_scale: f64,
        /// Timed decisions (online) or simulated steps (tm).
        #[arg(long)]
        steps: Option<usize>,
        /// Budget per Pre step, seconds (dimension).
        #[arg(long, default_value_t = 2.0)]
        budget: f64,
    },
    /// Compute a family for a scenario file, optionally certify it, export JSON and SVG.
    ///
    /// Every set is appended to `OUT/family.partial.jsonl` as soon as it is computed, so
    /// a killed run loses nothing already computed; `family.json` is written atomically
    /// at the end, also when the recursion stops early (its status says why).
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
    /// Re-verify a stored family independently: nesting, the Pre property vertex by
    /// vertex (LPs), robust targets, Tˡ ⊆ X, T⁰ invariance.
    ///
    /// Example: `stmpc certify out/fam/family.json --sweep` (also reports how far the
    /// tolerance policy can be tightened before certification fails).
    Certify {
        /// A `family.json` written by `stmpc family`.
        file: PathBuf,
        /// Also certify at eps × 10^k, k = −6 … 2.
        #[arg(long)]
        sweep: bool,
    },
}

/// The scaling studies.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ScaleStudy {
    /// Grid family against N.
    Families,
    /// Pre step against n and m.
    Dimension,
    /// 1,000 vehicles of 50 classes on 1 and 2 threads.
    FleetPrecompute,
    /// TM step against S.
    Tm,
    /// Online latency histograms.
    Online,
    /// All of them.
    All,
}

/// Clears the bar, then prints the summary as JSON (`--json`) or as the text report.
fn emit<T: serde::Serialize>(
    cli: &Cli,
    pb: &ProgressBar,
    summary: &T,
    text: impl FnOnce(),
) -> Result<()> {
    pb.finish_and_clear();
    if cli.json {
        println!("{}", serde_json::to_string_pretty(summary)?);
    } else {
        text();
    }
    Ok(())
}

/// Moves a progress bar through named stages (`family`, `Monte Carlo`, …).
fn staged(pb: &ProgressBar, what: &str, k: usize, total: usize) {
    if pb.message() != what {
        pb.set_message(what.to_string());
        pb.set_length(total as u64);
    }
    pb.set_position(k as u64);
}

const GRID_DEFAULT: &str = include_str!("../scenarios/grid.toml");
const IEEE39_DEFAULT: &str = include_str!("../scenarios/ieee39.toml");
const IEEE39_DATA: &str = include_str!("../data/ieee39.json");
const FLEET_DEFAULT: &str = include_str!("../scenarios/fleet.toml");

fn bar(quiet: bool, len: usize) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len as u64);
    b.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len}")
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

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // the whole context chain, no backtrace: the messages name the field
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match &cli.cmd {
        Cmd::Seed { out } => {
            grid_cmd(&cli, None, &out.join("grid"), false)?;
            ieee39_cmd(&cli, None, None, &out.join("ieee39"))?;
            fleet_cmd(&cli, None, None, 5, 1, None, &out.join("fleet"))?;
        }
        Cmd::Grid {
            scenario,
            network: Some(_),
            data,
            out,
            ..
        } => {
            ieee39_cmd(&cli, scenario.as_ref(), data.as_ref(), out)?;
        }
        Cmd::Grid {
            scenario,
            network: None,
            out,
            paranoid,
            ..
        } => {
            grid_cmd(&cli, scenario.as_ref(), out, *paranoid)?;
        }
        Cmd::Fleet {
            scenario,
            random,
            classes,
            seed,
            steps,
            out,
        } => {
            fleet_cmd(
                &cli,
                scenario.as_ref(),
                *random,
                *classes,
                *seed,
                *steps,
                out,
            )?;
        }
        Cmd::Scale {
            study,
            out,
            reps,
            x_scale,
            steps,
            budget,
        } => {
            anyhow::ensure!(
                x_scale.is_finite() && *x_scale >= 1.0,
                "--x-scale must be ≥ 1"
            );
            anyhow::ensure!(budget.is_finite() && *budget > 0.0, "--budget must be > 0");
            std::fs::create_dir_all(out)?;
            let all = *study == ScaleStudy::All;
            let mut summary = serde_json::Map::new();
            let say = |t: String| {
                if !cli.json {
                    println!("{t}");
                }
            };
            if all || *study == ScaleStudy::Families {
                let p = scale::families(out, *x_scale, *reps)?;
                for q in &p {
                    say(format!(
                        "families: N = {:>4} (asked {:>4}): median {:>8.2} ms [{:.2}, {:.2}], {} facets, {} bytes",
                        q.n, q.n_target, q.median_ms, q.range_ms[0], q.range_ms[1], q.facets, q.bytes
                    ));
                }
                summary.insert("families".into(), serde_json::to_value(p)?);
            }
            if all || *study == ScaleStudy::Dimension {
                let p = scale::dimension(out, *budget, 8, 1)?;
                for q in &p {
                    say(format!(
                        "dimension: {:<6} n = {} m = {}: median {:>9.3} ms/step over {} steps, {} facets ({})",
                        q.kind, q.n, q.m, q.median_step_ms, q.steps, q.facets, q.stopped
                    ));
                }
                summary.insert("dimension".into(), serde_json::to_value(p)?);
            }
            if all || *study == ScaleStudy::FleetPrecompute {
                let p = scale::fleet_precompute(out, 1000, 50, *reps)?;
                say(format!(
                    "fleet-precompute: {} vehicles, {} classes (cache hit rate {:.0} %): 1 thread {:.3} s [{:.3}, {:.3}], 2 threads {:.3} s [{:.3}, {:.3}], speedup {:.2}×",
                    p.vehicles, p.classes, 100.0 * p.cache_hit_rate, p.seconds[0], p.ranges[0][0], p.ranges[0][1],
                    p.seconds[1], p.ranges[1][0], p.ranges[1][1], p.speedup
                ));
                summary.insert("fleet_precompute".into(), serde_json::to_value(p)?);
            }
            if all || *study == ScaleStudy::Tm {
                let p = scale::tm(out, &[10, 100, 1000, 10000], steps.unwrap_or(20))?;
                for q in &p {
                    say(format!(
                        "tm: S = {:>5}: median {:>8.3} ms (max {:.3}), {} narrow tests, {} requesters (seed's LP count {})",
                        q.vehicles, q.step_ms[0], q.step_ms[1], q.narrow_tests, q.requesters, q.seed_lp_count
                    ));
                }
                summary.insert("tm".into(), serde_json::to_value(p)?);
            }
            if all || *study == ScaleStudy::Online {
                let p = scale::online(out, steps.unwrap_or(1_000_000))?;
                for q in &p {
                    say(format!(
                        "online: {} (m = {}), {} steps: p50 {:.2} µs, p99 {:.2} µs, max {:.1} µs",
                        q.system, q.m, q.steps, q.micros[0], q.micros[1], q.micros[2]
                    ));
                }
                summary.insert("online".into(), serde_json::to_value(p)?);
            }
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            }
            say(format!("wrote CSV and SVG into {}", out.display()));
        }
        Cmd::Family {
            system,
            certify: cert,
            out,
        } => {
            let s = load(Some(system))?;
            let pb = bar(cli.quiet || cli.json, s.family.max_sets);
            pb.set_message("family");
            let r = family_cmd::run(&s, out, *cert, &mut |l| pb.set_position(l as u64))?;
            pb.finish_and_clear();
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "{}: N = {} ({:?}), nested: {}, {:.2} ms",
                    r.scenario,
                    r.n_sets,
                    r.status,
                    r.nested,
                    1e3 * r.family_seconds
                );
                if let Some(c) = &r.certificate {
                    report::print_certificate(c);
                }
                println!("wrote {} and family.svg", r.file.display());
            }
            if let stmpc_engine::family::FamilyStatus::Failed { index, error } = &r.status {
                anyhow::bail!(
                    "the family stopped at T^{index}: {error}; the {} sets computed before it are saved in {}",
                    r.n_sets + 1,
                    r.file.display()
                );
            }
            if r.certificate.as_ref().is_some_and(|c| !c.certified) {
                anyhow::bail!(
                    "certification failed at set {:?}",
                    r.certificate.and_then(|c| c.first_failure)
                );
            }
        }
        Cmd::Certify { file, sweep } => {
            let r = family_cmd::certify_file(file, *sweep)?;
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!("{}: N = {} ({:?})", r.file.display(), r.n_sets, r.status);
                report::print_certificate(&r.certificate);
                for p in &r.sweep {
                    println!(
                        "  eps × {:>7.0e}: working tolerance {:.1e} → {}",
                        p.factor,
                        p.tolerance,
                        if p.certified { "certified" } else { "FAILS" }
                    );
                }
                if let Some(f) = r.smallest_certified_factor {
                    println!("certification holds down to eps × {f:.0e} of the default policy");
                }
            }
            if !r.certificate.certified {
                anyhow::bail!(
                    "certification failed at set {:?}",
                    r.certificate.first_failure
                );
            }
        }
    }
    Ok(())
}

fn ieee39_cmd(
    cli: &Cli,
    scenario: Option<&PathBuf>,
    data: Option<&PathBuf>,
    out: &std::path::Path,
) -> Result<()> {
    let text = match scenario {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?
        }
        None => IEEE39_DEFAULT.to_string(),
    };
    let s = ieee39::Ieee39Scenario::from_toml(&text)?;
    let data = match data {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?
        }
        None => IEEE39_DATA.to_string(),
    };
    let pb = bar(cli.quiet || cli.json, 1);
    let summary = ieee39::run(&s, &data, out, &|what, k, total| {
        staged(&pb, what, k, total)
    })?;
    emit(cli, &pb, &summary, || report::print_ieee39(&summary, out))
}

fn grid_cmd(
    cli: &Cli,
    scenario: Option<&PathBuf>,
    out: &std::path::Path,
    paranoid: bool,
) -> Result<()> {
    let s = load(scenario)?;
    let pb = bar(cli.quiet || cli.json, s.family.max_sets);
    let summary = grid::run(&s, out, paranoid, &|what, k, total| {
        staged(&pb, what, k, total)
    })?;
    emit(cli, &pb, &summary, || report::print_grid(&summary, out))
}

fn fleet_cmd(
    cli: &Cli,
    scenario: Option<&PathBuf>,
    random: Option<usize>,
    classes: usize,
    seed: u64,
    steps: Option<usize>,
    out: &std::path::Path,
) -> Result<()> {
    let mut s = match (scenario, random) {
        (Some(p), _) => fleet_scenario::FleetScenario::from_toml(
            &std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
        )?,
        (None, Some(n)) => {
            anyhow::ensure!(
                (1..=1_000_000).contains(&n) && (1..=n).contains(&classes),
                "--random {n} --classes {classes}: need 1 ≤ classes ≤ vehicles ≤ 10⁶"
            );
            random_fleet::random_fleet(n, classes, 400, 1000, seed, 25.0)
        }
        (None, None) => fleet_scenario::FleetScenario::from_toml(FLEET_DEFAULT)?,
    };
    if let Some(t) = steps {
        s.fleet.steps = t;
    }
    std::fs::create_dir_all(out)?;
    std::fs::write(out.join("fleet_scenario.toml"), toml::to_string(&s)?)?;
    let pb = if cli.quiet || cli.json {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(s.fleet.steps as u64);
        b.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} steps")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b.set_message("fleet");
        b
    };
    let run = fleet::run(&s, &|t| pb.set_position(t as u64))?;
    pb.finish_and_clear();
    fleet_out::write(&run, out, s.fleet.T_s)?;
    if cli.json {
        println!("{}", serde_json::to_string_pretty(&run.summary)?);
    } else {
        report::print_fleet(&run.summary, s.fleet.T_s, out);
    }
    Ok(())
}
