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
//! Sensor noise is drawn here, not by the plant: the adapter runs the plant noise-free and
//! adds `std * N(0, 1)` with its own `ChaCha8Rng::seed_from_u64(noise_seed)` in exactly the
//! plant's order (per joint: q, dq, tau_ext; one draw set at initialization and after every
//! step), which reproduces `Plant` with the same `SensorNoise` bit for bit and lets the FMU
//! state store the generator's position (O(1) save/restore).
//!
//! FMU state payload (little-endian, [`pathsnap_fmu::StateWriter`]), version
//! [`STATE_VERSION`]: `u32` version, every parameter, the current inputs, the phase, and
//! if the plant exists its state (t, q, qd), the measured q/dq/tau_ext, `tau_applied`,
//! `torque_saturated`, and the noise generator's word position (`u128` as two `u64`).

use crate::slots::{SlotTable, WXYZ, XYZ};
use std::cell::Cell;
use std::cell::RefCell;

use nalgebra::SVector;
use pathsnap_fmu::{
    DefaultExperiment, Experiment, FmuError, FmuModel, InstantiateContext, Logger, ModelInfo, StateReader, StateWriter,
    StepError, Tick, ValueRef, Variable, VariableTable,
};
use pathsnap_models::{iiwa14, spatial::quat_wxyz, Data, InertiaSet, RobotModel, ToolKind, IIWA_DOF};
use pathsnap_plant::{EndStops, Integrator, Plant, PlantConfig, PlantInput, PlantState};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const N: usize = IIWA_DOF;
type Joints = SVector<f64, N>;

/// Internal tick in seconds.
pub const TICK: f64 = 1e-3;

/// Version of the model payload in the FMU state.
pub const STATE_VERSION: u32 = 1;

/// Default initial pose: well conditioned, drill pointing forward-down.
pub const DEFAULT_Q0: [f64; N] = [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0];

/// What a value reference means (one entry per table row).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Time,
    Q0(usize),
    Dq0(usize),
    Tool,
    InertiaSet,
    Integrator,
    Substeps,
    TorqueSaturation,
    GravityCompensation,
    EndStops,
    EndStopStiffness,
    EndStopDamping,
    Friction(usize),
    NoiseSeed,
    QNoiseStd,
    DqNoiseStd,
    TauExtNoiseStd,
    Tau(usize),
    FExt(usize),
    Q(usize),
    Dq(usize),
    TcpPos(usize),
    TcpQuat(usize),
    TauExt(usize),
    TcpTwist(usize),
    TauApplied(usize),
    KineticEnergy,
    PotentialEnergy,
    InEndStop,
    TorqueSaturated,
}

fn names(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}[{i}]")).collect()
}

fn table() -> (VariableTable, Vec<Slot>) {
    let cfg = PlantConfig::<N>::default();
    let stops = EndStops::default();
    let mut b = SlotTable::new();
    b.add(
        Variable::real("time")
            .independent()
            .unit("s")
            .description("Simulation time"),
        Slot::Time,
    );

    // Parameters.
    b.array(
        Variable::real("q0").fixed_parameter(0.0).unit("rad"),
        N,
        Slot::Q0,
        |i, v| {
            v.start(DEFAULT_Q0[i])
                .description(format!("Initial position of joint {}", i + 1))
        },
    );
    b.array(
        Variable::real("dq0").fixed_parameter(0.0).unit("rad/s"),
        N,
        Slot::Dq0,
        |i, v| v.description(format!("Initial velocity of joint {}", i + 1)),
    );
    b.add(
        Variable::string("tool")
            .fixed_parameter(ToolKind::default().name())
            .description("Tool on the flange: drill (TCP at the drill tip) or none (TCP = flange)"),
        Slot::Tool,
    );
    b.add(
        Variable::string("inertia_set")
            .fixed_parameter(InertiaSet::default().name())
            .description("Link inertias: lbrstack_cad (nominal CAD values) or drake_menagerie"),
        Slot::InertiaSet,
    );
    b.add(
        Variable::string("integrator")
            .fixed_parameter(cfg.integrator.name())
            .description("Integration scheme: rk4 or semi_implicit_euler"),
        Slot::Integrator,
    );
    b.add(
        Variable::integer("substeps")
            .fixed_parameter(i32::try_from(cfg.substeps).unwrap_or(1))
            .min(1)
            .max(1000)
            .description("Integration sub-steps per 1 ms tick"),
        Slot::Substeps,
    );
    b.add(
        Variable::boolean("torque_saturation")
            .fixed_parameter(cfg.torque_saturation)
            .description("Clamp the motor torques to the iiwa torque limits"),
        Slot::TorqueSaturation,
    );
    b.add(
        Variable::boolean("internal_gravity_compensation")
            .fixed_parameter(cfg.internal_gravity_compensation)
            .description("The robot adds g(q) of the plant's own model to tau at every integration stage"),
        Slot::GravityCompensation,
    );
    b.add(
        Variable::boolean("end_stops")
            .fixed_parameter(stops.enabled)
            .description("Stiff damped joint end stops beyond the position limits"),
        Slot::EndStops,
    );
    b.add(
        Variable::real("end_stop_stiffness")
            .fixed_parameter(stops.stiffness)
            .unit("N.m/rad")
            .min(0.0)
            .description("End-stop spring stiffness"),
        Slot::EndStopStiffness,
    );
    b.add(
        Variable::real("end_stop_damping")
            .fixed_parameter(stops.damping)
            .unit("N.m.s/rad")
            .min(0.0)
            .description("End-stop damping (only while moving further into the stop)"),
        Slot::EndStopDamping,
    );
    b.array(
        Variable::real("viscous_friction")
            .fixed_parameter(0.0)
            .unit("N.m.s/rad")
            .min(0.0),
        N,
        Slot::Friction,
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
        Slot::NoiseSeed,
    );
    b.add(
        Variable::real("q_noise_std")
            .fixed_parameter(cfg.sensor_noise.q_std)
            .unit("rad")
            .min(0.0)
            .description("Standard deviation of the noise on q (0 = none)"),
        Slot::QNoiseStd,
    );
    b.add(
        Variable::real("dq_noise_std")
            .fixed_parameter(cfg.sensor_noise.qd_std)
            .unit("rad/s")
            .min(0.0)
            .description("Standard deviation of the noise on dq (0 = none)"),
        Slot::DqNoiseStd,
    );
    b.add(
        Variable::real("tau_ext_noise_std")
            .fixed_parameter(cfg.sensor_noise.tau_ext_std)
            .unit("N.m")
            .min(0.0)
            .description("Standard deviation of the noise on tau_ext (0 = none)"),
        Slot::TauExtNoiseStd,
    );

    // Inputs.
    b.array(Variable::real("tau").input(0.0).unit("N.m"), N, Slot::Tau, |i, v| {
        v.description(format!(
            "Commanded torque of joint {} (held during the step; saturated if torque_saturation)",
            i + 1
        ))
    });
    b.array(Variable::real("f_ext").input(0.0), 6, Slot::FExt, |i, v| {
        let (unit, what) = if i < 3 { ("N", "force") } else { ("N.m", "torque") };
        v.unit(unit).description(format!(
            "External wrench at the TCP, {what} {} in the base frame (held during the step)",
            XYZ[i % 3]
        ))
    });

    // Outputs: functions of the state at the communication point, no direct feed-through.
    let q0 = names("q0", N);
    let dq0 = names("dq0", N);
    let pose_deps: Vec<String> = q0.iter().cloned().chain(["tool".to_string()]).collect();
    let out = |name: &str| Variable::real(name).output().depends_on_none();
    b.array(out("q").unit("rad"), N, Slot::Q, |i, v| {
        v.description(format!("Measured position of joint {} (with noise)", i + 1))
            .initial_depends_on([q0[i].as_str(), "noise_seed", "q_noise_std"])
    });
    b.array(out("dq").unit("rad/s"), N, Slot::Dq, |i, v| {
        v.description(format!("Measured velocity of joint {} (with noise)", i + 1))
            .initial_depends_on([dq0[i].as_str(), "noise_seed", "dq_noise_std"])
    });
    b.array(out("tcp_pos").unit("m"), 3, Slot::TcpPos, |i, v| {
        v.description(format!("TCP position {} in the base frame", XYZ[i]))
            .initial_depends_on(&pose_deps)
    });
    b.array(out("tcp_quat").unit("1"), 4, Slot::TcpQuat, |i, v| {
        v.description(format!(
            "TCP orientation quaternion, component {} (w, x, y, z; w >= 0), base frame",
            WXYZ[i]
        ))
        .initial_depends_on(&pose_deps)
    });
    b.array(out("tau_ext").unit("N.m"), N, Slot::TauExt, |i, v| {
        v.description(format!(
            "External torque of joint {} caused by f_ext during the last step, at the state reached \
             (what joint torque sensors report; with noise)",
            i + 1
        ))
        .initial_depends_on(["noise_seed", "tau_ext_noise_std"])
    });
    let twist_deps: Vec<String> = pose_deps.iter().cloned().chain(dq0.iter().cloned()).collect();
    b.array(out("tcp_twist"), 6, Slot::TcpTwist, |i, v| {
        let (unit, what) = if i < 3 {
            ("m/s", "linear velocity")
        } else {
            ("rad/s", "angular velocity")
        };
        v.unit(unit)
            .description(format!("TCP {what} {} in the base frame", XYZ[i % 3]))
            .initial_depends_on(&twist_deps)
    });
    b.array(out("tau_applied").unit("N.m"), N, Slot::TauApplied, |i, v| {
        v.description(format!(
            "Motor torque of joint {} at the last integration stage of the last step (after saturation)",
            i + 1
        ))
        .initial_depends_on(Vec::<String>::new())
    });
    let energy_deps: Vec<String> = pose_deps.iter().cloned().chain(["inertia_set".to_string()]).collect();
    b.add(
        out("kinetic_energy")
            .unit("J")
            .description("Kinetic energy of the true state")
            .initial_depends_on(energy_deps.iter().chain(&dq0)),
        Slot::KineticEnergy,
    );
    b.add(
        out("potential_energy")
            .unit("J")
            .description("Potential energy of the true state (gravity)")
            .initial_depends_on(&energy_deps),
        Slot::PotentialEnergy,
    );
    b.add(
        Variable::boolean("in_end_stop")
            .output()
            .discrete()
            .depends_on_none()
            .initial_depends_on(&q0)
            .description("Some joint is beyond its position limit (in its end stop)"),
        Slot::InEndStop,
    );
    b.add(
        Variable::boolean("torque_saturated")
            .output()
            .discrete()
            .depends_on_none()
            .initial_depends_on(Vec::<String>::new())
            .description("Some motor torque was clamped to its limit during the last step"),
        Slot::TorqueSaturated,
    );
    b.finish()
}

/// The slot of every value reference, built once.
fn slots() -> &'static [Slot] {
    static SLOTS: std::sync::OnceLock<Vec<Slot>> = std::sync::OnceLock::new();
    SLOTS.get_or_init(|| table().1)
}

/// The raw parameter values (validated when the plant is built).
#[derive(Debug, Clone, PartialEq)]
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

impl Default for Params {
    fn default() -> Self {
        // Overwritten by the table's start values right after instantiation.
        Self {
            q0: DEFAULT_Q0,
            dq0: [0.0; N],
            tool: String::new(),
            inertia_set: String::new(),
            integrator: String::new(),
            substeps: 1,
            torque_saturation: true,
            gravity_compensation: false,
            end_stops: true,
            end_stop_stiffness: 0.0,
            end_stop_damping: 0.0,
            friction: [0.0; N],
            noise_seed: 0,
            q_noise_std: 0.0,
            dq_noise_std: 0.0,
            tau_ext_noise_std: 0.0,
        }
    }
}

impl Params {
    fn noise_on(&self) -> bool {
        !(self.q_noise_std == 0.0 && self.dq_noise_std == 0.0 && self.tau_ext_noise_std == 0.0)
    }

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
            // The adapter draws the noise itself (see the module docs).
            sensor_noise: Default::default(),
            ..PlantConfig::default()
        };
        config
            .validate()
            .map_err(|e| FmuError::new(format!("plant configuration: {e}")))?;
        Ok((model, config))
    }

    fn write(&self, w: &mut StateWriter<'_>) {
        w.f64s(&self.q0)
            .f64s(&self.dq0)
            .str(&self.tool)
            .str(&self.inertia_set)
            .str(&self.integrator)
            .i32(self.substeps)
            .bool(self.torque_saturation)
            .bool(self.gravity_compensation)
            .bool(self.end_stops)
            .f64(self.end_stop_stiffness)
            .f64(self.end_stop_damping)
            .f64s(&self.friction)
            .i32(self.noise_seed)
            .f64(self.q_noise_std)
            .f64(self.dq_noise_std)
            .f64(self.tau_ext_noise_std);
    }

    fn read(r: &mut StateReader<'_>) -> Result<Params, FmuError> {
        Ok(Params {
            q0: joints(r, "q0")?,
            dq0: joints(r, "dq0")?,
            tool: r.string()?,
            inertia_set: r.string()?,
            integrator: r.string()?,
            substeps: r.i32()?,
            torque_saturation: r.bool()?,
            gravity_compensation: r.bool()?,
            end_stops: r.bool()?,
            end_stop_stiffness: r.f64()?,
            end_stop_damping: r.f64()?,
            friction: joints(r, "viscous_friction")?,
            noise_seed: r.i32()?,
            q_noise_std: r.f64()?,
            dq_noise_std: r.f64()?,
            tau_ext_noise_std: r.f64()?,
        })
    }
}

fn fixed<const M: usize>(r: &mut StateReader<'_>, what: &str) -> Result<[f64; M], FmuError> {
    let v = r.f64s()?;
    <[f64; M]>::try_from(v.as_slice())
        .map_err(|_| FmuError::new(format!("FMU state: {what} has {} entries, expected {M}", v.len())))
}

fn joints(r: &mut StateReader<'_>, what: &str) -> Result<[f64; N], FmuError> {
    fixed::<N>(r, what)
}

/// Where the instance is in its life cycle (the layer tracks the FMI state; this is what the
/// model needs to know of it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Before `fmi2EnterInitializationMode`: no plant yet.
    Instantiated,
    /// Initialization mode: the plant is rebuilt whenever a parameter changes.
    Initializing,
    /// Initialized: parameters are fixed, the plant steps.
    Running,
}

impl Phase {
    fn code(self) -> u8 {
        match self {
            Phase::Instantiated => 0,
            Phase::Initializing => 1,
            Phase::Running => 2,
        }
    }
    fn from_code(c: u8) -> Result<Phase, FmuError> {
        match c {
            0 => Ok(Phase::Instantiated),
            1 => Ok(Phase::Initializing),
            2 => Ok(Phase::Running),
            _ => Err(FmuError::new(format!("FMU state: invalid phase code {c}"))),
        }
    }
}

/// The measured signals (true values plus noise) and the per-step flags the plant would
/// lose on a state restore.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Measured {
    q: [f64; N],
    dq: [f64; N],
    tau_ext: [f64; N],
    tau_applied: [f64; N],
    torque_saturated: bool,
}

/// A built plant with its noise generator and measured outputs.
#[derive(Debug, Clone)]
struct Sim {
    plant: Plant<N>,
    rng: Option<ChaCha8Rng>,
    noise: [f64; 3],
    meas: Measured,
    /// `(kinetic, potential)` of the current state, computed on first request.
    energy: Cell<Option<(f64, f64)>>,
    energy_data: RefCell<Data<N>>,
}

impl Sim {
    fn new(params: &Params, state: PlantState<N>) -> Result<Sim, FmuError> {
        let (model, config) = params.resolve()?;
        let energy_data = RefCell::new(Data::new(&model));
        let plant = Plant::new(model, config, state).map_err(|e| FmuError::new(format!("plant: {e}")))?;
        let rng = params
            .noise_on()
            .then(|| ChaCha8Rng::seed_from_u64(u64::try_from(params.noise_seed).unwrap_or(0)));
        let mut sim = Sim {
            plant,
            rng,
            noise: [params.q_noise_std, params.dq_noise_std, params.tau_ext_noise_std],
            meas: Measured {
                q: [0.0; N],
                dq: [0.0; N],
                tau_ext: [0.0; N],
                tau_applied: [0.0; N],
                torque_saturated: false,
            },
            energy: Cell::new(None),
            energy_data,
        };
        sim.measure();
        Ok(sim)
    }

    /// Copies the plant's output and adds the noise exactly as `Plant` does.
    fn measure(&mut self) {
        let o = self.plant.output();
        let mut m = Measured {
            q: o.q.into(),
            dq: o.qd.into(),
            tau_ext: o.tau_ext.into(),
            tau_applied: o.tau_applied.into(),
            torque_saturated: o.torque_saturated,
        };
        if let Some(rng) = self.rng.as_mut() {
            let [q_std, dq_std, tau_std] = self.noise;
            for i in 0..N {
                let (a, b, c): (f64, f64, f64) = (
                    StandardNormal.sample(rng),
                    StandardNormal.sample(rng),
                    StandardNormal.sample(rng),
                );
                m.q[i] += q_std * a;
                m.dq[i] += dq_std * b;
                m.tau_ext[i] += tau_std * c;
            }
        }
        self.meas = m;
        self.energy.set(None);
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
    phase: Phase,
    start_time: f64,
    sim: Option<Sim>,
    /// Why the plant could not be built from the current parameters (initialization mode).
    invalid: Option<String>,
    logger: Logger,
}

impl PlantFmu {
    fn initial_state(&self) -> PlantState<N> {
        PlantState {
            t: self.start_time,
            q: Joints::from(self.params.q0),
            qd: Joints::from(self.params.dq0),
        }
    }

    /// Rebuilds the plant from the parameters (initialization mode).
    fn rebuild(&mut self) -> Result<(), FmuError> {
        match Sim::new(&self.params, self.initial_state()) {
            Ok(sim) => {
                self.sim = Some(sim);
                self.invalid = None;
                Ok(())
            }
            Err(e) => {
                self.sim = None;
                self.invalid = Some(e.message().to_string());
                Err(e)
            }
        }
    }

    /// After a parameter changed: in initialization mode the outputs follow the parameters.
    /// An invalid value is reported by `fmi2ExitInitializationMode` (and by the getters of
    /// the outputs meanwhile), not by the setter.
    fn parameter_changed(&mut self) {
        if self.phase == Phase::Initializing {
            let _ = self.rebuild();
        }
    }

    fn sim(&self) -> Result<&Sim, FmuError> {
        self.sim.as_ref().ok_or_else(|| {
            FmuError::new(match &self.invalid {
                Some(why) => format!("outputs unavailable: {why}"),
                None => "outputs unavailable before initialization".to_string(),
            })
        })
    }

    fn slot(vr: ValueRef) -> Result<Slot, FmuError> {
        usize::try_from(vr)
            .ok()
            .and_then(|i| slots().get(i).copied())
            .ok_or_else(|| FmuError::new(format!("pathsnap_plant: no variable {vr}")))
    }
}

fn not_settable(vr: ValueRef) -> FmuError {
    FmuError::new(format!("pathsnap_plant: value reference {vr} is not settable"))
}

impl FmuModel for PlantFmu {
    const MODEL_IDENTIFIER: &'static str = "pathsnap_plant";

    fn model_info() -> ModelInfo {
        ModelInfo::new("pathsnap iiwa 14 plant", TICK, table().0)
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
            phase: Phase::Instantiated,
            start_time: 0.0,
            sim: None,
            invalid: None,
            logger: ctx.logger.clone(),
        })
    }

    fn get_real(&self, vr: ValueRef) -> Result<f64, FmuError> {
        let p = &self.params;
        Ok(match Self::slot(vr)? {
            Slot::Q0(i) => p.q0[i],
            Slot::Dq0(i) => p.dq0[i],
            Slot::EndStopStiffness => p.end_stop_stiffness,
            Slot::EndStopDamping => p.end_stop_damping,
            Slot::Friction(i) => p.friction[i],
            Slot::QNoiseStd => p.q_noise_std,
            Slot::DqNoiseStd => p.dq_noise_std,
            Slot::TauExtNoiseStd => p.tau_ext_noise_std,
            Slot::Tau(i) => self.input.tau[i],
            Slot::FExt(i) => self.input.tcp_wrench[i],
            Slot::Q(i) => self.sim()?.meas.q[i],
            Slot::Dq(i) => self.sim()?.meas.dq[i],
            Slot::TauExt(i) => self.sim()?.meas.tau_ext[i],
            Slot::TauApplied(i) => self.sim()?.meas.tau_applied[i],
            Slot::TcpPos(i) => self.sim()?.plant.output().tcp_pos[i],
            Slot::TcpQuat(i) => quat_wxyz(&self.sim()?.plant.output().tcp_rot)[i],
            Slot::TcpTwist(i) => self.sim()?.plant.output().tcp_twist[i],
            Slot::KineticEnergy => self.sim()?.energy().0,
            Slot::PotentialEnergy => self.sim()?.energy().1,
            s => return Err(FmuError::new(format!("pathsnap_plant: {s:?} is not a Real"))),
        })
    }

    fn set_real(&mut self, vr: ValueRef, value: f64) -> Result<(), FmuError> {
        let p = &mut self.params;
        match Self::slot(vr)? {
            Slot::Tau(i) => {
                self.input.tau[i] = value;
                return Ok(());
            }
            Slot::FExt(i) => {
                self.input.tcp_wrench[i] = value;
                return Ok(());
            }
            Slot::Q0(i) => p.q0[i] = value,
            Slot::Dq0(i) => p.dq0[i] = value,
            Slot::EndStopStiffness => p.end_stop_stiffness = value,
            Slot::EndStopDamping => p.end_stop_damping = value,
            Slot::Friction(i) => p.friction[i] = value,
            Slot::QNoiseStd => p.q_noise_std = value,
            Slot::DqNoiseStd => p.dq_noise_std = value,
            Slot::TauExtNoiseStd => p.tau_ext_noise_std = value,
            _ => return Err(not_settable(vr)),
        }
        self.parameter_changed();
        Ok(())
    }

    fn get_integer(&self, vr: ValueRef) -> Result<i32, FmuError> {
        match Self::slot(vr)? {
            Slot::Substeps => Ok(self.params.substeps),
            Slot::NoiseSeed => Ok(self.params.noise_seed),
            s => Err(FmuError::new(format!("pathsnap_plant: {s:?} is not an Integer"))),
        }
    }

    fn set_integer(&mut self, vr: ValueRef, value: i32) -> Result<(), FmuError> {
        match Self::slot(vr)? {
            Slot::Substeps => self.params.substeps = value,
            Slot::NoiseSeed => self.params.noise_seed = value,
            _ => return Err(not_settable(vr)),
        }
        self.parameter_changed();
        Ok(())
    }

    fn get_boolean(&self, vr: ValueRef) -> Result<bool, FmuError> {
        let p = &self.params;
        Ok(match Self::slot(vr)? {
            Slot::TorqueSaturation => p.torque_saturation,
            Slot::GravityCompensation => p.gravity_compensation,
            Slot::EndStops => p.end_stops,
            Slot::InEndStop => self.sim()?.plant.output().in_end_stop,
            Slot::TorqueSaturated => self.sim()?.meas.torque_saturated,
            s => return Err(FmuError::new(format!("pathsnap_plant: {s:?} is not a Boolean"))),
        })
    }

    fn set_boolean(&mut self, vr: ValueRef, value: bool) -> Result<(), FmuError> {
        let p = &mut self.params;
        match Self::slot(vr)? {
            Slot::TorqueSaturation => p.torque_saturation = value,
            Slot::GravityCompensation => p.gravity_compensation = value,
            Slot::EndStops => p.end_stops = value,
            _ => return Err(not_settable(vr)),
        }
        self.parameter_changed();
        Ok(())
    }

    fn get_string(&self, vr: ValueRef) -> Result<String, FmuError> {
        let p = &self.params;
        Ok(match Self::slot(vr)? {
            Slot::Tool => p.tool.clone(),
            Slot::InertiaSet => p.inertia_set.clone(),
            Slot::Integrator => p.integrator.clone(),
            s => return Err(FmuError::new(format!("pathsnap_plant: {s:?} is not a String"))),
        })
    }

    fn set_string(&mut self, vr: ValueRef, value: &str) -> Result<(), FmuError> {
        let p = &mut self.params;
        match Self::slot(vr)? {
            Slot::Tool => p.tool = value.to_string(),
            Slot::InertiaSet => p.inertia_set = value.to_string(),
            Slot::Integrator => p.integrator = value.to_string(),
            _ => return Err(not_settable(vr)),
        }
        self.parameter_changed();
        Ok(())
    }

    fn setup_experiment(&mut self, experiment: &Experiment) -> Result<(), FmuError> {
        self.start_time = experiment.start_time;
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.phase = Phase::Initializing;
        // Parameters may still be corrected in initialization mode: an invalid one is an
        // error only at fmi2ExitInitializationMode.
        if let Err(e) = self.rebuild() {
            self.logger.warning(&format!(
                "{e}; set a valid value before fmi2ExitInitializationMode (outputs are unavailable until then)"
            ));
        }
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.rebuild()?;
        self.phase = Phase::Running;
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
        let Some(sim) = self.sim.as_mut() else {
            return Err(FmuError::new("pathsnap_plant: tick before initialization").into());
        };
        match sim.plant.step(tick.dt, &self.input) {
            Ok(_) => {
                sim.measure();
                Ok(())
            }
            // The plant leaves its state unchanged on failure (e.g. a singular mass matrix
            // or a diverging state): the master may retry with a smaller step or stop.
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
        w.f64s(self.input.tau.as_slice())
            .f64s(self.input.tcp_wrench.as_slice())
            .u8(self.phase.code())
            .f64(self.start_time);
        match &self.sim {
            None => {
                w.bool(false);
            }
            Some(sim) => {
                let s = sim.plant.state();
                let m = &sim.meas;
                w.bool(true)
                    .f64(s.t)
                    .f64s(s.q.as_slice())
                    .f64s(s.qd.as_slice())
                    .f64s(&m.q)
                    .f64s(&m.dq)
                    .f64s(&m.tau_ext)
                    .f64s(&m.tau_applied)
                    .bool(m.torque_saturated);
                match &sim.rng {
                    None => {
                        w.bool(false);
                    }
                    Some(rng) => {
                        let pos = rng.get_word_pos();
                        w.bool(true).u64(pos as u64).u64((pos >> 64) as u64);
                    }
                }
            }
        }
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), FmuError> {
        let mut r = StateReader::new(bytes);
        let version = r.u32()?;
        if version != STATE_VERSION {
            return Err(FmuError::new(format!(
                "pathsnap_plant: FMU state payload version {version}, this binary reads {STATE_VERSION}"
            )));
        }
        let params = Params::read(&mut r)?;
        let tau = fixed::<N>(&mut r, "tau")?;
        let f_ext = fixed::<6>(&mut r, "f_ext")?;
        let phase = Phase::from_code(r.u8()?)?;
        let start_time = r.f64()?;
        let sim = if r.bool()? {
            let t = r.f64()?;
            let q = joints(&mut r, "q")?;
            let qd = joints(&mut r, "qd")?;
            let meas = Measured {
                q: joints(&mut r, "measured q")?,
                dq: joints(&mut r, "measured dq")?,
                tau_ext: joints(&mut r, "measured tau_ext")?,
                tau_applied: joints(&mut r, "tau_applied")?,
                torque_saturated: r.bool()?,
            };
            let word_pos = if r.bool()? {
                let lo = r.u64()?;
                let hi = r.u64()?;
                Some(u128::from(lo) | (u128::from(hi) << 64))
            } else {
                None
            };
            r.finish()?;
            let state = PlantState {
                t,
                q: Joints::from(q),
                qd: Joints::from(qd),
            };
            let mut sim = Sim::new(&params, state).map_err(|e| FmuError::new(format!("FMU state: {e}")))?;
            match (sim.rng.as_mut(), word_pos) {
                (Some(rng), Some(pos)) => rng.set_word_pos(pos),
                (None, None) => {}
                _ => {
                    return Err(FmuError::new(
                        "FMU state: noise generator state does not match the noise parameters",
                    ))
                }
            }
            sim.meas = meas;
            Some(sim)
        } else {
            r.finish()?;
            None
        };
        let invalid = match (&sim, phase) {
            (None, Phase::Initializing) => params.resolve().err().map(|e| e.message().to_string()),
            _ => None,
        };
        *self = PlantFmu {
            params,
            input: PlantInput {
                tau: Joints::from(tau),
                tcp_wrench: f_ext.into(),
                ..PlantInput::default()
            },
            phase,
            start_time,
            sim,
            invalid,
            logger: self.logger.clone(),
        };
        Ok(())
    }
}
