//! The bounded-variable simplex `max dᵀξ s.t. Aξ = b, −1 ≤ ξ ≤ 1` against the
//! null-space LP of a constrained zonotope with `G = I` (whose support function is that
//! LP), run by the dense simplex and by clarabel: random feasible instances (`b = Aξ*`,
//! `ξ*` in the box), infeasible ones by construction, and degenerate ones (duplicate
//! columns and rows, `b` from a vertex, zero rows).
#![allow(missing_docs, clippy::unwrap_used, clippy::panic, clippy::expect_used)]

use crate::common::rng;
use faer::Mat;
use rand::rngs::StdRng;
use rand::Rng;
use stmpc_geometry::lp::{maximize_bounded, BoundedStatus, LpBackend};
use stmpc_geometry::{ConstrainedZonotope, GeometryError, Numerics, Tolerance};

const TOL: Tolerance = Tolerance::DEFAULT;

fn uniform(r: &mut StdRng) -> f64 {
    r.random::<f64>() * 2.0 - 1.0
}

fn random_matrix(r: &mut StdRng, m: usize, n: usize) -> Mat<f64> {
    Mat::from_fn(m, n, |_, _| uniform(r))
}

fn rhs(a: &Mat<f64>, xi: &[f64]) -> Vec<f64> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)] * xi[j]).sum())
        .collect()
}

/// `max dᵀξ` by the null-space path with `backend`, `None` when it reports `Z = ∅`.
fn reference(a: &Mat<f64>, b: &[f64], d: &[f64], backend: LpBackend) -> Option<f64> {
    let n = a.ncols();
    let z = ConstrainedZonotope::new(&vec![0.0; n], Mat::identity(n, n).as_ref(), a.as_ref(), b)
        .unwrap();
    match z.support_null_space_with(d, &Numerics::default().with_lp(backend)) {
        Ok((h, _)) => Some(h),
        Err(GeometryError::EmptySet { .. }) => None,
        Err(e) => panic!("reference LP broke down: {e}"),
    }
}

/// Solves with the bounded simplex and checks the point (box, equalities, value);
/// `None` when infeasible.
fn bounded(a: &Mat<f64>, b: &[f64], d: &[f64]) -> Option<f64> {
    let n = a.ncols();
    let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
    let s = maximize_bounded(a.as_ref(), b, &lo, &hi, d, &TOL).unwrap();
    match s.status {
        BoundedStatus::Infeasible => return None,
        BoundedStatus::IterationLimit => panic!("pivot cap after {} pivots", s.pivots),
        BoundedStatus::Optimal => {}
    }
    assert!(s.x.iter().all(|v| v.abs() <= 1.0), "point outside the box");
    let res = rhs(a, &s.x)
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0f64, f64::max);
    assert!(res <= 1e-8 * n as f64, "equality residual {res}");
    let v: f64 = s.x.iter().zip(d).map(|(p, q)| p * q).sum();
    assert!((v - s.value).abs() <= 1e-12 * (1.0 + v.abs()));
    Some(s.value)
}

fn agree(a: &Mat<f64>, b: &[f64], d: &[f64], backends: &[LpBackend], case: &str) {
    let got = bounded(a, b, d);
    for &backend in backends {
        let want = reference(a, b, d, backend);
        match (got, want) {
            (Some(g), Some(w)) => {
                let scale = 1.0 + w.abs();
                let rel = if backend == LpBackend::Clarabel {
                    1e-6
                } else {
                    1e-7
                };
                assert!(
                    (g - w).abs() <= rel * scale,
                    "{case} {backend:?}: {g} vs {w}"
                );
            }
            (None, None) => {}
            _ => panic!("{case} {backend:?}: bounded {got:?} vs reference {want:?}"),
        }
    }
}

#[test]
fn random_feasible_instances_match_the_null_space_lp() {
    let mut r = rng(31);
    for case in 0..120 {
        let ng = r.random_range(1..=60);
        let nc = r.random_range(1..=20.min(ng + 2));
        let a = random_matrix(&mut r, nc, ng);
        let xi: Vec<f64> = (0..ng).map(|_| uniform(&mut r)).collect();
        let b = rhs(&a, &xi);
        let d: Vec<f64> = (0..ng).map(|_| uniform(&mut r)).collect();
        let backends: &[LpBackend] = if case % 6 == 0 {
            &[LpBackend::Simplex, LpBackend::Clarabel]
        } else {
            &[LpBackend::Simplex]
        };
        assert!(
            bounded(&a, &b, &d).is_some(),
            "case {case}: feasible by construction"
        );
        agree(&a, &b, &d, backends, &format!("case {case} ({nc} × {ng})"));
    }
}

#[test]
fn infeasible_instances_are_reported() {
    let mut r = rng(32);
    for case in 0..60 {
        let ng = r.random_range(1..=60);
        let nc = r.random_range(1..=20.min(ng));
        let mut a = random_matrix(&mut r, nc, ng);
        let xi: Vec<f64> = (0..ng).map(|_| uniform(&mut r)).collect();
        let mut b = rhs(&a, &xi);
        // one row asks for more than max over the box of aᵢᵀξ = ‖aᵢ‖₁
        let i = r.random_range(0..nc);
        let l1: f64 = (0..ng).map(|j| a[(i, j)].abs()).sum();
        b[i] = if case % 2 == 0 { l1 + 0.05 } else { -l1 - 0.05 };
        if case % 3 == 0 {
            // and a scaled copy of it, a dependent row
            let row: Vec<f64> = (0..ng).map(|j| 2.0 * a[(i, j)]).collect();
            a = Mat::from_fn(nc + 1, ng, |p, j| if p < nc { a[(p, j)] } else { row[j] });
            b.push(2.0 * b[i]);
        }
        let d: Vec<f64> = (0..ng).map(|_| uniform(&mut r)).collect();
        assert_eq!(
            bounded(&a, &b, &d),
            None,
            "case {case}: infeasible by construction"
        );
        agree(
            &a,
            &b,
            &d,
            &[LpBackend::Simplex],
            &format!("infeasible case {case}"),
        );
    }
}

#[test]
fn degenerate_instances_match() {
    let mut r = rng(33);
    for case in 0..60 {
        let ng = r.random_range(2..=40);
        let nc = r.random_range(1..=12.min(ng));
        let base = random_matrix(&mut r, nc, ng);
        // duplicate columns (j ↦ j mod k), a duplicated row and an all-zero row
        let k = (ng / 2).max(1);
        let a = Mat::from_fn(nc + 2, ng, |i, j| match i {
            i if i < nc => base[(i, j % k)],
            i if i == nc => base[(0, j % k)],
            _ => 0.0,
        });
        // b from a vertex of the box (tight at every bound) or from a point inside
        let xi: Vec<f64> = (0..ng)
            .map(|_| {
                if case % 2 == 0 {
                    if r.random::<bool>() {
                        1.0
                    } else {
                        -1.0
                    }
                } else {
                    uniform(&mut r)
                }
            })
            .collect();
        let b = rhs(&a, &xi);
        // an objective that ties across the duplicate columns half the time
        let d: Vec<f64> = (0..ng)
            .map(|j| {
                if case % 4 < 2 {
                    (j % k) as f64 - 1.0
                } else {
                    uniform(&mut r)
                }
            })
            .collect();
        assert!(
            bounded(&a, &b, &d).is_some(),
            "degenerate case {case} is feasible"
        );
        agree(
            &a,
            &b,
            &d,
            &[LpBackend::Simplex],
            &format!("degenerate case {case}"),
        );
    }
}

#[test]
fn a_zero_objective_is_a_feasibility_test() {
    let a = Mat::from_fn(1, 3, |_, _| 1.0);
    let (lo, hi) = ([-1.0; 3], [1.0; 3]);
    let s = maximize_bounded(a.as_ref(), &[3.0], &lo, &hi, &[0.0; 3], &TOL).unwrap();
    assert_eq!(s.status, BoundedStatus::Optimal);
    assert!(s.x.iter().all(|v| (v - 1.0).abs() < 1e-12));
    let s = maximize_bounded(a.as_ref(), &[3.01], &lo, &hi, &[0.0; 3], &TOL).unwrap();
    assert_eq!(s.status, BoundedStatus::Infeasible);
}

#[test]
fn bad_input_is_an_error() {
    let a = Mat::from_fn(1, 2, |_, _| 1.0);
    let ok = [1.0, 1.0];
    let e = maximize_bounded(a.as_ref(), &[0.0], &[2.0, 0.0], &ok, &ok, &TOL);
    assert!(matches!(e, Err(GeometryError::InvalidArgument { .. })));
    let e = maximize_bounded(a.as_ref(), &[0.0], &[-1.0], &ok, &ok, &TOL);
    assert!(matches!(e, Err(GeometryError::DimensionMismatch { .. })));
    let e = maximize_bounded(a.as_ref(), &[f64::NAN], &[-1.0; 2], &ok, &ok, &TOL);
    assert!(matches!(e, Err(GeometryError::NonFinite { .. })));
}
