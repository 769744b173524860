//! The joint-space hold that drives the robot while the cell identifies its load: computed
//! torque with PID on a minimum-jerk trajectory, and the blend back to the controller's torque.

use nalgebra::SVector;
use pathsnap_models::Data;

type V7 = SVector<f64, 7>;

/// Minimum-jerk joint trajectory `a -> b` over `t_move`: position, velocity, acceleration.
fn min_jerk(a: &V7, b: &V7, t_move: f64, t: f64) -> (V7, V7, V7) {
    let s = (t / t_move).clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    let p = 10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2;
    let v = (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / t_move;
    let acc = (60.0 * s - 180.0 * s2 + 120.0 * s3) / (t_move * t_move);
    let d = b - a;
    if t >= t_move {
        return (*b, V7::zeros(), V7::zeros());
    }
    (a + d * p, d * v, d * acc)
}

/// Duration of a move: at least `move_time`, and long enough for 0.5 rad/s peak joint speed
/// (a minimum-jerk move peaks at 1.875 times its mean speed).
pub(crate) fn move_duration(a: &V7, b: &V7, move_time: f64) -> f64 {
    move_time.max(1.875 * (b - a).amax() / 0.5)
}

/// The joint-space hold's target over time.
#[derive(Debug, Clone)]
pub(crate) struct JointHold {
    /// Start pose [rad].
    pub from: V7,
    /// End pose [rad].
    pub to: V7,
    /// Start time [s].
    pub t0: f64,
    /// Duration of the move [s].
    pub duration: f64,
}

/// The identification's torque: the joint-space hold and the hand-back blend.
#[derive(Debug, Clone)]
pub(crate) struct Override {
    /// The hold's target motion.
    pub hold: JointHold,
    /// Pole of the hold's PID, `(s + w)^3` per unit inertia [rad/s].
    pub omega: f64,
    /// The integral term [rad/s^2]; `None` until the first step, which sets it so that the
    /// hold takes over the torque of the step before (bumpless), and again after installing
    /// a model.
    pub integral: Option<V7>,
    /// `Some(t_start)` while blending back to the controller.
    pub blend_from: Option<f64>,
}

fn smoothstep(x: f64) -> f64 {
    let s = x.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Duration of the hand-back blend [s].
pub(crate) const BLEND_TIME: f64 = 0.5;

impl Override {
    /// The torque to apply at time `t` (step `dt`) on the controller's model data (M, C, g at
    /// the measured state), given the controller's `tau_ctrl` and the torque of the last step.
    /// Computed torque with PID on the joint error: the integral removes the sag a wrong
    /// gravity model would leave.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn torque(
        &mut self,
        t: f64,
        dt: f64,
        q: &V7,
        qd: &V7,
        data: &Data<7>,
        tau_ctrl: &V7,
        tau_last: Option<&V7>,
    ) -> V7 {
        let h = &self.hold;
        let (qr, qdr, qddr) = min_jerk(&h.from, &h.to, h.duration, t - h.t0);
        let w = self.omega;
        let e = qr - q;
        let a = qddr + e * (3.0 * w * w) + (qdr - qd) * (3.0 * w);
        let base = data.gravity + data.coriolis * qd + data.mass_matrix * a;
        let z = match (self.integral, tau_last) {
            (Some(z), _) => z,
            (None, Some(last)) => data
                .mass_matrix
                .cholesky()
                .map_or(V7::zeros(), |c| c.solve(&(last - base))),
            (None, None) => V7::zeros(),
        };
        let hold = base + data.mass_matrix * z;
        self.integral = Some(z + e * (w * w * w * dt));
        match self.blend_from {
            None => hold,
            Some(t0) => {
                let s = smoothstep((t - t0) / BLEND_TIME);
                hold * (1.0 - s) + tau_ctrl * s
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_minimum_jerk_move_is_smooth_and_its_rates_are_the_derivatives() {
        let a = V7::from_fn(|i, _| 0.1 * i as f64 - 0.3);
        let b = V7::from_fn(|i, _| 0.5 - 0.07 * i as f64);
        let t_move = 2.0;
        // Starts and ends at rest, exactly at the end points.
        let (p0, v0, acc0) = min_jerk(&a, &b, t_move, 0.0);
        assert_eq!((p0, v0, acc0), (a, V7::zeros(), V7::zeros()));
        let (p1, v1, acc1) = min_jerk(&a, &b, t_move, t_move);
        assert_eq!((p1, v1, acc1), (b, V7::zeros(), V7::zeros()));
        // Central differences (step 1e-5 s: truncation ~1e-10, rounding ~1e-11).
        let h = 1e-5;
        for k in 1..20 {
            let t = t_move * k as f64 / 20.0;
            let (_, v, acc) = min_jerk(&a, &b, t_move, t);
            let (pm, vm, _) = min_jerk(&a, &b, t_move, t - h);
            let (pp, vp, _) = min_jerk(&a, &b, t_move, t + h);
            assert!(((pp - pm) / (2.0 * h) - v).amax() < 1e-8, "velocity at {t}");
            assert!(((vp - vm) / (2.0 * h) - acc).amax() < 1e-7, "acceleration at {t}");
        }
        // The peak speed, at mid-move, is 1.875 times the mean speed: what move_duration uses.
        let (_, v_mid, _) = min_jerk(&a, &b, t_move, 0.5 * t_move);
        let mean = (b - a) / t_move;
        assert!((v_mid - mean * 1.875).amax() < 1e-12);
        let d = move_duration(&a, &b, 0.1);
        let (_, v_peak, _) = min_jerk(&a, &b, d, 0.5 * d);
        assert!((v_peak.amax() - 0.5).abs() < 1e-12, "peak {} rad/s", v_peak.amax());
    }
}
