//! The modes that hold the TCP on a path: path following (Chapter 3) and the Path Switch
//! (Section 4.2).
//!
//! The TCP follows the active path; in the Path Switch the momentum observer's force estimate
//! drives the belief system through the candidate search; a belief above `b_th` starts a
//! transition (TTC) whose boundary conditions at t0 match the path controller's torque
//! (4.47)-(4.49); at t1 the new path's controller takes over.
//!
//! Entering either mode at run time from anywhere else (gravity compensation, Snap-In,
//! Orientation Snap, another path) starts the same way the Path Switch reaches a path: a
//! transition from the TCP's current pose and twist to the closest point of the target path,
//! its start matched to the torque commanded before ([`crate::boundary::matched_start`]). A
//! controller constructed in one of these modes starts its path controller directly when the
//! TCP is on the path ([`DIRECT_START_DISTANCE`]), else with the same entry from rest.
//!
//! The reachability check of a switch's target runs a few inverse-kinematics iterations per
//! step ([`crate::reachability`]); the active path controller runs meanwhile.

use nalgebra::{SVector, Vector3, Vector6};

use crate::boundary::{end_boundary, matched_start, start_boundary, tracking_input};
use crate::candidates::constrained_closest;
use crate::impedance::{stack, virtual_input, Tcp};
use crate::mode::Mode;
use crate::params::ControllerParams;
use crate::path::Path;
use crate::reachability::{IkSearch, Reach, IK_ITERATIONS_PER_STEP};
pub use crate::signals::SwitchEvent;
use crate::state::{update_path, ControllerState, StepContext, Workspace};
pub use crate::switch_state::{Start, SwitchState};
use crate::transition::{duration, Transition};

/// Farthest distance \[m\] and rotation error (`||eps||`) from the path at which a controller
/// constructed in a path-holding mode starts its path controller directly (1 cm: 10 N of
/// spring at the Path Switch's 1000 N/m; 0.05: 3 deg).
pub const DIRECT_START_DISTANCE: f64 = 0.01;
/// See [`DIRECT_START_DISTANCE`].
pub const DIRECT_START_ROTATION: f64 = 0.05;

/// The belief update of one step (4.32)-(4.38). `f_t` is the estimated TCP force, `valid`
/// whether it passed the threshold; `distances` the unconstrained distances to every path.
#[allow(clippy::too_many_arguments)]
pub fn update_beliefs(
    st: &mut SwitchState,
    paths: &[Path],
    y: &Vector3<f64>,
    f_t: &Vector3<f64>,
    valid: bool,
    distances: impl Fn(usize) -> f64,
    p: &ControllerParams,
    dt: f64,
) {
    let sw = &p.switch;
    let n = paths.len();
    let cos_phi = sw.phi_deg.to_radians().cos();
    let mut d_min = f64::INFINITY;
    for (i, path) in paths.iter().enumerate() {
        st.candidates[i] = None;
        st.switching_force[i] = Vector3::zeros();
        if valid && i != st.active {
            let e_f = f_t / f_t.norm();
            st.candidates[i] = constrained_closest(path, y, &e_f, cos_phi);
            if let Some(c) = st.candidates[i] {
                d_min = d_min.min(c.distance);
            }
        }
    }
    if valid && d_min.is_finite() {
        // Force-based update (4.36)-(4.38).
        for i in 0..n {
            if let Some(c) = st.candidates[i] {
                st.switching_force[i] = sw.f_h_t * (c.point - y) / d_min.max(1e-9);
            }
            st.mismatch[i] = (f_t - st.switching_force[i]).norm();
            st.bhat[i] = -sw.eps_f * st.mismatch[i];
        }
    } else {
        // Distance-based update (4.34).
        for i in 0..n {
            st.mismatch[i] = 0.0;
            st.bhat[i] = -sw.eps_d * distances(i);
        }
    }
    st.beliefs.update(dt, &st.bhat);
}

/// The observer's force estimate as the belief system takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeliefForce {
    /// The estimated TCP force after the deadband \[N\].
    pub force: Vector3<f64>,
    /// Whether it passes the threshold (Section 4.2.1).
    pub valid: bool,
}

/// The path controller's virtual input for path `i` (zero before its first state).
pub(crate) fn path_input<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &Workspace<N>,
    st: &ControllerState<N>,
    i: usize,
    tcp: &Tcp,
) -> Vector6<f64> {
    let Some(ps) = ws.states[i] else {
        return Vector6::zeros();
    };
    let path = &ctx.paths[i];
    let (vt, vw) = virtual_input(
        &ps,
        ctx.params,
        &tcp.omega,
        &tcp.f_t,
        &tcp.f_r,
        path.is_closed(),
        path.length(),
        st.xi_par_d[i],
    );
    stack(&vt, &vw)
}

/// One step of a path-holding mode ([`Mode::PathFollowing`] or [`Mode::PathSwitch`]): the
/// Cartesian virtual input. `acc_prev` is the TCP acceleration the last torque commands
/// (for a matched entry), `q` the measured joints.
pub(crate) fn step<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &mut Workspace<N>,
    st: &mut ControllerState<N>,
    q: &SVector<f64, N>,
    tcp: &Tcp,
    acc_prev: &Vector6<f64>,
    belief: &BeliefForce,
) -> Vector6<f64> {
    let p = ctx.params;
    let t = st.time;
    let switching = ctx.mode == Mode::PathSwitch;
    // Path states: every path in the Path Switch (the belief system needs the distances),
    // the followed one in path following.
    match ctx.mode {
        Mode::PathFollowing { path } => {
            update_path(ctx, ws, st, path, tcp);
        }
        _ => {
            for i in 0..ctx.paths.len() {
                update_path(ctx, ws, st, i, tcp);
            }
        }
    }
    if let Some(start) = st.switch.start.take() {
        begin(ctx, ws, st, start, tcp, acc_prev);
    }
    let v = if let Some((traj, to)) = st.switch.transition {
        if t >= traj.t1() {
            // Hand over to the new path's controller; its tangential set point starts where
            // the TCP is (Section 4.2.2).
            let sw = &mut st.switch;
            sw.active = to;
            sw.transition = None;
            sw.beliefs.reset_to(to);
            sw.refused = None;
            sw.push_event(if sw.entering {
                SwitchEvent::Entered { t, path: to }
            } else {
                SwitchEvent::Completed { t, path: to }
            });
            sw.entering = false;
            st.xi_par_d[to] = ws.states[to].map(|s| s.xi[0]);
            st.handover.request();
            path_input(ctx, ws, st, to, tcp)
        } else {
            let (v, k) = tracking_input(
                &traj, t, p, &tcp.pos, &tcp.vel, &tcp.rot, &tcp.omega, &tcp.f_t, &tcp.f_r,
            );
            st.signals.kappa_pos = k.pos.into();
            st.signals.kappa_quat = crate::rotation::quat_to_wxyz(&k.rot);
            st.signals.transition_progress = ((t - traj.t0) / traj.duration).clamp(0.0, 1.0);
            v
        }
    } else {
        let active = st.switch.active;
        if switching {
            let sig = &st.signals.paths;
            update_beliefs(
                &mut st.switch,
                ctx.paths,
                &tcp.pos,
                &belief.force,
                belief.valid,
                |i| sig[i].d_t,
                p,
                p.sample_time,
            );
        }
        let v = path_input(ctx, ws, st, active, tcp);
        if switching {
            consider_switch(ctx, ws, st, q, tcp, active);
        }
        v
    };
    st.switch.following = if st.switch.transition.is_none() {
        Some(st.switch.active)
    } else {
        None
    };
    write_signals(ctx, st);
    v
}

/// The first step of a path-holding mode: choose the path (its own in path following, the
/// closest in the Path Switch) and, when entering from elsewhere, plan the entry transition.
fn begin<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &Workspace<N>,
    st: &mut ControllerState<N>,
    start: Start,
    tcp: &Tcp,
    acc_prev: &Vector6<f64>,
) {
    let target = match ctx.mode {
        Mode::PathFollowing { path } => path,
        _ => (0..ctx.paths.len())
            .min_by(|&a, &b| st.signals.paths[a].d_t.total_cmp(&st.signals.paths[b].d_t))
            .unwrap_or(0),
    };
    let sw = &mut st.switch;
    let continuing = sw.following == Some(target) && sw.transition.is_none();
    sw.active = target;
    sw.beliefs.reset_to(target);
    sw.refused = None;
    sw.planning = None;
    if continuing {
        return;
    }
    sw.transition = None;
    sw.entering = false;
    st.xi_par_d[target] = None;
    let Some(ps) = ws.states[target] else { return };
    // A controller that starts in the mode starts its path controller at once, when the TCP
    // is on the path (the path controller's spring then pulls by little); from farther away
    // it enters like after a mode change, from rest.
    if start == Start::Direct && ps.d_t <= DIRECT_START_DISTANCE && ps.d_r <= DIRECT_START_ROTATION {
        return;
    }
    let p = ctx.params;
    let t = st.time;
    let start = matched_start(tcp, acc_prev, p);
    let end = end_boundary(&ctx.paths[target], ps.projection.theta, p);
    let dur = transition_duration(tcp, &end, p);
    let traj = Transition::plan(t, dur, &start, &end, p.switch.shape);
    set_kappa(st, &traj, t);
    let sw = &mut st.switch;
    sw.transition = Some((traj, target));
    sw.entering = true;
    sw.push_event(SwitchEvent::Entering {
        t0: t,
        t1: t + dur,
        to: target,
    });
}

/// A non-active belief above the threshold checks its target's reachability (a few IK
/// iterations per step) and then starts a transition.
fn consider_switch<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &mut Workspace<N>,
    st: &mut ControllerState<N>,
    q: &SVector<f64, N>,
    tcp: &Tcp,
    active: usize,
) {
    let p = ctx.params;
    let t = st.time;
    let sw = &mut st.switch;
    let winner = sw.beliefs.leader();
    if let Some(r) = sw.refused {
        if sw.beliefs.b[r] <= p.switch.b_th {
            sw.refused = None;
        }
    }
    if sw.planning.is_none() {
        if winner == active || sw.beliefs.b[winner] <= p.switch.b_th || sw.refused == Some(winner) {
            return;
        }
        let Some(st_to) = ws.states[winner] else { return };
        // The target point: the constrained closest point if the push found one, else the
        // unconstrained projection.
        let theta = sw.candidates[winner].map_or(st_to.projection.theta, |c| c.theta);
        sw.planning = Some((winner, theta));
        st.ik = IkSearch::new(ctx.model, q);
    }
    let Some((to, theta)) = sw.planning else { return };
    let end = end_boundary(&ctx.paths[to], theta, p);
    let reach = if p.switch.check_reachability {
        st.ik
            .iterate(ctx.model, &mut ws.ik_data, &end.pos, &end.rot, IK_ITERATIONS_PER_STEP)
    } else {
        Reach::Reachable
    };
    match reach {
        Reach::Pending => {}
        Reach::Unreachable => {
            sw.planning = None;
            sw.push_event(SwitchEvent::Refused { t, to });
            sw.refused = Some(to);
        }
        Reach::Reachable => {
            sw.planning = None;
            start_switch(ctx, ws, st, active, to, &end, tcp);
        }
    }
}

/// Plans the transition from `from` to `to` with the boundary conditions (4.47)-(4.62) and
/// the duration (4.71)-(4.74).
fn start_switch<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &Workspace<N>,
    st: &mut ControllerState<N>,
    from: usize,
    to: usize,
    end: &crate::transition::Boundary,
    tcp: &Tcp,
) {
    let p = ctx.params;
    let t = st.time;
    let Some(ps) = ws.states[from] else { return };
    // The TCP's acceleration now, from the measured twist of this and the last period
    // (the observer's force estimate lags too much for the light wrist).
    let xdd = match st.prev_twist {
        Some(prev) => (tcp.twist() - prev) / p.sample_time,
        None => path_input(ctx, ws, st, from, tcp),
    };
    let path = &ctx.paths[from];
    let start = start_boundary(
        path,
        &ps,
        p,
        &tcp.pos,
        &tcp.vel,
        &tcp.rot,
        &tcp.omega,
        &xdd,
        &tcp.f_t,
        &tcp.f_r,
        st.xi_par_d[from],
    );
    let dur = transition_duration(tcp, end, p);
    let traj = Transition::plan(t, dur, &start, end, p.switch.shape);
    // The trajectory point of this (first) transition step, so that every step with
    // `in_transition` reports the point it tracks (at t0: the matched start pose).
    set_kappa(st, &traj, t);
    st.handover.request();
    let sw = &mut st.switch;
    sw.transition = Some((traj, to));
    sw.entering = false;
    sw.push_event(SwitchEvent::Started {
        t0: t,
        t1: t + dur,
        from,
        to,
    });
}

/// The duration (4.71)-(4.74) of a transition from the TCP's pose to `end`.
fn transition_duration(tcp: &Tcp, end: &crate::transition::Boundary, p: &ControllerParams) -> f64 {
    let eps_to = crate::rotation::quat_error(&tcp.rot, &end.rot);
    duration(
        p.switch.c_t,
        (end.pos - tcp.pos).norm(),
        p.switch.c_r,
        eps_to.norm(),
        p.switch.duration_floor,
    )
}

fn set_kappa<const N: usize>(st: &mut ControllerState<N>, traj: &Transition, t: f64) {
    let k = traj.eval(t);
    st.signals.kappa_pos = k.pos.into();
    st.signals.kappa_quat = crate::rotation::quat_to_wxyz(&k.rot);
    st.signals.transition_progress = 0.0;
}

fn write_signals<const N: usize>(ctx: &StepContext<'_, N>, st: &mut ControllerState<N>) {
    let sig = &mut st.signals;
    let sw = &st.switch;
    let n = ctx.paths.len();
    let switching = ctx.mode == Mode::PathSwitch;
    sig.beliefs.copy_from_slice(&sw.beliefs.b);
    sig.belief_rates.copy_from_slice(&sw.beliefs.rates);
    for i in 0..n {
        sig.candidate[i] = sw.candidates[i].is_some();
        sig.candidate_theta[i] = sw.candidates[i].map_or(f64::NAN, |c| c.theta);
        sig.switching_force[i] = sw.switching_force[i].into();
        sig.force_mismatch[i] = sw.mismatch[i];
        let on = sw.transition.is_none() && i == sw.active;
        let path_mu = &mut sig.paths[i];
        if switching || i == sw.active {
            path_mu.mu = if on { 1.0 } else { 0.0 };
            path_mu.mu_t = path_mu.mu;
            path_mu.mu_r = path_mu.mu;
        }
    }
    sig.in_transition = sw.transition.is_some();
    if !sig.in_transition {
        sig.transition_progress = 0.0;
    }
    sig.switch_active = if sw.transition.is_some() { None } else { Some(sw.active) };
    sig.active = sig.switch_active;
    sig.event_count = sw.event_count;
    sig.last_event = sw.last_event;
    (sig.mu_t, sig.mu_r, sig.mu, sig.nu_t, sig.nu_r) = if sig.in_transition {
        (0.0, 0.0, 0.0, 0.0, 0.0)
    } else {
        (1.0, 1.0, 1.0, 0.0, 0.0)
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn switching_forces_scale_with_the_distance_over_the_closest_candidates() {
        // (4.36)-(4.37): f_s,i = f_h,t (sigma_i(theta-bar*_i) - y) / d_min. Two vertical lines
        // ahead of the TCP in the push direction (+x) at 0.1 m and 0.25 m, the active one
        // behind it (no candidate); by hand: f_s = (80, 0, 0) N and (200, 0, 0) N, and the
        // mismatches (4.38) |f - f_s| for a 60 N push are 60, 20 and 140 N.
        let q = UnitQuaternion::identity();
        let line = |name: &str, x: f64| {
            Path::line(name, Vector3::new(x, 0.0, -0.3), Vector3::new(x, 0.0, 0.3), q).expect("line")
        };
        let paths = [line("behind", -0.1), line("near", 0.1), line("far", 0.25)];
        let p = crate::Preset::PathSwitch.params();
        assert_eq!(p.switch.f_h_t, 80.0);
        let mut st = SwitchState::new(3);
        let f = Vector3::new(60.0, 0.0, 0.0);
        update_beliefs(&mut st, &paths, &Vector3::zeros(), &f, true, |_| 0.0, &p, 1e-3);
        assert!(st.candidates[0].is_none());
        for (i, want) in [(0, 0.0), (1, 80.0), (2, 200.0)] {
            let got = st.switching_force[i];
            assert!(
                (got - Vector3::new(want, 0.0, 0.0)).norm() < 1e-9,
                "path {i}: switching force {:?} N, want [{want}, 0, 0]",
                got.as_slice()
            );
        }
        for (i, want) in [(0, 60.0), (1, 20.0), (2, 140.0)] {
            assert!((st.mismatch[i] - want).abs() < 1e-9, "path {i}: {}", st.mismatch[i]);
        }
        // Algorithm 1 with the two smallest mismatches 20 and 60: the winner's rate is
        // eps_f (60 - 20) / 2.
        let rate = p.switch.eps_f * (60.0 - 20.0) / 2.0;
        assert!((st.beliefs.rates[1] - rate).abs() < 1e-9, "{:?}", st.beliefs.rates);
    }

    #[test]
    fn a_push_outside_every_cone_finds_no_candidate_and_the_update_is_by_distance() {
        // The cone of (4.30) has the half-angle phi = 45 deg about the push direction (+x, 60 N),
        // whatever the force's size. The vertical line at (0.1, 0.2) is 63.4 deg off it at its
        // closest and more elsewhere: no candidate, so the update is the distance-based
        // (4.34), b-hat_i = -eps_d d_i with the distances given, and no switching force.
        let q = UnitQuaternion::identity();
        let line = |name: &str, x: f64, y: f64| {
            Path::line(name, Vector3::new(x, y, -0.3), Vector3::new(x, y, 0.3), q).expect("line")
        };
        let paths = [line("active", 0.0, 0.0), line("aside", 0.1, 0.2)];
        let p = crate::Preset::PathSwitch.params();
        assert_eq!(p.switch.phi_deg, 45.0);
        let distances = [0.0, 0.1f64.hypot(0.2)];
        let mut st = SwitchState::new(2);
        let f = Vector3::new(60.0, 0.0, 0.0);
        update_beliefs(&mut st, &paths, &Vector3::zeros(), &f, true, |i| distances[i], &p, 1e-3);
        assert!(st.candidates.iter().all(Option::is_none), "{:?}", st.candidates);
        for (i, d) in distances.iter().enumerate() {
            assert_eq!(st.switching_force[i], Vector3::zeros());
            assert_eq!(st.mismatch[i], 0.0);
            assert!((st.bhat[i] + p.switch.eps_d * d).abs() < 1e-15, "{:?}", st.bhat);
        }
        // Turned to 26.6 deg off the push (the line at (0.2, 0.1)) it is a candidate at the
        // closest point of the cone's axis, (0.2, 0.1, 0).
        let paths = [line("active", 0.0, 0.0), line("ahead", 0.2, 0.1)];
        update_beliefs(&mut st, &paths, &Vector3::zeros(), &f, true, |i| distances[i], &p, 1e-3);
        let c = st.candidates[1].expect("a candidate inside the cone");
        assert!((c.point - Vector3::new(0.2, 0.1, 0.0)).norm() < 1e-9, "{:?}", c.point);
    }
}
