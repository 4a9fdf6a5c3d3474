//! The on-line controller: index search, dense QP against clarabel, fallbacks (the QP
//! solvers on their own are checked by the unit tests of `stmpc_engine::qp`).
#![allow(missing_docs, clippy::unwrap_used)]

mod common;
use common::*;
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
            let next = d.sys.step(&x, &dec.u);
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
