//! Detour waypoints: where a vehicle at waypoint `r = r(k)` that waits for `r̄ = r(k+1)`
//! may go instead.
//!
//! With `L = ‖r̄ − r‖`, `u = (r̄ − r)/L`, `n` its left normal and `m` = [`LENS_MARGIN`],
//! every detour point `s` lies within `m·δ` of `r`, so the step to it is within the `δ`
//! the class's family was grown for (eq. (60); Proposition 3: a vehicle in `T⁰(r)` lies
//! in the family at `s`). The points:
//!
//! * `r̄` itself, and the shorter steps `r + 2^{−j} L u`, `j = 1…4`;
//! * side-steps half-way, `r + (L/2) u ∓ b n` for `b ∈ {0.3, 0.6, 0.85}·δ` (right of the
//!   path first), at `r`, `r ∓ 0.5δ n`, and a step back, `r − 0.5δ u`;
//! * short moves `r + ε·(cos θ u + sin θ n)` for `ε ∈ {0.1, 0.25}·δ` and the eight
//!   headings `θ = 0, ±π/4, ±π/2, ±3π/4, π`: the way out of a tight spot, where every
//!   longer move's region reaches a neighbour.
//!
//! A point within `m·δ` of `r̄` too (the lens) continues to `r̄`; any other point
//! *returns*: the vehicle goes back to `r` before `r̄`, so that every step of its path
//! stays within `δ`. Points are sorted by the length of the path they leave to `r̄`
//! (`‖r̄ − s‖`, or `‖s − r‖ + L` for a returning one): the most progress first.

/// The lens is shrunk by this factor, so that rounding never puts a point beyond `δ`.
pub const LENS_MARGIN: f64 = 0.98;

/// One detour point (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetourPoint {
    /// The waypoint `s`.
    pub at: [f64; 2],
    /// Whether the vehicle returns to `r` after `s` (`s` is farther than `m·δ` from `r̄`).
    pub returns: bool,
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The detour points of a vehicle at `r` bound for `next`, for a class grown for `delta`
/// (module docs); empty when `r = next` or an input is not finite.
pub fn detour_waypoints(r: [f64; 2], next: [f64; 2], delta: f64) -> Vec<DetourPoint> {
    let l = dist(r, next);
    if !(l.is_finite() && l > 0.0 && delta.is_finite() && delta > 0.0) {
        return Vec::new();
    }
    let u = [(next[0] - r[0]) / l, (next[1] - r[1]) / l];
    let n = [-u[1], u[0]];
    let at = |a: f64, b: f64| [r[0] + a * u[0] + b * n[0], r[1] + a * u[1] + b * n[1]];
    let mut points = vec![next];
    points.extend((1..=4).map(|j| at(l * 0.5f64.powi(j), 0.0)));
    for b in [0.3, 0.6, 0.85] {
        points.push(at(0.5 * l, -b * delta));
        points.push(at(0.5 * l, b * delta));
    }
    points.push(at(0.0, -0.5 * delta));
    points.push(at(0.0, 0.5 * delta));
    points.push(at(-0.5 * delta, 0.0));
    for eps in [0.1 * delta, 0.25 * delta] {
        for h in [0.0, -1.0, 1.0, -2.0, 2.0, -3.0, 3.0, 4.0] {
            let theta = h * std::f64::consts::FRAC_PI_4;
            points.push(at(eps * theta.cos(), eps * theta.sin()));
        }
    }
    let reach = LENS_MARGIN * delta;
    let left = |p: &DetourPoint| {
        if p.returns {
            dist(p.at, r) + l
        } else {
            dist(p.at, next)
        }
    };
    let mut kept: Vec<DetourPoint> = points
        .into_iter()
        .filter(|&s| s != r && dist(s, r) <= reach)
        .map(|s| DetourPoint {
            at: s,
            returns: dist(s, next) > reach,
        })
        .collect();
    kept.sort_by(|a, b| left(a).total_cmp(&left(b)));
    kept.dedup();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_step_of_a_detour_is_within_delta_and_the_most_progress_comes_first() {
        for (r, next, delta) in [
            ([0.0, 0.0], [1.0, 0.0], 1.0),
            ([3.0, -2.0], [3.5, -1.0], 2.0),
            ([0.0, 0.0], [0.1, 0.0], 3.0),
        ] {
            let d = detour_waypoints(r, next, delta);
            assert!(d.len() > 10);
            let left = |p: &DetourPoint| {
                if p.returns {
                    dist(p.at, r) + dist(r, next)
                } else {
                    dist(p.at, next)
                }
            };
            for p in &d {
                assert!(dist(p.at, r) <= LENS_MARGIN * delta);
                assert_eq!(p.returns, dist(p.at, next) > LENS_MARGIN * delta);
            }
            assert!(d.windows(2).all(|w| left(&w[0]) <= left(&w[1])));
        }
        // a step of δ: the step back and the short moves backward return to r
        let d = detour_waypoints([0.0, 0.0], [1.0, 0.0], 1.0);
        assert!(
            d.iter().filter(|p| p.at[0] < 0.0).all(|p| p.returns),
            "{d:?}"
        );
        assert!(d.iter().any(|p| p.at[0] < 0.0));
        // a short step: the step back continues to r̄
        let d = detour_waypoints([0.0, 0.0], [0.2, 0.0], 2.0);
        assert!(d.iter().any(|p| p.at[0] < -0.9 && !p.returns), "{d:?}");
        assert!(detour_waypoints([0.0, 0.0], [0.0, 0.0], 1.0).is_empty());
        assert!(detour_waypoints([0.0, 0.0], [f64::NAN, 0.0], 1.0).is_empty());
    }
}
