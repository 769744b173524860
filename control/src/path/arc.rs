//! A circular arc parametrised by arc length. Its parallel transport frame is exact: the
//! inward normal and the constant axis (both satisfy (3.6)).

use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::TAU;

use super::sample::{vec3, PathSample};
use super::spec::ArcOrientation;
use crate::error::ControlError;

/// A circular arc parametrised by arc length, with an exact parallel-transport frame.
#[derive(Debug, Clone)]
pub struct Arc {
    center: Vector3<f64>,
    axis: Vector3<f64>,
    /// In-plane unit vectors: u towards the start, v = axis x u.
    u: Vector3<f64>,
    v: Vector3<f64>,
    radius: f64,
    sweep: f64,
    rot0: UnitQuaternion<f64>,
    mode: ArcOrientation,
}

impl Arc {
    /// An arc about `center` and the unit `axis` from `start` through `sweep_deg` degrees; refused, naming the field, when the axis is not a unit vector, `start` is off the arc plane, the radius is below 1 mm or the sweep is outside (0, 360].
    pub fn new(
        center: &[f64; 3],
        axis: &[f64; 3],
        start: &[f64; 3],
        sweep_deg: f64,
        rot0: UnitQuaternion<f64>,
        mode: ArcOrientation,
    ) -> Result<Self, ControlError> {
        let c = vec3("center", center)?;
        let n = vec3("axis", axis)?;
        let p = vec3("start", start)?;
        crate::error::check_finite("sweep_deg", &[sweep_deg])?;
        if (n.norm() - 1.0).abs() > 1e-6 {
            return Err(ControlError::invalid(
                "axis",
                format!("{axis:?} (norm {})", n.norm()),
                "a unit vector",
            ));
        }
        let n = n.normalize();
        let rel = p - c;
        let off_plane = rel.dot(&n);
        if off_plane.abs() > 1e-9 * (1.0 + rel.norm()) {
            return Err(ControlError::invalid(
                "start",
                format!("{off_plane:e} m off the arc plane"),
                "a point in the plane through center normal to axis",
            ));
        }
        let radius = rel.norm();
        if radius < 1e-3 {
            return Err(ControlError::invalid(
                "start",
                format!("radius {radius:e} m"),
                "radius >= 1e-3 m",
            ));
        }
        if !(sweep_deg > 0.0 && sweep_deg <= 360.0) {
            return Err(ControlError::invalid("sweep_deg", sweep_deg, "0 < sweep_deg <= 360"));
        }
        let u = rel / radius;
        Ok(Self {
            center: c,
            axis: n,
            u,
            v: n.cross(&u),
            radius,
            sweep: sweep_deg.to_radians(),
            rot0,
            mode,
        })
    }

    /// Whether the arc is a full circle (sweep 360 deg).
    pub fn closed(&self) -> bool {
        (self.sweep - TAU).abs() < 1e-12
    }

    /// Arc length \[m\].
    pub fn length(&self) -> f64 {
        self.radius * self.sweep
    }

    /// Exact projection. On the axis every point is equally close: the warm start is kept.
    pub fn project(&self, y: &Vector3<f64>, warm: Option<f64>) -> f64 {
        let rel = y - self.center;
        let (a, b) = (rel.dot(&self.u), rel.dot(&self.v));
        if a.hypot(b) < 1e-12 {
            return warm.unwrap_or(0.0);
        }
        let phi = b.atan2(a).rem_euclid(TAU);
        if self.closed() || phi <= self.sweep {
            return self.radius * phi;
        }
        // Outside the swept range: the nearer end.
        let to_end = phi - self.sweep;
        let to_start = TAU - phi;
        if to_end < to_start {
            self.length()
        } else {
            0.0
        }
    }

    /// The sample at arc length `theta` (wrapped for a closed arc, extended along the tangent beyond an open end).
    pub fn sample(&self, theta: f64) -> PathSample {
        let r = self.radius;
        let phi = theta / r;
        let (s, c) = phi.sin_cos();
        let radial = c * self.u + s * self.v;
        let tangent = -s * self.u + c * self.v;
        let (rot, w) = match self.mode {
            ArcOrientation::Fixed => (self.rot0, Vector3::zeros()),
            ArcOrientation::FollowTangent => (
                UnitQuaternion::from_scaled_axis(self.axis * phi) * self.rot0,
                self.axis / r,
            ),
        };
        PathSample {
            theta,
            pos: self.center + r * radial,
            d1: tangent,
            d2: -radial / r,
            d3: -tangent / (r * r),
            e_par: tangent,
            e_perp: -radial,
            e_bin: self.axis,
            de_par: -radial / r,
            de_perp: -tangent / r,
            de_bin: Vector3::zeros(),
            rot,
            w,
            dw: Vector3::zeros(),
            arc_length: theta,
        }
    }
}
