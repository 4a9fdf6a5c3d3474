//! The coupled benchmark systems of `stmpc scale dimension` and the criterion benches,
//! the same as the shipped scenarios `apps/scenarios/{chain3,vehicle4_coupled,generator4,
//! quad6}.toml` (a test in `apps` keeps the two equal), plus random stabilisable systems.
//!
//! None of them splits into independent 2-D blocks, so their families take the n-D
//! paths. Each admits a terminal set (the maximal RPI set of its LQR law with
//! `Q = I`, `R = I`).

use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::{EngineError, LtiSystem};
use stmpc_geometry::{AxisBox, HPolytope};

/// A benchmark system with its suggested family length and facet cap.
#[derive(Debug, Clone)]
pub struct Benchmark {
    /// Short name (the scenario file's stem).
    pub name: &'static str,
    /// The discrete system.
    pub sys: LtiSystem,
    /// Family length of the targets (`N`).
    pub sets: usize,
    /// The facet cap of the run (stops it, keeping every set).
    pub facet_cap: usize,
}

fn rows(r: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(r.len(), r[0].len(), |i, j| r[i][j])
}

fn sym_box(r: &[f64]) -> Result<HPolytope, EngineError> {
    let lo: Vec<f64> = r.iter().map(|v| -v).collect();
    Ok(HPolytope::from_box(&lo, r)?)
}

fn continuous(
    ac: &[&[f64]],
    bc: &[&[f64]],
    x: &[f64],
    u: &[f64],
    d: &[f64],
) -> Result<LtiSystem, EngineError> {
    let dist = Disturbance::Box(AxisBox::new(&d.iter().map(|v| -v).collect::<Vec<_>>(), d)?);
    LtiSystem::from_continuous(&rows(ac), &rows(bc), 0.1, sym_box(x)?, sym_box(u)?, dist)
}

/// The triple integrator (`n = 3`, `m = 1`).
///
/// # Errors
/// None for these constants (the constructors' validation).
pub fn chain3() -> Result<Benchmark, EngineError> {
    let sys = continuous(
        &[&[0.0, 1.0, 0.0], &[0.0, 0.0, 1.0], &[0.0, 0.0, 0.0]],
        &[&[0.0], &[0.0], &[1.0]],
        &[10.0, 5.0, 3.0],
        &[2.0],
        &[0.001, 0.001, 0.005],
    )?;
    Ok(Benchmark {
        name: "chain3",
        sys,
        sets: 50,
        facet_cap: 10_000,
    })
}

/// The planar vehicle with drag and a yaw-rate coupling (`n = 4`, `m = 2`).
///
/// # Errors
/// None for these constants.
pub fn vehicle4_coupled() -> Result<Benchmark, EngineError> {
    let sys = continuous(
        &[
            &[0.0, 0.0, 1.0, 0.0],
            &[0.0, 0.0, 0.0, 1.0],
            &[0.0, 0.0, -0.1, 0.2],
            &[0.0, 0.0, -0.2, -0.1],
        ],
        &[&[0.0, 0.0], &[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0]],
        &[20.0, 20.0, 5.0, 5.0],
        &[2.0, 2.0],
        &[0.005, 0.005, 0.01, 0.01],
    )?;
    Ok(Benchmark {
        name: "vehicle4_coupled",
        sys,
        sets: 30,
        facet_cap: 10_000,
    })
}

/// The single machine with turbine and governor (`n = 4`, `m = 1`).
///
/// # Errors
/// None for these constants.
pub fn generator4() -> Result<Benchmark, EngineError> {
    let sys = continuous(
        &[
            &[0.0, 1.0, 0.0, 0.0],
            &[-1.0, -0.5, 1.0, 0.0],
            &[0.0, 0.0, -2.0, 2.0],
            &[0.0, -100.0, 0.0, -5.0],
        ],
        &[&[0.0], &[0.0], &[0.0], &[5.0]],
        &[1.0, 1.0, 1.5, 1.5],
        &[1.0],
        &[0.001, 0.002, 0.0, 0.0],
    )?;
    Ok(Benchmark {
        name: "generator4",
        sys,
        sets: 30,
        facet_cap: 10_000,
    })
}

/// The coupled 3-D double integrator (`n = 6`, `m = 3`).
///
/// # Errors
/// None for these constants.
pub fn quad6() -> Result<Benchmark, EngineError> {
    let mut ac = [[0.0; 6]; 6];
    for i in 0..3 {
        ac[i][i + 3] = 1.0;
    }
    let c = [[-0.05, 0.1, 0.0], [-0.1, -0.05, 0.0], [0.05, 0.0, -0.05]];
    for i in 0..3 {
        for j in 0..3 {
            ac[3 + i][3 + j] = c[i][j];
        }
    }
    let mut bc = [[0.0; 3]; 6];
    for i in 0..3 {
        bc[3 + i][i] = 1.0;
    }
    let ac: Vec<&[f64]> = ac.iter().map(|r| &r[..]).collect();
    let bc: Vec<&[f64]> = bc.iter().map(|r| &r[..]).collect();
    let sys = continuous(
        &ac,
        &bc,
        &[10.0, 10.0, 10.0, 3.0, 3.0, 3.0],
        &[2.0, 2.0, 2.0],
        &[0.002, 0.002, 0.002, 0.005, 0.005, 0.005],
    )?;
    Ok(Benchmark {
        name: "quad6",
        sys,
        sets: 15,
        facet_cap: 2000,
    })
}

/// The four named systems.
///
/// # Errors
/// None for these constants.
pub fn named() -> Result<Vec<Benchmark>, EngineError> {
    Ok(vec![
        chain3()?,
        vehicle4_coupled()?,
        generator4()?,
        quad6()?,
    ])
}

/// A random stabilisable discrete system `A = I + 0.3 E / √n` (`E` uniform in
/// `[−1, 1]`), `B` uniform in `[−1, 1]`, `X = [−4, 4]ⁿ`, `U = [−1, 1]ᵐ`,
/// `D = [−0.02, 0.02]ⁿ`, drawn from `rng_seed` (the first stabilisable draw).
///
/// # Errors
/// [`EngineError::InvalidCount`] when 100 draws are not stabilisable.
pub fn random(n: usize, m: usize, rng_seed: u64) -> Result<LtiSystem, EngineError> {
    let mut r = StdRng::seed_from_u64(rng_seed);
    for _ in 0..100 {
        let a = Mat::from_fn(n, n, |i, j| {
            f64::from(u8::from(i == j)) + 0.3 * (2.0 * r.random::<f64>() - 1.0) / (n as f64).sqrt()
        });
        let b = Mat::from_fn(n, m, |_, _| 2.0 * r.random::<f64>() - 1.0);
        if stmpc_engine::lqr::check_stabilizable(&a, &b).is_ok() {
            let d = Disturbance::Box(AxisBox::symmetric(&vec![0.02; n])?);
            return LtiSystem::new(a, b, sym_box(&vec![4.0; n])?, sym_box(&vec![1.0; m])?, d);
        }
    }
    Err(EngineError::InvalidCount {
        what: "random benchmark system: no stabilisable draw in 100; n",
        value: n,
        reason: "try another rng_seed",
    })
}
