//! The iiwa 14 (and its tool) as a URDF, and the visual geometry the recording draws.
//!
//! Everything is generated from a [`RobotModel`], so the URDF's kinematics cannot disagree
//! with the model's: joint `i` of (2.2), `Trans_y(d_iy) Trans_z(d_iz) Rot_x(alpha_i) Rot_z(q_i)`,
//! is a URDF joint with `origin xyz = (0, d_iy, d_iz)`, `rpy = (alpha_i, 0, 0)` and
//! `axis = (0, 0, 1)` (URDF applies the origin, then the rotation about the axis, in the
//! child frame). The link frames of the URDF are therefore exactly the model's link frames
//! (the frames after `Rot_z(q_i)`), and their inertial parameters are the model's, without
//! conversion. The tool is a separate link (the dynamics merge it into link 7; the sum is the
//! same rigid body).
//!
//! Frame names ([`frames`]) follow the public iiwa descriptions (`iiwa_link_0` ...
//! `iiwa_link_7`, `iiwa_link_ee` for the flange, joints `iiwa_joint_1` ...) and are also the
//! names of the recording's `foxglove.FrameTransforms`, so a URDF loaded next to a recording
//! attaches to its frames.
//!
//! Visual geometry is made of primitives (no meshes): each link is a cylinder from its joint
//! to the next joint with a sphere at the joint; the radius of link `i` is that of a solid
//! cylinder with the CAD link's mass and its moment of inertia about the segment axis,
//! `r = sqrt(2 I_aa / m)` (lbr-stack CAD set; 48-78 mm, close to the real arm's 60-80 mm link
//! housings). The base is a cylinder of height `d_1z` with link 1's radius. The drill is drawn
//! as a pistol drill on a mounting plate: housing and chuck on the bit axis, the handle and
//! battery toward +x (where the COG offset of Table A.2 points), 0.20 m along x and 0.075 m
//! wide like the box that stands in for its inertia ([`DRILL_BOX_EDGES`]), and an 8 mm bit
//! whose tip is the TCP.

use std::fmt::Write as _;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::iiwa14::{DRILL_BOX_EDGES, IIWA_DOF, LBRSTACK_CAD};
use crate::robot::RobotModel;

/// Frame (URDF link) names, shared by the URDF and the recording.
pub mod frames {
    /// The world frame: the robot's base frame (the paths, panels and forces are given in it).
    pub const WORLD: &str = "world";
    /// The robot base (`iiwa_link_0`, = world) and the link frames 1..7 (after `Rot_z(q_i)`).
    pub const LINKS: [&str; 8] = [
        "iiwa_link_0",
        "iiwa_link_1",
        "iiwa_link_2",
        "iiwa_link_3",
        "iiwa_link_4",
        "iiwa_link_5",
        "iiwa_link_6",
        "iiwa_link_7",
    ];
    /// The flange E (`Trans_z(d_8z)` after link 7).
    pub const FLANGE: &str = "iiwa_link_ee";
    /// The tool body, fixed to the flange (only with a tool).
    pub const TOOL: &str = "tool";
    /// The TCP (the drill tip; the flange without a tool).
    pub const TCP: &str = "tcp";
    /// The joint names `iiwa_joint_1` ... `iiwa_joint_7`.
    pub const JOINTS: [&str; 7] = [
        "iiwa_joint_1",
        "iiwa_joint_2",
        "iiwa_joint_3",
        "iiwa_joint_4",
        "iiwa_joint_5",
        "iiwa_joint_6",
        "iiwa_joint_7",
    ];
}

/// A primitive's shape, centred at its pose's origin (cylinders along their local z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// Edge lengths \[m\].
    Box {
        /// Edge lengths along x, y, z \[m\].
        size: [f64; 3],
    },
    /// Radius and length \[m\], axis along local z.
    Cylinder {
        /// Radius \[m\].
        radius: f64,
        /// Length along local z \[m\].
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius \[m\].
        radius: f64,
    },
}

/// One visual primitive in its link's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// The primitive's shape.
    pub geometry: Geometry,
    /// Centre \[m\] in the link frame.
    pub position: Vector3<f64>,
    /// Orientation in the link frame.
    pub rotation: Rotation3<f64>,
    /// Linear RGBA in [0, 1], and the URDF material name of that colour.
    pub color: [f64; 4],
    /// The URDF material name of `color`.
    pub material: &'static str,
}

/// The visual primitives of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkVisual {
    /// The frame the shapes are attached to (a URDF link name).
    pub frame: &'static str,
    /// The primitives, in the frame's coordinates.
    pub shapes: Vec<Shape>,
}

const LINK_COLOR: ([f64; 4], &str) = ([0.86, 0.87, 0.88, 1.0], "iiwa_grey");
const JOINT_COLOR: ([f64; 4], &str) = ([0.96, 0.45, 0.05, 1.0], "kuka_orange");
const BASE_COLOR: ([f64; 4], &str) = ([0.35, 0.36, 0.38, 1.0], "base_dark_grey");
const DRILL_BODY: ([f64; 4], &str) = ([0.0, 0.55, 0.58, 1.0], "drill_teal");
const DRILL_DARK: ([f64; 4], &str) = ([0.12, 0.12, 0.13, 1.0], "drill_black");
const DRILL_METAL: ([f64; 4], &str) = ([0.72, 0.73, 0.75, 1.0], "bit_steel");
const MATERIALS: [([f64; 4], &str); 6] = [LINK_COLOR, JOINT_COLOR, BASE_COLOR, DRILL_BODY, DRILL_DARK, DRILL_METAL];

/// Diameter of the drill bit drawn \[m\] (the drill model's default bit).
pub const DRILL_BIT_DIAMETER: f64 = 8e-3;

fn shape(geometry: Geometry, position: Vector3<f64>, rotation: Rotation3<f64>, c: ([f64; 4], &'static str)) -> Shape {
    Shape {
        geometry,
        position,
        rotation,
        color: c.0,
        material: c.1,
    }
}

/// A cylinder of radius `r` from `a` to `b`.
fn segment(a: Vector3<f64>, b: Vector3<f64>, r: f64, c: ([f64; 4], &'static str)) -> Option<Shape> {
    let d = b - a;
    let len = d.norm();
    if len < 1e-9 {
        return None;
    }
    let rot = Rotation3::rotation_between(&Vector3::z(), &d)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    Some(shape(
        Geometry::Cylinder { radius: r, length: len },
        (a + b) / 2.0,
        rot,
        c,
    ))
}

/// The link radii of the visuals: a solid cylinder with the CAD link's mass and its moment of
/// inertia about the segment from the joint to the next joint, `r = sqrt(2 I_aa / m)`.
pub fn link_radii<const N: usize>(model: &RobotModel<N>) -> [f64; N] {
    let spec = model.spec();
    std::array::from_fn(|i| {
        let seg = next_offset(model, i);
        let axis = if seg.norm() > 1e-9 {
            seg.normalize()
        } else {
            Vector3::z()
        };
        // The CAD set sizes the visuals of the iiwa whatever set the dynamics use.
        let (mass, inertia) = if N == IIWA_DOF {
            let p = &LBRSTACK_CAD[i];
            let [ixx, iyy, izz, ixy, ixz, iyz] = p.inertia;
            (p.mass, Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz))
        } else {
            (spec.links[i].mass, spec.links[i].inertia_com)
        };
        let i_aa = (axis.transpose() * inertia * axis)[(0, 0)];
        (2.0 * i_aa / mass).sqrt()
    })
}

/// The offset from link `i`'s origin to the next joint (or the flange), in link `i`'s frame.
fn next_offset<const N: usize>(model: &RobotModel<N>, i: usize) -> Vector3<f64> {
    let spec = model.spec();
    if i + 1 < N {
        let j = &spec.joints[i + 1];
        Vector3::new(0.0, j.d_y, j.d_z)
    } else {
        model.flange_in_last_link()
    }
}

/// The visual primitives of the iiwa and its tool, per frame of [`frames`].
pub fn iiwa14_visuals(model: &RobotModel<IIWA_DOF>) -> Vec<LinkVisual> {
    let spec = model.spec();
    let radii = link_radii(model);
    let mut out = Vec::new();
    // Base: from the floor to joint 1.
    let j1 = Vector3::new(0.0, spec.joints[0].d_y, spec.joints[0].d_z);
    out.push(LinkVisual {
        frame: frames::LINKS[0],
        shapes: segment(Vector3::zeros(), j1, radii[0], BASE_COLOR)
            .into_iter()
            .collect(),
    });
    for (i, &r) in radii.iter().enumerate() {
        let mut shapes = vec![shape(
            Geometry::Sphere { radius: r },
            Vector3::zeros(),
            Rotation3::identity(),
            JOINT_COLOR,
        )];
        shapes.extend(segment(Vector3::zeros(), next_offset(model, i), r, LINK_COLOR));
        out.push(LinkVisual {
            frame: frames::LINKS[i + 1],
            shapes,
        });
    }
    if model.tool().name == "drill" {
        out.push(LinkVisual {
            frame: frames::TOOL,
            shapes: drill_shapes(model.tool().flange_tcp_pos.z),
        });
    }
    out
}

/// The pistol drill in the flange frame, bit along +z ending at `tip_z`.
fn drill_shapes(tip_z: f64) -> Vec<Shape> {
    let [len_x, width_y, _] = DRILL_BOX_EDGES;
    let id = Rotation3::identity();
    let housing = 0.075;
    let (chuck_start, chuck_end) = (tip_z - 0.06, tip_z - 0.045);
    let handle_end = len_x - housing / 2.0 - 0.0375;
    let mut v = vec![
        // Mounting plate on the flange.
        shape(
            Geometry::Cylinder {
                radius: 0.035,
                length: 0.01,
            },
            Vector3::new(0.0, 0.0, 0.005),
            id,
            DRILL_DARK,
        ),
        // Motor and gear housing on the bit axis.
        shape(
            Geometry::Box {
                size: [housing, width_y, chuck_start - 0.01],
            },
            Vector3::new(0.0, 0.0, (0.01 + chuck_start) / 2.0),
            id,
            DRILL_BODY,
        ),
        // Handle toward +x.
        shape(
            Geometry::Box {
                size: [handle_end - housing / 2.0, 0.05, 0.04],
            },
            Vector3::new((handle_end + housing / 2.0) / 2.0, 0.0, 0.04),
            id,
            DRILL_BODY,
        ),
        // Battery at the foot of the handle: the drill spans len_x along x.
        shape(
            Geometry::Box {
                size: [0.0375, width_y, 0.07],
            },
            Vector3::new(handle_end + 0.0375 / 2.0, 0.0, 0.035),
            id,
            DRILL_DARK,
        ),
    ];
    v.extend(segment(
        Vector3::new(0.0, 0.0, chuck_start),
        Vector3::new(0.0, 0.0, chuck_end),
        0.018,
        DRILL_DARK,
    ));
    v.extend(segment(
        Vector3::new(0.0, 0.0, chuck_end),
        Vector3::new(0.0, 0.0, tip_z),
        DRILL_BIT_DIAMETER / 2.0,
        DRILL_METAL,
    ));
    v
}

/// URDF roll-pitch-yaw of a rotation: `R = R_z(yaw) R_y(pitch) R_x(roll)`.
pub fn rpy(r: &Rotation3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = r.euler_angles();
    // `+ 0.0` turns -0 into 0 (no "-0" in the file).
    [roll + 0.0, pitch + 0.0, yaw + 0.0]
}

fn xyz(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn origin(pos: &Vector3<f64>, rot: &Rotation3<f64>) -> String {
    let [r, p, y] = rpy(rot);
    format!(r#"<origin xyz="{}" rpy="{r} {p} {y}"/>"#, xyz(pos))
}

fn geometry(g: &Geometry) -> String {
    match *g {
        Geometry::Box { size: [x, y, z] } => format!(r#"<box size="{x} {y} {z}"/>"#),
        Geometry::Cylinder { radius, length } => format!(r#"<cylinder radius="{radius}" length="{length}"/>"#),
        Geometry::Sphere { radius } => format!(r#"<sphere radius="{radius}"/>"#),
    }
}

fn inertial(out: &mut String, mass: f64, com: &Vector3<f64>, i: &Matrix3<f64>) {
    let _ = write!(
        out,
        "    <inertial>\n      {}\n      <mass value=\"{mass}\"/>\n      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>\n",
        origin(com, &Rotation3::identity()),
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)],
    );
}

fn link(out: &mut String, name: &str, inertia: Option<(f64, Vector3<f64>, Matrix3<f64>)>, visuals: &[LinkVisual]) {
    let shapes: Vec<&Shape> = visuals
        .iter()
        .filter(|v| v.frame == name)
        .flat_map(|v| &v.shapes)
        .collect();
    if inertia.is_none() && shapes.is_empty() {
        let _ = writeln!(out, "  <link name=\"{name}\"/>");
        return;
    }
    let _ = writeln!(out, "  <link name=\"{name}\">");
    if let Some((m, c, i)) = inertia {
        inertial(out, m, &c, &i);
    }
    for s in shapes {
        let _ = write!(
            out,
            "    <visual>\n      {}\n      <geometry>{}</geometry>\n      <material name=\"{}\"/>\n    </visual>\n",
            origin(&s.position, &s.rotation),
            geometry(&s.geometry),
            s.material
        );
    }
    let _ = writeln!(out, "  </link>");
}

fn fixed_joint(out: &mut String, name: &str, parent: &str, child: &str, pos: &Vector3<f64>, rot: &Rotation3<f64>) {
    let _ = writeln!(
        out,
        "  <joint name=\"{name}\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    {}\n  </joint>",
        origin(pos, rot)
    );
}

/// The URDF of `model` (the iiwa 14 with its tool): kinematics, limits and inertial
/// parameters of the model, visuals of [`iiwa14_visuals`], frame names of [`frames`].
pub fn iiwa14_urdf(model: &RobotModel<IIWA_DOF>) -> String {
    let spec = model.spec();
    let visuals = iiwa14_visuals(model);
    let mut out = String::with_capacity(16 * 1024);
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<!-- Generated by pathsnap {} from its robot model ({}, tool {}): the kinematics of\n     \
         H_(i-1,i) = Trans_y(d_iy) Trans_z(d_iz) Rot_x(alpha_i) Rot_z(q_i) as URDF joints, the link\n     \
         frames and inertial parameters of the model, visuals made of primitives. Do not edit:\n     \
         regenerate with `pathsnap urdf`. -->",
        env!("CARGO_PKG_VERSION"),
        spec.name,
        spec.tool.name
    );
    let _ = writeln!(out, "<robot name=\"iiwa14\">");
    for (c, name) in MATERIALS {
        let _ = writeln!(
            out,
            "  <material name=\"{name}\"><color rgba=\"{} {} {} {}\"/></material>",
            c[0], c[1], c[2], c[3]
        );
    }
    let id = Rotation3::identity();
    link(&mut out, frames::WORLD, None, &visuals);
    fixed_joint(
        &mut out,
        "world_joint",
        frames::WORLD,
        frames::LINKS[0],
        &Vector3::zeros(),
        &id,
    );
    link(&mut out, frames::LINKS[0], None, &visuals);
    for i in 0..IIWA_DOF {
        let j = &spec.joints[i];
        let l = &spec.limits[i];
        let _ = writeln!(
            out,
            "  <joint name=\"{}\" type=\"revolute\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>\n  </joint>",
            frames::JOINTS[i],
            frames::LINKS[i],
            frames::LINKS[i + 1],
            origin(
                &Vector3::new(0.0, j.d_y, j.d_z),
                &Rotation3::from_axis_angle(&Vector3::x_axis(), j.alpha)
            ),
            l.position_min,
            l.position_max,
            l.torque_max,
            l.velocity_max
        );
        let b = &spec.links[i];
        link(
            &mut out,
            frames::LINKS[i + 1],
            Some((b.mass, b.com, b.inertia_com)),
            &visuals,
        );
    }
    fixed_joint(
        &mut out,
        "iiwa_joint_ee",
        frames::LINKS[IIWA_DOF],
        frames::FLANGE,
        &model.flange_in_last_link(),
        &id,
    );
    link(&mut out, frames::FLANGE, None, &visuals);
    let tool = &spec.tool;
    let tcp_rot = Rotation3::from_matrix_unchecked(tool.flange_tcp_rot);
    if tool.name == "none" && tool.inertia.is_none() {
        fixed_joint(
            &mut out,
            "tcp_joint",
            frames::FLANGE,
            frames::TCP,
            &tool.flange_tcp_pos,
            &tcp_rot,
        );
    } else {
        fixed_joint(
            &mut out,
            "tool_joint",
            frames::FLANGE,
            frames::TOOL,
            &Vector3::zeros(),
            &id,
        );
        link(
            &mut out,
            frames::TOOL,
            tool.inertia.as_ref().map(|t| (t.mass, t.com, t.inertia_com)),
            &visuals,
        );
        fixed_joint(
            &mut out,
            "tcp_joint",
            frames::TOOL,
            frames::TCP,
            &tool.flange_tcp_pos,
            &tcp_rot,
        );
    }
    link(&mut out, frames::TCP, None, &visuals);
    let _ = writeln!(out, "</robot>");
    out
}

/// A unit quaternion of a shape's rotation (for viewers that take quaternions).
pub fn shape_quaternion(s: &Shape) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&s.rotation)
}
