//! Teach-in (Section 5.1): the operator guides the drill to a hole and the cell records the
//! pose as a drilling path.

use nalgebra::Vector3;
use pathsnap_control::rotation::quat_to_wxyz;

use super::{Cell, EventLevel};
use crate::error::SimError;
use crate::reference::{self, quat_from_euler_deg};
use crate::summary::TaughtPath;

impl Cell {
    /// Records the TCP pose as a taught drilling path named `name` (Section 5.1): the pose where
    /// the drill tip touches the panel; the path runs along the drill axis from 6 cm before to
    /// 4 cm past it.
    pub fn teach(&mut self, name: &str) -> Result<&TaughtPath, SimError> {
        if name.is_empty() || self.taught.iter().any(|(t, _)| t.name == name) {
            return Err(SimError::invalid(
                "teach.name",
                format!("{name:?}"),
                "a new, non-empty name",
            ));
        }
        let tcp = self.tcp();
        let path = reference::drilling_path(name, &tcp.pos, &tcp.rot)?;
        let (hole, pos_err, rot_err) = reference::HOLES
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let q = quat_from_euler_deg(h.euler_zyz_deg);
                (
                    i + 1,
                    (tcp.pos - Vector3::from(h.pos)).norm(),
                    q.angle_to(&tcp.rot).to_degrees(),
                )
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::INFINITY, f64::INFINITY));
        let taught = TaughtPath {
            name: name.to_string(),
            t_s: self.t(),
            pos: tcp.pos.into(),
            quat: quat_to_wxyz(&tcp.rot),
            reference_hole: hole,
            position_error_m: pos_err,
            orientation_error_deg: rot_err,
        };
        self.event(
            EventLevel::Info,
            "teach_in",
            format!(
                "taught {name} at ({:.4}, {:.4}, {:.4}): {:.2} mm and {:.3} deg from hole {hole}",
                tcp.pos.x,
                tcp.pos.y,
                tcp.pos.z,
                pos_err * 1e3,
                rot_err
            ),
        );
        self.taught.push((taught, path.spec().clone()));
        Ok(&self.taught[self.taught.len() - 1].0)
    }

    /// The taught paths, in the order taught.
    pub fn taught(&self) -> impl Iterator<Item = &TaughtPath> {
        self.taught.iter().map(|(t, _)| t)
    }

    /// The taught paths as a tasks JSON document (`pathsnap_control::TaskFile`).
    pub fn taught_tasks_json(&self) -> Result<String, SimError> {
        let tf = pathsnap_control::TaskFile {
            paths: self.taught.iter().map(|(_, s)| s.clone()).collect(),
        };
        serde_json::to_string_pretty(&tf).map_err(|e| SimError::invalid("tasks", e.to_string(), "serialisable"))
    }
}
