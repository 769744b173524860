//! Nullspace control (3.41)-(3.45) in closed loop.

mod common;

use common::*;
use nalgebra::{Vector3, Vector6};
use pathsnap_control::controller::tcp_acceleration_of;
use pathsnap_control::joint_limits::JointLimitParams;
use pathsnap_control::*;
use pathsnap_plant::{EndStops, PlantConfig, PointWrench};

fn drilling_line(q0: &V7) -> Path {
    let (p, q) = tcp_at(q0);
    line_through("line", p, q * Vector3::z(), 0.2, 0.2, q)
}

#[test]
fn the_nullspace_torque_never_accelerates_the_tcp() {
    let mut p = params(Preset::SnapIn, false);
    p.nullspace.k_pd = 10.0;
    let mut l = Loop::new(
        q_start(),
        p,
        vec![drilling_line(&q_start())],
        Mode::PathFollowing { path: 0 },
    );
    let mut worst = 0.0f64;
    let mut largest = 0.0f64;
    for k in 0..2000 {
        // Excite the nullspace: the rest configuration is far from the start.
        if k == 0 {
            l.ctrl
                .set_rest_configuration(q_start() + V7::from([0.5, 0.0, -0.5, 0.0, 0.4, 0.0, 0.3]))
                .expect("rest");
        }
        l.step(Vector6::zeros());
        let tau_n = V7::from_column_slice(&l.ctrl.signals().tau_n);
        largest = largest.max(tau_n.norm());
        worst = worst.max(tcp_acceleration_of(l.ctrl.data(), &tau_n).norm());
    }
    println!("largest |tau_n| {largest:.3} Nm, largest |J M^-1 tau_n| {worst:.2e}");
    assert!(largest > 1.0, "the nullspace was not excited");
    assert!(worst < 1e-9, "{worst:e}");
}

/// The elbow (joint-4 origin) velocity direction of the self-motion at `q`.
fn elbow_swivel_direction(l: &Loop) -> Vector3<f64> {
    let d = l.ctrl.data();
    let j = d.jacobian;
    let pinv = j.transpose() * (j * j.transpose()).try_inverse().expect("full rank");
    let n = (nalgebra::SMatrix::<f64, 7, 7>::identity() - pinv * j) * V7::from([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    let p = d.link_pos[3];
    let mut v = Vector3::zeros();
    for k in 0..4 {
        let s = d.joint_motion[k];
        v += (Vector3::new(s[0], s[1], s[2]) + Vector3::new(s[3], s[4], s[5]).cross(&p)) * n[k];
    }
    v.normalize()
}

#[test]
fn pushing_the_elbow_moves_the_joints_but_not_the_tcp() {
    // Feedback off (the thesis). The push's task-space share J M^-1 J_elbow^T F is resisted
    // by the path impedance: the TCP deviates by M^d/K of that acceleration, ~0.012 mm per
    // newton with the Path Switch gains; the rest of the push moves the elbow freely. The
    // tangential spring is set (k_par = 1000 N/m instead of 0) so that the TCP is held in all
    // six directions and any TCP motion is the nullspace's fault.
    let mut p = params(Preset::PathSwitch, false);
    p.impedance.stiffness[0] = 1000.0;
    p.impedance.damping[0] = 100.0;
    p.setpoint.xi[0] = 0.2; // where the TCP starts on the line
    let mut l = Loop::new(
        q_start(),
        p,
        vec![drilling_line(&q_start())],
        Mode::PathFollowing { path: 0 },
    );
    l.step(Vector6::zeros());
    let dir = elbow_swivel_direction(&l);
    let elbow0 = l.ctrl.data().link_pos[3];
    let tcp0 = l.out().tcp_pos;
    l.input.point_wrenches[0] = Some(PointWrench {
        link: 3,
        point_in_link: Vector3::zeros(),
        wrench_in_world: Vector6::new(5.0 * dir.x, 5.0 * dir.y, 5.0 * dir.z, 0.0, 0.0, 0.0),
    });
    let mut worst = 0.0f64;
    for _ in 0..3000 {
        l.step(Vector6::zeros());
        worst = worst.max((l.out().tcp_pos - tcp0).norm());
    }
    let elbow_moved = (l.ctrl.data().link_pos[3] - elbow0).norm();
    println!("5 N elbow push: elbow moved {elbow_moved:.4} m, TCP at most {worst:.2e} m");
    assert!(elbow_moved > 0.01, "elbow moved {elbow_moved}");
    assert!(worst < 1e-4, "TCP moved {worst}");
}

#[test]
fn the_barrier_keeps_a_joint_inside_its_limits_and_pd_alone_does_not() {
    // Joint 3 starts 25 deg from its limit; a 30 N elbow push drives the self-motion towards
    // it. The plant's end stops are off, so only the controller can keep the joint inside.
    let mut q0 = q_start();
    q0[2] = 145f64.to_radians();
    let run = |kind: pathsnap_control::params::NullspaceKind, guard: bool| {
        let mut p = params(Preset::SnapIn, false);
        p.nullspace.kind = kind;
        p.joint_limits.enabled = guard;
        let config = PlantConfig {
            end_stops: EndStops {
                enabled: false,
                ..EndStops::default()
            },
            ..PlantConfig::default()
        };
        let mut l = Loop::with_plant_config(q0, p, vec![drilling_line(&q0)], Mode::PathFollowing { path: 0 }, config);
        l.step(Vector6::zeros());
        let mut dir = elbow_swivel_direction(&l);
        // Push the way that increases q3.
        let before = l.out().q[2];
        l.input.point_wrenches[0] = Some(PointWrench {
            link: 3,
            point_in_link: Vector3::zeros(),
            wrench_in_world: Vector6::new(dir.x, dir.y, dir.z, 0.0, 0.0, 0.0),
        });
        for _ in 0..50 {
            l.step(Vector6::zeros());
        }
        if l.out().q[2] < before {
            dir = -dir;
        }
        l.input.point_wrenches[0] = Some(PointWrench {
            link: 3,
            point_in_link: Vector3::zeros(),
            wrench_in_world: Vector6::new(30.0 * dir.x, 30.0 * dir.y, 30.0 * dir.z, 0.0, 0.0, 0.0),
        });
        let mut highest = f64::NEG_INFINITY;
        for _ in 0..4000 {
            let o = l.step(Vector6::zeros());
            highest = highest.max(o.q[2]);
        }
        (highest, l.plant.model().q_max()[2])
    };
    // The nullspace barrier alone (the joint-limit guard off), then PD alone, then PD with
    // the guard that every mode has by default.
    use pathsnap_control::params::NullspaceKind;
    let (barrier, limit) = run(NullspaceKind::PdAndBarrier, false);
    let (pd, _) = run(NullspaceKind::Pd, false);
    let (guarded, _) = run(NullspaceKind::Pd, true);
    println!(
        "q3 limit {:.2} deg: with barrier at most {:.2} deg, PD only {:.2} deg, PD and guard {:.2} deg",
        limit.to_degrees(),
        barrier.to_degrees(),
        pd.to_degrees(),
        guarded.to_degrees()
    );
    assert!(barrier < limit, "the barrier let joint 3 pass its limit");
    assert!(pd > limit, "the push is too weak to show the barrier matters");
    // The guard stops the joint more than a degree short of its limit, where the energy
    // balance of `closest_approach` says it must (its speed entering the zone is below
    // 1 rad/s here, and the push's share of the joint's acceleration far below 300 rad/s^2).
    let bound = JointLimitParams::default().closest_approach(1.0, 300.0);
    assert!(
        limit - guarded > bound.max(1f64.to_radians()),
        "the guard let joint 3 within {:.2} deg of its limit",
        (limit - guarded).to_degrees()
    );
}
