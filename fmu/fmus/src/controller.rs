//! `pathsnap_controller`: the path-following / Path Snap-In / Orientation Snap / Path Switch
//! controller ([`pathsnap_control::Controller`]) as an FMI 2.0 Co-Simulation FMU.
//!
//! The variable table (`table()`: each row with its getter and setter, the parameters and the
//! mode inputs rows of a [`ParamStore`]) is the single source of the value references, the
//! `modelDescription.xml`, the GUID and the start values, so [`default_controller`] builds
//! what an FMU with default parameters builds. Every variable: `docs/fmu-variables.md`
//! (generated from the table). `N` = [`MAX_PATHS`] path slots of `mu[..]` and `belief[..]`;
//! the gains are [`pathsnap_control::gains::GAINS`] (a negative value keeps the preset's).
//! What the parameters build is [`setup`]'s, which native runs use too ([`default_controller`]);
//! this file is the FMI side: the table, the lifecycle, staging and the FMU state.
//!
//! One tick (1 ms) is one `Controller::step` with the inputs held; the outputs are read from
//! the last tick's signals ([`Last`]; what each mode reports per path slot is
//! [`Signals::active_path`] and its siblings), computed from the inputs at its start (no direct
//! feed-through), so a Gauss-Seidel coupling with the plant, controller first, is the native
//! sampled loop ([`crate::cosim`]). Before the first tick every output is 0 (`tcp_quat` =
//! (1, 0, 0, 0)).
//!
//! `mode`, `follow_path`, `preset` and the gains are checked when set and staged: the changes
//! of one communication point are applied as one (`Controller::configure`, bumpless) at the
//! next tick. Fixed parameters (`tasks`, `inertia_set`, `tool`, `identified_model`) are
//! checked at `fmi2ExitInitializationMode`; `identified_model` is fixed because installing it
//! is a torque step of the size of the model error ([`pathsnap_sim::IdentifiedModel::install`]).
//!
//! FMU state ([`STATE_VERSION`], versions from [`OLDEST_STATE_VERSION`] read): the parameters
//! ([`ParamStore::write`]; versions 1 and 2 had a fixed layout), the joint inputs, the phase,
//! the start time, and a CBOR payload with what the controller was built from (the resolved
//! tasks and identified model, the preset's parameters) and its [`ControllerSnapshot`], so a
//! restore continues bit for bit.

use std::path::{Path, PathBuf};

use nalgebra::SVector;
use pathsnap_control::gains::GAINS;
use pathsnap_control::{Controller, ControllerInput, ControllerSnapshot, Mode, Preset, Signals};
use pathsnap_fmu::adapter::{log_event, nth, put, read_version, Access, Built, Get, Phase, Rows};
use pathsnap_fmu::params::{ParamStore, Parametrized};
use pathsnap_fmu::staging::Staged;
use pathsnap_fmu::{
    DefaultExperiment, Experiment, FmuError, FmuModel, InstantiateContext, Logger, ModelInfo, StateReader, StateWriter,
    StepError, Tick, Value, ValueRef, Variability, Variable,
};
use pathsnap_models::{InertiaSet, ToolKind, IIWA_DOF};

pub use crate::slots::MAX_PATHS;
use crate::slots::{active_slot, one_based, path_weights, wrench, WXYZ, XYZ};
use crate::tasks::BUNDLED_TASKS_FILE;

pub mod setup;
pub use setup::{default_controller, mode_from_code};
use setup::{describe, effective, load_preset, mode_of, Sim};

const N: usize = IIWA_DOF;

/// Internal tick in seconds (the controller's sample time must equal it).
pub const TICK: f64 = 1e-3;

/// Version of the model payload in the FMU state.
pub const STATE_VERSION: u32 = 3;

/// The oldest payload version this binary restores (version 1: no `identified_model`).
pub const OLDEST_STATE_VERSION: u32 = 1;

/// The preset when `preset` is not set.
pub const DEFAULT_PRESET: Preset = Preset::SnapIn;

type A = Access<ControllerFmu>;

/// The variable table with every row's getter and setter, built once.
fn rows() -> &'static Rows<ControllerFmu> {
    static ROWS: std::sync::OnceLock<Rows<ControllerFmu>> = std::sync::OnceLock::new();
    ROWS.get_or_init(table)
}

fn table() -> Rows<ControllerFmu> {
    let mut b = Rows::<ControllerFmu>::new("pathsnap_controller");
    b.time("Simulation time");

    // Fixed parameters.
    let fixed = |name: &str, start: &str| Variable::string(name).fixed_parameter(start);
    b.param(fixed("tasks", "").description(format!(
        "Tasks JSON file of the paths (absolute, or relative to the FMU's resources directory); inline JSON \
         if it starts with '{{'; empty = the bundled {BUNDLED_TASKS_FILE} (the reference drilling cell: \
         hole1..hole3); at most {MAX_PATHS} paths"
    )));
    let preset = "Controller parameters: teach_in, snap_in or path_switch (thesis Tables A.3-A.5), or a .json file \
        of ControllerParams resolved like tasks (e.g. presets/path_switch.json); tunable: a change while running \
        is applied with the mode and gains set at the same communication point, as one bumpless change";
    let tunable = Variable::string("preset").tunable_parameter(DEFAULT_PRESET.name());
    b.param(tunable.description(preset));
    let inertia = "Link inertias of the controller's own model: lbrstack_cad or drake_menagerie";
    b.param(fixed("inertia_set", InertiaSet::default().name()).description(inertia));
    let tool = "Tool of the controller's own model: drill (TCP at the drill tip) or none (TCP = flange)";
    b.param(fixed("tool", ToolKind::default().name()).description(tool));
    b.param(fixed("identified_model", "").description(
        "Identified model installed at initialisation (the JSON `pathsnap identify` writes: tool load data \
         and base gravity parameters): inline JSON if it starts with '{', else a file, absolute or relative \
         (looked up in the working directory, then in the FMU's resources directory); empty = the nominal \
         model",
    ));
    let about = "Number of task paths (the used entries of mu[..] and belief[..])";
    let n_paths = Variable::integer("n_paths")
        .calculated_parameter()
        .initial_depends_on(["tasks"]);
    let count = A::integer(|m, _| Ok(i32::try_from(m.life.get()?.controller.paths().len()).unwrap_or(i32::MAX)));
    b.add(n_paths.description(about), count);

    // Tunable parameters.
    let switch = |name: &str, start: bool| Variable::boolean(name).tunable_parameter(start);
    let feedback = "Feed the measured external torque back ((3.32), (3.38)); the thesis ran without";
    b.param(switch("tau_ext_feedback", false).description(feedback));
    let saturation = "Saturate the commanded torques at the iiwa's torque limits";
    b.param(switch("torque_saturation", true).description(saturation));
    for g in GAINS {
        let gain = Variable::real(g.name).tunable_parameter(-1.0).unit(g.unit);
        b.param(gain.description(format!("{}; negative = the preset's value", g.meaning)));
    }

    // Inputs.
    let input = |name: &str, unit: &str| Variable::real(name).input(0.0).unit(unit);
    let q = A::real_set(|m, i| Ok(m.input.q[i]), |m, i, v| put(&mut m.input.q[i], v));
    b.numbered(input("q", "rad"), N, q, "Measured position of joint {}");
    let dq = A::real_set(|m, i| Ok(m.input.qd[i]), |m, i, v| put(&mut m.input.qd[i], v));
    b.numbered(input("dq", "rad/s"), N, dq, "Measured velocity of joint {}");
    let tau_ext = A::real_set(|m, i| Ok(m.input.tau_ext[i]), |m, i, v| put(&mut m.input.tau_ext[i], v));
    let about = "Measured external torque of joint {} (used with tau_ext_feedback)";
    b.numbered(input("tau_ext", "N.m"), N, tau_ext, about);
    let about = format!(
        "{} on path follow_path (validated when set, acts from the next tick)",
        Mode::CODES
    );
    let mode = Variable::integer("mode").input(0).min(0);
    b.param(mode.max(Mode::MAX_CODE).description(about));
    let follow = Variable::integer("follow_path").input(1).min(1);
    b.param(follow.max(MAX_PATHS as i32).description("The path (1-based) of mode 4"));

    // Outputs: those of the last tick, no direct feed-through; all 0 before the first tick.
    b.output_shape(|v| v.output().depends_on_none().initial_depends_on(Vec::<String>::new()));
    let tau: Get<ControllerFmu, f64> = |m, i| Ok(m.last()?.map_or(0.0, |c| c.tau()[i]));
    b.output_reals("tau", "N.m", N, tau, nth("Commanded torque of joint {}"));
    let about = "Active path (1-based; 0 = none): Snap-In the path whose weight exceeds 0.5, Path Switch the path \
        followed (0 during a transition), path following its path";
    b.output_int("active_path", about, |m, _| signal(m, 0, active_slot));
    let about = "Orientation Snap: the grid orientation (1-based) whose weight exceeds 0.5; 0 = none";
    b.output_int("active_orientation", about, |m, _| {
        signal(m, 0, |s| one_based(s.active_orientation()))
    });
    path_weights(
        &mut b,
        |m, i| signal(m, 0.0, |s| s.path_weight(i)),
        |m, i| signal(m, 0.0, |s| s.path_belief(i)),
    );
    let about = "Path Switch: a transition between paths runs";
    b.output_bool("in_transition", about, |m, _| signal(m, false, Signals::switching));
    let about = "Path Switch: progress of the running transition in [0, 1] (0 when none)";
    b.output_real("transition_progress", "1", about, |m, _| {
        signal(m, 0.0, Signals::switch_progress)
    });
    let whose = "Momentum-observer estimate of the external TCP wrench";
    wrench(&mut b, "f_est", whose, |m, i| signal(m, 0.0, |s| s.f_est[i]));
    let about = "The estimated force passes the threshold (Path Switch uses it)";
    b.output_bool("f_est_valid", about, |m, _| signal(m, false, |s| s.f_est_valid));
    let about = "Translational damping weight nu_t (4.10)";
    b.output_real("nu_t", "1", about, |m, _| signal(m, 0.0, |s| s.nu_t));
    let about = "Rotational damping weight nu_r (4.10)";
    b.output_real("nu_r", "1", about, |m, _| signal(m, 0.0, |s| s.nu_r));
    let about = |i| {
        format!(
            "TCP position {} in the base frame (controller's model at the input q)",
            XYZ[i]
        )
    };
    b.output_reals("tcp_pos", "m", 3, |m, i| signal(m, 0.0, |s| s.tcp_pos[i]), about);
    let quat: Get<ControllerFmu, f64> = |m, i| signal(m, [1.0, 0.0, 0.0, 0.0][i], |s| s.tcp_quat[i]);
    let about = |i| {
        format!(
            "TCP orientation quaternion, component {} (w, x, y, z; w >= 0), controller's model",
            WXYZ[i]
        )
    };
    b.output_reals("tcp_quat", "1", 4, quat, about);
    let about = "Transversal distance of the TCP from the active path (0 when none)";
    b.output_real("transversal_error", "m", about, |m, _| {
        signal(m, 0.0, |s| s.on_active_path(|p| p.xi[1].hypot(p.xi[2])))
    });
    let about = "Rotation error ||eps|| to the active path's orientation (0 when none)";
    b.output_real("rotation_error", "1", about, |m, _| {
        signal(m, 0.0, |s| s.on_active_path(|p| p.d_r))
    });
    let about = "Manipulability sqrt(det(J J^T)) of the TCP Jacobian";
    b.output_real("manipulability", "1", about, |m, _| {
        signal(m, 0.0, |s| s.manipulability)
    });
    b
}

/// The parameters of a version 1 or 2 payload (a fixed layout; version 1 has no
/// `identified_model`).
fn read_params_v2(r: &mut StateReader<'_>, version: u32) -> Result<ParamStore, FmuError> {
    let mut p = rows().defaults();
    for name in "tasks preset inertia_set tool tau_ext_feedback torque_saturation".split(' ') {
        p.read_named(name, r)?;
    }
    let gains: [f64; GAINS.len()] = r.f64_array("gains")?;
    for (g, v) in GAINS.iter().zip(gains) {
        p.set(g.name, Value::Real(v))?;
    }
    let v2 = (version >= 2).then_some("identified_model");
    for name in ["mode", "follow_path"].into_iter().chain(v2) {
        p.read_named(name, r)?;
    }
    Ok(p)
}

/// The controller after its last tick (`None` before the first tick): what the outputs read,
/// in the FMU and in a native run.
pub type Last<'a> = Option<&'a Controller<N>>;

/// A signal of the last tick (`before`: its value before the first tick).
fn signal<T>(m: &ControllerFmu, before: T, f: impl FnOnce(&Signals) -> T) -> Result<T, FmuError> {
    Ok(m.last()?.map_or(before, |c| f(c.signals())))
}

/// The controller FMU.
#[derive(Debug)]
pub struct ControllerFmu {
    params: ParamStore,
    /// The inputs `q`, `dq`, `tau_ext`.
    input: ControllerInput<N>,
    start_time: f64,
    resources: Option<PathBuf>,
    life: Built<Sim>,
    /// The parameters the running controller was last configured with; `params` may hold
    /// changes set since, applied together at the next tick.
    staged: Staged,
    logger: Logger,
}

impl Parametrized for ControllerFmu {
    pathsnap_fmu::params_in!(params);
    /// A fixed parameter, and before running any parameter, rebuilds the controller (in
    /// initialization mode; before it nothing is built). While running, a tunable parameter
    /// or a mode input is checked on its own (an error refuses it: the store puts the old value
    /// back) and staged: every change set between two communication points is applied as one
    /// at the next tick (`apply_staged`), so only the resulting configuration
    /// is validated (a mode and a preset set in either order, say). `follow_path` is a mode
    /// input only in mode 4; otherwise the next mode 4 takes it.
    fn parameter_changed(&mut self, vr: ValueRef) -> Result<(), FmuError> {
        let Some(var) = rows().table().get(vr) else {
            return Ok(());
        };
        let name = var.name.as_str();
        let fixed =
            var.variability == Variability::Fixed || (name == "follow_path" && self.params.integer("mode")? != 4);
        if fixed || self.life.phase() != Phase::Running || self.life.as_ref().is_none() {
            let (params, resources) = (&self.params, self.resources.as_deref());
            self.life.parameter_changed(|| Sim::build(params, resources));
            return Ok(());
        }
        let (params, resources) = (&self.params, self.resources.as_deref());
        self.staged.check_and_stage(params, vr, &self.logger, || {
            mode_of(params).and_then(|_| match name {
                "preset" => load_preset(params.string("preset")?, resources).map(|_| ()),
                _ => Ok(()),
            })
        })
    }
}

impl ControllerFmu {
    fn build(&self) -> Result<Sim, FmuError> {
        Sim::build(&self.params, self.resources.as_deref())
    }

    fn last(&self) -> Result<Last<'_>, FmuError> {
        let sim = self.life.get()?;
        Ok(sim.from.stepped.map(|_| &sim.controller))
    }

    /// Applies the staged changes as one (`Controller::configure`: bumpless, validated as a
    /// whole). On error nothing changes: the staged values are dropped, the controller runs on
    /// as before, and the step reports the reason.
    fn apply_staged(&mut self) -> Result<(), FmuError> {
        let Some(sim) = self.life.as_mut() else { return Ok(()) };
        let resources = self.resources.as_deref();
        let applied = self.staged.commit(&mut self.params, |params, applied| {
            let preset = params.string("preset")?;
            let base = if preset != applied.string("preset")? {
                load_preset(preset, resources)?
            } else {
                sim.from.base
            };
            let mode = mode_of(params)?;
            sim.controller
                .configure(mode, effective(params, &base)?)
                .map_err(|e| FmuError::new(format!("{} with {}: {e}", mode.label(), describe(params))))?;
            sim.from.base = base;
            Ok(mode)
        })?;
        if let Some(mode) = applied {
            log_event(&self.logger, || {
                let (code, label, from) = (mode.code(), mode.label(), describe(&self.params));
                format!("configured: mode {code} ({label}), {from}")
            });
        }
        Ok(())
    }

    fn log_switch_events(&mut self, t: f64) {
        let Some(sim) = self.life.as_mut() else { return };
        let s = sim.controller.signals();
        if s.event_count == sim.from.events_logged {
            return;
        }
        sim.from.events_logged = s.event_count;
        let Some(event) = s.last_event else { return };
        let name = |i: usize| sim.controller.paths().get(i).map_or("?", |p| p.name()).to_string();
        // Nothing is formatted (and allocated) for a logger that would drop the message.
        log_event(&self.logger, || format!("t = {t} s: {}", event.describe(name)));
    }
}

impl FmuModel for ControllerFmu {
    const MODEL_IDENTIFIER: &'static str = "pathsnap_controller";

    pathsnap_fmu::table_accessors!(rows());

    fn model_info() -> ModelInfo {
        ModelInfo::new("pathsnap iiwa 14 controller", TICK, rows().table().clone())
            .with_description(
                "Path-following impedance control with gravity compensation, Path Snap-In, Orientation Snap and \
                 Path Switch for the KUKA LBR iiwa 14 (pathsnap-control): measured joint state in, joint torques \
                 and the controller's internal signals out; 1 ms internal tick",
            )
            .with_fmu_state(true, true)
            .with_default_experiment(DefaultExperiment::span(0.0, 10.0, TICK))
    }

    fn instantiate(ctx: &InstantiateContext<'_>) -> Result<Self, FmuError> {
        Ok(ControllerFmu {
            params: rows().defaults(),
            input: ControllerInput::default(),
            start_time: 0.0,
            resources: ctx.resources.map(Path::to_path_buf),
            life: Built::new(),
            staged: Staged::new(&rows().defaults()),
            logger: ctx.logger.clone(),
        })
    }

    fn setup_experiment(&mut self, experiment: &Experiment) -> Result<(), FmuError> {
        self.start_time = experiment.start_time;
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        let sim = self.build();
        self.life.enter_initialization(&self.logger, sim);
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        let sim = self.build();
        self.life.exit_initialization(sim)?;
        self.staged.reset(&self.params);
        let Some(sim) = self.life.as_ref() else { return Ok(()) };
        let (c, store) = (&sim.controller, &self.params);
        let names: Vec<&str> = c.paths().iter().map(|p| p.name()).collect();
        let id = (sim.from.identified.as_ref()).map(|(_, from)| format!(" with the identified model from {from}"));
        let model = [store.string("inertia_set")?, store.string("tool")?].join("/");
        let (n, from, preset) = (names.len(), &sim.from.tasks_source, describe(store));
        let message = format!(
            "controller initialized: {n} paths {names:?} from {from}, {preset}, model {model}{}, {}",
            id.unwrap_or_default(),
            c.configuration()
        );
        self.logger.info(pathsnap_fmu::logger::LOG_EVENTS, &message);
        Ok(())
    }

    fn tick(&mut self, tick: &Tick) -> Result<(), StepError> {
        self.life.running(Self::MODEL_IDENTIFIER)?;
        self.apply_staged()?;
        let sim = self.life.running(Self::MODEL_IDENTIFIER)?;
        let mode = sim.controller.mode();
        // A rejected step leaves the controller as it was (the step is transactional).
        sim.controller.step(&self.input).map_err(|e| {
            FmuError::new(format!(
                "controller step at t = {} s ({}) failed: {e}",
                tick.time,
                mode.label()
            ))
        })?;
        sim.from.stepped = Some(mode);
        self.log_switch_events(tick.end_time());
        Ok(())
    }

    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), FmuError> {
        let mut w = StateWriter::new(out);
        w.u32(STATE_VERSION);
        self.params.write(&mut w);
        let i = &self.input;
        w.f64s(i.q.as_slice()).f64s(i.qd.as_slice()).f64s(i.tau_ext.as_slice());
        w.u8(self.life.phase().code()).f64(self.start_time);
        let Some(sim) = self.life.as_ref() else {
            w.bool(false);
            return Ok(());
        };
        let payload = Sim {
            from: sim.from.clone(),
            controller: sim.controller.snapshot(),
        };
        let mut blob = Vec::new();
        ciborium::ser::into_writer(&payload, &mut blob)
            .map_err(|e| FmuError::new(format!("FMU state: encoding the controller: {e}")))?;
        w.bool(true).u64(blob.len() as u64).bytes_raw(&blob);
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), FmuError> {
        let mut r = StateReader::new(bytes);
        let version = read_version(&mut r, Self::MODEL_IDENTIFIER, OLDEST_STATE_VERSION..=STATE_VERSION)?;
        let params = match version {
            1 | 2 => read_params_v2(&mut r, version)?,
            _ => rows().defaults().read(&mut r)?,
        };
        let input = ControllerInput {
            q: SVector::from(r.f64_array::<N>("q")?),
            qd: SVector::from(r.f64_array::<N>("dq")?),
            tau_ext: SVector::from(r.f64_array::<N>("tau_ext")?),
        };
        let phase = Phase::from_code(r.u8()?)?;
        let start_time = r.f64()?;
        let sim = if r.bool()? {
            let len = usize::try_from(r.u64()?).map_err(|_| FmuError::new("FMU state: bad controller length"))?;
            let blob = r.bytes_raw(len)?;
            r.finish()?;
            let p: Sim<ControllerSnapshot<N>> = ciborium::de::from_reader(blob)
                .map_err(|e| FmuError::new(format!("FMU state: decoding the controller: {e}")))?;
            let in_state = |e: &dyn std::fmt::Display| FmuError::new(format!("FMU state: {e}"));
            let mut sim = Sim::of(&params, p.controller.mode, p.from).map_err(|e| in_state(&e))?;
            sim.controller.restore(&p.controller).map_err(|e| in_state(&e))?;
            Some(sim)
        } else {
            r.finish()?;
            None
        };
        let resources = self.resources.as_deref();
        self.life = Built::restored(phase, sim, || {
            Sim::build(&params, resources).err().map(|e| e.message().to_string())
        });
        (self.input, self.start_time) = (input, start_time);
        self.staged.reset(&params);
        self.params = params;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathsnap_control::ControllerParams;
    use serde::Serialize;

    #[test]
    fn a_version_2_payload_restores_its_parameters_into_the_store() {
        let gains: Vec<f64> = (0..GAINS.len()).map(|k| k as f64 * 0.5 - 1.0).collect();
        let mut bytes = Vec::new();
        let mut w = StateWriter::new(&mut bytes);
        w.str("{\"paths\": []}")
            .str("path_switch")
            .str("drake_menagerie")
            .str("none")
            .bool(true)
            .bool(false)
            .f64s(&gains)
            .i32(4)
            .i32(2)
            .str("model.json");
        for version in [1, 2] {
            let p = read_params_v2(&mut StateReader::new(&bytes), version).expect("a version 1/2 layout");
            assert_eq!(p.string("tasks"), Ok("{\"paths\": []}"));
            assert_eq!(p.string("preset"), Ok("path_switch"));
            assert_eq!(
                (p.string("inertia_set"), p.string("tool")),
                (Ok("drake_menagerie"), Ok("none"))
            );
            assert_eq!(p.boolean("tau_ext_feedback"), Ok(true));
            assert_eq!(p.boolean("torque_saturation"), Ok(false));
            for (g, v) in GAINS.iter().zip(&gains) {
                assert_eq!(p.real(g.name), Ok(*v), "{}", g.name);
            }
            assert_eq!((p.integer("mode"), p.integer("follow_path")), (Ok(4), Ok(2)));
            let id = if version == 2 { "model.json" } else { "" };
            assert_eq!(p.string("identified_model"), Ok(id), "version 1 has none");
            assert_eq!(mode_of(&p), Ok(Mode::PathFollowing { path: 1 }));
        }
        let cut = &bytes[..bytes.len() - 3];
        assert!(
            read_params_v2(&mut StateReader::new(cut), 2).is_err(),
            "a truncated payload"
        );
    }

    /// The controller part of a version 1 payload as the binaries of that version wrote it
    /// (their own struct: the fields of [`Setup`] but `identified`, and the snapshot).
    #[derive(Serialize)]
    struct V1Payload {
        tasks_json: String,
        tasks_source: String,
        base: ControllerParams,
        stepped: Option<Mode>,
        events_logged: u64,
        controller: ControllerSnapshot<N>,
    }

    #[test]
    fn a_version_1_controller_payload_decodes_and_restores_the_controller() {
        let mut params = rows().defaults();
        params.set("mode", Value::Integer(3)).expect("mode");
        let mut sim = Sim::build(&params, None).expect("the default controller");
        let input = ControllerInput {
            q: SVector::from(crate::tasks::q_before_hole(1)),
            ..ControllerInput::default()
        };
        for _ in 0..5 {
            sim.controller.step(&input).expect("step");
        }
        let old = V1Payload {
            tasks_json: sim.from.tasks_json.clone(),
            tasks_source: "bundled tasks_drilling.json".into(),
            base: sim.from.base,
            stepped: Some(Mode::PathSwitch),
            events_logged: 2,
            controller: sim.controller.snapshot(),
        };
        let mut blob = Vec::new();
        ciborium::ser::into_writer(&old, &mut blob).expect("encode");
        let p: Sim<ControllerSnapshot<N>> = ciborium::de::from_reader(blob.as_slice()).expect("a version 1 payload");
        assert!(p.from.identified.is_none(), "version 1 had no identified model");
        assert_eq!((p.from.stepped, p.from.events_logged), (Some(Mode::PathSwitch), 2));
        assert_eq!(p.from.base, sim.from.base);
        let mut restored = Sim::of(&params, p.controller.mode, p.from).expect("rebuilt");
        restored.controller.restore(&p.controller).expect("restored");
        let (a, b) = (
            *sim.controller.step(&input).expect("step"),
            *restored.controller.step(&input).expect("step"),
        );
        assert_eq!(a, b, "the restored controller steps on as the saved one");
    }
}
