//! `stmpc family --server URL`: the family of a scenario computed and cached by a
//! `stmpc serve` server, checked against the design the scenario stands for and written
//! where the local `stmpc family` writes it.

use crate::commands::Global;
use crate::output::checkpoint::{family_file, write_atomic, FamilyFormat};
use crate::scenario::{limits, single};
use crate::serve::submitted_spec;
use anyhow::{Context, Result};
use std::path::Path;
use stmpc_service::spec::BodyFormat;

/// Where `stmpc family --server` asks, and for how long.
#[derive(Debug, Clone)]
pub struct FamilyServer {
    /// The server's URL.
    pub url: String,
    /// The bearer token.
    pub token: Option<String>,
    /// `--timeout`: every connect and read and the whole wait end within it (`None`:
    /// 60 s per request and up to a day for the job).
    pub timeout: Option<f64>,
}

/// `stmpc family --server URL`: the scenario is sent as TOML, the job followed, the
/// family fetched in `format` and checked against the design the scenario stands for
/// ([`submitted_spec`], [`stmpc_service::client::check_family`]: the hash, the file,
/// the system, the settings, the controller) before it is written to
/// `OUT/family.json` or `OUT/family.npz`.
pub fn family_remote(
    cli: &Global,
    system: &Path,
    format: FamilyFormat,
    out: &Path,
    server: &FamilyServer,
) -> Result<()> {
    let mut lim = limits::Limits::default();
    lim.apply_all(&cli.limits)?;
    let text = limits::read_input(system, &lim, limits::TOML_BYTES_PER_BYTE)?;
    let scenario = single::Scenario::from_toml_with(&text, &cli.limits)?;
    let spec = submitted_spec(&scenario)?;
    let (client, wait) = match server.timeout {
        Some(t) => (
            stmpc_service::client::Client::with_timeout(&server.url, server.token.clone(), t)?,
            std::time::Duration::try_from_secs_f64(t).with_context(|| format!("--timeout {t}"))?,
        ),
        None => (
            stmpc_service::client::Client::new(&server.url, server.token.clone()),
            std::time::Duration::from_secs(24 * 3600),
        ),
    };
    let (hash, bytes, _) = client.checked_design(
        &spec,
        text.as_bytes(),
        BodyFormat::Toml,
        format == FamilyFormat::Npz,
        wait,
        &mut |_| {},
    )?;
    let server = &server.url;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let file = out.join(family_file(format));
    write_atomic(&file, &bytes)?;
    if cli.json {
        println!(
            "{}",
            serde_json::json!({ "hash": hash, "file": file, "server": server })
        );
    } else {
        println!("{hash}: wrote {} from {server}", file.display());
    }
    Ok(())
}
