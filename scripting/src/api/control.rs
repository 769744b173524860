//! The controller at run time: modes, presets, parameter changes (immediate or held).

use pathsnap_control::{ControllerParams, Mode, Preset};
use rhai::{Dynamic, Engine, NativeCallContext};

use crate::convert::*;
use crate::state::{HeldChange, State};

use super::common::*;

pub(super) fn register(e: &mut Engine, st: &St) {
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
