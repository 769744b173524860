//! The serde form of paths, as tasks files write them: [`PathSpec`] and its parts.

use nalgebra::{Matrix3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, ControlError};
use crate::rotation::{euler_zyz, quat_from_wxyz, quat_to_wxyz};

/// An orientation in a tasks file: a unit quaternion `(w, x, y, z)`, Euler angles
/// `R_z(phi) R_y(theta) R_z(psi)` in degrees (4.21), or a rotation matrix (rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum OrientationSpec {
    /// A unit quaternion `(w, x, y, z)` (norm within 1e-6 of 1).
    QuatWxyz([f64; 4]),
    /// Euler angles `(phi, theta, psi)` of `R_z R_y R_z` \[deg\].
    EulerZyzDeg([f64; 3]),
    /// A rotation matrix, rows (orthonormal within 1e-6, determinant +1).
    Matrix([[f64; 3]; 3]),
}

impl OrientationSpec {
    /// Validates (finite, unit norm within 1e-6, orthonormal) and converts.
    pub fn to_quat(&self, field: &str) -> Result<UnitQuaternion<f64>, ControlError> {
        match self {
            OrientationSpec::QuatWxyz(q) => {
                check_finite(field, q)?;
                let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
                if (n - 1.0).abs() > 1e-6 {
                    return Err(ControlError::invalid(
                        field,
                        format!("quaternion {q:?} of norm {n}"),
                        "a unit quaternion (norm 1 +- 1e-6)",
                    ));
                }
                Ok(quat_from_wxyz([q[0] / n, q[1] / n, q[2] / n, q[3] / n]))
            }
            OrientationSpec::EulerZyzDeg(e) => {
                check_finite(field, e)?;
                let r = euler_zyz(e[0].to_radians(), e[1].to_radians(), e[2].to_radians());
                Ok(crate::rotation::quat_from_matrix(&r))
            }
            OrientationSpec::Matrix(m) => {
                let flat: Vec<f64> = m.iter().flatten().copied().collect();
                check_finite(field, &flat)?;
                let r = Matrix3::from_fn(|i, j| m[i][j]);
                let err = (r.transpose() * r - Matrix3::identity()).abs().max();
                if err > 1e-6 || r.determinant() < 0.0 {
                    return Err(ControlError::invalid(
                        field,
                        format!("matrix with |R^T R - I| = {err:e}, det {}", r.determinant()),
                        "a rotation matrix",
                    ));
                }
                Ok(crate::rotation::quat_from_matrix(&r))
            }
        }
    }

    /// The quaternion form of `q`.
    pub fn from_quat(q: &UnitQuaternion<f64>) -> Self {
        OrientationSpec::QuatWxyz(quat_to_wxyz(q))
    }
}

/// How the desired orientation evolves along an arc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArcOrientation {
    /// Constant along the arc.
    #[default]
    Fixed,
    /// Rotates about the arc's axis with the tangent (the orientation is given at the start).
    FollowTangent,
}

/// One waypoint of a spline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position \[m\] (base frame).
    pub pos: [f64; 3],
    /// Orientation of the tool at the waypoint.
    pub orientation: OrientationSpec,
}

/// The serde form of a path (one entry of a tasks file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSpec {
    /// A straight line from `start` to `end` with constant orientation.
    Line {
        /// The path's name (unique in a tasks file).
        name: String,
        /// Start point \[m\] (base frame).
        start: [f64; 3],
        /// End point \[m\] (base frame).
        end: [f64; 3],
        /// The tool's orientation along the line.
        orientation: OrientationSpec,
    },
    /// A circular arc about `center` and the unit `axis`, from `start` through `sweep_deg`
    /// degrees (right-handed about the axis); 360 makes it closed.
    Arc {
        /// The path's name (unique in a tasks file).
        name: String,
        /// Centre of the circle \[m\] (base frame).
        center: [f64; 3],
        /// The arc's axis (normalised on load).
        axis: [f64; 3],
        /// Start point \[m\]; its distance from the axis is the radius.
        start: [f64; 3],
        /// Swept angle \[deg\], in (0, 360].
        sweep_deg: f64,
        /// The tool's orientation at the start.
        orientation: OrientationSpec,
        /// Whether the orientation stays fixed or turns with the arc.
        #[serde(default)]
        orientation_mode: ArcOrientation,
    },
    /// A C2 cubic spline through the waypoints (chord-length parametrisation), with the
    /// orientation interpolated by a C2 spline of rotation vectors. `closed` joins the last
    /// waypoint back to the first.
    Spline {
        /// The path's name (unique in a tasks file).
        name: String,
        /// The waypoints, at least two (three when closed).
        waypoints: Vec<Waypoint>,
        /// Whether the spline closes from the last waypoint back to the first.
        #[serde(default)]
        closed: bool,
    },
    /// A fixed orientation without position (an Orientation Snap target).
    Orientation {
        /// The target's name (unique in a tasks file).
        name: String,
        /// The orientation.
        orientation: OrientationSpec,
    },
}

impl PathSpec {
    /// The path's name.
    pub fn name(&self) -> &str {
        match self {
            PathSpec::Line { name, .. }
            | PathSpec::Arc { name, .. }
            | PathSpec::Spline { name, .. }
            | PathSpec::Orientation { name, .. } => name,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quaternion_within_the_tolerance_is_normalised_and_one_beyond_it_refused() {
        // Norm 1 + 5e-7: accepted, and each component divided by the norm.
        let k = 1.0 + 5e-7;
        let q = OrientationSpec::QuatWxyz([0.5 * k; 4])
            .to_quat("q")
            .expect("within 1e-6");
        for c in quat_to_wxyz(&q) {
            assert!((c - 0.5).abs() < 1e-16, "{c}");
        }
        let q = OrientationSpec::QuatWxyz([k, 0.0, 0.0, 0.0])
            .to_quat("q")
            .expect("within 1e-6");
        assert!((q.w - 1.0).abs() < 1e-16, "{}", q.w);
        let e = OrientationSpec::QuatWxyz([1.0 + 2e-6, 0.0, 0.0, 0.0])
            .to_quat("paths[0].orientation")
            .expect_err("beyond 1e-6")
            .to_string();
        assert!(e.contains("paths[0].orientation") && e.contains("norm"), "{e}");
    }

    #[test]
    fn a_matrix_must_be_a_rotation() {
        let (s, c) = 30f64.to_radians().sin_cos();
        let rz = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let q = OrientationSpec::Matrix(rz).to_quat("m").expect("a rotation");
        let want = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), 30f64.to_radians());
        assert!(q.angle_to(&want) < 1e-15, "{}", q.angle_to(&want));
        OrientationSpec::Matrix([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            .to_quat("m")
            .expect("the identity");
        // A reflection (orthonormal, det -1), a shear (det +1, not orthonormal) and a matrix
        // 1e-4 off orthonormal are refused.
        for bad in [
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
            [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0 + 1e-4]],
        ] {
            let e = OrientationSpec::Matrix(bad).to_quat("m").expect_err("not a rotation");
            assert!(e.to_string().contains("rotation matrix"), "{e}");
        }
    }

    #[test]
    fn every_kind_of_path_has_its_name() {
        let o = OrientationSpec::QuatWxyz([1.0, 0.0, 0.0, 0.0]);
        let specs = [
            PathSpec::Line {
                name: "line".into(),
                start: [0.0; 3],
                end: [1.0, 0.0, 0.0],
                orientation: o.clone(),
            },
            PathSpec::Arc {
                name: "arc".into(),
                center: [0.0; 3],
                axis: [0.0, 0.0, 1.0],
                start: [0.1, 0.0, 0.0],
                sweep_deg: 90.0,
                orientation: o.clone(),
                orientation_mode: ArcOrientation::Fixed,
            },
            PathSpec::Spline {
                name: "spline".into(),
                waypoints: vec![],
                closed: false,
            },
            PathSpec::Orientation {
                name: "target".into(),
                orientation: o,
            },
        ];
        let names: Vec<&str> = specs.iter().map(PathSpec::name).collect();
        assert_eq!(names, ["line", "arc", "spline", "target"]);
    }
}
