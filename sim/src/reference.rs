//! The reference drilling cell of `docs/cell.md`: three plywood panels in
//! different orientations, their holes, the drill orientations on the Orientation Snap grid
//! (4, 5, 4) and the joint angles 4 cm before each hole.

use nalgebra::{UnitQuaternion, Vector3};
use pathsnap_control::rotation::{euler_zyz, quat_from_matrix};
use pathsnap_control::{ControlError, Path};
use pathsnap_plant::REFERENCE_PANEL_CENTERS;

/// One hole of the reference cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceHole {
    /// Hole position on the panel's front surface, base frame \[m\].
    pub pos: [f64; 3],
    /// Drill orientation `R_z(phi) R_y(theta) R_z(psi)` \[deg\]; the drill axis is its z axis.
    pub euler_zyz_deg: [f64; 3],
    /// Joint angles with the drill tip 4 cm before the hole \[deg\].
    pub q_before_deg: [f64; 7],
}

/// The three holes (panel 1 horizontal, panel 2 tilted 45 deg, panel 3 vertical), each at the
/// centre of its panel of `pathsnap_plant::reference_cell_panels`.
pub const HOLES: [ReferenceHole; 3] = [
    ReferenceHole {
        pos: REFERENCE_PANEL_CENTERS[0],
        euler_zyz_deg: [0.0, 180.0, 0.0],
        q_before_deg: [-27.4, 38.7, -1.9, -75.8, 1.3, 65.5, -29.5],
    },
    ReferenceHole {
        pos: REFERENCE_PANEL_CENTERS[1],
        euler_zyz_deg: [0.0, 135.0, 0.0],
        q_before_deg: [5.7, 10.8, 0.5, -71.3, -5.5, 53.2, 7.6],
    },
    ReferenceHole {
        pos: REFERENCE_PANEL_CENTERS[2],
        euler_zyz_deg: [90.0, 90.0, 90.0],
        q_before_deg: [-20.6, 62.3, 51.0, -61.1, 51.3, 66.6, -16.6],
    },
];

/// A drilling path starts this far before the taught point (the drill tip on the panel's
/// front surface) along the drill axis \[m\] (Section 5.1; `docs/cell.md`).
pub const PATH_BEFORE: f64 = 0.06;
/// ... and ends this far past it \[m\].
pub const PATH_AFTER: f64 = 0.04;

/// The orientation of Euler angles `R_z(phi) R_y(theta) R_z(psi)` given in degrees.
pub fn quat_from_euler_deg(e: [f64; 3]) -> UnitQuaternion<f64> {
    quat_from_matrix(&euler_zyz(e[0].to_radians(), e[1].to_radians(), e[2].to_radians()))
}

/// A drilling path through the taught point `tip` with the drill orientation `rot`: a straight
/// line along the drill axis (the orientation's z axis) from [`PATH_BEFORE`] before to
/// [`PATH_AFTER`] past the point, with constant orientation.
pub fn drilling_path(name: &str, tip: &Vector3<f64>, rot: &UnitQuaternion<f64>) -> Result<Path, ControlError> {
    let axis = rot * Vector3::z();
    Path::line(name, tip - PATH_BEFORE * axis, tip + PATH_AFTER * axis, *rot)
}

/// The three reference drilling paths `hole1`, `hole2`, `hole3`.
pub fn reference_paths() -> Result<Vec<Path>, ControlError> {
    HOLES
        .iter()
        .enumerate()
        .map(|(i, h)| {
            drilling_path(
                &format!("hole{}", i + 1),
                &Vector3::from(h.pos),
                &quat_from_euler_deg(h.euler_zyz_deg),
            )
        })
        .collect()
}

/// Joint angles 4 cm before hole `i` (0-based) \[rad\].
pub fn q_before_hole(i: usize) -> Option<[f64; 7]> {
    HOLES.get(i).map(|h| h.q_before_deg.map(f64::to_radians))
}

/// `(phi, theta, psi)` \[deg\] with `R = R_z(phi) R_y(theta) R_z(psi)`, theta in [0, 180].
pub fn euler_zyz_of(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let r = q.to_rotation_matrix().into_inner();
    let theta = r[(2, 2)].clamp(-1.0, 1.0).acos();
    let (phi, psi) = if theta.sin().abs() < 1e-9 {
        // Gimbal lock: only phi + psi (theta = 0) or psi - phi (theta = pi) is defined; psi = 0.
        if r[(2, 2)] > 0.0 {
            (r[(1, 0)].atan2(r[(0, 0)]), 0.0)
        } else {
            ((-r[(1, 0)]).atan2(r[(1, 1)]), 0.0)
        }
    } else {
        (r[(1, 2)].atan2(r[(0, 2)]), r[(2, 1)].atan2(-r[(2, 0)]))
    };
    [phi.to_degrees(), theta.to_degrees(), psi.to_degrees()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_angles_round_trip_including_the_poles() {
        for e in [
            [0.0, 180.0, 0.0],
            [90.0, 180.0, 0.0],
            [0.0, 0.0, 0.0],
            [45.0, 0.0, 0.0],
            [0.0, 135.0, 0.0],
            [90.0, 90.0, 90.0],
            [-30.0, 60.0, 120.0],
        ] {
            let q = quat_from_euler_deg(e);
            let back = quat_from_euler_deg(euler_zyz_of(&q));
            assert!(q.angle_to(&back) < 1e-9, "{e:?} -> {:?}", euler_zyz_of(&q));
        }
    }
}
