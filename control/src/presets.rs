//! The thesis's parameter tables A.3-A.5 as named presets of [`ControllerParams`].

use serde::{Deserialize, Serialize};

use crate::error::ControlError;
use crate::params::{
    ControllerParams, Coupling, GravityCompParams, Impedance, NullspaceKind, NullspaceParams, PathSetpoint,
    PathSwitchParams, PseudoinverseParams, SnapParams, WeightCombination,
};

/// The thesis's parameter tables as named presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// Table A.3: Orientation Snap teach-in.
    TeachIn,
    /// Table A.4: Path Snap-In drilling.
    SnapIn,
    /// Table A.5: Path Switch drilling (path-following part).
    PathSwitch,
}

impl Preset {
    /// The three presets, in the order the CLI lists them.
    pub const ALL: [Preset; 3] = [Preset::TeachIn, Preset::SnapIn, Preset::PathSwitch];

    /// The preset's name (`teach_in`, `snap_in`, `path_switch`).
    pub fn name(self) -> &'static str {
        match self {
            Preset::TeachIn => "teach_in",
            Preset::SnapIn => "snap_in",
            Preset::PathSwitch => "path_switch",
        }
    }

    /// The preset's parameters.
    pub fn params(self) -> ControllerParams {
        let barrier = |k_pd, k_barrier, damping| NullspaceParams {
            kind: NullspaceKind::PdAndBarrier,
            k_pd,
            k_barrier,
            damping,
            barrier_fraction: 0.2,
        };
        let snap = SnapParams {
            d0_t: 0.04,
            c_t: 2.5,
            d0_r: 0.1,
            c_r: 2.5,
            d_dam_t: [10.0; 3],
            c_dam_t: 16.0,
            d_dam_r: [10.0; 3],
            c_dam_r: 16.0,
            f_h_t: 80.0,
            f_h_r: 80.0,
            coupling: Coupling::Coupled,
            combination: WeightCombination::Min,
            free_mass_t: 5.0,
            free_inertia_r: 0.1,
        };
        let common = ControllerParams {
            impedance: Impedance {
                mass: [1.0; 6],
                damping: [10.0, 60.0, 60.0, 60.0, 60.0, 60.0],
                stiffness: [0.0, 500.0, 500.0, 500.0, 500.0, 500.0],
            },
            snap,
            nullspace: barrier(0.1, 10.0, 40.0),
            pseudoinverse: PseudoinverseParams {
                manipulability_threshold: 0.05,
                lambda_max: 0.05,
            },
            gravity_comp: GravityCompParams {
                damping_t: 20.0,
                damping_r: 2.0,
                damping_joint: 1.0,
            },
            setpoint: PathSetpoint::default(),
            switch: PathSwitchParams {
                trajectory: Impedance {
                    mass: [1.0; 6],
                    damping: [50.0; 6],
                    stiffness: [1000.0; 6],
                },
                eps_d: 1.0,
                eps_f: 4.0,
                b_th: 0.8,
                f_h_t: 80.0,
                phi_deg: 45.0,
                c_t: 20.0,
                c_r: 20.0,
                duration_floor: 0.2,
                check_reachability: true,
                shape: crate::transition::Shape::JerkMatched,
            },
            observer: crate::observer::ObserverParams::default(),
            sample_time: 1e-3,
            tau_ext_feedback: false,
            torque_saturation: true,
            torque_rate_limit: None,
            feedback: crate::feedback::FeedbackParams::default(),
            handover: crate::handover::HandoverParams::default(),
            joint_limits: crate::joint_limits::JointLimitParams::default(),
        };
        match self {
            Preset::TeachIn => ControllerParams {
                impedance: Impedance {
                    mass: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                    damping: [0.0, 0.0, 0.0, 30.0, 30.0, 30.0],
                    stiffness: [0.0, 0.0, 0.0, 200.0, 200.0, 200.0],
                },
                snap: SnapParams {
                    coupling: Coupling::Decoupled,
                    ..snap
                },
                ..common
            },
            Preset::SnapIn => common,
            Preset::PathSwitch => ControllerParams {
                impedance: Impedance {
                    mass: [1.0; 6],
                    damping: [5.0, 100.0, 100.0, 100.0, 100.0, 100.0],
                    stiffness: [0.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0],
                },
                nullspace: barrier(0.01, 40.0, 30.0),
                ..common
            },
        }
    }
}

impl std::str::FromStr for Preset {
    type Err = ControlError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL.into_iter().find(|p| p.name() == s).ok_or_else(|| {
            ControlError::invalid(
                "preset",
                format!("{s:?}"),
                "\"teach_in\", \"snap_in\" or \"path_switch\"",
            )
        })
    }
}

/// What a preset value names ([`Preset::choose`]): a preset, or parameters of their own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PresetChoice {
    /// One of the thesis's presets.
    Named(Preset),
    /// A file of [`ControllerParams`] (a `.json` name) or the JSON itself (text starting with
    /// `{`), to be read and given to [`ControllerParams::from_json`].
    OwnParams,
}

/// Why a preset value or a parameter file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PresetError {
    /// Neither a preset's name nor a parameter file or JSON text.
    #[error(
        "unknown preset \"{0}\" (allowed: teach_in, snap_in, path_switch, or a .json file of controller \
         parameters such as presets/snap_in.json)"
    )]
    Unknown(String),
    /// JSON that is not every field of [`ControllerParams`].
    #[error("not controller parameters: {0}")]
    NotParams(String),
}

impl Preset {
    /// What `value` (trimmed) names: a preset's name, or a parameter file or JSON text.
    pub fn choose(value: &str) -> Result<PresetChoice, PresetError> {
        let v = value.trim();
        match v.parse::<Preset>() {
            Ok(p) => Ok(PresetChoice::Named(p)),
            Err(_) if v.ends_with(".json") || v.starts_with('{') => Ok(PresetChoice::OwnParams),
            Err(_) => Err(PresetError::Unknown(v.to_string())),
        }
    }
}

impl ControllerParams {
    /// A parameter set of its own from JSON text: every field, as `presets/*.json` hold them
    /// (the presets serialized).
    pub fn from_json(text: &str) -> Result<Self, PresetError> {
        serde_json::from_str(text).map_err(|e| PresetError::NotParams(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_names_a_preset_or_parameters_of_their_own() {
        for p in Preset::ALL {
            assert_eq!(Preset::choose(&format!(" {} ", p.name())), Ok(PresetChoice::Named(p)));
            let json = serde_json::to_string(&p.params()).expect("json");
            assert_eq!(ControllerParams::from_json(&json), Ok(p.params()), "{p:?} round trip");
        }
        for own in ["presets/snap_in.json", "{\"impedance\": 1}"] {
            assert_eq!(Preset::choose(own), Ok(PresetChoice::OwnParams), "{own}");
        }
        let e = Preset::choose("turbo").expect_err("no preset");
        assert_eq!(e, PresetError::Unknown("turbo".into()));
        assert!(
            e.to_string()
                .starts_with("unknown preset \"turbo\" (allowed: teach_in, snap_in"),
            "{e}"
        );
        let e = ControllerParams::from_json("{\"sample_time\": 0.001}").expect_err("fields missing");
        assert!(
            e.to_string().starts_with("not controller parameters: missing field"),
            "{e}"
        );
    }
}
