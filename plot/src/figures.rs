//! The time-series figures: which signals each shows, assembled from a [`Recording`].

use plotters::style::RGBColor;

use crate::{
    record::{DrillPhase, Mode, Recording},
    series::{norms, spans, Holder},
    style::{self, Sizes},
    timeseries::{Band, Line, Panel, TimeFigure},
};

/// Why a figure was not drawn.
pub(crate) type Skip = String;

/// A weight is "selected" above this (the thesis's `μ_i ≈ 1`; `ControllerMsg::active` uses
/// 0.5 too).
const SELECTED: f64 = 0.5;
/// The thesis's subplots 4 and 5 of Figure 5.8 show errors only where `μ_i > 0.95`.
const LOCKED: f64 = 0.95;
/// Width of the low-pass drawn over forces with the spindle-frequency ripple [s]: a 100 ms
/// triangular window leaves 2 % of a 23 Hz (1400 rpm) ripple and keeps steps where they are.
const RIPPLE_WINDOW_S: f64 = 0.1;

fn missing(topic: &str) -> Skip {
    format!("the recording has no {topic} messages")
}

fn mask(y: &[f64], keep: impl Fn(usize) -> bool) -> Vec<f64> {
    y.iter()
        .enumerate()
        .map(|(i, &v)| if keep(i) { v } else { f64::NAN })
        .collect()
}

fn title(rec: &Recording, what: &str, fig: &str) -> String {
    match rec
        .setup
        .as_ref()
        .map(|s| s.scenario.as_str())
        .filter(|s| !s.is_empty())
    {
        Some(s) => format!("{what} — {s} (cf. thesis Fig. {fig})"),
        None => format!("{what} (cf. thesis Fig. {fig})"),
    }
}

/// The spans in which the controller is in a TTC transition.
fn transitions(rec: &Recording) -> Vec<(f64, f64)> {
    let c = &rec.controller;
    spans(&c.t, |i| c.in_transition[i])
}

fn transition_band(rec: &Recording) -> Option<Band> {
    let s = transitions(rec);
    (!s.is_empty()).then(|| Band {
        label: Some("TTC (transition)".into()),
        color: style::TRANSITION_SHADE,
        alpha: 1.0,
        spans: s,
    })
}

/// The active path at each `/controller/paths` sample: the controller's `active` (held),
/// else the path with the largest weight above 0.5.
fn active_per_paths_sample(rec: &Recording) -> Vec<Option<usize>> {
    let p = &rec.paths;
    let c = &rec.controller;
    let mut holder = Holder::new(&c.t);
    (0..p.t.len())
        .map(|i| {
            if !c.t.is_empty() {
                return holder.at(p.t[i]).and_then(|j| c.active[j]);
            }
            p.mu.cols
                .iter()
                .enumerate()
                .filter(|(_, col)| col[i] > SELECTED)
                .max_by(|a, b| a.1[i].total_cmp(&b.1[i]))
                .map(|(k, _)| k)
        })
        .collect()
}

/// Lines of `y_k` (one per path) where path `k` is the active one.
fn per_active_path(
    rec: &Recording,
    active: &[Option<usize>],
    width: u32,
    y: impl Fn(usize) -> Option<Vec<f64>>,
) -> Vec<Line> {
    let t = &rec.paths.t;
    (0..rec.paths.n_paths())
        .filter_map(|k| {
            let v = y(k)?;
            let v = mask(&v, |i| active[i] == Some(k));
            v.iter()
                .any(|x| x.is_finite())
                .then(|| Line::new(rec.path_label(k), style::path_color(k), width, t.clone(), v))
        })
        .collect()
}

fn transversal(rec: &Recording, k: usize, scale: f64) -> Option<Vec<f64>> {
    let (perp, bin) = (rec.paths.xi(k, 1)?, rec.paths.xi(k, 2)?);
    Some(perp.iter().zip(bin).map(|(a, b)| a.hypot(*b) * scale).collect())
}

fn transversal_rate(rec: &Recording, k: usize, scale: f64) -> Option<Vec<f64>> {
    let (perp, bin) = (rec.paths.xi_dot(k, 1)?, rec.paths.xi_dot(k, 2)?);
    Some(perp.iter().zip(bin).map(|(a, b)| a.hypot(*b) * scale).collect())
}

/// Figure 5.6: weights, path parameters and their rates, distances (Snap-In).
pub(crate) fn weights(rec: &Recording, mode: Option<Mode>, t_range: (f64, f64), sz: Sizes) -> Result<TimeFigure, Skip> {
    match mode {
        Some(Mode::SnapIn | Mode::PathFollowing) => {}
        Some(m) => {
            return Err(format!(
                "the weights μ_i belong to the Snap-In; this run's mode is {}",
                m.as_str()
            ))
        }
        None => return Err("the run's mode is unknown".into()),
    }
    let p = &rec.paths;
    if p.t.is_empty() {
        return Err(missing("/controller/paths"));
    }
    let n = p.n_paths();
    let mu = |k: usize| p.mu.cols.get(k);
    let selected = |k: usize| mu(k).map_or(Vec::new(), |m| spans(&p.t, |i| m[i] > SELECTED));
    let bands: Vec<Band> = (0..n)
        .map(|k| Band {
            label: None,
            color: style::path_color(k),
            alpha: 0.12,
            spans: selected(k),
        })
        .collect();
    let mut mu_panel = Panel::new("μ_i").y_range(-0.05, 1.05).bands(bands.clone());
    for k in 0..n {
        if let Some(m) = mu(k) {
            mu_panel = mu_panel.line(Line::new(
                rec.path_label(k),
                style::path_color(k),
                sz.line,
                p.t.clone(),
                m.clone(),
            ));
        }
    }
    let split = |name: &str, col: &dyn Fn(usize) -> Option<Vec<f64>>| {
        let mut panel = Panel::new(name).bands(bands.clone());
        for k in 0..n {
            let (Some(v), Some(m)) = (col(k), mu(k)) else {
                continue;
            };
            let on = mask(&v, |i| m[i] > SELECTED);
            let off = mask(&v, |i| m[i] <= SELECTED || m[i].is_nan());
            let c = style::path_color(k);
            panel = panel
                .line(Line::new(rec.path_label(k), c, sz.thick, p.t.clone(), on))
                .line(Line::new("", c, 1, p.t.clone(), off).dashed().unlabelled());
        }
        panel.note("thick: selected (μ_i > 0.5)").note("dashed: not selected")
    };
    let xi_par = split("ξ∥,i [m]", &|k| p.xi(k, 0).map(<[f64]>::to_vec));
    let xi_par_dot = split("dξ∥,i/dt [m/s]", &|k| p.xi_dot(k, 0).map(<[f64]>::to_vec));
    let mut dist = Panel::new("d_t,i [m]").bands(bands);
    for k in 0..n {
        if let Some(d) = p.d_t.cols.get(k) {
            dist = dist.line(Line::new(
                rec.path_label(k),
                style::path_color(k),
                sz.line,
                p.t.clone(),
                d.clone(),
            ));
        }
    }
    Ok(TimeFigure {
        title: title(rec, "Snap-In weights and path coordinates", "5.6"),
        t_range,
        panels: vec![mu_panel, xi_par, xi_par_dot, dist],
        shade: None,
    })
}

/// Figure 5.4: the teach-in with the Orientation Snap.
pub(crate) fn teach_in(rec: &Recording, t_range: (f64, f64), sz: Sizes) -> Result<TimeFigure, Skip> {
    let o = &rec.orientation_snap;
    if o.t.is_empty() {
        return Err(missing("/controller/orientation_snap"));
    }
    // The relevant orientations: those that snapped (μ_r,i > 0.5) in order of first snap; if
    // none did, the three that came closest.
    let mut snapped: Vec<(usize, usize)> = o
        .mu_r
        .cols
        .iter()
        .enumerate()
        .filter_map(|(j, col)| col.iter().position(|&v| v > SELECTED).map(|first| (first, j)))
        .collect();
    snapped.sort_unstable();
    let mut relevant: Vec<usize> = snapped.into_iter().map(|(_, j)| j).take(8).collect();
    if relevant.is_empty() {
        let mut by_max: Vec<(f64, usize)> = o
            .mu_r
            .cols
            .iter()
            .enumerate()
            .map(|(j, col)| (col.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max), j))
            .collect();
        by_max.sort_by(|a, b| b.0.total_cmp(&a.0));
        relevant = by_max.into_iter().take(3).map(|(_, j)| j).collect();
    }
    let label = |j: usize| format!("orientation #{}", j + 1);
    let color = |r: usize| style::path_color(r);
    let mut mu = Panel::new("μ_r,i").y_range(-0.05, 1.05);
    let mut eps = Panel::new("‖ε_i‖");
    for (r, &j) in relevant.iter().enumerate() {
        if let Some(col) = o.mu_r.cols.get(j) {
            mu = mu.line(Line::new(label(j), color(r), sz.line, o.t.clone(), col.clone()));
        }
        if let Some(col) = o.d_r.cols.get(j) {
            eps = eps.line(Line::new(label(j), color(r), sz.line, o.t.clone(), col.clone()));
        }
    }
    let mut panels = vec![mu, eps];
    let (ft, fr, tf) = if !rec.wrenches.t.is_empty() {
        let w = &rec.wrenches;
        (norms(&w.estimated, 0..3), norms(&w.estimated, 3..6), w.t.clone())
    } else {
        let s = &rec.switch;
        (norms(&s.f_est, 0..3), norms(&s.f_est, 3..6), s.t.clone())
    };
    if !tf.is_empty() {
        panels.push(
            Panel::new("‖f_est‖ [N], [Nm]")
                .line(Line::new(
                    "‖f_est,t‖ [N]",
                    style::XYZ_COLORS[2],
                    sz.line,
                    tf.clone(),
                    ft,
                ))
                .line(Line::new("‖f_est,r‖ [Nm]", style::XYZ_COLORS[0], sz.line, tf, fr)),
        );
    }
    if !rec.controller.t.is_empty() {
        panels.push(Panel::new("ν_r").y_range(-0.05, 1.05).line(Line::new(
            "ν_r",
            RGBColor(0, 0, 0),
            sz.line,
            rec.controller.t.clone(),
            rec.controller.nu_r.clone(),
        )));
    }
    Ok(TimeFigure {
        title: title(rec, "Teach-in with the Orientation Snap", "5.4"),
        t_range,
        panels,
        shade: None,
    })
}

/// The drill phases other than `free`, with their shading colours.
const PHASES: [(DrillPhase, &str, RGBColor); 4] = [
    (DrillPhase::Contact, "contact", RGBColor(250, 220, 80)),
    (DrillPhase::Drilling, "drilling", RGBColor(250, 150, 50)),
    (DrillPhase::Breakthrough, "breakthrough", RGBColor(230, 60, 60)),
    (DrillPhase::Retracting, "retracting", RGBColor(90, 170, 240)),
];

fn phase_bands(rec: &Recording, labelled: bool) -> Vec<Band> {
    let d = &rec.drill;
    PHASES
        .iter()
        .filter_map(|&(phase, name, color)| {
            let s = spans(&d.t, |i| d.phase[i] == phase);
            (!s.is_empty()).then(|| Band {
                label: labelled.then(|| format!("drill: {name}")),
                color,
                alpha: 0.22,
                spans: s,
            })
        })
        .collect()
}

/// Figure 5.7: the path evolution while drilling, with the drill's phases and thrust.
pub(crate) fn drilling(
    rec: &Recording,
    mode: Option<Mode>,
    t_range: (f64, f64),
    sz: Sizes,
) -> Result<TimeFigure, Skip> {
    if matches!(mode, Some(Mode::OrientationSnap | Mode::GravityCompensation)) {
        return Err("the run follows no path (teach-in or gravity compensation)".into());
    }
    let p = &rec.paths;
    if p.t.is_empty() {
        return Err(missing("/controller/paths"));
    }
    let active = active_per_paths_sample(rec);
    if active.iter().all(Option::is_none) {
        return Err("no path was ever active".into());
    }
    let has_drill = !rec.drill.t.is_empty();
    let xi = per_active_path(rec, &active, sz.line, |k| p.xi(k, 0).map(<[f64]>::to_vec));
    let xi_dot = per_active_path(rec, &active, sz.line, |k| p.xi_dot(k, 0).map(<[f64]>::to_vec));
    let mut panels = vec![
        Panel::new("ξ∥,act [m]").lines(xi).bands(phase_bands(rec, true)),
        Panel::new("dξ∥,act/dt [m/s]")
            .lines(xi_dot)
            .bands(phase_bands(rec, false)),
    ];
    if has_drill {
        let d = &rec.drill;
        panels.push(
            Panel::new("thrust [N]")
                .line(
                    Line::new(
                        "drill thrust (100 ms low-pass)",
                        style::DRILL_COLOR,
                        sz.line,
                        d.t.clone(),
                        d.thrust.clone(),
                    )
                    .smoothed(RIPPLE_WINDOW_S),
                )
                .note("light: raw, with the spindle ripple")
                .bands(phase_bands(rec, false)),
        );
        panels.push(
            Panel::new("hole depth [mm]")
                .line(Line::new(
                    "hole depth",
                    RGBColor(0, 0, 0),
                    sz.line,
                    d.t.clone(),
                    d.hole_depth.iter().map(|v| v * 1000.0).collect(),
                ))
                .bands(phase_bands(rec, false)),
        );
    }
    Ok(TimeFigure {
        title: title(rec, "Drilling along the active path", "5.7"),
        t_range,
        panels,
        shade: if mode == Some(Mode::PathSwitch) {
            transition_band(rec)
        } else {
            None
        },
    })
}

/// Figures 5.8 (Snap-In) and 5.11 (Path Switch): errors.
pub(crate) fn errors(rec: &Recording, mode: Option<Mode>, t_range: (f64, f64), sz: Sizes) -> Result<TimeFigure, Skip> {
    match mode {
        Some(Mode::PathSwitch) => path_switch_errors(rec, t_range, sz),
        Some(Mode::SnapIn | Mode::PathFollowing) => snap_in_errors(rec, t_range, sz),
        Some(m) => Err(format!("no path errors in mode {}", m.as_str())),
        None => Err("the run's mode is unknown".into()),
    }
}

fn snap_in_errors(rec: &Recording, t_range: (f64, f64), sz: Sizes) -> Result<TimeFigure, Skip> {
    let p = &rec.paths;
    if p.t.is_empty() {
        return Err(missing("/controller/paths"));
    }
    let n = p.n_paths();
    let mut mu = Panel::new("μ").y_range(-0.05, 1.05);
    if !rec.controller.t.is_empty() {
        mu = mu.line(Line::new(
            "μ = Σ μ_i",
            RGBColor(0, 0, 0),
            sz.line,
            rec.controller.t.clone(),
            rec.controller.mu.clone(),
        ));
    } else {
        let sum: Vec<f64> = (0..p.t.len())
            .map(|i| p.mu.cols.iter().map(|c| c[i]).filter(|v| v.is_finite()).sum())
            .collect();
        mu = mu.line(Line::new("μ = Σ μ_i", RGBColor(0, 0, 0), sz.line, p.t.clone(), sum));
    }
    let mut eps = Panel::new("‖ε_i‖");
    let mut tr = Panel::new("‖(ξ⊥,ξ_b)‖_i [mm]");
    let mut eps_locked = Panel::new("‖ε_i‖ (locked)");
    let mut tr_locked = Panel::new("‖(ξ⊥,ξ_b)‖_i [mm] (locked)");
    for k in 0..n {
        let c = style::path_color(k);
        let locked = |v: &[f64]| match p.mu.cols.get(k) {
            Some(m) => mask(v, |i| m[i] > LOCKED),
            None => vec![f64::NAN; v.len()],
        };
        if let Some(d) = p.d_r.cols.get(k) {
            eps = eps.line(Line::new(rec.path_label(k), c, sz.line, p.t.clone(), d.clone()));
            eps_locked = eps_locked.line(Line::new(rec.path_label(k), c, sz.line, p.t.clone(), locked(d)));
        }
        if let Some(d) = transversal(rec, k, 1000.0) {
            tr_locked = tr_locked.line(Line::new(rec.path_label(k), c, sz.line, p.t.clone(), locked(&d)));
            tr = tr.line(Line::new(rec.path_label(k), c, sz.line, p.t.clone(), d));
        }
    }
    let eps_locked = eps_locked.note("only where μ_i > 0.95");
    let tr_locked = tr_locked.note("only where μ_i > 0.95");
    Ok(TimeFigure {
        title: title(rec, "Snap-In: rotation and transversal errors", "5.8"),
        t_range,
        panels: vec![mu, eps, tr, eps_locked, tr_locked]
            .into_iter()
            .filter(|p| !p.is_empty())
            .collect(),
        shade: None,
    })
}

fn quat_conj_mul_vec(a: [f64; 4], b: [f64; 4]) -> [f64; 3] {
    // vec(conj(a) * b) = a_w b_v - b_w a_v - a_v x b_v
    let av = [a[1], a[2], a[3]];
    let bv = [b[1], b[2], b[3]];
    let c = crate::record::cross(av, bv);
    [0, 1, 2].map(|k| a[0] * bv[k] - b[0] * av[k] - c[k])
}

/// The angular velocity (base frame) that turns `q0` into `q1` in `dt`.
fn angular_velocity(q0: [f64; 4], q1: [f64; 4], dt: f64) -> [f64; 3] {
    let q1 = if q0.iter().zip(&q1).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        q1.map(|v| -v)
    } else {
        q1
    };
    // vec(q1 * conj(q0)) = -vec(conj(q1) * q0)... computed directly:
    let (w0, v0) = (q0[0], [q0[1], q0[2], q0[3]]);
    let (w1, v1) = (q1[0], [q1[1], q1[2], q1[3]]);
    let c = crate::record::cross(v1, v0);
    let v = [0, 1, 2].map(|k| w0 * v1[k] - w1 * v0[k] - c[k]);
    v.map(|x| 2.0 * x / dt)
}

fn path_switch_errors(rec: &Recording, t_range: (f64, f64), sz: Sizes) -> Result<TimeFigure, Skip> {
    let c = &rec.controller;
    if c.t.is_empty() {
        return Err(missing("/controller/state"));
    }
    let p = &rec.paths;
    let tcp = &rec.tcp;
    let active = active_per_paths_sample(rec);
    let mut panels = Vec::new();
    let mut pos = Panel::new("position error [mm]");
    let mut vel = Panel::new("velocity error [mm/s]");
    let mut rot = Panel::new("‖ε‖");
    let mut ang = Panel::new("ang. velocity err. [rad/s]");
    let pfc = RGBColor(200, 0, 0);
    let ttc = RGBColor(0, 0, 230);
    if !p.t.is_empty() {
        let pick = |f: &dyn Fn(usize) -> Option<Vec<f64>>| -> Vec<f64> {
            let cols: Vec<Option<Vec<f64>>> = (0..p.n_paths()).map(f).collect();
            (0..p.t.len())
                .map(|i| {
                    active[i]
                        .and_then(|k| cols.get(k).and_then(|c| c.as_ref()).map(|c| c[i]))
                        .unwrap_or(f64::NAN)
                })
                .collect()
        };
        pos = pos.line(Line::new(
            "PFC: ‖(ξ⊥,ξ_b)‖ of active path",
            pfc,
            sz.line,
            p.t.clone(),
            pick(&|k| transversal(rec, k, 1000.0)),
        ));
        vel = vel.line(Line::new(
            "PFC: ‖(dξ⊥,dξ_b)/dt‖",
            pfc,
            sz.line,
            p.t.clone(),
            pick(&|k| transversal_rate(rec, k, 1000.0)),
        ));
        rot = rot.line(Line::new(
            "PFC: ‖ε_act‖",
            pfc,
            sz.line,
            p.t.clone(),
            pick(&|k| p.d_r.cols.get(k).cloned()),
        ));
    }
    if !tcp.t.is_empty() {
        // TTC errors against the transition trajectory κ; its velocities by central differences.
        let n = c.t.len();
        let mut holder = Holder::new(&tcp.t);
        let mut e_pos = vec![f64::NAN; n];
        let mut e_vel = vec![f64::NAN; n];
        let mut e_rot = vec![f64::NAN; n];
        let mut e_ang = vec![f64::NAN; n];
        let mut w_pfc = vec![f64::NAN; n];
        for i in 0..n {
            let Some(j) = holder.at(c.t[i]) else {
                continue;
            };
            let w = [tcp.twist[j][3], tcp.twist[j][4], tcp.twist[j][5]];
            // The trajectory point is valid once it is a rotation (unit quaternion): recordings
            // whose first transition step still carried kappa = 0 are not drawn there.
            let kappa_valid = |i: usize| (crate::series::norm4(c.kappa_quat[i]) - 1.0).abs() < 1e-3;
            if c.in_transition[i] && !kappa_valid(i) {
                continue;
            }
            if !c.in_transition[i] {
                if c.active[i].is_some() {
                    w_pfc[i] = crate::record::norm3(w);
                }
                continue;
            }
            let kp = c.kappa_pos[i];
            let y = tcp.pos[j];
            e_pos[i] = crate::record::norm3([0, 1, 2].map(|k| y[k] - kp[k])) * 1000.0;
            e_rot[i] = crate::record::norm3(quat_conj_mul_vec(c.kappa_quat[i], tcp.quat[j]));
            let (lo, hi) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let in_tr = c.in_transition[lo] && c.in_transition[hi] && kappa_valid(lo) && kappa_valid(hi);
            let dt = c.t[hi] - c.t[lo];
            if hi > lo && in_tr && dt > 0.0 {
                let kv = [0, 1, 2].map(|k| (c.kappa_pos[hi][k] - c.kappa_pos[lo][k]) / dt);
                let v = [tcp.twist[j][0], tcp.twist[j][1], tcp.twist[j][2]];
                e_vel[i] = crate::record::norm3([0, 1, 2].map(|k| v[k] - kv[k])) * 1000.0;
                let kw = angular_velocity(c.kappa_quat[lo], c.kappa_quat[hi], dt);
                e_ang[i] = crate::record::norm3([0, 1, 2].map(|k| w[k] - kw[k]));
            }
        }
        pos = pos.line(Line::new("TTC: ‖y_t − κ_t‖", ttc, sz.line, c.t.clone(), e_pos));
        vel = vel.line(Line::new("TTC: ‖dy_t/dt − dκ_t/dt‖", ttc, sz.line, c.t.clone(), e_vel));
        rot = rot.line(Line::new("TTC: ‖ε_κ‖", ttc, sz.line, c.t.clone(), e_rot));
        ang = ang
            .line(Line::new("PFC: ‖ω‖", pfc, sz.line, c.t.clone(), w_pfc))
            .line(Line::new("TTC: ‖ω − ω_κ‖", ttc, sz.line, c.t.clone(), e_ang))
            .note("PFC: path orientation taken as")
            .note("constant (straight paths)");
    }
    panels.extend([pos, vel, rot, ang].into_iter().filter(|p| !p.is_empty()));
    if panels.is_empty() {
        return Err(missing("/controller/paths or /robot/tcp"));
    }
    Ok(TimeFigure {
        title: title(rec, "Path Switch: PFC and TTC errors", "5.11"),
        t_range,
        panels,
        shade: transition_band(rec),
    })
}

/// Figure 5.10: beliefs, the estimated force and the active path's parameter (Path Switch).
pub(crate) fn beliefs(rec: &Recording, mode: Option<Mode>, t_range: (f64, f64), sz: Sizes) -> Result<TimeFigure, Skip> {
    if let Some(m) = mode.filter(|m| *m != Mode::PathSwitch) {
        return Err(format!(
            "beliefs belong to the Path Switch; this run's mode is {}",
            m.as_str()
        ));
    }
    let s = &rec.switch;
    if s.t.is_empty() {
        return Err(missing("/controller/switch"));
    }
    let c = &rec.controller;
    let in_transition = |t: f64, holder: &mut Holder<'_>| holder.at(t).is_some_and(|j| c.in_transition[j]);
    let mut holder = Holder::new(&c.t);
    let hidden: Vec<bool> = s.t.iter().map(|&t| in_transition(t, &mut holder)).collect();
    let mut b = Panel::new("b_i").y_range(-0.05, 1.05);
    for (k, col) in s.beliefs.cols.iter().enumerate() {
        b = b.line(Line::new(
            rec.path_label(k),
            style::path_color(k),
            sz.line,
            s.t.clone(),
            mask(col, |i| !hidden[i]),
        ));
    }
    let mut f = Panel::new("f_est,t [N]");
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        f = f.line(Line::new(
            format!("f_est,t,{name}"),
            style::XYZ_COLORS[axis],
            sz.line,
            s.t.clone(),
            s.f_est.iter().map(|v| v[axis]).collect(),
        ));
    }
    let mut panels = vec![b, f];
    let p = &rec.paths;
    if !p.t.is_empty() {
        let active = active_per_paths_sample(rec);
        panels.push(
            Panel::new("ξ∥,act [m]").lines(per_active_path(rec, &active, sz.line, |k| {
                p.xi(k, 0).map(<[f64]>::to_vec)
            })),
        );
        panels.push(
            Panel::new("dξ∥,act/dt [m/s]").lines(per_active_path(rec, &active, sz.line, |k| {
                p.xi_dot(k, 0).map(<[f64]>::to_vec)
            })),
        );
    }
    Ok(TimeFigure {
        title: title(rec, "Path Switch: beliefs, estimated force, path parameter", "5.10"),
        t_range,
        panels,
        shade: transition_band(rec),
    })
}

/// The estimated external force against the simulated one (the thesis had no F/T sensor).
pub(crate) fn force_estimate(
    rec: &Recording,
    mode: Option<Mode>,
    t_range: (f64, f64),
    sz: Sizes,
) -> Result<TimeFigure, Skip> {
    let w = &rec.wrenches;
    if w.t.is_empty() {
        return Err(missing("/wrenches"));
    }
    let comp = |rows: &[[f64; 6]], k: usize| rows.iter().map(|r| r[k]).collect::<Vec<_>>();
    let mut panels = Vec::new();
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        panels.push(
            Panel::new(format!("f_{name} [N]"))
                .line(
                    Line::new(
                        "true: operator + drill",
                        style::TRUE_COLOR,
                        sz.line,
                        w.t.clone(),
                        comp(&w.total, k),
                    )
                    .smoothed(RIPPLE_WINDOW_S),
                )
                .line(
                    Line::new(
                        "estimate (observer)",
                        style::ESTIMATE_COLOR,
                        sz.line,
                        w.t.clone(),
                        comp(&w.estimated, k),
                    )
                    .smoothed(RIPPLE_WINDOW_S),
                )
                .line(
                    Line::new(
                        "τ_ext projection",
                        style::MEASURED_COLOR,
                        1,
                        w.t.clone(),
                        comp(&w.measured, k),
                    )
                    .dashed(),
                ),
        );
    }
    panels.push(
        Panel::new("‖f‖ [N]")
            .line(Line::new(
                "operator",
                style::OPERATOR_COLOR,
                sz.line,
                w.t.clone(),
                norms(&w.operator, 0..3),
            ))
            .line(
                Line::new("drill", style::DRILL_COLOR, sz.line, w.t.clone(), norms(&w.drill, 0..3))
                    .smoothed(RIPPLE_WINDOW_S),
            )
            .line(
                Line::new(
                    "true total",
                    style::TRUE_COLOR,
                    sz.line,
                    w.t.clone(),
                    norms(&w.total, 0..3),
                )
                .smoothed(RIPPLE_WINDOW_S),
            )
            .line(
                Line::new(
                    "estimate",
                    style::ESTIMATE_COLOR,
                    sz.line,
                    w.t.clone(),
                    norms(&w.estimated, 0..3),
                )
                .smoothed(RIPPLE_WINDOW_S),
            )
            .note("100 ms low-pass over the raw")
            .note("trace (light): spindle ripple"),
    );
    Ok(TimeFigure {
        title: title(rec, "External force at the TCP: estimate vs. truth", "5.4/5.10"),
        t_range,
        panels,
        shade: if mode == Some(Mode::PathSwitch) {
            transition_band(rec)
        } else {
            None
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Path Switch recording in memory: the TCP moves along x at 0.1 m/s, 0.8 m from the
    /// base; a transition runs from step 100 to 150 with the trajectory point `kappa` 1 mm
    /// behind the TCP, except that the first transition step carries `kappa = 0` (how the
    /// controller reported it before the fix: `in_transition` already true, `kappa` not yet set).
    fn transition_recording(first_step_kappa_zero: bool) -> Recording {
        let mut rec = Recording::default();
        let q = [1.0, 0.0, 0.0, 0.0];
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            let pos = [0.5 + 0.1 * t, 0.3, 0.55];
            rec.tcp.t.push(t);
            rec.tcp.pos.push(pos);
            rec.tcp.quat.push(q);
            rec.tcp.twist.push([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
            let c = &mut rec.controller;
            let in_tr = (100..150).contains(&k);
            c.t.push(t);
            c.mode.push(Mode::PathSwitch);
            c.active.push((!in_tr).then_some(0));
            c.mu.push(1.0);
            c.mu_r.push(1.0);
            c.nu_r.push(0.0);
            c.in_transition.push(in_tr);
            if in_tr && !(first_step_kappa_zero && k == 100) {
                c.kappa_pos.push([pos[0] - 1e-3, pos[1], pos[2]]);
                c.kappa_quat.push(q);
            } else {
                c.kappa_pos.push([0.0; 3]);
                c.kappa_quat.push([0.0; 4]);
            }
        }
        rec
    }

    fn ttc_position_error(rec: &Recording) -> Vec<f64> {
        let fig = errors(rec, Some(Mode::PathSwitch), (0.0, 0.2), Sizes::for_size(1600, 1200)).expect("figure");
        let panel = fig
            .panels
            .iter()
            .find(|p| p.name == "position error [mm]")
            .expect("position panel");
        let line = panel
            .lines
            .iter()
            .find(|l| l.label.as_deref() == Some("TTC: ‖y_t − κ_t‖"))
            .expect("TTC line");
        line.y.iter().copied().filter(|v| v.is_finite()).collect()
    }

    #[test]
    fn errors_figure_has_no_spike_at_the_transition_start() {
        // What errors.png draws: the TTC position error is the 1 mm lag, not |y| = 0.97 m at
        // the first transition step of an old recording.
        for zero in [true, false] {
            let e = ttc_position_error(&transition_recording(zero));
            let max = e.iter().copied().fold(0.0, f64::max);
            assert_eq!(e.len(), if zero { 49 } else { 50 });
            assert!(
                (max - 1.0).abs() < 1e-9,
                "largest TTC error {max} mm (kappa = 0 first: {zero})"
            );
        }
        // And the velocity error (central differences of kappa) has no spike either.
        let fig = errors(
            &transition_recording(true),
            Some(Mode::PathSwitch),
            (0.0, 0.2),
            Sizes::for_size(1600, 1200),
        )
        .expect("figure");
        let vel = fig
            .panels
            .iter()
            .find(|p| p.name == "velocity error [mm/s]")
            .and_then(|p| {
                p.lines
                    .iter()
                    .find(|l| l.label.as_deref() == Some("TTC: ‖dy_t/dt − dκ_t/dt‖"))
            })
            .expect("velocity line");
        let max = vel.y.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
        assert!(max < 1e-6, "velocity error {max} mm/s");
    }

    #[test]
    fn rotation_error_is_sin_of_half_angle() {
        let a = [1.0, 0.0, 0.0, 0.0];
        let th: f64 = 0.3;
        let b = [(th / 2.0).cos(), 0.0, 0.0, (th / 2.0).sin()];
        let e = crate::record::norm3(quat_conj_mul_vec(a, b));
        assert!((e - (th / 2.0).sin()).abs() < 1e-12);
    }

    #[test]
    fn angular_velocity_of_a_rotation_about_z() {
        let w = 2.0;
        let dt = 1e-3;
        let q = |t: f64| [(w * t / 2.0).cos(), 0.0, 0.0, (w * t / 2.0).sin()];
        let om = angular_velocity(q(0.1), q(0.1 + dt), dt);
        assert!((om[2] - w).abs() < 1e-6, "{om:?}");
        assert!(om[0].abs() < 1e-9 && om[1].abs() < 1e-9);
    }
}
