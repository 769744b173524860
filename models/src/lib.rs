//! # pathsnap-models
//!
//! Rigid-body model of the KUKA LBR iiwa 14 R820 (thesis Chapter 2, Table A.1) carrying the
//! cordless drill (Table A.2), generic over the number of joints, with fixed-size,
//! allocation-free algorithms writing into a [`Data`] workspace:
//!
//! | algorithm | function | fills |
//! |---|---|---|
//! | forward kinematics (2.3) | [`forward_kinematics`] | link frames, flange, TCP |
//! | geometric Jacobian (2.6) | [`tcp_jacobian`] | `jacobian` |
//! | `Jdot qdot` | [`jdot_qdot`] | `jdot_qdot`, `tcp_twist` |
//! | inverse dynamics (RNEA) | [`rnea`](fn@rnea) | `tau` |
//! | mass matrix (CRBA) | [`crba`](fn@crba) | `mass_matrix` |
//! | Coriolis matrix, `Mdot = C + C^T` | [`coriolis_matrix`] | `coriolis` |
//! | gravity g(q) | [`gravity`](fn@gravity) | `gravity` |
//! | gravity regressor `g = Y_g(q) pi` | [`gravity_regressor`] | a [`GravityRegressor`] |
//! | forward dynamics | [`forward_dynamics`](fn@forward_dynamics) | `qdd` |
//! | the controller bundle | [`compute_all_terms`] | all of the above except `tau`, `qdd` |
//!
//! Conventions (see [`spatial`]): spatial vectors are `[linear; angular]`, wrenches
//! `[force; torque]`, all in the base frame; SI units and radians.
//!
//! The model is immutable after validation ([`RobotModel::new`]); [`Data`] is allocated once.
#![deny(missing_docs)]

pub mod bundle;
pub mod coriolis;
pub mod crba;
pub mod data;
pub mod error;
pub mod forward_dynamics;
pub mod gravity;
pub mod identify;
pub mod iiwa14;
pub mod inertia;
pub mod kinematics;
pub mod regressor;
pub mod report;
pub mod rnea;
pub mod robot;
pub mod spatial;
pub mod urdf;

pub use bundle::compute_all_terms;
pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use data::Data;
pub use error::ModelError;
pub use forward_dynamics::{
    cholesky, cholesky_solve, dynamics_terms, forward_dynamics, solve_spd, NotPositiveDefinite,
};
pub use gravity::{gravity, kinetic_energy, potential_energy};
pub use identify::{
    fit_base_parameters, fit_load_data, least_squares, select_poses, IdentificationError, LinearFit, LoadData,
    StaticSample,
};
pub use iiwa14::{iiwa14, iiwa14_spec, Iiwa14, InertiaSet, ToolKind, IIWA_DOF};
pub use inertia::{RigidBodyInertia, SpatialInertia};
pub use kinematics::{add_point_wrench_torques, forward_kinematics, jdot_qdot, tcp_jacobian, tcp_wrench_torques};
pub use regressor::{
    gravity_regressor, stacked_regressor, BaseParameters, GravityParams, GravityRegressor, UniformStream,
    PARAMS_PER_BODY,
};
pub use report::{iiwa14_report, ModelReport};
pub use rnea::rnea;
pub use robot::{JointGeometry, JointLimits, RobotModel, RobotSpec, Tool};

/// Joint-space vector of the iiwa.
pub type JointVector = nalgebra::SVector<f64, IIWA_DOF>;
