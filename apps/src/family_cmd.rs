//! `stmpc family` (compute, checkpoint, export, plot, certify) and `stmpc certify`
//! (re-verify a stored family, with a tolerance sweep).

use crate::checkpoint::{write_atomic, Checkpoint};
use crate::plot;
use crate::scenario::Scenario;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;
use stmpc_engine::certify::{certify, Certificate};
use stmpc_engine::controller::{Controller, Cost};
use stmpc_engine::family::FamilyStatus;
use stmpc_engine::stored::StoredController;
use stmpc_geometry::{HPolytope, Tolerance};

/// What `stmpc family` reports.
#[derive(Debug, Serialize)]
pub struct FamilySummary {
    /// Scenario name.
    pub scenario: String,
    /// `N`.
    pub n_sets: usize,
    /// Why the recursion stopped.
    pub status: FamilyStatus,
    /// Nested throughout.
    pub nested: bool,
    /// Family time, s.
    pub family_seconds: f64,
    /// Certificate, if asked.
    pub certificate: Option<Certificate>,
    /// The stored file.
    pub file: std::path::PathBuf,
}

/// The 2-D shadow (first two coordinates) of a set, as a vertex list.
fn shadow(p: &HPolytope) -> Vec<[f64; 2]> {
    let tol = Tolerance::DEFAULT;
    let poly = if p.dim() == 2 {
        stmpc_geometry::planar::polygon_of(p, &tol).map(|(q, _)| q)
    } else {
        stmpc_geometry::ops::projection::project_shadow_2d(p, [0, 1], &tol)
    };
    poly.map(|q| q.vertices().to_vec()).unwrap_or_default()
}

/// Plots the family (shadows onto `(x₀, x₁)`, at most 15 sets).
pub fn plot_family(path: &Path, title: &str, sets: &[HPolytope]) -> Result<()> {
    let n = sets.len().saturating_sub(1);
    let step = (n / 14).max(1);
    let mut polys: Vec<Vec<[f64; 2]>> = (0..=n)
        .filter(|l| l % step == 0 || *l == n)
        .map(|l| shadow(&sets[l]))
        .collect();
    polys.reverse();
    plot::sets_and_paths(path, title, ("x₀", "x₁"), &polys, &[], &[])
}

/// `stmpc family`: every set is checkpointed to `family.partial.jsonl` as it is
/// computed; the final `family.json` is written atomically, also when the recursion
/// stopped early (its status says why), and the stop is reported as an error.
pub fn run(
    s: &Scenario,
    out: &Path,
    cert: bool,
    progress: &mut dyn FnMut(usize),
) -> Result<FamilySummary> {
    std::fs::create_dir_all(out)?;
    let ckpt: std::cell::RefCell<Option<Checkpoint>> = std::cell::RefCell::new(None);
    let d = crate::design::design_with(
        s,
        &mut |t0| {
            *ckpt.borrow_mut() = Some(Checkpoint::start(out, &s.name, t0)?);
            Ok(())
        },
        &mut |p| {
            progress(p.index);
            match ckpt.borrow_mut().as_mut() {
                Some(c) => c.set(p),
                None => Ok(()),
            }
        },
    )?;
    let fam = d.ctrl.family();
    let stored = StoredController::from_controller(
        &d.ctrl,
        d.t0.method.clone(),
        Cost {
            convergence: s.cost.convergence,
            effort: s.cost.effort,
        },
    );
    let file = out.join("family.json");
    write_atomic(&file, &stored.to_json_string()?)?;
    if let Some(c) = ckpt.into_inner() {
        c.finish()?;
    }
    if fam.sets[0].dim() >= 2 {
        plot_family(
            &out.join("family.svg"),
            &format!("{}: T⁰ … T^{} (shadow on x₀, x₁)", s.name, fam.n()),
            &fam.sets,
        )?;
    }
    let certificate = if cert {
        let (x_eq, u_eq) = d.ctrl.equilibrium();
        Some(certify(
            &d.sys,
            fam,
            d.ctrl.gain(),
            x_eq,
            u_eq,
            &Tolerance::DEFAULT,
        )?)
    } else {
        None
    };
    Ok(FamilySummary {
        scenario: s.name.clone(),
        n_sets: fam.n(),
        status: fam.status.clone(),
        nested: fam.nested,
        family_seconds: d.family_seconds,
        certificate,
        file,
    })
}

/// One point of the tolerance sweep.
#[derive(Debug, Serialize)]
pub struct SweepPoint {
    /// Factor applied to the default `eps`.
    pub factor: f64,
    /// Certified at this tolerance.
    pub certified: bool,
    /// The working tolerance of the certificate.
    pub tolerance: f64,
}

/// What `stmpc certify` reports.
#[derive(Debug, Serialize)]
pub struct CertifyReport {
    /// The file.
    pub file: std::path::PathBuf,
    /// `N`.
    pub n_sets: usize,
    /// The stored status.
    pub status: FamilyStatus,
    /// The certificate at the default tolerance.
    pub certificate: Certificate,
    /// `eps` scaled by 10^k: where certification starts to fail.
    pub sweep: Vec<SweepPoint>,
    /// The smallest factor of the sweep that still certifies.
    pub smallest_certified_factor: Option<f64>,
}

/// Loads a stored controller.
pub fn load(file: &Path) -> Result<(StoredController, Controller)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let stored =
        StoredController::from_json_str(&text).with_context(|| file.display().to_string())?;
    let ctrl = stored
        .to_controller()
        .with_context(|| format!("{}: not a valid controller", file.display()))?;
    Ok((stored, ctrl))
}

/// `stmpc certify FILE`: nesting, the Pre property vertex by vertex (LPs), robust
/// targets, `Tˡ ⊆ X`, and `T⁰` invariance under the terminal law, independently of the
/// code that built the family; with `sweep`, the same at `eps·10^k`, `k = −6 … 2`.
pub fn certify_file(file: &Path, sweep: bool) -> Result<CertifyReport> {
    let (stored, ctrl) = load(file)?;
    let (x_eq, u_eq) = ctrl.equilibrium();
    let run = |tol: &Tolerance| certify(ctrl.system(), ctrl.family(), ctrl.gain(), x_eq, u_eq, tol);
    let certificate = run(&Tolerance::DEFAULT)?;
    let mut points = Vec::new();
    if sweep {
        for k in -6..=2 {
            let factor = 10f64.powi(k);
            let c = run(&Tolerance::DEFAULT.scaled(factor))?;
            points.push(SweepPoint {
                factor,
                certified: c.certified,
                tolerance: c.tolerance,
            });
        }
    }
    let smallest = points
        .iter()
        .filter(|p| p.certified)
        .map(|p| p.factor)
        .reduce(f64::min);
    Ok(CertifyReport {
        file: file.to_path_buf(),
        n_sets: stored.family.n(),
        status: stored.family.status.clone(),
        certificate,
        sweep: points,
        smallest_certified_factor: smallest,
    })
}
