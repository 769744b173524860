//! # pathsnap-control
//!
//! The control concepts of the thesis for the iiwa (or any `N`-joint arm), one concept per
//! module:
//!
//! * paths (3.1)-(3.4) with parallel transport frames (3.5)-(3.7) and the projection
//!   (3.8)-(3.17): [`path`], [`path_coordinates`];
//! * the path impedance (3.35)-(3.38) in Cartesian form (4.4): [`impedance`]; the exact
//!   input-output linearisation (3.28)-(3.39) and the step's sequence: [`controller`];
//!   nullspace control (3.41)-(3.45): [`nullspace`]; the pseudoinverse: [`pseudoinverse`];
//! * gravity compensation: [`gravity_comp`];
//! * Path Snap-In (4.1)-(4.20): [`snap_in`], [`weights`]; Orientation Snap (4.21)-(4.23):
//!   [`orientation_snap`], [`orientation_grid`];
//! * Path Switch (4.24)-(4.74): [`observer`], [`candidates`], [`belief`], [`path_switch`],
//!   [`boundary`], [`transition`], [`reachability`];
//! * safety beyond the thesis: bumpless changes of the law [`handover`], the joint-limit guard
//!   of every mode [`joint_limits`], passive external-torque feedback [`feedback`];
//! * the thesis's parameter tables as presets and their validation: [`params`], [`config`];
//!   the modes: [`mode`]; what a step reports: [`signals`]; what it carries: [`state`].
//!
//! No I/O; no allocation in [`Controller::step`].
#![deny(missing_docs)]

/// `Clone` for a struct with a `clone_from` that reuses the fields' allocations (the derived
/// one does not); the destructuring makes the compiler insist on every field.
#[macro_export]
#[doc(hidden)]
macro_rules! clone_reusing {
    ($ty:ident { $($f:ident),* $(,)? }) => {
        impl Clone for $ty {
            fn clone(&self) -> Self {
                let $ty { $($f),* } = self;
                $ty { $($f: $f.clone()),* }
            }
            fn clone_from(&mut self, source: &Self) {
                let $ty { $($f),* } = source;
                $(self.$f.clone_from($f);)*
            }
        }
    };
}

pub mod belief;
pub mod boundary;
pub mod candidates;
pub mod config;
pub mod controller;
pub mod error;
pub mod feedback;
pub mod gains;
pub mod gravity_comp;
pub mod handover;
pub mod impedance;
pub mod joint_limits;
pub mod mode;
pub mod nullspace;
pub mod observer;
pub mod orientation_grid;
pub mod orientation_snap;
pub mod params;
pub mod path;
pub mod path_coordinates;
pub mod path_switch;
pub mod presets;
pub mod pseudoinverse;
pub mod reachability;
pub mod rotation;
pub mod signals;
pub mod snap_in;
pub mod state;
mod step;
pub mod switch_state;
pub mod transition;
pub mod weights;

pub use controller::{Controller, ControllerInput, ControllerSnapshot};
pub use error::ControlError;
pub use mode::Mode;
pub use params::{ControllerParams, Coupling, WeightCombination};
pub use path::{Path, PathSpec, TaskFile};
pub use presets::{Preset, PresetChoice, PresetError};
pub use signals::{PathSignals, Signals, SwitchEvent};
pub use state::ControllerState;
