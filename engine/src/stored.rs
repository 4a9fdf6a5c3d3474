//! JSON files of a designed controller: the system (with its sampling time `T_s` when
//! known), `K`, the equilibrium, `T⁰`'s parameters, the family and its stopping status,
//! the design settings it was built from, the engine version, and a content hash of the
//! design. Loading a file gives an identical controller; a file with its design
//! settings can be designed again and compared with what it stores.
//!
//! ## Entry points
//! * [`StoredController::from_designed`] (with the settings) or
//!   [`StoredController::from_controller`] (without) → [`StoredController::to_json_string`];
//!   [`StoredController::from_json_str`] → [`StoredController::to_controller`].
//! * [`StoredController::certify`]: the design hash and [`crate::certify::certify`].
//! * [`StoredController::to_npz`] / [`StoredController::from_npz`]: the compact
//!   NumPy format ([`npz`]), bit for bit.
//! * [`StoredController::rebuild`] (the design again from the stored system and
//!   [`DesignSettings`]) and [`StoredController::compare`] → [`Comparison`] (set by set).
//!
//! Each set is `{"A": [[...]], "b": [...]}` with unit-norm rows, so a family loads in
//! Python with `json.load` and NumPy, or in MATLAB/MPT3 with
//! `Polyhedron('A', A, 'b', b)` per set.
//!
//! # Design hash (format versions 2 and 3)
//!
//! [`StoredController::design_hash`] holds SHA-256 digests of the canonical JSON of each
//! part of the design — `system.A`, `system.B`, `system.X`, `system.U`, `system.D`, `K`,
//! `x_eq`, `u_eq`, `cost`, `terminal`, `family.status`, `family.nested`,
//! `family.method`, then `system.T_s` and `design_settings` when the file has them — and
//! one digest over all of them (`total`). The two optional parts enter only when
//! present, so a version-2 file (which has neither) hashes as it did when it was
//! written. The digests are computed from the values as a reader of the file gets
//! them (after one JSON round trip), so a file loads with a matching hash, and
//! [`StoredController::design_hash_mismatches`] names every part that was edited
//! afterwards. The hash detects accidental or careless edits and files assembled from
//! different designs; it is not a signature (whoever edits the file can recompute it),
//! which is why [`crate::certify::certify`] re-checks the sets themselves and
//! `stmpc certify --scenario` compares the system with its scenario. Excluded: the
//! sets themselves (`family.sets`, `family.targets`: the certificate decides whether they
//! are right, so a harmless edit such as a duplicated row still certifies, and a
//! truncated or shifted family fails the geometric checks), the engine version, the
//! timings (`family.seconds`) and the hash itself.
//!
//! # Format versions
//! * 3 (written now): adds `system.T_s` (when the system has one) and
//!   `design_settings` (when the file was written from a [`Designed`]).
//! * 2: read as before (no sampling time, no settings: such a file loads and certifies,
//!   but cannot be rebuilt).
//! * 1 (no hash) is refused with an error that says to re-run the design; files without
//!   `design_hash` are refused as well.

mod compare;
pub mod npz;

pub use compare::{Comparison, Difference, SetComparison};

use crate::certify::{certify_with, check_against_settings, Certificate, Check, Method};
use crate::controller::{Controller, Cost};
use crate::design::{Design, DesignSettings, Designed, DesignedFamily};
use crate::family::Family;
use crate::linalg::{mat_from_rows, mat_to_rows};
use crate::progress::Progress;
use crate::system::{LtiSystem, LtiSystemJson};
use crate::terminal::TerminalMethod;
use crate::{EngineError, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use stmpc_geometry::Tolerance;

/// Format version written by [`StoredController`] (module docs: 3 adds the sampling time
/// and the design settings; 2 is still read).
pub const FORMAT_VERSION: u32 = 3;

/// The oldest format version still read.
pub const OLDEST_FORMAT_VERSION: u32 = 2;

/// The hash algorithm of [`DesignHash`].
pub const HASH_ALGORITHM: &str = "sha256";

/// Content hash of a stored design (module docs).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DesignHash {
    /// `"sha256"`.
    pub algorithm: String,
    /// Digest of the parts' digests, in the order of the module docs (hex).
    pub total: String,
    /// Digest of each part's canonical JSON (hex), by part name.
    pub parts: BTreeMap<String, String>,
}

/// A designed controller, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredController {
    /// `stmpc-engine` version that wrote the file.
    pub engine_version: String,
    /// File format version.
    pub format_version: u32,
    /// The system.
    pub system: LtiSystemJson,
    /// Terminal gain `K` rows.
    #[serde(rename = "K")]
    pub k: Vec<Vec<f64>>,
    /// `x_eq`.
    pub x_eq: Vec<f64>,
    /// `u_eq`.
    pub u_eq: Vec<f64>,
    /// On-line cost.
    pub cost: Cost,
    /// How `T⁰` was built.
    pub terminal: TerminalMethod,
    /// The family.
    pub family: Family,
    /// What the design was built from (format version 3, from
    /// [`StoredController::from_designed`]; `None` in older files and for controllers
    /// stored without their design).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_settings: Option<DesignSettings>,
    /// Content hash of everything above but the engine version and the timings
    /// (required from format version 2 on; `None` only while reading a file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_hash: Option<DesignHash>,
    /// The certificate its writer obtained ([`StoredController::certified`]: the
    /// verifier's policy, method, margins and seconds), recorded beside the design and
    /// outside its hash. A record, not a proof: a reader that must trust the family
    /// certifies it again ([`StoredController::certify`]), which never reads this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
}

fn hex_digest(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The content hash of a design before it is built: SHA-256 (hex) of the canonical JSON
/// of `{engine_version, format_version, system, settings}`. Equal designs have equal
/// hashes however they were written (the service's cache key, and the Python package's
/// deduplication of fleet classes).
///
/// ```
/// use stmpc_engine::design::Design;
/// use stmpc_engine::thesis::grid_generator;
/// use stmpc_engine::stored::design_content_hash;
/// let sys = grid_generator(0.1)?;
/// let a = design_content_hash(&sys.to_json(), &Design::new(sys.clone()).settings());
/// let b = design_content_hash(&sys.to_json(), &Design::new(sys).settings());
/// assert_eq!((a.len(), a == b), (64, true));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn design_content_hash(system: &LtiSystemJson, settings: &DesignSettings) -> String {
    let canonical = serde_json::json!({
        "engine_version": env!("CARGO_PKG_VERSION"),
        "format_version": FORMAT_VERSION,
        "system": system,
        "settings": settings,
    });
    hex_digest(canonical.to_string().as_bytes())
}

fn part<T: Serialize + ?Sized>(v: &T) -> String {
    // serialising plain data to a Vec cannot fail; an error would hash as empty
    hex_digest(&serde_json::to_vec(v).unwrap_or_default())
}

impl StoredController {
    /// Captures a designed controller with the settings it was built from
    /// ([`Designed::settings`]) and its design hash.
    pub fn from_designed(d: &Designed) -> Self {
        Self::from_controller(&d.controller, d.terminal.method.clone(), d.settings.cost)
            .with_design_settings(d.settings.clone())
    }

    /// The same file with the design settings it was built from, resealed (for
    /// callers that keep [`Designed::settings`] but not the whole [`Designed`]).
    pub fn with_design_settings(mut self, settings: DesignSettings) -> Self {
        self.design_settings = Some(settings);
        self.resealed()
    }

    /// Captures a controller, with its design hash (no design settings: use
    /// [`StoredController::from_designed`] for a file that can be rebuilt).
    pub fn from_controller(c: &Controller, terminal: TerminalMethod, cost: Cost) -> Self {
        let (x_eq, u_eq) = c.equilibrium();
        Self::unsealed(
            c.system(),
            c.gain(),
            x_eq,
            u_eq,
            cost,
            terminal,
            c.family().clone(),
        )
        .resealed()
    }

    /// The file of a design whose controller was not built ([`DesignedFamily`]: what
    /// `stmpc family` writes), with its design settings; the same file as
    /// [`StoredController::from_designed`] of the built design.
    pub fn from_designed_family(d: DesignedFamily) -> Self {
        let mut s = Self::unsealed(
            &d.sys,
            &d.gain,
            &d.settings.x_eq,
            &d.settings.u_eq,
            d.settings.cost,
            d.terminal.method,
            d.family,
        );
        s.design_settings = Some(d.settings);
        s.resealed()
    }

    /// The stored parts without settings, hash or certificate.
    fn unsealed(
        sys: &LtiSystem,
        k: &faer::Mat<f64>,
        x_eq: &[f64],
        u_eq: &[f64],
        cost: Cost,
        terminal: TerminalMethod,
        family: Family,
    ) -> Self {
        StoredController {
            engine_version: env!("CARGO_PKG_VERSION").to_string(),
            format_version: FORMAT_VERSION,
            system: sys.to_json(),
            k: mat_to_rows(k),
            x_eq: x_eq.to_vec(),
            u_eq: u_eq.to_vec(),
            cost,
            terminal,
            family,
            design_settings: None,
            design_hash: None,
            certificate: None,
        }
    }

    /// The same content with its design hash recomputed, for tools that rewrite a
    /// stored design on purpose (e.g. re-minimising its sets). [`StoredController::certify`]
    /// still re-checks every set.
    pub fn resealed(mut self) -> Self {
        self.design_hash = None;
        self.design_hash = Some(self.reloaded().compute_design_hash());
        self
    }

    /// The values a reader of this file gets (one JSON round trip: number parsing and
    /// row normalisation), or `self` if the round trip fails; without the sets, which
    /// the hash does not cover (so that sealing a family of thousands of sets does not
    /// format and parse all of them).
    fn reloaded(&self) -> StoredController {
        let f = &self.family;
        let light = StoredController {
            engine_version: self.engine_version.clone(),
            format_version: self.format_version,
            system: self.system.clone(),
            k: self.k.clone(),
            x_eq: self.x_eq.clone(),
            u_eq: self.u_eq.clone(),
            cost: self.cost,
            terminal: self.terminal.clone(),
            family: Family {
                sets: Vec::new(),
                targets: Vec::new(),
                seconds: Vec::new(),
                status: f.status.clone(),
                nested: f.nested,
                method: f.method,
                numerics: f.numerics,
                lifted_from: f.lifted_from,
                inner: Vec::new(),
            },
            design_settings: self.design_settings.clone(),
            design_hash: self.design_hash.clone(),
            certificate: None,
        };
        serde_json::to_string(&light)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(light)
    }

    /// The parts of the design and their digests, in canonical order (the optional
    /// parts last and only when present, so that older files keep their hash).
    fn parts(&self) -> Vec<(&'static str, String)> {
        let f = &self.family;
        let mut parts = vec![
            ("system.A", part(&self.system.a)),
            ("system.B", part(&self.system.b)),
            ("system.X", part(&self.system.x)),
            ("system.U", part(&self.system.u)),
            ("system.D", part(&self.system.d)),
            ("K", part(&self.k)),
            ("x_eq", part(&self.x_eq)),
            ("u_eq", part(&self.u_eq)),
            ("cost", part(&self.cost)),
            ("terminal", part(&self.terminal)),
            ("family.status", part(&f.status)),
            ("family.nested", part(&f.nested)),
            ("family.method", part(&f.method)),
        ];
        if let Some(ts) = &self.system.ts {
            parts.push(("system.T_s", part(ts)));
        }
        if let Some(settings) = &self.design_settings {
            parts.push(("design_settings", part(settings)));
        }
        parts
    }

    /// The design hash of the current content (module docs).
    pub fn compute_design_hash(&self) -> DesignHash {
        let parts = self.parts();
        let joined: String = parts.iter().map(|(k, v)| format!("{k}={v}\n")).collect();
        DesignHash {
            algorithm: HASH_ALGORITHM.to_string(),
            total: hex_digest(joined.as_bytes()),
            parts: parts.into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
        }
    }

    /// The parts whose content no longer matches the stored hash (empty when it
    /// matches); `["design_hash"]` when the file has none or an unknown algorithm.
    pub fn design_hash_mismatches(&self) -> Vec<String> {
        let Some(stored) = &self.design_hash else {
            return vec!["design_hash (missing)".into()];
        };
        if stored.algorithm != HASH_ALGORITHM {
            return vec![format!("design_hash (algorithm {:?})", stored.algorithm)];
        }
        let now = self.compute_design_hash();
        if now.total == stored.total && now.parts == stored.parts {
            return Vec::new();
        }
        let mut diff: Vec<String> = now
            .parts
            .iter()
            .filter(|(k, v)| stored.parts.get(*k) != Some(*v))
            .map(|(k, _)| k.clone())
            .collect();
        // parts the hash covers but the content no longer has (a removed T_s or settings)
        diff.extend(
            stored
                .parts
                .keys()
                .filter(|k| !now.parts.contains_key(*k))
                .map(|k| format!("{k} (removed)")),
        );
        if diff.is_empty() {
            diff.push("design_hash.total".into());
        }
        diff
    }

    /// Rebuilds the controller under the default tolerance policy
    /// ([`StoredController::to_controller_with`] with [`Tolerance::DEFAULT`]).
    ///
    /// # Errors
    /// As [`StoredController::to_controller_with`].
    pub fn to_controller(&self) -> Result<Controller> {
        self.to_controller_with(&Tolerance::DEFAULT)
    }

    /// Rebuilds the controller (validated; the design hash is checked by
    /// [`StoredController::certify`], not here) with the loader's tolerance policy
    /// `tol` for its membership tests and QPs: the file's own `family.numerics.tol` is
    /// not trusted, since a file could widen the sets' padding with it (the LP backend
    /// and the thread count are kept from the file).
    ///
    /// # Errors
    /// [`EngineError::Format`] for another format version, a missing hash, or
    /// inconsistent sizes; the controller's own validation errors.
    pub fn to_controller_with(&self, tol: &Tolerance) -> Result<Controller> {
        let (sys, k) = self.validated(tol)?;
        let mut family = self.family.clone();
        family.numerics.tol = *tol;
        Controller::new(
            sys,
            family,
            k,
            self.x_eq.clone(),
            self.u_eq.clone(),
            self.cost,
        )
    }

    /// The checks of [`StoredController::to_controller_with`] (format, hash present,
    /// shapes of the system, the gain, the equilibrium and every set, the cost), and the
    /// system and gain they give, without building the controller (what a verifier
    /// needs).
    ///
    /// # Errors
    /// As [`StoredController::to_controller_with`].
    pub fn validated(&self, tol: &Tolerance) -> Result<(LtiSystem, faer::Mat<f64>)> {
        tol.validate()?;
        if self.format_version == 1 {
            return Err(EngineError::Format(
                "format_version 1 has no design hash and is no longer read: re-run the design (`stmpc family`) to write a current file".into(),
            ));
        }
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&self.format_version) {
            return Err(EngineError::Format(format!(
                "format_version {} is not supported (expected {OLDEST_FORMAT_VERSION} to {FORMAT_VERSION})",
                self.format_version
            )));
        }
        if self.design_hash.is_none() {
            return Err(EngineError::Format(
                "design_hash: missing (required from format_version 2 on)".into(),
            ));
        }
        let sys = LtiSystem::from_json(&self.system)?;
        let k = mat_from_rows("K", &self.k, Some((sys.m(), sys.n())))?;
        if self.family.sets.is_empty() || self.family.targets.len() + 1 != self.family.sets.len() {
            return Err(EngineError::Format(format!(
                "family: {} sets but {} target sets (need one fewer)",
                self.family.sets.len(),
                self.family.targets.len()
            )));
        }
        for (what, sets) in [
            ("sets", &self.family.sets),
            ("targets", &self.family.targets),
        ] {
            for (l, s) in sets.iter().enumerate() {
                if s.dim() != sys.n() {
                    return Err(EngineError::Format(format!(
                        "family.{what}[{l}]: dimension {} ≠ n = {}",
                        s.dim(),
                        sys.n()
                    )));
                }
                if s.n_rows() < sys.n() + 1 {
                    return Err(EngineError::Format(format!(
                        "family.{what}[{l}]: {} rows: a bounded set in n = {} dimensions has at least {}",
                        s.n_rows(),
                        sys.n(),
                        sys.n() + 1
                    )));
                }
            }
        }
        if self.x_eq.len() != sys.n() || self.u_eq.len() != sys.m() {
            return Err(EngineError::Shape {
                what: "equilibrium (x_eq, u_eq)",
                expected_rows: sys.n(),
                expected_cols: sys.m(),
                rows: self.x_eq.len(),
                cols: self.u_eq.len(),
            });
        }
        crate::controller::hessian_factor(&sys, self.cost)?;
        Ok((sys, k))
    }

    /// Certifies the stored design under the verifier's tolerance policy `tol` (the
    /// default, or the caller's; never the file's own `family.numerics.tol`, which is
    /// reported beside it): the design hash, then [`certify`](crate::certify::certify) on the stored system,
    /// family, gain and equilibrium, then the stored status against the stored design
    /// settings ([`check_against_settings`]: a family that reached `N` must hold the
    /// requested `N` sets, so a truncated file fails). A hash mismatch is a
    /// [`Check::DesignHash`] failure naming the parts that differ; numerics that differ
    /// from the hashed design settings' are one too.
    ///
    /// # Errors
    /// As [`StoredController::to_controller`] and [`certify`](crate::certify::certify).
    pub fn certify(&self, tol: &Tolerance) -> Result<Certificate> {
        self.certify_with(tol, Method::Fast)
    }

    /// The controller with the certificate of [`StoredController::certify_with`] under
    /// the verifier's policy ([`crate::certify::verifier_tolerance`] of `eps`) recorded
    /// in it ([`StoredController::certificate`]), and that certificate. The one way
    /// every writer (the CLI, the service, Python) certifies what it stores.
    ///
    /// # Errors
    /// An `eps` that is not a positive finite number, and those of
    /// [`StoredController::certify`].
    pub fn certified(
        mut self,
        eps: Option<f64>,
        method: Method,
    ) -> Result<(StoredController, Certificate)> {
        let tol = crate::certify::verifier_tolerance(eps)?;
        let c = self.certify_with(&tol, method)?;
        self.certificate = Some(c.clone());
        Ok((self, c))
    }

    /// [`StoredController::certify`] with the checks computed by `method`.
    ///
    /// # Errors
    /// As [`StoredController::certify`].
    pub fn certify_with(&self, tol: &Tolerance, method: Method) -> Result<Certificate> {
        // what the loader would refuse is refused here too, without building the
        // controller (the certificate needs the system, the gain and the equilibrium)
        let (sys, k) = self.validated(tol)?;
        // the file's own family (its recorded numerics reported, not used)
        let mut c = certify_with(&sys, &self.family, &k, &self.x_eq, &self.u_eq, tol, method)?;
        let mut diff = self.design_hash_mismatches();
        if let Some(settings) = &self.design_settings {
            check_against_settings(&mut c, &self.family, settings);
            // the hash covers the numerics through the settings they must equal
            if settings.family.numerics != self.family.numerics {
                diff.push(format!(
                    "family.numerics ({:?}, the hashed design_settings.family.numerics are {:?})",
                    self.family.numerics, settings.family.numerics
                ));
            }
        }
        if !diff.is_empty() {
            c.fail(
                Check::DesignHash,
                None,
                f64::INFINITY,
                0.0,
                format!(
                    "design hash: the file's content differs from the design it was written for in: {} (edited after the design, or assembled from different designs)",
                    diff.join(", ")
                ),
            );
        }
        Ok(c)
    }

    /// Designs the stored controller again: [`Design::from_settings`] on the stored
    /// system and [`StoredController::design_settings`], then [`Design::build`] (compare
    /// the result with [`StoredController::compare`]).
    ///
    /// # Errors
    /// [`EngineError::Format`] when the file has no design settings (format version 2,
    /// or stored with [`StoredController::from_controller`]) or settings that cannot be
    /// rebuilt; the system's validation errors; the design's errors.
    pub fn rebuild(&self) -> Result<Designed> {
        self.rebuild_with(&mut crate::design::NoProgress)
    }

    /// [`StoredController::rebuild`] reporting to `progress`.
    ///
    /// # Errors
    /// As [`StoredController::rebuild`].
    pub fn rebuild_with(&self, progress: &mut dyn Progress) -> Result<Designed> {
        let Some(settings) = &self.design_settings else {
            return Err(EngineError::Format(format!(
                "design_settings: missing (format_version {}; files of format_version 3 written from a design have them): this controller cannot be rebuilt",
                self.format_version
            )));
        };
        let sys = LtiSystem::from_json(&self.system)?;
        Design::from_settings(sys, settings)?.build_with(progress)
    }

    /// Writes JSON.
    pub fn to_json_string(&self) -> Result<String> {
        serde_json::to_string(self).map_err(|e| EngineError::Format(e.to_string()))
    }

    /// Reads JSON.
    pub fn from_json_str(s: &str) -> Result<Self> {
        serde_json::from_str(s).map_err(|e| EngineError::Format(e.to_string()))
    }
}
