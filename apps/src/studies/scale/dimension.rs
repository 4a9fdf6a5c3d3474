//! `stmpc scale dimension`: the coupled benchmark systems of issue 13
//! ([`stmpc_plants::benchmarks::named`]: `chain3`, `vehicle4_coupled`, `generator4`,
//! `quad6`) and random stabilisable systems `n = 3…6`, each designed through the
//! engine's pipeline (LQR with `Q = I`, `R = I`, [`TerminalSpec::auto`]) and its family
//! computed on the Minkowski path (`Auto` where that is what it resolves to) under a
//! wall-time budget per run; for `n ≤ 4` the lifted path from the same `T⁰` runs in the
//! same study (after all the Minkowski runs), and the speed-up over the steps both
//! computed is reported.
//!
//! Every run is bounded: the family's [`FamilySettings::time_budget_s`] stops it between
//! steps and between the parts of a Minkowski step ([`FamilyStatus::Budget`]). The lifted
//! path's Fourier–Motzkin projection cannot be interrupted, so a run may overrun its
//! budget by one step (the real elapsed time is reported); a run still going at its
//! budget plus the larger of the budget and [`GRACE_S`] is abandoned (status `"abandoned"`, its thread left to
//! finish in the background until the process exits), so the study as a whole ends.
//!
//! Vertex counts per set are enumerated after the run (double description from the
//! minimal H-representation, [`DdPolytope::from_hpolytope`]), outside the timed family,
//! for sets of at most [`VERTEX_FACETS`] facets in `n ≤ 4` and while the run's vertex
//! time stays under [`VERTEX_S`]; otherwise they are left out (`null`). The inner
//! approximations of a facet budget carry their own vertex counts.

use super::{csv, median};
use crate::output::plot::{self, Series};
use anyhow::Result;
use serde::Serialize;
use std::path::Path;
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use stmpc_engine::design::{Design, Prepared, TerminalSpec};
use stmpc_engine::family::{
    Budget, Family, FamilyProgress, FamilySettings, FamilyStatus, InnerApproximation, PreMethod,
};
use stmpc_engine::LtiSystem;
use stmpc_geometry::{DdPolytope, HPolytope, Tolerance};

/// A run is abandoned once it has gone on past its budget by the budget or by this
/// many seconds, whichever is more.
pub const GRACE_S: f64 = 30.0;
/// Largest facet count of a set whose vertices are enumerated for the record.
pub const VERTEX_FACETS: usize = 4000;
/// Seconds of vertex enumeration allowed per run.
pub const VERTEX_S: f64 = 5.0;

/// What `stmpc scale dimension` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct DimensionSettings {
    /// Wall-time budget of each family run (one system, one path), seconds.
    pub budget_s: f64,
    /// Family length `N` of every run (`None`: each system's own, 20 for the random
    /// ones).
    pub steps: Option<usize>,
    /// Facet budget of the runs at `n ≥ 5` (`None`: every set exact, up to the
    /// system's facet cap).
    pub facet_budget: Option<usize>,
    /// Run the lifted path beside the Minkowski path at `n ≤ 4`.
    pub lifted: bool,
    /// RNG seed of the random systems.
    pub rng_seed: u64,
    /// Only the systems whose name contains this (`None`: all).
    pub only: Option<String>,
}

impl Default for DimensionSettings {
    fn default() -> Self {
        DimensionSettings {
            budget_s: 30.0,
            steps: None,
            facet_budget: None,
            lifted: true,
            rng_seed: 1,
            only: None,
        }
    }
}

/// One set of a run's family.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimensionSet {
    /// Its index `l`.
    pub index: usize,
    /// Facets of the stored `Tˡ`.
    pub facets: usize,
    /// Vertices of the stored `Tˡ` (`None`: not enumerated, see the module docs).
    pub vertices: Option<usize>,
    /// Seconds the step took (0 for `T⁰`).
    pub seconds: f64,
}

/// One family run: a system on one `Pre` path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimensionRun {
    /// The system (`chain3`, …, `random5_m2`).
    pub system: String,
    /// `"benchmark"` or `"random"`.
    pub kind: String,
    /// State dimension.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// The path asked for (`"minkowski"`, `"lifted"`).
    pub method: String,
    /// The path used (the family's; `"lifted"` also when the Minkowski path handed over).
    pub method_used: String,
    /// How `T⁰` was built (`"max_rpi"`, `"mrpi_outer"`).
    pub terminal: String,
    /// Facets of `T⁰`.
    pub terminal_facets: usize,
    /// The facet budget of the run, if any.
    pub facet_budget: Option<usize>,
    /// The time budget of the run, seconds.
    pub budget_s: f64,
    /// `N` asked for.
    pub steps_asked: usize,
    /// Steps done (`N` of the family).
    pub steps: usize,
    /// Why it stopped, in words (`"converged"`, `"reached N"`, `"budget (time …)"`,
    /// `"budget (facets …)"`, `"facet cap …"`, `"failed at …"`, `"abandoned …"`,
    /// `"error: …"`).
    pub status: String,
    /// The family's status as the engine gave it (`None` for an error or an abandoned
    /// run, whose sets are those reported before it was abandoned).
    pub family_status: Option<FamilyStatus>,
    /// Wall time of the family, seconds (the real elapsed time, also past the budget).
    pub total_s: f64,
    /// Median seconds per step (NaN when no step was done).
    pub median_step_s: f64,
    /// The first index the Minkowski path handed to the lifted path, if it did.
    pub lifted_from: Option<usize>,
    /// Every set `T⁰ … Tᴺ`.
    pub sets: Vec<DimensionSet>,
    /// The inner approximations under the facet budget.
    pub inner: Vec<InnerApproximation>,
}

/// The Minkowski path against the lifted path on one system, over the steps both did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimensionComparison {
    /// The system.
    pub system: String,
    /// Steps done on the Minkowski path.
    pub minkowski_steps: usize,
    /// Steps done on the lifted path.
    pub lifted_steps: usize,
    /// Steps both did (`min` of the two): the speed-up is over `T¹ … T^common`.
    pub common_steps: usize,
    /// Seconds of the Minkowski path over the common steps.
    pub minkowski_s: f64,
    /// Seconds of the lifted path over the common steps.
    pub lifted_s: f64,
    /// `lifted_s / minkowski_s` (NaN with no common step).
    pub speedup: f64,
    /// Both stopped after the same number of steps.
    pub same_steps: bool,
    /// The largest difference in facet count between the two paths' sets `T⁰ …
    /// T^common` (the lifted path's LP minimisation may keep or drop a facet that moves
    /// the set by less than the tolerance).
    pub facet_difference: usize,
}

/// What `stmpc scale dimension` returns (and prints with `--json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimensionStudy {
    /// Every run, in order.
    pub runs: Vec<DimensionRun>,
    /// The side-by-side comparisons (`n ≤ 4`).
    pub comparisons: Vec<DimensionComparison>,
    /// Wall time of the whole study, seconds.
    pub total_s: f64,
}

/// What [`dimension`] reports as it goes (each run as it ends, each comparison as
/// both of its runs have).
#[derive(Debug, Clone, Copy)]
pub enum DimensionEvent<'a> {
    /// A run ended.
    Run(&'a DimensionRun),
    /// Both runs of a system ended.
    Comparison(&'a DimensionComparison),
}

impl DimensionEvent<'_> {
    /// The event in words, one line per run, inner approximation or comparison (what
    /// `stmpc scale dimension` prints).
    pub fn lines(&self) -> Vec<String> {
        match self {
            DimensionEvent::Run(q) => {
                let handed = q.lifted_from.map(|l| format!(" (lifted from T^{l})"));
                let mut v = vec![format!(
                    "dimension: {:<16} n = {} m = {} {:<9} T⁰ {} ({} facets): N = {:>2} in {:>7.2} s, median {:>8.4} s/step, {} facets at the end, {}{}",
                    q.system, q.n, q.m, q.method, q.terminal, q.terminal_facets, q.steps,
                    q.total_s, q.median_step_s, q.sets.last().map_or(0, |s| s.facets),
                    q.status, handed.unwrap_or_default()
                )];
                v.extend(q.inner.iter().map(|a| {
                    format!(
                        "dimension: {:<16}   T^{} inner: {} facets / {} vertices of the {} {} / {}, volume ratio {:.3}",
                        q.system, a.index, a.facets, a.vertices, a.reference, a.exact_facets,
                        a.exact_vertices, a.volume_ratio
                    )
                }));
                v
            }
            DimensionEvent::Comparison(c) if c.common_steps == 0 => vec![format!(
                "dimension: {:<16} no step done by both paths (N = {} and {})",
                c.system, c.minkowski_steps, c.lifted_steps
            )],
            DimensionEvent::Comparison(c) => vec![format!(
                "dimension: {:<16} Minkowski {:.3} s against lifted {:.3} s over T¹…T^{} (N = {} and {}): {:.1}× faster, facet counts within {}",
                c.system, c.minkowski_s, c.lifted_s, c.common_steps, c.minkowski_steps,
                c.lifted_steps, c.speedup, c.facet_difference
            )],
        }
    }
}

/// A system of the study.
struct Case {
    name: String,
    kind: &'static str,
    sys: LtiSystem,
    sets: usize,
    facet_cap: usize,
}

fn cases(s: &DimensionSettings) -> Result<Vec<Case>> {
    let mut out: Vec<Case> = stmpc_plants::benchmarks::named()?
        .into_iter()
        .map(|b| Case {
            name: b.name.into(),
            kind: "benchmark",
            sys: b.sys,
            sets: b.sets,
            facet_cap: b.facet_cap,
        })
        .collect();
    for (n, m) in [(3, 1), (4, 2), (5, 2), (6, 3)] {
        out.push(Case {
            name: format!("random{n}_m{m}"),
            kind: "random",
            sys: stmpc_plants::benchmarks::random(n, m, s.rng_seed)?,
            sets: 20,
            facet_cap: 10_000,
        });
    }
    out.retain(|c| s.only.as_deref().is_none_or(|o| c.name.contains(o)));
    Ok(out)
}

/// `dimension`: every system of the module docs, its CSV (`dimension.csv`, one row per
/// set; `dimension_runs.csv`, one per run) and figures (`dimension.svg`: seconds per
/// step; `dimension_facets.svg`: facets per set) in `out`.
///
/// # Errors
/// Invalid settings, a random system that cannot be drawn, or files that cannot be
/// written (a design or family that fails is a run with an `"error: …"` status).
pub fn dimension(
    out: &Path,
    settings: &DimensionSettings,
    report: &mut dyn FnMut(DimensionEvent<'_>),
) -> Result<DimensionStudy> {
    anyhow::ensure!(
        settings.budget_s.is_finite() && settings.budget_s > 0.0,
        "--budget-s must be a positive number of seconds"
    );
    anyhow::ensure!(settings.steps != Some(0), "--steps must be ≥ 1");
    let start = Instant::now();
    let mut runs = Vec::new();
    // the Minkowski runs first, then the lifted ones (an abandoned lifted run keeps a
    // core busy until the process exits, so it should slow nothing but lifted runs)
    let mut lifted = Vec::new();
    for case in cases(settings)? {
        let n = case.sys.n();
        let budget = settings.facet_budget.filter(|_| n >= 5);
        let prepared = Design::new(case.sys.clone())
            .lqr(
                faer::Mat::identity(n, n),
                faer::Mat::identity(case.sys.m(), case.sys.m()),
            )
            .terminal(TerminalSpec::auto())
            .prepare();
        let prepared = match prepared {
            Ok(p) => p,
            Err(e) => {
                let run = failed_run(&case, settings, budget, format!("error: {e}"));
                report(DimensionEvent::Run(&run));
                runs.push(run);
                continue;
            }
        };
        let terminal = serde_json::to_value(&prepared.terminal.method)?["method"]
            .as_str()
            .unwrap_or("?")
            .to_string();
        let mut run = family_run(&case, &prepared, PreMethod::Minkowski, budget, settings);
        run.terminal.clone_from(&terminal);
        run.terminal_facets = prepared.terminal.facets;
        report(DimensionEvent::Run(&run));
        if settings.lifted && n <= 4 {
            lifted.push((case, prepared, runs.len()));
        }
        runs.push(run);
    }
    lifted.sort_by_key(|(c, _, _)| (c.sys.n(), c.sys.m()));
    let mut comparisons = Vec::new();
    for (case, prepared, at) in lifted {
        let mut run = family_run(&case, &prepared, PreMethod::Lifted, None, settings);
        run.terminal.clone_from(&runs[at].terminal);
        run.terminal_facets = runs[at].terminal_facets;
        report(DimensionEvent::Run(&run));
        let c = compare(&runs[at], &run);
        report(DimensionEvent::Comparison(&c));
        comparisons.push(c);
        runs.push(run);
    }
    let study = DimensionStudy {
        runs,
        comparisons,
        total_s: start.elapsed().as_secs_f64(),
    };
    write(out, &study)?;
    Ok(study)
}

/// The run's settings: the path, `N`, the budgets.
fn family_settings(
    case: &Case,
    method: PreMethod,
    budget: Option<usize>,
    s: &DimensionSettings,
) -> FamilySettings {
    FamilySettings {
        method,
        facet_cap: case.facet_cap,
        facet_budget: budget,
        time_budget_s: Some(s.budget_s),
        ..FamilySettings::fixed(s.steps.unwrap_or(case.sets))
    }
}

/// One family run on its own thread, abandoned at `budget + max(budget, GRACE_S)`.
fn family_run(
    case: &Case,
    prepared: &Prepared,
    method: PreMethod,
    budget: Option<usize>,
    s: &DimensionSettings,
) -> DimensionRun {
    let fs = family_settings(case, method, budget, s);
    let mut run = failed_run(case, s, budget, String::new());
    run.method = method_name(method);
    let (tx, rx) = mpsc::channel();
    let prepared = prepared.with_family(fs);
    // the sets as they come, for a run that has to be abandoned
    let seen = Arc::new(Mutex::new(vec![DimensionSet {
        index: 0,
        facets: prepared.terminal.set.n_rows(),
        vertices: None,
        seconds: 0.0,
    }]));
    let sink = Arc::clone(&seen);
    let clock = Instant::now();
    let spawned = std::thread::Builder::new()
        .name(format!("dimension-{}", case.name))
        .spawn(move || {
            let mut last = 0.0;
            let r = prepared.compute_family_with(&mut |p: &FamilyProgress<'_>| {
                if let Ok(mut v) = sink.lock() {
                    v.push(DimensionSet {
                        index: p.index,
                        facets: p.facets,
                        vertices: None,
                        seconds: p.elapsed - last,
                    });
                }
                last = p.elapsed;
                true
            });
            let _ = tx.send((r, clock.elapsed().as_secs_f64()));
        });
    if let Err(e) = spawned {
        run.status = format!("error: no thread: {e}");
        return run;
    }
    // a budget beyond what a Duration holds (1e308 s) waits without a limit, as the
    // family's own budget then does (recv_timeout falls back to recv past the clock)
    let hard =
        Duration::try_from_secs_f64(s.budget_s + s.budget_s.max(GRACE_S)).unwrap_or(Duration::MAX);
    match rx.recv_timeout(hard) {
        Ok((Ok(fam), total_s)) => fill(&mut run, &fam, total_s),
        Ok((Err(e), total_s)) => {
            run.total_s = total_s;
            run.status = format!("error: {e}");
        }
        Err(_) => {
            run.total_s = clock.elapsed().as_secs_f64();
            run.sets = seen.lock().map(|v| v.clone()).unwrap_or_default();
            run.steps = run.sets.len().saturating_sub(1);
            run.median_step_s = median(
                &mut run
                    .sets
                    .iter()
                    .skip(1)
                    .map(|s| s.seconds)
                    .collect::<Vec<_>>(),
            );
            run.status = format!(
                "abandoned: T^{} still running after {:.0} s (budget {} s)",
                run.steps + 1,
                run.total_s,
                s.budget_s
            );
        }
    }
    run
}

fn method_name(m: PreMethod) -> String {
    serde_json::to_value(m)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{m:?}"))
}

/// A run with nothing computed yet (or an error before the family).
fn failed_run(
    case: &Case,
    s: &DimensionSettings,
    budget: Option<usize>,
    status: String,
) -> DimensionRun {
    DimensionRun {
        system: case.name.clone(),
        kind: case.kind.into(),
        n: case.sys.n(),
        m: case.sys.m(),
        method: "minkowski".into(),
        method_used: String::new(),
        terminal: String::new(),
        terminal_facets: 0,
        facet_budget: budget,
        budget_s: s.budget_s,
        steps_asked: s.steps.unwrap_or(case.sets),
        steps: 0,
        status,
        family_status: None,
        total_s: 0.0,
        median_step_s: f64::NAN,
        lifted_from: None,
        sets: Vec::new(),
        inner: Vec::new(),
    }
}

/// The run's record from its family.
fn fill(run: &mut DimensionRun, fam: &Family, total_s: f64) {
    run.method_used = method_name(if fam.lifted_from.is_some() {
        PreMethod::Lifted
    } else {
        fam.method
    });
    run.steps = fam.n();
    run.total_s = total_s;
    run.status = status_words(&fam.status);
    run.family_status = Some(fam.status.clone());
    run.median_step_s = median(&mut fam.seconds[1..].to_vec());
    run.lifted_from = fam.lifted_from;
    let vertices = vertex_counts(&fam.sets, run.method == "minkowski", fam.tolerance());
    run.sets = fam
        .sets
        .iter()
        .zip(&fam.seconds)
        .enumerate()
        .map(|(index, (set, &seconds))| DimensionSet {
            index,
            facets: set.n_rows(),
            vertices: vertices.get(index).copied().flatten(),
            seconds,
        })
        .collect();
    run.inner = fam.inner.clone();
}

/// Vertices of each set within the limits of the module docs (`None` past them, and
/// for every set when `enumerate` is false: the lifted run's sets are the Minkowski
/// run's).
fn vertex_counts(sets: &[HPolytope], enumerate: bool, tol: &Tolerance) -> Vec<Option<usize>> {
    let clock = Instant::now();
    sets.iter()
        .map(|s| {
            let small = s.n_rows() <= VERTEX_FACETS && s.dim() <= 4;
            (enumerate && small && clock.elapsed().as_secs_f64() < VERTEX_S)
                .then(|| DdPolytope::from_hpolytope(s, tol).ok())
                .flatten()
                .map(|d| d.n_vertices())
        })
        .collect()
}

/// The family status in words.
pub fn status_words(s: &FamilyStatus) -> String {
    match s {
        FamilyStatus::ReachedN => "reached N".into(),
        FamilyStatus::ContainsTarget => "contains target".into(),
        FamilyStatus::TargetNotReached => "target not reached".into(),
        FamilyStatus::Converged => "converged".into(),
        FamilyStatus::FacetCap { facets } => format!("facet cap ({facets} facets)"),
        FamilyStatus::NotNested { index, margin } => {
            format!("not nested at T^{index} (margin {margin:.2e})")
        }
        FamilyStatus::Failed { index, error } => format!("failed at T^{index}: {error}"),
        FamilyStatus::Interrupted => "interrupted".into(),
        FamilyStatus::Budget { which, index } => match which {
            Budget::Time { limit_s, elapsed_s } => {
                format!("budget (time: {limit_s} s, {elapsed_s:.1} s at T^{index})")
            }
            Budget::Facets {
                budget,
                exact_facets,
                exact_vertices: 0,
                ..
            } => format!("budget (facets: {budget}, exact T^{index} has {exact_facets})"),
            Budget::Facets {
                budget,
                exact_facets,
                exact_vertices,
                ..
            } => format!(
                "budget (facets: {budget}, exact T^{index} has {exact_facets}, {exact_vertices} vertices)"
            ),
        },
    }
}

/// The two runs of one system side by side over their common steps.
fn compare(mk: &DimensionRun, li: &DimensionRun) -> DimensionComparison {
    let common = mk.steps.min(li.steps);
    let secs = |r: &DimensionRun| r.sets.iter().skip(1).take(common).map(|s| s.seconds).sum();
    let (minkowski_s, lifted_s): (f64, f64) = (secs(mk), secs(li));
    let facet_difference = mk
        .sets
        .iter()
        .zip(&li.sets)
        .take(common + 1)
        .map(|(a, b)| a.facets.abs_diff(b.facets))
        .max()
        .unwrap_or(0);
    DimensionComparison {
        system: mk.system.clone(),
        minkowski_steps: mk.steps,
        lifted_steps: li.steps,
        common_steps: common,
        minkowski_s,
        lifted_s,
        speedup: if common > 0 {
            lifted_s / minkowski_s
        } else {
            f64::NAN
        },
        same_steps: mk.steps == li.steps,
        facet_difference,
    }
}

fn opt(v: Option<usize>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// The CSV files and the two figures.
fn write(out: &Path, study: &DimensionStudy) -> Result<()> {
    let mut per_set = Vec::new();
    for r in &study.runs {
        for s in &r.sets {
            per_set.push(vec![
                r.system.clone(),
                r.method.clone(),
                s.index.to_string(),
                s.facets.to_string(),
                opt(s.vertices),
                format!("{:.6}", s.seconds),
            ]);
        }
    }
    csv(
        &out.join("dimension.csv"),
        "system,method,index,facets,vertices,seconds",
        &per_set,
    )?;
    let rows: Vec<Vec<String>> = study
        .runs
        .iter()
        .map(|r| {
            vec![
                r.system.clone(),
                r.n.to_string(),
                r.m.to_string(),
                r.method.clone(),
                r.method_used.clone(),
                r.terminal.clone(),
                r.terminal_facets.to_string(),
                opt(r.facet_budget),
                r.steps.to_string(),
                format!("{:.3}", r.total_s),
                format!("{:.5}", r.median_step_s),
                r.sets
                    .last()
                    .map(|s| s.facets.to_string())
                    .unwrap_or_default(),
                opt(r.lifted_from),
                format!("\"{}\"", r.status.replace('"', "'")),
            ]
        })
        .collect();
    csv(
        &out.join("dimension_runs.csv"),
        "system,n,m,method,method_used,terminal,terminal_facets,facet_budget,steps,total_s,median_step_s,last_facets,lifted_from,status",
        &rows,
    )?;
    // One figure per question, each with a legend (at most plot::MAX_LEGEND series):
    // every system on the Minkowski path, and the systems run on both paths side by side.
    let lifted: Vec<&str> = study
        .runs
        .iter()
        .filter(|r| r.method == "lifted")
        .map(|r| r.system.as_str())
        .collect();
    let series = |f: &dyn Fn(&DimensionSet) -> f64,
                  from: usize,
                  keep: &dyn Fn(&DimensionRun) -> bool|
     -> Vec<Series> {
        study
            .runs
            .iter()
            .filter(|r| r.steps > 0 && keep(r))
            .map(|r| {
                Series::new(
                    format!("{} ({})", r.system, r.method),
                    r.sets
                        .iter()
                        .skip(from)
                        .map(|s| (s.index as f64, f(s).max(1e-6)))
                        .collect(),
                )
            })
            .collect()
    };
    let minkowski = |r: &DimensionRun| r.method != "lifted";
    let both = |r: &DimensionRun| lifted.contains(&r.system.as_str());
    plot::lines_log(
        &out.join("dimension.svg"),
        "seconds per Pre step (Minkowski path)",
        "set index l",
        "seconds for Tˡ",
        &series(&|s| s.seconds, 1, &minkowski),
    )?;
    plot::lines_log(
        &out.join("dimension_lifted.svg"),
        "seconds per Pre step, both paths from the same T⁰",
        "set index l",
        "seconds for Tˡ",
        &series(&|s| s.seconds, 1, &both),
    )?;
    plot::lines_log(
        &out.join("dimension_facets.svg"),
        "facets per set (Minkowski path)",
        "set index l",
        "facets of Tˡ",
        &series(&|s| s.facets as f64, 0, &minkowski),
    )?;
    Ok(())
}
