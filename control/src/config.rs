//! Whether a mode and a parameter set make a valid configuration for a set of paths: checked
//! as one whole, so a change of mode and parameters together is accepted or refused as a unit.

use crate::error::ControlError;
use crate::mode::Mode;
use crate::params::ControllerParams;
use crate::path::Path;

/// Validates `params` for `mode` with these paths and Orientation Snap grid. The error names
/// the mode and, where a whole part of the parameters does not fit it, why.
pub fn validate(params: &ControllerParams, mode: &Mode, paths: &[Path], grid: &[Path]) -> Result<(), ControlError> {
    validate_inner(params, mode, paths, grid).map_err(|e| with_mode(e, *mode))
}

/// Adds "in <mode>" to the allowed range of an error.
fn with_mode(e: ControlError, mode: Mode) -> ControlError {
    match e {
        ControlError::Invalid { field, value, allowed } => ControlError::Invalid {
            field,
            value,
            allowed: format!("{allowed}, in {}", mode.label()),
        },
        e => e,
    }
}

fn translational_impedance(params: &ControllerParams, mode: &Mode) -> Result<(), ControlError> {
    if params.impedance.mass[..3].iter().all(|m| *m == 0.0) {
        return Err(ControlError::invalid(
            "impedance.mass[0..3]",
            "0 (no translational path impedance, as in the teach-in parameters of Table A.3)",
            format!(
                "a translational virtual mass > 0: {} needs a translational path controller",
                mode.label()
            ),
        ));
    }
    params.impedance.validate("impedance", true, true)
}

fn validate_inner(params: &ControllerParams, mode: &Mode, paths: &[Path], grid: &[Path]) -> Result<(), ControlError> {
    params.validate_common()?;
    match *mode {
        Mode::GravityCompensation => Ok(()),
        Mode::PathFollowing { path } => {
            if path >= paths.len() {
                return Err(ControlError::invalid(
                    "mode.path",
                    path,
                    format!("a path index 0 ..= {} ({} paths)", paths.len() as i64 - 1, paths.len()),
                ));
            }
            if !paths[path].has_position() {
                return Err(ControlError::invalid(
                    "mode.path",
                    format!("{path} ({} is an orientation without position)", paths[path].name()),
                    "a path with a position (use the Orientation Snap for orientations)",
                ));
            }
            translational_impedance(params, mode)?;
            // An entry transition reaches the path with the trajectory controller.
            params.switch.validate()
        }
        Mode::SnapIn => {
            if !paths.iter().any(Path::has_position) {
                return Err(ControlError::invalid(
                    "paths",
                    format!("{} paths with a position", 0),
                    "at least one path for Path Snap-In",
                ));
            }
            translational_impedance(params, mode)?;
            params.snap.validate(&params.impedance, true)
        }
        Mode::PathSwitch => {
            let with_pos = paths.iter().filter(|p| p.has_position()).count();
            if with_pos < 2 || with_pos != paths.len() {
                return Err(ControlError::invalid(
                    "paths",
                    format!("{} paths, {with_pos} with a position", paths.len()),
                    "at least two paths for Path Switch, all with a position",
                ));
            }
            translational_impedance(params, mode)?;
            // The transition ends on the path at rest transversally ((4.57)-(4.62), the
            // thesis's special case of (4.54)-(4.56)).
            let sp = &params.setpoint;
            for (name, v) in [
                ("setpoint.xi", &sp.xi),
                ("setpoint.xi_dot", &sp.xi_dot),
                ("setpoint.xi_ddot", &sp.xi_ddot),
            ] {
                if v[1] != 0.0 || v[2] != 0.0 {
                    return Err(ControlError::invalid(
                        name,
                        format!("{v:?}"),
                        "zero transversal entries ([1], [2]) in Path Switch (transitions end on the path)",
                    ));
                }
            }
            params.switch.validate()
        }
        Mode::OrientationSnap => {
            if grid.is_empty() {
                return Err(ControlError::invalid(
                    "grid",
                    "0 orientations",
                    "at least one orientation",
                ));
            }
            params.impedance.validate("impedance", false, true)?;
            params.snap.validate(&params.impedance, false)
        }
    }
}
