//! Where the figures' panels lie in the image, for callers who overlay or check them.

/// One panel (a chart with its own axes) of a written figure.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelLayout {
    /// What the panel shows, e.g. `"xz"` for the xz projection or the y-axis label.
    pub name: String,
    /// The data range of the horizontal axis (`x_range.0` is at the left; `y_range.0` is at the
    /// bottom).
    pub x_range: (f64, f64),
    /// The data range of the vertical axis.
    pub y_range: (f64, f64),
    /// Pixel column of `x_range.0` (image pixels).
    pub px_left: f64,
    /// Pixel column of `x_range.1`.
    pub px_right: f64,
    /// Pixel row of `y_range.0` (bottom).
    pub px_bottom: f64,
    /// Pixel row of `y_range.1` (top).
    pub px_top: f64,
}

impl PanelLayout {
    /// The image pixel `(column, row)` at which the data point `(x, y)` is drawn (within a
    /// pixel: plotters rounds).
    pub fn to_pixel(&self, x: f64, y: f64) -> (f64, f64) {
        let fx = (x - self.x_range.0) / (self.x_range.1 - self.x_range.0);
        let fy = (y - self.y_range.0) / (self.y_range.1 - self.y_range.0);
        (
            self.px_left + fx * (self.px_right - self.px_left),
            self.px_bottom + fy * (self.px_top - self.px_bottom),
        )
    }

    /// Whether the pixel `(column, row)` lies inside the plotting area.
    pub fn contains_pixel(&self, col: f64, row: f64) -> bool {
        let (l, r) = (self.px_left.min(self.px_right), self.px_left.max(self.px_right));
        let (t, b) = (self.px_top.min(self.px_bottom), self.px_top.max(self.px_bottom));
        (l..=r).contains(&col) && (t..=b).contains(&row)
    }
}

/// The layout of one written figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureLayout {
    /// Which figure.
    pub figure: crate::Figure,
    /// The file it was written to.
    pub path: std::path::PathBuf,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Its panels, in drawing order.
    pub panels: Vec<PanelLayout>,
}

impl FigureLayout {
    /// The panel named `name`.
    pub fn panel(&self, name: &str) -> Option<&PanelLayout> {
        self.panels.iter().find(|p| p.name == name)
    }
}
