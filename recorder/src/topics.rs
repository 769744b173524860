//! The topics of a pathsnap recording (the channels `pathsnap run` writes and the plotter
//! reads), besides the log's [`LOG_TOPIC`](crate::LOG_TOPIC).

/// The plant's joint state and torques (every step).
pub const JOINTS: &str = "/robot/joints";
/// TCP pose and twist (every step).
pub const TCP: &str = "/robot/tcp";
/// Mode and controller-wide signals (every step).
pub const CONTROLLER: &str = "/controller/state";
/// Per-path signals (every step).
pub const PATHS: &str = "/controller/paths";
/// Path Switch signals (every step).
pub const SWITCH: &str = "/controller/switch";
/// The Orientation Snap grid (every step in that mode).
pub const ORIENTATION_SNAP: &str = "/controller/orientation_snap";
/// The external wrenches at the TCP, true and estimated (every step).
pub const WRENCHES: &str = "/wrenches";
/// The synthetic operator (every step).
pub const OPERATOR: &str = "/operator";
/// The drill and the workpiece (every step).
pub const DRILL: &str = "/drill";
/// foxglove.FrameTransforms of the links and the TCP (every 10th step, 100 Hz).
pub const TF: &str = "/tf";
/// foxglove.SceneUpdate: the force arrows (every 20th step, 50 Hz).
pub const SCENE: &str = "/scene";
/// foxglove.SceneUpdate: the static scene (paths, panels, the robot's geometry locked to its
/// link frames), at t = 0 and again every second.
pub const SCENE_STATIC: &str = "/scene/static";
/// Static description of the run (once at t = 0): path names, panel poses, parameters.
pub const SETUP: &str = "/setup";
