//! The commands of the `stmpc` binary: each loads its scenario (built-in default or a
//! file, checked against the resource budget), runs its study, writes its files and
//! prints the text report or, with `--json`, the summary. `main.rs` only parses the
//! command line and calls one of these.

use crate::output::{fleet_files, names, report};
use crate::scenario::{limits, random_fleet, single as scenario, vehicles};
use crate::studies::{family as family_cmd, grid, ieee39, scale, traffic};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The options every command takes.
#[derive(Debug, Clone, Default)]
pub struct Global {
    /// No progress bars.
    pub quiet: bool,
    /// Print the JSON summary instead of the text report.
    pub json: bool,
    /// `--limit KEY=VALUE` overrides of the resource limits.
    pub limits: Vec<String>,
}

/// The scaling studies.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScaleStudy {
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

/// Clears the bar, then prints the text report (without `--json`) and returns the
/// summary as JSON, for the caller to print ([`print_json`]) or gather (`stmpc thesis`).
fn emit<T: serde::Serialize>(
    cli: &Global,
    pb: &ProgressBar,
    summary: &T,
    text: impl FnOnce(),
) -> Result<serde_json::Value> {
    pb.finish_and_clear();
    if !cli.json {
        text();
    }
    Ok(serde_json::to_value(summary)?)
}

/// With `--json`, prints `v` as the one JSON document of the invocation.
fn print_json(cli: &Global, v: &serde_json::Value) -> Result<()> {
    if cli.json {
        println!("{}", serde_json::to_string_pretty(v)?);
    }
    Ok(())
}

/// A warning on stderr (with `--json` too: stdout holds only the JSON document).
fn warn(what: &str) {
    eprintln!("warning: {}", names::terminal(what));
}

/// The warning for `family.contains_points` targets outside `Tᴺ`.
fn warn_unreached(points: &[Vec<f64>], n: usize, status: &str) {
    if !points.is_empty() {
        warn(&format!(
            "family.contains_points: T^{n} ({status}) does not contain {} of the required points, e.g. {:?}; the family cannot grow to them (`targets_reached: false` in the JSON)",
            points.len(),
            points[0]
        ));
    }
}

/// Moves a progress bar through named stages (`family`, `Monte Carlo`, …).
fn staged(pb: &ProgressBar, what: &str, k: usize, total: usize) {
    if pb.message() != what {
        pb.set_message(what.to_string());
        pb.set_length(total as u64);
    }
    pb.set_position(k as u64);
}

use crate::scenario::{FLEET_DEFAULT, GRID_DEFAULT, IEEE39_DEFAULT};
const IEEE39_DATA: &str = include_str!("../data/ieee39.json");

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
fn cli_limits(cli: &Global) -> Result<limits::Limits> {
    let mut l = limits::Limits::default();
    l.apply_all(&cli.limits)?;
    Ok(l)
}

/// A scenario file's text (its size checked against the budget first), or `default`.
fn scenario_text(cli: &Global, path: Option<&PathBuf>, default: &str) -> Result<String> {
    match path {
        Some(p) => limits::read_input(p, &cli_limits(cli)?, limits::TOML_BYTES_PER_BYTE),
        None => Ok(default.to_string()),
    }
}

fn load(cli: &Global, path: Option<&PathBuf>) -> Result<scenario::Scenario> {
    let text = scenario_text(cli, path, GRID_DEFAULT)?;
    Ok(scenario::Scenario::from_toml_with(&text, &cli.limits)?)
}

/// Creates `dir`, naming it in the error.
fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
}

/// `path` for the terminal (control characters escaped).
fn shown(path: &Path) -> PathBuf {
    PathBuf::from(names::terminal(&path.display().to_string()))
}

/// `stmpc thesis`: both thesis studies with their default scenarios into `out/grid`,
/// `out/ieee39` and `out/fleet`; with `--json` one document, an object keyed by study
/// (`grid`, `ieee39`, `fleet`), each the summary its own command prints.
pub fn thesis(cli: &Global, out: &Path) -> Result<()> {
    let mut all = serde_json::Map::new();
    all.insert(
        "grid".into(),
        grid_study(cli, None, &out.join("grid"), false)?,
    );
    all.insert(
        "ieee39".into(),
        ieee39_study(cli, None, None, &out.join("ieee39"))?,
    );
    all.insert(
        "fleet".into(),
        fleet_study(cli, &FleetOptions::default(), &out.join("fleet"), None)?,
    );
    print_json(cli, &serde_json::Value::Object(all))
}

/// `stmpc scale`: the scaling studies (see BENCHMARKS.md).
#[allow(clippy::too_many_arguments)]
pub fn scale_cmd(
    cli: &Global,
    study: ScaleStudy,
    out: &Path,
    reps: usize,
    x_scale: f64,
    steps: Option<usize>,
    dim: &scale::DimensionSettings,
    served: bool,
    certify: bool,
) -> Result<()> {
    anyhow::ensure!(
        x_scale.is_finite() && x_scale >= 1.0,
        "--x-scale must be ≥ 1"
    );
    anyhow::ensure!(
        dim.budget_s.is_finite() && dim.budget_s > 0.0,
        "--budget-s must be > 0"
    );
    let lim = cli_limits(cli)?;
    let all = study == ScaleStudy::All;
    if let Some(t) = steps {
        let online = all || study == ScaleStudy::Online;
        let mut b = limits::Budget::new(&lim);
        b.add(
            "--steps",
            format!("{t} timed decisions"),
            if online { 16.0 * t as f64 } else { 0.0 },
        );
        b.check()?;
        if all || study == ScaleStudy::Tm {
            lim.cap("--steps", t as u128, "steps", limits::Cap::Steps)?;
        }
    }
    create_dir(out)?;
    let mut summary = serde_json::Map::new();
    let say = |t: String| {
        if !cli.json {
            println!("{t}");
        }
    };
    if all || study == ScaleStudy::Families {
        let p = scale::families(out, x_scale, reps, certify)?;
        for q in &p {
            let cert = q.certificate.as_ref().map_or(String::new(), |c| {
                format!(
                    "; certified: {} in {:.2} ms ({:.2}× the family)",
                    c.certified, c.ms, c.ratio
                )
            });
            say(format!(
                "families: N = {:>4} (asked {:>4}): median {:>8.2} ms [{:.2}, {:.2}], {} facets, {} bytes{cert}",
                q.n, q.n_target, q.median_ms, q.range_ms.min, q.range_ms.max, q.facets, q.bytes
            ));
        }
        summary.insert("families".into(), serde_json::to_value(p)?);
    }
    if all || study == ScaleStudy::Dimension {
        let p = scale::dimension(out, dim, &mut |e| e.lines().into_iter().for_each(say))?;
        say(format!("dimension: {:.1} s in all", p.total_s));
        summary.insert("dimension".into(), serde_json::to_value(p)?);
    }
    if all || study == ScaleStudy::FleetPrecompute {
        let p = scale::fleet_precompute(out, 1000, 50, reps, served)?;
        say(format!(
            "fleet-precompute: {} vehicles, {} classes (cache hit rate {:.0} %): 1 thread {:.3} s [{:.3}, {:.3}], 2 threads {:.3} s [{:.3}, {:.3}], speedup {:.2}×",
            p.vehicles, p.classes, 100.0 * p.cache_hit_rate, p.threads[0].median_s, p.threads[0].range_s.min, p.threads[0].range_s.max,
            p.threads[1].median_s, p.threads[1].range_s.min, p.threads[1].range_s.max, p.speedup
        ));
        if let Some(v) = &p.served {
            say(format!(
                "fleet-precompute through a server ({} workers, loopback): cold {:.3} s ({:.2}× the in-process 2 threads), warm {:.3} s (of which {:.3} s preparing the designs here; the service's part, submit and fetch {:.1} ms)",
                v.workers, v.cold_s, v.cold_over_in_process, v.warm_s, v.warm_prepare_s, 1e3 * v.warm_service_s
            ));
        }
        summary.insert("fleet_precompute".into(), serde_json::to_value(p)?);
    }
    if all || study == ScaleStudy::Tm {
        let p = scale::tm(out, &[10, 100, 1000, 10000], steps.unwrap_or(20), &lim)?;
        for q in &p {
            say(format!(
                "tm: S = {:>5}: median {:>8.3} ms (max {:.3}; thesis's rule {:.3}, max {:.3}), {} narrow tests, {} requesters (thesis's LP count {})",
                q.vehicles, q.step_ms.median, q.step_ms.max, q.thesis_rule_step_ms.median,
                q.thesis_rule_step_ms.max, q.narrow_tests, q.requesters, q.seed_lp_count
            ));
        }
        summary.insert("tm".into(), serde_json::to_value(p)?);
        let w = scale::waiting(out, &scale::CASES, 400, &lim)?;
        for q in &w {
            for r in &q.rules {
                say(format!(
                    "tm waiting: S = {:>4}, rule {}: longest wait p50 {} / p99 {} / max {} steps, {} vehicles over 50 steps, {} of {} steps with a wait-for cycle, {:.3} waypoints per vehicle per step (min {:.3}), {} detours, {} assumption breaks",
                    q.fleet.vehicles, r.rule.name(), r.longest_wait_steps.p50, r.longest_wait_steps.p99,
                    r.longest_wait_steps.max, r.vehicles_waiting_over_50_steps, r.wait_cycle_steps, q.steps,
                    r.waypoints_per_step.median, r.waypoints_per_step.min, r.detours_taken, r.assumption_breaks
                ));
            }
        }
        summary.insert("tm_waiting".into(), serde_json::to_value(w)?);
    }
    if all || study == ScaleStudy::Online {
        let p = scale::online(out, steps.unwrap_or(1_000_000))?;
        for q in &p {
            say(format!(
                "online: {} (m = {}), {} steps: p50 {:.2} µs, p99 {:.2} µs, max {:.1} µs",
                q.system, q.m, q.steps, q.micros.p50, q.micros.p99, q.micros.max
            ));
        }
        summary.insert("online".into(), serde_json::to_value(p)?);
    }
    if cli.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    }
    say(format!("wrote CSV and SVG into {}", shown(out).display()));
    Ok(())
}

/// `stmpc family`: computes, checkpoints, exports and optionally certifies a family.
pub fn family(cli: &Global, system: &Path, certify: bool, out: &Path) -> Result<()> {
    let s = load(cli, Some(&system.to_path_buf()))?;
    s.check_budget(scenario::Run::Family)?;
    create_dir(out)?;
    let pb = bar(cli.quiet || cli.json, s.family.max_sets);
    // the bar draws only on a terminal; elsewhere (a log file, CI) a line per set
    let draws = !(cli.quiet || cli.json) && std::io::stderr().is_terminal();
    let log_lines = !(cli.quiet || cli.json || std::io::stderr().is_terminal());
    pb.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message("terminal set T⁰");
    // the spinner redraws on its own, so no stage is silent (T⁰, a long Pre step)
    pb.enable_steady_tick(std::time::Duration::from_millis(250));
    let stage_bar = pb.clone();
    let mut on_stage = move |p: &stmpc_engine::progress::StageProgress| {
        let part = if p.total > 0 {
            format!(" {}/{}", p.done, p.total)
        } else {
            format!(" {}", p.done)
        };
        stage_bar.set_message(format!("T^{}: {}{part}", p.index, p.stage));
    };
    let r = family_cmd::run(
        &s,
        out,
        certify,
        &mut |p| {
            pb.set_position(p.index as u64);
            if log_lines {
                eprintln!("T^{}: {} facets ({:.2} s)", p.index, p.facets, p.elapsed);
            }
        },
        // the stages only where the bar draws them (they cost a thread per step)
        draws.then_some(&mut on_stage as &mut dyn FnMut(&_)),
    )?;
    pb.finish_and_clear();
    warn_unreached(&r.unreached_points, r.n_sets, &status_name(&r.status));
    if cli.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{}: N = {} ({}), nested: {}, {:.2} ms",
            names::terminal(&r.scenario),
            r.n_sets,
            r.status,
            r.nested,
            1e3 * r.family_seconds
        );
        for a in &r.inner {
            println!(
                "  T^{}: inner approximation, {} facets ({} {}), volume ratio {:.3}{}, shrunk by {:.6}",
                a.index,
                a.facets,
                a.reference,
                a.exact_facets,
                a.volume_ratio,
                match a.volume {
                    stmpc_engine::family::VolumeEstimate::Exact => " (exact)".to_string(),
                    stmpc_engine::family::VolumeEstimate::MonteCarlo { samples, .. } =>
                        format!(" ({samples} samples)"),
                },
                a.shrink
            );
        }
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
    Ok(())
}

/// The `status` tag of a family status (`converged`, `reached_n`, …).
fn status_name(s: &stmpc_engine::family::FamilyStatus) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v["status"].as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{s:?}"))
}

/// `stmpc certify`: re-verifies a stored family, optionally with a tolerance sweep and
/// a comparison with a scenario file's system; a progress bar on stderr (hidden with
/// `--quiet` or `--json`, and when stderr is not a terminal) shows the stage.
pub fn certify(cli: &Global, file: &Path, options: &family_cmd::CertifyOptions<'_>) -> Result<()> {
    let pb = if cli.quiet || cli.json {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(1);
        b.set_style(
            ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {pos}/{len} ({elapsed})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(200));
        b
    };
    let limits = cli_limits(cli)?;
    let r = family_cmd::certify_file_with(file, options, &limits, &|what, k, total| {
        staged(&pb, what, k, total)
    });
    pb.finish_and_clear();
    let r = r?;
    if cli.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{}: N = {} ({})",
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
    Ok(())
}

/// The 10-generator study: its text report, and its summary as JSON.
fn ieee39_study(
    cli: &Global,
    scenario: Option<&PathBuf>,
    data: Option<&PathBuf>,
    out: &Path,
) -> Result<serde_json::Value> {
    let text = scenario_text(cli, scenario, IEEE39_DEFAULT)?;
    let s = crate::scenario::network::Ieee39Scenario::from_toml_with(&text, &cli.limits)?;
    let data = match data {
        Some(p) => limits::read_input(p, &s.limits, limits::JSON_BYTES_PER_BYTE)?,
        None => IEEE39_DATA.to_string(),
    };
    let case = stmpc_plants::Case::from_json(&data)?;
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

/// `stmpc grid --network ieee39`: the 10-generator study.
pub fn ieee39_cmd(
    cli: &Global,
    scenario: Option<&PathBuf>,
    data: Option<&PathBuf>,
    out: &Path,
) -> Result<()> {
    let v = ieee39_study(cli, scenario, data, out)?;
    print_json(cli, &v)
}

/// `stmpc grid`: the single-generator study.
pub fn grid_cmd(
    cli: &Global,
    scenario: Option<&PathBuf>,
    out: &Path,
    paranoid: bool,
) -> Result<()> {
    let v = grid_study(cli, scenario, out, paranoid)?;
    print_json(cli, &v)
}

/// The single-generator study: its text report, and its summary as JSON. The scenario
/// is checked for the study (two states, one input, `[study]`) and the budget before
/// anything is computed or written.
fn grid_study(
    cli: &Global,
    scenario: Option<&PathBuf>,
    out: &Path,
    paranoid: bool,
) -> Result<serde_json::Value> {
    let s = load(cli, scenario)?;
    grid::check_scenario(&s)?;
    s.check_budget(scenario::Run::Grid)?;
    create_dir(out)?;
    let pb = bar(cli.quiet || cli.json, s.family.max_sets);
    let summary = grid::run(&s, out, paranoid, &|what, k, total| {
        staged(&pb, what, k, total)
    })?;
    pb.finish_and_clear();
    warn_unreached(&summary.unreached_points, summary.n_sets, &summary.status);
    emit(cli, &pb, &summary, || {
        let mut shown_summary = summary.clone();
        shown_summary.scenario = names::terminal(&summary.scenario);
        report::print_grid(&shown_summary, &shown(out));
    })
}

/// What `stmpc fleet` runs: a scenario file, a random fleet, or the thesis's fleet, and
/// how.
#[derive(Debug, Clone)]
pub struct FleetOptions {
    /// A fleet scenario file (default: the thesis's fleet).
    pub scenario: Option<PathBuf>,
    /// A random fleet of this many vehicles instead.
    pub random: Option<usize>,
    /// Classes of the random fleet.
    pub classes: usize,
    /// Seed of the random fleet.
    pub rng_seed: u64,
    /// Steps, replacing the scenario's.
    pub steps: Option<usize>,
    /// The traffic manager's rule, replacing the scenario's `fleet.tm_rule`.
    pub tm_rule: Option<vehicles::TmRule>,
    /// Also run the other rule on the same fleet and compare the waiting.
    pub compare: bool,
}

impl Default for FleetOptions {
    fn default() -> Self {
        FleetOptions {
            scenario: None,
            random: None,
            classes: 5,
            rng_seed: 1,
            steps: None,
            tm_rule: None,
            compare: false,
        }
    }
}

/// The fleet scenario of the command line: a file, a random fleet, or the thesis's.
fn fleet_scenario(cli: &Global, o: &FleetOptions) -> Result<vehicles::FleetScenario> {
    let (random, classes, rng_seed) = (o.random, o.classes, o.rng_seed);
    let Some(n) = random.filter(|_| o.scenario.is_none()) else {
        let text = scenario_text(cli, o.scenario.as_ref(), FLEET_DEFAULT)?;
        return Ok(vehicles::FleetScenario::from_toml_with(&text, &cli.limits)?);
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
    let mut s = random_fleet::random_fleet(n, classes, 400, 1000, rng_seed, 25.0);
    s.limits = lim;
    Ok(s)
}

/// `stmpc fleet`: a fleet scenario file, a random fleet, or the thesis's fleet.
pub fn fleet_cmd(
    cli: &Global,
    options: &FleetOptions,
    out: &Path,
    remote: Option<&crate::serve::fleet_client::Remote>,
) -> Result<()> {
    let v = fleet_study(cli, options, out, remote)?;
    print_json(cli, &v)
}

/// Runs the fleet of `s` (classes designed here, or by `remote`).
fn run_fleet(
    s: &vehicles::FleetScenario,
    remote: Option<&crate::serve::fleet_client::Remote>,
    pb: &ProgressBar,
) -> Result<traffic::FleetRun> {
    match remote {
        None => traffic::run(s, &|t| pb.set_position(t as u64)),
        Some(r) => {
            let designed = crate::serve::fleet_client::design_classes_remote(s, r, &mut |_, _| {})?;
            traffic::run_designed(s, designed, &|t| pb.set_position(t as u64))
        }
    }
}

/// The fleet study: its text report, and its summary as JSON; a fleet that spends most
/// steps in a wait-for cycle is warned about on stderr. With `remote`, a server designs
/// the classes ([`crate::serve::fleet_client`]). With `compare`, the other rule runs on
/// the same fleet too: the JSON gains `"comparison"` (the waiting summary of each rule,
/// this run's first), and `OUT/fleet_waiting.svg` shows both distributions.
fn fleet_study(
    cli: &Global,
    o: &FleetOptions,
    out: &Path,
    remote: Option<&crate::serve::fleet_client::Remote>,
) -> Result<serde_json::Value> {
    let mut s = fleet_scenario(cli, o)?;
    if let Some(t) = o.steps {
        s.fleet.steps = t;
    }
    if let Some(rule) = o.tm_rule {
        s.fleet.tm_rule = rule;
    }
    // the limits again with the steps of the command line, before anything is written
    s.validate()?;
    create_dir(out)?;
    let written = out.join("fleet_scenario.toml");
    std::fs::write(&written, toml::to_string(&s)?)
        .with_context(|| format!("writing {}", written.display()))?;
    let bar = |what: &str| {
        if cli.quiet || cli.json {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::new(s.fleet.steps as u64);
            b.set_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} steps")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b.set_message(what.to_string());
            b
        }
    };
    let pb = bar("fleet");
    let run = run_fleet(&s, remote, &pb)?;
    pb.finish_and_clear();
    fleet_files::write(&run, out, s.fleet.T_s)?;
    let other = if o.compare {
        let mut t = s.clone();
        t.fleet.tm_rule = match s.fleet.tm_rule {
            vehicles::TmRule::Fair => vehicles::TmRule::Seed,
            vehicles::TmRule::Seed => vehicles::TmRule::Fair,
        };
        let pb = bar(&format!("fleet, rule {}", t.fleet.tm_rule.name()));
        let r = run_fleet(&t, remote, &pb)?;
        pb.finish_and_clear();
        crate::output::waiting_figure::write(
            &out.join("fleet_waiting.svg"),
            &format!(
                "longest wait per vehicle, {} vehicles",
                run.summary.vehicles.len()
            ),
            &[&run.summary, &r.summary],
        )?;
        Some(r)
    } else {
        None
    };
    let w = &run.summary.waiting;
    if w.mostly_in_wait_cycles {
        warn(&format!(
            "starvation: {} of {} steps ({:.0} %) had a wait-for cycle (stopped vehicles each waiting on the next one's region); {} vehicles waited more than 50 steps in a row (`mostly_in_wait_cycles: true` in the JSON)",
            w.wait_cycle_steps,
            run.summary.steps,
            100.0 * w.wait_cycle_fraction,
            w.vehicles_waiting_over_50_steps.len()
        ));
    }
    if w.assumption_breaks > 0 && w.tm_rule == vehicles::TmRule::Fair {
        let b = &w.first_assumption_breaks[0];
        warn(&format!(
            "the bound on waiting assumes a clear move for every urgent vehicle; that failed {} times, first at step {}: vehicle {} (blocked by vehicle {}); see `first_assumption_breaks` in the JSON",
            w.assumption_breaks, b.step, b.vehicle, b.blocker
        ));
    }
    if !cli.json {
        let mut shown_summary = run.summary.clone();
        shown_summary.scenario = names::terminal(&run.summary.scenario);
        for c in &mut shown_summary.classes {
            c.name = names::terminal(&c.name);
        }
        for v in &mut shown_summary.vehicles {
            v.class = names::terminal(&v.class);
        }
        report::print_fleet(&shown_summary, s.fleet.T_s, &shown(out));
        if let Some(r) = &other {
            println!("compared on the same fleet:");
            report::print_waiting(&r.summary.waiting);
            println!("wrote {}/fleet_waiting.svg", shown(out).display());
        }
    }
    let mut v = serde_json::to_value(&run.summary)?;
    if let (Some(r), Some(obj)) = (&other, v.as_object_mut()) {
        obj.insert(
            "comparison".into(),
            serde_json::to_value([&run.summary.waiting, &r.summary.waiting])?,
        );
    }
    Ok(v)
}
