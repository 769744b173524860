//! Closed-loop harness: the plant of `pathsnap-plant` and the controller at 1 kHz, coupled as
//! the runner couples them (controller output held for one step).
#![allow(dead_code)]

use nalgebra::{SVector, UnitQuaternion, Vector3, Vector6};
use pathsnap_control::*;
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};
use pathsnap_plant::{Plant, PlantConfig, PlantInput, PlantOutput, PlantState};

pub type V7 = SVector<f64, 7>;
pub const DT: f64 = 1e-3;

/// A well-conditioned start pose (manipulability ~0.12), drill pointing forward-down.
pub fn q_start() -> V7 {
    V7::from([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0])
}

pub struct Loop {
    pub plant: Plant<7>,
    pub ctrl: Controller<7>,
    pub input: PlantInput<7>,
}

impl Loop {
    pub fn new(q0: V7, params: ControllerParams, paths: Vec<Path>, mode: Mode) -> Self {
        Self::with_plant_config(q0, params, paths, mode, PlantConfig::default())
    }

    pub fn with_plant_config(
        q0: V7,
        params: ControllerParams,
        paths: Vec<Path>,
        mode: Mode,
        config: PlantConfig<7>,
    ) -> Self {
        let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
        let plant = Plant::new(model.clone(), config, PlantState::at_rest(q0)).expect("plant");
        let ctrl = Controller::new(model, params, paths, mode).expect("controller");
        Self {
            plant,
            ctrl,
            input: PlantInput::default(),
        }
    }

    pub fn out(&self) -> &PlantOutput<7> {
        self.plant.output()
    }

    pub fn tcp(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let o = self.out();
        (
            o.tcp_pos,
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(o.tcp_rot)),
        )
    }

    /// One control period with the given TCP wrench acting during it.
    pub fn step(&mut self, tcp_wrench: Vector6<f64>) -> PlantOutput<7> {
        let o = *self.plant.output();
        let tau = *self
            .ctrl
            .step(&ControllerInput {
                q: o.q,
                qd: o.qd,
                tau_ext: o.tau_ext,
            })
            .expect("controller step");
        self.input.tau = tau;
        self.input.tcp_wrench = tcp_wrench;
        *self.plant.step(DT, &self.input).expect("plant step")
    }
}

/// The TCP pose at `q`.
pub fn tcp_at(q: &V7) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut d = pathsnap_models::Data::new(&model);
    pathsnap_models::forward_kinematics(&model, &mut d, q);
    (
        d.tcp_pos,
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(d.tcp_rot)),
    )
}

/// A line through `p` along `dir` (unit), `before` m behind and `after` m ahead, orientation `q`.
pub fn line_through(
    name: &str,
    p: Vector3<f64>,
    dir: Vector3<f64>,
    before: f64,
    after: f64,
    q: UnitQuaternion<f64>,
) -> Path {
    Path::line(name, p - before * dir, p + after * dir, q).expect("line")
}

/// `[f; 0]`.
pub fn force(f: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
}

/// Path following with feedback on and the given preset.
/// A preset with feedback off, or on with ideal sensing (the thesis's unfiltered (3.32) and
/// (3.38): these tests check the law itself; `passive_feedback` tests the filtered variant).
pub fn params(preset: Preset, feedback: bool) -> ControllerParams {
    let p = preset.params();
    ControllerParams {
        tau_ext_feedback: feedback,
        feedback: pathsnap_control::feedback::FeedbackParams {
            passive: false,
            ..p.feedback
        },
        ..p
    }
}

/// The reference drilling cell (docs/cell.md): hole position, Euler
/// angles (phi, theta, psi) [deg] of the drill orientation, and the joints 4 cm before the hole
/// [deg].
pub const CELL: [([f64; 3], [f64; 3], [f64; 7]); 3] = [
    (
        [0.55, -0.30, 0.20],
        [0.0, 180.0, 0.0],
        [-27.4, 38.7, -1.9, -75.8, 1.3, 65.5, -29.5],
    ),
    (
        [0.70, 0.05, 0.60],
        [0.0, 135.0, 0.0],
        [5.7, 10.8, 0.5, -71.3, -5.5, 53.2, 7.6],
    ),
    (
        [0.70, 0.35, 0.45],
        [90.0, 90.0, 90.0],
        [-20.6, 62.3, 51.0, -61.1, 51.3, 66.6, -16.6],
    ),
];

/// The three drilling paths: lines along the drill axis from 6 cm before each hole to 4 cm
/// past the panel's front surface.
pub fn drilling_paths() -> Vec<Path> {
    CELL.iter()
        .enumerate()
        .map(|(i, (hole, e, _))| {
            let r = pathsnap_control::rotation::euler_zyz(e[0].to_radians(), e[1].to_radians(), e[2].to_radians());
            let q = pathsnap_control::rotation::quat_from_matrix(&r);
            let axis = q * Vector3::z();
            let h = Vector3::from(*hole);
            Path::line(&format!("hole{}", i + 1), h - 0.06 * axis, h + 0.04 * axis, q).expect("line")
        })
        .collect()
}

/// Joints 4 cm before hole `i` (0-based).
pub fn q_before_hole(i: usize) -> V7 {
    V7::from(CELL[i].2.map(f64::to_radians))
}

/// A twisted spline through five points (torsion: the frame's transport is non-trivial), with
/// an orientation that changes from waypoint to waypoint.
pub fn twisted_spline(closed: bool) -> Path {
    let pts = [
        [0.5, -0.3, 0.3],
        [0.65, -0.1, 0.45],
        [0.6, 0.15, 0.35],
        [0.45, 0.3, 0.5],
        [0.35, 0.05, 0.6],
    ];
    let eul = [
        [0.0, 180.0, 0.0],
        [20.0, 160.0, 10.0],
        [40.0, 150.0, -15.0],
        [60.0, 165.0, 5.0],
        [80.0, 140.0, 20.0],
    ];
    Path::new(pathsnap_control::path::PathSpec::Spline {
        name: "spline".into(),
        waypoints: pts
            .iter()
            .zip(eul)
            .map(|(p, e)| pathsnap_control::path::Waypoint {
                pos: *p,
                orientation: pathsnap_control::path::OrientationSpec::EulerZyzDeg(e),
            })
            .collect(),
        closed,
    })
    .expect("spline")
}
