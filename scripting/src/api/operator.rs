//! The synthetic operator: grabbing, guiding, moving, pushing, releasing.

use nalgebra::{UnitQuaternion, Vector6};
use pathsnap_sim::{euler_zyz_of, ProfileFrame, PushParams, PushStage};
use rhai::{Dynamic, Engine, Map, NativeCallContext, INT};

use crate::convert::*;
use crate::state::State;

use super::common::*;

pub(super) fn register(e: &mut Engine, st: &St) {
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
