//! Fonts and colours shared by all figures.

use std::sync::OnceLock;

use plotters::style::{FontStyle, RGBColor};

use crate::PlotError;

/// DejaVu Sans 2.37, unmodified (Bitstream Vera licence; see `assets/LICENSE-DejaVu.txt`).
/// Embedded so that text renders on a machine without any installed font or fontconfig.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family every text style uses; plotters' own default family, so default-styled labels
/// (tick labels) use the embedded font too.
pub(crate) const FAMILY: &str = "sans-serif";

/// The embedded font was refused by the font parser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the embedded font DejaVuSans.ttf could not be parsed")]
pub(crate) struct FontError;

/// Registers the embedded font with plotters (once per process).
pub(crate) fn register_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), FontError>> = OnceLock::new();
    (*REGISTERED.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).map_err(|_| FontError)))
        .map_err(|e| PlotError::Draw {
            path: std::path::PathBuf::from("(font)"),
            message: e.to_string(),
        })
}

/// Colours of the paths Σ1, Σ2, ... (the same in every figure). Neither pure blue nor red,
/// which the trajectory colour map uses, nor the green of the force arrows.
pub(crate) const PATH_COLORS: [RGBColor; 8] = [
    RGBColor(230, 130, 0),   // orange
    RGBColor(0, 150, 150),   // teal
    RGBColor(150, 90, 40),   // brown
    RGBColor(200, 60, 160),  // magenta
    RGBColor(120, 120, 0),   // olive
    RGBColor(90, 90, 90),    // grey
    RGBColor(80, 160, 230),  // sky
    RGBColor(170, 110, 200), // lilac
];

pub(crate) fn path_color(k: usize) -> RGBColor {
    PATH_COLORS[k % PATH_COLORS.len()]
}

/// The components x, y, z of a vector.
pub(crate) const XYZ_COLORS: [RGBColor; 3] = [RGBColor(200, 30, 30), RGBColor(30, 140, 30), RGBColor(30, 60, 200)];

/// The force arrows (the thesis's green).
pub(crate) const FORCE_COLOR: RGBColor = RGBColor(0, 160, 0);
/// The estimated external force in time series.
pub(crate) const ESTIMATE_COLOR: RGBColor = RGBColor(0, 160, 0);
/// The true (simulated) external force.
pub(crate) const TRUE_COLOR: RGBColor = RGBColor(0, 0, 0);
/// The ideal joint-torque-sensor projection.
pub(crate) const MEASURED_COLOR: RGBColor = RGBColor(150, 150, 150);
pub(crate) const OPERATOR_COLOR: RGBColor = RGBColor(30, 90, 200);
pub(crate) const DRILL_COLOR: RGBColor = RGBColor(150, 90, 40);

/// The trajectory where the controller is PFC (Path Switch) / the top of the colour map.
pub(crate) const HIGH: RGBColor = RGBColor(220, 0, 0);
/// The trajectory where the controller is TTC (Path Switch) / the bottom of the colour map.
pub(crate) const LOW: RGBColor = RGBColor(0, 0, 255);
/// A trajectory without a colouring signal.
pub(crate) const PLAIN: RGBColor = RGBColor(40, 40, 40);

/// The colour map of the weights (the thesis's blue = 0 to red = 1), linear in RGB.
pub(crate) fn weight_color(mu: f64) -> RGBColor {
    let m = if mu.is_finite() { mu.clamp(0.0, 1.0) } else { 0.0 };
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * m).round() as u8;
    RGBColor(mix(LOW.0, HIGH.0), mix(LOW.1, HIGH.1), mix(LOW.2, HIGH.2))
}

/// Shading of TTC transitions (Figures 5.10, 5.11).
pub(crate) const TRANSITION_SHADE: RGBColor = RGBColor(215, 215, 215);

/// Panels in the workspace figures.
pub(crate) const PANEL_FILL: RGBColor = RGBColor(190, 160, 110);
pub(crate) const PANEL_EDGE: RGBColor = RGBColor(110, 85, 50);

/// Text sizes, in pixels, for a figure `height` pixels high.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sizes {
    pub title: f64,
    pub label: f64,
    pub tick: f64,
    pub legend: f64,
    pub line: u32,
    pub thick: u32,
}

impl Sizes {
    pub(crate) fn for_size(width: u32, height: u32) -> Self {
        let s = f64::from(width.min(height * 4 / 3)) / 1600.0;
        let px = |base: f64| (base * s).max(9.0);
        Sizes {
            title: px(30.0),
            label: px(22.0),
            tick: px(19.0),
            legend: px(19.0),
            line: ((2.0 * s).round() as u32).max(1),
            thick: ((4.0 * s).round() as u32).max(2),
        }
    }
}
