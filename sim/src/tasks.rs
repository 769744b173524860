//! Operator behaviours that span many steps: drilling a hole (the four phases of Figure 5.7)
//! and pushing toward another path to start a Path Switch (Figure 5.10). Their state machines
//! are stepped by [`crate::Cell`]; the parameters are what a person does, documented here.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, SimError};

/// How the operator drills a hole.
///
/// Defaults: push 35 N (the thrust law of `pathsnap_plant::drill` gives a 3.6 mm/s feed in
/// plywood, inside the 2-8 mm/s of hand-fed drilling) ramped up over 0.5 s; approach along the
/// drill axis to 3 mm before the panel at a peak speed of 0.1 m/s (the "rather fast" first phase
/// of Figure 5.7); after the breakthrough the operator keeps pushing for the reaction time
/// (`OperatorParams::reaction_time`), then holds the drill where it is, waits 0.3 s and pulls
/// it back along the axis to where the approach started at a peak speed of 0.08 m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrillTaskParams {
    /// Push along the drill axis \[N\], 1 ..= 200.
    pub force: f64,
    /// Ramp-up time of the push \[s\], 0 ..= 10.
    pub ramp: f64,
    /// Peak speed of the approach [m/s], 0.005 ..= 1.
    pub approach_speed: f64,
    /// Where the approach stops before the front surface \[m\], 0 ..= 0.05.
    pub standoff: f64,
    /// Peak speed of the retract [m/s], 0.005 ..= 1.
    pub retract_speed: f64,
    /// Pause between stopping after the breakthrough and retracting \[s\], 0 ..= 10.
    pub dwell: f64,
    /// Give up when the bit has not broken through after this long \[s\], 1 ..= 600.
    pub timeout: f64,
    /// Farthest panel ahead of the drill tip the operator drills \[m\], 0.01 ..= 1.
    pub max_reach: f64,
    /// Switch the spindle off after the retract.
    pub spindle_off_after: bool,
}

impl Default for DrillTaskParams {
    fn default() -> Self {
        Self {
            force: 35.0,
            ramp: 0.5,
            approach_speed: 0.1,
            standoff: 0.003,
            retract_speed: 0.08,
            dwell: 0.3,
            timeout: 30.0,
            max_reach: 0.3,
            spindle_off_after: true,
        }
    }
}

fn range(name: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), SimError> {
    check_finite(name, &[v])?;
    if v < lo || v > hi {
        return Err(SimError::invalid(
            name,
            format!("{v}{unit}"),
            format!("{lo} ..= {hi}{unit}"),
        ));
    }
    Ok(())
}

impl DrillTaskParams {
    /// Checks every parameter against its documented range.
    pub fn validate(&self) -> Result<(), SimError> {
        range("drill.force", self.force, 1.0, 200.0, " N")?;
        range("drill.ramp", self.ramp, 0.0, 10.0, " s")?;
        range("drill.approach_speed", self.approach_speed, 0.005, 1.0, " m/s")?;
        range("drill.standoff", self.standoff, 0.0, 0.05, " m")?;
        range("drill.retract_speed", self.retract_speed, 0.005, 1.0, " m/s")?;
        range("drill.dwell", self.dwell, 0.0, 10.0, " s")?;
        range("drill.timeout", self.timeout, 1.0, 600.0, " s")?;
        range("drill.max_reach", self.max_reach, 0.01, 1.0, " m")
    }
}

/// Where a drilling operation is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DrillStage {
    /// Moving the tip to the panel; the move ends at `until`.
    Approach {
        /// End of the move \[s\].
        until: f64,
    },
    /// Pushing with the spindle on; the push profile, since when.
    Push {
        /// The push profile's id.
        profile: u64,
        /// Start of the push \[s\].
        since: f64,
    },
    /// Broke through at `at`; still pushing until the reaction time has passed.
    Breakthrough {
        /// When the bit broke through \[s\].
        at: f64,
        /// The push profile's id.
        profile: u64,
    },
    /// Holding still until `until`.
    Dwell {
        /// End of the pause \[s\].
        until: f64,
    },
    /// Pulling back; the move ends at `until`.
    Retract {
        /// End of the move \[s\].
        until: f64,
    },
    /// Finished (`through`: the bit broke through).
    Done {
        /// Whether the bit broke through.
        through: bool,
    },
}

impl DrillStage {
    /// The stage's name.
    pub fn name(&self) -> &'static str {
        match self {
            DrillStage::Approach { .. } => "approach",
            DrillStage::Push { .. } => "drilling",
            DrillStage::Breakthrough { .. } => "breakthrough",
            DrillStage::Dwell { .. } => "dwell",
            DrillStage::Retract { .. } => "retract",
            DrillStage::Done { .. } => "done",
        }
    }
}

/// A drilling operation in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrillTask {
    /// How the operator drills.
    pub params: DrillTaskParams,
    /// The path active when it started (the one being drilled), if any.
    pub path: Option<usize>,
    /// The panel drilled (0-based).
    pub panel: usize,
    /// Where the operation is.
    pub stage: DrillStage,
    /// When it started \[s\].
    pub started: f64,
    /// The TCP position at the start, where the retract ends \[m\].
    pub start_pos: Vector3<f64>,
    /// The drill axis at the start (unit vector).
    pub axis: Vector3<f64>,
    /// When the bit broke through \[s\].
    pub breakthrough_at: Option<f64>,
    /// Holes the panel had when the push started (a breakthrough into an existing hole is no
    /// new hole).
    pub holes_before: usize,
}

/// How the operator pushes toward another path to switch to it (Figure 5.10).
///
/// Defaults: a push transversal to the active path toward the target path, ramped at 20 N/s
/// (the example of docs/thesis.md) up to 50 N; the operator braces the drill along the active path and
/// in rotation while pushing (the grip of `OperatorParams::brace_stiffness`); when the robot
/// starts the transition the operator relaxes the brace after the reaction time but keeps
/// pushing for 2 s ("keeps pushing the robot for another 2-3 s", Section 5.3), then ramps the
/// push down over 1 s and lets go. Without a switch within 8 s the operator gives up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PushParams {
    /// Peak push \[N\], 1 ..= 150.
    pub force: f64,
    /// Ramp rate [N/s], 1 ..= 1000.
    pub rate: f64,
    /// Time the push is kept after the transition started \[s\], 0 ..= 10.
    pub keep: f64,
    /// Ramp-down time \[s\], 0 ..= 10.
    pub ramp_down: f64,
    /// Give up without a switch after \[s\], 0.1 ..= 120.
    pub timeout: f64,
    /// Brace the drill along the active path and in rotation while pushing.
    pub brace: bool,
}

impl Default for PushParams {
    fn default() -> Self {
        Self {
            force: 50.0,
            rate: 20.0,
            keep: 2.0,
            ramp_down: 1.0,
            timeout: 8.0,
            brace: true,
        }
    }
}

impl PushParams {
    /// Checks every parameter against its documented range.
    pub fn validate(&self) -> Result<(), SimError> {
        range("push.force", self.force, 1.0, 150.0, " N")?;
        range("push.rate", self.rate, 1.0, 1000.0, " N/s")?;
        range("push.keep", self.keep, 0.0, 10.0, " s")?;
        range("push.ramp_down", self.ramp_down, 0.0, 10.0, " s")?;
        range("push.timeout", self.timeout, 0.1, 120.0, " s")
    }
}

/// Where a switch push is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PushStage {
    /// Pushing; no transition yet.
    Pushing,
    /// The transition started at `at`.
    Switching {
        /// When the transition started \[s\].
        at: f64,
    },
    /// Ramping down since `at`.
    Releasing {
        /// When the ramp-down started \[s\].
        at: f64,
    },
    /// Finished.
    Done {
        /// Whether the controller switched during the push.
        switched: bool,
    },
}

/// A switch push in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushTask {
    /// How the operator pushes.
    pub params: PushParams,
    /// The path pushed toward (0-based).
    pub target: usize,
    /// The push direction (unit vector).
    pub direction: Vector3<f64>,
    /// The push profile's id.
    pub profile: u64,
    /// When the push started \[s\].
    pub started: f64,
    /// Where the push is.
    pub stage: PushStage,
    /// The TCP orientation the brace holds.
    pub brace_rot: UnitQuaternion<f64>,
    /// The controller's event count when the push started.
    pub events_at_start: u64,
}
