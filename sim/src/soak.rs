//! Random use of the cell, for soak tests: an operator who moves, turns, pushes, shakes, lets
//! go of and grabs the drill anywhere, switches the spindle, and changes the controller's mode,
//! preset, gains and feedback at any moment; and the statistics a safe controller must keep
//! (no error, finite torques, small per-step torque changes, joints away from their limits).
//!
//! The actions are plain data, so a property test can draw them (and shrink a failing
//! sequence) and a long soak can draw them from a seeded generator.

use nalgebra::{UnitQuaternion, Vector3, Vector6};
use pathsnap_control::gains::gain;
use pathsnap_control::{ControllerParams, Mode, Preset};

use crate::cell::Cell;
use crate::error::SimError;
use crate::operator::ProfileFrame;

/// One thing the operator (or the script) does, then lets the cell run for a while.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Move the grip by `delta` \[m\] over `secs` (grabbing first if the hand is free).
    Move {
        /// Displacement of the grip \[m\].
        delta: [f64; 3],
        /// Duration \[s\].
        secs: f64,
    },
    /// Turn the grip by the rotation vector `deg` \[deg\] over `secs`.
    Turn {
        /// Rotation vector \[deg\].
        deg: [f64; 3],
        /// Duration \[s\].
        secs: f64,
    },
    /// A force profile \[N\] at the TCP: ramp up, hold, ramp down \[s\] (with a hand on the drill:
    /// the operator takes hold first if the hand is free).
    Push {
        /// Force at full level \[N\].
        force: [f64; 3],
        /// Ramp-up time \[s\].
        ramp: f64,
        /// Hold time \[s\].
        hold: f64,
        /// Ramp-down time \[s\].
        down: f64,
    },
    /// A torque profile \[Nm\] at the TCP.
    Twist {
        /// Torque at full level \[Nm\].
        torque: [f64; 3],
        /// Ramp-up time \[s\].
        ramp: f64,
        /// Hold time \[s\].
        hold: f64,
        /// Ramp-down time \[s\].
        down: f64,
    },
    /// A zero-mean sinusoidal force of amplitude `amp` \[N\] at `hz`, for `secs`.
    Vibrate {
        /// Amplitude \[N\].
        amp: [f64; 3],
        /// Frequency \[Hz\].
        hz: f64,
        /// Duration \[s\].
        secs: f64,
    },
    /// Take hold of the drill where it is.
    Grab,
    /// Let go.
    Release,
    /// Brace (co-contract) or relax the grip.
    Brace(bool),
    /// Switch the spindle.
    Spindle(bool),
    /// Change mode and preset at once (`mode` indexes [`MODES`], `path` the path of path
    /// following, `preset` [`Preset::ALL`]).
    Configure {
        /// Index into [`MODES`].
        mode: usize,
        /// The path of path following (0-based).
        path: usize,
        /// Index into [`Preset::ALL`].
        preset: usize,
    },
    /// Change the mode only (the preset stays).
    ModeOnly {
        /// Index into [`MODES`].
        mode: usize,
        /// The path of path following (0-based).
        path: usize,
    },
    /// Change the preset only (the mode stays).
    PresetOnly {
        /// Index into [`Preset::ALL`].
        preset: usize,
    },
    /// Scale one of [`GAINS`] by `scale` (0.5 ..= 2).
    Gain {
        /// Index into [`GAINS`].
        which: usize,
        /// Factor, 0.5 ..= 2.
        scale: f64,
    },
    /// Feed the measured external torque back, or not.
    Feedback(bool),
    /// Just run for `secs`.
    Wait {
        /// Duration \[s\].
        secs: f64,
    },
}

/// The modes the actions choose from (`path_following` takes the action's path).
pub const MODES: [&str; 5] = [
    "gravity_compensation",
    "snap_in",
    "orientation_snap",
    "path_switch",
    "path_following",
];

/// The gains [`Action::Gain`] scales, by their names in the controller's gain table
/// ([`pathsnap_control::gains::GAINS`]): the transversal stiffness and damping, the rotational
/// stiffness, the Snap-In slope, the Path Switch threshold and the observer's gain.
pub const GAINS: [&str; 6] = ["k_t", "d_t", "k_r", "snap_c_t", "switch_b_th", "observer_gain"];

/// The range [`Action::Gain`] keeps a scaled gain in, where the gain's own range is narrower
/// than what scaling by 0.5 ..= 2 reaches (the belief threshold, a probability above one half).
fn kept_within(name: &str) -> (f64, f64) {
    match name {
        "switch_b_th" => (0.55, 0.95),
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

/// The mode of [`MODES`]`[i]` ([`Mode::from_name`]; `path_following` on `path`, wrapped to
/// the paths there are).
fn mode_of(i: usize, path: usize, n_paths: usize) -> Mode {
    let name = MODES[i % MODES.len()];
    let path = (name == "path_following").then_some(path % n_paths.max(1));
    // Every name of MODES is a mode's name.
    Mode::from_name(name, path).unwrap_or(Mode::GravityCompensation)
}

/// `p` with gain [`GAINS`]`[which]` (wrapped) scaled by `scale`: every entry it stands for set
/// to `scale` times its value (the largest entry, [`Gain::get`](pathsnap_control::gains::Gain::get)), as the controller FMU sets it.
fn scaled(p: &ControllerParams, which: usize, scale: f64) -> ControllerParams {
    let mut p = *p;
    let name = GAINS[which % GAINS.len()];
    if let Some(g) = gain(name) {
        let (lo, hi) = kept_within(name);
        let v = (g.get(&p) * scale).clamp(lo, hi);
        g.set(&mut p, v);
    }
    p
}

/// Median, 99.9th percentile and largest of step times \[ns\] (sorts `ns`).
pub fn percentiles(ns: &mut [u64]) -> (u64, u64, u64) {
    if ns.is_empty() {
        return (0, 0, 0);
    }
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.999), ns[ns.len() - 1])
}

/// Repeated runs that took different numbers of steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the repeated run took {repeated} steps, the first {first}: not the same simulation")]
pub struct NotTheSameRun {
    /// Steps of the first run.
    pub first: usize,
    /// Steps of the repeated run.
    pub repeated: usize,
}

/// Keeps in `fastest` each step's smaller time of `fastest` and `run`: repeated runs of the same
/// deterministic simulation give each step's cost without the operating system's preemptions.
///
/// # Errors
/// The runs took different numbers of steps (they were not the same simulation).
pub fn fastest_of(fastest: &mut [u64], run: &[u64]) -> Result<(), NotTheSameRun> {
    if fastest.len() != run.len() {
        return Err(NotTheSameRun {
            first: fastest.len(),
            repeated: run.len(),
        });
    }
    for (f, r) in fastest.iter_mut().zip(run) {
        *f = (*f).min(*r);
    }
    Ok(())
}

/// What a soak measured.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SoakStats {
    /// Control steps simulated.
    pub steps: u64,
    /// Largest `|tau_k - tau_{k-1}|` of any joint \[Nm\] (the first step excluded).
    pub max_torque_step: f64,
    /// Largest per-step torque change beyond what the operator's own wrench accounts for: its
    /// change fed through the measured external torque ([`SoakStats::feedthrough`]) and the
    /// law's damper answering the acceleration it causes ([`SoakStats::damper_response`]) \[Nm\].
    pub max_excess_step: f64,
    /// Smallest distance of any joint to its limit \[deg\].
    pub min_joint_margin_deg: f64,
    /// Controller changes accepted and refused (a refusal names why and changes nothing).
    pub changes: u64,
    /// Controller changes refused.
    pub refusals: u64,
    /// Simulated time \[s\].
    pub sim_time: f64,
    /// When the largest excess step happened \[s\].
    pub worst_t: f64,
    /// Record every controller step's wall time into `step_ns` (step-time statistics).
    pub time_steps: bool,
    /// The controller steps' wall times \[ns\] when `time_steps`.
    pub step_ns: Vec<u64>,
    /// Print every step in this time window (debugging).
    pub dump: Option<(f64, f64)>,
}

impl SoakStats {
    /// Fresh statistics.
    pub fn new() -> Self {
        Self {
            min_joint_margin_deg: f64::INFINITY,
            ..Self::default()
        }
    }

    /// The largest torque change one step of a change `dw` of the operator's TCP wrench can
    /// feed directly into the command through the measured external torque (feedback on; off:
    /// 0). The law cancels the filtered `tau_e = J^T w` and lets the filtered wrench act on the
    /// virtual masses, `M J^+ [f_f / M_t; n_f / M_r]`; the filters pass the share
    /// `a = 1 - exp(-w_c dt)` of a step at once (their cutoffs of this step). So the direct
    /// change is at most `|J^T a dw|_inf + |M J^+ (a dw / m)|_inf`, with `m` the smallest
    /// translational and rotational virtual masses the parameters hold.
    pub fn feedthrough(cell: &Cell, dw: &Vector6<f64>) -> f64 {
        let c = cell.controller();
        let p = c.params();
        if !p.tau_ext_feedback || c.mode() == Mode::GravityCompensation {
            return 0.0;
        }
        let st = c.state();
        let dt = p.sample_time;
        let share = |w: f64, passive: bool| {
            if !passive || w <= 0.0 {
                1.0
            } else {
                1.0 - (-w * dt).exp()
            }
        };
        let a_t = share(st.feedback_force.cutoff, p.feedback.passive);
        let a_r = share(st.feedback_torque.cutoff, p.feedback.passive);
        let min_pos = |xs: &[f64]| xs.iter().copied().filter(|m| *m > 0.0).fold(f64::INFINITY, f64::min);
        let (imp, traj, sp) = (&p.impedance, &p.switch.trajectory, &p.snap);
        let m_t = min_pos(&[
            imp.mass[0],
            imp.mass[1],
            imp.mass[2],
            traj.mass[0],
            traj.mass[1],
            traj.mass[2],
            sp.free_mass_t,
        ]);
        let m_r = min_pos(&[
            imp.mass[3],
            imp.mass[4],
            imp.mass[5],
            traj.mass[3],
            traj.mass[4],
            traj.mass[5],
            sp.free_inertia_r,
        ]);
        let scaled = Vector6::new(
            a_t * dw[0],
            a_t * dw[1],
            a_t * dw[2],
            a_r * dw[3],
            a_r * dw[4],
            a_r * dw[5],
        );
        let shaped = Vector6::new(
            scaled[0] / m_t,
            scaled[1] / m_t,
            scaled[2] / m_t,
            scaled[3] / m_r,
            scaled[4] / m_r,
            scaled[5] / m_r,
        );
        let d = c.data();
        let pinv = pathsnap_control::pseudoinverse::pseudoinverse(&d.jacobian, &p.pseudoinverse)
            .map_or_else(nalgebra::SMatrix::<f64, 7, 6>::zeros, |x| x.pinv);
        (d.jacobian.transpose() * scaled).amax() + (d.mass_matrix * (pinv * shaped)).amax()
    }

    /// What the operator's wrench `w` itself changes in the command within one step: with the
    /// exact linearisation the task acceleration it causes is `Lambda^-1 w`, so over a step the
    /// TCP velocity changes by `dt Lambda^-1 w` and the law's damper `Lambda M^-1 D` answers
    /// with `dt M^-1 D w`: at most `(D / M)_max dt |J^T w|_inf`, with the largest damping over
    /// mass of the parameters (path, trajectory, free motion).
    pub fn damper_response(cell: &Cell, w: &Vector6<f64>) -> f64 {
        let c = cell.controller();
        let p = c.params();
        let (imp, traj, sp) = (&p.impedance, &p.switch.trajectory, &p.snap);
        let ratio = (0..6)
            .flat_map(|i| {
                let free = if i < 3 { sp.d_dam_t[i] } else { sp.d_dam_r[i - 3] };
                [
                    if imp.mass[i] > 0.0 {
                        imp.damping[i] / imp.mass[i]
                    } else {
                        0.0
                    },
                    traj.damping[i] / traj.mass[i],
                    free,
                ]
            })
            .fold(0.0, f64::max);
        ratio * p.sample_time * (c.data().jacobian.transpose() * w).amax()
    }
}

/// Runs the cell for `secs`, updating `stats`.
pub fn run_for(
    cell: &mut Cell,
    secs: f64,
    stats: &mut SoakStats,
    last_w: &mut Option<(Vector6<f64>, Vector6<f64>)>,
) -> Result<(), SimError> {
    let n = (secs / cell.dt()).round().max(1.0) as u64;
    for _ in 0..n {
        let before = *cell.controller().tau();
        let first = cell.steps() == 0;
        cell.step()?;
        let tau = *cell.controller().tau();
        if !tau.iter().all(|x| x.is_finite()) {
            return Err(SimError::invalid("tau", "non-finite", "finite torques"));
        }
        let w = cell.operator_wrench().total;
        // The wrench change that the measurement of this step saw: applied over the last two
        // plant steps.
        let dw = last_w.map_or_else(Vector6::zeros, |(w1, w2)| w1 - w2);
        *last_w = Some((w, last_w.map_or(w, |(w1, _)| w1)));
        if !first {
            let step = (tau - before).amax();
            stats.max_torque_step = stats.max_torque_step.max(step);
            let w_prev = last_w.map_or(w, |(_, w2)| w2);
            let excess = step - SoakStats::feedthrough(cell, &dw) - SoakStats::damper_response(cell, &w_prev);
            if excess > stats.max_excess_step {
                stats.max_excess_step = excess;
                stats.worst_t = cell.t();
            }
        }
        stats.min_joint_margin_deg = stats.min_joint_margin_deg.min(cell.joint_margin().to_degrees());
        stats.steps += 1;
        if stats.time_steps {
            stats.step_ns.push(cell.controller_step_ns());
        }
        if let Some((t0, t1)) = stats.dump {
            let t = cell.t();
            if t >= t0 && t <= t1 {
                let c = cell.controller();
                let s = c.signals();
                let q = cell.plant().output().q;
                let m = cell.plant().model();
                let margin: Vec<String> = (0..7)
                    .map(|i| format!("{:.1}", (q[i] - m.q_min()[i]).min(m.q_max()[i] - q[i]).to_degrees()))
                    .collect();
                let qd = cell.plant().output().qd;
                println!(
                    "{t:.3} {} tr {} w {:.2} manip {:.3} v {:.2} omega {:.2} qd {:.2?} margin [{}] tau {:.1?} lim {:.1?} op {:.1?} vin {:.2?} kappa {:.4?} tcp {:.4?} fe {:.1?}",
                    c.mode(),
                    s.in_transition,
                    s.handover_weight,
                    s.manipulability,
                    cell.tcp().vel().norm(),
                    cell.tcp().omega().norm(),
                    qd.as_slice(),
                    margin.join(" "),
                    tau.as_slice(),
                    s.tau_limit,
                    w.as_slice(),
                    s.v,
                    s.kappa_pos,
                    s.tcp_pos,
                    s.f_ext
                );
            }
        }
    }
    stats.sim_time = cell.t();
    Ok(())
}

/// Applies one action and runs the cell for the action's duration (at least `min_secs`).
pub fn apply(
    cell: &mut Cell,
    a: &Action,
    min_secs: f64,
    stats: &mut SoakStats,
    last_w: &mut Option<(Vector6<f64>, Vector6<f64>)>,
) -> Result<(), SimError> {
    let t = cell.t();
    let tcp = cell.tcp();
    let n_paths = cell.paths().len();
    let mut secs = min_secs;
    let change = |cell: &mut Cell, mode: Mode, params: ControllerParams, stats: &mut SoakStats| {
        match cell.configure(mode, params) {
            Ok(()) => stats.changes += 1,
            Err(SimError::Control(_)) => stats.refusals += 1,
            Err(e) => return Err(e),
        }
        Ok(())
    };
    // A person pushes, twists or shakes the drill with a hand on it: take hold first.
    if matches!(a, Action::Push { .. } | Action::Twist { .. } | Action::Vibrate { .. })
        && !cell.operator().hand.is_holding()
    {
        cell.operator_mut().grab(t, &tcp)?;
    }
    match *a {
        Action::Move { delta, secs: s } => {
            let pos = tcp.pos + Vector3::from(delta);
            cell.operator_mut().move_to(t, &tcp, s, pos, tcp.rot)?;
            secs = secs.max(s);
        }
        Action::Turn { deg, secs: s } => {
            let r = UnitQuaternion::from_scaled_axis(Vector3::from(deg).map(f64::to_radians)) * tcp.rot;
            cell.operator_mut().move_to(t, &tcp, s, tcp.pos, r)?;
            secs = secs.max(s);
        }
        Action::Push {
            force,
            ramp,
            hold,
            down,
        } => {
            let w = Vector6::new(force[0], force[1], force[2], 0.0, 0.0, 0.0);
            cell.operator_mut()
                .add_profile(t, w, ProfileFrame::World, ramp, hold, down, 0.0)?;
            secs = secs.max(ramp + hold + down);
        }
        Action::Twist {
            torque,
            ramp,
            hold,
            down,
        } => {
            let w = Vector6::new(0.0, 0.0, 0.0, torque[0], torque[1], torque[2]);
            cell.operator_mut()
                .add_profile(t, w, ProfileFrame::World, ramp, hold, down, 0.0)?;
            secs = secs.max(ramp + hold + down);
        }
        Action::Vibrate { amp, hz, secs: s } => {
            let w = Vector6::new(amp[0], amp[1], amp[2], 0.0, 0.0, 0.0);
            let op = cell.operator_mut();
            let id = op.add_profile(t, w, ProfileFrame::World, 0.2, s, 0.2, 0.0)?;
            op.set_profile_frequency(id, hz)?;
            secs = secs.max(s + 0.4);
        }
        Action::Grab => cell.operator_mut().grab(t, &tcp)?,
        Action::Release => cell.operator_mut().release(),
        Action::Brace(on) => cell.operator_mut().braced = on,
        Action::Spindle(on) => cell.set_spindle(on),
        Action::Configure { mode, path, preset } => {
            let p = Preset::ALL[preset % Preset::ALL.len()].params();
            let p = ControllerParams {
                tau_ext_feedback: cell.controller().params().tau_ext_feedback,
                ..p
            };
            change(cell, mode_of(mode, path, n_paths), p, stats)?;
        }
        Action::ModeOnly { mode, path } => {
            let p = *cell.controller().params();
            change(cell, mode_of(mode, path, n_paths), p, stats)?;
        }
        Action::PresetOnly { preset } => {
            let p = ControllerParams {
                tau_ext_feedback: cell.controller().params().tau_ext_feedback,
                ..Preset::ALL[preset % Preset::ALL.len()].params()
            };
            change(cell, cell.controller().mode(), p, stats)?;
        }
        Action::Gain { which, scale } => {
            let p = scaled(cell.controller().params(), which, scale);
            change(cell, cell.controller().mode(), p, stats)?;
        }
        Action::Feedback(on) => {
            let p = ControllerParams {
                tau_ext_feedback: on,
                ..*cell.controller().params()
            };
            change(cell, cell.controller().mode(), p, stats)?;
        }
        Action::Wait { secs: s } => secs = secs.max(s),
    }
    run_for(cell, secs, stats, last_w)
}

/// A random action (the long soak's operator): uniform over the kinds, with magnitudes a
/// person might produce (moves up to 15 cm, turns up to 30 deg, pushes up to 60 N, torques up
/// to 5 Nm, vibrations up to 20 N at 1-20 Hz) and every mode/preset/gain change.
pub fn random_action(rng: &mut impl rand::RngExt) -> Action {
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    let v3 = |u: &mut dyn FnMut(f64, f64) -> f64, m: f64| [u(-m, m), u(-m, m), u(-m, m)];
    match (u(0.0, 16.0)) as u32 {
        0 | 1 => Action::Move {
            delta: v3(&mut u, 0.15),
            secs: u(0.3, 3.0),
        },
        2 => Action::Turn {
            deg: v3(&mut u, 30.0),
            secs: u(0.3, 3.0),
        },
        3 => Action::Push {
            force: v3(&mut u, 35.0),
            ramp: u(0.1, 1.5),
            hold: u(0.0, 2.0),
            down: u(0.1, 1.5),
        },
        4 => Action::Twist {
            torque: v3(&mut u, 3.0),
            ramp: u(0.1, 1.0),
            hold: u(0.0, 1.5),
            down: u(0.1, 1.0),
        },
        5 => Action::Vibrate {
            amp: v3(&mut u, 12.0),
            hz: u(1.0, 20.0),
            secs: u(0.3, 2.0),
        },
        6 => Action::Grab,
        7 => Action::Release,
        8 => Action::Brace(u(0.0, 1.0) < 0.5),
        9 => Action::Spindle(u(0.0, 1.0) < 0.3),
        10 | 11 => Action::Configure {
            mode: u(0.0, 5.0) as usize,
            path: u(0.0, 8.0) as usize,
            preset: u(0.0, 3.0) as usize,
        },
        12 => Action::ModeOnly {
            mode: u(0.0, 5.0) as usize,
            path: u(0.0, 8.0) as usize,
        },
        13 => Action::PresetOnly {
            preset: u(0.0, 3.0) as usize,
        },
        14 => Action::Gain {
            which: u(0.0, 6.0) as usize,
            scale: u(0.5, 2.0),
        },
        _ => {
            if u(0.0, 1.0) < 0.5 {
                Action::Feedback(u(0.0, 1.0) < 0.5)
            } else {
                Action::Wait { secs: u(0.2, 2.0) }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_soak_gain_is_in_the_controllers_table() {
        for name in GAINS {
            assert!(gain(name).is_some(), "{name}");
        }
    }

    /// On the presets (equal entries within each group) scaling by the table's gain is scaling
    /// each entry by hand, entry by entry: the soak's runs did not change with the table.
    #[test]
    fn scaling_a_gain_scales_each_entry_it_stands_for() {
        for preset in [Preset::TeachIn, Preset::SnapIn, Preset::PathSwitch] {
            let base = preset.params();
            for (which, scale) in [(0, 1.7), (1, 0.6), (2, 1.3), (3, 0.55), (4, 1.9), (4, 0.5), (5, 2.0)] {
                let mut want = base;
                match which {
                    0 => (1..3).for_each(|i| want.impedance.stiffness[i] *= scale),
                    1 => (1..3).for_each(|i| want.impedance.damping[i] *= scale),
                    2 => (3..6).for_each(|i| want.impedance.stiffness[i] *= scale),
                    3 => want.snap.c_t *= scale,
                    4 => want.switch.b_th = (want.switch.b_th * scale).clamp(0.55, 0.95),
                    _ => want.observer.gain *= scale,
                }
                let got = scaled(&base, which, scale);
                assert_eq!(
                    serde_json::to_value(got).expect("json"),
                    serde_json::to_value(want).expect("json"),
                    "{preset:?} {} x {scale}",
                    GAINS[which]
                );
            }
        }
    }
}
