//! The legend: its entries (one per series, or one per class past [`MAX_LEGEND`]),
//! the empty corner it goes into ([`legend_corner`]), else a strip right of the plot,
//! and its drawing.

use super::{color, e, segment_meets, Area, Series, MAX_LEGEND};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
pub(super) fn entries(series: &[Series], offset: usize) -> Vec<(String, RGBColor)> {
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

pub(super) fn series_color(k: usize, s: &Series) -> RGBColor {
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
pub(super) fn place_legend<DB: DrawingBackend>(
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
pub(super) fn unit_lines(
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

/// The plot part of `area` and, for a legend outside, the strip right of it.
pub(super) fn split_for_legend<DB: DrawingBackend>(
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
pub(super) fn finish_legend<DB: DrawingBackend>(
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

#[cfg(test)]
mod tests {
    use super::*;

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
