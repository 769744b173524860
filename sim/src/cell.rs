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

use std::path::Path as FsPath;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use nalgebra::{SVector, UnitQuaternion, Vector3, Vector6};
use pathsnap_control::orientation_grid::orientation_paths;
use pathsnap_control::path_switch::SwitchEvent;
use pathsnap_control::rotation::{quat_from_matrix, quat_to_wxyz};
use pathsnap_control::{Controller, ControllerInput, ControllerParams, Mode, Path, PathSpec, Preset};
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};
use pathsnap_plant::{
    reference_cell_panels, DrillConfig, DrillInput, DrillModel, DrillOutput, DrillParams, Panel, Plant, PlantConfig,
    PlantInput, PlantState,
};
use pathsnap_recorder::foxglove::LogLevel;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, SimError};
use crate::messages::{PanelMsg, SetupMsg};
use crate::operator::{Activity, GripMode, Operator, OperatorParams, OperatorWrench, ProfileFrame, TcpState};
use crate::recording::{RecordOptions, Recording, Scene, StepView};
use crate::reference::{self, quat_from_euler_deg};
use crate::summary::{PathSummary, SnapSummary, Summary, SwitchSummary, TaughtPath};
use crate::tasks::{DrillStage, DrillTask, DrillTaskParams, PushParams, PushStage, PushTask};

/// Snap thresholds of the summary (see [`crate::summary`]).
pub const SNAP_IN: f64 = 0.95;
pub const SNAP_OUT: f64 = 0.05;

/// Everything that defines a cell. The default is the reference drilling cell: the drill on the
/// nominal (`lbrstack_cad`) iiwa for plant and controller, the three panels, the three
/// reference drilling paths, the TCP 4 cm before hole 1, gravity compensation with the
/// Snap-In preset, the Orientation Snap grid (4, 5, 4), 1 ms steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellConfig {
    pub plant_inertia: InertiaSet,
    pub controller_inertia: InertiaSet,
    pub tool: ToolKind,
    pub plant: PlantConfig<7>,
    /// Initial joint angles [rad] (at rest).
    pub q0: [f64; 7],
    pub panels: Vec<Panel>,
    pub drill: DrillParams,
    pub paths: Vec<PathSpec>,
    /// Orientation Snap grid `(N_phi, N_theta, N_psi)`.
    pub grid: [usize; 3],
    pub mode: Mode,
    pub params: ControllerParams,
    pub operator: OperatorParams,
    /// Seeds the drill noise, the operator's tremor and the sensor noise.
    pub seed: u64,
    /// Control period = communication step [s].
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
    Info,
    Warning,
    Error,
}

/// Something that happened (also written to `/log`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub t: f64,
    pub level: EventLevel,
    pub source: String,
    pub message: String,
}

#[derive(Debug, Clone, Default)]
struct PathStats {
    active_time: f64,
    drilling_time: f64,
    max_e_t: f64,
    max_e_r: f64,
    max_e_t_active: f64,
    max_e_r_active: f64,
    holes: u64,
}

/// The cell.
pub struct Cell {
    config: CellConfig,
    paths: Vec<Path>,
    plant: Plant<7>,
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
    hold: Option<crate::identify::Override>,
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

    /// Starts recording to an MCAP file (before the first step).
    pub fn record_to(
        &mut self,
        path: &FsPath,
        scenario: &str,
        script: Option<(&str, &str)>,
        options: RecordOptions,
    ) -> Result<(), SimError> {
        if self.steps > 0 {
            return Err(SimError::invalid(
                "recording",
                "started after the first step",
                "before the first step",
            ));
        }
        let setup = SetupMsg {
            scenario: scenario.into(),
            seed: self.config.seed,
            path_names: self.paths.iter().map(|p| p.name().to_string()).collect(),
            path_points: self.paths.iter().map(sample_path).collect(),
            panels: self
                .config
                .panels
                .iter()
                .map(|p| PanelMsg {
                    center: p.center.into(),
                    normal: p.normal.into(),
                    u_axis: p.u_axis.into(),
                    size: [p.width, p.height],
                    thickness: p.thickness,
                })
                .collect(),
            controller_inertia: self.config.controller_inertia.name().into(),
            plant_inertia: self.config.plant_inertia.name().into(),
            tool: self.config.tool.name().into(),
            params: serde_json::to_value(self.ctrl.params()).unwrap_or(serde_json::Value::Null),
        };
        let scene = Scene {
            path_names: setup.path_names.clone(),
            path_points: setup.path_points.clone(),
            panels: setup.panels.clone(),
        };
        let model = self.plant.model().clone();
        self.recording = Some(Recording::start(path, model, setup, scene, script, options)?);
        for e in self.events.clone() {
            self.send_log(&e)?;
        }
        Ok(())
    }

    /// Ends the recording (waits for the writer); returns the message count.
    pub fn finish_recording(&mut self) -> Result<Option<u64>, SimError> {
        match self.recording.take() {
            Some(r) => r.finish().map(Some),
            None => Ok(None),
        }
    }

    /// A flag that, once set, makes the next step fail with [`SimError::Interrupted`].
    pub fn set_interrupt(&mut self, flag: Arc<AtomicBool>) {
        self.interrupt = Some(flag);
    }

    pub fn config(&self) -> &CellConfig {
        &self.config
    }
    pub fn t(&self) -> f64 {
        self.plant.output().t
    }
    pub fn dt(&self) -> f64 {
        self.config.dt
    }
    pub fn steps(&self) -> u64 {
        self.steps
    }
    pub fn plant(&self) -> &Plant<7> {
        &self.plant
    }
    pub fn controller(&self) -> &Controller<7> {
        &self.ctrl
    }
    /// The controller, e.g. to install an identified model between steps.
    pub fn controller_mut(&mut self) -> &mut Controller<7> {
        &mut self.ctrl
    }
    pub(crate) fn set_override(&mut self, hold: Option<crate::identify::Override>) {
        self.hold = hold;
    }
    pub(crate) fn override_mut(&mut self) -> Option<&mut crate::identify::Override> {
        self.hold.as_mut()
    }
    pub fn paths(&self) -> &[Path] {
        &self.paths
    }
    pub fn operator(&self) -> &Operator {
        &self.operator
    }
    pub fn operator_mut(&mut self) -> &mut Operator {
        &mut self.operator
    }
    pub fn drill(&self) -> &DrillModel {
        &self.drill
    }
    pub fn drill_output(&self) -> &DrillOutput {
        &self.last_drill
    }
    pub fn operator_wrench(&self) -> &OperatorWrench {
        &self.last_op
    }
    pub fn spindle_on(&self) -> bool {
        self.spindle_on
    }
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
    pub fn events(&self) -> &[Event] {
        &self.events
    }
    pub fn drill_task(&self) -> Option<&DrillTask> {
        self.drill_task.as_ref()
    }
    pub fn push_task(&self) -> Option<&PushTask> {
        self.push_task.as_ref()
    }
    pub fn holes_drilled(&self) -> u64 {
        self.holes_drilled
    }
    pub fn switches(&self) -> &[SwitchSummary] {
        &self.switches
    }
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

    fn send_log(&mut self, e: &Event) -> Result<(), SimError> {
        if let Some(r) = &mut self.recording {
            let level = match e.level {
                EventLevel::Info => LogLevel::Info,
                EventLevel::Warning => LogLevel::Warning,
                EventLevel::Error => LogLevel::Error,
            };
            let name: &'static str = match e.source.as_str() {
                "controller" => "controller",
                "drill" => "drill",
                "operator" => "operator",
                "teach_in" => "teach_in",
                "expect" => "expect",
                "script" => "script",
                _ => "cell",
            };
            r.log(e.t, level, name, e.message.clone())?;
        }
        Ok(())
    }

    /// The smallest distance of any joint to its limit now (measured joints, the plant's
    /// limits) [rad].
    pub fn joint_margin(&self) -> f64 {
        let q = self.plant.output().q;
        let m = self.plant.model();
        (0..7)
            .map(|i| (q[i] - m.q_min()[i]).min(m.q_max()[i] - q[i]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Wall time the last controller step took [ns] (`Controller::step` alone).
    pub fn controller_step_ns(&self) -> u64 {
        self.ctrl_step_ns
    }

    /// The largest per-step torque change since the last reset (or the start) [Nm].
    pub fn torque_step_window(&self) -> f64 {
        self.window_torque_step
    }

    /// Starts a new window for [`Cell::torque_step_window`].
    pub fn reset_torque_step_window(&mut self) {
        self.window_torque_step = 0.0;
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
    /// 0.95, Path Switch the followed path, path following its path.
    pub fn working_path(&self) -> Option<usize> {
        let s = self.ctrl.signals();
        match self.ctrl.mode() {
            Mode::PathFollowing { path } => Some(path),
            Mode::PathSwitch => s.switch_active,
            Mode::SnapIn => s
                .paths
                .iter()
                .enumerate()
                .filter(|(_, p)| p.mu > SNAP_IN)
                .max_by(|a, b| a.1.mu.total_cmp(&b.1.mu))
                .map(|(i, _)| i),
            _ => None,
        }
    }

    fn path_active(&self, i: usize) -> bool {
        let s = self.ctrl.signals();
        match self.ctrl.mode() {
            Mode::PathFollowing { path } => path == i,
            Mode::PathSwitch => s.switch_active == Some(i),
            Mode::SnapIn => s.paths.get(i).is_some_and(|p| p.mu > SNAP_IN),
            _ => false,
        }
    }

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

    /// Statistics and events of the step starting at `t` (controller signals just computed).
    fn bookkeeping(&mut self, t: f64, tau: &SVector<f64, 7>) -> Result<(), SimError> {
        let dt = self.config.dt;
        if let Some(last) = self.last_tau {
            let step = (tau - last).abs().max();
            self.max_torque_step = self.max_torque_step.max(step);
            self.window_torque_step = self.window_torque_step.max(step);
        }
        self.last_tau = Some(*tau);
        self.min_joint_margin = self.min_joint_margin.min(self.joint_margin());
        let drilling_on = self.drill_task.and_then(|d| match d.stage {
            DrillStage::Done { .. } => None,
            _ => d.path,
        });
        for i in 0..self.paths.len() {
            if !self.path_active(i) {
                continue;
            }
            let p = self.ctrl.signals().paths[i];
            let (e_t, e_r) = (p.xi[1].hypot(p.xi[2]), p.d_r);
            let st = &mut self.stats[i];
            st.active_time += dt;
            st.max_e_t_active = st.max_e_t_active.max(e_t);
            st.max_e_r_active = st.max_e_r_active.max(e_r);
            if drilling_on == Some(i) {
                st.drilling_time += dt;
                st.max_e_t = st.max_e_t.max(e_t);
                st.max_e_r = st.max_e_r.max(e_r);
            }
        }
        // Snaps.
        let mode = self.ctrl.mode();
        if mode == Mode::SnapIn {
            for i in 0..self.paths.len() {
                let mu = self.ctrl.signals().paths[i].mu;
                self.snap_edge(t, i, mu, false);
            }
        } else if mode == Mode::OrientationSnap {
            for i in 0..self.grid_snapped.len() {
                let mu = self.ctrl.signals().orientation_mu_r[i];
                self.snap_edge(t, i, mu, true);
            }
        }
        // Path Switch events.
        self.switch_started_now = false;
        let s = self.ctrl.signals();
        if s.event_count > self.switch_events_seen {
            self.switch_events_seen = s.event_count;
            if let Some(e) = s.last_event {
                let name = |i: usize| {
                    self.paths
                        .get(i)
                        .map_or_else(|| i.to_string(), |p| p.name().to_string())
                };
                match e {
                    SwitchEvent::Started { t0, t1, from, to } => {
                        self.switches.push(SwitchSummary {
                            t0_s: t0,
                            t1_s: t1,
                            from: name(from),
                            to: name(to),
                            completed: false,
                        });
                        self.switch_started_now = true;
                        let msg = format!(
                            "switch started: {} -> {} (transition {:.2} s)",
                            name(from),
                            name(to),
                            t1 - t0
                        );
                        self.event(EventLevel::Info, "controller", msg);
                    }
                    SwitchEvent::Completed { t, path } => {
                        if let Some(last) = self.switches.last_mut() {
                            last.t1_s = t;
                            last.completed = true;
                        }
                        let msg = format!("switch completed: {} active", name(path));
                        self.event(EventLevel::Info, "controller", msg);
                    }
                    SwitchEvent::Entering { t0, t1, to } => {
                        let msg = format!("entering {} (transition {:.2} s)", name(to), t1 - t0);
                        self.event(EventLevel::Info, "controller", msg);
                    }
                    SwitchEvent::Entered { path, .. } => {
                        let msg = format!("entered {}: its path controller is active", name(path));
                        self.event(EventLevel::Info, "controller", msg);
                    }
                    SwitchEvent::Refused { to, .. } => {
                        let msg = format!("switch to {} refused: target pose unreachable", name(to));
                        self.event(EventLevel::Warning, "controller", msg);
                    }
                }
            }
        }
        Ok(())
    }

    fn snap_edge(&mut self, t: f64, i: usize, mu: f64, grid: bool) {
        let snapped = if grid {
            &mut self.grid_snapped[i]
        } else {
            &mut self.snapped[i]
        };
        let event = if !*snapped && mu > SNAP_IN {
            *snapped = true;
            "in"
        } else if *snapped && mu < SNAP_OUT {
            *snapped = false;
            "out"
        } else {
            return;
        };
        let name = if grid {
            self.ctrl.grid()[i].name().to_string()
        } else {
            self.paths[i].name().to_string()
        };
        self.snaps.push(SnapSummary {
            t_s: t,
            path: name.clone(),
            event: event.into(),
        });
        self.event(EventLevel::Info, "controller", format!("snap {event}: {name}"));
    }

    // ----------------------------------------------------------------- operator behaviours

    /// Starts drilling the hole ahead of the drill (the four phases of Figure 5.7).
    pub fn start_drilling(&mut self, params: DrillTaskParams) -> Result<(), SimError> {
        params.validate()?;
        if let Some(d) = &self.drill_task {
            if !matches!(d.stage, DrillStage::Done { .. }) {
                return Err(SimError::invalid(
                    "drill",
                    "a drilling operation under way",
                    "one at a time",
                ));
            }
        }
        let t = self.t();
        let tcp = self.tcp();
        let axis = tcp.axis();
        // The closest panel whose front surface the drill axis pierces ahead of the tip.
        let mut best: Option<(usize, f64)> = None;
        for (i, p) in self.config.panels.iter().enumerate() {
            let cos = -axis.dot(&p.normal);
            if cos < 0.3 {
                continue;
            }
            let height = (tcp.pos - p.center).dot(&p.normal);
            let lambda = height / cos;
            if !(-p.thickness..=params.max_reach).contains(&lambda) {
                continue;
            }
            let hit = tcp.pos + lambda * axis - p.center;
            let v = p.normal.cross(&p.u_axis);
            if hit.dot(&p.u_axis).abs() > 0.5 * p.width || hit.dot(&v).abs() > 0.5 * p.height {
                continue;
            }
            if best.is_none_or(|(_, l)| lambda < l) {
                best = Some((i, lambda));
            }
        }
        let Some((panel, lambda)) = best else {
            return Err(SimError::invalid(
                "drill",
                format!("TCP at {:?} with axis {:?}", tcp.pos.as_slice(), axis.as_slice()),
                format!(
                    "a panel ahead of the drill tip within {} m (drill.max_reach) at less than 73 deg incidence",
                    params.max_reach
                ),
            ));
        };
        let dist = (lambda - params.standoff).max(0.0);
        let secs = (1.875 * dist / params.approach_speed).max(0.2);
        let target = tcp.pos + dist * axis;
        self.operator.move_to(t, &tcp, secs, target, tcp.rot)?;
        self.operator.activity = Activity::Guiding;
        let path = self.working_path();
        self.drill_task = Some(DrillTask {
            params,
            path,
            panel,
            stage: DrillStage::Approach { until: t + secs },
            started: t,
            start_pos: tcp.pos,
            axis,
            breakthrough_at: None,
            holes_before: self.drill.holes(panel).len(),
        });
        let on = path.map_or_else(|| "no path".to_string(), |i| self.paths[i].name().to_string());
        self.event(
            EventLevel::Info,
            "operator",
            format!("drilling panel {} on {on}: approach {dist:.3} m", panel + 1),
        );
        Ok(())
    }

    /// Starts pushing toward path `target` to make the Path Switch switch to it.
    pub fn start_push_toward(&mut self, target: usize, params: PushParams) -> Result<(), SimError> {
        params.validate()?;
        if target >= self.paths.len() {
            return Err(SimError::invalid(
                "push_toward.path",
                target,
                format!("0 ..= {}", self.paths.len() as i64 - 1),
            ));
        }
        if let Some(p) = &self.push_task {
            if !matches!(p.stage, PushStage::Done { .. }) {
                return Err(SimError::invalid("push_toward", "a push under way", "one at a time"));
            }
        }
        let t = self.t();
        let tcp = self.tcp();
        let path = &self.paths[target];
        let closest = path.sample(path.project(&tcp.pos, None).theta).pos;
        let u = closest - tcp.pos;
        // Transversal to the active path (along it the TCP is free and the operator holds it).
        let tangent = self
            .ctrl
            .signals()
            .switch_active
            .filter(|_| self.ctrl.mode() == Mode::PathSwitch)
            .and_then(|a| self.ctrl.path_state(a))
            .map(|st| st.sample.e_par);
        let dir = match tangent {
            Some(e) => u - e * e.dot(&u),
            None => u,
        };
        if dir.norm() < 1e-6 {
            return Err(SimError::invalid(
                "push_toward.path",
                path.name(),
                "a path off the active path's line (no transversal direction to push)",
            ));
        }
        let dir = dir.normalize();
        let f = dir * params.force;
        let profile = self.operator.add_profile(
            t,
            Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0),
            ProfileFrame::World,
            params.force / params.rate,
            f64::INFINITY,
            params.ramp_down,
            0.0,
        )?;
        if params.brace {
            self.operator.grab(t, &tcp)?;
            if let Some(e) = tangent {
                self.operator.grip = GripMode::AlongAxis(e);
            }
            self.operator.braced = true;
        }
        self.operator.activity = Activity::Pushing;
        self.push_task = Some(PushTask {
            params,
            target,
            direction: dir,
            profile,
            started: t,
            stage: PushStage::Pushing,
            brace_rot: tcp.rot,
            events_at_start: self.ctrl.signals().event_count,
        });
        let name = self.paths[target].name().to_string();
        self.event(
            EventLevel::Info,
            "operator",
            format!(
                "pushing toward {name} with {} N along ({:.2}, {:.2}, {:.2})",
                params.force, dir.x, dir.y, dir.z
            ),
        );
        Ok(())
    }

    fn update_tasks(&mut self, t: f64, tcp: &TcpState) -> Result<(), SimError> {
        let reaction = self.config.operator.reaction_time;
        let reflex = self.config.operator.release_reflex_time;
        if let Some(mut task) = self.drill_task {
            let p = task.params;
            match task.stage {
                DrillStage::Approach { until } if t >= until + 0.2 => {
                    self.set_spindle(true);
                    self.operator.grab(t, tcp)?;
                    self.operator.grip = GripMode::ExceptAxis(task.axis);
                    self.operator.braced = true;
                    let profile = self.operator.add_profile(
                        t,
                        Vector6::new(p.force, 0.0, 0.0, 0.0, 0.0, 0.0),
                        ProfileFrame::DrillAxis,
                        p.ramp,
                        f64::INFINITY,
                        0.1,
                        0.0,
                    )?;
                    self.operator.activity = Activity::Drilling;
                    task.stage = DrillStage::Push { profile, since: t };
                }
                DrillStage::Push { profile, since } => {
                    let st = self.last_drill.state;
                    if st.through && st.panel == Some(task.panel) {
                        task.stage = DrillStage::Breakthrough { at: t, profile };
                        task.breakthrough_at = Some(t);
                        if self.drill.holes(task.panel).len() > task.holes_before {
                            self.holes_drilled += 1;
                            if let Some(i) = task.path {
                                self.stats[i].holes += 1;
                            }
                            self.event(
                                EventLevel::Info,
                                "drill",
                                format!(
                                    "breakthrough: panel {} after {:.2} s of drilling",
                                    task.panel + 1,
                                    t - since
                                ),
                            );
                        } else {
                            self.event(
                                EventLevel::Info,
                                "drill",
                                format!("through an existing hole of panel {}", task.panel + 1),
                            );
                        }
                    } else if t - since > p.timeout {
                        self.operator.release_profile(t, profile);
                        self.operator.grab(t, tcp)?;
                        self.operator.braced = false;
                        task.stage = DrillStage::Done { through: false };
                        self.event(
                            EventLevel::Error,
                            "drill",
                            format!("no breakthrough after {:.1} s of drilling", p.timeout),
                        );
                    }
                }
                DrillStage::Breakthrough { at, profile } if t >= at + reflex => {
                    self.operator.release_profile(t, profile);
                    self.operator.grab(t, tcp)?;
                    self.operator.braced = true;
                    self.operator.activity = Activity::Holding;
                    task.stage = DrillStage::Dwell { until: t + p.dwell };
                }
                DrillStage::Dwell { until } if t >= until => {
                    let dist = (task.start_pos - tcp.pos).norm();
                    let secs = (1.875 * dist / p.retract_speed).max(0.2);
                    self.operator.move_to(t, tcp, secs, task.start_pos, tcp.rot)?;
                    self.operator.activity = Activity::Retracting;
                    task.stage = DrillStage::Retract { until: t + secs };
                }
                DrillStage::Retract { until } if t >= until + 0.2 => {
                    if p.spindle_off_after {
                        self.set_spindle(false);
                    }
                    self.operator.activity = Activity::Holding;
                    self.operator.braced = false;
                    task.stage = DrillStage::Done { through: true };
                    self.event(EventLevel::Info, "operator", "drilling done: retracted".into());
                }
                _ => {}
            }
            self.drill_task = Some(task);
        }
        if let Some(mut task) = self.push_task {
            let p = task.params;
            match task.stage {
                PushStage::Pushing => {
                    if self.switch_started_now {
                        task.stage = PushStage::Switching { at: t };
                    } else if t - task.started > p.timeout {
                        self.operator.release_profile(t, task.profile);
                        task.stage = PushStage::Releasing { at: t };
                        let name = self.paths[task.target].name().to_string();
                        self.event(
                            EventLevel::Warning,
                            "operator",
                            format!("push toward {name}: no switch after {:.1} s, giving up", p.timeout),
                        );
                    }
                }
                PushStage::Switching { at } => {
                    if t >= at + reaction && self.operator.hand.is_holding() {
                        // The operator feels the robot move and relaxes the brace.
                        self.operator.release();
                        self.operator.activity = Activity::Pushing;
                    }
                    if t >= at + p.keep {
                        self.operator.release_profile(t, task.profile);
                        task.stage = PushStage::Releasing { at: t };
                    }
                }
                PushStage::Releasing { at } if t >= at + p.ramp_down => {
                    self.operator.release();
                    task.stage = PushStage::Done {
                        switched: self.switches.len() as u64 > 0 && self.switch_events_seen > task.events_at_start,
                    };
                }
                _ => {}
            }
            self.push_task = Some(task);
        }
        Ok(())
    }

    // ------------------------------------------------------------------------- teach-in

    /// Records the TCP pose as a taught drilling path named `name` (Section 5.1): the pose where
    /// the drill tip touches the panel; the path runs along the drill axis from 6 cm before to
    /// 4 cm past it.
    pub fn teach(&mut self, name: &str) -> Result<&TaughtPath, SimError> {
        if name.is_empty() || self.taught.iter().any(|(t, _)| t.name == name) {
            return Err(SimError::invalid(
                "teach.name",
                format!("{name:?}"),
                "a new, non-empty name",
            ));
        }
        let tcp = self.tcp();
        let path = reference::drilling_path(name, &tcp.pos, &tcp.rot)?;
        let (hole, pos_err, rot_err) = reference::HOLES
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let q = quat_from_euler_deg(h.euler_zyz_deg);
                (
                    i + 1,
                    (tcp.pos - Vector3::from(h.pos)).norm(),
                    q.angle_to(&tcp.rot).to_degrees(),
                )
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::INFINITY, f64::INFINITY));
        let taught = TaughtPath {
            name: name.to_string(),
            t_s: self.t(),
            pos: tcp.pos.into(),
            quat: quat_to_wxyz(&tcp.rot),
            reference_hole: hole,
            position_error_m: pos_err,
            orientation_error_deg: rot_err,
        };
        self.event(
            EventLevel::Info,
            "teach_in",
            format!(
                "taught {name} at ({:.4}, {:.4}, {:.4}): {:.2} mm and {:.3} deg from hole {hole}",
                tcp.pos.x,
                tcp.pos.y,
                tcp.pos.z,
                pos_err * 1e3,
                rot_err
            ),
        );
        self.taught.push((taught, path.spec().clone()));
        Ok(&self.taught[self.taught.len() - 1].0)
    }

    pub fn taught(&self) -> impl Iterator<Item = &TaughtPath> {
        self.taught.iter().map(|(t, _)| t)
    }

    /// The taught paths as a tasks JSON document (`pathsnap_control::TaskFile`).
    pub fn taught_tasks_json(&self) -> Result<String, SimError> {
        let tf = pathsnap_control::TaskFile {
            paths: self.taught.iter().map(|(_, s)| s.clone()).collect(),
        };
        serde_json::to_string_pretty(&tf).map_err(|e| SimError::invalid("tasks", e.to_string(), "serialisable"))
    }

    // --------------------------------------------------------------------------- summary

    /// The summary of the run so far (expectations, wall time and outcome are the caller's).
    pub fn summary(&self) -> Summary {
        Summary {
            seed: self.config.seed,
            sim_time_s: self.t(),
            steps: self.steps,
            paths: self
                .paths
                .iter()
                .zip(&self.stats)
                .map(|(p, s)| {
                    let drilled = s.drilling_time > 0.0;
                    PathSummary {
                        name: p.name().to_string(),
                        active_time_s: s.active_time,
                        drilling_time_s: s.drilling_time,
                        max_transversal_error_m: if drilled { s.max_e_t } else { s.max_e_t_active },
                        max_rotation_error: if drilled { s.max_e_r } else { s.max_e_r_active },
                        max_transversal_error_active_m: s.max_e_t_active,
                        max_rotation_error_active: s.max_e_r_active,
                        holes_drilled: s.holes,
                    }
                })
                .collect(),
            switches: self.switches.clone(),
            snaps: self.snaps.clone(),
            max_torque_step_nm: self.max_torque_step,
            min_joint_margin_deg: if self.min_joint_margin.is_finite() {
                self.min_joint_margin.to_degrees()
            } else {
                self.joint_margin().to_degrees()
            },
            max_operator_force_n: self.max_operator_force,
            max_drill_force_n: self.max_drill_force,
            taught_paths: self.taught().cloned().collect(),
            holes_drilled: self.holes_drilled,
            ..Summary::default()
        }
    }

    /// The orientation of the TCP as `R_z(phi) R_y(theta) R_z(psi)` angles [deg].
    pub fn tcp_euler_zyz_deg(&self) -> [f64; 3] {
        euler_zyz_of(&self.tcp().rot)
    }
}

/// `(phi, theta, psi)` [deg] with `R = R_z(phi) R_y(theta) R_z(psi)`, theta in [0, 180].
pub fn euler_zyz_of(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let r = q.to_rotation_matrix().into_inner();
    let theta = r[(2, 2)].clamp(-1.0, 1.0).acos();
    let (phi, psi) = if theta.sin().abs() < 1e-9 {
        // Gimbal lock: only phi + psi (theta = 0) or psi - phi (theta = pi) is defined; psi = 0.
        if r[(2, 2)] > 0.0 {
            (r[(1, 0)].atan2(r[(0, 0)]), 0.0)
        } else {
            ((-r[(1, 0)]).atan2(r[(1, 1)]), 0.0)
        }
    } else {
        (r[(1, 2)].atan2(r[(0, 2)]), r[(2, 1)].atan2(-r[(2, 0)]))
    };
    [phi.to_degrees(), theta.to_degrees(), psi.to_degrees()]
}

/// A path's polyline for plotting: 50 samples.
fn sample_path(p: &Path) -> Vec<[f64; 3]> {
    let (lo, hi) = p.domain();
    (0..=50)
        .map(|k| {
            let s = p.sample(lo + (hi - lo) * k as f64 / 50.0).pos;
            [s.x, s.y, s.z]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_angles_round_trip_including_the_poles() {
        for e in [
            [0.0, 180.0, 0.0],
            [90.0, 180.0, 0.0],
            [0.0, 0.0, 0.0],
            [45.0, 0.0, 0.0],
            [0.0, 135.0, 0.0],
            [90.0, 90.0, 90.0],
            [-30.0, 60.0, 120.0],
        ] {
            let q = quat_from_euler_deg(e);
            let back = quat_from_euler_deg(euler_zyz_of(&q));
            assert!(q.angle_to(&back) < 1e-9, "{e:?} -> {:?}", euler_zyz_of(&q));
        }
    }
}
