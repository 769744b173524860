//! The scenario API registered in the Rhai engine. Every function is documented with a
//! runnable example in `scenarios/README.md` (a test runs them). Conventions:
//!
//! * positions in metres, base frame; orientations as Euler angles `[phi, theta, psi]` in
//!   degrees with `R = R_z(phi) R_y(theta) R_z(psi)` (the Orientation Snap grid's angles);
//!   forces in N, torques in Nm, times in s;
//! * a `path` argument is a 0-based index (the order of the tasks, of `summary.json` and of
//!   the MCAP arrays) or a path name; holes and panels are numbered from 1 as in the thesis;
//! * numbers may be written as integers or floats; every number is checked where it enters
//!   (non-finite or out of range: an error naming the argument).

use std::cell::RefCell;
use std::rc::Rc;

use nalgebra::{UnitQuaternion, Vector3, Vector6};
use pathsnap_control::{ControllerParams, Mode, Preset, TaskFile};
use pathsnap_models::{InertiaSet, ToolKind};
use pathsnap_plant::{reference_cell_panels, Panel, PlywoodParams};
use pathsnap_sim::recording::phase_name;
use pathsnap_sim::reference::{self, quat_from_euler_deg, HOLES};
use pathsnap_sim::{euler_zyz_of, Cell, DrillStage, DrillTaskParams, EventLevel, ProfileFrame, PushParams, PushStage};
use rhai::{Dynamic, Engine, FnPtr, Map, NativeCallContext, INT};

use crate::convert::*;
use crate::state::{HeldChange, State};

type St = Rc<RefCell<State>>;

/// Largest single `run`/`wait` duration [s].
const MAX_WAIT: f64 = 3600.0;

fn lock(st: &St) -> R<std::cell::RefMut<'_, State>> {
    st.try_borrow_mut()
        .or_else(|_| fail("a scenario function was called from inside another (not supported)"))
}

macro_rules! reg {
    ($engine:expr, $st:expr, $name:literal, |$s:ident, $ctx:ident $(, $arg:ident)*| $body:expr) => {{
        let st = $st.clone();
        $engine.register_fn($name, move |$ctx: NativeCallContext $(, $arg: Dynamic)*| -> R<Dynamic> {
            let _ = &$ctx;
            let mut guard = lock(&st)?;
            let $s: &mut State = &mut guard;
            let _ = &$s;
            $body
        });
    }};
}

fn unit() -> R<Dynamic> {
    Ok(Dynamic::UNIT)
}

/// A path argument: index or name.
fn path_index(cell: &Cell, what: &str, d: &Dynamic) -> R<usize> {
    let n = cell.paths().len();
    if let Ok(i) = d.as_int() {
        if i < 0 || i as usize >= n {
            return fail(format!(
                "{what}: path index {i} out of range (0 ..= {}; {n} paths)",
                n as i64 - 1
            ));
        }
        return Ok(i as usize);
    }
    if let Some(s) = d.read_lock::<rhai::ImmutableString>() {
        return match cell.paths().iter().position(|p| p.name() == s.as_str()) {
            Some(i) => Ok(i),
            None => {
                let names: Vec<&str> = cell.paths().iter().map(|p| p.name()).collect();
                fail(format!(
                    "{what}: no path named {:?} (paths: {})",
                    s.as_str(),
                    names.join(", ")
                ))
            }
        };
    }
    fail(format!("{what}: a path is an index or a name, got {}", d.type_name()))
}

fn hole(what: &str, d: &Dynamic) -> R<&'static reference::ReferenceHole> {
    let n = int(what, d)?;
    if !(1..=HOLES.len() as i64).contains(&n) {
        return fail(format!("{what}: hole {n} out of range (1 ..= {})", HOLES.len()));
    }
    Ok(&HOLES[n as usize - 1])
}

pub(crate) fn mode_of(what: &str, name: &str, path: Option<usize>) -> R<Mode> {
    Ok(match (name, path) {
        ("gravity_compensation", None) => Mode::GravityCompensation,
        ("snap_in", None) => Mode::SnapIn,
        ("orientation_snap", None) => Mode::OrientationSnap,
        ("path_switch", None) => Mode::PathSwitch,
        ("path_following", Some(p)) => Mode::PathFollowing { path: p },
        ("path_following", None) => return fail(format!("{what}: path_following needs a path: mode(\"path_following\", 0)")),
        _ => {
            return fail(format!(
                "{what}: unknown mode {name:?} (gravity_compensation, snap_in, orientation_snap, path_switch, path_following)"
            ))
        }
    })
}

pub(crate) fn preset_of(what: &str, name: &str) -> R<Preset> {
    name.parse::<Preset>().or_else(|e| fail(format!("{what}: {e}")))
}

fn sim<T>(what: &str, r: Result<T, pathsnap_sim::SimError>) -> R<T> {
    r.or_else(|e| fail(format!("{what}: {e}")))
}

fn tcp_target(cell: &Cell) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let t = cell.t();
    cell.operator().grip_target(t).unwrap_or_else(|| {
        let tcp = cell.tcp();
        (tcp.pos, tcp.rot)
    })
}

fn wrench_arr(w: &Vector6<f64>) -> Dynamic {
    arr(w.as_slice())
}

fn push_opts(d: &Dynamic) -> R<(f64, f64, f64, f64)> {
    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct O {
        ramp: f64,
        hold: Option<f64>,
        down: f64,
        noise: f64,
    }
    let o = options(
        "push options",
        d,
        O {
            ramp: 0.5,
            hold: None,
            down: 0.5,
            noise: 0.0,
        },
    )?;
    let hold = o.hold.unwrap_or(f64::INFINITY);
    Ok((o.ramp, hold, o.down, o.noise))
}

/// Runs until `done(cell)` or the timeout; returns whether it finished.
fn run_until(st: &St, timeout: f64, done: impl Fn(&Cell) -> bool) -> R<bool> {
    let mut s = lock(st)?;
    let t_end = s.cell()?.t() + timeout;
    loop {
        let cell = s.cell()?;
        if done(cell) {
            return Ok(true);
        }
        if cell.t() >= t_end - 1e-9 {
            return Ok(false);
        }
        s.step()?;
    }
}

fn record_expectation(s: &mut State, ctx: &NativeCallContext, ok: bool, msg: String) -> R<Dynamic> {
    let t = s.cell.as_ref().map_or(0.0, |c| c.t());
    let at = s.at(ctx.call_position());
    if ok {
        s.expectations.passed += 1;
    } else {
        s.expectations.failed += 1;
        let m = format!("{at}: t = {t:.3} s: {msg}");
        s.expectations.messages.push(m.clone());
        if let Some(c) = s.cell.as_mut() {
            c.event(EventLevel::Error, "expect", format!("expectation failed: {m}"));
        }
    }
    Ok(Dynamic::from_bool(ok))
}

pub(crate) fn register(engine: &mut Engine, st: &St) {
    register_setup(engine, st);
    register_control(engine, st);
    register_operator(engine, st);
    register_drilling(engine, st);
    register_time(engine, st);
    register_queries(engine, st);
    register_expect(engine, st);
}

fn register_setup(e: &mut Engine, st: &St) {
    reg!(e, st, "plant_inertia", |s, c, name| {
        let v: InertiaSet = string("plant_inertia", &name)?
            .parse()
            .or_else(|err| fail(format!("plant_inertia: {err}")))?;
        s.setup("plant_inertia")?.plant_inertia = v;
        unit()
    });
    reg!(e, st, "controller_inertia", |s, c, name| {
        let v: InertiaSet = string("controller_inertia", &name)?
            .parse()
            .or_else(|err| fail(format!("controller_inertia: {err}")))?;
        s.setup("controller_inertia")?.controller_inertia = v;
        unit()
    });
    reg!(e, st, "tool", |s, c, name| {
        let v: ToolKind = string("tool", &name)?
            .parse()
            .or_else(|err| fail(format!("tool: {err}")))?;
        s.setup("tool")?.tool = v;
        unit()
    });
    reg!(e, st, "start_joints_deg", |s, c, q| {
        let q = nums("start_joints_deg", &q, 7)?;
        s.setup("start_joints_deg")?.q0 = std::array::from_fn(|i| q[i].to_radians());
        unit()
    });
    reg!(e, st, "start_before_hole", |s, c, n| {
        let h = hole("start_before_hole", &n)?;
        s.setup("start_before_hole")?.q0 = h.q_before_deg.map(f64::to_radians);
        unit()
    });
    reg!(e, st, "configure", |s, c, key, value| {
        let key = string("configure key", &key)?;
        let value = to_json(&key, &value)?;
        let cfg = s.setup("configure")?;
        let mut v = serde_json::to_value(&*cfg).or_else(|err| fail(err.to_string()))?;
        let path = crate::settings::config_path(&key).unwrap_or(key.clone());
        crate::settings::set(&mut v, &path, value).or_else(|err| fail(format!("configure: {err}")))?;
        *cfg = serde_json::from_value(v).or_else(|err| fail(format!("configure {key}: {err}")))?;
        unit()
    });
    reg!(e, st, "seed", |s, c| Ok(Dynamic::from_int(s.config.seed as INT)));
    reg!(e, st, "clear_paths", |s, c| {
        s.setup("clear_paths")?.paths.clear();
        unit()
    });
    reg!(e, st, "use_reference_paths", |s, c| {
        let paths = reference::reference_paths().or_else(|err| fail(err.to_string()))?;
        s.setup("use_reference_paths")?.paths = paths.iter().map(|p| p.spec().clone()).collect();
        unit()
    });
    reg!(e, st, "add_line", |s, c, name, start, end, rot| {
        let name = string("add_line name", &name)?;
        let (a, b, q) = (
            vec3("add_line start", &start)?,
            vec3("add_line end", &end)?,
            euler("add_line orientation", &rot)?,
        );
        let p = pathsnap_control::Path::line(&name, a, b, q).or_else(|err| fail(format!("add_line: {err}")))?;
        s.setup("add_line")?.paths.push(p.spec().clone());
        unit()
    });
    reg!(e, st, "add_drilling_path", |s, c, name, tip, rot| {
        let name = string("add_drilling_path name", &name)?;
        let (tip, q) = (
            vec3("add_drilling_path tip", &tip)?,
            euler("add_drilling_path orientation", &rot)?,
        );
        let p = reference::drilling_path(&name, &tip, &q).or_else(|err| fail(format!("add_drilling_path: {err}")))?;
        s.setup("add_drilling_path")?.paths.push(p.spec().clone());
        unit()
    });
    reg!(e, st, "load_tasks", |s, c, file| {
        let file = string("load_tasks file", &file)?;
        let path = s.script_dir.join(&file);
        let meta = std::fs::metadata(&path).or_else(|err| fail(format!("load_tasks {}: {err}", path.display())))?;
        if meta.len() > 1 << 20 {
            return fail(format!("load_tasks {}: larger than 1 MiB", path.display()));
        }
        let text =
            std::fs::read_to_string(&path).or_else(|err| fail(format!("load_tasks {}: {err}", path.display())))?;
        let paths = TaskFile::parse(&text).or_else(|err| fail(format!("load_tasks {}: {err}", path.display())))?;
        s.setup("load_tasks")?.paths = paths.iter().map(|p| p.spec().clone()).collect();
        Ok(Dynamic::from_int(paths.len() as INT))
    });
    reg!(e, st, "clear_panels", |s, c| {
        s.setup("clear_panels")?.panels.clear();
        unit()
    });
    reg!(e, st, "use_reference_panels", |s, c| {
        s.setup("use_reference_panels")?.panels = reference_cell_panels();
        unit()
    });
    reg!(e, st, "add_panel", |s, c, spec| {
        #[derive(serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct P {
            center: [f64; 3],
            normal: [f64; 3],
            u_axis: [f64; 3],
            size: [f64; 2],
            thickness: f64,
            material: PlywoodParams,
        }
        let p = options(
            "add_panel",
            &spec,
            P {
                center: [0.0; 3],
                normal: [0.0, 0.0, 1.0],
                u_axis: [1.0, 0.0, 0.0],
                size: [0.25, 0.25],
                thickness: 0.018,
                material: PlywoodParams::default(),
            },
        )?;
        let panel = Panel::new(
            p.center.into(),
            p.normal.into(),
            p.u_axis.into(),
            p.size,
            p.thickness,
            p.material,
        )
        .or_else(|err| fail(format!("add_panel: {err}")))?;
        p.material.validate().or_else(|err| fail(format!("add_panel: {err}")))?;
        let cfg = s.setup("add_panel")?;
        cfg.panels.push(panel);
        Ok(Dynamic::from_int(cfg.panels.len() as INT))
    });
    reg!(e, st, "orientation_grid", |s, c, a, b, d| {
        let g = [int("n_phi", &a)?, int("n_theta", &b)?, int("n_psi", &d)?];
        for (name, v, lo) in [("n_phi", g[0], 1), ("n_theta", g[1], 2), ("n_psi", g[2], 1)] {
            if !(lo..=36).contains(&v) {
                return fail(format!("orientation_grid: {name} = {v} out of range ({lo} ..= 36)"));
            }
        }
        s.setup("orientation_grid")?.grid = g.map(|x| x as usize);
        unit()
    });
    reg!(e, st, "variable", |s, c, name, default| {
        let name = string("variable name", &name)?;
        s.vars_read.insert(name.clone());
        let Some(o) = s.overrides.iter().find(|o| o.name == name && o.config_path().is_none()) else {
            return Ok(default);
        };
        crate::settings::variable_value(&name, &default, o).or_else(fail)
    });
    reg!(e, st, "write_tasks", |s, c, file| {
        let file = string("write_tasks file", &file)?;
        if file.is_empty() || file.contains(['/', '\\']) || file.starts_with('.') || !file.ends_with(".json") {
            return fail(format!(
                "write_tasks: {file:?} must be a plain file name ending in .json (it is written into the run's output directory)"
            ));
        }
        let json = sim("write_tasks", s.cell()?.taught_tasks_json())?;
        if let Some(dir) = s.out_dir.clone() {
            let path = dir.join(&file);
            std::fs::write(&path, json).or_else(|err| fail(format!("write_tasks {}: {err}", path.display())))?;
            s.files_written.push(path.display().to_string());
        }
        unit()
    });
}

fn register_control(e: &mut Engine, st: &St) {
    reg!(e, st, "mode", |s, c, name| {
        let name = string("mode", &name)?;
        let m = mode_of("mode", &name, None)?;
        change(s, c.call_position(), &format!("mode({name:?})"), false, |_, params| {
            Ok((m, params, None))
        })
    });
    reg!(e, st, "mode", |s, c, name, arg| {
        let name = string("mode", &name)?;
        if name == "path_following" {
            let p = if s.cell.is_some() {
                path_index(s.cell()?, "mode path", &arg)?
            } else {
                let i = int("mode path", &arg)?;
                if i < 0 || i as usize >= s.config.paths.len() {
                    return fail(format!(
                        "mode: path index {i} out of range ({} paths)",
                        s.config.paths.len()
                    ));
                }
                i as usize
            };
            let what = format!("mode(\"path_following\", {arg})");
            return change(s, c.call_position(), &what, false, |_, params| {
                Ok((Mode::PathFollowing { path: p }, params, None))
            });
        }
        // mode(name, preset): both at once, a complete change checked at once.
        let m = mode_of("mode", &name, None)?;
        let preset_name = string("mode preset", &arg)?;
        let preset = preset_of("mode preset", &preset_name)?;
        let params = s.with_param_overrides(preset.params())?;
        let what = format!("mode({name:?}, {preset_name:?})");
        change(s, c.call_position(), &what, true, |_, _| Ok((m, params, Some(preset))))
    });
    reg!(e, st, "preset", |s, c, name| {
        let name = string("preset", &name)?;
        let p = preset_of("preset", &name)?;
        let params = s.with_param_overrides(p.params())?;
        change(s, c.call_position(), &format!("preset({name:?})"), false, |mode, _| {
            Ok((mode, params, Some(p)))
        })
    });
    reg!(e, st, "set_param", |s, c, key, value| {
        let key = string("set_param key", &key)?;
        let value = to_json(&key, &value)?;
        let what = format!("set_param({key:?}, {value})");
        let overrides = s.with_param_overrides_fn();
        change(s, c.call_position(), &what, false, |mode, params| {
            let mut v = serde_json::to_value(params).or_else(|err| fail(err.to_string()))?;
            let path = key.strip_prefix("params.").unwrap_or(&key);
            crate::settings::set(&mut v, path, value).or_else(|err| fail(format!("set_param: {err}")))?;
            let params = serde_json::from_value(v).or_else(|err| fail(format!("set_param {key}: {err}")))?;
            Ok((mode, overrides(params)?, None))
        })
    });
    reg!(e, st, "param", |s, c, key| {
        let key = string("param key", &key)?;
        let path = crate::settings::config_path(&key).unwrap_or(key);
        Ok(from_json(&s.config_value(&path)?))
    });
}

/// One change of the controller's mode and parameters (`f` maps the current mode and
/// parameters, or those of a change held at this instant, to the new ones, and names the
/// preset they come from). Before the simulation starts it only edits the configuration
/// (validated when the cell is built). At run time the result is validated as a whole and
/// applied at once when valid; otherwise it is held (and may be completed by the next call at
/// this instant) unless `complete`, which refuses it at once.
fn change(
    s: &mut State,
    pos: rhai::Position,
    what: &str,
    complete: bool,
    f: impl FnOnce(Mode, ControllerParams) -> R<(Mode, ControllerParams, Option<Preset>)>,
) -> R<Dynamic> {
    let Some(cell) = s.cell.as_mut() else {
        let (mode, params, preset) = f(s.config.mode, s.config.params)?;
        s.config.mode = mode;
        s.config.params = params;
        if preset.is_some() {
            s.preset = preset;
        }
        return unit();
    };
    let (mode0, params0, preset0) = match &s.held {
        Some(h) => (h.mode, h.params, h.preset),
        None => (cell.controller().mode(), *cell.controller().params(), s.preset),
    };
    let (mode, params, preset) = f(mode0, params0)?;
    let preset = preset.or(preset0);
    match cell.configure(mode, params) {
        Ok(()) => {
            s.held = None;
            s.preset = preset;
            unit()
        }
        Err(err) => {
            let with = preset.map_or_else(
                || "the current parameters".to_string(),
                |p| format!("the {} preset", p.name()),
            );
            let error = format!("{what}: {} with {with}: {err}", mode.label());
            if complete {
                return fail(error);
            }
            s.held = Some(HeldChange {
                mode,
                params,
                preset,
                error,
                pos,
            });
            unit()
        }
    }
}

fn register_operator(e: &mut Engine, st: &St) {
    reg!(e, st, "grab", |s, c| {
        let cell = s.cell()?;
        let (t, tcp) = (cell.t(), cell.tcp());
        sim("grab", cell.operator_mut().grab(t, &tcp))?;
        unit()
    });
    reg!(e, st, "release", |s, c| {
        s.cell()?.operator_mut().release();
        unit()
    });
    reg!(e, st, "move_to", |s, c, pos, rot, secs| {
        let (p, q) = (vec3("move_to pos", &pos)?, euler("move_to orientation", &rot)?);
        let secs = num_in("move_to seconds", &secs, 0.0, 600.0, " s")?;
        let cell = s.cell()?;
        let (t, tcp) = (cell.t(), cell.tcp());
        sim("move_to", cell.operator_mut().move_to(t, &tcp, secs, p, q))?;
        unit()
    });
    reg!(e, st, "move_tip_to", |s, c, pos, secs| {
        let p = vec3("move_tip_to pos", &pos)?;
        let secs = num_in("move_tip_to seconds", &secs, 0.0, 600.0, " s")?;
        let cell = s.cell()?;
        let (_, q) = tcp_target(cell);
        let (t, tcp) = (cell.t(), cell.tcp());
        sim("move_tip_to", cell.operator_mut().move_to(t, &tcp, secs, p, q))?;
        unit()
    });
    reg!(e, st, "move_by", |s, c, delta, secs| {
        let d = vec3("move_by delta", &delta)?;
        let secs = num_in("move_by seconds", &secs, 0.0, 600.0, " s")?;
        let cell = s.cell()?;
        let (p, q) = tcp_target(cell);
        let (t, tcp) = (cell.t(), cell.tcp());
        sim("move_by", cell.operator_mut().move_to(t, &tcp, secs, p + d, q))?;
        unit()
    });
    reg!(e, st, "turn_to", |s, c, rot, secs| {
        let q = euler("turn_to orientation", &rot)?;
        let secs = num_in("turn_to seconds", &secs, 0.0, 600.0, " s")?;
        let cell = s.cell()?;
        let (p, _) = tcp_target(cell);
        let (t, tcp) = (cell.t(), cell.tcp());
        sim("turn_to", cell.operator_mut().move_to(t, &tcp, secs, p, q))?;
        unit()
    });
    reg!(e, st, "turn_by", |s, c, axis_angle_deg, secs| {
        let a = vec3("turn_by rotation vector", &axis_angle_deg)?;
        let secs = num_in("turn_by seconds", &secs, 0.0, 600.0, " s")?;
        let cell = s.cell()?;
        let (p, q) = tcp_target(cell);
        let q = UnitQuaternion::from_scaled_axis(a.map(f64::to_radians)) * q;
        let (t, tcp) = (cell.t(), cell.tcp());
        sim("turn_by", cell.operator_mut().move_to(t, &tcp, secs, p, q))?;
        unit()
    });
    reg!(e, st, "hold_orientation", |s, c, on| {
        let on = boolean("hold_orientation", &on)?;
        s.cell()?.operator_mut().hand.hold_orientation = on;
        unit()
    });
    reg!(e, st, "hold_position", |s, c, on| {
        let on = boolean("hold_position", &on)?;
        s.cell()?.operator_mut().hand.hold_position = on;
        unit()
    });
    reg!(e, st, "brace", |s, c, on| {
        let on = boolean("brace", &on)?;
        s.cell()?.operator_mut().braced = on;
        unit()
    });
    reg!(e, st, "holding", |s, c| Ok(Dynamic::from_bool(
        s.cell()?.operator().hand.is_holding()
    )));
    let s2 = st.clone();
    e.register_fn("wait_move", move |timeout: Dynamic| -> R<Dynamic> {
        let timeout = num_in("wait_move timeout", &timeout, 0.0, MAX_WAIT, " s")?;
        let done = run_until(&s2, timeout, |c| {
            let t = c.t();
            c.operator().hand.motion.is_none_or(|m| m.done(t))
        })?;
        Ok(Dynamic::from_bool(done))
    });
    for (name, frame, torque) in [
        ("apply_force", ProfileFrame::World, false),
        ("apply_torque", ProfileFrame::World, true),
    ] {
        let s2 = st.clone();
        let f = move |v: Dynamic, opts: Dynamic| -> R<Dynamic> {
            let mut s = lock(&s2)?;
            let x = vec3(&format!("{name} vector"), &v)?;
            let (ramp, hold, down, noise) = push_opts(&opts)?;
            let w = if torque {
                Vector6::new(0.0, 0.0, 0.0, x.x, x.y, x.z)
            } else {
                Vector6::new(x.x, x.y, x.z, 0.0, 0.0, 0.0)
            };
            let cell = s.cell()?;
            let t = cell.t();
            let id = sim(
                name,
                cell.operator_mut().add_profile(t, w, frame, ramp, hold, down, noise),
            )?;
            Ok(Dynamic::from_int(id as INT))
        };
        let g = f.clone();
        e.register_fn(name, f);
        e.register_fn(name, move |v: Dynamic| g(v, Dynamic::UNIT));
    }
    reg!(e, st, "vibrate", |s, c, v, hz, opts| {
        let x = vec3("vibrate amplitude", &v)?;
        let hz = num_in("vibrate frequency", &hz, 0.1, 200.0, " Hz")?;
        let (ramp, hold, down, noise) = push_opts(&opts)?;
        let cell = s.cell()?;
        let t = cell.t();
        let w = Vector6::new(x.x, x.y, x.z, 0.0, 0.0, 0.0);
        let op = cell.operator_mut();
        let id = sim(
            "vibrate",
            op.add_profile(t, w, ProfileFrame::World, ramp, hold, down, noise),
        )?;
        sim("vibrate", op.set_profile_frequency(id, hz))?;
        Ok(Dynamic::from_int(id as INT))
    });
    reg!(e, st, "push_along_drill", |s, c, force, opts| {
        let f = num_in("push_along_drill force", &force, -200.0, 200.0, " N")?;
        let (ramp, hold, down, noise) = push_opts(&opts)?;
        let cell = s.cell()?;
        let t = cell.t();
        let w = Vector6::new(f, 0.0, 0.0, 0.0, 0.0, 0.0);
        let id = sim(
            "push_along_drill",
            cell.operator_mut()
                .add_profile(t, w, ProfileFrame::DrillAxis, ramp, hold, down, noise),
        )?;
        Ok(Dynamic::from_int(id as INT))
    });
    reg!(e, st, "stop_push", |s, c, id| {
        let id = int("stop_push id", &id)?;
        let cell = s.cell()?;
        let t = cell.t();
        Ok(Dynamic::from_bool(
            id > 0 && cell.operator_mut().release_profile(t, id as u64),
        ))
    });
    reg!(e, st, "stop_pushes", |s, c| {
        let cell = s.cell()?;
        let t = cell.t();
        cell.operator_mut().release_all_profiles(t);
        unit()
    });
    reg!(e, st, "push_level", |s, c, id| {
        let id = int("push_level id", &id)?;
        let cell = s.cell()?;
        let t = cell.t();
        Ok(Dynamic::from_float(
            cell.operator().profile_level(t, id.max(0) as u64).unwrap_or(0.0),
        ))
    });
    reg!(e, st, "push_toward", |s, c, path, opts| {
        let p = options("push_toward options", &opts, PushParams::default())?;
        let cell = s.cell()?;
        let i = path_index(cell, "push_toward", &path)?;
        sim("push_toward", cell.start_push_toward(i, p))?;
        unit()
    });
    reg!(e, st, "pushing_toward", |s, c| {
        let busy = s
            .cell()?
            .push_task()
            .is_some_and(|p| !matches!(p.stage, PushStage::Done { .. }));
        Ok(Dynamic::from_bool(busy))
    });
    let s2 = st.clone();
    let switch_to = move |path: Dynamic, opts: Dynamic| -> R<Dynamic> {
        let (target, before) = {
            let mut s = lock(&s2)?;
            let p = options("switch_to options", &opts, PushParams::default())?;
            let cell = s.cell()?;
            let i = path_index(cell, "switch_to", &path)?;
            let before = cell.switches().len();
            sim("switch_to", cell.start_push_toward(i, p))?;
            (cell.paths()[i].name().to_string(), before)
        };
        // Until the push is over and a transition (if one started) has completed.
        let done = run_until(&s2, MAX_WAIT, |c| {
            let pushing = c
                .push_task()
                .is_some_and(|p| !matches!(p.stage, PushStage::Done { .. }));
            !pushing && !c.controller().signals().in_transition
        })?;
        let s = lock(&s2)?;
        let ok = done
            && s.cell
                .as_ref()
                .is_some_and(|c| c.switches()[before..].iter().any(|w| w.completed && w.to == target));
        Ok(Dynamic::from_bool(ok))
    };
    let g = switch_to.clone();
    e.register_fn("switch_to", switch_to);
    e.register_fn("switch_to", move |path: Dynamic| g(path, Dynamic::UNIT));
    reg!(e, st, "teach", |s, c, name| {
        let name = string("teach name", &name)?;
        let tp = sim("teach", s.cell()?.teach(&name))?.clone();
        let q = pathsnap_control::rotation::quat_from_wxyz(tp.quat);
        let mut m = Map::new();
        m.insert("pos".into(), arr(&tp.pos));
        m.insert("euler".into(), arr(&euler_zyz_of(&q)));
        m.insert("hole".into(), Dynamic::from_int(tp.reference_hole as INT));
        m.insert(
            "position_error_mm".into(),
            Dynamic::from_float(tp.position_error_m * 1e3),
        );
        m.insert(
            "orientation_error_deg".into(),
            Dynamic::from_float(tp.orientation_error_deg),
        );
        Ok(Dynamic::from_map(m))
    });
    reg!(e, st, "taught_count", |s, c| Ok(Dynamic::from_int(
        s.cell()?.taught().count() as INT
    )));
}

fn register_drilling(e: &mut Engine, st: &St) {
    reg!(e, st, "spindle", |s, c, on| {
        let on = boolean("spindle", &on)?;
        s.cell()?.set_spindle(on);
        unit()
    });
    reg!(e, st, "start_drilling", |s, c, opts| {
        let p = options("start_drilling options", &opts, DrillTaskParams::default())?;
        sim("start_drilling", s.cell()?.start_drilling(p))?;
        unit()
    });
    reg!(e, st, "drilling", |s, c| {
        let busy = s
            .cell()?
            .drill_task()
            .is_some_and(|d| !matches!(d.stage, DrillStage::Done { .. }));
        Ok(Dynamic::from_bool(busy))
    });
    let s2 = st.clone();
    let drill_hole = move |opts: Dynamic| -> R<Dynamic> {
        let t0 = {
            let mut s = lock(&s2)?;
            let p = options("drill_hole options", &opts, DrillTaskParams::default())?;
            let cell = s.cell()?;
            sim("drill_hole", cell.start_drilling(p))?;
            cell.t()
        };
        run_until(&s2, MAX_WAIT, |c| {
            c.drill_task()
                .is_none_or(|d| matches!(d.stage, DrillStage::Done { .. }))
        })?;
        let mut s = lock(&s2)?;
        let cell = s.cell()?;
        let d = cell.drill_task().copied();
        let mut m = Map::new();
        let through = matches!(d.map(|d| d.stage), Some(DrillStage::Done { through: true }));
        m.insert("through".into(), Dynamic::from_bool(through));
        m.insert("panel".into(), Dynamic::from_int(d.map_or(0, |d| d.panel as INT + 1)));
        m.insert(
            "path".into(),
            Dynamic::from_int(d.and_then(|d| d.path).map_or(-1, |p| p as INT)),
        );
        m.insert("duration_s".into(), Dynamic::from_float(cell.t() - t0));
        m.insert(
            "breakthrough_s".into(),
            Dynamic::from_float(d.and_then(|d| d.breakthrough_at).map_or(-1.0, |b| b - t0)),
        );
        Ok(Dynamic::from_map(m))
    };
    let s3 = st.clone();
    let identify = move |opts: Dynamic| -> R<Dynamic> {
        let mut s = lock(&s3)?;
        s.check_held()?;
        let o = options("identify_load options", &opts, pathsnap_sim::IdentifyOptions::default())?;
        let report = sim("identify_load", s.cell()?.identify_load(&o))?;
        let v = serde_json::to_value(&report).or_else(|e| fail(format!("identify_load: {e}")))?;
        Ok(from_json(&v))
    };
    let i2 = identify.clone();
    e.register_fn("identify_load", identify);
    e.register_fn("identify_load", move || i2(Dynamic::UNIT));
    let g = drill_hole.clone();
    e.register_fn("drill_hole", drill_hole);
    e.register_fn("drill_hole", move || g(Dynamic::UNIT));
    reg!(e, st, "drill_phase", |s, c| Ok(Dynamic::from(
        phase_name(s.cell()?.drill_output().state.phase).to_string()
    )));
    reg!(e, st, "drill_stage", |s, c| Ok(Dynamic::from(
        s.cell()?.drill_task().map_or("none", |d| d.stage.name()).to_string()
    )));
    reg!(e, st, "hole_depth", |s, c| Ok(Dynamic::from_float(
        s.cell()?.drill_output().state.hole_depth
    )));
    reg!(e, st, "holes_drilled", |s, c| Ok(Dynamic::from_int(
        s.cell()?.holes_drilled() as INT
    )));
}

fn register_time(e: &mut Engine, st: &St) {
    reg!(e, st, "run", |s, c, secs| {
        let secs = num_in("run seconds", &secs, 0.0, MAX_WAIT, " s")?;
        s.run_for(secs)?;
        unit()
    });
    reg!(e, st, "time", |s, c| Ok(Dynamic::from_float(s.cell()?.t())));
    reg!(e, st, "dt", |s, c| Ok(Dynamic::from_float(s.cell()?.dt())));
    let s2 = st.clone();
    e.register_fn(
        "wait_until",
        move |ctx: NativeCallContext, cond: FnPtr, timeout: Dynamic| -> R<Dynamic> {
            let timeout = num_in("wait_until timeout", &timeout, 0.0, MAX_WAIT, " s")?;
            let t_end = lock(&s2)?.cell()?.t() + timeout;
            loop {
                let ok = cond.call_within_context::<Dynamic>(&ctx, ())?;
                let Ok(ok) = ok.as_bool() else {
                    return fail(format!(
                        "wait_until: the condition must return true or false, got {}",
                        ok.type_name()
                    ));
                };
                if ok {
                    return Ok(Dynamic::from_bool(true));
                }
                let mut s = lock(&s2)?;
                if s.cell()?.t() >= t_end - 1e-9 {
                    return Ok(Dynamic::from_bool(false));
                }
                s.step()?;
            }
        },
    );
}

fn register_queries(e: &mut Engine, st: &St) {
    reg!(e, st, "tcp_pos", |s, c| Ok(arr3(&s.cell()?.tcp().pos)));
    reg!(e, st, "tcp_euler", |s, c| Ok(arr(&s.cell()?.tcp_euler_zyz_deg())));
    reg!(e, st, "tcp_quat", |s, c| Ok(arr(
        &pathsnap_control::rotation::quat_to_wxyz(&s.cell()?.tcp().rot)
    )));
    reg!(e, st, "tcp_axis", |s, c| Ok(arr3(&s.cell()?.tcp().axis())));
    reg!(e, st, "tcp_speed", |s, c| Ok(Dynamic::from_float(
        s.cell()?.tcp().vel().norm()
    )));
    reg!(e, st, "q_deg", |s, c| {
        let q = s.cell()?.plant().output().q;
        Ok(arr(q.map(f64::to_degrees).as_slice()))
    });
    reg!(e, st, "joint_margin_deg", |s, c| Ok(Dynamic::from_float(
        s.cell()?.joint_margin().to_degrees()
    )));
    reg!(e, st, "manipulability", |s, c| Ok(Dynamic::from_float(
        s.cell()?.controller().signals().manipulability
    )));
    reg!(e, st, "torque_saturated", |s, c| Ok(Dynamic::from_bool(
        s.cell()?.plant().output().torque_saturated
    )));
    reg!(e, st, "tau", |s, c| Ok(arr(s.cell()?.controller().tau().as_slice())));
    reg!(e, st, "path_count", |s, c| Ok(Dynamic::from_int(
        s.cell()?.paths().len() as INT
    )));
    reg!(e, st, "path_name", |s, c, p| {
        let cell = s.cell()?;
        let i = path_index(cell, "path_name", &p)?;
        Ok(Dynamic::from(cell.paths()[i].name().to_string()))
    });
    reg!(e, st, "path_point", |s, c, p, along| {
        let cell = s.cell()?;
        let i = path_index(cell, "path_point", &p)?;
        let path = &cell.paths()[i];
        let a = num_in("path_point distance", &along, -10.0, 10.0, " m")?;
        let (lo, hi) = path.domain();
        if path.as_line().is_none() && !(0.0..=path.length()).contains(&a) {
            return fail(format!("path_point: {a} m beyond the path (0 ..= {} m)", path.length()));
        }
        let pos = match path.as_line() {
            // Lines extend along their direction (points before the start or past the end).
            Some((start, dir, _)) => start + a * dir,
            None => path.sample(lo + (hi - lo) * a / path.length().max(1e-12)).pos,
        };
        Ok(arr3(&pos))
    });
    reg!(e, st, "path_euler", |s, c, p| {
        let cell = s.cell()?;
        let i = path_index(cell, "path_euler", &p)?;
        Ok(arr(&euler_zyz_of(&cell.paths()[i].start_orientation())))
    });
    reg!(e, st, "path_axis", |s, c, p| {
        let cell = s.cell()?;
        let i = path_index(cell, "path_axis", &p)?;
        let path = &cell.paths()[i];
        let (lo, _) = path.domain();
        Ok(arr3(&path.sample(lo).e_par))
    });
    reg!(e, st, "path_length", |s, c, p| {
        let cell = s.cell()?;
        let i = path_index(cell, "path_length", &p)?;
        Ok(Dynamic::from_float(cell.paths()[i].length()))
    });
    reg!(e, st, "hole_pos", |s, c, n| Ok(arr(&hole("hole_pos", &n)?.pos)));
    reg!(e, st, "hole_euler", |s, c, n| Ok(arr(
        &hole("hole_euler", &n)?.euler_zyz_deg
    )));
    reg!(e, st, "hole_axis", |s, c, n| {
        let h = hole("hole_axis", &n)?;
        Ok(arr3(&(quat_from_euler_deg(h.euler_zyz_deg) * Vector3::z())))
    });
    reg!(e, st, "active_path", |s, c| {
        let cell = s.cell()?;
        Ok(Dynamic::from_int(cell.working_path().map_or(-1, |i| i as INT)))
    });
    reg!(e, st, "active_name", |s, c| {
        let cell = s.cell()?;
        Ok(Dynamic::from(
            cell.working_path()
                .map_or(String::new(), |i| cell.paths()[i].name().to_string()),
        ))
    });
    macro_rules! per_path {
        ($name:literal, |$cell:ident, $i:ident| $val:expr) => {
            reg!(e, st, $name, |s, c, p| {
                let $cell = s.cell()?;
                let $i = path_index($cell, $name, &p)?;
                Ok(Dynamic::from_float($val))
            });
        };
    }
    per_path!("mu", |cell, i| cell.controller().signals().paths[i].mu);
    per_path!("mu_t", |cell, i| cell.controller().signals().paths[i].mu_t);
    per_path!("mu_r", |cell, i| cell.controller().signals().paths[i].mu_r);
    per_path!("distance", |cell, i| cell.controller().signals().paths[i].d_t);
    per_path!("transversal_error", |cell, i| {
        let p = cell.controller().signals().paths[i];
        p.xi[1].hypot(p.xi[2])
    });
    per_path!("rotation_error", |cell, i| cell.controller().signals().paths[i].d_r);
    per_path!("belief", |cell, i| cell
        .controller()
        .signals()
        .beliefs
        .get(i)
        .copied()
        .unwrap_or(0.0));
    per_path!("max_transversal_error", |cell, i| cell.summary().paths[i]
        .max_transversal_error_m);
    per_path!("max_rotation_error", |cell, i| cell.summary().paths[i]
        .max_rotation_error);
    per_path!("active_time", |cell, i| cell.summary().paths[i].active_time_s);
    reg!(e, st, "xi", |s, c, p| {
        let cell = s.cell()?;
        let i = path_index(cell, "xi", &p)?;
        Ok(arr(&cell.controller().signals().paths[i].xi))
    });
    reg!(e, st, "beliefs", |s, c| Ok(arr(&s
        .cell()?
        .controller()
        .signals()
        .beliefs)));
    reg!(e, st, "mu_sum", |s, c| Ok(Dynamic::from_float(
        s.cell()?.controller().signals().mu
    )));
    reg!(e, st, "nu_t", |s, c| Ok(Dynamic::from_float(
        s.cell()?.controller().signals().nu_t
    )));
    reg!(e, st, "nu_r", |s, c| Ok(Dynamic::from_float(
        s.cell()?.controller().signals().nu_r
    )));
    reg!(e, st, "in_transition", |s, c| Ok(Dynamic::from_bool(
        s.cell()?.controller().signals().in_transition
    )));
    reg!(e, st, "orientation_active", |s, c| {
        let cell = s.cell()?;
        let sig = cell.controller().signals();
        let name = match (cell.controller().mode(), sig.active) {
            (Mode::OrientationSnap, Some(i)) => cell.controller().grid()[i].name().to_string(),
            _ => String::new(),
        };
        Ok(Dynamic::from(name))
    });
    reg!(e, st, "orientation_mu", |s, c, rot| {
        let q = euler("orientation_mu orientation", &rot)?;
        let cell = s.cell()?;
        let grid = cell.controller().grid();
        let sig = cell.controller().signals();
        let Some((i, _)) = grid
            .iter()
            .enumerate()
            .map(|(i, g)| (i, g.start_orientation().angle_to(&q)))
            .filter(|(_, a)| *a < 1e-6)
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return fail("orientation_mu: that orientation is not on the Orientation Snap grid");
        };
        Ok(Dynamic::from_float(sig.orientation_mu_r.get(i).copied().unwrap_or(0.0)))
    });
    reg!(e, st, "orientation_error", |s, c, rot| {
        let q = euler("orientation_error orientation", &rot)?;
        let q_t = s.cell()?.tcp().rot;
        Ok(Dynamic::from_float(
            pathsnap_control::rotation::quat_error(&q_t, &q).norm(),
        ))
    });
    reg!(e, st, "damping_lambda", |s, c| Ok(Dynamic::from_float(
        s.cell()?.controller().signals().lambda_sq.sqrt()
    )));
    reg!(e, st, "switch_events", |s, c| {
        let list = s
            .cell()?
            .switches()
            .iter()
            .map(|w| {
                let mut m = Map::new();
                m.insert("t0".into(), Dynamic::from_float(w.t0_s));
                m.insert("t1".into(), Dynamic::from_float(w.t1_s));
                m.insert("from".into(), Dynamic::from(w.from.clone()));
                m.insert("to".into(), Dynamic::from(w.to.clone()));
                m.insert("completed".into(), Dynamic::from_bool(w.completed));
                Dynamic::from_map(m)
            })
            .collect();
        Ok(Dynamic::from_array(list))
    });
    reg!(e, st, "f_est", |s, c| Ok(arr(&s.cell()?.controller().signals().f_est)));
    reg!(e, st, "f_measured", |s, c| Ok(arr(&s
        .cell()?
        .controller()
        .signals()
        .f_ext)));
    reg!(e, st, "f_operator", |s, c| Ok(wrench_arr(
        &s.cell()?.operator_wrench().total
    )));
    reg!(e, st, "f_drill", |s, c| Ok(wrench_arr(
        &s.cell()?.drill_output().wrench
    )));
    reg!(e, st, "f_true", |s, c| {
        let cell = s.cell()?;
        Ok(wrench_arr(&(cell.operator_wrench().total + cell.drill_output().wrench)))
    });
    reg!(e, st, "switch_count", |s, c| Ok(Dynamic::from_int(
        s.cell()?.switches().iter().filter(|w| w.completed).count() as INT
    )));
    reg!(e, st, "snap_count", |s, c| Ok(Dynamic::from_int(
        s.cell()?.snaps().iter().filter(|w| w.event == "in").count() as INT
    )));
    reg!(e, st, "snap_out_count", |s, c| Ok(Dynamic::from_int(
        s.cell()?.snaps().iter().filter(|w| w.event == "out").count() as INT
    )));
    reg!(e, st, "max_torque_step", |s, c| Ok(Dynamic::from_float(
        s.cell()?.summary().max_torque_step_nm
    )));
    reg!(e, st, "torque_step_window", |s, c| Ok(Dynamic::from_float(
        s.cell()?.torque_step_window()
    )));
    reg!(e, st, "reset_torque_step_window", |s, c| {
        s.cell()?.reset_torque_step_window();
        unit()
    });
    reg!(e, st, "min_joint_margin_deg", |s, c| Ok(Dynamic::from_float(
        s.cell()?.summary().min_joint_margin_deg
    )));
    reg!(e, st, "max_operator_force", |s, c| Ok(Dynamic::from_float(
        s.cell()?.summary().max_operator_force_n
    )));
    reg!(e, st, "events", |s, c| {
        let list = s
            .cell()?
            .events()
            .iter()
            .map(|ev| Dynamic::from(format!("{:.3} {}: {}", ev.t, ev.source, ev.message)))
            .collect();
        Ok(Dynamic::from_array(list))
    });
}

fn register_expect(e: &mut Engine, st: &St) {
    reg!(e, st, "expect", |s, ctx, cond, msg| {
        let ok = boolean("expect condition", &cond)?;
        let msg = string("expect message", &msg)?;
        record_expectation(s, &ctx, ok, msg)
    });
    reg!(e, st, "expect_near", |s, ctx, a, b, tol, msg| {
        let (a, b) = (num("expect_near value", &a)?, num("expect_near expected", &b)?);
        let tol = num_in("expect_near tolerance", &tol, 0.0, f64::MAX, "")?;
        let msg = string("expect_near message", &msg)?;
        let ok = (a - b).abs() <= tol;
        record_expectation(s, &ctx, ok, format!("{msg}: {a} is not within {tol} of {b}"))
    });
    reg!(e, st, "expect_below", |s, ctx, x, limit, msg| {
        let (x, limit) = (num("expect_below value", &x)?, num("expect_below limit", &limit)?);
        let msg = string("expect_below message", &msg)?;
        record_expectation(s, &ctx, x <= limit, format!("{msg}: {x} > {limit}"))
    });
    reg!(e, st, "expect_above", |s, ctx, x, limit, msg| {
        let (x, limit) = (num("expect_above value", &x)?, num("expect_above limit", &limit)?);
        let msg = string("expect_above message", &msg)?;
        record_expectation(s, &ctx, x >= limit, format!("{msg}: {x} < {limit}"))
    });
    reg!(e, st, "note", |s, ctx, msg| {
        let text = msg.to_string();
        let at = s.at(ctx.call_position());
        s.cell()?.event(EventLevel::Info, "script", format!("{at}: {text}"));
        unit()
    });
}
