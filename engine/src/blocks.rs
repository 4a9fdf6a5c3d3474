//! Splitting a system into independent coordinate blocks (the product path).
//!
//! A system splits when the graph on state and input coordinates, with an edge for every
//! non-zero of `A` and `B` and a clique for every row of `X`, `U`, `T⁰` and every
//! generator (or row) of `D`, has several connected components. Each component is then
//! an independent subsystem, every set is the Cartesian product of its restrictions, and
//! `Pre` of a product is the product of the blocks' `Pre`s. The thesis's double integrator
//! splits into its `x` and `y` axes.

use crate::disturbance::Disturbance;
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use faer::Mat;
use stmpc_geometry::{AxisBox, HPolytope, Zonotope};

/// The coordinate blocks of a split system.
#[derive(Debug, Clone, PartialEq)]
pub struct Blocks {
    /// For each block: its state coordinates and its input coordinates (ascending).
    pub groups: Vec<(Vec<usize>, Vec<usize>)>,
    n: usize,
}

struct Dsu(Vec<usize>);

impl Dsu {
    fn find(&mut self, i: usize) -> usize {
        let mut r = i;
        while self.0[r] != r {
            r = self.0[r];
        }
        self.0[i] = r;
        r
    }
    fn union(&mut self, a: usize, b: usize) {
        let (x, y) = (self.find(a), self.find(b));
        self.0[x] = y;
    }
    fn clique(&mut self, nodes: impl Iterator<Item = usize>) {
        let v: Vec<usize> = nodes.collect();
        for w in v.windows(2) {
            self.union(w[0], w[1]);
        }
    }
}

fn nz(v: &[f64]) -> impl Iterator<Item = usize> + '_ {
    v.iter()
        .enumerate()
        .filter(|(_, x)| **x != 0.0)
        .map(|(i, _)| i)
}

/// The blocks of `sys` (and `T⁰`, if given); `None` if some block has no state.
pub fn split_blocks(sys: &LtiSystem, t0: Option<&HPolytope>) -> Option<Blocks> {
    let (n, m) = (sys.n(), sys.m());
    let mut d = Dsu((0..n + m).collect());
    for i in 0..n {
        for j in 0..n {
            if sys.a()[(i, j)] != 0.0 {
                d.union(i, j);
            }
        }
        for k in 0..m {
            if sys.b()[(i, k)] != 0.0 {
                d.union(i, n + k);
            }
        }
    }
    for (a, _) in sys.x_set().halfspaces() {
        d.clique(nz(a));
    }
    for (a, _) in sys.u_set().halfspaces() {
        d.clique(nz(a).map(|k| n + k));
    }
    if let Some(t) = t0 {
        for (a, _) in t.halfspaces() {
            d.clique(nz(a));
        }
    }
    match sys.disturbance() {
        Disturbance::Box(_) => {}
        Disturbance::Zonotope(z) => z.generators().iter().for_each(|g| d.clique(nz(g))),
        Disturbance::Polytope(p) => p.halfspaces().for_each(|(a, _)| d.clique(nz(a))),
    }
    let mut roots: Vec<usize> = Vec::new();
    let mut groups: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    for node in 0..n + m {
        let r = d.find(node);
        let g = match roots.iter().position(|x| *x == r) {
            Some(g) => g,
            None => {
                roots.push(r);
                groups.push((Vec::new(), Vec::new()));
                groups.len() - 1
            }
        };
        if node < n {
            groups[g].0.push(node);
        } else {
            groups[g].1.push(node - n);
        }
    }
    if groups.iter().any(|(s, u)| s.is_empty() || u.is_empty()) {
        return None;
    }
    Some(Blocks { groups, n })
}

impl Blocks {
    /// Number of blocks.
    pub fn len(&self) -> usize {
        self.groups.len()
    }

    /// `true` if there are no blocks (never for a constructed value).
    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// The rows of `p` supported on the coordinates `idx`, in those coordinates.
    fn restrict_rows(p: &HPolytope, idx: &[usize]) -> Result<HPolytope> {
        let mut rows = Vec::new();
        let mut b = Vec::new();
        for (a, bi) in p.halfspaces() {
            if nz(a).all(|j| idx.contains(&j)) && nz(a).next().is_some() {
                rows.push(idx.iter().map(|&j| a[j]).collect::<Vec<_>>());
                b.push(bi);
            }
        }
        Ok(HPolytope::from_halfspaces(&rows, &b)?)
    }

    /// The restriction of a product set to block `k`.
    pub fn restrict(&self, p: &HPolytope, k: usize) -> Result<HPolytope> {
        Self::restrict_rows(p, &self.groups[k].0)
    }

    /// The subsystem of block `k`.
    pub fn subsystem(&self, sys: &LtiSystem, k: usize) -> Result<LtiSystem> {
        let (s, u) = &self.groups[k];
        let a = Mat::from_fn(s.len(), s.len(), |i, j| sys.a()[(s[i], s[j])]);
        let b = Mat::from_fn(s.len(), u.len(), |i, j| sys.b()[(s[i], u[j])]);
        let x = Self::restrict_rows(sys.x_set(), s)?;
        let uu = Self::restrict_rows(sys.u_set(), u)?;
        let d = match sys.disturbance() {
            Disturbance::Box(bx) => Disturbance::Box(AxisBox::new(
                &s.iter().map(|&i| bx.lo()[i]).collect::<Vec<_>>(),
                &s.iter().map(|&i| bx.hi()[i]).collect::<Vec<_>>(),
            )?),
            Disturbance::Zonotope(z) => {
                let gens: Vec<Vec<f64>> = z
                    .generators()
                    .iter()
                    .filter(|g| nz(g).all(|j| s.contains(&j)))
                    .map(|g| s.iter().map(|&i| g[i]).collect())
                    .collect();
                Disturbance::Zonotope(Zonotope::new(
                    &s.iter().map(|&i| z.center()[i]).collect::<Vec<_>>(),
                    &gens,
                )?)
            }
            Disturbance::Polytope(p) => Disturbance::Polytope(Self::restrict_rows(p, s)?),
        };
        LtiSystem::new(a, b, x, uu, d)
    }

    /// The Cartesian product of per-block sets, in the original coordinate order.
    pub fn combine(&self, parts: &[HPolytope]) -> Result<HPolytope> {
        if parts.len() != self.groups.len() {
            return Err(EngineError::Shape {
                what: "block parts",
                expected_rows: self.groups.len(),
                expected_cols: 1,
                rows: parts.len(),
                cols: 1,
            });
        }
        let mut rows = Vec::new();
        let mut b = Vec::new();
        for ((s, _), p) in self.groups.iter().zip(parts) {
            for (a, bi) in p.halfspaces() {
                let mut r = vec![0.0; self.n];
                for (j, &c) in s.iter().enumerate() {
                    r[c] = a[j];
                }
                rows.push(r);
                b.push(bi);
            }
        }
        Ok(HPolytope::from_halfspaces(&rows, &b)?)
    }

    /// Checks that a set is the product of its restrictions (its rows never couple blocks).
    pub fn is_product(&self, p: &HPolytope) -> bool {
        p.halfspaces().all(|(a, _)| {
            self.groups
                .iter()
                .any(|(s, _)| nz(a).all(|j| s.contains(&j)))
        })
    }

    /// Dimension of each block's state.
    pub fn state_dims(&self) -> Vec<usize> {
        self.groups.iter().map(|(s, _)| s.len()).collect()
    }
}
