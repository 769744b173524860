//! The KUKA LBR iiwa 14 R820 in the thesis's convention (Table A.1), its limits (KUKA data
//! sheet), two inertia sets and the cordless drill of Table A.2.
//!
//! The inertial numbers are the unrounded values of
//! `models/tests/fixtures/golden_iiwa14_thesis_frames.json` (a test checks they are identical).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

use crate::error::ModelError;
use crate::inertia::RigidBodyInertia;
use crate::robot::{JointGeometry, JointLimits, RobotModel, RobotSpec, Tool};

/// Number of joints of the iiwa.
pub const IIWA_DOF: usize = 7;

/// The iiwa 14 model type.
pub type Iiwa14 = RobotModel<IIWA_DOF>;

/// Which inertial parameters to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InertiaSet {
    /// CAD-derived values of the lbr-stack project (nominal).
    #[default]
    LbrstackCad,
    /// Drake's iiwa14 URDF (= MuJoCo Menagerie), for cross-checks and model mismatch.
    DrakeMenagerie,
}

impl InertiaSet {
    /// Both inertia sets, in the order the CLI lists them.
    pub const ALL: [InertiaSet; 2] = [InertiaSet::LbrstackCad, InertiaSet::DrakeMenagerie];

    /// The name used on the command line, in FMU parameters and scripts.
    pub fn name(self) -> &'static str {
        match self {
            InertiaSet::LbrstackCad => "lbrstack_cad",
            InertiaSet::DrakeMenagerie => "drake_menagerie",
        }
    }
}

impl std::str::FromStr for InertiaSet {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "lbrstack_cad" => Ok(InertiaSet::LbrstackCad),
            "drake_menagerie" => Ok(InertiaSet::DrakeMenagerie),
            _ => Err(ModelError::new(
                "inertia_set",
                format!("{s:?}"),
                "\"lbrstack_cad\" or \"drake_menagerie\"",
            )),
        }
    }
}

/// Which tool is on the flange.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolKind {
    /// The cordless drill of Table A.2; TCP at the drill tip.
    #[default]
    Drill,
    /// No tool: the TCP is the flange.
    None,
}

impl ToolKind {
    /// Both tool choices, in the order the CLI lists them.
    pub const ALL: [ToolKind; 2] = [ToolKind::Drill, ToolKind::None];

    /// The name the CLI and settings use for this tool (`drill`, `none`).
    pub fn name(self) -> &'static str {
        match self {
            ToolKind::Drill => "drill",
            ToolKind::None => "none",
        }
    }

    /// The tool as a rigid body on the flange.
    pub fn tool(self) -> Tool {
        match self {
            ToolKind::None => Tool::none(),
            ToolKind::Drill => drill(),
        }
    }
}

impl std::str::FromStr for ToolKind {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "drill" => Ok(ToolKind::Drill),
            "none" => Ok(ToolKind::None),
            _ => Err(ModelError::new("tool", format!("{s:?}"), "\"drill\" or \"none\"")),
        }
    }
}

/// Drill mass \[kg\] (Table A.2).
pub const DRILL_MASS: f64 = 1.96;
/// Drill centre of gravity in the flange frame E \[m\] (Table A.2).
pub const DRILL_COG: [f64; 3] = [0.054, 0.0, 0.119];
/// TCP (drill tip) in the flange frame E \[m\] (Table A.2).
pub const DRILL_TCP: [f64; 3] = [0.0, 0.0, 0.130];
/// Edge lengths (x, y, z) \[m\] of the solid box that stands in for the drill's rotational
/// inertia, which Table A.2 does not give. Assumption: a MAKITA DHP446-class drill with its
/// battery is about 0.20 m from chuck axis to battery foot (x, the handle direction, where the
/// COG offset points), 0.075 m wide (y) and 0.18 m long along the bit (z). The resulting
/// inertia about the COG is diag(6.2, 11.8, 7.5) g m^2. The Pinocchio fixtures use the same box.
pub const DRILL_BOX_EDGES: [f64; 3] = [0.20, 0.075, 0.18];

/// The cordless drill as a [`Tool`].
pub fn drill() -> Tool {
    Tool {
        name: "drill".into(),
        // The box of DRILL_BOX_EDGES is physically consistent by construction; an invalid
        // value here would be a programming error caught by the model constructor.
        inertia: Some(drill_inertia()),
        flange_tcp_pos: Vector3::from(DRILL_TCP),
        flange_tcp_rot: Matrix3::identity(),
    }
}

fn drill_inertia() -> RigidBodyInertia {
    let [x, y, z] = DRILL_BOX_EDGES;
    let k = DRILL_MASS / 12.0;
    RigidBodyInertia {
        mass: DRILL_MASS,
        com: Vector3::from(DRILL_COG),
        inertia_com: Matrix3::from_diagonal(&Vector3::new(
            k * (y * y + z * z),
            k * (x * x + z * z),
            k * (x * x + y * y),
        )),
    }
}

/// Joint geometry of Table A.1 in metres and radians.
pub const JOINTS: [JointGeometry; IIWA_DOF] = [
    JointGeometry {
        d_y: 0.0,
        d_z: 0.1525,
        alpha: 0.0,
    },
    JointGeometry {
        d_y: 0.0,
        d_z: 0.2075,
        alpha: -FRAC_PI_2,
    },
    JointGeometry {
        d_y: -0.2325,
        d_z: 0.0,
        alpha: FRAC_PI_2,
    },
    JointGeometry {
        d_y: 0.0,
        d_z: 0.1875,
        alpha: FRAC_PI_2,
    },
    JointGeometry {
        d_y: 0.2125,
        d_z: 0.0,
        alpha: -FRAC_PI_2,
    },
    JointGeometry {
        d_y: 0.0,
        d_z: 0.1875,
        alpha: -FRAC_PI_2,
    },
    JointGeometry {
        d_y: -0.0796,
        d_z: 0.0,
        alpha: FRAC_PI_2,
    },
];

/// Flange offset `d_8z` \[m\] (Table A.1).
pub const FLANGE_D_Z: f64 = 0.0724;

/// KUKA data-sheet limits: position \[deg\], velocity [deg/s], torque \[Nm\].
pub const LIMITS_DEG: [(f64, f64, f64); IIWA_DOF] = [
    (170.0, 85.0, 320.0),
    (120.0, 85.0, 320.0),
    (170.0, 100.0, 176.0),
    (120.0, 75.0, 176.0),
    (170.0, 130.0, 110.0),
    (120.0, 135.0, 40.0),
    (175.0, 135.0, 40.0),
];

/// Gravity in the base frame [m/s^2].
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Unrounded link parameters in the thesis link frames.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkParams {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 6],
}

/// The specification of the iiwa 14 with the given inertia set and tool.
pub fn iiwa14_spec(set: InertiaSet, tool: ToolKind) -> RobotSpec<IIWA_DOF> {
    let params = match set {
        InertiaSet::LbrstackCad => &LBRSTACK_CAD,
        InertiaSet::DrakeMenagerie => &DRAKE_MENAGERIE,
    };
    let links = params.map(|p| {
        let [ixx, iyy, izz, ixy, ixz, iyz] = p.inertia;
        RigidBodyInertia {
            mass: p.mass,
            com: Vector3::from(p.com),
            inertia_com: Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz),
        }
    });
    let limits = LIMITS_DEG.map(|(p, v, t)| JointLimits {
        position_min: -p.to_radians(),
        position_max: p.to_radians(),
        velocity_max: v.to_radians(),
        torque_max: t,
    });
    RobotSpec {
        name: format!("kuka_lbr_iiwa14_r820/{}", set.name()),
        joints: JOINTS,
        limits,
        links,
        flange_d_z: FLANGE_D_Z,
        tool: tool.tool(),
        gravity: Vector3::from(GRAVITY),
    }
}

/// The iiwa 14 model with the given inertia set and tool.
pub fn iiwa14(set: InertiaSet, tool: ToolKind) -> Result<Iiwa14, ModelError> {
    RobotModel::new(iiwa14_spec(set, tool))
}

pub(crate) const LBRSTACK_CAD: [LinkParams; 7] = [
    LinkParams {
        mass: 5.289529,
        com: [0.0, -0.033795, 0.127404],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.042462, 0.042838, 0.01587, 0.0, 0.0, 0.006341],
    },
    LinkParams {
        mass: 5.688888,
        com: [0.000136, -0.076322, 0.037548000000000005],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [
            0.055181999999999995,
            0.016523,
            0.053983,
            -5.6e-05,
            -3.2999999999999996e-05,
            -0.010033999999999998,
        ],
    },
    LinkParams {
        mass: 3.461245,
        com: [0.0, 0.034913, 0.11860799999999991],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.02172, 0.02073, 0.007701, 0.0, 0.0, -0.003845],
    },
    LinkParams {
        mass: 4.122995,
        com: [0.0, 0.086944, 0.029292999999999993],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.03241, 0.009883, 0.030758, 0.0, 0.0, 0.006021999999999999],
    },
    LinkParams {
        mass: 1.563756,
        com: [0.0, -0.029824, 0.071267],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.008677, 0.007297, 0.003935, 0.0, 0.0, 0.002869],
    },
    LinkParams {
        mass: 2.457878,
        com: [0.0, -0.004949999999999996, 0.00032000000000000084],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.007227, 0.004734, 0.006958, 0.0, 0.0, -0.0003179999999999998],
    },
    LinkParams {
        mass: 0.265331,
        com: [3e-06, -1.9999999999939013e-06, 0.02518200000000008],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.000175, 0.000175, 0.000306, 0.0, 0.0, 0.0],
    },
];
pub(crate) const DRAKE_MENAGERIE: [LinkParams; 7] = [
    LinkParams {
        mass: 5.76,
        com: [0.0, -0.029999999999999992, 0.12499999999999997],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.033, 0.0333, 0.0123, 0.0, 0.0, 0.0],
    },
    LinkParams {
        mass: 6.35,
        com: [-0.0002999999999999947, -0.05899999999999999, 0.04199999999999998],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [
            0.030500000000000003,
            0.0304,
            0.011,
            3.8131027768786264e-34,
            -2.388061258337339e-18,
            3.119757940372675e-18,
        ],
    },
    LinkParams {
        mass: 3.5,
        com: [-1.2246467991473539e-17, 0.029999999999999968, 0.10199999999999998],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [
            0.025,
            0.0238,
            0.0076,
            -1.4695761589768237e-19,
            2.1308854305163947e-18,
            -1.8758548067547423e-34,
        ],
    },
    LinkParams {
        mass: 3.5,
        com: [-3.8760071193013736e-17, 0.067, 0.034000000000000016],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [
            0.017,
            0.0164,
            0.006,
            7.347880794884145e-20,
            1.347111479062089e-18,
            -1.672447555663702e-18,
        ],
    },
    LinkParams {
        mass: 3.5,
        com: [-0.00010000000000006346, -0.02099999999999997, 0.04799999999999999],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [
            0.01,
            0.0087,
            0.00449,
            -3.184081677783123e-19,
            6.747803863301912e-19,
            -1.8696155734687633e-18,
        ],
    },
    LinkParams {
        mass: 1.8,
        com: [-7.535251755153663e-17, -0.0005999999999997778, 0.00040000000000009266],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [
            0.0049,
            0.0047,
            0.0036,
            -2.4492935982947165e-20,
            -3.1840816777831225e-19,
            -3.1160463937063886e-19,
        ],
    },
    LinkParams {
        mass: 1.2,
        com: [-8.774594315890785e-17, 1.1534468668286924e-16, 0.021399999999999846],
        // (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the COM [kg m^2]
        inertia: [0.001, 0.001, 0.001, -9.62964972193618e-35, 0.0, -2.999519565323718e-35],
    },
];
