//! Every key of the engine's `FamilySettings` reaches the design from each front end:
//! a scenario's `[family]` table (TOML), the stored design record (`design_settings`,
//! JSON), and the service's body (`stmpc family --server` submits it, the server builds
//! from it). The keys come from the type itself (the schema walk), so a setting added to
//! the engine and not given a value here fails `every_family_setting_has_a_case`; a case
//! that does not survive a front end fails `every_family_setting_reaches_every_front_end`.
//! Python's keywords have the same test (`python/tests/test_design.py`).
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use serde_json::{json, Value};
use stmpc_apps::scenario::schema_keys::keys;
use stmpc_apps::scenario::single::Scenario;
use stmpc_apps::serve::submitted_spec;
use stmpc_engine::family::FamilySettings;
use stmpc_service::spec::{from_json, DesignSpec};

/// Each settable key of `[family]` (dotted below the table), the TOML lines that set it
/// to a value other than its default (with what it needs beside it), and that value as
/// the engine's JSON writes it.
fn cases() -> Vec<(&'static str, &'static str, Value)> {
    vec![
        ("max_sets", "max_sets = 7", json!(7)),
        (
            "contains_points",
            "contains_points = [[0.5, 0.25]]",
            json!([[0.5, 0.25]]),
        ),
        ("facet_cap", "facet_cap = 77", json!(77)),
        ("facet_budget", "facet_budget = 40", json!(40)),
        (
            "vertex_budget",
            "facet_budget = 40\nvertex_budget = 90",
            json!(90),
        ),
        (
            "inner",
            "facet_budget = 40\ninner = \"nested\"",
            json!("nested"),
        ),
        ("volume_samples", "volume_samples = 1234", json!(1234)),
        ("time_budget_s", "time_budget_s = 12.5", json!(12.5)),
        ("method", "method = \"lifted\"", json!("lifted")),
        (
            "disturbance_margin",
            "disturbance_margin = 0.001",
            json!(0.001),
        ),
        ("numerics.threads", "numerics.threads = 3", json!(3)),
        (
            "numerics.lp",
            "numerics.lp = \"Clarabel\"",
            json!("Clarabel"),
        ),
        ("numerics.tol.eps", "numerics.tol.eps = 1e-8", json!(1e-8)),
        (
            "numerics.tol.pivot",
            "numerics.tol.pivot = 1e-12",
            json!(1e-12),
        ),
        (
            "numerics.tol.optimality",
            "numerics.tol.optimality = 1e-11",
            json!(1e-11),
        ),
        (
            "numerics.tol.angle",
            "numerics.tol.angle = 1e-11",
            json!(1e-11),
        ),
    ]
}

fn scenario(family_lines: &str) -> String {
    format!(
        r#"name = "double integrator"
[system]
A = [[1.0, 1.0], [0.0, 1.0]]
B = [[0.5], [1.0]]
X = {{ lo = [-10.0, -5.0], hi = [10.0, 5.0] }}
U = {{ lo = [-1.0], hi = [1.0] }}
D = {{ lo = [-0.05, -0.05], hi = [0.05, 0.05] }}
[lqr]
Q = [[1.0, 0.0], [0.0, 1.0]]
R = [[1.0]]
[terminal]
[family]
{family_lines}
[cost]
convergence = 1.0
effort = 0.0
"#
    )
}

/// The value at the dotted `path` of the family settings' JSON (`null` when absent).
fn at(family: &FamilySettings, path: &str) -> Value {
    let mut v = serde_json::to_value(family).unwrap();
    for k in path.split('.') {
        v = v.get(k).cloned().unwrap_or(Value::Null);
    }
    v
}

#[test]
fn every_family_setting_has_a_case() {
    let cases: Vec<&str> = cases().iter().map(|c| c.0).collect();
    let walked = keys::<FamilySettings>();
    // a key is covered by a case for it, for a key below it, or (a variant of an
    // enumeration) for the key it is a value of
    let missing: Vec<String> = walked
        .iter()
        .filter(|k| {
            let p = k.path();
            !cases
                .iter()
                .any(|c| *c == p || c.starts_with(&format!("{p}.")) || *c == k.table)
        })
        .map(|k| k.path())
        .collect();
    assert!(
        missing.is_empty(),
        "FamilySettings keys without a case here (give each a value and see it reach every front end): {missing:?}"
    );
    // and no case names a key the type does not have
    for c in &cases {
        assert!(
            walked.iter().any(|k| k.path() == *c),
            "{c}: not a key of FamilySettings"
        );
    }
}

#[test]
fn every_family_setting_reaches_every_front_end() {
    let default = FamilySettings::default();
    for (path, lines, value) in cases() {
        assert_ne!(at(&default, path), value, "{path}: the case is the default");
        // TOML: the scenario's table is the engine's type
        let s = Scenario::from_toml(&scenario(lines)).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(at(&s.family, path), value, "{path}: scenario");
        // JSON: the body `stmpc family --server` posts, read as the server reads it, holds
        // the design record (`design_settings` in a stored family)
        let spec = submitted_spec(&s).unwrap_or_else(|e| panic!("{path}: {e:#}"));
        let body = serde_json::to_vec(&spec).unwrap();
        let served: DesignSpec = from_json(&body).unwrap_or_else(|e| panic!("{path}: {e:?}"));
        assert_eq!(served, spec, "{path}: the body's round trip");
        served
            .validate()
            .unwrap_or_else(|e| panic!("{path}: {e:?}"));
        // the service: the design it builds from the body
        let design = served.design().unwrap_or_else(|e| panic!("{path}: {e:?}"));
        let built = design.settings();
        if path == "time_budget_s" {
            // a run limit: beside the record (hashed by the service), never in it
            assert_eq!(served.time_budget_s, Some(12.5), "{path}: service body");
            assert_eq!(spec.settings.family.time_budget_s, None, "{path}: record");
        } else {
            assert_eq!(at(&spec.settings.family, path), value, "{path}: record");
            assert_eq!(
                at(&built.family, path),
                value,
                "{path}: the service's design"
            );
        }
    }
}
