//! What figures are drawn on: an in-memory RGB canvas written out as PNG, or an SVG document.

use std::{fs::File, io::BufWriter, path::Path};

use plotters::{
    coord::Shift,
    prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend, Text},
    style::{
        text_anchor::{HPos, Pos, VPos},
        Color, IntoFont, TextStyle, WHITE,
    },
};

use crate::{layout::PanelLayout, style, Format, PlotError};

/// The drawing area figures draw on (a bitmap or an SVG document).
pub(crate) type Area<DB> = DrawingArea<DB, Shift>;

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Draw {
    fn draw<DB: DrawingBackend>(&self, area: &Area<DB>) -> DrawResult<Vec<PanelLayout>>;
}

/// A drawing backend's failure. plotters' error types are generic over the backend (the
/// bitmap's and the SVG document's differ), so the error keeps the backend's message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub(crate) struct DrawError {
    /// The backend's message.
    pub message: String,
}

/// Errors while drawing.
pub(crate) type DrawResult<T> = Result<T, DrawError>;

/// Maps any displayable error of a backend to [`DrawError`].
pub(crate) trait OrText<T> {
    fn or_text(self) -> DrawResult<T>;
}

impl<T, E: std::fmt::Display> OrText<T> for Result<T, E> {
    fn or_text(self) -> DrawResult<T> {
        self.map_err(|e| DrawError { message: e.to_string() })
    }
}

/// Text in the embedded font, `size` pixels high.
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    (style::FAMILY, size).into_font().color(&plotters::style::BLACK)
}

/// Draws a figure's `title` centred across the top of `area` and returns the area below it.
pub(crate) fn titled<DB: DrawingBackend>(area: &Area<DB>, title: &str, sizes: style::Sizes) -> DrawResult<Area<DB>> {
    let (w, _) = area.dim_in_pixel();
    let title_h = (sizes.title * 1.9) as u32;
    area.draw(&Text::new(
        title.to_string(),
        ((w / 2) as i32, (title_h / 2) as i32),
        text(sizes.title).pos(Pos::new(HPos::Center, VPos::Center)),
    ))
    .or_text()?;
    Ok(area.split_vertically(title_h).1)
}

/// Draws a `width` x `height` figure with `figure` and writes it to `path`: an 8-bit RGB PNG
/// or an SVG document of the same size in pixels.
pub(crate) fn render(
    path: &Path,
    width: u32,
    height: u32,
    format: Format,
    figure: &impl Draw,
) -> Result<Vec<PanelLayout>, PlotError> {
    match format {
        Format::Png => render_png(path, width, height, figure),
        Format::Svg => render_svg(path, width, height, figure),
    }
}

fn draw_on<DB: DrawingBackend>(root: &Area<DB>, figure: &impl Draw) -> DrawResult<Vec<PanelLayout>> {
    root.fill(&WHITE).or_text()?;
    let panels = figure.draw(root)?;
    root.present().or_text()?;
    Ok(panels)
}

fn render_svg(path: &Path, width: u32, height: u32, figure: &impl Draw) -> Result<Vec<PanelLayout>, PlotError> {
    let mut svg = String::new();
    let panels = {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        draw_on(&root, figure).map_err(|e| PlotError::Draw {
            path: path.to_path_buf(),
            message: e.message,
        })?
    };
    std::fs::write(path, svg).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(panels)
}

fn render_png(path: &Path, width: u32, height: u32, figure: &impl Draw) -> Result<Vec<PanelLayout>, PlotError> {
    let draw_error = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    let panels = {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        draw_on(&root, figure).map_err(|e| draw_error(e.message))?
    };
    let write_error = |source: std::io::Error| PlotError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(write_error)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let png_error = |e: png::EncodingError| match e {
        png::EncodingError::IoError(source) => write_error(source),
        other => draw_error(other.to_string()),
    };
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(&buf).map_err(png_error)?;
    writer.finish().map_err(png_error)?;
    Ok(panels)
}

/// A fully transparent-free colour with alpha, for fills.
pub(crate) fn fill(c: plotters::style::RGBColor, alpha: f64) -> plotters::style::ShapeStyle {
    c.mix(alpha).filled()
}
