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

/// `stmpc seed`, the former name of `stmpc thesis`, is still read (its help is the
/// thesis command's).
#[test]
fn the_former_seed_command_is_the_thesis_command() {
    let help = |name: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_stmpc"))
            .args([name, "--help"])
            .output()
            .unwrap();
        assert!(out.status.success(), "stmpc {name} --help");
        String::from_utf8_lossy(&out.stdout).replace("stmpc seed", "stmpc thesis")
    };
    assert_eq!(help("seed"), help("thesis"));
    assert!(help("thesis").contains("Both thesis studies"));
}

#[test]
fn thesis_prints_one_object_keyed_by_study() {
    let out = tmp("thesis");
    let v = json(&["thesis", "--out", out.to_str().unwrap()]);
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["fleet", "grid", "ieee39"]);
    no_tuples(&v, "");
    let grid = &v["grid"];
    assert!(grid["table"]["stmpc"]["t_s"].as_f64().is_some(), "{grid}");
    assert!(grid["table"]["violations"]["state"].as_u64().is_some());
    assert!(grid["border"][0]["t_s"]["stmpc"].as_f64().is_some());
    assert_eq!(grid["thesis_scenario"], true);
    let ieee = &v["ieee39"];
    assert_eq!(ieee["generators"][9]["bus"], 39);
    assert!(ieee["generators"][0]["omega_decay"].as_f64().is_some());
    assert_eq!(ieee["cases"][0]["controllers"][0]["controller"], "ST-MPC");
    let fleet = &v["fleet"];
    assert!(fleet["min_distance"]["value"].as_f64().unwrap() > 0.0);
    assert!(fleet["min_distance"]["step"].as_u64().is_some());
    assert!(fleet["step_us"]["median"].as_f64().is_some());
    assert_eq!(fleet["waiting"]["mostly_in_wait_cycles"], false);
    assert_eq!(fleet["waiting"]["bound_violations"], 0);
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
    assert!(v["waiting"]["wait_cycle_fraction"].as_f64().is_some());
    assert_eq!(v["thesis_scenario"], false);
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

/// No array of numbers anywhere in `v`: every number of a scaling study's summary is a
/// named field (`{"min": …, "max": …}`, `{"p50": …, "p99": …, "max": …}`); a timing pair
/// such as `"range_ms": [3.1, 3.9]` is all floats, so [`no_tuples`] alone lets it pass.
fn no_number_arrays(v: &Value, at: &str) {
    match v {
        Value::Array(items) => {
            assert!(
                !items.iter().any(Value::is_number),
                "{at}: an array of bare numbers {v} (use a named record)"
            );
            for (i, x) in items.iter().enumerate() {
                no_number_arrays(x, &format!("{at}[{i}]"));
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                no_number_arrays(x, &format!("{at}.{k}"));
            }
        }
        _ => {}
    }
}

/// The keys of the object at `v`, sorted.
fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"))
        .keys()
        .map(String::as_str)
        .collect();
    k.sort_unstable();
    k
}

/// Every `stmpc scale` summary is named records: the two studies quick enough to run here
/// (`families`, `online`) through the binary, and every study's row type (the same
/// `Serialize` the binary prints) built directly, so that `tm`, `dimension` and
/// `fleet-precompute` (seconds to minutes) are checked too.
#[test]
fn scale_summaries_have_no_unlabelled_pairs() {
    use stmpc_apps::studies::scale::*;
    let out = tmp("scale-named");
    let dir = out.to_str().unwrap();
    let fam = json(&["scale", "families", "--reps", "2", "--out", dir]);
    no_tuples(&fam, "");
    no_number_arrays(&fam, "");
    let row = &fam["families"][0];
    assert_eq!(keys(&row["range_ms"]), ["max", "min"], "{row}");
    assert!(row["range_ms"]["min"].as_f64().unwrap() <= row["range_ms"]["max"].as_f64().unwrap());
    let online = json(&["scale", "online", "--steps", "300", "--out", dir]);
    no_number_arrays(&online, "");
    let q = &online["online"][0]["micros"];
    assert_eq!(keys(q), ["max", "p50", "p99"], "{q}");
    assert!(q["p50"].as_f64().unwrap() <= q["p99"].as_f64().unwrap());
    // dimension on one small system (both paths, 3 steps): named records, the two paths
    // side by side over the same steps, the files
    let settings = DimensionSettings {
        only: Some("random3".into()),
        steps: Some(3),
        budget_s: 20.0,
        ..Default::default()
    };
    let mut events = 0;
    let dim = dimension(&out, &settings, &mut |_| events += 1).unwrap();
    let v = serde_json::to_value(&dim).unwrap();
    no_tuples(&v, "");
    no_number_arrays(&v, "");
    assert_eq!(events, 3, "two runs and a comparison");
    let methods: Vec<&str> = dim.runs.iter().map(|r| r.method.as_str()).collect();
    assert_eq!(methods, ["minkowski", "lifted"]);
    for r in &dim.runs {
        assert_eq!((r.n, r.m, r.steps, r.sets.len()), (3, 1, 3, 4), "{r:?}");
        assert_eq!(r.status, "reached N", "{r:?}");
        assert_eq!(r.sets[0].facets, r.terminal_facets);
    }
    // T⁰'s vertices (Minkowski run only): a 3-D polytope has at least 4
    assert!(dim.runs[0].sets[0].vertices.is_some_and(|k| k >= 4));
    let c = &dim.comparisons[0];
    assert_eq!(
        (c.common_steps, c.same_steps, c.facet_difference),
        (3, true, 0)
    );
    assert!(c.speedup.is_finite() && c.speedup > 0.0);
    for f in [
        "dimension.csv",
        "dimension_runs.csv",
        "dimension.svg",
        "dimension_facets.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let bad = DimensionSettings {
        budget_s: 0.0,
        ..settings
    };
    let e = dimension(&out, &bad, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("--budget-s"), "{e}");
    let range = MinMax { min: 1.0, max: 2.0 };
    let rows = serde_json::json!({
        "tm": [TmPoint {
            vehicles: 10,
            step_ms: StepMs { median: 0.1, max: 0.2, max_at_step: 0 },
            thesis_rule_step_ms: StepMs { median: 0.1, max: 0.2, max_at_step: 3 },
            narrow_tests: 3.0,
            requesters: 2.0,
            seed_lp_count: 9.0,
        }],
        "tm_waiting": [WaitingPoint {
            fleet: CASES[0],
            steps: 400,
            rules: vec![RuleWaiting {
                rule: stmpc_graph::tm::TmRule::Fair,
                longest_wait_steps: stmpc_apps::studies::waiting::Quantiles { p50: 0, p99: 1, max: 2 },
                vehicles_waiting_over_50_steps: 0,
                wait_cycle_steps: 0,
                wait_cycle_fraction: 0.0,
                waypoints_per_step: stmpc_apps::studies::waiting::MedianMin { median: 0.18, min: 0.1 },
                detours_taken: 3,
                assumption_breaks: 0,
                bound_violations: 0,
                min_distance: Some(0.3),
                fleet_step_us: 300.0,
            }],
        }],
        "fleet_precompute": PrecomputePoint {
            vehicles: 1000,
            classes: 50,
            cache_hit_rate: 0.95,
            threads: vec![
                ThreadTimes { threads: 1, median_s: 1.5, range_s: range },
                ThreadTimes { threads: 2, median_s: 0.8, range_s: range },
            ],
            speedup: 1.9,
            served: Some(Served {
                workers: 2,
                cold_s: 1.6,
                warm_s: 0.2,
                warm_prepare_s: 0.05,
                warm_service_s: 0.04,
                cold_over_in_process: 2.0,
            }),
        },
        "dimension": DimensionStudy {
            runs: vec![DimensionRun {
                system: "chain3".into(),
                kind: "benchmark".into(),
                n: 3,
                m: 1,
                method: "minkowski".into(),
                method_used: "minkowski".into(),
                terminal: "max_rpi".into(),
                terminal_facets: 42,
                facet_budget: Some(2000),
                budget_s: 30.0,
                steps_asked: 50,
                steps: 1,
                status: "converged".into(),
                family_status: Some(stmpc_engine::family::FamilyStatus::Converged),
                total_s: 0.5,
                median_step_s: 0.01,
                lifted_from: None,
                sets: vec![
                    DimensionSet { index: 0, facets: 42, vertices: Some(80), seconds: 0.0 },
                    DimensionSet { index: 1, facets: 46, vertices: None, seconds: 0.01 },
                ],
                inner: vec![stmpc_engine::family::InnerApproximation {
                    index: 1,
                    exact_facets: 50,
                    exact_vertices: 90,
                    facets: 46,
                    vertices: 84,
                    volume_ratio: 0.9,
                    volume: stmpc_engine::family::VolumeEstimate::MonteCarlo {
                        samples: 1000,
                        in_exact: 500,
                        in_inner: 450,
                        seed: 1,
                    },
                    inner_margin: -1e-3,
                    shrink: 0.999,
                    reference: stmpc_engine::family::Reference::Exact,
                }],
            }],
            comparisons: vec![DimensionComparison {
                system: "chain3".into(),
                minkowski_steps: 1,
                lifted_steps: 1,
                common_steps: 1,
                minkowski_s: 0.01,
                lifted_s: 1.0,
                speedup: 100.0,
                same_steps: true,
                facet_difference: 0,
            }],
            total_s: 1.5,
        },
    });
    no_tuples(&rows, "");
    no_number_arrays(&rows, "");
    assert_eq!(
        keys(&rows["tm"][0]["step_ms"]),
        ["max", "max_at_step", "median"]
    );
    assert_eq!(
        keys(&rows["tm_waiting"][0]["rules"][0]["longest_wait_steps"]),
        ["max", "p50", "p99"]
    );
    assert_eq!(rows["tm_waiting"][0]["rules"][0]["rule"], "fair");
    assert_eq!(
        keys(&rows["fleet_precompute"]["threads"][1]),
        ["median_s", "range_s", "threads"]
    );
}

/// An ieee39 case's impulse is `{bus, delta, omega}` in the scenario and in the JSON
/// summary; the older `[bus, Δδ, Δω]` form is still read, to the same value.
#[test]
fn an_ieee39_impulse_is_a_named_record() {
    use stmpc_apps::scenario::network::{Ieee39Scenario, Impulse};
    let template = stmpc_apps::scenario::template::Template::Ieee39.text();
    let named = Ieee39Scenario::from_toml_with(template, &[]).unwrap();
    let old = template.replace(
        "impulse = [{ bus = 39, delta = -0.436332313, omega = 1.5 }]",
        "impulse = [[39, -0.436332313, 1.5]]",
    );
    assert_ne!(old, template, "the template's impulse line changed");
    let alias = Ieee39Scenario::from_toml_with(&old, &[]).unwrap();
    assert_eq!(named, alias);
    let want = Impulse {
        bus: 39,
        delta: -0.436332313,
        omega: 1.5,
    };
    assert_eq!(named.cases[0].impulse, [want]);
    let v = serde_json::to_value(&named.cases[0]).unwrap();
    assert_eq!(keys(&v["impulse"][0]), ["bus", "delta", "omega"], "{v}");
    for bad in [
        "[[39, 0.1]]",
        "[[39, 0.1, 0.2, 0.3]]",
        "[{ bus = 39, delta = 0.1 }]",
    ] {
        let text = template.replace("[{ bus = 39, delta = -0.436332313, omega = 1.5 }]", bad);
        let e = Ieee39Scenario::from_toml_with(&text, &[]).unwrap_err();
        assert!(format!("{e:#}").contains("impulse"), "{bad}: {e:#}");
    }
}

#[test]
fn the_tuple_check_can_fail() {
    let bad: Value = serde_json::json!({ "min_distance": [1.35, 57] });
    let caught = std::panic::catch_unwind(|| no_tuples(&bad, ""));
    assert!(caught.is_err());
    let pair: Value = serde_json::json!({ "families": [{ "range_ms": [3.1, 3.9] }] });
    no_tuples(&pair, "");
    assert!(std::panic::catch_unwind(|| no_number_arrays(&pair, "")).is_err());
    no_number_arrays(
        &serde_json::json!({ "range_ms": { "min": 3.1, "max": 3.9 } }),
        "",
    );
    no_tuples(&serde_json::json!({ "x0": [-50.0, 15.0] }), "");
}
