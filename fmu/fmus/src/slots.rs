//! What the adapters' variable tables share: the names of vector and quaternion components
//! in descriptions, the per-path rows and the 1-based numbering of a path slot.

use pathsnap_control::Signals;
use pathsnap_fmu::adapter::{Access, Get, Rows};
use pathsnap_fmu::Variable;

use crate::controller::MAX_PATHS;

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

/// The per-path rows `mu[1..N]` and `belief[1..N]` (`N` = [`MAX_PATHS`]) of the controller and
/// the cell FMU: `out` makes an output variable of a name, `mu` and `belief` read path `i`.
pub(crate) fn path_weights<M>(b: &mut Rows<M>, out: impl Fn(&str) -> Variable, mu: Get<M, f64>, belief: Get<M, f64>) {
    let mu_about =
        "Weight of path {} (Snap-In mu_i; Path Switch and path following: 1 on the active path; 0 if unused)";
    b.numbered(out("mu").unit("1"), MAX_PATHS, Access::real(mu), mu_about);
    let belief_about = "Path Switch belief of path {} (0 in other modes and if unused)";
    b.numbered(out("belief").unit("1"), MAX_PATHS, Access::real(belief), belief_about);
}

/// A 0-based index as an FMU output numbers it: 1-based, 0 = none.
pub(crate) fn one_based(i: Option<usize>) -> i32 {
    i.and_then(|a| i32::try_from(a + 1).ok()).unwrap_or(0)
}

/// The `active_path` output of the controller and the cell FMU: the active path
/// ([`Signals::active_path`]) 1-based, 0 if none or beyond the [`MAX_PATHS`] slots.
pub(crate) fn active_slot(s: &Signals) -> i32 {
    one_based(s.active_path().filter(|&a| a < MAX_PATHS))
}
