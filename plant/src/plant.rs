//! The simulated robot: `Plant::step(dt, &input)` integrates the rigid-body dynamics (2.9)
//!
//! `M(q) qdd + C(q, qd) qd + g(q) = sat(tau_cmd) + tau_e - B qd + tau_stop(q, qd)`
//!
//! with `tau_e` the joint torques of the external wrenches, `B` viscous friction and
//! `tau_stop` the joint end stops, over `substeps` sub-steps of `dt / substeps`.
//!
//! End stops and friction are integrated *linearly implicitly* (backward Euler in the
//! stop's spring-damper): `(M + h D + h^2 K) qdd = rhs - K pen - (h K + D) qd`, which is stable
//! for any stiffness, so a joint driven into its stop at full torque can neither tunnel nor
//! oscillate into NaN. With RK4 a sub-step that starts in, or would end in, an end stop is
//! taken with this implicit scheme instead; all other sub-steps are plain RK4.

use nalgebra::{Matrix3, SVector, Vector3, Vector6};
use pathsnap_models::{
    add_point_wrench_torques, cholesky, cholesky_solve, dynamics_terms, forward_kinematics, Data, RobotModel,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::config::{Integrator, PlantConfig};
use crate::error::{check_finite, PlantError};

/// Mixed into the noise seed for the joint torque sensors' stream.
const TAU_NOISE_STREAM: u64 = 0x7A05_E45E_0000_0001;

/// Maximum number of extra point wrenches per step (besides the TCP wrench).
pub const MAX_POINT_WRENCHES: usize = 4;

/// The plant's state: what gets snapshotted and logged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct PlantState<const N: usize> {
    /// Simulation time \[s\].
    pub t: f64,
    /// Joint positions \[rad\].
    pub q: SVector<f64, N>,
    /// Joint velocities [rad/s].
    pub qd: SVector<f64, N>,
}

impl<const N: usize> PlantState<N> {
    /// At rest at `q` at time 0.
    pub fn at_rest(q: SVector<f64, N>) -> Self {
        Self {
            t: 0.0,
            q,
            qd: SVector::zeros(),
        }
    }
}

/// Everything a [`Plant`] continues from besides its model and configuration: the state, the
/// output it reports (with its noise), the input of the last step (the external torques of the
/// output are its), and the position of each sensor-noise generator in its stream. Restoring a
/// snapshot into a plant of the same model and configuration
/// ([`Plant::restore`]) continues bit for bit as the plant it was taken from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct PlantSnapshot<const N: usize> {
    /// The true state.
    pub state: PlantState<N>,
    /// The output of the last step (or of construction).
    pub output: PlantOutput<N>,
    /// The input of the last step.
    pub last_input: PlantInput<N>,
    /// Word positions of the noise streams: q/qd/tau_ext, and the joint torque sensors'.
    pub noise_words: [u128; 2],
}

/// A wrench acting on a point of a link.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointWrench {
    /// 0-based link index (the wrench acts on joints `0..=link`).
    pub link: usize,
    /// Point of application in the link's joint frame \[m\].
    pub point_in_link: Vector3<f64>,
    /// `[force; torque about the point]` in the base frame [N; Nm].
    pub wrench_in_world: Vector6<f64>,
}

/// What acts on the plant during one step (held constant over the step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct PlantInput<const N: usize> {
    /// Commanded joint torques \[Nm\] (saturated at the limits if configured).
    pub tau: SVector<f64, N>,
    /// External wrench at the TCP, `[force; torque]` in the base frame [N; Nm].
    pub tcp_wrench: Vector6<f64>,
    /// Optional further wrenches on other points of the robot.
    pub point_wrenches: [Option<PointWrench>; MAX_POINT_WRENCHES],
}

impl<const N: usize> Default for PlantInput<N> {
    fn default() -> Self {
        Self {
            tau: SVector::zeros(),
            tcp_wrench: Vector6::zeros(),
            point_wrenches: [None; MAX_POINT_WRENCHES],
        }
    }
}

impl<const N: usize> PlantInput<N> {
    /// Commanded torques only.
    pub fn torque(tau: SVector<f64, N>) -> Self {
        Self { tau, ..Self::default() }
    }

    fn validate(&self) -> Result<(), PlantError> {
        check_finite("input.tau", self.tau.as_slice())?;
        check_finite("input.tcp_wrench", self.tcp_wrench.as_slice())?;
        for (k, w) in self.point_wrenches.iter().enumerate() {
            if let Some(w) = w {
                if w.link >= N {
                    return Err(PlantError::invalid(
                        format!("input.point_wrenches[{k}].link"),
                        w.link,
                        format!("0 ..= {}", N - 1),
                    ));
                }
                // Names are formatted only on failure: the hot path must not allocate.
                let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
                if !finite(w.point_in_link.as_slice()) {
                    check_finite(
                        &format!("input.point_wrenches[{k}].point_in_link"),
                        w.point_in_link.as_slice(),
                    )?;
                }
                if !finite(w.wrench_in_world.as_slice()) {
                    check_finite(
                        &format!("input.point_wrenches[{k}].wrench_in_world"),
                        w.wrench_in_world.as_slice(),
                    )?;
                }
            }
        }
        Ok(())
    }
}

/// What the plant reports after a step. Joint signals carry the configured sensor noise; the
/// TCP pose and twist are computed from the true state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct PlantOutput<const N: usize> {
    /// Simulation time at the end of the step \[s\].
    pub t: f64,
    /// Measured joint positions \[rad\].
    pub q: SVector<f64, N>,
    /// Measured joint velocities [rad/s].
    pub qd: SVector<f64, N>,
    /// Measured joint torques caused by the external wrenches \[Nm\] (what joint torque sensors
    /// report after model-based compensation): `J^T w_tcp + sum J_p^T w_p` plus noise.
    pub tau_ext: SVector<f64, N>,
    /// The same without noise.
    pub tau_ext_true: SVector<f64, N>,
    /// Joint torque sensors \[Nm\]: the torque each joint transmits to its link, the motor
    /// torque less viscous friction (`tau_applied - B qd`), plus `sensor_noise.tau_std` noise.
    /// At rest it is `g(q) - tau_e` of the true robot, what load-data identification measures.
    pub tau_measured: SVector<f64, N>,
    /// Motor torques of the last integration stage of the last step (command, plus gravity
    /// with internal compensation, after saturation) \[Nm\].
    pub tau_applied: SVector<f64, N>,
    /// TCP position in the base frame \[m\].
    pub tcp_pos: Vector3<f64>,
    /// TCP orientation in the base frame.
    pub tcp_rot: Matrix3<f64>,
    /// TCP twist `[v; w]` in the base frame.
    pub tcp_twist: Vector6<f64>,
    /// Some joint was at its torque limit during the last step.
    pub torque_saturated: bool,
    /// Some joint is beyond its position limit (in its end stop).
    pub in_end_stop: bool,
}

/// The simulated iiwa (or any `N`-joint serial robot).
#[derive(Debug, Clone)]
pub struct Plant<const N: usize> {
    model: RobotModel<N>,
    data: Data<N>,
    config: PlantConfig<N>,
    state: PlantState<N>,
    output: PlantOutput<N>,
    last_input: PlantInput<N>,
    rng: ChaCha8Rng,
    /// The joint torque sensors' noise stream.
    rng_tau: ChaCha8Rng,
    /// Some stage of the current step saturated a motor torque.
    saturated: bool,
}

impl<const N: usize> Plant<N> {
    /// A plant with its own copy of `model` (so it can differ from the controller's), a
    /// validated configuration and an initial state. The configuration's tool errors
    /// (`tool_mass_error`, `tool_cog_error`) are applied to `model`'s tool.
    pub fn new(model: RobotModel<N>, config: PlantConfig<N>, initial: PlantState<N>) -> Result<Self, PlantError> {
        config.validate()?;
        Self::validate_state(&initial)?;
        let model = config.apply_payload_error(model)?;
        let data = Data::new(&model);
        let rng = ChaCha8Rng::seed_from_u64(config.sensor_noise.seed);
        let rng_tau = ChaCha8Rng::seed_from_u64(config.sensor_noise.seed ^ TAU_NOISE_STREAM);
        let mut plant = Self {
            output: blank_output(),
            last_input: PlantInput::default(),
            model,
            data,
            config,
            state: initial,
            rng,
            rng_tau,
            saturated: false,
        };
        plant.update_output(SVector::zeros(), false);
        Ok(plant)
    }

    fn validate_state(s: &PlantState<N>) -> Result<(), PlantError> {
        check_finite("state.t", &[s.t])?;
        check_finite("state.q", s.q.as_slice())?;
        check_finite("state.qd", s.qd.as_slice())
    }

    /// The robot model the plant integrates.
    pub fn model(&self) -> &RobotModel<N> {
        &self.model
    }
    /// Its configuration.
    pub fn config(&self) -> &PlantConfig<N> {
        &self.config
    }
    /// The true state (no noise).
    pub fn state(&self) -> &PlantState<N> {
        &self.state
    }
    /// The output of the last step (with noise).
    pub fn output(&self) -> &PlantOutput<N> {
        &self.output
    }

    /// Replaces the state (e.g. restoring a snapshot); the output is recomputed without noise
    /// and the noise generator keeps its stream.
    pub fn set_state(&mut self, state: PlantState<N>) -> Result<(), PlantError> {
        Self::validate_state(&state)?;
        self.state = state;
        self.last_input = PlantInput::default();
        self.update_output(SVector::zeros(), false);
        Ok(())
    }

    /// The state, output, last input and noise generators' positions (see [`PlantSnapshot`]).
    pub fn snapshot(&self) -> PlantSnapshot<N> {
        PlantSnapshot {
            state: self.state,
            output: self.output,
            last_input: self.last_input,
            noise_words: [self.rng.get_word_pos(), self.rng_tau.get_word_pos()],
        }
    }

    /// Continues from `snapshot` (taken from a plant of the same model and configuration): the
    /// next step equals the next step of the plant it was taken from. A non-finite state is an
    /// error and changes nothing.
    pub fn restore(&mut self, snapshot: &PlantSnapshot<N>) -> Result<(), PlantError> {
        Self::validate_state(&snapshot.state)?;
        snapshot.last_input.validate()?;
        self.state = snapshot.state;
        self.output = snapshot.output;
        self.last_input = snapshot.last_input;
        self.rng.set_word_pos(snapshot.noise_words[0]);
        self.rng_tau.set_word_pos(snapshot.noise_words[1]);
        forward_kinematics(&self.model, &mut self.data, &self.state.q);
        Ok(())
    }

    /// Advances the plant by `dt` seconds with `input` held constant. A non-finite input, a
    /// non-positive `dt` or a diverging integration returns an error and leaves the state
    /// unchanged.
    pub fn step(&mut self, dt: f64, input: &PlantInput<N>) -> Result<&PlantOutput<N>, PlantError> {
        if dt.is_nan() || dt <= 0.0 || dt.is_infinite() {
            return Err(PlantError::invalid("dt", format!("{dt} s"), "a finite time step > 0 s"));
        }
        input.validate()?;
        let tau = input.tau;
        self.saturated = false;
        let h = dt / f64::from(self.config.substeps);
        let (mut q, mut qd) = (self.state.q, self.state.qd);
        for _ in 0..self.config.substeps {
            let (qn, qdn) = match self.config.integrator {
                Integrator::SemiImplicitEuler => self.implicit_euler_substep(&q, &qd, &tau, input, h)?,
                Integrator::Rk4 => {
                    if self.stops_engaged(&q, &qd, h) {
                        self.implicit_euler_substep(&q, &qd, &tau, input, h)?
                    } else {
                        let (qn, qdn) = self.rk4_substep(&q, &qd, &tau, input, h)?;
                        if self.config.end_stops.enabled && self.beyond_limits(&qn) {
                            self.implicit_euler_substep(&q, &qd, &tau, input, h)?
                        } else {
                            (qn, qdn)
                        }
                    }
                }
            };
            q = qn;
            qd = qdn;
        }
        if !(q.iter().all(|x| x.is_finite()) && qd.iter().all(|x| x.is_finite())) {
            return Err(PlantError::Diverged {
                t: self.state.t,
                reason: "non-finite joint state".into(),
            });
        }
        self.state = PlantState {
            t: self.state.t + dt,
            q,
            qd,
        };
        self.last_input = *input;
        let tau_applied = self.motor_torque_at_current(&tau);
        self.update_output(tau_applied, self.saturated);
        Ok(&self.output)
    }

    /// Total mechanical energy `(kinetic, potential)` \[J\] of the true state.
    pub fn energy(&mut self) -> (f64, f64) {
        let (q, qd) = (self.state.q, self.state.qd);
        let ke = pathsnap_models::kinetic_energy(&self.model, &mut self.data, &q, &qd);
        let pe = pathsnap_models::potential_energy(&self.model, &mut self.data, &q);
        (ke, pe)
    }

    /// The motor torque at the current dynamics terms in `self.data`: the command, plus gravity
    /// if the robot compensates it internally, saturated at the limits if configured.
    fn motor_torque_at_current(&mut self, tau_cmd: &SVector<f64, N>) -> SVector<f64, N> {
        let mut tau = *tau_cmd;
        if self.config.internal_gravity_compensation {
            tau += self.data.gravity;
        }
        if self.config.torque_saturation {
            let max = self.model.tau_max();
            for i in 0..N {
                if tau[i].abs() > max[i] {
                    tau[i] = tau[i].clamp(-max[i], max[i]);
                    self.saturated = true;
                }
            }
        }
        tau
    }

    /// Torques of the external wrenches at the current kinematics in `self.data`.
    fn external_torques(&self, input: &PlantInput<N>) -> SVector<f64, N> {
        let d = &self.data;
        let mut tau = SVector::zeros();
        add_point_wrench_torques(d, N - 1, &d.tcp_pos, &input.tcp_wrench, &mut tau);
        for w in input.point_wrenches.iter().flatten() {
            let p = d.link_pos[w.link] + d.link_rot[w.link] * w.point_in_link;
            add_point_wrench_torques(d, w.link, &p, &w.wrench_in_world, &mut tau);
        }
        tau
    }

    fn beyond_limits(&self, q: &SVector<f64, N>) -> bool {
        (0..N).any(|i| q[i] > self.model.q_max()[i] || q[i] < self.model.q_min()[i])
    }

    /// A joint is in its stop or would reach it within this sub-step at its current velocity.
    fn stops_engaged(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>, h: f64) -> bool {
        self.config.end_stops.enabled && (self.beyond_limits(q) || self.beyond_limits(&(q + h * qd)))
    }

    /// `qdd` of the free dynamics (explicit friction), for RK4.
    fn acceleration(
        &mut self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        input: &PlantInput<N>,
    ) -> Result<SVector<f64, N>, PlantError> {
        dynamics_terms(&self.model, &mut self.data, q, qd);
        let motor = self.motor_torque_at_current(tau);
        let mut rhs =
            motor + self.external_torques(input) - self.data.bias - self.config.viscous_friction.component_mul(qd);
        let mut l = self.data.mass_matrix;
        cholesky(&self.data.mass_matrix, &mut l).map_err(|e| PlantError::Diverged {
            t: self.state.t,
            reason: e.to_string(),
        })?;
        cholesky_solve(&l, &mut rhs);
        Ok(rhs)
    }

    fn rk4_substep(
        &mut self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        input: &PlantInput<N>,
        h: f64,
    ) -> Result<(SVector<f64, N>, SVector<f64, N>), PlantError> {
        let a1 = self.acceleration(q, qd, tau, input)?;
        let (q2, qd2) = (q + 0.5 * h * qd, qd + 0.5 * h * a1);
        let a2 = self.acceleration(&q2, &qd2, tau, input)?;
        let (q3, qd3) = (q + 0.5 * h * qd2, qd + 0.5 * h * a2);
        let a3 = self.acceleration(&q3, &qd3, tau, input)?;
        let (q4, qd4) = (q + h * qd3, qd + h * a3);
        let a4 = self.acceleration(&q4, &qd4, tau, input)?;
        let qn = q + (h / 6.0) * (qd + 2.0 * qd2 + 2.0 * qd3 + qd4);
        let qdn = qd + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        Ok((qn, qdn))
    }

    /// Semi-implicit Euler with the end stops and friction implicit:
    /// `(M + h D + h^2 K) qdd = tau + tau_e - bias - K pen - (h K + D) qd`, then
    /// `qd += h qdd; q += h qd`.
    fn implicit_euler_substep(
        &mut self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        input: &PlantInput<N>,
        h: f64,
    ) -> Result<(SVector<f64, N>, SVector<f64, N>), PlantError> {
        dynamics_terms(&self.model, &mut self.data, q, qd);
        let motor = self.motor_torque_at_current(tau);
        let mut rhs = motor + self.external_torques(input) - self.data.bias;
        let mut lhs = self.data.mass_matrix;
        let stops = self.config.end_stops;
        for i in 0..N {
            let b = self.config.viscous_friction[i];
            let (mut k, mut d, mut pen) = (0.0, b, 0.0);
            if stops.enabled {
                let (lo, hi) = (self.model.q_min()[i], self.model.q_max()[i]);
                // Penetration now, or reached within this sub-step at the current velocity.
                let next = q[i] + h * qd[i];
                if q[i] > hi || next > hi {
                    pen = q[i] - hi;
                } else if q[i] < lo || next < lo {
                    pen = q[i] - lo;
                }
                if q[i] > hi || q[i] < lo || next > hi || next < lo {
                    k = stops.stiffness;
                    // Damp only motion further into the stop (no sticking on the way out).
                    if qd[i] * pen.signum() > 0.0 || pen == 0.0 {
                        d += stops.damping;
                    }
                }
            }
            lhs[(i, i)] += h * d + h * h * k;
            rhs[i] -= k * pen + (h * k + d) * qd[i];
        }
        let mut l = lhs;
        cholesky(&lhs, &mut l).map_err(|e| PlantError::Diverged {
            t: self.state.t,
            reason: e.to_string(),
        })?;
        cholesky_solve(&l, &mut rhs);
        let qdn = qd + h * rhs;
        let qn = q + h * qdn;
        Ok((qn, qdn))
    }

    fn update_output(&mut self, tau_applied: SVector<f64, N>, saturated: bool) {
        let (q, qd) = (self.state.q, self.state.qd);
        forward_kinematics(&self.model, &mut self.data, &q);
        let tau_ext = self.external_torques(&self.last_input);
        let mut twist = Vector6::zeros();
        for i in 0..N {
            twist += self.data.joint_motion[i] * qd[i];
        }
        let in_end_stop = self.beyond_limits(&q);
        let o = &mut self.output;
        o.t = self.state.t;
        o.q = q;
        o.qd = qd;
        o.tau_ext_true = tau_ext;
        o.tau_ext = tau_ext;
        o.tau_applied = tau_applied;
        o.tau_measured = tau_applied - self.config.viscous_friction.component_mul(&qd);
        o.tcp_pos = self.data.tcp_pos;
        o.tcp_rot = self.data.tcp_rot;
        o.tcp_twist = pathsnap_models::spatial::twist_at_point(&twist, &self.data.tcp_pos);
        o.torque_saturated = saturated;
        o.in_end_stop = in_end_stop;
        let noise = self.config.sensor_noise;
        if !noise.is_off() {
            for i in 0..N {
                let (a, b, c): (f64, f64, f64) = (
                    StandardNormal.sample(&mut self.rng),
                    StandardNormal.sample(&mut self.rng),
                    StandardNormal.sample(&mut self.rng),
                );
                self.output.q[i] += noise.q_std * a;
                self.output.qd[i] += noise.qd_std * b;
                self.output.tau_ext[i] += noise.tau_ext_std * c;
            }
        }
        if noise.tau_std > 0.0 {
            for i in 0..N {
                let a: f64 = StandardNormal.sample(&mut self.rng_tau);
                self.output.tau_measured[i] += noise.tau_std * a;
            }
        }
    }
}

fn blank_output<const N: usize>() -> PlantOutput<N> {
    PlantOutput {
        t: 0.0,
        q: SVector::zeros(),
        qd: SVector::zeros(),
        tau_ext: SVector::zeros(),
        tau_ext_true: SVector::zeros(),
        tau_applied: SVector::zeros(),
        tau_measured: SVector::zeros(),
        tcp_pos: Vector3::zeros(),
        tcp_rot: Matrix3::identity(),
        tcp_twist: Vector6::zeros(),
        torque_saturated: false,
        in_end_stop: false,
    }
}
