//! # pathsnap-sim
//!
//! The native co-simulation master of pathsnap: a [`Cell`] couples the plant (its own robot
//! model), the controller (its own, possibly different, model), a synthetic [`Operator`] and
//! the drill/plywood model at a fixed step, and records every signal to MCAP on a second
//! thread ([`recording`]). Operator behaviours that span many steps (drilling, pushing for a
//! switch) live in [`tasks`]; [`summary`] defines what `summary.json` reports.

#![deny(missing_docs)]

pub mod cell;
pub mod compact;
pub mod error;
mod hold;
pub mod identify;
pub mod messages;
pub mod operator;
pub mod recording;
pub mod reference;
pub mod soak;
pub mod summary;
pub mod tasks;

pub use cell::{Cell, CellConfig, Event, EventLevel, Readout, SNAP_IN, SNAP_OUT};
pub use error::SimError;
pub use identify::{IdentifiedModel, IdentifiedModelError, IdentifyOptions, IdentifyReport, IDENTIFIED_MODEL_FORMAT};
pub use operator::{Activity, GripMode, Operator, OperatorParams, OperatorWrench, ProfileFrame, TcpState};
pub use reference::euler_zyz_of;
pub use summary::Summary;
pub use tasks::{DrillStage, DrillTaskParams, PushParams, PushStage};
