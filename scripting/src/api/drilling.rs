//! Drilling and pushing toward a path: the operator behaviours over many steps.

use pathsnap_sim::messages::phase_name;
use pathsnap_sim::{DrillStage, DrillTaskParams};
use rhai::{Dynamic, Engine, Map, NativeCallContext, INT};

use crate::convert::*;
use crate::state::State;

use super::common::*;

pub(super) fn register(e: &mut Engine, st: &St) {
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
