//! `stmpc`: the command line of the stmpc engine.

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use stmpc_apps::commands::{self, Global, ScaleStudy};
use stmpc_apps::output::names;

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
    /// The thesis's single-generator study (section 3.3).
    ///
    /// Examples: `stmpc grid --out out/grid` (default scenario: the thesis's bounds × 0.1),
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
    /// Both thesis studies with their default scenarios, figures and tables: the grid
    /// (single generator into OUT/grid, the 10-generator system into OUT/ieee39) and the
    /// fleet (OUT/fleet).
    ///
    /// Example: `stmpc thesis --out out` (`stmpc seed`, the former name, still works).
    #[command(alias = "seed")]
    Thesis {
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// The thesis's fleet study (section 4.4), a fleet scenario file, or a random fleet.
    ///
    /// Examples: `stmpc fleet --out out/fleet` (the thesis's five vehicles),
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
        /// Seed of the random number generator of the random fleet (`--seed` is read
        /// too).
        #[arg(long = "rng-seed", alias = "seed", default_value_t = 1)]
        rng_seed: u64,
        /// Steps to simulate (default: the scenario's).
        #[arg(long)]
        steps: Option<usize>,
        /// The traffic manager's rule (default: the scenario's `fleet.tm_rule`, "fair"
        /// unless it says otherwise): `fair` bounds waiting (docs/engine.md, "Bounded
        /// waiting"), `seed` is the thesis's.
        #[arg(long, value_parser = tm_rule)]
        tm_rule: Option<stmpc_graph::tm::TmRule>,
        /// Also run the other rule on the same fleet: both waiting distributions in the
        /// report, the JSON's `comparison` and OUT/fleet_waiting.svg.
        #[arg(long)]
        compare: bool,
        /// Output directory.
        #[arg(long, default_value = "out/fleet")]
        out: PathBuf,
        /// Have a `stmpc serve` server at this URL (e.g. http://127.0.0.1:7878) design
        /// the classes (cached there), then run the study here with its families.
        #[arg(long)]
        server: Option<String>,
        /// The server's bearer token: the first line of this file (default: the file
        /// named by STMPC_TOKEN_FILE, or STMPC_TOKEN).
        #[arg(long, requires = "server")]
        token_file: Option<PathBuf>,
        /// Give up on the server after this many seconds (every connect and read, and
        /// the whole wait; positive and finite).
        #[arg(long, default_value_t = 3600.0, requires = "server", value_parser = timeout_seconds)]
        timeout: f64,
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
        /// Timed decisions (online), simulated steps (tm), or the family length N of
        /// every system (dimension; default each system's own).
        #[arg(long)]
        steps: Option<usize>,
        /// Wall-time budget of each family run, seconds (dimension; `--budget` too).
        #[arg(long = "budget-s", alias = "budget", default_value_t = 30.0)]
        budget_s: f64,
        /// Facet budget of the systems with n ≥ 5 (dimension): larger sets are replaced
        /// by certified inner approximations.
        #[arg(long)]
        facet_budget: Option<usize>,
        /// Dimension: only the Minkowski path (no lifted runs beside it).
        #[arg(long)]
        no_lifted: bool,
        /// Dimension: only the systems whose name contains this (e.g. chain3, random5).
        #[arg(long)]
        system: Option<String>,
        /// fleet-precompute: also through a `stmpc serve` server on loopback (a fresh
        /// database, 2 workers), cold and warm, in the same run.
        #[arg(long)]
        served: bool,
        /// families: also certify every family (the fast path under the verifier's
        /// policy, as `stmpc certify`) and report its time beside the family's.
        #[arg(long)]
        certify: bool,
    },
    /// Compute a family for a scenario file, optionally certify it, export JSON and SVG.
    ///
    /// Every set is appended to `OUT/family.partial.jsonl` as soon as it is computed, so
    /// a killed run loses nothing already computed; `family.json` is written atomically
    /// at the end, also when the recursion stops early (its status says why).
    ///
    /// Example: `stmpc family --scenario apps/scenarios/grid.toml --certify --out out/fam`.
    Family {
        /// Scenario file (`--system` is read too).
        #[arg(long = "scenario", alias = "system")]
        system: PathBuf,
        /// Re-verify the family independently (nesting, Pre vertex by vertex, T⁰).
        #[arg(long)]
        certify: bool,
        /// Output directory (family.json).
        #[arg(long, default_value = "out/family")]
        out: PathBuf,
        /// `json` (family.json and the figure) or `npz` (family.npz: NumPy arrays, no
        /// figure; docs/cli.md, "The compact format").
        #[arg(long, value_enum, default_value = "json")]
        format: stmpc_apps::output::checkpoint::FamilyFormat,
        /// Ask a `stmpc serve` server at this URL (e.g. http://127.0.0.1:7878) instead
        /// of computing here (token from --token-file, STMPC_TOKEN_FILE or STMPC_TOKEN).
        #[arg(long, conflicts_with = "certify")]
        server: Option<String>,
        /// The server's bearer token: the first line of this file.
        #[arg(long, requires = "server")]
        token_file: Option<PathBuf>,
        /// Give up on the server after this many seconds: every connect and read, and
        /// the whole wait for the job (positive and finite; default: 60 s per request,
        /// up to a day for the job).
        #[arg(long, requires = "server", value_parser = timeout_seconds)]
        timeout: Option<f64>,
    },
    /// A precomputation service: designs and fleets over HTTP, cached in SQLite.
    ///
    /// Example: `stmpc serve --db stmpc.db --token-file token.txt` (docs/service.md).
    Serve(stmpc_apps::serve::ServeArgs),
    /// Scenario files: `stmpc scenario template grid|fleet|ieee39` prints an annotated
    /// template with every key, its default and its meaning (reference:
    /// docs/scenarios.md).
    ///
    /// Example: `stmpc scenario template grid > my.toml && stmpc grid --scenario my.toml`.
    Scenario {
        #[command(subcommand)]
        action: ScenarioAction,
    },
    /// Re-verify a stored family independently: nesting, the Pre property vertex by
    /// vertex (LPs), robust targets, Tˡ ⊆ X, T⁰ invariance.
    ///
    /// Example: `stmpc certify out/fam/family.json --sweep` (also reports how far the
    /// tolerance policy can be tightened before certification fails).
    Certify {
        /// A `family.json` or `family.npz` written by `stmpc family` (told apart by
        /// content: the zip magic, or the `.npz` extension).
        file: PathBuf,
        /// Also certify at eps × 10^k, k = −6 … 2.
        #[arg(long)]
        sweep: bool,
        /// Also compare the stored system (A, B, X, U, D) with this scenario file's.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// The verifier's relative tolerance `eps` (default 1e-9, the default policy);
        /// the file's own `family.numerics` tolerance is reported beside it, never used.
        #[arg(long)]
        eps: Option<f64>,
        /// How the checks are computed: `fast` (each set's vertices enumerated once and
        /// read by every check, the `Pre` check by a witness input evaluated directly),
        /// `lp` (the reference: an LP per support value and per vertex; both decide the
        /// same statements under the same tolerances) or `exact` (every safety check in
        /// rational arithmetic on the stored numbers, zero tolerance; refused up front
        /// with the estimate for a family too large).
        #[arg(long, default_value = "fast", value_parser = certify_method)]
        method: stmpc_engine::certify::Method,
        /// The same as `--method exact`.
        #[arg(long)]
        exact: bool,
    },
}

/// `--method`: `fast`, `lp` or `exact`.
fn certify_method(text: &str) -> std::result::Result<stmpc_engine::certify::Method, String> {
    text.parse()
}

/// `stmpc scenario …`.
#[derive(Subcommand)]
enum ScenarioAction {
    /// Print the annotated template of a scenario file (every key, its default, its
    /// meaning); it loads and runs as it is.
    Template {
        /// Which kind of scenario.
        #[arg(value_enum, default_value = "grid")]
        kind: stmpc_apps::scenario::template::Template,
    },
}

/// `--tm-rule`: `seed` or `fair`.
fn tm_rule(s: &str) -> std::result::Result<stmpc_graph::tm::TmRule, String> {
    match s {
        "seed" => Ok(stmpc_graph::tm::TmRule::Seed),
        "fair" => Ok(stmpc_graph::tm::TmRule::Fair),
        other => Err(format!(
            "{other:?}: expected \"seed\" (the thesis's rule) or \"fair\" (bounded waiting)"
        )),
    }
}

/// `--timeout`: seconds, positive and finite, and a duration the clock can add.
fn timeout_seconds(text: &str) -> std::result::Result<f64, String> {
    let t: f64 = text
        .trim()
        .parse()
        .map_err(|e| format!("{text:?} is not a number of seconds: {e}"))?;
    if !(t.is_finite() && t > 0.0) {
        return Err(format!("{t}: must be a positive, finite number of seconds"));
    }
    std::time::Duration::try_from_secs_f64(t)
        .ok()
        .filter(|d| !d.is_zero())
        .and_then(|d| std::time::Instant::now().checked_add(d))
        .map(|_| t)
        .ok_or_else(|| format!("{t}: too long a duration for the clock"))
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
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // clap echoes a refused value whole (a 10⁵-character argument came back as
            // 10⁵ characters): each line of its message is cut to 300 characters
            eprintln!("{}", cut_lines(&e.render().to_string(), 300).trim_end());
            return std::process::ExitCode::from(2);
        }
        Err(e) => e.exit(),
    };
    match run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // the whole context chain, no backtrace: the messages name the field; names
            // from the files are escaped (no raw control characters on the terminal)
            eprintln!("error: {}", names::terminal(&format!("{e:#}")));
            std::process::ExitCode::FAILURE
        }
    }
}

/// `text` with every line longer than `max` characters cut in the middle (its first and
/// last `max / 2` characters kept, so that both the start of a refused value and the
/// reason after it remain).
fn cut_lines(text: &str, max: usize) -> String {
    text.lines()
        .map(|l| {
            let n = l.chars().count();
            if n > max {
                let head: String = l.chars().take(max / 2).collect();
                let tail: String = l.chars().skip(n - max / 2).collect();
                format!("{head} … ({} characters left out) … {tail}\n", n - max)
            } else {
                format!("{l}\n")
            }
        })
        .collect()
}

fn run(cli: Cli) -> Result<()> {
    let g = Global {
        quiet: cli.quiet,
        json: cli.json,
        limits: cli.limits,
    };
    match cli.cmd {
        Cmd::Thesis { out } => commands::thesis(&g, &out),
        Cmd::Grid {
            scenario,
            network: Some(_),
            data,
            out,
            ..
        } => commands::ieee39_cmd(&g, scenario.as_ref(), data.as_ref(), &out),
        Cmd::Grid {
            scenario,
            network: None,
            out,
            paranoid,
            ..
        } => commands::grid_cmd(&g, scenario.as_ref(), &out, paranoid),
        Cmd::Fleet {
            scenario,
            random,
            classes,
            rng_seed,
            steps,
            tm_rule,
            compare,
            out,
            server,
            token_file,
            timeout,
        } => {
            let remote = match server {
                Some(url) => Some(stmpc_apps::serve::fleet_client::Remote {
                    url,
                    token: stmpc_apps::serve::client_token(token_file.as_deref())?,
                    timeout: std::time::Duration::try_from_secs_f64(timeout)
                        .map_err(|e| anyhow::anyhow!("--timeout {timeout}: {e}"))?,
                }),
                None => None,
            };
            let options = commands::FleetOptions {
                scenario,
                random,
                classes,
                rng_seed,
                steps,
                tm_rule,
                compare,
            };
            commands::fleet_cmd(&g, &options, &out, remote.as_ref())
        }
        Cmd::Scale {
            study,
            out,
            reps,
            x_scale,
            steps,
            budget_s,
            facet_budget,
            no_lifted,
            system,
            served,
            certify,
        } => {
            let dim = stmpc_apps::studies::scale::DimensionSettings {
                budget_s,
                steps,
                facet_budget,
                lifted: !no_lifted,
                only: system,
                ..Default::default()
            };
            commands::scale_cmd(&g, study, &out, reps, x_scale, steps, &dim, served, certify)
        }
        Cmd::Family {
            system,
            certify,
            out,
            format,
            server,
            token_file,
            timeout,
        } => match (server, format) {
            (Some(url), f) => {
                let server = stmpc_apps::serve::family_client::FamilyServer {
                    url,
                    token: stmpc_apps::serve::client_token(token_file.as_deref())?,
                    timeout,
                };
                stmpc_apps::serve::family_client::family_remote(&g, &system, f, &out, &server)
            }
            (None, stmpc_apps::output::checkpoint::FamilyFormat::Npz) => {
                stmpc_apps::output::family_npz::family_npz(&g, &system, certify, &out)
            }
            (None, _) => commands::family(&g, &system, certify, &out),
        },
        Cmd::Serve(a) => stmpc_apps::serve::serve(&g, &a),
        Cmd::Scenario {
            action: ScenarioAction::Template { kind },
        } => {
            if g.json {
                let doc = serde_json::json!({ "kind": kind.name(), "template": kind.text() });
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                print!("{}", kind.text());
            }
            Ok(())
        }
        Cmd::Certify {
            file,
            sweep,
            scenario,
            eps,
            method,
            exact,
        } => {
            let method = if exact {
                stmpc_engine::certify::Method::Exact
            } else {
                method
            };
            let options = stmpc_apps::studies::family::CertifyOptions {
                sweep,
                scenario: scenario.as_deref(),
                eps,
                method,
            };
            commands::certify(&g, &file, &options)
        }
    }
}
