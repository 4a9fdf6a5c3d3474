//! SVG figures (plotters, SVG backend only: no font or bitmap dependencies).
//!
//! Every figure is a function of plain data (polygons, polylines), so the studies stay
//! independent of the drawing.

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One named polyline.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A solid series.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
        }
    }
}

/// The palette (colour-blind friendly, Okabe–Ito).
pub fn color(k: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
    ];
    P[k % P.len()]
}

fn e<E: std::fmt::Debug>(x: E) -> anyhow::Error {
    anyhow!("plotting: {x:?}")
}

/// `[lo, hi]` of the finite values, padded by 5 % (a degenerate range is widened).
pub fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// Mesh, one line per series (points kept by `keep`), legend: the same for a linear
/// and a logarithmic y axis (a macro because the two charts have different types).
macro_rules! draw_lines {
    ($c:expr, $series:expr, $xl:expr, $yl:expr, $keep:expr) => {{
        $c.configure_mesh()
            .x_desc($xl)
            .y_desc($yl)
            .draw()
            .map_err(e)?;
        for (k, s) in $series.iter().enumerate() {
            let col = color(k);
            $c.draw_series(LineSeries::new(
                s.points.iter().copied().filter($keep),
                col.stroke_width(2),
            ))
            .map_err(e)?
            .label(&s.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col));
        }
        $c.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }};
}

/// Line chart into `area`.
fn lines_into(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    title: &str,
    xl: &str,
    yl: &str,
    series: &[Series],
    log_y: bool,
) -> Result<()> {
    let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let ys = series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let mut builder = ChartBuilder::on(area);
    let chart = builder
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60);
    if log_y {
        let (y0, y1) = range(ys.filter(|v| *v > 0.0));
        let mut c = chart
            .build_cartesian_2d(x0..x1, (y0.max(1e-12)..y1).log_scale())
            .map_err(e)?;
        draw_lines!(c, series, xl, yl, |p: &(f64, f64)| p.1 > 0.0);
    } else {
        let (y0, y1) = range(ys);
        let mut c = chart.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?;
        draw_lines!(c, series, xl, yl, |_: &(f64, f64)| true);
    }
    Ok(())
}

/// A line chart.
pub fn lines(path: &Path, title: &str, xl: &str, yl: &str, series: &[Series]) -> Result<()> {
    let root = SVGBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    lines_into(&root, title, xl, yl, series, false)?;
    root.present()
        .map_err(e)
        .with_context(|| format!("writing {}", path.display()))
}

/// A line chart with a logarithmic y axis.
pub fn lines_log(path: &Path, title: &str, xl: &str, yl: &str, series: &[Series]) -> Result<()> {
    let root = SVGBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    lines_into(&root, title, xl, yl, series, true)?;
    root.present()
        .map_err(e)
        .with_context(|| format!("writing {}", path.display()))
}

/// Stacked line charts sharing the x axis: one panel per `(title, y label, series)`.
pub fn panels(path: &Path, xl: &str, panels: &[(String, String, Vec<Series>)]) -> Result<()> {
    let h = 300 * panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (900, h)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, (title, yl, s)) in areas.iter().zip(panels) {
        lines_into(area, title, xl, yl, s, false)?;
    }
    root.present()
        .map_err(e)
        .with_context(|| format!("writing {}", path.display()))
}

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
    let root = SVGBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    draw_sets(&root, title, labels, polygons, paths, marks, &[])?;
    root.present()
        .map_err(e)
        .with_context(|| format!("writing {}", path.display()))
}

/// Draws polygons (polygon `k` coloured `colors[k]` if given, else a blue ramp), paths
/// and labelled marks into `area`.
fn draw_sets(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    title: &str,
    labels: (&str, &str),
    polygons: &[Vec<[f64; 2]>],
    paths: &[Series],
    marks: &[(String, [f64; 2])],
    colors: &[usize],
) -> Result<()> {
    let xs = polygons
        .iter()
        .flatten()
        .map(|p| p[0])
        .chain(paths.iter().flat_map(|s| s.points.iter().map(|p| p.0)))
        .chain(marks.iter().map(|m| m.1[0]));
    let ys = polygons
        .iter()
        .flatten()
        .map(|p| p[1])
        .chain(paths.iter().flat_map(|s| s.points.iter().map(|p| p.1)))
        .chain(marks.iter().map(|m| m.1[1]));
    let (x0, x1) = range(xs);
    let (y0, y1) = range(ys);
    let mut c = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(labels.0)
        .y_desc(labels.1)
        .draw()
        .map_err(e)?;
    let n = polygons.len().max(1);
    for (k, poly) in polygons.iter().enumerate().rev() {
        if poly.len() < 2 {
            continue;
        }
        let col = match colors.get(k) {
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
        c.draw_series(std::iter::once(Polygon::new(pts.clone(), col.mix(0.12))))
            .map_err(e)?;
        let mut closed = pts;
        closed.push(closed[0]);
        c.draw_series(std::iter::once(PathElement::new(
            closed,
            col.stroke_width(1),
        )))
        .map_err(e)?;
    }
    for (k, s) in paths.iter().enumerate() {
        let col = color(k + 1);
        c.draw_series(LineSeries::new(
            s.points.iter().copied(),
            col.stroke_width(2),
        ))
        .map_err(e)?
        .label(&s.name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col));
    }
    for (k, (label, p)) in marks.iter().enumerate() {
        let col = colors.get(k).map_or(BLACK, |&c| color(c));
        c.draw_series(std::iter::once(Circle::new((p[0], p[1]), 4, col.filled())))
            .map_err(e)?;
        c.draw_series(std::iter::once(Text::new(
            label.clone(),
            (p[0], p[1]),
            ("sans-serif", 13),
        )))
        .map_err(e)?;
    }
    if !paths.is_empty() {
        c.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// A conflict snapshot (Fig. 4.4.2): the regions and positions (left) and the collision
/// graph with the stopped vehicles crossed out (right).
pub fn conflict(
    path: &Path,
    title: &str,
    regions: &[Vec<[f64; 2]>],
    positions: &[[f64; 2]],
    labels: &[String],
    edges: &[(usize, usize)],
    stopped: &[usize],
) -> Result<()> {
    let root = SVGBackend::new(path, (1200, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (left, right) = root.split_horizontally(700);
    let marks: Vec<(String, [f64; 2])> = labels
        .iter()
        .cloned()
        .zip(positions.iter().copied())
        .collect();
    let colors: Vec<usize> = (0..regions.len()).collect();
    draw_sets(
        &left,
        title,
        ("x [m]", "y [m]"),
        regions,
        &[],
        &marks,
        &colors,
    )?;
    let n = positions.len().max(1);
    let node = |k: usize| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        (a.cos(), a.sin())
    };
    let mut c = ChartBuilder::on(&right)
        .caption("collision graph (eq. (62)); stopped: ×", ("sans-serif", 16))
        .margin(30)
        .build_cartesian_2d(-1.4f64..1.4, -1.4f64..1.4)
        .map_err(e)?;
    for &(a, b) in edges {
        let removed = stopped.contains(&a) || stopped.contains(&b);
        let style = if removed {
            RGBColor(180, 180, 180).stroke_width(1)
        } else {
            RED.stroke_width(3)
        };
        c.draw_series(std::iter::once(PathElement::new(
            vec![node(a), node(b)],
            style,
        )))
        .map_err(e)?;
    }
    for (k, label) in labels.iter().enumerate().take(positions.len()) {
        let p = node(k);
        c.draw_series(std::iter::once(Circle::new(p, 14, color(k).filled())))
            .map_err(e)?;
        let text = if stopped.contains(&k) {
            format!("{label} ×")
        } else {
            label.clone()
        };
        c.draw_series(std::iter::once(Text::new(
            text,
            (p.0 * 1.2, p.1 * 1.2),
            ("sans-serif", 16),
        )))
        .map_err(e)?;
    }
    root.present()
        .map_err(e)
        .with_context(|| format!("writing {}", path.display()))
}
