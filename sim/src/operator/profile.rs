//! An explicit force/torque profile of the operator: a wrench scaled by a trapezoid level
//! (ramp up, hold, ramp down), released early from its current level.

use nalgebra::Vector6;

use crate::error::{check_finite, SimError};

/// How a profile's wrench is directed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProfileFrame {
    /// The wrench is given in the base frame.
    World,
    /// The force is `W[0]` along the current drill axis (TCP z), the torque `W[3]` about it.
    DrillAxis,
}

/// A force/torque profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    /// The profile's id ([`crate::Operator::add_profile`]).
    pub id: u64,
    /// Wrench at full level [N, Nm].
    pub wrench: Vector6<f64>,
    /// How the wrench is directed.
    pub frame: ProfileFrame,
    /// Start time \[s\].
    pub t0: f64,
    /// Ramp-up time \[s\].
    pub ramp_up: f64,
    /// Hold time at full level \[s\]; infinite = until released.
    pub hold: f64,
    /// Ramp-down time \[s\].
    pub ramp_down: f64,
    /// Relative noise standard deviation (0.1 = 10 % of the wrench), low-passed like tremor.
    pub noise: f64,
    /// Oscillation frequency \[Hz\]: the wrench is multiplied by `sin(2 pi f (t - t0))` (a zero-mean
    /// vibration); 0 = steady.
    pub hz: f64,
    /// `(t, level)` when [`Operator::release_profile`](crate::Operator::release_profile) was called.
    pub(crate) released: Option<(f64, f64)>,
}

impl Profile {
    /// A validated profile starting at `t0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: u64,
        wrench: Vector6<f64>,
        frame: ProfileFrame,
        t0: f64,
        ramp_up: f64,
        hold: f64,
        ramp_down: f64,
        noise: f64,
    ) -> Result<Self, SimError> {
        check_finite("push.wrench", wrench.as_slice())?;
        if wrench.fixed_rows::<3>(0).norm() > 1000.0 || wrench.fixed_rows::<3>(3).norm() > 200.0 {
            return Err(SimError::invalid(
                "push.wrench",
                format!("{:?}", wrench.as_slice()),
                "|force| <= 1000 N and |torque| <= 200 Nm",
            ));
        }
        for (name, v) in [("push.ramp", ramp_up), ("push.down", ramp_down)] {
            check_finite(name, &[v])?;
            if !(0.0..=600.0).contains(&v) {
                return Err(SimError::invalid(name, format!("{v} s"), "0 ..= 600 s"));
            }
        }
        if hold.is_nan() || hold < 0.0 {
            return Err(SimError::invalid(
                "push.hold",
                format!("{hold} s"),
                ">= 0 s (inf: until released)",
            ));
        }
        check_finite("push.noise", &[noise])?;
        if !(0.0..=1.0).contains(&noise) {
            return Err(SimError::invalid("push.noise", noise, "0 ..= 1 (relative)"));
        }
        Ok(Self {
            id,
            wrench,
            frame,
            t0,
            ramp_up,
            hold,
            ramp_down,
            noise,
            hz: 0.0,
            released: None,
        })
    }

    /// The trapezoid level in [0, 1] at time t.
    pub fn level(&self, t: f64) -> f64 {
        let ramp = |x: f64, d: f64| if d <= 0.0 { 1.0 } else { (x / d).clamp(0.0, 1.0) };
        if let Some((tr, lr)) = self.released {
            return lr * (1.0 - ramp(t - tr, self.ramp_down));
        }
        let s = t - self.t0;
        if s < 0.0 {
            return 0.0;
        }
        let up = ramp(s, self.ramp_up);
        let down_start = self.ramp_up + self.hold;
        if s <= down_start {
            up
        } else {
            1.0 - ramp(s - down_start, self.ramp_down)
        }
    }

    /// The profile has ended (level 0 after its ramp-down).
    pub fn finished(&self, t: f64) -> bool {
        match self.released {
            Some((tr, _)) => t >= tr + self.ramp_down,
            None => t >= self.t0 + self.ramp_up + self.hold + self.ramp_down,
        }
    }
}
