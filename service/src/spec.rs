//! What a client submits: a canonical design ([`DesignSpec`]: the system and the design
//! settings of the engine) or a fleet ([`FleetSpec`]: named classes, each a design, and
//! the vehicles of each class), its content hash ([`content_hash`]), the per-job
//! [`JobLimits`], and the [`Translator`] hook through which a front end (the `stmpc`
//! binary) accepts its own scenario files (TOML or JSON) as well.

use crate::error::ApiError;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use stmpc_engine::design::DesignSettings;
use stmpc_engine::system::LtiSystemJson;

/// A design as the engine knows it: [`stmpc_engine::design::Design::from_settings`] on
/// the system gives the controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// The system (`A`, `B`, `X`, `U`, `D`, `T_s`), as in a stored controller.
    pub system: LtiSystemJson,
    /// The design settings (gain, terminal set, `Ξ`, family, equilibrium, cost), as in
    /// a stored controller's `design_settings`.
    pub settings: DesignSettings,
}

/// A fleet: classes by name and the class of every vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetSpec {
    /// The designs, by class name.
    pub classes: BTreeMap<String, DesignSpec>,
    /// Vehicle id → class name.
    pub vehicles: BTreeMap<String, String>,
}

/// How a submitted body is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyFormat {
    /// `application/json`.
    Json,
    /// `application/toml` or `text/toml`.
    Toml,
}

/// A front end's own scenario files, turned into canonical designs. Errors name the
/// field of the scenario (`system.A[1]`, `fleet.vehicles[2].class`).
pub trait Translator: Send + Sync + 'static {
    /// A single-system scenario (a body that is not a [`DesignSpec`]).
    fn design(&self, body: &str, format: BodyFormat) -> Result<DesignSpec, ApiError>;
    /// A fleet scenario (a body that is not a [`FleetSpec`]).
    fn fleet(&self, body: &str, format: BodyFormat) -> Result<FleetSpec, ApiError>;
}

/// The version of the engine whose designs this service stores (part of every hash).
pub const ENGINE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// SHA-256 (hex) of the canonical JSON of `{engine_version, system, settings}`: equal
/// designs have equal hashes whether they came as JSON, TOML or a scenario file.
pub fn content_hash(spec: &DesignSpec) -> String {
    let canonical = serde_json::json!({
        "engine_version": ENGINE_VERSION,
        "format_version": stmpc_engine::stored::FORMAT_VERSION,
        "system": spec.system,
        "settings": spec.settings,
    });
    hex(&Sha256::digest(canonical.to_string().as_bytes()))
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `s` is a content hash: 64 lower-case hex digits (anything else is refused before
/// it reaches the database).
pub fn validate_hash(field: &str, s: &str) -> Result<(), ApiError> {
    if s.len() == 64
        && s.bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    {
        Ok(())
    } else {
        Err(ApiError::bad_request(
            field,
            "not a content hash (64 lower-case hex digits)",
        ))
    }
}

/// `s` is a job id: `j` and 32 lower-case hex digits.
pub fn validate_job_id(field: &str, s: &str) -> Result<(), ApiError> {
    let ok = s.len() == 33
        && s.starts_with('j')
        && s[1..]
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
    if ok {
        Ok(())
    } else {
        Err(ApiError::bad_request(
            field,
            "not a job id ('j' and 32 lower-case hex digits)",
        ))
    }
}

/// Per-job limits, checked before a job is queued (and the wall time while it runs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JobLimits {
    /// Largest `settings.family.max_sets` (N).
    pub max_sets: usize,
    /// Largest `settings.family.facet_cap`.
    pub max_facets: usize,
    /// Largest state dimension `n`.
    pub max_states: usize,
    /// Largest number of vehicles of a fleet.
    pub max_vehicles: usize,
    /// Wall time of one job, seconds (the job fails when a set ends after it).
    pub max_seconds: f64,
}

impl Default for JobLimits {
    fn default() -> Self {
        JobLimits {
            max_sets: 2_000,
            max_facets: 10_000,
            max_states: 8,
            max_vehicles: 10_000,
            max_seconds: 600.0,
        }
    }
}

impl JobLimits {
    /// The spec against the limits; errors name the field, under `prefix`.
    pub fn check(&self, prefix: &str, spec: &DesignSpec) -> Result<(), ApiError> {
        let f = &spec.settings.family;
        let n = spec.system.a.len();
        let checks = [
            ("system.A", n, self.max_states, "states"),
            (
                "settings.family.max_sets",
                f.max_sets,
                self.max_sets,
                "sets",
            ),
            (
                "settings.family.facet_cap",
                f.facet_cap,
                self.max_facets,
                "facets",
            ),
        ];
        for (field, value, cap, what) in checks {
            if value > cap {
                return Err(ApiError::new(
                    axum::http::StatusCode::UNPROCESSABLE_ENTITY,
                    Some(&format!("{prefix}{field}")),
                    format!("{value} {what} is over this server's limit of {cap}"),
                ));
            }
        }
        // the engine validates the rest (shapes, finiteness) when the job starts; the
        // shapes are checked here so that a malformed system is a 400 at once
        stmpc_engine::LtiSystem::from_json(&spec.system)
            .map_err(|e| ApiError::bad_request(&format!("{prefix}system"), e.to_string()))?;
        Ok(())
    }
}

/// Parses JSON into `T`, naming the field path of the first error.
pub fn from_json<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(body);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." {
            "body".to_string()
        } else {
            path
        };
        ApiError::bad_request(&field, e.into_inner().to_string())
    })
}

/// Whether a JSON body is the canonical form (`{"system", "settings"}` or
/// `{"classes", "vehicles"}`) rather than a front end's scenario.
pub fn is_canonical(body: &[u8], key: &str) -> bool {
    serde_json::from_slice::<serde_json::Map<String, serde_json::Value>>(body)
        .map(|m| m.contains_key(key))
        .unwrap_or(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_and_hashes_are_validated() {
        assert!(validate_hash("hash", &"a".repeat(64)).is_ok());
        for bad in [
            "",
            "../../etc/passwd",
            &"A".repeat(64),
            &"a".repeat(63),
            "'; DROP TABLE jobs; --",
        ] {
            let e = validate_hash("hash", bad).unwrap_err();
            assert_eq!(e.field.as_deref(), Some("hash"));
        }
        assert!(validate_job_id("id", &format!("j{}", "0".repeat(32))).is_ok());
        assert!(validate_job_id("id", &"0".repeat(33)).is_err());
    }

    #[test]
    fn json_errors_name_the_path() {
        let e = from_json::<FleetSpec>(br#"{"classes": {}, "vehicles": {"v1": 3}}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("vehicles.v1"));
        let e = from_json::<FleetSpec>(b"[").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("body"));
    }
}
