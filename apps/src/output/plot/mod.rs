//! Figures, each written as SVG and as PNG beside it from the same drawing code
//! (plotters' SVG backend, and its bitmap backend with the text of the bundled DejaVu
//! Sans, [`crate::output::raster`], so no system font is needed).
//!
//! Every figure is a function of plain data (polygons, polylines), so the studies stay
//! independent of the drawing. Entry points: [`lines`], [`lines_log`],
//! [`lines_log_zoomed`], [`panels`],
//! [`panels_zoomed`], [`sets_and_paths`], [`sets_and_paths_over`], [`conflict`]; the
//! figure rules they share are [`color`] (12 distinct colours, then colour by class),
//! [`tick`] / [`tick_pow10`] (tick labels without float noise or "-0") and
//! [`legend_corner`] (the legend goes into an empty corner, else outside the plot).
//!
//! The parts, one file each:
//!
//! * `axes`: data ranges ([`range`], [`log_range`]) and tick labels;
//! * `legend`: the legend's entries, its corner and its drawing;
//! * `clip`: the one Liang–Barsky segment clip ([`clip_segment`]) behind the legend's
//!   test ([`segment_meets`]) and the inset's polylines ([`clip_polyline`]), and
//!   Sutherland–Hodgman for polygons ([`clip_polygon`]);
//! * `render`: one drawing rendered into the SVG and the PNG beside it ([`png_path`]);
//! * `lines`, `sets`, `marks`, `conflict`: the figures (line charts; nested sets with
//!   paths and an inset; mark labels that do not overlap; the conflict snapshot).

mod axes;
mod clip;
mod conflict;
mod legend;
mod lines;
mod marks;
mod render;
mod sets;

pub use axes::{log_range, range, tick, tick_pow10};
pub use clip::{clip_polygon, clip_polyline, clip_segment, segment_meets};
pub use conflict::conflict;
pub use legend::{legend_corner, Corner};
pub use lines::{lines, lines_log, lines_log_zoomed, panels, panels_zoomed};
pub use render::png_path;
pub use sets::{sets_and_paths, sets_and_paths_over};

use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::prelude::*;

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

/// A drawing area of any backend (SVG or bitmap), in pixels.
type Area<DB> = DrawingArea<DB, Shift>;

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
}
