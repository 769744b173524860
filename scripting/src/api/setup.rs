//! The cell's setup before the first step: robot, tool, paths, panels, seeds, settings.

use pathsnap_control::TaskFile;
use pathsnap_models::{InertiaSet, ToolKind};
use pathsnap_plant::{reference_cell_panels, Panel, PlywoodParams};
use pathsnap_sim::reference::{self};
use rhai::{Dynamic, Engine, NativeCallContext, INT};

use crate::convert::*;
use crate::state::State;

use super::common::*;

pub(super) fn register(e: &mut Engine, st: &St) {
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
        crate::settings::variable_value(&name, &default, o).or_else(|e| fail(e.to_string()))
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
