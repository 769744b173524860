//! The identification run in the cell: out through the poses, measuring at rest in each, the
//! fit, the installation, and back to the start.

use nalgebra::SVector;
use pathsnap_control::Mode;
use pathsnap_models::{fit_base_parameters, fit_load_data, BaseParameters, StaticSample};
use pathsnap_plant::Panel;

use super::model::{IdentifiedModel, IdentifyOptions, IdentifyReport, IDENTIFIED_MODEL_FORMAT};
use super::poses::identification_poses;
use crate::error::SimError;
use crate::hold::{move_duration, JointHold, Override, BLEND_TIME};

type V7 = SVector<f64, 7>;

impl crate::Cell {
    /// Nothing may touch the robot while it identifies: neither a panel nor the operator.
    fn check_no_contact(&self) -> Result<(), SimError> {
        let drill = self.drill_output().wrench.fixed_rows::<3>(0).norm();
        let hand = self.operator_wrench().total.fixed_rows::<3>(0).norm();
        if drill > 0.0 || hand > 0.0 {
            return Err(SimError::invalid(
                "identify",
                format!(
                    "a force on the robot at t = {:.3} s (panel {drill:.1} N, operator {hand:.1} N)",
                    self.t()
                ),
                "no contact while identifying: release the drill and keep it clear of the panels",
            ));
        }
        Ok(())
    }

    /// Moves on the joint-space hold from `from` to `to` and waits `settle` seconds.
    fn hold_move(&mut self, from: &mut V7, to: &V7, opts: &IdentifyOptions, settle: f64) -> Result<(), SimError> {
        let hold = JointHold {
            from: *from,
            to: *to,
            t0: self.t(),
            duration: move_duration(from, to, opts.move_time),
        };
        let duration = hold.duration;
        match self.override_mut() {
            Some(o) => o.hold = hold,
            None => self.set_override(Some(Override {
                hold,
                omega: opts.omega,
                integral: None,
                blend_from: None,
            })),
        }
        for _ in 0..((duration + settle) / self.dt()).round() as u64 {
            self.step()?;
            self.check_no_contact()?;
        }
        *from = *to;
        Ok(())
    }

    /// Runs the identification (see the module docs) from the current pose, installs the
    /// result in the controller as `opts` say and returns what was found. The robot ends at
    /// rest at the pose it started in, in the mode it was in.
    pub fn identify_load(&mut self, opts: &IdentifyOptions) -> Result<IdentifyReport, SimError> {
        opts.validate()?;
        let t_begin = self.t();
        let mode = self.controller().mode();
        let params = *self.controller().params();
        let start = self.plant().output().q;
        let ctrl_model = self.controller().model().clone();
        let panels: Vec<Panel> = (0..self.drill().num_panels())
            .filter_map(|i| self.drill().panel(i).copied())
            .collect();
        let route = identification_poses(&ctrl_model, &panels, &start, opts)?;
        let poses = route.poses.clone();
        self.event(
            crate::EventLevel::Info,
            "identify",
            format!("load-data identification over {} poses", poses.len()),
        );
        self.configure(Mode::GravityCompensation, params)?;
        let dt = self.dt();
        let mut samples = Vec::with_capacity(poses.len());
        let mut max_speed = 0.0f64;
        let mut from = start;
        let steps = |s: f64| (s / dt).round() as u64;
        // Out through the poses, measuring at rest in each.
        for target in &poses {
            self.hold_move(&mut from, target, opts, opts.settle_time)?;
            let n = steps(opts.average_time).max(1);
            let (mut q_sum, mut tau_sum) = (V7::zeros(), V7::zeros());
            for _ in 0..n {
                self.step()?;
                self.check_no_contact()?;
                let o = self.plant().output();
                q_sum += o.q;
                tau_sum += o.tau_measured;
                max_speed = max_speed.max(o.qd.amax());
            }
            samples.push(StaticSample {
                q: q_sum / n as f64,
                tau: tau_sum / n as f64,
            });
        }
        // Fit (on the controller's kinematics, which are the robot's).
        let base = BaseParameters::of_model(&ctrl_model);
        let base_fit = fit_base_parameters(&ctrl_model, &base, &samples)
            .map_err(|e| SimError::invalid("identify", "the measurements", e.to_string()))?;
        let load = fit_load_data(&ctrl_model, &samples)
            .map_err(|e| SimError::invalid("identify", "the measurements", e.to_string()))?;
        // Install at rest in the last pose; the hold takes over its own last torque on the new
        // model (bumpless).
        let identified = IdentifiedModel {
            format: IDENTIFIED_MODEL_FORMAT.into(),
            tool_mass: load.mass,
            tool_cog: load.cog.into(),
            base_names: base.names(),
            base_params: base_fit.x.iter().copied().collect(),
        };
        identified.install(self.controller_mut(), opts.install_load, opts.install_gravity)?;
        if let Some(o) = self.override_mut() {
            o.integral = None;
        }
        for _ in 0..steps(BLEND_TIME) {
            self.step()?;
        }
        // Back to the start on the new model, then the torque back to the controller's.
        for target in &route.back {
            self.hold_move(&mut from, target, opts, 0.5)?;
        }
        self.configure(mode, params)?;
        let t_blend = self.t();
        if let Some(o) = self.override_mut() {
            o.blend_from = Some(t_blend);
        }
        for _ in 0..steps(BLEND_TIME) {
            self.step()?;
        }
        self.set_override(None);
        let report = IdentifyReport {
            mass: load.mass,
            mass_std: load.mass_std,
            cog: load.cog.into(),
            cog_std: load.cog_std.into(),
            base_params: base_fit.x.iter().copied().collect(),
            base_std: base_fit.std.iter().copied().collect(),
            base_names: base.names(),
            residual_nm: base_fit.residual_rms,
            load_residual_nm: load.fit.residual_rms,
            condition: base_fit.condition,
            load_condition: load.fit.condition,
            poses: poses.iter().map(|q| (*q).into()).collect(),
            max_speed_measuring: max_speed,
            duration: self.t() - t_begin,
            installed_load: opts.install_load,
            installed_gravity: opts.install_gravity,
        };
        self.event(
            crate::EventLevel::Info,
            "identify",
            format!(
                "tool mass {:.4} kg (std {:.4}), centre of mass [{:.4}, {:.4}, {:.4}] m, base residual {:.3} Nm, condition {:.1}",
                report.mass,
                report.mass_std,
                report.cog[0],
                report.cog[1],
                report.cog[2],
                report.residual_nm,
                report.condition
            ),
        );
        Ok(report)
    }
}
