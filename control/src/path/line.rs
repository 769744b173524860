//! A straight line with constant orientation, parametrised by arc length: the drilling path.

use nalgebra::{UnitQuaternion, Vector3};

use super::sample::{orthogonal_unit, vec3, PathSample};
use crate::error::ControlError;

/// Minimum length of a line \[m\].
pub const MIN_LENGTH: f64 = 1e-4;

/// A straight line with constant orientation, parametrised by arc length.
#[derive(Debug, Clone)]
pub struct Line {
    start: Vector3<f64>,
    dir: Vector3<f64>,
    length: f64,
    e_perp: Vector3<f64>,
    rot: UnitQuaternion<f64>,
}

impl Line {
    /// A line from `start` to `end`, refused when shorter than [`MIN_LENGTH`] or not finite.
    pub fn new(start: &[f64; 3], end: &[f64; 3], rot: UnitQuaternion<f64>) -> Result<Self, ControlError> {
        let (a, b) = (vec3("start", start)?, vec3("end", end)?);
        let length = (b - a).norm();
        if length < MIN_LENGTH {
            return Err(ControlError::invalid(
                "end",
                format!("{length:e} m from start"),
                format!("a line of length >= {MIN_LENGTH} m"),
            ));
        }
        let dir = (b - a) / length;
        Ok(Self {
            start: a,
            dir,
            length,
            e_perp: orthogonal_unit(&dir),
            rot,
        })
    }

    /// Length \[m\].
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Exact projection, clamped to `[0, L]`.
    pub fn project(&self, y: &Vector3<f64>) -> f64 {
        (y - self.start).dot(&self.dir).clamp(0.0, self.length)
    }

    /// The sample at arc length `theta` (extended along the line beyond its ends).
    pub fn sample(&self, theta: f64) -> PathSample {
        let z = Vector3::zeros();
        PathSample {
            theta,
            pos: self.start + theta * self.dir,
            d1: self.dir,
            d2: z,
            d3: z,
            e_par: self.dir,
            e_perp: self.e_perp,
            e_bin: self.dir.cross(&self.e_perp),
            de_par: z,
            de_perp: z,
            de_bin: z,
            rot: self.rot,
            w: z,
            dw: z,
            arc_length: theta,
        }
    }
}
