//! Line charts: [`lines`], [`lines_log`] (with a zoom on the start beside it,
//! [`lines_log_zoomed`]), and the stacked [`panels`] (with a zoom on the start beside
//! each, [`panels_zoomed`]).

use super::axes::{integral, log_range, range, Axis};
use super::legend::Corner;
use super::legend::{
    entries, finish_legend, place_legend, series_color, split_for_legend, unit_lines,
};
use super::render::render;
use super::{e, Area, Series};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// Mesh (tick labels by the axes `xa`, `ya`) and one line per series (points kept by
/// `keep`), returning the plotting area's pixels: the same for a linear and a
/// logarithmic y axis (a macro because the two charts have different types).
macro_rules! draw_lines {
    ($c:expr, $series:expr, $xl:expr, $yl:expr, $keep:expr, $xa:expr, $ya:expr) => {{
        let (xa, ya): (Axis, Axis) = ($xa, $ya);
        $c.configure_mesh()
            .x_desc($xl)
            .y_desc($yl)
            .x_labels(xa.count())
            .y_labels(ya.count())
            .x_max_light_lines(xa.light_lines())
            .y_max_light_lines(ya.light_lines())
            .x_label_formatter(&|v: &f64| xa.label(*v))
            .y_label_formatter(&|v: &f64| ya.label(*v))
            .draw()
            .map_err(e)?;
        for (k, s) in $series.iter().enumerate() {
            let col = series_color(k, s);
            $c.draw_series(LineSeries::new(
                s.points.iter().copied().filter($keep),
                col.stroke_width(2),
            ))
            .map_err(e)?;
        }
        $c.plotting_area().get_pixel_range()
    }};
}

/// Line chart into `area` (legend if `legend`).
fn lines_into<DB: DrawingBackend>(
    area: &Area<DB>,
    title: &str,
    (xl, yl): (&str, &str),
    series: &[Series],
    log_y: bool,
    legend: bool,
) -> Result<()> {
    let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let ys = || series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let (y0, y1) = if log_y { log_range(ys()) } else { range(ys()) };
    let ents = if legend {
        entries(series, 0)
    } else {
        Vec::new()
    };
    let label_area = (40u32, 70u32);
    let place = if ents.is_empty() {
        Ok(Corner::UpperRight)
    } else {
        let lines = unit_lines(series, (x0, x1), (y0, y1), log_y);
        place_legend(area, &ents, &lines, label_area, !title.is_empty())
    };
    let (plot_area, strip) = split_for_legend(area, &place);
    let mut builder = ChartBuilder::on(&plot_area);
    if !title.is_empty() {
        builder.caption(title, ("sans-serif", 18));
    }
    builder
        .margin(10)
        .x_label_area_size(label_area.0)
        .y_label_area_size(label_area.1);
    let xa = Axis::linear(
        x0,
        x1,
        integral(series.iter().flat_map(|s| s.points.iter().map(|p| p.0))),
    );
    let plot = if log_y {
        let ya = Axis {
            span: y1 - y0,
            integer: false,
            log: Some((y1 / y0).log10()),
        };
        let mut c = builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(e)?;
        draw_lines!(c, series, xl, yl, |p: &(f64, f64)| p.1 > 0.0, xa, ya)
    } else {
        let ya = Axis::linear(y0, y1, integral(ys()));
        let mut c = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?;
        draw_lines!(c, series, xl, yl, |_: &(f64, f64)| true, xa, ya)
    };
    finish_legend(area, strip, place, plot, &ents)
}

/// A line chart (SVG at `path`, PNG beside it).
pub fn lines(path: &Path, title: &str, xl: &str, yl: &str, series: &[Series]) -> Result<()> {
    render!(path, (900, 500), |root| {
        lines_into(&root, title, (xl, yl), series, false, true)?;
    })
}

/// A line chart with a logarithmic y axis (labelled in powers of ten, ending at the data).
pub fn lines_log(path: &Path, title: &str, xl: &str, yl: &str, series: &[Series]) -> Result<()> {
    render!(path, (900, 500), |root| {
        lines_into(&root, title, (xl, yl), series, true, true)?;
    })
}

/// [`lines_log`] with, beside it, the same series on `x ≤ zoom` (a short head of a long
/// axis).
pub fn lines_log_zoomed(
    path: &Path,
    title: &str,
    (xl, yl): (&str, &str),
    series: &[Series],
    zoom: f64,
) -> Result<()> {
    render!(path, (1300, 500), |root| {
        let (full, near) = root.split_horizontally(820);
        lines_into(&full, title, (xl, yl), series, true, true)?;
        lines_into(
            &near,
            &format!("w ≤ {zoom}"),
            (xl, yl),
            &zoomed(series, zoom),
            true,
            false,
        )?;
    })
}

/// The points of `series` with `x ≤ zoom` (the right-hand panels of the zoomed charts).
fn zoomed(series: &[Series], zoom: f64) -> Vec<Series> {
    series
        .iter()
        .map(|s| Series {
            name: s.name.clone(),
            points: s.points.iter().copied().filter(|p| p.0 <= zoom).collect(),
            class: s.class.clone(),
        })
        .collect()
}

/// Stacked line charts sharing the x axis: one panel per `(title, y label, series)`.
pub fn panels(path: &Path, xl: &str, panels: &[(String, String, Vec<Series>)]) -> Result<()> {
    let h = 300 * panels.len().max(1) as u32;
    render!(path, (900, h), |root| {
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, (title, yl, s)) in areas.iter().zip(panels) {
            lines_into(area, title, (xl, yl), s, false, true)?;
        }
    })
}

/// [`panels`] with, beside each panel, the same series on `x ≤ zoom` (a fast transient
/// on a long axis).
pub fn panels_zoomed(
    path: &Path,
    xl: &str,
    panels: &[(String, String, Vec<Series>)],
    zoom: f64,
) -> Result<()> {
    let h = 300 * panels.len().max(1) as u32;
    render!(path, (1300, h), |root| {
        let rows = root.split_evenly((panels.len().max(1), 1));
        for (row, (title, yl, s)) in rows.iter().zip(panels) {
            let (full, near) = row.split_horizontally(880);
            lines_into(&full, title, (xl, yl), s, false, true)?;
            lines_into(
                &near,
                &format!("first {zoom} s"),
                (xl, yl),
                &zoomed(s, zoom),
                false,
                false,
            )?;
        }
    })
}
