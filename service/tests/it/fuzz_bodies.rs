//! The service's canonical JSON bodies under hostile values: every leaf of a valid
//! design body and of a fleet body is replaced, one at a time, by each hostile value (0,
//! negatives, ±1e308, 2⁶³, 2⁶⁴, tiny numbers, wrong types, a 10⁶-character string), and
//! the body goes through what `POST /v1/designs` and `/v1/fleets` run before queueing
//! (`from_json`, `JobLimits::check`). Each gives a typed error naming a field, with a
//! bounded message, or a spec that passes; nothing panics. A sweep, not a sample: every
//! leaf meets every value.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use serde_json::{json, Value};
use stmpc_engine::design::Design;
use stmpc_engine::family::FamilySettings;
use stmpc_geometry::HPolytope;
use stmpc_service::spec::{from_json, DesignSpec, FleetSpec, JobLimits};

fn grid_body() -> Value {
    let sys = stmpc_engine::thesis::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0]).unwrap())
        .unwrap();
    let p = Design::new(sys.clone())
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .family(FamilySettings {
            facet_budget: Some(20),
            ..FamilySettings::fixed(10)
        })
        .prepare()
        .unwrap();
    let spec = DesignSpec {
        system: sys.to_json(),
        settings: p.settings,
        contains_plus_terminal: Vec::new(),
        time_budget_s: Some(30.0),
    };
    serde_json::to_value(&spec).unwrap()
}

fn hostile() -> Vec<Value> {
    vec![
        json!(0),
        json!(-1),
        json!(-0.5),
        json!(1e308),
        json!(-1e308),
        json!(1e-300),
        json!(9_223_372_036_854_775_808u64),
        json!(18_446_744_073_709_551_615u64),
        json!(18_446_744_073_709_551_616.0),
        json!("x"),
        json!(""),
        json!(true),
        json!(null),
        json!([]),
        json!({}),
        json!([[1e308, -1e308]]),
        json!("a".repeat(1_000_000)),
    ]
}

/// JSON pointers to every leaf (numbers, strings, booleans, nulls, empty containers).
fn leaves(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) if !m.is_empty() => {
            for (k, x) in m {
                leaves(x, format!("{at}/{k}"), out);
            }
        }
        Value::Array(a) if !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{at}/{i}"), out);
            }
        }
        _ => out.push(at),
    }
}

/// Every leaf of `body` replaced by every hostile value, through `accept`; the number
/// of cases.
fn sweep(body: &Value, accept: &dyn Fn(&[u8]) -> Result<(), stmpc_service::ApiError>) -> usize {
    let mut at = Vec::new();
    leaves(body, String::new(), &mut at);
    let mut cases = 0;
    for p in &at {
        for h in hostile() {
            let mut b = body.clone();
            *b.pointer_mut(p).unwrap() = h.clone();
            let text = serde_json::to_vec(&b).unwrap();
            let shown = h.to_string();
            let shown = &shown[..shown.len().min(40)];
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| accept(&text)))
                .unwrap_or_else(|_| panic!("{p} = {shown}: panicked"));
            if let Err(e) = r {
                assert!(e.field.is_some(), "{p} = {shown}: no field in {e:?}");
                assert!(
                    e.message.len() < 10_000,
                    "{p} = {shown}: a message of {} bytes",
                    e.message.len()
                );
            }
            cases += 1;
        }
    }
    cases
}

#[test]
fn hostile_values_in_a_design_body_are_typed_errors_naming_a_field() {
    let body = grid_body();
    let limits = JobLimits::default();
    let ok = |b: &[u8]| -> Result<(), stmpc_service::ApiError> {
        let spec: DesignSpec = from_json(b)?;
        limits.check("", &spec)
    };
    ok(&serde_json::to_vec(&body).unwrap()).unwrap();
    let cases = sweep(&body, &ok);
    eprintln!("{cases} cases");
    assert!(cases > 500, "{cases} cases");
}

#[test]
fn hostile_values_in_a_fleet_body_are_typed_errors_naming_a_field() {
    let body = json!({
        "classes": { "slow": grid_body() },
        "vehicles": { "v1": "slow", "v2": "slow" },
    });
    let limits = JobLimits::default();
    let ok = |b: &[u8]| -> Result<(), stmpc_service::ApiError> {
        let fleet: FleetSpec = from_json(b)?;
        for (name, spec) in &fleet.classes {
            limits.check(&format!("classes.{name}."), spec)?;
        }
        Ok(())
    };
    ok(&serde_json::to_vec(&body).unwrap()).unwrap();
    let cases = sweep(&body, &ok);
    eprintln!("{cases} cases");
    assert!(cases > 500, "{cases} cases");
}
