//! Generators and independent references shared by the geometry tests.
#![allow(dead_code, clippy::unwrap_used, clippy::needless_range_loop)]

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_geometry::lp::{maximize, LpBackend, LpStatus, RowSource};
use stmpc_geometry::{HPolytope, Tolerance};

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

pub fn gaussian_unit(rng: &mut StdRng, n: usize) -> Vec<f64> {
    loop {
        let v: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect();
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 0.1 && norm <= 1.0 {
            return v.iter().map(|x| x / norm).collect();
        }
    }
}

/// A random bounded full-dimensional polytope: `m` random facets at distance 0.5–1.5
/// from a random centre, inside the box `|x − c| ≤ 2`.
pub fn random_polytope(rng: &mut StdRng, n: usize, m: usize) -> HPolytope {
    let c: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect();
    let mut a = Vec::new();
    let mut b = Vec::new();
    for _ in 0..m {
        let r = gaussian_unit(rng, n);
        let off = 0.5 + rng.random::<f64>();
        b.push(off + r.iter().zip(&c).map(|(x, y)| x * y).sum::<f64>());
        a.push(r);
    }
    for j in 0..n {
        for s in [1.0, -1.0] {
            let mut r = vec![0.0; n];
            r[j] = s;
            b.push(2.0 + s * c[j]);
            a.push(r);
        }
    }
    HPolytope::from_halfspaces(&a, &b).unwrap()
}

/// Uniform samples in the box `[lo − pad, hi + pad]`.
pub fn samples(rng: &mut StdRng, lo: &[f64], hi: &[f64], pad: f64, k: usize) -> Vec<Vec<f64>> {
    (0..k)
        .map(|_| {
            lo.iter()
                .zip(hi)
                .map(|(l, h)| l - pad + rng.random::<f64>() * (h - l + 2.0 * pad))
                .collect()
        })
        .collect()
}

/// `h_P(d)` by microlp, a simplex implementation independent of the crate's own.
pub fn h_reference<S: RowSource>(p: &S, d: &[f64]) -> f64 {
    let s = maximize(p, d, LpBackend::Microlp, &Tolerance::DEFAULT).unwrap();
    assert_eq!(s.status, LpStatus::Optimal);
    s.value
}

/// Mutual containment within `eps`, by support values of each side's rows (reference LP).
pub fn same_set(p: &HPolytope, q: &HPolytope, eps: f64) -> Result<(), String> {
    for (x, y, name) in [(p, q, "P ⊄ Q"), (q, p, "Q ⊄ P")] {
        for (a, b) in y.halfspaces() {
            let h = h_reference(x, a);
            if h > b + eps {
                return Err(format!("{name}: h = {h} > b = {b} by {}", h - b));
            }
        }
    }
    Ok(())
}

/// All vertices by brute force over `n`-subsets of rows (independent reference).
pub fn brute_force_vertices(p: &HPolytope, eps: f64) -> Vec<Vec<f64>> {
    let n = p.dim();
    let m = p.n_rows();
    let mut out: Vec<Vec<f64>> = Vec::new();
    let mut idx: Vec<usize> = (0..n).collect();
    loop {
        let a: Vec<Vec<f64>> = idx.iter().map(|&i| p.row(i).to_vec()).collect();
        let b: Vec<f64> = idx.iter().map(|&i| p.b()[i]).collect();
        if let Some(x) = solve(a, b) {
            if p.max_violation(&x) <= eps && !out.iter().any(|v| dist(v, &x) <= 1e-6) {
                out.push(x);
            }
        }
        let mut i = n;
        while i > 0 && idx[i - 1] == m - n + i - 1 {
            i -= 1;
        }
        if i == 0 {
            return out;
        }
        idx[i - 1] += 1;
        for j in i..n {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

pub fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Gaussian elimination with partial pivoting; `None` when singular.
pub fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-10 {
            return None;
        }
        a.swap(p, c);
        b.swap(p, c);
        for r in 0..n {
            if r != c {
                let f = a[r][c] / a[c][c];
                for k in 0..n {
                    a[r][k] -= f * a[c][k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    Some((0..n).map(|i| b[i] / a[i][i]).collect())
}
