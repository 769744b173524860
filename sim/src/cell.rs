//! The cell: plant + controller + synthetic operator + drill model (+ an optional recording),
//! stepped at a fixed period, the coupling documented in the README:
//!
//! ```text
//! plant output (q, qdot, tau_ext) at t  ->  Controller::step  ->  tau (held over [t, t + dt])
//! operator wrench + drill wrench at t   ->  Plant::step(dt, tau, wrench)
//! ```
//!
//! The operator's and the drill's wrenches are evaluated from the TCP state at `t` and held
//! over the step (zero-order hold, as an FMU master would exchange them). Everything is
//! deterministic for a configuration and seed: the plant, the controller, the drill's noise
//! and the operator's tremor draw from their own seeded streams.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use nalgebra::SVector;
use pathsnap_control::orientation_grid::orientation_paths;
use pathsnap_control::rotation::{quat_from_matrix, quat_to_wxyz};
use pathsnap_control::{Controller, ControllerInput, ControllerParams, Mode, Path, PathSpec, Preset};
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};
use pathsnap_plant::{
    reference_cell_panels, DrillConfig, DrillInput, DrillModel, DrillOutput, DrillParams, Panel, Plant, PlantConfig,
    PlantInput, PlantOutput, PlantState,
};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, SimError};
use crate::operator::{Operator, OperatorParams, OperatorWrench, TcpState};
use crate::recording::{Recording, StepView};
use crate::reference::{self, euler_zyz_of};
use crate::summary::{SnapSummary, SwitchSummary, TaughtPath};
use crate::tasks::{DrillTask, PushTask};

mod behaviours;
mod readout;
mod record;
mod statistics;
mod teach;

pub use readout::Readout;

/// Snap thresholds of the summary (see [`crate::summary`]).
pub const SNAP_IN: f64 = 0.95;
/// A weight below this ends a snap (the hysteresis of [`SNAP_IN`]).
pub const SNAP_OUT: f64 = 0.05;

/// Everything that defines a cell. The default is the reference drilling cell: the drill on the
/// nominal (`lbrstack_cad`) iiwa for plant and controller, the three panels, the three
/// reference drilling paths, the TCP 4 cm before hole 1, gravity compensation with the
/// Snap-In preset, the Orientation Snap grid (4, 5, 4), 1 ms steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellConfig {
    /// The inertia set of the simulated robot.
    pub plant_inertia: InertiaSet,
    /// The inertia set of the controller's model (another set than the plant's: a model error).
    pub controller_inertia: InertiaSet,
    /// The tool on the flange, for plant and controller.
    pub tool: ToolKind,
    /// The plant's integration, limits, friction and sensor noise.
    pub plant: PlantConfig<7>,
    /// Initial joint angles \[rad\] (at rest).
    pub q0: [f64; 7],
    /// The plywood panels the drill can meet.
    pub panels: Vec<Panel>,
    /// The drill and plywood model (thrust, feed, breakthrough).
    pub drill: DrillParams,
    /// The drilling paths the controller follows, snaps to and switches between (0-based).
    pub paths: Vec<PathSpec>,
    /// Orientation Snap grid `(N_phi, N_theta, N_psi)`.
    pub grid: [usize; 3],
    /// The controller's mode at the start.
    pub mode: Mode,
    /// The controller's parameters (the sample time is `dt`).
    pub params: ControllerParams,
    /// The synthetic operator's hand, tremor and reactions.
    pub operator: OperatorParams,
    /// Seeds the drill noise, the operator's tremor and the sensor noise.
    pub seed: u64,
    /// Control period = communication step \[s\].
    pub dt: f64,
    /// Identify the tool's load data and the gravity model before the scenario's first step
    /// and install them in the controller ([`Cell::identify_load`] with default options).
    #[serde(default)]
    pub payload_identification: bool,
}

impl Default for CellConfig {
    fn default() -> Self {
        Self {
            plant_inertia: InertiaSet::LbrstackCad,
            controller_inertia: InertiaSet::LbrstackCad,
            tool: ToolKind::Drill,
            // The iiwa's joint torque sensors: 0.1 Nm noise on `tau_measured` (its own stream).
            plant: PlantConfig {
                sensor_noise: pathsnap_plant::SensorNoise {
                    tau_std: 0.1,
                    ..Default::default()
                },
                ..PlantConfig::default()
            },
            q0: reference::q_before_hole(0).unwrap_or([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]),
            panels: reference_cell_panels(),
            drill: DrillParams::default(),
            paths: reference::reference_paths()
                .map(|p| p.iter().map(|p| p.spec().clone()).collect())
                .unwrap_or_default(),
            grid: [4, 5, 4],
            mode: Mode::GravityCompensation,
            params: Preset::SnapIn.params(),
            operator: OperatorParams::default(),
            seed: 0,
            dt: 1e-3,
            payload_identification: false,
        }
    }
}

/// Severity of an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventLevel {
    /// Something that happened as it should.
    Info,
    /// Something that did not go as planned but the run goes on.
    Warning,
    /// Something that failed.
    Error,
}

/// Something that happened (also written to `/log`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Simulated time \[s\].
    pub t: f64,
    /// How severe it is.
    pub level: EventLevel,
    /// What reported it: `controller`, `drill`, `operator`, `teach_in`, `expect`, `script`, `identify`.
    pub source: String,
    /// What happened, in prose.
    pub message: String,
}

impl std::fmt::Display for Event {
    /// As hosts log it: `t = 1.234 s, source: message`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "t = {:.3} s, {}: {}", self.t, self.source, self.message)
    }
}

/// The statistics of one path over the run.
#[derive(Debug, Clone, Default)]
struct PathStats {
    /// Time the path was active [s].
    active_time: f64,
    /// Time the operator drilled on the path [s].
    drilling_time: f64,
    /// Largest transversal error while drilling on the path [m].
    max_e_t: f64,
    /// Largest rotation error while drilling on the path [rad].
    max_e_r: f64,
    /// Largest transversal error while the path was active [m].
    max_e_t_active: f64,
    /// Largest rotation error while the path was active [rad].
    max_e_r_active: f64,
    /// Holes drilled on the path.
    holes: u64,
}

/// The cell.
pub struct Cell {
    config: CellConfig,
    paths: Vec<Path>,
    plant: Plant<7>,
    /// The plant's output as built (at rest at `q0`, `t = 0`).
    initial: PlantOutput<7>,
    ctrl: Controller<7>,
    operator: Operator,
    drill: DrillModel,
    spindle_on: bool,
    input: PlantInput<7>,
    steps: u64,
    last_tau: Option<SVector<f64, 7>>,
    last_drill: DrillOutput,
    last_op: OperatorWrench,
    recording: Option<Recording>,
    interrupt: Option<Arc<AtomicBool>>,
    events: Vec<Event>,
    stats: Vec<PathStats>,
    snapped: Vec<bool>,
    grid_snapped: Vec<bool>,
    snaps: Vec<SnapSummary>,
    switches: Vec<SwitchSummary>,
    switch_events_seen: u64,
    switch_started_now: bool,
    max_torque_step: f64,
    /// The largest per-step torque change since the last [`Cell::reset_torque_step_window`].
    window_torque_step: f64,
    /// Wall time of the last controller step [ns] (for step-time statistics).
    ctrl_step_ns: u64,
    /// The smallest distance of any joint to its limit over the run [rad].
    min_joint_margin: f64,
    max_operator_force: f64,
    max_drill_force: f64,
    holes_drilled: u64,
    drill_task: Option<DrillTask>,
    push_task: Option<PushTask>,
    taught: Vec<(TaughtPath, PathSpec)>,
    /// The identification's joint-space hold, while it drives the robot.
    hold: Option<crate::hold::Override>,
}

impl Cell {
    /// Builds and validates a cell.
    pub fn new(config: CellConfig) -> Result<Self, SimError> {
        check_finite("cell.dt", &[config.dt])?;
        if !(config.dt > 0.0 && config.dt <= 0.01) {
            return Err(SimError::invalid(
                "cell.dt",
                format!("{} s", config.dt),
                "0 < dt <= 0.01 s",
            ));
        }
        check_finite("cell.q0", &config.q0)?;
        let plant_model = iiwa14(config.plant_inertia, config.tool)?;
        let ctrl_model = iiwa14(config.controller_inertia, config.tool)?;
        let q0 = SVector::<f64, 7>::from(config.q0);
        for i in 0..7 {
            let (lo, hi) = (plant_model.q_min()[i], plant_model.q_max()[i]);
            if q0[i] < lo || q0[i] > hi {
                return Err(SimError::invalid(
                    format!("cell.q0[{i}]"),
                    format!("{:.2} deg", q0[i].to_degrees()),
                    format!(
                        "{:.1} ..= {:.1} deg (the joint limits)",
                        lo.to_degrees(),
                        hi.to_degrees()
                    ),
                ));
            }
        }
        let mut plant_cfg = config.plant.clone();
        plant_cfg.sensor_noise.seed = config.seed;
        let plant = Plant::new(plant_model, plant_cfg, PlantState::at_rest(q0))?;
        let paths = config
            .paths
            .iter()
            .enumerate()
            .map(|(i, s)| {
                Path::new(s.clone()).map_err(|e| SimError::invalid(format!("paths[{i}]"), s.name(), e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let [np, nt, ns] = config.grid;
        let grid = orientation_paths(np, nt, ns)?;
        let mut params = config.params;
        params.sample_time = config.dt;
        let ctrl = Controller::with_grid(ctrl_model, params, paths.clone(), grid, config.mode)?;
        let mut drill_params = config.drill;
        drill_params.seed = config.seed;
        let drill = DrillModel::new(&DrillConfig {
            drill: drill_params,
            panels: config.panels.clone(),
        })?;
        let operator = Operator::new(config.operator, config.seed)?;
        let n = paths.len();
        let n_grid = ctrl.grid().len();
        Ok(Self {
            config,
            paths,
            initial: *plant.output(),
            plant,
            ctrl,
            operator,
            drill,
            spindle_on: false,
            input: PlantInput::default(),
            steps: 0,
            last_tau: None,
            last_drill: DrillOutput::default(),
            last_op: OperatorWrench::default(),
            recording: None,
            interrupt: None,
            events: Vec::new(),
            stats: vec![PathStats::default(); n],
            snapped: vec![false; n],
            grid_snapped: vec![false; n_grid],
            snaps: Vec::new(),
            switches: Vec::new(),
            switch_events_seen: 0,
            switch_started_now: false,
            max_torque_step: 0.0,
            window_torque_step: 0.0,
            ctrl_step_ns: 0,
            min_joint_margin: f64::INFINITY,
            max_operator_force: 0.0,
            max_drill_force: 0.0,
            holes_drilled: 0,
            drill_task: None,
            push_task: None,
            taught: Vec::new(),
            hold: None,
        })
    }

    /// A flag that, once set, makes the next step fail with [`SimError::Interrupted`].
    pub fn set_interrupt(&mut self, flag: Arc<AtomicBool>) {
        self.interrupt = Some(flag);
    }

    /// The configuration the cell was built from.
    pub fn config(&self) -> &CellConfig {
        &self.config
    }
    /// Simulated time now \[s\] (the plant's).
    pub fn t(&self) -> f64 {
        self.plant.output().t
    }
    /// The control period = communication step \[s\].
    pub fn dt(&self) -> f64 {
        self.config.dt
    }
    /// Control periods stepped so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// The simulated robot.
    pub fn plant(&self) -> &Plant<7> {
        &self.plant
    }
    /// The controller.
    pub fn controller(&self) -> &Controller<7> {
        &self.ctrl
    }
    /// The controller, e.g. to install an identified model between steps.
    pub fn controller_mut(&mut self) -> &mut Controller<7> {
        &mut self.ctrl
    }
    pub(crate) fn set_override(&mut self, hold: Option<crate::hold::Override>) {
        self.hold = hold;
    }
    pub(crate) fn override_mut(&mut self) -> Option<&mut crate::hold::Override> {
        self.hold.as_mut()
    }
    /// The drilling paths (0-based, the order of `summary.json`).
    pub fn paths(&self) -> &[Path] {
        &self.paths
    }
    /// The synthetic operator.
    pub fn operator(&self) -> &Operator {
        &self.operator
    }
    /// The synthetic operator, to grab, move, push or release.
    pub fn operator_mut(&mut self) -> &mut Operator {
        &mut self.operator
    }
    /// The drill and plywood model (the holes drilled so far).
    pub fn drill(&self) -> &DrillModel {
        &self.drill
    }
    /// The drill model's output of the last step (wrench, phase, depth).
    pub fn drill_output(&self) -> &DrillOutput {
        &self.last_drill
    }
    /// The operator's wrench of the last step [N, Nm].
    pub fn operator_wrench(&self) -> &OperatorWrench {
        &self.last_op
    }
    /// Whether the drill's spindle turns.
    pub fn spindle_on(&self) -> bool {
        self.spindle_on
    }
    /// Switches the spindle on or off (an event when it changes).
    pub fn set_spindle(&mut self, on: bool) {
        if on != self.spindle_on {
            self.spindle_on = on;
            self.event(
                EventLevel::Info,
                "drill",
                format!("spindle {}", if on { "on" } else { "off" }),
            );
        }
    }
    /// Everything that happened so far, in order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }
    /// The drilling operation under way or last finished.
    pub fn drill_task(&self) -> Option<&DrillTask> {
        self.drill_task.as_ref()
    }
    /// The push toward a path under way or last finished.
    pub fn push_task(&self) -> Option<&PushTask> {
        self.push_task.as_ref()
    }
    /// Holes drilled through so far (an existing hole does not count).
    pub fn holes_drilled(&self) -> u64 {
        self.holes_drilled
    }
    /// The Path Switches so far.
    pub fn switches(&self) -> &[SwitchSummary] {
        &self.switches
    }
    /// The snaps in and out so far.
    pub fn snaps(&self) -> &[SnapSummary] {
        &self.snaps
    }

    /// The TCP pose and twist of the plant (the truth, not the controller's estimate).
    pub fn tcp(&self) -> TcpState {
        let o = self.plant.output();
        TcpState {
            pos: o.tcp_pos,
            rot: quat_from_matrix(&o.tcp_rot),
            twist: o.tcp_twist,
        }
    }

    /// Records an event (and writes it to `/log`).
    pub fn event(&mut self, level: EventLevel, source: &str, message: String) {
        let e = Event {
            t: self.t(),
            level,
            source: source.to_string(),
            message,
        };
        // A failing recorder shows up at the next step.
        let _ = self.send_log(&e);
        self.events.push(e);
    }

    /// Changes the controller's mode and parameters at run time as one change (validated as
    /// a whole; on error nothing changes). The sample time is the cell's.
    pub fn configure(&mut self, mode: Mode, mut params: ControllerParams) -> Result<(), SimError> {
        params.sample_time = self.config.dt;
        let old = self.ctrl.mode();
        self.ctrl.configure(mode, params)?;
        if mode != old {
            self.event(EventLevel::Info, "controller", format!("mode {mode}"));
        }
        Ok(())
    }

    /// Changes the controller mode at run time (see [`Cell::configure`]).
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), SimError> {
        self.configure(mode, *self.ctrl.params())
    }

    /// Replaces the controller parameters at run time (see [`Cell::configure`]).
    pub fn set_params(&mut self, params: ControllerParams) -> Result<(), SimError> {
        self.configure(self.ctrl.mode(), params)
    }

    /// The path the operator works on now: Snap-In the path with the largest weight above
    /// One control period.
    pub fn step(&mut self) -> Result<(), SimError> {
        if let Some(flag) = &self.interrupt {
            if flag.load(Ordering::Relaxed) {
                return Err(SimError::Interrupted { t: self.t() });
            }
        }
        let dt = self.config.dt;
        let o = *self.plant.output();
        let t = o.t;
        let started = std::time::Instant::now();
        let mut tau = *self.ctrl.step(&ControllerInput {
            q: o.q,
            qd: o.qd,
            tau_ext: o.tau_ext,
        })?;
        self.ctrl_step_ns = u64::try_from(started.elapsed().as_nanos()).unwrap_or(u64::MAX);
        if let Some(h) = &mut self.hold {
            tau = h.torque(t, dt, &o.q, &o.qd, self.ctrl.data(), &tau, self.last_tau.as_ref());
        }
        self.bookkeeping(t, &tau)?;
        let tcp = self.tcp();
        self.update_tasks(t, &tcp)?;
        let w_op = self.operator.wrench(t, dt, &tcp);
        let drill = *self.drill.step(&DrillInput::from_tcp(
            t,
            &o.tcp_pos,
            &o.tcp_rot,
            &o.tcp_twist,
            self.spindle_on,
        ))?;
        self.input.tau = tau;
        self.input.tcp_wrench = w_op.total + drill.wrench;
        let after = *self.plant.step(dt, &self.input)?;
        self.last_drill = drill;
        self.last_op = w_op;
        self.max_operator_force = self.max_operator_force.max(w_op.total.fixed_rows::<3>(0).norm());
        self.max_drill_force = self.max_drill_force.max(drill.wrench.fixed_rows::<3>(0).norm());
        if let Some(r) = &mut self.recording {
            let grip = self
                .operator
                .grip_target(t)
                .map(|(p, r)| ([p.x, p.y, p.z], quat_to_wxyz(&r)));
            r.step(&StepView {
                t,
                out: &o,
                tau_cmd: tau.into(),
                tau_applied: after.tau_applied.into(),
                torque_saturated: after.torque_saturated,
                in_end_stop: after.in_end_stop,
                mode: self.ctrl.mode(),
                signals: self.ctrl.signals(),
                operator: &w_op,
                holding: self.operator.hand.is_holding(),
                grip,
                activity: self.operator.activity.name(),
                drill: &drill,
                spindle_on: self.spindle_on,
            })?;
        }
        self.steps += 1;
        Ok(())
    }
    /// The orientation of the TCP as `R_z(phi) R_y(theta) R_z(psi)` angles \[deg\].
    pub fn tcp_euler_zyz_deg(&self) -> [f64; 3] {
        euler_zyz_of(&self.tcp().rot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_shows_its_time_to_the_millisecond_its_source_and_message() {
        let e = Event {
            t: 1.23456,
            level: EventLevel::Warning,
            source: "drill".into(),
            message: "spindle on".into(),
        };
        assert_eq!(e.to_string(), "t = 1.235 s, drill: spindle on");
    }
}
