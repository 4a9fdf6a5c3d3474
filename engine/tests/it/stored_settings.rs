//! Issue 12: a stored controller records its sampling time and its design settings, can
//! be designed again from them and compared with what it stores; format-version-2 files
//! (no `T_s`, no settings) still load and their design hash still verifies.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use stmpc_engine::certify::certify;
use stmpc_engine::design::{Design, DesignStage, GainSettings, TerminalSpec};
use stmpc_engine::family::FamilySettings;
use stmpc_engine::stored::{Difference, StoredController, FORMAT_VERSION};
use stmpc_engine::terminal::MrpiSettings;
use stmpc_engine::{disturbance::Disturbance, EngineError, LtiSystem};
use stmpc_geometry::{AxisBox, HPolytope, Tolerance};

/// A file written by the format-version-2 code (commit 5cc3121): the grid generator on
/// `X = [−20, 20] × [−6, 6]`, `Ξ = [−20, 20] × [−0.8, 0.8]`, LQR `Q = I`, `R = 1`, `N = 4`.
const V2_FILE: &str = include_str!("../fixtures/stored_v2.json");

/// The design of [`V2_FILE`], through the builder.
fn small_design() -> Design {
    let sys = stmpc_engine::thesis::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-20.0, -6.0], &[20.0, 6.0]).unwrap())
        .unwrap();
    Design::new(sys)
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .require(HPolytope::from_box(&[-20.0, -0.8], &[20.0, 0.8]).unwrap())
        .family(FamilySettings::fixed(4))
}

/// Written and read back, as a reader of the file gets it.
fn through_json(s: &StoredController) -> StoredController {
    StoredController::from_json_str(&s.to_json_string().unwrap()).unwrap()
}

#[test]
fn design_store_load_rebuild_compares_equal() {
    let designed = small_design().build().unwrap();
    let stored = through_json(&StoredController::from_designed(&designed));
    assert_eq!(stored.format_version, FORMAT_VERSION);
    assert_eq!(stored.system.ts, Some(0.2));
    assert!(stored.design_hash_mismatches().is_empty());
    assert!(stored.certify(&Tolerance::DEFAULT).unwrap().certified);
    let settings = stored.design_settings.as_ref().unwrap();
    assert!(matches!(settings.gain, GainSettings::Lqr { .. }));
    assert!(settings.xi.is_some());
    assert_eq!(settings.family.max_sets, 4);
    let rebuilt = stored.rebuild().unwrap();
    assert_eq!(rebuilt.controller.system().sampling_time(), Some(0.2));
    let cmp = stored.compare(&rebuilt, &Tolerance::DEFAULT).unwrap();
    assert!(cmp.is_equal(), "{:#?}", cmp.differences);
    assert_eq!(cmp.sets.len(), 5);
    assert!(cmp
        .sets
        .iter()
        .all(|s| s.equal && s.facets[0] == s.facets[1]));
    // and against the design itself, before any JSON
    assert!(stored
        .compare(&designed, &Tolerance::DEFAULT)
        .unwrap()
        .is_equal());
}

#[test]
fn a_tampered_setting_is_a_difference() {
    let designed = small_design().build().unwrap();
    let mut stored = through_json(&StoredController::from_designed(&designed));
    let settings = stored.design_settings.as_mut().unwrap();
    settings.gain = GainSettings::Lqr {
        q: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        r: vec![vec![0.5]],
    };
    // the hash names the edited part
    assert_eq!(stored.design_hash_mismatches(), vec!["design_settings"]);
    let rebuilt = stored.rebuild().unwrap();
    let cmp = stored.compare(&rebuilt, &Tolerance::DEFAULT).unwrap();
    assert!(!cmp.is_equal());
    assert!(
        cmp.differences
            .iter()
            .any(|d| matches!(d, Difference::Vector { what: "K", .. })),
        "{:#?}",
        cmp.differences
    );
    assert!(cmp
        .differences
        .iter()
        .any(|d| matches!(d, Difference::Set { index: 0, .. })));
    // the design from other settings also differs from the untampered file
    let original = through_json(&StoredController::from_designed(&designed));
    let cmp = original.compare(&rebuilt, &Tolerance::DEFAULT).unwrap();
    assert!(cmp
        .differences
        .iter()
        .any(|d| matches!(d, Difference::Settings { field } if field == "gain")));
    assert!(cmp.differences.iter().all(|d| !d.to_string().is_empty()));
}

#[test]
fn a_version_2_file_loads_verifies_and_compares_but_cannot_be_rebuilt() {
    let old = StoredController::from_json_str(V2_FILE).unwrap();
    assert_eq!(old.format_version, 2);
    assert_eq!(old.system.ts, None);
    assert!(old.design_settings.is_none());
    assert!(
        old.design_hash_mismatches().is_empty(),
        "{:?}",
        old.design_hash_mismatches()
    );
    let c = old.certify(&Tolerance::DEFAULT).unwrap();
    assert!(c.certified, "{:?}", c.failure_lines());
    let ctrl = old.to_controller().unwrap();
    assert_eq!(ctrl.system().sampling_time(), None);
    let r = old.rebuild();
    assert!(
        matches!(&r, Err(EngineError::Format(m)) if m.contains("design_settings: missing")),
        "{:?}",
        r.err()
    );
    // the same design today: the sets agree; the old file has no T_s and no settings
    let now = small_design().build().unwrap();
    let cmp = old.compare(&now, &Tolerance::DEFAULT).unwrap();
    assert!(cmp.sets.iter().all(|s| s.equal), "{:#?}", cmp.sets);
    assert_eq!(
        cmp.differences,
        vec![
            Difference::SamplingTime {
                stored: None,
                other: Some(0.2)
            },
            Difference::Settings {
                field: "design_settings".into()
            }
        ]
    );
}

#[test]
fn removing_the_sampling_time_is_named_by_the_hash() {
    let designed = small_design().build().unwrap();
    let mut stored = through_json(&StoredController::from_designed(&designed));
    stored.system.ts = None;
    assert_eq!(
        stored.design_hash_mismatches(),
        vec!["system.T_s (removed)"]
    );
    stored.system.ts = Some(0.1);
    assert_eq!(stored.design_hash_mismatches(), vec!["system.T_s"]);
    stored.system.ts = Some(-0.1);
    let e = stored.to_controller().unwrap_err();
    assert!(
        matches!(e, EngineError::InvalidSetting { what: "T_s", .. }),
        "{e}"
    );
}

#[test]
fn support_function_targets_are_counted_and_refuse_a_rebuild() {
    let ball = stmpc_geometry::Ball::new(&[0.0, 0.0], 0.1).unwrap();
    let designed = small_design()
        .contains_plus_terminal(Box::new(ball))
        .build()
        .unwrap();
    assert_eq!(designed.settings.support_targets, 1);
    let stored = through_json(&StoredController::from_designed(&designed));
    let r = stored.rebuild();
    assert!(
        matches!(&r, Err(EngineError::Format(m)) if m.contains("support_targets = 1")),
        "{:?}",
        r.err()
    );
}

/// `x⁺ = [[0.95, 0.2], [0, 0.9]] x + [0.02, 0.2]ᵀ u`: the equilibria are
/// `(8.4 u, 2 u)`; around `u_eq = 0.5` the state is `(4.2, 1)`.
fn shifted_plant() -> LtiSystem {
    LtiSystem::new(
        faer::mat![[0.95, 0.2], [0.0, 0.9]],
        faer::mat![[0.02], [0.2]],
        HPolytope::from_box(&[-10.0, -5.0], &[10.0, 5.0]).unwrap(),
        HPolytope::from_box(&[-2.0], &[2.0]).unwrap(),
        Disturbance::Box(AxisBox::symmetric(&[0.01, 0.01]).unwrap()),
    )
    .unwrap()
}

#[test]
fn a_design_around_an_equilibrium_certifies_and_round_trips() {
    let sys = shifted_plant();
    let (x_eq, u_eq) = sys.equilibrium(&faer::mat![[0.0, 1.0]], &[1.0]).unwrap();
    assert!((x_eq[0] - 4.2).abs() < 1e-9 && (u_eq[0] - 0.5).abs() < 1e-9);
    for spec in [
        TerminalSpec::Mrpi(MrpiSettings::default()),
        TerminalSpec::MaxRpi { max_iter: 100 },
    ] {
        let d = Design::new(sys.clone())
            .equilibrium(x_eq.clone(), u_eq.clone())
            .terminal(spec)
            .family(FamilySettings::fixed(6))
            .build()
            .unwrap();
        let fam = d.controller.family();
        assert!(fam.sets[0].contains_tol(&x_eq, &Tolerance::DEFAULT));
        assert!(d.terminal.set.contains_tol(&x_eq, &Tolerance::DEFAULT));
        let c = certify(&sys, fam, &d.gain, &x_eq, &u_eq, &Tolerance::DEFAULT).unwrap();
        assert!(c.certified, "{:?}", c.failure_lines());
        // the terminal law at the equilibrium is u_eq
        let dec = d.controller.step(&x_eq).unwrap();
        assert_eq!(dec.index, 0);
        assert!((dec.u[0] - u_eq[0]).abs() < 1e-9, "{:?}", dec.u);
        let stored = through_json(&StoredController::from_designed(&d));
        assert_eq!(stored.design_settings.as_ref().unwrap().x_eq, x_eq);
        let again = stored.rebuild().unwrap();
        let cmp = stored.compare(&again, &Tolerance::DEFAULT).unwrap();
        assert!(cmp.is_equal(), "{:#?}", cmp.differences);
    }
}

#[test]
fn an_equilibrium_that_is_not_one_is_refused_with_its_residual() {
    let sys = shifted_plant();
    let r = Design::new(sys.clone())
        .equilibrium(vec![4.2, 1.0], vec![0.0])
        .build();
    match r {
        Err(EngineError::Design { stage, error }) => {
            assert_eq!(stage, DesignStage::Equilibrium);
            match *error {
                EngineError::EquilibriumNotAdmissible { check, margin, .. } => {
                    assert_eq!(check, "A·x_eq + B·u_eq = x_eq");
                    // A x + B u − x = (−0.21 + 0.2, −0.1)
                    assert!((margin - 0.1).abs() < 1e-12, "{margin}");
                }
                e => panic!("{e}"),
            }
        }
        other => panic!("{:?}", other.err()),
    }
    let r = Design::new(sys.clone())
        .equilibrium(vec![4.2, f64::NAN], vec![0.5])
        .build();
    assert!(
        matches!(&r, Err(EngineError::Design { error, .. })
            if matches!(**error, EngineError::NonFinite { what: "x_eq", row: 1, .. })),
        "{:?}",
        r.err()
    );
    let r = Design::new(sys).equilibrium(vec![4.2], vec![0.5]).build();
    assert!(
        matches!(&r, Err(EngineError::Design { stage: DesignStage::Equilibrium, error })
            if matches!(**error, EngineError::Dimension { what: "x_eq (Design::equilibrium)", expected: 2, found: 1 })),
        "{:?}",
        r.err()
    );
}

/// A family file with every recorded family key that is not at its default
/// (`contains_points`, `method`, `facet_budget`, `vertex_budget`, `inner = "free"`,
/// `disturbance_margin`, the cost's two weights), written by the code from before the
/// family settings serialised themselves (`stmpc family` on a double integrator,
/// `max_sets = 4`).
const RECORDED_FILE: &str = include_str!("../fixtures/recorded_settings.json");

#[test]
fn a_recorded_design_keeps_its_hash_and_its_settings_text() {
    let old = StoredController::from_json_str(RECORDED_FILE).unwrap();
    // the hash part `design_settings` is the settings' JSON text: it verifies only if
    // today's code writes the record read back, field for field and in order, as it was
    assert!(
        old.design_hash_mismatches().is_empty(),
        "{:?}",
        old.design_hash_mismatches()
    );
    let settings = old.design_settings.clone().unwrap();
    let recorded: serde_json::Value = serde_json::from_str(RECORDED_FILE).unwrap();
    let text = serde_json::to_string(&settings).unwrap();
    assert_eq!(
        serde_json::from_str::<serde_json::Value>(&text).unwrap(),
        recorded["design_settings"]
    );
    assert!(
        text.starts_with(r#"{"gain":{"kind":"lqr","#)
            && text.contains(r#""family":{"max_sets":4,"contains_points":[[0.5,0.25]],"facet_cap":500,"method":"planar","facet_budget":8,"vertex_budget":20,"inner":"free","disturbance_margin":0.001,"numerics":{"tol":{"eps":1e-9,"pivot":1e-11,"optimality":1e-10,"angle":1e-10},"lp":"Simplex","threads":null},"support_targets":0}"#),
        "{text}"
    );
    // and designed again from its settings, the same file
    let again = StoredController::from_designed(&old.rebuild().unwrap());
    assert_eq!(
        again.design_hash.unwrap().total,
        old.design_hash.unwrap().total
    );
}

#[test]
fn a_family_stored_without_its_controller_is_the_file_of_the_built_design() {
    use stmpc_engine::progress::NoProgress;
    let designed = small_design().build().unwrap();
    let family = small_design().build_family_with(&mut NoProgress).unwrap();
    let without = through_json(&StoredController::from_designed_family(family));
    let with = through_json(&StoredController::from_designed(&designed));
    assert_eq!(without.design_hash, with.design_hash);
    assert!(without.design_hash_mismatches().is_empty());
    assert!(without
        .compare(&designed, &Tolerance::DEFAULT)
        .unwrap()
        .is_equal());
    // the same file but for the family's timings
    let mut a = serde_json::to_value(&without).unwrap();
    let mut b = serde_json::to_value(&with).unwrap();
    a["family"]["seconds"] = serde_json::Value::Null;
    b["family"]["seconds"] = serde_json::Value::Null;
    assert_eq!(a, b);
    // and it makes the controller the design made
    let c = without.to_controller().unwrap();
    let mut inside = 0;
    for s in [0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0] {
        let x = [s, 0.1];
        match designed.controller.step(&x) {
            Ok(d) => {
                assert_eq!(c.step(&x).unwrap().u, d.u, "at {x:?}");
                inside += 1;
            }
            Err(_) => assert!(c.step(&x).is_err(), "at {x:?}"),
        }
    }
    assert!(inside >= 2, "only {inside} test points in the domain");
}

#[test]
fn a_family_with_a_cost_the_controller_refuses_is_refused_before_it_is_stored() {
    use stmpc_engine::controller::Cost;
    use stmpc_engine::progress::NoProgress;
    let bad = Cost {
        convergence: -1.0,
        effort: 0.0,
    };
    let e = small_design()
        .cost(bad)
        .build_family_with(&mut NoProgress)
        .err()
        .unwrap();
    assert!(
        matches!(
            e,
            EngineError::Design {
                stage: DesignStage::Controller,
                ..
            }
        ) || e.to_string().contains("cost"),
        "{e}"
    );
}
