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
        Cmd::Grid {
            scenario,
            network: Some(_),
            data,
            out,
            ..
        } => {
            let text = match scenario {
                Some(p) => std::fs::read_to_string(p)
                    .with_context(|| format!("reading {}", p.display()))?,
                None => IEEE39_DEFAULT.to_string(),
            };
            let s = ieee39::Ieee39Scenario::from_toml(&text)?;
            let data = match data {
                Some(p) => std::fs::read_to_string(p)
                    .with_context(|| format!("reading {}", p.display()))?,
                None => IEEE39_DATA.to_string(),
            };
            let pb = bar(cli.quiet || cli.json, 1);
            let summary = ieee39::run(&s, &data, out, &|what, k, total| {
                if pb.message() != what {
                    pb.set_message(what.to_string());
                    pb.set_length(total as u64);
                }
                pb.set_position(k as u64);
            })?;
            pb.finish_and_clear();
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                print_ieee39(&summary, out);
            }
        }
        Cmd::Grid {
            scenario,
            network: None,
            out,
            paranoid,
            ..
        } => {
            let s = load(scenario.as_ref())?;
            let pb = bar(cli.quiet || cli.json, s.family.max_sets);
            let summary = grid::run(&s, out, *paranoid, &|what, k, total| {
                if pb.message() != what {
                    pb.set_message(what.to_string());
                    pb.set_length(total as u64);
                }
                pb.set_position(k as u64);
            })?;
            pb.finish_and_clear();
            if cli.json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                print_grid(&summary, out);
            }
        }
        Cmd::Fleet {
            scenario,
            random,
            classes,
            seed,
            steps,
            out,
        } => {
            let mut s = match (scenario, random) {
                (Some(p), _) => fleet_scenario::FleetScenario::from_toml(
                    &std::fs::read_to_string(p)
                        .with_context(|| format!("reading {}", p.display()))?,
                )?,
                (None, Some(n)) => random_fleet::random_fleet(*n, *classes, 400, 1000, *seed, 25.0),
                (None, None) => fleet_scenario::FleetScenario::from_toml(FLEET_DEFAULT)?,
            };
            if let Some(t) = steps {
                s.fleet.steps = *t;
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
                print_fleet(&run.summary, s.fleet.T_s, out);
            }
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
                    print_certificate(c);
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
                print_certificate(&r.certificate);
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

fn print_fleet(r: &fleet::FleetSummary, ts: f64, out: &std::path::Path) {
    println!("scenario {}", r.scenario);
    if let Some(w) = &r.weight_fit {
        println!(
            "LQR weights reproducing K_target (R = I): Q = {:?}  (max gain error {:.1e})",
            w.q.iter()
                .map(|row| row
                    .iter()
                    .map(|v| (v * 100.0).round() / 100.0)
                    .collect::<Vec<_>>())
                .collect::<Vec<_>>(),
            w.gain_error
        );
    }
    println!("class      N  (seed)      δ  (seed)   facets T⁰/Tᴺ   family");
    let seed = [("UV1", 20, 2.56), ("UV2-3", 22, 2.61), ("UV4-5", 23, 3.89)];
    for c in &r.classes {
        let (sn, sd) = seed
            .iter()
            .find(|s| s.0 == c.name)
            .map_or(("—".to_string(), "—".to_string()), |s| {
                (s.1.to_string(), s.2.to_string())
            });
        println!(
            "{:<8} {:>4}  ({sn:>4})  {:>6.3}{} ({sd:>4})   {:>5}/{:<5}   {:>7.2} ms",
            c.name,
            c.n,
            c.delta,
            if c.delta_computed { "*" } else { " " },
            c.facets[0],
            c.facets[1],
            c.family_ms
        );
    }
    println!("  * δ computed from the waypoints (the seed's printed δ is violated by (66))");
    println!("vehicle  class   l(0)  switches  stops  stopped at t [s]");
    for v in &r.vehicles {
        let at: Vec<String> = v
            .stopped_steps
            .iter()
            .take(12)
            .map(|t| format!("{:.1}", *t as f64 * ts))
            .collect();
        let more = if v.stopped_steps.len() > 12 {
            " …"
        } else {
            ""
        };
        println!(
            "UV{:<6} {:<7} {:>4}  {:>8}  {:>5}  {}{more}",
            v.id,
            v.class,
            v.initial_index,
            v.waypoint,
            v.stops,
            at.join(" ")
        );
    }
    println!(
        "minimum pairwise distance {:.3} m at t = {:.1} s (d_min = {})",
        r.min_distance.0,
        r.min_distance.1 as f64 * ts,
        r.d_min
    );
    println!(
        "conflicts removed by the final verification: {}{}",
        r.verification_stops.len(),
        if r.verification_stops.is_empty() {
            String::new()
        } else {
            format!(
                " (step, vehicle position) {:?}{}",
                &r.verification_stops[..r.verification_stops.len().min(8)],
                if r.verification_stops.len() > 8 {
                    " …"
                } else {
                    ""
                }
            )
        }
    );
    println!(
        "fleet step (TM + local controllers): median {:.1} µs, max {:.1} µs; steps with a wait-for cycle: {}",
        r.step_us[0], r.step_us[1], r.deadlock_steps
    );
    println!(
        "wrote {}/fleet_timeseries.csv, fleet_summary.json, fleet_*.svg",
        out.display()
    );
}

fn print_grid(r: &grid::GridSummary, out: &std::path::Path) {
    let f = |t: Option<f64>| t.map_or("never".to_string(), |v| format!("{v:.1} s"));
    println!("scenario {}", r.scenario);
    println!(
        "T⁰: α = {:.4}, s = {}, ε = {:.4}, {} facets",
        r.alpha, r.s, r.epsilon, r.terminal_facets
    );
    println!(
        "family: N = {} ({}) in {:.2} ms   (seed: N = 219)",
        r.n_sets,
        r.status,
        1e3 * r.family_seconds
    );
    println!(
        "x₀ ∈ T^{}   (seed: T⁹²)",
        r.x0_index
            .map_or("— (outside the DoA)".into(), |l| l.to_string())
    );
    println!(
        "                                    ours ST-MPC   ours [34]    seed ST-MPC  seed [34]"
    );
    println!(
        "time to transient stability from x₀ {:>11} {:>11}    {:>9} {:>9}",
        f(r.t_s_stmpc),
        f(r.t_s_competitor),
        "6.3 s",
        "12.8 s"
    );
    if let Some(t) = &r.table {
        println!(
            "Table 3.3.1 ({} runs) worst t_s    {:>9.1} s {:>9.1} s{}   {:>9} {:>9}",
            t.runs,
            t.stmpc[0],
            t.competitor[0],
            if t.competitor_never > 0 {
                format!(" ({} never)", t.competitor_never)
            } else {
                String::new()
            },
            "29.2 s",
            "51.5 s"
        );
        println!(
            "            worst e_s             {:>11.1} {:>11.1}    {:>9} {:>9}",
            t.stmpc[1], t.competitor[1], "146.9", "338.8"
        );
        println!(
            "bound t_s ≤ N·T_s = {:.1} s on every ST-MPC run: {}   (seed: 43.8 s); constraint violations {:?}; largest index increase {}",
            r.t_s_bound, t.bound_holds, t.violations, t.max_index_increase
        );
    }
    if !r.border.is_empty() {
        println!("DoA border runs (x₀ → t_s ST-MPC / [34]):");
        for b in &r.border {
            println!(
                "  [{:>8.2}, {:>7.3}] → {:>8} / {:>8}",
                b.x0[0],
                b.x0[1],
                f(b.t_s[0]),
                f(b.t_s[1])
            );
        }
    }
    println!(
        "competitor [34] acts on the same linear model and disturbances; the seed's [34] numbers come from the nonlinear machine"
    );
    println!(
        "wrote {}/grid_timeseries.csv, grid_summary.json, grid_*.svg",
        out.display()
    );
}

fn print_ieee39(r: &ieee39::Ieee39Summary, out: &std::path::Path) {
    println!("scenario {}", r.scenario);
    println!(
        "classical model: max |P_m − P_g| = {:.1e} p.u. (Kron-reduced network vs power flow); max |ω̇| at the equilibrium after 1 s = {:.1e}",
        r.power_flow_mismatch, r.equilibrium_residual
    );
    println!(
        "10 families in parallel: {:.1} ms wall",
        1e3 * r.families_seconds
    );
    println!("bus      H [s]   M       D       e^(−D/M·T_s)   N    family");
    for g in &r.generators {
        println!(
            "{:<6} {:>7.1} {:>7.4} {:>7.4}   {:>7.4}     {:>4}  {:>6.1} ms",
            g.0, g.1, g.2, g.3, g.4, g.5, g.6
        );
    }
    let f = |t: Option<f64>| t.map_or("never".to_string(), |v| format!("{v:.1}"));
    for c in &r.cases {
        println!(
            "case {}: per generator t_s [s] / max|ω| / energy / max|u| ≤ P̄_s / max|ε|",
            c.name
        );
        for (name, gens) in &c.controllers {
            let row: Vec<String> = gens
                .iter()
                .map(|g| {
                    format!(
                        "{}:{}/{:.2}/{:.1}/{}/{:.2}",
                        g.bus,
                        f(g.t_s),
                        g.max_omega,
                        g.energy,
                        if g.within_ps { "y" } else { "n" },
                        g.max_comp_error
                    )
                })
                .collect();
            let outside: usize = gens.iter().map(|g| g.outside_doa).sum();
            println!(
                "  {name:<7} {}{}",
                row.join("  "),
                if outside > 0 {
                    format!("  (steps outside the DoA: {outside})")
                } else {
                    String::new()
                }
            );
        }
    }
    println!(
        "wrote {}/ieee39_summary.json, ieee39_<case>_timeseries.csv, ieee39_<case>_omega.svg",
        out.display()
    );
}

fn print_certificate(c: &stmpc_engine::certify::Certificate) {
    println!(
        "certified: {} (tolerance {:.1e}; margins: nesting {:.2e}, Pre {:.2e}, robust {:.2e}, X {:.2e}, invariance {:.2e}, input {:.2e}; {} vertices)",
        c.certified,
        c.tolerance,
        c.nesting_margin,
        c.pre_margin,
        c.robust_margin,
        c.state_margin,
        c.invariance_margin,
        c.input_margin,
        c.vertices_checked
    );
}
