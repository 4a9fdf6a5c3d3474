//! Cross-crate: a family exported by the engine loads back, set by set, through the
//! plain `{"A": [[...]], "b": [...]}` JSON a NumPy or MPT3 user reads.
#![allow(missing_docs, clippy::unwrap_used)]

use stmpc_engine::design::Design;
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::family::FamilySettings;
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope};

#[test]
fn exported_sets_reload_as_plain_a_b_arrays() {
    let sys = LtiSystem::new(
        faer::mat![[1.0, 0.1], [0.0, 1.0]],
        faer::mat![[0.005], [0.1]],
        HPolytope::from_box(&[-10.0, -5.0], &[10.0, 5.0]).unwrap(),
        HPolytope::from_box(&[-2.0], &[2.0]).unwrap(),
        Disturbance::Box(AxisBox::symmetric(&[0.01, 0.01]).unwrap()),
    )
    .unwrap();
    let designed = Design::new(sys)
        .lqr(faer::Mat::identity(2, 2), faer::Mat::identity(1, 1))
        .family(FamilySettings::fixed(15))
        .build()
        .unwrap();
    let fam = designed.controller.family();
    let text = serde_json::to_string(&fam).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let sets = v["sets"].as_array().unwrap();
    assert_eq!(sets.len(), fam.sets.len());
    for (j, s) in sets.iter().enumerate() {
        // what a NumPy user does: A = np.array(s["A"]); b = np.array(s["b"])
        let a: Vec<Vec<f64>> = s["A"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            })
            .collect();
        let b: Vec<f64> = s["b"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let p = HPolytope::from_halfspaces(&a, &b).unwrap();
        assert_eq!(p, fam.sets[j], "set {j}");
    }
}
