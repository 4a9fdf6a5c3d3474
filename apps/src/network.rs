//! The classical multi-machine model of a power network (section 3.1), built from a
//! MATPOWER-style case with machine data (`apps/data/ieee39.json`, see its SOURCES.md).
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
//!    `P_e,i = Σ_k |E_i||E_k| [G_ik cos(δ_i − δ_k) + B_ik sin(δ_i − δ_k)]` (the seed prints
//!    `G_ik[cos(·) + B_ik sin(·)]`, a typo: the standard form is used). `P_m,i = P_e,i(δ*)`,
//!    so `δ*` is an equilibrium of the classical model.
//!
//! A three-phase fault at bus `f` grounds it (`V_f = 0`): the fault-on reduced matrix is
//! the Kron reduction with bus `f` removed. Integration is fixed-step RK4 with the input
//! held over each call.

use anyhow::{bail, Context, Result};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[allow(non_snake_case)]
struct BusJson {
    id: usize,
    Pd: f64,
    Qd: f64,
    Gs: f64,
    Bs: f64,
    Vm: f64,
    Va: f64,
}

#[derive(Debug, Deserialize)]
#[allow(non_snake_case)]
struct GenJson {
    bus: usize,
    Pg: f64,
    Qg: f64,
    status: i64,
}

#[derive(Debug, Deserialize)]
struct BranchJson {
    from: usize,
    to: usize,
    r: f64,
    x: f64,
    b: f64,
    ratio: f64,
    shift: f64,
    status: i64,
}

#[derive(Debug, Deserialize)]
struct MachineJson {
    bus: usize,
    #[serde(rename = "H")]
    h: f64,
    xd_prime: f64,
}

#[derive(Debug, Deserialize)]
struct MachinesJson {
    machines: Vec<MachineJson>,
}

#[derive(Debug, Deserialize)]
#[allow(non_snake_case)]
struct CaseJson {
    baseMVA: f64,
    f_nominal_Hz: f64,
    bus: Vec<BusJson>,
    gen: Vec<GenJson>,
    branch: Vec<BranchJson>,
    gen_dynamic_system_base: MachinesJson,
}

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
    /// Builds the model from the JSON case text; `damping` gives `D_i` per generator
    /// (one value = the same for all).
    ///
    /// # Errors
    /// Malformed JSON, unknown buses, machines missing for a generator, non-finite data,
    /// or a singular network.
    pub fn from_json(text: &str, damping: &[f64]) -> Result<Self> {
        let c: CaseJson = serde_json::from_str(text).context("network data")?;
        let nb = c.bus.len();
        let idx = |id: usize, what: &str| -> Result<usize> {
            c.bus
                .iter()
                .position(|b| b.id == id)
                .with_context(|| format!("network data: {what} refers to unknown bus {id}"))
        };
        if !(c.baseMVA > 0.0 && c.f_nominal_Hz > 0.0) {
            bail!("network data: baseMVA and f_nominal_Hz must be positive");
        }
        let base = c.baseMVA;
        let zero = c64::new(0.0, 0.0);
        let mut y = Mat::<c64>::from_fn(nb, nb, |_, _| zero);
        for (k, br) in c.branch.iter().enumerate() {
            if br.status == 0 {
                continue;
            }
            if ![br.r, br.x, br.b, br.ratio, br.shift]
                .iter()
                .all(|v| v.is_finite())
                || (br.r == 0.0 && br.x == 0.0)
            {
                bail!("network data: branch[{k}] has non-finite or zero impedance");
            }
            let (f, t) = (
                idx(br.from, &format!("branch[{k}]"))?,
                idx(br.to, &format!("branch[{k}]"))?,
            );
            let ys = c64::new(1.0, 0.0) / c64::new(br.r, br.x);
            let bc = c64::new(0.0, br.b / 2.0);
            let ratio = if br.ratio == 0.0 { 1.0 } else { br.ratio };
            let sh = br.shift.to_radians();
            let tap = c64::new(ratio * sh.cos(), ratio * sh.sin());
            let tt = tap * tap.conj();
            y[(f, f)] += (ys + bc) / tt;
            y[(t, t)] += ys + bc;
            y[(f, t)] -= ys / tap.conj();
            y[(t, f)] -= ys / tap;
        }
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
            if ![b.Pd, b.Qd, b.Gs, b.Bs, b.Vm, b.Va]
                .iter()
                .all(|x| x.is_finite())
                || b.Vm <= 0.0
            {
                bail!("network data: bus {} has non-finite data or Vm ≤ 0", b.id);
            }
            // shunt and constant-admittance load
            y[(i, i)] += c64::new(b.Gs / base, b.Bs / base);
            y[(i, i)] += c64::new(b.Pd, -b.Qd) / (base * b.Vm * b.Vm);
        }
        let gens: Vec<&GenJson> = c.gen.iter().filter(|g| g.status != 0).collect();
        let ng = gens.len();
        if ng == 0 {
            bail!("network data: no generator in service");
        }
        let damping = match damping.len() {
            1 => vec![damping[0]; ng],
            n if n == ng => damping.to_vec(),
            n => bail!("network.damping: {n} values for {ng} generators (give 1 or {ng})"),
        };
        if damping.iter().any(|d| !(d.is_finite() && *d >= 0.0)) {
            bail!("network.damping: values must be finite and ≥ 0");
        }
        let omega_s = 2.0 * std::f64::consts::PI * c.f_nominal_Hz;
        let (mut gen_rows, mut xd, mut h, mut e_c, mut pg) =
            (vec![], vec![], vec![], vec![], vec![]);
        for g in &gens {
            let i = idx(g.bus, "gen")?;
            let mac = c
                .gen_dynamic_system_base
                .machines
                .iter()
                .find(|m| m.bus == g.bus)
                .with_context(|| {
                    format!(
                        "network data: no machine data for the generator at bus {}",
                        g.bus
                    )
                })?;
            if !(mac.h > 0.0 && mac.xd_prime > 0.0) {
                bail!(
                    "network data: machine at bus {}: H and x'_d must be positive",
                    g.bus
                );
            }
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
            gen_bus: gens.iter().map(|g| g.bus).collect(),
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
        Ok(net)
    }

    /// Number of generators.
    pub fn n(&self) -> usize {
        self.m.len()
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
            .with_context(|| format!("fault bus {bus_id} is not in the network"))?;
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
        let n = self.n();
        let pa = self.pa(&x[..n], y);
        let mut dx = vec![0.0; 2 * n];
        for i in 0..n {
            dx[i] = x[n + i];
            dx[n + i] = (pa[i] - self.d[i] * x[n + i] + u[i]) / self.m[i];
        }
        dx
    }

    /// `steps` RK4 steps of length `h` with `u` held.
    pub fn integrate(&self, x: &mut [f64], u: &[f64], y: &Mat<c64>, h: f64, steps: usize) {
        let axpy = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + s * b).collect()
        };
        for _ in 0..steps {
            let k1 = self.rhs(x, u, y);
            let k2 = self.rhs(&axpy(x, &k1, h / 2.0), u, y);
            let k3 = self.rhs(&axpy(x, &k2, h / 2.0), u, y);
            let k4 = self.rhs(&axpy(x, &k3, h), u, y);
            for i in 0..x.len() {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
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
        bail!("network: the reduced admittance matrix is not finite (singular network)");
    }
    Ok(red)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const CASE: &str = include_str!("../data/ieee39.json");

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
        assert!(Network::from_json(&bad, &[0.0]).is_err());
    }
}
