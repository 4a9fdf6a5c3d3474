//! Draws `family.svg` (with its PNG) for `stmpc family`: the family's sets, shadows onto
//! the first two states.

use crate::output::plot;
use anyhow::Result;
use std::path::Path;
use stmpc_geometry::{HPolytope, Tolerance};

/// The 2-D shadow (first two coordinates) of a set, as a vertex list.
fn shadow(p: &HPolytope) -> Vec<[f64; 2]> {
    let tol = Tolerance::DEFAULT;
    let poly = if p.dim() == 2 {
        stmpc_geometry::planar::polygon_of(p, &tol).map(|(q, _)| q)
    } else {
        stmpc_geometry::ops::projection::project_shadow_2d(p, [0, 1], &tol)
    };
    poly.map(|q| q.vertices().to_vec()).unwrap_or_default()
}

/// Plots the family (shadows onto the first two states, at most 15 sets); the axes are
/// named by `labels`.
pub fn plot_family(
    path: &Path,
    title: &str,
    labels: (&str, &str),
    sets: &[HPolytope],
) -> Result<()> {
    let n = sets.len().saturating_sub(1);
    let step = (n / 14).max(1);
    let mut polys: Vec<Vec<[f64; 2]>> = (0..=n)
        .filter(|l| l % step == 0 || *l == n)
        .map(|l| shadow(&sets[l]))
        .collect();
    polys.reverse();
    plot::sets_and_paths(path, title, labels, &polys, &[], &[])
}
