//! The recursion `Tˡ = Pre(Tˡ⁻¹ ⊖ D) ∩ X` and its stopping rules ([`controllable_family`]),
//! and one step on its own ([`one_step`]).

use super::inner::{inner_approximation, InnerApproximation, Reach, Reference};
use super::lifted::LiftedStep;
use super::minkowski::MinkowskiStep;
use super::planar::PlanarPre;
use super::product::ProductStep;
use super::Shape;
use super::{
    Budget, Family, FamilyFailure, FamilyProgress, FamilySettings, FamilyStatus, InnerMode,
    PreMethod, PreStep, StepHooks,
};
use crate::blocks::split_blocks;
use crate::progress::{Progress, StageFeed, StageProgress};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use std::time::Instant;
use stmpc_geometry::ops::containment::containment_margin;
use stmpc_geometry::ops::minimize::minimized;
use stmpc_geometry::ops::pontryagin::pontryagin_rhs;
use stmpc_geometry::planar;
use stmpc_geometry::Context;
use stmpc_geometry::{DdPolytope, Deadline, GeometryError, HPolytope, Tolerance};

/// Computes the family from `T⁰` (in the same coordinates as `X`).
///
/// The parallel parts (minimisations, Pontryagin differences, containment margins) run
/// in a pool of `settings.numerics.threads` threads when that is set; every report to
/// `progress` ([`Progress::set`], and [`Progress::stage`] when it wants them) is made on
/// the calling thread.
///
/// # Errors
/// Setup errors only: invalid settings, `T⁰` of the wrong dimension or empty, a method
/// that does not apply, or a thread pool that cannot be started. Failures during the
/// recursion are reported as [`FamilyStatus::Failed`] with the sets computed so far.
pub fn controllable_family(
    sys: &LtiSystem,
    t0: &HPolytope,
    settings: &FamilySettings,
    progress: &mut dyn Progress,
) -> Result<Family> {
    controllable_family_resumed(sys, t0, settings, None, progress)
}

/// The sets of a family computed before an interruption (e.g. checkpointed by a
/// service that was killed): `T⁰ … Tˡ` and `T̃⁰ … T̃ˡ⁻¹`, with their seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyPrefix {
    /// `T⁰ … Tˡ`.
    pub sets: Vec<HPolytope>,
    /// `T̃⁰ … T̃ˡ⁻¹`.
    pub targets: Vec<HPolytope>,
    /// Seconds per set (`seconds[0]` for `T⁰`).
    pub seconds: Vec<f64>,
}

/// [`controllable_family`] continued from a [`FamilyPrefix`]: the recursion restarts at
/// `Tˡ` (recomputed from `Tˡ⁻¹`, so the stopping rules see it as in an uninterrupted
/// run; every set before it is taken as it is, after the step `Tˡ⁻² → Tˡ⁻¹` is computed
/// again to recover the exact shape an uninterrupted run carries, and must give
/// `Tˡ⁻¹` bit for bit). The recursion is deterministic, so the result equals an
/// uninterrupted run's bit for bit (but for the seconds). A prefix is used only on the
/// paths whose steps depend on the previous set alone (planar and lifted, without a
/// facet budget); a prefix that does not fit — another `T⁰` (bit for bit, after
/// minimisation), mismatched lengths, more sets than `max_sets`, a last step that does
/// not replay bit for bit — or a path that carries more state between steps (Minkowski,
/// product, any facet budget) is ignored and the family computed from `T⁰`, which
/// equals the uninterrupted family at the cost of the recomputation.
///
/// # Errors
/// As [`controllable_family`].
pub fn controllable_family_resumed(
    sys: &LtiSystem,
    t0: &HPolytope,
    settings: &FamilySettings,
    prefix: Option<FamilyPrefix>,
    progress: &mut dyn Progress,
) -> Result<Family> {
    settings.validate_for(sys.n())?;
    if t0.dim() != sys.n() {
        return Err(EngineError::Shape {
            what: "T⁰ (dimension)",
            expected_rows: sys.n(),
            expected_cols: 1,
            rows: t0.dim(),
            cols: 1,
        });
    }
    let workers = Workers::new(settings.numerics.threads, progress)?;
    if progress.wants_stages() {
        progress.stage(&StageProgress {
            index: 0,
            stage: "minimising T⁰",
            done: 0,
            total: 1,
        });
    }
    let start = Instant::now();
    let deadline = settings.deadline(start);
    let minimized = workers.run(progress, || {
        minimized(t0, Context::new(&Tolerance::DEFAULT).until(&deadline))
    });
    let t0 = match minimized {
        Ok(t0) => t0,
        // stopped before T¹: the family of T⁰ alone, saying why
        Err(GeometryError::Interrupted { .. }) => {
            return Ok(stopped_before(t0, settings, &deadline, start))
        }
        Err(e) => return Err(e.into()),
    };
    let (method, stepper) = workers.run(progress, || -> Result<_> {
        let method = resolve_method(sys, &t0, settings.method)?;
        let stepper = stepper(sys, &t0, method, settings)?;
        Ok((method, stepper))
    })?;
    let prefix = prefix.filter(|p| {
        resumable(method, settings)
            && p.sets.first() == Some(&t0)
            && p.targets.len() + 1 == p.sets.len()
            && p.seconds.len() == p.sets.len()
            && p.sets.len() <= settings.max_sets + 1
    });
    Recursion {
        sys,
        settings,
        workers,
        stepper,
        progress,
    }
    .run(t0, method, prefix, (start, deadline))
}

/// Why a run with `deadline` stopped before `T^index`: [`FamilyStatus::Interrupted`] on a
/// stop request (the time budget not yet out), else the time budget.
fn stop_status(
    settings: &FamilySettings,
    deadline: &Deadline,
    start: Instant,
    index: usize,
) -> FamilyStatus {
    if !deadline.time_passed() && deadline.stop_requested() {
        return FamilyStatus::Interrupted;
    }
    FamilyStatus::Budget {
        which: Budget::Time {
            limit_s: settings.time_budget_s.unwrap_or(f64::INFINITY),
            elapsed_s: settings
                .budget_from
                .unwrap_or(start)
                .elapsed()
                .as_secs_f64(),
        },
        index,
    }
}

/// The family of `T⁰` alone, stopped before `T¹` by `deadline`.
fn stopped_before(
    t0: &HPolytope,
    settings: &FamilySettings,
    deadline: &Deadline,
    start: Instant,
) -> Family {
    Family {
        sets: vec![t0.clone()],
        targets: Vec::new(),
        status: stop_status(settings, deadline, start, 1),
        nested: true,
        method: settings.method,
        seconds: vec![0.0],
        numerics: settings.numerics,
        lifted_from: None,
        inner: Vec::new(),
    }
}

/// Whether a recursion with this method and these settings can continue from its sets
/// alone: the planar and lifted paths without a facet budget, whose steps depend on
/// nothing but the previous set (the one exact shape the driver carries between steps
/// is recovered by replaying the prefix's last step, [`Recursion::replay`]). The others
/// carry state that the sets do not determine bit for bit: the Minkowski path its
/// double descriptions and its hand-over to the lifted path, a facet budget the inner
/// approximations' records and hulls, the product path its block families.
fn resumable(method: PreMethod, settings: &FamilySettings) -> bool {
    settings.facet_budget.is_none() && matches!(method, PreMethod::Planar | PreMethod::Lifted)
}

/// The `Pre` path of a resolved method.
fn stepper(
    sys: &LtiSystem,
    t0: &HPolytope,
    method: PreMethod,
    settings: &FamilySettings,
) -> Result<Box<dyn PreStep>> {
    match method {
        PreMethod::Product | PreMethod::Auto => Ok(Box::new(ProductStep::new(sys, t0, settings)?)),
        single => single_stepper(
            sys,
            single,
            &settings.numerics.tol,
            settings.planar_reference,
        ),
    }
}

/// Where the parallel parts run (rayon's global pool, or a pool of their own), and the
/// feed that carries their stage reports to the calling thread when the progress wants
/// them.
struct Workers {
    pool: Option<rayon::ThreadPool>,
    feed: Option<StageFeed>,
}

impl Workers {
    fn new(threads: Option<usize>, progress: &dyn Progress) -> Result<Self> {
        let feed = StageFeed::new(progress);
        let Some(threads) = threads else {
            return Ok(Workers { pool: None, feed });
        };
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map(|pool| Workers {
                pool: Some(pool),
                feed,
            })
            .map_err(|e| EngineError::ThreadPool {
                threads,
                reason: e.to_string(),
            })
    }

    /// The hook of the steps' stage reports (`None` without a feed).
    fn stage_hook(&self) -> Option<crate::progress::StageHook> {
        self.feed.as_ref().map(StageFeed::hook)
    }

    /// Runs `op` on the workers; with a feed, the calling thread meanwhile passes the
    /// stage reports to `progress`.
    fn run<R: Send>(&self, progress: &mut dyn Progress, op: impl FnOnce() -> R + Send) -> R {
        let pool = &self.pool;
        let on_pool = move || match pool {
            None => op(),
            Some(pool) => pool.install(op),
        };
        match &self.feed {
            None => on_pool(),
            Some(feed) => feed.run(progress, on_pool),
        }
    }
}

/// One computed step before it joins the family.
struct Computed {
    target: HPolytope,
    next: HPolytope,
    next_shape: Option<Shape>,
    nesting_margin: f64,
    nested: bool,
    /// `Tˡ ⊆ Tˡ⁻¹` (within the tolerance).
    within_prev: bool,
    converged: bool,
}

impl Computed {
    /// Vertices of `Tˡ` where the step enumerated them (0 otherwise: the lifted path).
    fn vertex_count(&self) -> usize {
        match &self.next_shape {
            Some(Shape::Vertices(v)) => v.len(),
            Some(Shape::Polygon(p)) => p.vertices().len(),
            None => 0,
        }
    }
}

/// The state of one run of the recursion.
struct Recursion<'a> {
    sys: &'a LtiSystem,
    settings: &'a FamilySettings,
    workers: Workers,
    stepper: Box<dyn PreStep>,
    progress: &'a mut dyn Progress,
}

impl Recursion<'_> {
    fn run(
        mut self,
        t0: HPolytope,
        method: PreMethod,
        prefix: Option<FamilyPrefix>,
        (start, deadline): (Instant, Deadline),
    ) -> Result<Family> {
        let settings = self.settings;
        let mut fam = Family {
            sets: vec![t0],
            targets: Vec::new(),
            status: FamilyStatus::ReachedN,
            nested: true,
            method,
            seconds: vec![0.0],
            numerics: settings.numerics,
            lifted_from: None,
            inner: Vec::new(),
        };
        let hooks = StepHooks {
            on_stage: self.workers.stage_hook(),
            deadline,
        };
        self.stepper.set_hooks(hooks.clone());
        // a prefix restarts at its last set, recomputed (so its stopping rules run)
        let mut replayed = None;
        if let Some(mut p) = prefix.filter(|p| p.sets.len() > 1) {
            p.sets.pop();
            p.targets.pop();
            p.seconds.pop();
            replayed = self.replay(&p);
            if replayed.is_some() || p.sets.len() == 1 {
                (fam.sets, fam.targets, fam.seconds) = (p.sets, p.targets, p.seconds);
            }
        }
        let first = fam.sets.len();
        if first == 1 && self.targets_met(&fam.sets[0])? {
            fam.status = FamilyStatus::ContainsTarget;
            return Ok(fam);
        }
        let mut prev_shape = match replayed {
            Some(shape) if first >= 2 => shape,
            _ if self.sys.n() == 2 => {
                planar::polygon_of(&fam.sets[first - 1], &settings.numerics.tol)
                    .ok()
                    .map(|(p, _)| Shape::Polygon(p))
            }
            _ => None,
        };
        let step_failed = |index: usize, e| FamilyStatus::Failed {
            index,
            error: FamilyFailure::Step(e),
        };
        let out_of_time = |index: usize| stop_status(settings, &hooks.deadline, start, index);
        for l in first..=settings.max_sets {
            if hooks.expired() {
                fam.status = out_of_time(l);
                return Ok(fam);
            }
            let t_step = Instant::now();
            // after a free inner approximation the sets need not be nested (InnerMode)
            let free = settings.inner == InnerMode::Free && !fam.inner.is_empty();
            let mut computed = match self.compute(&fam.sets[l - 1], &prev_shape, l) {
                Ok(c) => c,
                Err(_) if self.stepper.out_of_time() => {
                    fam.status = out_of_time(l);
                    return Ok(fam);
                }
                Err(e) => {
                    fam.status = step_failed(l, e);
                    return Ok(fam);
                }
            };
            if free && !computed.nested && computed.within_prev {
                // Tˡ ⊆ Tˡ⁻¹ and the sets after it only shrink: the family cannot grow
                fam.status = no_room(settings, &computed, l);
                return Ok(fam);
            }
            let mut stop_after = None;
            // after a free inner set every set is approximated: its exact set comes from
            // the hull's rows, so it is proved by LPs rather than taken as computed
            let vertex_bound = settings.vertex_bound().unwrap_or(usize::MAX);
            if let Some(budget) = settings.facet_budget.filter(|&b| {
                (over_budget(&computed, b, vertex_bound) && !computed.converged) || free
            }) {
                let no_room = no_room(settings, &computed, l);
                if method == PreMethod::Product {
                    fam.status = no_room;
                    return Ok(fam);
                }
                match self.approximate(l, &fam.sets[l - 1], &prev_shape, computed, budget, &hooks) {
                    Ok(Some((c, record, stopped, dd))) => {
                        self.stepper.reuse(&c.next, dd);
                        computed = c;
                        fam.inner.push(record);
                        if settings.inner == InnerMode::Free {
                            self.stepper.set_candidates_only();
                        }
                        if stopped {
                            stop_after = Some(out_of_time(l + 1));
                        }
                    }
                    Ok(None) if hooks.expired() => {
                        fam.status = out_of_time(l);
                        return Ok(fam);
                    }
                    Ok(None) => {
                        fam.status = no_room;
                        return Ok(fam);
                    }
                    Err(e) => {
                        fam.status = step_failed(l, e);
                        return Ok(fam);
                    }
                }
            }
            prev_shape = computed.next_shape;
            fam.lifted_from = self.stepper.lifted_from();
            fam.nested &= computed.nested;
            let facets = computed.next.n_rows();
            fam.targets.push(computed.target);
            fam.sets.push(computed.next);
            fam.seconds.push(t_step.elapsed().as_secs_f64());
            let keep_going = self.progress.set(&FamilyProgress {
                index: l,
                set: &fam.sets[l],
                target: &fam.targets[l - 1],
                facets,
                elapsed: start.elapsed().as_secs_f64(),
                max_sets: settings.max_sets,
            });
            let may_leave_nesting = settings.inner == InnerMode::Free && !fam.inner.is_empty();
            if !computed.nested && !may_leave_nesting {
                fam.status = FamilyStatus::NotNested {
                    index: l,
                    margin: computed.nesting_margin,
                };
                return Ok(fam);
            }
            match self.targets_met(&fam.sets[l]) {
                Ok(true) if has_targets(settings) => {
                    fam.status = FamilyStatus::ContainsTarget;
                    return Ok(fam);
                }
                Ok(_) => {}
                Err(e) => {
                    fam.status = FamilyStatus::Failed {
                        index: l,
                        error: FamilyFailure::TargetCheck(e),
                    };
                    return Ok(fam);
                }
            }
            if computed.converged {
                fam.status = FamilyStatus::Converged;
                return Ok(fam);
            }
            if facets > settings.facet_cap {
                fam.status = FamilyStatus::FacetCap { facets };
                return Ok(fam);
            }
            if !keep_going {
                fam.status = FamilyStatus::Interrupted;
                return Ok(fam);
            }
            if let Some(status) = stop_after {
                fam.status = status;
                return Ok(fam);
            }
        }
        fam.status = if has_targets(settings) {
            FamilyStatus::TargetNotReached
        } else {
            FamilyStatus::ReachedN
        };
        Ok(fam)
    }

    /// The state an uninterrupted run carries into the step after the prefix `p`
    /// (`T⁰ … Tᵏ`, `k ≥ 1`): the exact shape of `Tᵏ`, recovered by computing the step
    /// `Tᵏ⁻¹ → Tᵏ` again. `None` when that step does not give `Tᵏ` and `T̃ᵏ⁻¹` bit for bit
    /// (the prefix comes from another computation, and is then not used).
    fn replay(&mut self, p: &FamilyPrefix) -> Option<Option<Shape>> {
        let k = p.sets.len() - 1;
        if k == 0 {
            return Some(None);
        }
        let again = self.compute(&p.sets[k - 1], &None, k).ok()?;
        (again.next == p.sets[k] && again.target == p.targets[k - 1]).then_some(again.next_shape)
    }

    /// `(T̃ˡ⁻¹, Tˡ)` from `Tˡ⁻¹ = prev`, with the nesting and convergence tests (in 2-D
    /// from the exact polygons, each computed once per set).
    fn compute(
        &mut self,
        prev: &HPolytope,
        prev_shape: &Option<Shape>,
        l: usize,
    ) -> Result<Computed> {
        let (sys, tol) = (self.sys, &self.settings.numerics.tol);
        let reference = self.settings.planar_reference;
        let stepper = &mut self.stepper;
        self.workers.run(&mut *self.progress, move || {
            let (target, next) = stepper.step(prev, l)?;
            let next_shape = match stepper.last_shape() {
                Some(p) => Some(p),
                None if sys.n() == 2 => planar::polygon_of(&next, tol)
                    .ok()
                    .map(|(p, _)| Shape::Polygon(p)),
                None => None,
            };
            let margin = |inner: &HPolytope, inner_shape: &Option<Shape>, outer: &HPolytope| {
                match inner_shape {
                    Some(p) => Ok(p.margin(outer, reference)),
                    None => containment_margin(inner, outer, &Deadline::NONE),
                }
            };
            let nesting_margin = margin(prev, prev_shape, &next).unwrap_or(f64::MAX);
            let nested = nesting_margin <= 10.0 * tol.distance(next.scale());
            let within_prev = match &next_shape {
                Some(p) => !p.exceeds(prev, tol.distance(prev.scale()), reference),
                None => containment_margin(&next, prev, &Deadline::NONE)
                    .map(|m| m <= tol.distance(prev.scale()))
                    .unwrap_or(false),
            };
            Ok(Computed {
                target,
                next,
                next_shape,
                nesting_margin,
                nested,
                within_prev,
                converged: nested && within_prev,
            })
        })
    }

    /// Replaces the exact `Tˡ` of `computed` by its inner approximation within `budget`
    /// facets containing `prev = Tˡ⁻¹` (`None` when it cannot grow beyond `prev`), with
    /// the nesting test redone on it; `true` when the deadline cut the growth short.
    fn approximate(
        &mut self,
        l: usize,
        prev: &HPolytope,
        prev_shape: &Option<Shape>,
        computed: Computed,
        budget: usize,
        hooks: &StepHooks,
    ) -> Result<Option<(Computed, InnerApproximation, bool, DdPolytope)>> {
        let (sys, settings) = (self.sys, self.settings);
        let tol = &settings.numerics.tol;
        let candidates_only = self.stepper.candidates_only();
        self.workers.run(&mut *self.progress, move || {
            // the hull is proved into the row-wise T̃ˡ⁻¹ = Tˡ⁻¹ ⊖ D, which is exact in
            // H-representation, and that is the target stored with it
            let target = HPolytope::from_halfspaces(
                &prev.rows(),
                &pontryagin_rhs(prev, sys.disturbance(), tol)?,
            )?;
            let reach = Reach {
                sys,
                target: &target,
                lp: settings.numerics.lp,
                tol: *tol,
            };
            hooks.tick(l, "vertices of the exact Tˡ", 0, 1);
            let exact_vertices = match &computed.next_shape {
                Some(Shape::Vertices(v)) => v.clone(),
                Some(Shape::Polygon(p)) => p.vertices().iter().map(|v| v.to_vec()).collect(),
                None => computed.next.vertices()?,
            };
            let a = inner_approximation(
                l,
                &computed.next,
                &exact_vertices,
                prev,
                settings.inner,
                if candidates_only {
                    Reference::HomothetPre
                } else {
                    Reference::Exact
                },
                &reach,
                budget,
                settings.volume_samples,
                tol,
                &mut |added| {
                    hooks.tick(l, "inner approximation (vertices added)", added, 0);
                    hooks.expired()
                },
            )?;
            if a.added == 0 {
                return Ok(None);
            }
            hooks.tick(l, "nesting test of the inner set", 0, 1);
            let nesting_margin = match prev_shape {
                Some(p) => p.margin(&a.set, settings.planar_reference),
                None => containment_margin(prev, &a.set, &Deadline::NONE).unwrap_or(f64::MAX),
            };
            let nested = nesting_margin <= 10.0 * tol.distance(a.set.scale());
            Ok(Some((
                Computed {
                    target,
                    next: a.set,
                    next_shape: Some(Shape::Vertices(a.vertices)),
                    nesting_margin,
                    nested,
                    within_prev: false,
                    converged: false,
                },
                a.record,
                a.stopped,
                a.dd,
            )))
        })
    }

    fn targets_met(&mut self, t: &HPolytope) -> Result<bool> {
        let settings = self.settings;
        self.workers
            .run(&mut *self.progress, move || targets_met(t, settings))
    }
}

/// One step of the recursion on its own: `(T̃ = T ⊖ D, Pre(T̃) ∩ X)` for a given `T`,
/// with the chosen path (`Auto` picks planar when it applies, else lifted; the product
/// path needs a whole family and is not offered here).
///
/// # Errors
/// As [`controllable_family`]'s steps: an empty `T ⊖ D`, or a method that does not
/// apply.
pub fn one_step(
    sys: &LtiSystem,
    t: &HPolytope,
    method: PreMethod,
    tol: &Tolerance,
) -> Result<(HPolytope, HPolytope)> {
    single_stepper(sys, method, tol, false)?.step(t, 1)
}

/// The stepper of one system (no product): `Auto` picks planar, else Minkowski, else
/// lifted; an explicit method that does not apply is refused. The planar path runs its
/// reference kernel with `planar_reference` ([`FamilySettings::planar_reference`]).
pub(super) fn single_stepper(
    sys: &LtiSystem,
    method: PreMethod,
    tol: &Tolerance,
    planar_reference: bool,
) -> Result<Box<dyn PreStep>> {
    let planar = || -> Result<Box<dyn PreStep>> {
        Ok(Box::new(
            PlanarPre::new(sys, tol)?.with_reference(planar_reference),
        ))
    };
    let refuse = |what| EngineError::InvalidCount {
        what,
        value: sys.n(),
        reason: "not applicable",
    };
    Ok(match method {
        PreMethod::Planar if !PlanarPre::applicable(sys) => {
            return Err(refuse(
                "planar path needs n = 2, invertible A and a box U; n",
            ))
        }
        PreMethod::Product => return Err(refuse("the product path runs per family; n")),
        PreMethod::Planar => planar()?,
        PreMethod::Auto if PlanarPre::applicable(sys) => planar()?,
        PreMethod::Minkowski => Box::new(MinkowskiStep::new(sys, tol)?),
        PreMethod::Auto if MinkowskiStep::applicable(sys) => {
            Box::new(MinkowskiStep::new(sys, tol)?)
        }
        PreMethod::Lifted | PreMethod::Auto => Box::new(LiftedStep {
            sys: sys.clone(),
            tol: *tol,
            hooks: Default::default(),
        }),
    })
}

fn has_targets(s: &FamilySettings) -> bool {
    !s.contains_points.is_empty() || !s.contains_sets.is_empty()
}

fn targets_met(t: &HPolytope, s: &FamilySettings) -> Result<bool> {
    if !has_targets(s) {
        return Ok(false);
    }
    let tol = &s.numerics.tol;
    for p in &s.contains_points {
        if !t.contains_tol(p, tol) {
            return Ok(false);
        }
    }
    for w in &s.contains_sets {
        if containment_margin(w.as_ref(), t, &Deadline::NONE)? > tol.distance(t.scale()) {
            return Ok(false);
        }
    }
    Ok(true)
}

fn resolve_method(sys: &LtiSystem, t0: &HPolytope, m: PreMethod) -> Result<PreMethod> {
    let planar_ok = PlanarPre::applicable(sys);
    let blocks = split_blocks(sys, Some(t0));
    match m {
        PreMethod::Auto if blocks.as_ref().is_some_and(|b| b.len() > 1) => Ok(PreMethod::Product),
        PreMethod::Auto if planar_ok => Ok(PreMethod::Planar),
        PreMethod::Auto if MinkowskiStep::applicable(sys) => Ok(PreMethod::Minkowski),
        PreMethod::Auto => Ok(PreMethod::Lifted),
        PreMethod::Minkowski if !MinkowskiStep::applicable(sys) => Err(EngineError::InvalidCount {
            what: "family.method = minkowski needs an invertible A and a box U; n",
            value: sys.n(),
            reason: "not applicable",
        }),
        PreMethod::Planar if !planar_ok => Err(EngineError::InvalidCount {
            what: "family.method = planar needs n = 2, invertible A and a box U; n",
            value: sys.n(),
            reason: "not applicable",
        }),
        PreMethod::Product if blocks.as_ref().is_none_or(|b| b.len() <= 1) => {
            Err(EngineError::InvalidCount {
                what: "family.method = product: the system does not split into blocks; n",
                value: sys.n(),
                reason: "not applicable",
            })
        }
        other => Ok(other),
    }
}

/// Vertices an exact set may carry per facet of the budget before it is approximated
/// ([`FamilySettings::facet_budget`]).
pub const VERTICES_PER_BUDGET_FACET: usize = 5;

/// Whether the exact, nested `Tˡ` of `computed` is over the budget: more facets than
/// `facets`, or more vertices than `vertices` ([`FamilySettings::vertex_bound`]; the next
/// exact step's cost grows with both: in 6-D a set of exactly 2,000 facets can carry
/// 14,000 vertices, and its next step then takes minutes).
fn over_budget(computed: &Computed, facets: usize, vertices: usize) -> bool {
    computed.nested && (computed.next.n_rows() > facets || computed.vertex_count() > vertices)
}

/// [`FamilyStatus::Budget`] for the facet budget of `settings` that stopped the recursion
/// before `T^index`, with the exact set's counts.
fn no_room(settings: &FamilySettings, computed: &Computed, index: usize) -> FamilyStatus {
    FamilyStatus::Budget {
        which: Budget::Facets {
            budget: settings.facet_budget.unwrap_or(0),
            exact_facets: computed.next.n_rows(),
            exact_vertices: computed.vertex_count(),
            vertex_budget: settings.vertex_bound().unwrap_or(0),
        },
        index,
    }
}
