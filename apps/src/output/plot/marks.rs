//! Labels beside the marks of a set figure, placed so that no two labels (or a label
//! and a mark) touch.

use super::{e, Area, MAX_LEGEND};
use anyhow::Result;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Pixel boxes `[x0, y0, x1, y1]` that overlap (touching counts).
fn boxes_meet(a: [i32; 4], b: [i32; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// Labels the marks at the absolute pixels `at` without any two labels (or a label and
/// a mark) touching: each label tries right of its mark, above, left and below, and is
/// left out (its mark stays) when all four are taken. Past [`MAX_LEGEND`] marks the text
/// is smaller.
pub(super) fn label_marks<DB: DrawingBackend>(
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
