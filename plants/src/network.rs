//! The classical multi-machine model of a power network (section 3.1), built from
//! validated network data ([`crate::Case`]).
//!
//! 1. Bus admittance matrix `Y` from the branches (π model, `b/2` at each end, tap
//!    `t = ratio·e^{j·shift}` on the from side, `ratio = 0` meaning `t = 1`) and bus
//!    shunts `(Gs + jBs)/baseMVA`.
//! 2. Loads as constant admittances `y_L = (P_d − jQ_d)/(baseMVA·|V|²)` at the
//!    power-flow voltages.
//! 3. Internal voltages behind `x'_d`: `I = conj(S/V)`, `E = V + j x'_d I`, with
//!    `S = (P_g + jQ_g)/baseMVA`; `δ* = arg E`.
//! 4. Kron reduction to the internal nodes: with `Y_BB = Y + diag(y_L) + diag(1/(j x'_d))`
//!    (at generator buses), `Y_red = Y_GG − Y_GB Y_BB⁻¹ Y_BG` where `Y_GG = diag(1/(j x'_d))`
//!    and `Y_GB = −Y_GG` at the generator buses. `G_ik + jB_ik = Y_red[i][k]`.
//! 5. Swing equations: `δ̇_i = ω_i`, `M_i ω̇_i = P_m,i − P_e,i(δ) − D_i ω_i + u_i` with
//!    `M_i = 2H_i/ω_s` and eq. (16) read as
//!    `P_e,i = Σ_k |E_i||E_k| [G_ik cos(δ_i − δ_k) + B_ik sin(δ_i − δ_k)]` (the thesis prints
//!    `G_ik[cos(·) + B_ik sin(·)]`, a typo: the standard form is used). `P_m,i = P_e,i(δ*)`,
//!    so `δ*` is an equilibrium of the classical model.
//!
//! A three-phase fault at bus `f` grounds it (`V_f = 0`): the fault-on reduced matrix is
//! the Kron reduction with bus `f` removed. Integration is fixed-step RK4 with the input
//! held over each call ([`Network::integrate`]; [`crate::NetworkPlant`] holds it over a
//! sampling period).
//!
//! What is refused when the model is built ([`Network::from_case`]):
//!
//! * data that is not a solved power flow: at every bus the injection
//!   `V_i conj((Y V)_i)` must equal `(S_g − S_d)/baseMVA` within
//!   [`POWER_FLOW_TOLERANCE`] (the published case39 holds to 2.9e-5 p.u.);
//! * a reduced network that does not reproduce the power flow:
//!   `|P_m,i − P_g,i| ≤` [`POWER_FLOW_TOLERANCE`] at every generator (7.5e-7 p.u. for
//!   case39).

use crate::case::{Case, POWER_FLOW_TOLERANCE};
use crate::{PlantError, Result};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};

/// The classical model of a network.
#[derive(Debug, Clone)]
pub struct Network {
    /// Generator buses, in the case's generator order.
    pub gen_bus: Vec<usize>,
    /// Inertia constants `H_i` (s, system base).
    pub h: Vec<f64>,
    /// `M_i = 2H_i/ω_s`.
    pub m: Vec<f64>,
    /// Damping `D_i` (p.u. power per rad/s).
    pub d: Vec<f64>,
    /// `|E_i|`.
    pub e: Vec<f64>,
    /// `δ*_i = arg E_i` (rad).
    pub delta_eq: Vec<f64>,
    /// `P_m,i = P_e,i(δ*)` (p.u.).
    pub pm: Vec<f64>,
    /// `P_g,i` of the power flow (p.u.), to compare with `P_m`.
    pub pg: Vec<f64>,
    /// `G + jB` of the pre-fault reduced network.
    pub y: Mat<c64>,
    /// Bus ids, in the case's order.
    pub bus_ids: Vec<usize>,
    /// Everything needed to reduce with a faulted bus.
    y_bb: Mat<c64>,
    gen_rows: Vec<usize>,
    xd: Vec<f64>,
}

impl Network {
    /// Parses, validates and builds in one go (tests and small cases; a caller with a
    /// memory budget checks [`Case::model_bytes`] between the two).
    ///
    /// # Errors
    /// As [`Case::from_json`] and [`Network::from_case`].
    pub fn from_json(text: &str, damping: &[f64]) -> Result<Self> {
        Network::from_case(&Case::from_json(text)?, damping)
    }

    /// Builds the model from validated data; `damping` gives `D_i` per generator (one
    /// value = the same for all). Allocates [`Case::model_bytes`]: check it first.
    ///
    /// # Errors
    /// Damping of the wrong length or sign, data that is not a solved power flow, a
    /// singular network, or a reduced network that does not reproduce the power flow
    /// (both within [`POWER_FLOW_TOLERANCE`], naming the bus).
    pub fn from_case(case: &Case, damping: &[f64]) -> Result<Self> {
        let c = &case.data;
        let ng = case.generators();
        let damping = match damping.len() {
            1 => vec![damping[0]; ng],
            n if n == ng => damping.to_vec(),
            n => {
                return Err(PlantError::DampingCount {
                    given: n,
                    generators: ng,
                })
            }
        };
        if damping.iter().any(|d| !(d.is_finite() && *d >= 0.0)) {
            return Err(PlantError::DampingValue);
        }
        let base = c.baseMVA;
        let mut y = bus_admittance(case);
        let v: Vec<c64> = c
            .bus
            .iter()
            .map(|b| {
                c64::new(
                    b.Vm * b.Va.to_radians().cos(),
                    b.Vm * b.Va.to_radians().sin(),
                )
            })
            .collect();
        for (i, b) in c.bus.iter().enumerate() {
            y[(i, i)] += c64::new(b.Gs / base, b.Bs / base);
        }
        check_bus_injections(case, &y, &v)?;
        for (i, b) in c.bus.iter().enumerate() {
            // the constant-admittance load
            y[(i, i)] += c64::new(b.Pd, -b.Qd) / (base * b.Vm * b.Vm);
        }
        let omega_s = 2.0 * std::f64::consts::PI * c.f_nominal_Hz;
        let (mut gen_rows, mut xd, mut h, mut e_c, mut pg) =
            (vec![], vec![], vec![], vec![], vec![]);
        for (&k, &mk) in case.gens.iter().zip(&case.machine_of) {
            let (g, mac) = (&c.gen[k], &c.gen_dynamic_system_base.machines[mk]);
            let i = case.row[&g.bus];
            let s = c64::new(g.Pg / base, g.Qg / base);
            let cur = (s / v[i]).conj();
            e_c.push(v[i] + c64::new(0.0, mac.xd_prime) * cur);
            gen_rows.push(i);
            xd.push(mac.xd_prime);
            h.push(mac.h);
            pg.push(g.Pg / base);
        }
        let mut y_bb = y;
        for (k, &i) in gen_rows.iter().enumerate() {
            y_bb[(i, i)] += c64::new(0.0, -1.0 / xd[k]);
        }
        let red = reduce(&y_bb, &gen_rows, &xd, None)?;
        let mut net = Network {
            gen_bus: case.gens.iter().map(|&k| c.gen[k].bus).collect(),
            m: h.iter().map(|hh| 2.0 * hh / omega_s).collect(),
            h,
            d: damping,
            e: e_c.iter().map(|e| e.norm()).collect(),
            delta_eq: e_c.iter().map(|e| e.arg()).collect(),
            pm: Vec::new(),
            pg,
            y: red,
            bus_ids: c.bus.iter().map(|b| b.id).collect(),
            y_bb,
            gen_rows,
            xd,
        };
        net.pm = net.pe(&net.delta_eq, &net.y);
        let worst = (0..ng)
            .map(|i| (i, (net.pm[i] - net.pg[i]).abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, e)) = worst.filter(|w| w.1.is_nan() || w.1 > POWER_FLOW_TOLERANCE) {
            return Err(PlantError::ReducedMismatch {
                bus: net.gen_bus[i],
                index: case.gens[i],
                mismatch: e,
            });
        }
        Ok(net)
    }

    /// The largest `|P_m − P_g|`, p.u. (at most [`POWER_FLOW_TOLERANCE`]).
    pub fn power_flow_mismatch(&self) -> f64 {
        self.pm
            .iter()
            .zip(&self.pg)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    /// Number of generators.
    pub fn n(&self) -> usize {
        self.m.len()
    }

    /// The position of the generator at bus `bus`, if there is one.
    pub fn generator_at(&self, bus: usize) -> Option<usize> {
        self.gen_bus.iter().position(|&b| b == bus)
    }

    /// The equilibrium `x* = [δ*, 0]`.
    pub fn equilibrium(&self) -> Vec<f64> {
        let n = self.n();
        self.delta_eq.iter().copied().chain(vec![0.0; n]).collect()
    }

    /// The continuous-time model `(A_c, B_c)` of unit `i` on `x = [δ − δ*, ω]` once its
    /// accelerating power is compensated (`u = −P_a + u_c`): `δ̇ = ω`,
    /// `M_i ω̇ = −D_i ω + u_c`, i.e. `A_c = [0 1; 0 −D_i/M_i]`, `B_c = [0; 1/M_i]`.
    pub fn compensated_unit(&self, i: usize) -> (Mat<f64>, Mat<f64>) {
        let (m, d) = (self.m[i], self.d[i]);
        (
            faer::mat![[0.0, 1.0], [0.0, -d / m]],
            faer::mat![[0.0], [1.0 / m]],
        )
    }

    /// The reduced matrix with bus `bus_id` grounded (a bolted three-phase fault).
    ///
    /// # Errors
    /// An unknown bus, or a singular reduced network.
    pub fn faulted(&self, bus_id: usize) -> Result<Mat<c64>> {
        let f = self
            .bus_ids
            .iter()
            .position(|&b| b == bus_id)
            .ok_or(PlantError::UnknownFaultBus { bus: bus_id })?;
        reduce(&self.y_bb, &self.gen_rows, &self.xd, Some(f))
    }

    /// Eq. (16): electrical powers at angles `delta` for the reduced matrix `y`.
    pub fn pe(&self, delta: &[f64], y: &Mat<c64>) -> Vec<f64> {
        let n = self.n();
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|k| {
                        let a = delta[i] - delta[k];
                        self.e[i] * self.e[k] * (y[(i, k)].re * a.cos() + y[(i, k)].im * a.sin())
                    })
                    .sum()
            })
            .collect()
    }

    /// Accelerating powers `P_a = P_m − P_e(δ)`.
    pub fn pa(&self, delta: &[f64], y: &Mat<c64>) -> Vec<f64> {
        self.pe(delta, y)
            .iter()
            .zip(&self.pm)
            .map(|(pe, pm)| pm - pe)
            .collect()
    }

    /// `ẋ` for `x = [δ₁…δ_n, ω₁…ω_n]` and inputs `u`.
    pub fn rhs(&self, x: &[f64], u: &[f64], y: &Mat<c64>) -> Vec<f64> {
        self.rhs_and_pa(x, u, y).0
    }

    /// `ẋ` and the accelerating powers it was computed with.
    fn rhs_and_pa(&self, x: &[f64], u: &[f64], y: &Mat<c64>) -> (Vec<f64>, Vec<f64>) {
        let n = self.n();
        let pa = self.pa(&x[..n], y);
        let mut dx = vec![0.0; 2 * n];
        for i in 0..n {
            dx[i] = x[n + i];
            dx[n + i] = (pa[i] - self.d[i] * x[n + i] + u[i]) / self.m[i];
        }
        (dx, pa)
    }

    /// `steps` RK4 steps of length `h` with `u` held.
    pub fn integrate(&self, x: &mut [f64], u: &[f64], y: &Mat<c64>, h: f64, steps: usize) {
        for _ in 0..steps {
            self.rk4(x, u, y, h);
        }
    }

    /// One RK4 step of length `h` with `u` held; returns `P_a` at its start.
    pub(crate) fn rk4(&self, x: &mut [f64], u: &[f64], y: &Mat<c64>, h: f64) -> Vec<f64> {
        let axpy = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + s * b).collect()
        };
        let (k1, pa) = self.rhs_and_pa(x, u, y);
        let k2 = self.rhs(&axpy(x, &k1, h / 2.0), u, y);
        let k3 = self.rhs(&axpy(x, &k2, h / 2.0), u, y);
        let k4 = self.rhs(&axpy(x, &k3, h), u, y);
        for i in 0..x.len() {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        pa
    }
}

/// The bus admittance matrix of the branches in service (π model with taps).
fn bus_admittance(case: &Case) -> Mat<c64> {
    let nb = case.buses();
    let zero = c64::new(0.0, 0.0);
    let mut y = Mat::<c64>::from_fn(nb, nb, |_, _| zero);
    for br in case.branches() {
        let (f, t, d) = (br.from, br.to, br.data);
        let ys = c64::new(1.0, 0.0) / c64::new(d.r, d.x);
        let bc = c64::new(0.0, d.b / 2.0);
        let ratio = if d.ratio == 0.0 { 1.0 } else { d.ratio };
        let sh = d.shift.to_radians();
        let tap = c64::new(ratio * sh.cos(), ratio * sh.sin());
        let tt = tap * tap.conj();
        y[(f, f)] += (ys + bc) / tt;
        y[(t, t)] += ys + bc;
        y[(f, t)] -= ys / tap.conj();
        y[(t, f)] -= ys / tap;
    }
    y
}

/// Refuses data that is not a solved power flow: at each bus the injection
/// `V_i conj((Y V)_i)` of the network `y` (branches and shunts) against the scheduled
/// `(S_g − S_d)/baseMVA`, within [`POWER_FLOW_TOLERANCE`].
fn check_bus_injections(case: &Case, y: &Mat<c64>, v: &[c64]) -> Result<()> {
    let c = &case.data;
    let base = c.baseMVA;
    let mut scheduled: Vec<c64> = c
        .bus
        .iter()
        .map(|b| c64::new(-b.Pd / base, -b.Qd / base))
        .collect();
    for &k in &case.gens {
        let g = &c.gen[k];
        scheduled[case.row[&g.bus]] += c64::new(g.Pg / base, g.Qg / base);
    }
    let nb = v.len();
    let mut worst = (0, 0.0f64, c64::new(0.0, 0.0));
    for i in 0..nb {
        let mut current = c64::new(0.0, 0.0);
        for k in 0..nb {
            current += y[(i, k)] * v[k];
        }
        let d = v[i] * current.conj() - scheduled[i];
        let e = d.norm();
        if e.is_nan() || e > worst.1 {
            worst = (i, e, d);
        }
    }
    let (i, e, d) = worst;
    if e.is_nan() || e > POWER_FLOW_TOLERANCE {
        return Err(PlantError::NotAPowerFlow {
            index: i,
            bus: c.bus[i].id,
            mismatch: e,
            dp: d.re,
            dq: d.im,
        });
    }
    Ok(())
}

/// Kron reduction to the internal nodes, optionally with bus `fault` grounded.
fn reduce(
    y_bb: &Mat<c64>,
    gen_rows: &[usize],
    xd: &[f64],
    fault: Option<usize>,
) -> Result<Mat<c64>> {
    let keep: Vec<usize> = (0..y_bb.nrows()).filter(|&i| Some(i) != fault).collect();
    let nb = keep.len();
    let ng = gen_rows.len();
    let zero = c64::new(0.0, 0.0);
    let ybb = Mat::<c64>::from_fn(nb, nb, |i, j| y_bb[(keep[i], keep[j])]);
    // Y_BG: column k has −1/(j x'_d) at generator k's bus (if not grounded)
    let ybg = Mat::<c64>::from_fn(nb, ng, |i, k| {
        if keep[i] == gen_rows[k] {
            c64::new(0.0, 1.0 / xd[k])
        } else {
            zero
        }
    });
    let sol = ybb.partial_piv_lu().solve(&ybg);
    let mut red = Mat::<c64>::from_fn(ng, ng, |i, k| {
        if i == k {
            c64::new(0.0, -1.0 / xd[i])
        } else {
            zero
        }
    });
    // Y_red = Y_GG − Y_GB Y_BB⁻¹ Y_BG, Y_GB = Y_BGᵀ
    for i in 0..ng {
        for k in 0..ng {
            let mut s = zero;
            for r in 0..nb {
                s += ybg[(r, i)] * sol[(r, k)];
            }
            red[(i, k)] -= s;
        }
    }
    if (0..ng).any(|i| (0..ng).any(|k| !(red[(i, k)].re.is_finite() && red[(i, k)].im.is_finite())))
    {
        return Err(PlantError::SingularNetwork);
    }
    Ok(red)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The New England case (the data lives with the `stmpc` binary that builds it in).
    const CASE: &str = include_str!("../../apps/data/ieee39.json");

    /// The internal-node injections `E_i conj(Σ_k Y_ik E_k)` equal the power-flow `S_g`
    /// (an independent check of steps 1–4: the Kron-reduced network reproduces the power
    /// flow up to the data's rounding, 2.9e-5 p.u. per SOURCES.md).
    #[test]
    fn the_reduced_network_reproduces_the_power_flow() {
        let net = Network::from_json(CASE, &[0.0]).unwrap();
        assert_eq!(net.n(), 10);
        let worst = (0..10)
            .map(|i| (net.pm[i] - net.pg[i]).abs())
            .fold(0.0, f64::max);
        eprintln!("max |P_m − P_g| = {worst:e}; δ* = {:?}", net.delta_eq);
        for i in 0..10 {
            assert!(
                (net.pm[i] - net.pg[i]).abs() < 1e-5,
                "gen {i}: {} vs {}",
                net.pm[i],
                net.pg[i]
            );
        }
        // the equilibrium holds: no motion in 5 s without perturbation
        let n = net.n();
        let mut x: Vec<f64> = net.delta_eq.iter().copied().chain(vec![0.0; n]).collect();
        let x0 = x.clone();
        net.integrate(&mut x, &vec![0.0; n], &net.y, 1e-3, 5000);
        let dx = net.rhs(&x, &vec![0.0; n], &net.y);
        assert!(dx[n..].iter().all(|w| w.abs() < 1e-6));
        assert!(x.iter().zip(&x0).all(|(a, b)| (a - b).abs() < 1e-9));
    }

    #[test]
    fn a_grounded_bus_lowers_the_electrical_power_of_nearby_units() {
        let net = Network::from_json(CASE, &[0.0]).unwrap();
        let yf = net.faulted(16).unwrap();
        let pe = net.pe(&net.delta_eq, &yf);
        let drop: f64 = net.pm.iter().zip(&pe).map(|(a, b)| a - b).sum();
        assert!(drop > 1.0, "total P_e drop {drop}");
        assert!(net.faulted(999).is_err());
    }

    #[test]
    fn malformed_cases_are_errors() {
        assert!(Network::from_json("{}", &[0.0]).is_err());
        assert!(Network::from_json(CASE, &[0.0, 1.0]).is_err());
        assert!(Network::from_json(CASE, &[f64::NAN]).is_err());
        let bad = CASE.replacen("\"from\": 1,", "\"from\": 777,", 1);
        let e = Network::from_json(&bad, &[0.0]).unwrap_err();
        assert!(
            e.to_string().contains("branch[0].from: unknown bus 777"),
            "{e}"
        );
    }

    /// Issue 11: a duplicate generator, Vm = 1e-300 and Pd = 1e300 gave exit 0 with a
    /// 2–5 p.u. mismatch; now each is refused with its JSON path, and data that passes
    /// the ranges but is not a solved power flow is refused naming the bus.
    #[test]
    fn data_the_model_cannot_reproduce_is_refused_with_its_path() {
        let mut v: serde_json::Value = serde_json::from_str(CASE).unwrap();
        let msg = |v: &serde_json::Value| {
            Network::from_json(&v.to_string(), &[0.0])
                .unwrap_err()
                .to_string()
        };
        let mut dup = v.clone();
        let g0 = dup["gen"][0].clone();
        dup["gen"].as_array_mut().unwrap().push(g0);
        assert!(
            msg(&dup)
                .contains("gen[10].bus: a second generator in service at bus 30 (also gen[0])"),
            "{}",
            msg(&dup)
        );
        let mut dup = v.clone();
        let b5 = dup["bus"][5].clone();
        dup["bus"].as_array_mut().unwrap().push(b5);
        assert!(
            msg(&dup).contains("bus[39].id: duplicate bus 6 (also bus[5])"),
            "{}",
            msg(&dup)
        );
        let mut tiny = v.clone();
        tiny["bus"][3]["Vm"] = serde_json::json!(1e-300);
        assert!(
            msg(&tiny).contains("bus[3].Vm: 1e-300 p.u. outside [0.5, 1.5]"),
            "{}",
            msg(&tiny)
        );
        let mut huge = v.clone();
        huge["bus"][3]["Pd"] = serde_json::json!(1e300);
        assert!(
            msg(&huge).contains("bus[3].Pd: 1e300 MW/MVAr outside [-1000000, 1000000]"),
            "{}",
            msg(&huge)
        );
        // within the ranges, but 50 MW more load at bus 4 than the power flow carries
        v["bus"][3]["Pd"] = serde_json::json!(v["bus"][3]["Pd"].as_f64().unwrap() + 50.0);
        let e = msg(&v);
        assert!(
            e.contains("bus[3] (bus 4): the power flow does not hold: |ΔS| = 5.000e-1 p.u."),
            "{e}"
        );
    }

    #[test]
    fn the_model_size_is_known_before_it_is_allocated() {
        let case = Case::from_json(CASE).unwrap();
        assert_eq!((case.buses(), case.generators()), (39, 10));
        assert_eq!(
            case.model_bytes(),
            3.0 * 16.0 * 39.0 * 39.0 + 2.0 * 16.0 * 390.0
        );
        let net = Network::from_case(&case, &[0.0]).unwrap();
        assert!(net.power_flow_mismatch() < 1e-5);
    }
}
