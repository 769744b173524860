//! Names of vector and quaternion components in the adapters' variable descriptions.

/// Axis names of vector elements in descriptions.
pub(crate) const XYZ: [&str; 3] = ["x", "y", "z"];

/// Quaternion component names (w, x, y, z) in descriptions.
pub(crate) const WXYZ: [&str; 4] = ["w", "x", "y", "z"];

/// Element `i` of a wrench [force; torque] or twist [linear; angular]: its unit and its name
/// ("force x", "torque z"; `parts` names the two halves).
pub(crate) fn six(i: usize, parts: [(&'static str, &'static str); 2]) -> (&'static str, String) {
    let (unit, what) = parts[i / 3];
    (unit, format!("{what} {}", XYZ[i % 3]))
}

/// The halves of a wrench.
pub(crate) const WRENCH: [(&str, &str); 2] = [("N", "force"), ("N.m", "torque")];
