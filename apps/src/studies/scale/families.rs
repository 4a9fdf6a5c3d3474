//! `stmpc scale families`: the grid generator's family for `N ∈ {50, 100, 219, 500, 1000,
//! 2000}` (or until it stops growing): time per set, cumulative time, facets, bytes per
//! set.

use super::{csv, grid_system, median, MinMax};
use crate::output::plot::{self, Series};
use anyhow::Result;
use faer::Mat;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use stmpc_engine::certify::{certify_with, Method};
use stmpc_engine::design::{Design, Prepared};
use stmpc_engine::family::{FamilyProgress, FamilySettings};
use stmpc_engine::LtiSystem;

/// The grid generator's design up to `T⁰` (LQR with `Q = I`, `R = I`; the design's
/// checks hold), from which every family of the study is computed.
fn grid_prepared(sys: &LtiSystem) -> Result<Prepared> {
    Design::new(sys.clone())
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .prepare()
        .map_err(crate::studies::design::design_error)
}

/// One row of the families study.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyPoint {
    /// Requested `N`.
    pub n_target: usize,
    /// `N` reached.
    pub n: usize,
    /// Median time of the family over `reps` repetitions, ms.
    pub median_ms: f64,
    /// Min and max over the repetitions, ms.
    pub range_ms: MinMax,
    /// Total facets over the family.
    pub facets: usize,
    /// Bytes of the H-representations (8·rows·(n+1)).
    pub bytes: usize,
    /// With `--certify`: the certificate of the last repetition's family (the fast
    /// path under the verifier's policy, as `stmpc certify`), and its time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<FamilyCertificate>,
}

/// What `--certify` adds to a row of the families study.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyCertificate {
    /// All checks passed.
    pub certified: bool,
    /// Wall time of the certificate, ms.
    pub ms: f64,
    /// `ms` over the median family time.
    pub ratio: f64,
}

/// `families`; with `certify`, every family (the last repetition's) is also certified
/// ([`FamilyPoint::certificate`], two more CSV columns).
pub fn families(out: &Path, x_scale: f64, reps: usize, certify: bool) -> Result<Vec<FamilyPoint>> {
    let sys = grid_system(x_scale)?;
    let prepared = grid_prepared(&sys)?;
    let tol = stmpc_engine::certify::verifier_tolerance(None)?;
    let mut points = Vec::new();
    let mut per_set: Vec<Vec<String>> = Vec::new();
    for &n_target in &[50usize, 100, 219, 500, 1000, 2000] {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..reps.max(1) {
            let mut stamps = Vec::new();
            let start = Instant::now();
            let fam = prepared
                .with_family(FamilySettings {
                    max_sets: n_target,
                    ..Default::default()
                })
                .compute_family_with(&mut |p: &FamilyProgress<'_>| {
                    stamps.push((p.index, p.facets, start.elapsed().as_secs_f64()));
                    true
                })
                .map_err(crate::studies::design::design_error)?;
            times.push(1e3 * start.elapsed().as_secs_f64());
            last = Some((fam, stamps));
        }
        let Some((fam, stamps)) = last else { continue };
        if n_target == 2000 || fam.n() < n_target {
            let mut prev = 0.0;
            for (l, facets, t) in &stamps {
                per_set.push(vec![
                    l.to_string(),
                    facets.to_string(),
                    format!("{:.3}", 1e6 * (t - prev)),
                    format!("{:.4}", 1e3 * t),
                    (8 * facets * 3).to_string(),
                ]);
                prev = *t;
            }
        }
        let facets: usize = fam.sets.iter().map(|s| s.n_rows()).sum();
        let range = MinMax::of(&times);
        let median_ms = median(&mut times);
        let certificate = if certify {
            let start = Instant::now();
            let c = certify_with(
                &sys,
                &fam,
                &prepared.gain,
                &[0.0; 2],
                &[0.0],
                &tol,
                Method::Fast,
            )?;
            let ms = 1e3 * start.elapsed().as_secs_f64();
            Some(FamilyCertificate {
                certified: c.certified,
                ms,
                ratio: ms / median_ms,
            })
        } else {
            None
        };
        points.push(FamilyPoint {
            n_target,
            n: fam.n(),
            median_ms,
            range_ms: range,
            facets,
            bytes: 8 * facets * 3,
            certificate,
        });
        if fam.n() < n_target {
            break; // the family stopped growing
        }
    }
    let header = if certify {
        "n_target,n,median_ms,min_ms,max_ms,total_facets,bytes,certified,certify_ms"
    } else {
        "n_target,n,median_ms,min_ms,max_ms,total_facets,bytes"
    };
    csv(
        &out.join("families.csv"),
        header,
        &points
            .iter()
            .map(|p| {
                let mut row = vec![
                    p.n_target.to_string(),
                    p.n.to_string(),
                    format!("{:.3}", p.median_ms),
                    format!("{:.3}", p.range_ms.min),
                    format!("{:.3}", p.range_ms.max),
                    p.facets.to_string(),
                    p.bytes.to_string(),
                ];
                if let Some(c) = &p.certificate {
                    row.push(c.certified.to_string());
                    row.push(format!("{:.3}", c.ms));
                }
                row
            })
            .collect::<Vec<_>>(),
    )?;
    csv(
        &out.join("families_per_set.csv"),
        "l,facets,time_us,cumulative_ms,bytes",
        &per_set,
    )?;
    let cum: Vec<(f64, f64)> = per_set
        .iter()
        .filter_map(|r| Some((r[0].parse().ok()?, r[3].parse().ok()?)))
        .collect();
    let fac: Vec<(f64, f64)> = per_set
        .iter()
        .filter_map(|r| Some((r[0].parse().ok()?, r[1].parse().ok()?)))
        .collect();
    plot::panels(
        &out.join("families.svg"),
        "set index l",
        &[
            (
                format!("grid family, X × {x_scale}: cumulative time"),
                "cumulative time [ms]".into(),
                vec![Series::new("cumulative", cum)],
            ),
            (
                "facets of Tˡ".into(),
                "facets [count]".into(),
                vec![Series::new("facets", fac)],
            ),
        ],
    )?;
    Ok(points)
}
