//! Whether a transition's target pose is reachable within the joint limits: damped
//! least-squares inverse kinematics with joint-centring in the nullspace, run a few iterations
//! per control step (a bounded share of the step's time) until it converges or gives up.

use nalgebra::{SVector, UnitQuaternion, Vector3, Vector6};
use pathsnap_models::{forward_kinematics, kinematics::tcp_jacobian, Data, RobotModel};
use serde::{Deserialize, Serialize};

/// At most this many iterations in all (~0.3 us each; a reachable target converges in ~10).
pub const IK_ITERATIONS: usize = 100;

/// At most this many iterations in one control step (about 3 us).
pub const IK_ITERATIONS_PER_STEP: usize = 10;

/// Margin kept from every joint limit \[rad\] (2 deg).
pub const IK_LIMIT_MARGIN: f64 = 0.034_906_585_039_886_59;

/// An inverse-kinematics search under way.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct IkSearch<const N: usize> {
    /// The current iterate.
    pub q: SVector<f64, N>,
    /// Iterations done so far.
    pub iterations: usize,
}

/// The outcome of [`IkSearch::iterate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reach {
    /// The pose is reached within the limits.
    Reachable,
    /// No convergence within [`IK_ITERATIONS`] (or a singular step).
    Unreachable,
    /// Not decided yet: call again.
    Pending,
}

impl<const N: usize> IkSearch<N> {
    /// A search starting at `q` (clamped into the limits with the margin).
    pub fn new(model: &RobotModel<N>, q: &SVector<f64, N>) -> Self {
        let (lo, hi) = limits(model);
        Self {
            q: q.zip_zip_map(&lo, &hi, |x, l, h| x.clamp(l, h)),
            iterations: 0,
        }
    }

    /// At most `budget` more iterations toward `(pos, rot)`. Uses `data` as scratch.
    pub fn iterate(
        &mut self,
        model: &RobotModel<N>,
        data: &mut Data<N>,
        pos: &Vector3<f64>,
        rot: &UnitQuaternion<f64>,
        budget: usize,
    ) -> Reach {
        let (lo, hi) = limits(model);
        for _ in 0..budget {
            if self.iterations >= IK_ITERATIONS {
                return Reach::Unreachable;
            }
            self.iterations += 1;
            let q = self.q;
            forward_kinematics(model, data, &q);
            let tcp_rot = crate::rotation::quat_from_matrix(&data.tcp_rot);
            let e_p = pos - data.tcp_pos;
            let e_r = (rot * tcp_rot.inverse()).scaled_axis();
            if e_p.norm() < 1e-4 && e_r.norm() < 1e-3 {
                return Reach::Reachable;
            }
            let j = *tcp_jacobian(model, data, &q);
            let e = Vector6::new(e_p.x, e_p.y, e_p.z, e_r.x, e_r.y, e_r.z);
            let jjt = j * j.transpose() + nalgebra::Matrix6::identity() * 1e-4;
            let Some(chol) = jjt.cholesky() else {
                return Reach::Unreachable;
            };
            let mut step = j.transpose() * chol.solve(&e);
            // Secondary task in the nullspace: stay near the middle of the joint ranges, so the
            // search does not get stuck at a limit when another elbow position reaches the pose.
            let mid = 0.5 * (lo + hi);
            let centre = (mid - q).component_div(&(hi - lo).map(|r| r * r)).scale(0.5);
            step += centre - j.transpose() * chol.solve(&(j * centre));
            let n = step.abs().max();
            if n > 0.2 {
                step *= 0.2 / n;
            }
            self.q = (q + step).zip_zip_map(&lo, &hi, |x, l, h| x.clamp(l, h));
        }
        if self.iterations >= IK_ITERATIONS {
            Reach::Unreachable
        } else {
            Reach::Pending
        }
    }
}

fn limits<const N: usize>(model: &RobotModel<N>) -> (SVector<f64, N>, SVector<f64, N>) {
    (
        model.q_min().add_scalar(IK_LIMIT_MARGIN),
        model.q_max().add_scalar(-IK_LIMIT_MARGIN),
    )
}

/// Whether the pose `(pos, rot)` is reachable within the joint limits (with the margin), by a
/// whole search from `q` at once (for checks outside the control step).
pub fn reachable<const N: usize>(
    model: &RobotModel<N>,
    data: &mut Data<N>,
    q: &SVector<f64, N>,
    pos: &Vector3<f64>,
    rot: &UnitQuaternion<f64>,
) -> bool {
    IkSearch::new(model, q).iterate(model, data, pos, rot, IK_ITERATIONS) == Reach::Reachable
}
