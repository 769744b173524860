//! # pathsnap-plant
//!
//! The simulated world of pathsnap: a [`Plant`] integrates its own instance of a
//! [`pathsnap_models::RobotModel`] (so the controller's model and the plant's may differ) under
//! commanded torques and external wrenches, with torque saturation, stiff damped joint end
//! stops, optional viscous friction and seeded sensor noise. No I/O.
#![deny(missing_docs)]

pub mod config;
pub mod drill;
pub mod error;
pub mod operator;
pub mod plant;

pub use config::{EndStops, Integrator, PlantConfig, SensorNoise};
pub use drill::{
    reference_cell_panels, DrillConfig, DrillInput, DrillModel, DrillOutput, DrillParams, DrillPhase, DrillState, Hole,
    Panel, PlywoodParams, ThrustModel, MAX_HOLES_PER_PANEL, REFERENCE_PANEL_CENTERS,
};
pub use error::PlantError;
pub use operator::{Hand, HandParams, MinJerk};
pub use plant::{Plant, PlantInput, PlantOutput, PlantSnapshot, PlantState, PointWrench, MAX_POINT_WRENCHES};
