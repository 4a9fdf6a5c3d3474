//! The conflict snapshot (Fig. 4.4.2): regions and positions beside the collision
//! graph.

use super::render::render;
use super::sets::{draw_sets, Sets};
use super::{color, e, Area};
use anyhow::Result;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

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
