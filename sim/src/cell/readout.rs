//! What a host reads of the cell ([`Readout`]): one `Copy` snapshot of the plant's measured
//! pose and joints, the controller's mode and active path, the wrenches on the TCP and the
//! run's counters, with the per-path signals of the first `N` paths (a host with `N` path
//! slots, e.g. the cell FMU's 8): distance, attraction, weight and belief, as the controller's
//! [`Signals`] report them for every mode. [`Cell::readout`] is
//! the cell after its last step, [`Cell::initial_readout`] the cell at `t = 0` as
//! [`Cell::new`] built it.
//!
//! The recording ([`crate::messages`]) writes the same plant quantities with the same
//! conversions, but of the state at the *start* of each step (next to the command computed
//! from it), so it does not read them from here.

use pathsnap_control::{Mode, PathSignals, Signals};
use pathsnap_models::spatial::quat_wxyz;
use pathsnap_plant::PlantOutput;

use super::Cell;

/// The cell at one instant, as its hosts report it. Vectors are in the base frame, wrenches
/// `[force; torque]` \[N, Nm\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readout<const N: usize> {
    /// Cell time \[s\] (the plant's).
    pub t: f64,
    /// The plant's TCP position \[m\].
    pub tcp_pos: [f64; 3],
    /// The plant's TCP orientation (w, x, y, z), `w >= 0`.
    pub tcp_quat: [f64; 4],
    /// The plant's measured joint positions \[rad\].
    pub q: [f64; 7],
    /// The controller's mode.
    pub mode: Mode,
    /// Number of the cell's paths (may exceed `N`).
    pub n_paths: usize,
    /// The path the controller is on, 0-based ([`Signals::active_path`]: the Snap-In path
    /// whose weight exceeds 0.5, the path Path Switch or path following follows; may be `N`
    /// or more).
    pub active_path: Option<usize>,
    /// The weight of each of the first `N` paths ([`Signals::path_weight`]: Snap-In's `mu_i`,
    /// 1 on the followed path in path following; 0 for a slot without a path).
    pub mu: [f64; N],
    /// The Path Switch belief (4.35) of each of the first `N` paths ([`Signals::path_belief`];
    /// 0 in the other modes and for a slot without a path).
    pub belief: [f64; N],
    /// A Path Switch transition between paths runs ([`Signals::switching`]).
    pub in_transition: bool,
    /// The distance `d_t` of the TCP from each of the first `N` paths \[m\] (0 for a slot
    /// without a path, and outside the path modes).
    pub distance: [f64; N],
    /// The weighted transversal spring force `mu_t |K_t e_t|` toward each of the first `N`
    /// paths \[N\] (Snap-In; 0 otherwise).
    pub attraction: [f64; N],
    /// The operator's wrench on the TCP during the last step.
    pub f_operator: [f64; 6],
    /// The drill's wrench on the TCP during the last step.
    pub f_drill: [f64; 6],
    /// The controller's estimate of the external TCP wrench.
    pub f_est: [f64; 6],
    /// Holes drilled through so far.
    pub holes_drilled: u64,
    /// Completed Path Switches so far.
    pub switches: usize,
    /// Snap-Ins so far (a path's weight rose above [`crate::SNAP_IN`]).
    pub snaps: usize,
}

impl<const N: usize> Default for Readout<N> {
    /// Nothing yet: every value 0, the identity orientation, gravity compensation.
    fn default() -> Self {
        Self {
            t: 0.0,
            tcp_pos: [0.0; 3],
            tcp_quat: [1.0, 0.0, 0.0, 0.0],
            q: [0.0; 7],
            mode: Mode::GravityCompensation,
            n_paths: 0,
            active_path: None,
            mu: [0.0; N],
            belief: [0.0; N],
            in_transition: false,
            distance: [0.0; N],
            attraction: [0.0; N],
            f_operator: [0.0; 6],
            f_drill: [0.0; 6],
            f_est: [0.0; 6],
            holes_drilled: 0,
            switches: 0,
            snaps: 0,
        }
    }
}

impl<const N: usize> Readout<N> {
    /// The plant's part of `o`, the cell's mode and paths; everything else 0.
    fn of_plant(o: &PlantOutput<7>, cell: &Cell) -> Self {
        Self {
            t: o.t,
            tcp_pos: o.tcp_pos.into(),
            tcp_quat: quat_wxyz(&o.tcp_rot),
            q: o.q.into(),
            mode: cell.ctrl.mode(),
            n_paths: cell.paths.len(),
            ..Self::default()
        }
    }
}

impl Cell {
    /// The cell after its last step: the plant's output, the controller's mode and signals
    /// of that step, the wrenches of the step, the counters so far.
    pub fn readout<const N: usize>(&self) -> Readout<N> {
        let s: &Signals = self.ctrl.signals();
        let per_path = |f: fn(&PathSignals) -> f64| std::array::from_fn(|i| s.paths.get(i).map_or(0.0, f));
        Readout {
            active_path: s.active_path(),
            mu: std::array::from_fn(|i| s.path_weight(i)),
            belief: std::array::from_fn(|i| s.path_belief(i)),
            in_transition: s.switching(),
            distance: per_path(|p| p.d_t),
            attraction: per_path(|p| p.attraction_t),
            f_operator: self.last_op.total.into(),
            f_drill: self.last_drill.wrench.into(),
            f_est: s.f_est,
            holes_drilled: self.holes_drilled,
            switches: self.switches.iter().filter(|s| s.completed).count(),
            snaps: self.snaps.iter().filter(|s| s.event == "in").count(),
            ..Readout::of_plant(self.plant.output(), self)
        }
    }

    /// The cell at `t = 0` as [`Cell::new`] built it (the plant at rest at `q0`, every signal,
    /// wrench and counter 0, no active path), with the controller's mode and paths now: a host that first
    /// sees the cell after its first step (a step hook) gets the mode of that step, which a
    /// script may have changed from the configured one. It stays the same however far the
    /// cell has run, also after a load-data identification before the first step.
    pub fn initial_readout<const N: usize>(&self) -> Readout<N> {
        Readout::of_plant(&self.initial, self)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{SVector, UnitQuaternion};
    use pathsnap_models::iiwa14;
    use pathsnap_plant::{Plant, PlantState};

    use pathsnap_control::Mode;

    use crate::{Cell, CellConfig, PushParams};

    #[test]
    fn the_initial_readout_is_a_plant_at_rest_at_q0_and_stays_so() {
        let config = CellConfig::default();
        let mut cell = Cell::new(config.clone()).expect("the reference cell");
        // Independently: a plant built at rest at q0 from the configuration.
        let model = iiwa14(config.plant_inertia, config.tool).expect("model");
        let mut plant_cfg = config.plant.clone();
        plant_cfg.sensor_noise.seed = config.seed;
        let plant = Plant::new(model, plant_cfg, PlantState::at_rest(SVector::from(config.q0))).expect("plant");
        let o = plant.output();
        let r0 = cell.initial_readout::<4>();
        assert_eq!((r0.t, r0.q, r0.tcp_pos), (0.0, config.q0, o.tcp_pos.into()));
        assert_eq!((r0.mode, r0.n_paths), (config.mode, 3));
        assert_eq!((r0.f_operator, r0.distance, r0.switches), ([0.0; 6], [0.0; 4], 0));
        // The quaternion is the plant's rotation, with w >= 0.
        let [w, x, y, z] = r0.tcp_quat;
        let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)).to_rotation_matrix();
        assert!((rot.matrix() - o.tcp_rot).amax() < 1e-14 && w >= 0.0);
        assert_eq!(cell.readout::<4>(), r0, "before the first step the cell is as built");
        for _ in 0..20 {
            cell.step().expect("step");
        }
        assert_eq!(cell.initial_readout::<4>(), r0);
        let r = cell.readout::<4>();
        assert!((r.t - 0.02).abs() < 1e-12, "{}", r.t);
        assert_eq!(r.q, <[f64; 7]>::from(cell.plant().output().q));
        assert_eq!(r.f_drill, <[f64; 6]>::from(cell.drill_output().wrench));
    }

    #[test]
    fn the_per_path_slots_hold_the_first_paths_and_zeros_beyond() {
        let mut cell = Cell::new(CellConfig::default()).expect("the reference cell");
        cell.set_mode(pathsnap_control::Mode::SnapIn).expect("Snap-In");
        cell.step().expect("step");
        let s = cell.controller().signals();
        assert_eq!(s.paths.len(), 3);
        let wide = cell.readout::<5>();
        let narrow = cell.readout::<2>();
        for i in 0..3 {
            assert_eq!(wide.distance[i], s.paths[i].d_t);
            assert_eq!(wide.attraction[i], s.paths[i].attraction_t);
        }
        assert!(wide.distance[0] > 0.0 && wide.distance[0] < 0.1, "{:?}", wide.distance);
        assert_eq!(
            (wide.distance[3], wide.distance[4], wide.attraction[4]),
            (0.0, 0.0, 0.0)
        );
        assert_eq!(narrow.distance, [wide.distance[0], wide.distance[1]]);
        assert_eq!((narrow.n_paths, narrow.mode), (3, pathsnap_control::Mode::SnapIn));
    }

    #[test]
    fn the_per_path_signals_are_the_controllers_weights_beliefs_and_active_path() {
        let mut cell = Cell::new(CellConfig::default()).expect("the reference cell");
        // Snap-In at the start pose, 0.4 mm from hole 1: each slot's weight is the path's mu_i
        // (4.11), hole 1 is snapped in (mu_1 > 0.5), no belief, no transition.
        cell.set_mode(Mode::SnapIn).expect("Snap-In");
        for _ in 0..200 {
            cell.step().expect("step");
        }
        let (s, r) = (cell.controller().signals(), cell.readout::<4>());
        for i in 0..3 {
            assert_eq!(r.mu[i], s.paths[i].mu, "slot {i}");
        }
        assert!(r.mu[0] > 0.95 && r.mu[1] < 1e-9 && r.mu[3] == 0.0, "{:?}", r.mu);
        assert_eq!((r.active_path, r.belief, r.in_transition), (Some(0), [0.0; 4], false));
        // The cell as built shows none of it, however far it has run.
        let r0 = cell.initial_readout::<4>();
        assert_eq!(
            (r0.active_path, r0.mu, r0.belief, r0.in_transition),
            (None, [0.0; 4], [0.0; 4], false)
        );
        // Path following on the third path: weight 1 there and 0 elsewhere, from its first
        // step; once its entry transition is over, it is the active path, reported also beyond
        // the slots of a narrow readout.
        cell.set_mode(Mode::PathFollowing { path: 2 }).expect("path following");
        let mut entry_steps = 0;
        loop {
            cell.step().expect("step");
            entry_steps += 1;
            let r = cell.readout::<4>();
            assert_eq!(r.mu, [0.0, 0.0, 1.0, 0.0]);
            if r.active_path.is_some() || entry_steps == 20_000 {
                break;
            }
        }
        let narrow = cell.readout::<2>();
        assert_eq!(
            (narrow.active_path, narrow.mu),
            (Some(2), [0.0, 0.0]),
            "{entry_steps} steps"
        );
        let on = cell.readout::<3>().distance[2];
        assert!(on < 1e-3, "{on} m from the path");
    }

    #[test]
    fn a_path_switch_reports_its_beliefs_and_transition_then_the_new_active_path() {
        let config = CellConfig {
            mode: Mode::PathSwitch,
            ..CellConfig::default()
        };
        let mut cell = Cell::new(config).expect("the reference cell");
        for _ in 0..1000 {
            cell.step().expect("step");
        }
        assert_eq!(cell.readout::<4>().belief, [1.0, 0.0, 0.0, 0.0], "all belief on hole 1");
        // Guide the drill between the holes, then push toward hole 2 (as the regression
        // scenario of a switch does).
        let (t, tcp) = (cell.t(), cell.tcp());
        let between = nalgebra::Vector3::new(0.55, -0.30, 0.50);
        cell.operator_mut()
            .move_to(t, &tcp, 3.0, between, tcp.rot)
            .expect("move");
        for _ in 0..4500 {
            cell.step().expect("step");
        }
        cell.start_push_toward(1, PushParams::default()).expect("push");
        let mut transition_steps = 0;
        for _ in 0..20_000 {
            cell.step().expect("step");
            let (s, r) = (cell.controller().signals(), cell.readout::<4>());
            assert_eq!(r.in_transition, s.in_transition, "at t = {}", r.t);
            assert_eq!(&r.belief[..3], s.beliefs.as_slice(), "at t = {}", r.t);
            if r.in_transition {
                transition_steps += 1;
                assert_eq!(r.active_path, None, "no path is active during a transition");
            }
            if r.switches == 1 {
                break;
            }
        }
        let r = cell.readout::<4>();
        assert_eq!(r.switches, 1, "the push switched within 20 s");
        assert!(transition_steps > 100, "{transition_steps} steps of transition");
        assert_eq!((r.active_path, r.in_transition), (Some(1), false));
        assert!(r.belief[1] > 0.5 && r.mu[1] > 0.5, "{:?} {:?}", r.belief, r.mu);
    }
}
