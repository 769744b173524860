//! `pathsnap_plant`: the simulated iiwa ([`pathsnap_plant::Plant`]) as an FMI 2.0
//! Co-Simulation FMU.
//!
//! The variable table (`table()`, each row with its getter and setter; the parameters are
//! rows of a [`ParamStore`]) is the single source of the value references, the
//! `modelDescription.xml`, the GUID and the start values. Every variable with its causality,
//! unit, start value, range and meaning: `docs/fmu-variables.md` (generated from the table);
//! docs/interfaces.md (extend, never rename).
//!
//! Timing: internal tick 1 ms; one tick is one `Plant::step(1e-3, input)` (the plant does its
//! own `substeps`). Inputs set before `fmi2DoStep` act during every tick of that step.
//! Outputs at a communication point are functions of the state reached there (and of the
//! input applied during the previous step, for `tau_ext`), never of the inputs set at the
//! same instant: every output declares `dependencies=""`.
//!
//! Sensor noise is the plant's own (`PlantConfig::sensor_noise` from `noise_seed` and the
//! three standard deviations): the adapter calls `Plant::step` and reports its output.
//!
//! FMU state payload, version [`STATE_VERSION`]: a little-endian `u32` version, the parameters
//! ([`ParamStore::write`]), then CBOR of the current inputs, the phase, the start time, and if
//! the plant exists its [`PlantSnapshot`] (state, output, last input and the noise generators' positions), so a
//! restored plant continues bit for bit.

use crate::slots::{six, WRENCH, WXYZ, XYZ};
use std::cell::{OnceCell, RefCell};
use std::sync::OnceLock;

use pathsnap_fmu::adapter::{put, read_version, Access, Built, Phase, Rows};
use pathsnap_fmu::params::{ParamStore, Parametrized};
use pathsnap_fmu::variables::element_names;
use pathsnap_fmu::{
    DefaultExperiment, Experiment, FmuError, FmuModel, InstantiateContext, Logger, ModelInfo, StateReader, StateWriter,
    StepError, Tick, ValueRef, Variable,
};
use pathsnap_models::{iiwa14, spatial::quat_wxyz, Data, InertiaSet, RobotModel, ToolKind, IIWA_DOF};
use pathsnap_plant::{EndStops, Plant, PlantConfig, PlantInput, PlantOutput, PlantSnapshot, PlantState, SensorNoise};
use serde::{Deserialize, Serialize};

const N: usize = IIWA_DOF;

/// Internal tick in seconds.
pub const TICK: f64 = 1e-3;

/// Version of the model payload in the FMU state.
pub const STATE_VERSION: u32 = 3;

/// Default initial pose: well conditioned, drill pointing forward-down.
pub const DEFAULT_Q0: [f64; N] = [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0];

type A = Access<PlantFmu>;

/// The variable table with every row's getter and setter, built once.
fn rows() -> &'static Rows<PlantFmu> {
    static ROWS: OnceLock<Rows<PlantFmu>> = OnceLock::new();
    ROWS.get_or_init(table)
}

fn table() -> Rows<PlantFmu> {
    let cfg = PlantConfig::<N>::default();
    let stops = EndStops::default();
    let mut b = Rows::<PlantFmu>::new("pathsnap_plant");
    b.time("Simulation time");

    // Parameters.
    b.param_array(Variable::real("q0").fixed_parameter(0.0).unit("rad"), N, |i, v| {
        v.start(DEFAULT_Q0[i])
            .description(format!("Initial position of joint {}", i + 1))
    });
    b.param_array(Variable::real("dq0").fixed_parameter(0.0).unit("rad/s"), N, |i, v| {
        v.description(format!("Initial velocity of joint {}", i + 1))
    });
    b.param(
        Variable::string("tool")
            .fixed_parameter(ToolKind::default().name())
            .description("Tool on the flange: drill (TCP at the drill tip) or none (TCP = flange)"),
    );
    b.param(
        Variable::string("inertia_set")
            .fixed_parameter(InertiaSet::default().name())
            .description("Link inertias: lbrstack_cad (nominal CAD values) or drake_menagerie"),
    );
    b.param(
        Variable::string("integrator")
            .fixed_parameter(cfg.integrator.name())
            .description("Integration scheme: rk4 or semi_implicit_euler"),
    );
    b.param(
        Variable::integer("substeps")
            .fixed_parameter(i32::try_from(cfg.substeps).unwrap_or(1))
            .min(1)
            .max(1000)
            .description("Integration sub-steps per 1 ms tick"),
    );
    // A fixed Boolean, and a fixed non-negative Real in a unit.
    let flag = |name: &str, start: bool, about: &str| Variable::boolean(name).fixed_parameter(start).description(about);
    let real = |name: &str, start: f64, unit: &str, about: &str| {
        let v = Variable::real(name).fixed_parameter(start).unit(unit);
        v.min(0.0).description(about)
    };
    let about = "Clamp the motor torques to the iiwa torque limits";
    b.param(flag("torque_saturation", cfg.torque_saturation, about));
    let about = "The robot adds g(q) of the plant's own model to tau at every integration stage";
    b.param(flag(
        "internal_gravity_compensation",
        cfg.internal_gravity_compensation,
        about,
    ));
    let about = "Stiff damped joint end stops beyond the position limits";
    b.param(flag("end_stops", stops.enabled, about));
    let about = "End-stop spring stiffness";
    b.param(real("end_stop_stiffness", stops.stiffness, "N.m/rad", about));
    let about = "End-stop damping (only while moving further into the stop)";
    b.param(real("end_stop_damping", stops.damping, "N.m.s/rad", about));
    let friction = Variable::real("viscous_friction")
        .fixed_parameter(0.0)
        .unit("N.m.s/rad");
    b.param_array(friction.min(0.0), N, |i, v| {
        v.start(cfg.viscous_friction[i])
            .description(format!("Viscous friction of joint {}", i + 1))
    });
    b.param(
        Variable::integer("noise_seed")
            .fixed_parameter(i32::try_from(cfg.sensor_noise.seed).unwrap_or(0))
            .min(0)
            .description("Seed of the sensor noise generator (ChaCha8)"),
    );
    let noise = &cfg.sensor_noise;
    let about = "Standard deviation of the noise on q (0 = none)";
    b.param(real("q_noise_std", noise.q_std, "rad", about));
    let about = "Standard deviation of the noise on dq (0 = none)";
    b.param(real("dq_noise_std", noise.qd_std, "rad/s", about));
    let about = "Standard deviation of the noise on tau_ext (0 = none)";
    b.param(real("tau_ext_noise_std", noise.tau_ext_std, "N.m", about));

    // Inputs.
    b.array(
        Variable::real("tau").input(0.0).unit("N.m"),
        N,
        A::real_set(|m, i| Ok(m.input.tau[i]), |m, i, v| put(&mut m.input.tau[i], v)),
        |i, v| {
            v.description(format!(
                "Commanded torque of joint {} (held during the step; saturated if torque_saturation)",
                i + 1
            ))
        },
    );
    b.array(
        Variable::real("f_ext").input(0.0),
        6,
        A::real_set(
            |m, i| Ok(m.input.tcp_wrench[i]),
            |m, i, v| put(&mut m.input.tcp_wrench[i], v),
        ),
        |i, v| {
            let (unit, what) = six(i, WRENCH);
            v.unit(unit).description(format!(
                "External wrench at the TCP, {what} in the base frame (held during the step)"
            ))
        },
    );

    // Outputs: functions of the state at the communication point, no direct feed-through.
    let q0 = element_names("q0", N);
    let dq0 = element_names("dq0", N);
    let pose_deps: Vec<String> = q0.iter().cloned().chain(["tool".to_string()]).collect();
    b.output_shape(|v| v.output().depends_on_none());
    b.output_array(
        "q",
        N,
        |m, i| Ok(output(m)?.q[i]),
        |i, v| {
            v.unit("rad")
                .description(format!("Measured position of joint {} (with noise)", i + 1))
                .initial_depends_on([q0[i].as_str(), "noise_seed", "q_noise_std"])
        },
    );
    b.output_array(
        "dq",
        N,
        |m, i| Ok(output(m)?.qd[i]),
        |i, v| {
            v.unit("rad/s")
                .description(format!("Measured velocity of joint {} (with noise)", i + 1))
                .initial_depends_on([dq0[i].as_str(), "noise_seed", "dq_noise_std"])
        },
    );
    b.output_array(
        "tcp_pos",
        3,
        |m, i| Ok(output(m)?.tcp_pos[i]),
        |i, v| {
            let about = format!("TCP position {} in the base frame", XYZ[i]);
            v.unit("m").description(about).initial_depends_on(&pose_deps)
        },
    );
    b.output_array(
        "tcp_quat",
        4,
        |m, i| Ok(quat_wxyz(&output(m)?.tcp_rot)[i]),
        |i, v| {
            let about = format!(
                "TCP orientation quaternion, component {} (w, x, y, z; w >= 0), base frame",
                WXYZ[i]
            );
            v.unit("1").description(about).initial_depends_on(&pose_deps)
        },
    );
    b.output_array(
        "tau_ext",
        N,
        |m, i| Ok(output(m)?.tau_ext[i]),
        |i, v| {
            let about = format!(
                "External torque of joint {} caused by f_ext during the last step, at the state reached \
             (what joint torque sensors report; with noise)",
                i + 1
            );
            v.unit("N.m")
                .description(about)
                .initial_depends_on(["noise_seed", "tau_ext_noise_std"])
        },
    );
    let twist_deps: Vec<String> = pose_deps.iter().cloned().chain(dq0.iter().cloned()).collect();
    b.output_array(
        "tcp_twist",
        6,
        |m, i| Ok(output(m)?.tcp_twist[i]),
        |i, v| {
            let (unit, what) = six(i, [("m/s", "linear velocity"), ("rad/s", "angular velocity")]);
            let about = format!("TCP {what} in the base frame");
            v.unit(unit).description(about).initial_depends_on(&twist_deps)
        },
    );
    let none = Vec::<String>::new;
    b.output_array(
        "tau_applied",
        N,
        |m, i| Ok(output(m)?.tau_applied[i]),
        |i, v| {
            let about = format!(
                "Motor torque of joint {} at the last integration stage of the last step (after saturation)",
                i + 1
            );
            v.unit("N.m").description(about).initial_depends_on(none())
        },
    );
    let energy_deps: Vec<String> = pose_deps.iter().cloned().chain(["inertia_set".to_string()]).collect();
    let about = "Kinetic energy of the true state";
    let energy = Variable::real("kinetic_energy").unit("J").description(about);
    let kinetic = A::real(|m, _| Ok(m.life.get()?.energy().0));
    b.output(energy.initial_depends_on(energy_deps.iter().chain(&dq0)), kinetic);
    let about = "Potential energy of the true state (gravity)";
    let energy = Variable::real("potential_energy").unit("J").description(about);
    b.output(
        energy.initial_depends_on(&energy_deps),
        A::real(|m, _| Ok(m.life.get()?.energy().1)),
    );
    let about = "Some joint is beyond its position limit (in its end stop)";
    let flag = Variable::boolean("in_end_stop").discrete().description(about);
    b.output(
        flag.initial_depends_on(&q0),
        A::boolean(|m, _| Ok(output(m)?.in_end_stop)),
    );
    let about = "Some motor torque was clamped to its limit during the last step";
    let flag = Variable::boolean("torque_saturated").discrete().description(about);
    b.output(
        flag.initial_depends_on(none()),
        A::boolean(|m, _| Ok(output(m)?.torque_saturated)),
    );
    b
}

/// The FMU state payload after its version and the parameters.
#[derive(Serialize, Deserialize)]
struct Payload {
    input: PlantInput<N>,
    phase: u8,
    start_time: f64,
    plant: Option<PlantSnapshot<N>>,
}

/// The robot model and plant configuration of the parameters, or an error naming the parameter.
fn resolve(p: &ParamStore) -> Result<(RobotModel<N>, PlantConfig<N>), FmuError> {
    let bad = |name: &str, e: &dyn std::fmt::Display| FmuError::new(format!("parameter '{name}': {e}"));
    let model =
        iiwa14(p.parse("inertia_set")?, p.parse("tool")?).map_err(|e| FmuError::new(format!("robot model: {e}")))?;
    let config = PlantConfig {
        integrator: p.parse("integrator")?,
        substeps: u32::try_from(p.integer("substeps")?).map_err(|e| bad("substeps", &e))?,
        torque_saturation: p.boolean("torque_saturation")?,
        internal_gravity_compensation: p.boolean("internal_gravity_compensation")?,
        end_stops: EndStops {
            enabled: p.boolean("end_stops")?,
            stiffness: p.real("end_stop_stiffness")?,
            damping: p.real("end_stop_damping")?,
        },
        viscous_friction: p.reals::<N>("viscous_friction")?.into(),
        sensor_noise: SensorNoise {
            seed: u64::try_from(p.integer("noise_seed")?).map_err(|e| bad("noise_seed", &e))?,
            q_std: p.real("q_noise_std")?,
            qd_std: p.real("dq_noise_std")?,
            tau_ext_std: p.real("tau_ext_noise_std")?,
            tau_std: 0.0,
        },
        ..PlantConfig::default()
    };
    config
        .validate()
        .map_err(|e| FmuError::new(format!("plant configuration: {e}")))?;
    Ok((model, config))
}

/// A built plant and the energies (kinetic, potential) of its state, computed on first request.
#[derive(Debug, Clone)]
struct Sim {
    plant: Plant<N>,
    energy: OnceCell<(f64, f64)>,
    energy_data: RefCell<Data<N>>,
}

impl Sim {
    /// The plant of `params` at rest at `q0`, `dq0` at `t`.
    fn new(params: &ParamStore, t: f64) -> Result<Sim, FmuError> {
        let (model, config) = resolve(params)?;
        let state = PlantState {
            t,
            q: params.reals::<N>("q0")?.into(),
            qd: params.reals::<N>("dq0")?.into(),
        };
        Ok(Sim {
            energy_data: RefCell::new(Data::new(&model)),
            plant: Plant::new(model, config, state).map_err(|e| FmuError::new(format!("plant: {e}")))?,
            energy: OnceCell::new(),
        })
    }

    fn energy(&self) -> (f64, f64) {
        *self.energy.get_or_init(|| {
            let (s, model) = (self.plant.state(), self.plant.model());
            let mut data = self.energy_data.borrow_mut();
            let kinetic = pathsnap_models::kinetic_energy(model, &mut data, &s.q, &s.qd);
            (kinetic, pathsnap_models::potential_energy(model, &mut data, &s.q))
        })
    }
}

/// The plant FMU.
#[derive(Debug)]
pub struct PlantFmu {
    params: ParamStore,
    input: PlantInput<N>,
    start_time: f64,
    life: Built<Sim>,
    logger: Logger,
}

impl Parametrized for PlantFmu {
    pathsnap_fmu::params_in!(params);
    /// In initialization mode the plant follows (an invalid value is reported by
    /// `fmi2ExitInitializationMode` and the output getters, not by the setter).
    fn parameter_changed(&mut self, _: ValueRef) -> Result<(), FmuError> {
        self.life.parameter_changed(|| Sim::new(&self.params, self.start_time));
        Ok(())
    }
}

fn output(m: &PlantFmu) -> Result<&PlantOutput<N>, FmuError> {
    Ok(m.life.get()?.plant.output())
}

impl FmuModel for PlantFmu {
    const MODEL_IDENTIFIER: &'static str = "pathsnap_plant";

    pathsnap_fmu::table_accessors!(rows());

    fn model_info() -> ModelInfo {
        ModelInfo::new("pathsnap iiwa 14 plant", TICK, rows().table().clone())
            .with_description(
                "KUKA LBR iiwa 14 R820 rigid-body plant (pathsnap-plant): commanded joint torques and a \
                 TCP wrench in, measured joint state, TCP pose/twist and external joint torques out; \
                 1 ms internal tick",
            )
            .with_fmu_state(true, true)
            .with_default_experiment(DefaultExperiment::span(0.0, 10.0, TICK))
    }

    fn instantiate(ctx: &InstantiateContext<'_>) -> Result<Self, FmuError> {
        Ok(PlantFmu {
            params: rows().defaults(),
            input: PlantInput::default(),
            start_time: 0.0,
            life: Built::new(),
            logger: ctx.logger.clone(),
        })
    }

    fn setup_experiment(&mut self, experiment: &Experiment) -> Result<(), FmuError> {
        self.start_time = experiment.start_time;
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        let sim = Sim::new(&self.params, self.start_time);
        self.life.enter_initialization(&self.logger, sim);
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.life.exit_initialization(Sim::new(&self.params, self.start_time))?;
        let p = &self.params;
        self.logger.info(
            pathsnap_fmu::logger::LOG_EVENTS,
            &format!(
                "plant initialized: tool {}, inertia set {}, integrator {} x {} substeps, q0 {:?}",
                p.string("tool")?,
                p.string("inertia_set")?,
                p.string("integrator")?,
                p.integer("substeps")?,
                p.reals::<N>("q0")?
            ),
        );
        Ok(())
    }

    fn tick(&mut self, tick: &Tick) -> Result<(), StepError> {
        let sim = self.life.running(Self::MODEL_IDENTIFIER)?;
        sim.energy.take();
        // The plant leaves its state unchanged on failure (e.g. a singular mass matrix or a
        // diverging state): the master may retry with a smaller step or stop.
        match sim.plant.step(tick.dt, &self.input) {
            Ok(_) => Ok(()),
            Err(e) => Err(StepError::discard(format!(
                "plant step at t = {} s failed: {e}",
                tick.time
            ))),
        }
    }

    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), FmuError> {
        let mut w = StateWriter::new(out);
        w.u32(STATE_VERSION);
        self.params.write(&mut w);
        let payload = Payload {
            input: self.input,
            phase: self.life.phase().code(),
            start_time: self.start_time,
            plant: self.life.as_ref().map(|sim| sim.plant.snapshot()),
        };
        ciborium::ser::into_writer(&payload, out).map_err(|e| FmuError::new(format!("FMU state: encoding: {e}")))
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), FmuError> {
        let mut r = StateReader::new(bytes);
        read_version(&mut r, Self::MODEL_IDENTIFIER, STATE_VERSION..=STATE_VERSION)?;
        let params = self.params.read(&mut r)?;
        let p: Payload = ciborium::de::from_reader(r.bytes_raw(r.remaining())?)
            .map_err(|e| FmuError::new(format!("FMU state: decoding: {e}")))?;
        let phase = Phase::from_code(p.phase)?;
        let restore = |snap| {
            let mut sim = Sim::new(&params, p.start_time)?;
            sim.plant.restore(snap).map_err(|e| FmuError::new(e.to_string()))?;
            Ok::<_, FmuError>(sim)
        };
        let sim = p.plant.as_ref().map(restore).transpose();
        let sim = sim.map_err(|e| FmuError::new(format!("FMU state: {e}")))?;
        self.life = Built::restored(phase, sim, || resolve(&params).err().map(|e| e.message().to_string()));
        (self.params, self.input, self.start_time) = (params, p.input, p.start_time);
        Ok(())
    }
}
