//! What the controller FMU's parameters build, for the FMU and for native runs
//! ([`default_controller`], [`crate::cosim`]): the tasks file and the preset resolved (a name,
//! inline JSON or a file looked up in the resources directory), the tunable gains set over the
//! preset's values (a negative value keeps the preset's), the controller's robot model and an
//! identified model installed; and `Setup`, what the controller was built from, which the
//! FMU state stores next to the controller's snapshot so that a restore rebuilds the same
//! controller.

use std::path::Path;

use pathsnap_control::gains::{with_gains, Gain, GAINS};
use pathsnap_control::{Controller, ControllerParams, Mode, Preset, PresetChoice, TaskFile};
use pathsnap_fmu::files::read_text;
use pathsnap_fmu::params::ParamStore;
use pathsnap_fmu::{FmuError, Value};
use pathsnap_models::iiwa14;
use pathsnap_sim::IdentifiedModel;
use serde::{Deserialize, Serialize};

use super::{rows, MAX_PATHS, N, TICK};
use crate::slots::one_based;
use crate::tasks::{BUNDLED_TASKS, BUNDLED_TASKS_FILE};

/// The controller mode of a `mode` input code (`follow_path` 1-based, used by code 4).
pub fn mode_from_code(code: i32, follow_path: i32) -> Result<Mode, FmuError> {
    let path = usize::try_from(i64::from(follow_path) - 1);
    match (Mode::from_code(code, path.unwrap_or(0)), path) {
        (Some(Mode::PathFollowing { .. }), Err(_)) => Err(FmuError::new(format!(
            "input 'follow_path' = {follow_path} (allowed: 1 ..= {MAX_PATHS})"
        ))),
        (Some(mode), _) => Ok(mode),
        (None, _) => Err(FmuError::new(format!(
            "input 'mode' = {code} (allowed: {})",
            Mode::CODES
        ))),
    }
}

/// The controller mode the `mode` and `follow_path` inputs select.
pub(super) fn mode_of(p: &ParamStore) -> Result<Mode, FmuError> {
    mode_from_code(p.integer("mode")?, p.integer("follow_path")?)
}

/// The gains set (>= 0) as overrides of the preset's: `(gain, value)`.
fn overrides(p: &ParamStore) -> impl Iterator<Item = (&'static Gain, f64)> + '_ {
    GAINS
        .iter()
        .filter_map(|g| p.real(g.name).ok().filter(|v| *v >= 0.0).map(|v| (g, v)))
}

/// The preset's parameters with the overrides of the tunable parameters.
pub(super) fn effective(p: &ParamStore, base: &ControllerParams) -> Result<ControllerParams, FmuError> {
    let mut c = with_gains(*base, overrides(p));
    c.tau_ext_feedback = p.boolean("tau_ext_feedback")?;
    c.torque_saturation = p.boolean("torque_saturation")?;
    Ok(c)
}

/// "preset 'snap_in', k_t = 5000": what the parameters came from, for messages.
pub(super) fn describe(p: &ParamStore) -> String {
    let mut s = format!("preset '{}'", p.string("preset").unwrap_or("?"));
    for (g, v) in overrides(p) {
        s.push_str(&format!(", {} = {v}", g.name));
    }
    s
}

/// Where the tasks file and a preset file are looked up (with the resources directory).
const RESOURCES: &str = "the FMU's resources directory";

/// The preset's parameters (a built-in name or a JSON file).
pub(super) fn load_preset(value: &str, resources: Option<&Path>) -> Result<ControllerParams, FmuError> {
    let bad = |e: &dyn std::fmt::Display| FmuError::new(format!("parameter 'preset': {e}"));
    if let PresetChoice::Named(p) = Preset::choose(value).map_err(|e| bad(&e))? {
        return Ok(p.params());
    }
    let (text, source) = read_text("preset", value, &[(RESOURCES, resources)])?;
    match ControllerParams::from_json(&text) {
        Ok(p) if p.sample_time == TICK => Ok(p),
        Ok(p) => Err(bad(&format!(
            "{source}: sample_time {} s (allowed: {TICK} s, the FMU's tick)",
            p.sample_time
        ))),
        Err(e) => Err(bad(&format!("{source}: {e}"))),
    }
}

/// What the controller was built from and what it did, the part of the FMU state payload
/// besides the controller's snapshot (CBOR; the field names are the format).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Setup {
    pub(super) tasks_json: String,
    pub(super) tasks_source: String,
    /// The installed identified model's JSON and where it came from (absent in version 1).
    #[serde(default)]
    pub(super) identified: Option<(String, String)>,
    /// The preset's parameters before the tunable overrides.
    pub(super) base: ControllerParams,
    /// The mode of the last tick (None before the first).
    pub(super) stepped: Option<Mode>,
    /// Path Switch events already logged.
    pub(super) events_logged: u64,
}

/// The built controller and its [`Setup`]; `Sim<ControllerSnapshot<N>>` is the FMU state
/// payload.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Sim<C = Controller<N>> {
    #[serde(flatten)]
    pub(super) from: Setup,
    pub(super) controller: C,
}

impl Sim {
    pub(super) fn build(params: &ParamStore, resources: Option<&Path>) -> Result<Sim, FmuError> {
        let (tasks_json, tasks_source) = match params.string("tasks")?.trim() {
            "" => (BUNDLED_TASKS.to_string(), format!("bundled {BUNDLED_TASKS_FILE}")),
            v => read_text("tasks", v, &[(RESOURCES, resources)])?,
        };
        let base = load_preset(params.string("preset")?, resources)?;
        let cwd = std::env::current_dir().ok();
        let dirs = [("the working directory", cwd.as_deref()), (RESOURCES, resources)];
        let identified = match params.string("identified_model")?.trim() {
            "" => None,
            v => Some(read_text("identified_model", v, &dirs)?),
        };
        let (stepped, events_logged) = (None, 0);
        let from = Setup {
            tasks_json,
            tasks_source,
            identified,
            base,
            stepped,
            events_logged,
        };
        Sim::of(params, mode_of(params)?, from)
    }

    /// The controller `from` describes, in `mode`, before its first tick.
    pub(super) fn of(params: &ParamStore, mode: Mode, from: Setup) -> Result<Sim, FmuError> {
        let source = &from.tasks_source;
        let paths = TaskFile::parse(&from.tasks_json)
            .map_err(|e| FmuError::new(format!("parameter 'tasks' ({source}): {e}")))?;
        if paths.len() > MAX_PATHS {
            return Err(FmuError::new(format!(
                "parameter 'tasks' ({source}): {} paths (allowed: at most {MAX_PATHS})",
                paths.len()
            )));
        }
        let model = iiwa14(params.parse("inertia_set")?, params.parse("tool")?)
            .map_err(|e| FmuError::new(format!("robot model: {e}")))?;
        let mut ctrl = Controller::new(model, effective(params, &from.base)?, paths, mode).map_err(|e| {
            let (code, label) = (mode.code(), mode.label());
            FmuError::new(format!("controller ({}, mode {code} = {label}): {e}", describe(params)))
        })?;
        if let Some((json, source)) = &from.identified {
            let bad =
                |e: &dyn std::fmt::Display| FmuError::new(format!("parameter 'identified_model' ({source}): {e}"));
            let model = IdentifiedModel::from_json(json).map_err(|e| bad(&e))?;
            if ctrl.model().tool().inertia.is_none() {
                return Err(bad(
                    &"the controller's model has no tool (parameter 'tool' = none), so no load data \
                     to install; identified models are for tool = drill",
                ));
            }
            model.install(&mut ctrl, true, true).map_err(|e| bad(&e))?;
        }
        Ok(Sim { from, controller: ctrl })
    }
}

/// The controller exactly as the FMU builds it with its default parameters except `preset`
/// (a name or an absolute `.json` path), the bundled tasks and `mode`: what a native run
/// compares against.
pub fn default_controller(preset: &str, mode: Mode) -> Result<Controller<N>, FmuError> {
    let mut params = rows().defaults();
    params.set("preset", Value::from(preset))?;
    params.set("mode", Value::Integer(mode.code()))?;
    if let Mode::PathFollowing { path } = mode {
        params.set("follow_path", Value::Integer(one_based(Some(path))))?;
    }
    Ok(Sim::build(&params, None)?.controller)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::DEFAULT_PRESET;

    #[test]
    fn a_preset_file_is_read_and_checked_against_the_tick() {
        assert_eq!(load_preset("path_switch", None), Ok(Preset::PathSwitch.params()));
        let mut p = Preset::PathSwitch.params();
        p.tau_ext_feedback = !p.tau_ext_feedback;
        let json = serde_json::to_string(&p).expect("encode");
        let read = load_preset(&json, None).expect("inline JSON");
        assert_eq!((read.tau_ext_feedback, read.sample_time), (p.tau_ext_feedback, TICK));
        p.sample_time = 2e-3;
        let json = serde_json::to_string(&p).expect("encode");
        assert_eq!(
            load_preset(&json, None).expect_err("another sample time").message(),
            "parameter 'preset': inline JSON: sample_time 0.002 s (allowed: 0.001 s, the FMU's tick)"
        );
        let e = load_preset("{\"k\": 1}", None).expect_err("not ControllerParams");
        assert!(
            e.message().starts_with("parameter 'preset': inline JSON: "),
            "{}",
            e.message()
        );
        let e = load_preset("nowhere.json", None).expect_err("no resources directory");
        assert!(e.message().contains(RESOURCES), "{}", e.message());
    }

    #[test]
    fn the_overrides_are_the_gains_set_non_negative() {
        let mut p = rows().defaults();
        assert_eq!(describe(&p), "preset 'snap_in'", "every gain defaults to the preset's");
        p.set("k_t", Value::Real(5000.0)).expect("k_t");
        p.set("d_par", Value::Real(0.0)).expect("d_par");
        assert_eq!(
            describe(&p),
            "preset 'snap_in', k_t = 5000, d_par = 0",
            "in the order of GAINS"
        );
        let base = DEFAULT_PRESET.params();
        let c = effective(&p, &base).expect("effective");
        let k_t = GAINS.iter().find(|g| g.name == "k_t").expect("k_t");
        let d_par = GAINS.iter().find(|g| g.name == "d_par").expect("d_par");
        assert_eq!((k_t.get(&c), d_par.get(&c)), (5000.0, 0.0));
        assert!(c.torque_saturation && !c.tau_ext_feedback, "the start values");
    }
}
