//! Load-data and gravity identification in the cell: the robot is driven through a set of
//! static poses (chosen for conditioning, clear of the panels), the joint torque sensors are
//! averaged at rest in each, and least squares give the tool's mass and centre of mass and the
//! base gravity parameters (see [`pathsnap_models::identify`]), which are then installed in the
//! controller.
//!
//! During the drive the controller keeps running (in gravity compensation, so its state stays
//! current), but the plant gets the torque of a joint-space hold: computed torque on the
//! controller's model, `tau = g + C qd + M (qdd_r + w^2 (q_r - q) + 2 w (qd_r - qd))`, along a
//! minimum-jerk trajectory between poses (peak joint speed 0.5 rad/s). At the end the robot is
//! back at the start pose at rest and the torque is blended back to the controller's over
//! 0.5 s.

mod model;
mod poses;
mod run;

pub use model::{IdentifiedModel, IdentifiedModelError, IdentifyOptions, IdentifyReport, IDENTIFIED_MODEL_FORMAT};
pub use poses::{identification_poses, retreat_pose, Route};
