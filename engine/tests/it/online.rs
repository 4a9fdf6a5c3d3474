//! The on-line controller: index search, dense QP against clarabel, fallbacks (the QP
//! solvers on their own are checked by the unit tests of `stmpc_engine::qp`).
#![allow(missing_docs, clippy::unwrap_used)]

use crate::common::*;
use stmpc_engine::controller::{Cost, Mode, OutsidePolicy};
use stmpc_engine::qp::QpBackend;
use stmpc_engine::EngineError;
use stmpc_geometry::Tolerance;

fn samples_in_domain(d: &Design, k: usize, seed: u64) -> Vec<Vec<f64>> {
    stmpc_engine::simulate::sample_states(d.family.sets.last().unwrap(), k, seed).unwrap()
}

/// The index search (2-D: sector path; 4-D: row path) against the linear scan of the
/// family's own sets, on samples in the domain and on points pushed to the boundaries
/// of the sets (where a wrong sector would show).
#[test]
fn binary_search_matches_linear_scan() {
    for (d, sectors) in [(grid_design(), true), (vehicle_design(), false)] {
        let c = controller(&d, Cost::FASTEST);
        assert_eq!(c.uses_sector_index(), sectors);
        let mut pts = samples_in_domain(&d, 3000, 1);
        if sectors {
            // radial scalings of samples: many land just inside / outside some Tˡ
            let extra: Vec<Vec<f64>> = pts
                .iter()
                .flat_map(|x| {
                    [0.9, 0.99, 0.999, 1.001, 1.01].map(|f| x.iter().map(|v| v * f).collect())
                })
                .collect();
            pts.extend(extra);
        }
        let mut mismatch = 0;
        for x in &pts {
            let (a, b) = (
                c.membership_index(x),
                d.family.membership_index_linear(x, &Tolerance::DEFAULT),
            );
            if a != b {
                // only within the tolerance band of a boundary
                let l = a.unwrap_or(d.family.n()).min(b.unwrap_or(d.family.n()));
                let v = d.family.sets[l].max_violation(x).abs();
                assert!(v < 1e-6, "x = {x:?}: {a:?} vs {b:?} (violation {v:e})");
                mismatch += 1;
            }
        }
        assert!(
            mismatch * 1000 <= pts.len(),
            "{mismatch} mismatches of {}",
            pts.len()
        );
    }
}

#[test]
fn dense_qp_agrees_with_clarabel_on_10k_states() {
    for (d, cost) in [
        (grid_design(), Cost::FASTEST),
        (vehicle_design(), Cost::FASTEST),
        (vehicle_design(), Cost::blend(0.5)),
    ] {
        let dense = controller(&d, cost);
        let clar = controller(&d, cost).with_backend(QpBackend::Clarabel);
        let mut qp_steps = 0;
        for x in samples_in_domain(&d, 10_000, 2) {
            let a = dense.step(&x).unwrap();
            let b = clar.step(&x).unwrap();
            assert_eq!(a.index, b.index);
            if a.mode == Mode::Qp {
                qp_steps += 1;
                assert_eq!(b.mode, Mode::Qp);
                for (ua, ub) in a.u.iter().zip(&b.u) {
                    assert!(
                        (ua - ub).abs() <= 1e-7 * (1.0 + ua.abs()),
                        "x = {x:?}: {:?} vs {:?}",
                        a.u,
                        b.u
                    );
                }
            }
        }
        assert!(qp_steps > 5000);
    }
}

#[test]
fn every_decision_is_feasible_and_audited() {
    let d = vehicle_design();
    let c = controller(&d, Cost::FASTEST).with_paranoid(true);
    for x in samples_in_domain(&d, 2000, 4) {
        let dec = c.step(&x).unwrap();
        assert!(d.sys.u_set().contains(&dec.u));
        if dec.index > 0 {
            let next = d.sys.step(&x, &dec.u).unwrap();
            assert!(d.family.tilde[dec.index - 1].contains(&next));
        }
    }
}

#[test]
fn outside_domain_is_a_typed_error_or_a_flagged_fallback() {
    let d = grid_design();
    let c = controller(&d, Cost::FASTEST);
    let far = [190.0, 59.0];
    assert!(matches!(
        c.step(&far),
        Err(EngineError::OutsideDomain { .. })
    ));
    assert!(matches!(
        c.step(&[f64::NAN, 0.0]),
        Err(EngineError::NonFinite { .. })
    ));
    assert!(matches!(c.step(&[0.0]), Err(EngineError::Shape { .. })));
    let sat = controller(&d, Cost::FASTEST).with_outside_policy(OutsidePolicy::SaturatedTerminal);
    let dec = sat.step(&far).unwrap();
    assert_eq!(dec.mode, Mode::OutsideGuarantee);
    assert!(dec.u[0].abs() <= 6.0);
}

/// The README's grid design (`engine/examples/design.rs`).
fn readme_design() -> stmpc_engine::design::Designed {
    use faer::Mat;
    use stmpc_engine::design::Design;
    use stmpc_engine::family::FamilySettings;
    use stmpc_engine::{disturbance::Disturbance, seed::grid_continuous, LtiSystem};
    use stmpc_geometry::{AxisBox, HPolytope};
    let (a_c, b_c) = grid_continuous();
    let x = HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0]).unwrap();
    let u = HPolytope::from_box(&[-6.0], &[6.0]).unwrap();
    let d = Disturbance::Box(AxisBox::symmetric(&[0.05, 0.06]).unwrap());
    let sys = LtiSystem::from_continuous(&a_c, &b_c, 0.2, x, u, d).unwrap();
    Design::new(sys)
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .require(HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap())
        .family(FamilySettings::fixed(219))
        .build()
        .unwrap()
}

/// Every state the index search admits gets an input: states on the boundary of every
/// set, pushed outward by half the membership padding (inside the padded set, outside
/// the exact one), where the target can be reached only up to that padding. Found by
/// sampling 10⁶ states from Python: `(45.58577883300367, −18.09904549542678)`, 9.2e-8
/// outside `T⁸³`, had its fallback input refused (it misses the target by 6.2e-7, the
/// best any input can do from there).
#[test]
fn states_within_the_membership_padding_get_an_input() {
    let d = readme_design();
    let c = &d.controller;
    let fam = c.family();
    let x = [
        f64::from_bits(0x4046_cafa_cd01_384c),
        -f64::from_bits(0x4032_195b_0bab_ac94),
    ];
    assert_eq!((x[0], x[1]), (45.58577883300367, -18.09904549542678));
    let dec = c.step(&x).unwrap();
    assert_eq!(dec.index, 83);
    let tol = *fam.tolerance();
    let (mut stepped, mut fallbacks, mut worst) = (0, 0, 0.0f64);
    for l in 1..fam.sets.len() {
        let set = &fam.sets[l];
        let pad = tol.distance(set.scale());
        let verts = set.vertices().unwrap();
        for (i, row) in set.rows().iter().enumerate() {
            // the facet's two vertices: the midpoint of their segment, pushed outward
            let on: Vec<&Vec<f64>> = verts
                .iter()
                .filter(|v| {
                    (row.iter().zip(v.iter()).map(|(a, b)| a * b).sum::<f64>() - set.b()[i]).abs()
                        < 1e-9 * set.scale()
                })
                .collect();
            if on.len() != 2 {
                continue;
            }
            let x: Vec<f64> = (0..2)
                .map(|j| 0.5 * (on[0][j] + on[1][j]) + 0.5 * pad * row[j])
                .collect();
            let Some(_) = c.membership_index(&x) else {
                continue;
            };
            let dec = c
                .step(&x)
                .unwrap_or_else(|e| panic!("T^{l} facet {i}, x = {x:?}: {e}"));
            if let Mode::Fallback { .. } = dec.mode {
                fallbacks += 1;
            }
            if dec.index > 0 {
                // inside the exact set: the QP's tolerance; admitted by the padding:
                // still at the tolerance level (1e-5 of the set's scale)
                let next = d.controller.system().step(&x, &dec.u).unwrap();
                let t = &fam.tilde[dec.index - 1];
                let own = &fam.sets[dec.index];
                let allowed = if own.max_violation(&x) > 0.0 {
                    1e-5 * own.scale()
                } else {
                    tol.distance(t.scale().max(own.scale()))
                };
                let v = t.max_violation(&next);
                assert!(v <= allowed, "x = {x:?}: misses T̃ by {v:e} > {allowed:e}");
                worst = worst.max(v / pad);
            }
            stepped += 1;
        }
    }
    assert!(stepped > 1000, "{stepped} boundary states stepped");
    println!("{stepped} boundary states stepped, {fallbacks} by the fallback; worst miss {worst:.1} paddings");
}
