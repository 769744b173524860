//! What the adapters' variable tables share: the names of vector and quaternion components
//! in descriptions, the per-path rows and the 1-based numbering of a path slot.

use pathsnap_control::Signals;
use pathsnap_fmu::adapter::{nth, Get, Rows};

/// Number of path slots of the controller and the cell FMU's per-path outputs (`mu[..]`,
/// `belief[..]`, ...; the most paths the controller FMU's tasks file may hold).
pub const MAX_PATHS: usize = 8;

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

/// The output rows `name[1..6]` of a wrench [force; torque] in the base frame, element `i`
/// read by `get` and described as "`whose`, force x in the base frame".
pub(crate) fn wrench<M>(b: &mut Rows<M>, name: &str, whose: &str, get: Get<M, f64>) {
    b.output_array(name, 6, get, |i, v| {
        let (unit, what) = six(i, WRENCH);
        v.unit(unit).description(format!("{whose}, {what} in the base frame"))
    });
}

/// The per-path output rows `mu[1..N]` and `belief[1..N]` (`N` = [`MAX_PATHS`]) of the
/// controller and the cell FMU: `mu` and `belief` read path `i`.
pub(crate) fn path_weights<M>(b: &mut Rows<M>, mu: Get<M, f64>, belief: Get<M, f64>) {
    let mu_about =
        "Weight of path {} (Snap-In mu_i; Path Switch and path following: 1 on the active path; 0 if unused)";
    b.output_reals("mu", "1", MAX_PATHS, mu, nth(mu_about));
    let belief_about = "Path Switch belief of path {} (0 in other modes and if unused)";
    b.output_reals("belief", "1", MAX_PATHS, belief, nth(belief_about));
}

/// A 0-based index as an FMU output numbers it: 1-based, 0 = none.
pub(crate) fn one_based(i: Option<usize>) -> i32 {
    i.and_then(|a| i32::try_from(a + 1).ok()).unwrap_or(0)
}

/// The `active_path` output of the controller and the cell FMU: the active path
/// ([`Signals::active_path`]) 1-based, 0 if none or beyond the [`MAX_PATHS`] slots.
pub(crate) fn active_slot(s: &Signals) -> i32 {
    path_slot(s.active_path())
}

/// A 0-based path index as the `active_path` output numbers it: 1-based, 0 if none or beyond
/// the [`MAX_PATHS`] slots.
pub(crate) fn path_slot(path: Option<usize>) -> i32 {
    one_based(path.filter(|&a| a < MAX_PATHS))
}
