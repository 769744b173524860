//! The transition's boundary conditions and its tracking controller (Section 4.2.2): the start
//! (4.47)-(4.49) matched to the path controller at t0, a start matched to any previous torque
//! (a mode change onto a path), the end (4.57)-(4.62) on the new path, and the trajectory
//! tracking controller's virtual input (4.44).

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::params::ControllerParams;
use crate::path::Path;
use crate::path_coordinates::PathState;
use crate::rotation::quat_error;
use crate::transition::{rotation_with_error, Boundary, Shape, Transition};

/// The trajectory's start (4.47)-(4.49) matching the path controller of the active path at t0:
/// with diagonal impedances and `J J_hat^+ = blockdiag(B^-1, I)` (4.15) each line decouples.
/// `f_t`, `f_r` are the feedback wrench terms (zero without feedback).
///
/// For [`Shape::JerkMatched`] the jerk and angular jerk at t0 are chosen so that the time
/// derivative of the trajectory controller's virtual input equals the path controller's, both
/// evaluated by central differences along the TCP's motion with the acceleration `xdd` (the
/// commanded task acceleration plus, without feedback, the observed external force's share).
#[allow(clippy::too_many_arguments)]
pub fn start_boundary(
    path: &Path,
    st: &PathState,
    p: &ControllerParams,
    y: &Vector3<f64>,
    y_dot: &Vector3<f64>,
    tcp_rot: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    xdd: &Vector6<f64>,
    f_t: &Vector3<f64>,
    f_r: &Vector3<f64>,
    xi_d_par: Option<f64>,
) -> Boundary {
    let (m, d, k) = (&p.impedance.mass, &p.impedance.damping, &p.impedance.stiffness);
    let (mk, dk, kk) = (
        &p.switch.trajectory.mass,
        &p.switch.trajectory.damping,
        &p.switch.trajectory.stiffness,
    );
    let sp = &p.setpoint;
    let e = crate::path_coordinates::path_error(st, &Vector3::from(sp.xi), xi_d_par, path.is_closed(), path.length());
    let ed = st.xi_dot - Vector3::from(sp.xi_dot);
    let spring = st.b_inv(&Vector3::from_fn(|i, _| k[i] / m[i] * e[i]));
    let damper = st.b_inv(&Vector3::from_fn(|i, _| d[i] / m[i] * ed[i]));
    let f_hat = st.b_inv_t(f_t);
    let ff = st.b_inv(&(Vector3::from(sp.xi_ddot) - st.bdot_ydot + Vector3::from_fn(|i, _| f_hat[i] / m[i])));
    let pos = y - Vector3::from_fn(|i, _| mk[i] / kk[i] * spring[i]);
    let vel = y_dot - Vector3::from_fn(|i, _| mk[i] / dk[i] * damper[i]);
    let acc = ff - Vector3::from_fn(|i, _| f_t[i] / mk[i]);
    let eps_k = Vector3::from_fn(|i, _| mk[3 + i] / kk[3 + i] * k[3 + i] / m[3 + i] * st.eps[i]);
    let dw = omega - st.omega_d;
    let omega_k = omega - Vector3::from_fn(|i, _| mk[3 + i] / dk[3 + i] * d[3 + i] / m[3 + i] * dw[i]);
    // omega_D_dot with the path controller's commanded tangential acceleration (v_xi, (3.38)).
    let v_xi_par = sp.xi_ddot[0] + (f_hat[0] - d[0] * ed[0] - k[0] * e[0]) / m[0];
    let omega_dot_k = st.omega_d_dot
        + st.omega_d_per_xi_ddot * v_xi_par
        + Vector3::from_fn(|i, _| f_r[i] / m[3 + i] - f_r[i] / mk[3 + i]);
    let rot = rotation_with_error(tcp_rot, &eps_k);
    let mut b = Boundary {
        pos,
        vel,
        acc,
        rot,
        omega: omega_k,
        omega_dot: omega_dot_k,
        jerk: Vector3::zeros(),
        omega_ddot: Vector3::zeros(),
    };
    if p.switch.shape == Shape::JerkMatched {
        let h = 1e-4;
        let ydd = Vector3::new(xdd[0], xdd[1], xdd[2]);
        let wd = Vector3::new(xdd[3], xdd[4], xdd[5]);
        let shifted = |sgn: f64| {
            let dt = sgn * h;
            let ys = y + dt * y_dot + 0.5 * dt * dt * ydd;
            let yds = y_dot + dt * ydd;
            let ws = omega + dt * wd;
            let qs = UnitQuaternion::from_scaled_axis(dt * omega + 0.5 * dt * dt * wd) * tcp_rot;
            let sts = crate::path_coordinates::path_state(path, &ys, &yds, &qs, Some(st.projection.theta));
            let (vt, vw) =
                crate::impedance::virtual_input(&sts, p, &ws, f_t, f_r, path.is_closed(), path.length(), xi_d_par);
            // The trajectory controller's input without the (unknown) jerk terms.
            let ks = b.pos + dt * b.vel + 0.5 * dt * dt * b.acc;
            let kds = b.vel + dt * b.acc;
            let wks = b.omega + dt * b.omega_dot;
            let qks = UnitQuaternion::from_scaled_axis(dt * b.omega + 0.5 * dt * dt * b.omega_dot) * b.rot;
            let eps = quat_error(&qs, &qks);
            let gt = Vector3::from_fn(|i, _| (f_t[i] - dk[i] * (yds[i] - kds[i]) - kk[i] * (ys[i] - ks[i])) / mk[i]);
            let gr = Vector3::from_fn(|i, _| (f_r[i] - dk[3 + i] * (ws[i] - wks[i]) - kk[3 + i] * eps[i]) / mk[3 + i]);
            (vt - gt, vw - gr)
        };
        let (tp, rp) = shifted(1.0);
        let (tm, rm) = shifted(-1.0);
        b.jerk = (tp - tm) / (2.0 * h);
        b.omega_ddot = (rp - rm) / (2.0 * h);
    }
    b
}

/// The trajectory's end (4.57)-(4.62): on the new path at `theta`, moving with the desired
/// tangential speed and acceleration of the setpoint.
pub fn end_boundary(path: &Path, theta: f64, p: &ControllerParams) -> Boundary {
    let s = path.sample(theta);
    let (v, a) = (p.setpoint.xi_dot[0], p.setpoint.xi_ddot[0]);
    let speed = s.d1.norm();
    let theta_dot = v / speed;
    // xi_par_ddot = |sigma'| theta_ddot + (e_par . sigma'') theta_dot^2.
    let theta_ddot = (a - s.e_par.dot(&s.d2) * theta_dot * theta_dot) / speed;
    Boundary {
        pos: s.pos,
        vel: s.e_par * v,
        acc: s.de_par * theta_dot * v + s.e_par * a,
        rot: s.rot,
        omega: s.w * theta_dot,
        omega_dot: s.dw * theta_dot * theta_dot + s.w * theta_ddot,
        jerk: Vector3::zeros(),
        omega_ddot: Vector3::zeros(),
    }
}

/// The trajectory-tracking virtual input of (4.44) in Cartesian form.
#[allow(clippy::too_many_arguments)]
pub fn tracking_input(
    traj: &Transition,
    t: f64,
    p: &ControllerParams,
    y: &Vector3<f64>,
    y_dot: &Vector3<f64>,
    tcp_rot: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    f_t: &Vector3<f64>,
    f_r: &Vector3<f64>,
) -> (Vector6<f64>, crate::transition::TrajectoryPoint) {
    let k = traj.eval(t);
    let imp = &p.switch.trajectory;
    let eps = quat_error(tcp_rot, &k.rot);
    let ep = y - k.pos;
    let ev = y_dot - k.vel;
    let ew = omega - k.omega;
    let v = Vector6::from_fn(|i, _| {
        if i < 3 {
            k.acc[i] + (f_t[i] - imp.damping[i] * ev[i] - imp.stiffness[i] * ep[i]) / imp.mass[i]
        } else {
            let j = i - 3;
            k.omega_dot[j] + (f_r[j] - imp.damping[i] * ew[j] - imp.stiffness[i] * eps[j]) / imp.mass[i]
        }
    });
    (v, k)
}

/// The start of a transition that enters a path from whatever controlled the robot before (a
/// mode change): only the task acceleration `acc` (`[y_ddot; omega_dot]`) that the previous
/// torque commands is known, not how a spring, a damper and a feed-forward made it up. The
/// start puts all of it into the trajectory controller's spring, as (4.47) does for the path
/// controller's spring: the reference moves with the TCP (`kappa_dot = y_dot`,
/// `kappa_ddot = 0`) and is offset so that (4.44) gives `acc` at t0,
///
/// `kappa = y + K^-1 (M acc - f)`,  `eps_K = K_r^-1 (f_r - M_r omega_dot)`,
///
/// with the fed-back wrench `f` (zero without feedback). So the torque matches the previous one
/// in the task space (the nullspace part is carried over by the hand-over blend,
/// [`crate::handover`]) and a force the previous law held, an operator's pull say, stays held
/// by the spring's preload instead of accelerating the TCP until the spring catches up; the
/// preload relaxes as the reference moves on to the path.
pub fn matched_start(tcp: &crate::impedance::Tcp, acc: &Vector6<f64>, p: &ControllerParams) -> Boundary {
    let (mk, kk) = (&p.switch.trajectory.mass, &p.switch.trajectory.stiffness);
    let pos = tcp.pos + Vector3::from_fn(|i, _| (mk[i] * acc[i] - tcp.f_t[i]) / kk[i]);
    let eps = Vector3::from_fn(|i, _| (tcp.f_r[i] - mk[3 + i] * acc[3 + i]) / kk[3 + i]);
    Boundary {
        pos,
        vel: tcp.vel,
        acc: Vector3::zeros(),
        rot: rotation_with_error(&tcp.rot, &eps),
        omega: tcp.omega,
        omega_dot: Vector3::zeros(),
        jerk: Vector3::zeros(),
        omega_ddot: Vector3::zeros(),
    }
}
