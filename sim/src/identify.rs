//! Load-data and gravity identification in the cell: the robot is driven through a set of
//! static poses (chosen for conditioning, clear of the panels), the joint torque sensors are
//! averaged at rest in each, and least squares give the tool's mass and centre of mass and the
//! base gravity parameters (see [`pathsnap_models::identify`]), which are then installed in the
//! controller.
//!
//! During the drive the controller keeps running (in gravity compensation, so its state stays
//! current), but the plant gets the torque of a joint-space hold: computed torque on the
//! controller's model, `tau = g + C qd + M (qdd_r + w^2 (q_r - q) + 2 w (qd_r - qd))`, along a
//! minimum-jerk trajectory between poses (peak joint speed 0.5 rad/s). At the end the robot is
//! back at the start pose at rest and the torque is blended back to the controller's over
//! 0.5 s.

use nalgebra::{SVector, Vector3};
use pathsnap_control::Mode;
use pathsnap_models::{
    fit_base_parameters, fit_load_data, select_poses, BaseParameters, Data, RobotModel, StaticSample, Tool,
    UniformStream,
};
use pathsnap_plant::Panel;
use serde::{Deserialize, Serialize};

use crate::error::SimError;

type V7 = SVector<f64, 7>;

/// How the identification runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IdentifyOptions {
    /// Number of measurement poses, 3 ..= 40.
    pub poses: usize,
    /// Time to settle at a pose before measuring [s], 0.2 ..= 10.
    pub settle_time: f64,
    /// Time over which the torques are averaged [s], 0.05 ..= 10.
    pub average_time: f64,
    /// Shortest move between poses [s], 0.5 ..= 20 (longer moves keep 0.5 rad/s peak speed).
    pub move_time: f64,
    /// Pole of the joint-space hold's PID, `(s + omega)^3` [rad/s], 5 ..= 40.
    pub omega: f64,
    /// Smallest distance of the robot and drill to a panel, and of the links to the floor, at
    /// and between the poses [m], 0.02 ..= 0.5.
    pub clearance: f64,
    /// Install the identified load data (tool mass and centre of mass) in the controller.
    pub install_load: bool,
    /// Install the identified base gravity parameters in the controller (its g(q)).
    pub install_gravity: bool,
    /// Seeds the candidate poses.
    pub seed: u64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            poses: 12,
            settle_time: 1.5,
            average_time: 1.0,
            move_time: 2.5,
            omega: 15.0,
            clearance: 0.12,
            install_load: true,
            install_gravity: true,
            seed: 1,
        }
    }
}

impl IdentifyOptions {
    pub fn validate(&self) -> Result<(), SimError> {
        if !(3..=40).contains(&self.poses) {
            return Err(SimError::invalid("identify.poses", self.poses, "3 ..= 40"));
        }
        for (name, v, lo, hi, unit) in [
            ("identify.settle_time", self.settle_time, 0.2, 10.0, "s"),
            ("identify.average_time", self.average_time, 0.05, 10.0, "s"),
            ("identify.move_time", self.move_time, 0.5, 20.0, "s"),
            ("identify.omega", self.omega, 5.0, 40.0, "rad/s"),
            ("identify.clearance", self.clearance, 0.02, 0.5, "m"),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(SimError::invalid(
                    name,
                    format!("{v} {unit}"),
                    format!("{lo} ..= {hi} {unit}"),
                ));
            }
        }
        Ok(())
    }
}

/// What the identification found (and what it installed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifyReport {
    /// Tool mass [kg] and its standard deviation.
    pub mass: f64,
    pub mass_std: f64,
    /// Tool centre of mass in the flange frame [m] and its standard deviations.
    pub cog: [f64; 3],
    pub cog_std: [f64; 3],
    /// Base gravity parameters (names in `base_names`) [kg m], their standard deviations.
    pub base_params: Vec<f64>,
    pub base_std: Vec<f64>,
    pub base_names: Vec<String>,
    /// RMS residual of the base-parameter fit [Nm].
    pub residual_nm: f64,
    /// RMS residual of the load-data fit (includes the arm model's error) [Nm].
    pub load_residual_nm: f64,
    /// Condition number of the base regressor of the poses.
    pub condition: f64,
    /// Condition number of the load-data regressor.
    pub load_condition: f64,
    /// The poses [rad].
    pub poses: Vec<[f64; 7]>,
    /// Largest joint speed while measuring [rad/s] (how still "at rest" was).
    pub max_speed_measuring: f64,
    /// Simulated time the identification took [s].
    pub duration: f64,
    pub installed_load: bool,
    pub installed_gravity: bool,
}

/// The identified model in a form that can be stored and installed in another controller of
/// the same robot: the tool's load data and the base gravity parameters (by name, so a
/// controller with other kinematics refuses them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiedModel {
    /// `"pathsnap-identified-model/1"`.
    pub format: String,
    /// Tool mass [kg].
    pub tool_mass: f64,
    /// Tool centre of mass in the flange frame [m].
    pub tool_cog: [f64; 3],
    /// The base gravity parameters' names and values [kg m].
    pub base_names: Vec<String>,
    pub base_params: Vec<f64>,
}

/// The `format` of an [`IdentifiedModel`].
pub const IDENTIFIED_MODEL_FORMAT: &str = "pathsnap-identified-model/1";

impl IdentifiedModel {
    /// Installs the load data (the controller's tool with this mass and centre of mass, its
    /// rotational inertia scaled with the mass) and, if `gravity`, the base gravity parameters
    /// in `ctrl`. Checks the format, the numbers and that the names are the base set of the
    /// controller's model.
    pub fn install(
        &self,
        ctrl: &mut pathsnap_control::Controller<7>,
        load: bool,
        gravity: bool,
    ) -> Result<(), SimError> {
        if self.format != IDENTIFIED_MODEL_FORMAT {
            return Err(SimError::invalid(
                "identified model format",
                format!("{:?}", self.format),
                format!("{IDENTIFIED_MODEL_FORMAT:?}"),
            ));
        }
        let model = ctrl.model().clone();
        let base = BaseParameters::of_model(&model);
        if self.base_names != base.names() || self.base_params.len() != base.len() {
            return Err(SimError::invalid(
                "identified model base_names",
                format!("{} names, {} values", self.base_names.len(), self.base_params.len()),
                format!(
                    "the base parameters of the controller's model: {}",
                    base.names().join(", ")
                ),
            ));
        }
        crate::error::check_finite("identified model base_params", &self.base_params)?;
        if load {
            let mut tool: Tool = model.tool().clone();
            let cog = Vector3::from(self.tool_cog);
            let inertia = match tool.inertia {
                Some(b) => pathsnap_models::RigidBodyInertia::new(
                    "identified model tool",
                    self.tool_mass,
                    cog,
                    b.inertia_com * (self.tool_mass / b.mass),
                )?,
                None => pathsnap_models::RigidBodyInertia::solid_box(
                    "identified model tool",
                    self.tool_mass,
                    cog,
                    Vector3::from(pathsnap_models::iiwa14::DRILL_BOX_EDGES),
                )?,
            };
            tool.inertia = Some(inertia);
            ctrl.set_model(model.with_tool(tool)?)?;
        }
        if gravity {
            let eq = base.equivalent(&self.base_params).ok_or_else(|| {
                SimError::invalid("identified model base_params", "length", "one value per base parameter")
            })?;
            ctrl.set_gravity_parameters(Some(eq))?;
        }
        Ok(())
    }
}

impl IdentifyReport {
    /// What was identified, to store and install elsewhere.
    pub fn model(&self) -> IdentifiedModel {
        IdentifiedModel {
            format: IDENTIFIED_MODEL_FORMAT.into(),
            tool_mass: self.mass,
            tool_cog: self.cog,
            base_names: self.base_names.clone(),
            base_params: self.base_params.clone(),
        }
    }
}

/// Points of the robot and drill to keep clear, with their radii: along every link (joint
/// origin to the next), the flange, the TCP and the corners of the drill's box.
fn clearance_of(model: &RobotModel<7>, data: &mut Data<7>, q: &V7, panels: &[Panel]) -> f64 {
    pathsnap_models::forward_kinematics(model, data, q);
    let mut best = f64::INFINITY;
    let mut check = |p: &Vector3<f64>, radius: f64, floor: bool| {
        for panel in panels {
            best = best.min(distance_to_panel(panel, p) - radius);
        }
        if floor {
            best = best.min(p.z - radius);
        }
    };
    const LINK_RADIUS: f64 = 0.07;
    for i in 1..7 {
        let (a, b) = (data.link_pos[i - 1], data.link_pos[i]);
        for k in 0..=4 {
            let p = a + (b - a) * (f64::from(k) / 4.0);
            check(&p, LINK_RADIUS, i >= 3);
        }
    }
    let (fp, fr) = (data.flange_pos, data.flange_rot);
    check(&fp, LINK_RADIUS, true);
    for k in 0..=4 {
        let p = data.link_pos[6] + (fp - data.link_pos[6]) * (f64::from(k) / 4.0);
        check(&p, LINK_RADIUS, true);
    }
    let tcp = data.tcp_pos;
    check(&tcp, 0.0, true);
    if model.tool().inertia.is_some() {
        // The drill's outline in the flange frame: from the flange to the tip along z, the
        // handle along +x (where its centre of mass lies), 8 cm wide.
        for x in [-0.04, 0.16] {
            for y in [-0.04, 0.04] {
                for z in [0.0, 0.065, 0.12] {
                    check(&(fp + fr * Vector3::new(x, y, z)), 0.0, true);
                }
            }
        }
    }
    best
}

/// Distance of a point to a panel's box [m] (0 inside).
fn distance_to_panel(panel: &Panel, p: &Vector3<f64>) -> f64 {
    let (a, b, s) = panel.local(p);
    let da = (a.abs() - 0.5 * panel.width).max(0.0);
    let db = (b.abs() - 0.5 * panel.height).max(0.0);
    let ds = (-s).max(s - panel.thickness).max(0.0);
    (da * da + db * db + ds * ds).sqrt()
}

/// Smallest clearance along the straight joint-space move `a -> b`: 21 samples, or `fine`,
/// one per 0.005 rad of the largest joint's travel (about 7 mm at the TCP at full reach,
/// finer than a panel's thickness).
fn move_clearance(model: &RobotModel<7>, data: &mut Data<7>, a: &V7, b: &V7, panels: &[Panel], fine: bool) -> f64 {
    let n = if fine {
        ((b - a).amax() / 0.005).ceil().max(20.0) as u32
    } else {
        20
    };
    (0..=n)
        .map(|k| {
            let s = f64::from(k) / f64::from(n);
            clearance_of(model, data, &(a + (b - a) * s), panels)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A move is safe if it stays `bound` from everything: the clearance between measurement
/// poses, and leaving or entering the start pose (closer than that before a hole) no closer
/// than the start pose is.
fn move_is_safe(
    model: &RobotModel<7>,
    data: &mut Data<7>,
    a: &V7,
    b: &V7,
    panels: &[Panel],
    bound: f64,
    fine: bool,
) -> bool {
    move_clearance(model, data, a, b, panels, fine) >= bound
}

/// The pose with the TCP `back` metres back along its own axis (out of a hole or away from a
/// panel it points at), `up` metres higher and `inward` metres closer to the base's axis
/// (horizontally), orientation kept: damped least squares in 200
/// small steps along the straight line, so the straight joint move from `start` stays close to
/// it.
pub fn retreat_pose(model: &RobotModel<7>, start: &V7, back: f64, up: f64, inward: f64) -> V7 {
    let mut data = Data::new(model);
    pathsnap_models::forward_kinematics(model, &mut data, start);
    let (p0, r0) = (data.tcp_pos, data.tcp_rot);
    let axis = r0.column(2).into_owned();
    let radial = Vector3::new(p0.x, p0.y, 0.0)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::x);
    let d = -axis * back + Vector3::z() * up - radial * inward;
    let mut q = *start;
    const STEPS: u32 = 200;
    for k in 1..=STEPS {
        let target = p0 + d * (f64::from(k) / f64::from(STEPS));
        for _ in 0..3 {
            let j = *pathsnap_models::tcp_jacobian(model, &mut data, &q);
            let (p, r) = (data.tcp_pos, data.tcp_rot);
            let mut e_o = Vector3::zeros();
            for i in 0..3 {
                e_o += r.column(i).cross(&r0.column(i));
            }
            let e = nalgebra::Vector6::new(
                target.x - p.x,
                target.y - p.y,
                target.z - p.z,
                0.5 * e_o.x,
                0.5 * e_o.y,
                0.5 * e_o.z,
            );
            let jjt = j * j.transpose() + nalgebra::Matrix6::identity() * 1e-4;
            if let Some(x) = jjt.cholesky() {
                q += j.transpose() * x.solve(&e);
            }
        }
    }
    let (lo, hi) = (model.q_min(), model.q_max());
    V7::from_fn(|i, _| q[i].clamp(lo[i] + 0.05, hi[i] - 0.05))
}

/// Largest joint travel of one move [rad].
const MAX_MOVE: f64 = 2.5;

/// Measurement poses from `start`: candidates uniform within the inner 70 % of the joint
/// ranges that stay `clearance` from the panels and the floor, picked greedily for the
/// information of the base gravity parameters and the load data, each reachable from the one
/// before by a safe straight joint move, and the way back.
pub fn identification_poses(
    model: &RobotModel<7>,
    panels: &[Panel],
    start: &V7,
    opts: &IdentifyOptions,
) -> Result<Route, SimError> {
    let base = BaseParameters::of_model(model);
    let mut data = Data::new(model);
    let mut stream = UniformStream::new(opts.seed);
    let (lo, hi) = (model.q_min(), model.q_max());
    let mut candidates = Vec::new();
    for _ in 0..4000 {
        let q = V7::from_fn(|i, _| {
            let mid = 0.5 * (lo[i] + hi[i]);
            mid + 0.7 * (stream.next_f64() - 0.5) * (hi[i] - lo[i])
        });
        if clearance_of(model, &mut data, &q, panels) >= opts.clearance {
            candidates.push(q);
        }
        if candidates.len() >= 400 {
            break;
        }
    }
    // First away from the panel the drill may be in front of: back along the drill axis and
    // up or down, to the first such pose that is `clearance` clear (the first measurement
    // pose), by a move no closer to anything than the start pose is.
    let start_bound = opts.clearance.min(clearance_of(model, &mut data, start, panels) - 1e-3);
    let via = [
        (0.2, 0.15, 0.0),
        (0.2, 0.0, 0.0),
        (0.3, 0.3, 0.0),
        (0.15, 0.1, 0.25),
        (0.1, 0.2, 0.3),
        (0.2, 0.0, 0.3),
        (0.1, 0.0, 0.35),
    ]
    .into_iter()
    .map(|(back, up, inward)| retreat_pose(model, start, back, up, inward))
        .find(|v| {
            clearance_of(model, &mut data, v, panels) >= opts.clearance
                && move_is_safe(model, &mut data, start, v, panels, start_bound, true)
        })
        .ok_or_else(|| {
            SimError::invalid(
                "identify",
                "the start pose",
                format!(
                    "a pose from which the drill can back off along its axis to a pose {} m clear of the panels without coming closer to one",
                    opts.clearance
                ),
            )
        })?;
    let mut chosen: Vec<V7> = vec![via];
    let mut prev = via;
    while chosen.len() < opts.poses {
        // Candidates reachable from the previous pose, at most MAX_MOVE per joint away.
        let mut reachable: Vec<V7> = candidates
            .iter()
            .filter(|c| !chosen.contains(c))
            .filter(|c| (*c - prev).amax() <= MAX_MOVE)
            .filter(|c| move_is_safe(model, &mut data, &prev, c, panels, opts.clearance, false))
            .copied()
            .collect();
        // The best one whose move also passes the fine check.
        let next = loop {
            let pick = select_poses(model, &base, &chosen, &reachable, 1);
            let Some(&i) = pick.first() else {
                break None;
            };
            if move_is_safe(model, &mut data, &prev, &reachable[i], panels, opts.clearance, true) {
                break Some(reachable[i]);
            }
            reachable.swap_remove(i);
        };
        let Some(next) = next else {
            break;
        };
        chosen.push(next);
        prev = next;
    }
    // The way back: retrace the poses, skipping ahead to the earliest one a safe move reaches
    // (the reverse of every move out is safe), then to the start.
    let mut back = Vec::new();
    let mut cur = chosen.len() - 1;
    while cur > 0 {
        let next = (0..cur)
            .find(|&k| {
                (chosen[cur] - chosen[k]).amax() <= MAX_MOVE
                    && move_is_safe(model, &mut data, &chosen[cur], &chosen[k], panels, opts.clearance, true)
            })
            .unwrap_or(cur - 1);
        back.push(chosen[next]);
        cur = next;
    }
    if !move_is_safe(model, &mut data, &via, start, panels, start_bound, true) {
        return Err(SimError::invalid(
            "identify",
            "the way back",
            "a safe move back to the start pose",
        ));
    }
    back.push(*start);
    if chosen.len() < 3 {
        return Err(SimError::invalid(
            "identify.poses",
            format!("{} safe poses found", chosen.len()),
            format!(
                "at least 3 poses {} m clear of the panels and the floor, reachable from the start pose",
                opts.clearance
            ),
        ));
    }
    Ok(Route { poses: chosen, back })
}

/// The identification's way through the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// The measurement poses in the order visited.
    pub poses: Vec<V7>,
    /// The way back after the last pose, ending at the start pose.
    pub back: Vec<V7>,
}

/// Minimum-jerk joint trajectory `a -> b` over `t_move`: position, velocity, acceleration.
fn min_jerk(a: &V7, b: &V7, t_move: f64, t: f64) -> (V7, V7, V7) {
    let s = (t / t_move).clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    let p = 10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2;
    let v = (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / t_move;
    let acc = (60.0 * s - 180.0 * s2 + 120.0 * s3) / (t_move * t_move);
    let d = b - a;
    if t >= t_move {
        return (*b, V7::zeros(), V7::zeros());
    }
    (a + d * p, d * v, d * acc)
}

/// Duration of a move: at least `move_time`, and long enough for 0.5 rad/s peak joint speed
/// (a minimum-jerk move peaks at 1.875 times its mean speed).
fn move_duration(a: &V7, b: &V7, move_time: f64) -> f64 {
    move_time.max(1.875 * (b - a).amax() / 0.5)
}

/// The joint-space hold's target over time.
#[derive(Debug, Clone)]
pub(crate) struct JointHold {
    from: V7,
    to: V7,
    t0: f64,
    duration: f64,
}

/// The identification's torque: the joint-space hold and the hand-back blend.
#[derive(Debug, Clone)]
pub(crate) struct Override {
    pub hold: JointHold,
    /// Pole of the hold's PID, `(s + w)^3` per unit inertia [rad/s].
    pub omega: f64,
    /// The integral term [rad/s^2]; `None` until the first step, which sets it so that the
    /// hold takes over the torque of the step before (bumpless), and again after installing
    /// a model.
    pub integral: Option<V7>,
    /// `Some(t_start)` while blending back to the controller.
    pub blend_from: Option<f64>,
}

fn smoothstep(x: f64) -> f64 {
    let s = x.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Duration of the hand-back blend [s].
pub(crate) const BLEND_TIME: f64 = 0.5;

impl Override {
    /// The torque to apply at time `t` (step `dt`) on the controller's model data (M, C, g at
    /// the measured state), given the controller's `tau_ctrl` and the torque of the last step.
    /// Computed torque with PID on the joint error: the integral removes the sag a wrong
    /// gravity model would leave.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn torque(
        &mut self,
        t: f64,
        dt: f64,
        q: &V7,
        qd: &V7,
        data: &Data<7>,
        tau_ctrl: &V7,
        tau_last: Option<&V7>,
    ) -> V7 {
        let h = &self.hold;
        let (qr, qdr, qddr) = min_jerk(&h.from, &h.to, h.duration, t - h.t0);
        let w = self.omega;
        let e = qr - q;
        let a = qddr + e * (3.0 * w * w) + (qdr - qd) * (3.0 * w);
        let base = data.gravity + data.coriolis * qd + data.mass_matrix * a;
        let z = match (self.integral, tau_last) {
            (Some(z), _) => z,
            (None, Some(last)) => data
                .mass_matrix
                .cholesky()
                .map_or(V7::zeros(), |c| c.solve(&(last - base))),
            (None, None) => V7::zeros(),
        };
        let hold = base + data.mass_matrix * z;
        self.integral = Some(z + e * (w * w * w * dt));
        match self.blend_from {
            None => hold,
            Some(t0) => {
                let s = smoothstep((t - t0) / BLEND_TIME);
                hold * (1.0 - s) + tau_ctrl * s
            }
        }
    }
}

impl crate::Cell {
    /// Nothing may touch the robot while it identifies: neither a panel nor the operator.
    fn check_no_contact(&self) -> Result<(), SimError> {
        let drill = self.drill_output().wrench.fixed_rows::<3>(0).norm();
        let hand = self.operator_wrench().total.fixed_rows::<3>(0).norm();
        if drill > 0.0 || hand > 0.0 {
            return Err(SimError::invalid(
                "identify",
                format!(
                    "a force on the robot at t = {:.3} s (panel {drill:.1} N, operator {hand:.1} N)",
                    self.t()
                ),
                "no contact while identifying: release the drill and keep it clear of the panels",
            ));
        }
        Ok(())
    }

    /// Moves on the joint-space hold from `from` to `to` and waits `settle` seconds.
    fn hold_move(&mut self, from: &mut V7, to: &V7, opts: &IdentifyOptions, settle: f64) -> Result<(), SimError> {
        let hold = JointHold {
            from: *from,
            to: *to,
            t0: self.t(),
            duration: move_duration(from, to, opts.move_time),
        };
        let duration = hold.duration;
        match self.override_mut() {
            Some(o) => o.hold = hold,
            None => self.set_override(Some(Override {
                hold,
                omega: opts.omega,
                integral: None,
                blend_from: None,
            })),
        }
        for _ in 0..((duration + settle) / self.dt()).round() as u64 {
            self.step()?;
            self.check_no_contact()?;
        }
        *from = *to;
        Ok(())
    }

    /// Runs the identification (see the module docs) from the current pose, installs the
    /// result in the controller as `opts` say and returns what was found. The robot ends at
    /// rest at the pose it started in, in the mode it was in.
    pub fn identify_load(&mut self, opts: &IdentifyOptions) -> Result<IdentifyReport, SimError> {
        opts.validate()?;
        let t_begin = self.t();
        let mode = self.controller().mode();
        let params = *self.controller().params();
        let start = self.plant().output().q;
        let ctrl_model = self.controller().model().clone();
        let panels: Vec<Panel> = (0..self.drill().num_panels())
            .filter_map(|i| self.drill().panel(i).copied())
            .collect();
        let route = identification_poses(&ctrl_model, &panels, &start, opts)?;
        let poses = route.poses.clone();
        self.event(
            crate::EventLevel::Info,
            "identify",
            format!("load-data identification over {} poses", poses.len()),
        );
        self.configure(Mode::GravityCompensation, params)?;
        let dt = self.dt();
        let mut samples = Vec::with_capacity(poses.len());
        let mut max_speed = 0.0f64;
        let mut from = start;
        let steps = |s: f64| (s / dt).round() as u64;
        // Out through the poses, measuring at rest in each.
        for target in &poses {
            self.hold_move(&mut from, target, opts, opts.settle_time)?;
            let n = steps(opts.average_time).max(1);
            let (mut q_sum, mut tau_sum) = (V7::zeros(), V7::zeros());
            for _ in 0..n {
                self.step()?;
                self.check_no_contact()?;
                let o = self.plant().output();
                q_sum += o.q;
                tau_sum += o.tau_measured;
                max_speed = max_speed.max(o.qd.amax());
            }
            samples.push(StaticSample {
                q: q_sum / n as f64,
                tau: tau_sum / n as f64,
            });
        }
        // Fit (on the controller's kinematics, which are the robot's).
        let base = BaseParameters::of_model(&ctrl_model);
        let base_fit = fit_base_parameters(&ctrl_model, &base, &samples)
            .map_err(|e| SimError::invalid("identify", "the measurements", e.to_string()))?;
        let load = fit_load_data(&ctrl_model, &samples)
            .map_err(|e| SimError::invalid("identify", "the measurements", e.to_string()))?;
        // Install at rest in the last pose; the hold takes over its own last torque on the new
        // model (bumpless).
        let identified = IdentifiedModel {
            format: IDENTIFIED_MODEL_FORMAT.into(),
            tool_mass: load.mass,
            tool_cog: load.cog.into(),
            base_names: base.names(),
            base_params: base_fit.x.iter().copied().collect(),
        };
        identified.install(self.controller_mut(), opts.install_load, opts.install_gravity)?;
        if let Some(o) = self.override_mut() {
            o.integral = None;
        }
        for _ in 0..steps(BLEND_TIME) {
            self.step()?;
        }
        // Back to the start on the new model, then the torque back to the controller's.
        for target in &route.back {
            self.hold_move(&mut from, target, opts, 0.5)?;
        }
        self.configure(mode, params)?;
        let t_blend = self.t();
        if let Some(o) = self.override_mut() {
            o.blend_from = Some(t_blend);
        }
        for _ in 0..steps(BLEND_TIME) {
            self.step()?;
        }
        self.set_override(None);
        let report = IdentifyReport {
            mass: load.mass,
            mass_std: load.mass_std,
            cog: load.cog.into(),
            cog_std: load.cog_std.into(),
            base_params: base_fit.x.iter().copied().collect(),
            base_std: base_fit.std.iter().copied().collect(),
            base_names: base.names(),
            residual_nm: base_fit.residual_rms,
            load_residual_nm: load.fit.residual_rms,
            condition: base_fit.condition,
            load_condition: load.fit.condition,
            poses: poses.iter().map(|q| (*q).into()).collect(),
            max_speed_measuring: max_speed,
            duration: self.t() - t_begin,
            installed_load: opts.install_load,
            installed_gravity: opts.install_gravity,
        };
        self.event(
            crate::EventLevel::Info,
            "identify",
            format!(
                "tool mass {:.4} kg (std {:.4}), centre of mass [{:.4}, {:.4}, {:.4}] m, base residual {:.3} Nm, condition {:.1}",
                report.mass,
                report.mass_std,
                report.cog[0],
                report.cog[1],
                report.cog[2],
                report.residual_nm,
                report.condition
            ),
        );
        Ok(report)
    }
}
