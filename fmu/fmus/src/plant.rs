//! `pathsnap_plant`: the simulated iiwa ([`pathsnap_plant::Plant`]) as an FMI 2.0
//! Co-Simulation FMU.
//!
//! The variable table ([`PlantFmu::model_info`], built by `table()`) is the single source of
//! the value references, the `modelDescription.xml`, the GUID and the start values (the
//! layer applies them through the setters). Variables (docs/interfaces.md; extend,
//! never rename):
//!
//! | name | causality | type, unit | meaning |
//! |---|---|---|---|
//! | `time` | independent | s | |
//! | `q0[1..7]`, `dq0[1..7]` | fixed parameter | rad, rad/s | initial joint state |
//! | `tool` | fixed parameter | String | `drill` or `none` |
//! | `inertia_set` | fixed parameter | String | `lbrstack_cad` or `drake_menagerie` |
//! | `integrator` | fixed parameter | String | `rk4` or `semi_implicit_euler` |
//! | `substeps` | fixed parameter | Integer 1..1000 | integration sub-steps per 1 ms tick |
//! | `torque_saturation`, `internal_gravity_compensation`, `end_stops` | fixed parameter | Boolean | |
//! | `end_stop_stiffness`, `end_stop_damping` | fixed parameter | N.m/rad, N.m.s/rad | |
//! | `viscous_friction[1..7]` | fixed parameter | N.m.s/rad | |
//! | `noise_seed`, `q_noise_std`, `dq_noise_std`, `tau_ext_noise_std` | fixed parameter | Integer, rad, rad/s, N.m | sensor noise (all std 0 = off) |
//! | `tau[1..7]` | input | N.m | commanded joint torques, held during a step |
//! | `f_ext[1..6]` | input | N, N.m | wrench [force; torque] at the TCP, base frame, held during a step |
//! | `q[1..7]`, `dq[1..7]` | output | rad, rad/s | measured joint state (with noise) |
//! | `tcp_pos[1..3]`, `tcp_quat[1..4]` | output | m, 1 | TCP pose in the base frame, quaternion (w, x, y, z), w >= 0 |
//! | `tau_ext[1..7]` | output | N.m | joint torques of the wrench applied during the last step (with noise) |
//! | `tcp_twist[1..6]` | output | m/s, rad/s | TCP twist [v; w] in the base frame |
//! | `tau_applied[1..7]` | output | N.m | motor torques after saturation (last stage of the last step) |
//! | `kinetic_energy`, `potential_energy` | output | J | of the true state |
//! | `in_end_stop`, `torque_saturated` | output | Boolean | |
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
//! FMU state payload, version [`STATE_VERSION`]: a little-endian `u32` version, then CBOR of
//! every parameter, the current inputs, the phase, the start time, and if the plant exists its
//! [`PlantSnapshot`] (state, output, last input and the noise generators' positions), so a
//! restored plant continues bit for bit.

use crate::slots::{WXYZ, XYZ};
use std::cell::{Cell, RefCell};
use std::sync::OnceLock;

use nalgebra::SVector;
use pathsnap_fmu::adapter::{Access, Built, Phase, Rows};
use pathsnap_fmu::{
    DefaultExperiment, Experiment, FmuError, FmuModel, InstantiateContext, Logger, ModelInfo, StateReader, StateWriter,
    StepError, Tick, Variable,
};
use pathsnap_models::{iiwa14, spatial::quat_wxyz, Data, InertiaSet, RobotModel, ToolKind, IIWA_DOF};
use pathsnap_plant::{
    EndStops, Integrator, Plant, PlantConfig, PlantInput, PlantOutput, PlantSnapshot, PlantState, SensorNoise,
};
use serde::{Deserialize, Serialize};

const N: usize = IIWA_DOF;
type Joints = SVector<f64, N>;

/// Internal tick in seconds.
pub const TICK: f64 = 1e-3;

/// Version of the model payload in the FMU state.
pub const STATE_VERSION: u32 = 2;

/// Default initial pose: well conditioned, drill pointing forward-down.
pub const DEFAULT_Q0: [f64; N] = [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0];

fn names(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}[{i}]")).collect()
}

type P = PlantFmu;
type A = Access<PlantFmu>;

/// A parameter's accessors: `get` reads it from the parameters, `set` writes it there and the
/// plant follows (in initialization mode).
macro_rules! param {
    ($kind:ident, $field:ident $([$i:ident])?) => {
        A::$kind(
            |m: &P, _i| Ok(m.params.$field $([$i])? .clone()),
            |m: &mut P, _i, v| {
                m.params.$field $([$i])? = v.into();
                m.parameter_changed();
                Ok(())
            },
        )
    };
}

/// The variable table with every row's getter and setter, built once.
fn rows() -> &'static Rows<P> {
    static ROWS: OnceLock<Rows<P>> = OnceLock::new();
    ROWS.get_or_init(table)
}

fn table() -> Rows<P> {
    let cfg = PlantConfig::<N>::default();
    let stops = EndStops::default();
    let mut b = Rows::new("pathsnap_plant");
    b.add(
        Variable::real("time")
            .independent()
            .unit("s")
            .description("Simulation time"),
        A::Independent,
    );

    // Parameters.
    b.array(
        Variable::real("q0").fixed_parameter(0.0).unit("rad"),
        N,
        A::real_set(|m, i| Ok(m.params.q0[i]), |m, i, v| m.set(|p| p.q0[i] = v)),
        |i, v| {
            v.start(DEFAULT_Q0[i])
                .description(format!("Initial position of joint {}", i + 1))
        },
    );
    b.array(
        Variable::real("dq0").fixed_parameter(0.0).unit("rad/s"),
        N,
        A::real_set(|m, i| Ok(m.params.dq0[i]), |m, i, v| m.set(|p| p.dq0[i] = v)),
        |i, v| v.description(format!("Initial velocity of joint {}", i + 1)),
    );
    b.add(
        Variable::string("tool")
            .fixed_parameter(ToolKind::default().name())
            .description("Tool on the flange: drill (TCP at the drill tip) or none (TCP = flange)"),
        param!(string_set, tool),
    );
    b.add(
        Variable::string("inertia_set")
            .fixed_parameter(InertiaSet::default().name())
            .description("Link inertias: lbrstack_cad (nominal CAD values) or drake_menagerie"),
        param!(string_set, inertia_set),
    );
    b.add(
        Variable::string("integrator")
            .fixed_parameter(cfg.integrator.name())
            .description("Integration scheme: rk4 or semi_implicit_euler"),
        param!(string_set, integrator),
    );
    b.add(
        Variable::integer("substeps")
            .fixed_parameter(i32::try_from(cfg.substeps).unwrap_or(1))
            .min(1)
            .max(1000)
            .description("Integration sub-steps per 1 ms tick"),
        param!(integer_set, substeps),
    );
    b.add(
        Variable::boolean("torque_saturation")
            .fixed_parameter(cfg.torque_saturation)
            .description("Clamp the motor torques to the iiwa torque limits"),
        param!(boolean_set, torque_saturation),
    );
    b.add(
        Variable::boolean("internal_gravity_compensation")
            .fixed_parameter(cfg.internal_gravity_compensation)
            .description("The robot adds g(q) of the plant's own model to tau at every integration stage"),
        param!(boolean_set, gravity_compensation),
    );
    b.add(
        Variable::boolean("end_stops")
            .fixed_parameter(stops.enabled)
            .description("Stiff damped joint end stops beyond the position limits"),
        param!(boolean_set, end_stops),
    );
    b.add(
        Variable::real("end_stop_stiffness")
            .fixed_parameter(stops.stiffness)
            .unit("N.m/rad")
            .min(0.0)
            .description("End-stop spring stiffness"),
        param!(real_set, end_stop_stiffness),
    );
    b.add(
        Variable::real("end_stop_damping")
            .fixed_parameter(stops.damping)
            .unit("N.m.s/rad")
            .min(0.0)
            .description("End-stop damping (only while moving further into the stop)"),
        param!(real_set, end_stop_damping),
    );
    b.array(
        Variable::real("viscous_friction")
            .fixed_parameter(0.0)
            .unit("N.m.s/rad")
            .min(0.0),
        N,
        A::real_set(|m, i| Ok(m.params.friction[i]), |m, i, v| m.set(|p| p.friction[i] = v)),
        |i, v| {
            v.start(cfg.viscous_friction[i])
                .description(format!("Viscous friction of joint {}", i + 1))
        },
    );
    b.add(
        Variable::integer("noise_seed")
            .fixed_parameter(i32::try_from(cfg.sensor_noise.seed).unwrap_or(0))
            .min(0)
            .description("Seed of the sensor noise generator (ChaCha8)"),
        param!(integer_set, noise_seed),
    );
    b.add(
        Variable::real("q_noise_std")
            .fixed_parameter(cfg.sensor_noise.q_std)
            .unit("rad")
            .min(0.0)
            .description("Standard deviation of the noise on q (0 = none)"),
        param!(real_set, q_noise_std),
    );
    b.add(
        Variable::real("dq_noise_std")
            .fixed_parameter(cfg.sensor_noise.qd_std)
            .unit("rad/s")
            .min(0.0)
            .description("Standard deviation of the noise on dq (0 = none)"),
        param!(real_set, dq_noise_std),
    );
    b.add(
        Variable::real("tau_ext_noise_std")
            .fixed_parameter(cfg.sensor_noise.tau_ext_std)
            .unit("N.m")
            .min(0.0)
            .description("Standard deviation of the noise on tau_ext (0 = none)"),
        param!(real_set, tau_ext_noise_std),
    );

    // Inputs.
    b.array(
        Variable::real("tau").input(0.0).unit("N.m"),
        N,
        A::real_set(
            |m, i| Ok(m.input.tau[i]),
            |m, i, v| {
                m.input.tau[i] = v;
                Ok(())
            },
        ),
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
            |m, i, v| {
                m.input.tcp_wrench[i] = v;
                Ok(())
            },
        ),
        |i, v| {
            let (unit, what) = if i < 3 { ("N", "force") } else { ("N.m", "torque") };
            v.unit(unit).description(format!(
                "External wrench at the TCP, {what} {} in the base frame (held during the step)",
                XYZ[i % 3]
            ))
        },
    );

    // Outputs: functions of the state at the communication point, no direct feed-through.
    let q0 = names("q0", N);
    let dq0 = names("dq0", N);
    let pose_deps: Vec<String> = q0.iter().cloned().chain(["tool".to_string()]).collect();
    let out = |name: &str| Variable::real(name).output().depends_on_none();
    b.array(out("q").unit("rad"), N, A::real(|m, i| Ok(m.out()?.q[i])), |i, v| {
        v.description(format!("Measured position of joint {} (with noise)", i + 1))
            .initial_depends_on([q0[i].as_str(), "noise_seed", "q_noise_std"])
    });
    b.array(
        out("dq").unit("rad/s"),
        N,
        A::real(|m, i| Ok(m.out()?.qd[i])),
        |i, v| {
            v.description(format!("Measured velocity of joint {} (with noise)", i + 1))
                .initial_depends_on([dq0[i].as_str(), "noise_seed", "dq_noise_std"])
        },
    );
    b.array(
        out("tcp_pos").unit("m"),
        3,
        A::real(|m, i| Ok(m.out()?.tcp_pos[i])),
        |i, v| {
            v.description(format!("TCP position {} in the base frame", XYZ[i]))
                .initial_depends_on(&pose_deps)
        },
    );
    b.array(
        out("tcp_quat").unit("1"),
        4,
        A::real(|m, i| Ok(quat_wxyz(&m.out()?.tcp_rot)[i])),
        |i, v| {
            v.description(format!(
                "TCP orientation quaternion, component {} (w, x, y, z; w >= 0), base frame",
                WXYZ[i]
            ))
            .initial_depends_on(&pose_deps)
        },
    );
    b.array(
        out("tau_ext").unit("N.m"),
        N,
        A::real(|m, i| Ok(m.out()?.tau_ext[i])),
        |i, v| {
            v.description(format!(
                "External torque of joint {} caused by f_ext during the last step, at the state reached \
                 (what joint torque sensors report; with noise)",
                i + 1
            ))
            .initial_depends_on(["noise_seed", "tau_ext_noise_std"])
        },
    );
    let twist_deps: Vec<String> = pose_deps.iter().cloned().chain(dq0.iter().cloned()).collect();
    b.array(
        out("tcp_twist"),
        6,
        A::real(|m, i| Ok(m.out()?.tcp_twist[i])),
        |i, v| {
            let (unit, what) = if i < 3 {
                ("m/s", "linear velocity")
            } else {
                ("rad/s", "angular velocity")
            };
            v.unit(unit)
                .description(format!("TCP {what} {} in the base frame", XYZ[i % 3]))
                .initial_depends_on(&twist_deps)
        },
    );
    b.array(
        out("tau_applied").unit("N.m"),
        N,
        A::real(|m, i| Ok(m.out()?.tau_applied[i])),
        |i, v| {
            v.description(format!(
                "Motor torque of joint {} at the last integration stage of the last step (after saturation)",
                i + 1
            ))
            .initial_depends_on(Vec::<String>::new())
        },
    );
    let energy_deps: Vec<String> = pose_deps.iter().cloned().chain(["inertia_set".to_string()]).collect();
    b.add(
        out("kinetic_energy")
            .unit("J")
            .description("Kinetic energy of the true state")
            .initial_depends_on(energy_deps.iter().chain(&dq0)),
        A::real(|m, _| Ok(m.life.get()?.energy().0)),
    );
    b.add(
        out("potential_energy")
            .unit("J")
            .description("Potential energy of the true state (gravity)")
            .initial_depends_on(&energy_deps),
        A::real(|m, _| Ok(m.life.get()?.energy().1)),
    );
    b.add(
        Variable::boolean("in_end_stop")
            .output()
            .discrete()
            .depends_on_none()
            .initial_depends_on(&q0)
            .description("Some joint is beyond its position limit (in its end stop)"),
        A::boolean(|m, _| Ok(m.out()?.in_end_stop)),
    );
    b.add(
        Variable::boolean("torque_saturated")
            .output()
            .discrete()
            .depends_on_none()
            .initial_depends_on(Vec::<String>::new())
            .description("Some motor torque was clamped to its limit during the last step"),
        A::boolean(|m, _| Ok(m.out()?.torque_saturated)),
    );
    b
}

/// The raw parameter values (validated when the plant is built; the table's start values are
/// applied right after instantiation).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
struct Params {
    q0: [f64; N],
    dq0: [f64; N],
    tool: String,
    inertia_set: String,
    integrator: String,
    substeps: i32,
    torque_saturation: bool,
    gravity_compensation: bool,
    end_stops: bool,
    end_stop_stiffness: f64,
    end_stop_damping: f64,
    friction: [f64; N],
    noise_seed: i32,
    q_noise_std: f64,
    dq_noise_std: f64,
    tau_ext_noise_std: f64,
}

/// The FMU state payload after its version.
#[derive(Serialize, Deserialize)]
struct Payload {
    params: Params,
    tau: [f64; N],
    f_ext: [f64; 6],
    phase: u8,
    start_time: f64,
    plant: Option<PlantSnapshot<N>>,
}

impl Params {
    /// The robot model and plant configuration, or an error naming the parameter.
    fn resolve(&self) -> Result<(RobotModel<N>, PlantConfig<N>), FmuError> {
        let bad = |name: &str, e: &dyn std::fmt::Display| FmuError::new(format!("parameter '{name}': {e}"));
        let tool: ToolKind = self.tool.parse().map_err(|e| bad("tool", &e))?;
        let set: InertiaSet = self.inertia_set.parse().map_err(|e| bad("inertia_set", &e))?;
        let integrator: Integrator = self.integrator.parse().map_err(|e| bad("integrator", &e))?;
        let model = iiwa14(set, tool).map_err(|e| FmuError::new(format!("robot model: {e}")))?;
        let config = PlantConfig {
            integrator,
            substeps: u32::try_from(self.substeps).map_err(|e| bad("substeps", &e))?,
            torque_saturation: self.torque_saturation,
            internal_gravity_compensation: self.gravity_compensation,
            end_stops: EndStops {
                enabled: self.end_stops,
                stiffness: self.end_stop_stiffness,
                damping: self.end_stop_damping,
            },
            viscous_friction: Joints::from(self.friction),
            sensor_noise: SensorNoise {
                seed: u64::try_from(self.noise_seed).map_err(|e| bad("noise_seed", &e))?,
                q_std: self.q_noise_std,
                qd_std: self.dq_noise_std,
                tau_ext_std: self.tau_ext_noise_std,
                tau_std: 0.0,
            },
            ..PlantConfig::default()
        };
        config
            .validate()
            .map_err(|e| FmuError::new(format!("plant configuration: {e}")))?;
        Ok((model, config))
    }
}

/// A built plant and the energies of its state, computed on first request.
#[derive(Debug, Clone)]
struct Sim {
    plant: Plant<N>,
    energy: Cell<Option<(f64, f64)>>,
    energy_data: RefCell<Data<N>>,
}

impl Sim {
    /// The plant of `params` at rest at `q0`, `dq0` at `t`.
    fn new(params: &Params, t: f64) -> Result<Sim, FmuError> {
        let (model, config) = params.resolve()?;
        let state = PlantState {
            t,
            q: Joints::from(params.q0),
            qd: Joints::from(params.dq0),
        };
        Ok(Sim {
            energy_data: RefCell::new(Data::new(&model)),
            plant: Plant::new(model, config, state).map_err(|e| FmuError::new(format!("plant: {e}")))?,
            energy: Cell::new(None),
        })
    }

    fn energy(&self) -> (f64, f64) {
        if let Some(e) = self.energy.get() {
            return e;
        }
        let s = self.plant.state();
        let model = self.plant.model();
        let mut data = self.energy_data.borrow_mut();
        let e = (
            pathsnap_models::kinetic_energy(model, &mut data, &s.q, &s.qd),
            pathsnap_models::potential_energy(model, &mut data, &s.q),
        );
        self.energy.set(Some(e));
        e
    }
}

/// The plant FMU.
#[derive(Debug)]
pub struct PlantFmu {
    params: Params,
    input: PlantInput<N>,
    start_time: f64,
    life: Built<Sim>,
    logger: Logger,
}

impl PlantFmu {
    /// Changes a parameter; in initialization mode the plant follows (an invalid value is
    /// reported by `fmi2ExitInitializationMode` and the output getters, not here).
    fn set(&mut self, change: impl FnOnce(&mut Params)) -> Result<(), FmuError> {
        change(&mut self.params);
        self.parameter_changed();
        Ok(())
    }

    fn parameter_changed(&mut self) {
        self.life.parameter_changed(|| Sim::new(&self.params, self.start_time));
    }

    fn out(&self) -> Result<&PlantOutput<N>, FmuError> {
        Ok(self.life.get()?.plant.output())
    }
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
            .with_default_experiment(DefaultExperiment {
                start_time: Some(0.0),
                stop_time: Some(10.0),
                tolerance: None,
                step_size: Some(TICK),
            })
    }

    fn instantiate(ctx: &InstantiateContext<'_>) -> Result<Self, FmuError> {
        Ok(PlantFmu {
            params: Params::default(),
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
                p.tool, p.inertia_set, p.integrator, p.substeps, p.q0
            ),
        );
        Ok(())
    }

    fn tick(&mut self, tick: &Tick) -> Result<(), StepError> {
        let Some(sim) = self.life.as_mut() else {
            return Err(FmuError::new("pathsnap_plant: tick before initialization").into());
        };
        sim.energy.set(None);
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
        StateWriter::new(out).u32(STATE_VERSION);
        let payload = Payload {
            params: self.params.clone(),
            tau: self.input.tau.into(),
            f_ext: self.input.tcp_wrench.into(),
            phase: self.life.phase().code(),
            start_time: self.start_time,
            plant: self.life.as_ref().map(|sim| sim.plant.snapshot()),
        };
        ciborium::ser::into_writer(&payload, out).map_err(|e| FmuError::new(format!("FMU state: encoding: {e}")))
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), FmuError> {
        let mut r = StateReader::new(bytes);
        let version = r.u32()?;
        if version != STATE_VERSION {
            return Err(FmuError::new(format!(
                "pathsnap_plant: FMU state payload version {version}, this binary reads {STATE_VERSION}"
            )));
        }
        let p: Payload = ciborium::de::from_reader(r.bytes_raw(bytes.len() - 4)?)
            .map_err(|e| FmuError::new(format!("FMU state: decoding: {e}")))?;
        let phase = Phase::from_code(p.phase)?;
        let sim = match &p.plant {
            None => None,
            Some(snap) => {
                let mut sim =
                    Sim::new(&p.params, p.start_time).map_err(|e| FmuError::new(format!("FMU state: {e}")))?;
                sim.plant
                    .restore(snap)
                    .map_err(|e| FmuError::new(format!("FMU state: {e}")))?;
                Some(sim)
            }
        };
        let life = Built::restored(phase, sim, || p.params.resolve().err().map(|e| e.message().to_string()));
        *self = PlantFmu {
            params: p.params,
            input: PlantInput {
                tau: Joints::from(p.tau),
                tcp_wrench: p.f_ext.into(),
                ..PlantInput::default()
            },
            start_time: p.start_time,
            life,
            logger: self.logger.clone(),
        };
        Ok(())
    }
}
