//! The per-step JSON messages of [`crate::messages`], one per channel, from a [`StepView`].

use nalgebra::{Vector3, Vector6};
use pathsnap_control::rotation::{quat_from_matrix, quat_to_wxyz};
use pathsnap_control::Mode;

use super::session::Recording;
use super::view::StepView;
use super::writer::Slot;
use crate::error::SimError;
use crate::messages::{
    phase_name, ControllerMsg, DrillMsg, JointsMsg, OperatorMsg, OrientationSnapMsg, PathsMsg, SwitchMsg, TcpMsg,
    WrenchesMsg,
};

fn arr3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn arr6(v: &Vector6<f64>) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

impl Recording {
    /// Queues the messages of every channel recorded at each step.
    pub(super) fn step_messages(&mut self, v: &StepView) -> Result<(), SimError> {
        let t = v.t;
        let s = v.signals;
        let o = v.out;
        self.push(
            Slot::Joints,
            t,
            JointsMsg {
                t,
                q: o.q.into(),
                dq: o.qd.into(),
                tau_cmd: v.tau_cmd,
                tau_applied: v.tau_applied,
                tau_ext: o.tau_ext.into(),
                tau_n: if s.tau_n.len() == 7 {
                    std::array::from_fn(|i| s.tau_n[i])
                } else {
                    [0.0; 7]
                },
                in_end_stop: v.in_end_stop,
                torque_saturated: v.torque_saturated,
            },
        )?;
        let q_tcp = quat_from_matrix(&o.tcp_rot);
        self.push(
            Slot::Tcp,
            t,
            TcpMsg {
                t,
                pos: arr3(&o.tcp_pos),
                quat: quat_to_wxyz(&q_tcp),
                twist: arr6(&o.tcp_twist),
            },
        )?;
        self.push(
            Slot::Controller,
            t,
            ControllerMsg {
                t,
                mode: v.mode.name().into(),
                active: s.active,
                mu_t: s.mu_t,
                mu_r: s.mu_r,
                mu: s.mu,
                nu_t: s.nu_t,
                nu_r: s.nu_r,
                v: s.v,
                manipulability: s.manipulability,
                lambda_sq: s.lambda_sq,
                in_transition: s.in_transition,
                transition_progress: s.transition_progress,
                kappa_pos: s.kappa_pos,
                kappa_quat: s.kappa_quat,
            },
        )?;
        let ps = &s.paths;
        self.push(
            Slot::Paths,
            t,
            PathsMsg {
                t,
                theta: ps.iter().map(|p| p.theta).collect(),
                xi: ps.iter().map(|p| p.xi).collect(),
                xi_dot: ps.iter().map(|p| p.xi_dot).collect(),
                // A fixed orientation has no distance: -1.
                d_t: ps
                    .iter()
                    .map(|p| if p.d_t.is_finite() { p.d_t } else { -1.0 })
                    .collect(),
                d_r: ps.iter().map(|p| p.d_r).collect(),
                mu_t: ps.iter().map(|p| p.mu_t).collect(),
                mu_r: ps.iter().map(|p| p.mu_r).collect(),
                mu: ps.iter().map(|p| p.mu).collect(),
                attraction_t: ps.iter().map(|p| p.attraction_t).collect(),
                beyond_end: ps.iter().map(|p| p.beyond_end).collect(),
            },
        )?;
        self.push(
            Slot::Switch,
            t,
            SwitchMsg {
                t,
                beliefs: s.beliefs.clone(),
                belief_rates: s.belief_rates.clone(),
                candidate: s.candidate.clone(),
                // Not a candidate: 0 (see `candidate`), so the message stays valid JSON.
                candidate_theta: s
                    .candidate_theta
                    .iter()
                    .map(|x| if x.is_finite() { *x } else { 0.0 })
                    .collect(),
                switching_force: s.switching_force.clone(),
                force_mismatch: s.force_mismatch.clone(),
                f_est: s.f_est,
                f_est_valid: s.f_est_valid,
                event_count: s.event_count,
            },
        )?;
        if v.mode == Mode::OrientationSnap {
            self.push(
                Slot::Orientation,
                t,
                OrientationSnapMsg {
                    t,
                    mu_r: s.orientation_mu_r.clone(),
                    d_r: s.orientation_d_r.clone(),
                    active: s.active,
                },
            )?;
        }
        let op = arr6(&v.operator.total);
        let dr = arr6(&v.drill.wrench);
        self.push(
            Slot::Wrenches,
            t,
            WrenchesMsg {
                t,
                operator: op,
                drill: dr,
                total: std::array::from_fn(|i| op[i] + dr[i]),
                estimated: s.f_est,
                measured: s.f_ext,
            },
        )?;
        let (grip_pos, grip_quat) = v.grip.unwrap_or(([0.0; 3], [1.0, 0.0, 0.0, 0.0]));
        self.push(
            Slot::Operator,
            t,
            OperatorMsg {
                t,
                holding: v.holding,
                grip_pos,
                grip_quat,
                activity: v.activity.into(),
            },
        )?;
        let ds = &v.drill.state;
        self.push(
            Slot::Drill,
            t,
            DrillMsg {
                t,
                spindle_on: v.spindle_on,
                phase: phase_name(ds.phase).into(),
                panel: ds.panel,
                hole_depth: ds.hole_depth,
                thrust: ds.thrust,
                torque: ds.torque,
                feed_rate: ds.feed_rate,
            },
        )
    }
}
