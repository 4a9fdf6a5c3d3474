//! The single-generator study (section 3.3): ST-MPC against the competitor of the seed's
//! reference \[34\], `u = sat(−α(δ − δ*) − βω, ±6)` with α = 2.5, β = 0.8 and δ in radians
//! (`study.competitor_reading`, [`crate::scenario::single::CompetitorReading`]), on the
//! same model, sampling and disturbance realisations.
//!
//! * the showcase run from `x₀` (Figs. 3.3.1, 3.3.2);
//! * Table 3.3.1: `runs` seeded runs from random `x₀ ∈ DoA` with random disturbances,
//!   worst-case `t_s` and `e_s = Σ‖x(k) − x_eq‖₂ / N_p` over `N_p = steps`;
//! * `border` initial states on the DoA border (Figs. 3.3.3, 3.3.4);
//! * the bound `t_s ≤ N·T_s` (eq. (47)) checked on every ST-MPC run.
//!
//! Times are in seconds at the system's own sampling time (`[system]` given as `A_c`,
//! `B_c`, `T_s`). A system given in discrete form (`A`, `B`) has no `T_s`: its times are
//! step counts, the figures' axes and the CSV's first column say `step`, the time
//! figures show the whole run instead of the first 60 s, and the summary has
//! `"time_in_steps": true`.
//!
//! Both controllers act on the same linear model, the engine's
//! [`stmpc_engine::simulate::LinearPlant`] in its closed loop (the seed's competitor
//! numbers come from the nonlinear machine with its own compensation, so the two are not
//! comparable).
//!
//! The files are written by [`crate::output::grid_files`].

use crate::output::grid_files::{self, BorderFigures, Figures};
use crate::scenario::single::{Run, Scenario};
use crate::studies::design::{design, Designed};
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use stmpc_engine::plant::{ClosedLoop, FnPolicy};
use stmpc_engine::simulate::{
    metrics, sample_states, simulate, DisturbanceSource, LinearPlant, Trajectory,
};
use stmpc_engine::terminal::TerminalMethod;
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::{HPolytope, Support, Tolerance};

/// One Monte Carlo run: ST-MPC `(t_s, e_s)`, competitor `(t_s, e_s)`, ST-MPC
/// `[state, input]` violations and largest index increase.
type RunRow = (Option<f64>, f64, Option<f64>, f64, [usize; 2], i64);

/// The worst cases of one controller over the Monte Carlo runs.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Worst {
    /// Worst time to transient stability `t_s` (s, or steps with `time_in_steps`).
    pub t_s: f64,
    /// Worst mean deviation `e_s = Σ‖x(k) − x_eq‖₂ / N_p`.
    pub e_s: f64,
}

/// Constraint violations counted over runs.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Violations {
    /// Steps with `x ∉ X`.
    pub state: usize,
    /// Steps with `u ∉ U`.
    pub input: usize,
}

/// `t_s` of the two controllers from one initial state (None: never settled).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Settling {
    /// ST-MPC.
    pub stmpc: Option<f64>,
    /// The competitor \[34\].
    pub competitor: Option<f64>,
}

/// Worst cases over the Monte Carlo runs (Table 3.3.1).
#[derive(Debug, Clone, Serialize)]
pub struct Table {
    /// Runs.
    pub runs: usize,
    /// ST-MPC: worst `t_s` and worst `e_s`.
    pub stmpc: Worst,
    /// Competitor: worst `t_s` over the runs that settled and worst `e_s`.
    pub competitor: Worst,
    /// Competitor runs that never settled within `N_p` steps.
    pub competitor_never: usize,
    /// Whether every ST-MPC run settled within `N·T_s` (eq. (47)).
    pub bound_holds: bool,
    /// Constraint violations over all ST-MPC runs.
    pub violations: Violations,
    /// Largest index increase over all ST-MPC runs (negative or 0: never increased).
    pub max_index_increase: i64,
}

/// One border run.
#[derive(Debug, Clone, Serialize)]
pub struct BorderRun {
    /// The initial state (on the border of `Tᴺ`, scaled by 0.999).
    pub x0: Vec<f64>,
    /// `t_s` of ST-MPC and of the competitor (s; None: never).
    pub t_s: Settling,
}

/// What the study reports.
#[derive(Debug, Clone, Serialize)]
pub struct GridSummary {
    /// Scenario name.
    pub scenario: String,
    /// mRPI α.
    pub alpha: f64,
    /// Terms `s`.
    pub s: usize,
    /// Accuracy ε of the mRPI approximation.
    pub epsilon: f64,
    /// Facets of T⁰.
    pub terminal_facets: usize,
    /// `N` computed.
    pub n_sets: usize,
    /// Stopping status, in words (the family status's `Display`).
    pub status: String,
    /// Family time, seconds.
    pub family_seconds: f64,
    /// `l` with `x₀ ∈ Tˡ` (seed: 92).
    pub x0_index: Option<usize>,
    /// Time to transient stability (x in Ξ from then on), seconds: ST-MPC.
    pub t_s_stmpc: Option<f64>,
    /// Same for the competitor.
    pub t_s_competitor: Option<f64>,
    /// The bound `N·T_s`.
    pub t_s_bound: f64,
    /// The times above are step counts, not seconds (a system without `T_s`; module
    /// docs); written only when true.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub time_in_steps: bool,
    /// Table 3.3.1.
    pub table: Option<Table>,
    /// Border runs.
    pub border: Vec<BorderRun>,
    /// Whether `Tᴺ` holds every `family.contains_points` target: `None` when the
    /// scenario gives none, `false` when the family stopped (converged, facet cap, `N`)
    /// without them — a warning, not an error ([`unreached_points`] lists them).
    pub targets_reached: Option<bool>,
    /// The `family.contains_points` targets that `Tᴺ` does not hold.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unreached_points: Vec<Vec<f64>>,
    /// The scenario is the built-in seed scenario (`apps/scenarios/grid.toml`): only
    /// then does the text report print the seed's numbers beside ours and the figures
    /// the seed's figure numbers.
    pub seed_scenario: bool,
}

/// Whether `s` is the built-in seed scenario (its `[limits]` aside).
pub fn is_seed_scenario(s: &Scenario) -> bool {
    Scenario::from_toml(crate::scenario::GRID_DEFAULT).is_ok_and(|mut seed| {
        seed.limits = s.limits;
        seed == *s
    })
}

/// The `family.contains_points` targets outside `Tᴺ` (none when the scenario gives no
/// target or the family holds them all, within the family's tolerance).
pub fn unreached_points(s: &Scenario, last: &HPolytope, tol: &Tolerance) -> Vec<Vec<f64>> {
    s.family
        .contains_points
        .iter()
        .filter(|p| !last.contains_tol(p, tol))
        .cloned()
        .collect()
}

/// The checks of the grid study before anything is computed: the scenario must give
/// `[study]` and a generator, two states (δ, ω: the figures, the border rays and the
/// competitor `u = sat(−α(δ − δ*) − βω)` use both) and one input.
///
/// # Errors
/// A [`ScenarioError`](crate::scenario::single::ScenarioError) naming the field:
/// `study`, the system's `A`/`A_c` for `n ≠ 2`, its `B`/`B_c` for `m ≠ 1`.
pub fn check_scenario(s: &Scenario) -> Result<(), crate::scenario::single::ScenarioError> {
    use crate::scenario::single::ScenarioError;
    let (n, m) = s.validate()?;
    let dynamics = &s.system.dynamics;
    let (a, b) = if dynamics.A.is_some() {
        ("system.A", "system.B")
    } else {
        ("system.A_c", "system.B_c")
    };
    let refuse = |path: &str, reason: String| ScenarioError {
        path: path.to_string(),
        reason,
    };
    if n != 2 {
        return Err(refuse(
            a,
            format!("the grid study needs 2 states (δ, ω), found {n} (use `stmpc family` for other systems)"),
        ));
    }
    if m != 1 {
        return Err(refuse(
            b,
            format!("the grid study needs 1 input (u_c), found {m} (use `stmpc family` for other systems)"),
        ));
    }
    if s.study.is_none() {
        return Err(refuse(
            "study",
            "the grid study needs [study] with x0 and steps".into(),
        ));
    }
    Ok(())
}

/// The competitor on the linear model with the disturbances `dist` (those of the ST-MPC
/// run it is compared with): `u = sat(−α(δ − δ*) − βω)` to the bounds of `U`, through
/// the engine's closed loop.
fn competitor(
    d: &Designed,
    gains: [f64; 2],
    x0: &[f64],
    dist: &[Vec<f64>],
) -> Result<Trajectory, EngineError> {
    let u_set = d.sys.u_set();
    let (lo, hi) = (
        -u_set.support(&[-1.0]).map_or(f64::INFINITY, |s| s.0),
        u_set.support(&[1.0]).map_or(f64::INFINITY, |s| s.0),
    );
    let source = DisturbanceSource::Sequence {
        values: dist.to_vec(),
    };
    let mut plant = LinearPlant::new(&d.sys, x0)?.with_disturbance(&source)?;
    let mut law = FnPolicy(|x: &[f64]| {
        Ok::<_, EngineError>(vec![(-gains[0] * x[0] - gains[1] * x[1]).clamp(lo, hi)])
    });
    let run = ClosedLoop::new(dist.len()).run(&mut plant, &mut law)?;
    Ok(Trajectory {
        y: run.y,
        x: run.x,
        u: run.u,
        d: plant.into_disturbances(),
        index: Vec::new(),
        mode: Vec::new(),
    })
}

/// The study's clock: seconds at the system's `T_s`, or steps for a system without one
/// (module docs).
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    ts: Option<f64>,
}

impl Clock {
    fn of(sys: &LtiSystem) -> Self {
        Clock {
            ts: sys.sampling_time(),
        }
    }

    /// The time of step `k`.
    pub fn at(self, k: usize) -> f64 {
        k as f64 * self.ts.unwrap_or(1.0)
    }

    /// The time axis of the figures.
    pub fn axis(self) -> &'static str {
        if self.ts.is_some() {
            "t [s]"
        } else {
            "step"
        }
    }

    /// The CSV's first column.
    pub fn column(self) -> &'static str {
        if self.ts.is_some() {
            "t"
        } else {
            "step"
        }
    }

    /// States shown in the time figures: the first 60 s as in the seed's figures (the
    /// CSV holds the whole run), or the whole run.
    pub fn shown(self) -> usize {
        self.ts
            .map_or(usize::MAX, |ts| (60.0 / ts).round() as usize + 1)
    }

    /// States shown in the border figures (the first 60 s, or the whole run).
    pub fn shown_border(self) -> usize {
        self.ts.map_or(usize::MAX, |ts| (60.0 / ts) as usize)
    }
}

/// Runs the study, writing CSV, JSON and SVG figures into `out`; `progress(k, total)`
/// is called per family set and per Monte Carlo run.
/// With `paranoid`, every on-line decision is re-checked (`x⁺ ∈ T̃ˡ⁻¹` by the linear
/// scan, `u ∈ U`), and a failed check stops the study with the offending state.
pub fn run(
    s: &Scenario,
    out: &std::path::Path,
    paranoid: bool,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<GridSummary> {
    check_scenario(s)?;
    let study = s
        .study
        .as_ref()
        .context("study: the grid study needs [study] x0 and steps")?;
    s.check_budget(Run::Grid)?;
    let seed_scenario = is_seed_scenario(s);
    let mut d: Designed = design(s, &mut |l, _| progress("family", l, s.family.max_sets))?;
    d.ctrl = d.ctrl.clone().with_paranoid(paranoid);
    let clock = Clock::of(&d.sys);
    let fam = d.ctrl.family();
    let (alpha, sv, eps) = match d.t0.method {
        TerminalMethod::MrpiOuter {
            alpha, s, epsilon, ..
        } => (alpha, s, epsilon),
        _ => (f64::NAN, 0, f64::NAN),
    };
    let x0_index = d.ctrl.membership_index(&study.x0);
    if x0_index.is_none() {
        let err = d.ctrl.step(&study.x0).err().map_or_else(
            || "outside the domain of attraction".to_string(),
            |e| e.to_string(),
        );
        anyhow::bail!("study.x0: {err}");
    }
    let xi = match &s.terminal.region {
        Some(r) => HPolytope::from_box(&r.lo, &r.hi)?,
        None => d.sys.x_set().clone(),
    };
    let gains = study.competitor_gains();
    // ST-MPC and the competitor from `x0` under one uniform disturbance realisation
    let both = |x0: &[f64], seed: u64| -> Result<(Trajectory, Trajectory)> {
        let a = simulate(
            &d.ctrl,
            x0,
            study.steps,
            &DisturbanceSource::Uniform { rng_seed: seed },
        )?;
        let b = competitor(&d, gains, x0, &a.d)?;
        Ok((a, b))
    };
    let settle = |tr: &Trajectory| metrics(&d.ctrl, tr, Some(&xi)).t_s.map(|k| clock.at(k));
    // the showcase run: one disturbance realisation for both controllers
    let (tr, comp) = both(&study.x0, study.rng_seed)?;
    let (t_s_stmpc, t_s_competitor) = (settle(&tr), settle(&comp));
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    grid_files::write_timeseries(out, clock, &tr, &comp)?;

    // Table 3.3.1
    let table = if study.runs > 0 {
        let done = std::sync::atomic::AtomicUsize::new(0);
        let rows: Vec<RunRow> = (0..study.runs)
            .into_par_iter()
            .map(|k| -> Result<_> {
                let seed = study.rng_seed.wrapping_add(1 + k as u64);
                let x0 = sample_states(&fam.sets[fam.n()], 1, seed)?.remove(0);
                let (a, b) = both(&x0, seed)?;
                let (ma, mb) = (
                    metrics(&d.ctrl, &a, Some(&xi)),
                    metrics(&d.ctrl, &b, Some(&xi)),
                );
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                progress("Monte Carlo", n + 1, study.runs);
                Ok((
                    ma.t_s.map(|t| clock.at(t)),
                    ma.e_s,
                    mb.t_s.map(|t| clock.at(t)),
                    mb.e_s,
                    [ma.state_violations, ma.input_violations],
                    ma.max_index_increase,
                ))
            })
            .collect::<Result<_>>()?;
        let worst = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, f64::max);
        let bound = clock.at(fam.n());
        Some(Table {
            runs: study.runs,
            stmpc: Worst {
                t_s: worst(&mut rows.iter().map(|r| r.0.unwrap_or(f64::INFINITY))),
                e_s: worst(&mut rows.iter().map(|r| r.1)),
            },
            competitor: Worst {
                t_s: worst(&mut rows.iter().filter_map(|r| r.2)),
                e_s: worst(&mut rows.iter().map(|r| r.3)),
            },
            competitor_never: rows.iter().filter(|r| r.2.is_none()).count(),
            bound_holds: rows.iter().all(|r| r.0.is_some_and(|t| t <= bound + 1e-9)),
            violations: rows.iter().fold(Violations::default(), |a, r| Violations {
                state: a.state + r.4[0],
                input: a.input + r.4[1],
            }),
            max_index_increase: rows.iter().map(|r| r.5).max().unwrap_or(0),
        })
    } else {
        None
    };

    // border states: rays from the equilibrium to the boundary of Tᴺ
    let top = &fam.sets[fam.n()];
    let mut border = Vec::new();
    let mut border_figures = BorderFigures::default();
    for j in 0..study.border {
        let th = std::f64::consts::TAU * j as f64 / study.border as f64;
        let dir = [th.cos() * 200.0, th.sin() * 60.0];
        // largest t with t·dir ∈ Tᴺ: min over rows with a·dir > 0 of b / (a·dir)
        let t = (0..top.n_rows())
            .filter_map(|i| {
                let a = top.row(i);
                let ad = a[0] * dir[0] + a[1] * dir[1];
                (ad > 0.0).then(|| top.b()[i] / ad)
            })
            .fold(f64::INFINITY, f64::min);
        let x0 = vec![0.999 * t * dir[0], 0.999 * t * dir[1]];
        let seed = study.rng_seed.wrapping_add(100_000 + j as u64);
        let (a, b) = both(&x0, seed)?;
        border.push(BorderRun {
            x0: x0.clone(),
            t_s: Settling {
                stmpc: settle(&a),
                competitor: settle(&b),
            },
        });
        border_figures.push(j, &x0, &a, &b, clock);
    }

    grid_files::write_figures(
        out,
        Figures {
            fam,
            x0: &study.x0,
            tr: &tr,
            comp: &comp,
            clock,
            seed_scenario,
            border: border_figures,
        },
    )?;
    let summary = GridSummary {
        scenario: s.name.clone(),
        alpha,
        s: sv,
        epsilon: eps,
        terminal_facets: d.t0.facets,
        n_sets: fam.n(),
        status: fam.status.to_string(),
        family_seconds: d.family_seconds,
        x0_index,
        t_s_stmpc,
        t_s_competitor,
        t_s_bound: clock.at(fam.n()),
        time_in_steps: clock.ts.is_none(),
        table,
        border,
        targets_reached: (!s.family.contains_points.is_empty())
            .then(|| unreached_points(s, &fam.sets[fam.n()], fam.tolerance()).is_empty()),
        unreached_points: unreached_points(s, &fam.sets[fam.n()], fam.tolerance()),
        seed_scenario,
    };
    grid_files::write_summary(out, &summary)?;
    Ok(summary)
}
