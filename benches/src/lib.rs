//! Fixtures shared by the criterion benches and the `stmpc scale` studies.

#![allow(clippy::unwrap_used)]

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stmpc_geometry::Tolerance;
use stmpc_geometry::{HPolytope, Zonotope};

/// `m` half-spaces tangent to the unit sphere in `ℝⁿ` (every one is a facet), drawn from
/// the RNG seed `rng_seed`.
pub fn tangent_halfspaces(n: usize, m: usize, rng_seed: u64) -> HPolytope {
    let mut r = StdRng::seed_from_u64(rng_seed);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| loop {
            let v: Vec<f64> = (0..n).map(|_| r.random::<f64>() * 2.0 - 1.0).collect();
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 0.1 && norm <= 1.0 {
                break v.iter().map(|x| x / norm).collect();
            }
        })
        .collect();
    HPolytope::from_halfspaces(&rows, &vec![1.0; m]).unwrap()
}

/// A polygon with `m` facets (regular, radii slightly perturbed from the RNG seed
/// `rng_seed`).
pub fn polygon(m: usize, rng_seed: u64) -> HPolytope {
    let mut r = StdRng::seed_from_u64(rng_seed);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
            vec![t.cos(), t.sin()]
        })
        .collect();
    let b: Vec<f64> = (0..m).map(|_| 10.0 + 0.001 * r.random::<f64>()).collect();
    HPolytope::from_halfspaces(&rows, &b).unwrap()
}

/// The thesis's vehicle 1 (section 4.4): `A`, `B` (T_s = 0.1), `K⁰`, `|u| ≤ (20, 15)`,
/// `|dᵢ| ≤ 0.07`.
pub struct Vehicle1 {
    /// `A` row-major.
    pub a: [[f64; 4]; 4],
    /// `B` row-major.
    pub b: [[f64; 2]; 4],
    /// `K⁰`.
    pub k: [[f64; 4]; 2],
    /// Input bounds.
    pub u_max: [f64; 2],
    /// Disturbance bound (per coordinate).
    pub d_max: f64,
}

/// The thesis's vehicle 1.
pub fn vehicle1() -> Vehicle1 {
    Vehicle1 {
        a: [
            [1.0, 0.0, 0.1, 0.0],
            [0.0, 1.0, 0.0, 0.1],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
        b: [[0.005, 0.0], [0.0, 0.005], [0.1, 0.0], [0.0, 0.1]],
        k: [[-27.3037, 0.0, -7.6377, 0.0], [0.0, -27.3037, 0.0, -7.6377]],
        u_max: [20.0, 15.0],
        d_max: 0.07,
    }
}

/// `(1 − α)⁻¹ ⊕_{i<s} A_Kⁱ D` for vehicle 1 (the mRPI outer approximation, as a
/// zonotope), with `s` terms and `α = 0.1`.
pub fn vehicle1_terminal_zonotope(s: usize) -> Zonotope {
    let v = vehicle1();
    let ak: [[f64; 4]; 4] = std::array::from_fn(|i| {
        std::array::from_fn(|j| v.a[i][j] + (0..2).map(|l| v.b[i][l] * v.k[l][j]).sum::<f64>())
    });
    let mut gens = Vec::new();
    let mut pow = [[0.0; 4]; 4];
    for (i, row) in pow.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..s {
        gens.extend((0..4).map(|j| {
            (0..4)
                .map(|i| pow[i][j] * v.d_max / 0.9)
                .collect::<Vec<f64>>()
        }));
        let next: [[f64; 4]; 4] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..4).map(|l| ak[i][l] * pow[l][j]).sum())
        });
        pow = next;
    }
    Zonotope::new(&[0.0; 4], &gens).unwrap()
}

/// The lifted one-step set of vehicle 1 in `(x, u) ∈ ℝ⁶`:
/// `{(x, u) : A x + B u ∈ T ⊖ D, |u| ≤ ū, |p| ≤ 50, |v| ≤ 20}` with `T` the terminal
/// zonotope of [`vehicle1_terminal_zonotope`].
pub fn vehicle1_lifted(s: usize) -> HPolytope {
    let v = vehicle1();
    let t = vehicle1_terminal_zonotope(s)
        .to_hpolytope(&Tolerance::DEFAULT)
        .unwrap();
    let d = stmpc_geometry::AxisBox::symmetric(&[v.d_max; 4]).unwrap();
    let tt = t.pontryagin_difference(&d).unwrap();
    let mut rows = Vec::new();
    let mut b = Vec::new();
    for (h, g) in tt.halfspaces() {
        let mut r: Vec<f64> = (0..4)
            .map(|j| (0..4).map(|i| h[i] * v.a[i][j]).sum())
            .collect();
        r.extend((0..2).map(|l| (0..4).map(|i| h[i] * v.b[i][l]).sum::<f64>()));
        rows.push(r);
        b.push(g);
    }
    let bounds = [50.0, 50.0, 20.0, 20.0, v.u_max[0], v.u_max[1]];
    for (j, &m) in bounds.iter().enumerate() {
        for s in [1.0, -1.0] {
            let mut r = vec![0.0; 6];
            r[j] = s;
            rows.push(r);
            b.push(m);
        }
    }
    HPolytope::from_halfspaces(&rows, &b).unwrap()
}

/// Engine fixtures: the thesis's two systems and their designs.
pub mod thesis {
    use faer::Mat;
    use stmpc_engine::controller::Controller;
    use stmpc_engine::design::{Design, Prepared};
    use stmpc_engine::family::{Family, FamilySettings};
    use stmpc_engine::LtiSystem;
    use stmpc_geometry::{Ball, HPolytope, LinearMap, MinkowskiSum};

    /// The grid generator with `|d| ≤ scale·(0.5, 0.6)`.
    pub fn grid_system(scale: f64) -> LtiSystem {
        stmpc_engine::thesis::grid_generator(scale).unwrap()
    }

    /// The thesis's vehicle 1.
    pub fn vehicle_system() -> LtiSystem {
        stmpc_engine::thesis::double_integrator([20.0, 15.0], 0.07).unwrap()
    }

    pub use stmpc_engine::thesis::vehicle_q;

    /// The design up to `T⁰` (LQR with `R = I`, the mRPI outer approximation, and the
    /// design's checks: [`stmpc_engine::design::Design::prepare`]).
    pub fn prepared(sys: &LtiSystem, q: &Mat<f64>) -> Prepared {
        Design::new(sys.clone())
            .lqr(q.clone(), Mat::identity(sys.m(), sys.m()))
            .prepare()
            .unwrap()
    }

    /// Settings growing the vehicle family until `Tᴺ ⊇ B_δ ⊕ T⁰` (eq. (60)), so that every
    /// waypoint step of length at most `δ` starts inside the family.
    pub fn waypoint_step_settings(t0: &HPolytope, delta: f64) -> FamilySettings {
        let embed = faer::mat![[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]];
        let ball = LinearMap::new(embed, Ball::new(&[0.0, 0.0], delta).unwrap()).unwrap();
        let w = MinkowskiSum::new(ball, t0.clone()).unwrap();
        FamilySettings {
            max_sets: 500,
            contains_sets: vec![std::sync::Arc::new(w)],
            ..Default::default()
        }
    }

    /// The design's controller with these family settings.
    pub fn controller(p: &Prepared, s: &FamilySettings) -> Controller {
        p.with_family(s.clone()).build().unwrap().controller
    }

    /// The family with settings.
    pub fn family(p: &Prepared, s: &FamilySettings) -> Family {
        p.with_family(s.clone()).compute_family().unwrap()
    }
}

/// A constrained zonotope in `ℝⁿ` with `n_g` generators: a random zonotope with
/// `n_g − cuts` generators (entries uniform in `[−1, 1]`) cut by `cuts` random half-spaces
/// through points inside it (one slack generator and one constraint each).
pub fn random_constrained_zonotope(
    n: usize,
    n_g: usize,
    cuts: usize,
    rng_seed: u64,
) -> stmpc_geometry::ConstrainedZonotope {
    use stmpc_geometry::{ConstrainedZonotope, Support};
    let mut r = StdRng::seed_from_u64(rng_seed);
    let gens: Vec<Vec<f64>> = (0..n_g - cuts)
        .map(|_| (0..n).map(|_| r.random::<f64>() * 2.0 - 1.0).collect())
        .collect();
    let z = Zonotope::new(&vec![0.0; n], &gens).expect("finite generators");
    let mut a = Vec::new();
    let mut b = Vec::new();
    for _ in 0..cuts {
        let d: Vec<f64> = (0..n).map(|_| r.random::<f64>() * 2.0 - 1.0).collect();
        let h = z.support_value(&d).expect("dimension");
        b.push((0.3 + 0.5 * r.random::<f64>()) * h);
        a.push(d);
    }
    let cut = HPolytope::from_halfspaces(&a, &b).expect("finite rows");
    ConstrainedZonotope::from_zonotope(&z)
        .intersection_hpolytope(&cut)
        .expect("dimension")
}
