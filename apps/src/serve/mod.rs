//! The service side of the `stmpc` binary: `stmpc serve` (the server of
//! [`stmpc_service`] with this crate's scenario files accepted through
//! [`ScenarioTranslator`]) and the clients that have a server compute for them:
//!
//! * [`family_client`]: `stmpc family --server URL` (the same family computed and
//!   cached by a server); the local `stmpc family --format npz` is
//!   [`crate::output::family_npz`].
//! * [`fleet_client`]: `stmpc fleet --server URL` (the fleet's classes designed by a
//!   server).
//!
//! A client finds its token in the file given by `--token-file`, else in the file named
//! by `STMPC_TOKEN_FILE` (or in `STMPC_TOKEN`): [`client_token`].

use crate::commands::Global;
use crate::scenario::limits;
use crate::scenario::single::{Scenario, ScenarioError};
use crate::scenario::vehicles::FleetScenario;
use anyhow::Result;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use stmpc_service::spec::{BodyFormat, DesignSpec, FleetSpec, Translator};
use stmpc_service::{ApiError, ServerConfig};

pub mod family_client;
pub mod fleet_client;

/// The options of `stmpc serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// Address to listen on (a non-loopback address needs `--token-file`).
    #[arg(long, default_value = "127.0.0.1:7878")]
    pub addr: std::net::SocketAddr,
    /// The SQLite database (created if missing): jobs, checkpoints, families.
    #[arg(long, default_value = "stmpc.db")]
    pub db: PathBuf,
    /// Worker threads computing designs.
    #[arg(long, default_value_t = 2)]
    pub workers: usize,
    /// A file whose first line is the bearer token every endpoint but
    /// `/v1/health` requires (at least 16 characters).
    #[arg(long)]
    pub token_file: Option<PathBuf>,
    /// Jobs that may wait for a worker (a submission beyond it gets 429).
    #[arg(long, default_value_t = 64)]
    pub queue: usize,
    /// The largest request body, MiB (413 beyond).
    #[arg(long, default_value_t = 4)]
    pub max_body_mb: usize,
}

/// Scenario files of this crate (single systems, TOML or JSON) as canonical designs.
pub struct ScenarioTranslator;

/// A scenario whose text does not parse (400) or whose values are refused (422, as the
/// canonical form's settings are), the error naming its field.
fn parsed<T: serde::de::DeserializeOwned>(
    body: &str,
    format: BodyFormat,
    validate: impl FnOnce(&T) -> Result<(), ScenarioError>,
) -> Result<T, ApiError> {
    let s: T = match format {
        BodyFormat::Toml => crate::scenario::parse::from_toml(body)
            .map_err(|e| ApiError::bad_request(&e.path, e.to_string()))?,
        BodyFormat::Json => stmpc_service::spec::from_json(body.as_bytes())?,
    };
    validate(&s).map_err(|e| ApiError::unprocessable(&e.path, e.to_string()))?;
    Ok(s)
}

impl Translator for ScenarioTranslator {
    fn design(&self, body: &str, format: BodyFormat) -> Result<DesignSpec, ApiError> {
        let s: Scenario = parsed(body, format, |s: &Scenario| s.validate().map(|_| ()))?;
        design_spec(&s).map_err(|e| ApiError::unprocessable("scenario", format!("{e:#}")))
    }

    /// A fleet scenario file (TOML or JSON): each class as `stmpc fleet --server` sends
    /// it ([`crate::serve::fleet_client::fleet_spec`]; the classes' `T⁰` and checks are computed
    /// here, before the answer).
    fn fleet(&self, body: &str, format: BodyFormat) -> Result<FleetSpec, ApiError> {
        let s: FleetScenario = parsed(body, format, FleetScenario::validate)?;
        crate::serve::fleet_client::fleet_spec(&s)
            .map_err(|e| ApiError::unprocessable("fleet", format!("{e:#}")))
    }
}

/// The canonical design of a scenario: the system and the settings `stmpc family`
/// records for it ([`crate::studies::design::builder`], prepared up to `T⁰`; a test
/// holds the two equal).
///
/// # Errors
/// The scenario's validation and the design's checks (equilibrium, RCI, `T⁰ ⊆ Ξ`, …)
/// naming the field.
pub fn design_spec(s: &Scenario) -> Result<DesignSpec> {
    let (sys, design) = crate::studies::design::builder(s)?;
    let p = design
        .prepare()
        .map_err(crate::studies::design::design_error)?;
    Ok(DesignSpec {
        system: sys.to_json(),
        settings: p.settings,
        contains_plus_terminal: Vec::new(),
        time_budget_s: s.family.time_budget_s,
    })
}

/// The canonical design a scenario stands for, without computing anything (no `T⁰`):
/// what a client of `stmpc family --server` checks the server's answer against
/// ([`stmpc_service::client::check_family`]); equal to [`design_spec`] (a test holds
/// them equal).
///
/// # Errors
/// The scenario's validation and its system.
pub fn submitted_spec(s: &Scenario) -> Result<DesignSpec> {
    let (sys, design) = crate::studies::design::builder(s)?;
    Ok(DesignSpec {
        system: sys.to_json(),
        settings: design.settings(),
        contains_plus_terminal: Vec::new(),
        time_budget_s: s.family.time_budget_s,
    })
}

/// `stmpc serve`.
pub fn serve(cli: &Global, a: &ServeArgs) -> Result<()> {
    let mut cfg = ServerConfig::new(a.db.clone());
    cfg.addr = a.addr;
    cfg.workers = a.workers;
    cfg.queue_capacity = a.queue;
    cfg.body_limit = a.max_body_mb.saturating_mul(1 << 20);
    cfg.token = match &a.token_file {
        Some(p) => Some(stmpc_service::server::read_token_file(p)?),
        None => None,
    };
    let lim = {
        let mut l = limits::Limits::default();
        l.apply_all(&cli.limits)?;
        l
    };
    cfg.limits.max_sets = usize::try_from(lim.max_sets).unwrap_or(usize::MAX);
    cfg.limits.max_vehicles = usize::try_from(lim.max_vehicles).unwrap_or(usize::MAX);
    let running = stmpc_service::start(cfg, Some(Arc::new(ScenarioTranslator)))?;
    if !cli.quiet {
        eprintln!(
            "stmpc serve: listening on {} (database {}, {} workers{}); Ctrl-C stops",
            running.url(),
            a.db.display(),
            a.workers,
            if a.token_file.is_some() {
                ", bearer token required"
            } else {
                ", no token"
            }
        );
    }
    running.wait();
    Ok(())
}

/// The client's token: the first line of `file` (`--token-file`), else of the file named
/// by `STMPC_TOKEN_FILE`, else `STMPC_TOKEN`, else none.
///
/// # Errors
/// The token file cannot be read or its token is too short.
pub fn client_token(file: Option<&Path>) -> Result<Option<String>> {
    if let Some(p) = file {
        return Ok(Some(stmpc_service::server::read_token_file(p)?));
    }
    if let Ok(p) = std::env::var("STMPC_TOKEN_FILE") {
        return Ok(Some(stmpc_service::server::read_token_file(Path::new(&p))?));
    }
    Ok(std::env::var("STMPC_TOKEN").ok())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]
    use super::*;
    use stmpc_engine::stored::StoredController;

    fn shipped(name: &str) -> Scenario {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name);
        Scenario::from_toml(&std::fs::read_to_string(p).unwrap()).unwrap()
    }

    /// The spec a server designs from is what `stmpc family` records, and the family it
    /// computes is the one `stmpc family` writes.
    #[test]
    fn the_served_design_is_the_one_stmpc_family_computes() {
        let s = shipped("grid.toml");
        let spec = design_spec(&s).unwrap();
        let local =
            crate::studies::design::design_with(&s, &mut |_| Ok(()), &mut |_| Ok(())).unwrap();
        assert_eq!(spec.settings, local.settings);
        assert_eq!(spec.system, local.sys.to_json());
        // what a client checks the answer against, without computing T⁰
        assert_eq!(submitted_spec(&s).unwrap(), spec);
        let dir = std::env::temp_dir().join(format!("stmpc-serve-test-{}", std::process::id()));
        let db = dir.join("s.db");
        std::fs::create_dir_all(&dir).unwrap();
        let mut cfg = ServerConfig::new(db);
        cfg.addr = "127.0.0.1:0".parse().unwrap();
        let server = stmpc_service::start(cfg, Some(Arc::new(ScenarioTranslator))).unwrap();
        let c = stmpc_service::client::Client::new(&server.url(), None);
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml"),
        )
        .unwrap();
        let wait = std::time::Duration::from_secs(120);
        let (_, json) = c
            .design(text.as_bytes(), BodyFormat::Toml, false, wait, &mut |_| {})
            .unwrap();
        let served = StoredController::from_json_str(std::str::from_utf8(&json).unwrap()).unwrap();
        let written = local.stored(&s);
        let written = StoredController::from_json_str(&written.to_json_string().unwrap()).unwrap();
        assert_eq!(served.family.sets, written.family.sets);
        assert_eq!(served.family.targets, written.family.targets);
        assert_eq!(served.design_hash, written.design_hash);
        // a malformed scenario: 400 with the field
        let a = c
            .send("POST", "/v1/designs", "application/toml", b"name = 3")
            .unwrap();
        assert_eq!(a.status, 400, "{:?}", a.json());
        drop(server);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// `[family] time_budget_s` reaches the canonical design and its hash (1 s, 1e308 s
    /// and none hashed alike once), a budget the engine refuses and a `T_s` whose hold
    /// double precision cannot compute are 422 naming the field, a scenario that does
    /// not parse is 400.
    #[test]
    fn the_translator_carries_the_time_budget_and_refuses_bad_values() {
        let grid = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml"),
        )
        .unwrap();
        let t = ScenarioTranslator;
        let budgeted = |b: &str| grid.replace("max_sets = 219", &format!("max_sets = 20\n{b}"));
        let mut hashes = std::collections::BTreeSet::new();
        for (b, want) in [
            ("", None),
            ("time_budget_s = 1", Some(1.0)),
            ("time_budget_s = 1e308", Some(1e308)),
        ] {
            let spec = t.design(&budgeted(b), BodyFormat::Toml).unwrap();
            assert_eq!(spec.time_budget_s, want, "{b}");
            assert!(
                hashes.insert(stmpc_service::spec::content_hash(&spec)),
                "{b}"
            );
        }
        for (text, status, field) in [
            (budgeted("time_budget_s = 0"), 422, "family.time_budget_s"),
            (budgeted("time_budget_s = -1"), 422, "family.time_budget_s"),
            (budgeted("time_budget_s = nan"), 422, "family.time_budget_s"),
            (budgeted("time_budget_s = inf"), 422, "family.time_budget_s"),
            (
                budgeted("time_budget_s = \"1\""),
                400,
                "family.time_budget_s",
            ),
            (grid.replace("T_s = 0.2", "T_s = 1e308"), 422, "system.T_s"),
            (
                grid.replace("max_sets = 219", "max_sets = 0"),
                422,
                "family.max_sets",
            ),
        ] {
            let e = t.design(&text, BodyFormat::Toml).unwrap_err();
            assert_eq!(e.status.as_u16(), status, "{e:?}");
            assert_eq!(e.field.as_deref(), Some(field), "{e:?}");
        }
    }
}
