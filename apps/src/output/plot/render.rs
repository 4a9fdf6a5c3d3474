//! One drawing, two files: `render!` runs the same drawing code on an SVG backend and
//! on the bitmap backend of [`crate::output::raster`], and writes the bitmap as an
//! 8-bit PNG beside the SVG ([`png_path`]).

use super::{e, Area};
use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

/// Finishes a drawing: the backend writes its file.
pub(super) fn present<DB: DrawingBackend>(root: &Area<DB>, path: &Path) -> Result<()> {
    root.present()
        .map_err(e)
        .with_context(|| format!("writing {}", path.display()))
}

/// The PNG written beside an SVG figure: the same name with `.png`.
pub fn png_path(svg: &Path) -> std::path::PathBuf {
    svg.with_extension("png")
}

/// Writes an RGB buffer as an 8-bit PNG.
pub(super) fn write_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> Result<()> {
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
        use $crate::output::plot::render::{present, write_png};
        use $crate::output::plot::{e, png_path};
        use plotters::prelude::{IntoDrawingArea, SVGBackend, WHITE};
        let path: &std::path::Path = $path;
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
            let $root = $crate::output::raster::Raster::with_buffer(&mut buf, size)?
                .into_drawing_area();
            $root.fill(&WHITE).map_err(e)?;
            $body
            present(&$root, &png)?;
        }
        write_png(&png, size, &buf)
    }};
}
pub(super) use render;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::plot::{lines, Series};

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
}
