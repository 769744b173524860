//! The reference drilling cell (`docs/cell.md`) as the controller FMU's
//! bundled tasks file, and the presets shipped in its resources.
//!
//! `resources/tasks_drilling.json` is generated from the cell's [`HOLES`] by
//! `cargo run -p pathsnap-fmus --example write_tasks` and committed; a unit test checks that
//! the committed file equals [`drilling_tasks_json`], so the two cannot drift. The file is
//! compiled into the library ([`BUNDLED_TASKS`]) and packed into the FMU as
//! `resources/tasks_drilling.json`.

use pathsnap_control::path::OrientationSpec;
use pathsnap_control::{ControllerParams, PathSpec, Preset, TaskFile};
pub use pathsnap_sim::reference::{HOLES, PATH_AFTER, PATH_BEFORE};

/// File name of the bundled tasks file in the FMU's resources.
pub const BUNDLED_TASKS_FILE: &str = "tasks_drilling.json";

/// The committed `resources/tasks_drilling.json`.
pub const BUNDLED_TASKS: &str = include_str!("../resources/tasks_drilling.json");

/// The joint angles 4 cm before hole `i` (0-based, taken modulo 3) in radians.
pub fn q_before_hole(i: usize) -> [f64; 7] {
    HOLES[i % HOLES.len()].q_before_deg.map(f64::to_radians)
}

/// Rounds to the nanometre so the file reads like the table (`0.55`, not `0.5500000000000001`).
fn nm(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// The drilling paths `hole1`..`hole3` of [`HOLES`]: straight lines along the drill axis from
/// [`PATH_BEFORE`] before each hole to [`PATH_AFTER`] past the panel's front surface, with the
/// hole's orientation (as Euler angles, exactly the table's).
pub fn drilling_task_file() -> TaskFile {
    let paths = HOLES
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let [phi, theta, psi] = h.euler_zyz_deg.map(f64::to_radians);
            let r = pathsnap_control::rotation::euler_zyz(phi, theta, psi);
            let axis = r.column(2).into_owned();
            let at = |s: f64| -> [f64; 3] { std::array::from_fn(|k| nm(h.pos[k] + s * axis[k])) };
            PathSpec::Line {
                name: format!("hole{}", i + 1),
                start: at(-PATH_BEFORE),
                end: at(PATH_AFTER),
                orientation: OrientationSpec::EulerZyzDeg(h.euler_zyz_deg),
            }
        })
        .collect();
    TaskFile { paths }
}

/// The text of `resources/tasks_drilling.json` as the code produces it (pretty JSON, final
/// newline).
pub fn drilling_tasks_json() -> String {
    let mut s = serde_json::to_string_pretty(&drilling_task_file()).unwrap_or_default();
    s.push('\n');
    s
}

/// `resources/presets/<name>.json`: the parameters of every [`Preset`] (thesis Tables
/// A.3-A.5), generated from the code at packing time. Any of them (or an edited copy) can be
/// given as the controller FMU's `preset`.
pub fn preset_files() -> Vec<(String, Vec<u8>)> {
    Preset::ALL
        .iter()
        .map(|p| (format!("resources/presets/{}.json", p.name()), preset_json(&p.params())))
        .collect()
}

fn preset_json(p: &ControllerParams) -> Vec<u8> {
    let mut s = serde_json::to_string_pretty(p).unwrap_or_default();
    s.push('\n');
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_tasks_file_is_what_the_code_generates() {
        assert!(
            BUNDLED_TASKS == drilling_tasks_json(),
            "fmu/fmus/resources/tasks_drilling.json is out of date: run \
             `cargo run -p pathsnap-fmus --example write_tasks`"
        );
    }

    #[test]
    fn the_bundled_paths_follow_the_drill_axes_of_the_cell() {
        let paths = TaskFile::parse(BUNDLED_TASKS).expect("valid tasks file");
        assert_eq!(paths.len(), 3);
        for (i, (p, h)) in paths.iter().zip(&HOLES).enumerate() {
            assert_eq!(p.name(), format!("hole{}", i + 1));
            let (start, dir, len) = p.as_line().expect("a line");
            assert!((len - (PATH_BEFORE + PATH_AFTER)).abs() < 1e-8, "length {len}");
            let axis = p.start_orientation() * nalgebra::Vector3::z();
            assert!((dir - axis).norm() < 1e-8, "path {i} is not along the drill axis");
            let hole = nalgebra::Vector3::from(h.pos);
            assert!((start + PATH_BEFORE * dir - hole).norm() < 1e-8);
        }
        // The table's drill axes.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let axes = [[0.0, 0.0, -1.0], [s, 0.0, -s], [0.0, 1.0, 0.0]];
        for (p, a) in paths.iter().zip(axes) {
            let (_, dir, _) = p.as_line().expect("a line");
            assert!((dir - nalgebra::Vector3::from(a)).norm() < 1e-8, "{dir:?} vs {a:?}");
        }
    }

    #[test]
    fn preset_files_parse_back_to_the_presets() {
        let files = preset_files();
        assert_eq!(files.len(), Preset::ALL.len());
        for ((name, data), p) in files.iter().zip(Preset::ALL) {
            assert_eq!(name, &format!("resources/presets/{}.json", p.name()));
            let back: ControllerParams = serde_json::from_slice(data).expect("preset JSON parses as ControllerParams");
            assert_eq!(back, p.params());
        }
    }
}
