//! `stmpc family` (compute, checkpoint, export, plot, certify) and `stmpc certify`
//! (re-verify a stored family, with a tolerance sweep).

use crate::output::checkpoint::{
    write_atomic, Checkpoint, FAMILY_FILE, PREVIOUS_FILE, REJECTED_FILE,
};
use crate::output::family_figure::plot_family;
use crate::scenario::limits::{self, Limits};
use crate::scenario::single::Scenario;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;
use stmpc_engine::certify::{certify_with, compare_systems, Certificate, Check, Method};
use stmpc_engine::controller::Controller;
use stmpc_engine::family::{FamilyProgress, FamilyStatus, InnerApproximation};
use stmpc_engine::progress::StageProgress;
use stmpc_engine::stored::StoredController;
use stmpc_geometry::Tolerance;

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
    /// Whether `Tᴺ` holds every `family.contains_points` target: `None` when the
    /// scenario gives none, `false` when the recursion stopped (converged, facet cap,
    /// `N`) without them (a warning on stderr too).
    pub targets_reached: Option<bool>,
    /// The `family.contains_points` targets outside `Tᴺ`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unreached_points: Vec<Vec<f64>>,
    /// The sets replaced by inner approximations under `family.facet_budget`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub inner: Vec<InnerApproximation>,
}

/// How to read every margin of a certificate (also in `stmpc certify --json` as
/// `sign_convention`).
pub const SIGN_CONVENTION: &str = "every margin is a signed distance max_i (h_inner(a_i) - b_i): <= 0 holds with that much room, > 0 is the violation; a check passes when its margin is at most its tolerance (epsilon_X = 10 eps sigma_X for state-space checks, epsilon_U for input checks)";

/// `stmpc family`: every set is checkpointed to `family.partial.jsonl` as it is
/// computed (an earlier run's `family.json` is first renamed to `family.json.prev`, see
/// [`crate::output::checkpoint`]); the final file is written atomically, also when the
/// recursion stopped early (its status says why), and the stop is reported as an error.
///
/// The final file is `family.json`, unless the family is rejected: a family that is not
/// nested ([`FamilyStatus::NotNested`], an error returned here after the file is
/// written) or, with `cert`, one that fails certification is written to
/// `family.rejected.json` instead, so that no failed family is ever saved under the
/// name the other commands read. Without `cert` the family is not certified here
/// (`stmpc certify FILE` does it).
pub fn run(
    s: &Scenario,
    out: &Path,
    cert: bool,
    progress: &mut dyn FnMut(&FamilyProgress<'_>),
    on_stage: Option<&mut dyn FnMut(&StageProgress)>,
) -> Result<FamilySummary> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let ckpt: std::cell::RefCell<Option<Checkpoint>> = std::cell::RefCell::new(None);
    let d = crate::studies::design::family_with_stages(
        s,
        &mut |t0| {
            *ckpt.borrow_mut() = Some(Checkpoint::start(out, &s.name, t0)?);
            Ok(())
        },
        &mut |p| {
            progress(p);
            match ckpt.borrow_mut().as_mut() {
                Some(c) => c.set(p),
                None => Ok(()),
            }
        },
        on_stage,
    )?;
    let family_seconds = d.report.family_seconds;
    let mut stored = StoredController::from_designed_family(d);
    // the verifier's policy, the same as `stmpc certify`'s, and its certificate recorded
    // in the file
    let certificate = if cert {
        let (with, c) = stored.certified(None, Method::Fast)?;
        stored = with;
        Some(c)
    } else {
        None
    };
    let fam = &stored.family;
    let not_nested = matches!(fam.status, FamilyStatus::NotNested { .. });
    let rejected = not_nested || certificate.as_ref().is_some_and(|c| !c.certified);
    let file = out.join(if rejected { REJECTED_FILE } else { FAMILY_FILE });
    write_atomic(&file, &stored.to_json_string()?)?;
    if let Some(c) = ckpt.into_inner() {
        c.finish()?;
    }
    let prev = out.join(PREVIOUS_FILE);
    if !rejected && prev.exists() {
        std::fs::remove_file(&prev).with_context(|| format!("removing {}", prev.display()))?;
    }
    if fam.sets[0].dim() >= 2 {
        // the axes are the scenario's state names (`[system].states`), or state 1, 2
        let names = [0, 1].map(|i| s.system.dynamics.state_name(i));
        let on = if fam.sets[0].dim() == 2 {
            String::new()
        } else {
            format!(" (shadow on {}, {})", names[0], names[1])
        };
        let labels = (names[0].as_str(), names[1].as_str());
        plot_family(
            &out.join("family.svg"),
            &format!("{}: T⁰ … T^{}{on}", s.name, fam.last_index()),
            labels,
            &fam.sets,
        )?;
    }
    if let FamilyStatus::NotNested { index, margin } = &fam.status {
        anyhow::bail!(
            "the family is not nested: T^{} ⊄ T^{index} (margin {margin:e}); a non-nested family is an error, its {} sets are saved for inspection in {} (not as family.json)",
            index.saturating_sub(1),
            fam.sets.len(),
            file.display()
        );
    }
    let unreached =
        crate::studies::grid::unreached_points(s, &fam.sets[fam.last_index()], fam.tolerance());
    Ok(FamilySummary {
        targets_reached: (!s.family.contains_points.is_empty()).then_some(unreached.is_empty()),
        unreached_points: unreached,
        scenario: s.name.clone(),
        n_sets: fam.last_index(),
        status: fam.status.clone(),
        nested: fam.nested,
        family_seconds,
        certificate,
        file,
        inner: fam.inner.clone(),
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
    /// How to read the margins ([`SIGN_CONVENTION`]).
    pub sign_convention: &'static str,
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

/// The zip magic at the start of a `.npz` archive.
const ZIP_MAGIC: &[u8] = b"PK\x03\x04";

/// Loads a stored controller from a family file: the compact `.npz` format when the file
/// starts with the zip magic `PK\x03\x04` or is named `*.npz`, else the JSON of
/// `stmpc family`. The bytes read are capped by `limits` (the JSON budget,
/// [`crate::scenario::limits::read_input_bytes`]).
///
/// # Errors
/// A file that cannot be read or is over the cap, one that is neither format (said in
/// words, with what was expected), a malformed family (naming the array or field), or a
/// family that does not make a controller.
pub fn load(file: &Path, limits: &Limits) -> Result<(StoredController, Controller)> {
    let stored = read_stored(file, limits)?;
    let ctrl = stored
        .to_controller()
        .with_context(|| format!("{}: not a valid controller", file.display()))?;
    Ok((stored, ctrl))
}

/// The stored controller of `file` (JSON or `.npz`, capped by `limits`), not yet checked
/// as a controller ([`load`] builds it).
fn read_stored(file: &Path, limits: &Limits) -> Result<StoredController> {
    let bytes = limits::read_input_bytes(file, limits, limits::JSON_BYTES_PER_BYTE)?;
    let npz_name = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"));
    let stored = if bytes.starts_with(ZIP_MAGIC) || npz_name {
        StoredController::from_npz(&bytes).with_context(|| file.display().to_string())?
    } else {
        let text = std::str::from_utf8(&bytes).map_err(|_| {
            anyhow::anyhow!(
                "{}: not a family file: expected the JSON of `stmpc family` (UTF-8 text) or a \
                 .npz archive (starting with the zip magic PK\\x03\\x04); it is neither",
                file.display()
            )
        })?;
        StoredController::from_json_str(text).with_context(|| file.display().to_string())?
    };
    Ok(stored)
}

/// `stmpc certify FILE`: the design hash, the equilibrium, nesting, the Pre property
/// vertex by vertex (LPs), robust targets, `Tˡ ⊆ X`, `T⁰` invariance under the terminal
/// law and the stored status, independently of the code that built the family
/// ([`StoredController::certify`]); with `sweep`, the geometric checks again at
/// `eps·10^k`, `k = −6 … 2`.
///
/// With `scenario`, also a comparison of the stored system
/// (`A`, `B`, `X`, `U`, `D`) with the scenario's: a difference is a
/// [`Check::Scenario`] failure naming the part.
pub fn certify_file(
    file: &Path,
    sweep: bool,
    scenario: Option<&Path>,
    limits: &Limits,
) -> Result<CertifyReport> {
    let options = CertifyOptions {
        sweep,
        scenario,
        ..CertifyOptions::default()
    };
    certify_file_with(file, &options, limits, &|_, _, _| {})
}

/// What `stmpc certify` is asked besides the file.
#[derive(Debug, Clone, Copy, Default)]
pub struct CertifyOptions<'a> {
    /// Also certify at `eps·10^k`, `k = −6 … 2`.
    pub sweep: bool,
    /// Also compare the stored system with this scenario file's.
    pub scenario: Option<&'a Path>,
    /// The verifier's `eps` ([`verifier_policy`]; `None`: the default).
    pub eps: Option<f64>,
    /// How the checks are computed.
    pub method: Method,
}

/// The verifier's tolerance policy: the default with `eps` when given (validated: a
/// positive, finite number), never the file's own.
///
/// # Errors
/// An `eps` that is not a positive finite number, naming `--eps`.
pub fn verifier_policy(eps: Option<f64>) -> Result<Tolerance> {
    stmpc_engine::certify::verifier_tolerance(eps)
        .with_context(|| format!("--eps {}", eps.unwrap_or(Tolerance::DEFAULT.eps)))
}

/// [`certify_file`] with `options` (the verifier's `eps`, [`verifier_policy`], and the
/// method), reporting `progress(stage, k, total)`: `certify` (0 of 1, then 1), then
/// `sweep` (`k` of 9 tolerances done). The files read are capped by `limits` ([`load`],
/// [`crate::scenario::limits::read_input`]).
pub fn certify_file_with(
    file: &Path,
    options: &CertifyOptions<'_>,
    limits: &Limits,
    progress: &dyn Fn(&str, usize, usize),
) -> Result<CertifyReport> {
    let CertifyOptions {
        sweep,
        scenario,
        eps,
        method,
    } = *options;
    // the verifier's own policy, not the one the file records (which it could loosen)
    let tol = verifier_policy(eps)?;
    // what the loader refuses is refused here, without building the controller
    let stored = read_stored(file, limits)?;
    let (system, gain) = stored
        .validated(&tol)
        .with_context(|| format!("{}: not a valid controller", file.display()))?;
    progress("certify", 0, 1);
    let run = |tol: &Tolerance| {
        certify_with(
            &system,
            &stored.family,
            &gain,
            &stored.x_eq,
            &stored.u_eq,
            tol,
            method,
        )
    };
    let mut certificate = stored
        .certify_with(&tol, method)
        .with_context(|| format!("certifying {}", file.display()))?;
    if let Some(path) = scenario {
        let text = limits::read_input(path, limits, limits::TOML_BYTES_PER_BYTE)?;
        let scen = Scenario::from_toml(&text).with_context(|| path.display().to_string())?;
        let sys =
            crate::studies::design::system(&scen).with_context(|| path.display().to_string())?;
        for (part, detail) in compare_systems(&system, &sys, &tol)? {
            certificate.fail(
                Check::Scenario,
                None,
                f64::INFINITY,
                0.0,
                format!(
                    "scenario: the stored {part} differs from {}'s: {detail}",
                    path.display()
                ),
            );
        }
    }
    progress("certify", 1, 1);
    let mut points = Vec::new();
    if sweep {
        for k in -6..=2 {
            progress("sweep (eps × 10^k, k = −6 … 2)", (k + 6) as usize, 9);
            let factor = 10f64.powi(k);
            let c = run(&tol.scaled(factor))?;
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
    if sweep {
        progress("sweep (eps × 10^k, k = −6 … 2)", 9, 9);
    }
    Ok(CertifyReport {
        sign_convention: SIGN_CONVENTION,
        file: file.to_path_buf(),
        n_sets: stored.family.last_index(),
        status: stored.family.status.clone(),
        certificate,
        sweep: points,
        smallest_certified_factor: smallest,
    })
}

/// The error line of a failed certification: the first failure (naming the set and the
/// check) and how many more there are.
pub fn failure_summary(c: Option<&Certificate>) -> String {
    let Some(c) = c else {
        return "certification failed".into();
    };
    match c.failures.split_first() {
        Some((first, [])) => {
            format!("certification failed: {}", first.message)
        }
        Some((first, rest)) => format!(
            "certification failed: {} (and {} more failures, listed above or in the JSON report)",
            first.message,
            rest.len()
        ),
        None => format!("certification failed at set {:?}", c.first_failure),
    }
}
