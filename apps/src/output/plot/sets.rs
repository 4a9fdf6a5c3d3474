//! Set figures: nested polygons (light fill, outline) with paths and labelled marks on
//! top ([`sets_and_paths`]), with a zoomed inset around one set
//! ([`sets_and_paths_over`]).

use super::axes::{range, Axis};
use super::clip::{clip_polygon, clip_polyline, inside};
use super::legend::{
    entries, finish_legend, place_legend, series_color, split_for_legend, unit_lines, Corner,
};
use super::marks::label_marks;
use super::render::render;
use super::{color, e, Area, Series};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// Nested polygons (light fill, outline) with polylines on top, equal aspect not
/// enforced (the grid DoA is 400 × 120 wide).
pub fn sets_and_paths(
    path: &Path,
    title: &str,
    labels: (&str, &str),
    polygons: &[Vec<[f64; 2]>],
    paths: &[Series],
    marks: &[(String, [f64; 2])],
) -> Result<()> {
    let sets = Sets {
        polygons,
        colors: &[],
        top: None,
        legend: true,
    };
    render!(path, (900, 650), |root| {
        draw_sets(&root, title, labels, &sets, paths, marks)?;
    })
}

/// [`sets_and_paths`] with one polygon `top = (key, vertices)` outlined in black over the
/// polylines, with a legend entry, and beside the figure an inset: the same picture
/// zoomed to a window around `top` (twice its extent), so that a small `T⁰` in a large
/// domain can be read.
pub fn sets_and_paths_over(
    path: &Path,
    title: &str,
    labels: (&str, &str),
    polygons: &[Vec<[f64; 2]>],
    paths: &[Series],
    marks: &[(String, [f64; 2])],
    top: (&str, &[[f64; 2]]),
) -> Result<()> {
    let sets = Sets {
        polygons,
        colors: &[],
        top: Some(top),
        legend: true,
    };
    let window = inset_window(top.1);
    // the sets whose boundary crosses the window (a set covering all of it would only
    // tint the inset)
    let window_area = (window[1] - window[0]) * (window[3] - window[2]);
    let clipped: Vec<Vec<[f64; 2]>> = polygons
        .iter()
        .map(|p| clip_polygon(p, window))
        .filter(|c| c.len() >= 3 && area_of(c) < (1.0 - 1e-9) * window_area)
        .collect();
    let pieces: Vec<Series> = paths
        .iter()
        .enumerate()
        .flat_map(|(k, s)| {
            let class = s.class.as_ref().map_or(k + 1, |c| c.0);
            clip_polyline(&s.points, window)
                .into_iter()
                .map(move |piece| Series::new("", piece).in_class(class, ""))
        })
        .collect();
    let near_marks: Vec<(String, [f64; 2])> = marks
        .iter()
        .filter(|m| inside(m.1, window))
        .cloned()
        .collect();
    let zoomed = Sets {
        polygons: &clipped,
        colors: &[],
        top: Some(top),
        legend: false,
    };
    let inset_title = format!("zoom around {}", top.0);
    render!(path, (1300, 650), |root| {
        let (main, inset) = root.split_horizontally(900);
        draw_sets(&main, title, labels, &sets, paths, marks)?;
        let (_, lower) = inset.split_vertically(80);
        let (panel, _) = lower.split_vertically(480);
        draw_sets(&panel, &inset_title, labels, &zoomed, &pieces, &near_marks)?;
    })
}

/// `[x0, x1, y0, y1]`: the bounding box of `poly` scaled by 2 about its centre (at least
/// a unit box for a degenerate polygon).
fn inset_window(poly: &[[f64; 2]]) -> [f64; 4] {
    let (x0, x1) = min_max(poly.iter().map(|p| p[0]));
    let (y0, y1) = min_max(poly.iter().map(|p| p[1]));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
    [cx - hx, cx + hx, cy - hy, cy + hy]
}

fn min_max(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo.is_finite() {
        (lo, hi)
    } else {
        (-0.5, 0.5)
    }
}

/// The area of a simple polygon (shoelace formula, absolute value).
fn area_of(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    0.5 * twice.abs()
}

/// The polygons of a set figure: polygon `k` coloured `colors[k]` if given, else a blue
/// ramp; `top` outlined in black over everything but the marks.
pub(super) struct Sets<'a> {
    /// The polygons, drawn from the last to the first.
    pub(super) polygons: &'a [Vec<[f64; 2]>],
    /// Colour index of each polygon (and mark), if given.
    pub(super) colors: &'a [usize],
    /// `(legend key, vertices)` of the polygon outlined in black.
    pub(super) top: Option<(&'a str, &'a [[f64; 2]])>,
    /// A legend for the paths and `top` (off for an inset).
    pub(super) legend: bool,
}

/// The polygon's vertices as a closed polyline (the first vertex repeated at the end).
fn closed(poly: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = poly.iter().map(|p| (p[0], p[1])).collect();
    if let Some(&first) = pts.first() {
        pts.push(first);
    }
    pts
}

/// Draws the polygons, paths (colours from 1 on) and labelled marks into `area`.
pub(super) fn draw_sets<DB: DrawingBackend>(
    area: &Area<DB>,
    title: &str,
    labels: (&str, &str),
    sets: &Sets<'_>,
    paths: &[Series],
    marks: &[(String, [f64; 2])],
) -> Result<()> {
    let mut outlines: Vec<Vec<(f64, f64)>> = sets.polygons.iter().map(|p| closed(p)).collect();
    if let Some((_, t)) = sets.top {
        outlines.push(closed(t));
    }
    let all = outlines
        .iter()
        .flatten()
        .copied()
        .chain(paths.iter().flat_map(|s| s.points.iter().copied()))
        .chain(marks.iter().map(|m| (m.1[0], m.1[1])));
    let pts: Vec<(f64, f64)> = all.collect();
    let (x0, x1) = range(pts.iter().map(|p| p.0));
    let (y0, y1) = range(pts.iter().map(|p| p.1));
    let mut ents = if sets.legend {
        entries(paths, 1)
    } else {
        Vec::new()
    };
    if let (Some((key, _)), true) = (sets.top, sets.legend) {
        ents.push((key.to_string(), BLACK));
    }
    let label_area = (40u32, 60u32);
    let place = if ents.is_empty() {
        Ok(Corner::UpperRight)
    } else {
        let mut lines: Vec<Series> = outlines
            .iter()
            .map(|o| Series::new("", o.clone()))
            .collect();
        lines.extend(paths.iter().map(|s| Series::new("", s.points.clone())));
        lines.extend(
            marks
                .iter()
                .map(|m| Series::new("", vec![(m.1[0], m.1[1])])),
        );
        let unit = unit_lines(&lines, (x0, x1), (y0, y1), false);
        place_legend(area, &ents, &unit, label_area, !title.is_empty())
    };
    let (plot_area, strip) = split_for_legend(area, &place);
    let mut builder = ChartBuilder::on(&plot_area);
    if !title.is_empty() {
        builder.caption(title, ("sans-serif", 18));
    }
    let mut c = builder
        .margin(10)
        .x_label_area_size(label_area.0)
        .y_label_area_size(label_area.1)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    let (xa, ya) = (Axis::linear(x0, x1, false), Axis::linear(y0, y1, false));
    c.configure_mesh()
        .x_desc(labels.0)
        .y_desc(labels.1)
        .x_label_formatter(&|v: &f64| xa.label(*v))
        .y_label_formatter(&|v: &f64| ya.label(*v))
        .draw()
        .map_err(e)?;
    let n = sets.polygons.len().max(1);
    for (k, poly) in sets.polygons.iter().enumerate().rev() {
        if poly.len() < 2 {
            continue;
        }
        let col = match sets.colors.get(k) {
            Some(&c) => color(c),
            None => {
                let t = k as f64 / n as f64;
                RGBColor(
                    (40.0 + 180.0 * t) as u8,
                    (90.0 + 140.0 * t) as u8,
                    (200.0 + 50.0 * t) as u8,
                )
            }
        };
        let pts: Vec<(f64, f64)> = poly.iter().map(|p| (p[0], p[1])).collect();
        c.draw_series(std::iter::once(Polygon::new(pts, col.mix(0.12))))
            .map_err(e)?;
        c.draw_series(std::iter::once(PathElement::new(
            closed(poly),
            col.stroke_width(1),
        )))
        .map_err(e)?;
    }
    for (k, s) in paths.iter().enumerate() {
        let col = series_color(k + 1, s);
        c.draw_series(LineSeries::new(
            s.points.iter().copied(),
            col.stroke_width(2),
        ))
        .map_err(e)?;
    }
    if let Some((_, t)) = sets.top {
        c.draw_series(std::iter::once(PathElement::new(
            closed(t),
            BLACK.stroke_width(3),
        )))
        .map_err(e)?;
    }
    for (k, (_, p)) in marks.iter().enumerate() {
        let col = sets.colors.get(k).map_or(BLACK, |&c| color(c));
        c.draw_series(std::iter::once(Circle::new((p[0], p[1]), 4, col.filled())))
            .map_err(e)?;
    }
    let pixels: Vec<(i32, i32)> = marks
        .iter()
        .map(|m| c.backend_coord(&(m.1[0], m.1[1])))
        .collect();
    let plot = c.plotting_area().get_pixel_range();
    label_marks(area, marks, &pixels)?;
    finish_legend(area, strip, place, plot, &ents)
}
