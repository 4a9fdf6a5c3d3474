//! Fleet scenario files (TOML): vehicle classes, vehicles, waypoints, traffic manager.
//!
//! Schema (every field is shown in `apps/scenarios/fleet.toml`):
//!
//! ```toml
//! name = "…"
//! [fleet]
//! steps = 1000; d_min = 0.0; stop_method = "greedy"   # or "exact"
//! tm_rule = "fair"       # or "seed" (the thesis's: the selection alone)
//! urgent_after = 2       # fair rule: waited this long, a vehicle is decided first
//! disturbance = "vertex"                               # or "uniform"
//! refine_after = 3       # stopped this long: request an intermediate waypoint (0 = off)
//! rng_seed = 1; alpha = 0.1; max_sets = 300; facet_cap = 500   # `seed` is read too
//! [fleet.model]                   # shared by the classes that give no model of their own
//! A = [[…]]; B = [[…]]            # or A_c, B_c, T_s
//! X = { lo = […], hi = […] }      # state constraints around the waypoint
//! pos = [0, 1]                    # which state coordinates are the position
//! Q = [[…]]; R = [[…]]            # LQR weights of the terminal controller
//! [[fleet.classes]]
//! name = "UV1"; U = { lo = […], hi = […] }; D = { lo = […], hi = […] }
//! # delta = 2.56                  # optional: δ; default = the largest waypoint step
//! [[fleet.vehicles]]
//! id = 1; class = "UV1"; x0 = […]
//! waypoints = { sine = { amplitude = 10.0, omega = 0.09, dy = 5.0, count = 400 } }
//! # or waypoints = { points = [[0.0, 0.0], [1.0, 2.0]] }
//! [limits]                        # optional, see crate::scenario::limits (defaults shown)
//! max_memory_mb = 2048; max_steps = 1000000; max_sets = 10000
//! max_vehicles = 10000; max_waypoints = 10000000      # waypoints of all vehicles
//! ```
//!
//! `[limits]` is the resource budget ([`crate::scenario::limits`]): `fleet.steps`,
//! `fleet.max_sets`, the number of vehicles and the total number of waypoints are
//! capped (checked before any waypoint is generated), and the run's memory (every
//! waypoint, every class's family up to `fleet.max_sets + 1` sets of `fleet.facet_cap`
//! facets, the per-step record of every vehicle) is estimated and refused above
//! `max_memory_mb`, naming the field.

use crate::output::names::check_name;
use crate::scenario::dynamics::DynamicsSpec;
use crate::scenario::limits::{family_bytes, Budget, Cap, Limits};
use crate::scenario::single::{err, matrix, BoxSpec, ScenarioError};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
pub use stmpc_graph::tm::TmRule;

/// A vehicle model: the dynamics and `X` ([`DynamicsSpec`], whose fields stand in this
/// table; `X` is relative to the waypoint's equilibrium), the position selector and the
/// LQR weights.
///
/// Read and written through [`ModelTable`], the table as it stands in the file (one flat
/// struct instead of `#[serde(flatten)]`, so that an unknown key is reported with the
/// list of the keys the table accepts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "ModelTable", into = "ModelTable")]
#[allow(non_snake_case)]
pub struct ModelSpec {
    /// `A`, `B` or `A_c`, `B_c`, `T_s`, and `X`.
    pub dynamics: DynamicsSpec,
    /// Position coordinates.
    pub pos: [usize; 2],
    /// LQR state weight.
    pub Q: Vec<Vec<f64>>,
    /// LQR input weight.
    pub R: Vec<Vec<f64>>,
    /// A published terminal gain to compare with (the thesis's K⁰); the run fits LQR
    /// weights that reproduce it and prints them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub K_target: Option<Vec<Vec<f64>>>,
}

crate::scenario::dynamics::dynamics_table! {
    /// A vehicle model as it stands in the file: [`DynamicsSpec`]'s keys, `pos`, `Q`, `R`
    /// and `K_target`.
    pub struct ModelTable => ModelSpec {
        /// Position coordinates.
        pub pos: [usize; 2],
        /// LQR state weight.
        pub Q: Vec<Vec<f64>>,
        /// LQR input weight.
        pub R: Vec<Vec<f64>>,
        /// A published terminal gain to compare with.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub K_target: Option<Vec<Vec<f64>>>,
    }
}

/// One vehicle class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ClassSpec {
    /// Name the vehicles refer to.
    pub name: String,
    /// Input constraints.
    pub U: BoxSpec,
    /// Additive disturbance box.
    pub D: BoxSpec,
    /// δ: the largest waypoint step the family is grown for (default: computed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta: Option<f64>,
    /// A model of its own (default: `fleet.model`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelSpec>,
}

/// The thesis's waypoint generator (66): `r(k) = [a·sin(ω k), dy·k] + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineSpec {
    /// Amplitude `a` of the lateral sine.
    pub amplitude: f64,
    /// Frequency `ω` per waypoint index.
    pub omega: f64,
    /// Forward advance per waypoint.
    pub dy: f64,
    /// Number of waypoints.
    pub count: usize,
    /// Added to every waypoint.
    #[serde(default)]
    pub offset: [f64; 2],
}

/// A seeded random walk: `count` waypoints from `start`, each step of length uniform in
/// `[step_min, step_max]` and a heading that turns by at most `turn` radians per step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkSpec {
    /// `r(0)`.
    pub start: [f64; 2],
    /// Number of waypoints.
    pub count: usize,
    /// Shortest step.
    pub step_min: f64,
    /// Longest step.
    pub step_max: f64,
    /// Largest heading change per step, radians.
    pub turn: f64,
    /// Seed of the walk's random number generator (the key `seed` is read too).
    #[serde(alias = "seed")]
    pub rng_seed: u64,
}

/// Waypoints: explicit, or generated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WaypointSpec {
    /// An explicit list.
    Points(Vec<[f64; 2]>),
    /// The thesis's sine generator.
    Sine(SineSpec),
    /// A random walk.
    Walk(WalkSpec),
}

impl WaypointSpec {
    /// The number of waypoints, without generating them.
    pub fn count(&self) -> usize {
        match self {
            WaypointSpec::Points(p) => p.len(),
            WaypointSpec::Sine(s) => s.count,
            WaypointSpec::Walk(w) => w.count,
        }
    }

    /// The waypoint sequence.
    pub fn points(&self) -> Vec<[f64; 2]> {
        match self {
            WaypointSpec::Points(p) => p.clone(),
            WaypointSpec::Sine(s) => (0..s.count)
                .map(|k| {
                    let k = k as f64;
                    [
                        s.amplitude * (s.omega * k).sin() + s.offset[0],
                        s.dy * k + s.offset[1],
                    ]
                })
                .collect(),
            WaypointSpec::Walk(w) => {
                use rand::{Rng, SeedableRng};
                let mut r = rand::rngs::StdRng::seed_from_u64(w.rng_seed);
                let mut p = w.start;
                let mut heading = r.random::<f64>() * std::f64::consts::TAU;
                let mut out = Vec::with_capacity(w.count);
                for k in 0..w.count {
                    if k > 0 {
                        heading += w.turn * (2.0 * r.random::<f64>() - 1.0);
                        let len = w.step_min + (w.step_max - w.step_min) * r.random::<f64>();
                        p = [p[0] + len * heading.cos(), p[1] + len * heading.sin()];
                    }
                    out.push(p);
                }
                out
            }
        }
    }
}

/// The largest step `max_k ‖r(k+1) − r(k)‖` and where it happens.
pub fn largest_step(w: &[[f64; 2]]) -> (f64, usize) {
    w.windows(2)
        .enumerate()
        .map(|(i, p)| ((p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]), i + 1))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

/// One vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Unique id.
    pub id: usize,
    /// Class name.
    pub class: String,
    /// Initial state (absolute).
    pub x0: Vec<f64>,
    /// Waypoints.
    pub waypoints: WaypointSpec,
}

/// How the simulated disturbances are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// A random vertex of `D` every step (worst case for a box).
    #[default]
    Vertex,
    /// Uniform in `D`.
    Uniform,
}

/// The traffic manager's selection rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// The thesis's P1–P3 (highest degree first).
    #[default]
    Greedy,
    /// Fewest stops, branch and bound per component (greedy above 16 requesters).
    Exact,
}

/// `[fleet]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
#[serde(deny_unknown_fields)]
pub struct FleetSpec {
    /// Steps simulated.
    pub steps: usize,
    /// Sampling time of the discrete model, seconds (time axes of the output).
    #[serde(default = "default_ts")]
    pub T_s: f64,
    /// Safety distance.
    #[serde(default)]
    pub d_min: f64,
    /// Selection rule.
    #[serde(default)]
    pub stop_method: StopRule,
    /// Who decides: the fair rule (bounded waiting, the default) or the thesis's
    /// (`stmpc_graph::tm::TmRule`).
    #[serde(default)]
    pub tm_rule: TmRule,
    /// Fair rule: a requester that has waited this many steps is urgent and decided first
    /// (`stmpc_graph::tm::TmSettings::urgent_after`).
    #[serde(default = "default_urgent_after")]
    pub urgent_after: u64,
    /// Disturbance draws.
    #[serde(default)]
    pub disturbance: DisturbanceKind,
    /// Waypoint refinement after this many stopped steps (0 = off, the thesis's protocol;
    /// see `stmpc_graph::fleet::FleetSettings::refine_after`).
    #[serde(default)]
    pub refine_after: u64,
    /// Seed of the random number generator of the disturbance draws (the key `seed` is
    /// read too).
    #[serde(default, alias = "seed")]
    pub rng_seed: u64,
    /// mRPI α target of every T⁰.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Largest family size.
    #[serde(default = "default_max_sets")]
    pub max_sets: usize,
    /// A class's family stops when a set has more facets than this (it bounds the
    /// family's memory; the thesis's classes stay below 100).
    #[serde(default = "default_facet_cap")]
    pub facet_cap: usize,
    /// The shared model.
    pub model: ModelSpec,
    /// Classes.
    pub classes: Vec<ClassSpec>,
    /// Vehicles.
    pub vehicles: Vec<VehicleSpec>,
}

fn default_urgent_after() -> u64 {
    stmpc_graph::tm::TmSettings::default().urgent_after
}

fn default_ts() -> f64 {
    0.1
}

fn default_alpha() -> f64 {
    0.1
}

fn default_max_sets() -> usize {
    300
}

fn default_facet_cap() -> usize {
    500
}

/// Bytes per waypoint: the generated point the fleet keeps, the scenario's own copy and
/// its text in the `fleet_scenario.toml` written next to the results.
const WAYPOINT_BYTES: f64 = 72.0;
/// Bytes per simulated step and vehicle: position, index, stopped flag, the steps it was
/// stopped at, and the figures' copy of its path.
const STEP_BYTES_PER_VEHICLE: f64 = 49.0;
/// Bytes per simulated step besides the vehicles' (row headers, the step time).
const STEP_BYTES: f64 = 120.0;

/// A fleet scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetScenario {
    /// Name.
    pub name: String,
    /// Free text (choices and their reasons).
    #[serde(default)]
    pub description: String,
    /// The fleet.
    pub fleet: FleetSpec,
    /// The resource budget.
    #[serde(default)]
    pub limits: Limits,
}

impl ModelSpec {
    /// `(n, m)`, validating the dynamics ([`DynamicsSpec::validate`]), `pos` and the
    /// weights; errors name the field under `path`.
    ///
    /// # Errors
    /// The first field that is wrong, with its path.
    pub fn validate(&self, path: &str) -> Result<(usize, usize), ScenarioError> {
        let (n, m) = self.dynamics.validate(path)?;
        if self.pos[0] >= n || self.pos[1] >= n || self.pos[0] == self.pos[1] {
            return Err(err(
                &format!("{path}.pos"),
                format!("{:?} must be two distinct coordinates below {n}", self.pos),
            ));
        }
        matrix(&format!("{path}.Q"), &self.Q, Some(n), Some(n))?;
        matrix(&format!("{path}.R"), &self.R, Some(m), Some(m))?;
        if let Some(k) = &self.K_target {
            matrix(&format!("{path}.K_target"), k, Some(m), Some(n))?;
        }
        Ok((n, m))
    }
}

impl FleetScenario {
    /// Parses and validates TOML text.
    #[cfg(test)]
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_with(text, &[])
    }

    /// Parses TOML text, applies the `--limit KEY=VALUE` overrides to its `[limits]`,
    /// validates.
    pub fn from_toml_with(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let mut s: FleetScenario = crate::scenario::parse::from_toml(text)?;
        s.limits.apply_all(overrides)?;
        s.validate()?;
        Ok(s)
    }

    /// The model of class `c` and its path.
    pub fn model_of(&self, c: usize) -> (&ModelSpec, String) {
        match &self.fleet.classes[c].model {
            Some(m) => (m, format!("fleet.classes[{c}].model")),
            None => (&self.fleet.model, "fleet.model".to_string()),
        }
    }

    /// Class index per vehicle (the first class of a name; 0 for an unknown name, which
    /// validation refuses).
    pub fn class_of(&self) -> Vec<usize> {
        let mut by_name = HashMap::new();
        for (c, cl) in self.fleet.classes.iter().enumerate() {
            by_name.entry(cl.name.as_str()).or_insert(c);
        }
        self.fleet
            .vehicles
            .iter()
            .map(|v| by_name.get(v.class.as_str()).copied().unwrap_or(0))
            .collect()
    }

    /// The caps of `[limits]` on steps, sets, vehicles and the total number of
    /// waypoints, checked before any waypoint is generated.
    fn check_caps(&self) -> Result<(), ScenarioError> {
        let (f, l) = (&self.fleet, &self.limits);
        l.cap("fleet.steps", f.steps as u128, "steps", Cap::Steps)?;
        l.cap("fleet.max_sets", f.max_sets as u128, "sets", Cap::Sets)?;
        l.cap(
            "fleet.vehicles",
            f.vehicles.len() as u128,
            "vehicles",
            Cap::Vehicles,
        )?;
        let total: u128 = f.vehicles.iter().map(|v| v.waypoints.count() as u128).sum();
        l.cap(
            "fleet.vehicles",
            total,
            "waypoints (all vehicles together)",
            Cap::Waypoints,
        )
    }

    /// The estimated memory of a run against `limits.max_memory_mb`; `dims` is the state
    /// dimension of each class.
    fn check_memory(&self, dims: &[usize]) -> Result<(), ScenarioError> {
        let f = &self.fleet;
        let waypoints: usize = f.vehicles.iter().map(|v| v.waypoints.count()).sum();
        let sets = f.max_sets.saturating_add(1);
        let families: f64 = dims
            .iter()
            .map(|&n| family_bytes(sets, f.facet_cap, n, false))
            .sum();
        let (steps, s) = (f.steps as f64 + 1.0, f.vehicles.len());
        let mut b = Budget::new(&self.limits);
        b.add(
            "fleet.vehicles",
            format!("{waypoints} waypoints"),
            waypoints as f64 * WAYPOINT_BYTES,
        )
        .add(
            "fleet.max_sets",
            format!(
                "{} class families of up to {sets} sets of {} facets (fleet.facet_cap)",
                dims.len(),
                f.facet_cap
            ),
            families,
        )
        .add(
            "fleet.steps",
            format!("{} steps × {s} vehicles", f.steps),
            steps * (STEP_BYTES + STEP_BYTES_PER_VEHICLE * s as f64),
        );
        b.check()
    }

    /// δ of class `c`: given, or the largest waypoint step of its vehicles.
    pub fn delta_of(&self, c: usize) -> f64 {
        self.fleet.classes[c].delta.unwrap_or_else(|| {
            self.fleet
                .vehicles
                .iter()
                .zip(self.class_of())
                .filter(|(_, k)| *k == c)
                .map(|(v, _)| largest_step(&v.waypoints.points()).0)
                .fold(0.0, f64::max)
        })
    }

    /// Validates every field; the error names the field path.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let f = &self.fleet;
        check_name("name", &self.name)?;
        if f.steps == 0 {
            return Err(err("fleet.steps", "must be at least 1"));
        }
        self.check_caps()?;
        if !(f.d_min.is_finite() && f.d_min >= 0.0) {
            return Err(err(
                "fleet.d_min",
                format!("{} must be finite and ≥ 0", f.d_min),
            ));
        }
        if !(f.alpha > 0.0 && f.alpha < 1.0) {
            return Err(err(
                "fleet.alpha",
                format!("{} must lie in (0, 1)", f.alpha),
            ));
        }
        if !(f.T_s.is_finite() && f.T_s > 0.0) {
            return Err(err(
                "fleet.T_s",
                format!("sampling time {} must be positive", f.T_s),
            ));
        }
        crate::scenario::single::check_family_counts("fleet", f.max_sets, f.facet_cap)?;
        f.model.validate("fleet.model")?;
        if f.classes.is_empty() {
            return Err(err("fleet.classes", "at least one class is needed"));
        }
        let mut names = HashMap::new();
        let mut dims = Vec::new();
        for (c, cl) in f.classes.iter().enumerate() {
            let p = format!("fleet.classes[{c}]");
            check_name(&format!("{p}.name"), &cl.name)?;
            if let Some(first) = names.insert(cl.name.clone(), c) {
                return Err(err(
                    &format!("{p}.name"),
                    format!("duplicate of fleet.classes[{first}] ({:?})", cl.name),
                ));
            }
            let (model, mp) = self.model_of(c);
            let (n, m) = model.validate(&mp)?;
            // every vehicle runs at the fleet's period: a continuous model discretised
            // at another T_s would be a different plant
            if let Some(ts) = model.dynamics.T_s.filter(|&ts| ts != f.T_s) {
                return Err(err(
                    &format!("{mp}.T_s"),
                    format!(
                        "{ts} differs from fleet.T_s = {}: the vehicles run at the fleet's sampling time",
                        f.T_s
                    ),
                ));
            }
            cl.U.validate(&format!("{p}.U"), m)?;
            cl.D.validate_disturbance(&format!("{p}.D"), n)?;
            if let Some(d) = cl.delta {
                if !(d.is_finite() && d >= 0.0) {
                    return Err(err(
                        &format!("{p}.delta"),
                        format!("{d} must be finite and ≥ 0"),
                    ));
                }
            }
            dims.push(n);
        }
        if f.vehicles.is_empty() {
            return Err(err("fleet.vehicles", "at least one vehicle is needed"));
        }
        self.check_memory(&dims)?;
        let mut ids = HashMap::new();
        for (k, v) in f.vehicles.iter().enumerate() {
            let p = format!("fleet.vehicles[{k}]");
            if let Some(first) = ids.insert(v.id, k) {
                return Err(err(
                    &format!("{p}.id"),
                    format!("duplicate id {} (also fleet.vehicles[{first}])", v.id),
                ));
            }
            check_name(&format!("{p}.class"), &v.class)?;
            let Some(&c) = names.get(&v.class) else {
                return Err(err(
                    &format!("{p}.class"),
                    format!("no class named {:?}", v.class),
                ));
            };
            if v.x0.len() != dims[c] || v.x0.iter().any(|x| !x.is_finite()) {
                return Err(err(
                    &format!("{p}.x0"),
                    format!("expected {} finite coordinates", dims[c]),
                ));
            }
            if let WaypointSpec::Sine(s) = &v.waypoints {
                let finite = [s.amplitude, s.omega, s.dy, s.offset[0], s.offset[1]]
                    .iter()
                    .all(|x| x.is_finite());
                if !finite || s.count == 0 {
                    return Err(err(
                        &format!("{p}.waypoints.sine"),
                        "parameters must be finite and count ≥ 1",
                    ));
                }
            }
            if let WaypointSpec::Walk(w) = &v.waypoints {
                let ok = [w.start[0], w.start[1], w.step_min, w.step_max, w.turn]
                    .iter()
                    .all(|x| x.is_finite())
                    && 0.0 <= w.step_min
                    && w.step_min <= w.step_max
                    && w.count >= 1;
                if !ok {
                    return Err(err(
                        &format!("{p}.waypoints.walk"),
                        "parameters must be finite, 0 ≤ step_min ≤ step_max and count ≥ 1",
                    ));
                }
            }
            let w = v.waypoints.points();
            if w.is_empty() {
                return Err(err(&format!("{p}.waypoints"), "no waypoints"));
            }
            if let Some(i) = w
                .iter()
                .position(|q| !(q[0].is_finite() && q[1].is_finite()))
            {
                return Err(err(
                    &format!("{p}.waypoints[{i}]"),
                    "waypoint is not finite",
                ));
            }
            if let Some(delta) = f.classes[c].delta {
                let first = w.windows(2).enumerate().find_map(|(i, q)| {
                    let step = (q[1][0] - q[0][0]).hypot(q[1][1] - q[0][1]);
                    (step > delta + 1e-9).then_some((step, i + 1))
                });
                if let Some((step, i)) = first {
                    return Err(err(
                        &format!("{p}.waypoints[{i}]"),
                        format!(
                            "step ‖r({i}) − r({})‖ = {step:.4} exceeds δ = {delta} of fleet.classes[{c}] \
                             (Assumption 2); raise delta or drop it to compute δ from the waypoints",
                            i - 1
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_model_sampled_at_another_period_than_the_fleet_is_refused() {
        let mut s = FleetScenario::from_toml(include_str!("../../scenarios/fleet.toml")).unwrap();
        // the thesis's double integrator in continuous form
        let continuous = |ts: f64| {
            let mut model = s.fleet.model.clone();
            let z = [0.0; 4];
            let unit = |k: usize| (0..4).map(|j| f64::from(u8::from(j == k))).collect();
            model.dynamics.A = None;
            model.dynamics.B = None;
            model.dynamics.A_c = Some(vec![unit(2), unit(3), z.to_vec(), z.to_vec()]);
            model.dynamics.B_c = Some(vec![
                vec![0.0; 2],
                vec![0.0; 2],
                vec![1.0, 0.0],
                vec![0.0, 1.0],
            ]);
            model.dynamics.T_s = Some(ts);
            model
        };
        let (twice, same) = (continuous(2.0 * s.fleet.T_s), continuous(s.fleet.T_s));
        s.fleet.classes[0].model = Some(twice);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("fleet.classes[0].model.T_s"), "{e}");
        assert!(e.contains("differs from fleet.T_s"), "{e}");
        s.fleet.classes[0].model = Some(same);
        assert_eq!(s.validate().map_err(|e| e.to_string()), Ok(()));
    }

    #[test]
    fn shipped_fleet_scenarios_round_trip_through_serde() {
        let random = toml::to_string(&crate::scenario::random_fleet::random_fleet(
            30, 4, 50, 100, 3, 25.0,
        ))
        .unwrap();
        for text in [
            include_str!("../../scenarios/fleet.toml"),
            include_str!("../../scenarios/fleet_seed_delta.toml"),
            include_str!("../../scenarios/fleet_seed_absolute.toml"),
            &random,
        ] {
            // unvalidated: the printed-δ scenario is refused by validation
            let s: FleetScenario = toml::from_str(text).unwrap();
            let back: FleetScenario = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
            assert_eq!(s, back);
            assert_eq!(s.validate(), back.validate());
        }
    }

    /// The RNG seeds were once written `seed`; that key still reads as `rng_seed`.
    #[test]
    fn the_old_seed_key_reads_as_rng_seed() {
        let old = include_str!("../../scenarios/fleet.toml");
        assert!(old.contains("\nseed = 1\n"));
        let s = FleetScenario::from_toml(old).unwrap();
        let new = old.replace("\nseed = 1\n", "\nrng_seed = 1\n");
        assert_eq!(FleetScenario::from_toml(&new).unwrap(), s);
        assert_eq!(s.fleet.rng_seed, 1);
        let walk = "start = [0.0, 0.0]\ncount = 3\nstep_min = 1.0\nstep_max = 2.0\nturn = 0.1\n";
        let a: WalkSpec = toml::from_str(&format!("{walk}seed = 9")).unwrap();
        let b: WalkSpec = toml::from_str(&format!("{walk}rng_seed = 9")).unwrap();
        assert_eq!((a, a.rng_seed), (b, 9));
    }

    /// Issue 11's reproducer (2,000 vehicles × 10⁶ waypoints) and its relatives are
    /// refused from the counts alone, before a single waypoint is generated.
    #[test]
    fn fleets_over_the_budget_are_refused_before_generating_waypoints() {
        let base = FleetScenario::from_toml(include_str!("../../scenarios/fleet.toml")).unwrap();
        base.validate().unwrap();
        let sine = |count| {
            WaypointSpec::Sine(SineSpec {
                amplitude: 1.0,
                omega: 0.1,
                dy: 1.0,
                count,
                offset: [0.0, 0.0],
            })
        };
        let mut s = base.clone();
        let v = s.fleet.vehicles[0].clone();
        s.fleet.vehicles = (0..2000)
            .map(|k| VehicleSpec {
                id: k,
                waypoints: sine(1_000_000),
                ..v.clone()
            })
            .collect();
        let e = s.validate().unwrap_err();
        assert_eq!(e.path, "fleet.vehicles");
        assert!(
            e.reason.contains("2000000000 waypoints (all vehicles together) above limits.max_waypoints = 10000000"),
            "{e}"
        );
        s.limits.max_waypoints = u64::MAX;
        let e = s.validate().unwrap_err();
        assert!(
            e.reason.starts_with("2000000000 waypoints needs ~134.1 GB"),
            "{e}"
        );
        let mut s = base.clone();
        s.fleet.steps = 10_000_000;
        assert!(s
            .validate()
            .unwrap_err()
            .reason
            .contains("above limits.max_steps"));
        s.limits.max_steps = 10_000_000;
        s.fleet.vehicles = (0..5000)
            .map(|k| VehicleSpec {
                id: k,
                waypoints: sine(10),
                ..v.clone()
            })
            .collect();
        let e = s.validate().unwrap_err();
        assert_eq!(e.path, "fleet.steps");
        assert!(
            e.reason
                .starts_with("10000000 steps × 5000 vehicles needs ~"),
            "{e}"
        );
        let mut s = base.clone();
        s.fleet.vehicles = (0..10_001)
            .map(|k| VehicleSpec { id: k, ..v.clone() })
            .collect();
        assert!(s
            .validate()
            .unwrap_err()
            .reason
            .contains("10001 vehicles above limits.max_vehicles"));
    }

    #[test]
    fn the_seed_waypoints_step_at_least_five_metres() {
        let s = FleetScenario::from_toml(include_str!("../../scenarios/fleet.toml")).unwrap();
        for v in &s.fleet.vehicles {
            let (step, _) = largest_step(&v.waypoints.points());
            assert!(step >= 5.0, "vehicle {}: {step}", v.id);
        }
    }
}

#[cfg(test)]
mod fuzz {
    use super::*;
    use proptest::prelude::*;

    fn config(cases: u32) -> ProptestConfig {
        crate::scenario::single::fuzz_config(cases, 0xf1ee7)
    }

    proptest! {
        #![proptest_config(config(256))]
        /// Arbitrary text never panics the fleet loader.
        #[test]
        fn arbitrary_text_never_panics(text in ".{0,400}") {
            let _ = FleetScenario::from_toml(&text);
        }

        /// The shipped fleet scenario with one byte replaced never panics the loader or
        /// the waypoint generators it validates.
        #[test]
        fn mutated_fleet_text_never_panics(pos in 0usize..5000, byte in 0u8..128) {
            let mut text = include_str!("../../scenarios/fleet.toml").as_bytes().to_vec();
            let p = pos % text.len();
            text[p] = byte;
            let _ = FleetScenario::from_toml(&String::from_utf8_lossy(&text));
        }
    }
}
