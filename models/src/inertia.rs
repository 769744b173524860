//! Rigid-body inertia: validated body-frame parameters and the structured spatial inertia the
//! algorithms use in world-origin Plücker coordinates.

use nalgebra::{Matrix3, SymmetricEigen, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::{finite, finite_all, ModelError};
use crate::spatial::{ang, lin, skew_skew, stack};

/// Mass properties of one rigid body in its own frame.
///
/// `com` is the centre of mass in the body frame \[m\]; `inertia_com` the rotational inertia
/// about the centre of mass, in body-frame axes [kg m^2].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigidBodyInertia {
    /// Mass \[kg\].
    pub mass: f64,
    /// Centre of mass in the body frame \[m\].
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the body frame's axes [kg m^2].
    pub inertia_com: Matrix3<f64>,
}

/// Relative tolerance of the physical-consistency checks (symmetry, triangle inequality); it
/// admits inertias rounded to the last printed digit of a data sheet.
const CONSISTENCY_RTOL: f64 = 1e-9;

impl RigidBodyInertia {
    /// Validates and builds a body: finite numbers, mass > 0, a symmetric positive definite
    /// inertia whose principal moments satisfy the triangle inequality `I_a <= I_b + I_c`.
    /// `field` names the body in error messages (e.g. `links[2]`).
    pub fn new(field: &str, mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Result<Self, ModelError> {
        finite(&format!("{field}.mass"), mass)?;
        if mass <= 0.0 {
            return Err(ModelError::new(
                format!("{field}.mass"),
                format!("{mass} kg"),
                "mass > 0 kg",
            ));
        }
        finite_all(&format!("{field}.com"), com.as_slice())?;
        finite_all(&format!("{field}.inertia_com"), inertia_com.as_slice())?;
        let scale = inertia_com.abs().max().max(f64::MIN_POSITIVE);
        let asym = (inertia_com - inertia_com.transpose()).abs().max();
        if asym > CONSISTENCY_RTOL * scale {
            return Err(ModelError::new(
                format!("{field}.inertia_com"),
                format!("asymmetry {asym:e} kg m^2"),
                "a symmetric matrix",
            ));
        }
        let sym = 0.5 * (inertia_com + inertia_com.transpose());
        let eig = SymmetricEigen::new(sym).eigenvalues;
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        if a.min(b).min(c) <= 0.0 {
            return Err(ModelError::new(
                format!("{field}.inertia_com"),
                format!("principal moments ({a:e}, {b:e}, {c:e}) kg m^2"),
                "a positive definite matrix (all principal moments > 0)",
            ));
        }
        for (x, y, z) in [(a, b, c), (b, c, a), (c, a, b)] {
            if x > (y + z) * (1.0 + CONSISTENCY_RTOL) {
                return Err(ModelError::new(
                    format!("{field}.inertia_com"),
                    format!("principal moments ({a:e}, {b:e}, {c:e}) kg m^2"),
                    "moments satisfying the triangle inequality I_a <= I_b + I_c",
                ));
            }
        }
        Ok(Self {
            mass,
            com,
            inertia_com: sym,
        })
    }

    /// A solid box of the given edge lengths \[m\] about its centre, axes aligned with the body.
    pub fn solid_box(field: &str, mass: f64, com: Vector3<f64>, edges: Vector3<f64>) -> Result<Self, ModelError> {
        finite_all(&format!("{field}.edges"), edges.as_slice())?;
        if edges.min() <= 0.0 {
            return Err(ModelError::new(
                format!("{field}.edges"),
                format!("{edges:?}"),
                "all edges > 0 m",
            ));
        }
        let (x2, y2, z2) = (edges.x * edges.x, edges.y * edges.y, edges.z * edges.z);
        let k = mass / 12.0;
        Self::new(
            field,
            mass,
            com,
            Matrix3::from_diagonal(&Vector3::new(k * (y2 + z2), k * (x2 + z2), k * (x2 + y2))),
        )
    }

    /// The body moved rigidly: `rot`, `pos` map this body's frame into the target frame.
    pub fn transformed(&self, rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Self {
        Self {
            mass: self.mass,
            com: pos + rot * self.com,
            inertia_com: rot * self.inertia_com * rot.transpose(),
        }
    }

    /// Two bodies in the same frame combined into one (parallel-axis theorem).
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        let com = (self.mass * self.com + other.mass * other.com) / mass;
        let shift = |b: &Self| {
            let d = b.com - com;
            b.inertia_com + b.mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        Self {
            mass,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }
}

/// Spatial inertia at the world origin in structured form: mass `m`, first moment `h = m c`
/// and rotational inertia `i_o` about the origin. As a 6x6 matrix in `[lin; ang]` order it is
/// `[[m I, -[h]x], [[h]x, I_O]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia {
    /// Mass `m` \[kg\].
    pub mass: f64,
    /// First moment `h = m c` about the world origin [kg m].
    pub h: Vector3<f64>,
    /// Rotational inertia about the world origin [kg m^2].
    pub i_o: Matrix3<f64>,
}

impl SpatialInertia {
    /// No mass: the neutral element of [`SpatialInertia::add`].
    pub const ZERO: Self = Self {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i_o: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// A body with parameters `body` whose frame sits at (`rot`, `pos`) in the world.
    #[inline]
    pub fn from_body(body: &RigidBodyInertia, rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Self {
        let c = pos + rot * body.com;
        // R I R^T, symmetric: only the upper triangle is computed.
        let a = rot * body.inertia_com;
        let e = |i: usize, j: usize| a[(i, 0)] * rot[(j, 0)] + a[(i, 1)] * rot[(j, 1)] + a[(i, 2)] * rot[(j, 2)];
        let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
        let i_c = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        // I_O = I_c + m ([c]x)^T [c]x = I_c - m [c]x [c]x
        let i_o = i_c - body.mass * skew_skew(&c, &c);
        Self {
            mass: body.mass,
            h: body.mass * c,
            i_o,
        }
    }

    /// `I * motion`: the spatial momentum `[m v - h x w; h x v + I_O w]`.
    #[inline]
    pub fn mul_motion(&self, m: &Vector6<f64>) -> Vector6<f64> {
        let (v, w) = (lin(m), ang(m));
        stack(&(self.mass * v - self.h.cross(&w)), &(self.h.cross(&v) + self.i_o * w))
    }

    /// Adds `other` to `self` (the inertia of two bodies rigidly joined, both at the origin).
    #[inline]
    pub fn add(&mut self, other: &Self) {
        self.mass += other.mass;
        self.h += other.h;
        self.i_o += other.i_o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_unphysical_inertias() {
        let c = Vector3::zeros();
        assert!(RigidBodyInertia::new("b", 0.0, c, Matrix3::identity()).is_err());
        assert!(RigidBodyInertia::new("b", -1.0, c, Matrix3::identity()).is_err());
        assert!(RigidBodyInertia::new("b", f64::NAN, c, Matrix3::identity()).is_err());
        let not_pd = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.1));
        let e = RigidBodyInertia::new("links[2]", 1.0, c, not_pd).unwrap_err();
        assert_eq!(e.field, "links[2].inertia_com");
        assert!(e.allowed.contains("positive definite"));
        let triangle = Matrix3::from_diagonal(&Vector3::new(1.0, 0.2, 0.3));
        let e = RigidBodyInertia::new("b", 1.0, c, triangle).unwrap_err();
        assert!(e.allowed.contains("triangle"));
        let mut asym = Matrix3::identity();
        asym[(0, 1)] = 0.1;
        assert!(RigidBodyInertia::new("b", 1.0, c, asym).is_err());
    }

    #[test]
    fn combination_preserves_mass_moment_and_origin_inertia() {
        let a = RigidBodyInertia::new(
            "a",
            2.0,
            Vector3::new(0.1, 0.0, 0.2),
            Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.04)),
        )
        .unwrap();
        let b =
            RigidBodyInertia::solid_box("b", 1.5, Vector3::new(-0.1, 0.3, 0.0), Vector3::new(0.1, 0.2, 0.3)).unwrap();
        let ab = a.combined(&b);
        let id = Matrix3::identity();
        let z = Vector3::zeros();
        let mut sum = SpatialInertia::from_body(&a, &id, &z);
        sum.add(&SpatialInertia::from_body(&b, &id, &z));
        let comb = SpatialInertia::from_body(&ab, &id, &z);
        assert!((sum.mass - comb.mass).abs() < 1e-14);
        assert!((sum.h - comb.h).norm() < 1e-14);
        assert!((sum.i_o - comb.i_o).norm() < 1e-14);
    }

    #[test]
    fn a_solid_box_is_the_sum_of_its_halves_and_a_cube_has_m_a2_over_6() {
        // The cube of edge 1 m and 12 kg: I = m a^2 / 6 = 2 kg m^2 about each axis.
        let cube = RigidBodyInertia::solid_box("c", 12.0, Vector3::zeros(), Vector3::repeat(1.0)).unwrap();
        assert!(
            (cube.inertia_com - Matrix3::identity() * 2.0).amax() < 1e-15,
            "{}",
            cube.inertia_com
        );
        // A 0.3 x 0.2 x 0.1 box cut in two along each axis: the halves, combined by the
        // parallel-axis theorem, are the whole box (an identity only the true box formula keeps).
        let edges = Vector3::new(0.3, 0.2, 0.1);
        let c = Vector3::new(0.05, -0.02, 0.1);
        let whole = RigidBodyInertia::solid_box("w", 2.4, c, edges).unwrap();
        for axis in 0..3 {
            let mut half = edges;
            half[axis] /= 2.0;
            let shift = Vector3::from_fn(|i, _| if i == axis { edges[axis] / 4.0 } else { 0.0 });
            let a = RigidBodyInertia::solid_box("a", 1.2, c - shift, half).unwrap();
            let b = RigidBodyInertia::solid_box("b", 1.2, c + shift, half).unwrap();
            let ab = a.combined(&b);
            assert!((ab.com - c).norm() < 1e-16);
            let err = (ab.inertia_com - whole.inertia_com).amax();
            assert!(err < 1e-16, "axis {axis}: {err:e}");
        }
    }
}
