//! Paths (3.1)-(3.4): a translational curve `sigma_t(theta)` with its derivatives, the
//! parallel transport frame (3.5)-(3.7) and a desired orientation `R_D(theta)`; or a fixed
//! orientation without position (the Orientation Snap targets, 4.1.2).
//!
//! Implementations: [`line`](mod@line) (the drilling path), [`arc`], [`spline`] (a C2 cubic through
//! waypoints with smoothly interpolated orientation, e.g. a taught path) and fixed
//! orientations. Paths are built from serde-able [`PathSpec`]s (the tasks JSON file, see
//! [`TaskFile`]) and validated on construction.

pub mod arc;
pub mod line;
mod sample;
mod spec;
pub mod spline;

pub use sample::{PathSample, Projection};
pub use spec::{ArcOrientation, OrientationSpec, PathSpec, Waypoint};

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::ControlError;

/// A tasks file: the paths a cell knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFile {
    /// The paths, in the order the controller numbers them.
    pub paths: Vec<PathSpec>,
}

impl TaskFile {
    /// Parses and validates every path of a tasks JSON document.
    pub fn parse(json: &str) -> Result<Vec<Path>, ControlError> {
        let tf: TaskFile = serde_json::from_str(json).map_err(|e| ControlError::Json(e.to_string()))?;
        tf.paths
            .iter()
            .enumerate()
            .map(|(i, p)| Path::new(p.clone()).map_err(|e| prefix(&format!("paths[{i}]"), e)))
            .collect()
    }

    /// The tasks JSON of `paths`.
    pub fn to_json(paths: &[Path]) -> String {
        let tf = TaskFile {
            paths: paths.iter().map(|p| p.spec().clone()).collect(),
        };
        serde_json::to_string_pretty(&tf).unwrap_or_default()
    }
}

fn prefix(at: &str, e: ControlError) -> ControlError {
    match e {
        ControlError::Invalid { field, value, allowed } => ControlError::Invalid {
            field: format!("{at}.{field}"),
            value,
            allowed,
        },
        other => other,
    }
}

#[derive(Debug, Clone)]
enum Shape {
    Line(line::Line),
    Arc(arc::Arc),
    Spline(Box<spline::Spline>),
    Orientation(UnitQuaternion<f64>),
}

/// A validated path.
#[derive(Debug, Clone)]
pub struct Path {
    spec: PathSpec,
    shape: Shape,
}

impl Path {
    /// Validates `spec` (degenerate geometry, non-unit or non-finite orientations are
    /// rejected) and precomputes what the controller needs.
    pub fn new(spec: PathSpec) -> Result<Self, ControlError> {
        let shape = match &spec {
            PathSpec::Line {
                start,
                end,
                orientation,
                ..
            } => Shape::Line(line::Line::new(start, end, orientation.to_quat("orientation")?)?),
            PathSpec::Arc {
                center,
                axis,
                start,
                sweep_deg,
                orientation,
                orientation_mode,
                ..
            } => Shape::Arc(arc::Arc::new(
                center,
                axis,
                start,
                *sweep_deg,
                orientation.to_quat("orientation")?,
                *orientation_mode,
            )?),
            PathSpec::Spline { waypoints, closed, .. } => {
                Shape::Spline(Box::new(spline::Spline::new(waypoints, *closed)?))
            }
            PathSpec::Orientation { orientation, .. } => Shape::Orientation(orientation.to_quat("orientation")?),
        };
        if spec.name().is_empty() {
            return Err(ControlError::invalid("name", "\"\"", "a non-empty name"));
        }
        Ok(Self { spec, shape })
    }

    /// A straight line with constant orientation.
    pub fn line(
        name: &str,
        start: Vector3<f64>,
        end: Vector3<f64>,
        rot: UnitQuaternion<f64>,
    ) -> Result<Self, ControlError> {
        Self::new(PathSpec::Line {
            name: name.into(),
            start: start.into(),
            end: end.into(),
            orientation: OrientationSpec::from_quat(&rot),
        })
    }

    /// A fixed orientation without position.
    pub fn orientation(name: &str, rot: UnitQuaternion<f64>) -> Result<Self, ControlError> {
        Self::new(PathSpec::Orientation {
            name: name.into(),
            orientation: OrientationSpec::from_quat(&rot),
        })
    }

    /// The path's name.
    pub fn name(&self) -> &str {
        self.spec.name()
    }
    /// The serde form the path was built from.
    pub fn spec(&self) -> &PathSpec {
        &self.spec
    }
    /// Whether the path has a translational part (false for a fixed orientation).
    pub fn has_position(&self) -> bool {
        !matches!(self.shape, Shape::Orientation(_))
    }
    /// Whether the path is closed (a full circle or a closed spline); false for a fixed orientation.
    pub fn is_closed(&self) -> bool {
        match &self.shape {
            Shape::Line(_) | Shape::Orientation(_) => false,
            Shape::Arc(a) => a.closed(),
            Shape::Spline(s) => s.closed(),
        }
    }
    /// The parameter interval `[theta_min, theta_max]`.
    pub fn domain(&self) -> (f64, f64) {
        match &self.shape {
            Shape::Line(l) => (0.0, l.length()),
            Shape::Arc(a) => (0.0, a.length()),
            Shape::Spline(s) => s.domain(),
            Shape::Orientation(_) => (0.0, 0.0),
        }
    }
    /// Total arc length \[m\] (0 for a fixed orientation).
    pub fn length(&self) -> f64 {
        match &self.shape {
            Shape::Line(l) => l.length(),
            Shape::Arc(a) => a.length(),
            Shape::Spline(s) => s.length(),
            Shape::Orientation(_) => 0.0,
        }
    }
    /// `(start, unit direction, length)` of a straight line.
    pub fn as_line(&self) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        match &self.shape {
            Shape::Line(l) => {
                let s = l.sample(0.0);
                Some((s.pos, s.e_par, l.length()))
            }
            _ => None,
        }
    }

    /// The desired orientation of a fixed-orientation path (or the orientation at the start).
    pub fn start_orientation(&self) -> UnitQuaternion<f64> {
        match &self.shape {
            Shape::Orientation(q) => *q,
            _ => self.sample(self.domain().0).rot,
        }
    }

    /// Everything at `theta` (clamped to the domain for open paths, wrapped for closed ones).
    pub fn sample(&self, theta: f64) -> PathSample {
        let theta = self.normalize(theta);
        match &self.shape {
            Shape::Line(l) => l.sample(theta),
            Shape::Arc(a) => a.sample(theta),
            Shape::Spline(s) => s.sample(theta),
            Shape::Orientation(q) => orientation_sample(q),
        }
    }

    /// Only the position `sigma_t(theta)` (cheaper than [`Path::sample`] for splines).
    pub fn position(&self, theta: f64) -> Vector3<f64> {
        let theta = self.normalize(theta);
        match &self.shape {
            Shape::Spline(s) => s.position(theta),
            _ => self.sample(theta).pos,
        }
    }

    /// Wraps `theta` into the domain of a closed path, clamps it for an open one.
    pub fn normalize(&self, theta: f64) -> f64 {
        let (lo, hi) = self.domain();
        if self.is_closed() {
            let period = hi - lo;
            lo + (theta - lo).rem_euclid(period)
        } else {
            theta.clamp(lo, hi)
        }
    }

    /// The optimal path parameter (3.8) for the TCP position `y`: exact for lines and arcs; for
    /// splines the global argmin: safeguarded Newton steps from the warm start (or from the
    /// nearest point of a sample table without one), then every part of the curve that a
    /// distance bound cannot rule out is searched too, so a spline that comes back near itself
    /// (a hairpin, an S) never keeps a leg that is no longer the nearest.
    pub fn project(&self, y: &Vector3<f64>, warm: Option<f64>) -> Projection {
        let theta = match &self.shape {
            Shape::Line(l) => l.project(y),
            Shape::Arc(a) => a.project(y, warm),
            Shape::Spline(s) => s.project(y, warm),
            Shape::Orientation(_) => 0.0,
        };
        self.projection_at(y, theta)
    }

    /// Projection diagnostics at a given theta.
    pub fn projection_at(&self, y: &Vector3<f64>, theta: f64) -> Projection {
        if !self.has_position() {
            return Projection {
                theta: 0.0,
                clamped_at_end: None,
                alpha: 0.0,
                distance: 0.0,
            };
        }
        let s = self.sample(theta);
        let dev = y - s.pos;
        let (lo, hi) = self.domain();
        let along = dev.dot(&s.e_par);
        let clamped_at_end = if self.is_closed() {
            None
        } else if theta <= lo && along < 0.0 {
            Some(false)
        } else if theta >= hi && along > 0.0 {
            Some(true)
        } else {
            None
        };
        let alpha = dev.dot(&s.d2) / s.d1.norm_squared();
        Projection {
            theta,
            clamped_at_end,
            alpha,
            distance: dev.norm(),
        }
    }
}

fn orientation_sample(q: &UnitQuaternion<f64>) -> PathSample {
    let z = Vector3::zeros();
    PathSample {
        theta: 0.0,
        pos: z,
        d1: Vector3::x(),
        d2: z,
        d3: z,
        e_par: Vector3::x(),
        e_perp: Vector3::y(),
        e_bin: Vector3::z(),
        de_par: z,
        de_perp: z,
        de_bin: z,
        rot: *q,
        w: z,
        dw: z,
        arc_length: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TASKS: &str = r#"{"paths": [
        {"type": "line", "name": "hole 1", "start": [0.5, 0.0, 0.3], "end": [0.5, 0.0, 0.1],
         "orientation": {"quat_wxyz": [0.0, 1.0, 0.0, 0.0]}},
        {"type": "orientation", "name": "tool down", "orientation": {"quat_wxyz": [0.0, 0.0, 1.0, 0.0]}},
        {"type": "arc", "name": "rim", "center": [0.5, 0.2, 0.3], "axis": [0.0, 0.0, 1.0],
         "start": [0.6, 0.2, 0.3], "sweep_deg": 90.0, "orientation": {"quat_wxyz": [0.0, 1.0, 0.0, 0.0]}}
    ]}"#;

    #[test]
    fn a_tasks_file_keeps_its_paths_names_and_order_and_round_trips() {
        let paths = TaskFile::parse(TASKS).expect("tasks");
        let names: Vec<&str> = paths.iter().map(Path::name).collect();
        assert_eq!(names, ["hole 1", "tool down", "rim"]);
        let again = TaskFile::parse(&TaskFile::to_json(&paths)).expect("round trip");
        assert_eq!(
            again.iter().map(Path::spec).collect::<Vec<_>>(),
            paths.iter().map(Path::spec).collect::<Vec<_>>()
        );
    }

    #[test]
    fn only_a_line_reports_itself_as_a_line_and_an_orientation_is_its_own_start() {
        let paths = TaskFile::parse(TASKS).expect("tasks");
        let (start, dir, len) = paths[0].as_line().expect("a line");
        assert_eq!(start, Vector3::new(0.5, 0.0, 0.3));
        assert!((dir - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15 && (len - 0.2).abs() < 1e-15);
        assert!(paths[1].as_line().is_none() && paths[2].as_line().is_none());
        let down = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.0, 0.0, 1.0, 0.0));
        assert!(paths[1].start_orientation().angle_to(&down) < 1e-15);
        assert!(paths[0].start_orientation().angle_to(&paths[0].sample(0.0).rot) < 1e-15);
    }

    #[test]
    fn a_tcp_is_beyond_an_open_end_only_when_it_lies_past_it() {
        // Along the line from 0.3 down to 0.1 m: before the start (above it), at the start's
        // level beside it, inside, at the end's level beside it, past the end.
        let line = &TaskFile::parse(TASKS).expect("tasks")[0];
        for (z, want) in [
            (0.35, Some(false)),
            (0.3, None),
            (0.2, None),
            (0.1, None),
            (0.05, Some(true)),
        ] {
            let y = Vector3::new(0.5, 0.04, z);
            assert_eq!(line.project(&y, None).clamped_at_end, want, "z {z}");
        }
    }
}
