//! The Orientation Snap grid (4.21)-(4.23): `R_z(i dphi) R_y(j dtheta) R_z(k dpsi)` with
//! `dphi = 2 pi / N_phi`, `dtheta = pi / (N_theta - 1)`, `dpsi = 2 pi / N_psi`, with duplicate
//! rotations removed (at theta = 0 and pi the two z rotations collapse).

use nalgebra::{Matrix3, UnitQuaternion};
use std::f64::consts::{PI, TAU};

use crate::error::ControlError;
use crate::path::Path;
use crate::rotation::euler_zyz;

/// Two grid rotations closer than this (Frobenius norm of the difference) are one.
const SAME_ROTATION: f64 = 1e-9;

/// One distinct grid orientation and the first Euler triple that produced it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridOrientation {
    /// First Euler angle `phi` of (4.21) \[rad\].
    pub phi: f64,
    /// Second Euler angle `theta` \[rad\].
    pub theta: f64,
    /// Third Euler angle `psi` \[rad\].
    pub psi: f64,
    /// The rotation `R_z(phi) R_y(theta) R_z(psi)`.
    pub rot: UnitQuaternion<f64>,
}

/// The distinct orientations of the grid `(n_phi, n_theta, n_psi)`: 56 for (4, 5, 4).
pub fn orientation_grid(n_phi: usize, n_theta: usize, n_psi: usize) -> Result<Vec<GridOrientation>, ControlError> {
    for (name, n, min) in [("n_phi", n_phi, 1), ("n_theta", n_theta, 2), ("n_psi", n_psi, 1)] {
        if n < min || n > 360 {
            return Err(ControlError::invalid(name, n, format!("{min} ..= 360")));
        }
    }
    let mut out: Vec<(Matrix3<f64>, GridOrientation)> = Vec::new();
    for i in 0..n_phi {
        for j in 0..n_theta {
            for k in 0..n_psi {
                let (phi, theta, psi) = (
                    i as f64 * TAU / n_phi as f64,
                    j as f64 * PI / (n_theta - 1) as f64,
                    k as f64 * TAU / n_psi as f64,
                );
                let r = euler_zyz(phi, theta, psi);
                if out.iter().all(|(m, _)| (m - r).norm() > SAME_ROTATION) {
                    out.push((
                        r,
                        GridOrientation {
                            phi,
                            theta,
                            psi,
                            rot: crate::rotation::quat_from_matrix(&r),
                        },
                    ));
                }
            }
        }
    }
    Ok(out.into_iter().map(|(_, g)| g).collect())
}

/// The grid as fixed-orientation paths named `os_<phi>_<theta>_<psi>` (degrees).
pub fn orientation_paths(n_phi: usize, n_theta: usize, n_psi: usize) -> Result<Vec<Path>, ControlError> {
    orientation_grid(n_phi, n_theta, n_psi)?
        .into_iter()
        .map(|g| {
            let name = format!(
                "os_{:.0}_{:.0}_{:.0}",
                g.phi.to_degrees(),
                g.theta.to_degrees(),
                g.psi.to_degrees()
            );
            Path::orientation(&name, g.rot)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_grid_has_56_distinct_orientations() {
        let g = orientation_grid(4, 5, 4).unwrap();
        assert_eq!(g.len(), 56);
        for (a, x) in g.iter().enumerate() {
            for y in &g[a + 1..] {
                assert!(x.rot.angle_to(&y.rot) > 0.1, "duplicates");
            }
        }
        // The drilling orientations of the reference cell are on the grid.
        for (phi, theta, psi) in [(0.0, 180.0, 0.0), (0.0, 135.0, 0.0), (90.0, 90.0, 90.0)] {
            let r = crate::rotation::quat_from_matrix(&euler_zyz(
                f64::to_radians(phi),
                f64::to_radians(theta),
                f64::to_radians(psi),
            ));
            assert!(
                g.iter().any(|o| o.rot.angle_to(&r) < 1e-9),
                "({phi}, {theta}, {psi}) missing"
            );
        }
    }

    #[test]
    fn pole_collapse_count_matches_the_errata() {
        // 3 interior theta values x 16 + 4 + 4 at the poles.
        assert_eq!(orientation_grid(4, 5, 4).unwrap().len(), 3 * 16 + 4 + 4);
        assert!(orientation_grid(4, 1, 4).is_err());
    }

    #[test]
    fn the_grid_sizes_are_accepted_exactly_within_their_documented_ranges() {
        // n_phi, n_psi in 1 ..= 360 and n_theta in 2 ..= 360, both ends included. The smallest
        // grid is the two poles: theta = 0 and pi, one z rotation each.
        assert_eq!(orientation_grid(1, 2, 1).expect("smallest").len(), 2);
        // At theta = 0 only phi + psi matters, at pi only phi - psi: 360 each, 720 in all.
        assert_eq!(orientation_grid(360, 2, 1).expect("largest n_phi").len(), 720);
        assert_eq!(orientation_grid(1, 2, 360).expect("largest n_psi").len(), 720);
        // 358 interior theta values plus the two poles.
        assert_eq!(orientation_grid(1, 360, 1).expect("largest n_theta").len(), 360);
        for (n, bad) in [
            ("n_phi", (0, 5, 4)),
            ("n_phi", (361, 5, 4)),
            ("n_theta", (4, 1, 4)),
            ("n_theta", (4, 361, 4)),
            ("n_psi", (4, 5, 0)),
            ("n_psi", (4, 5, 361)),
        ] {
            let e = orientation_grid(bad.0, bad.1, bad.2).expect_err(n).to_string();
            assert!(e.contains(n) && e.contains("..= 360"), "{bad:?}: {e}");
        }
    }
}
