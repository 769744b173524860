//! The Foxglove scene of a recording: the link frames (`/tf`), the static scene of paths, panels
//! and robot geometry (`/scene/static`) and the force arrows at the TCP (`/scene`).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pathsnap_control::rotation::quat_from_matrix;
use pathsnap_models::urdf::{frames, iiwa14_visuals, Geometry};
use pathsnap_models::{forward_kinematics, Data, RobotModel};
use pathsnap_recorder::foxglove::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, Duration, FrameTransform, FrameTransforms, LinePrimitive,
    Point3, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3 as FxVector3,
};

use super::view::{Scene, StepView};

fn fx_quat(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion::new(q.i, q.j, q.k, q.w)
}

fn fx_vec(v: &Vector3<f64>) -> FxVector3 {
    FxVector3::new(v.x, v.y, v.z)
}

/// The frames of the URDF as a tree: `world` -> `iiwa_link_0` -> ... -> `iiwa_link_7` ->
/// `iiwa_link_ee` (-> `tool`) -> `tcp`, each relative to its parent (the joint transforms
/// at the measured q), so a URDF loaded beside the recording attaches to the same frames.
pub(super) fn frame_transforms(model: &RobotModel<7>, data: &mut Data<7>, v: &StepView) -> FrameTransforms {
    forward_kinematics(model, data, &v.out.q);
    let ts = Timestamp::from_secs(v.t);
    let d = &*data;
    let frame = |parent: &str, child: &str, pos: &Vector3<f64>, rot: &Matrix3<f64>| FrameTransform {
        timestamp: ts,
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        translation: fx_vec(pos),
        rotation: fx_quat(&quat_from_matrix(rot)),
    };
    let mut transforms = Vec::with_capacity(12);
    transforms.push(frame(
        frames::WORLD,
        frames::LINKS[0],
        &Vector3::zeros(),
        &Matrix3::identity(),
    ));
    let (mut r_prev, mut p_prev) = (Matrix3::identity(), Vector3::zeros());
    for i in 0..7 {
        let (r, p) = (d.link_rot[i], d.link_pos[i]);
        let rel_r = r_prev.transpose() * r;
        let rel_p = r_prev.transpose() * (p - p_prev);
        transforms.push(frame(frames::LINKS[i], frames::LINKS[i + 1], &rel_p, &rel_r));
        (r_prev, p_prev) = (r, p);
    }
    let id = Matrix3::identity();
    transforms.push(frame(
        frames::LINKS[7],
        frames::FLANGE,
        &model.flange_in_last_link(),
        &id,
    ));
    let tool = model.tool();
    let tcp_parent = if has_tool_link(model) {
        transforms.push(frame(frames::FLANGE, frames::TOOL, &Vector3::zeros(), &id));
        frames::TOOL
    } else {
        frames::FLANGE
    };
    transforms.push(frame(
        tcp_parent,
        frames::TCP,
        &tool.flange_tcp_pos,
        &tool.flange_tcp_rot,
    ));
    FrameTransforms { transforms }
}

/// Whether the URDF has a `tool` link (as [`iiwa14_urdf`] decides).
fn has_tool_link(model: &RobotModel<7>) -> bool {
    let t = model.tool();
    !(t.name == "none" && t.inertia.is_none())
}

fn fx_color(c: [f64; 4]) -> Color {
    Color::rgba(c[0], c[1], c[2], c[3])
}

/// The static scene: the paths (line strips) and panels (boxes) in `world`, and the robot's
/// visual primitives of [`iiwa14_visuals`], each entity locked to its link's frame.
pub(super) fn static_scene(model: &RobotModel<7>, scene: &Scene) -> SceneUpdate {
    let ts = Timestamp::from_secs(0.0);
    let palette = [
        Color::rgb(0.85, 0.2, 0.2),
        Color::rgb(0.2, 0.6, 0.2),
        Color::rgb(0.2, 0.35, 0.85),
        Color::rgb(0.8, 0.6, 0.1),
        Color::rgb(0.6, 0.2, 0.7),
    ];
    let mut entities = Vec::new();
    for (i, (name, pts)) in scene.path_names.iter().zip(&scene.path_points).enumerate() {
        let points = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        entities.push(SceneEntity {
            timestamp: ts,
            frame_id: frames::WORLD.into(),
            id: format!("path/{name}"),
            lines: vec![LinePrimitive::strip(points, 0.003, palette[i % palette.len()])],
            ..SceneEntity::default()
        });
    }
    for (i, p) in scene.panels.iter().enumerate() {
        let n = Vector3::from(p.normal);
        let u = Vector3::from(p.u_axis);
        let v = n.cross(&u);
        let rot = quat_from_matrix(&Matrix3::from_columns(&[u, v, n]));
        // The box's centre is half a thickness behind the front surface.
        let c = Vector3::from(p.center) - 0.5 * p.thickness * n;
        entities.push(SceneEntity {
            timestamp: ts,
            frame_id: frames::WORLD.into(),
            id: format!("panel/{}", i + 1),
            cubes: vec![CubePrimitive {
                pose: Pose::new(fx_vec(&c), fx_quat(&rot)),
                size: FxVector3::new(p.size[0], p.size[1], p.thickness),
                color: Color::rgba(0.82, 0.68, 0.45, 0.8),
            }],
            ..SceneEntity::default()
        });
    }
    for link in iiwa14_visuals(model) {
        let mut e = SceneEntity {
            timestamp: ts,
            frame_id: link.frame.into(),
            id: format!("robot/{}", link.frame),
            frame_locked: true,
            ..SceneEntity::default()
        };
        for sh in &link.shapes {
            let pose = Pose::new(
                fx_vec(&sh.position),
                fx_quat(&UnitQuaternion::from_rotation_matrix(&sh.rotation)),
            );
            let color = fx_color(sh.color);
            match sh.geometry {
                Geometry::Box { size } => e.cubes.push(CubePrimitive {
                    pose,
                    size: FxVector3::new(size[0], size[1], size[2]),
                    color,
                }),
                Geometry::Cylinder { radius, length } => e.cylinders.push(CylinderPrimitive {
                    pose,
                    size: FxVector3::new(2.0 * radius, 2.0 * radius, length),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color,
                }),
                Geometry::Sphere { radius } => e.spheres.push(SpherePrimitive {
                    pose,
                    size: FxVector3::new(2.0 * radius, 2.0 * radius, 2.0 * radius),
                    color,
                }),
            }
        }
        entities.push(e);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// Force arrows at the TCP: operator (blue), drill (brown), estimated (green); 1 cm per 2 N,
/// ending at the TCP and pointing along the force.
pub(super) fn arrows(v: &StepView) -> SceneUpdate {
    let ts = Timestamp::from_secs(v.t);
    let tip = v.out.tcp_pos;
    let arrow = |f: Vector3<f64>, color: Color| -> Option<ArrowPrimitive> {
        let n = f.norm();
        if n < 0.5 {
            return None;
        }
        let len = 0.005 * n;
        let dir = f / n;
        let rot = UnitQuaternion::rotation_between(&Vector3::x(), &dir)
            .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
        Some(ArrowPrimitive {
            pose: Pose::new(fx_vec(&(tip - dir * len)), fx_quat(&rot)),
            shaft_length: 0.8 * len,
            shaft_diameter: 0.004,
            head_length: 0.2 * len,
            head_diameter: 0.01,
            color,
        })
    };
    let v3 = |w: &[f64]| Vector3::new(w[0], w[1], w[2]);
    let entities = [
        (
            "force/operator",
            v3(v.operator.total.as_slice()),
            Color::rgb(0.1, 0.4, 0.9),
        ),
        ("force/drill", v3(v.drill.wrench.as_slice()), Color::rgb(0.6, 0.35, 0.1)),
        ("force/estimated", v3(&v.signals.f_est), Color::rgb(0.1, 0.75, 0.2)),
    ]
    .into_iter()
    .map(|(id, f, color)| SceneEntity {
        timestamp: ts,
        frame_id: frames::WORLD.into(),
        id: id.into(),
        lifetime: Duration::from_secs(0.0),
        arrows: arrow(f, color).into_iter().collect(),
        ..SceneEntity::default()
    })
    .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}
