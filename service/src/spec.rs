//! What a client submits: a canonical design ([`DesignSpec`]: the system and the design
//! settings of the engine) or a fleet ([`FleetSpec`]: named classes, each a design, and
//! the vehicles of each class), its content hash ([`content_hash`]), the per-job
//! [`JobLimits`], and the [`Translator`] hook through which a front end (the `stmpc`
//! binary) accepts its own scenario files (TOML or JSON) as well.

use crate::error::ApiError;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use stmpc_engine::design::{Design, DesignSettings};
use stmpc_engine::system::LtiSystemJson;
use stmpc_geometry::{Ball, LinearMap};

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
    /// Targets `B ⊕ T⁰` the family must also contain (a fleet class's eq. (60): the
    /// ball of the waypoint step around `T⁰`), each counted in
    /// `settings.family.support_targets`. Absent or empty for a single system.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contains_plus_terminal: Vec<BallTarget>,
    /// The design's wall-time budget, seconds (a scenario's `[family] time_budget_s`;
    /// [`Design::time_budget`]): the terminal set and the family share it, and a family
    /// it stops is stored with status `budget`. Absent: none (the server's own limit,
    /// [`JobLimits::max_seconds`], still applies). Part of the content hash when given:
    /// a budgeted family is not the unbudgeted one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_budget_s: Option<f64>,
}

/// A target `B ⊕ T⁰` of [`DesignSpec::contains_plus_terminal`]: `B` is the ball
/// `{x : ‖(x_{c₁}, …, x_{c_k})‖₂ ≤ radius, x_j = 0 otherwise}` in the state coordinates
/// `coordinates` (a vehicle's position plane), as
/// [`Design::contains_plus_terminal`] takes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallTarget {
    /// The state coordinates the ball spans (distinct, each `< n`).
    pub coordinates: Vec<usize>,
    /// Its radius (finite, `≥ 0`).
    pub radius: f64,
}

impl BallTarget {
    /// The ball embedded in `n` states, as a support function.
    ///
    /// # Errors
    /// A coordinate `≥ n` or repeated, or a radius that is not finite and `≥ 0`.
    pub fn support(&self, n: usize) -> Result<LinearMap<Ball>, String> {
        let c = &self.coordinates;
        if c.is_empty() || c.iter().any(|&i| i >= n) {
            return Err(format!("coordinates {c:?}: at least one, each < n = {n}"));
        }
        if (1..c.len()).any(|k| c[..k].contains(&c[k])) {
            return Err(format!("coordinates {c:?}: repeated"));
        }
        if !(self.radius.is_finite() && self.radius >= 0.0) {
            return Err(format!("radius {}: must be finite and ≥ 0", self.radius));
        }
        let embed = faer::Mat::from_fn(n, c.len(), |i, j| if i == c[j] { 1.0 } else { 0.0 });
        let ball = Ball::new(&vec![0.0; c.len()], self.radius).map_err(|e| e.to_string())?;
        LinearMap::new(embed, ball).map_err(|e| e.to_string())
    }
}

impl DesignSpec {
    /// The engine's builder for this spec: [`Design::from_settings`] with the
    /// [`DesignSpec::contains_plus_terminal`] targets added back.
    ///
    /// # Errors
    /// The system's, the settings' or a target's error, naming the field.
    pub fn design(&self) -> Result<Design, ApiError> {
        let sys = stmpc_engine::LtiSystem::from_json(&self.system)
            .map_err(|e| ApiError::bad_request("system", e.to_string()))?;
        let n = sys.n();
        let mut settings = self.settings.clone();
        let targets = self.contains_plus_terminal.len();
        if settings.support_targets != targets {
            return Err(ApiError::bad_request(
                "settings.family.support_targets",
                format!(
                    "{} support-function targets, but contains_plus_terminal gives {targets}",
                    settings.support_targets
                ),
            ));
        }
        settings.support_targets = 0;
        let mut d = Design::from_settings(sys, &settings)
            .map_err(|e| ApiError::bad_request("settings", e.to_string()))?
            .time_budget(self.time_budget_s);
        for (k, t) in self.contains_plus_terminal.iter().enumerate() {
            let ball = t
                .support(n)
                .map_err(|e| ApiError::bad_request(&format!("contains_plus_terminal[{k}]"), e))?;
            d = d.contains_plus_terminal(Box::new(ball));
        }
        Ok(d)
    }
}

impl DesignSpec {
    /// Every field checked before anything is queued or computed: the system
    /// ([`stmpc_engine::LtiSystem::from_json`]), the design settings
    /// ([`DesignSettings::validate_for`]: the family, the numerics, the terminal set, the
    /// cost, the shapes), the time budget (positive and finite) and the targets.
    ///
    /// # Errors
    /// 422 naming the field path (`settings.family.max_sets`,
    /// `settings.family.numerics.threads`, `settings.cost.convergence`, `time_budget_s`,
    /// …); 400 naming `system` for a system that does not parse into one.
    pub fn validate(&self) -> Result<(), ApiError> {
        let sys = stmpc_engine::LtiSystem::from_json(&self.system)
            .map_err(|e| ApiError::bad_request("system", e.to_string()))?;
        let unprocessable = ApiError::unprocessable;
        self.settings
            .validate_for(sys.n(), sys.m())
            .map_err(|e| match &e {
                stmpc_engine::EngineError::Setting { field, .. } => {
                    unprocessable(&format!("settings.{field}"), e.to_string())
                }
                _ => unprocessable("settings", e.to_string()),
            })?;
        stmpc_engine::family::check_time_budget("time_budget_s", self.time_budget_s)
            .map_err(|e| unprocessable("time_budget_s", e.to_string()))?;
        Ok(())
    }
}

/// A fleet: classes by name and the class of every vehicle. A class name or a vehicle
/// id given twice is refused (JSON objects would keep the last silently), naming it:
/// `vehicles.<id>`, `classes.<name>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetSpec {
    /// The designs, by class name.
    #[serde(deserialize_with = "unique_map")]
    pub classes: BTreeMap<String, DesignSpec>,
    /// Vehicle id → class name.
    #[serde(deserialize_with = "unique_map")]
    pub vehicles: BTreeMap<String, String>,
}

/// The start of the message of a key given twice in a JSON object ([`from_json`]
/// answers it with 422 at the key's path).
pub const DUPLICATE_KEY: &str = "given twice";

/// A map that refuses a key given twice; the error is raised at the key's path (so that
/// `serde_path_to_error` names `vehicles.v1`).
fn unique_map<'de, D, V>(d: D) -> Result<BTreeMap<String, V>, D::Error>
where
    D: serde::Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct Unique<V>(std::marker::PhantomData<V>);
    /// A value that cannot be read: the error of a repeated key, at its path.
    struct Refused;
    impl<'de> serde::de::DeserializeSeed<'de> for Refused {
        type Value = ();
        fn deserialize<D2: serde::Deserializer<'de>>(self, _: D2) -> Result<(), D2::Error> {
            Err(serde::de::Error::custom(format!(
                "{DUPLICATE_KEY}: each key appears once"
            )))
        }
    }
    impl<'de, V: Deserialize<'de>> serde::de::Visitor<'de> for Unique<V> {
        type Value = BTreeMap<String, V>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("an object with distinct keys")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut m: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some(k) = m.next_key::<String>()? {
                if out.contains_key(&k) {
                    m.next_value_seed(Refused)?;
                    continue;
                }
                let v = m.next_value()?;
                out.insert(k, v);
            }
            Ok(out)
        }
    }
    d.deserialize_map(Unique(std::marker::PhantomData))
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

/// [`stmpc_engine::stored::design_content_hash`] of the system and settings (with the
/// [`DesignSpec::contains_plus_terminal`] targets hashed in when there are any): equal
/// designs have equal hashes whether they came as JSON, TOML or a scenario file.
pub fn content_hash(spec: &DesignSpec) -> String {
    let mut hash = stmpc_engine::stored::design_content_hash(&spec.system, &spec.settings);
    // the targets and the time budget only when there are any, so that single-system
    // hashes stay the engine's
    if !spec.contains_plus_terminal.is_empty() {
        let targets = serde_json::json!(spec.contains_plus_terminal).to_string();
        hash = hex(&Sha256::digest(
            format!("{hash}/contains_plus_terminal/{targets}").as_bytes(),
        ));
    }
    if let Some(t) = spec.time_budget_s {
        let t = serde_json::json!(t).to_string();
        hash = hex(&Sha256::digest(
            format!("{hash}/time_budget_s/{t}").as_bytes(),
        ));
    }
    hash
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
    /// Wall time of one job, seconds (checked inside every long stage of the design, the
    /// terminal set's included: the job fails within about 100 ms of it).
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
        // every setting (422), then the shapes and the targets (400); the design's own
        // checks (equilibrium, T⁰ ⊆ Ξ, …) run in the worker
        let prefixed = |e: ApiError| ApiError {
            field: e.field.map(|f| format!("{prefix}{f}")),
            ..e
        };
        spec.validate().map_err(prefixed)?;
        spec.design().map_err(prefixed)?;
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
        let message = e.into_inner().to_string();
        if message.starts_with(DUPLICATE_KEY) {
            return ApiError::new(
                axum::http::StatusCode::UNPROCESSABLE_ENTITY,
                Some(&field),
                message,
            );
        }
        ApiError::bad_request(&field, message)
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
    fn ball_targets_are_checked_and_hashed() {
        let sys = stmpc_engine::thesis::grid_generator(0.1).unwrap();
        let p = Design::new(sys.clone())
            .family(stmpc_engine::family::FamilySettings::fixed(2))
            .prepare()
            .unwrap();
        let mut spec = DesignSpec {
            system: sys.to_json(),
            settings: p.settings,
            contains_plus_terminal: Vec::new(),
            time_budget_s: None,
        };
        let plain = content_hash(&spec);
        assert_eq!(
            plain,
            stmpc_engine::stored::design_content_hash(&spec.system, &spec.settings)
        );
        assert!(spec.design().is_ok());
        let ball = |coordinates: Vec<usize>, radius: f64| BallTarget {
            coordinates,
            radius,
        };
        // a target the settings do not count
        spec.contains_plus_terminal = vec![ball(vec![0], 0.1)];
        let Err(e) = spec.design() else {
            panic!("accepted")
        };
        assert_eq!(e.field.as_deref(), Some("settings.family.support_targets"));
        spec.settings.support_targets = 1;
        assert!(spec.design().is_ok());
        let with = content_hash(&spec);
        assert_ne!(with, plain);
        spec.contains_plus_terminal[0].radius = 0.2;
        assert_ne!(content_hash(&spec), with);
        for bad in [
            ball(vec![2], 0.1),
            ball(vec![0, 0], 0.1),
            ball(vec![], 0.1),
            ball(vec![1], -1.0),
            ball(vec![1], f64::NAN),
        ] {
            spec.contains_plus_terminal = vec![bad];
            let Err(e) = spec.design() else {
                panic!("accepted")
            };
            assert_eq!(
                e.field.as_deref(),
                Some("contains_plus_terminal[0]"),
                "{e:?}"
            );
        }
    }

    #[test]
    fn json_errors_name_the_path() {
        let e = from_json::<FleetSpec>(br#"{"classes": {}, "vehicles": {"v1": 3}}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("vehicles.v1"));
        let e = from_json::<FleetSpec>(b"[").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("body"));
    }

    /// A vehicle id or a class name given twice: refused with 422 at its path (a JSON
    /// object into a map kept the last one silently).
    #[test]
    fn duplicate_vehicle_ids_and_class_names_are_refused() {
        let e = from_json::<FleetSpec>(
            br#"{"classes": {}, "vehicles": {"v1": "a", "v2": "a", "v1": "b"}}"#,
        )
        .unwrap_err();
        assert_eq!(e.status, axum::http::StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.field.as_deref(), Some("vehicles.v1"), "{e:?}");
        let e = from_json::<FleetSpec>(br#"{"classes": {"a": {}, "a": {}}, "vehicles": {}}"#)
            .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("classes.a"), "{e:?}");
        let ok = from_json::<FleetSpec>(br#"{"classes": {}, "vehicles": {"v1": "a", "v2": "a"}}"#)
            .unwrap();
        assert_eq!(ok.vehicles.len(), 2);
    }

    /// The time budget is part of the hash (a budgeted family is another family), and
    /// only when given (unbudgeted hashes stay the engine's).
    #[test]
    fn the_time_budget_is_hashed_and_validated() {
        let sys = stmpc_engine::thesis::grid_generator(0.1).unwrap();
        let settings = Design::new(sys.clone()).settings();
        let mut spec = DesignSpec {
            system: sys.to_json(),
            settings,
            contains_plus_terminal: Vec::new(),
            time_budget_s: None,
        };
        let plain = content_hash(&spec);
        let mut seen = std::collections::BTreeSet::from([plain.clone()]);
        for t in [1.0, 1e308] {
            spec.time_budget_s = Some(t);
            assert!(spec.validate().is_ok());
            assert!(seen.insert(content_hash(&spec)), "{t}");
        }
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            spec.time_budget_s = Some(bad);
            let e = spec.validate().unwrap_err();
            assert_eq!(e.field.as_deref(), Some("time_budget_s"), "{bad}");
            assert_eq!(e.status, axum::http::StatusCode::UNPROCESSABLE_ENTITY);
        }
        spec.time_budget_s = None;
        assert_eq!(content_hash(&spec), plain);
        // the budget travels through the JSON form, absent when not given
        let text = serde_json::to_string(&spec).unwrap();
        assert!(!text.contains("time_budget_s"));
        spec.time_budget_s = Some(2.5);
        let back: DesignSpec = from_json(serde_json::to_string(&spec).unwrap().as_bytes()).unwrap();
        assert_eq!(back, spec);
    }
}
