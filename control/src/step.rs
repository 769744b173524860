//! One control step, the sequence of the thesis's blocks (the list in [`crate::controller`]):
//! model terms and the pseudoinverse, the observer, the fed-back wrench, the mode's law, the
//! nullspace term, the joint guard, the hand-over blend, the limits. [`run`] works on the
//! state it is given; [`crate::controller::Controller::step`] gives it a copy and commits it
//! only when the step succeeded.

use nalgebra::{SMatrix, SVector, Vector3, Vector6};
use pathsnap_models::{compute_all_terms, gravity_regressor, Data};

use crate::error::ControlError;
use crate::feedback::{apparent_mass_range, passive_band, FeedbackState};
use crate::impedance::Tcp;
use crate::joint_limits::guard_torque;
use crate::mode::Mode;
use crate::nullspace::{nullspace_input, project};
use crate::path_switch::BeliefForce;
use crate::pseudoinverse::{pseudoinverse, Pseudoinverse};
use crate::state::{ControllerState, StepContext, Workspace};

/// Sensor values for one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerInput<const N: usize> {
    /// Measured joint positions \[rad\].
    pub q: SVector<f64, N>,
    /// Measured joint velocities [rad/s].
    pub qd: SVector<f64, N>,
    /// Measured external joint torques \[Nm\] (used only with feedback on).
    pub tau_ext: SVector<f64, N>,
}

impl<const N: usize> Default for ControllerInput<N> {
    /// At rest at the zero position, no external torque.
    fn default() -> Self {
        let zero = SVector::zeros();
        Self {
            q: zero,
            qd: zero,
            tau_ext: zero,
        }
    }
}

/// The step's measured external wrench, what the laws feed back, and the force estimate.
struct Forces<const N: usize> {
    /// `[force; torque]` the impedance laws see (zero without feedback).
    wrench: Vector6<f64>,
    /// The joint torque the law cancels (zero without feedback).
    tau: SVector<f64, N>,
}

/// The steps 1-8 of the module docs on the state `st`.
pub(crate) fn run<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &mut Workspace<N>,
    st: &mut ControllerState<N>,
    input: &ControllerInput<N>,
) -> Result<(), ControlError> {
    let p = ctx.params;
    let dt = p.sample_time;
    let (q, qd) = (input.q, input.qd);
    if st.q_rest.is_none() {
        st.q_rest = Some(q);
    }
    // 1. Model terms and the pseudoinverse.
    compute_all_terms(ctx.model, &mut ws.data, &q, &qd);
    if let Some(pi) = ctx.gravity {
        gravity_regressor(ctx.model, &mut ws.data, &q, &mut ws.regressor);
        ws.data.gravity = ws.regressor.torques(pi);
    }
    let pinv = pseudoinverse(&ws.data.jacobian, &p.pseudoinverse).ok_or_else(|| {
        ControlError::invalid(
            "input.q",
            format!("{:?}", q.as_slice()),
            "a configuration with a finite Jacobian",
        )
    })?;
    // 2. The observer with the torque commanded over the last period.
    let belief = estimate(ctx, ws, st, &pinv, &qd);
    // Cholesky factor of M, for the apparent mass and the entry's matched acceleration.
    let mut chol = SMatrix::<f64, N, N>::zeros();
    let chol_ok = pathsnap_models::cholesky(&ws.data.mass_matrix, &mut chol).is_ok();
    // 3. The fed-back external wrench.
    let f_ext: Vector6<f64> = pinv.pinv.transpose() * input.tau_ext;
    let forces = feedback(ctx, ws, st, &input.tau_ext, &f_ext, chol_ok.then_some(&chol));
    let tcp = Tcp::of(&ws.data, &forces.wrench);
    let s = &mut st.signals;
    s.f_ext = f_ext.into();
    s.manipulability = pinv.manipulability;
    s.lambda_sq = pinv.lambda_sq;
    s.tcp_pos = tcp.pos.into();
    s.tcp_quat = crate::rotation::quat_to_wxyz(&tcp.rot);
    s.active = None;
    s.mode = Some(ctx.mode);
    // 4.-5. The mode's law.
    let tau_law = match ctx.mode {
        Mode::GravityCompensation => {
            let s = &mut st.signals;
            s.v = [0.0; 6];
            (s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r) = (0.0, 0.0, 0.0, 1.0, 1.0);
            crate::gravity_comp::torque(&ws.data, &qd, &tcp, &p.gravity_comp)
        }
        mode => {
            let v = match mode {
                Mode::SnapIn => crate::snap_in::step(ctx, ws, st, &tcp),
                Mode::OrientationSnap => crate::orientation_snap::step(ctx, ws, st, &tcp),
                _ => {
                    let acc_prev = if st.switch.start.is_some() && chol_ok {
                        commanded_acceleration(&ws.data, &chol, &qd, st.last_tau.as_ref(), &forces.tau)
                    } else {
                        Vector6::zeros()
                    };
                    crate::path_switch::step(ctx, ws, st, &q, &tcp, &acc_prev, &belief)
                }
            };
            st.signals.v = v.into();
            let d = &ws.data;
            let q_rest = st.q_rest.unwrap_or(q);
            let v_n = nullspace_input(&q, &qd, &q_rest, ctx.model.q_min(), ctx.model.q_max(), &p.nullspace);
            let tau_n = d.mass_matrix * project(&d.jacobian, &pinv.pinv, &v_n);
            st.signals.tau_n.copy_from_slice(tau_n.as_slice());
            let qdd = pinv.pinv * (v - d.jdot_qdot);
            d.coriolis * qd + d.gravity + d.mass_matrix * qdd + tau_n - forces.tau
        }
    };
    // 6. The joint guard.
    let d = &ws.data;
    let tau_lim = guard_torque(
        &d.mass_matrix,
        &q,
        &qd,
        ctx.model.q_min(),
        ctx.model.q_max(),
        ctx.model.qd_max(),
        ctx.model.tau_max(),
        &p.joint_limits,
    );
    st.signals.tau_limit.copy_from_slice(tau_lim.as_slice());
    let tau_law = tau_law + tau_lim;
    // 7. The hand-over blend.
    let mut tau = st
        .handover
        .apply(st.time, dt, &tau_law, st.last_tau.as_ref(), &p.handover);
    st.signals.handover_weight = st.handover.weight(st.time);
    // 8. Rate limit, torque limits, finiteness.
    if let (Some(limit), Some(last)) = (p.torque_rate_limit, st.last_tau) {
        tau = SVector::from_fn(|i, _| last[i] + (tau[i] - last[i]).clamp(-limit, limit));
    }
    if p.torque_saturation {
        let max = ctx.model.tau_max();
        tau = SVector::from_fn(|i, _| tau[i].clamp(-max[i], max[i]));
    }
    if !tau.iter().all(|x| x.is_finite()) {
        return Err(ControlError::invalid(
            "tau",
            "non-finite",
            "finite torques (the step was rejected)",
        ));
    }
    st.tau = tau;
    st.last_tau = Some(tau);
    st.last_q = Some(q);
    st.prev_twist = Some(ws.data.tcp_twist);
    st.time += dt;
    st.signals.t = st.time;
    Ok(())
}

/// The momentum observer (4.25), the TCP wrench estimate (4.27) with the optional low-pass,
/// and the force the belief system takes (threshold and deadband, Section 4.2.1).
fn estimate<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &Workspace<N>,
    st: &mut ControllerState<N>,
    pinv: &Pseudoinverse<N>,
    qd: &SVector<f64, N>,
) -> BeliefForce {
    let p = ctx.params;
    let dt = p.sample_time;
    let d = &ws.data;
    let tau_prev = st.last_tau.unwrap_or_else(SVector::zeros);
    let tau_est = st.observer.update(
        p.observer.gain,
        dt,
        &d.mass_matrix,
        &d.coriolis,
        &d.gravity,
        qd,
        &tau_prev,
    );
    let mut f_est: Vector6<f64> = pinv.pinv.transpose() * tau_est;
    let op = p.observer;
    if let Some(hz) = op.lowpass_hz {
        let a = 1.0 - (-std::f64::consts::TAU * hz * dt).exp();
        let w = &mut st.observer.wrench_filtered;
        *w += a * (f_est - *w);
        f_est = *w;
    }
    let f_t = Vector3::new(f_est[0], f_est[1], f_est[2]);
    let f_mag = (f_t.norm() - op.deadband).max(0.0);
    let valid = f_mag > op.force_threshold;
    st.signals.f_est = f_est.into();
    st.signals.f_est_valid = valid;
    BeliefForce {
        force: if f_t.norm() > 0.0 {
            f_t * (f_mag / f_t.norm())
        } else {
            f_t
        },
        valid,
    }
}

/// What the laws feed back: nothing without feedback; with it the measured wrench,
/// low-passed within the passivity bounds ([`crate::feedback`]).
fn feedback<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &Workspace<N>,
    st: &mut ControllerState<N>,
    tau_ext: &SVector<f64, N>,
    f_ext: &Vector6<f64>,
    chol: Option<&SMatrix<f64, N, N>>,
) -> Forces<N> {
    let p = ctx.params;
    if !p.tau_ext_feedback || ctx.mode == Mode::GravityCompensation {
        st.feedback_force = FeedbackState::default();
        st.feedback_torque = FeedbackState::default();
        return Forces {
            wrench: Vector6::zeros(),
            tau: SVector::zeros(),
        };
    }
    if !p.feedback.passive {
        return Forces {
            wrench: *f_ext,
            tau: *tau_ext,
        };
    }
    let j = &ws.data.jacobian;
    let j_t = j.fixed_rows::<3>(0).into_owned();
    let j_r = j.fixed_rows::<3>(3).into_owned();
    let (range_t, range_r) = match chol {
        Some(l) => (apparent_mass_range(l, &j_t), apparent_mass_range(l, &j_r)),
        None => ((f64::INFINITY, f64::INFINITY), (f64::INFINITY, f64::INFINITY)),
    };
    let imp = &p.impedance;
    let traj = &p.switch.trajectory;
    let sp = &p.snap;
    let in_transition = st.switch.transition.is_some();
    // The (M, D, K) triples the mode's law uses: path impedance, trajectory tracking, free
    // motion (`nu (f / m_free - D_dam v)`: mass m_free, damping m_free D_dam, no spring).
    let pairs = |r: usize| {
        let path = (imp.mass[r], imp.damping[r], imp.stiffness[r]);
        let tracking = (traj.mass[r], traj.damping[r], traj.stiffness[r]);
        let (m_free, d_dam) = if r < 3 {
            (sp.free_mass_t, sp.d_dam_t[r])
        } else {
            (sp.free_inertia_r, sp.d_dam_r[r - 3])
        };
        let free = (m_free, m_free * d_dam, 0.0);
        match ctx.mode {
            Mode::PathFollowing { .. } | Mode::PathSwitch if in_transition => [Some(tracking), None],
            Mode::PathFollowing { .. } | Mode::PathSwitch => [Some(path), Some(tracking)],
            Mode::SnapIn => [Some(path), Some(free)],
            Mode::OrientationSnap if r >= 3 => [Some(path), Some(free)],
            _ => [Some(free), None],
        }
        .into_iter()
        .flatten()
    };
    let cap = std::f64::consts::TAU * p.feedback.max_cutoff_hz;
    let (_, hi_t) = passive_band(range_t.0, range_t.1, (0..3).flat_map(pairs));
    let (lo_r, _) = passive_band(range_r.0, range_r.1, (3..6).flat_map(pairs));
    let w_t = hi_t.min(cap);
    let w_r = lo_r;
    let f_t = Vector3::new(f_ext[0], f_ext[1], f_ext[2]);
    let f_r = Vector3::new(f_ext[3], f_ext[4], f_ext[5]);
    let dt = p.sample_time;
    let ff_t = st.feedback_force.filter(&f_t, w_t, dt);
    let ff_r = if w_r > 0.0 {
        st.feedback_torque.filter(&f_r, w_r, dt)
    } else {
        st.feedback_torque = FeedbackState::default();
        f_r
    };
    let wrench = crate::impedance::stack(&ff_t, &ff_r);
    Forces {
        wrench,
        tau: tau_ext - j_t.transpose() * (f_t - ff_t) - j_r.transpose() * (f_r - ff_r),
    }
}

/// The TCP acceleration `[y_ddot; omega_dot] = J M^-1 (tau - n + tau_fb) + Jdot qdot` that the
/// last torque commands at this state (`tau = n` before the first step).
fn commanded_acceleration<const N: usize>(
    d: &Data<N>,
    chol: &SMatrix<f64, N, N>,
    qd: &SVector<f64, N>,
    last: Option<&SVector<f64, N>>,
    tau_fb: &SVector<f64, N>,
) -> Vector6<f64> {
    let n = d.coriolis * qd + d.gravity;
    let mut x = last.map_or_else(SVector::zeros, |t| t - n) + tau_fb;
    pathsnap_models::cholesky_solve(chol, &mut x);
    d.jacobian * x + d.jdot_qdot
}
