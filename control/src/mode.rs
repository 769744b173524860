//! The controller's modes and their names (one vocabulary for scripts, FMUs and recordings).

use serde::{Deserialize, Serialize};

use crate::error::ControlError;

/// What the controller does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum Mode {
    /// Gravity compensation with Cartesian damping: the free mode the operator starts in.
    GravityCompensation,
    /// Path-following impedance control on one path (Chapter 3), 0-based index.
    PathFollowing {
        /// The followed path (0-based).
        path: usize,
    },
    /// Path Snap-In over all paths with a translational part (4.1.1).
    SnapIn,
    /// Orientation Snap over the orientation grid, translation free and damped (4.1.2).
    OrientationSnap,
    /// Path Switch (4.2): always on one active path (initially the closest), switching on the
    /// operator's push.
    PathSwitch,
}

impl Mode {
    /// The snake_case names, as scripts and recordings spell them (`path_following` takes a
    /// path index besides its name).
    pub const NAMES: [&'static str; 5] = [
        "gravity_compensation",
        "path_following",
        "snap_in",
        "orientation_snap",
        "path_switch",
    ];

    /// The snake_case name (without the path of `path_following`).
    pub fn name(self) -> &'static str {
        match self {
            Mode::GravityCompensation => "gravity_compensation",
            Mode::PathFollowing { .. } => "path_following",
            Mode::SnapIn => "snap_in",
            Mode::OrientationSnap => "orientation_snap",
            Mode::PathSwitch => "path_switch",
        }
    }

    /// The mode's name in prose ("Path Switch", "path following on path 2", 1-based as in
    /// the thesis's figures).
    pub fn label(self) -> String {
        match self {
            Mode::GravityCompensation => "gravity compensation".into(),
            Mode::SnapIn => "Path Snap-In".into(),
            Mode::OrientationSnap => "Orientation Snap".into(),
            Mode::PathSwitch => "Path Switch".into(),
            Mode::PathFollowing { path } => format!("path following on path {}", path + 1),
        }
    }

    /// Whether the mode holds the TCP on a path (a path controller or the Path Switch's
    /// trajectory controller is always in charge).
    pub fn holds_a_path(self) -> bool {
        matches!(self, Mode::PathFollowing { .. } | Mode::PathSwitch)
    }

    /// The largest [`Mode::code`].
    pub const MAX_CODE: i32 = 4;

    /// The codes in words, for messages: what [`Mode::code`] numbers.
    pub const CODES: &'static str =
        "0 gravity compensation, 1 Path Snap-In, 2 Orientation Snap, 3 Path Switch, 4 path following";

    /// The mode's number, as the FMUs spell it ([`Mode::CODES`]; the path of path following
    /// apart).
    pub fn code(self) -> i32 {
        match self {
            Mode::GravityCompensation => 0,
            Mode::SnapIn => 1,
            Mode::OrientationSnap => 2,
            Mode::PathSwitch => 3,
            Mode::PathFollowing { .. } => 4,
        }
    }

    /// The mode of a [`Mode::code`], path following on `path` (0-based; ignored by the other
    /// codes); `None` for a number that is no code.
    pub fn from_code(code: i32, path: usize) -> Option<Mode> {
        use Mode::*;
        match code {
            0..=3 => Some([GravityCompensation, SnapIn, OrientationSnap, PathSwitch][code as usize]),
            4 => Some(PathFollowing { path }),
            _ => None,
        }
    }

    /// The mode of a name and, for `path_following`, a 0-based path index.
    pub fn from_name(name: &str, path: Option<usize>) -> Result<Self, ControlError> {
        Ok(match (name, path) {
            ("gravity_compensation", None) => Mode::GravityCompensation,
            ("snap_in", None) => Mode::SnapIn,
            ("orientation_snap", None) => Mode::OrientationSnap,
            ("path_switch", None) => Mode::PathSwitch,
            ("path_following", Some(path)) => Mode::PathFollowing { path },
            ("path_following", None) => {
                return Err(ControlError::invalid(
                    "mode",
                    "\"path_following\" without a path",
                    "path_following with a path index",
                ))
            }
            (n, Some(_)) if Mode::NAMES.contains(&n) => {
                return Err(ControlError::invalid(
                    "mode",
                    format!("{n:?} with a path index"),
                    "a path index only for path_following",
                ))
            }
            _ => {
                return Err(ControlError::invalid(
                    "mode",
                    format!("{name:?}"),
                    Mode::NAMES.join(", "),
                ))
            }
        })
    }
}

impl std::fmt::Display for Mode {
    /// `snap_in`, `path_following(2)` (0-based path).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Mode::PathFollowing { path } => write!(f, "path_following({path})"),
            m => f.write_str(m.name()),
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = ControlError;
    /// Parses what [`Display`](std::fmt::Display) writes: a name, or `path_following(N)`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if let Some(rest) = s.strip_prefix("path_following(").and_then(|r| r.strip_suffix(')')) {
            let path = rest.trim().parse::<usize>().map_err(|_| {
                ControlError::invalid(
                    "mode",
                    format!("{s:?}"),
                    "path_following(N) with N a 0-based path index",
                )
            })?;
            return Mode::from_name("path_following", Some(path));
        }
        Mode::from_name(s, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in [
            Mode::GravityCompensation,
            Mode::PathFollowing { path: 3 },
            Mode::SnapIn,
            Mode::OrientationSnap,
            Mode::PathSwitch,
        ] {
            assert_eq!(m.to_string().parse::<Mode>(), Ok(m));
            assert!(Mode::NAMES.contains(&m.name()));
        }
        assert!("snapin".parse::<Mode>().is_err());
        assert!("path_following".parse::<Mode>().is_err());
        assert!("path_following(x)".parse::<Mode>().is_err());
        assert!(Mode::from_name("snap_in", Some(1)).is_err());
    }

    #[test]
    fn codes_round_trip_in_the_order_of_their_words() {
        let modes = [
            Mode::GravityCompensation,
            Mode::SnapIn,
            Mode::OrientationSnap,
            Mode::PathSwitch,
            Mode::PathFollowing { path: 2 },
        ];
        for (k, m) in modes.into_iter().enumerate() {
            assert_eq!(m.code(), k as i32);
            assert_eq!(Mode::from_code(m.code(), 2), Some(m));
            // The words list the codes in order: "k <the mode's label>".
            let words = Mode::CODES.split(", ").nth(k).expect("a word per code");
            let label = m.label().to_lowercase();
            assert!(label.starts_with(&words[2..].to_lowercase()), "{words} vs {label}");
        }
        assert_eq!(Mode::MAX_CODE, 4);
        for bad in [-1, 5, i32::MAX] {
            assert_eq!(Mode::from_code(bad, 0), None);
        }
    }

    #[test]
    fn each_bad_name_gets_an_error_that_says_what_is_wrong() {
        let msg = |name: &str, path: Option<usize>| match Mode::from_name(name, path) {
            Err(e) => e.to_string(),
            Ok(m) => panic!("{name:?} {path:?} accepted as {m:?}"),
        };
        let e = msg("path_following", None);
        assert!(e.contains("without a path"), "{e}");
        let e = msg("snap_in", Some(1));
        assert!(e.contains("a path index only for path_following"), "{e}");
        // An unknown name is reported as unknown, with the known ones, path index or not.
        for path in [None, Some(1)] {
            let e = msg("snapin", path);
            assert!(e.contains(&Mode::NAMES.join(", ")) && !e.contains("path index"), "{e}");
        }
    }
}
