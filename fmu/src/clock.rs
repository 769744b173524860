//! Time keeping: communication time and the integer internal tick counter.
//!
//! Tick `n` advances the model from `start + n*dt` to `start + (n+1)*dt`; tick times are
//! always computed from the integer counter, never accumulated, so there is no drift.
//! See the crate docs ("Tick rule") for the `fmi2DoStep` rule implemented by
//! [`Clock::plan_step`].

use crate::info::StepPolicy;

/// Relative tolerance used for time comparisons (communication point, tick grid,
/// stop time).
pub const TIME_RTOL: f64 = 1e-9;

/// Largest tick count we accept (integers above 2^53 are not exact in f64).
const MAX_TICKS: f64 = 9_007_199_254_740_992.0;

/// Tolerance `1e-9 * max(1, |x|)`.
pub fn tol(x: f64) -> f64 {
    TIME_RTOL * x.abs().max(1.0)
}

/// The layer's time state of one instance (part of every FMU state snapshot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Clock {
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    /// Completed internal ticks since `start_time`.
    pub ticks: u64,
    /// Current communication point.
    pub comm_time: f64,
    /// Answer to `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub last_successful_time: f64,
    /// Answer to `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub terminate_requested: bool,
}

/// Outcome of [`Clock::plan_step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepPlan {
    /// Tick counter to reach.
    pub target_ticks: u64,
    /// New communication point.
    pub end_time: f64,
}

/// Why `fmi2DoStep(t, h)` was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub(crate) enum StepPlanError {
    #[error("currentCommunicationPoint {0} is not finite")]
    NonFiniteTime(f64),
    #[error("communicationStepSize must be finite and > 0, got {0}")]
    BadStepSize(f64),
    #[error("currentCommunicationPoint {t} does not match the instance time {instance} (tolerance {tolerance:e})")]
    TimeMismatch { t: f64, instance: f64, tolerance: f64 },
    #[error("step to {0} exceeds the tick counter range")]
    TickOverflow(f64),
    #[error(
        "communicationStepSize {h} is not an integer multiple of the internal tick {dt} s (this model requires communication points on the tick grid)"
    )]
    NotAMultiple { h: f64, dt: f64 },
    #[error("step to {end} goes beyond the stopTime {stop} given to fmi2SetupExperiment")]
    BeyondStop { end: f64, stop: f64 },
}

impl Clock {
    pub fn new(start_time: f64) -> Clock {
        Clock {
            start_time,
            stop_time: None,
            tolerance: None,
            ticks: 0,
            comm_time: start_time,
            last_successful_time: start_time,
            terminate_requested: false,
        }
    }

    /// Start time of tick `n`.
    pub fn tick_time(&self, n: u64, dt: f64) -> f64 {
        self.start_time + (n as f64) * dt
    }

    /// Validates `fmi2DoStep(t, h)` and computes the tick target (see crate docs).
    pub fn plan_step(&self, t: f64, h: f64, dt: f64, policy: StepPolicy) -> Result<StepPlan, StepPlanError> {
        if !t.is_finite() {
            return Err(StepPlanError::NonFiniteTime(t));
        }
        if !h.is_finite() || h <= 0.0 {
            return Err(StepPlanError::BadStepSize(h));
        }
        if (t - self.comm_time).abs() > tol(self.comm_time) {
            return Err(StepPlanError::TimeMismatch {
                t,
                instance: self.comm_time,
                tolerance: tol(self.comm_time),
            });
        }
        let end = self.comm_time + h;
        let x = (end - self.start_time) / dt;
        if !x.is_finite() || x >= MAX_TICKS {
            return Err(StepPlanError::TickOverflow(end));
        }
        let k = x.round();
        let (target, end_time) = if (x - k).abs() <= tol(x) {
            (k, self.start_time + k * dt)
        } else {
            match policy {
                StepPolicy::RequireMultiple => return Err(StepPlanError::NotAMultiple { h, dt }),
                StepPolicy::SampleAndHold => (x.floor(), end),
            }
        };
        // Float -> int: `target` is a non-negative integer-valued f64 below 2^53 here
        // (x >= ticks >= 0 because end > comm_time >= start_time).
        let target = if target < 0.0 { 0 } else { target as u64 };
        let target = target.max(self.ticks);
        if let Some(stop) = self.stop_time {
            if end_time > stop + tol(stop) {
                return Err(StepPlanError::BeyondStop { end: end_time, stop });
            }
        }
        Ok(StepPlan {
            target_ticks: target,
            end_time,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_multiples_snap_to_the_grid() {
        let mut c = Clock::new(0.0);
        for i in 1..=1000u64 {
            let t = (i - 1) as f64 * 0.003;
            let p = c.plan_step(t, 0.003, 0.001, StepPolicy::RequireMultiple).expect("ok");
            assert_eq!(p.target_ticks, 3 * i);
            assert_eq!(p.end_time, 0.001 * (3 * i) as f64);
            c.ticks = p.target_ticks;
            c.comm_time = p.end_time;
        }
    }

    #[test]
    fn sample_and_hold_between_ticks() {
        let mut c = Clock::new(0.0);
        let p = c.plan_step(0.0, 0.0015, 0.001, StepPolicy::SampleAndHold).expect("ok");
        assert_eq!(p.target_ticks, 1);
        assert_eq!(p.end_time, 0.0015);
        c.ticks = 1;
        c.comm_time = p.end_time;
        let p = c
            .plan_step(0.0015, 0.0005, 0.001, StepPolicy::SampleAndHold)
            .expect("ok");
        assert_eq!(p.target_ticks, 2);
        assert_eq!(p.end_time, 0.002);
        assert!(Clock::new(0.0)
            .plan_step(0.0, 0.0015, 0.001, StepPolicy::RequireMultiple)
            .is_err());
    }

    #[test]
    fn rejects_bad_arguments() {
        let c = Clock::new(1.0);
        let p = StepPolicy::SampleAndHold;
        assert!(c.plan_step(1.0, 0.0, 0.001, p).is_err());
        assert!(c.plan_step(1.0, -0.001, 0.001, p).is_err());
        assert!(c.plan_step(1.0, f64::NAN, 0.001, p).is_err());
        assert!(c.plan_step(1.1, 0.001, 0.001, p).is_err());
        assert!(c.plan_step(1.0 + 1e-12, 0.001, 0.001, p).is_ok());
        let mut s = Clock::new(0.0);
        s.stop_time = Some(0.002);
        assert!(s.plan_step(0.0, 0.002, 0.001, p).is_ok());
        assert!(s.plan_step(0.0, 0.003, 0.001, p).is_err());
    }
}
