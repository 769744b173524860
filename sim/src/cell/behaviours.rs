//! The operator's behaviours over many steps, driven by the cell: drilling the hole ahead of
//! the drill (Figure 5.7) and pushing toward another path for a Path Switch (Figure 5.10). The
//! state machines' types and parameters are in [`crate::tasks`].

use nalgebra::Vector6;
use pathsnap_control::Mode;

use super::{Cell, EventLevel};
use crate::error::SimError;
use crate::operator::{Activity, GripMode, ProfileFrame, TcpState};
use crate::tasks::{DrillStage, DrillTask, DrillTaskParams, PushParams, PushStage, PushTask};

impl Cell {
    /// Starts drilling the hole ahead of the drill (the four phases of Figure 5.7).
    pub fn start_drilling(&mut self, params: DrillTaskParams) -> Result<(), SimError> {
        params.validate()?;
        if let Some(d) = &self.drill_task {
            if !matches!(d.stage, DrillStage::Done { .. }) {
                return Err(SimError::invalid(
                    "drill",
                    "a drilling operation under way",
                    "one at a time",
                ));
            }
        }
        let t = self.t();
        let tcp = self.tcp();
        let axis = tcp.axis();
        // The closest panel whose front surface the drill axis pierces ahead of the tip.
        let mut best: Option<(usize, f64)> = None;
        for (i, p) in self.config.panels.iter().enumerate() {
            let cos = -axis.dot(&p.normal);
            if cos < 0.3 {
                continue;
            }
            let height = (tcp.pos - p.center).dot(&p.normal);
            let lambda = height / cos;
            if !(-p.thickness..=params.max_reach).contains(&lambda) {
                continue;
            }
            let hit = tcp.pos + lambda * axis - p.center;
            let v = p.normal.cross(&p.u_axis);
            if hit.dot(&p.u_axis).abs() > 0.5 * p.width || hit.dot(&v).abs() > 0.5 * p.height {
                continue;
            }
            if best.is_none_or(|(_, l)| lambda < l) {
                best = Some((i, lambda));
            }
        }
        let Some((panel, lambda)) = best else {
            return Err(SimError::invalid(
                "drill",
                format!("TCP at {:?} with axis {:?}", tcp.pos.as_slice(), axis.as_slice()),
                format!(
                    "a panel ahead of the drill tip within {} m (drill.max_reach) at less than 73 deg incidence",
                    params.max_reach
                ),
            ));
        };
        let dist = (lambda - params.standoff).max(0.0);
        let secs = (1.875 * dist / params.approach_speed).max(0.2);
        let target = tcp.pos + dist * axis;
        self.operator.move_to(t, &tcp, secs, target, tcp.rot)?;
        self.operator.activity = Activity::Guiding;
        let path = self.working_path();
        self.drill_task = Some(DrillTask {
            params,
            path,
            panel,
            stage: DrillStage::Approach { until: t + secs },
            started: t,
            start_pos: tcp.pos,
            axis,
            breakthrough_at: None,
            holes_before: self.drill.holes(panel).len(),
        });
        let on = path.map_or_else(|| "no path".to_string(), |i| self.paths[i].name().to_string());
        self.event(
            EventLevel::Info,
            "operator",
            format!("drilling panel {} on {on}: approach {dist:.3} m", panel + 1),
        );
        Ok(())
    }

    /// Starts pushing toward path `target` to make the Path Switch switch to it.
    pub fn start_push_toward(&mut self, target: usize, params: PushParams) -> Result<(), SimError> {
        params.validate()?;
        if target >= self.paths.len() {
            return Err(SimError::invalid(
                "push_toward.path",
                target,
                format!("0 ..= {}", self.paths.len() as i64 - 1),
            ));
        }
        if let Some(p) = &self.push_task {
            if !matches!(p.stage, PushStage::Done { .. }) {
                return Err(SimError::invalid("push_toward", "a push under way", "one at a time"));
            }
        }
        let t = self.t();
        let tcp = self.tcp();
        let path = &self.paths[target];
        let closest = path.sample(path.project(&tcp.pos, None).theta).pos;
        let u = closest - tcp.pos;
        // Transversal to the active path (along it the TCP is free and the operator holds it).
        let tangent = self
            .ctrl
            .signals()
            .switch_active
            .filter(|_| self.ctrl.mode() == Mode::PathSwitch)
            .and_then(|a| self.ctrl.path_state(a))
            .map(|st| st.sample.e_par);
        let dir = match tangent {
            Some(e) => u - e * e.dot(&u),
            None => u,
        };
        if dir.norm() < 1e-6 {
            return Err(SimError::invalid(
                "push_toward.path",
                path.name(),
                "a path off the active path's line (no transversal direction to push)",
            ));
        }
        let dir = dir.normalize();
        let f = dir * params.force;
        let profile = self.operator.add_profile(
            t,
            Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0),
            ProfileFrame::World,
            params.force / params.rate,
            f64::INFINITY,
            params.ramp_down,
            0.0,
        )?;
        if params.brace {
            self.operator.grab(t, &tcp)?;
            if let Some(e) = tangent {
                self.operator.grip = GripMode::AlongAxis(e);
            }
            self.operator.braced = true;
        }
        self.operator.activity = Activity::Pushing;
        self.push_task = Some(PushTask {
            params,
            target,
            direction: dir,
            profile,
            started: t,
            stage: PushStage::Pushing,
            brace_rot: tcp.rot,
            events_at_start: self.ctrl.signals().event_count,
        });
        let name = self.paths[target].name().to_string();
        self.event(
            EventLevel::Info,
            "operator",
            format!(
                "pushing toward {name} with {} N along ({:.2}, {:.2}, {:.2})",
                params.force, dir.x, dir.y, dir.z
            ),
        );
        Ok(())
    }

    pub(super) fn update_tasks(&mut self, t: f64, tcp: &TcpState) -> Result<(), SimError> {
        let reaction = self.config.operator.reaction_time;
        let reflex = self.config.operator.release_reflex_time;
        if let Some(mut task) = self.drill_task {
            let p = task.params;
            match task.stage {
                DrillStage::Approach { until } if t >= until + 0.2 => {
                    self.set_spindle(true);
                    self.operator.grab(t, tcp)?;
                    self.operator.grip = GripMode::ExceptAxis(task.axis);
                    self.operator.braced = true;
                    let profile = self.operator.add_profile(
                        t,
                        Vector6::new(p.force, 0.0, 0.0, 0.0, 0.0, 0.0),
                        ProfileFrame::DrillAxis,
                        p.ramp,
                        f64::INFINITY,
                        0.1,
                        0.0,
                    )?;
                    self.operator.activity = Activity::Drilling;
                    task.stage = DrillStage::Push { profile, since: t };
                }
                DrillStage::Push { profile, since } => {
                    let st = self.last_drill.state;
                    if st.through && st.panel == Some(task.panel) {
                        task.stage = DrillStage::Breakthrough { at: t, profile };
                        task.breakthrough_at = Some(t);
                        if self.drill.holes(task.panel).len() > task.holes_before {
                            self.holes_drilled += 1;
                            if let Some(i) = task.path {
                                self.stats[i].holes += 1;
                            }
                            self.event(
                                EventLevel::Info,
                                "drill",
                                format!(
                                    "breakthrough: panel {} after {:.2} s of drilling",
                                    task.panel + 1,
                                    t - since
                                ),
                            );
                        } else {
                            self.event(
                                EventLevel::Info,
                                "drill",
                                format!("through an existing hole of panel {}", task.panel + 1),
                            );
                        }
                    } else if t - since > p.timeout {
                        self.operator.release_profile(t, profile);
                        self.operator.grab(t, tcp)?;
                        self.operator.braced = false;
                        task.stage = DrillStage::Done { through: false };
                        self.event(
                            EventLevel::Error,
                            "drill",
                            format!("no breakthrough after {:.1} s of drilling", p.timeout),
                        );
                    }
                }
                DrillStage::Breakthrough { at, profile } if t >= at + reflex => {
                    self.operator.release_profile(t, profile);
                    self.operator.grab(t, tcp)?;
                    self.operator.braced = true;
                    self.operator.activity = Activity::Holding;
                    task.stage = DrillStage::Dwell { until: t + p.dwell };
                }
                DrillStage::Dwell { until } if t >= until => {
                    let dist = (task.start_pos - tcp.pos).norm();
                    let secs = (1.875 * dist / p.retract_speed).max(0.2);
                    self.operator.move_to(t, tcp, secs, task.start_pos, tcp.rot)?;
                    self.operator.activity = Activity::Retracting;
                    task.stage = DrillStage::Retract { until: t + secs };
                }
                DrillStage::Retract { until } if t >= until + 0.2 => {
                    if p.spindle_off_after {
                        self.set_spindle(false);
                    }
                    self.operator.activity = Activity::Holding;
                    self.operator.braced = false;
                    task.stage = DrillStage::Done { through: true };
                    self.event(EventLevel::Info, "operator", "drilling done: retracted".into());
                }
                _ => {}
            }
            self.drill_task = Some(task);
        }
        if let Some(mut task) = self.push_task {
            let p = task.params;
            match task.stage {
                PushStage::Pushing => {
                    if self.switch_started_now {
                        task.stage = PushStage::Switching { at: t };
                    } else if t - task.started > p.timeout {
                        self.operator.release_profile(t, task.profile);
                        task.stage = PushStage::Releasing { at: t };
                        let name = self.paths[task.target].name().to_string();
                        self.event(
                            EventLevel::Warning,
                            "operator",
                            format!("push toward {name}: no switch after {:.1} s, giving up", p.timeout),
                        );
                    }
                }
                PushStage::Switching { at } => {
                    if t >= at + reaction && self.operator.hand.is_holding() {
                        // The operator feels the robot move and relaxes the brace.
                        self.operator.release();
                        self.operator.activity = Activity::Pushing;
                    }
                    if t >= at + p.keep {
                        self.operator.release_profile(t, task.profile);
                        task.stage = PushStage::Releasing { at: t };
                    }
                }
                PushStage::Releasing { at } if t >= at + p.ramp_down => {
                    self.operator.release();
                    task.stage = PushStage::Done {
                        switched: self.switches.len() as u64 > 0 && self.switch_events_seen > task.events_at_start,
                    };
                }
                _ => {}
            }
            self.push_task = Some(task);
        }
        Ok(())
    }
}
