//! Names of vector and quaternion components in the adapters' variable descriptions.

/// Axis names of vector elements in descriptions.
pub(crate) const XYZ: [&str; 3] = ["x", "y", "z"];

/// Quaternion component names (w, x, y, z) in descriptions.
pub(crate) const WXYZ: [&str; 4] = ["w", "x", "y", "z"];
