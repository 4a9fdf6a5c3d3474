//! The fleet coordinator: the protocol of section 4.3.3 (TM steps 1–9 and ST-MPC-i
//! steps 1–15).
//!
//! Every step each vehicle (in parallel, rayon) finds `l_i(t)` in its class's family at
//! its current waypoint, and if `l_i = 0` requests the next waypoint with its index `l'`
//! there. The traffic manager ([`crate::tm::decide`]) answers Go or Stop; a vehicle that
//! goes switches waypoint and is re-indexed; then every vehicle applies its ST-MPC input
//! ([`Tracking`]) to its dynamics ([`VehiclePlant`]) for one period of the engine's
//! closed loop ([`stmpc_engine::plant::advance`]).
//!
//! Vehicles of one class share one family, computed once around the origin and shifted
//! per waypoint (translation invariance: `Tˡ(r) = Tˡ + x_eq(r)`); their projected
//! regions are computed once per index. A fleet of 10,000 vehicles of 5 classes holds
//! 5 families.
//!
//! Under the fair rule ([`crate::tm::TmRule::Fair`]) a requester also offers its detours ([`crate::detour`]: shorter steps, side-steps and a step
//! back, each within `δ` of both its waypoints); a detour that is granted is inserted into
//! its waypoint list. Waiting is bounded under the assumptions of [`crate::fair`]; each
//! step reports the vehicles stopped for more than `starvation_steps` consecutive steps
//! (*starving*), the vehicles in a wait-for cycle ([`crate::waitfor`]), and the urgent
//! requesters refused, with the reason ([`crate::fair::Refusal`]).

use crate::fair::UrgentRefusal;
use crate::region::{Region, Shape};
use crate::tm::{decide, Report, TmRule, TmSettings};
use crate::{GraphError, Result};
use faer::Mat;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;
use stmpc_engine::controller::{Controller, Mode};
use stmpc_engine::plant::{advance, Plant, Policy};
use stmpc_engine::LtiSystem;
use stmpc_geometry::Tolerance;

/// One class of vehicles: dynamics, constraints, controller and family (around 0).
#[derive(Clone)]
pub struct VehicleClass {
    /// The controller (family at the origin, `x_eq = 0`).
    pub controller: Controller,
    /// The position coordinates in the state.
    pub pos: [usize; 2],
    /// The largest waypoint step the family was grown for (eq. (60)).
    pub delta: f64,
    /// `x_eq(r) = E r`, `u_eq(r) = F r` (from the system's equilibria).
    e: Mat<f64>,
    f: Mat<f64>,
    /// The projected region of `Tˡ`, per index.
    shapes: Vec<Arc<Shape>>,
}

impl VehicleClass {
    /// Builds a class; the equilibria and projected regions are computed here.
    ///
    /// # Errors
    /// An invalid selector, no equilibrium for position targets, or a projection error.
    pub fn new(controller: Controller, pos: [usize; 2], delta: f64, class: usize) -> Result<Self> {
        let sys = controller.system();
        let n = sys.n();
        if pos[0] >= n || pos[1] >= n || pos[0] == pos[1] {
            return Err(GraphError::BadSelector {
                class,
                coords: pos,
                n,
            });
        }
        if !(delta.is_finite() && delta >= 0.0) {
            return Err(GraphError::InvalidSetting {
                what: "class.delta",
                value: delta,
                reason: "must be finite and ≥ 0",
            });
        }
        let c = Mat::from_fn(2, n, |i, j| if j == pos[i] { 1.0 } else { 0.0 });
        let (x1, u1) = sys.equilibrium(&c, &[1.0, 0.0])?;
        let (x2, u2) = sys.equilibrium(&c, &[0.0, 1.0])?;
        let e = Mat::from_fn(n, 2, |i, j| if j == 0 { x1[i] } else { x2[i] });
        let f = Mat::from_fn(sys.m(), 2, |i, j| if j == 0 { u1[i] } else { u2[i] });
        let tol = Tolerance::DEFAULT;
        let shapes = controller
            .family()
            .sets
            .iter()
            .enumerate()
            .map(|(l, s)| {
                Shape::from_set(s, pos, &tol, &format!("class {class}, T^{l}")).map(Arc::new)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(VehicleClass {
            controller,
            pos,
            delta,
            e,
            f,
            shapes,
        })
    }

    fn x_eq(&self, r: [f64; 2]) -> Vec<f64> {
        (0..self.e.nrows())
            .map(|i| self.e[(i, 0)] * r[0] + self.e[(i, 1)] * r[1])
            .collect()
    }

    fn u_eq(&self, r: [f64; 2]) -> Vec<f64> {
        (0..self.f.nrows())
            .map(|i| self.f[(i, 0)] * r[0] + self.f[(i, 1)] * r[1])
            .collect()
    }

    /// `x − x_eq(r)`: the state in the coordinates of the family around the origin.
    fn deviation(&self, x: &[f64], r: [f64; 2]) -> Vec<f64> {
        x.iter().zip(self.x_eq(r)).map(|(a, b)| a - b).collect()
    }

    /// `l(x)` in the family at waypoint `r`.
    pub fn index_at(&self, x: &[f64], r: [f64; 2]) -> Option<usize> {
        self.controller.membership_index(&self.deviation(x, r))
    }

    /// The region of a vehicle with index `l` at waypoint `r` (eq. (61)).
    pub fn region(&self, l: usize, r: [f64; 2]) -> Region {
        let k = l.saturating_sub(1).min(self.shapes.len() - 1);
        Region::new(self.shapes[k].clone(), r)
    }

    /// Number of sets `N + 1`.
    pub fn n_sets(&self) -> usize {
        self.shapes.len()
    }

    /// The class's local controller tracking waypoint `r`.
    pub fn tracking(&self, r: [f64; 2]) -> Tracking<'_> {
        Tracking {
            class: self,
            waypoint: r,
        }
    }
}

/// A vehicle's dynamics over one step, as a [`Plant`]: its class's model
/// `x⁺ = A x + B u + d` with the disturbance `d` of that step, measured exactly.
pub struct VehiclePlant<'a> {
    model: &'a LtiSystem,
    x: Vec<f64>,
    disturbance: Vec<f64>,
}

impl<'a> VehiclePlant<'a> {
    /// The vehicle at state `x` under `model`, disturbed by `disturbance` in the next step.
    pub fn new(model: &'a LtiSystem, x: Vec<f64>, disturbance: Vec<f64>) -> Self {
        VehiclePlant {
            model,
            x,
            disturbance,
        }
    }

    /// The state, consuming the plant.
    pub fn into_state(self) -> Vec<f64> {
        self.x
    }
}

impl Plant for VehiclePlant<'_> {
    type Error = GraphError;

    fn state(&self) -> &[f64] {
        &self.x
    }

    /// `x ← A x + B u + d`.
    ///
    /// # Errors
    /// An input of the wrong length.
    fn step(&mut self, u: &[f64]) -> Result<()> {
        if u.len() != self.model.m() {
            return Err(GraphError::Engine(stmpc_engine::EngineError::Shape {
                what: "vehicle input",
                expected_rows: self.model.m(),
                expected_cols: 1,
                rows: u.len(),
                cols: 1,
            }));
        }
        let mut xn = self.model.step(&self.x, u)?;
        xn.iter_mut()
            .zip(&self.disturbance)
            .for_each(|(a, b)| *a += b);
        self.x = xn;
        Ok(())
    }

    fn sampling_time(&self) -> Option<f64> {
        self.model.sampling_time()
    }
}

/// A class's local ST-MPC tracking one waypoint `r`, as a [`Policy`]:
/// `u = u_eq(r) + κ(x − x_eq(r))`, with the family around the origin; records `l(t)`
/// and the mode.
pub struct Tracking<'a> {
    class: &'a VehicleClass,
    waypoint: [f64; 2],
}

impl Policy for Tracking<'_> {
    type Record = (usize, Mode);
    type Error = GraphError;

    fn decide(&mut self, y: &[f64]) -> Result<(Vec<f64>, (usize, Mode))> {
        let (c, r) = (self.class, self.waypoint);
        let dec = c.controller.step(&c.deviation(y, r))?;
        let u: Vec<f64> = dec.u.iter().zip(c.u_eq(r)).map(|(a, b)| a + b).collect();
        Ok((u, (dec.index, dec.mode)))
    }
}

/// One vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Vehicle {
    /// Unique id.
    pub id: usize,
    /// Class index.
    pub class: usize,
    /// State.
    pub x: Vec<f64>,
    /// Waypoints `r(0), r(1), …`.
    pub waypoints: Vec<[f64; 2]>,
    /// Current waypoint index `k`.
    pub k: usize,
    /// Consecutive steps stopped.
    pub stopped_for: u64,
    /// Total stops.
    pub stops: u64,
    /// Waypoints inserted into `waypoints` (intermediate points, detours and the returns
    /// from detours): `k − inserted` of the original waypoints after `r(0)` are reached
    /// once a pending return is passed.
    pub inserted: usize,
}

impl Vehicle {
    /// Position `C x`.
    pub fn position(&self, pos: [usize; 2]) -> [f64; 2] {
        [self.x[pos[0]], self.x[pos[1]]]
    }
}

/// Fleet settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FleetSettings {
    /// The traffic manager's settings.
    pub tm: TmSettings,
    /// A vehicle stopped for more steps than this is reported as starving.
    pub starvation_steps: u64,
    /// Waypoint refinement (0 = off, the thesis's protocol): a requester stopped for
    /// `j·refine_after` consecutive steps (`j ≤ 4`) requests the intermediate waypoint
    /// `r(k) + 2^{−j}(r(k+1) − r(k))` instead. A shorter step needs a smaller index `l'`
    /// and so a smaller region, which breaks wait-for cycles between clustered vehicles.
    /// Safety is unchanged: the request passes the same checks, and a step shorter than
    /// `δ` keeps Proposition 3. A granted intermediate point is inserted into the
    /// vehicle's waypoint list.
    pub refine_after: u64,
}

impl Default for FleetSettings {
    fn default() -> Self {
        FleetSettings {
            tm: TmSettings::default(),
            starvation_steps: 50,
            refine_after: 0,
        }
    }
}

/// One vehicle's report with its indices (see [`Fleet::reports`]).
#[derive(Debug, Clone)]
pub struct VehicleReport {
    /// `l_i(t)` at the current waypoint.
    pub index: usize,
    /// `(l', region)` at the next waypoint, when the vehicle requests a switch.
    pub request: Option<(usize, Region)>,
    /// The detours offered with the request (their regions are `report.alternatives`).
    pub detours: Vec<Detour>,
    /// What the traffic manager receives.
    pub report: Report,
}

/// A detour a requester offers: a waypoint within `δ` of its current one
/// ([`crate::detour`]), its index `l'` there, and whether the vehicle returns to its
/// current waypoint afterwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detour {
    /// The detour waypoint.
    pub waypoint: [f64; 2],
    /// `l'` at that waypoint.
    pub index: usize,
    /// The vehicle goes back to its current waypoint before the next one.
    pub returns: bool,
}

/// What happened in one fleet step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepReport {
    /// `l_i(t)` per vehicle (after re-indexing).
    pub index: Vec<usize>,
    /// Vehicles (positions in the fleet) that requested a switch.
    pub requested: Vec<usize>,
    /// Vehicles that switched.
    pub switched: Vec<usize>,
    /// Vehicles stopped by the selection rule.
    pub stopped: Vec<usize>,
    /// Vehicles stopped by the final verification in addition.
    pub stopped_by_verification: Vec<usize>,
    /// Vehicles that switched to a detour (inserted into their waypoint lists).
    pub detoured: Vec<usize>,
    /// Urgent vehicles granted by precedence (fair rule).
    pub granted_by_precedence: Vec<usize>,
    /// Urgent vehicles refused, and why (fair rule; positions in the fleet).
    pub refusals: Vec<UrgentRefusal>,
    /// Narrow-phase tests of the eq. (62) graph.
    pub narrow_tests: usize,
    /// The thesis's LP count for the same graph.
    pub seed_lp_count: usize,
    /// Starving vehicles.
    pub starving: Vec<usize>,
    /// Vehicles in a wait-for cycle ([`crate::waitfor`]).
    pub in_wait_cycle: Vec<usize>,
    /// Vehicles whose report was lost this step (kept at their current region).
    pub lost_reports: Vec<usize>,
}

/// A fleet of vehicles of several classes, coordinated by the traffic manager.
pub struct Fleet {
    /// The classes.
    pub classes: Vec<VehicleClass>,
    /// The vehicles.
    pub vehicles: Vec<Vehicle>,
    /// Settings.
    pub settings: FleetSettings,
}

impl Fleet {
    /// Validates the fleet: unique ids, known classes, waypoint steps within each
    /// class's `δ`, initial states inside the domain of attraction at `r(0)`, and
    /// initial regions pairwise farther apart than `d_min` (eq. (65)).
    ///
    /// # Errors
    /// The corresponding [`GraphError`] naming the vehicle.
    pub fn new(
        classes: Vec<VehicleClass>,
        vehicles: Vec<Vehicle>,
        settings: FleetSettings,
    ) -> Result<Self> {
        settings.tm.validate()?;
        let mut seen = std::collections::HashMap::new();
        for (k, v) in vehicles.iter().enumerate() {
            if let Some(&first) = seen.get(&v.id) {
                return Err(GraphError::DuplicateVehicleId {
                    id: v.id,
                    first,
                    second: k,
                });
            }
            seen.insert(v.id, k);
            let c = classes.get(v.class).ok_or(GraphError::UnknownClass {
                vehicle: k,
                class: v.class,
                classes: classes.len(),
            })?;
            if v.waypoints.is_empty() || v.k >= v.waypoints.len() {
                return Err(GraphError::InvalidSetting {
                    what: "vehicle waypoint index k (or empty waypoint list); vehicle",
                    value: k as f64,
                    reason: "k must index the waypoint list",
                });
            }
            for (i, w) in v.waypoints.windows(2).enumerate() {
                let step = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                if step > c.delta + 1e-9 {
                    return Err(GraphError::WaypointStepTooLarge {
                        vehicle: k,
                        index: i + 1,
                        step,
                        delta: c.delta,
                        class: v.class,
                    });
                }
            }
            if v.x.len() != c.controller.system().n()
                || c.index_at(&v.x, v.waypoints[v.k]).is_none()
            {
                return Err(GraphError::InitialOutsideDomain { vehicle: k });
            }
        }
        let fleet = Fleet {
            classes,
            vehicles,
            settings,
        };
        let regions: Vec<Region> = fleet
            .vehicles
            .iter()
            .map(|v| {
                let c = &fleet.classes[v.class];
                let l = c.index_at(&v.x, v.waypoints[v.k]).unwrap_or(0);
                // eq. (65): the whole family up to l(0)
                Region::new(
                    c.shapes[l.min(c.shapes.len() - 1)].clone(),
                    v.waypoints[v.k],
                )
            })
            .collect();
        let refs: Vec<&Region> = regions.iter().collect();
        let (pairs, _) =
            crate::collision::conflicting_pairs(&refs, fleet.settings.tm.d_min, &|_, _| false);
        if let Some(&(a, b)) = pairs.first() {
            return Err(GraphError::OverlappingInitialRegions {
                a,
                b,
                d_min: fleet.settings.tm.d_min,
            });
        }
        Ok(fleet)
    }

    /// The waypoint vehicle `v` requests (see [`FleetSettings::refine_after`]).
    fn requested_waypoint(&self, v: &Vehicle) -> [f64; 2] {
        requested_waypoint(&self.settings, v)
    }

    /// Whether requesters offer detours: under the fair rule.
    fn offers_detours(&self) -> bool {
        self.settings.tm.rule == TmRule::Fair
    }

    /// The detours of requester `v` ([`crate::detour::detour_waypoints`] toward its next
    /// waypoint), without its request's waypoint and those outside its family.
    fn detours(&self, v: &Vehicle) -> Vec<Detour> {
        let c = &self.classes[v.class];
        let requested = self.requested_waypoint(v);
        crate::detour::detour_waypoints(v.waypoints[v.k], v.waypoints[v.k + 1], c.delta)
            .into_iter()
            .filter(|p| p.at != requested)
            .filter_map(|p| {
                c.index_at(&v.x, p.at).map(|index| Detour {
                    waypoint: p.at,
                    index,
                    returns: p.returns,
                })
            })
            .collect()
    }

    /// What every vehicle reports to the traffic manager now (TM step 1; ST-MPC-i steps
    /// 1–8): its index `l_i`, its switch request `(l', region at r(k+1))` when `l_i = 0`
    /// and its report arrived (`lost(k)` false), and its current region.
    ///
    /// # Errors
    /// A vehicle outside its domain of attraction.
    pub fn reports(&self, lost: &(dyn Fn(usize) -> bool + Sync)) -> Result<Vec<VehicleReport>> {
        let classes = &self.classes;
        self.vehicles
            .par_iter()
            .enumerate()
            .map(|(k, v)| {
                let c = &classes[v.class];
                let r = v.waypoints[v.k];
                let l = c.index_at(&v.x, r).ok_or(GraphError::Engine(
                    stmpc_engine::EngineError::OutsideDomain {
                        state: v.x.clone(),
                        n_sets_minus_one: c.n_sets() - 1,
                        violation: f64::NAN,
                    },
                ))?;
                let request = if l == 0 && v.k + 1 < v.waypoints.len() && !lost(k) {
                    let rn = self.requested_waypoint(v);
                    c.index_at(&v.x, rn).map(|ln| (ln, c.region(ln, rn)))
                } else {
                    None
                };
                let detours = if request.is_some() && self.offers_detours() {
                    self.detours(v)
                } else {
                    Vec::new()
                };
                let report = Report {
                    id: v.id,
                    current: c.region(l, r),
                    requested: request.as_ref().map(|(_, g)| g.clone()),
                    alternatives: detours
                        .iter()
                        .map(|d| c.region(d.index, d.waypoint))
                        .collect(),
                    waited: v.stopped_for,
                };
                Ok(VehicleReport {
                    index: l,
                    request,
                    detours,
                    report,
                })
            })
            .collect()
    }

    /// One step: indices and requests (parallel), the traffic manager, switches, inputs
    /// (parallel), and the plant update with the disturbance `d(k)` for vehicle `k`.
    /// `lost(k)` marks vehicles whose report did not arrive (treated fail-safe).
    ///
    /// # Errors
    /// A vehicle outside its domain of attraction (excluded by the guarantees for
    /// admissible disturbances), or an unresolvable conflict.
    pub fn step(
        &mut self,
        d: &(dyn Fn(usize) -> Vec<f64> + Sync),
        lost: &(dyn Fn(usize) -> bool + Sync),
    ) -> Result<StepReport> {
        let vr = self.reports(lost)?;
        let classes = &self.classes;
        let reports: Vec<Report> = vr.iter().map(|r| r.report.clone()).collect();
        let decision = decide(&reports, &self.settings.tm)?;
        let requested: Vec<usize> = (0..reports.len())
            .filter(|&k| reports[k].requested.is_some())
            .collect();
        let mut switched = Vec::new();
        let mut index = Vec::with_capacity(self.vehicles.len());
        let mut detoured = Vec::new();
        for (k, v) in self.vehicles.iter_mut().enumerate() {
            let (l, req) = (vr[k].index, &vr[k].request);
            if decision.go[k] {
                let (rn, ln) = match decision.alternative[k].and_then(|m| vr[k].detours.get(m)) {
                    Some(d) => {
                        detoured.push(k);
                        if d.returns {
                            v.waypoints.insert(v.k + 1, v.waypoints[v.k]);
                            v.inserted += 1;
                        }
                        (d.waypoint, d.index)
                    }
                    None => (
                        requested_waypoint(&self.settings, v),
                        req.as_ref().map_or(l, |(ln, _)| *ln),
                    ),
                };
                if rn != v.waypoints[v.k + 1] {
                    v.waypoints.insert(v.k + 1, rn);
                    v.inserted += 1;
                }
                v.k += 1;
                v.stopped_for = 0;
                switched.push(k);
                index.push(ln);
            } else {
                if reports[k].requested.is_some() {
                    v.stopped_for += 1;
                    v.stops += 1;
                }
                index.push(l);
            }
        }
        let in_wait_cycle =
            crate::waitfor::wait_cycles(&reports, &decision.go, self.settings.tm.d_min);
        let starving = self
            .vehicles
            .iter()
            .enumerate()
            .filter(|(_, v)| v.stopped_for > self.settings.starvation_steps)
            .map(|(k, _)| k)
            .collect();
        // inputs and plant update: one period of the engine's closed loop per vehicle
        let next: Vec<Result<Vec<f64>>> = self
            .vehicles
            .par_iter()
            .enumerate()
            .map(|(k, v)| {
                let c = &classes[v.class];
                let mut plant = VehiclePlant::new(c.controller.system(), v.x.clone(), d(k));
                advance(&mut plant, &mut c.tracking(v.waypoints[v.k]))?;
                Ok(plant.into_state())
            })
            .collect();
        for (v, xn) in self.vehicles.iter_mut().zip(next) {
            v.x = xn?;
        }
        Ok(StepReport {
            index,
            stopped: decision.stopped_by_selection.clone(),
            stopped_by_verification: decision.stopped_by_verification.clone(),
            detoured,
            granted_by_precedence: decision.granted_by_precedence.clone(),
            refusals: decision.refusals.clone(),
            requested,
            switched,
            narrow_tests: decision.counts.narrow_tests,
            seed_lp_count: decision.seed_lp_count,
            starving,
            in_wait_cycle,
            lost_reports: (0..self.vehicles.len()).filter(|&k| lost(k)).collect(),
        })
    }

    /// Smallest pairwise distance between vehicle positions (brute force; tests).
    pub fn min_pairwise_distance(&self) -> f64 {
        let p: Vec<[f64; 2]> = self
            .vehicles
            .iter()
            .map(|v| v.position(self.classes[v.class].pos))
            .collect();
        let mut best = f64::INFINITY;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                best = best.min((p[i][0] - p[j][0]).hypot(p[i][1] - p[j][1]));
            }
        }
        best
    }
}

fn requested_waypoint(s: &FleetSettings, v: &Vehicle) -> [f64; 2] {
    let (r, rn) = (v.waypoints[v.k], v.waypoints[v.k + 1]);
    if s.refine_after == 0 {
        return rn;
    }
    let j = (v.stopped_for / s.refine_after).min(4) as i32;
    let f = 0.5f64.powi(j);
    [r[0] + f * (rn[0] - r[0]), r[1] + f * (rn[1] - r[1])]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use stmpc_engine::plant::FnPolicy;

    /// One period of the loop on a vehicle is its class's `A x + B u` plus the step's
    /// disturbance.
    #[test]
    fn a_vehicle_plant_is_its_model_plus_the_step_disturbance() {
        let sys = stmpc_engine::thesis::double_integrator([20.0, 15.0], 0.07).unwrap();
        let (x, d, u) = (
            vec![1.0, -2.0, 0.5, 0.3],
            vec![0.01, -0.02, 0.03, 0.0],
            [0.2, -0.1],
        );
        let mut plant = VehiclePlant::new(&sys, x.clone(), d.clone());
        let mut law = FnPolicy(|_: &[f64]| Ok::<_, GraphError>(u.to_vec()));
        let tick = advance(&mut plant, &mut law).unwrap();
        assert_eq!((tick.y, tick.u), (x.clone(), u.to_vec()));
        let expected: Vec<f64> = sys
            .step(&x, &u)
            .unwrap()
            .iter()
            .zip(&d)
            .map(|(a, b)| a + b)
            .collect();
        assert_eq!(plant.state(), &expected[..]);
        assert!(plant.step(&[0.0]).is_err());
        assert_eq!(plant.into_state(), expected);
    }
}
