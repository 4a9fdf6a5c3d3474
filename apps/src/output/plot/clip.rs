//! Clipping to a box `[x0, x1, y0, y1]`: one segment clip ([`clip_segment`],
//! Liang–Barsky) serves both the legend's question whether a segment meets a corner
//! ([`segment_meets`]) and the inset's polylines ([`clip_polyline`]); polygons are
//! clipped by Sutherland–Hodgman ([`clip_polygon`]).

/// The part of the segment `a`–`b` inside the box `[x0, x1, y0, y1]` (Liang–Barsky),
/// `None` if the segment misses the box; a segment touching the box meets it. An
/// endpoint inside the box is returned exactly as given, so consecutive pieces of a
/// polyline can be joined by comparing points.
pub fn clip_segment(a: (f64, f64), b: (f64, f64), r: [f64; 4]) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r[0]),
        (dx, r[1] - a.0),
        (-dy, a.1 - r[2]),
        (dy, r[3] - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Whether the segment `a`–`b` meets the box `[x0, x1, y0, y1]` ([`clip_segment`]).
pub fn segment_meets(a: (f64, f64), b: (f64, f64), r: [f64; 4]) -> bool {
    clip_segment(a, b, r).is_some()
}

/// Whether `p` lies in the box `r` (its edges included).
pub(super) fn inside(p: [f64; 2], r: [f64; 4]) -> bool {
    p[0] >= r[0] && p[0] <= r[1] && p[1] >= r[2] && p[1] <= r[3]
}

/// Sutherland–Hodgman: the part of the polygon inside the box `[x0, x1, y0, y1]`.
pub fn clip_polygon(poly: &[[f64; 2]], r: [f64; 4]) -> Vec<[f64; 2]> {
    // each edge of the box as (axis, bound, keep ≥ bound)
    let edges = [
        (0, r[0], true),
        (0, r[1], false),
        (1, r[2], true),
        (1, r[3], false),
    ];
    let mut out = poly.to_vec();
    for (axis, bound, above) in edges {
        let keep = |p: &[f64; 2]| {
            if above {
                p[axis] >= bound
            } else {
                p[axis] <= bound
            }
        };
        let input = std::mem::take(&mut out);
        for (i, cur) in input.iter().enumerate() {
            let prev = input[(i + input.len() - 1) % input.len()];
            let cross = |a: [f64; 2], b: [f64; 2]| {
                let t = (bound - a[axis]) / (b[axis] - a[axis]);
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            };
            match (keep(cur), keep(&prev)) {
                (true, true) => out.push(*cur),
                (true, false) => {
                    out.push(cross(prev, *cur));
                    out.push(*cur);
                }
                (false, true) => out.push(cross(prev, *cur)),
                (false, false) => {}
            }
        }
    }
    out
}

/// The pieces of a polyline inside the box `[x0, x1, y0, y1]` (Liang–Barsky per segment).
pub fn clip_polyline(points: &[(f64, f64)], r: [f64; 4]) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for w in points.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((a, b)) => {
                let joined = open && a == w[0];
                match pieces.last_mut() {
                    Some(last) if joined => last.push(b),
                    _ => pieces.push(vec![a, b]),
                }
                open = b == w[1];
            }
            None => open = false,
        }
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_what_is_inside_the_window() {
        let r = [0.0, 1.0, 0.0, 1.0];
        let sq = clip_polygon(&[[-1.0, -1.0], [2.0, -1.0], [2.0, 2.0], [-1.0, 2.0]], r);
        let area: f64 = (0..sq.len())
            .map(|i| {
                let (a, b) = (sq[i], sq[(i + 1) % sq.len()]);
                0.5 * (a[0] * b[1] - b[0] * a[1])
            })
            .sum();
        assert!((area - 1.0).abs() < 1e-12, "{sq:?}");
        assert!(sq.iter().all(|p| inside(*p, r)));
        // a path that leaves and re-enters becomes two pieces
        let path = [(0.5, 0.5), (1.5, 0.5), (1.5, 0.7), (0.5, 0.7)];
        let pieces = clip_polyline(&path, r);
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert_eq!(pieces[0], vec![(0.5, 0.5), (1.0, 0.5)]);
        assert_eq!(pieces[1], vec![(1.0, 0.7), (0.5, 0.7)]);
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], r).is_empty());
    }

    #[test]
    fn one_segment_clip_answers_both_callers() {
        let r = [0.0, 1.0, 0.0, 1.0];
        // inside: the endpoints exactly as given
        let (a, b) = ((0.1, 0.2), (0.7, 0.9));
        assert_eq!(clip_segment(a, b, r), Some((a, b)));
        // crossing: cut at the box's edges
        let (p, q) = clip_segment((-1.0, 0.5), (2.0, 0.5), r).unwrap();
        assert!(
            (p.0 - 0.0).abs() < 1e-15 && (q.0 - 1.0).abs() < 1e-15,
            "{p:?} {q:?}"
        );
        assert_eq!((p.1, q.1), (0.5, 0.5));
        // a point: in or out; a segment touching a corner meets the box
        assert_eq!(
            clip_segment((0.5, 0.5), (0.5, 0.5), r),
            Some(((0.5, 0.5), (0.5, 0.5)))
        );
        assert_eq!(clip_segment((1.5, 0.5), (1.5, 0.5), r), None);
        assert_eq!(
            clip_segment((1.0, 0.0), (2.0, 0.0), r),
            Some(((1.0, 0.0), (1.0, 0.0)))
        );
        // parallel to an edge outside, and passing a corner outside
        assert_eq!(clip_segment((-0.5, 0.0), (-0.5, 1.0), r), None);
        assert_eq!(clip_segment((0.5, 1.6), (1.6, 0.5), r), None);
        // seeded segments: the legend's test is the clip's answer, and a clipped piece
        // lies in the box and on the segment
        let mut x = 0.1234567f64;
        let mut next = || {
            x = (x * 7.77 + 0.31) % 1.0;
            3.0 * x - 1.0
        };
        for _ in 0..500 {
            let (a, b) = ((next(), next()), (next(), next()));
            let piece = clip_segment(a, b, r);
            assert_eq!(segment_meets(a, b, r), piece.is_some());
            for p in piece.into_iter().flat_map(|(p, q)| [p, q]) {
                assert!(inside(
                    [p.0, p.1],
                    [-1e-12, 1.0 + 1e-12, -1e-12, 1.0 + 1e-12]
                ));
                let cross = (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
                assert!(cross.abs() < 1e-9, "{p:?} off {a:?}–{b:?}");
            }
        }
    }
}
