//! `--json` prints exactly one JSON document per invocation, for every subcommand: each
//! stdout is parsed with a single `serde_json::from_str` (which refuses trailing text, so
//! two documents or a stray text line fail), and its values are named fields, not tuples.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("stmpc-json-{name}-{}", std::process::id()))
}

/// Runs `stmpc ARGS --json --quiet`, asserts success and parses stdout as one document.
fn json(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_stmpc"))
        .args(args)
        .args(["--json", "--quiet"])
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "stmpc {args:?}: {stderr}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!("stmpc {args:?}: stdout is not one JSON document: {e}\n{stdout}")
    })
}

/// No array anywhere in `v` mixes value kinds: a tuple such as `[1.35, 57]` is a float
/// and an integer, `[bus, h, …]` mixes them the same way (serde writes every `f64` with
/// a fraction, `2.0`, so a `Vec<f64>` is all floats; `null`s of `Option`s are ignored).
fn no_tuples(v: &Value, at: &str) {
    match v {
        Value::Array(items) => {
            let kind = |x: &Value| match x {
                Value::Number(n) if n.is_f64() => "float",
                Value::Number(_) => "integer",
                Value::String(_) => "string",
                Value::Bool(_) => "bool",
                Value::Null => "null",
                Value::Array(_) => "array",
                Value::Object(_) => "object",
            };
            let kinds: std::collections::BTreeSet<&str> =
                items.iter().map(kind).filter(|k| *k != "null").collect();
            assert!(
                kinds.len() <= 1,
                "{at}: an array of mixed values {v} (a tuple: use named fields)"
            );
            for (i, x) in items.iter().enumerate() {
                no_tuples(x, &format!("{at}[{i}]"));
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                no_tuples(x, &format!("{at}.{k}"));
            }
        }
        _ => {}
    }
}

fn minimal_scenario(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("di.toml");
    std::fs::write(
        &path,
        r#"name = "double integrator"
[system]
A = [[1.0, 1.0], [0.0, 1.0]]
B = [[0.5], [1.0]]
X = { lo = [-10.0, -5.0], hi = [10.0, 5.0] }
U = { lo = [-1.0], hi = [1.0] }
D = { lo = [-0.05, -0.05], hi = [0.05, 0.05] }
[lqr]
Q = [[1.0, 0.0], [0.0, 1.0]]
R = [[1.0]]
[terminal]
[family]
max_sets = 8
contains_points = [[0.5, 0.0], [9.9, 4.9]]
[cost]
convergence = 1.0
effort = 0.0
"#,
    )
    .unwrap();
    path
}

#[test]
fn seed_prints_one_object_keyed_by_study() {
    let out = tmp("seed");
    let v = json(&["seed", "--out", out.to_str().unwrap()]);
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["fleet", "grid", "ieee39"]);
    no_tuples(&v, "");
    let grid = &v["grid"];
    assert!(grid["table"]["stmpc"]["t_s"].as_f64().is_some(), "{grid}");
    assert!(grid["table"]["violations"]["state"].as_u64().is_some());
    assert!(grid["border"][0]["t_s"]["stmpc"].as_f64().is_some());
    assert_eq!(grid["seed_scenario"], true);
    let ieee = &v["ieee39"];
    assert_eq!(ieee["generators"][9]["bus"], 39);
    assert!(ieee["generators"][0]["omega_decay"].as_f64().is_some());
    assert_eq!(ieee["cases"][0]["controllers"][0]["controller"], "ST-MPC");
    let fleet = &v["fleet"];
    assert!(fleet["min_distance"]["value"].as_f64().unwrap() > 0.0);
    assert!(fleet["min_distance"]["step"].as_u64().is_some());
    assert!(fleet["step_us"]["median"].as_f64().is_some());
    assert_eq!(fleet["starved"], false);
    assert!(fleet["classes"][0]["facets"]["terminal"].as_u64().is_some());
    // the files written beside the output are the same summaries
    let text = std::fs::read_to_string(out.join("fleet/fleet_summary.json")).unwrap();
    let file: Value = serde_json::from_str(&text).unwrap();
    no_tuples(&file, "");
    assert!(file["snapshot"]["edges"]
        .as_array()
        .is_none_or(|e| e.iter().all(|x| x["i"].is_u64() && x["j"].is_u64())));
}

#[test]
fn family_certify_and_template_print_one_document_each() {
    let out = tmp("family");
    let scenario = minimal_scenario(&out);
    let fam = json(&[
        "family",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    no_tuples(&fam, "");
    // [9.9, 4.9] lies outside every set the family can reach in 8 steps: flagged
    assert_eq!(fam["targets_reached"], false, "{fam}");
    assert_eq!(fam["unreached_points"][0][0], 9.9);
    let cert = json(&["certify", out.join("family.json").to_str().unwrap()]);
    no_tuples(&cert, "");
    assert_eq!(cert["certificate"]["certified"], true, "{cert}");
    assert!(cert["sign_convention"]
        .as_str()
        .unwrap()
        .contains("<= 0 holds"));
    for kind in ["grid", "fleet", "ieee39"] {
        let t = json(&["scenario", "template", kind]);
        assert_eq!(t["kind"], kind);
        assert!(t["template"].as_str().unwrap().contains("[limits]"));
    }
}

#[test]
fn a_random_fleet_and_a_scaling_study_print_one_document_each() {
    let out = tmp("random");
    let v = json(&[
        "fleet",
        "--random",
        "6",
        "--classes",
        "2",
        "--steps",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    no_tuples(&v, "");
    assert!(v["deadlock_fraction"].as_f64().is_some());
    assert_eq!(v["seed_scenario"], false);
    let out = tmp("scale");
    let v = json(&[
        "scale",
        "online",
        "--steps",
        "200",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(v["online"].is_array(), "{v}");
}

#[test]
fn the_tuple_check_can_fail() {
    let bad: Value = serde_json::json!({ "min_distance": [1.35, 57] });
    let caught = std::panic::catch_unwind(|| no_tuples(&bad, ""));
    assert!(caught.is_err());
    no_tuples(&serde_json::json!({ "x0": [-50.0, 15.0] }), "");
}
