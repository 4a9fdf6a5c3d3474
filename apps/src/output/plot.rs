//! Figures, each written as SVG and as PNG beside it from the same drawing code
//! (plotters' SVG backend, and its bitmap backend with the text of the bundled DejaVu
//! Sans, [`crate::output::raster`], so no system font is needed).
//!
//! Every figure is a function of plain data (polygons, polylines), so the studies stay
//! independent of the drawing. Entry points: [`lines`], [`lines_log`], [`panels`],
//! [`panels_zoomed`], [`sets_and_paths`], [`sets_and_paths_over`], [`conflict`]; the
//! figure rules they share are [`color`] (12 distinct colours, then colour by class),
//! [`tick`] / [`tick_pow10`] (tick labels without float noise or "-0") and
//! [`legend_corner`] (the legend goes into an empty corner, else outside the plot).

use crate::output::raster::Raster;
use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Past this many series a figure colours by class and has no per-series legend.
pub const MAX_LEGEND: usize = 12;

/// One named polyline.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Class `(index, name)`: the colour, and the legend entry past [`MAX_LEGEND`] series.
    pub class: Option<(usize, String)>,
}

impl Series {
    /// A solid series.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            class: None,
        }
    }

    /// The same series, coloured by class `index` (legend entry `name` for a large set).
    pub fn in_class(mut self, index: usize, name: impl Into<String>) -> Self {
        self.class = Some((index, name.into()));
        self
    }
}

/// The palette: Okabe–Ito's colour-blind friendly colours (purple in place of the yellow,
/// too faint on white and too near the orange) and four of Paul Tol's (wine, indigo,
/// olive, grey); `k` past 12
/// wraps, so a figure with more series colours by class ([`Series::in_class`]).
pub fn color(k: usize) -> RGBColor {
    const P: [RGBColor; 12] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(148, 103, 189),
        RGBColor(136, 34, 85),
        RGBColor(51, 34, 136),
        RGBColor(153, 153, 51),
        RGBColor(128, 128, 128),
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

/// `[lo, hi]` of the positive finite values for a log axis, padded by 5 % of the decades
/// (at least 0.1 decade): the axis ends at the data, not at a fixed floor.
pub fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    let (a, b) = (lo.log10(), hi.log10());
    let pad = (0.05 * (b - a)).max(0.1);
    (10f64.powf(a - pad), 10f64.powf(b + pad))
}

/// A tick label: at most 4 significant digits, no float noise, "0" for values within
/// 10⁻⁹ of the axis `span` of zero (never "-0"), an exponent only below 10⁻³ or from 10⁵.
pub fn tick(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 || v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    let r: f64 = format!("{v:.3e}").parse().unwrap_or(v);
    if r.abs() >= 1e5 || r.abs() < 1e-3 {
        format!("{r:e}")
    } else {
        format!("{r}")
    }
}

/// A log-axis tick label: `10ᵏ` at a power of ten; other ticks are labelled (by
/// [`tick`]) only when the axis spans under two decades.
pub fn tick_pow10(v: f64, decades: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let l = v.log10();
    if (l - l.round()).abs() < 1e-6 {
        return format!("10{}", superscript(l.round() as i64));
    }
    if decades < 2.0 {
        tick(v, v)
    } else {
        String::new()
    }
}

fn superscript(k: i64) -> String {
    const D: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits = k.unsigned_abs().to_string();
    let sign = if k < 0 { "⁻" } else { "" };
    sign.chars()
        .chain(digits.bytes().map(|b| D[usize::from(b - b'0')]))
        .collect()
}

/// An integer axis: every value an integer. Its ticks are labelled only at integers.
fn integral(values: impl Iterator<Item = f64>) -> bool {
    let mut any = false;
    for v in values.filter(|v| v.is_finite()) {
        if (v - v.round()).abs() > 1e-9 {
            return false;
        }
        any = true;
    }
    any
}

/// How one axis's ticks are labelled.
#[derive(Clone, Copy)]
struct Axis {
    span: f64,
    integer: bool,
    /// Decades of a log axis.
    log: Option<f64>,
}

impl Axis {
    fn linear(lo: f64, hi: f64, integer: bool) -> Self {
        Axis {
            span: hi - lo,
            integer,
            log: None,
        }
    }

    fn label(self, v: f64) -> String {
        match self.log {
            Some(d) => tick_pow10(v, d),
            None if self.integer && (v - v.round()).abs() > 1e-6 * self.span.max(1.0) => {
                String::new()
            }
            None => tick(v, self.span),
        }
    }

    /// Light (minor) grid lines per labelled interval: plotters' 10, and on an integer
    /// axis only as many as keep them at integers (at most one per unit: none on a
    /// short axis).
    fn light_lines(self) -> usize {
        if self.integer {
            ((self.span / self.count() as f64).floor() as usize).min(10)
        } else {
            10
        }
    }

    /// Number of labels: one per integer on a short integer axis, else 10.
    fn count(self) -> usize {
        if self.integer && self.span < 10.0 {
            (self.span.floor() as usize + 1).max(2)
        } else {
            10
        }
    }
}

/// A corner of the plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// Upper right.
    UpperRight,
    /// Upper left.
    UpperLeft,
    /// Lower right.
    LowerRight,
    /// Lower left.
    LowerLeft,
}

impl Corner {
    const ALL: [Corner; 4] = [
        Corner::UpperRight,
        Corner::UpperLeft,
        Corner::LowerRight,
        Corner::LowerLeft,
    ];

    /// The box `[x0, x1] × [y0, y1]` of fractional size `(w, h)` in this corner of the
    /// unit square (y up).
    pub fn rect(self, (w, h): (f64, f64)) -> [f64; 4] {
        match self {
            Corner::UpperRight => [1.0 - w, 1.0, 1.0 - h, 1.0],
            Corner::UpperLeft => [0.0, w, 1.0 - h, 1.0],
            Corner::LowerRight => [1.0 - w, 1.0, 0.0, h],
            Corner::LowerLeft => [0.0, w, 0.0, h],
        }
    }
}

/// Whether the segment `a`–`b` meets the box `[x0, x1, y0, y1]` (Liang–Barsky clip).
pub fn segment_meets(a: (f64, f64), b: (f64, f64), r: [f64; 4]) -> bool {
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
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The first corner (upper right, upper left, lower right, lower left) where a legend box
/// of fractional size `size` meets none of the polylines (in unit-square coordinates,
/// y up); `None` if every corner holds data, and the legend goes outside the plot.
pub fn legend_corner(lines: &[Vec<(f64, f64)>], size: (f64, f64)) -> Option<Corner> {
    if size.0 > 0.6 || size.1 > 0.9 {
        return None;
    }
    Corner::ALL.into_iter().find(|c| {
        let r = c.rect(size);
        lines.iter().all(|l| match l.len() {
            0 => true,
            1 => !segment_meets(l[0], l[0], r),
            _ => l.windows(2).all(|w| !segment_meets(w[0], w[1], r)),
        })
    })
}

/// The legend's entries: one per series up to [`MAX_LEGEND`], else one per class.
fn entries(series: &[Series], offset: usize) -> Vec<(String, RGBColor)> {
    if series.len() <= MAX_LEGEND {
        return series
            .iter()
            .enumerate()
            .map(|(k, s)| (s.name.clone(), series_color(k + offset, s)))
            .collect();
    }
    let mut out: Vec<(usize, String)> = Vec::new();
    for (c, name) in series.iter().filter_map(|s| s.class.clone()) {
        if !out.iter().any(|o| o.0 == c) {
            out.push((c, name));
        }
    }
    out.into_iter().map(|(c, n)| (n, color(c))).collect()
}

fn series_color(k: usize, s: &Series) -> RGBColor {
    s.class.as_ref().map_or(color(k), |c| color(c.0))
}

/// The legend box in pixels for `entries`.
fn legend_px(entries: &[(String, RGBColor)]) -> (i32, i32) {
    let chars = entries
        .iter()
        .map(|e| e.0.chars().count())
        .max()
        .unwrap_or(0);
    (40 + 7 * chars as i32, 10 + 18 * entries.len() as i32)
}

/// Draws the legend box with its top-left corner at `at` (pixels of `area`).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    entries: &[(String, RGBColor)],
) -> Result<()> {
    let (w, h) = legend_px(entries);
    area.draw(&Rectangle::new(
        [at, (at.0 + w, at.1 + h)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(e)?;
    area.draw(&Rectangle::new([at, (at.0 + w, at.1 + h)], BLACK))
        .map_err(e)?;
    let style =
        TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, (name, col)) in entries.iter().enumerate() {
        let y = at.1 + 14 + 18 * k as i32;
        area.draw(&PathElement::new(
            vec![(at.0 + 6, y), (at.0 + 26, y)],
            col.stroke_width(2),
        ))
        .map_err(e)?;
        area.draw(&Text::new(name.clone(), (at.0 + 32, y), style.clone()))
            .map_err(e)?;
    }
    Ok(())
}

/// Where a legend of `entries` goes in `area`, given the polylines in unit coordinates:
/// `Ok(corner)` inside, or `Err(width)` for a strip of that width right of the plot.
fn place_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor)],
    unit_lines: &[Vec<(f64, f64)>],
    label_area: (u32, u32),
    caption: bool,
) -> std::result::Result<Corner, i32> {
    let (w, h) = area.dim_in_pixel();
    let pw = f64::from(w.saturating_sub(label_area.1 + 20).max(1));
    let ph = f64::from(
        h.saturating_sub(label_area.0 + 20 + if caption { 30 } else { 0 })
            .max(1),
    );
    let (lw, lh) = legend_px(entries);
    let size = (f64::from(lw + 16) / pw, f64::from(lh + 16) / ph);
    legend_corner(unit_lines, size).ok_or(lw + 16)
}

/// Draws the legend inside the plotting area `(px, py)` (absolute pixel ranges) of a
/// chart in `area`.
fn legend_inside<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: (std::ops::Range<i32>, std::ops::Range<i32>),
    corner: Corner,
    entries: &[(String, RGBColor)],
) -> Result<()> {
    let base = area.get_base_pixel();
    let (lw, lh) = legend_px(entries);
    let x = match corner {
        Corner::UpperLeft | Corner::LowerLeft => plot.0.start + 8,
        _ => plot.0.end - lw - 8,
    };
    let y = match corner {
        Corner::UpperLeft | Corner::UpperRight => plot.1.start + 8,
        _ => plot.1.end - lh - 8,
    };
    draw_legend(area, (x - base.0, y - base.1), entries)
}

/// The polylines of `series` in unit coordinates of the box `x`, `y` (log10 for `log_y`).
fn unit_lines(
    series: &[Series],
    x: (f64, f64),
    y: (f64, f64),
    log_y: bool,
) -> Vec<Vec<(f64, f64)>> {
    let fy = |v: f64| if log_y { v.log10() } else { v };
    let (y0, y1) = (fy(y.0), fy(y.1));
    series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite() && (!log_y || p.1 > 0.0))
                .map(|p| ((p.0 - x.0) / (x.1 - x.0), (fy(p.1) - y0) / (y1 - y0)))
                .collect()
        })
        .collect()
}

type Area<DB> = DrawingArea<DB, Shift>;

/// The plot part of `area` and, for a legend outside, the strip right of it.
fn split_for_legend<DB: DrawingBackend>(
    area: &Area<DB>,
    place: &std::result::Result<Corner, i32>,
) -> (Area<DB>, Option<Area<DB>>) {
    match place {
        Err(w) => {
            let (a, b) = area.split_horizontally(area.dim_in_pixel().0 as i32 - w);
            (a, Some(b))
        }
        Ok(_) => (area.clone(), None),
    }
}

/// Draws the legend where `place` says (inside: in the chart's plotting pixels `plot`).
fn finish_legend<DB: DrawingBackend>(
    area: &Area<DB>,
    strip: Option<Area<DB>>,
    place: std::result::Result<Corner, i32>,
    plot: (std::ops::Range<i32>, std::ops::Range<i32>),
    ents: &[(String, RGBColor)],
) -> Result<()> {
    if ents.is_empty() {
        return Ok(());
    }
    match (place, strip) {
        (Ok(corner), _) => legend_inside(area, plot, corner, ents),
        (Err(_), Some(s)) => draw_legend(&s, (4, plot.1.start - s.get_base_pixel().1), ents),
        (Err(_), None) => Ok(()),
    }
}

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

fn present<DB: DrawingBackend>(root: &Area<DB>, path: &Path) -> Result<()> {
    root.present()
        .map_err(e)
        .with_context(|| format!("writing {}", path.display()))
}

/// The PNG written beside an SVG figure: the same name with `.png`.
pub fn png_path(svg: &Path) -> std::path::PathBuf {
    svg.with_extension("png")
}

/// Writes an RGB buffer as an 8-bit PNG.
fn write_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> Result<()> {
    let what = || format!("writing {}", path.display());
    let file = std::fs::File::create(path).with_context(what)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().with_context(what)?;
    writer.write_image_data(rgb).with_context(what)?;
    writer.finish().with_context(what)
}

/// Draws one figure twice from the same code: `$body` with `$root` a white drawing area
/// of `$size` pixels, into the SVG at `$path` and into a PNG beside it
/// ([`png_path`]).
macro_rules! render {
    ($path:expr, $size:expr, |$root:ident| $body:block) => {{
        let path: &Path = $path;
        let size: (u32, u32) = $size;
        {
            let $root = SVGBackend::new(path, size).into_drawing_area();
            $root.fill(&WHITE).map_err(e)?;
            $body
            present(&$root, path)?;
        }
        let png = png_path(path);
        let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
        {
            let $root = Raster::with_buffer(&mut buf, size)?.into_drawing_area();
            $root.fill(&WHITE).map_err(e)?;
            $body
            present(&$root, &png)?;
        }
        write_png(&png, size, &buf)
    }};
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
            let zoomed: Vec<Series> = s
                .iter()
                .map(|s| Series {
                    name: s.name.clone(),
                    points: s.points.iter().copied().filter(|p| p.0 <= zoom).collect(),
                    class: s.class.clone(),
                })
                .collect();
            lines_into(
                &near,
                &format!("first {zoom} s"),
                (xl, yl),
                &zoomed,
                false,
                false,
            )?;
        }
    })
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

fn inside(p: [f64; 2], r: [f64; 4]) -> bool {
    p[0] >= r[0] && p[0] <= r[1] && p[1] >= r[2] && p[1] <= r[3]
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

fn clip_segment(a: (f64, f64), b: (f64, f64), r: [f64; 4]) -> Option<((f64, f64), (f64, f64))> {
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

/// The polygons of a set figure: polygon `k` coloured `colors[k]` if given, else a blue
/// ramp; `top` outlined in black over everything but the marks.
struct Sets<'a> {
    polygons: &'a [Vec<[f64; 2]>],
    colors: &'a [usize],
    top: Option<(&'a str, &'a [[f64; 2]])>,
    /// A legend for the paths and `top` (off for an inset).
    legend: bool,
}

fn closed(poly: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = poly.iter().map(|p| (p[0], p[1])).collect();
    if let Some(&first) = pts.first() {
        pts.push(first);
    }
    pts
}

/// Draws the polygons, paths (colours from 1 on) and labelled marks into `area`.
fn draw_sets<DB: DrawingBackend>(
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

/// Pixel boxes `[x0, y0, x1, y1]` that overlap (touching counts).
fn boxes_meet(a: [i32; 4], b: [i32; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// Labels the marks at the absolute pixels `at` without any two labels (or a label and
/// a mark) touching: each label tries right of its mark, above, left and below, and is
/// left out (its mark stays) when all four are taken. Past [`MAX_LEGEND`] marks the text
/// is smaller.
fn label_marks<DB: DrawingBackend>(
    area: &Area<DB>,
    marks: &[(String, [f64; 2])],
    at: &[(i32, i32)],
) -> Result<()> {
    let size = if marks.len() > MAX_LEGEND { 11 } else { 13 };
    let font = ("sans-serif", size).into_font();
    let base = area.get_base_pixel();
    let mut taken: Vec<[i32; 4]> = at
        .iter()
        .map(|&(x, y)| [x - 5, y - 5, x + 5, y + 5])
        .collect();
    for ((label, _), &(x, y)) in marks.iter().zip(at) {
        let style = TextStyle::from(font.clone()).pos(Pos::new(HPos::Left, VPos::Top));
        let (w, h) = area.estimate_text_size(label, &style).map_err(e)?;
        let (w, h) = (w as i32, h as i32);
        let candidates = [
            (x + 7, y - h / 2),
            (x - w / 2, y - h - 7),
            (x - w - 7, y - h / 2),
            (x - w / 2, y + 7),
        ];
        let free = candidates
            .into_iter()
            .map(|(x0, y0)| [x0, y0, x0 + w, y0 + h])
            .find(|b| {
                let own = [x - 5, y - 5, x + 5, y + 5];
                taken.iter().all(|t| *t == own || !boxes_meet(*b, *t))
            });
        if let Some(b) = free {
            // a light backing keeps the label readable over the paths
            area.draw(&Rectangle::new(
                [
                    (b[0] - base.0, b[1] - base.1),
                    (b[2] - base.0, b[3] - base.1),
                ],
                WHITE.mix(0.75).filled(),
            ))
            .map_err(e)?;
            area.draw(&Text::new(
                label.clone(),
                (b[0] - base.0, b[1] - base.1),
                style.clone(),
            ))
            .map_err(e)?;
            taken.push(b);
        }
    }
    Ok(())
}

/// A conflict snapshot (Fig. 4.4.2): the regions and positions (left) and the collision
/// graph with the stopped vehicles crossed out (right). Vehicle `k` is coloured
/// `colors[k]` (its own index for a small fleet, its class for a large one).
#[allow(clippy::too_many_arguments)]
pub fn conflict(
    path: &Path,
    title: &str,
    regions: &[Vec<[f64; 2]>],
    positions: &[[f64; 2]],
    labels: &[String],
    colors: &[usize],
    edges: &[(usize, usize)],
    stopped: &[usize],
) -> Result<()> {
    let marks: Vec<(String, [f64; 2])> = labels
        .iter()
        .cloned()
        .zip(positions.iter().copied())
        .collect();
    let sets = Sets {
        polygons: regions,
        colors,
        top: None,
        legend: true,
    };
    render!(path, (1200, 640), |root| {
        let (head, body) = root.split_vertically(40);
        let centered = TextStyle::from(("sans-serif", 17).into_font())
            .pos(Pos::new(HPos::Center, VPos::Center));
        head.draw(&Text::new(title.to_string(), (600, 22), centered))
            .map_err(e)?;
        let (left, right) = body.split_horizontally(700);
        draw_sets(&left, "", ("x [m]", "y [m]"), &sets, &[], &marks)?;
        graph_into(&right, labels, colors, edges, stopped)?;
    })
}

/// The text anchor of a label outside a node at `p` on the unit circle: the text extends
/// away from the circle.
fn outward(p: (f64, f64)) -> Pos {
    let h = match p.0 {
        x if x > 0.3 => HPos::Left,
        x if x < -0.3 => HPos::Right,
        _ => HPos::Center,
    };
    let v = match p.1 {
        y if y > 0.3 => VPos::Bottom,
        y if y < -0.3 => VPos::Top,
        _ => VPos::Center,
    };
    Pos::new(h, v)
}

/// The collision graph on a circle; labels alternate between two radii past 20 nodes.
fn graph_into<DB: DrawingBackend>(
    area: &Area<DB>,
    labels: &[String],
    colors: &[usize],
    edges: &[(usize, usize)],
    stopped: &[usize],
) -> Result<()> {
    let n = labels.len().max(1);
    let node = |k: usize| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        (a.cos(), a.sin())
    };
    let mut c = ChartBuilder::on(area)
        .caption("collision graph (eq. (62)); stopped: ×", ("sans-serif", 16))
        .margin(20)
        .build_cartesian_2d(-1.45f64..1.45, -1.45f64..1.45)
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
    // a node's radius: under half the spacing on a circle of about 160 px
    let radius = (0.4 * std::f64::consts::TAU * 160.0 / n as f64).clamp(4.0, 14.0) as i32;
    let size = if n > 20 { 11 } else { 16 };
    for (k, label) in labels.iter().enumerate() {
        let p = node(k);
        let col = color(colors.get(k).copied().unwrap_or(k));
        c.draw_series(std::iter::once(Circle::new(p, radius, col.filled())))
            .map_err(e)?;
        let text = if stopped.contains(&k) {
            format!("{label} ×")
        } else {
            label.clone()
        };
        let r = if n > 20 && k % 2 == 1 { 1.3 } else { 1.12 };
        c.draw_series(std::iter::once(Text::new(
            text,
            (p.0 * r, p.1 * r),
            TextStyle::from(("sans-serif", size).into_font()).pos(outward(p)),
        )))
        .map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twelve_series_have_twelve_distinct_colours() {
        let c: Vec<RGBColor> = (0..MAX_LEGEND).map(color).collect();
        for i in 0..c.len() {
            for j in 0..i {
                let d = (c[i].0 as i32 - c[j].0 as i32).abs()
                    + (c[i].1 as i32 - c[j].1 as i32).abs()
                    + (c[i].2 as i32 - c[j].2 as i32).abs();
                assert!(d > 60, "colours {j} and {i} too close: {d}");
            }
        }
    }

    #[test]
    fn ticks_have_no_noise_and_no_negative_zero() {
        assert_eq!(tick(-0.0, 1.0), "0");
        assert_eq!(tick(-1.3e-17, 400.0), "0");
        assert_eq!(tick(0.30000000000000004, 1.0), "0.3");
        assert_eq!(tick(9.999999999999998e-8, 1e-6), "1e-7");
        assert_eq!(tick(-150.0, 400.0), "-150");
        assert_eq!(tick(123456.0, 1e6), "1.235e5");
        let mut x = 0.1234567f64;
        for _ in 0..200 {
            x = (x * 7.77 + 0.31) % 1000.0 - 500.0;
            let s = tick(x, 1000.0);
            assert_ne!(s, "-0");
            let digits = s
                .split('e')
                .next()
                .unwrap()
                .chars()
                .filter(|c| c.is_ascii_digit())
                .collect::<String>();
            let significant = digits.trim_start_matches('0').len();
            assert!(significant <= 4, "{x} printed as {s}");
        }
    }

    #[test]
    fn log_ticks_are_powers_of_ten() {
        assert_eq!(tick_pow10(9.999999999999998e-8, 4.0), "10⁻⁷");
        assert_eq!(tick_pow10(1000.0, 4.0), "10³");
        assert_eq!(tick_pow10(1.0, 4.0), "10⁰");
        assert_eq!(tick_pow10(3.0, 4.0), "");
        assert_eq!(tick_pow10(3.0, 1.0), "3");
        let (lo, hi) = log_range([1.0, 5000.0].into_iter());
        assert!(lo > 0.5 && hi < 1e4, "{lo} {hi}");
    }

    #[test]
    fn index_axes_label_integers_only() {
        let a = Axis::linear(0.95, 2.05, true);
        assert_eq!(a.label(1.0), "1");
        assert_eq!(a.label(1.5), "");
        assert!(integral([1.0, 2.0, 7.0].into_iter()));
        assert!(!integral([1.0, 2.5].into_iter()));
        // no minor grid line between integers: none on a short axis, at most one per
        // unit on a long one
        assert_eq!(Axis::linear(-0.5, 6.5, true).light_lines(), 0);
        assert_eq!(Axis::linear(-0.5, 15.5, true).light_lines(), 1);
        assert_eq!(Axis::linear(0.0, 1000.0, true).light_lines(), 10);
        assert_eq!(Axis::linear(0.0, 1.0, false).light_lines(), 10);
    }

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
    fn every_figure_is_written_as_svg_and_png() {
        let dir = std::env::temp_dir().join(format!("stmpc-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let svg = dir.join("t.svg");
        let s = [Series::new(
            "a δ [deg] ω [rad/s] T⁰",
            vec![(0.0, 1.0), (1.0, 2.0)],
        )];
        lines(&svg, "title", "t [s]", "y", &s).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.contains("T⁰"));
        let png = std::fs::read(png_path(&svg)).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        // the bitmap has text: not every pixel of the title row is white
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (900, 500));
        let title_rows = &buf[..info.line_size * 30];
        assert!(
            title_rows.iter().any(|&v| v < 128),
            "no dark pixel in the title band"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn legend_avoids_the_data() {
        // data along the diagonal from lower left to upper right
        let diag = vec![vec![(0.0, 0.0), (1.0, 1.0)]];
        let size = (0.3, 0.2);
        let c = legend_corner(&diag, size).expect("an empty corner");
        assert!(matches!(c, Corner::UpperLeft | Corner::LowerRight));
        assert!(!segment_meets((0.0, 0.0), (1.0, 1.0), c.rect(size)));
        // data through all four corners: outside
        let x = vec![vec![(0.0, 0.0), (1.0, 1.0)], vec![(0.0, 1.0), (1.0, 0.0)]];
        assert_eq!(legend_corner(&x, size), None);
        // a legend too big for any corner goes outside
        assert_eq!(legend_corner(&[], (0.7, 0.2)), None);
    }

    #[test]
    fn large_sets_get_one_legend_entry_per_class() {
        let s: Vec<Series> = (0..20)
            .map(|k| Series::new(format!("v{k}"), vec![]).in_class(k % 3, format!("c{}", k % 3)))
            .collect();
        let e = entries(&s, 0);
        assert_eq!(e.len(), 3);
        assert_eq!(e[1].0, "c1");
        assert_eq!(entries(&s[..5], 0).len(), 5);
    }
}
