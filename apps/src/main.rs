//! `stmpc`: the command line of the stmpc engine.

mod checkpoint;
mod design;
mod family_cmd;
mod fleet;
mod fleet_out;
mod fleet_scenario;
mod grid;
mod ieee39;
mod limits;
mod names;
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
    /// Raise or lower one resource limit, overriding the scenario's `[limits]` table
    /// (repeatable): max_memory_mb (2048), max_steps (10⁶), max_sets (10⁴),
    /// max_vehicles (10⁴), max_waypoints (10⁷), max_buses (2,000). Runs over a limit
    /// are refused up front with the field and the estimate.
    ///
    /// Example: `stmpc grid --scenario long.toml --limit max_steps=10000000 --limit
    /// max_memory_mb=32768`.
    #[arg(long = "limit", global = true, value_name = "KEY=VALUE")]
    limits: Vec<String>,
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
        /// Also compare the stored system (A, B, X, U, D) with this scenario file's.
        #[arg(long)]
        scenario: Option<PathBuf>,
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

/// The default limits with the command line's `--limit` overrides (for what is checked
/// before a scenario's own `[limits]` is known: input file sizes, `--random`, `scale`).
fn cli_limits(cli: &Cli) -> Result<limits::Limits> {
    let mut l = limits::Limits::default();
    l.apply_all(&cli.limits)?;
    Ok(l)
}

/// A scenario file's text (its size checked against the budget first), or `default`.
fn scenario_text(cli: &Cli, path: Option<&PathBuf>, default: &str) -> Result<String> {
    match path {
        Some(p) => limits::read_input(p, &cli_limits(cli)?, limits::TOML_BYTES_PER_BYTE),
        None => Ok(default.to_string()),
    }
}

fn load(cli: &Cli, path: Option<&PathBuf>) -> Result<scenario::Scenario> {
    let text = scenario_text(cli, path, GRID_DEFAULT)?;
    Ok(scenario::Scenario::from_toml_with(&text, &cli.limits)?)
}

/// Creates `dir`, naming it in the error.
fn create_dir(dir: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
}

/// `path` for the terminal (control characters escaped).
fn shown(path: &std::path::Path) -> PathBuf {
    PathBuf::from(names::terminal(&path.display().to_string()))
}

/// Writing to a closed pipe (`stmpc fleet | head`) ends the program quietly with
/// success, as a SIGPIPE would in a C tool, instead of a panic message: `println!`
/// panics when stdout is a pipe whose reader has gone. Every other panic keeps the
/// default report.
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}

fn main() -> std::process::ExitCode {
    quiet_on_broken_pipe();
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // the whole context chain, no backtrace: the messages name the field; names
            // from the files are escaped (no raw control characters on the terminal)
            eprintln!("error: {}", names::terminal(&format!("{e:#}")));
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
            let lim = cli_limits(&cli)?;
            let all = *study == ScaleStudy::All;
            if let Some(t) = steps {
                let online = all || *study == ScaleStudy::Online;
                let mut b = limits::Budget::new(&lim);
                b.add(
                    "--steps",
                    format!("{t} timed decisions"),
                    if online { 16.0 * *t as f64 } else { 0.0 },
                );
                b.check()?;
                if all || *study == ScaleStudy::Tm {
                    lim.cap("--steps", *t as u128, "steps", limits::Cap::Steps)?;
                }
            }
            create_dir(out)?;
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
                let p = scale::tm(out, &[10, 100, 1000, 10000], steps.unwrap_or(20), &lim)?;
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
            say(format!("wrote CSV and SVG into {}", shown(out).display()));
        }
        Cmd::Family {
            system,
            certify: cert,
            out,
        } => {
            let s = load(&cli, Some(system))?;
            s.check_budget(scenario::Run::Family)?;
            create_dir(out)?;
            let pb = bar(cli.quiet || cli.json, s.family.max_sets);
            pb.set_message("family");
            let r = family_cmd::run(&s, out, *cert, &mut |l| pb.set_position(l as u64))?;
            pb.finish_and_clear();
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "{}: N = {} ({:?}), nested: {}, {:.2} ms",
                    names::terminal(&r.scenario),
                    r.n_sets,
                    r.status,
                    r.nested,
                    1e3 * r.family_seconds
                );
                if let Some(c) = &r.certificate {
                    report::print_certificate(c);
                }
                println!("wrote {} and family.svg", shown(&r.file).display());
            }
            if let stmpc_engine::family::FamilyStatus::Failed { index, error } = &r.status {
                anyhow::bail!(
                    "the family stopped at T^{index}: {error}; the {} sets computed before it are saved in {}",
                    r.n_sets + 1,
                    shown(&r.file).display()
                );
            }
            if r.certificate.as_ref().is_some_and(|c| !c.certified) {
                anyhow::bail!(family_cmd::failure_summary(r.certificate.as_ref()));
            }
        }
        Cmd::Certify {
            file,
            sweep,
            scenario,
        } => {
            let r = family_cmd::certify_file(file, *sweep, scenario.as_deref())?;
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "{}: N = {} ({:?})",
                    shown(&r.file).display(),
                    r.n_sets,
                    r.status
                );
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
                anyhow::bail!(family_cmd::failure_summary(Some(&r.certificate)));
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
    let text = scenario_text(cli, scenario, IEEE39_DEFAULT)?;
    let s = ieee39::Ieee39Scenario::from_toml_with(&text, &cli.limits)?;
    let data = match data {
        Some(p) => limits::read_input(p, &s.limits, limits::JSON_BYTES_PER_BYTE)?,
        None => IEEE39_DATA.to_string(),
    };
    let case = network::Case::from_json(&data)?;
    drop(data);
    s.check_budget(&case)?;
    create_dir(out)?;
    let pb = bar(cli.quiet || cli.json, 1);
    let summary = ieee39::run(&s, case, out, &|what, k, total| staged(&pb, what, k, total))?;
    emit(cli, &pb, &summary, || {
        let mut shown_summary = summary.clone();
        shown_summary.scenario = names::terminal(&summary.scenario);
        for c in &mut shown_summary.cases {
            c.name = names::terminal(&c.name);
        }
        report::print_ieee39(&shown_summary, &shown(out));
    })
}

fn grid_cmd(
    cli: &Cli,
    scenario: Option<&PathBuf>,
    out: &std::path::Path,
    paranoid: bool,
) -> Result<()> {
    let s = load(cli, scenario)?;
    create_dir(out)?;
    let pb = bar(cli.quiet || cli.json, s.family.max_sets);
    let summary = grid::run(&s, out, paranoid, &|what, k, total| {
        staged(&pb, what, k, total)
    })?;
    emit(cli, &pb, &summary, || {
        let mut shown_summary = summary.clone();
        shown_summary.scenario = names::terminal(&summary.scenario);
        report::print_grid(&shown_summary, &shown(out));
    })
}

/// The fleet scenario of the command line: a file, a random fleet, or the seed's.
fn fleet_scenario(
    cli: &Cli,
    scenario: Option<&PathBuf>,
    random: Option<usize>,
    classes: usize,
    seed: u64,
) -> Result<fleet_scenario::FleetScenario> {
    let Some(n) = random.filter(|_| scenario.is_none()) else {
        let text = scenario_text(cli, scenario, FLEET_DEFAULT)?;
        return Ok(fleet_scenario::FleetScenario::from_toml_with(
            &text,
            &cli.limits,
        )?);
    };
    anyhow::ensure!(
        n >= 1 && (1..=n).contains(&classes),
        "--random {n} --classes {classes}: need 1 ≤ classes ≤ vehicles"
    );
    // the caps before anything is generated (400 waypoints per vehicle)
    let lim = cli_limits(cli)?;
    lim.cap("--random", n as u128, "vehicles", limits::Cap::Vehicles)?;
    lim.cap(
        "--random",
        n as u128 * 400,
        "waypoints (400 per vehicle)",
        limits::Cap::Waypoints,
    )?;
    let mut s = random_fleet::random_fleet(n, classes, 400, 1000, seed, 25.0);
    s.limits = lim;
    Ok(s)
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
    let mut s = fleet_scenario(cli, scenario, random, classes, seed)?;
    if let Some(t) = steps {
        s.fleet.steps = t;
    }
    // the limits again with the steps of the command line, before anything is written
    s.validate()?;
    create_dir(out)?;
    let written = out.join("fleet_scenario.toml");
    std::fs::write(&written, toml::to_string(&s)?)
        .with_context(|| format!("writing {}", written.display()))?;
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
        let mut shown_summary = run.summary.clone();
        shown_summary.scenario = names::terminal(&run.summary.scenario);
        for c in &mut shown_summary.classes {
            c.name = names::terminal(&c.name);
        }
        for v in &mut shown_summary.vehicles {
            v.class = names::terminal(&v.class);
        }
        report::print_fleet(&shown_summary, s.fleet.T_s, &shown(out));
    }
    Ok(())
}
