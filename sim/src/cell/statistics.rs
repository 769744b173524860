//! What the cell measures over a run and reports in `summary.json`: per-path statistics
//! (active and drilling time, largest transversal and rotation errors), snaps (weights crossing
//! [`SNAP_IN`] and [`SNAP_OUT`]), Path Switch events, the largest torque step, the joint margin
//! and the largest forces.

use nalgebra::SVector;
use pathsnap_control::path_switch::SwitchEvent;
use pathsnap_control::Mode;

use super::{Cell, EventLevel, SNAP_IN, SNAP_OUT};
use crate::error::SimError;
use crate::summary::{PathSummary, SnapSummary, Summary, SwitchSummary};
use crate::tasks::DrillStage;

impl Cell {
    /// The smallest distance of any joint to its limit now (measured joints, the plant's
    /// limits) \[rad\].
    pub fn joint_margin(&self) -> f64 {
        let q = self.plant.output().q;
        let m = self.plant.model();
        (0..7)
            .map(|i| (q[i] - m.q_min()[i]).min(m.q_max()[i] - q[i]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Wall time the last controller step took \[ns\] (`Controller::step` alone).
    pub fn controller_step_ns(&self) -> u64 {
        self.ctrl_step_ns
    }

    /// The largest per-step torque change since the last reset (or the start) \[Nm\].
    pub fn torque_step_window(&self) -> f64 {
        self.window_torque_step
    }

    /// Starts a new window for [`Cell::torque_step_window`].
    pub fn reset_torque_step_window(&mut self) {
        self.window_torque_step = 0.0;
    }

    /// 0.95, Path Switch the followed path, path following its path.
    pub fn working_path(&self) -> Option<usize> {
        let s = self.ctrl.signals();
        match self.ctrl.mode() {
            Mode::PathFollowing { path } => Some(path),
            Mode::PathSwitch => s.switch_active,
            Mode::SnapIn => s
                .paths
                .iter()
                .enumerate()
                .filter(|(_, p)| p.mu > SNAP_IN)
                .max_by(|a, b| a.1.mu.total_cmp(&b.1.mu))
                .map(|(i, _)| i),
            _ => None,
        }
    }

    fn path_active(&self, i: usize) -> bool {
        let s = self.ctrl.signals();
        match self.ctrl.mode() {
            Mode::PathFollowing { path } => path == i,
            Mode::PathSwitch => s.switch_active == Some(i),
            Mode::SnapIn => s.paths.get(i).is_some_and(|p| p.mu > SNAP_IN),
            _ => false,
        }
    }

    /// Statistics and events of the step starting at `t` (controller signals just computed).
    pub(super) fn bookkeeping(&mut self, t: f64, tau: &SVector<f64, 7>) -> Result<(), SimError> {
        let dt = self.config.dt;
        if let Some(last) = self.last_tau {
            let step = (tau - last).abs().max();
            self.max_torque_step = self.max_torque_step.max(step);
            self.window_torque_step = self.window_torque_step.max(step);
        }
        self.last_tau = Some(*tau);
        self.min_joint_margin = self.min_joint_margin.min(self.joint_margin());
        let drilling_on = self.drill_task.and_then(|d| match d.stage {
            DrillStage::Done { .. } => None,
            _ => d.path,
        });
        for i in 0..self.paths.len() {
            if !self.path_active(i) {
                continue;
            }
            let p = self.ctrl.signals().paths[i];
            let (e_t, e_r) = (p.xi[1].hypot(p.xi[2]), p.d_r);
            let st = &mut self.stats[i];
            st.active_time += dt;
            st.max_e_t_active = st.max_e_t_active.max(e_t);
            st.max_e_r_active = st.max_e_r_active.max(e_r);
            if drilling_on == Some(i) {
                st.drilling_time += dt;
                st.max_e_t = st.max_e_t.max(e_t);
                st.max_e_r = st.max_e_r.max(e_r);
            }
        }
        // Snaps.
        let mode = self.ctrl.mode();
        if mode == Mode::SnapIn {
            for i in 0..self.paths.len() {
                let mu = self.ctrl.signals().paths[i].mu;
                self.snap_edge(t, i, mu, false);
            }
        } else if mode == Mode::OrientationSnap {
            for i in 0..self.grid_snapped.len() {
                let mu = self.ctrl.signals().orientation_mu_r[i];
                self.snap_edge(t, i, mu, true);
            }
        }
        // Path Switch events.
        self.switch_started_now = false;
        let s = self.ctrl.signals();
        if s.event_count > self.switch_events_seen {
            self.switch_events_seen = s.event_count;
            if let Some(e) = s.last_event {
                let name = |i: usize| {
                    self.paths
                        .get(i)
                        .map_or_else(|| i.to_string(), |p| p.name().to_string())
                };
                let level = match e {
                    SwitchEvent::Started { t0, t1, from, to } => {
                        self.switches.push(SwitchSummary {
                            t0_s: t0,
                            t1_s: t1,
                            from: name(from),
                            to: name(to),
                            completed: false,
                        });
                        self.switch_started_now = true;
                        EventLevel::Info
                    }
                    SwitchEvent::Completed { t, .. } => {
                        if let Some(last) = self.switches.last_mut() {
                            last.t1_s = t;
                            last.completed = true;
                        }
                        EventLevel::Info
                    }
                    SwitchEvent::Refused { .. } => EventLevel::Warning,
                    SwitchEvent::Entering { .. } | SwitchEvent::Entered { .. } => EventLevel::Info,
                };
                let msg = e.describe(name);
                self.event(level, "controller", msg);
            }
        }
        Ok(())
    }

    fn snap_edge(&mut self, t: f64, i: usize, mu: f64, grid: bool) {
        let snapped = if grid {
            &mut self.grid_snapped[i]
        } else {
            &mut self.snapped[i]
        };
        let event = if !*snapped && mu > SNAP_IN {
            *snapped = true;
            "in"
        } else if *snapped && mu < SNAP_OUT {
            *snapped = false;
            "out"
        } else {
            return;
        };
        let name = if grid {
            self.ctrl.grid()[i].name().to_string()
        } else {
            self.paths[i].name().to_string()
        };
        self.snaps.push(SnapSummary {
            t_s: t,
            path: name.clone(),
            event: event.into(),
        });
        self.event(EventLevel::Info, "controller", format!("snap {event}: {name}"));
    }

    // --------------------------------------------------------------------------- summary

    /// The summary of the run so far (expectations, wall time and outcome are the caller's).
    pub fn summary(&self) -> Summary {
        Summary {
            seed: self.config.seed,
            sim_time_s: self.t(),
            steps: self.steps,
            paths: self
                .paths
                .iter()
                .zip(&self.stats)
                .map(|(p, s)| {
                    let drilled = s.drilling_time > 0.0;
                    PathSummary {
                        name: p.name().to_string(),
                        active_time_s: s.active_time,
                        drilling_time_s: s.drilling_time,
                        max_transversal_error_m: if drilled { s.max_e_t } else { s.max_e_t_active },
                        max_rotation_error: if drilled { s.max_e_r } else { s.max_e_r_active },
                        max_transversal_error_active_m: s.max_e_t_active,
                        max_rotation_error_active: s.max_e_r_active,
                        holes_drilled: s.holes,
                    }
                })
                .collect(),
            switches: self.switches.clone(),
            snaps: self.snaps.clone(),
            max_torque_step_nm: self.max_torque_step,
            min_joint_margin_deg: if self.min_joint_margin.is_finite() {
                self.min_joint_margin.to_degrees()
            } else {
                self.joint_margin().to_degrees()
            },
            max_operator_force_n: self.max_operator_force,
            max_drill_force_n: self.max_drill_force,
            taught_paths: self.taught().cloned().collect(),
            holes_drilled: self.holes_drilled,
            ..Summary::default()
        }
    }
}
