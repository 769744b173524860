//! # pathsnap-control
//!
//! The control concepts of the thesis for the iiwa (or any `N`-joint arm):
//!
//! * paths (3.1)-(3.4) with parallel transport frames (3.5)-(3.7) and the projection (3.8)-(3.17):
//!   [`path`], [`path_coordinates`];
//! * path-following impedance control with exact input-output linearisation (3.28)-(3.39) and
//!   nullspace control (3.41)-(3.45): [`controller`], [`nullspace`], [`pseudoinverse`];
//! * gravity compensation with Cartesian damping;
//! * Path Snap-In (4.1)-(4.20) and Orientation Snap (4.21)-(4.23): [`weights`],
//!   [`orientation_grid`];
//! * the thesis's parameter tables as presets: [`params`].
//!
//! No I/O; no allocation in [`Controller::step`].

pub mod belief;
pub mod candidates;
pub mod controller;
pub mod error;
pub mod nullspace;
pub mod observer;
pub mod orientation_grid;
pub mod params;
pub mod path;
pub mod path_coordinates;
pub mod path_switch;
pub mod pseudoinverse;
pub mod rotation;
pub mod transition;
pub mod weights;

pub use controller::{Controller, ControllerInput, ControllerSnapshot, Mode, PathSignals, Signals};
pub use error::ControlError;
pub use params::{ControllerParams, Coupling, Preset, WeightCombination};
pub use path::{Path, PathSpec, TaskFile};
