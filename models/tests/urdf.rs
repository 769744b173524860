//! The generated URDF, read back with an independent parser (`urdf-rs`): its kinematics
//! (evaluated here with the URDF rules: origin `xyz`, fixed-axis `rpy` = `R_z R_y R_x`, then
//! the rotation about `axis`) reproduce `models`' forward kinematics of every link, the flange
//! and the TCP at random joint angles, and its limits and inertial parameters are the model's.

use std::collections::HashMap;

use nalgebra::{Matrix3, Rotation3, SVector, Unit, Vector3};
use pathsnap_models::urdf::{frames, iiwa14_urdf, iiwa14_visuals, link_radii, Geometry};
use pathsnap_models::{forward_kinematics, iiwa14, Data, InertiaSet, ToolKind, UniformStream};

type Pose = (Rotation3<f64>, Vector3<f64>);

fn urdf_rpy(rpy: &[f64; 3]) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), rpy[2])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), rpy[1])
        * Rotation3::from_axis_angle(&Vector3::x_axis(), rpy[0])
}

/// World poses of every URDF link at joint angles `q` (by joint name).
fn urdf_fk(robot: &urdf_rs::Robot, q: &HashMap<String, f64>) -> HashMap<String, Pose> {
    let by_child: HashMap<&str, &urdf_rs::Joint> = robot.joints.iter().map(|j| (j.child.link.as_str(), j)).collect();
    let mut out = HashMap::new();
    fn pose_of(
        link: &str,
        by_child: &HashMap<&str, &urdf_rs::Joint>,
        q: &HashMap<String, f64>,
        out: &mut HashMap<String, Pose>,
    ) -> Pose {
        if let Some(p) = out.get(link) {
            return *p;
        }
        let p = match by_child.get(link) {
            None => (Rotation3::identity(), Vector3::zeros()),
            Some(j) => {
                let (r_parent, p_parent) = pose_of(&j.parent.link, by_child, q, out);
                let xyz = Vector3::from(*j.origin.xyz);
                let rot = urdf_rpy(&j.origin.rpy);
                let motion = match j.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        let axis = Unit::new_normalize(Vector3::from(*j.axis.xyz));
                        Rotation3::from_axis_angle(&axis, q[&j.name])
                    }
                    urdf_rs::JointType::Fixed => Rotation3::identity(),
                    ref other => panic!("unexpected joint type {other:?}"),
                };
                (r_parent * rot * motion, p_parent + r_parent * xyz)
            }
        };
        out.insert(link.to_string(), p);
        p
    }
    for l in &robot.links {
        pose_of(&l.name, &by_child, q, &mut out);
    }
    out
}

#[test]
fn urdf_forward_kinematics_matches_the_model_at_random_joint_angles() {
    let mut rng = UniformStream::new(0x5eed);
    let mut worst: f64 = 0.0;
    let mut worst_rot: f64 = 0.0;
    for tool in ToolKind::ALL {
        for set in InertiaSet::ALL {
            let model = iiwa14(set, tool).expect("model");
            let text = iiwa14_urdf(&model);
            let robot = urdf_rs::read_from_string(&text).expect("urdf-rs parses the generated URDF");
            assert_eq!(robot.name, "iiwa14");
            let mut data = Data::new(&model);
            for _ in 0..200 {
                let q: SVector<f64, 7> = SVector::from_fn(|i, _| {
                    let (lo, hi) = (model.q_min()[i], model.q_max()[i]);
                    lo + (hi - lo) * rng.next_f64()
                });
                forward_kinematics(&model, &mut data, &q);
                let names: HashMap<String, f64> = frames::JOINTS
                    .iter()
                    .map(|n| n.to_string())
                    .zip(q.iter().copied())
                    .collect();
                let fk = urdf_fk(&robot, &names);
                let mut check = |frame: &str, rot: &Matrix3<f64>, pos: &Vector3<f64>| {
                    let (r, p) = fk.get(frame).unwrap_or_else(|| panic!("no link {frame} in the URDF"));
                    let dp = (p - pos).norm();
                    let dr = (r.matrix() - rot).abs().max();
                    worst = worst.max(dp);
                    worst_rot = worst_rot.max(dr);
                    assert!(dp < 1e-9, "{frame}: position differs by {dp:e} m at q = {q:?}");
                    assert!(dr < 1e-9, "{frame}: rotation differs by {dr:e} at q = {q:?}");
                };
                for i in 0..7 {
                    check(frames::LINKS[i + 1], &data.link_rot[i], &data.link_pos[i]);
                }
                check(frames::FLANGE, &data.flange_rot, &data.flange_pos);
                check(frames::TCP, &data.tcp_rot, &data.tcp_pos);
                check(frames::LINKS[0], &Matrix3::identity(), &Vector3::zeros());
            }
        }
    }
    println!("largest FK difference: {worst:e} m, {worst_rot:e} (rotation matrix entries)");
}

#[test]
fn urdf_limits_and_inertial_parameters_are_the_model_s() {
    for tool in ToolKind::ALL {
        let model = iiwa14(InertiaSet::LbrstackCad, tool).expect("model");
        let robot = urdf_rs::read_from_string(&iiwa14_urdf(&model)).expect("parses");
        let spec = model.spec();
        for (i, name) in frames::JOINTS.iter().enumerate() {
            let j = robot.joints.iter().find(|j| j.name == *name).expect("joint");
            let l = &spec.limits[i];
            assert_eq!(j.limit.lower, l.position_min);
            assert_eq!(j.limit.upper, l.position_max);
            assert_eq!(j.limit.effort, l.torque_max);
            assert_eq!(j.limit.velocity, l.velocity_max);
            let link = robot
                .links
                .iter()
                .find(|k| k.name == frames::LINKS[i + 1])
                .expect("link");
            let b = &spec.links[i];
            let inr = &link.inertial;
            assert_eq!(inr.mass.value, b.mass);
            assert_eq!(Vector3::from(*inr.origin.xyz), b.com);
            assert_eq!(*inr.origin.rpy, [0.0; 3]);
            let t = &inr.inertia;
            let got = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
            assert_eq!(got, b.inertia_com, "link {}", i + 1);
        }
        // Total mass: the arm plus the tool, as the dynamics see it.
        let total: f64 = robot.links.iter().map(|l| l.inertial.mass.value).sum();
        assert!(
            (total - model.total_mass()).abs() < 1e-12,
            "{total} vs {}",
            model.total_mass()
        );
        // Every link the visuals name exists in the URDF, and every visual has a material.
        for v in iiwa14_visuals(&model) {
            let link = robot.links.iter().find(|l| l.name == v.frame).expect("visual's link");
            assert_eq!(link.visual.len(), v.shapes.len(), "{}", v.frame);
            for vis in &link.visual {
                let m = vis.material.as_ref().expect("material");
                assert!(robot.materials.iter().any(|x| x.name == m.name), "{}", m.name);
            }
        }
    }
}

#[test]
fn visual_cylinders_join_the_joints_and_the_drill_bit_ends_at_the_tcp() {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let spec = model.spec();
    let radii = link_radii(&model);
    // Radii of a solid cylinder with the CAD link's mass and axial inertia: 4.5-8 cm.
    for r in radii {
        assert!((0.045..0.08).contains(&r), "{radii:?}");
    }
    let visuals = iiwa14_visuals(&model);
    for (i, &r) in radii.iter().enumerate() {
        let v = visuals
            .iter()
            .find(|v| v.frame == frames::LINKS[i + 1])
            .expect("link visual");
        let next = if i + 1 < 7 {
            Vector3::new(0.0, spec.joints[i + 1].d_y, spec.joints[i + 1].d_z)
        } else {
            model.flange_in_last_link()
        };
        let cyl = v
            .shapes
            .iter()
            .find(|s| matches!(s.geometry, Geometry::Cylinder { .. }))
            .expect("segment");
        let Geometry::Cylinder { radius, length } = cyl.geometry else {
            unreachable!()
        };
        assert_eq!(radius, r);
        // The cylinder's two end faces are at the joint and at the next joint.
        let axis = cyl.rotation * Vector3::z();
        let a = cyl.position - axis * length / 2.0;
        let b = cyl.position + axis * length / 2.0;
        assert!(
            a.norm() < 1e-12 && (b - next).norm() < 1e-12,
            "link {}: {a:?} {b:?}",
            i + 1
        );
    }
    let drill = visuals.iter().find(|v| v.frame == frames::TOOL).expect("drill visual");
    let tip = drill
        .shapes
        .iter()
        .filter_map(|s| match s.geometry {
            Geometry::Cylinder { length, .. } => Some((s.rotation * Vector3::z() * length / 2.0 + s.position).z),
            _ => None,
        })
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((tip - model.tool().flange_tcp_pos.z).abs() < 1e-12, "bit tip at {tip}");
    // The drawn drill spans the inertia box's 0.20 m along x and 0.075 m along y.
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for s in &drill.shapes {
        if let Geometry::Box { size } = s.geometry {
            let h = Vector3::from(size) / 2.0;
            lo = lo.inf(&(s.position - h));
            hi = hi.sup(&(s.position + h));
        }
    }
    assert!(
        ((hi - lo).x - 0.20).abs() < 1e-12 && ((hi - lo).y - 0.075).abs() < 1e-12,
        "{lo:?} {hi:?}"
    );
}

#[test]
fn the_tool_is_a_link_of_its_own_only_when_there_is_a_tool() {
    for tool in ToolKind::ALL {
        let model = iiwa14(InertiaSet::LbrstackCad, tool).expect("model");
        let robot = urdf_rs::read_from_string(&iiwa14_urdf(&model)).expect("parses");
        let link = robot.links.iter().find(|l| l.name == frames::TOOL);
        let tcp = robot
            .joints
            .iter()
            .find(|j| j.child.link == frames::TCP)
            .expect("tcp joint");
        match model.spec().tool.inertia {
            Some(t) => {
                let link = link.expect("a tool link");
                assert_eq!(
                    (link.inertial.mass.value, Vector3::from(*link.inertial.origin.xyz)),
                    (t.mass, t.com)
                );
                assert_eq!(tcp.parent.link, frames::TOOL);
            }
            None => {
                assert!(link.is_none(), "{tool:?}: no tool, no tool link");
                assert_eq!(tcp.parent.link, frames::FLANGE);
            }
        }
    }
}

#[test]
fn the_visuals_are_sized_by_the_cad_set_whatever_set_the_dynamics_use() {
    let cad = link_radii(&iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model"));
    for set in InertiaSet::ALL {
        for tool in ToolKind::ALL {
            assert_eq!(link_radii(&iiwa14(set, tool).expect("model")), cad, "{set:?}, {tool:?}");
        }
    }
}

#[test]
fn rpy_inverts_the_urdf_rotation_and_writes_no_negative_zero() {
    let mut rng = UniformStream::new(5);
    for _ in 0..200 {
        let axis = Unit::new_normalize(Vector3::new(
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
        ));
        let r = Rotation3::from_axis_angle(&axis, 3.0 * (rng.next_f64() - 0.5));
        let back = urdf_rpy(&pathsnap_models::urdf::rpy(&r));
        assert!((back.matrix() - r.matrix()).amax() < 1e-12, "{r:?}");
    }
    // Rotations about one axis leave two angles zero, which the Euler angles can give as -0:
    // single-axis turns, and the identity with every sign pattern of zeros off its diagonal.
    let mut rotations: Vec<Rotation3<f64>> = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()]
        .iter()
        .flat_map(|a| [-0.3, 0.3].map(|t| Rotation3::from_axis_angle(a, t)))
        .collect();
    for signs in 0..64u32 {
        let z = |bit: u32| if signs & (1 << bit) != 0 { -0.0 } else { 0.0 };
        let m = Matrix3::new(1.0, z(0), z(1), z(2), 1.0, z(3), z(4), z(5), 1.0);
        rotations.push(Rotation3::from_matrix_unchecked(m));
    }
    for r in rotations {
        let a = pathsnap_models::urdf::rpy(&r);
        assert!(a.iter().all(|x| *x != 0.0 || x.is_sign_positive()), "{a:?} of {r:?}");
    }
    let text = iiwa14_urdf(&iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model"));
    assert!(
        !text.contains("\"-0 ") && !text.contains(" -0 ") && !text.contains(" -0\""),
        "a -0 in the URDF"
    );
}

#[test]
fn the_drill_is_drawn_along_its_bit_axis_from_the_flange_to_the_tcp_without_gaps() {
    // Plate, housing, chuck and bit follow each other along z from the flange (0) to the
    // TCP; the bit is the 8 mm one the tool has.
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let visuals = iiwa14_visuals(&model);
    let drill = visuals.iter().find(|v| v.frame == frames::TOOL).expect("drill visual");
    let mut on_axis: Vec<(f64, f64, &Geometry)> = drill
        .shapes
        .iter()
        .filter(|s| s.position.x.abs() < 1e-12 && s.position.y.abs() < 1e-12)
        .map(|s| {
            let half = match s.geometry {
                Geometry::Box { size } => size[2] / 2.0,
                Geometry::Cylinder { length, .. } => {
                    assert!(
                        (s.rotation * Vector3::z()).cross(&Vector3::z()).norm() < 1e-12,
                        "along z"
                    );
                    length / 2.0
                }
                _ => panic!("unexpected shape on the bit axis"),
            };
            (s.position.z - half, s.position.z + half, &s.geometry)
        })
        .collect();
    on_axis.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(on_axis.len(), 4, "plate, housing, chuck, bit");
    assert!(on_axis[0].0.abs() < 1e-12, "starts at the flange: {}", on_axis[0].0);
    for w in on_axis.windows(2) {
        assert!(
            (w[0].1 - w[1].0).abs() < 1e-12,
            "a gap or an overlap: {:?}",
            (w[0].1, w[1].0)
        );
    }
    let (_, end, bit) = on_axis[3];
    assert!((end - model.tool().flange_tcp_pos.z).abs() < 1e-12);
    let Geometry::Cylinder { radius, .. } = bit else {
        panic!("the bit is a cylinder")
    };
    assert_eq!(*radius, pathsnap_models::urdf::DRILL_BIT_DIAMETER / 2.0);
    assert_eq!(pathsnap_models::urdf::DRILL_BIT_DIAMETER, 8e-3);
}
