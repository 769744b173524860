//! What a scenario can read: the TCP, paths, weights, the controller's signals, the drill.

use nalgebra::Vector3;
use pathsnap_control::Mode;
use pathsnap_sim::euler_zyz_of;
use pathsnap_sim::reference::quat_from_euler_deg;
use rhai::{Dynamic, Engine, Map, NativeCallContext, INT};

use crate::convert::*;
use crate::state::State;

use super::common::*;

pub(super) fn register(e: &mut Engine, st: &St) {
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
