//! Stacked time-series panels over a shared time axis, with a legend column on the right.

use plotters::{
    prelude::*,
    style::{
        text_anchor::{HPos, Pos, VPos},
        ShapeStyle,
    },
};

use crate::{
    canvas::{fill, text, titled, Area, DrawResult, OrText},
    layout::PanelLayout,
    series::{clipped_segments, decimate, finite_range, smooth, Segment},
    style::Sizes,
};

/// One curve; NaN values leave gaps.
pub(crate) struct Line {
    pub label: Option<String>,
    pub color: RGBColor,
    pub width: u32,
    pub dashed: bool,
    /// Draw `y` low-passed with a triangular window of this width [s] (see
    /// [`crate::series::smooth`]) over the raw trace in a light tint.
    pub smooth: Option<f64>,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
}

impl Line {
    pub(crate) fn new(label: impl Into<String>, color: RGBColor, width: u32, t: Vec<f64>, y: Vec<f64>) -> Self {
        Line {
            label: Some(label.into()),
            color,
            width,
            dashed: false,
            smooth: None,
            t,
            y,
        }
    }

    /// Low-passed over the raw trace (for signals with the spindle-frequency ripple).
    pub(crate) fn smoothed(mut self, width_s: f64) -> Self {
        self.smooth = Some(width_s);
        self
    }

    pub(crate) fn unlabelled(mut self) -> Self {
        self.label = None;
        self
    }

    pub(crate) fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// Shaded time spans over the whole height of a panel.
#[derive(Clone)]
pub(crate) struct Band {
    pub label: Option<String>,
    pub color: RGBColor,
    pub alpha: f64,
    pub spans: Vec<(f64, f64)>,
}

/// One panel: a y axis with its label (including the unit), curves and shaded spans.
pub(crate) struct Panel {
    pub name: String,
    pub lines: Vec<Line>,
    pub bands: Vec<Band>,
    pub y_range: Option<(f64, f64)>,
    /// Grey lines at the end of the legend.
    pub notes: Vec<String>,
}

impl Panel {
    pub(crate) fn new(name: impl Into<String>) -> Self {
        Panel {
            name: name.into(),
            lines: Vec::new(),
            bands: Vec::new(),
            y_range: None,
            notes: Vec::new(),
        }
    }

    pub(crate) fn note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    pub(crate) fn bands(mut self, bands: impl IntoIterator<Item = Band>) -> Self {
        self.bands.extend(bands);
        self
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    pub(crate) fn line(mut self, line: Line) -> Self {
        self.lines.push(line);
        self
    }

    pub(crate) fn lines(mut self, lines: impl IntoIterator<Item = Line>) -> Self {
        self.lines.extend(lines);
        self
    }

    pub(crate) fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    fn has_data(&self) -> bool {
        self.lines.iter().any(|l| l.y.iter().any(|v| v.is_finite()))
    }

    fn range(&self) -> (f64, f64) {
        if let Some(r) = self.y_range {
            return r;
        }
        let r = finite_range(self.lines.iter().flat_map(|l| l.y.iter().copied()));
        match r {
            None => (0.0, 1.0),
            Some((lo, hi)) => {
                // At least 1e-4 of the values' magnitude (and 1e-6), so that 5 ticks need no
                // more than 7 decimals or significant digits (and their labels differ).
                let min_span = (1e-4 * hi.abs().max(lo.abs())).max(1e-6);
                let (lo, hi) = if hi - lo < min_span {
                    let mid = 0.5 * (lo + hi);
                    (mid - 0.5 * min_span, mid + 0.5 * min_span)
                } else {
                    (lo, hi)
                };
                let pad = 0.06 * (hi - lo);
                (lo - pad, hi + pad)
            }
        }
    }
}

/// A figure of stacked panels.
pub(crate) struct TimeFigure {
    pub title: String,
    pub t_range: (f64, f64),
    pub panels: Vec<Panel>,
    /// Spans shaded in every panel (e.g. Path Switch transitions), listed in the first
    /// panel's legend.
    pub shade: Option<Band>,
}

/// Connected runs of clipped segments (a segment that starts where the previous ended
/// continues its piece).
fn join_segments(segments: &[Segment]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    for &(a, b) in segments {
        match out.last_mut() {
            Some(piece) if piece.last() == Some(&a) => piece.push(b),
            _ => out.push(vec![a, b]),
        }
    }
    out
}

/// A light tint of `c` for the raw trace under a smoothed one.
fn lighten(c: RGBColor) -> RGBColor {
    let f = |v: u8| (f64::from(v) + 0.7 * (255.0 - f64::from(v))).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// Tick label with as many decimals as the tick step needs.
pub(crate) fn tick_label(v: f64, span: f64, ticks: f64) -> String {
    let step = (span / ticks).abs();
    let prec = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        2
    };
    let s = format!("{v:.prec$}");
    // No "-0.00".
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

const Y_TICKS: usize = 5;
const T_TICKS: usize = 12;

/// Draws `fig` on `area`.
pub(crate) fn draw<DB: DrawingBackend>(
    area: &Area<DB>,
    fig: &TimeFigure,
    sizes: Sizes,
) -> DrawResult<Vec<PanelLayout>> {
    let w = area.dim_in_pixel().0;
    let body = titled(area, &fig.title, sizes)?;
    let legend_w = (f64::from(w) * 0.19) as u32;
    let (plots, legends) = body.split_horizontally(w - legend_w);
    let x_label_h = (sizes.tick * 1.8 + sizes.label * 1.9) as u32;
    let n = fig.panels.len().max(1) as u32;
    let body_h = body.dim_in_pixel().1;
    let panel_h = body_h.saturating_sub(x_label_h) / n;
    let breaks: Vec<u32> = (1..n).map(|i| i * panel_h).collect();
    let plot_areas = plots.split_by_breakpoints([] as [u32; 0], &breaks);
    let legend_areas = legends.split_by_breakpoints([] as [u32; 0], &breaks);
    let (t0, t1) = fig.t_range;
    let y_label_w = (sizes.tick * 5.0 + sizes.label * 1.9) as u32;
    let grid = RGBColor(225, 225, 225);
    let mut layouts = Vec::new();
    for (i, (panel, (pa, la))) in fig.panels.iter().zip(plot_areas.iter().zip(&legend_areas)).enumerate() {
        let last = i + 1 == fig.panels.len();
        let (y0, y1) = panel.range();
        let mut chart = ChartBuilder::on(pa)
            .margin_left((sizes.label * 0.3) as u32)
            .margin_top((sizes.tick * 0.6) as u32)
            .margin_right((sizes.tick * 1.2) as u32)
            .x_label_area_size(if last { x_label_h } else { 0 })
            .y_label_area_size(y_label_w)
            .build_cartesian_2d(t0..t1, y0..y1)
            .or_text()?;
        let y_fmt = |v: &f64| tick_label(*v, y1 - y0, Y_TICKS as f64);
        let t_fmt = |v: &f64| tick_label(*v, t1 - t0, T_TICKS as f64);
        let blank = |_: &f64| String::new();
        let mut mesh = chart.configure_mesh();
        mesh.label_style(text(sizes.tick))
            .axis_desc_style(text(sizes.label))
            .bold_line_style(grid)
            .light_line_style(TRANSPARENT)
            .y_labels(Y_TICKS)
            .x_labels(T_TICKS)
            .y_label_formatter(&y_fmt);
        if last {
            mesh.x_desc("t [s]").x_label_formatter(&t_fmt);
        } else {
            mesh.x_label_formatter(&blank);
        }
        mesh.draw().or_text()?;
        draw_y_desc(area, pa, &chart, &panel.name, sizes, (y0, y1))?;

        let bands: Vec<&Band> = fig.shade.iter().chain(&panel.bands).collect();
        for band in &bands {
            let style = fill(band.color, band.alpha);
            chart
                .draw_series(
                    band.spans
                        .iter()
                        .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], style)),
                )
                .or_text()?;
        }
        let plot_w = chart.plotting_area().dim_in_pixel().0 as usize;
        for line in &panel.lines {
            let (x_r, y_r) = ((t0, t1), (y0, y1));
            let smoothed = line.smooth.map(|w| smooth(&line.t, &line.y, w));
            let layers: Vec<(&[f64], RGBColor, u32)> = match &smoothed {
                Some(sm) => vec![
                    (&line.y, lighten(line.color), 1),
                    (sm.as_slice(), line.color, line.width),
                ],
                None => vec![(&line.y, line.color, line.width)],
            };
            for (y, color, width) in layers {
                let style: ShapeStyle = color.stroke_width(width);
                for run in decimate(&line.t, y, x_r, plot_w) {
                    if run.len() == 1 {
                        let p = run[0];
                        if (t0..=t1).contains(&p.0) && (y0..=y1).contains(&p.1) {
                            chart
                                .draw_series(std::iter::once(Circle::new(p, width, style.filled())))
                                .or_text()?;
                        }
                        continue;
                    }
                    let segments = clipped_segments(&run, x_r, y_r);
                    if line.dashed || width <= 1 {
                        // One-pixel lines have no joins to overshoot: draw connected pieces.
                        for piece in join_segments(&segments) {
                            if line.dashed {
                                let (dash, gap) = ((4 * width + 4) as i32, (3 * width + 3) as i32);
                                chart
                                    .draw_series(DashedLineSeries::new(piece, dash, gap, style))
                                    .or_text()?;
                            } else {
                                chart.draw_series(LineSeries::new(piece, style)).or_text()?;
                            }
                        }
                    } else {
                        chart
                            .draw_series(segments.iter().map(|&(a, b)| PathElement::new(vec![a, b], style)))
                            .or_text()?;
                    }
                }
            }
        }
        if !panel.has_data() {
            let (px, py) = chart.backend_coord(&((t0 + t1) / 2.0, (y0 + y1) / 2.0));
            area.draw(&Text::new(
                "no data",
                (px, py),
                text(sizes.label)
                    .color(&RGBColor(150, 150, 150))
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .or_text()?;
        }
        // Frame.
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t0, y0), (t1, y0), (t1, y1), (t0, y1), (t0, y0)],
                BLACK.stroke_width(1),
            )))
            .or_text()?;

        // Legend.
        let entries: Vec<LegendEntry> = bands
            .iter()
            .filter(|b| i == 0 || !fig.shade.as_ref().is_some_and(|s| std::ptr::eq(s, **b)))
            .filter_map(|b| {
                b.label.as_ref().map(|l| LegendEntry::Fill {
                    label: l.clone(),
                    color: b.color,
                    alpha: b.alpha,
                })
            })
            .chain(panel.lines.iter().filter_map(|l| {
                l.label.as_ref().map(|label| LegendEntry::Line {
                    label: label.clone(),
                    color: l.color,
                    width: l.width,
                    dashed: l.dashed,
                })
            }))
            .chain(panel.notes.iter().map(|n| LegendEntry::Note(n.clone())))
            .collect();
        draw_legend(la, &entries, sizes, (sizes.tick * 0.6) as i32 + 4)?;

        let (px_left, px_bottom) = chart.backend_coord(&(t0, y0));
        let (px_right, px_top) = chart.backend_coord(&(t1, y1));
        layouts.push(PanelLayout {
            name: panel.name.clone(),
            x_range: (t0, t1),
            y_range: (y0, y1),
            px_left: f64::from(px_left),
            px_right: f64::from(px_right),
            px_bottom: f64::from(px_bottom),
            px_top: f64::from(px_top),
        });
    }
    Ok(layouts)
}

/// The y-axis label, rotated, at the left edge of `panel_area`, shrunk to fit the plot's
/// height. (Drawn here rather than by plotters: with the `ab_glyph` font backend plotters
/// places rotated text half a line too far left, off the image.)
fn draw_y_desc<DB: DrawingBackend>(
    area: &Area<DB>,
    panel_area: &Area<DB>,
    chart: &ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    desc: &str,
    sizes: Sizes,
    (y0, y1): (f64, f64),
) -> DrawResult<()> {
    let (_, bottom) = chart.backend_coord(&(0.0, y0));
    let (_, top) = chart.backend_coord(&(0.0, y1));
    let avail = f64::from((bottom - top).abs()) * 0.95;
    let mut size = sizes.label;
    let (tw, _) = area.estimate_text_size(desc, &text(size)).or_text()?;
    if f64::from(tw) > avail && tw > 0 {
        size = (size * avail / f64::from(tw)).max(8.0);
    }
    let x = panel_area.get_base_pixel().0 + (size * 0.45) as i32 + 2;
    area.draw(&Text::new(
        desc.to_string(),
        (x, (top + bottom) / 2),
        text(size)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .or_text()
}

/// A legend entry.
pub(crate) enum LegendEntry {
    Line {
        label: String,
        color: RGBColor,
        width: u32,
        dashed: bool,
    },
    Fill {
        label: String,
        color: RGBColor,
        alpha: f64,
    },
    /// A heading or note in grey.
    Note(String),
}

/// Draws `entries` top-down in `area`, starting `top` pixels below its top edge.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &Area<DB>,
    entries: &[LegendEntry],
    sizes: Sizes,
    top: i32,
) -> DrawResult<()> {
    let row = (sizes.legend * 1.45) as i32;
    let sample = (sizes.legend * 1.6) as i32;
    let x0 = (sizes.legend * 0.5) as i32;
    let (_, h) = area.dim_in_pixel();
    for (k, e) in entries.iter().enumerate() {
        let y = top + row / 2 + k as i32 * row;
        if y + row / 2 > h as i32 {
            break;
        }
        let label_x = x0 + sample + (sizes.legend * 0.5) as i32;
        let label = match e {
            LegendEntry::Line {
                label,
                color,
                width,
                dashed,
            } => {
                let style = color.stroke_width(*width);
                if *dashed {
                    let third = sample / 3;
                    area.draw(&PathElement::new(vec![(x0, y), (x0 + third, y)], style))
                        .or_text()?;
                    area.draw(&PathElement::new(vec![(x0 + 2 * third, y), (x0 + sample, y)], style))
                        .or_text()?;
                } else {
                    area.draw(&PathElement::new(vec![(x0, y), (x0 + sample, y)], style))
                        .or_text()?;
                }
                label.as_str()
            }
            LegendEntry::Fill { label, color, alpha } => {
                let half = (sizes.legend * 0.45) as i32;
                area.draw(&Rectangle::new(
                    [(x0, y - half), (x0 + sample, y + half)],
                    fill(*color, *alpha),
                ))
                .or_text()?;
                label.as_str()
            }
            LegendEntry::Note(label) => {
                area.draw(&Text::new(
                    label.clone(),
                    (x0, y),
                    text(sizes.legend)
                        .color(&RGBColor(90, 90, 90))
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .or_text()?;
                continue;
            }
        };
        area.draw(&Text::new(
            label.to_string(),
            (label_x, y),
            text(sizes.legend).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .or_text()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{tick_label, Panel};
    use plotters::style::RGBColor;

    #[test]
    fn tick_labels_never_repeat() {
        use plotters::coord::{ranged1d::Ranged, types::RangedCoordf64};
        // Ranges from the degenerate (a signal constant to 1e-10) to the wide, near 0 and far
        // from it: the panel range and plotters' tick values give distinct labels.
        for centre in [0.0, 0.019963, -3.5, 1234.5] {
            for span in [0.0, 1e-12, 1e-10, 1e-8, 1e-6, 1e-3, 0.5, 100.0] {
                let panel = Panel::new("x").line(super::Line::new(
                    "l",
                    RGBColor(0, 0, 0),
                    1,
                    vec![0.0, 1.0, 2.0],
                    vec![centre, centre + span, centre + span / 2.0],
                ));
                let (y0, y1) = panel.range();
                let ticks = RangedCoordf64::from(y0..y1).key_points(super::Y_TICKS);
                let labels: Vec<String> = ticks
                    .iter()
                    .map(|v| tick_label(*v, y1 - y0, super::Y_TICKS as f64))
                    .collect();
                let mut unique = labels.clone();
                unique.dedup();
                assert!(ticks.len() >= 2, "{centre} {span}: {ticks:?}");
                assert_eq!(unique, labels, "repeated labels for {centre} + [0, {span}]: {labels:?}");
                assert!(labels.iter().all(|l| l.len() <= 10), "{labels:?}");
            }
        }
    }

    #[test]
    fn tick_labels_have_enough_decimals() {
        assert_eq!(tick_label(0.25, 1.0, 5.0), "0.2"); // step 0.2: one decimal, rounded
        assert_eq!(tick_label(12.0, 60.0, 12.0), "12");
        assert_eq!(tick_label(0.004, 0.01, 5.0), "0.004");
        assert_eq!(tick_label(-0.0001, 1.0, 5.0), "0.0");
    }
}
