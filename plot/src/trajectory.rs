//! The TCP trajectory in the workspace: a 3D view and the projections onto the xy, xz and yz
//! planes (Figures 5.2, 5.3, 5.5, 5.9).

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
    record::{norm3, Mode, Recording},
    series::{finite_range, Holder},
    style::{self, Sizes},
    timeseries::{draw_legend, tick_label, LegendEntry},
    PlotOptions,
};

/// How the trajectory is coloured.
pub(crate) enum Colouring {
    /// By a weight in [0, 1] (blue = 0, red = 1).
    Weight {
        symbol: &'static str,
        values: Vec<f64>,
    },
    /// By the acting controller (Path Switch): `true` = TTC (transition).
    Controller {
        ttc: Vec<bool>,
    },
    Plain,
}

impl Colouring {
    fn key(&self, i: usize) -> i32 {
        match self {
            Colouring::Weight { values, .. } => {
                let v = values.get(i).copied().unwrap_or(f64::NAN);
                if v.is_finite() {
                    (v.clamp(0.0, 1.0) * 64.0).round() as i32
                } else {
                    -1
                }
            }
            Colouring::Controller { ttc } => i32::from(ttc.get(i).copied().unwrap_or(false)),
            Colouring::Plain => 0,
        }
    }

    fn color(&self, key: i32) -> RGBColor {
        match self {
            Colouring::Weight { .. } if key < 0 => style::PLAIN,
            Colouring::Weight { .. } => style::weight_color(f64::from(key) / 64.0),
            Colouring::Controller { .. } if key == 1 => style::LOW,
            Colouring::Controller { .. } => style::HIGH,
            Colouring::Plain => style::PLAIN,
        }
    }
}

/// The data of the figure.
pub(crate) struct Trajectory {
    pub title: String,
    /// Decimated TCP positions.
    pub pos: Vec<[f64; 3]>,
    pub colouring: Colouring,
    pub paths: Vec<(String, RGBColor, Vec<[f64; 3]>)>,
    pub panels: Vec<[[f64; 3]; 4]>,
    /// Force arrows: application point and force [N].
    pub arrows: Vec<([f64; 3], [f64; 3])>,
    pub arrow_label: &'static str,
}

/// The most trajectory points drawn (a 60 s run at 1 kHz has 60 000).
const MAX_POINTS: usize = 6000;

impl Trajectory {
    /// Assembles the figure's data, or `None` without TCP positions.
    pub(crate) fn from_recording(rec: &Recording, mode: Option<Mode>, opts: &PlotOptions) -> Option<Self> {
        let tcp = &rec.tcp;
        if tcp.t.is_empty() {
            return None;
        }
        let stride = tcp.t.len().div_ceil(MAX_POINTS).max(1);
        let idx: Vec<usize> = (0..tcp.t.len())
            .step_by(stride)
            .chain(std::iter::once(tcp.t.len() - 1))
            .collect();
        let pos: Vec<[f64; 3]> = idx.iter().map(|&i| tcp.pos[i]).collect();
        let ctrl = &rec.controller;
        let mut holder = Holder::new(&ctrl.t);
        let at: Vec<Option<usize>> = idx.iter().map(|&i| holder.at(tcp.t[i])).collect();
        let colouring = if ctrl.t.is_empty() {
            Colouring::Plain
        } else {
            match mode {
                Some(Mode::PathSwitch) => Colouring::Controller {
                    ttc: at.iter().map(|j| j.is_some_and(|j| ctrl.in_transition[j])).collect(),
                },
                Some(Mode::OrientationSnap) => Colouring::Weight {
                    symbol: "μ_r",
                    values: at.iter().map(|j| j.map_or(f64::NAN, |j| ctrl.mu_r[j])).collect(),
                },
                Some(Mode::SnapIn | Mode::PathFollowing) => Colouring::Weight {
                    symbol: "μ",
                    values: at.iter().map(|j| j.map_or(f64::NAN, |j| ctrl.mu[j])).collect(),
                },
                _ => Colouring::Plain,
            }
        };
        let (paths, panels) = match &rec.setup {
            Some(s) => (
                s.path_points
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| !p.is_empty())
                    .map(|(k, p)| (rec.path_label(k), style::path_color(k), p.clone()))
                    .collect(),
                s.panels.iter().filter_map(|p| p.corners()).collect(),
            ),
            None => (Vec::new(), Vec::new()),
        };
        // Force arrows: the estimated force, every `period` where it exceeds the threshold.
        let w = &rec.wrenches;
        let mut arrows = Vec::new();
        let mut next = f64::NEG_INFINITY;
        let mut tcp_at = Holder::new(&tcp.t);
        for (i, &t) in w.t.iter().enumerate() {
            if t < next {
                continue;
            }
            let e = w.estimated[i];
            let f = [e[0], e[1], e[2]];
            if norm3(f) > opts.force_arrow_threshold {
                if let Some(j) = tcp_at.at(t) {
                    arrows.push((tcp.pos[j], f));
                    next = t + opts.force_arrow_period;
                }
            }
        }
        let title = match (&rec.setup, mode) {
            (Some(s), Some(m)) if !s.scenario.is_empty() => format!("TCP trajectory — {} ({})", m.title(), s.scenario),
            (_, Some(m)) => format!("TCP trajectory — {}", m.title()),
            _ => "TCP trajectory".to_string(),
        };
        Some(Trajectory {
            title,
            pos,
            colouring,
            paths,
            panels,
            arrows,
            arrow_label: "f_est,t",
        })
    }

    /// The bounding box of everything drawn, padded, as (min, max) per axis.
    fn bounds(&self) -> [(f64, f64); 3] {
        let pts = || {
            self.pos
                .iter()
                .chain(self.paths.iter().flat_map(|p| p.2.iter()))
                .chain(self.panels.iter().flat_map(|c| c.iter()))
        };
        let mut b = [(0.0, 1.0); 3];
        for (axis, bound) in b.iter_mut().enumerate() {
            if let Some((lo, hi)) = finite_range(pts().map(|p| p[axis])) {
                *bound = (lo, hi);
            }
        }
        let span = b.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max).max(0.05);
        for bound in &mut b {
            let pad = 0.05 * span;
            *bound = (bound.0 - pad, bound.1 + pad);
        }
        b
    }

    /// Arrow length per newton [m/N]: the largest arrow is 12% of the largest extent.
    fn arrow_scale(&self, bounds: &[(f64, f64); 3]) -> f64 {
        let span = bounds.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max);
        let fmax = self.arrows.iter().map(|a| norm3(a.1)).fold(0.0, f64::max);
        if fmax > 0.0 {
            0.12 * span / fmax
        } else {
            0.0
        }
    }

    /// Runs of consecutive points with the same colour (each run starts at the previous run's
    /// last point, so the line is continuous).
    fn coloured_runs(&self) -> Vec<(RGBColor, Vec<[f64; 3]>)> {
        let mut runs: Vec<(i32, Vec<[f64; 3]>)> = Vec::new();
        for (i, p) in self.pos.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                runs.push((i32::MIN, Vec::new()));
                continue;
            }
            let key = self.colouring.key(i);
            match runs.last_mut() {
                Some((k, run)) if *k == key => run.push(*p),
                Some((_, run)) => {
                    let start = run.last().copied();
                    runs.push((key, start.into_iter().chain(std::iter::once(*p)).collect()));
                }
                None => runs.push((key, vec![*p])),
            }
        }
        runs.into_iter()
            .filter(|(k, r)| *k != i32::MIN && !r.is_empty())
            .map(|(k, r)| (self.colouring.color(k), r))
            .collect()
    }
}

/// A projection onto a coordinate plane: the two axes shown.
#[derive(Clone, Copy)]
struct Plane {
    name: &'static str,
    a: usize,
    b: usize,
}

const AXIS_NAMES: [&str; 3] = ["x [m]", "y [m]", "z [m]"];

/// Draws the figure.
pub(crate) fn draw<DB: DrawingBackend>(
    area: &Area<DB>,
    traj: &Trajectory,
    sizes: Sizes,
) -> DrawResult<Vec<PanelLayout>> {
    let (w, _) = area.dim_in_pixel();
    let body = titled(area, &traj.title, sizes)?;
    let legend_w = (f64::from(w) * 0.2) as u32;
    let (grid, legend) = body.split_horizontally(w - legend_w);
    let cells = grid.split_evenly((2, 2));
    let bounds = traj.bounds();
    let scale = traj.arrow_scale(&bounds);
    let runs = traj.coloured_runs();

    draw_3d(&cells[0], traj, &runs, &bounds, scale, sizes)?;
    let planes = [
        Plane { name: "xy", a: 0, b: 1 },
        Plane { name: "xz", a: 0, b: 2 },
        Plane { name: "yz", a: 1, b: 2 },
    ];
    let mut layouts = Vec::new();
    for (cell, plane) in cells[1..].iter().zip(planes) {
        layouts.push(draw_projection(cell, traj, &runs, &bounds, scale, plane, sizes)?);
    }

    // Legend.
    let mut entries = Vec::new();
    for (label, color, _) in &traj.paths {
        entries.push(LegendEntry::Line {
            label: label.clone(),
            color: *color,
            width: sizes.thick,
            dashed: false,
        });
    }
    if !traj.panels.is_empty() {
        entries.push(LegendEntry::Fill {
            label: "panel".into(),
            color: style::PANEL_FILL,
            alpha: 0.5,
        });
    }
    if !traj.arrows.is_empty() && scale > 0.0 {
        let reference = nice_force(0.05 / scale);
        entries.push(LegendEntry::Line {
            label: format!(
                "{} ({reference:.0} N ≙ {:.0} mm)",
                traj.arrow_label,
                reference * scale * 1000.0
            ),
            color: style::FORCE_COLOR,
            width: sizes.line,
            dashed: false,
        });
    }
    match &traj.colouring {
        Colouring::Controller { .. } => {
            entries.push(LegendEntry::Line {
                label: "TCP, PFC active".into(),
                color: style::HIGH,
                width: sizes.line,
                dashed: false,
            });
            entries.push(LegendEntry::Line {
                label: "TCP, TTC (transition)".into(),
                color: style::LOW,
                width: sizes.line,
                dashed: false,
            });
        }
        Colouring::Plain => entries.push(LegendEntry::Line {
            label: "TCP".into(),
            color: style::PLAIN,
            width: sizes.line,
            dashed: false,
        }),
        Colouring::Weight { .. } => {}
    }
    entries.push(LegendEntry::Note("○ start   ● end".into()));
    let top = (sizes.legend * 1.0) as i32;
    draw_legend(&legend, &entries, sizes, top)?;
    if let Colouring::Weight { symbol, .. } = &traj.colouring {
        let row = (sizes.legend * 1.45) as i32;
        let y = top + row * (entries.len() as i32 + 1);
        draw_colour_bar(&legend, symbol, y, sizes)?;
    }
    Ok(layouts)
}

/// A round force [N] near `f`.
fn nice_force(f: f64) -> f64 {
    if !(f.is_finite() && f > 0.0) {
        return 10.0;
    }
    let e = 10f64.powf(f.log10().floor());
    let m = f / e;
    let m = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    m * e
}

fn draw_colour_bar<DB: DrawingBackend>(area: &Area<DB>, symbol: &str, top: i32, sizes: Sizes) -> DrawResult<()> {
    let (_, h) = area.dim_in_pixel();
    let x0 = (sizes.legend * 0.5) as i32;
    let bar_w = (sizes.legend * 1.6) as i32;
    let bar_h = ((h as i32 - top) / 2).clamp(40, 400);
    area.draw(&Text::new(
        format!("TCP coloured by {symbol}"),
        (x0, top),
        text(sizes.legend).pos(Pos::new(HPos::Left, VPos::Center)),
    ))
    .or_text()?;
    let y0 = top + (sizes.legend * 1.2) as i32;
    for k in 0..bar_h {
        let mu = 1.0 - f64::from(k) / f64::from(bar_h - 1);
        area.draw(&PathElement::new(
            vec![(x0, y0 + k), (x0 + bar_w, y0 + k)],
            style::weight_color(mu).stroke_width(1),
        ))
        .or_text()?;
    }
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + bar_w, y0 + bar_h)],
        BLACK.stroke_width(1),
    ))
    .or_text()?;
    for k in 0..=4 {
        let mu = f64::from(k) / 4.0;
        let y = y0 + ((1.0 - mu) * f64::from(bar_h - 1)).round() as i32;
        area.draw(&PathElement::new(
            vec![(x0 + bar_w, y), (x0 + bar_w + 6, y)],
            BLACK.stroke_width(1),
        ))
        .or_text()?;
        area.draw(&Text::new(
            format!("{mu:.2}"),
            (x0 + bar_w + 10, y),
            text(sizes.tick).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .or_text()?;
    }
    Ok(())
}

/// Arrow shaft and head in a plane, as polylines in data coordinates.
fn arrow_2d(p: (f64, f64), f: (f64, f64), scale: f64) -> Option<[Vec<(f64, f64)>; 2]> {
    let d = (f.0 * scale, f.1 * scale);
    let len = (d.0 * d.0 + d.1 * d.1).sqrt();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let tip = (p.0 + d.0, p.1 + d.1);
    let (ux, uy) = (d.0 / len, d.1 / len);
    let head = 0.3 * len;
    let (c, s) = (0.45f64.cos(), 0.45f64.sin());
    let left = (tip.0 - head * (ux * c - uy * s), tip.1 - head * (uy * c + ux * s));
    let right = (tip.0 - head * (ux * c + uy * s), tip.1 - head * (uy * c - ux * s));
    Some([vec![p, tip], vec![left, tip, right]])
}

fn draw_projection<DB: DrawingBackend>(
    cell: &Area<DB>,
    traj: &Trajectory,
    runs: &[(RGBColor, Vec<[f64; 3]>)],
    bounds: &[(f64, f64); 3],
    scale: f64,
    plane: Plane,
    sizes: Sizes,
) -> DrawResult<PanelLayout> {
    let (a, b) = (plane.a, plane.b);
    let builder = |xr: (f64, f64), yr: (f64, f64)| {
        ChartBuilder::on(cell)
            .caption(
                format!("{} projection", plane.name),
                text(sizes.label).pos(Pos::new(HPos::Center, VPos::Top)),
            )
            .margin((sizes.tick * 0.8) as u32)
            .x_label_area_size((sizes.tick * 1.6 + sizes.label * 1.6) as u32)
            .y_label_area_size((sizes.tick * 4.0 + sizes.label * 1.6) as u32)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
    };
    // Equal scale on both axes: build once to learn the plotting area's size.
    let (pw, ph) = builder(bounds[a], bounds[b]).or_text()?.plotting_area().dim_in_pixel();
    let (xr, yr) = equal_aspect(bounds[a], bounds[b], pw, ph);
    let mut chart = builder(xr, yr).or_text()?;
    let x_fmt = |v: &f64| tick_label(*v, xr.1 - xr.0, 6.0);
    let y_fmt = |v: &f64| tick_label(*v, yr.1 - yr.0, 6.0);
    chart
        .configure_mesh()
        .x_desc(AXIS_NAMES[a])
        .y_desc(AXIS_NAMES[b])
        .label_style(text(sizes.tick))
        .axis_desc_style(text(sizes.label))
        .bold_line_style(RGBColor(228, 228, 228))
        .light_line_style(TRANSPARENT)
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .draw()
        .or_text()?;
    let pr = |p: &[f64; 3]| (p[a], p[b]);
    draw_scene(&mut chart, traj, runs, sizes, pr)?;
    let arrow_style: ShapeStyle = style::FORCE_COLOR.stroke_width(sizes.line);
    for (p, f) in &traj.arrows {
        if let Some(parts) = arrow_2d((p[a], p[b]), (f[a], f[b]), scale) {
            chart
                .draw_series(parts.into_iter().map(|l| PathElement::new(l, arrow_style)))
                .or_text()?;
        }
    }
    draw_ends(&mut chart, traj, sizes, pr)?;
    let (px_left, px_bottom) = chart.backend_coord(&(xr.0, yr.0));
    let (px_right, px_top) = chart.backend_coord(&(xr.1, yr.1));
    Ok(PanelLayout {
        name: plane.name.to_string(),
        x_range: xr,
        y_range: yr,
        px_left: f64::from(px_left),
        px_right: f64::from(px_right),
        px_bottom: f64::from(px_bottom),
        px_top: f64::from(px_top),
    })
}

/// The panels (filled, outlined), the paths and the trajectory's runs, in the chart's
/// coordinates `at(p)` of a base-frame point `p` (a projection or the 3D view).
fn draw_scene<DB, CT, P>(
    chart: &mut ChartContext<'_, DB, CT>,
    traj: &Trajectory,
    runs: &[(RGBColor, Vec<[f64; 3]>)],
    sizes: Sizes,
    at: impl Fn(&[f64; 3]) -> P,
) -> DrawResult<()>
where
    DB: DrawingBackend,
    CT: CoordTranslate<From = P>,
    P: Clone + 'static,
{
    for corners in &traj.panels {
        let poly: Vec<P> = corners.iter().map(&at).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                poly.clone(),
                fill(style::PANEL_FILL, 0.45),
            )))
            .or_text()?;
        let mut outline = poly;
        outline.push(outline[0].clone());
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline,
                style::PANEL_EDGE.stroke_width(1),
            )))
            .or_text()?;
    }
    for (_, color, pts) in &traj.paths {
        chart
            .draw_series(std::iter::once(PathElement::new(
                pts.iter().map(&at).collect::<Vec<_>>(),
                color.stroke_width(sizes.thick),
            )))
            .or_text()?;
    }
    for (color, run) in runs {
        chart
            .draw_series(std::iter::once(PathElement::new(
                run.iter().map(&at).collect::<Vec<_>>(),
                color.stroke_width(sizes.line),
            )))
            .or_text()?;
    }
    Ok(())
}

fn draw_ends<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    traj: &Trajectory,
    sizes: Sizes,
    pr: impl Fn(&[f64; 3]) -> (f64, f64),
) -> DrawResult<()> {
    let r = sizes.thick + 3;
    let finite = |p: &&[f64; 3]| p.iter().all(|v| v.is_finite());
    if let Some(p) = traj.pos.iter().find(finite) {
        chart
            .draw_series(std::iter::once(Circle::new(pr(p), r, BLACK.stroke_width(2))))
            .or_text()?;
    }
    if let Some(p) = traj.pos.iter().rev().find(finite) {
        chart
            .draw_series(std::iter::once(Circle::new(pr(p), r, BLACK.filled())))
            .or_text()?;
    }
    Ok(())
}

/// Widens `x` or `y` so that one metre has the same number of pixels on both axes.
fn equal_aspect(x: (f64, f64), y: (f64, f64), pw: u32, ph: u32) -> ((f64, f64), (f64, f64)) {
    let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
    let s = ((x.1 - x.0) / pw).max((y.1 - y.0) / ph);
    let widen = |r: (f64, f64), px: f64| {
        let c = (r.0 + r.1) / 2.0;
        (c - s * px / 2.0, c + s * px / 2.0)
    };
    (widen(x, pw), widen(y, ph))
}

fn draw_3d<DB: DrawingBackend>(
    cell: &Area<DB>,
    traj: &Trajectory,
    runs: &[(RGBColor, Vec<[f64; 3]>)],
    bounds: &[(f64, f64); 3],
    scale: f64,
    sizes: Sizes,
) -> DrawResult<()> {
    // A cube, so that the view is undistorted.
    let half = bounds.iter().map(|(lo, hi)| (hi - lo) / 2.0).fold(0.0, f64::max);
    let c = bounds.map(|(lo, hi)| (lo + hi) / 2.0);
    let r = |k: usize| (c[k] - half)..(c[k] + half);
    // plotters' 3D y axis points up. The robot's (x, y, z) go to plotters' (y, z, x): a cyclic
    // permutation of (x, z, y), which alone would mirror the view (plotters' frame is
    // left-handed in that sense).
    let mut chart = ChartBuilder::on(cell)
        .caption("3D view", text(sizes.label).pos(Pos::new(HPos::Center, VPos::Top)))
        .margin((sizes.tick * 1.5) as u32)
        .build_cartesian_3d(r(1), r(2), r(0))
        .or_text()?;
    chart.with_projection(|mut pb| {
        pb.yaw = 0.75;
        pb.pitch = 0.45;
        pb.scale = 0.78;
        pb.into_matrix()
    });
    let span = 2.0 * half;
    let fmt = |v: &f64| tick_label(*v, span, 4.0);
    chart
        .configure_axes()
        .label_style(text(sizes.tick * 0.85))
        .light_grid_style(RGBColor(240, 240, 240))
        .bold_grid_style(RGBColor(215, 215, 215))
        .max_light_lines(1)
        .x_labels(4)
        .y_labels(4)
        .z_labels(4)
        .x_formatter(&fmt)
        .y_formatter(&fmt)
        .z_formatter(&fmt)
        .draw()
        .or_text()?;
    let p3 = |p: &[f64; 3]| (p[1], p[2], p[0]);
    draw_scene(&mut chart, traj, runs, sizes, p3)?;
    let arrow_style: ShapeStyle = style::FORCE_COLOR.stroke_width(sizes.line);
    for (p, f) in &traj.arrows {
        let tip = [0, 1, 2].map(|k| p[k] + scale * f[k]);
        chart
            .draw_series(std::iter::once(PathElement::new(vec![p3(p), p3(&tip)], arrow_style)))
            .or_text()?;
        chart
            .draw_series(std::iter::once(Circle::new(
                p3(&tip),
                sizes.line + 1,
                style::FORCE_COLOR.filled(),
            )))
            .or_text()?;
    }
    let finite = |p: &&[f64; 3]| p.iter().all(|v| v.is_finite());
    let rad = sizes.thick + 3;
    if let Some(p) = traj.pos.iter().find(finite) {
        chart
            .draw_series(std::iter::once(Circle::new(p3(p), rad, BLACK.stroke_width(2))))
            .or_text()?;
    }
    if let Some(p) = traj.pos.iter().rev().find(finite) {
        chart
            .draw_series(std::iter::once(Circle::new(p3(p), rad, BLACK.filled())))
            .or_text()?;
    }
    // Axis names beside the edges that carry the tick labels. plotters picks those edges from
    // the projection alone (the box is a cube), so for the fixed yaw and pitch above they are:
    // plotters x (robot y) along (y min, z max), plotters z (robot x) along (x max, y min),
    // plotters y (robot z) along (x min, z max); the names sit outside those edges.
    let label = text(sizes.label).pos(Pos::new(HPos::Center, VPos::Center));
    let k = 1.4 * half;
    let names = [
        ("y", (c[1], c[2] - k, c[0] + k)),
        ("x", (c[1] + k, c[2] - k, c[0])),
        ("z", (c[1] - k, c[2], c[0] + k)),
    ];
    for (name, at) in names {
        chart
            .draw_series(std::iter::once(Text::new(name, at, label.clone())))
            .or_text()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_gives_equal_metres_per_pixel() {
        let (x, y) = equal_aspect((0.0, 1.0), (0.0, 0.1), 500, 250);
        let sx = (x.1 - x.0) / 500.0;
        let sy = (y.1 - y.0) / 250.0;
        assert!((sx - sy).abs() < 1e-12);
        assert!(x.0 <= 0.0 && x.1 >= 1.0 && y.0 <= 0.0 && y.1 >= 0.1);
    }

    #[test]
    fn nice_forces() {
        assert_eq!(nice_force(13.0), 10.0);
        assert_eq!(nice_force(2.4), 2.0);
        assert_eq!(nice_force(42.0), 50.0);
        assert_eq!(nice_force(0.0), 10.0);
    }
}
