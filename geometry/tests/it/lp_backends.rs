//! The three LP backends agree on status and value (the hand-written simplex against
//! clarabel and microlp); the fallback chain moves on only on a breakdown.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use crate::common::*;
use rand::Rng;
use stmpc_geometry::lp::{
    maximize, maximize_with, Clarabel, DenseRows, DenseSimplex, Fallback, LpBackend, LpSolution,
    LpSolver, LpStatus, Microlp, RowSource, CERTIFIED_SIMPLEX,
};
use stmpc_geometry::{GeometryError, Numerics, Tolerance};

fn solve_all(rows: &DenseRows, c: &[f64]) -> Vec<(LpBackend, LpStatus, f64)> {
    LpBackend::ALL
        .iter()
        .map(|&b| {
            let s = maximize(rows, c, b, &Tolerance::DEFAULT).unwrap();
            (b, s.status, s.value)
        })
        .collect()
}

#[test]
fn bounded_random_lps_agree() {
    let mut r = rng(1);
    for case in 0..300 {
        let n = 2 + case % 5;
        let m = n + 1 + r.random_range(0..30);
        let p = random_polytope(&mut r, n, m);
        let mut rows = DenseRows::new(n);
        for (a, b) in p.halfspaces() {
            rows.push(a, b);
        }
        let c = gaussian_unit(&mut r, n);
        let res = solve_all(&rows, &c);
        let simplex = maximize(&rows, &c, LpBackend::Simplex, &Tolerance::DEFAULT).unwrap();
        // the simplex point is feasible and attains its value
        assert!(
            p.max_violation(&simplex.x) <= 1e-9,
            "case {case}: infeasible point"
        );
        for (b, st, v) in &res {
            assert_eq!(*st, LpStatus::Optimal, "case {case} backend {b:?}");
            assert!(
                (v - res[0].2).abs() <= 1e-6,
                "case {case}: {b:?} {v} vs simplex {}",
                res[0].2
            );
        }
    }
}

#[test]
fn infeasible_lps_agree() {
    let mut r = rng(2);
    for case in 0..100 {
        let n = 2 + case % 4;
        let d = gaussian_unit(&mut r, n);
        let mut rows = DenseRows::new(n);
        // d·x ≤ −1 and −d·x ≤ −1 cannot both hold
        rows.push(&d, -1.0);
        rows.push(&d.iter().map(|v| -v).collect::<Vec<_>>(), -1.0);
        for _ in 0..r.random_range(0..10) {
            rows.push(&gaussian_unit(&mut r, n), 1.0);
        }
        let c = gaussian_unit(&mut r, n);
        for (b, st, _) in solve_all(&rows, &c) {
            assert_eq!(st, LpStatus::Infeasible, "case {case} backend {b:?}");
        }
    }
}

#[test]
fn unbounded_lps_agree_including_clarabel_dual_infeasible() {
    let mut r = rng(3);
    for case in 0..100 {
        let n = 2 + case % 4;
        let c = gaussian_unit(&mut r, n);
        let mut rows = DenseRows::new(n);
        // rows whose normals have negative inner product with c: the ray t·c is feasible
        for _ in 0..r.random_range(1..10) {
            let mut a = gaussian_unit(&mut r, n);
            let dc: f64 = a.iter().zip(&c).map(|(x, y)| x * y).sum();
            if dc > 0.0 {
                a.iter_mut().zip(&c).for_each(|(x, y)| *x -= 2.0 * dc * y);
            }
            rows.push(&a, 1.0);
        }
        for (b, st, _) in solve_all(&rows, &c) {
            assert_eq!(st, LpStatus::Unbounded, "case {case} backend {b:?}");
        }
    }
}

#[test]
fn degenerate_lp_terminates() {
    // many rows through the optimal vertex (a highly degenerate pyramid apex)
    let n = 3;
    let mut rows = DenseRows::new(n);
    for k in 0..40 {
        let t = k as f64 * 0.157;
        rows.push(&[t.cos(), t.sin(), 1.0], 1.0);
    }
    rows.push(&[0.0, 0.0, -1.0], 1.0);
    for (b, st, v) in solve_all(&rows, &[0.0, 0.0, 1.0]) {
        assert_eq!(st, LpStatus::Optimal, "{b:?}");
        assert!((v - 1.0).abs() < 1e-6, "{b:?} {v}");
    }
}

/// A 4-variable, 128-row LP from the minimisation of a Fourier–Motzkin step of the 4-D
/// chain of integrators (`stmpc scale dimension`): nearly parallel facet pairs (normals
/// 4·10⁻⁵ apart). The simplex once returned a certified "optimum" 0.49 below the true
/// maximum, which made a genuine facet look redundant. Every backend must agree.
#[test]
fn degenerate_sliver_lp_agrees_across_backends() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/degenerate_sliver_lp.json"
    ))
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let c: Vec<f64> = serde_json::from_value(v["c"].clone()).unwrap();
    let a: Vec<Vec<f64>> = serde_json::from_value(v["A"].clone()).unwrap();
    let b: Vec<f64> = serde_json::from_value(v["b"].clone()).unwrap();
    let mut rows = DenseRows::new(c.len());
    for (r, bi) in a.iter().zip(&b) {
        rows.push(r, *bi);
    }
    let all = solve_all(&rows, &c);
    for (be, st, val) in &all {
        assert_eq!(*st, LpStatus::Optimal, "{be:?}");
        assert!((val - all[1].2).abs() < 1e-7, "{all:?}");
    }
}

/// A backend that always breaks down, for the chain tests.
struct Broken(&'static str);

impl LpSolver for Broken {
    fn name(&self) -> &'static str {
        self.0
    }
    fn maximize<S: RowSource + ?Sized>(
        &self,
        _rows: &S,
        _c: &[f64],
        _tol: &Tolerance,
    ) -> stmpc_geometry::Result<LpSolution> {
        Err(GeometryError::Solver {
            backend: self.0,
            reason: "broken on purpose".into(),
        })
    }
}

fn unit_square() -> DenseRows {
    let mut rows = DenseRows::new(2);
    for (a, b) in [
        ([1.0, 0.0], 1.0),
        ([0.0, 1.0], 1.0),
        ([-1.0, 0.0], 1.0),
        ([0.0, -1.0], 1.0),
    ] {
        rows.push(&a, b);
    }
    rows
}

/// The chain hands the LP to the next solver when one breaks down, and the answer is the
/// next solver's, for every status.
#[test]
fn chain_falls_back_when_a_solver_breaks_down() {
    let tol = Tolerance::DEFAULT;
    let rows = unit_square();
    let chain = Fallback(Broken("first"), DenseSimplex);
    assert_eq!(chain.name(), "first");
    let s = maximize_with(&chain, &rows, &[1.0, 2.0], &tol).unwrap();
    assert_eq!(
        s,
        maximize_with(&DenseSimplex, &rows, &[1.0, 2.0], &tol).unwrap()
    );
    assert_eq!(s.status, LpStatus::Optimal);
    assert!((s.value - 3.0).abs() < 1e-12);
    // three deep: two broken solvers, then microlp
    let deep = Fallback(Broken("a"), Fallback(Broken("b"), Microlp));
    let s = maximize_with(&deep, &rows, &[1.0, 0.0], &tol).unwrap();
    assert!((s.value - 1.0).abs() < 1e-9);
    // an infeasible verdict is an answer, not a breakdown: the second solver confirms it,
    // and one that breaks down leaves it as it was
    let mut empty = DenseRows::new(1);
    empty.push(&[1.0], -1.0);
    empty.push(&[-1.0], -1.0);
    let s = maximize_with(
        &Fallback(DenseSimplex, Broken("never")),
        &empty,
        &[1.0],
        &tol,
    );
    assert_eq!(s.unwrap().status, LpStatus::Infeasible);
    // input errors are not breakdowns either
    let e = maximize_with(&Fallback(Broken("x"), DenseSimplex), &rows, &[1.0], &tol);
    assert!(
        matches!(e, Err(GeometryError::DimensionMismatch { .. })),
        "{e:?}"
    );
}

/// A solver that calls every LP infeasible (a wrong verdict, as the dense simplex's
/// phase 1 gave on a 1,948-row Fourier–Motzkin polytope of `random4_m2`).
struct SaysInfeasible;

impl LpSolver for SaysInfeasible {
    fn name(&self) -> &'static str {
        "says-infeasible"
    }

    fn maximize<S: RowSource + ?Sized>(
        &self,
        _rows: &S,
        _c: &[f64],
        _tol: &Tolerance,
    ) -> stmpc_geometry::Result<LpSolution> {
        Ok(LpSolution {
            status: LpStatus::Infeasible,
            x: Vec::new(),
            value: f64::NEG_INFINITY,
        })
    }
}

/// An infeasible verdict of the first solver is checked by the second: a point the
/// second finds overrules it, and a genuinely empty LP stays infeasible.
#[test]
fn an_infeasible_verdict_is_confirmed_by_the_next_solver() {
    let tol = Tolerance::DEFAULT;
    let chain = Fallback(SaysInfeasible, DenseSimplex);
    let s = maximize_with(&chain, &unit_square(), &[1.0, 2.0], &tol).unwrap();
    assert_eq!(s.status, LpStatus::Optimal);
    assert!((s.value - 3.0).abs() < 1e-12);
    let mut empty = DenseRows::new(1);
    empty.push(&[1.0], -1.0);
    empty.push(&[-1.0], -1.0);
    let s = maximize_with(&Fallback(SaysInfeasible, Microlp), &empty, &[1.0], &tol).unwrap();
    assert_eq!(s.status, LpStatus::Infeasible);
}

/// A chain whose solvers all break down returns one typed error that names every solver
/// tried, in order, with its reason.
#[test]
fn all_failing_chain_names_every_solver_tried() {
    let chain = Fallback(Broken("first"), Fallback(Broken("second"), Broken("third")));
    let e = maximize_with(&chain, &unit_square(), &[1.0, 0.0], &Tolerance::DEFAULT).unwrap_err();
    let GeometryError::LpSolversFailed { attempts } = &e else {
        panic!("{e:?}");
    };
    let names: Vec<&str> = attempts.iter().map(|a| a.solver).collect();
    assert_eq!(names, ["first", "second", "third"]);
    assert!(attempts.iter().all(|a| a.reason == "broken on purpose"));
    assert_eq!(
        e.to_string(),
        "every LP solver failed: first (broken on purpose); second (broken on purpose); \
         third (broken on purpose)"
    );
}

/// The selector maps to the solvers: `LpBackend::Simplex` is the certified chain, and
/// each backend's answer is its solver's.
#[test]
fn backends_are_their_solvers() {
    let tol = Tolerance::DEFAULT;
    let rows = unit_square();
    let c = [0.3, -0.7];
    let by = |b| maximize(&rows, &c, b, &tol).unwrap();
    assert_eq!(
        by(LpBackend::Simplex),
        maximize_with(&CERTIFIED_SIMPLEX, &rows, &c, &tol).unwrap()
    );
    assert_eq!(
        by(LpBackend::Clarabel),
        maximize_with(&Clarabel, &rows, &c, &tol).unwrap()
    );
    assert_eq!(
        by(LpBackend::Microlp),
        maximize_with(&Microlp, &rows, &c, &tol).unwrap()
    );
    assert_eq!(LpBackend::Simplex.name(), "simplex");
    let n = Numerics::default();
    assert_eq!(n.maximize(&rows, &c).unwrap(), by(LpBackend::Simplex));
}
