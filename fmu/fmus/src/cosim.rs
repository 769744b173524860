//! The native plant and controller coupled exactly as a co-simulation master couples
//! `pathsnap_plant.fmu` and `pathsnap_controller.fmu` (both with default parameters except
//! the plant's `q0`, the controller's `preset` and its `mode`), at the 1 ms tick:
//!
//! 1. the controller steps with the plant's current outputs `q`, `dq`, `tau_ext`;
//! 2. the plant steps with that torque and the operator wrench of that step.
//!
//! This is the Gauss-Seidel loop of `examples/fmpy_cosim.py` (controller first); the FMU-in-
//! the-loop tests (Rust over dlopen, Python over fmpy) compare against it, bit for bit.
//! The wrench sequence is a [`WrenchSchedule`] (CSV `t, fx, fy, fz, tx, ty, tz`, held from
//! each row's time on).

use nalgebra::{SVector, Vector6};
use pathsnap_control::{Controller, ControllerInput, Mode, Preset};
use pathsnap_models::{iiwa14, spatial::quat_wxyz, InertiaSet, ToolKind};
use pathsnap_plant::{Plant, PlantConfig, PlantInput, PlantState};

use crate::controller::{default_controller, mode_from_code, Last, TICK};

/// Tolerance of the schedule's time look-up: a row applies from `t_row - SCHEDULE_TOL` on.
pub const SCHEDULE_TOL: f64 = 1e-9;

/// Why a wrench schedule or the native co-simulation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CosimError {
    /// A schedule row (1-based) holds a non-finite time or value.
    #[error("wrench row {row}: non-finite value")]
    NonFinite {
        /// The row, 1-based.
        row: usize,
    },
    /// A schedule row (1-based) goes back in time.
    #[error("wrench row {row}: time {t} s before the previous row's")]
    Unordered {
        /// The row, 1-based.
        row: usize,
        /// Its time \[s\].
        t: f64,
    },
    /// A CSV line (1-based) does not have the 7 columns `t, fx, fy, fz, tx, ty, tz`.
    #[error("wrench line {line}: {columns} columns, expected 7")]
    Columns {
        /// The line, 1-based.
        line: usize,
        /// Its number of columns.
        columns: usize,
    },
    /// A CSV line (1-based) holds a field that is not a number.
    #[error("wrench line {line}: {reason}: {text:?}")]
    NotANumber {
        /// The line, 1-based.
        line: usize,
        /// The parser's message.
        reason: String,
        /// The line's text.
        text: String,
    },
    /// The plant or the controller could not be built as the FMUs build them.
    #[error("{0}")]
    Setup(String),
    /// A step failed (`what` = controller or plant).
    #[error("{what} step at t = {t} s: {reason}")]
    Step {
        /// `controller` or `plant`.
        what: &'static str,
        /// Time of the step \[s\].
        t: f64,
        /// The step's error.
        reason: String,
    },
}

/// A piecewise-constant TCP wrench `[force; torque]` (base frame) over time.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WrenchSchedule {
    rows: Vec<(f64, [f64; 6])>,
}

impl WrenchSchedule {
    /// From `(t, wrench)` rows with non-decreasing, finite times and finite values.
    pub fn new(rows: Vec<(f64, [f64; 6])>) -> Result<Self, CosimError> {
        for (i, (t, w)) in rows.iter().enumerate() {
            if !t.is_finite() || w.iter().any(|x| !x.is_finite()) {
                return Err(CosimError::NonFinite { row: i + 1 });
            }
            if i > 0 && *t < rows[i - 1].0 {
                return Err(CosimError::Unordered { row: i + 1, t: *t });
            }
        }
        Ok(Self { rows })
    }

    /// Parses CSV lines `t, fx, fy, fz, tx, ty, tz` (s, N, N.m). Blank lines, lines starting
    /// with `#` and a first line that is not numeric (a header) are skipped.
    pub fn parse_csv(text: &str) -> Result<Self, CosimError> {
        let mut rows = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let parsed: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
            match parsed {
                Ok(v) if v.len() == 7 => rows.push((v[0], [v[1], v[2], v[3], v[4], v[5], v[6]])),
                Ok(v) => {
                    return Err(CosimError::Columns {
                        line: n + 1,
                        columns: v.len(),
                    })
                }
                Err(_) if rows.is_empty() && n == 0 => continue,
                Err(e) => {
                    return Err(CosimError::NotANumber {
                        line: n + 1,
                        reason: e.to_string(),
                        text: line.to_string(),
                    })
                }
            }
        }
        Self::new(rows)
    }

    /// The wrench of the step starting at `t`: the last row with `t_row <= t + SCHEDULE_TOL`,
    /// zero before the first.
    pub fn at(&self, t: f64) -> [f64; 6] {
        let k = self.rows.partition_point(|r| r.0 <= t + SCHEDULE_TOL);
        if k == 0 {
            [0.0; 6]
        } else {
            self.rows[k - 1].1
        }
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct CosimSetup {
    /// The controller FMU's `mode` code (0..4).
    pub mode: i32,
    /// `follow_path` (1-based) for mode 4.
    pub follow_path: i32,
    /// The controller FMU's `preset`; empty = the thesis's preset for the mode
    /// ([`thesis_preset`]).
    pub preset: String,
    /// The plant's `q0` \[rad\] (at rest).
    pub q0: [f64; 7],
}

impl Default for CosimSetup {
    /// Path Switch from the reference pose 4 cm before hole 2.
    fn default() -> Self {
        Self {
            mode: 3,
            follow_path: 1,
            preset: String::new(),
            q0: crate::tasks::q_before_hole(1),
        }
    }
}

impl CosimSetup {
    /// The preset actually used.
    pub fn preset_name(&self) -> String {
        if self.preset.is_empty() {
            thesis_preset(self.mode).name().to_string()
        } else {
            self.preset.clone()
        }
    }
}

/// The native closed loop.
#[derive(Debug, Clone)]
pub struct NativeCosim {
    /// The plant, as the plant FMU runs it.
    pub plant: Plant<7>,
    /// The controller, as the controller FMU runs it.
    pub controller: Controller<7>,
    stepped: Option<Mode>,
    steps: u64,
}

impl NativeCosim {
    /// The plant as `pathsnap_plant.fmu` builds it with default parameters and `q0`, the
    /// controller as `pathsnap_controller.fmu` builds it (bundled tasks).
    pub fn new(setup: &CosimSetup) -> Result<Self, CosimError> {
        let setup_error = |e: &dyn std::fmt::Display| CosimError::Setup(e.to_string());
        let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).map_err(|e| setup_error(&e))?;
        let plant = Plant::new(
            model,
            PlantConfig::default(),
            PlantState::at_rest(SVector::from(setup.q0)),
        )
        .map_err(|e| setup_error(&e))?;
        let mode = mode_from_code(setup.mode, setup.follow_path).map_err(|e| setup_error(&e))?;
        let controller = default_controller(&setup.preset_name(), mode).map_err(|e| setup_error(&e))?;
        Ok(Self {
            plant,
            controller,
            stepped: None,
            steps: 0,
        })
    }

    /// Time of the current communication point \[s\].
    pub fn time(&self) -> f64 {
        self.steps as f64 * TICK
    }

    /// One 1 ms period: controller step with the plant's outputs, then plant step with that
    /// torque and `wrench` at the TCP.
    pub fn step(&mut self, wrench: [f64; 6]) -> Result<(), CosimError> {
        let o = *self.plant.output();
        let mode = self.controller.mode();
        let t = self.time();
        let tau = *self
            .controller
            .step(&ControllerInput {
                q: o.q,
                qd: o.qd,
                tau_ext: o.tau_ext,
            })
            .map_err(|e| CosimError::Step {
                what: "controller",
                t,
                reason: e.to_string(),
            })?;
        self.stepped = Some(mode);
        let input = PlantInput {
            tau,
            tcp_wrench: Vector6::from(wrench),
            ..PlantInput::default()
        };
        self.plant.step(TICK, &input).map_err(|e| CosimError::Step {
            what: "plant",
            t,
            reason: e.to_string(),
        })?;
        self.steps += 1;
        Ok(())
    }

    /// What the controller FMU's outputs read now: the controller after its last step, `None`
    /// before the first.
    pub fn last(&self) -> Last<'_> {
        self.stepped.map(|_| &self.controller)
    }

    /// The plant's TCP pose: position and quaternion (w, x, y, z), as the plant FMU reports it.
    pub fn tcp(&self) -> ([f64; 3], [f64; 4]) {
        let o = self.plant.output();
        (o.tcp_pos.into(), quat_wxyz(&o.tcp_rot))
    }
}

/// The preset the thesis used for a mode (Table A.3 for Orientation Snap, A.5 for Path
/// Switch, A.4 otherwise): what the examples pick for "auto".
pub fn thesis_preset(code: i32) -> Preset {
    match code {
        2 => Preset::TeachIn,
        3 => Preset::PathSwitch,
        _ => Preset::SnapIn,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_schedule_is_an_error_naming_the_line_and_the_problem() {
        let e = WrenchSchedule::parse_csv("0,1,2\n").expect_err("3 columns");
        assert_eq!(e, CosimError::Columns { line: 1, columns: 3 });
        assert_eq!(e.to_string(), "wrench line 1: 3 columns, expected 7");
        let e = WrenchSchedule::parse_csv("0,0,0,0,0,0,0\nx,0,0,0,0,0,0\n").expect_err("x");
        assert_eq!(e.to_string(), "wrench line 2: invalid float literal: \"x,0,0,0,0,0,0\"");
        let e = WrenchSchedule::parse_csv("1,0,0,0,0,0,0\n0,0,0,0,0,0,0\n").expect_err("back in time");
        assert_eq!(e, CosimError::Unordered { row: 2, t: 0.0 });
        let e = WrenchSchedule::new(vec![(0.0, [f64::NAN; 6])]).expect_err("NaN");
        assert_eq!(e.to_string(), "wrench row 1: non-finite value");
        let setup = CosimSetup {
            mode: 7,
            ..CosimSetup::default()
        };
        let e = NativeCosim::new(&setup).expect_err("no mode 7");
        assert!(
            matches!(&e, CosimError::Setup(m) if m.starts_with("input 'mode' = 7")),
            "{e}"
        );
    }

    #[test]
    fn the_schedule_holds_each_row_from_its_time_on() {
        let s = WrenchSchedule::parse_csv("t,fx,fy,fz,tx,ty,tz\n0.001,1,0,0,0,0,0\n0.003, 2,0,0,0,0,0\n")
            .expect("valid CSV");
        let fx = |t: f64| s.at(t)[0];
        assert_eq!(
            [fx(0.0), fx(0.001), fx(0.002), fx(0.003), fx(5.0)],
            [0.0, 1.0, 1.0, 2.0, 2.0]
        );
        assert_eq!(fx(3.0 * 0.001), 2.0, "3 * 0.001 = 0.0030000000000000005 is at the row");
        assert!(WrenchSchedule::parse_csv("0,1,2\n").is_err());
        assert!(WrenchSchedule::parse_csv("1,0,0,0,0,0,0\n0,0,0,0,0,0,0\n").is_err());
        assert!(WrenchSchedule::parse_csv("0,0,0,0,0,0,0\nx,0,0,0,0,0,0\n").is_err());
    }
}
