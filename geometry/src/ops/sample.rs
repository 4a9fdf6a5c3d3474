//! Seeded uniform sampling of a bounded, full-dimensional polytope.
//!
//! * [`SampleMethod::Rejection`]: points drawn uniformly in the bounding box, kept when
//!   inside `P`. Exactly uniform and independent; the expected cost is
//!   `vol(box)/vol(P)` draws per point, so skinny or high-dimensional sets exhaust
//!   [`SampleSettings::max_draws`] (an error, not a hang).
//! * [`SampleMethod::HitAndRun`]: the Markov chain of Smith (1984) from the Chebyshev
//!   centre: a direction uniform on the sphere, then a point uniform on the chord of `P`
//!   through the current point. Its stationary law is uniform on `P`; after
//!   [`SampleSettings::burn_in`] steps a point is kept every [`SampleSettings::thin`]
//!   steps (asymptotically uniform, correlated; cost `O(rows · n)` a step whatever the
//!   shape).
//!
//! The same seed gives the same points (with this build's generator, `rand`'s `StdRng`).

use crate::{GeometryError, HPolytope, Result, Tolerance};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

/// How [`sample_uniform`] draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleMethod {
    /// Uniform in the bounding box, kept when inside (exact, independent).
    Rejection,
    /// Hit-and-run from the Chebyshev centre (asymptotically uniform).
    HitAndRun,
}

/// The settings of [`sample_uniform`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSettings {
    /// The method (default [`SampleMethod::Rejection`]).
    pub method: SampleMethod,
    /// The generator's seed (default 0).
    pub seed: u64,
    /// Hit-and-run steps before the first point kept (default `None`: `100 + 10 n²`).
    pub burn_in: Option<usize>,
    /// Hit-and-run steps between points kept (default `None`: `2 n + 1`).
    pub thin: Option<usize>,
    /// The cap on draws (default 10⁷): rejection, the draws from the box; hit-and-run,
    /// the chain's steps (`burn_in + k · thin`, checked before the first step).
    pub max_draws: usize,
    /// The cap on the number of points asked for (default 10⁷).
    pub max_points: usize,
}

impl Default for SampleSettings {
    fn default() -> Self {
        SampleSettings {
            method: SampleMethod::Rejection,
            seed: 0,
            burn_in: None,
            thin: None,
            max_draws: 10_000_000,
            max_points: 10_000_000,
        }
    }
}

/// `k` points of `p`, uniform (see the module docs for each method).
///
/// ```
/// use stmpc_geometry::ops::sample::{sample_uniform, SampleSettings};
/// use stmpc_geometry::{HPolytope, Tolerance};
/// let sq = HPolytope::from_box(&[0.0, 0.0], &[1.0, 2.0]).unwrap();
/// let pts = sample_uniform(&sq, 100, &SampleSettings::default(), &Tolerance::DEFAULT).unwrap();
/// assert_eq!(pts.len(), 100);
/// assert!(pts.iter().all(|x| sq.contains(x)));
/// ```
///
/// # Errors
/// [`GeometryError::TooLarge`] when `k` exceeds [`SampleSettings::max_points`] or the
/// rejection draws exceed [`SampleSettings::max_draws`]; [`GeometryError::EmptySet`],
/// [`GeometryError::Flat`] or [`GeometryError::Unbounded`] for a set with no volume to
/// sample.
pub fn sample_uniform(
    p: &HPolytope,
    k: usize,
    settings: &SampleSettings,
    tol: &Tolerance,
) -> Result<Vec<Vec<f64>>> {
    if k > settings.max_points {
        return Err(GeometryError::TooLarge {
            what: "sample: number of points",
            size: k,
            cap: settings.max_points,
        });
    }
    let centre = crate::ops::chebyshev::interior_point(p, tol)?.center;
    let bbox = crate::ops::bounding_box::bounding_box(p, tol)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(settings.seed);
    match settings.method {
        SampleMethod::Rejection => rejection(p, k, bbox.lo(), bbox.hi(), settings, &mut rng),
        SampleMethod::HitAndRun => {
            let n = p.dim();
            let (burn_in, thin) = chain_lengths(n, settings);
            let steps = thin.saturating_mul(k).saturating_add(burn_in);
            if steps > settings.max_draws {
                return Err(GeometryError::TooLarge {
                    what: "sample: hit-and-run steps (burn_in + k · thin)",
                    size: steps,
                    cap: settings.max_draws,
                });
            }
            Ok(hit_and_run(p, k, centre, (burn_in, thin), &mut rng))
        }
    }
}

fn rejection(
    p: &HPolytope,
    k: usize,
    lo: &[f64],
    hi: &[f64],
    settings: &SampleSettings,
    rng: &mut impl Rng,
) -> Result<Vec<Vec<f64>>> {
    let mut out = Vec::with_capacity(k);
    let mut draws = 0usize;
    while out.len() < k {
        if draws >= settings.max_draws {
            return Err(GeometryError::TooLarge {
                what: "sample: rejection draws (the set fills little of its bounding box; use hit-and-run)",
                size: draws,
                cap: settings.max_draws,
            });
        }
        draws += 1;
        let x: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| l + (h - l) * rng.random::<f64>())
            .collect();
        if p.max_violation(&x) <= 0.0 {
            out.push(x);
        }
    }
    Ok(out)
}

/// The chain's burn-in and thinning, the defaults filled in (`thin ≥ 1`).
fn chain_lengths(n: usize, settings: &SampleSettings) -> (usize, usize) {
    let burn_in = settings.burn_in.unwrap_or(100 + 10 * n * n);
    (burn_in, settings.thin.unwrap_or(2 * n + 1).max(1))
}

fn hit_and_run(
    p: &HPolytope,
    k: usize,
    mut x: Vec<f64>,
    (burn_in, thin): (usize, usize),
    rng: &mut impl Rng,
) -> Vec<Vec<f64>> {
    let n = p.dim();
    let mut slack: Vec<f64> = p
        .halfspaces()
        .map(|(a, b)| (b - crate::dot_product(a, &x)).max(0.0))
        .collect();
    let mut out = Vec::with_capacity(k);
    let mut step = 0usize;
    while out.len() < k {
        let d: Vec<f64> = (0..n).map(|_| rng.sample(StandardNormal)).collect();
        let ad: Vec<f64> = p
            .halfspaces()
            .map(|(a, _)| crate::dot_product(a, &d))
            .collect();
        let (mut t_lo, mut t_hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (s, r) in slack.iter().zip(&ad) {
            if *r > 0.0 {
                t_hi = t_hi.min(s / r);
            } else if *r < 0.0 {
                t_lo = t_lo.max(s / r);
            }
        }
        if t_lo.is_finite() && t_hi.is_finite() && t_lo < t_hi {
            let t = t_lo + (t_hi - t_lo) * rng.random::<f64>();
            x.iter_mut().zip(&d).for_each(|(xi, di)| *xi += t * di);
            slack
                .iter_mut()
                .zip(&ad)
                .for_each(|(s, r)| *s = (*s - t * r).max(0.0));
        }
        step += 1;
        if step > burn_in && (step - burn_in) % thin == 0 {
            out.push(x.clone());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance::DEFAULT;

    /// The fraction of points of the triangle {x, y ≥ 0, x + y ≤ 1} with x + y ≤ ½ is ¼.
    fn quarter(method: SampleMethod) -> f64 {
        let tri =
            HPolytope::from_vertices(&[vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]]).unwrap();
        let s = SampleSettings {
            method,
            seed: 7,
            ..SampleSettings::default()
        };
        let pts = sample_uniform(&tri, 20_000, &s, &TOL).unwrap();
        assert!(pts.iter().all(|x| tri.contains(x)));
        pts.iter().filter(|x| x[0] + x[1] <= 0.5).count() as f64 / pts.len() as f64
    }

    #[test]
    fn both_methods_are_uniform_on_a_triangle() {
        // 20,000 independent draws: standard deviation √(¼·¾/20000) ≈ 0.003
        assert!((quarter(SampleMethod::Rejection) - 0.25).abs() < 0.015);
        assert!((quarter(SampleMethod::HitAndRun) - 0.25).abs() < 0.03);
    }

    #[test]
    fn the_seed_fixes_the_points() {
        let sq = HPolytope::from_box(&[0.0, 0.0], &[1.0, 1.0]).unwrap();
        let s = SampleSettings::default();
        let a = sample_uniform(&sq, 5, &s, &TOL).unwrap();
        assert_eq!(a, sample_uniform(&sq, 5, &s, &TOL).unwrap());
        let other = SampleSettings { seed: 1, ..s };
        assert_ne!(a, sample_uniform(&sq, 5, &other, &TOL).unwrap());
    }

    #[test]
    fn sets_without_volume_and_huge_requests_are_errors() {
        let flat = HPolytope::from_box(&[0.0, 0.0], &[1.0, 0.0]).unwrap();
        let s = SampleSettings::default();
        assert!(sample_uniform(&flat, 3, &s, &TOL).is_err());
        let sq = HPolytope::from_box(&[0.0, 0.0], &[1.0, 1.0]).unwrap();
        assert!(sample_uniform(&sq, usize::MAX, &s, &TOL).is_err());
        let skinny = HPolytope::from_halfspaces(
            &[
                vec![1.0, -1.0],
                vec![-1.0, 1.0],
                vec![1.0, 0.0],
                vec![-1.0, 0.0],
            ],
            &[1e-7, 1e-7, 1.0, 1.0],
        )
        .unwrap();
        let few = SampleSettings {
            max_draws: 1000,
            ..s
        };
        assert!(matches!(
            sample_uniform(&skinny, 10, &few, &TOL),
            Err(GeometryError::TooLarge { .. })
        ));
        let long = SampleSettings {
            method: SampleMethod::HitAndRun,
            burn_in: Some(usize::MAX),
            ..s
        };
        assert!(matches!(
            sample_uniform(&sq, 10, &long, &TOL),
            Err(GeometryError::TooLarge { .. })
        ));
    }
}
